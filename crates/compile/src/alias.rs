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

use t2t_expr::{ExprId, Node, SymId};

use crate::error::{CompileError, EqRef};
use crate::flat::{FlatModel, Role};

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

struct SignedUnionFind {
    parent: Vec<u32>,
    sign: Vec<f64>,
}

impl SignedUnionFind {
    fn new(n: usize) -> Self {
        Self {
            parent: (0..n as u32).collect(),
            sign: vec![1.0; n],
        }
    }
    fn grow(&mut self, n: usize) {
        while self.parent.len() < n {
            self.parent.push(self.parent.len() as u32);
            self.sign.push(1.0);
        }
    }
    /// `(root, s)` with `x = s * root`.
    fn find(&mut self, x: usize) -> (usize, f64) {
        let mut path = Vec::new();
        let mut cur = x;
        let mut s = 1.0;
        while self.parent[cur] as usize != cur {
            path.push(cur);
            s *= self.sign[cur];
            cur = self.parent[cur] as usize;
        }
        let root = cur;
        // Path compression: every node on the path points at the root with its total sign.
        let mut acc = s;
        for &p in &path {
            let own = self.sign[p];
            self.parent[p] = root as u32;
            self.sign[p] = acc;
            acc *= own;
        }
        (root, s)
    }
}

type Score = (
    u8,
    u8,
    u8,
    u8,
    std::cmp::Reverse<usize>,
    std::cmp::Reverse<usize>,
);

fn score(m: &FlatModel, is_port: &[bool], s: usize) -> Score {
    let info = &m.syms[s];
    let is_port_or_stream =
        is_port.get(s).copied().unwrap_or(false) || info.name.starts_with("inStream(");
    (
        u8::from(info.der.is_some()),
        u8::from(info.attrs.fixed),
        info.attrs.state_select as u8,
        u8::from(!is_port_or_stream),
        std::cmp::Reverse(info.name.len()),
        std::cmp::Reverse(s),
    )
}

enum Pattern {
    /// `a = s * b`
    Pair(SymId, f64, SymId),
    /// `a = c`
    Const(SymId, ExprId),
}

fn is_unknown(m: &FlatModel, s: SymId) -> bool {
    matches!(m.syms[s.0 as usize].role, Role::Variable)
}

fn known_expr(m: &FlatModel, e: ExprId) -> bool {
    m.arena
        .reachable(&[e])
        .into_iter()
        .all(|n| match m.arena.node(n) {
            Node::Sym(s) => matches!(m.syms[s.0 as usize].role, Role::Parameter { .. }),
            Node::Time | Node::Rel { .. } => false,
            _ => true,
        })
}

