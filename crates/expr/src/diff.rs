//! Symbolic differentiation: partial derivatives with respect to a symbol and total time
//! derivatives, both by one forward sweep over the DAG in topological (id) order.

use rustc_hash::FxHashMap;

use crate::arena::{Arena, Binary, ExprId, Node, RelOp, SymId, Unary};

/// Error of symbolic differentiation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DiffError {
    /// An external function does not supply a partial derivative it needs.
    #[error("external function `{func}` has no derivative with respect to argument {arg}")]
    NoPartial {
        /// Function name.
        func: String,
        /// Argument index.
        arg: usize,
    },
}

/// The derivative of node `n` computed so far; nodes left out (they do not depend on the
/// differentiation variable) have derivative zero.
fn get(d: &FxHashMap<ExprId, ExprId>, n: ExprId, zero: ExprId) -> ExprId {
    d.get(&n).copied().unwrap_or(zero)
}

impl Arena {
    /// The partial derivative `∂e/∂wrt` (every other symbol and time held constant).
    ///
    /// Relations and `sign` are piecewise constant; `abs`, `min` and `max` differentiate to their
    /// active branch (non-event selection, so a Jacobian never freezes a stale branch).
    ///
    /// # Errors
    /// When an external function on the way lacks a partial (see [`DiffError`]).
    pub fn diff(&mut self, e: ExprId, wrt: SymId) -> Result<ExprId, DiffError> {
        let zero = self.zero();
        let one = self.one();
        self.derivative(e, &mut |s| if s == wrt { one } else { zero }, zero)
    }

    /// The partials `∂e/∂w` for every `w` in `wrt`: the same expressions (and the same arena
    /// contents) as `wrt.iter().map(|&w| self.diff(e, w))`, from one traversal of `e`, each partial
    /// visiting only the nodes that depend on its symbol (the others differentiate to zero).
    ///
    /// # Errors
    /// As [`Arena::diff`], at the first symbol (in `wrt` order) whose partial fails.
    pub fn gradient(&mut self, e: ExprId, wrt: &[SymId]) -> Result<Vec<ExprId>, DiffError> {
        let order = self.reachable(&[e]);
        let zero = self.zero();
        let one = self.one();
        let mut out = Vec::with_capacity(wrt.len());
        let mut deps = vec![0u64; order.len()];
        for chunk in wrt.chunks(64) {
            // Bit j of deps[i]: node order[i] depends on chunk[j]. Children precede parents in
            // `order` (ascending ids), and `order` is sorted, so a child's index is a binary search.
            for i in 0..order.len() {
                let mut m = 0u64;
                match self.node(order[i]) {
                    Node::Sym(s) => {
                        for (j, &w) in chunk.iter().enumerate() {
                            if w == s {
                                m |= 1 << j;
                            }
                        }
                    }
                    node => {
                        for c in node.children(self) {
                            if let Ok(k) = order.binary_search(&c) {
                                m |= deps[k];
                            }
                        }
                    }
                }
                deps[i] = m;
            }
            for (j, &w) in chunk.iter().enumerate() {
                let bit = 1u64 << j;
                let mut d: FxHashMap<ExprId, ExprId> = FxHashMap::default();
                let mut seed = |s: SymId| if s == w { one } else { zero };
                for (i, &n) in order.iter().enumerate() {
                    if deps[i] & bit != 0 {
                        let dn = self.derivative_of_node(n, &d, &mut seed, zero, zero)?;
                        d.insert(n, dn);
                    }
                }
                out.push(get(&d, e, zero));
            }
        }
        Ok(out)
    }

    /// The total time derivative `de/dt`, where `der(s)` returns the expression for the time
    /// derivative of symbol `s` (a derivative symbol for a state, zero for a parameter).
    ///
    /// # Errors
    /// When an external function on the way lacks a partial (see [`DiffError`]).
    pub fn time_derivative(
        &mut self,
        e: ExprId,
        der: &mut dyn FnMut(SymId) -> ExprId,
    ) -> Result<ExprId, DiffError> {
        let one = self.one();
        self.derivative(e, der, one)
    }

    /// Forward-mode symbolic derivative: `seed(s)` is the derivative of symbol `s`, `dtime` that
    /// of time. Both [`Arena::diff`] and [`Arena::time_derivative`] are this with different seeds.
    ///
    /// # Errors
    /// When an external function on the way lacks a partial (see [`DiffError`]).
    pub fn derivative(
        &mut self,
        e: ExprId,
        seed: &mut dyn FnMut(SymId) -> ExprId,
        dtime: ExprId,
    ) -> Result<ExprId, DiffError> {
        let order = self.reachable(&[e]);
        let zero = self.zero();
        let mut d: FxHashMap<ExprId, ExprId> = FxHashMap::default();
        d.reserve(order.len());
        for n in order {
            let dn = self.derivative_of_node(n, &d, seed, dtime, zero)?;
            d.insert(n, dn);
        }
        Ok(d[&e])
    }

