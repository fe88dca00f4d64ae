//! Alias elimination: equations `a = b`, `a = -b` and `a = c` (c free of unknowns) are removed
//! and `a` is replaced by `b`, `-b` or `c` everywhere; `a` is later reconstructed for output.
//!
//! Classes of aliased variables are kept in a signed union-find. The representative of a class is
//! the member most worth keeping as an unknown: one with a derivative (a state candidate), then one
//! with a fixed start value, then by state priority, then a component variable over a port variable
//! (`C1.v` over `C1.p.v`), then the shorter name. When an aliased variable has a derivative, its
//! derivative becomes an alias of the representative's derivative, so `der()` survives the merge.
//!
//! An alias equation is kept as an ordinary equation when it would not eliminate anything (both
//! sides already in one class: a redundant or contradictory equation, which structural analysis
//! reports) or when it would bind a class containing a state to a constant (a high-index
//! constraint that index reduction must see).

use std::sync::Arc;

use rustc_hash::FxHashMap;

use t2t_expr::{ExprId, Node, SymId};

use crate::bits::Bits;
use crate::error::{CompileError, EqRef};
use crate::flat::{ConnectionAlias, FlatModel, Role};

/// The result of alias elimination.
#[derive(Clone, Debug, Default)]
pub struct Aliases {
    /// For each symbol eliminated, its replacement expression (over kept symbols and parameters).
    pub replacement: Vec<Option<ExprId>>,
    /// Indices (into the residuals given) of the equations that remain.
    pub kept: Vec<usize>,
    /// Number of variable-variable aliases removed.
    pub n_aliases: usize,
    /// Number of variables bound to constants.
    pub n_constants: usize,
}

/// Signs are `i8` (`±1`): a model has millions of symbols, and the union-find is made anew for
/// each round.
struct SignedUnionFind {
    parent: Vec<u32>,
    sign: Vec<i8>,
}

impl SignedUnionFind {
    fn new(n: usize) -> Self {
        Self {
            parent: (0..n as u32).collect(),
            sign: vec![1; n],
        }
    }
    fn grow(&mut self, n: usize) {
        while self.parent.len() < n {
            self.parent.push(self.parent.len() as u32);
            self.sign.push(1);
        }
    }
    /// Makes `child` a member of `parent`'s class with `child = rel * parent`.
    fn link(&mut self, child: usize, parent: usize, rel: f64) {
        self.parent[child] = parent as u32;
        self.sign[child] = if rel < 0.0 { -1 } else { 1 };
    }
    /// `(root, s)` with `x = s * root`.
    fn find(&mut self, x: usize) -> (usize, f64) {
        let (root, s) = self.find_signed(x);
        (root, f64::from(s))
    }
    fn find_signed(&mut self, x: usize) -> (usize, i8) {
        // Most symbols are roots or point straight at theirs (paths are compressed): answer
        // those without the walks below.
        let p = self.parent[x] as usize;
        if p == x {
            return (x, 1);
        }
        if self.parent[p] as usize == p {
            return (p, self.sign[x]);
        }
        let mut cur = x;
        let mut s: i8 = 1;
        while self.parent[cur] as usize != cur {
            s *= self.sign[cur];
            cur = self.parent[cur] as usize;
        }
        let root = cur;
        // Path compression: every node on the path points at the root with its total sign (a
        // second walk instead of a path buffer: `find` runs once per symbol and round).
        let mut acc = s;
        let mut p = x;
        while p != root {
            let next = self.parent[p] as usize;
            let own = self.sign[p];
            self.parent[p] = root as u32;
            self.sign[p] = acc;
            acc *= own;
            p = next;
        }
        (root, s)
    }
}

/// Whether `a` makes a better representative of an alias class than `b`: a state over a
/// non-state, a fixed start over a free one, a higher state-selection priority, a component's own
/// variable over a port or `inStream` variable, a shorter name, the earlier symbol.
///
/// Compared key by key, so the name (in a text of hundreds of megabytes for a large model) is
/// only read when everything before it ties.
fn prefer(m: &FlatModel, port_or_stream: &[bool], a: usize, b: usize) -> bool {
    let key = |s: usize| {
        let info = &m.syms[s];
        (
            u8::from(info.der.is_some()),
            u8::from(info.attrs.fixed),
            info.attrs.state_select as u8,
            u8::from(!port_or_stream.get(s).copied().unwrap_or(false)),
        )
    };
    let (ka, kb) = (key(a), key(b));
    if ka != kb {
        return ka > kb;
    }
    let (la, lb) = (m.name(SymId(a as u32)).len(), m.name(SymId(b as u32)).len());
    if la != lb {
        return la < lb;
    }
    a < b
}

