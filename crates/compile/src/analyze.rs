//! Structural analysis of the alias-free equations: balance and singularity diagnostics,
//! Pantelides index reduction with symbolic differentiation, dummy-derivative state selection,
//! and the block lower triangular order of the resulting index-1 system.
//!
//! Every diagnostic is stated for the structure *after* index reduction, so a high-index model is
//! never reported as singular: singularity is judged on the system in which a variable and all its
//! derivatives count as one unknown (Pantelides' precondition).

use rustc_hash::FxHashMap;
use t2t_domain::{EqOrigin, StateSelect};
use t2t_expr::{Arena, ExprId, Node, SymId};
use t2t_structure as st;

use crate::error::{Anchor, CompileError, EqRef};
use crate::flat::{FlatModel, Role};

/// An equation of the DAE with its origin.
#[derive(Clone, Debug)]
pub struct DaeEquation {
    /// `residual = 0`.
    pub residual: ExprId,
    /// Where it came from.
    pub origin: EqOrigin,
    /// How often it was differentiated by index reduction (0 = as written).
    pub differentiated: u32,
}

/// Where a symbol is read from in the DAE.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    /// `y[i]`.
    Y(u32),
    /// `y'[i]`.
    Yp(u32),
}

/// How each symbol is read in the DAE ([`Access`] or none), dense by symbol index: the code
/// generator and the structural passes look up every symbol of every expression, and a symbol
/// table is dense anyway.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct AccessTable {
    /// Per symbol: 0 (not read), `1 + 2c` (`y[c]`) or `2 + 2c` (`y'[c]`).
    codes: Vec<u32>,
}

impl AccessTable {
    /// An empty table with room for symbols `0..n` (it grows on insertion).
    pub fn with_symbols(n: usize) -> Self {
        Self { codes: vec![0; n] }
    }

    /// How `s` is read, if it is.
    #[inline]
    pub fn get(&self, s: SymId) -> Option<Access> {
        match self.codes.get(s.0 as usize).copied().unwrap_or(0) {
            0 => None,
            k if k % 2 == 1 => Some(Access::Y((k - 1) / 2)),
            k => Some(Access::Yp((k - 2) / 2)),
        }
    }

    /// Whether `s` is read.
    #[inline]
    pub fn contains_key(&self, s: SymId) -> bool {
        self.codes.get(s.0 as usize).is_some_and(|&k| k != 0)
    }

    /// Records that `s` is read as `a` (replacing what was recorded).
    ///
    /// # Panics
    /// For a column index of 2^31 - 1 or more.
    pub fn insert(&mut self, s: SymId, a: Access) {
        let code = match a {
            Access::Y(c) => c.checked_mul(2).and_then(|k| k.checked_add(1)),
            Access::Yp(c) => c.checked_mul(2).and_then(|k| k.checked_add(2)),
        }
        .expect("column index below 2^31 - 1");
        let i = s.0 as usize;
        if i >= self.codes.len() {
            self.codes.resize(i + 1, 0);
        }
        self.codes[i] = code;
    }

    /// The symbols that are read and how, ascending by symbol.
    pub fn iter(&self) -> impl Iterator<Item = (SymId, Access)> + '_ {
        (0..self.codes.len() as u32).filter_map(|i| self.get(SymId(i)).map(|a| (SymId(i), a)))
    }

    /// The symbols that are read, ascending.
    pub fn keys(&self) -> impl Iterator<Item = SymId> + '_ {
        self.iter().map(|(s, _)| s)
    }
}

/// The blocks of a sorted system, in evaluation order: each block's equation rows and the
/// columns matched to them, as slices of two flat lists. A large model has hundreds of
/// thousands of one-equation blocks, and a pair of vectors per block costs two allocations
/// (about 80 bytes) where the flat lists take 12 bytes.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct DaeBlocks {
    rows: Vec<u32>,
    cols: Vec<u32>,
    /// `starts[b]..starts[b + 1]` is block `b` in both lists.
    starts: Vec<u32>,
}

impl DaeBlocks {
    /// Appends a block (`rows` and `cols` of equal length).
    ///
    /// # Panics
    /// When the lengths differ or the lists would exceed 2^32 - 1 entries.
    pub fn push(
        &mut self,
        rows: impl IntoIterator<Item = u32>,
        cols: impl IntoIterator<Item = u32>,
    ) {
        if self.starts.is_empty() {
            self.starts.push(0);
        }
        self.rows.extend(rows);
        self.cols.extend(cols);
        assert_eq!(
            self.rows.len(),
            self.cols.len(),
            "a block has as many rows as columns"
        );
        self.starts
            .push(u32::try_from(self.rows.len()).expect("fewer than 2^32 block entries"));
    }

    /// Number of blocks.
    pub fn len(&self) -> usize {
        self.starts.len().saturating_sub(1)
    }

