//! Functions defined by expressions: a body written once over formal arguments, compiled once,
//! and called from any number of equations.
//!
//! A component type whose equations contain a large closed-form relation (a compressible orifice
//! flow function, a heat-transfer correlation) would otherwise re-create that relation's expression
//! nodes for every instance, and the compiler would differentiate each copy again for the Jacobian.
//! As an [`ExprFunction`], the relation exists once: each instance adds one call node, the body is
//! compiled to a [`Program`] once, and every partial derivative is derived symbolically from the
//! body once (lazily, on first use) and is itself an [`ExprFunction`], so second derivatives (index
//! reduction followed by the Jacobian) come from the same mechanism. This is what a Modelica
//! function is to a Modelica model.
//!
//! Semantics (the same as Modelica functions): the body is a pure function of its arguments; it
//! cannot read `time` or take `der()`; relations inside it are evaluated as written and never
//! generate events (as if wrapped in `noEvent`).

use std::cell::RefCell;
use std::sync::{Arc, OnceLock};

use crate::arena::{Arena, ExprId, Node, SymId};
use crate::external::ExternalFunction;
use crate::parse::{self, ParseError, Resolver};
use crate::program::{EvalContext, Program, RelationTable, Slot, Workspace};

/// Why a function definition was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FunctionError {
    /// The body or a named intermediate does not parse or names something unknown. `part` is
    /// `"output"` (the body) or the intermediate's name; the span is within that text.
    #[error("function `{function}`, {part}: {error}")]
    Parse {
        /// The function's name.
        function: String,
        /// Which text failed: `"output"` (the body) or the name of an intermediate.
        part: String,
        /// The parse error with its span in that text.
        error: ParseError,
    },
    /// Two arguments or intermediates share a name.
    #[error("function `{function}`: `{name}` is defined twice (arguments and intermediates need distinct names)")]
    Duplicate {
        /// The function's name.
        function: String,
        /// The repeated name.
        name: String,
    },
    /// The body reads `time`.
    #[error("function `{function}` reads `time`; a function is a pure function of its arguments (pass time as an argument)")]
    ReadsTime {
        /// The function's name.
        function: String,
    },
}

/// A function `name(a_0, ..., a_{n-1})` whose value is an expression of its arguments, optionally
/// through named intermediates (`lets`), with exact symbolic partial derivatives.
///
/// ```
/// use std::sync::Arc;
/// use t2t_expr::{ExprFunction, ExternalFunction};
/// let f = ExprFunction::new("demo.hyp", &["x", "y"], &[("r2", "x^2 + y^2")], "sqrt(r2)").unwrap();
/// assert_eq!(f.eval(&[3.0, 4.0]), 5.0);
/// let dfdx = f.partial(0).unwrap();
/// assert!((dfdx.eval(&[3.0, 4.0]) - 0.6).abs() < 1e-15);
/// ```
pub struct ExprFunction {
    name: String,
    args: Vec<String>,
    arena: Arena,
    body: ExprId,
    program: Program,
    partials: Vec<OnceLock<Option<Arc<dyn ExternalFunction>>>>,
}

impl std::fmt::Debug for ExprFunction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ExprFunction")
            .field("name", &self.name)
            .field("args", &self.args)
            .field("instructions", &self.program.n_instructions())
            .finish()
    }
}

/// Names of a function definition: arguments are symbols `0..n`, intermediates their expressions,
/// and the functions it may call.
struct Scope<'a> {
    args: &'a [String],
    lets: Vec<(&'a str, ExprId)>,
    functions: &'a [(&'a str, Arc<dyn ExternalFunction>)],
}

impl Resolver for Scope<'_> {
    fn name(&mut self, arena: &mut Arena, path: &str) -> Result<ExprId, String> {
        if let Some(&(_, e)) = self.lets.iter().rev().find(|(n, _)| *n == path) {
            return Ok(e);
        }
        if let Some(k) = self.args.iter().position(|a| a == path) {
            return Ok(arena.sym(SymId(k as u32)));
        }
        let known = self
            .args
            .iter()
            .map(String::as_str)
            .chain(self.lets.iter().map(|(n, _)| *n));
        Err(match crate::did_you_mean(path, known) {
            Some(s) => format!("unknown name `{path}` (did you mean `{s}`?)"),
            None => format!("unknown name `{path}` (not an argument or an earlier intermediate)"),
        })
    }

    fn der(&mut self, _arena: &mut Arena, _s: SymId) -> Result<ExprId, String> {
        Err("der() is not allowed in a function body (a function has no time)".into())
    }

    fn call(
        &mut self,
        arena: &mut Arena,
        name: &str,
        args: &[parse::Ast],
    ) -> Option<Result<ExprId, String>> {
        let f = self.functions.iter().find(|(n, _)| *n == name)?.1.clone();
        Some(parse::lower_call(arena, name, f, args, self))
    }
}