/// The constants bound to union-find roots in a round: a bit per symbol and the expressions
/// in a map. Few symbols are bound to constants, and a dense table of expressions would cost
/// 8 bytes per symbol of the model, written in full every round.
#[derive(Default)]
struct Bound {
    bits: Bits,
    vals: FxHashMap<u32, ExprId>,
}

impl Bound {
    fn has(&self, i: usize) -> bool {
        self.bits.contains(i)
    }

    fn get(&self, i: usize) -> Option<ExprId> {
        if self.has(i) {
            self.vals.get(&(i as u32)).copied()
        } else {
            None
        }
    }

    fn set(&mut self, i: usize, e: ExprId) {
        self.bits.set_growing(i);
        self.vals.insert(i as u32, e);
    }

    fn take(&mut self, i: usize) -> Option<ExprId> {
        if !self.has(i) {
            return None;
        }
        self.bits.unset(i);
        self.vals.remove(&(i as u32))
    }
}

enum Pattern {
    /// `a = s * b`
    Pair(SymId, f64, SymId),
    /// `a = c`
    Const(SymId, ExprId),
}

/// Memo of [`Known::get`] per arena node (indexed by [`ExprId::index`]): 0 not yet computed, 1
/// free of unknowns, 2 not. Shared by all residuals and rounds of one elimination, so every node is
/// classified once instead of once per residual that contains it.
///
/// Also holds each symbol's role class (1 unknown, 2 parameter, 0 other), dense by symbol index:
/// the pattern and the classification test roles per node, and a byte per symbol stays in cache
/// where the symbols' [`crate::SymInfo`] records do not. Roles never change during elimination;
/// symbols created meanwhile are classified on first use.
#[derive(Default)]
struct Known {
    state: Vec<u8>,
    stack: Vec<(ExprId, bool)>,
    role: Vec<u8>,
}

impl Known {
    /// Classifies the symbols created since the last call.
    fn fill_roles(&mut self, m: &FlatModel) {
        while self.role.len() < m.syms.len() {
            self.role.push(match m.syms[self.role.len()].role {
                Role::Variable => 1,
                Role::Parameter { .. } => 2,
                _ => 0,
            });
        }
    }

    fn role(&mut self, m: &FlatModel, s: SymId) -> u8 {
        self.fill_roles(m);
        self.role[s.0 as usize]
    }

    /// Whether `s` is an unknown (`Role::Variable`).
    fn is_unknown(&mut self, m: &FlatModel, s: SymId) -> bool {
        self.role(m, s) == 1
    }

    /// Whether `e` is free of unknowns: only parameters, constants and operations on them (no
    /// time, no relation).
    fn get(&mut self, m: &FlatModel, e: ExprId) -> bool {
        if self.state.len() < m.arena.len() {
            self.state.resize(m.arena.len(), 0);
        }
        if self.state[e.index()] == 0 {
            self.compute(m, e);
        }
        self.state[e.index()] == 1
    }

    /// Post-order over the not yet classified nodes below `e` (iterative: expressions can be
    /// deep), stopping at the first node found not known.
    fn compute(&mut self, m: &FlatModel, e: ExprId) {
        self.fill_roles(m);
        let role = &self.role;
        let state = &mut self.state;
        let stack = &mut self.stack;
        stack.clear();
        stack.push((e, false));
        while let Some((x, expanded)) = stack.pop() {
            if state[x.index()] != 0 {
                continue;
            }
            let node = m.arena.node(x);
            let known = match node {
                Node::Sym(s) => Some(role[s.0 as usize] == 2),
                Node::Time | Node::Rel { .. } => Some(false),
                Node::Const(_) => Some(true),
                _ if expanded => Some(node.children(&m.arena).all(|c| state[c.index()] == 1)),
                _ => None,
            };
            match known {
                Some(true) => state[x.index()] = 1,
                Some(false) => {
                    // One operand that is not known settles `e`: the expanded entries left on
                    // the stack are exactly the path from `e` down to `x`, all not known. The
                    // other nodes stay unclassified (their subtrees are not walked for nothing;
                    // the known ones finished so far keep their mark).
                    state[x.index()] = 2;
                    for &(y, expanded) in stack.iter() {
                        if expanded {
                            state[y.index()] = 2;
                        }
                    }
                    stack.clear();
                    return;
                }
                None => {
                    stack.push((x, true));
                    for c in node.children(&m.arena) {
                        if state[c.index()] == 0 {
                            stack.push((c, false));
                        }
                    }
                }
            }
        }
    }
}

