//! Equation templates: the lowering of one equation text of one component type, with every name
//! already resolved to an instance-independent slot, replayed for each instance.
//!
//! Lowering the syntax tree per instance ([`parse::lower`] through the builder's [`Resolver`])
//! chases tree pointers and resolves every name by string comparison; a model with 1e5 instances
//! of a type does that 1e5 times for the same names. A template does the resolution once: a
//! postfix list of [`Op`]s that a replay turns into the instance's expressions by calling the
//! arena constructors in exactly the order `lower` calls them, so the nodes (and their ids) are
//! the same as the slow path's.
//!
//! A template is only valid for the names it was resolved against: the declaration (parameter
//! names, port names and domains), the instance's local names at that point (a build may bind a
//! name as a variable for some parameter values and not at all for others) and the registered
//! functions. All three are checked before a template is used; anything a template cannot
//! represent (an unknown name, a wrong argument count, a sink without instance-indexed ports, a
//! parameter that is not a number...) falls back to the slow path, which also produces every
//! error message. A replay that stops half-way leaves only hash-consed nodes and cached
//! symbols behind, which the slow path then finds again in the same order.

use std::cell::RefCell;
use std::rc::Rc;
use std::sync::Arc;

use rustc_hash::FxHashMap;
use t2t_expr::parse::{self, Ast, AstKind};
use t2t_expr::{Binary, ExprId, RelOp, SymId, Unary};

use super::{intern, parse_cached, parse_expr_cached, Builder, ParamValue};
use crate::decl::ComponentDecl;
use crate::port::Domain;

/// One step of a template: pushes one expression onto the replay stack, popping its operands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Op {
    /// `arena.constant(v)` (a literal or `pi`).
    Const(f64),
    /// `arena.time()`.
    Time,
    /// The expression of the local name at this index.
    Local(u32),
    /// The parameter at this index (its expression, or a constant for an integer).
    Param(u32),
    /// Variable `.1` of port `.0`.
    PortVar(u32, u32),
    /// `inStream` of variable `.1` of port `.0`.
    InStream(u32, u32),
    /// `arena.neg`.
    Neg,
    /// `arena.unary`.
    Unary(Unary),
    /// `arena.binary`.
    Binary(Binary),
    /// `arena.relation` (an event relation).
    Rel(RelOp),
    /// `arena.if_then_else` of condition, then, else.
    If,
    /// `pow(a, b)` (`arena.pow`, unlike `a^b`).
    Pow,
    /// `hypot(a, b)`, written out as `lower` writes it.
    Hypot,
    /// `regRoot(x, delta)`.
    RegRoot,
    /// `regSquare(x, delta)`.
    RegSquare,
    /// `noEvent(x)`.
    NoEvent,
    /// `der(x)`: the time derivative of the operand, with symbol derivatives from the sink.
    Der,
    /// A call of registered function `.0` with `.1` arguments.
    Call(u32, u32),
    /// `lhs - rhs` of an equation (`arena.sub`).
    Sub,
}

/// The templates of one component declaration.
pub(super) struct DeclTemplates {
    /// What the templates were resolved against, to recognise the declaration when another one
    /// is later allocated at the same address.
    params: Vec<String>,
    ports: Vec<(String, Domain)>,
    /// By (address, length) of the text and whether it is an equation (vs. an expression).
    map: FxHashMap<(usize, usize, bool), Vec<Variant>>,
    /// The sets of names templates were made under, by index (see [`Signature`]).
    signatures: Vec<Signature>,
    /// Incremented when `signatures` and `map` are cleared, so that a builder's cached index
    /// into `signatures` from before is not taken for one of the new entries.
    generation: u32,
}

/// The names an instance's equations resolve against besides the declaration's: its local
/// names when a template was made (see [`super::Locals`]) and its functions. An instance finds
/// its signature once per set of names, so a template lookup compares one index instead of
/// every name.
struct Signature {
    local_names: Box<str>,
    local_ends: Box<[u32]>,
    functions: Box<[Box<str>]>,
}

