//! Instantiation: from a loaded netlist to a [`FlatModel`], with every problem reported as a
//! [`Diagnostic`] pointing at the netlist (file, path, line:col, hint).
//!
//! Model parameters are evaluated in file order (an expression may use earlier parameters of the
//! same file); a subsystem instance's `params` override its file's parameters and are evaluated
//! in the including file. Component parameters may be numbers or expressions of the model
//! parameters. `--set PATH=VALUE` overrides apply by full netlist path (`R` for a root model
//! parameter, `stage1.R` for a subsystem's, `R1.R` for a component's).

use std::collections::HashMap;
use std::sync::{Arc, OnceLock};

use rustc_hash::FxHashMap;
use t2t_domain::{
    Component, ComponentDecl, Domain, MediumSpec, ParamDecl, ParamDefault, ParamKind, ParamValue,
    PortDecl, Registry, StateSelect, TextComponent, VarAttrs, VarOverrides,
};
use t2t_expr::parse::{self, is_builtin_function, Resolver};
use t2t_expr::{Arena, ExprFunction, ExprId, ExternalFunction, FunctionError, SymId};
use t2t_netlist::{self as nl, codes, Code, Diagnostic, FileIdx, Netlist, Span, Value, ValueKind};

use crate::error::{Anchor, CompileError};
use crate::flat::{FlatModel, Flattener, PortRef, Role};

/// Diagnostic codes of the compiler (the netlist uses E00xx-E04xx).
pub mod compile_codes {
    use t2t_netlist::Code;
    /// Unknown component type.
    pub const UNKNOWN_TYPE: Code = Code::new("E0501", "unknown-type");
    /// Unknown parameter of a component type.
    pub const UNKNOWN_PARAM: Code = Code::new("E0502", "unknown-parameter");
    /// Wrong parameter type or value.
    pub const BAD_PARAM: Code = Code::new("E0503", "bad-parameter");
    /// Required parameter missing.
    pub const MISSING_PARAM: Code = Code::new("E0504", "missing-parameter");
    /// Parameter outside its valid range.
    pub const PARAM_RANGE: Code = Code::new("E0505", "parameter-out-of-range");
    /// A component failed to build (bad equation text...).
    pub const BUILD: Code = Code::new("E0506", "component-error");
    /// Unknown port in a connection.
    pub const UNKNOWN_PORT: Code = Code::new("E0601", "unknown-port");
    /// Domain mismatch.
    pub const DOMAIN_MISMATCH: Code = Code::new("E0602", "domain-mismatch");
    /// Medium mismatch.
    pub const MEDIUM_MISMATCH: Code = Code::new("E0603", "medium-mismatch");
    /// Signal input driven twice or not at all, or unconnected.
    pub const SIGNAL: Code = Code::new("E0604", "signal-connection");
    /// Port connected twice in one set.
    pub const DUPLICATE_PORT: Code = Code::new("E0605", "port-connected-twice");
    /// Over-determined system.
    pub const OVER_DETERMINED: Code = Code::new("E0701", "over-determined");
    /// Under-determined system.
    pub const UNDER_DETERMINED: Code = Code::new("E0702", "under-determined");
    /// Index reduction failed.
    pub const INDEX: Code = Code::new("E0703", "index-reduction");
    /// Inconsistent initial conditions.
    pub const INIT: Code = Code::new("E0704", "initialization");
    /// Bad --set override.
    pub const OVERRIDE: Code = Code::new("E0801", "bad-override");
    /// Internal error.
    pub const INTERNAL: Code = Code::new("E0999", "internal-error");
}

use compile_codes as cc;

/// Where things are in the source, to turn later [`CompileError`]s into diagnostics.
///
/// Port spans (of the paths in connections) are only kept when connecting failed: the errors of
/// the later stages point at components and equations, never at ports.
#[derive(Debug, Default, Clone)]
pub struct SpanIndex {
    /// Components and subsystem instances with their full paths, in instantiation order.
    /// The path is the instance's own shared copy ([`crate::InstanceInfo::path`]) when it built.
    components: Vec<(Arc<str>, ComponentSpans)>,
    /// Index in `components` by path, built on the first lookup: only diagnostics look
    /// components up, so a model that compiles never pays for hashing 1e5 paths.
    by_path: OnceLock<FxHashMap<Arc<str>, u32>>,
    /// Spans of the parameter values given in the netlist, with the parameter names by id in
    /// `param_names`; each component owns a range (see [`ComponentSpans::params`]).
    params: Vec<ParamSpan>,
    /// Parameter names by id: a model has few distinct ones, so the spans do not own a copy each.
    param_names: Vec<String>,
    param_ids: FxHashMap<String, u32>,
    /// Spans of the equations (then initial equations) of user-defined types, one list per type
    /// and file, shared by the type's instances.
    type_equations: Vec<Vec<Span>>,
    ports: FxHashMap<String, Span>,
    model_params: FxHashMap<String, Span>,
    root: Option<Span>,
}

/// The span of a parameter value given in the netlist, in 16 bytes (a [`Span`] and a name id
/// take 32; a large model gives a few per component).
#[derive(Debug, Clone, Copy)]
struct ParamSpan {
    name: u32,
    file: u32,
    start: u32,
    end: u32,
}

impl ParamSpan {
    /// `None` for a span beyond 4 GiB of text (then the component's span is used).
    fn new(name: u32, span: Span) -> Option<Self> {
        Some(Self {
            name,
            file: span.file.0,
            start: u32::try_from(span.start).ok()?,
            end: u32::try_from(span.end).ok()?,
        })
    }

    fn span(&self) -> Span {
        Span {
            file: nl::FileId(self.file),
            start: self.start as usize,
            end: self.end as usize,
        }
    }
}

/// What the [`SpanIndex`] knows about one component.
#[derive(Debug, Clone, Copy)]
struct ComponentSpans {
    span: Span,
    /// Range in [`SpanIndex::params`].
    params: (u32, u32),
    /// Index in [`SpanIndex::type_equations`] for an instance of a user-defined type.
    equations: Option<u32>,
}

impl SpanIndex {
    /// The component at `path` (the last recorded, should two share it).
    fn component(&self, path: &str) -> Option<&ComponentSpans> {
        let by_path = self.by_path.get_or_init(|| {
            let mut m = FxHashMap::default();
            m.reserve(self.components.len());
            for (i, (p, _)) in self.components.iter().enumerate() {
                m.insert(p.clone(), i as u32);
            }
            m
        });
        by_path.get(path).map(|&i| &self.components[i as usize].1)
    }