fn pattern(m: &mut FlatModel, known: &mut Known, r: ExprId) -> Option<Pattern> {
    use t2t_expr::Binary;
    let sym_of = |m: &FlatModel, known: &mut Known, e: ExprId| {
        m.arena.as_sym(e).filter(|&s| known.is_unknown(m, s))
    };
    match m.arena.node(r) {
        Node::Sym(s) if known.is_unknown(m, s) => {
            let z = m.arena.zero();
            Some(Pattern::Const(s, z))
        }
        Node::Binary(op @ (Binary::Sub | Binary::Add), a, b) => {
            let sign = if op == Binary::Sub { 1.0 } else { -1.0 };
            match (sym_of(m, known, a), sym_of(m, known, b)) {
                (Some(x), Some(y)) if x != y => Some(Pattern::Pair(x, sign, y)),
                (Some(x), None) if known.get(m, b) => {
                    // x - b = 0 -> x = b ; x + b = 0 -> x = -b
                    let c = if sign > 0.0 { b } else { m.arena.neg(b) };
                    Some(Pattern::Const(x, c))
                }
                (None, Some(y)) if known.get(m, a) => {
                    // a - y = 0 -> y = a ; a + y = 0 -> y = -a
                    let c = if sign > 0.0 { a } else { m.arena.neg(a) };
                    Some(Pattern::Const(y, c))
                }
                _ => None,
            }
        }
        _ => None,
    }
}

/// State shared by the rounds of one elimination.
struct Ctx {
    /// Whether each symbol (by index) is a port variable or an `inStream` placeholder; symbols
    /// created later are neither.
    port_or_stream: Vec<bool>,
    known: Known,
}

impl Ctx {
    fn new(m: &FlatModel) -> Self {
        let mut port_or_stream = vec![false; m.syms.len()];
        for p in &m.ports {
            for v in p.vars.iter().chain(p.in_stream.iter().flatten()) {
                port_or_stream[v.0 as usize] = true;
            }
        }
        Self {
            port_or_stream,
            known: Known::default(),
        }
    }
}

/// What one round found.
struct Round {
    /// `(symbol, replacement)` for every symbol eliminated, in ascending symbol order.
    bindings: Vec<(SymId, ExprId)>,
    /// Whether each residual position was consumed as an alias or constant binding.
    removed: Vec<bool>,
    /// The connection aliases not consumed (redundant or conflicting), ascending: they become
    /// ordinary equations.
    rejected: Vec<usize>,
    n_aliases: usize,
    n_constants: usize,
}