    fn derivative_of_node(
        &mut self,
        n: ExprId,
        d: &FxHashMap<ExprId, ExprId>,
        seed: &mut dyn FnMut(SymId) -> ExprId,
        dtime: ExprId,
        zero: ExprId,
    ) -> Result<ExprId, DiffError> {
        let node = self.node(n);
        Ok(match node {
            Node::Const(_) => zero,
            Node::Sym(s) => seed(s),
            Node::Time => dtime,
            Node::Rel { .. } => zero,
            Node::Unary(op, a) => {
                let da = get(d, a, zero);
                if da == zero {
                    return Ok(zero);
                }
                let f1 = match op {
                    Unary::Neg => return Ok(self.neg(da)),
                    Unary::Exp => n,
                    Unary::Log => {
                        return Ok(self.div(da, a));
                    }
                    Unary::Sqrt => {
                        // d sqrt(a) = da / (2 sqrt(a))
                        let two_s = self.scale(2.0, n);
                        return Ok(self.div(da, two_s));
                    }
                    Unary::Sin => self.unary(Unary::Cos, a),
                    Unary::Cos => {
                        let s = self.unary(Unary::Sin, a);
                        self.neg(s)
                    }
                    Unary::Tan => {
                        // 1 + tan^2
                        let t2 = self.mul(n, n);
                        let one = self.one();
                        self.add(one, t2)
                    }
                    Unary::Atan => {
                        let a2 = self.mul(a, a);
                        let one = self.one();
                        let den = self.add(one, a2);
                        return Ok(self.div(da, den));
                    }
                    Unary::Tanh => {
                        let t2 = self.mul(n, n);
                        let one = self.one();
                        self.sub(one, t2)
                    }
                    Unary::Abs => self.unary(Unary::Sign, a),
                    Unary::Sign | Unary::Not => return Ok(zero),
                };
                self.mul(f1, da)
            }
            Node::Binary(op, a, b) => {
                let (da, db) = (get(d, a, zero), get(d, b, zero));
                if da == zero && db == zero {
                    return Ok(zero);
                }
                match op {
                    Binary::Add => self.add(da, db),
                    Binary::Sub => self.sub(da, db),
                    Binary::Mul => {
                        let t1 = self.mul(da, b);
                        let t2 = self.mul(a, db);
                        self.add(t1, t2)
                    }
                    Binary::Div => {
                        // (da - (a/b) db) / b  ==  da/b - n*db/b
                        let t = self.mul(n, db);
                        let num = self.sub(da, t);
                        self.div(num, b)
                    }
                    Binary::Pow => self.pow_derivative(n, a, b, da, db),
                    Binary::Atan2 => {
                        // d atan2(y, x) = (x dy - y dx) / (x^2 + y^2)
                        let t1 = self.mul(b, da);
                        let t2 = self.mul(a, db);
                        let num = self.sub(t1, t2);
                        let a2 = self.mul(a, a);
                        let b2 = self.mul(b, b);
                        let den = self.add(a2, b2);
                        self.div(num, den)
                    }
                    Binary::Min | Binary::Max => {
                        let rel = if op == Binary::Min {
                            RelOp::Lt
                        } else {
                            RelOp::Gt
                        };
                        let c = self.relation(rel, a, b, false);
                        self.if_then_else(c, da, db)
                    }
                    Binary::And | Binary::Or => zero,
                }
            }
            Node::If(c, a, b) => {
                let (da, db) = (get(d, a, zero), get(d, b, zero));
                self.if_then_else(c, da, db)
            }
            Node::Call { func, .. } => {
                let args: Vec<ExprId> = self.call_args(n).to_vec();
                let f = self.func(func).clone();
                let mut terms = Vec::new();
                for (i, &arg) in args.iter().enumerate() {
                    let darg = get(d, arg, zero);
                    if darg == zero {
                        continue;
                    }
                    match f.partial(i) {
                        None => {}
                        Some(p) => {
                            let pe = self.call(p, &args).map_err(|_| DiffError::NoPartial {
                                func: f.name().to_string(),
                                arg: i,
                            })?;
                            terms.push(self.mul(pe, darg));
                        }
                    }
                }
                self.sum(terms)
            }
        })
    }