fn pattern(m: &mut FlatModel, r: ExprId) -> Option<Pattern> {
    use t2t_expr::Binary;
    let sym_of = |m: &FlatModel, e: ExprId| m.arena.as_sym(e).filter(|&s| is_unknown(m, s));
    match m.arena.node(r) {
        Node::Sym(s) if is_unknown(m, s) => {
            let z = m.arena.zero();
            Some(Pattern::Const(s, z))
        }
        Node::Binary(op @ (Binary::Sub | Binary::Add), a, b) => {
            let sign = if op == Binary::Sub { 1.0 } else { -1.0 };
            match (sym_of(m, a), sym_of(m, b)) {
                (Some(x), Some(y)) if x != y => Some(Pattern::Pair(x, sign, y)),
                (Some(x), None) if known_expr(m, b) => {
                    // x - b = 0 -> x = b ; x + b = 0 -> x = -b
                    let c = if sign > 0.0 { b } else { m.arena.neg(b) };
                    Some(Pattern::Const(x, c))
                }
                (None, Some(y)) if known_expr(m, a) => {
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

/// Runs alias elimination on `m` (adding derivative symbols where merged classes need them).
///
/// # Errors
/// When aliased variables carry conflicting fixed start values.
pub fn eliminate(m: &mut FlatModel, residuals: &[ExprId]) -> Result<Aliases, CompileError> {
    let n = m.syms.len();
    let mut is_port = vec![false; n];
    for p in &m.ports {
        for v in &p.vars {
            is_port[v.0 as usize] = true;
        }
    }
    let mut uf = SignedUnionFind::new(n);
    let mut bound: Vec<Option<ExprId>> = vec![None; n];
    let mut has_der: Vec<bool> = m.syms.iter().map(|s| s.der.is_some()).collect();
    let mut kept = Vec::new();
    let mut n_aliases = 0;
    let mut n_constants = 0;
    for (i, &r) in residuals.iter().enumerate() {
        match pattern(m, r) {
            Some(Pattern::Pair(a, s, b)) => {
                let (ra, sa) = uf.find(a.0 as usize);
                let (rb, sb) = uf.find(b.0 as usize);
                if ra == rb || (bound[ra].is_some() && bound[rb].is_some()) {
                    kept.push(i);
                    continue;
                }
                if (bound[ra].is_some() && has_der[rb]) || (bound[rb].is_some() && has_der[ra]) {
                    kept.push(i);
                    continue;
                }
                // ra = sa * s * sb * rb
                let rel = sa * s * sb;
                let (child, parent) = if score(m, &is_port, ra) > score(m, &is_port, rb) {
                    (rb, ra)
                } else {
                    (ra, rb)
                };
                uf.parent[child] = parent as u32;
                uf.sign[child] = rel;
                let b_child = bound[child].take();
                if let Some(c) = b_child {
                    // child = c and child = rel * parent -> parent = rel * c
                    bound[parent] = Some(if rel > 0.0 { c } else { m.arena.neg(c) });
                }
                has_der[parent] |= has_der[child];
                n_aliases += 1;
            }
            Some(Pattern::Const(a, c)) => {
                let (ra, sa) = uf.find(a.0 as usize);
                if bound[ra].is_some() || has_der[ra] {
                    kept.push(i);
                    continue;
                }
                bound[ra] = Some(if sa > 0.0 { c } else { m.arena.neg(c) });
                n_constants += 1;
            }
            None => kept.push(i),
        }
    }
    // Derivatives of merged states: der(a) = s * der(root).
    for a in 0..n {
        let (r, s) = uf.find(a);
        if r == a {
            continue;
        }
        if let Some(da) = m.syms[a].der {
            let dr = m.der_sym(SymId(r as u32));
            uf.grow(m.syms.len());
            bound.resize(m.syms.len(), None);
            let (rda, sda) = uf.find(da.0 as usize);
            let (rdr, sdr) = uf.find(dr.0 as usize);
            if rda != rdr {
                uf.parent[rda] = rdr as u32;
                uf.sign[rda] = sda * s * sdr;
            }
        }
    }
    // Merge attributes into representatives and check fixed starts.
    let total = m.syms.len();
    uf.grow(total);
    bound.resize(total, None);
    for a in 0..total {
        let (r, s) = uf.find(a);
        if r == a {
            continue;
        }
        let member = m.syms[a].attrs.clone();
        let rep = &mut m.syms[r].attrs;
        if let Some(st) = member.start {
            if member.fixed {
                if rep.fixed {
                    let rs = rep.start.unwrap_or(0.0);
                    if (rs - s * st).abs() > 1e-12 * rs.abs().max(1.0) {
                        let names = vec![m.syms[a].name.clone(), m.syms[r].name.clone()];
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
                    rep.start = Some(s * st);
                    rep.fixed = true;
                }
            } else if rep.start.is_none() {
                rep.start = Some(s * st);
            }
        }
        rep.nominal = match (rep.nominal, member.nominal) {
            (Some(x), Some(y)) => Some(x.max(y)),
            (x, y) => x.or(y),
        };
        if member.state_select > rep.state_select {
            rep.state_select = member.state_select;
        }
    }
    // Replacement expressions.
    let mut replacement: Vec<Option<ExprId>> = Vec::with_capacity(total);
    for a in 0..total {
        let (r, s) = uf.find(a);
        let target = match bound[r] {
            Some(c) => Some(if s > 0.0 { c } else { m.arena.neg(c) }),
            None if r != a => {
                let e = m.arena.sym(SymId(r as u32));
                Some(if s > 0.0 { e } else { m.arena.neg(e) })
            }
            None => None,
        };
        replacement.push(target);
    }
    Ok(Aliases {
        replacement,
        kept,
        n_aliases,
        n_constants,
    })
}