    /// Whether there is no block.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Block `b`: (equation rows, column indices).
    pub fn get(&self, b: usize) -> (&[u32], &[u32]) {
        let (lo, hi) = (self.starts[b] as usize, self.starts[b + 1] as usize);
        (&self.rows[lo..hi], &self.cols[lo..hi])
    }

    /// The blocks in evaluation order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = (&[u32], &[u32])> + '_ {
        (0..self.len()).map(|b| self.get(b))
    }
}

/// The index-1 DAE after structural analysis.
#[derive(Clone, Debug, Default)]
pub struct Dae {
    /// Rows.
    pub equations: Vec<DaeEquation>,
    /// The symbol of each column of `y`.
    pub columns: Vec<SymId>,
    /// Whether each column is differential (its derivative enters the equations).
    pub differential: Vec<bool>,
    /// How every symbol that occurs is read.
    pub access: AccessTable,
    /// Sizes of the blocks of the block lower triangular order of the index-1 system.
    pub block_sizes: Vec<usize>,
    /// Per block: (equation rows, column indices) in evaluation order.
    pub blocks: DaeBlocks,
    /// Equations differentiated by index reduction: (text, times).
    pub differentiated: Vec<(String, u32)>,
    /// Derivatives made algebraic (dummy derivatives).
    pub dummies: Vec<String>,
}

fn eq_ref(origin: &EqOrigin) -> EqRef {
    let anchor = match origin.tag {
        Some(t) => Anchor::Equation(origin.component.to_string(), t),
        None if !origin.component.is_empty() => Anchor::Component(origin.component.to_string()),
        None => Anchor::None,
    };
    EqRef {
        component: origin.component.to_string(),
        text: origin.text.to_string(),
        anchor,
    }
}

fn priority(s: StateSelect) -> st::StatePriority {
    match s {
        StateSelect::Never => st::StatePriority::Never,
        StateSelect::Avoid => st::StatePriority::Avoid,
        StateSelect::Default => st::StatePriority::Default,
        StateSelect::Prefer => st::StatePriority::Prefer,
        StateSelect::Always => st::StatePriority::Always,
    }
}

/// No entry in a dense table indexed by symbol or variable.
const NONE: u32 = u32::MAX;

/// The variable of symbol `s` in the dense table `var_of` (grown on demand: symbols are created
/// while the analysis runs).
fn var_lookup(var_of: &[u32], s: SymId) -> Option<u32> {
    var_of.get(s.0 as usize).copied().filter(|&v| v != NONE)
}

/// Records `v` as the variable of `s`.
fn set_var(var_of: &mut Vec<u32>, s: SymId, v: u32) {
    let i = s.0 as usize;
    if var_of.len() <= i {
        var_of.resize(i + 1, NONE);
    }
    var_of[i] = v;
}

/// The variable of `s`, made the next variable (pushed on `var_sym`) if it has none yet.
fn var_index(var_of: &mut Vec<u32>, var_sym: &mut Vec<SymId>, s: SymId) -> u32 {
    if let Some(v) = var_lookup(var_of, s) {
        return v;
    }
    let v = var_sym.len() as u32;
    set_var(var_of, s, v);
    var_sym.push(s);
    v
}

/// Sorts `v[start..]` and removes its duplicates, leaving `v[..start]` alone: one equation's
/// list at the end of a flat buffer of lists.
fn sort_dedup_from(v: &mut Vec<st::VarId>, start: usize) {
    v[start..].sort_unstable();
    let mut w = start;
    for k in start..v.len() {
        if w == start || v[w - 1] != v[k] {
            v[w] = v[k];
            w += 1;
        }
    }
    v.truncate(w);
}

/// Node visits after which [`symbols_into`] hands an expression to [`Arena::symbols`].
const WALK_BUDGET: usize = 256;

/// Pending subexpressions and distinct symbols [`symbols_into`] keeps in fixed local
/// arrays; an expression that needs more goes to [`Arena::symbols`].
const WALK_SLOTS: usize = 64;

