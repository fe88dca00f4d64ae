//! The hash-consed expression DAG.
//!
//! Every node is interned: building the same operation on the same children twice returns the same
//! [`ExprId`], so common subexpressions are shared for free and equality of ids is structural
//! equality. Children are always created before their parents, so **a child's id is always smaller
//! than its parent's**; sorting a set of nodes by id is a topological order. Every traversal in
//! this crate relies on that and none recurses, so arbitrarily deep expressions cannot overflow the
//! stack.
//!
//! Constructors fold constants and apply identities that are exact in IEEE arithmetic for finite
//! values (`x + 0`, `x * 1`, `x * 0`, `x - x`, `--x`, ...), and order the operands of commutative
//! operations canonically.

use std::fmt;
use std::sync::Arc;

use rustc_hash::FxHashMap;

use crate::external::ExternalFunction;

/// Identifies a node of an [`Arena`].
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct ExprId(pub(crate) u32);

impl ExprId {
    /// The dense index of this node (ids are assigned 0, 1, 2, ... in creation order).
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A symbol: a named input of expressions (an unknown, a derivative, a parameter...). What a
/// symbol means is up to the caller; the arena only stores the number.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct SymId(pub u32);

/// Identifies an external function registered in an [`Arena`].
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct FuncId(pub(crate) u32);

/// One-argument operations.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Unary {
    /// `-x`
    Neg,
    /// `exp(x)`
    Exp,
    /// natural logarithm `log(x)`
    Log,
    /// `sqrt(x)`
    Sqrt,
    /// `sin(x)`
    Sin,
    /// `cos(x)`
    Cos,
    /// `tan(x)`
    Tan,
    /// `atan(x)`
    Atan,
    /// `tanh(x)`
    Tanh,
    /// `abs(x)` (continuous, no event)
    Abs,
    /// `sign(x)`: -1, 0 or 1 (piecewise constant, derivative zero)
    Sign,
    /// logical negation of a condition (1 -> 0, 0 -> 1)
    Not,
}

/// Two-argument operations.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Binary {
    /// `a + b`
    Add,
    /// `a - b`
    Sub,
    /// `a * b`
    Mul,
    /// `a / b`
    Div,
    /// `a ^ b`
    Pow,
    /// `atan2(a, b)` (a = y, b = x)
    Atan2,
    /// `min(a, b)` (continuous, no event)
    Min,
    /// `max(a, b)` (continuous, no event)
    Max,
    /// logical and of two conditions
    And,
    /// logical or of two conditions
    Or,
}

/// Relational operators. A relation evaluates to 1.0 (true) or 0.0 (false).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum RelOp {
    /// `a < b`
    Lt,
    /// `a <= b`
    Le,
    /// `a > b`
    Gt,
    /// `a >= b`
    Ge,
}

impl RelOp {
    /// Evaluates the relation.
    pub fn holds(self, a: f64, b: f64) -> bool {
        match self {
            RelOp::Lt => a < b,
            RelOp::Le => a <= b,
            RelOp::Gt => a > b,
            RelOp::Ge => a >= b,
        }
    }
}

/// A node of the DAG.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Node {
    /// A constant, stored as its bit pattern so nodes can be hashed.
    Const(u64),
    /// A symbol.
    Sym(SymId),
    /// Simulation time.
    Time,
    /// A one-argument operation.
    Unary(Unary, ExprId),
    /// A two-argument operation.
    Binary(Binary, ExprId, ExprId),
    /// A relation. With `event: true` its value is frozen between events and its zero crossing
    /// (`a - b`) is an event indicator; with `event: false` it is evaluated live (used inside the
    /// derivatives of `min`/`max`, and for `noEvent`).
    Rel {
        /// The operator.
        op: RelOp,
        /// Left operand.
        a: ExprId,
        /// Right operand.
        b: ExprId,
        /// Whether the relation generates events.
        event: bool,
    },
    /// `if cond then a else b` (both branches are evaluated; the condition selects).
    If(ExprId, ExprId, ExprId),
    /// A call of an external function; the arguments are `args[start..start + len]` of the arena's
    /// argument pool.
    Call {
        /// The function.
        func: FuncId,
        /// Start of the arguments in the argument pool.
        start: u32,
        /// Number of arguments.
        len: u32,
    },
}