thread_local! {
    /// Register files of function bodies being evaluated on this thread. A call takes one out and
    /// returns it, so nested calls (a body that calls a function) get their own, and steady-state
    /// evaluation allocates nothing.
    static WORKSPACES: RefCell<Vec<Workspace>> = const { RefCell::new(Vec::new()) };
}

impl ExprFunction {
    /// Defines `name(args...)` with value `body`. `lets` are named intermediates, in order; each
    /// may use the arguments and the intermediates before it. All texts use the equation syntax
    /// (see [`crate::parse`]).
    ///
    /// `name` identifies the function wherever it is called (arenas hash-cons calls by name), so
    /// it must be unique among the functions of a model, e.g. `"t2t.GasOrifice.flow"`.
    ///
    /// # Errors
    /// Parse errors (with the text they occur in), duplicate names, a body that reads `time`.
    pub fn new(
        name: &str,
        args: &[&str],
        lets: &[(&str, &str)],
        body: &str,
    ) -> Result<Self, FunctionError> {
        Self::with_functions(name, args, lets, body, &[])
    }

    /// [`ExprFunction::new`] whose texts may also call `functions` by their names (for example
    /// functions defined earlier in the same file).
    ///
    /// # Errors
    /// As [`ExprFunction::new`]; a wrong number of arguments in a call is a parse error.
    pub fn with_functions(
        name: &str,
        args: &[&str],
        lets: &[(&str, &str)],
        body: &str,
        functions: &[(&str, Arc<dyn ExternalFunction>)],
    ) -> Result<Self, FunctionError> {
        let args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
        for (i, a) in args.iter().enumerate() {
            let later_lets = lets.iter().map(|(n, _)| *n);
            if args[..i].contains(a) || later_lets.clone().any(|n| n == a) {
                return Err(FunctionError::Duplicate {
                    function: name.into(),
                    name: a.clone(),
                });
            }
        }
        let mut arena = Arena::new();
        let mut scope = Scope {
            args: &args,
            lets: Vec::with_capacity(lets.len()),
            functions,
        };
        let parse_err = |part: &str, error: ParseError| FunctionError::Parse {
            function: name.into(),
            part: part.into(),
            error,
        };
        for &(let_name, text) in lets {
            if scope.lets.iter().any(|(n, _)| *n == let_name) {
                return Err(FunctionError::Duplicate {
                    function: name.into(),
                    name: let_name.into(),
                });
            }
            let ast = parse::parse_expr(text).map_err(|e| parse_err(let_name, e))?;
            let e =
                parse::lower(&mut arena, &ast, &mut scope).map_err(|e| parse_err(let_name, e))?;
            scope.lets.push((let_name, e));
        }
        let ast = parse::parse_expr(body).map_err(|e| parse_err("output", e))?;
        let body =
            parse::lower(&mut arena, &ast, &mut scope).map_err(|e| parse_err("output", e))?;
        Self::from_expr(name.to_string(), args, arena, body)
    }

    /// A function whose body is `body` in `arena`, where symbol `SymId(k)` is argument `k`.
    fn from_expr(
        name: String,
        args: Vec<String>,
        arena: Arena,
        body: ExprId,
    ) -> Result<Self, FunctionError> {
        if arena
            .reachable(&[body])
            .into_iter()
            .any(|n| matches!(arena.node(n), Node::Time))
        {
            return Err(FunctionError::ReadsTime { function: name });
        }
        let arity = args.len();
        // Every symbol in the arena is an argument (the scope makes no others), so every lookup
        // succeeds; relations compile without a table, so they are always evaluated live.
        let program = Program::compile(
            &arena,
            &[body],
            &mut |s: SymId| {
                ((s.0 as usize) < arity).then_some(Slot {
                    bank: 0,
                    index: s.0,
                })
            },
            &RelationTable::default(),
        )
        .expect("function bodies only contain argument symbols");
        Ok(Self {
            name,
            args,
            arena,
            body,
            program,
            partials: (0..arity).map(|_| OnceLock::new()).collect(),
        })
    }