/// A template for one text under one set of local names and functions.
struct Variant {
    /// The text (shared, as [`intern`] returns it): a text at a reused address may differ.
    text: Arc<str>,
    /// Index of the names' [`Signature`].
    signature: u32,
    /// `None`: the slow path handles this text (it reports an error, or does something the
    /// template cannot represent).
    ops: Option<Rc<[Op]>>,
}

impl DeclTemplates {
    fn new(decl: &ComponentDecl) -> Self {
        Self {
            params: decl.params.iter().map(|p| p.name.clone()).collect(),
            ports: decl
                .ports
                .iter()
                .map(|p| (p.name.clone(), p.domain))
                .collect(),
            map: FxHashMap::default(),
            signatures: Vec::new(),
            generation: 0,
        }
    }

    /// Forgets every template and signature.
    fn clear(&mut self) {
        self.map.clear();
        self.signatures.clear();
        self.generation = self.generation.wrapping_add(1);
    }

    fn matches(&self, decl: &ComponentDecl) -> bool {
        self.params.len() == decl.params.len()
            && self.ports.len() == decl.ports.len()
            && self
                .params
                .iter()
                .zip(&decl.params)
                .all(|(a, b)| *a == b.name)
            && self
                .ports
                .iter()
                .zip(&decl.ports)
                .all(|(a, b)| a.0 == b.name && a.1 == b.domain)
    }
}

thread_local! {
    /// Templates by declaration address. Per thread like the parse caches: no locking.
    static DECLS: RefCell<FxHashMap<usize, Rc<RefCell<DeclTemplates>>>> =
        RefCell::new(FxHashMap::default());
}

/// Reusable buffers of a replay (kept in the pooled [`super::Locals`]).
#[derive(Debug, Default)]
pub(super) struct Scratch {
    stack: Vec<ExprId>,
    order: Vec<ExprId>,
    syms: Vec<SymId>,
    ders: Vec<ExprId>,
}

