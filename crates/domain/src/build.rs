//! Building a component instance: the [`Component`] trait, the [`Builder`] a component writes its
//! variables and equations through, and the [`Sink`] the compiler implements to receive them.
//!
//! Components write equations as text in the syntax of `t2t_expr::parse` (`C*der(T) =
//! port.Q_flow`), the same syntax as user-defined RON components, so there is one way to state an
//! equation. Names in the text resolve, in order, to: local names made with [`Builder::var`] or
//! [`Builder::let_expr`], parameters, and port variables (`port.var`). `inStream(port.h_outflow)`
//! is the mixed inflowing value of a stream variable; functions registered with
//! [`Builder::function`] (media properties, tables) may be called by name.

use std::cell::RefCell;
use std::rc::Rc;
use std::sync::Arc;

use rustc_hash::FxHashMap;
use t2t_expr::parse::{self, Ast, AstKind, ParseError, Resolver};
use t2t_expr::{did_you_mean, Arena, ExprId, ExternalFunction, SymId};

use crate::decl::{ComponentDecl, ParamKind, StateSelect};

mod template;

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
    thread_local! {
        static STRINGS: RefCell<FxHashMap<Box<str>, Arc<str>>> =
            RefCell::new(FxHashMap::default());
        static EMPTY: Arc<str> = Arc::from("");
    }
    // Every `VarAttrs::new` asks for the empty doc: skip the table for it.
    if s.is_empty() {
        return EMPTY.with(Arc::clone);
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
/// `state_select:`), by local variable name; a later setting of a name replaces an earlier one.
///
/// An instance has a few at most, so they are kept as lists over one buffer of names, scanned
/// on lookup, and the compiler reuses one value from instance to instance ([`Self::clear`]):
/// no string or hash map per instance.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VarOverrides {
    /// All names, back to back.
    names: String,
    /// Start values: (start, end) of the name in `names`, and the value.
    start: Vec<(u32, u32, f64)>,
    /// Variables whose start value is fixed.
    fixed: Vec<(u32, u32)>,
    /// State priorities.
    state_select: Vec<(u32, u32, StateSelect)>,
}

impl VarOverrides {
    /// Removes every override (keeping the buffers).
    pub fn clear(&mut self) {
        self.names.clear();
        self.start.clear();
        self.fixed.clear();
        self.state_select.clear();
    }

    /// Whether there are no overrides.
    pub fn is_empty(&self) -> bool {
        self.start.is_empty() && self.fixed.is_empty() && self.state_select.is_empty()
    }

    fn push_name(&mut self, name: &str) -> (u32, u32) {
        let start = self.names.len() as u32;
        self.names.push_str(name);
        (start, self.names.len() as u32)
    }

    fn name(&self, (start, end): (u32, u32)) -> &str {
        &self.names[start as usize..end as usize]
    }

    /// Sets the start value of `name`.
    pub fn set_start(&mut self, name: &str, value: f64) {
        let (a, b) = self.push_name(name);
        self.start.push((a, b, value));
    }

    /// Marks the start value of `name` fixed.
    pub fn add_fixed(&mut self, name: &str) {
        let r = self.push_name(name);
        self.fixed.push(r);
    }

    /// Sets the state priority of `name`.
    pub fn set_state_select(&mut self, name: &str, s: StateSelect) {
        let (a, b) = self.push_name(name);
        self.state_select.push((a, b, s));
    }

    /// The start value set for `name` (the last one).
    pub fn start(&self, name: &str) -> Option<f64> {
        self.start
            .iter()
            .rev()
            .find(|e| self.name((e.0, e.1)) == name)
            .map(|e| e.2)
    }

    /// Whether the start value of `name` is fixed.
    pub fn is_fixed(&self, name: &str) -> bool {
        self.fixed.iter().any(|&r| self.name(r) == name)
    }

    /// The state priority set for `name` (the last one).
    pub fn state_select(&self, name: &str) -> Option<StateSelect> {
        self.state_select
            .iter()
            .rev()
            .find(|e| self.name((e.0, e.1)) == name)
            .map(|e| e.2)
    }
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
    /// [`Sink::new_variable`] named `instance.name`, for a sink that can write the name without
    /// building it first (the default builds it).
    fn new_variable_at(&mut self, instance: &str, name: &str, attrs: VarAttrs) -> SymId {
        self.new_variable(format!("{instance}.{name}"), attrs)
    }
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