impl Node {
    /// The children of this node, in order.
    pub fn children<'a>(&'a self, arena: &'a Arena) -> impl Iterator<Item = ExprId> + 'a {
        let (fixed, pool): ([Option<ExprId>; 3], &[ExprId]) = match *self {
            Node::Const(_) | Node::Sym(_) | Node::Time => ([None; 3], &[]),
            Node::Unary(_, a) => ([Some(a), None, None], &[]),
            Node::Binary(_, a, b) | Node::Rel { a, b, .. } => ([Some(a), Some(b), None], &[]),
            Node::If(c, a, b) => ([Some(c), Some(a), Some(b)], &[]),
            Node::Call { start, len, .. } => (
                [None; 3],
                &arena.args[start as usize..(start + len) as usize],
            ),
        };
        fixed.into_iter().flatten().chain(pool.iter().copied())
    }
}

/// The expression store. See the module documentation.
#[derive(Default, Clone)]
pub struct Arena {
    nodes: Vec<Node>,
    interned: FxHashMap<Node, ExprId>,
    args: Vec<ExprId>,
    call_keys: FxHashMap<(FuncId, Vec<ExprId>), ExprId>,
    funcs: Vec<Arc<dyn ExternalFunction>>,
    func_by_name: FxHashMap<String, FuncId>,
}

impl fmt::Debug for Arena {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Arena")
            .field("nodes", &self.nodes.len())
            .field("funcs", &self.funcs.len())
            .finish()
    }
}

impl Arena {
    /// An empty arena.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the arena holds no nodes.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node behind an id.
    pub fn node(&self, e: ExprId) -> Node {
        self.nodes[e.index()]
    }

    /// The arguments of a [`Node::Call`] node (empty for other nodes).
    pub fn call_args(&self, e: ExprId) -> &[ExprId] {
        match self.node(e) {
            Node::Call { start, len, .. } => &self.args[start as usize..(start + len) as usize],
            _ => &[],
        }
    }

    /// The external function behind an id.
    pub fn func(&self, f: FuncId) -> &Arc<dyn ExternalFunction> {
        &self.funcs[f.0 as usize]
    }

