//! Building a component instance: the [`Component`] trait, the [`Builder`] a component writes its
//! variables and equations through, and the [`Sink`] the compiler implements to receive them.
//!
//! Components write equations as text in the syntax of `t2t_expr::parse` (`C*der(T) =
//! port.Q_flow`), the same syntax as user-defined RON components, so there is one way to state an
//! equation. Names in the text resolve, in order, to: local names made with [`Builder::var`] or
//! [`Builder::let_expr`], parameters, and port variables (`port.var`). `inStream(port.h_outflow)`
//! is the mixed inflowing value of a stream variable; functions registered with
//! [`Builder::function`] (media properties, tables) may be called by name.

use std::collections::HashMap;
use std::sync::Arc;

use t2t_expr::parse::{self, Ast, AstKind, ParseError, Resolver};
use t2t_expr::{did_you_mean, Arena, ExprId, ExternalFunction, SymId};

use crate::decl::{ComponentDecl, ParamKind, StateSelect};

/// Attributes of a variable.
#[derive(Clone, Debug, PartialEq)]
pub struct VarAttrs {
    /// SI unit (interned: every variable with this unit shares one allocation).
    pub unit: Arc<str>,
    /// Start value (initial value for states, guess for algebraic unknowns).
    pub start: Option<f64>,
    /// Whether the start value is an initial equation (`x(t0) = start`).
    pub fixed: bool,
    /// Typical magnitude (scales Newton iterations and error tests).
    pub nominal: Option<f64>,
    /// Smallest physically valid value.
    pub min: Option<f64>,
    /// Largest physically valid value.
    pub max: Option<f64>,
    /// State selection priority.
    pub state_select: StateSelect,
    /// One-line meaning (interned).
    pub doc: Arc<str>,
}

/// A shared copy of `s`: equal texts (units, docs, equation texts) are stored once per thread,
/// so a model with 1e5 instances of a type does not hold 1e5 copies of each string.
pub fn intern(s: &str) -> Arc<str> {
    use std::cell::RefCell;
    thread_local! {
        static STRINGS: RefCell<HashMap<Box<str>, Arc<str>>> = RefCell::new(HashMap::new());
    }
    STRINGS.with(|t| {
        if let Some(a) = t.borrow().get(s) {
            return a.clone();
        }
        let a: Arc<str> = Arc::from(s);
        let mut t = t.borrow_mut();
        if t.len() > 1_000_000 {
            t.clear();
        }
        t.insert(s.into(), a.clone());
        a
    })
}

impl VarAttrs {
    /// Attributes with a unit and nothing else.
    pub fn new(unit: &str) -> Self {
        Self {
            unit: intern(unit),
            start: None,
            fixed: false,
            nominal: None,
            min: None,
            max: None,
            state_select: StateSelect::Default,
            doc: intern(""),
        }
    }
    /// Sets the start value (a guess).
    pub fn start(mut self, v: f64) -> Self {
        self.start = Some(v);
        self
    }
    /// Sets a fixed start value (an initial condition).
    pub fn fixed_start(mut self, v: f64) -> Self {
        self.start = Some(v);
        self.fixed = true;
        self
    }
    /// Sets the nominal value.
    pub fn nominal(mut self, v: f64) -> Self {
        self.nominal = Some(v);
        self
    }
    /// Sets the valid range.
    pub fn range(mut self, min: Option<f64>, max: Option<f64>) -> Self {
        self.min = min;
        self.max = max;
        self
    }
    /// Sets the state priority.
    pub fn state_select(mut self, s: StateSelect) -> Self {
        self.state_select = s;
        self
    }
    /// Sets the documentation.
    pub fn doc(mut self, d: &str) -> Self {
        self.doc = intern(d);
        self
    }
}

/// Overrides of variable attributes given by the netlist for one instance (`start:`, `fixed:`,
/// `state_select:`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VarOverrides {
    /// Start values by local variable name.
    pub start: HashMap<String, f64>,
    /// Variables whose start value is fixed.
    pub fixed: Vec<String>,
    /// State priorities by local variable name.
    pub state_select: HashMap<String, StateSelect>,
}

/// The value of one parameter of an instance, resolved by the compiler.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    /// A real: its numeric value and the expression (a parameter symbol) equations use.
    Real {
        /// Numeric value.
        value: f64,
        /// Expression standing for it in equations.
        expr: ExprId,
    },
    /// An integer.
    Integer(i64),
    /// A text.
    Text(String),
    /// A list of reals.
    List(Vec<f64>),
    /// A matrix of reals (rows).
    Matrix(Vec<Vec<f64>>),
}