    /// The symbol of variable `var` (index in [`crate::Domain::variables`]) of port `port`
    /// (index in the declaration's ports) of the instance being built, for sinks that know where
    /// that instance's ports are: the builder then needs no `instance.port` path string and no
    /// lookup by name. `None` (the default) makes the builder use [`Sink::port_variable`].
    fn instance_port_variable(&mut self, _port: usize, _var: usize) -> Option<SymId> {
        None
    }

    /// `inStream` of stream variable `var` of port `port` of the instance being built (indices
    /// as in [`Sink::instance_port_variable`]), or `None` (the default) to use
    /// [`Sink::in_stream`] by path, which also reports a variable that is not a stream.
    fn instance_in_stream(&mut self, _port: usize, _var: usize) -> Option<ExprId> {
        None
    }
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
    locals: Locals,
    functions: Vec<(String, Arc<dyn ExternalFunction>)>,
    path_arc: Arc<str>,
    /// The equation templates of the declaration (see [`template`]), found on first use.
    templates: Option<Rc<RefCell<template::DeclTemplates>>>,
    /// Set when the sink cannot serve a template (no instance-indexed ports): every equation of
    /// the instance then takes the slow path directly.
    templates_off: bool,
    /// The names signature (local and function names) of the instance in its declaration's
    /// templates, as (generation of the templates, index), found once per set of names: cleared
    /// when a name is added (see [`template`]).
    signature: Option<(u32, u32)>,
}

/// The local names of one instance (variables and `let_expr` names) with their expressions, in
/// insertion order. An instance has a handful to a few dozen, so a linear scan over one string
/// buffer beats a hash map of owned keys; the buffers are reused from instance to instance
/// through a per-thread pool (see [`Builder::new`] and the `Drop` of [`Builder`]).
#[derive(Debug, Default)]
struct Locals {
    /// All names, concatenated.
    names: String,
    /// (start, end) of each name in `names`, and its expression.
    entries: Vec<(u32, u32, ExprId)>,
    /// Buffers of template replays, pooled with the names.
    scratch: template::Scratch,
}

impl Locals {
    fn name(&self, e: &(u32, u32, ExprId)) -> &str {
        &self.names[e.0 as usize..e.1 as usize]
    }

    fn position(&self, name: &str) -> Option<usize> {
        self.entries
            .iter()
            .position(|e| (e.1 - e.0) as usize == name.len() && self.name(e) == name)
    }

    fn get(&self, name: &str) -> Option<ExprId> {
        self.position(name).map(|i| self.entries[i].2)
    }

    /// Sets `name` to `e`, replacing an earlier binding of the same name; true if the name is
    /// new.
    fn insert(&mut self, name: &str, e: ExprId) -> bool {
        match self.position(name) {
            Some(i) => {
                self.entries[i].2 = e;
                false
            }
            None => {
                let start = self.names.len() as u32;
                self.names.push_str(name);
                self.entries.push((start, self.names.len() as u32, e));
                true
            }
        }
    }

    /// Whether the names are exactly those of [`Locals::signature`]'s `(names, ends)`.
    fn same_names(&self, names: &str, ends: &[u32]) -> bool {
        self.names == names
            && self.entries.len() == ends.len()
            && self.entries.iter().zip(ends).all(|(e, &end)| e.1 == end)
    }

    /// The names in order, as the concatenation and the end of each.
    fn signature(&self) -> (Box<str>, Box<[u32]>) {
        (
            self.names.as_str().into(),
            self.entries.iter().map(|e| e.1).collect(),
        )
    }

    fn names(&self) -> impl Iterator<Item = &str> {
        self.entries.iter().map(|e| self.name(e))
    }

    fn clear(&mut self) {
        self.names.clear();
        self.entries.clear();
    }
}

thread_local! {
    /// Cleared [`Locals`] buffers of finished builders, reused by the next ones.
    static LOCALS_POOL: RefCell<Vec<Locals>> = const { RefCell::new(Vec::new()) };
}