impl Builder<'_> {
    /// The templates of this instance's declaration, found once per instance.
    fn decl_templates(&mut self) -> Rc<RefCell<DeclTemplates>> {
        if let Some(t) = &self.templates {
            return t.clone();
        }
        let decl = self.decl;
        let t = DECLS.with(|m| {
            let key = std::ptr::from_ref(decl) as usize;
            let mut m = m.borrow_mut();
            if let Some(t) = m.get(&key) {
                if t.borrow().matches(decl) {
                    return t.clone();
                }
            }
            if m.len() > 10_000 {
                m.clear();
            }
            let t = Rc::new(RefCell::new(DeclTemplates::new(decl)));
            m.insert(key, t.clone());
            t
        });
        self.templates = Some(t.clone());
        t
    }

    /// The template of `text` (an equation if `equation`, else an expression) for the names
    /// bound now, made on first use, with the shared text; `None` means: take the slow path.
    pub(super) fn template(&mut self, text: &str, equation: bool) -> Option<(Rc<[Op]>, Arc<str>)> {
        if self.templates_off {
            return None;
        }
        #[cfg(test)]
        if tests::SLOW_ONLY.with(std::cell::Cell::get) {
            return None;
        }
        let dt = self.decl_templates();
        let mut dt = dt.borrow_mut();
        let signature = self.signature_in(&mut dt);
        let key = (text.as_ptr() as usize, text.len(), equation);
        let variants = dt.map.entry(key).or_default();
        for v in variants.iter() {
            if v.signature == signature && *v.text == *text {
                return Some((v.ops.clone()?, v.text.clone()));
            }
        }
        // A text at one address with ever new contents (formatted per instance) or ever new
        // names would grow the list without end; such texts are not worth templates.
        if variants.len() >= 8 {
            variants.clear();
        }
        let (ops, shared) = if equation {
            match parse_cached(text) {
                Ok((eq, shared)) => {
                    let mut ops = Vec::new();
                    let ok = self.compile(&eq.lhs, &mut ops).is_some()
                        && self.compile(&eq.rhs, &mut ops).is_some();
                    ops.push(Op::Sub);
                    (ok.then_some(ops), shared)
                }
                Err(_) => (None, intern(text)),
            }
        } else {
            let ops = parse_expr_cached(text).ok().and_then(|ast| {
                let mut ops = Vec::new();
                self.compile(&ast, &mut ops).map(|()| ops)
            });
            (ops, intern(text))
        };
        let ops: Option<Rc<[Op]>> = ops.map(Rc::from);
        variants.push(Variant {
            text: shared.clone(),
            signature,
            ops: ops.clone(),
        });
        if dt.map.len() > 100_000 {
            dt.clear();
            self.signature = None;
        }
        Some((ops?, shared))
    }

    /// The index of this instance's names in `dt.signatures`, added if new; cached in the
    /// builder until a name is added.
    fn signature_in(&mut self, dt: &mut DeclTemplates) -> u32 {
        if let Some((generation, i)) = self.signature {
            if generation == dt.generation {
                return i;
            }
        }
        let found = dt.signatures.iter().position(|sig| {
            self.locals.same_names(&sig.local_names, &sig.local_ends)
                && self.functions.len() == sig.functions.len()
                && self
                    .functions
                    .iter()
                    .zip(sig.functions.iter())
                    .all(|(f, n)| *f.0 == **n)
        });
        let i = match found {
            Some(i) => i,
            None => {
                // Ever new names (an instance binding names that depend on its parameters)
                // would grow the list without end: start over.
                if dt.signatures.len() >= 64 {
                    dt.clear();
                }
                let (local_names, local_ends) = self.locals.signature();
                dt.signatures.push(Signature {
                    local_names,
                    local_ends,
                    functions: self
                        .functions
                        .iter()
                        .map(|f| Box::from(f.0.as_str()))
                        .collect(),
                });
                dt.signatures.len() - 1
            }
        };
        let i = i as u32;
        self.signature = Some((dt.generation, i));
        i
    }

    /// Appends the ops of `ast`, or `None` if a template cannot represent it (the slow path then
    /// reports the error, if any). Mirrors [`parse::lower`] and the builder's [`Resolver`]:
    /// same resolution order, same arena constructors, same operand order.
    ///
    /// [`Resolver`]: t2t_expr::parse::Resolver
    fn compile(&self, ast: &Ast, ops: &mut Vec<Op>) -> Option<()> {
        let op = match &ast.kind {
            AstKind::Number(v) => Op::Const(*v),
            AstKind::Path(p) => match p.as_str() {
                "time" => Op::Time,
                "pi" => Op::Const(std::f64::consts::PI),
                _ => self.compile_name(p)?,
            },
            AstKind::Neg(a) => {
                self.compile(a, ops)?;
                Op::Neg
            }
            AstKind::Not(a) => {
                self.compile(a, ops)?;
                Op::Unary(Unary::Not)
            }
            AstKind::Binary(op, a, b) => {
                self.compile(a, ops)?;
                self.compile(b, ops)?;
                Op::Binary(*op)
            }
            AstKind::Rel(op, a, b) => {
                self.compile(a, ops)?;
                self.compile(b, ops)?;
                Op::Rel(*op)
            }
            AstKind::If(c, a, b) => {
                self.compile(c, ops)?;
                self.compile(a, ops)?;
                self.compile(b, ops)?;
                Op::If
            }
            AstKind::Call(name, args) => self.compile_call(name, args, ops)?,
        };
        ops.push(op);
        Some(())
    }

    /// The slot of a name, resolved as `Resolver::name` resolves it.
    fn compile_name(&self, path: &str) -> Option<Op> {
        if let Some(i) = self.locals.position(path) {
            return Some(Op::Local(u32::try_from(i).ok()?));
        }
        if let Some(i) = self.decl.params.iter().position(|p| p.name == path) {
            // Whether it is a number is a property of the instance's value: checked on replay.
            return Some(Op::Param(u32::try_from(i).ok()?));
        }
        let (port, var) = path.rsplit_once('.')?;
        let (pi, k) = self.port_indices(port, var)?;
        Some(Op::PortVar(u32::try_from(pi).ok()?, u32::try_from(k).ok()?))
    }

    /// The ops of a call (its arguments pushed first), resolved as `Resolver::call` and then
    /// `lower`'s built-in functions resolve it. Returns the call's own op.
    fn compile_call(&self, name: &str, args: &[Ast], ops: &mut Vec<Op>) -> Option<Op> {
        if name == "inStream" {
            let [Ast {
                kind: AstKind::Path(p),
                ..
            }] = args
            else {
                return None;
            };
            let (port, var) = p.rsplit_once('.')?;
            self.decl.find_port(port)?;
            let (pi, k) = self.port_indices(port, var)?;
            return Some(Op::InStream(
                u32::try_from(pi).ok()?,
                u32::try_from(k).ok()?,
            ));
        }
        if let Some(i) = self.functions.iter().position(|(n, _)| n == name) {
            if args.len() != self.functions[i].1.arity() {
                return None;
            }
            for a in args {
                self.compile(a, ops)?;
            }
            return Some(Op::Call(
                u32::try_from(i).ok()?,
                u32::try_from(args.len()).ok()?,
            ));
        }
        let (want, op) = match name {
            "der" => (1, Op::Der),
            "exp" => (1, Op::Unary(Unary::Exp)),
            "log" | "ln" => (1, Op::Unary(Unary::Log)),
            "sqrt" => (1, Op::Unary(Unary::Sqrt)),
            "sin" => (1, Op::Unary(Unary::Sin)),
            "cos" => (1, Op::Unary(Unary::Cos)),
            "tan" => (1, Op::Unary(Unary::Tan)),
            "atan" => (1, Op::Unary(Unary::Atan)),
            "tanh" => (1, Op::Unary(Unary::Tanh)),
            "abs" => (1, Op::Unary(Unary::Abs)),
            "sign" => (1, Op::Unary(Unary::Sign)),
            "noEvent" => (1, Op::NoEvent),
            "min" => (2, Op::Binary(Binary::Min)),
            "max" => (2, Op::Binary(Binary::Max)),
            "atan2" => (2, Op::Binary(Binary::Atan2)),
            "pow" => (2, Op::Pow),
            "hypot" => (2, Op::Hypot),
            "regRoot" => (2, Op::RegRoot),
            "regSquare" => (2, Op::RegSquare),
            _ => return None,
        };
        if args.len() != want {
            return None;
        }
        for a in args {
            self.compile(a, ops)?;
        }
        Some(op)
    }

    /// The expression of a template for this instance, or `None` to take the slow path.
    pub(super) fn replay(&mut self, ops: &[Op]) -> Option<ExprId> {
        let mut sc = std::mem::take(&mut self.locals.scratch);
        let r = self.replay_with(ops, &mut sc);
        self.locals.scratch = sc;
        #[cfg(test)]
        if r.is_some() {
            tests::REPLAYS.with(|n| n.set(n.get() + 1));
        }
        r
    }

    fn replay_with(&mut self, ops: &[Op], sc: &mut Scratch) -> Option<ExprId> {
        let stack = &mut sc.stack;
        stack.clear();
        for &op in ops {
            let e = match op {
                Op::Const(v) => self.sink.arena().constant(v),
                Op::Time => self.sink.arena().time(),
                Op::Local(i) => self.locals.entries[i as usize].2,
                Op::Param(i) => match self.params.get(i as usize)? {
                    ParamValue::Real { expr, .. } => *expr,
                    ParamValue::Integer(v) => self.sink.arena().constant(*v as f64),
                    _ => return None,
                },
                Op::PortVar(p, k) => {
                    let Some(s) = self.sink.instance_port_variable(p as usize, k as usize) else {
                        // A property of the sink: stop trying for this instance.
                        self.templates_off = true;
                        return None;
                    };
                    self.sym_expr_here(s)
                }
                Op::InStream(p, k) => {
                    let Some(e) = self.sink.instance_in_stream(p as usize, k as usize) else {
                        self.templates_off = true;
                        return None;
                    };
                    e
                }
                Op::Neg => {
                    let a = stack.pop()?;
                    self.sink.arena().neg(a)
                }
                Op::Unary(u) => {
                    let a = stack.pop()?;
                    self.sink.arena().unary(u, a)
                }
                Op::NoEvent => {
                    let a = stack.pop()?;
                    parse::strip_events(self.sink.arena(), a)
                }
                Op::Der => {
                    let a = stack.pop()?;
                    self.replay_der(a, &mut sc.order, &mut sc.syms, &mut sc.ders)?
                }
                Op::Binary(_)
                | Op::Rel(_)
                | Op::Pow
                | Op::Hypot
                | Op::RegRoot
                | Op::RegSquare
                | Op::Sub => {
                    let b = stack.pop()?;
                    let a = stack.pop()?;
                    let arena = self.sink.arena();
                    match op {
                        Op::Binary(o) => arena.binary(o, a, b),
                        Op::Rel(o) => arena.relation(o, a, b, true),
                        Op::Pow => arena.pow(a, b),
                        Op::Hypot => {
                            let a2 = arena.mul(a, a);
                            let b2 = arena.mul(b, b);
                            let s = arena.add(a2, b2);
                            arena.unary(Unary::Sqrt, s)
                        }
                        Op::RegRoot => arena.reg_root(a, b),
                        Op::RegSquare => arena.reg_square(a, b),
                        _ => arena.sub(a, b),
                    }
                }
                Op::If => {
                    let b = stack.pop()?;
                    let a = stack.pop()?;
                    let c = stack.pop()?;
                    self.sink.arena().if_then_else(c, a, b)
                }
                Op::Call(i, n) => {
                    let f = self.functions.get(i as usize)?.1.clone();
                    let at = stack.len().checked_sub(n as usize)?;
                    if f.arity() != n as usize {
                        return None;
                    }
                    let e = self.sink.arena().call(f, &stack[at..]).ok()?;
                    stack.truncate(at);
                    e
                }
            };
            stack.push(e);
        }
        match stack[..] {
            [e] => Some(e),
            _ => None,
        }
    }

    /// `der(x)` as `lower` computes it (symbols, their derivatives from the sink in order, then
    /// the chain rule), with the arena left in the sink.
    fn replay_der(
        &mut self,
        x: ExprId,
        order: &mut Vec<ExprId>,
        syms: &mut Vec<SymId>,
        ders: &mut Vec<ExprId>,
    ) -> Option<ExprId> {
        if let Some(s) = self.sink.arena().as_sym(x) {
            // `der` of a single symbol (most `der()`s): the traversals, the sort and the
            // forward sweep of the general path below would all end in `derivative(s)`. The
            // sweep's constants are made as it makes them, so the nodes stay the same.
            let d = self.sink.derivative(s).ok()?;
            let arena = self.sink.arena();
            arena.zero();
            arena.one();
            return Some(d);
        }
        // As `lower`: the symbols' derivatives from the sink, in symbol order, then the
        // constants and the forward sweep of `time_derivative`, over the one traversal.
        self.sink.arena().time_derivative_order(x, order, syms);
        ders.clear();
        for &s in syms.iter() {
            ders.push(self.sink.derivative(s).ok()?);
        }
        let arena = self.sink.arena();
        arena.zero();
        arena.time_derivative_along(order, syms, ders).ok()
    }
}