/// Where an equation came from, for diagnostics.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EqOrigin {
    /// Instance path of the component, e.g. `engine1.hpc`.
    pub component: Arc<str>,
    /// The equation's text or a description.
    pub text: Arc<str>,
    /// A tag the compiler uses to find the source span (the index of the equation in a RON
    /// user-defined type), if any.
    pub tag: Option<u32>,
}

/// What the compiler provides to components while they build. Implemented by the compiler's
/// flattener; components never see it directly, only through [`Builder`].
pub trait Sink {
    /// The expression arena of the model.
    fn arena(&mut self) -> &mut Arena;
    /// Creates a variable named `path` (full netlist path) and returns its symbol.
    fn new_variable(&mut self, path: String, attrs: VarAttrs) -> SymId;
    /// The symbol of variable `var` of the port at full path `port_path`.
    fn port_variable(&mut self, port_path: &str, var: &str) -> Result<SymId, String>;
    /// `inStream(var)` at the port at `port_path`.
    fn in_stream(&mut self, port_path: &str, var: &str) -> Result<ExprId, String>;
    /// The time derivative of symbol `s` (a derivative symbol for a variable, zero for a
    /// parameter).
    fn derivative(&mut self, s: SymId) -> Result<ExprId, String>;
    /// Adds an equation `residual = 0`.
    fn equation(&mut self, residual: ExprId, origin: EqOrigin);
    /// Adds an initial equation `residual = 0` (holds at the start time only).
    fn initial_equation(&mut self, residual: ExprId, origin: EqOrigin);
}

/// Errors a component reports while building.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BuildError {
    /// A parameter the component reads was not declared.
    #[error("component reads undeclared parameter `{0}`")]
    UndeclaredParam(String),
    /// A parameter has another type than the component expects.
    #[error("parameter `{name}` is a {found}, expected a {expected}")]
    ParamKind {
        /// Parameter.
        name: String,
        /// What was found.
        found: &'static str,
        /// What the component expects.
        expected: &'static str,
    },
    /// A parameter value is outside what the component can build.
    #[error("parameter `{name}`: {message}")]
    InvalidParam {
        /// Parameter.
        name: String,
        /// Why.
        message: String,
    },
    /// An equation does not parse or names something unknown.
    #[error("in equation `{text}`: {error}")]
    Equation {
        /// The equation text.
        text: String,
        /// The parse or resolution error (span within `text`).
        error: ParseError,
        /// The tag of the equation (see [`EqOrigin::tag`]).
        tag: Option<u32>,
    },
    /// Anything else, with a message.
    #[error("{0}")]
    Other(String),
}

/// A component type: declares itself and builds instances.
pub trait Component: Send + Sync {
    /// The declaration (ports, parameters, documentation).
    fn decl(&self) -> &ComponentDecl;
    /// Writes the variables and equations of one instance.
    ///
    /// # Errors
    /// When the parameters do not allow building (see [`BuildError`]).
    fn build(&self, b: &mut Builder<'_>) -> Result<(), BuildError>;
}

/// The interface a component builds an instance through. See the module documentation.
pub struct Builder<'a> {
    sink: &'a mut dyn Sink,
    path: &'a str,
    decl: &'a ComponentDecl,
    params: &'a [ParamValue],
    overrides: &'a VarOverrides,
    locals: HashMap<String, ExprId>,
    functions: HashMap<String, Arc<dyn ExternalFunction>>,
    path_arc: Arc<str>,
}

fn kind_name(v: &ParamValue) -> &'static str {
    match v {
        ParamValue::Real { .. } => "real",
        ParamValue::Integer(_) => "integer",
        ParamValue::Text(_) => "text",
        ParamValue::List(_) => "list",
        ParamValue::Matrix(_) => "matrix",
    }
}

impl<'a> Builder<'a> {
    /// A builder for the instance at `path` of the type declared by `decl`, with parameter
    /// values in declaration order.
    pub fn new(
        sink: &'a mut dyn Sink,
        path: &'a str,
        decl: &'a ComponentDecl,
        params: &'a [ParamValue],
        overrides: &'a VarOverrides,
    ) -> Self {
        Self {
            sink,
            path,
            decl,
            params,
            overrides,
            locals: HashMap::new(),
            functions: HashMap::new(),
            path_arc: Arc::from(path),
        }
    }