impl Drop for Builder<'_> {
    fn drop(&mut self) {
        let mut locals = std::mem::take(&mut self.locals);
        locals.clear();
        // `try_with`: a builder dropped while the thread shuts down simply frees its buffers.
        let _ = LOCALS_POOL.try_with(|p| p.borrow_mut().push(locals));
    }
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
        Self::with_path(sink, path, Arc::from(path), decl, params, overrides)
    }

    /// [`Builder::new`] with the path given as the shared text the equations' origins hold
    /// ([`EqOrigin::component`]): a sink that keeps the instance path itself shares one copy.
    pub fn new_shared(
        sink: &'a mut dyn Sink,
        path: &'a Arc<str>,
        decl: &'a ComponentDecl,
        params: &'a [ParamValue],
        overrides: &'a VarOverrides,
    ) -> Self {
        Self::with_path(sink, path, path.clone(), decl, params, overrides)
    }

    fn with_path(
        sink: &'a mut dyn Sink,
        path: &'a str,
        path_arc: Arc<str>,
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
            locals: LOCALS_POOL
                .try_with(|p| p.borrow_mut().pop())
                .ok()
                .flatten()
                .unwrap_or_default(),
            functions: Vec::new(),
            path_arc,
            templates: None,
            templates_off: false,
            signature: None,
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
        let integer = match self.param_value(name)? {
            ParamValue::Real { expr, .. } => return Ok(*expr),
            ParamValue::Integer(i) => *i,
            other => {
                return Err(BuildError::ParamKind {
                    name: name.into(),
                    found: kind_name(other),
                    expected: "real",
                })
            }
        };
        Ok(self.arena().constant(integer as f64))
    }

    /// The parameter values of the instance, in the order of the declaration's parameters.
    pub fn param_values(&self) -> &[ParamValue] {
        self.params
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
        let s = match self.port_indices(port, var) {
            Some((pi, k)) => self.sink.instance_port_variable(pi, k),
            None => None,
        };
        let s = match s {
            Some(s) => s,
            None => {
                let full = format!("{}.{}", self.path, port);
                self.sink
                    .port_variable(&full, var)
                    .map_err(BuildError::Other)?
            }
        };
        Ok(self.sym_expr_here(s))
    }

    /// The indices of port `port` in the declaration and of `var` among its domain's variables.
    fn port_indices(&self, port: &str, var: &str) -> Option<(usize, usize)> {
        let pi = self.decl.ports.iter().position(|p| p.name == port)?;
        let k = self.decl.ports[pi]
            .domain
            .variables()
            .iter()
            .position(|v| v.name == var)?;
        Some((pi, k))
    }

    /// `arena.sym(s)` (one read of the arena's dense symbol index).
    fn sym_expr_here(&mut self, s: SymId) -> ExprId {
        self.sink.arena().sym(s)
    }

    /// `inStream(port.var)`.
    ///
    /// # Errors
    /// If the port has no such stream variable.
    pub fn in_stream(&mut self, port: &str, var: &str) -> Result<ExprId, BuildError> {
        if let Some((pi, k)) = self.port_indices(port, var) {
            if let Some(e) = self.sink.instance_in_stream(pi, k) {
                return Ok(e);
            }
        }
        let full = format!("{}.{}", self.path, port);
        self.sink.in_stream(&full, var).map_err(BuildError::Other)
    }

    /// Creates a local variable `name` (full path `<instance>.<name>`), applying the netlist's
    /// overrides of start, fixed and state priority.
    pub fn var(&mut self, name: &str, mut attrs: VarAttrs) -> ExprId {
        if !self.overrides.is_empty() {
            if let Some(v) = self.overrides.start(name) {
                attrs.start = Some(v);
            }
            if self.overrides.is_fixed(name) {
                attrs.fixed = true;
            }
            if let Some(s) = self.overrides.state_select(name) {
                attrs.state_select = s;
            }
        }
        let s = self.sink.new_variable_at(self.path, name, attrs);
        let e = self.sym_expr_here(s);
        self.let_expr(name, e);
        e
    }

    /// Names an expression so that equation text can refer to it (no variable is created).
    pub fn let_expr(&mut self, name: &str, e: ExprId) {
        if self.locals.insert(name, e) {
            self.signature = None;
        }
    }

    /// The expression of a local name made with [`Builder::var`] or [`Builder::let_expr`].
    pub fn local(&self, name: &str) -> Option<ExprId> {
        self.locals.get(name)
    }

    /// Makes an external function callable by `name` in equation text.
    pub fn function(&mut self, name: &str, f: Arc<dyn ExternalFunction>) {
        match self.functions.iter_mut().find(|(n, _)| n == name) {
            Some(slot) => slot.1 = f,
            None => {
                self.functions.push((name.to_string(), f));
                self.signature = None;
            }
        }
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
        if let Some((ops, _)) = self.template(text, false) {
            if let Some(e) = self.replay(&ops) {
                return Ok(e);
            }
        }
        let wrap = |error| BuildError::Equation {
            text: text.to_string(),
            error,
            tag: None,
        };
        let ast = parse_expr_cached(text).map_err(wrap)?;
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
        if let Some((ops, shared_text)) = self.template(text, true) {
            if let Some(res) = self.replay(&ops) {
                self.add_equation(res, shared_text, tag, initial);
                return Ok(());
            }
        }
        let wrap = |error| BuildError::Equation {
            text: text.to_string(),
            error,
            tag,
        };
        let (eq, shared_text) = parse_cached(text).map_err(wrap)?;
        let mut arena = std::mem::take(self.sink.arena());
        let lhs = parse::lower(&mut arena, &eq.lhs, self);
        let rhs = lhs.and_then(|l| parse::lower(&mut arena, &eq.rhs, self).map(|r| (l, r)));
        *self.sink.arena() = arena;
        let (l, r) = rhs.map_err(wrap)?;
        let res = self.arena().sub(l, r);
        self.add_equation(res, shared_text, tag, initial);
        Ok(())
    }

    fn add_equation(&mut self, res: ExprId, text: Arc<str>, tag: Option<u32>, initial: bool) {
        let origin = EqOrigin {
            component: self.path_arc.clone(),
            text,
            tag,
        };
        if initial {
            self.sink.initial_equation(res, origin);
        } else {
            self.sink.equation(res, origin);
        }
    }

    fn known_names(&self) -> Vec<String> {
        let mut v: Vec<String> = self.locals.names().map(str::to_string).collect();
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
/// Also returns the text shared (as [`intern`] would), for the equations' origins, so that one
/// lookup serves both.
fn parse_cached(text: &str) -> Result<(Rc<parse::EquationAst>, Arc<str>), ParseError> {
    type Cache = FxHashMap<Box<str>, (Rc<parse::EquationAst>, Arc<str>)>;
    thread_local! {
        static CACHE: RefCell<Cache> = RefCell::new(FxHashMap::default());
    }
    CACHE.with(|c| {
        if let Some((ast, shared)) = c.borrow().get(text) {
            return Ok((ast.clone(), shared.clone()));
        }
        let ast = Rc::new(parse::parse_equation(text)?);
        let shared = intern(text);
        let mut cache = c.borrow_mut();
        if cache.len() > 100_000 {
            cache.clear();
        }
        cache.insert(text.into(), (ast.clone(), shared.clone()));
        Ok((ast, shared))
    })
}

/// [`parse_cached`] for expressions ([`Builder::expr`]): components name intermediate
/// expressions per instance (the gas orifice has 13), each parsed once per thread.
fn parse_expr_cached(text: &str) -> Result<Rc<Ast>, ParseError> {
    thread_local! {
        static CACHE: RefCell<FxHashMap<Box<str>, Rc<Ast>>> = RefCell::new(FxHashMap::default());
    }
    CACHE.with(|c| {
        if let Some(ast) = c.borrow().get(text) {
            return Ok(ast.clone());
        }
        let ast = Rc::new(parse::parse_expr(text)?);
        let mut cache = c.borrow_mut();
        if cache.len() > 100_000 {
            cache.clear();
        }
        cache.insert(text.into(), ast.clone());
        Ok(ast)
    })
}

/// Name resolution while the builder's arena is temporarily moved out (see
/// [`Builder::eq_text_tagged`]): the resolver receives the arena as an argument.
impl Resolver for Builder<'_> {
    fn name(&mut self, arena: &mut Arena, path: &str) -> Result<ExprId, String> {
        if let Some(e) = self.locals.get(path) {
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
            if let Some(pi) = self.decl.ports.iter().position(|p| p.name == port) {
                let p = &self.decl.ports[pi];
                let Some(k) = p.domain.variables().iter().position(|v| v.name == var) else {
                    let vars: Vec<&str> = p.domain.variables().iter().map(|v| v.name).collect();
                    return Err(format!(
                        "port `{port}` ({}) has no variable `{var}`; it has {}",
                        p.domain,
                        vars.join(", ")
                    ));
                };
                let s = match self.sink.instance_port_variable(pi, k) {
                    Some(s) => s,
                    None => {
                        let full = format!("{}.{}", self.path, port);
                        self.sink_port(&full, var)?
                    }
                };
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
                        std::mem::swap(self.sink.arena(), arena);
                        let fast = self
                            .port_indices(port, var)
                            .and_then(|(pi, k)| self.sink.instance_in_stream(pi, k));
                        let r = match fast {
                            Some(e) => Ok(e),
                            None => {
                                let full = format!("{}.{}", self.path, port);
                                self.sink.in_stream(&full, var)
                            }
                        };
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
        let Some(f) = self
            .functions
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, f)| f.clone())
        else {
            // An unknown name close to one of the component's functions is a typo of it (the
            // built-ins' own "did you mean" only knows the built-ins).
            if parse::is_builtin_function(name) {
                return None;
            }
            let close =
                t2t_expr::did_you_mean(name, self.functions.iter().map(|(n, _)| n.as_str()))?;
            return Some(Err(format!(
                "unknown function `{name}`; did you mean `{close}`?"
            )));
        };
        Some(parse::lower_call(arena, name, f, args, self))
    }
}