    fn span(&self, a: &Anchor) -> Option<Span> {
        match a {
            Anchor::Component(p) => self.component(p).map(|c| c.span),
            Anchor::Param(p, n) => self.component(p).map(|c| {
                // The last binding wins, as a map insert would.
                self.params[c.params.0 as usize..c.params.1 as usize]
                    .iter()
                    .rev()
                    .find(|p| self.param_names[p.name as usize] == *n)
                    .map_or(c.span, ParamSpan::span)
            }),
            Anchor::Port(p) => self.ports.get(p).copied().or_else(|| {
                let comp = p.rsplit_once('.').map_or(p.as_str(), |x| x.0);
                self.component(comp).map(|c| c.span)
            }),
            Anchor::Equation(p, t) => self.component(p).map(|c| {
                c.equations
                    .and_then(|u| self.type_equations[u as usize].get(*t as usize))
                    .copied()
                    .unwrap_or(c.span)
            }),
            Anchor::ModelParam(n) => self.model_params.get(n).copied(),
            Anchor::None => None,
        }
    }

    /// Records the span of a parameter value of the component being instantiated.
    fn push_param(&mut self, name: &str, span: Span) {
        let id = match self.param_ids.get(name) {
            Some(&id) => id,
            None => {
                let id = self.param_names.len() as u32;
                self.param_names.push(name.to_string());
                self.param_ids.insert(name.to_string(), id);
                id
            }
        };
        let Some(p) = ParamSpan::new(id, span) else {
            return;
        };
        self.params.push(p);
    }

    /// Records a component whose parameter spans are `params[first_param..]`.
    fn add_component(
        &mut self,
        path: Arc<str>,
        span: Span,
        first_param: usize,
        equations: Option<u32>,
    ) {
        let params = (first_param as u32, self.params.len() as u32);
        self.components.push((
            path,
            ComponentSpans {
                span,
                params,
                equations,
            },
        ));
        // A lookup before this component was recorded would have built the map without it.
        self.by_path.take();
    }

    /// A diagnostic for a compile error, pointing at the best known source position.
    pub fn diagnostic(&self, e: &CompileError) -> Diagnostic {
        use CompileError as E;
        let code = match e {
            E::UnknownType { .. } => cc::UNKNOWN_TYPE,
            E::UnknownParam { .. } => cc::UNKNOWN_PARAM,
            E::BadParam { .. } | E::ModelParam { .. } => cc::BAD_PARAM,
            E::MissingParam { .. } => cc::MISSING_PARAM,
            E::Build { .. } | E::Equation { .. } => cc::BUILD,
            E::UnknownPort { .. } => cc::UNKNOWN_PORT,
            E::DomainMismatch { .. } => cc::DOMAIN_MISMATCH,
            E::MediumMismatch { .. } => cc::MEDIUM_MISMATCH,
            E::MultipleDrivers { .. } | E::NoDriver { .. } | E::UnconnectedInput { .. } => {
                cc::SIGNAL
            }
            E::DuplicatePort { .. } => cc::DUPLICATE_PORT,
            E::OverDetermined { .. } => cc::OVER_DETERMINED,
            E::UnderDetermined { .. } => cc::UNDER_DETERMINED,
            E::IndexReduction { .. } => cc::INDEX,
            E::Initialization { .. } => cc::INIT,
            E::Internal(_) => cc::INTERNAL,
        };
        let anchor = e.anchor();
        let span = self.span(&anchor).or(self.root).unwrap_or_default();
        let mut d = Diagnostic::error(code, e.to_string(), span).with_hint_opt(e.hint());
        let path = match &anchor {
            Anchor::Component(p)
            | Anchor::Param(p, _)
            | Anchor::Port(p)
            | Anchor::Equation(p, _) => Some(p.clone()),
            Anchor::ModelParam(n) => Some(n.clone()),
            Anchor::None => None,
        };
        if let Some(p) = path {
            d = d.with_path(p);
        }
        match e {
            E::OverDetermined {
                equations,
                variables,
                totals,
            }
            | E::UnderDetermined {
                equations,
                variables,
                totals,
            } => {
                for eq in equations {
                    let where_ = if eq.component.is_empty() {
                        "connection".to_string()
                    } else {
                        eq.component.clone()
                    };
                    match self.span(&eq.anchor) {
                        Some(s) if s != span => {
                            d = d.with_label(s, format!("{} ({where_})", eq.text))
                        }
                        _ => d = d.with_note(format!("equation of {where_}: {}", eq.text)),
                    }
                }
                d = d.with_note(if variables.is_empty() {
                    "variables: none left: every variable of these equations is already fixed by other equations (constants or aliases)".to_string()
                } else {
                    format!("variables: {}", variables.join(", "))
                });
                d = d.with_note(format!(
                    "the whole model has {} equations for {} unknowns",
                    totals.0, totals.1
                ));
            }
            E::IndexReduction {
                equations,
                variables,
                ..
            }
            | E::Initialization {
                equations,
                variables,
                ..
            } => {
                for eq in equations {
                    let where_ = if eq.component.is_empty() {
                        "connection".to_string()
                    } else {
                        eq.component.clone()
                    };
                    d = d.with_note(format!("equation of {where_}: {}", eq.text));
                }
                if !variables.is_empty() {
                    d = d.with_note(if variables.is_empty() {
                    "variables: none left: every variable of these equations is already fixed by other equations (constants or aliases)".to_string()
                } else {
                    format!("variables: {}", variables.join(", "))
                });
                }
            }
            _ => {}
        }
        d
    }
}

/// Model-level information that later stages need.
#[derive(Debug, Clone, Default)]
pub struct ModelInfo {
    /// Root experiment settings.
    pub experiment: Option<nl::Experiment>,
    /// Subsystem/component paths initialized in steady state (`""` = whole model).
    pub steady_state: Vec<String>,
    /// Graph of instances for `t2t graph`: (path, type or file (shared by the instances of
    /// one), is subsystem).
    pub instances: Vec<(String, Arc<str>, bool)>,
}

/// A component type as a file's instances use it: the component, the user type of the file it
/// comes from (the first of that name, for equation spans) and that type's entry in
/// `SpanIndex::type_equations` once an instance built.
type ResolvedType<'a> = (Arc<dyn Component>, Option<&'a nl::UserType>, Option<u32>);