    /// The constant value of `e`, if it is a constant node.
    pub fn as_const(&self, e: ExprId) -> Option<f64> {
        match self.node(e) {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    /// The symbol of `e`, if it is a symbol node.
    pub fn as_sym(&self, e: ExprId) -> Option<SymId> {
        match self.node(e) {
            Node::Sym(s) => Some(s),
            _ => None,
        }
    }

    fn intern(&mut self, node: Node) -> ExprId {
        if let Some(&id) = self.interned.get(&node) {
            return id;
        }
        let id = ExprId(u32::try_from(self.nodes.len()).expect("more than 2^32 expression nodes"));
        self.nodes.push(node);
        self.interned.insert(node, id);
        id
    }

    /// A constant. `-0.0` is normalized to `0.0` so that both intern to one node.
    pub fn constant(&mut self, value: f64) -> ExprId {
        let value = if value == 0.0 { 0.0 } else { value };
        self.intern(Node::Const(value.to_bits()))
    }

    /// The constant 0.
    pub fn zero(&mut self) -> ExprId {
        self.constant(0.0)
    }

    /// The constant 1.
    pub fn one(&mut self) -> ExprId {
        self.constant(1.0)
    }

    /// A symbol node.
    pub fn sym(&mut self, s: SymId) -> ExprId {
        self.intern(Node::Sym(s))
    }

    /// Simulation time.
    pub fn time(&mut self) -> ExprId {
        self.intern(Node::Time)
    }

    /// Registers an external function (once per distinct name; a second registration under the
    /// same name returns the first id, since names identify functions).
    pub fn register(&mut self, func: Arc<dyn ExternalFunction>) -> FuncId {
        if let Some(&id) = self.func_by_name.get(func.name()) {
            return id;
        }
        let id = FuncId(self.funcs.len() as u32);
        self.func_by_name.insert(func.name().to_string(), id);
        self.funcs.push(func);
        id
    }

    /// A call of an external function. Calls with constant arguments are folded.
    ///
    /// # Errors
    /// When the number of arguments differs from the function's arity.
    pub fn call(
        &mut self,
        func: Arc<dyn ExternalFunction>,
        args: &[ExprId],
    ) -> Result<ExprId, String> {
        if args.len() != func.arity() {
            return Err(format!(
                "function `{}` takes {} argument(s), got {}",
                func.name(),
                func.arity(),
                args.len()
            ));
        }
        let fid = self.register(func);
        Ok(self.call_id(fid, args))
    }

    fn call_id(&mut self, fid: FuncId, args: &[ExprId]) -> ExprId {
        let consts: Option<Vec<f64>> = args.iter().map(|&a| self.as_const(a)).collect();
        if let Some(values) = consts {
            let v = self.funcs[fid.0 as usize].eval(&values);
            return self.constant(v);
        }
        let key = (fid, args.to_vec());
        if let Some(&id) = self.call_keys.get(&key) {
            return id;
        }
        let start = self.args.len() as u32;
        self.args.extend_from_slice(args);
        let id = self.intern(Node::Call {
            func: fid,
            start,
            len: args.len() as u32,
        });
        self.call_keys.insert(key, id);
        id
    }

    /// A one-argument operation, folded where possible.
    pub fn unary(&mut self, op: Unary, a: ExprId) -> ExprId {
        if let Some(x) = self.as_const(a) {
            return self.constant(eval_unary(op, x));
        }
        match (op, self.node(a)) {
            (Unary::Neg, Node::Unary(Unary::Neg, inner)) => return inner,
            (Unary::Not, Node::Unary(Unary::Not, inner)) => return inner,
            (Unary::Abs, Node::Unary(Unary::Abs, _)) => return a,
            _ => {}
        }
        self.intern(Node::Unary(op, a))
    }

    /// A two-argument operation, folded where possible.
    pub fn binary(&mut self, op: Binary, a: ExprId, b: ExprId) -> ExprId {
        let ca = self.as_const(a);
        let cb = self.as_const(b);
        if let (Some(x), Some(y)) = (ca, cb) {
            return self.constant(eval_binary(op, x, y));
        }
        match op {
            Binary::Add => {
                if ca == Some(0.0) {
                    return b;
                }
                if cb == Some(0.0) {
                    return a;
                }
                if let Node::Unary(Unary::Neg, nb) = self.node(b) {
                    return self.binary(Binary::Sub, a, nb);
                }
            }
            Binary::Sub => {
                if cb == Some(0.0) {
                    return a;
                }
                if ca == Some(0.0) {
                    return self.unary(Unary::Neg, b);
                }
                if a == b {
                    return self.zero();
                }
                if let Node::Unary(Unary::Neg, nb) = self.node(b) {
                    return self.binary(Binary::Add, a, nb);
                }
            }
            Binary::Mul => {
                if ca == Some(0.0) || cb == Some(0.0) {
                    return self.zero();
                }
                if ca == Some(1.0) {
                    return b;
                }
                if cb == Some(1.0) {
                    return a;
                }
                if ca == Some(-1.0) {
                    return self.unary(Unary::Neg, b);
                }
                if cb == Some(-1.0) {
                    return self.unary(Unary::Neg, a);
                }
            }
            Binary::Div => {
                if cb == Some(1.0) {
                    return a;
                }
                if ca == Some(0.0) {
                    return self.zero();
                }
                if cb == Some(-1.0) {
                    return self.unary(Unary::Neg, a);
                }
            }
            Binary::Pow => {
                if cb == Some(1.0) {
                    return a;
                }
                if cb == Some(0.0) {
                    return self.one();
                }
            }
            Binary::Min | Binary::Max if a == b => return a,
            _ => {}
        }
        let (a, b) = if is_commutative(op) && b < a {
            (b, a)
        } else {
            (a, b)
        };
        self.intern(Node::Binary(op, a, b))
    }

    /// A relation; see [`Node::Rel`].
    pub fn relation(&mut self, op: RelOp, a: ExprId, b: ExprId, event: bool) -> ExprId {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return self.constant(f64::from(u8::from(op.holds(x, y))));
        }
        self.intern(Node::Rel { op, a, b, event })
    }

    /// `if cond then a else b`, folded when the condition is constant or both branches agree.
    pub fn if_then_else(&mut self, cond: ExprId, a: ExprId, b: ExprId) -> ExprId {
        if a == b {
            return a;
        }
        if let Some(c) = self.as_const(cond) {
            return if c != 0.0 { a } else { b };
        }
        self.intern(Node::If(cond, a, b))
    }

    /// `a + b`
    pub fn add(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(Binary::Add, a, b)
    }
    /// `a - b`
    pub fn sub(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(Binary::Sub, a, b)
    }
    /// `a * b`
    pub fn mul(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(Binary::Mul, a, b)
    }
    /// `a / b`
    pub fn div(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(Binary::Div, a, b)
    }
    /// `a ^ b`
    pub fn pow(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(Binary::Pow, a, b)
    }
    /// `-a`
    pub fn neg(&mut self, a: ExprId) -> ExprId {
        self.unary(Unary::Neg, a)
    }
    /// `c * a` for a constant `c`.
    pub fn scale(&mut self, c: f64, a: ExprId) -> ExprId {
        let c = self.constant(c);
        self.mul(c, a)
    }
    /// The sum of `terms` (0 for none).
    pub fn sum(&mut self, terms: impl IntoIterator<Item = ExprId>) -> ExprId {
        let mut acc: Option<ExprId> = None;
        for t in terms {
            acc = Some(match acc {
                None => t,
                Some(s) => self.add(s, t),
            });
        }
        acc.unwrap_or_else(|| self.zero())
    }

    /// Modelica's `regRoot(x, delta)`: `x / (x^2 + delta^2)^(1/4)`, a sign-preserving square root
    /// that is smooth (infinitely differentiable) at zero with finite slope `1/sqrt(delta)`. For
    /// `|x| >> delta` it tends to `sign(x) sqrt(|x|)`. Used for flow laws `m ~ sqrt(dp)`.
    pub fn reg_root(&mut self, x: ExprId, delta: ExprId) -> ExprId {
        let x2 = self.mul(x, x);
        let d2 = self.mul(delta, delta);
        let s = self.add(x2, d2);
        let q = self.constant(0.25);
        let root4 = self.pow(s, q);
        self.div(x, root4)
    }

    /// Modelica's `regSquare`-style smooth signed square: `x * sqrt(x^2 + delta^2)`, which tends
    /// to `x |x|` for `|x| >> delta` and has slope `delta` at zero. Used for `dp ~ m |m|`.
    pub fn reg_square(&mut self, x: ExprId, delta: ExprId) -> ExprId {
        let x2 = self.mul(x, x);
        let d2 = self.mul(delta, delta);
        let s = self.add(x2, d2);
        let r = self.unary(Unary::Sqrt, s);
        self.mul(x, r)
    }

    /// A smooth positive part `(x + sqrt(x^2 + eps^2)) / 2`: always positive, equal to `eps/2` at
    /// zero, tends to `max(x, 0)`. Used as the mixing weight of stream connections.
    ///
    /// For `x < 0` it is evaluated as the algebraically equal `eps^2 / (2 (sqrt(x^2 + eps^2) - x))`,
    /// which avoids the cancellation of `x + sqrt(x^2 + eps^2)` (the branch switch is a live,
    /// non-event relation: both forms agree in value and slope).
    pub fn smooth_positive(&mut self, x: ExprId, eps: f64) -> ExprId {
        let e = self.constant(eps);
        let r = self.reg_square_root_sum(x, e);
        let s = self.add(x, r);
        let positive = self.scale(0.5, s);
        let e2 = self.constant(eps * eps);
        let d = self.sub(r, x);
        let d2 = self.scale(2.0, d);
        let negative = self.div(e2, d2);
        let zero = self.zero();
        let c = self.relation(RelOp::Ge, x, zero, false);
        self.if_then_else(c, positive, negative)
    }

    fn reg_square_root_sum(&mut self, x: ExprId, eps: ExprId) -> ExprId {
        let x2 = self.mul(x, x);
        let e2 = self.mul(eps, eps);
        let s = self.add(x2, e2);
        self.unary(Unary::Sqrt, s)
    }

    /// All nodes reachable from `roots`, in ascending id order (a topological order: children
    /// first). Iterative.
    pub fn reachable(&self, roots: &[ExprId]) -> Vec<ExprId> {
        // Marks: one flag per node of the arena for large root sets (whole programs); a hash set
        // for small ones (one equation, one derivative), whose cost must not grow with the arena:
        // clearing `nodes.len()` flags per call made per-equation queries quadratic overall.
        if roots.len().saturating_mul(64) >= self.nodes.len() {
            let mut seen = vec![false; self.nodes.len()];
            self.reachable_with(roots, |e| !std::mem::replace(&mut seen[e.index()], true))
        } else {
            let mut seen = rustc_hash::FxHashSet::default();
            self.reachable_with(roots, |e| seen.insert(e))
        }
    }

    /// [`Arena::reachable`] with `first_visit(e)` marking `e` and telling whether it was new.
    fn reachable_with(
        &self,
        roots: &[ExprId],
        mut first_visit: impl FnMut(ExprId) -> bool,
    ) -> Vec<ExprId> {
        let mut stack: Vec<ExprId> = Vec::new();
        let mut out = Vec::new();
        for &r in roots {
            if first_visit(r) {
                stack.push(r);
            }
        }
        while let Some(e) = stack.pop() {
            out.push(e);
            let node = self.node(e);
            for c in node.children(self) {
                if first_visit(c) {
                    stack.push(c);
                }
            }
        }
        out.sort_unstable();
        out
    }

    /// Appends to `out` the distinct symbols `e` depends on (in ascending symbol order).
    pub fn symbols(&self, e: ExprId, out: &mut Vec<SymId>) {
        let start = out.len();
        for n in self.reachable(&[e]) {
            if let Node::Sym(s) = self.node(n) {
                out.push(s);
            }
        }
        out[start..].sort_unstable();
    }

    /// Whether `e` depends on time (directly, not through symbols).
    pub fn depends_on_time(&self, e: ExprId) -> bool {
        self.reachable(&[e])
            .into_iter()
            .any(|n| matches!(self.node(n), Node::Time))
    }

    /// Replaces symbols: `map(s)` returns the replacement of `s`, or `None` to keep it.
    /// Everything above a replaced symbol is rebuilt (and refolded).
    pub fn substitute(
        &mut self,
        e: ExprId,
        mut map: impl FnMut(SymId) -> Option<ExprId>,
    ) -> ExprId {
        self.substitute_many(&[e], &mut map)[0]
    }

    /// [`Arena::substitute`] for several roots sharing one traversal.
    pub fn substitute_many(
        &mut self,
        roots: &[ExprId],
        map: &mut dyn FnMut(SymId) -> Option<ExprId>,
    ) -> Vec<ExprId> {
        let order = self.reachable(roots);
        let mut new: FxHashMap<ExprId, ExprId> = FxHashMap::default();
        new.reserve(order.len());
        for e in order {
            let node = self.node(e);
            let get = |x: ExprId| new.get(&x).copied().unwrap_or(x);
            let replaced = match node {
                Node::Const(_) | Node::Time => e,
                Node::Sym(s) => map(s).unwrap_or(e),
                Node::Unary(op, a) => {
                    let a2 = get(a);
                    if a2 == a {
                        e
                    } else {
                        self.unary(op, a2)
                    }
                }
                Node::Binary(op, a, b) => {
                    let (a2, b2) = (get(a), get(b));
                    if a2 == a && b2 == b {
                        e
                    } else {
                        self.binary(op, a2, b2)
                    }
                }
                Node::Rel { op, a, b, event } => {
                    let (a2, b2) = (get(a), get(b));
                    if a2 == a && b2 == b {
                        e
                    } else {
                        self.relation(op, a2, b2, event)
                    }
                }
                Node::If(c, a, b) => {
                    let (c2, a2, b2) = (get(c), get(a), get(b));
                    if c2 == c && a2 == a && b2 == b {
                        e
                    } else {
                        self.if_then_else(c2, a2, b2)
                    }
                }
                Node::Call { func, start, len } => {
                    let args: Vec<ExprId> =
                        self.args[start as usize..(start + len) as usize].to_vec();
                    let args2: Vec<ExprId> = args.iter().map(|&x| get(x)).collect();
                    if args2 == args {
                        e
                    } else {
                        self.call_id(func, &args2)
                    }
                }
            };
            if replaced != e {
                new.insert(e, replaced);
            }
        }
        roots
            .iter()
            .map(|r| new.get(r).copied().unwrap_or(*r))
            .collect()
    }

    /// Evaluates `e` by interpretation (for parameters and one-off values; compiled
    /// [`crate::Program`]s are the fast path). Relations are evaluated live.
    pub fn eval(&self, e: ExprId, sym: &mut dyn FnMut(SymId) -> f64, time: f64) -> f64 {
        let order = self.reachable(&[e]);
        let mut val: FxHashMap<ExprId, f64> = FxHashMap::default();
        let mut argbuf = Vec::new();
        for n in order {
            let v = match self.node(n) {
                Node::Const(bits) => f64::from_bits(bits),
                Node::Sym(s) => sym(s),
                Node::Time => time,
                Node::Unary(op, a) => eval_unary(op, val[&a]),
                Node::Binary(op, a, b) => eval_binary(op, val[&a], val[&b]),
                Node::Rel { op, a, b, .. } => f64::from(u8::from(op.holds(val[&a], val[&b]))),
                Node::If(c, a, b) => {
                    if val[&c] != 0.0 {
                        val[&a]
                    } else {
                        val[&b]
                    }
                }
                Node::Call { func, .. } => {
                    argbuf.clear();
                    argbuf.extend(self.call_args(n).iter().map(|x| val[x]));
                    self.funcs[func.0 as usize].eval(&argbuf)
                }
            };
            val.insert(n, v);
        }
        val[&e]
    }
}

fn is_commutative(op: Binary) -> bool {
    matches!(
        op,
        Binary::Add | Binary::Mul | Binary::Min | Binary::Max | Binary::And | Binary::Or
    )
}

/// Evaluates a one-argument operation.
pub fn eval_unary(op: Unary, x: f64) -> f64 {
    match op {
        Unary::Neg => -x,
        Unary::Exp => x.exp(),
        Unary::Log => x.ln(),
        Unary::Sqrt => x.sqrt(),
        Unary::Sin => x.sin(),
        Unary::Cos => x.cos(),
        Unary::Tan => x.tan(),
        Unary::Atan => x.atan(),
        Unary::Tanh => x.tanh(),
        Unary::Abs => x.abs(),
        Unary::Sign => {
            if x > 0.0 {
                1.0
            } else if x < 0.0 {
                -1.0
            } else {
                0.0
            }
        }
        Unary::Not => f64::from(u8::from(x == 0.0)),
    }
}

/// Evaluates a two-argument operation.
pub fn eval_binary(op: Binary, a: f64, b: f64) -> f64 {
    match op {
        Binary::Add => a + b,
        Binary::Sub => a - b,
        Binary::Mul => a * b,
        Binary::Div => a / b,
        Binary::Pow => pow(a, b),
        Binary::Atan2 => a.atan2(b),
        Binary::Min => a.min(b),
        Binary::Max => a.max(b),
        Binary::And => f64::from(u8::from(a != 0.0 && b != 0.0)),
        Binary::Or => f64::from(u8::from(a != 0.0 || b != 0.0)),
    }
}

/// `a^b` with integer exponents done by repeated multiplication (exact for negative bases).
#[inline]
pub fn pow(a: f64, b: f64) -> f64 {
    if b == b.trunc() && b.abs() <= 64.0 {
        a.powi(b as i32)
    } else {
        a.powf(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_consing_shares_and_orders_commutative_operands() {
        let mut ar = Arena::new();
        let x = ar.sym(SymId(0));
        let y = ar.sym(SymId(1));
        let a = ar.add(x, y);
        let b = ar.add(y, x);
        assert_eq!(a, b);
        let m1 = ar.mul(a, x);
        let m2 = ar.mul(x, a);
        assert_eq!(m1, m2);
    }

    #[test]
    fn folding_identities() {
        let mut ar = Arena::new();
        let x = ar.sym(SymId(0));
        let zero = ar.zero();
        let one = ar.one();
        assert_eq!(ar.add(x, zero), x);
        assert_eq!(ar.mul(one, x), x);
        assert_eq!(ar.mul(x, zero), zero);
        assert_eq!(ar.sub(x, x), zero);
        let nx = ar.neg(x);
        assert_eq!(ar.neg(nx), x);
        let two = ar.constant(2.0);
        let three = ar.constant(3.0);
        let six = ar.mul(two, three);
        assert_eq!(ar.as_const(six), Some(6.0));
    }

    #[test]
    fn substitute_and_eval() {
        let mut ar = Arena::new();
        let x = ar.sym(SymId(0));
        let y = ar.sym(SymId(1));
        let e = ar.mul(x, y);
        let three = ar.constant(3.0);
        let e2 = ar.substitute(e, |s| (s == SymId(0)).then_some(three));
        let v = ar.eval(e2, &mut |_| 2.0, 0.0);
        assert_eq!(v, 6.0);
    }

    #[test]
    fn deep_chain_does_not_overflow() {
        let mut ar = Arena::new();
        let mut e = ar.sym(SymId(0));
        let one = ar.one();
        for _ in 0..200_000 {
            let s = ar.add(e, one);
            e = ar.unary(Unary::Sin, s);
        }
        let v = ar.eval(e, &mut |_| 0.5, 0.0);
        assert!(v.is_finite());
    }
}
