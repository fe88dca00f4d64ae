//! Symbolic differentiation: partial derivatives with respect to a symbol and total time
//! derivatives, both by one forward sweep over the DAG in topological (id) order.

use crate::arena::{Arena, Binary, ExprId, Node, RelOp, SymId, Unary};
use crate::scratch::Scratch;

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
    /// [`Arena::partials`] gives equal values with far less work for many symbols.
    ///
    /// # Errors
    /// As [`Arena::diff`], at the first symbol (in `wrt` order) whose partial fails.
    pub fn gradient(&mut self, e: ExprId, wrt: &[SymId]) -> Result<Vec<ExprId>, DiffError> {
        let mut sc = self.scratch.take_mut();
        let r = self.gradient_with(e, wrt, &mut sc);
        self.scratch.give_mut(sc);
        r
    }

    fn gradient_with(
        &mut self,
        e: ExprId,
        wrt: &[SymId],
        sc: &mut Scratch,
    ) -> Result<Vec<ExprId>, DiffError> {
        let mut order = Vec::new();
        self.collect(&[e], sc, &mut order);
        sc.number(&order);
        let zero = self.zero();
        let one = self.one();
        let mut out = Vec::with_capacity(wrt.len());
        let mut deps = vec![0u64; order.len()];
        let mut d = vec![zero; order.len()];
        for chunk in wrt.chunks(64) {
            // Bit j of deps[i]: node order[i] depends on chunk[j]. Children precede parents.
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
                            m |= deps[sc.pos_of(c)];
                        }
                    }
                }
                deps[i] = m;
            }
            for (j, &w) in chunk.iter().enumerate() {
                let bit = 1u64 << j;
                let mut seed = |s: SymId| if s == w { one } else { zero };
                for (i, &n) in order.iter().enumerate() {
                    if deps[i] & bit != 0 {
                        // Nodes without the bit differentiate to zero; their slot is stale.
                        let get = |x: ExprId| {
                            let k = sc.pos_of(x);
                            if deps[k] & bit != 0 {
                                d[k]
                            } else {
                                zero
                            }
                        };
                        let dn = self.derivative_of_node(n, &get, &mut seed, zero, zero)?;
                        d[i] = dn;
                    }
                }
                let last = order.len() - 1;
                out.push(if deps[last] & bit != 0 { d[last] } else { zero });
            }
        }
        Ok(out)
    }

    /// The partials `∂e/∂w` for every `w` in `wrt`, by reverse mode: one backward sweep over `e`
    /// propagates adjoints `∂e/∂n` from the root to the symbols, creating about two nodes per
    /// edge of `e` that lies on a path to a symbol of `wrt`, instead of one forward pass per
    /// symbol ([`Arena::gradient`]). The results equal the forward partials in value (they are
    /// exact symbolic derivatives, organized differently, so the expressions and their rounding
    /// may differ); a partial that is identically zero by structure is the constant 0 in both.
    ///
    /// Calls, branches and relations follow the same rules as [`Arena::diff`]: relations,
    /// `sign`, `not`, `and`, `or` pass no adjoint; `if` and `min`/`max` pass it to the selected
    /// branch through a non-event selection; a call argument whose function has no partial gets
    /// none.
    ///
    /// # Errors
    /// When a call's partial function cannot be applied (see [`DiffError`]).
    pub fn partials(&mut self, e: ExprId, wrt: &[SymId]) -> Result<Vec<ExprId>, DiffError> {
        let mut sc = self.scratch.take_mut();
        let r = self.partials_with(e, wrt, &mut sc);
        self.scratch.give_mut(sc);
        r
    }

    fn partials_with(
        &mut self,
        e: ExprId,
        wrt: &[SymId],
        sc: &mut Scratch,
    ) -> Result<Vec<ExprId>, DiffError> {
        let zero = self.zero();
        let one = self.one();
        if wrt.is_empty() {
            return Ok(Vec::new());
        }
        let mut order = Vec::new();
        self.collect(&[e], sc, &mut order);
        sc.number(&order);
        // dep[i]: order[i] depends on a symbol of `wrt`; adjoints flow only into such nodes, so
        // subexpressions of parameters and other unknowns cost nothing.
        let mut wanted: Vec<SymId> = wrt.to_vec();
        wanted.sort_unstable();
        let mut dep = vec![false; order.len()];
        for i in 0..order.len() {
            dep[i] = match self.node(order[i]) {
                Node::Const(_) | Node::Time => false,
                Node::Sym(s) => wanted.binary_search(&s).is_ok(),
                Node::Unary(_, a) => dep[sc.pos_of(a)],
                Node::Binary(_, a, b) | Node::Rel { a, b, .. } => {
                    dep[sc.pos_of(a)] || dep[sc.pos_of(b)]
                }
                Node::If(c, a, b) => dep[sc.pos_of(c)] || dep[sc.pos_of(a)] || dep[sc.pos_of(b)],
                Node::Call { start, len, .. } => self.args[start as usize..(start + len) as usize]
                    .iter()
                    .any(|&x| dep[sc.pos_of(x)]),
            };
        }
        let last = order.len() - 1;
        let mut adj = vec![zero; order.len()];
        adj[last] = one;
        let mut contrib: Vec<(ExprId, ExprId)> = Vec::new();
        let mut args: Vec<ExprId> = Vec::new();
        for i in (0..order.len()).rev() {
            let a = adj[i];
            if !dep[i] || a == zero {
                continue;
            }
            contrib.clear();
            self.backprop(order[i], a, &|c| dep[sc.pos_of(c)], &mut contrib, &mut args)?;
            for &(c, v) in &contrib {
                let k = sc.pos_of(c);
                adj[k] = self.add(adj[k], v);
            }
        }
        Ok(wrt
            .iter()
            .map(|&w| match self.find_sym(w) {
                Some(s) if sc.is_marked(s) => adj[sc.pos_of(s)],
                _ => zero,
            })
            .collect())
    }

    /// One step of reverse mode: for node `n` with adjoint `a` (`∂root/∂n`), pushes on `out` the
    /// contribution `a * ∂n/∂c` for every child `c` with `dep(c)` through which derivatives flow
    /// (not into relations, conditions or piecewise-constant operations; a call argument whose
    /// function has no partial gets none), in the rules of [`Arena::diff`]. A child used twice gets
    /// two contributions.
    fn backprop(
        &mut self,
        n: ExprId,
        a: ExprId,
        dep: &dyn Fn(ExprId) -> bool,
        out: &mut Vec<(ExprId, ExprId)>,
        args: &mut Vec<ExprId>,
    ) -> Result<(), DiffError> {
        let zero = self.zero();
        let one = self.one();
        macro_rules! push {
            ($child:expr, $contrib:expr) => {{
                let c = $child;
                if dep(c) {
                    let v = $contrib;
                    out.push((c, v));
                }
            }};
        }
        match self.node(n) {
            Node::Const(_) | Node::Sym(_) | Node::Time | Node::Rel { .. } => {}
            Node::Unary(op, x) => {
                if !dep(x) {
                    return Ok(());
                }
                let c = match op {
                    Unary::Neg => self.neg(a),
                    Unary::Exp => self.mul(a, n),
                    Unary::Log => self.div(a, x),
                    Unary::Sqrt => {
                        let two_s = self.scale(2.0, n);
                        self.div(a, two_s)
                    }
                    Unary::Sin => {
                        let f1 = self.unary(Unary::Cos, x);
                        self.mul(f1, a)
                    }
                    Unary::Cos => {
                        let s = self.unary(Unary::Sin, x);
                        let f1 = self.neg(s);
                        self.mul(f1, a)
                    }
                    Unary::Tan => {
                        let t2 = self.mul(n, n);
                        let f1 = self.add(one, t2);
                        self.mul(f1, a)
                    }
                    Unary::Atan => {
                        let x2 = self.mul(x, x);
                        let den = self.add(one, x2);
                        self.div(a, den)
                    }
                    Unary::Tanh => {
                        let t2 = self.mul(n, n);
                        let f1 = self.sub(one, t2);
                        self.mul(f1, a)
                    }
                    Unary::Abs => {
                        let f1 = self.unary(Unary::Sign, x);
                        self.mul(f1, a)
                    }
                    Unary::Sign | Unary::Not => return Ok(()),
                };
                push!(x, c);
            }
            Node::Binary(op, x, y) => match op {
                Binary::Add => {
                    push!(x, a);
                    push!(y, a);
                }
                Binary::Sub => {
                    push!(x, a);
                    push!(y, self.neg(a));
                }
                Binary::Mul => {
                    push!(x, self.mul(a, y));
                    push!(y, self.mul(x, a));
                }
                Binary::Div => {
                    // n = x / y: dn/dx = 1/y, dn/dy = -n/y.
                    push!(x, self.div(a, y));
                    push!(y, {
                        let t = self.mul(n, a);
                        let q = self.div(t, y);
                        self.neg(q)
                    });
                }
                Binary::Pow => {
                    push!(x, {
                        let t = if let Some(c) = self.as_const(y) {
                            let cm1 = self.constant(c - 1.0);
                            let p = self.pow(x, cm1);
                            self.scale(c, p)
                        } else {
                            let bm1 = self.sub(y, one);
                            let p = self.pow(x, bm1);
                            self.mul(y, p)
                        };
                        self.mul(t, a)
                    });
                    push!(y, {
                        let l = self.unary(Unary::Log, x);
                        let t = self.mul(n, l);
                        self.mul(t, a)
                    });
                }
                Binary::Atan2 => {
                    // n = atan2(x, y): dn/dx = y / (x^2 + y^2), dn/dy = -x / (x^2 + y^2).
                    let x2 = self.mul(x, x);
                    let y2 = self.mul(y, y);
                    let den = self.add(x2, y2);
                    let q = self.div(a, den);
                    push!(x, self.mul(y, q));
                    push!(y, {
                        let t = self.mul(x, q);
                        self.neg(t)
                    });
                }
                Binary::Min | Binary::Max => {
                    let rel = if op == Binary::Min {
                        RelOp::Lt
                    } else {
                        RelOp::Gt
                    };
                    let c = self.relation(rel, x, y, false);
                    push!(x, self.if_then_else(c, a, zero));
                    push!(y, self.if_then_else(c, zero, a));
                }
                Binary::And | Binary::Or => {}
            },
            Node::If(c, x, y) => {
                push!(x, self.if_then_else(c, a, zero));
                push!(y, self.if_then_else(c, zero, a));
            }
            Node::Call { func, start, len } => {
                args.clear();
                args.extend_from_slice(&self.args[start as usize..(start + len) as usize]);
                let f = self.func(func).clone();
                for (k, &arg) in args.iter().enumerate() {
                    if !dep(arg) {
                        continue;
                    }
                    let Some(p) = f.partial(k) else { continue };
                    let pe = self.call(p, args).map_err(|_| DiffError::NoPartial {
                        func: f.name().to_string(),
                        arg: k,
                    })?;
                    push!(arg, self.mul(pe, a));
                }
            }
        }
        Ok(())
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

    /// The first half of [`Arena::time_derivative`] for a caller that makes the symbols'
    /// derivatives itself between the halves (a component builder asks the compiler, which owns
    /// the arena): the nodes of `e` in the order the derivative visits them (ascending ids, `e`
    /// last) into `order`, and the symbols among them, ascending, into `syms` (both cleared
    /// first). One traversal serves both, where [`Arena::symbols`] and then
    /// [`Arena::time_derivative`] take two.
    pub fn time_derivative_order(&self, e: ExprId, order: &mut Vec<ExprId>, syms: &mut Vec<SymId>) {
        order.clear();
        syms.clear();
        let mut sc = self.scratch.take();
        self.collect(&[e], &mut sc, order);
        self.scratch.give(sc);
        for &n in order.iter() {
            if let Node::Sym(s) = self.node(n) {
                syms.push(s);
            }
        }
        syms.sort_unstable();
    }

    /// The second half of [`Arena::time_derivative`]: the time derivative of the last node of
    /// `order` (as [`Arena::time_derivative_order`] left it, with no node built in between that
    /// it reaches), where `ders[k]` is the time derivative of `syms[k]` and every other symbol's
    /// is zero. Builds the same nodes, in the same order, as [`Arena::time_derivative`] of that
    /// node with the same symbol derivatives.
    ///
    /// # Errors
    /// When an external function on the way lacks a partial (see [`DiffError`]).
    pub fn time_derivative_along(
        &mut self,
        order: &[ExprId],
        syms: &[SymId],
        ders: &[ExprId],
    ) -> Result<ExprId, DiffError> {
        let one = self.one();
        let zero = self.zero();
        let (spare, mut d) = take_buffers();
        d.reserve(order.len());
        let mut seed = |s: SymId| match syms.binary_search(&s) {
            Ok(k) => ders.get(k).copied().unwrap_or(zero),
            Err(_) => zero,
        };
        let mut result = Ok(zero);
        for &n in order {
            // `order` is ascending: a child's position is found by bisection, without the
            // per-node position map of a general traversal.
            let get = |x: ExprId| order.binary_search(&x).map_or(zero, |k| d[k]);
            match self.derivative_of_node(n, &get, &mut seed, one, zero) {
                Ok(dn) => d.push(dn),
                Err(err) => {
                    result = Err(err);
                    break;
                }
            }
        }
        if result.is_ok() {
            if let Some(&r) = d.last() {
                result = Ok(r);
            }
        }
        give_buffers(spare, d);
        result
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
        let mut sc = self.scratch.take_mut();
        let r = self.derivative_with(e, seed, dtime, &mut sc);
        self.scratch.give_mut(sc);
        r
    }

    fn derivative_with(
        &mut self,
        e: ExprId,
        seed: &mut dyn FnMut(SymId) -> ExprId,
        dtime: ExprId,
        sc: &mut Scratch,
    ) -> Result<ExprId, DiffError> {
        let (mut order, mut d) = take_buffers();
        self.collect(&[e], sc, &mut order);
        sc.number(&order);
        let zero = self.zero();
        d.reserve(order.len());
        let mut result = Ok(zero);
        for &n in &order {
            let get = |x: ExprId| d[sc.pos_of(x)];
            match self.derivative_of_node(n, &get, seed, dtime, zero) {
                Ok(dn) => d.push(dn),
                Err(err) => {
                    result = Err(err);
                    break;
                }
            }
        }
        if result.is_ok() {
            result = Ok(*d.last().expect("a root is reachable from itself"));
        }
        give_buffers(order, d);
        result
    }

    /// The derivative of node `n`, given the derivatives `d(child)` of its children.
    fn derivative_of_node(
        &mut self,
        n: ExprId,
        d: &dyn Fn(ExprId) -> ExprId,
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
                let da = d(a);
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
                let (da, db) = (d(a), d(b));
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
                let (da, db) = (d(a), d(b));
                self.if_then_else(c, da, db)
            }
            Node::Call { func, .. } => {
                let args: Vec<ExprId> = self.call_args(n).to_vec();
                let f = self.func(func).clone();
                let mut terms = Vec::new();
                for (i, &arg) in args.iter().enumerate() {
                    let darg = d(arg);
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

thread_local! {
    /// Node-order and derivative buffers of [`Arena::derivative`], reused across calls: a model's
    /// instantiation takes a time derivative for every `der()` of a compound expression (hundreds
    /// of thousands), and two growing vectors per call were a large part of each. A pool, not a
    /// single pair, so a derivative taken inside another (an external function's partial) gets
    /// buffers of its own.
    static DERIVATIVE_BUFFERS: std::cell::RefCell<Vec<(Vec<ExprId>, Vec<ExprId>)>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

fn take_buffers() -> (Vec<ExprId>, Vec<ExprId>) {
    DERIVATIVE_BUFFERS
        .with(|pool| pool.borrow_mut().pop())
        .unwrap_or_default()
}

fn give_buffers(mut order: Vec<ExprId>, mut d: Vec<ExprId>) {
    // Buffers of a huge derivative are dropped rather than kept for the life of the thread.
    const KEEP: usize = 1 << 16;
    if order.capacity() > KEEP || d.capacity() > KEEP {
        return;
    }
    order.clear();
    d.clear();
    DERIVATIVE_BUFFERS.with(|pool| pool.borrow_mut().push((order, d)));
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

    /// A tiny deterministic generator for test points (no extra dependency).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Expressions over x0..x3 using every node kind: all unary and binary operations, relations
    /// (event and live), if, min/max, pow with constant and symbolic exponents, calls (with a zero
    /// partial too), shared subexpressions and a symbol that only reaches the root through
    /// piecewise-constant nodes.
    /// The split time derivative (order, then the symbols' derivatives made by the caller, then
    /// the sweep) builds the same nodes in the same order as `time_derivative`.
    #[test]
    fn split_time_derivative_builds_what_time_derivative_builds() {
        let (mut a1, mut a2) = (Arena::new(), Arena::new());
        let (r1, r2) = (every_kind(&mut a1), every_kind(&mut a2));
        assert_eq!(r1, r2);
        // Symbol derivatives as a sink makes them: new symbol nodes, parameters (9) zero.
        let der_of = |ar: &mut Arena, s: SymId| {
            if s == SymId(9) {
                ar.zero()
            } else {
                ar.sym(SymId(100 + s.0))
            }
        };
        for &e in &r1 {
            let mut syms = Vec::new();
            a1.symbols(e, &mut syms);
            let ders: Vec<ExprId> = syms.iter().map(|&s| der_of(&mut a1, s)).collect();
            let zero = a1.zero();
            let want = a1.time_derivative(e, &mut |s| match syms.binary_search(&s) {
                Ok(k) => ders[k],
                Err(_) => zero,
            });
            let (mut order, mut syms2) = (Vec::new(), Vec::new());
            a2.time_derivative_order(e, &mut order, &mut syms2);
            assert_eq!(order, a2.reachable(&[e]));
            assert_eq!(syms, syms2);
            let ders2: Vec<ExprId> = syms2.iter().map(|&s| der_of(&mut a2, s)).collect();
            a2.zero();
            let got = a2.time_derivative_along(&order, &syms2, &ders2);
            assert_eq!(want, got);
            assert_eq!(a1.len(), a2.len());
        }
        for k in 0..a1.len() {
            let e = ExprId(k as u32);
            assert_eq!(a1.node(e), a2.node(e));
        }
    }

    fn every_kind(ar: &mut Arena) -> Vec<ExprId> {
        use std::sync::Arc;
        let x: Vec<ExprId> = (0..4).map(|k| ar.sym(SymId(k))).collect();
        let p = ar.sym(SymId(9));
        let cube2 = crate::FnExternal::new(
            "f_x",
            2,
            |a| 3.0 * a[0] * a[0] * a[1],
            vec![
                Some(Arc::new(crate::FnExternal::new(
                    "f_xx",
                    2,
                    |a| 6.0 * a[0] * a[1],
                    vec![None, None],
                )) as _),
                Some(Arc::new(crate::FnExternal::new(
                    "f_xy",
                    2,
                    |a| 3.0 * a[0] * a[0],
                    vec![None, None],
                )) as _),
            ],
        );
        let dfy = crate::FnExternal::new(
            "f_y",
            2,
            |a| a[0].powi(3),
            vec![
                Some(Arc::new(crate::FnExternal::new(
                    "f_xy",
                    2,
                    |a| 3.0 * a[0] * a[0],
                    vec![None, None],
                )) as _),
                None,
            ],
        );
        let f = Arc::new(crate::FnExternal::new(
            "f",
            2,
            |a| a[0].powi(3) * a[1],
            vec![Some(Arc::new(cube2) as _), Some(Arc::new(dfy) as _)],
        ));
        // g(a, b) = a + 7 (no partial in b: constant in it).
        let g = Arc::new(crate::FnExternal::new(
            "g",
            2,
            |a| a[0] + 7.0,
            vec![
                Some(Arc::new(crate::FnExternal::new("one", 2, |_| 1.0, vec![None, None])) as _),
                None,
            ],
        ));
        let mut v = Vec::new();
        let x01 = ar.mul(x[0], x[1]);
        let sh = ar.add(x01, p);
        for op in [
            Unary::Neg,
            Unary::Exp,
            Unary::Log,
            Unary::Sqrt,
            Unary::Sin,
            Unary::Cos,
            Unary::Tan,
            Unary::Atan,
            Unary::Tanh,
            Unary::Abs,
            Unary::Sign,
            Unary::Not,
        ] {
            let u = ar.unary(op, sh);
            v.push(ar.mul(u, x[2]));
        }
        for op in [
            Binary::Add,
            Binary::Sub,
            Binary::Mul,
            Binary::Div,
            Binary::Pow,
            Binary::Atan2,
            Binary::Min,
            Binary::Max,
            Binary::And,
            Binary::Or,
        ] {
            let a = ar.binary(op, sh, x[2]);
            let b = ar.binary(op, x[3], a);
            v.push(ar.add(b, x[0]));
        }
        let c2 = ar.constant(2.5);
        let pw = ar.pow(sh, c2);
        v.push(ar.mul(pw, x[3]));
        let ev = ar.relation(RelOp::Gt, x[0], x[1], true);
        let live = ar.relation(RelOp::Le, x[2], x[3], false);
        let i1 = ar.if_then_else(ev, sh, x[2]);
        let i2 = ar.if_then_else(live, i1, x[3]);
        v.push(ar.mul(i2, sh));
        let fc = ar.call(f.clone(), &[sh, x[2]]).unwrap();
        let fc2 = ar.call(f, &[x[3], fc]).unwrap();
        v.push(ar.sub(fc2, sh));
        let gc = ar.call(g, &[x[1], x[2]]).unwrap();
        v.push(ar.mul(gc, x[0]));
        // x3 only through a relation: structurally zero partial.
        let rel = ar.relation(RelOp::Lt, x[3], p, false);
        let sel = ar.if_then_else(rel, x01, x[2]);
        v.push(sel);
        // A deep chain sharing nodes (many adjoint contributions into one node).
        let mut acc = sh;
        for k in 0..20 {
            let t = ar.mul(acc, x[k % 4]);
            let s = ar.unary(Unary::Sin, t);
            acc = ar.add(acc, s);
        }
        v.push(acc);
        v
    }

    #[test]
    fn reverse_partials_equal_forward_partials() {
        let mut ar = Arena::new();
        let exprs = every_kind(&mut ar);
        let wrt = [SymId(3), SymId(0), SymId(2), SymId(1), SymId(5)];
        let mut rng = Lcg(42);
        for &e in &exprs {
            let fwd: Vec<ExprId> = wrt.iter().map(|&w| ar.diff(e, w).unwrap()).collect();
            let rev = ar.partials(e, &wrt).unwrap();
            assert_eq!(rev.len(), wrt.len());
            for (k, (&f, &r)) in fwd.iter().zip(&rev).enumerate() {
                // The same structural zeros (codegen drops constant-zero entries).
                assert_eq!(
                    ar.as_const(f) == Some(0.0),
                    ar.as_const(r) == Some(0.0),
                    "structural zero of partial {k} of {}",
                    ar.display(e, &|s| format!("x{}", s.0))
                );
                for _ in 0..20 {
                    let at: Vec<f64> = (0..10).map(|_| 0.2 + 1.5 * rng.next()).collect();
                    let fv = ar.eval(f, &mut |s| at[s.0 as usize], 0.3);
                    let rv = ar.eval(r, &mut |s| at[s.0 as usize], 0.3);
                    assert!(
                        (fv - rv).abs() <= 1e-12 * fv.abs().max(1.0)
                            || (fv.is_nan() && rv.is_nan()),
                        "partial {k} of {}: forward {fv} reverse {rv}",
                        ar.display(e, &|s| format!("x{}", s.0))
                    );
                }
            }
        }
    }

    #[test]
    fn reverse_partials_edge_cases() {
        let mut ar = Arena::new();
        let x = ar.sym(SymId(0));
        let c = ar.constant(3.0);
        // No symbols asked; a constant root; the root itself a symbol; a symbol absent from e and
        // one absent from the arena.
        assert!(ar.partials(x, &[]).unwrap().is_empty());
        let zero = ar.zero();
        let one = ar.one();
        assert_eq!(ar.partials(c, &[SymId(0)]).unwrap(), vec![zero]);
        assert_eq!(
            ar.partials(x, &[SymId(0), SymId(7)]).unwrap(),
            vec![one, zero]
        );
        let y = ar.sym(SymId(1));
        assert_eq!(ar.partials(y, &[SymId(0)]).unwrap(), vec![zero]);
        // x * x accumulates two contributions into x.
        let xx = ar.mul(x, x);
        let d = ar.partials(xx, &[SymId(0)]).unwrap()[0];
        assert_eq!(ar.eval(d, &mut |_| 1.5, 0.0), 3.0);
    }

    #[test]
    fn gradient_and_derivative_match_finite_differences_on_every_kind() {
        let mut ar = Arena::new();
        let exprs = every_kind(&mut ar);
        let at = [0.7, 1.3, 0.9, 1.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.4];
        for &e in &exprs {
            let g = ar
                .gradient(e, &[SymId(0), SymId(1), SymId(2), SymId(3)])
                .unwrap();
            for (i, &de) in g.iter().enumerate() {
                let exact = ar.eval(de, &mut |s| at[s.0 as usize], 0.0);
                let approx = fd(&ar, e, &at, i);
                assert!(
                    (exact - approx).abs() <= 1e-5 * exact.abs().max(1.0),
                    "d/d{i} of {}: exact {exact} fd {approx}",
                    ar.display(e, &|s| format!("x{}", s.0))
                );
            }
        }
    }
}