    /// The instance path, e.g. `engine1.hpc`.
    pub fn path(&self) -> &str {
        self.path
    }

    /// The expression arena.
    pub fn arena(&mut self) -> &mut Arena {
        self.sink.arena()
    }

    fn param_value(&self, name: &str) -> Result<&ParamValue, BuildError> {
        let i = self
            .decl
            .params
            .iter()
            .position(|p| p.name == name)
            .ok_or_else(|| BuildError::UndeclaredParam(name.into()))?;
        self.params
            .get(i)
            .ok_or_else(|| BuildError::UndeclaredParam(name.into()))
    }

    /// A real (or integer) parameter as an expression.
    ///
    /// # Errors
    /// If undeclared or not a number.
    pub fn param(&mut self, name: &str) -> Result<ExprId, BuildError> {
        match self.param_value(name)?.clone() {
            ParamValue::Real { expr, .. } => Ok(expr),
            ParamValue::Integer(i) => Ok(self.arena().constant(i as f64)),
            other => Err(BuildError::ParamKind {
                name: name.into(),
                found: kind_name(&other),
                expected: "real",
            }),
        }
    }

    /// The numeric value of a real (or integer) parameter.
    ///
    /// # Errors
    /// If undeclared or not a number.
    pub fn value(&self, name: &str) -> Result<f64, BuildError> {
        match self.param_value(name)? {
            ParamValue::Real { value, .. } => Ok(*value),
            ParamValue::Integer(i) => Ok(*i as f64),
            other => Err(BuildError::ParamKind {
                name: name.into(),
                found: kind_name(other),
                expected: "real",
            }),
        }
    }

    /// An integer parameter.
    ///
    /// # Errors
    /// If undeclared or not an integer.
    pub fn integer(&self, name: &str) -> Result<i64, BuildError> {
        match self.param_value(name)? {
            ParamValue::Integer(i) => Ok(*i),
            other => Err(BuildError::ParamKind {
                name: name.into(),
                found: kind_name(other),
                expected: "integer",
            }),
        }
    }

    /// A text parameter.
    ///
    /// # Errors
    /// If undeclared or not text.
    pub fn text(&self, name: &str) -> Result<&str, BuildError> {
        match self.param_value(name)? {
            ParamValue::Text(t) => Ok(t),
            other => Err(BuildError::ParamKind {
                name: name.into(),
                found: kind_name(other),
                expected: "text",
            }),
        }
    }

    /// A list parameter.
    ///
    /// # Errors
    /// If undeclared or not a list.
    pub fn list(&self, name: &str) -> Result<&[f64], BuildError> {
        match self.param_value(name)? {
            ParamValue::List(v) => Ok(v),
            other => Err(BuildError::ParamKind {
                name: name.into(),
                found: kind_name(other),
                expected: "list",
            }),
        }
    }

    /// A matrix parameter (rows).
    ///
    /// # Errors
    /// If undeclared or not a matrix.
    pub fn matrix(&self, name: &str) -> Result<&[Vec<f64>], BuildError> {
        match self.param_value(name)? {
            ParamValue::Matrix(v) => Ok(v),
            other => Err(BuildError::ParamKind {
                name: name.into(),
                found: kind_name(other),
                expected: "matrix",
            }),
        }
    }

    /// The variable `var` of port `port` as an expression.
    ///
    /// # Errors
    /// If the component has no such port or the domain no such variable.
    pub fn port(&mut self, port: &str, var: &str) -> Result<ExprId, BuildError> {
        let full = format!("{}.{}", self.path, port);
        let s = self
            .sink
            .port_variable(&full, var)
            .map_err(BuildError::Other)?;
        Ok(self.arena().sym(s))
    }

    /// `inStream(port.var)`.
    ///
    /// # Errors
    /// If the port has no such stream variable.
    pub fn in_stream(&mut self, port: &str, var: &str) -> Result<ExprId, BuildError> {
        let full = format!("{}.{}", self.path, port);
        self.sink.in_stream(&full, var).map_err(BuildError::Other)
    }

    /// Creates a local variable `name` (full path `<instance>.<name>`), applying the netlist's
    /// overrides of start, fixed and state priority.
    pub fn var(&mut self, name: &str, mut attrs: VarAttrs) -> ExprId {
        if let Some(&v) = self.overrides.start.get(name) {
            attrs.start = Some(v);
        }
        if self.overrides.fixed.iter().any(|f| f == name) {
            attrs.fixed = true;
        }
        if let Some(&s) = self.overrides.state_select.get(name) {
            attrs.state_select = s;
        }
        let path = format!("{}.{}", self.path, name);
        let s = self.sink.new_variable(path, attrs);
        let e = self.arena().sym(s);
        self.locals.insert(name.to_string(), e);
        e
    }