#[cfg(test)]
pub(super) mod tests {
    use std::cell::Cell;
    use std::sync::Arc;

    use t2t_expr::{Arena, ExprId, FnExternal, SymId};

    use crate::build::{BuildError, Builder, EqOrigin, ParamValue, Sink, VarAttrs, VarOverrides};
    use crate::decl::{ComponentDecl, ParamDecl};
    use crate::port::{Domain, PortDecl};

    thread_local! {
        /// Makes every builder of this thread take the slow path (the reference to compare
        /// templates with).
        pub(in crate::build) static SLOW_ONLY: Cell<bool> = const { Cell::new(false) };
        /// Number of successful replays on this thread.
        pub(in crate::build) static REPLAYS: Cell<usize> = const { Cell::new(0) };
    }

    /// A sink that records what it receives, with instance-indexed ports.
    #[derive(Default)]
    struct Rec {
        arena: Arena,
        next: u32,
        eqs: Vec<(ExprId, EqOrigin, bool)>,
        log: Vec<String>,
        indexed: bool,
    }

    impl Sink for Rec {
        fn arena(&mut self) -> &mut Arena {
            &mut self.arena
        }
        fn new_variable(&mut self, path: String, _attrs: VarAttrs) -> SymId {
            self.log.push(format!("var {path}"));
            self.next += 1;
            SymId(self.next - 1)
        }
        fn port_variable(&mut self, port_path: &str, var: &str) -> Result<SymId, String> {
            self.log.push(format!("port {port_path}.{var}"));
            Ok(SymId(1000 + port_path.len() as u32 * 7 + var.len() as u32))
        }
        fn in_stream(&mut self, port_path: &str, var: &str) -> Result<ExprId, String> {
            if !var.ends_with("_outflow") {
                return Err(format!("`{port_path}.{var}` is not a stream variable"));
            }
            Ok(self
                .arena
                .sym(SymId(2000 + port_path.len() as u32 * 7 + var.len() as u32)))
        }
        fn derivative(&mut self, s: SymId) -> Result<ExprId, String> {
            self.log.push(format!("der {}", s.0));
            if s.0 >= 1000 {
                return Err(format!("no derivative of port symbol {}", s.0));
            }
            Ok(self.arena.sym(SymId(5000 + s.0)))
        }
        fn equation(&mut self, residual: ExprId, origin: EqOrigin) {
            self.eqs.push((residual, origin, false));
        }
        fn initial_equation(&mut self, residual: ExprId, origin: EqOrigin) {
            self.eqs.push((residual, origin, true));
        }
        fn instance_port_variable(&mut self, port: usize, var: usize) -> Option<SymId> {
            self.indexed
                .then(|| SymId(3000 + 10 * port as u32 + var as u32))
        }
        fn instance_in_stream(&mut self, port: usize, var: usize) -> Option<ExprId> {
            // Gas ports: h_outflow and far_outflow are the streams (indices 2, 3).
            (self.indexed && port < 2 && var >= 2)
                .then(|| self.arena.sym(SymId(4000 + 10 * port as u32 + var as u32)))
        }
    }