struct Ctx<'a> {
    net: &'a Netlist,
    reg: &'a Registry,
    set: &'a [(String, f64)],
    used_set: Vec<bool>,
    free: &'a [String],
    used_free: Vec<bool>,
    flat: Flattener,
    diags: Vec<Diagnostic>,
    index: SpanIndex,
    info: ModelInfo,
    /// Initial equations of model files: (prefix, equation).
    initial: Vec<(String, nl::Equation)>,
    /// The files whose connections were recorded, in order: the spans of the connection ends,
    /// in the order the flattener stores them, are those of these files' connection paths (for
    /// the diagnostics of connection errors; a list of spans would cost 24 bytes per end).
    conn_files: Vec<FileIdx>,
    /// Reused for the full path of each component parameter.
    param_path: String,
    /// Reused for the variable overrides of each component.
    overrides: VarOverrides,
    /// Reused for the parameter values of each component.
    values: Vec<ParamValue>,
}

/// Instantiates a loaded netlist with the component types of `reg` and parameter overrides
/// `set`.
///
/// Returns the flat model (when no error was found), every diagnostic, the span index for later
/// errors, and model-level information.
pub fn instantiate(
    net: &Netlist,
    reg: &Registry,
    set: &[(String, f64)],
) -> (Option<FlatModel>, Vec<Diagnostic>, SpanIndex, ModelInfo) {
    instantiate_with(net, reg, set, &[])
}

/// [`instantiate`] with free (trimmed) parameters: each listed component parameter becomes an
/// unknown constant in time, determined at initialization (see `t2t::CompileOptions::free`).
pub fn instantiate_with(
    net: &Netlist,
    reg: &Registry,
    set: &[(String, f64)],
    free: &[String],
) -> (Option<FlatModel>, Vec<Diagnostic>, SpanIndex, ModelInfo) {
    // The lists that grow by a component (or a parameter, or a connection end) reserved once:
    // counted over the files, as if each were instantiated once.
    let components: usize = net.files.iter().map(|f| f.components.len()).sum();
    let mut ctx = Ctx {
        net,
        reg,
        set,
        used_set: vec![false; set.len()],
        free,
        used_free: vec![false; free.len()],
        flat: Flattener::with_capacity(components),
        diags: Vec::new(),
        index: SpanIndex::default(),
        info: ModelInfo::default(),
        initial: Vec::new(),
        conn_files: Vec::new(),
        param_path: String::new(),
        overrides: VarOverrides::default(),
        values: Vec::new(),
    };
    let params: usize = net
        .files
        .iter()
        .flat_map(|f| &f.components)
        .map(|c| c.params.len())
        .sum();
    ctx.index.components.reserve(components);
    ctx.index.params.reserve(params);
    ctx.info.instances.reserve(components);
    let root = net.root_file();
    ctx.index.root = Some(root.span);
    ctx.info.experiment = root.experiment.clone();
    ctx.info.steady_state = root.steady_state.iter().map(|s| s.value.clone()).collect();
    ctx.file(net.root, "", &HashMap::new());
    for (i, used) in ctx.used_set.iter().enumerate() {
        if !used {
            let (path, _) = &ctx.set[i];
            let known = ctx.known_paths();
            let hint = nl::did_you_mean(path, known.iter().map(String::as_str))
                .map(|s| format!("did you mean `{s}`?"))
                .unwrap_or_else(|| "use the full netlist path of a parameter, e.g. `R1.R` or a model parameter name".into());
            ctx.diags.push(
                Diagnostic::error(
                    cc::OVERRIDE,
                    format!("--set {path}: no parameter with this path"),
                    root.span,
                )
                .with_hint(hint),
            );
        }
    }
    for (i, used) in ctx.used_free.iter().enumerate() {
        if !used {
            ctx.diags.push(
                Diagnostic::error(
                    cc::OVERRIDE,
                    format!(
                        "free parameter `{}`: no real component parameter with this path",
                        ctx.free[i]
                    ),
                    root.span,
                )
                .with_hint("free parameters are component parameters by full path, e.g. `valve.A`"),
            );
        }
    }
    let initial = std::mem::take(&mut ctx.initial);
    let Ctx {
        flat,
        mut diags,
        mut index,
        info,
        conn_files,
        ..
    } = ctx;
    if diags.iter().any(Diagnostic::is_error) {
        return (None, diags, index, info);
    }
    let (mut m, errors) = flat.finish_parts();
    if errors.is_empty() {
        add_initial_equations(&mut m, &initial, net, &mut diags);
        if diags.iter().any(Diagnostic::is_error) {
            (None, diags, index, info)
        } else {
            (Some(m), diags, index, info)
        }
    } else {
        // The first span given for each port path, now that they are needed.
        let conn_spans = conn_files
            .iter()
            .filter_map(|&f| net.file(f))
            .flat_map(|f| &f.connections)
            .flat_map(|c| &c.paths)
            .map(|p| p.span);
        for (end, span) in m.connections.ends().zip(conn_spans) {
            let path = match end {
                Ok(i) => m.ports[i as usize].path.as_str(),
                Err(p) => p,
            };
            if !index.ports.contains_key(path) {
                index.ports.insert(path.to_string(), span);
            }
        }
        diags.extend(errors.iter().map(|e| index.diagnostic(e)));
        (None, diags, index, info)
    }
}

struct Names<'a> {
    vars: &'a FxHashMap<String, SymId>,
    prefix: &'a str,
}

impl Resolver for Names<'_> {
    fn name(&mut self, arena: &mut Arena, path: &str) -> Result<ExprId, String> {
        let full = format!("{}{}", self.prefix, path);
        match self.vars.get(&full) {
            Some(&s) => Ok(arena.sym(s)),
            None => {
                let hint = nl::did_you_mean(&full, self.vars.keys().map(String::as_str));
                Err(match hint {
                    Some(h) => format!("unknown variable `{full}`; did you mean `{h}`?"),
                    None => format!("unknown variable `{full}`"),
                })
            }
        }
    }
    fn der(&mut self, _arena: &mut Arena, _s: SymId) -> Result<ExprId, String> {
        Err(
            "der() is not allowed in model-level initial equations; write them on the component"
                .into(),
        )
    }
}