/// One round of alias elimination over the residuals at the positions `examine` (ascending);
/// the residuals at other positions are kept as they are without being looked at.
///
/// Only non-roots of the union-find and bound roots have a replacement, so the passes after the
/// union-find visit just those symbols (in ascending order, as a sweep over all symbols would)
/// instead of every symbol of the model.
fn round(
    m: &mut FlatModel,
    ctx: &mut Ctx,
    residuals: &[ExprId],
    examine: &[usize],
    connection_aliases: &[ConnectionAlias],
) -> Result<Round, CompileError> {
    let zero = m.arena.zero();
    // The last round usually finds nothing: look for a first alias before making the tables
    // by symbol below (tens of megabytes in a large model). `pattern` makes no node for an
    // equation that is none, and the same node again for one that is.
    if connection_aliases.is_empty()
        && !examine
            .iter()
            .any(|&i| pattern(m, &mut ctx.known, residuals[i]).is_some())
    {
        return Ok(Round {
            bindings: Vec::new(),
            removed: vec![false; residuals.len()],
            rejected: Vec::new(),
            n_aliases: 0,
            n_constants: 0,
        });
    }
    let n = m.syms.len();
    let mut uf = SignedUnionFind::new(n);
    let mut bound = Bound::default();
    let mut has_der: Vec<bool> = m.syms.iter().map(|s| s.der.is_some()).collect();
    let mut removed = vec![false; residuals.len()];
    let mut used = vec![false; connection_aliases.len()];
    // Symbols made non-roots, and symbols ever bound, in the order it happened.
    let mut children: Vec<u32> = Vec::new();
    let mut ever_bound: Vec<usize> = Vec::new();
    let mut n_aliases = 0;
    let mut n_constants = 0;
    // The residuals, then the connection aliases (which come after every equation): `Ok(i)` is
    // residual `i`, `Err(k)` connection alias `k`.
    let sources = examine
        .iter()
        .map(|&i| Ok(i))
        .chain((0..connection_aliases.len()).map(Err));
    for source in sources {
        let p = match source {
            Ok(i) => pattern(m, &mut ctx.known, residuals[i]),
            Err(k) => {
                let c = &connection_aliases[k];
                Some(match c.b {
                    Some(b) => Pattern::Pair(c.a, if c.negate { -1.0 } else { 1.0 }, b),
                    None => Pattern::Const(c.a, zero),
                })
            }
        };
        let consume = |removed: &mut Vec<bool>, used: &mut Vec<bool>| match source {
            Ok(i) => removed[i] = true,
            Err(k) => used[k] = true,
        };
        match p {
            Some(Pattern::Pair(a, s, b)) => {
                let (ra, sa) = uf.find(a.0 as usize);
                let (rb, sb) = uf.find(b.0 as usize);
                if ra == rb || (bound.has(ra) && bound.has(rb)) {
                    continue;
                }
                if (bound.has(ra) && has_der[rb]) || (bound.has(rb) && has_der[ra]) {
                    continue;
                }
                // ra = sa * s * sb * rb
                let rel = sa * s * sb;
                let (child, parent) = if prefer(m, &ctx.port_or_stream, ra, rb) {
                    (rb, ra)
                } else {
                    (ra, rb)
                };
                uf.link(child, parent, rel);
                children.push(child as u32);
                let b_child = bound.take(child);
                if let Some(c) = b_child {
                    // child = c and child = rel * parent -> parent = rel * c
                    let c = if rel > 0.0 { c } else { m.arena.neg(c) };
                    bound.set(parent, c);
                    ever_bound.push(parent);
                }
                has_der[parent] |= has_der[child];
                n_aliases += 1;
                consume(&mut removed, &mut used);
            }
            Some(Pattern::Const(a, c)) => {
                let (ra, sa) = uf.find(a.0 as usize);
                if bound.has(ra) || has_der[ra] {
                    continue;
                }
                let c = if sa > 0.0 { c } else { m.arena.neg(c) };
                bound.set(ra, c);
                ever_bound.push(ra);
                n_constants += 1;
                consume(&mut removed, &mut used);
            }
            None => {}
        }
    }
    // Derivatives of merged states: der(a) = s * der(root), for the non-roots `a` among the
    // original symbols in ascending order (a sweep over all of them would visit exactly these;
    // one made a non-root here is still visited if the sweep had not passed it yet).
    let mut pending = Bits::new(n);
    for &c in &children {
        pending.set(c as usize);
    }
    let mut next = 0;
    while let Some(a) = pending.next_from(next) {
        next = a + 1;
        let (r, s) = uf.find(a);
        if let Some(da) = m.syms[a].der {
            let dr = m.der_sym(SymId(r as u32));
            uf.grow(m.syms.len());
            let (rda, sda) = uf.find(da.0 as usize);
            let (rdr, sdr) = uf.find(dr.0 as usize);
            if rda != rdr {
                uf.link(rda, rdr, sda * s * sdr);
                children.push(rda as u32);
                if rda > a && rda < n {
                    pending.set(rda);
                }
            }
        }
    }
    // Merge attributes into representatives and check fixed starts.
    let total = m.syms.len();
    uf.grow(total);
    // Ascending order without sorting millions of indices: every symbol becomes a non-root at
    // most once, so the children are distinct and a bitset holds them.
    let mut child_set = Bits::new(total);
    for &c in &children {
        child_set.set(c as usize);
    }
    drop(children);
    for a in child_set.ones() {
        let (r, s) = uf.find(a);
        // Symbols of one kind share their attributes: merging a record into itself changes
        // nothing and cannot conflict (same sign), and skipping it saves two pointer chases per
        // alias, the slowest part of this loop in large models.
        if s > 0.0 && Arc::ptr_eq(&m.syms[a].attrs, &m.syms[r].attrs) {
            continue;
        }
        let member = &*m.syms[a].attrs;
        let (member_start, member_fixed, member_nominal, member_state_select) = (
            member.start,
            member.fixed,
            member.nominal,
            member.state_select,
        );
        let rep = &m.syms[r].attrs;
        let mut start = rep.start;
        let mut fixed = rep.fixed;
        if let Some(st) = member_start {
            if member_fixed {
                if rep.fixed {
                    let rs = rep.start.unwrap_or(0.0);
                    if (rs - s * st).abs() > 1e-12 * rs.abs().max(1.0) {
                        let names = vec![m.name_of(SymId(a as u32)), m.name_of(SymId(r as u32))];
                        return Err(CompileError::Initialization {
                            message: format!(
                                "`{}` and `{}` are the same variable{} but have different fixed start values ({} and {})",
                                names[0],
                                names[1],
                                if s < 0.0 { " (with opposite sign)" } else { "" },
                                st,
                                rs
                            ),
                            equations: vec![EqRef { component: String::new(), text: format!("{} = {}{}", names[0], if s < 0.0 { "-" } else { "" }, names[1]), anchor: crate::error::Anchor::None }],
                            variables: names,
                        });
                    }
                } else {
                    start = Some(s * st);
                    fixed = true;
                }
            } else if start.is_none() {
                start = Some(s * st);
            }
        }
        let nominal = match (rep.nominal, member_nominal) {
            (Some(x), Some(y)) => Some(x.max(y)),
            (x, y) => x.or(y),
        };
        let state_select = rep.state_select.max(member_state_select);
        // Attributes are shared between symbols: copy the representative's only when the merge
        // changes them.
        let same = |x: Option<f64>, y: Option<f64>| x.map(f64::to_bits) == y.map(f64::to_bits);
        if !(same(start, rep.start)
            && fixed == rep.fixed
            && same(nominal, rep.nominal)
            && state_select == rep.state_select)
        {
            let rep = Arc::make_mut(&mut m.syms[r].attrs);
            rep.start = start;
            rep.fixed = fixed;
            rep.nominal = nominal;
            rep.state_select = state_select;
        }
    }
    // Replacement expressions: the non-roots and the roots still bound, in ascending order.
    let mut targets = child_set;
    for r in ever_bound {
        if bound.has(r) {
            targets.set(r);
        }
    }
    let mut bindings = Vec::new();
    for a in targets.ones() {
        let (r, s) = uf.find(a);
        let target = match bound.get(r) {
            Some(c) => Some(if s > 0.0 { c } else { m.arena.neg(c) }),
            None if r != a => {
                let e = m.arena.sym(SymId(r as u32));
                Some(if s > 0.0 { e } else { m.arena.neg(e) })
            }
            None => None,
        };
        if let Some(t) = target {
            bindings.push((SymId(a as u32), t));
        }
    }
    Ok(Round {
        bindings,
        removed,
        rejected: (0..connection_aliases.len())
            .filter(|&k| !used[k])
            .collect(),
        n_aliases,
        n_constants,
    })
}