    fn decl() -> ComponentDecl {
        ComponentDecl::new("T", "test", "test")
            .port(PortDecl::fluid("a", Domain::Gas, "medium", "a"))
            .port(PortDecl::fluid("b", Domain::Gas, "medium", "b"))
            .port(PortDecl::new("heat", Domain::Heat, "heat"))
            .param(ParamDecl::real("k", "1", 1.0, "k"))
            .param(ParamDecl::integer("n", 2, "n"))
            .param(ParamDecl::text("medium", "Air", "medium"))
            .param(ParamDecl::real("T", "K", 300.0, "T"))
    }

    fn params(arena: &mut Arena) -> Vec<ParamValue> {
        let (k, t) = (arena.sym(SymId(900)), arena.sym(SymId(901)));
        vec![
            ParamValue::Real {
                value: 1.0,
                expr: k,
            },
            ParamValue::Integer(2),
            ParamValue::Text("Air".into()),
            ParamValue::Real {
                value: 300.0,
                expr: t,
            },
        ]
    }

    const EQS: &[&str] = &[
        "x = k*a.p + n - pi*time",
        "-x^2 = if x > 1 and not x < 0 or k >= 2 then 1 elseif x <= 3 then 2 else 3",
        "der(x*y) + der(y) = exp(x) + log(y) + ln(x) + sqrt(x) + sin(x) + cos(x) + tan(x)",
        "atan(x) + tanh(x) + abs(x) + sign(x) = min(x, y) + max(x, k) + atan2(x, y)",
        "pow(x, 2) + hypot(x, y) = regRoot(x, k) + regSquare(y, 1) + noEvent(if x > y then x else y)",
        "inStream(a.h_outflow) + inStream(b.far_outflow) = f(x, y) + heat.T + T",
        "m = m + 1",
    ];