fn add_initial_equations(
    m: &mut FlatModel,
    eqs: &[(String, nl::Equation)],
    net: &Netlist,
    diags: &mut Vec<Diagnostic>,
) {
    if eqs.is_empty() {
        return;
    }
    let vars: FxHashMap<String, SymId> = m
        .syms
        .iter()
        .enumerate()
        .filter(|(_, s)| !matches!(s.role, Role::Derivative { .. }))
        .map(|(i, _)| (m.name(SymId(i as u32)).to_string(), SymId(i as u32)))
        .collect();
    for (prefix, eq) in eqs {
        let res = parse::parse_equation(&eq.text).and_then(|ast| {
            let mut r = Names {
                vars: &vars,
                prefix,
            };
            let l = parse::lower(&mut m.arena, &ast.lhs, &mut r)?;
            let rr = parse::lower(&mut m.arena, &ast.rhs, &mut r)?;
            Ok(m.arena.sub(l, rr))
        });
        match res {
            Ok(r) => m.initial_equations.push(crate::flat::FlatEquation {
                residual: r,
                origin: t2t_domain::EqOrigin {
                    component: prefix.trim_end_matches('.').into(),
                    text: eq.text.as_str().into(),
                    tag: None,
                },
            }),
            Err(e) => {
                let span = eq.span.range_within_string(
                    &net.sources,
                    e.span.start,
                    e.span.end.max(e.span.start + 1),
                );
                diags.push(Diagnostic::error(
                    codes::BAD_EQUATION,
                    format!("initial equation `{}`: {}", eq.text, e.message),
                    span,
                ));
            }
        }
    }
}

fn value_kind_name(v: &Value) -> &'static str {
    match v.kind {
        ValueKind::Number(_) => "number",
        ValueKind::Bool(_) => "bool",
        ValueKind::Str(_) => "string",
        ValueKind::List(_) => "list",
    }
}

