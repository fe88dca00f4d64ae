//! Causalization: the sorted index-1 DAE is reduced to the states and the tear variables.
//!
//! Blocks are visited in BLT order. A 1x1 block whose equation is linear in its unknown with a
//! coefficient free of unknowns is solved symbolically, `v = -F(v = 0) / (dF/dv)`, and `v` is
//! substituted away everywhere after it. A larger algebraic block is torn (t2t-structure's
//! heuristic on the same solvability flags): its assigned variables are solved in sequence, and
//! only the tear variables and residual equations remain. Blocks that contain a state derivative,
//! variables with a fixed start value (kept so that initialization can check them) and
//! unsolvable entries are kept as they are.
//!
//! The solver then sees only states plus the unknowns that really need iteration; every
//! eliminated variable is reconstructed for output from its expression, exactly.

use t2t_expr::{Binary, ExprId, Node, SymId};
use t2t_structure as st;

use crate::analyze::{symbols_into, Access, Dae};
use crate::flat::FlatModel;

/// What [`reduce`] eliminated: variable and its expression over the remaining unknowns, in
/// evaluation order.
#[derive(Clone, Debug, Default)]
pub struct Eliminated {
    /// `(variable, expression)` pairs.
    pub solved: Vec<(SymId, ExprId)>,
}

/// Solved expressions by symbol: a dense table (the solved symbols are most of the columns).
struct SymMap {
    expr: Vec<Option<ExprId>>,
    len: usize,
}

impl SymMap {
    fn new(n_syms: usize) -> Self {
        Self {
            expr: vec![None; n_syms],
            len: 0,
        }
    }
    fn is_empty(&self) -> bool {
        self.len == 0
    }
    fn get(&self, s: SymId) -> Option<ExprId> {
        self.expr.get(s.0 as usize).copied().flatten()
    }
    fn contains(&self, s: SymId) -> bool {
        self.get(s).is_some()
    }
    fn insert(&mut self, s: SymId, e: ExprId) {
        let i = s.0 as usize;
        if self.expr.len() <= i {
            self.expr.resize(i + 1, None);
        }
        if self.expr[i].replace(e).is_none() {
            self.len += 1;
        }
    }
}

/// Buffers for the symbol queries of [`solve_linear`] and tearing, reused across equations.
#[derive(Default)]
struct Bufs {
    used: Vec<SymId>,
    stack: Vec<ExprId>,
}

impl Bufs {
    /// The distinct symbols of `e`, ascending (valid until the next call).
    fn symbols(&mut self, m: &FlatModel, e: ExprId) -> &[SymId] {
        self.used.clear();
        symbols_into(&m.arena, e, &mut self.used, &mut self.stack);
        &self.used
    }
}

/// Solves `residual = 0` for `s` if it is linear in `s` with a coefficient free of `unknown`
/// symbols; returns the expression.
fn solve_linear(
    m: &mut FlatModel,
    bufs: &mut Bufs,
    residual: ExprId,
    s: SymId,
    unknown: &dyn Fn(SymId) -> bool,
) -> Option<ExprId> {
    // `s - e` or `e - s` with `e` free of `s` (most solved equations: `m_flow = f(...)`,
    // `h = cp*T`): the solution is `e`, which is what the general formula below simplifies to,
    // without differentiating the residual and substituting into it.
    if let Node::Binary(Binary::Sub, a, b) = m.arena.node(residual) {
        let e = match (m.arena.as_sym(a), m.arena.as_sym(b)) {
            (Some(x), _) if x == s => Some(b),
            (_, Some(y)) if y == s => Some(a),
            _ => None,
        };
        if let Some(e) = e {
            if !bufs.symbols(m, e).contains(&s) {
                return Some(e);
            }
        }
    }
    let d = m.arena.diff(residual, s).ok()?;
    if m.arena.as_const(d) == Some(0.0) {
        return None;
    }
    // A constant coefficient (the common case) has no symbols to check.
    if m.arena.as_const(d).is_none() && bufs.symbols(m, d).iter().any(|&u| unknown(u)) {
        return None;
    }
    let zero = m.arena.zero();
    let rest = m.arena.substitute(residual, |x| (x == s).then_some(zero));
    let neg = m.arena.neg(rest);
    Some(m.arena.div(neg, d))
}

/// Reduces `dae` (see the module documentation). Returns the reduced DAE and the eliminations.
pub fn reduce(m: &mut FlatModel, dae: &Dae) -> (Dae, Eliminated) {
    reduce_impl(m, dae, None)
}

/// [`reduce`] given the incidence of `dae`'s rows over its columns (as
/// [`crate::analyze::analyze_with_incidence`] returns it): a row none of whose columns has been
/// solved yet is left as it is instead of being run through substitution. Same result.
pub fn reduce_with_incidence(
    m: &mut FlatModel,
    dae: &Dae,
    incidence: &st::Incidence,
) -> (Dae, Eliminated) {
    reduce_impl(m, dae, Some(incidence))
}