/// Appends the distinct symbols of `e` to `out`, ascending: exactly what [`Arena::symbols`]
/// appends. The structural passes ask this for every equation, and equations are small trees:
/// a walk without visit marks (a shared subexpression is walked once per use) costs a fraction
/// of the arena's marked traversal, which locks its scratch pool and stamps every node. An
/// expression with enough sharing to exceed [`WALK_BUDGET`] visits, or more than
/// [`WALK_SLOTS`] pending operands or distinct symbols, goes to the arena instead, so the cost
/// stays linear in the size of the DAG. The walk descends into the first operand directly and
/// keeps the others and the symbols found (sorted, by insertion) in fixed local arrays: no
/// vector grows per node. `_stack` is not used (kept for the callers' scratch).
pub(crate) fn symbols_into(
    arena: &Arena,
    e: ExprId,
    out: &mut Vec<SymId>,
    _stack: &mut Vec<ExprId>,
) {
    let mut pending = [e; WALK_SLOTS];
    let mut sp = 0usize;
    let mut syms = [SymId(0); WALK_SLOTS];
    let mut n = 0usize;
    let mut cur = e;
    let mut visits = 0usize;
    'walk: loop {
        visits += 1;
        if visits > WALK_BUDGET {
            break 'walk;
        }
        match arena.node(cur) {
            Node::Const(_) | Node::Time => {}
            Node::Sym(s) => {
                // Insert into the sorted prefix unless present (sets are a handful long).
                let mut j = n;
                while j > 0 && syms[j - 1] > s {
                    j -= 1;
                }
                if j == 0 || syms[j - 1] != s {
                    if n == WALK_SLOTS {
                        break 'walk;
                    }
                    let mut k = n;
                    while k > j {
                        syms[k] = syms[k - 1];
                        k -= 1;
                    }
                    syms[j] = s;
                    n += 1;
                }
            }
            Node::Unary(_, a) => {
                cur = a;
                continue 'walk;
            }
            Node::Binary(_, a, b) | Node::Rel { a, b, .. } => {
                if sp == WALK_SLOTS {
                    break 'walk;
                }
                pending[sp] = b;
                sp += 1;
                cur = a;
                continue 'walk;
            }
            Node::If(c, a, b) => {
                if sp + 2 > WALK_SLOTS {
                    break 'walk;
                }
                pending[sp] = b;
                pending[sp + 1] = a;
                sp += 2;
                cur = c;
                continue 'walk;
            }
            Node::Call { .. } => {
                let args = arena.call_args(cur);
                if let Some((&first, rest)) = args.split_first() {
                    if sp + rest.len() > WALK_SLOTS {
                        break 'walk;
                    }
                    pending[sp..sp + rest.len()].copy_from_slice(rest);
                    sp += rest.len();
                    cur = first;
                    continue 'walk;
                }
            }
        }
        if sp == 0 {
            out.extend_from_slice(&syms[..n]);
            return;
        }
        sp -= 1;
        cur = pending[sp];
    }
    arena.symbols(e, out);
}

/// A length as a `u32` CSR offset.
fn csr_offset(len: usize) -> Result<u32, CompileError> {
    u32::try_from(len).map_err(|_| CompileError::Internal(format!("{len} symbol entries")))
}

fn serr(e: st::StructureError) -> CompileError {
    CompileError::Internal(format!("structural analysis: {e}"))
}

/// Analyzes `equations` over the unknown symbols `unknowns` of `m` and returns the index-1 DAE.
///
/// # Errors
/// Over- or under-determined systems (naming the smallest offending subset), failed index
/// reduction or state selection.
pub fn analyze(
    m: &mut FlatModel,
    equations: Vec<(ExprId, EqOrigin)>,
    unknowns: &[SymId],
) -> Result<Dae, CompileError> {
    analyze_with_incidence(m, equations, unknowns).map(|(dae, _)| dae)
}