impl Ctx<'_> {
    fn known_paths(&self) -> Vec<String> {
        let m = self.flat.model();
        m.syms
            .iter()
            .enumerate()
            .filter(|(_, s)| matches!(s.role, Role::Parameter { .. }))
            .map(|(i, _)| m.name(SymId(i as u32)).to_string())
            .chain(self.index.model_params.keys().cloned())
            .collect()
    }

    fn override_for(&mut self, path: &str) -> Option<f64> {
        let i = self.set.iter().position(|(p, _)| p == path)?;
        self.used_set[i] = true;
        Some(self.set[i].1)
    }

    /// Evaluates a number or an expression string in the scope of `env`.
    fn eval_value(&self, v: &Value, env: &HashMap<String, f64>) -> Result<f64, (Span, String)> {
        match &v.kind {
            ValueKind::Number(x) => Ok(*x),
            ValueKind::Bool(b) => Ok(f64::from(u8::from(*b))),
            ValueKind::Str(text) => eval_text(text, env).map_err(|(s, e, m)| {
                (
                    v.span
                        .range_within_string(&self.net.sources, s, e.max(s + 1)),
                    m,
                )
            }),
            ValueKind::List(_) => Err((
                v.span,
                "expected a number or an expression, found a list".into(),
            )),
        }
    }

    /// Instantiates file `idx` under `prefix`; returns the ports it exposes, by name.
    fn file(
        &mut self,
        idx: FileIdx,
        prefix: &str,
        overrides: &HashMap<String, f64>,
    ) -> FxHashMap<String, PortRef> {
        let net = self.net;
        let Some(file) = net.file(idx) else {
            return FxHashMap::default();
        };
        // Model parameters.
        let mut env: HashMap<String, f64> = HashMap::new();
        for p in &file.parameters {
            let path = format!("{prefix}{}", p.name.value);
            self.index.model_params.insert(path.clone(), p.name.span);
            let value = if let Some(v) = self.override_for(&path) {
                v
            } else if let Some(&v) = overrides.get(&p.name.value) {
                v
            } else {
                match self.eval_value(&p.value, &env) {
                    Ok(v) => v,
                    Err((span, m)) => {
                        self.diags.push(
                            Diagnostic::error(
                                cc::BAD_PARAM,
                                format!("model parameter `{}`: {m}", p.name.value),
                                span,
                            )
                            .with_path(path.clone()),
                        );
                        continue;
                    }
                }
            };
            env.insert(p.name.value.clone(), value);
        }
        // Functions of this file, then its user-defined types (which may call them).
        let functions = self.functions(file, prefix);
        let mut local_types: FxHashMap<&str, Arc<dyn Component>> = FxHashMap::default();
        for ut in &file.types {
            let mut tc = self.user_type(ut, prefix);
            tc.functions.clone_from(&functions);
            local_types.insert(ut.name.value.as_str(), Arc::new(tc));
        }
        // Component types by name, resolved once per file.
        let mut types: FxHashMap<&str, ResolvedType<'_>> = FxHashMap::default();
        // This file's built components by index in `file.components`: their first port and
        // type, so that connection ends resolve to port indices without building path strings.
        // The loader already found the component each connection path names
        // (`PortPath::component`); a map by name is only made for paths without that index.
        let mut built: Vec<Option<(u32, Arc<dyn Component>)>> = vec![None; file.components.len()];
        let mut by_name: Option<FxHashMap<&str, u32>> = None;
        // Components.
        let mut exposed: FxHashMap<&str, FxHashMap<String, PortRef>> = FxHashMap::default();
        for (ci, c) in file.components.iter().enumerate() {
            let mut path = String::with_capacity(prefix.len() + c.name.value.len());
            path.push_str(prefix);
            path.push_str(&c.name.value);
            let first_param = self.index.params.len();
            match &c.kind {
                Some(nl::ComponentKind::File {
                    file: Some(sub),
                    path: fpath,
                }) => {
                    let mut sub_over = HashMap::new();
                    for b in &c.params {
                        match self.eval_value(&b.value, &env) {
                            Ok(v) => {
                                sub_over.insert(b.name.value.clone(), v);
                            }
                            Err((span, m)) => self.diags.push(
                                Diagnostic::error(
                                    cc::BAD_PARAM,
                                    format!("parameter `{}` of `{path}`: {m}", b.name.value),
                                    span,
                                )
                                .with_path(path.clone()),
                            ),
                        }
                    }
                    self.info.instances.push((
                        path.clone(),
                        t2t_domain::intern(&fpath.value),
                        true,
                    ));
                    let ports = self.file(*sub, &format!("{path}."), &sub_over);
                    exposed.insert(c.name.value.as_str(), ports);
                    self.index
                        .add_component(path.into(), c.name.span, first_param, None);
                }
                Some(nl::ComponentKind::File { file: None, .. }) | None => {
                    self.index
                        .add_component(path.into(), c.name.span, first_param, None);
                }
                Some(nl::ComponentKind::Type(t)) => {
                    self.info
                        .instances
                        .push((path.clone(), t2t_domain::intern(&t.value), false));
                    let resolved = match types.get(t.value.as_str()) {
                        Some(r) => Some(r.clone()),
                        None => {
                            let comp = match local_types.get(t.value.as_str()) {
                                Some(tc) => Some(tc.clone()),
                                None => self.reg.get(&t.value).cloned(),
                            };
                            comp.map(|comp| {
                                let ut = file.types.iter().find(|u| u.name.value == t.value);
                                let r = (comp, ut, None);
                                types.insert(t.value.as_str(), r.clone());
                                r
                            })
                        }
                    };
                    let Some((comp, ut, eqs)) = resolved else {
                        let names: Vec<&str> = self
                            .reg
                            .names()
                            .chain(local_types.keys().copied())
                            .collect();
                        let hint = nl::did_you_mean(&t.value, names.iter().copied())
                            .map(|s| format!("did you mean `{s}`? `t2t list` shows every type"))
                            .unwrap_or_else(|| "`t2t list` shows every component type".into());
                        self.diags.push(
                            Diagnostic::error(
                                cc::UNKNOWN_TYPE,
                                format!("unknown component type `{}`", t.value),
                                t.span,
                            )
                            .with_path(path.clone())
                            .with_hint(hint),
                        );
                        self.index
                            .add_component(path.into(), c.name.span, first_param, None);
                        continue;
                    };
                    let first_port = self.flat.model().ports.len() as u32;
                    let n_instances = self.flat.model().instances.len();
                    let ok = self.instance(c, ut, &path, comp.as_ref(), &env);
                    // The instance's copy of its path, if the flattener made one.
                    let shared = match self.flat.model().instances.get(n_instances) {
                        Some(i) => i.path.clone(),
                        None => Arc::from(path),
                    };
                    // Remember equation spans of user types for later structural diagnostics.
                    let equations = match (ok, ut) {
                        (true, Some(ut)) => Some(eqs.unwrap_or_else(|| {
                            let spans = ut
                                .equations
                                .iter()
                                .chain(&ut.initial_equations)
                                .map(|e| e.span)
                                .collect();
                            self.index.type_equations.push(spans);
                            let id = (self.index.type_equations.len() - 1) as u32;
                            if let Some(r) = types.get_mut(t.value.as_str()) {
                                r.2 = Some(id);
                            }
                            id
                        })),
                        _ => None,
                    };
                    self.index
                        .add_component(shared, c.name.span, first_param, equations);
                    if ok {
                        built[ci] = Some((first_port, comp));
                    }
                }
            }
        }
        // Connections.
        if !file.connections.is_empty() {
            self.conn_files.push(idx);
        }
        let ends: usize = file.connections.iter().map(|c| c.paths.len()).sum();
        self.flat.reserve_connections(file.connections.len(), ends);
        // One buffer for the ends of every connection of the file, not a vector per connection.
        let mut ports = Vec::new();
        for conn in &file.connections {
            for p in &conn.paths {
                ports.push(Self::resolve_port(
                    p,
                    prefix,
                    &exposed,
                    &built,
                    &mut by_name,
                    file,
                ));
            }
            self.flat.connect_refs(ports.drain(..));
        }
        for e in &file.initial_equations {
            self.initial.push((prefix.to_string(), e.clone()));
        }
        // Ports this file exposes.
        let mut out = FxHashMap::default();
        for pa in &file.ports {
            let end = Self::resolve_port(&pa.target, prefix, &exposed, &built, &mut by_name, file);
            out.insert(pa.name.value.clone(), end);
        }
        out
    }

    /// A connection end `text` of the file instantiated under `prefix`: a port exposed by a
    /// subsystem, a port of a component of this file by index, or else the full path, looked up
    /// (and reported if unknown) when connecting.
    ///
    /// `built` holds the built components by index in `file.components`; `by_name` is the
    /// index of the built components by name, made on the first path that needs it (one the
    /// loader did not resolve, see [`nl::PortPath::component`]).
    fn resolve_port<'f>(
        pp: &nl::PortPath,
        prefix: &str,
        exposed: &FxHashMap<&str, FxHashMap<String, PortRef>>,
        built: &[Option<(u32, Arc<dyn Component>)>],
        by_name: &mut Option<FxHashMap<&'f str, u32>>,
        file: &'f nl::ModelFile,
    ) -> PortRef {
        let text = pp.text.as_str();
        if let Some((head, rest)) = text.split_once('.') {
            if let Some(ports) = exposed.get(head) {
                if let Some(end) = ports.get(rest) {
                    return end.clone();
                }
            }
            // The loader's index names the component called `head` (it is only set when the
            // path's first segment has no indices, i.e. is all of `head`).
            let ci = match pp.component {
                Some(ci) => Some(ci as usize),
                None => by_name
                    .get_or_insert_with(|| {
                        // As a map filled in component order: the last of equal names wins.
                        let mut m = FxHashMap::default();
                        for (i, b) in built.iter().enumerate() {
                            if b.is_some() {
                                m.insert(file.components[i].name.value.as_str(), i as u32);
                            }
                        }
                        m
                    })
                    .get(head)
                    .map(|&i| i as usize),
            };
            // `prefix + head + "." + rest` is this port's path, so the port found here is the one
            // the full path names.
            if let Some((first, comp)) = ci.and_then(|ci| built.get(ci)?.as_ref()) {
                if let Some(j) = comp.decl().ports.iter().position(|p| p.name == rest) {
                    return PortRef::Port(first + j as u32);
                }
            }
        }
        PortRef::Path(format!("{prefix}{text}"))
    }

    /// The functions of `file`, each defined (parsed, compiled) once; a definition that fails is
    /// reported at its text and left out, so calls of it report an unknown function as well.
    fn functions(
        &mut self,
        file: &nl::ModelFile,
        prefix: &str,
    ) -> Vec<(String, Arc<dyn ExternalFunction>)> {
        let mut out: Vec<(String, Arc<dyn ExternalFunction>)> = Vec::new();
        for f in &file.functions {
            let fname = f.name.value.as_str();
            let path = format!("{prefix}functions.{fname}");
            let report = |ctx: &mut Self, message: String, span: Span| {
                ctx.diags
                    .push(Diagnostic::error(cc::BUILD, message, span).with_path(path.clone()));
            };
            if is_builtin_function(fname) {
                report(
                    self,
                    format!("function `{fname}` has the name of a built-in function"),
                    f.name.span,
                );
                continue;
            }
            let Some(output) = &f.output else {
                continue; // reported by the netlist loader
            };
            let inputs: Vec<&str> = f.inputs.iter().map(|i| i.value.as_str()).collect();
            let lets: Vec<(&str, &str)> = f
                .intermediates
                .iter()
                .map(|(n, e)| (n.value.as_str(), e.value.as_str()))
                .collect();
            let callable: Vec<(&str, Arc<dyn ExternalFunction>)> =
                out.iter().map(|(n, g)| (n.as_str(), g.clone())).collect();
            // The name identifies the function in the arena: qualified by its file, so equal
            // names in two files stay two functions, and the same file included twice defines
            // the same function twice (hash-consed to one).
            let qualified = format!("{}::{fname}", self.net.sources.name(file.file));
            match ExprFunction::with_functions(&qualified, &inputs, &lets, &output.value, &callable)
            {
                Ok(g) => out.push((fname.to_string(), Arc::new(g))),
                Err(e) => {
                    let span = match &e {
                        FunctionError::Parse { part, error, .. } => {
                            let text = if part == "output" {
                                Some(output)
                            } else {
                                f.intermediates
                                    .iter()
                                    .find(|(n, _)| &n.value == part)
                                    .map(|(_, t)| t)
                            };
                            text.map_or(f.name.span, |t| {
                                t.span.range_within_string(
                                    &self.net.sources,
                                    error.span.start,
                                    error.span.end.max(error.span.start + 1),
                                )
                            })
                        }
                        FunctionError::Duplicate { .. } => f.name.span,
                        FunctionError::ReadsTime { .. } => output.span,
                    };
                    let message = e.to_string().replace(&qualified, fname);
                    report(self, message, span);
                }
            }
        }
        out
    }

    fn user_type(&mut self, ut: &nl::UserType, prefix: &str) -> TextComponent {
        let doc = ut.doc.as_ref().map_or_else(
            || format!("user-defined type {}", ut.name.value),
            |d| d.value.clone(),
        );
        let mut decl = ComponentDecl::new(&ut.name.value, "user", &doc);
        for p in &ut.ports {
            let domain = p
                .domain
                .as_ref()
                .and_then(|d| Domain::from_keyword(d.value.as_str()))
                .unwrap_or(Domain::SignalIn);
            let mut pd = PortDecl::new(
                &p.name.value,
                domain,
                p.doc.as_ref().map_or("", |d| d.value.as_str()),
            );
            if let Some(m) = &p.medium {
                pd.medium = MediumSpec::Fixed(m.value.clone());
            }
            decl.ports.push(pd);
        }
        for p in &ut.parameters {
            let default = p.default.as_ref().and_then(Value::as_number);
            let unit = p.unit.as_ref().map_or("", |u| u.value.as_str());
            let mut pd = match default {
                Some(v) => ParamDecl::real(
                    &p.name.value,
                    unit,
                    v,
                    p.doc.as_ref().map_or("", |d| d.value.as_str()),
                ),
                None => ParamDecl::required(
                    &p.name.value,
                    unit,
                    p.doc.as_ref().map_or("", |d| d.value.as_str()),
                ),
            };
            pd.min = p.min.as_ref().and_then(Value::as_number);
            pd.max = p.max.as_ref().and_then(Value::as_number);
            decl.params.push(pd);
        }
        let mut variables = Vec::new();
        for v in &ut.variables {
            let mut a = VarAttrs::new(v.unit.as_ref().map_or("", |u| u.value.as_str()));
            a.start = v.start.as_ref().and_then(Value::as_number);
            a.fixed = v.fixed.as_ref().is_some_and(|f| f.value);
            a.nominal = v.nominal.as_ref().and_then(Value::as_number);
            a.min = v.min.as_ref().and_then(Value::as_number);
            a.max = v.max.as_ref().and_then(Value::as_number);
            a.state_select = v
                .state_select
                .as_ref()
                .map_or(StateSelect::Default, |s| state_select(s.value));
            decl = decl.var(
                &v.name.value,
                &a.unit,
                v.doc.as_ref().map_or("", |d| d.value.as_str()),
            );
            variables.push((v.name.value.clone(), a));
        }
        decl.equations = ut.equations.iter().map(|e| e.text.clone()).collect();
        let _ = prefix;
        TextComponent {
            decl,
            variables,
            equations: ut.equations.iter().map(|e| e.text.clone()).collect(),
            initial_equations: ut
                .initial_equations
                .iter()
                .map(|e| e.text.clone())
                .collect(),
            functions: Vec::new(),
        }
    }

    /// Instantiates component `c` at `path`; returns whether it built (its diagnostics, if
    /// any, are pushed either way).
    fn instance(
        &mut self,
        c: &nl::Component,
        user_type: Option<&nl::UserType>,
        path: &str,
        comp: &dyn Component,
        env: &HashMap<String, f64>,
    ) -> bool {
        let decl = comp.decl();
        let mut ok = true;
        // Symbols of this instance (its parameters, ports and variables) are created from here on.
        let first_sym = self.flat.model().syms.len();
        // Unknown parameters.
        for b in &c.params {
            self.index.push_param(&b.name.value, b.value.span);
            if decl.find_param(&b.name.value).is_none() {
                let names: Vec<&str> = decl.params.iter().map(|p| p.name.as_str()).collect();
                let hint = match nl::did_you_mean(&b.name.value, names.iter().copied()) {
                    Some(s) => format!(
                        "did you mean `{s}`? `t2t info {}` lists the parameters",
                        decl.name
                    ),
                    None if names.is_empty() => format!("{} has no parameters", decl.name),
                    None => format!("{} has parameters: {}", decl.name, names.join(", ")),
                };
                self.diags.push(
                    Diagnostic::error(
                        cc::UNKNOWN_PARAM,
                        format!(
                            "component `{path}` ({}) has no parameter `{}`",
                            decl.name, b.name.value
                        ),
                        b.name.span,
                    )
                    .with_path(path.to_string())
                    .with_hint(hint),
                );
                ok = false;
            }
        }
        let mut values = std::mem::take(&mut self.values);
        values.clear();
        // One buffer for every parameter's full path: the flattener copies the name into its
        // table, so a string per parameter (millions in a large model) would only be freed.
        let mut full = std::mem::take(&mut self.param_path);
        for p in &decl.params {
            let given = c.params.iter().find(|b| b.name.value == p.name);
            full.clear();
            full.push_str(path);
            full.push('.');
            full.push_str(&p.name);
            match self.param_value(p, given, &full, env, c.name.span) {
                Some(v) => values.push(v),
                None => ok = false,
            }
        }
        self.param_path = full;
        // Variable overrides (into the buffers of the previous instance's).
        let mut ov = std::mem::take(&mut self.overrides);
        ov.clear();
        for b in &c.start {
            match self.eval_value(&b.value, env) {
                Ok(v) => {
                    ov.set_start(&b.name.value, v);
                }
                Err((span, m)) => {
                    self.diags.push(Diagnostic::error(
                        cc::BAD_PARAM,
                        format!("start value of `{path}.{}`: {m}", b.name.value),
                        span,
                    ));
                    ok = false;
                }
            }
        }
        for f in &c.fixed {
            ov.add_fixed(&f.value);
        }
        for (n, s) in &c.state_select {
            ov.set_state_select(&n.value, state_select(s.value));
        }
        if !ok {
            self.overrides = ov;
            self.values = values;
            return false;
        }
        let built = self.flat.add_instance(path, comp, &values, &ov);
        self.overrides = ov;
        self.values = values;
        if let Err(e) = built {
            let span = match &e {
                t2t_domain::BuildError::Equation {
                    tag: Some(t),
                    error,
                    ..
                } => Self::equation_span(user_type, *t as usize).map(|s| {
                    s.range_within_string(
                        &self.net.sources,
                        error.span.start,
                        error.span.end.max(error.span.start + 1),
                    )
                }),
                t2t_domain::BuildError::InvalidParam { name, .. }
                | t2t_domain::BuildError::ParamKind { name, .. } => c
                    .params
                    .iter()
                    .find(|b| &b.name.value == name)
                    .map(|b| b.value.span),
                _ => None,
            }
            .unwrap_or(c.name.span);
            self.diags.push(
                Diagnostic::error(
                    cc::BUILD,
                    format!("component `{path}` ({}): {e}", decl.name),
                    span,
                )
                .with_path(path.to_string()),
            );
            return false;
        }
        // Unknown start/fixed names are a mistake worth reporting.
        // Only this instance's symbols (created since `first_sym`) carry its `path.` prefix; scanning
        // all symbols here made instantiation quadratic in the number of instances.
        if c.start.is_empty() {
            return true;
        }
        let names = &self.flat.model().names;
        let local = |i: usize| names.get(i)?.strip_prefix(path)?.strip_prefix('.');
        // Nearly always every name is known: look each one up by length and bytes first, and
        // list the instance's names only for a miss (as the hint's candidates).
        let is_known = |name: &str| {
            let want = path.len() + 1 + name.len();
            (first_sym..names.len())
                .any(|i| names.get(i).is_some_and(|n| n.len() == want) && local(i) == Some(name))
        };
        if c.start.iter().all(|b| is_known(&b.name.value)) {
            return true;
        }
        let known: Vec<&str> = (first_sym..names.len()).filter_map(local).collect();
        for b in &c.start {
            if !known.iter().any(|k| *k == b.name.value) {
                let hint = nl::did_you_mean(&b.name.value, known.iter().copied())
                    .map(|s| format!("did you mean `{s}`?"));
                self.diags.push(
                    Diagnostic::error(
                        cc::BAD_PARAM,
                        format!(
                            "`{path}` has no variable `{}` to give a start value",
                            b.name.value
                        ),
                        b.name.span,
                    )
                    .with_path(path.to_string())
                    .with_hint_opt(hint),
                );
            }
        }
        true
    }

    /// The span of equation `tag` of a user type (equations, then initial equations).
    fn equation_span(user_type: Option<&nl::UserType>, tag: usize) -> Option<Span> {
        let ut = user_type?;
        ut.equations
            .iter()
            .chain(&ut.initial_equations)
            .nth(tag)
            .map(|e| e.span)
    }

    fn param_value(
        &mut self,
        p: &ParamDecl,
        given: Option<&nl::Binding>,
        full: &str,
        env: &HashMap<String, f64>,
        comp_span: Span,
    ) -> Option<ParamValue> {
        let bad = |ctx: &mut Self, span: Span, code: Code, msg: String| {
            ctx.diags.push(
                Diagnostic::error(code, format!("parameter `{full}`: {msg}"), span)
                    .with_path(full.to_string()),
            );
        };
        let over = self.override_for(full);
        match p.kind {
            ParamKind::Real | ParamKind::Integer => {
                let value = if let Some(v) = over {
                    v
                } else if let Some(b) = given {
                    match self.eval_value(&b.value, env) {
                        Ok(v) => v,
                        Err((span, m)) => {
                            bad(self, span, cc::BAD_PARAM, m);
                            return None;
                        }
                    }
                } else {
                    match &p.default {
                        ParamDefault::Number(v) => *v,
                        _ => {
                            let d = Diagnostic::error(
                                cc::MISSING_PARAM,
                                format!(
                                    "component `{}` needs parameter `{}`",
                                    full.rsplit_once('.').map_or(full, |x| x.0),
                                    p.name
                                ),
                                comp_span,
                            )
                            .with_path(full.to_string())
                            .with_hint(format!(
                                "add `\"{}\": <value>` ({}) to params",
                                p.name,
                                if p.unit.is_empty() {
                                    "dimensionless".to_string()
                                } else {
                                    p.unit.clone()
                                }
                            ));
                            self.diags.push(d);
                            return None;
                        }
                    }
                };
                let span = given.map_or(comp_span, |b| b.value.span);
                if !value.is_finite() {
                    bad(
                        self,
                        span,
                        cc::PARAM_RANGE,
                        format!("value {value} is not finite"),
                    );
                    return None;
                }
                let below = p.min.is_some_and(|m| {
                    if m == f64::MIN_POSITIVE {
                        value <= 0.0
                    } else {
                        value < m
                    }
                });
                let above = p.max.is_some_and(|m| value > m);
                if below || above {
                    let range = match (p.min, p.max) {
                        (Some(a), None) if a == f64::MIN_POSITIVE => "> 0".to_string(),
                        (Some(a), None) => format!(">= {a}"),
                        (None, Some(b)) => format!("<= {b}"),
                        (Some(a), Some(b)) => format!("in [{a}, {b}]"),
                        _ => String::new(),
                    };
                    self.diags.push(
                        Diagnostic::error(
                            cc::PARAM_RANGE,
                            format!(
                                "parameter `{full}` = {value} is out of range: must be {range}"
                            ),
                            span,
                        )
                        .with_path(full.to_string())
                        .with_hint(format!("{} [{}]", p.doc, p.unit)),
                    );
                    return None;
                }
                if p.kind == ParamKind::Integer {
                    if value.fract() != 0.0 || value.abs() > 1e15 {
                        bad(
                            self,
                            span,
                            cc::BAD_PARAM,
                            format!("expected an integer, found {value}"),
                        );
                        return None;
                    }
                    return Some(ParamValue::Integer(value as i64));
                }
                let expr = match self.free.iter().position(|f| f == full) {
                    Some(i) => {
                        self.used_free[i] = true;
                        self.flat.add_free_parameter(full, value, &p.unit)
                    }
                    None => self.flat.add_parameter(full, value, &p.unit),
                };
                Some(ParamValue::Real { value, expr })
            }
            ParamKind::Text => match given {
                Some(b) => match &b.value.kind {
                    ValueKind::Str(s) => Some(ParamValue::Text(s.clone())),
                    _ => {
                        bad(
                            self,
                            b.value.span,
                            cc::BAD_PARAM,
                            format!("expected a string, found a {}", value_kind_name(&b.value)),
                        );
                        None
                    }
                },
                None => match &p.default {
                    ParamDefault::Text(t) => Some(ParamValue::Text(t.clone())),
                    _ => {
                        bad(self, comp_span, cc::MISSING_PARAM, "required".into());
                        None
                    }
                },
            },
            ParamKind::List => match given {
                Some(b) => match list_of_numbers(&b.value) {
                    Some(v) => Some(ParamValue::List(v)),
                    None => {
                        bad(
                            self,
                            b.value.span,
                            cc::BAD_PARAM,
                            format!(
                                "expected a list of numbers, found a {}",
                                value_kind_name(&b.value)
                            ),
                        );
                        None
                    }
                },
                None => match &p.default {
                    ParamDefault::List(v) => Some(ParamValue::List(v.clone())),
                    _ => {
                        bad(
                            self,
                            comp_span,
                            cc::MISSING_PARAM,
                            "required (a list of numbers)".into(),
                        );
                        None
                    }
                },
            },
            ParamKind::Matrix => match given {
                Some(b) => {
                    let rows = match &b.value.kind {
                        ValueKind::List(items) => items
                            .iter()
                            .map(list_of_numbers)
                            .collect::<Option<Vec<_>>>(),
                        _ => None,
                    };
                    match rows {
                        Some(r) if r.windows(2).all(|w| w[0].len() == w[1].len()) => {
                            Some(ParamValue::Matrix(r))
                        }
                        _ => {
                            bad(
                                self,
                                b.value.span,
                                cc::BAD_PARAM,
                                "expected a list of equally long lists of numbers".into(),
                            );
                            None
                        }
                    }
                }
                None => match &p.default {
                    ParamDefault::Matrix(v) => Some(ParamValue::Matrix(v.clone())),
                    _ => {
                        bad(
                            self,
                            comp_span,
                            cc::MISSING_PARAM,
                            "required (a matrix)".into(),
                        );
                        None
                    }
                },
            },
        }
    }
}