    fn pow_derivative(
        &mut self,
        n: ExprId,
        a: ExprId,
        b: ExprId,
        da: ExprId,
        db: ExprId,
    ) -> ExprId {
        let zero = self.zero();
        let mut total = zero;
        if da != zero {
            // b * a^(b-1) * da
            let t = if let Some(c) = self.as_const(b) {
                let cm1 = self.constant(c - 1.0);
                let p = self.pow(a, cm1);
                self.scale(c, p)
            } else {
                let one = self.one();
                let bm1 = self.sub(b, one);
                let p = self.pow(a, bm1);
                self.mul(b, p)
            };
            total = self.mul(t, da);
        }
        if db != zero {
            // a^b * log(a) * db
            let l = self.unary(Unary::Log, a);
            let t = self.mul(n, l);
            let t = self.mul(t, db);
            total = self.add(total, t);
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fd(ar: &Arena, e: ExprId, at: &[f64], i: usize) -> f64 {
        let h = 1e-6;
        let mut up = at.to_vec();
        up[i] += h;
        let mut dn = at.to_vec();
        dn[i] -= h;
        let fu = ar.eval(e, &mut |s| up[s.0 as usize], 0.0);
        let fdn = ar.eval(e, &mut |s| dn[s.0 as usize], 0.0);
        (fu - fdn) / (2.0 * h)
    }

    /// `gradient` gives the same expression ids, and leaves the same arena, as `diff` per symbol.
    #[test]
    fn gradient_is_diff_per_symbol() {
        let build = |ar: &mut Arena| {
            let x = ar.sym(SymId(0));
            let y = ar.sym(SymId(1));
            let z = ar.sym(SymId(2));
            let xy = ar.mul(x, y);
            let s = ar.unary(Unary::Sin, xy);
            let m = ar.binary(Binary::Max, s, z);
            let c = ar.relation(RelOp::Gt, x, z, false);
            let i = ar.if_then_else(c, m, y);
            let p = ar.pow(i, x);
            ar.add(p, z)
        };
        let wrt = [SymId(2), SymId(0), SymId(3), SymId(1)];
        let mut a1 = Arena::new();
        let e1 = build(&mut a1);
        let per: Vec<ExprId> = wrt.iter().map(|&w| a1.diff(e1, w).unwrap()).collect();
        let mut a2 = Arena::new();
        let e2 = build(&mut a2);
        let grad = a2.gradient(e2, &wrt).unwrap();
        assert_eq!(per, grad);
        assert_eq!(a1.len(), a2.len());
        // More than 64 symbols (several chunks).
        let mut a3 = Arena::new();
        let terms: Vec<ExprId> = (0..70)
            .map(|k| {
                let v = a3.sym(SymId(k));
                a3.mul(v, v)
            })
            .collect();
        let e3 = a3.sum(terms);
        let wrt3: Vec<SymId> = (0..70).map(SymId).collect();
        let g3 = a3.gradient(e3, &wrt3).unwrap();
        let d3: Vec<ExprId> = wrt3.iter().map(|&w| a3.diff(e3, w).unwrap()).collect();
        assert_eq!(g3, d3);
    }

    #[test]
    fn partials_match_finite_differences() {
        let mut ar = Arena::new();
        let x = ar.sym(SymId(0));
        let y = ar.sym(SymId(1));
        let exprs = {
            let mut v = Vec::new();
            let xy = ar.mul(x, y);
            v.push(ar.unary(Unary::Sin, xy));
            let q = ar.div(x, y);
            v.push(ar.unary(Unary::Exp, q));
            v.push(ar.pow(x, y));
            v.push(ar.binary(Binary::Atan2, y, x));
            let t = ar.unary(Unary::Tanh, x);
            let l = ar.unary(Unary::Log, y);
            v.push(ar.mul(t, l));
            let s = ar.unary(Unary::Sqrt, xy);
            v.push(ar.unary(Unary::Tan, s));
            let delta = ar.constant(0.1);
            v.push(ar.reg_root(x, delta));
            v.push(ar.reg_square(y, delta));
            v.push(ar.binary(Binary::Max, x, y));
            v.push(ar.unary(Unary::Atan, xy));
            let c = ar.unary(Unary::Cos, x);
            v.push(ar.unary(Unary::Abs, c));
            v
        };
        let at = [0.7, 1.3];
        for e in exprs {
            for (i, s) in [SymId(0), SymId(1)].into_iter().enumerate() {
                let de = ar.diff(e, s).unwrap();
                let exact = ar.eval(de, &mut |s| at[s.0 as usize], 0.0);
                let approx = fd(&ar, e, &at, i);
                assert!(
                    (exact - approx).abs() <= 1e-6 * exact.abs().max(1.0),
                    "d/d{i}: exact {exact} fd {approx}"
                );
            }
        }
    }

    #[test]
    fn time_derivative_uses_der_map_and_time() {
        let mut ar = Arena::new();
        let x = ar.sym(SymId(0));
        let t = ar.time();
        let xt = ar.mul(x, t);
        // d/dt (x t) = der(x) t + x
        let dx = ar.sym(SymId(10));
        let de = ar
            .time_derivative(xt, &mut |s| if s == SymId(0) { dx } else { unreachable!() })
            .unwrap();
        let v = ar.eval(de, &mut |s| if s == SymId(0) { 2.0 } else { 3.0 }, 5.0);
        assert_eq!(v, 3.0 * 5.0 + 2.0);
    }
}
