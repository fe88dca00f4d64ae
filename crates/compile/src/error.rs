//! Compiler errors. Each names the netlist path it concerns so that the caller can attach the
//! source position, and carries a hint where one helps.

use t2t_domain::BuildError;

/// Where in the netlist an error points, so the facade can find its span.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// A component instance (`engine1.hpc`).
    Component(String),
    /// A parameter of an instance (`engine1.hpc`, `eta`).
    Param(String, String),
    /// A port path as written in a connection (`R1.p`).
    Port(String),
    /// An equation of a user-defined type instance (`P1`, equation index).
    Equation(String, u32),
    /// A model parameter (`R`).
    ModelParam(String),
    /// Nothing specific.
    None,
}

/// One equation named in a structural diagnostic.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EqRef {
    /// Component that wrote it (instance path; empty for connection equations).
    pub component: String,
    /// The equation as text.
    pub text: String,
    /// Where it is in the source, when known.
    pub anchor: Anchor,
}

/// A compile error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CompileError {
    /// Unknown component type.
    #[error("unknown component type `{type_name}` for `{path}`")]
    UnknownType {
        /// Instance path.
        path: String,
        /// The type as written.
        type_name: String,
        /// Closest known type.
        suggestion: Option<String>,
    },
    /// Unknown parameter of a component type.
    #[error("component `{path}` ({type_name}) has no parameter `{param}`")]
    UnknownParam {
        /// Instance path.
        path: String,
        /// Type.
        type_name: String,
        /// The parameter as written.
        param: String,
        /// Closest parameter name.
        suggestion: Option<String>,
        /// All parameter names.
        known: Vec<String>,
    },
    /// Wrong type or unparsable value of a parameter.
    #[error("parameter `{param}` of `{path}`: {message}")]
    BadParam {
        /// Instance path (or empty for model parameters).
        path: String,
        /// Parameter.
        param: String,
        /// What is wrong.
        message: String,
    },
    /// A required parameter is missing.
    #[error("component `{path}` ({type_name}) needs parameter `{param}`")]
    MissingParam {
        /// Instance path.
        path: String,
        /// Type.
        type_name: String,
        /// Parameter.
        param: String,
    },
    /// A component failed to build.
    #[error("component `{path}`: {error}")]
    Build {
        /// Instance path.
        path: String,
        /// The component's error.
        error: BuildError,
    },
    /// A connection names a port that does not exist.
    #[error("no port `{port}`")]
    UnknownPort {
        /// Port path as written.
        port: String,
        /// Closest existing port path.
        suggestion: Option<String>,
    },
    /// Ports of different domains connected.
    #[error("cannot connect `{a}` ({domain_a}) to `{b}` ({domain_b})")]
    DomainMismatch {
        /// First port.
        a: String,
        /// Its domain.
        domain_a: String,
        /// Second port.
        b: String,
        /// Its domain.
        domain_b: String,
    },
    /// Fluid ports with different media connected.
    #[error("cannot connect `{a}` (medium {medium_a}) to `{b}` (medium {medium_b})")]
    MediumMismatch {
        /// First port.
        a: String,
        /// Its medium.
        medium_a: String,
        /// Second port.
        b: String,
        /// Its medium.
        medium_b: String,
    },
    /// A signal input is driven by several outputs.
    #[error("signal input `{input}` is driven by {} outputs: {}", outputs.len(), outputs.join(", "))]
    MultipleDrivers {
        /// The input.
        input: String,
        /// The outputs.
        outputs: Vec<String>,
    },
    /// A connection set of signal ports has inputs but no output.
    #[error("signal inputs {} are connected to each other but to no output", inputs.join(", "))]
    NoDriver {
        /// The inputs.
        inputs: Vec<String>,
    },
    /// A signal input is not connected.
    #[error("signal input `{input}` is not connected")]
    UnconnectedInput {
        /// The input.
        input: String,
    },
    /// A port appears twice in connections where that is not allowed.
    #[error("port `{port}` is connected twice in the same connection set")]
    DuplicatePort {
        /// The port.
        port: String,
    },
    /// A model parameter expression is invalid.
    #[error("model parameter `{name}`: {message}")]
    ModelParam {
        /// Parameter.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// An equation of the model is malformed.
    #[error("equation `{text}` of `{component}`: {message}")]
    Equation {
        /// Component.
        component: String,
        /// Text.
        text: String,
        /// What is wrong.
        message: String,
        /// Where.
        anchor: Anchor,
    },
    /// Structurally over-determined: these equations constrain fewer variables than their number.
    #[error("the model is over-determined: {} equation(s) for {} unknown(s) in this subset", equations.len(), variables.len())]
    OverDetermined {
        /// The equations of the offending subset.
        equations: Vec<EqRef>,
        /// The variables they contain.
        variables: Vec<String>,
        /// Equation and unknown counts of the whole model.
        totals: (usize, usize),
    },
    /// Structurally under-determined: these variables are not determined by the equations.
    #[error("the model is under-determined: {} unknown(s) for {} equation(s) in this subset", variables.len(), equations.len())]
    UnderDetermined {
        /// The equations of the offending subset.
        equations: Vec<EqRef>,
        /// The variables.
        variables: Vec<String>,
        /// Equation and unknown counts of the whole model.
        totals: (usize, usize),
    },
    /// Index reduction or state selection failed.
    #[error("index reduction failed: {message}")]
    IndexReduction {
        /// What went wrong.
        message: String,
        /// Variables involved.
        variables: Vec<String>,
        /// Equations involved.
        equations: Vec<EqRef>,
    },
    /// The initial system is over-specified or inconsistent.
    #[error("inconsistent initial conditions: {message}")]
    Initialization {
        /// What went wrong.
        message: String,
        /// The conflicting equations.
        equations: Vec<EqRef>,
        /// Variables involved.
        variables: Vec<String>,
    },
    /// An internal invariant failed (a bug): reported, never a panic.
    #[error("internal compiler error: {0}")]
    Internal(String),
}