/// Runs one round of alias elimination on `residuals` (adding derivative symbols where merged
/// classes need them); [`FlatModel::connection_aliases`] are not looked at. [`eliminate_all`]
/// runs rounds to the fixed point.
///
/// # Errors
/// When aliased variables carry conflicting fixed start values.
pub fn eliminate(m: &mut FlatModel, residuals: &[ExprId]) -> Result<Aliases, CompileError> {
    let mut ctx = Ctx::new(m);
    let all: Vec<usize> = (0..residuals.len()).collect();
    let r = round(m, &mut ctx, residuals, &all, &[])?;
    let mut replacement = vec![None; m.syms.len()];
    for (s, e) in r.bindings {
        replacement[s.0 as usize] = Some(e);
    }
    Ok(Aliases {
        replacement,
        kept: (0..residuals.len()).filter(|&i| !r.removed[i]).collect(),
        n_aliases: r.n_aliases,
        n_constants: r.n_constants,
    })
}

/// The result of alias elimination to the fixed point.
#[derive(Clone, Debug, Default)]
pub struct Eliminated {
    /// The remaining equations' residuals, over the surviving symbols.
    pub residuals: Vec<ExprId>,
    /// For each remaining residual, the index of its equation in the input.
    pub kept: Vec<usize>,
    /// For each symbol eliminated, its replacement over the surviving symbols and parameters.
    pub replacement: Vec<Option<ExprId>>,
    /// Number of variable-variable aliases removed.
    pub n_aliases: usize,
    /// Number of variables bound to constants.
    pub n_constants: usize,
}