    /// Names an expression so that equation text can refer to it (no variable is created).
    pub fn let_expr(&mut self, name: &str, e: ExprId) {
        self.locals.insert(name.to_string(), e);
    }

    /// The expression of a local name made with [`Builder::var`] or [`Builder::let_expr`].
    pub fn local(&self, name: &str) -> Option<ExprId> {
        self.locals.get(name).copied()
    }

    /// Makes an external function callable by `name` in equation text.
    pub fn function(&mut self, name: &str, f: Arc<dyn ExternalFunction>) {
        self.functions.insert(name.to_string(), f);
    }

    /// `der(e)` for a variable expression `e`.
    ///
    /// # Errors
    /// If `e` is not a variable.
    pub fn der(&mut self, e: ExprId) -> Result<ExprId, BuildError> {
        let s = self
            .arena()
            .as_sym(e)
            .ok_or_else(|| BuildError::Other("der() of a non-variable".into()))?;
        self.sink.derivative(s).map_err(BuildError::Other)
    }

    /// Adds the equation `lhs = rhs` described by `label`.
    pub fn eq(&mut self, lhs: ExprId, rhs: ExprId, label: &str) {
        let r = self.arena().sub(lhs, rhs);
        let origin = EqOrigin {
            component: self.path_arc.clone(),
            text: intern(label),
            tag: None,
        };
        self.sink.equation(r, origin);
    }

    /// Parses `text` (an equation `lhs = rhs`) and adds it.
    ///
    /// # Errors
    /// On a syntax error or an unknown name.
    pub fn eq_text(&mut self, text: &str) -> Result<(), BuildError> {
        self.eq_text_tagged(text, None, false)
    }

    /// Parses and adds several equations.
    ///
    /// # Errors
    /// On the first syntax error or unknown name.
    pub fn eqs(&mut self, texts: &[&str]) -> Result<(), BuildError> {
        for t in texts {
            self.eq_text(t)?;
        }
        Ok(())
    }

    /// Parses an expression in the component's namespace.
    ///
    /// # Errors
    /// On a syntax error or an unknown name.
    pub fn expr(&mut self, text: &str) -> Result<ExprId, BuildError> {
        let wrap = |error| BuildError::Equation {
            text: text.to_string(),
            error,
            tag: None,
        };
        let ast = parse::parse_expr(text).map_err(wrap)?;
        let mut arena = std::mem::take(self.sink.arena());
        let r = parse::lower(&mut arena, &ast, self);
        *self.sink.arena() = arena;
        r.map_err(wrap)
    }

    /// Parses `text` and adds it as an equation (or as an initial equation), remembering `tag`
    /// for diagnostics.
    ///
    /// # Errors
    /// On a syntax error or an unknown name.
    pub fn eq_text_tagged(
        &mut self,
        text: &str,
        tag: Option<u32>,
        initial: bool,
    ) -> Result<(), BuildError> {
        let wrap = |error| BuildError::Equation {
            text: text.to_string(),
            error,
            tag,
        };
        let eq = parse_cached(text).map_err(wrap)?;
        let mut arena = std::mem::take(self.sink.arena());
        let lhs = parse::lower(&mut arena, &eq.lhs, self);
        let rhs = lhs.and_then(|l| parse::lower(&mut arena, &eq.rhs, self).map(|r| (l, r)));
        *self.sink.arena() = arena;
        let (l, r) = rhs.map_err(wrap)?;
        let res = self.arena().sub(l, r);
        let origin = EqOrigin {
            component: self.path_arc.clone(),
            text: intern(text),
            tag,
        };
        if initial {
            self.sink.initial_equation(res, origin);
        } else {
            self.sink.equation(res, origin);
        }
        Ok(())
    }

    fn known_names(&self) -> Vec<String> {
        let mut v: Vec<String> = self.locals.keys().cloned().collect();
        v.extend(
            self.decl
                .params
                .iter()
                .filter(|p| p.kind == ParamKind::Real || p.kind == ParamKind::Integer)
                .map(|p| p.name.clone()),
        );
        for p in &self.decl.ports {
            for pv in p.domain.variables() {
                v.push(format!("{}.{}", p.name, pv.name));
            }
        }
        v
    }