fn list_of_numbers(v: &Value) -> Option<Vec<f64>> {
    match &v.kind {
        ValueKind::List(items) => items.iter().map(Value::as_number).collect(),
        _ => None,
    }
}

fn state_select(s: nl::StateSelect) -> StateSelect {
    match s {
        nl::StateSelect::Always => StateSelect::Always,
        nl::StateSelect::Prefer => StateSelect::Prefer,
        nl::StateSelect::Default => StateSelect::Default,
        nl::StateSelect::Avoid => StateSelect::Avoid,
        nl::StateSelect::Never => StateSelect::Never,
    }
}

struct Env<'a>(&'a HashMap<String, f64>);

impl Resolver for Env<'_> {
    fn name(&mut self, arena: &mut Arena, path: &str) -> Result<ExprId, String> {
        match self.0.get(path) {
            Some(&v) => Ok(arena.constant(v)),
            None => {
                let hint = nl::did_you_mean(path, self.0.keys().map(String::as_str));
                Err(match hint {
                    Some(h) => format!("unknown parameter `{path}`; did you mean `{h}`?"),
                    None if self.0.is_empty() => {
                        format!("unknown parameter `{path}` (the model declares no parameters)")
                    }
                    None => format!("unknown parameter `{path}`"),
                })
            }
        }
    }
    fn der(&mut self, _arena: &mut Arena, _s: SymId) -> Result<ExprId, String> {
        Err("der() is not allowed in a parameter value".into())
    }
}