/// Alias elimination to a fixed point (at most `max_rounds` rounds): substituting one round's
/// aliases exposes new ones (`v = p.v - n.v` becomes `v = p.v` once `n.v` is bound to ground).
///
/// The same rounds as repeated [`eliminate`] plus substitution, with the work of a round after
/// the first limited to what the previous one changed: only residuals that substitution
/// rewrote are examined again (one left as it was, and not consumed, cannot match in a later
/// round: a residual rejected by the union-find always contains an eliminated symbol), and no
/// substitution runs after a round that eliminated nothing.
///
/// The connection aliases of `m` ([`FlatModel::connection_aliases`], taken out of it) are
/// examined in the first round after the residuals, where the connection equations they stand
/// for would come; those it rejects (a redundant or conflicting connection) are written out as
/// equations of `m` then, and take part in the later rounds and the structural analysis like
/// any equation.
///
/// # Errors
/// When aliased variables carry conflicting fixed start values.
pub fn eliminate_all(
    m: &mut FlatModel,
    mut residuals: Vec<ExprId>,
    max_rounds: usize,
) -> Result<Eliminated, CompileError> {
    let mut ctx = Ctx::new(m);
    let mut kept: Vec<usize> = (0..residuals.len()).collect();
    let mut examine: Vec<usize> = kept.clone();
    let mut replacement: Vec<Option<ExprId>> = vec![None; m.syms.len()];
    let mut eliminated: Vec<usize> = Vec::new();
    let (mut n_aliases, mut n_constants) = (0, 0);
    let connection_aliases = std::mem::take(&mut m.connection_aliases);
    for round_no in 0..max_rounds {
        let conn: &[ConnectionAlias] = if round_no == 0 {
            &connection_aliases
        } else {
            &[]
        };
        let mut r = round(m, &mut ctx, &residuals, &examine, conn)?;
        // Connection aliases the first round rejected become equations, at the end of the list
        // where the connection equations were (the equations of `m` and `kept` stay aligned).
        for &k in &r.rejected {
            let eq = m.connection_equation(&conn[k]);
            kept.push(m.equations.len());
            residuals.push(eq.residual);
            r.removed.push(false);
            m.equations.push(eq);
        }
        n_aliases += r.n_aliases;
        n_constants += r.n_constants;
        if r.n_aliases + r.n_constants == 0 {
            // Nothing consumed, so nothing bound: substitution would change nothing.
            break;
        }
        replacement.resize(m.syms.len(), None);
        // The earlier replacements, before this round's bindings are written over `replacement`.
        let earlier: Vec<ExprId> = eliminated
            .iter()
            .map(|&i| replacement[i].expect("eliminated symbols have a replacement"))
            .collect();
        let n_earlier = eliminated.len();
        // This round's map is `replacement` restricted to the symbols bound in it (a bit per
        // symbol instead of a second dense table of expressions).
        let mut this_round = Bits::new(m.syms.len());
        for &(s, e) in &r.bindings {
            this_round.set(s.0 as usize);
            if replacement[s.0 as usize].is_none() {
                eliminated.push(s.0 as usize);
            }
            replacement[s.0 as usize] = Some(e);
        }
        let mut lookup = |s: SymId| {
            if this_round.contains(s.0 as usize) {
                replacement[s.0 as usize]
            } else {
                None
            }
        };
        let (mut next_res, mut next_kept) = (Vec::new(), Vec::new());
        for (i, &res) in residuals.iter().enumerate() {
            if !r.removed[i] {
                next_res.push(res);
                next_kept.push(kept[i]);
            }
        }
        let rewritten = m.arena.substitute_many(&next_res, &mut lookup);
        examine.clear();
        for (i, (&old, &new)) in next_res.iter().zip(&rewritten).enumerate() {
            if old != new {
                examine.push(i);
            }
        }
        residuals = rewritten;
        kept = next_kept;
        // Compose: earlier replacements are rewritten in terms of this round's survivors (a
        // symbol bound again in this round keeps its new binding).
        if !earlier.is_empty() {
            let rewritten = m.arena.substitute_many(&earlier, &mut lookup);
            for (&i, e) in eliminated[..n_earlier].iter().zip(rewritten) {
                if !this_round.contains(i) {
                    replacement[i] = Some(e);
                }
            }
        }
    }
    replacement.resize(m.syms.len(), None);
    Ok(Eliminated {
        residuals,
        kept,
        replacement,
        n_aliases,
        n_constants,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use t2t_domain::VarAttrs;

    fn var(m: &mut FlatModel, name: &str) -> ExprId {
        let s = m.add_sym(name, Role::Variable, VarAttrs::new(""));
        m.arena.sym(s)
    }

    #[test]
    fn bound_sets_takes_and_grows() {
        let mut a = t2t_expr::Arena::new();
        let (x, y) = (a.constant(1.0), a.constant(2.0));
        let mut b = Bound::default();
        assert!(!b.has(5) && b.get(5).is_none() && b.take(5).is_none());
        b.set(5, x);
        b.set(300, y);
        b.set(5, y);
        assert_eq!((b.get(5), b.get(300), b.get(6)), (Some(y), Some(y), None));
        assert_eq!(b.take(5), Some(y));
        assert!(!b.has(5) && b.take(5).is_none());
        assert!(b.has(300));
    }

    #[test]
    fn union_find_composes_signs_and_compresses_paths() {
        let mut uf = SignedUnionFind::new(4);
        // 0 = -1 * 1, 1 = -1 * 2, 2 = 1 * 3  ->  0 = 3, 1 = -3
        uf.parent[0] = 1;
        uf.sign[0] = -1;
        uf.parent[1] = 2;
        uf.sign[1] = -1;
        uf.parent[2] = 3;
        uf.sign[2] = 1;
        assert_eq!(uf.find(0), (3, 1.0));
        // Compressed: every node on the path points at the root with its own total sign.
        assert_eq!((uf.parent[0], uf.sign[0]), (3, 1));
        assert_eq!((uf.parent[1], uf.sign[1]), (3, -1));
        assert_eq!(uf.find(1), (3, -1.0));
        assert_eq!(uf.find(3), (3, 1.0));
    }

    #[test]
    fn known_is_free_of_unknowns_time_and_relations() {
        let mut m = FlatModel::default();
        let x = var(&mut m, "x");
        let k = m.add_sym("k", Role::Parameter { value: 2.0 }, VarAttrs::new(""));
        let k = m.arena.sym(k);
        let two = m.arena.constant(2.0);
        let kk = m.arena.mul(k, two);
        let kx = m.arena.add(kk, x);
        let t = m.arena.time();
        let kt = m.arena.mul(kk, t);
        let rel = m.arena.relation(t2t_expr::RelOp::Lt, k, two, true);
        let mut known = Known::default();
        assert!(known.get(&m, kk));
        assert!(!known.get(&m, kx));
        assert!(!known.get(&m, kt));
        assert!(!known.get(&m, rel));
        assert!(known.get(&m, two));
        // Nodes made after the first query are classified too.
        let e = m.arena.sub(kk, two);
        assert!(known.get(&m, e));
    }

    /// The reference: rounds of [`eliminate`] and substitution over all residuals, composing the
    /// replacements every round (what `compile_flat` did before [`eliminate_all`]).
    fn reference(m: &mut FlatModel, residuals: Vec<ExprId>) -> Eliminated {
        let mut residuals = residuals;
        let mut kept: Vec<usize> = (0..residuals.len()).collect();
        let mut replacement: Vec<Option<ExprId>> = vec![None; m.syms.len()];
        let (mut n_aliases, mut n_constants) = (0, 0);
        for _ in 0..8 {
            let a = eliminate(m, &residuals).unwrap();
            n_aliases += a.n_aliases;
            n_constants += a.n_constants;
            replacement.resize(m.syms.len(), None);
            let roots: Vec<ExprId> = a.kept.iter().map(|&k| residuals[k]).collect();
            let mut map = |s: SymId| a.replacement.get(s.0 as usize).copied().flatten();
            residuals = m.arena.substitute_many(&roots, &mut map);
            kept = a.kept.iter().map(|&k| kept[k]).collect();
            for r in replacement.iter_mut().flatten() {
                *r = m.arena.substitute(*r, &mut map);
            }
            for (i, r) in a.replacement.iter().enumerate() {
                if r.is_some() {
                    replacement[i] = *r;
                }
            }
            if a.n_aliases + a.n_constants == 0 {
                break;
            }
        }
        Eliminated {
            residuals,
            kept,
            replacement,
            n_aliases,
            n_constants,
        }
    }

    #[test]
    fn connection_aliases_eliminate_like_the_equations_they_stand_for() {
        use crate::flat::{ConnectionText, PortInfo};
        use t2t_domain::Domain;
        // Ports x.port and y.port (heat: T, Q_flow), the masses' temperatures x.T, y.T, and the
        // connection x.port -- y.port given twice: the second copy is redundant, so it must come
        // back as an equation (which structural analysis then reports).
        let build = |written_out: bool| {
            let mut m = FlatModel::default();
            let [xt, xq, yt, yq, tx, ty] = [
                "x.port.T",
                "x.port.Q_flow",
                "y.port.T",
                "y.port.Q_flow",
                "x.T",
                "y.T",
            ]
            .map(|n| var(&mut m, n));
            let sym = |m: &FlatModel, e: ExprId| m.arena.as_sym(e).unwrap();
            for (path, t, q) in [("x.port", xt, xq), ("y.port", yt, yq)] {
                m.ports.push(PortInfo {
                    path: path.into(),
                    domain: Domain::Heat,
                    medium: None,
                    vars: [sym(&m, t), sym(&m, q)].into_iter().collect(),
                    in_stream: crate::flat::PortVars::filled(None, 0),
                });
            }
            let mut res = vec![m.arena.sub(xt, tx), m.arena.sub(yt, ty)];
            let across = ConnectionAlias {
                a: sym(&m, xt),
                b: Some(sym(&m, yt)),
                negate: false,
                text: ConnectionText::Across {
                    pa: 0,
                    pb: 1,
                    var: 0,
                },
            };
            let flow = ConnectionAlias {
                a: sym(&m, xq),
                b: Some(sym(&m, yq)),
                negate: true,
                text: ConnectionText::Flow {
                    pa: 0,
                    pb: 1,
                    var: 1,
                },
            };
            let aliases = [across, flow, across];
            for e in &res {
                let origin = t2t_domain::EqOrigin {
                    component: "".into(),
                    text: m.show(*e).into(),
                    tag: None,
                };
                m.equations.push(crate::flat::FlatEquation {
                    residual: *e,
                    origin,
                });
            }
            if written_out {
                for c in &aliases {
                    let eq = m.connection_equation(c);
                    res.push(eq.residual);
                    m.equations.push(eq);
                }
            } else {
                m.connection_aliases = aliases.to_vec();
            }
            (m, res)
        };
        let (mut m1, r1) = build(false);
        let (mut m2, r2) = build(true);
        let got = eliminate_all(&mut m1, r1, 8).unwrap();
        let want = eliminate_all(&mut m2, r2, 8).unwrap();
        assert!(m1.connection_aliases.is_empty());
        let texts = |m: &FlatModel, kept: &[usize]| {
            kept.iter()
                .map(|&k| m.equations[k].origin.text.to_string())
                .collect::<Vec<_>>()
        };
        assert_eq!(texts(&m1, &got.kept), texts(&m2, &want.kept));
        assert_eq!(texts(&m1, &got.kept), ["x.port.T = y.port.T"]);
        let show = |m: &FlatModel, e: &[ExprId]| e.iter().map(|&e| m.show(e)).collect::<Vec<_>>();
        assert_eq!(show(&m1, &got.residuals), show(&m2, &want.residuals));
        let repl = |m: &FlatModel, r: &[Option<ExprId>]| {
            r.iter().map(|e| e.map(|e| m.show(e))).collect::<Vec<_>>()
        };
        assert_eq!(repl(&m1, &got.replacement), repl(&m2, &want.replacement));
        assert_eq!(
            (got.n_aliases, got.n_constants),
            (want.n_aliases, want.n_constants)
        );
        assert_eq!(got.n_aliases, 4);
    }

    #[test]
    fn fixed_point_matches_rounds_over_all_residuals() {
        let build = || {
            let mut m = FlatModel::default();
            let [a, b, c, d, v, pv, nv, i1, i2] =
                ["a", "b", "c", "d", "v", "p.v", "n.v", "i1", "i2"].map(|n| var(&mut m, n));
            let one = m.arena.one();
            let mut res = Vec::new();
            // v = p.v - n.v; n.v = 0 exposes v = p.v in the second round.
            let diff = m.arena.sub(pv, nv);
            res.push(m.arena.sub(v, diff));
            res.push(nv);
            // a = -b, b = c, c = 1 + ... chains and a redundant alias d = a, d = -b.
            res.push(m.arena.add(a, b));
            res.push(m.arena.sub(b, c));
            res.push(m.arena.sub(d, a));
            let nb = m.arena.neg(b);
            res.push(m.arena.sub(d, nb));
            // i1 + i2 = 0 and a nonlinear equation over the survivors.
            res.push(m.arena.add(i1, i2));
            let vi = m.arena.mul(v, i1);
            let vic = m.arena.sub(vi, c);
            res.push(m.arena.sub(vic, one));
            let pvc = m.arena.mul(pv, c);
            res.push(m.arena.sub(pvc, i2));
            (m, res)
        };
        let (mut m1, r1) = build();
        let (mut m2, r2) = build();
        let got = eliminate_all(&mut m1, r1, 8).unwrap();
        let want = reference(&mut m2, r2);
        assert_eq!(got.kept, want.kept);
        assert_eq!(got.n_aliases, want.n_aliases);
        assert_eq!(got.n_constants, want.n_constants);
        assert!(got.n_aliases >= 4 && got.n_constants >= 1);
        let show = |m: &FlatModel, e: &[ExprId]| e.iter().map(|&e| m.show(e)).collect::<Vec<_>>();
        assert_eq!(show(&m1, &got.residuals), show(&m2, &want.residuals));
        let repl = |m: &FlatModel, r: &[Option<ExprId>]| {
            r.iter().map(|e| e.map(|e| m.show(e))).collect::<Vec<_>>()
        };
        assert_eq!(repl(&m1, &got.replacement), repl(&m2, &want.replacement));
        assert_eq!(m1.arena.len(), m2.arena.len());
    }
}