fn reduce_impl(m: &mut FlatModel, dae: &Dae, inc1: Option<&st::Incidence>) -> (Dae, Eliminated) {
    let n = dae.columns.len();
    let mut residual: Vec<ExprId> = dae.equations.iter().map(|e| e.residual).collect();
    let mut keep_row = vec![true; dae.equations.len()];
    let mut keep_col = vec![true; n];
    // Solved expressions and the unknowns, dense by symbol index.
    let mut map = SymMap::new(m.syms.len());
    let mut bufs = Bufs::default();
    let mut solved = Vec::new();
    let mut unknown_sym = vec![false; m.syms.len()];
    for s in dae.access.keys() {
        unknown_sym[s.0 as usize] = true;
    }
    let is_unknown_sym = |u: SymId| unknown_sym.get(u.0 as usize).copied().unwrap_or(false);
    let eliminable =
        |c: usize, m: &FlatModel| !dae.differential[c] && !m.sym(dae.columns[c]).attrs.fixed;

    let substitute = |m: &mut FlatModel, e: ExprId, map: &SymMap| {
        if map.is_empty() {
            e
        } else {
            m.arena.substitute(e, |s| map.get(s))
        }
    };

    for (rows, cols) in dae.blocks.iter() {
        let has_state = cols.iter().any(|&c| dae.differential[c as usize]);
        if has_state {
            continue;
        }
        for &r in rows {
            // Substitution can only change a row that reads a solved column (solved
            // expressions replace column symbols only).
            let touched =
                inc1.is_none_or(|inc| inc.vars(st::EqId(r)).iter().any(|c| !keep_col[c.idx()]));
            if touched {
                residual[r as usize] = substitute(m, residual[r as usize], &map);
            }
        }
        if rows.len() == 1 {
            let (r, c) = (rows[0] as usize, cols[0] as usize);
            if !eliminable(c, m) {
                continue;
            }
            let s = dae.columns[c];
            let is_unknown = |u: SymId| is_unknown_sym(u) && !map.contains(u);
            if let Some(e) = solve_linear(m, &mut bufs, residual[r], s, &is_unknown) {
                map.insert(s, e);
                solved.push((s, e));
                keep_row[r] = false;
                keep_col[c] = false;
            }
            continue;
        }
        // Tear the algebraic block.
        let syms: Vec<SymId> = cols.iter().map(|&c| dae.columns[c as usize]).collect();
        let mut lists = Vec::with_capacity(rows.len());
        for &r in rows {
            let res = residual[r as usize];
            let used = bufs.symbols(m, res).to_vec();
            let mut l = Vec::new();
            for (j, &sym) in syms.iter().enumerate() {
                if !used.contains(&sym) {
                    continue;
                }
                let solvable = eliminable(cols[j] as usize, m)
                    && m.arena.diff(res, sym).is_ok_and(|d| {
                        m.arena.as_const(d) != Some(0.0)
                            && !bufs
                                .symbols(m, d)
                                .iter()
                                .any(|&u| is_unknown_sym(u) && !map.contains(u))
                    });
                l.push((st::VarId(j as u32), solvable));
            }
            lists.push(l);
        }
        let Ok(inc) = st::Incidence::from_flagged_lists(cols.len(), &lists) else {
            continue;
        };
        let eqs: Vec<st::EqId> = (0..rows.len() as u32).map(st::EqId).collect();
        let vars: Vec<st::VarId> = (0..cols.len() as u32).map(st::VarId).collect();
        let Ok(t) = st::tear(&inc, &eqs, &vars) else {
            continue;
        };
        for (e, v) in t.assignments {
            let (r, c) = (rows[e.idx()] as usize, cols[v.idx()] as usize);
            let s = dae.columns[c];
            let res = substitute(m, residual[r], &map);
            let is_unknown = |u: SymId| is_unknown_sym(u) && !map.contains(u) && u != s;
            if let Some(expr) = solve_linear(m, &mut bufs, res, s, &|u| is_unknown(u)) {
                map.insert(s, expr);
                solved.push((s, expr));
                keep_row[r] = false;
                keep_col[c] = false;
            }
        }
    }
    // Final residuals over the remaining unknowns.
    let roots: Vec<ExprId> = (0..residual.len())
        .filter(|&r| keep_row[r])
        .map(|r| residual[r])
        .collect();
    let new_res = if map.is_empty() {
        roots
    } else {
        m.arena.substitute_many(&roots, &mut |s| map.get(s))
    };
    let mut equations = Vec::with_capacity(new_res.len());
    let mut k = 0;
    for (r, eq) in dae.equations.iter().enumerate() {
        if keep_row[r] {
            let mut e = eq.clone();
            e.residual = new_res[k];
            k += 1;
            equations.push(e);
        }
    }
    let mut new_col = vec![u32::MAX; n];
    let mut columns = Vec::new();
    let mut differential = Vec::new();
    for c in 0..n {
        if keep_col[c] {
            new_col[c] = columns.len() as u32;
            columns.push(dae.columns[c]);
            differential.push(dae.differential[c]);
        }
    }
    let mut access = crate::analyze::AccessTable::with_symbols(m.syms.len());
    for (s, a) in dae.access.iter() {
        let mapped = match a {
            Access::Y(c) if keep_col[c as usize] => Some(Access::Y(new_col[c as usize])),
            Access::Yp(c) if keep_col[c as usize] => Some(Access::Yp(new_col[c as usize])),
            _ => None,
        };
        if let Some(a) = mapped {
            access.insert(s, a);
        }
    }
    let reduced = Dae {
        equations,
        columns,
        differential,
        access,
        block_sizes: Vec::new(),
        blocks: crate::analyze::DaeBlocks::default(),
        differentiated: dae.differentiated.clone(),
        dummies: dae.dummies.clone(),
    };
    (reduced, Eliminated { solved })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sym_map_counts_distinct_symbols_and_grows() {
        let mut a = t2t_expr::Arena::new();
        let (x, y) = (a.constant(1.0), a.constant(2.0));
        let mut m = SymMap::new(2);
        assert!(m.is_empty());
        m.insert(SymId(1), x);
        m.insert(SymId(1), y);
        m.insert(SymId(9), x);
        assert_eq!(m.len, 2);
        assert_eq!(m.get(SymId(1)), Some(y));
        assert_eq!(m.get(SymId(9)), Some(x));
        assert!(!m.contains(SymId(0)));
        assert!(!m.contains(SymId(50)));
    }
}