/// Evaluates a parameter expression; errors carry the byte range within the text.
fn eval_text(text: &str, env: &HashMap<String, f64>) -> Result<f64, (usize, usize, String)> {
    let ast = parse::parse_expr(text).map_err(|e| (e.span.start, e.span.end, e.message))?;
    let mut arena = Arena::new();
    let e = parse::lower(&mut arena, &ast, &mut Env(env))
        .map_err(|e| (e.span.start, e.span.end, e.message))?;
    let v = arena.eval(e, &mut |_| f64::NAN, 0.0);
    if v.is_finite() {
        Ok(v)
    } else {
        Err((0, text.len(), format!("`{text}` evaluates to {v}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(start: usize) -> Span {
        Span {
            start,
            end: start + 1,
            ..Span::default()
        }
    }

    #[test]
    fn span_index_finds_components_params_and_equations() {
        let mut ix = SpanIndex::default();
        ix.push_param("R", at(11));
        ix.add_component("R1".into(), at(10), 0, None);
        assert_eq!(ix.span(&Anchor::Component("R1".into())), Some(at(10)));
        // Recorded after a lookup built the path map: still found.
        ix.type_equations.push(vec![at(30), at(31)]);
        let first = ix.params.len();
        ix.push_param("R", at(21));
        ix.push_param("C", at(22));
        ix.push_param("R", at(23));
        ix.add_component("sub.R2".into(), at(20), first, Some(0));
        assert_eq!(ix.span(&Anchor::Component("sub.R2".into())), Some(at(20)));
        assert_eq!(
            ix.span(&Anchor::Param("R1".into(), "R".into())),
            Some(at(11))
        );
        // The last binding of a name wins; an unknown one falls back to the component.
        assert_eq!(
            ix.span(&Anchor::Param("sub.R2".into(), "R".into())),
            Some(at(23))
        );
        assert_eq!(
            ix.span(&Anchor::Param("sub.R2".into(), "C".into())),
            Some(at(22))
        );
        assert_eq!(
            ix.span(&Anchor::Param("R1".into(), "C".into())),
            Some(at(10))
        );
        assert_eq!(ix.span(&Anchor::Equation("sub.R2".into(), 1)), Some(at(31)));
        assert_eq!(ix.span(&Anchor::Equation("sub.R2".into(), 2)), Some(at(20)));
        assert_eq!(ix.span(&Anchor::Equation("R1".into(), 0)), Some(at(10)));
        // A port without a recorded span points at its component.
        assert_eq!(ix.span(&Anchor::Port("sub.R2.p".into())), Some(at(20)));
        assert_eq!(ix.span(&Anchor::Component("R3".into())), None);
    }
}