    /// Builds one instance and returns the sink (arena, equations, call log) and the result.
    fn build(
        slow: bool,
        indexed: bool,
        isolated_t: bool,
        eqs: &[&str],
    ) -> (Rec, Result<(), BuildError>) {
        SLOW_ONLY.with(|s| s.set(slow));
        let decl = decl();
        let mut sink = Rec {
            indexed,
            ..Rec::default()
        };
        let ps = params(&mut sink.arena);
        let ov = VarOverrides::default();
        let r = {
            let mut b = Builder::new(&mut sink, "i", &decl, &ps, &ov);
            b.function(
                "f",
                Arc::new(FnExternal::new("f", 2, |v| v[0] * v[1], vec![None, None])),
            );
            let x = b.var("x", VarAttrs::new("1"));
            b.var("y", VarAttrs::new("1"));
            if isolated_t {
                b.let_expr("T", x);
            }
            (|| {
                let m = b.expr("x*y + k")?;
                b.let_expr("m", m);
                for e in eqs {
                    b.eq_text(e)?;
                }
                b.eq_text_tagged("x = 2", Some(7), true)
            })()
        };
        SLOW_ONLY.with(|s| s.set(false));
        (sink, r)
    }

    fn dump(r: &Rec) -> Vec<String> {
        let mut v = r.log.clone();
        v.push(format!("nodes {}", r.arena.len()));
        for (e, o, i) in &r.eqs {
            v.push(format!(
                "{e:?} {o:?} {i} {}",
                r.arena.display(*e, &|s| format!("s{}", s.0))
            ));
        }
        v
    }