/// [`analyze`], also returning the incidence of the index-1 system it sorted: row `e` of the
/// DAE against the columns it reads (algebraic columns as `y`, differential ones as `y'`).
/// [`crate::reduce::reduce_with_incidence`] uses it to skip rows nothing solved occurs in.
///
/// # Errors
/// As [`analyze`].
pub fn analyze_with_incidence(
    m: &mut FlatModel,
    equations: Vec<(ExprId, EqOrigin)>,
    unknowns: &[SymId],
) -> Result<(Dae, st::Incidence), CompileError> {
    // Variables of the structural problem: the unknowns and the derivative symbols that occur.
    // `var_of` is dense by symbol index (`NONE` = not a variable of the problem).
    let mut var_sym: Vec<SymId> = Vec::new();
    let mut var_of: Vec<u32> = vec![NONE; m.syms.len()];
    for &s in unknowns {
        var_of[s.0 as usize] = var_sym.len() as u32;
        var_sym.push(s);
    }
    // Symbols of each equation, computed once: the index-1 incidence below reuses them for
    // every row that index reduction left as written.
    let mut eq_syms = EqSyms {
        syms: Vec::new(),
        ptr: Vec::with_capacity(equations.len() + 1),
    };
    eq_syms.ptr.push(0);
    let mut stack = Vec::new();
    for (r, _) in &equations {
        symbols_into(&m.arena, *r, &mut eq_syms.syms, &mut stack);
        eq_syms.ptr.push(csr_offset(eq_syms.syms.len())?);
    }
    // Variable lists per equation, flat (CSR). Offsets are `u32` (as `st::Incidence` stores
    // them): `Incidence::from_csr` rejects more than `st::MAX_IDS` entries, and no offset
    // exceeds the final length, so the casts below never wrap for an accepted incidence.
    let mut list_vars: Vec<st::VarId> = Vec::with_capacity(eq_syms.syms.len());
    let mut list_ptr: Vec<u32> = Vec::with_capacity(equations.len() + 1);
    list_ptr.push(0);
    for e in 0..equations.len() {
        for &s in eq_syms.of(e) {
            if matches!(m.sym(s).role, Role::Parameter { .. }) {
                continue;
            }
            list_vars.push(st::VarId(var_index(&mut var_of, &mut var_sym, s)));
        }
        list_ptr.push(list_vars.len() as u32);
    }
    let der_of: Vec<Option<st::VarId>> = var_sym
        .iter()
        .map(|&s| {
            m.sym(s)
                .der
                .and_then(|d| var_lookup(&var_of, d))
                .map(st::VarId)
        })
        .collect();
    let n_entries = list_vars.len();

    // Balance: equations against unknowns with derivatives identified with their base variable.
    let n_eq = equations.len();
    let mut base_of: Vec<u32> = (0..var_sym.len() as u32).collect();
    for v in 0..var_sym.len() {
        if let Role::Derivative { of } = m.sym(var_sym[v]).role {
            if let Some(b) = var_lookup(&var_of, of) {
                base_of[v] = base_of[b as usize];
            }
        }
    }
    // Bases are found through chains in id order; resolve fully.
    for v in 0..base_of.len() {
        let mut b = base_of[v];
        while base_of[b as usize] != b {
            b = base_of[b as usize];
        }
        base_of[v] = b;
    }
    // Merged variables numbered in order of first appearance of their base (dense by base).
    let mut base_index: Vec<u32> = vec![NONE; var_sym.len()];
    let mut n_merged = 0u32;
    for &b in &base_of {
        if base_index[b as usize] == NONE {
            base_index[b as usize] = n_merged;
            n_merged += 1;
        }
    }
    let n_merged = n_merged as usize;
    let merged_of = |v: st::VarId| st::VarId(base_index[base_of[v.idx()] as usize]);

    // Most models need no index reduction. Their index-1 system is set up first, as if no
    // equation were differentiated; a perfect matching of it, read back as unknowns of the
    // equations as written, proves both that the system is balanced and that Pantelides would
    // differentiate nothing, so the result is exactly what the general path below computes,
    // without its two further matchings. Anything else takes the general path from scratch.
    // The lists have no duplicates (distinct symbols have distinct variables), so they are the
    // rows `Incidence::from_csr` would keep; it is built only for the general path, and where
    // it would fail on the sizes that path runs (and fails) as before.
    let fits = var_sym.len() <= st::MAX_IDS && n_entries <= st::MAX_IDS && n_eq <= st::MAX_IDS;
    if fits && n_eq == n_merged {
        if let Ok(anti_der) = st::derivative_inverse(&der_of) {
            let is_dummy = vec![false; var_sym.len()];
            let residuals: Vec<ExprId> = equations.iter().map(|e| e.0).collect();
            if let Ok(ix) = index1_system(
                m, &var_sym, &der_of, &anti_der, &is_dummy, &residuals, &equations, &eq_syms,
                n_entries, &mut stack,
            ) {
                if ix.m1.is_perfect()
                    && certifies_as_written(
                        (&list_ptr, &list_vars),
                        &ix,
                        &der_of,
                        n_merged,
                        merged_of,
                    )
                {
                    let rows = residuals
                        .iter()
                        .zip(&equations)
                        .map(|(&residual, (_, origin))| DaeEquation {
                            residual,
                            origin: origin.clone(),
                            differentiated: 0,
                        })
                        .collect();
                    return finish(m, &var_sym, &is_dummy, rows, Vec::new(), ix);
                }
            }
        }
    }

    let inc = st::Incidence::from_csr(var_sym.len(), list_ptr, list_vars).map_err(serr)?;
    let mut merged_vars: Vec<st::VarId> = Vec::with_capacity(n_entries);
    let mut merged_ptr: Vec<u32> = Vec::with_capacity(n_eq + 1);
    merged_ptr.push(0);
    for e in 0..n_eq {
        let start = merged_vars.len();
        merged_vars.extend(inc.vars(st::EqId(e as u32)).iter().map(|&x| merged_of(x)));
        sort_dedup_from(&mut merged_vars, start);
        merged_ptr.push(merged_vars.len() as u32);
    }
    let merged = st::Incidence::from_csr(n_merged, merged_ptr, merged_vars).map_err(serr)?;
    let mm = st::maximum_matching(&merged, &st::MatchOptions::default()).map_err(serr)?;
    if !mm.is_perfect() || n_eq != n_merged {
        let mut rep_var: Vec<SymId> = vec![SymId(0); n_merged];
        for (v, &b) in base_of.iter().enumerate() {
            let k = base_index[b as usize] as usize;
            if var_sym[b as usize] == var_sym[v] {
                rep_var[k] = var_sym[v];
            }
        }
        let off = st::smallest_offending_subset(&merged, &mm, None).map_err(serr)?;
        let totals = (n_eq, n_merged);
        return Err(match off {
            Some(o) => {
                let equations = o
                    .eqs
                    .iter()
                    .map(|e| eq_ref(&equations[e.idx()].1))
                    .collect();
                let variables = o.vars.iter().map(|v| m.name_of(rep_var[v.idx()])).collect();
                match o.kind {
                    st::OffendingKind::OverDetermined => CompileError::OverDetermined {
                        equations,
                        variables,
                        totals,
                    },
                    st::OffendingKind::UnderDetermined => CompileError::UnderDetermined {
                        equations,
                        variables,
                        totals,
                    },
                }
            }
            None => CompileError::Internal("unbalanced system without an offending subset".into()),
        });
    }

    // Pantelides with real symbolic differentiation.
    let mut residuals: Vec<ExprId> = equations.iter().map(|e| e.0).collect();
    let mut diff_error: Option<CompileError> = None;
    let pant = st::pantelides_with_owned(inc, &der_of, &st::PantelidesOptions::default(), |req| {
        // New variables: derivatives of existing ones.
        // Variables Pantelides created since the last call: map each to its base through the
        // inverse of the derivative table (one pass, not a search per new variable).
        let mut base_of_new: FxHashMap<usize, usize> = FxHashMap::default();
        if var_sym.len() < req.der_of.len() {
            for (u, d) in req.der_of.iter().enumerate() {
                if let Some(d) = d {
                    if d.idx() >= var_sym.len() {
                        base_of_new.insert(d.idx(), u);
                    }
                }
            }
        }
        while var_sym.len() < req.der_of.len() {
            let v = var_sym.len();
            let base = base_of_new.get(&v).copied();
            let s = match base {
                Some(u) => m.der_sym(var_sym[u]),
                None => m.add_sym(
                    format!("aux{v}"),
                    Role::Variable,
                    t2t_domain::VarAttrs::new(""),
                ),
            };
            set_var(&mut var_of, s, v as u32);
            var_sym.push(s);
        }
        let r = residuals[req.eq.idx()];
        let zero = m.arena.zero();
        let mut der_map: FxHashMap<SymId, ExprId> = FxHashMap::default();
        let mut syms = Vec::new();
        symbols_into(&m.arena, r, &mut syms, &mut stack);
        for s in syms {
            let d = match m.sym(s).role {
                Role::Parameter { .. } => zero,
                _ => {
                    let ds = m.der_sym(s);
                    var_index(&mut var_of, &mut var_sym, ds);
                    m.arena.sym(ds)
                }
            };
            der_map.insert(s, d);
        }
        let dr = match m
            .arena
            .time_derivative(r, &mut |s| der_map.get(&s).copied().unwrap_or(zero))
        {
            Ok(d) => d,
            Err(e) => {
                diff_error.get_or_insert(CompileError::IndexReduction {
                    message: e.to_string(),
                    variables: vec![],
                    equations: vec![eq_ref(&equations[req.original.idx()].1)],
                });
                zero
            }
        };
        if residuals.len() <= req.new_eq.idx() {
            residuals.resize(req.new_eq.idx() + 1, zero);
        }
        residuals[req.new_eq.idx()] = dr;
        let mut out = Vec::new();
        let mut syms = Vec::new();
        symbols_into(&m.arena, dr, &mut syms, &mut stack);
        for s in syms {
            if let Some(v) = var_lookup(&var_of, s).map(st::VarId) {
                if req.structural.contains(&v) {
                    out.push(v);
                }
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    });
    if let Some(e) = diff_error {
        return Err(e);
    }
    let pant = pant.map_err(|e| CompileError::IndexReduction {
        message: e.to_string(),
        variables: vec![],
        equations: vec![],
    })?;
    let n_vars = pant.der_of.len();
    // A model that needed no differentiation keeps its states as written.
    let reduced = pant.diff_count.iter().any(|&c| c > 0);
    let (is_dummy, _states) = if reduced {
        let prio: Vec<st::StatePriority> = (0..n_vars)
            .map(|v| priority(m.sym(var_sym[v]).attrs.state_select))
            .collect();
        let dd = st::dummy_derivatives(&pant, &prio).map_err(|e| CompileError::IndexReduction {
            message: format!("{e}; dynamic state selection would be needed"),
            variables: (0..n_vars)
                .filter(|&v| pant.der_of[v].is_some())
                .map(|v| m.name_of(var_sym[v]))
                .collect(),
            equations: vec![],
        })?;
        (dd.is_dummy, dd.states)
    } else {
        (vec![false; n_vars], Vec::new())
    };

    // Final rows: every equation and all its derivatives.
    let mut rows: Vec<DaeEquation> = Vec::with_capacity(pant.incidence.n_eqs());
    let mut differentiated = Vec::new();
    for (e, &residual) in residuals.iter().enumerate().take(pant.incidence.n_eqs()) {
        let orig = pant.original_eq(st::EqId(e as u32));
        let order = pant.eq_order(st::EqId(e as u32));
        let origin = equations[orig.idx()].1.clone();
        if order > 0 && pant.eq_der[e].is_none() {
            differentiated.push((origin.text.to_string(), order));
        }
        rows.push(DaeEquation {
            residual,
            origin,
            differentiated: order,
        });
    }
    let ix = index1_system(
        m,
        &var_sym,
        &pant.der_of,
        &pant.anti_der,
        &is_dummy,
        &residuals[..rows.len()],
        &equations,
        &eq_syms,
        n_entries,
        &mut stack,
    )?;
    finish(m, &var_sym, &is_dummy, rows, differentiated, ix)
}

/// Whether the perfect matching `ix.m1` of the index-1 system set up with no equation
/// differentiated certifies that system: read back through the columns (an algebraic column is
/// its variable, a state's `y'` column the state's derivative), it must match every equation
/// (row `e` of the variable lists is `vars[ptr[e]..ptr[e + 1]]`) to a distinct
/// highest-derivative variable of its row whose merged variable (itself and its derivatives as
/// one, `merged_of`) is distinct too. Such a matching covers every equation
/// of the Pantelides problem, so Pantelides differentiates nothing, and with as many merged
/// variables as equations (`n_merged`) it is a perfect matching of the balance check.
fn certifies_as_written(
    (ptr, vars): (&[u32], &[st::VarId]),
    ix: &Index1,
    der_of: &[Option<st::VarId>],
    n_merged: usize,
    merged_of: impl Fn(st::VarId) -> st::VarId,
) -> bool {
    let n_eqs = ptr.len().saturating_sub(1);
    if n_eqs != n_merged {
        return false;
    }
    let mut seen = vec![false; n_merged];
    for e in 0..n_eqs {
        let eq = st::EqId(e as u32);
        let row = &vars[ptr[e] as usize..ptr[e + 1] as usize];
        let Some(c) = ix.m1.var_of(eq) else {
            return false;
        };
        let base = st::VarId(ix.col_var[c.idx()]);
        let v = if ix.differential[c.idx()] {
            match der_of[base.idx()] {
                Some(d) => d,
                None => return false,
            }
        } else {
            base
        };
        if der_of[v.idx()].is_some() || !row.contains(&v) {
            return false;
        }
        let k = merged_of(v).idx();
        if seen[k] {
            return false;
        }
        seen[k] = true;
    }
    true
}

/// Per-equation symbol sets (CSR), computed once: the index-1 incidence reuses them for every
/// row that index reduction left as written.
struct EqSyms {
    syms: Vec<SymId>,
    ptr: Vec<u32>,
}

impl EqSyms {
    fn of(&self, e: usize) -> &[SymId] {
        &self.syms[self.ptr[e] as usize..self.ptr[e + 1] as usize]
    }
}

/// The index-1 system as far as it can be set up without adding anything to the model: its
/// columns, how symbols are read, and its incidence with a maximum matching. Link rows
/// `y'[u] = y[v]` (a state whose derivative is a state) are only listed; [`finish`] creates
/// their symbols, so a system that is set up and then discarded leaves the model untouched.
struct Index1 {
    columns: Vec<SymId>,
    /// The variable of each column.
    col_var: Vec<u32>,
    differential: Vec<bool>,
    access: AccessTable,
    /// Per link row, in row order: (u, v, column of u).
    links: Vec<(usize, usize, u32)>,
    inc1: st::Incidence,
    m1: st::Matching,
}

/// Columns, access and the matched incidence of the index-1 system whose first rows have the
/// residuals `residuals` (row `e < equations.len()` that is still `equations[e]` reuses the
/// symbols in `eq_syms`), after the state selection `is_dummy` over the derivative table
/// `der_of` / `anti_der`. Unknowns are the algebraic columns and the derivatives of states.
#[allow(clippy::too_many_arguments)]
fn index1_system(
    m: &FlatModel,
    var_sym: &[SymId],
    der_of: &[Option<st::VarId>],
    anti_der: &[Option<st::VarId>],
    is_dummy: &[bool],
    residuals: &[ExprId],
    equations: &[(ExprId, EqOrigin)],
    eq_syms: &EqSyms,
    n_entries: usize,
    stack: &mut Vec<ExprId>,
) -> Result<Index1, CompileError> {
    let n_vars = der_of.len();
    let n_eq = equations.len();
    // Columns and access. A symbol whose (non-dummy) derivative occurs is a state; its
    // derivative is read as y'[state]. A state's derivative that is itself a state gets its own
    // column and a link row y'[s] = y[der s].
    let nondummy_der = |v: usize| der_of[v].filter(|d| !is_dummy[d.idx()]);
    let is_state: Vec<bool> = (0..n_vars)
        .map(|v| !is_dummy[v] && nondummy_der(v).is_some())
        .collect();
    let mut access = AccessTable::with_symbols(m.syms.len());
    let mut columns = Vec::new();
    let mut col_var = Vec::new();
    let mut differential = Vec::new();
    let mut col_of_var: Vec<Option<u32>> = vec![None; n_vars];
    for v in 0..n_vars {
        let is_state_derivative = anti_der[v].is_some_and(|u| is_state[u.idx()]) && !is_dummy[v];
        if is_state_derivative && !is_state[v] {
            continue; // read as y' of its base
        }
        let c = columns.len() as u32;
        columns.push(var_sym[v]);
        col_var.push(v as u32);
        differential.push(is_state[v]);
        col_of_var[v] = Some(c);
        access.insert(var_sym[v], Access::Y(c));
    }
    let mut links = Vec::new();
    for v in 0..n_vars {
        if let Some(u) = anti_der[v] {
            let u = u.idx();
            if is_state[u] && !is_dummy[v] {
                let Some(cu) = col_of_var[u] else {
                    return Err(CompileError::Internal(format!(
                        "state `{}` has no column",
                        m.name_of(var_sym[u])
                    )));
                };
                if is_state[v] {
                    links.push((u, v, cu));
                } else {
                    access.insert(var_sym[v], Access::Yp(cu));
                }
            }
        }
    }

    // Index-1 check and BLT: unknowns are algebraic columns and derivatives of states.
    let n = columns.len();
    let n_rows = residuals.len() + links.len();
    if n_rows != n {
        return Err(CompileError::Internal(format!(
            "{n_rows} equations for {n} columns after index reduction"
        )));
    }
    let mut l1_vars: Vec<st::VarId> = Vec::with_capacity(n_entries);
    let mut l1_ptr: Vec<u32> = Vec::with_capacity(n_rows + 1);
    l1_ptr.push(0);
    let mut buf = Vec::new();
    for (e, &residual) in residuals.iter().enumerate() {
        // Rows as written keep the symbols found above; only derivatives are new.
        let syms: &[SymId] = if e < n_eq && residual == equations[e].0 {
            eq_syms.of(e)
        } else {
            buf.clear();
            symbols_into(&m.arena, residual, &mut buf, stack);
            &buf
        };
        let start = l1_vars.len();
        for &s in syms {
            match access.get(s) {
                Some(Access::Y(c)) if !differential[c as usize] => l1_vars.push(st::VarId(c)),
                Some(Access::Yp(c)) => l1_vars.push(st::VarId(c)),
                _ => {}
            }
        }
        sort_dedup_from(&mut l1_vars, start);
        l1_ptr.push(l1_vars.len() as u32);
    }
    // A link row `der(u) - v` reads y'[u] and the state v, which is no unknown.
    for &(_, _, cu) in &links {
        l1_vars.push(st::VarId(cu));
        l1_ptr.push(l1_vars.len() as u32);
    }
    let inc1 = st::Incidence::from_csr(n, l1_ptr, l1_vars).map_err(serr)?;
    let m1 = st::maximum_matching(&inc1, &st::MatchOptions::default()).map_err(serr)?;
    Ok(Index1 {
        columns,
        col_var,
        differential,
        access,
        links,
        inc1,
        m1,
    })
}

/// Completes the DAE from the index-1 system `ix` and its first rows `rows`: creates the link
/// rows' symbols, checks that the system is nonsingular, and sorts it into blocks.
fn finish(
    m: &mut FlatModel,
    var_sym: &[SymId],
    is_dummy: &[bool],
    mut rows: Vec<DaeEquation>,
    differentiated: Vec<(String, u32)>,
    ix: Index1,
) -> Result<(Dae, st::Incidence), CompileError> {
    let Index1 {
        columns,
        differential,
        mut access,
        links,
        inc1,
        m1,
        ..
    } = ix;
    for &(u, v, cu) in &links {
        // link row: y'[u] - y[v] = 0
        let dsym = m.arena.sym(var_sym[v]);
        let link_d = m.add_sym(
            format!("der({})", m.name_of(var_sym[u])),
            Role::Variable,
            t2t_domain::VarAttrs::new(""),
        );
        access.insert(link_d, Access::Yp(cu));
        let ld = m.arena.sym(link_d);
        let r = m.arena.sub(ld, dsym);
        rows.push(DaeEquation {
            residual: r,
            origin: EqOrigin {
                component: "".into(),
                text: format!("der({}) = {}", m.name_of(var_sym[u]), m.name_of(var_sym[v])).into(),
                tag: None,
            },
            differentiated: 0,
        });
    }
    let dummies: Vec<String> = (0..is_dummy.len())
        .filter(|&v| is_dummy[v])
        .map(|v| m.name_of(var_sym[v]))
        .collect();
    if !m1.is_perfect() {
        let off = st::smallest_offending_subset(&inc1, &m1, None).map_err(serr)?;
        let (equations, variables) = off.map_or((vec![], vec![]), |o| {
            (
                o.eqs
                    .iter()
                    .map(|e| eq_ref(&rows[e.idx()].origin))
                    .collect(),
                o.vars.iter().map(|v| m.name_of(columns[v.idx()])).collect(),
            )
        });
        return Err(CompileError::IndexReduction {
            message: "the system is still singular after index reduction (a dynamic state selection or a numerically singular constraint?)".into(),
            variables,
            equations,
        });
    }
    let blt = st::blt(&inc1, &m1).map_err(serr)?;
    let mut blocks = DaeBlocks {
        rows: Vec::with_capacity(blt.eq_order().len()),
        cols: Vec::with_capacity(blt.eq_order().len()),
        starts: Vec::with_capacity(blt.n_blocks() + 1),
    };
    for b in blt.blocks() {
        blocks.push(b.eqs.iter().map(|e| e.0), b.vars.iter().map(|v| v.0));
    }
    let dae = Dae {
        equations: rows,
        columns,
        differential,
        access,
        block_sizes: blt.block_sizes(),
        blocks,
        differentiated,
        dummies,
    };
    Ok((dae, inc1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dae_blocks_keep_each_block_in_order() {
        let mut b = DaeBlocks::default();
        assert!(b.is_empty());
        assert_eq!(b.iter().count(), 0);
        b.push([3], [7]);
        b.push([0, 2, 1], [4, 5, 6]);
        b.push([], []);
        assert_eq!(b.len(), 3);
        let got: Vec<(Vec<u32>, Vec<u32>)> =
            b.iter().map(|(r, c)| (r.to_vec(), c.to_vec())).collect();
        assert_eq!(
            got,
            [
                (vec![3], vec![7]),
                (vec![0, 2, 1], vec![4, 5, 6]),
                (vec![], vec![])
            ]
        );
        assert_eq!(b.get(1), (&[0, 2, 1][..], &[4, 5, 6][..]));
    }

    #[test]
    fn sort_dedup_from_touches_only_the_tail() {
        let ids = |v: &[u32]| v.iter().map(|&x| st::VarId(x)).collect::<Vec<_>>();
        let mut v = ids(&[5, 5, 1, 3, 1, 2, 3]);
        sort_dedup_from(&mut v, 2);
        assert_eq!(v, ids(&[5, 5, 1, 2, 3]));
        let mut v = ids(&[4]);
        sort_dedup_from(&mut v, 1);
        assert_eq!(v, ids(&[4]));
        sort_dedup_from(&mut v, 0);
        assert_eq!(v, ids(&[4]));
    }

    #[test]
    fn symbols_into_matches_the_arena() {
        // Random expressions, from tiny to ones that exceed the walk's budget or slots
        // (long sums, heavy sharing), appended after existing entries.
        let mut a = Arena::new();
        let mut state = 5u64;
        let mut next = |n: u64| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) % n
        };
        let mut pool: Vec<ExprId> = (0..8).map(|i| a.sym(SymId(i))).collect();
        for round in 0..3000 {
            let nsyms = if round % 7 == 0 { 200 } else { 12 };
            let x = a.sym(SymId(next(nsyms) as u32));
            let y = pool[next(pool.len() as u64) as usize];
            let e = match next(7) {
                0 => a.add(x, y),
                1 => a.mul(y, x),
                2 => a.neg(y),
                3 => {
                    let c = a.relation(t2t_expr::RelOp::Gt, x, y, false);
                    let k = a.constant(next(5) as f64);
                    a.if_then_else(c, k, y)
                }
                4 => {
                    let t = a.time();
                    a.sub(t, y)
                }
                5 => {
                    let terms: Vec<ExprId> = (0..next(90))
                        .map(|i| a.sym(SymId(i as u32 * 37 % 150)))
                        .collect();
                    a.sum(terms)
                }
                _ => a.pow(y, y),
            };
            pool.push(e);
            let mut want = vec![SymId(99_999)];
            a.symbols(e, &mut want);
            let mut got = vec![SymId(99_999)];
            symbols_into(&a, e, &mut got, &mut Vec::new());
            assert_eq!(got, want, "round {round}");
        }
    }

    #[test]
    fn dense_variable_table_grows_and_numbers_in_order() {
        let mut var_of = vec![NONE; 2];
        let mut var_sym = Vec::new();
        assert_eq!(var_index(&mut var_of, &mut var_sym, SymId(1)), 0);
        assert_eq!(var_index(&mut var_of, &mut var_sym, SymId(7)), 1);
        assert_eq!(var_index(&mut var_of, &mut var_sym, SymId(1)), 0);
        assert_eq!(var_lookup(&var_of, SymId(7)), Some(1));
        assert_eq!(var_lookup(&var_of, SymId(0)), None);
        assert_eq!(var_lookup(&var_of, SymId(100)), None);
        assert_eq!(var_sym, vec![SymId(1), SymId(7)]);
    }
}