impl Builder<'_> {
    fn sink_port(&mut self, full: &str, var: &str) -> Result<SymId, String> {
        self.sink.port_variable(full, var)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locals_keep_insertion_order_and_replace_rebindings() {
        let mut a = Arena::new();
        let (x, y, z) = (a.sym(SymId(0)), a.sym(SymId(1)), a.sym(SymId(2)));
        let mut l = Locals::default();
        assert_eq!(l.get("T"), None);
        l.insert("T", x);
        l.insert("T_a", y);
        // A prefix or extension of a name is another name.
        assert_eq!(l.get("T"), Some(x));
        assert_eq!(l.get("T_a"), Some(y));
        assert_eq!(l.get("T_"), None);
        assert_eq!(l.get("T_ab"), None);
        l.insert("T", z);
        assert_eq!(l.get("T"), Some(z));
        assert_eq!(l.names().collect::<Vec<_>>(), ["T", "T_a"]);
        l.clear();
        assert_eq!(l.get("T"), None);
        assert_eq!(l.names().count(), 0);
    }

    #[test]
    fn overrides_take_the_last_setting_of_a_name() {
        let mut ov = VarOverrides::default();
        assert!(ov.is_empty());
        ov.set_start("T", 1.0);
        ov.set_start("T_a", 2.0);
        ov.set_start("T", 3.0);
        ov.add_fixed("p");
        ov.set_state_select("T", StateSelect::Prefer);
        ov.set_state_select("T", StateSelect::Never);
        assert_eq!(ov.start("T"), Some(3.0));
        assert_eq!(ov.start("T_a"), Some(2.0));
        assert_eq!(ov.start("T_"), None);
        assert!(ov.is_fixed("p") && !ov.is_fixed("T"));
        assert_eq!(ov.state_select("T"), Some(StateSelect::Never));
        assert_eq!(ov.state_select("p"), None);
        ov.clear();
        assert!(ov.is_empty());
        assert_eq!(ov.start("T"), None);
    }

    #[test]
    fn builders_reuse_cleared_locals() {
        struct Null(Arena, u32);
        impl Sink for Null {
            fn arena(&mut self) -> &mut Arena {
                &mut self.0
            }
            fn new_variable(&mut self, _path: String, _attrs: VarAttrs) -> SymId {
                self.1 += 1;
                SymId(self.1 - 1)
            }
            fn port_variable(&mut self, p: &str, _var: &str) -> Result<SymId, String> {
                Err(format!("no port `{p}`"))
            }
            fn in_stream(&mut self, p: &str, _var: &str) -> Result<ExprId, String> {
                Err(format!("no port `{p}`"))
            }
            fn derivative(&mut self, _s: SymId) -> Result<ExprId, String> {
                Err("no".into())
            }
            fn equation(&mut self, _r: ExprId, _o: EqOrigin) {}
            fn initial_equation(&mut self, _r: ExprId, _o: EqOrigin) {}
        }
        let decl = ComponentDecl::new("T", "test", "test");
        let ov = VarOverrides::default();
        let mut sink = Null(Arena::new(), 0);
        {
            let mut b = Builder::new(&mut sink, "a", &decl, &[], &ov);
            b.var("x", VarAttrs::new("m"));
            assert!(b.local("x").is_some());
        }
        // The next instance starts without the previous instance's names.
        let mut b = Builder::new(&mut sink, "b", &decl, &[], &ov);
        assert_eq!(b.local("x"), None);
        let e = b.expr("x").unwrap_err();
        assert!(e.to_string().contains("unknown name `x`"), "{e}");
    }

    #[test]
    fn parse_caches_share_trees_and_texts() {
        let (a, ta) = parse_cached("x = y + 1").unwrap();
        let (b, tb) = parse_cached("x = y + 1").unwrap();
        assert!(Rc::ptr_eq(&a, &b));
        assert!(Arc::ptr_eq(&ta, &tb));
        assert_eq!(&*ta, "x = y + 1");
        assert!(parse_cached("x = = 1").is_err());
        let e1 = parse_expr_cached("2*x").unwrap();
        let e2 = parse_expr_cached("2*x").unwrap();
        assert!(Rc::ptr_eq(&e1, &e2));
        assert_eq!(&*intern(""), "");
        assert!(Arc::ptr_eq(&intern("K"), &intern("K")));
    }
}