    /// The argument names, in order.
    pub fn arg_names(&self) -> &[String] {
        &self.args
    }

    /// Number of instructions of the compiled body (its evaluation cost).
    pub fn n_instructions(&self) -> usize {
        self.program.n_instructions()
    }

    fn make_partial(&self, i: usize) -> Option<Arc<dyn ExternalFunction>> {
        let mut arena = self.arena.clone();
        // A body whose derivative needs a partial that an inner function lacks has no partial
        // here either; `None` would claim it is zero, so such a partial is a NaN function and
        // the Jacobian check of the model shows it.
        let d = match arena.diff(self.body, SymId(i as u32)) {
            Ok(d) => d,
            Err(_) => arena.constant(f64::NAN),
        };
        if arena.as_const(d) == Some(0.0) {
            return None;
        }
        let name = format!("{}/d{}", self.name, self.args[i]);
        let f = Self::from_expr(name, self.args.clone(), arena, d)
            .expect("derivatives of a time-free body are time-free");
        Some(Arc::new(f))
    }
}

impl ExternalFunction for ExprFunction {
    fn name(&self) -> &str {
        &self.name
    }

    fn arity(&self) -> usize {
        self.args.len()
    }

    fn eval(&self, args: &[f64]) -> f64 {
        let mut ws = WORKSPACES
            .with(|pool| pool.borrow_mut().pop())
            .unwrap_or_else(|| self.program.workspace());
        self.program.fit(&mut ws);
        let banks: [&[f64]; 1] = [args];
        let ctx = EvalContext {
            banks: &banks,
            time: 0.0,
            relations: None,
        };
        let mut out = [0.0];
        self.program.eval(&mut ws, &ctx, &mut out);
        WORKSPACES.with(|pool| pool.borrow_mut().push(ws));
        out[0]
    }