impl CompileError {
    /// Where in the netlist the error points.
    pub fn anchor(&self) -> Anchor {
        use CompileError as E;
        match self {
            E::UnknownType { path, .. } | E::MissingParam { path, .. } => {
                Anchor::Component(path.clone())
            }
            E::UnknownParam { path, param, .. } => Anchor::Param(path.clone(), param.clone()),
            E::BadParam { path, param, .. } => {
                if path.is_empty() {
                    Anchor::ModelParam(param.clone())
                } else {
                    Anchor::Param(path.clone(), param.clone())
                }
            }
            E::Build { path, error } => match error {
                BuildError::Equation { tag: Some(t), .. } => Anchor::Equation(path.clone(), *t),
                BuildError::InvalidParam { name, .. } | BuildError::ParamKind { name, .. } => {
                    Anchor::Param(path.clone(), name.clone())
                }
                _ => Anchor::Component(path.clone()),
            },
            E::UnknownPort { port, .. } => Anchor::Port(port.clone()),
            E::DomainMismatch { b, .. } | E::MediumMismatch { b, .. } => Anchor::Port(b.clone()),
            E::MultipleDrivers { input, .. } | E::UnconnectedInput { input } => {
                Anchor::Port(input.clone())
            }
            E::NoDriver { inputs } => Anchor::Port(inputs.first().cloned().unwrap_or_default()),
            E::DuplicatePort { port } => Anchor::Port(port.clone()),
            E::ModelParam { name, .. } => Anchor::ModelParam(name.clone()),
            E::Equation { anchor, .. } => anchor.clone(),
            E::OverDetermined { equations, .. }
            | E::UnderDetermined { equations, .. }
            | E::Initialization { equations, .. }
            | E::IndexReduction { equations, .. } => equations
                .iter()
                .map(|e| e.anchor.clone())
                .find(|a| *a != Anchor::None)
                .unwrap_or(Anchor::None),
            E::Internal(_) => Anchor::None,
        }
    }

    /// A hint for the user, if there is one.
    pub fn hint(&self) -> Option<String> {
        use CompileError as E;
        match self {
            E::UnknownType { suggestion: Some(s), .. } => Some(format!("did you mean `{s}`? `t2t list` shows every type")),
            E::UnknownType { .. } => Some("`t2t list` shows every component type".into()),
            E::UnknownParam { suggestion, known, type_name, .. } => Some(match suggestion {
                Some(s) => format!("did you mean `{s}`? `t2t info {type_name}` lists the parameters"),
                None => format!("{type_name} has parameters: {}", known.join(", ")),
            }),
            E::MissingParam { type_name, param, .. } => {
                Some(format!("add `\"{param}\": <value>` to params; `t2t info {type_name}` shows its unit and range"))
            }
            E::UnknownPort { suggestion: Some(s), .. } => Some(format!("did you mean `{s}`?")),
            E::DomainMismatch { .. } => Some("only ports of the same domain can be connected".into()),
            E::MediumMismatch { .. } => Some("fluid ports joined in one connection must carry the same medium; put a heat exchanger between different media".into()),
            E::MultipleDrivers { .. } => Some("connect each input to exactly one output; add the signals with an `Add` block".into()),
            E::UnconnectedInput { .. } => Some("connect it to a signal output, e.g. a `Constant`".into()),
            E::OverDetermined { .. } => Some("remove one of these equations, or free one of the variables (e.g. a prescribed value twice)".into()),
            E::UnderDetermined { .. } => Some("add an equation or connection that determines one of these variables (an unconnected port, a missing boundary?)".into()),
            _ => None,
        }
    }
}