    fn unknown(&self, what: &str, name: &str) -> String {
        let names = self.known_names();
        match did_you_mean(name, names.iter().map(String::as_str)) {
            Some(s) => format!("unknown {what} `{name}`; did you mean `{s}`?"),
            None => format!("unknown {what} `{name}`"),
        }
    }
}

/// Parses an equation, reusing the syntax tree of a text seen before on this thread: a model
/// with 1e5 instances of one component type parses each of its equations once, not 1e5 times.
fn parse_cached(text: &str) -> Result<std::rc::Rc<parse::EquationAst>, ParseError> {
    use std::cell::RefCell;
    use std::rc::Rc;
    thread_local! {
        static CACHE: RefCell<HashMap<String, Rc<parse::EquationAst>>> = RefCell::new(HashMap::new());
    }
    CACHE.with(|c| {
        if let Some(ast) = c.borrow().get(text) {
            return Ok(ast.clone());
        }
        let ast = Rc::new(parse::parse_equation(text)?);
        let mut cache = c.borrow_mut();
        if cache.len() > 100_000 {
            cache.clear();
        }
        cache.insert(text.to_string(), ast.clone());
        Ok(ast)
    })
}

/// Name resolution while the builder's arena is temporarily moved out (see
/// [`Builder::eq_text_tagged`]): the resolver receives the arena as an argument.
impl Resolver for Builder<'_> {
    fn name(&mut self, arena: &mut Arena, path: &str) -> Result<ExprId, String> {
        if let Some(&e) = self.locals.get(path) {
            return Ok(e);
        }
        if let Some(i) = self.decl.params.iter().position(|p| p.name == path) {
            return match &self.params[i] {
                ParamValue::Real { expr, .. } => Ok(*expr),
                ParamValue::Integer(v) => Ok(arena.constant(*v as f64)),
                other => Err(format!(
                    "parameter `{path}` is a {}, not a number",
                    kind_name(other)
                )),
            };
        }
        if let Some((port, var)) = path.rsplit_once('.') {
            if let Some(p) = self.decl.find_port(port) {
                if !p.domain.variables().iter().any(|v| v.name == var) {
                    let vars: Vec<&str> = p.domain.variables().iter().map(|v| v.name).collect();
                    return Err(format!(
                        "port `{port}` ({}) has no variable `{var}`; it has {}",
                        p.domain,
                        vars.join(", ")
                    ));
                }
                let full = format!("{}.{}", self.path, port);
                let s = self.sink_port(&full, var)?;
                return Ok(arena.sym(s));
            }
        }
        Err(self.unknown("name", path))
    }

    fn der(&mut self, arena: &mut Arena, s: SymId) -> Result<ExprId, String> {
        // The sink's arena is moved out into `arena`; put it back for the call.
        std::mem::swap(self.sink.arena(), arena);
        let r = self.sink.derivative(s);
        std::mem::swap(self.sink.arena(), arena);
        r
    }

    fn call(
        &mut self,
        arena: &mut Arena,
        name: &str,
        args: &[Ast],
    ) -> Option<Result<ExprId, String>> {
        if name == "inStream" {
            let r = match args {
                [Ast {
                    kind: AstKind::Path(p),
                    ..
                }] => match p.rsplit_once('.') {
                    Some((port, var)) if self.decl.find_port(port).is_some() => {
                        let full = format!("{}.{}", self.path, port);
                        std::mem::swap(self.sink.arena(), arena);
                        let r = self.sink.in_stream(&full, var);
                        std::mem::swap(self.sink.arena(), arena);
                        r
                    }
                    _ => Err(format!(
                        "inStream needs a port stream variable such as `port.h_outflow`, got `{p}`"
                    )),
                },
                _ => Err(
                    "inStream takes one argument, a port stream variable such as `port.h_outflow`"
                        .into(),
                ),
            };
            return Some(r);
        }
        let f = self.functions.get(name)?.clone();
        let mut v = Vec::with_capacity(args.len());
        for a in args {
            match parse::lower(arena, a, self) {
                Ok(e) => v.push(e),
                Err(e) => return Some(Err(e.message)),
            }
        }
        Some(arena.call(f, &v))
    }
}

impl Builder<'_> {
    fn sink_port(&mut self, full: &str, var: &str) -> Result<SymId, String> {
        self.sink.port_variable(full, var)
    }
}