    #[test]
    fn templates_build_what_lowering_builds() {
        for indexed in [true, false] {
            for isolated_t in [false, true] {
                // Twice on the fast path: the first instance makes the templates, the second
                // replays them.
                let (slow, rs) = build(true, indexed, isolated_t, EQS);
                let (first, r1) = build(false, indexed, isolated_t, EQS);
                let before = REPLAYS.with(Cell::get);
                let (second, r2) = build(false, indexed, isolated_t, EQS);
                if indexed {
                    // Every text of the instance, the expression and the initial equation.
                    assert_eq!(REPLAYS.with(Cell::get) - before, EQS.len() + 2);
                }
                assert_eq!(rs, r1);
                assert_eq!(rs, r2);
                assert!(rs.is_ok(), "{rs:?}");
                assert_eq!(dump(&slow), dump(&first));
                assert_eq!(dump(&slow), dump(&second));
            }
        }
    }

    /// `der()` of a lone symbol as an instance's first use of the constants 0 and 1: the
    /// replay's shortcut makes them in the order the general path does (same node ids).
    #[test]
    fn der_of_a_symbol_first_makes_the_constants_in_order() {
        // `1 = 0` and `0 = 0` fold to the constants themselves, so their ids show in the dump.
        for eqs in [
            &["der(x) = y", "1 = 0", "0 = 0"][..],
            &["der(k) = y", "der(x) = y", "1 = 0", "0 = 0"][..],
        ] {
            let (slow, rs) = build(true, true, false, eqs);
            let (first, r1) = build(false, true, false, eqs);
            let (second, r2) = build(false, true, false, eqs);
            assert!(rs.is_ok() && r1 == rs && r2 == rs, "{rs:?}");
            assert_eq!(dump(&slow), dump(&first), "{eqs:?}");
            assert_eq!(dump(&slow), dump(&second), "{eqs:?}");
        }
    }

    #[test]
    fn templates_fall_back_with_the_same_errors() {
        let bad: &[&[&str]] = &[
            &["x = q"],
            &["x = a.q"],
            &["x = medium"],
            &["x = sinn(x)"],
            &["x = sin(x, y)"],
            &["x = f(x)"],
            &["x = inStream(a.p)"],
            &["x = inStream(x)"],
            &["x = der(a.m_flow) + der(x)"],
            &["x = = 1"],
        ];
        for eqs in bad {
            // A replay that fails asks the sink again for derivatives it already gave: the
            // compiler's sink caches them, this one logs every request.
            let without_ders = |r: &Rec| {
                let mut d = dump(r);
                d.retain(|l| !l.starts_with("der "));
                d
            };
            let (slow, rs) = build(true, true, false, eqs);
            for _ in 0..2 {
                let (fast, rf) = build(false, true, false, eqs);
                assert!(rs.is_err(), "{eqs:?}");
                assert_eq!(rs, rf);
                assert_eq!(without_ders(&slow), without_ders(&fast));
            }
        }
    }
}