    fn partial(&self, i: usize) -> Option<Arc<dyn ExternalFunction>> {
        self.partials
            .get(i)?
            .get_or_init(|| self.make_partial(i))
            .clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::max_partial_error;

    fn orifice_like() -> ExprFunction {
        ExprFunction::new(
            "test.flow",
            &["pa", "pb", "Ta", "k"],
            &[
                ("dp", "pa - pb"),
                ("s", "noEvent(if dp >= 0 then 1 else -1)"),
                ("root", "regRoot(dp, 100)"),
            ],
            "k*root*sqrt(max(pa, pb)/Ta)*s*s + 0*k",
        )
        .unwrap()
    }

    #[test]
    fn value_matches_the_written_formula() {
        let f = orifice_like();
        let (pa, pb, ta, k) = (2.0e5, 1.5e5, 300.0, 1e-3);
        let dp: f64 = pa - pb;
        // regRoot(x, d) = x / (x^2 + d^2)^(1/4) (the regularized square root).
        let root = dp / (dp * dp + 100.0f64 * 100.0).powf(0.25);
        let expected = k * root * (pa / ta).sqrt();
        assert!((f.eval(&[pa, pb, ta, k]) - expected).abs() <= 1e-14 * expected.abs());
    }

    #[test]
    fn partials_and_second_partials_match_finite_differences() {
        let f = orifice_like();
        for args in [
            [2.0e5, 1.5e5, 300.0, 1e-3],
            [1.0e5, 1.2e5, 350.0, 2e-3],
            [1.0e5, 1.0e5 + 3.0, 280.0, 1e-3],
        ] {
            assert!(max_partial_error(&f, &args, 1e-12) < 1e-6, "{args:?}");
            for i in 0..4 {
                if let Some(p) = f.partial(i) {
                    assert!(
                        max_partial_error(p.as_ref(), &args, 1e-9) < 1e-5,
                        "d{i} {args:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn partials_are_built_once_and_zero_partials_are_none() {
        let f = ExprFunction::new("test.lin", &["x", "y"], &[], "3*x").unwrap();
        assert!(f.partial(1).is_none());
        let a = f.partial(0).unwrap();
        let b = f.partial(0).unwrap();
        assert!(Arc::ptr_eq(&a, &b));
        assert_eq!(a.eval(&[1.0, 2.0]), 3.0);
        assert_eq!(a.name(), "test.lin/dx");
    }

    #[test]
    fn nested_calls_through_an_arena() {
        // A call of the function inside another arena's program, twice in one expression: the
        // inner evaluations take their own workspaces.
        let f: Arc<dyn ExternalFunction> =
            Arc::new(ExprFunction::new("test.sq", &["x"], &[], "x*x").unwrap());
        let mut ar = Arena::new();
        let x = ar.sym(SymId(0));
        let c1 = ar.call(f.clone(), &[x]).unwrap();
        let c2 = ar.call(f, &[c1]).unwrap();
        let d = ar.diff(c2, SymId(0)).unwrap();
        let prog = Program::compile(
            &ar,
            &[c2, d],
            &mut |_| Some(Slot { bank: 0, index: 0 }),
            &RelationTable::default(),
        )
        .unwrap();
        let mut ws = prog.workspace();
        let mut out = [0.0; 2];
        let xb = [3.0];
        let banks: [&[f64]; 1] = [&xb];
        let ctx = EvalContext {
            banks: &banks,
            time: 0.0,
            relations: None,
        };
        prog.eval(&mut ws, &ctx, &mut out);
        assert_eq!(out, [81.0, 4.0 * 27.0]);
    }

    #[test]
    fn a_body_calls_another_function_by_name() {
        let sq: Arc<dyn ExternalFunction> =
            Arc::new(ExprFunction::new("t.sq", &["x"], &[], "x*x").unwrap());
        let f = ExprFunction::with_functions(
            "t.f",
            &["a", "b"],
            &[],
            "sq(a) + sq(b)",
            &[("sq", sq.clone())],
        )
        .unwrap();
        assert_eq!(f.eval(&[3.0, 4.0]), 25.0);
        assert_eq!(f.partial(1).unwrap().eval(&[3.0, 4.0]), 8.0);
        let e = ExprFunction::with_functions("t.g", &["a"], &[], "sq(a, a)", &[("sq", sq)])
            .unwrap_err();
        assert!(e.to_string().contains("takes 1 argument"), "{e}");
    }

    #[test]
    fn definition_errors_are_reported() {
        let e = ExprFunction::new("t.f", &["x"], &[], "x + yy").unwrap_err();
        assert!(matches!(&e, FunctionError::Parse { part, .. } if part == "output"));
        assert!(e.to_string().contains("unknown name `yy`"), "{e}");
        let e = ExprFunction::new("t.f", &["x", "x"], &[], "x").unwrap_err();
        assert!(matches!(e, FunctionError::Duplicate { .. }));
        let e = ExprFunction::new("t.f", &["x"], &[("x", "1")], "x").unwrap_err();
        assert!(matches!(e, FunctionError::Duplicate { .. }));
        let e = ExprFunction::new("t.f", &["x"], &[], "x*time").unwrap_err();
        assert!(matches!(e, FunctionError::ReadsTime { .. }));
        let e = ExprFunction::new("t.f", &["x"], &[], "der(x)").unwrap_err();
        assert!(e.to_string().contains("der()"), "{e}");
        let e = ExprFunction::new("t.f", &["x"], &[("a", "x +")], "a").unwrap_err();
        assert!(matches!(&e, FunctionError::Parse { part, .. } if part == "a"));
        let FunctionError::Parse { error, .. } = e else {
            unreachable!()
        };
        assert_eq!(error.span.start, 3, "{error:?}");
    }

    #[test]
    fn relations_inside_never_become_event_relations_of_the_caller() {
        let f: Arc<dyn ExternalFunction> =
            Arc::new(ExprFunction::new("t.step", &["x"], &[], "if x > 0 then x else 0").unwrap());
        let mut ar = Arena::new();
        let x = ar.sym(SymId(0));
        let c = ar.call(f.clone(), &[x]).unwrap();
        assert!(RelationTable::collect(&ar, &[c]).is_empty());
        assert_eq!(f.eval(&[2.0]), 2.0);
        assert_eq!(f.eval(&[-2.0]), 0.0);
    }
}
