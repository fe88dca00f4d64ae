//! Declarations: what a component type says about itself (ports, parameters, variables,
//! documentation), independent of any instance.

use std::fmt::Write;

use crate::port::{Domain, MediumSpec, PortDecl};

/// State selection priority of a variable, as Modelica's `StateSelect`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub enum StateSelect {
    /// Never a state.
    Never,
    /// Avoid as a state if possible.
    Avoid,
    /// Default priority.
    #[default]
    Default,
    /// Prefer as a state.
    Prefer,
    /// Must be a state.
    Always,
}

impl StateSelect {
    /// Parses the RON keyword (`never`, `avoid`, `default`, `prefer`, `always`).
    pub fn from_keyword(s: &str) -> Option<Self> {
        Some(match s {
            "never" => Self::Never,
            "avoid" => Self::Avoid,
            "default" => Self::Default,
            "prefer" => Self::Prefer,
            "always" => Self::Always,
            _ => return None,
        })
    }
}

/// The type of a parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamKind {
    /// A real number (may be given as an expression of model parameters).
    Real,
    /// An integer that changes structure (number of nodes...).
    Integer,
    /// Text, e.g. a medium name.
    Text,
    /// A list of reals (table breakpoints or values).
    List,
    /// A list of lists of reals (a 2-D table, row-major).
    Matrix,
}

/// A parameter's default.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamDefault {
    /// The parameter must be given.
    Required,
    /// A number.
    Number(f64),
    /// A text.
    Text(String),
    /// A list of numbers.
    List(Vec<f64>),
    /// A matrix of numbers.
    Matrix(Vec<Vec<f64>>),
}

/// Declaration of a parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamDecl {
    /// Name.
    pub name: String,
    /// Type.
    pub kind: ParamKind,
    /// SI unit (empty for dimensionless).
    pub unit: String,
    /// Default value.
    pub default: ParamDefault,
    /// Smallest valid value (reals and integers).
    pub min: Option<f64>,
    /// Largest valid value.
    pub max: Option<f64>,
    /// One-line meaning.
    pub doc: String,
}

impl ParamDecl {
    /// A real parameter with a default.
    pub fn real(name: &str, unit: &str, default: f64, doc: &str) -> Self {
        Self {
            name: name.into(),
            kind: ParamKind::Real,
            unit: unit.into(),
            default: ParamDefault::Number(default),
            min: None,
            max: None,
            doc: doc.into(),
        }
    }
    /// A real parameter that must be given.
    pub fn required(name: &str, unit: &str, doc: &str) -> Self {
        Self {
            default: ParamDefault::Required,
            ..Self::real(name, unit, 0.0, doc)
        }
    }
    /// An integer parameter.
    pub fn integer(name: &str, default: i64, doc: &str) -> Self {
        Self {
            kind: ParamKind::Integer,
            default: ParamDefault::Number(default as f64),
            ..Self::real(name, "", 0.0, doc)
        }
    }
    /// A text parameter.
    pub fn text(name: &str, default: &str, doc: &str) -> Self {
        Self {
            kind: ParamKind::Text,
            default: ParamDefault::Text(default.into()),
            ..Self::real(name, "", 0.0, doc)
        }
    }
    /// A list parameter.
    pub fn list(name: &str, unit: &str, default: Option<Vec<f64>>, doc: &str) -> Self {
        Self {
            kind: ParamKind::List,
            default: default.map_or(ParamDefault::Required, ParamDefault::List),
            ..Self::real(name, unit, 0.0, doc)
        }
    }
    /// A matrix parameter.
    pub fn matrix(name: &str, unit: &str, doc: &str) -> Self {
        Self {
            kind: ParamKind::Matrix,
            default: ParamDefault::Required,
            ..Self::real(name, unit, 0.0, doc)
        }
    }
    /// Sets the valid range.
    pub fn range(mut self, min: Option<f64>, max: Option<f64>) -> Self {
        self.min = min;
        self.max = max;
        self
    }
    /// Requires a value strictly above zero (as `min = 0` with the check `> 0`): the common case for
    /// physical sizes. Recorded as `min = f64::MIN_POSITIVE`.
    pub fn positive(self) -> Self {
        self.range(Some(f64::MIN_POSITIVE), None)
    }
}

/// Documentation of a component variable (its attributes live in [`crate::VarAttrs`] when it is
/// created; this is what `t2t info` shows).
#[derive(Clone, Debug, PartialEq)]
pub struct VarDoc {
    /// Name.
    pub name: String,
    /// SI unit.
    pub unit: String,
    /// One-line meaning.
    pub doc: String,
}

/// Everything a component type declares about itself.
#[derive(Clone, Debug, PartialEq)]
pub struct ComponentDecl {
    /// Type name as used in RON, e.g. `Resistor`.
    pub name: String,
    /// Category for listings, e.g. `electrical`.
    pub category: String,
    /// Documentation: first line is a summary; the rest may describe assumptions and
    /// validation.
    pub doc: String,
    /// Ports.
    pub ports: Vec<PortDecl>,
    /// Parameters.
    pub params: Vec<ParamDecl>,
    /// Main variables (for documentation and for `start`/`fixed` in RON).
    pub variables: Vec<VarDoc>,
    /// The equations as text, for documentation.
    pub equations: Vec<String>,
}

impl ComponentDecl {
    /// A declaration with no ports or parameters yet.
    pub fn new(name: &str, category: &str, doc: &str) -> Self {
        Self {
            name: name.into(),
            category: category.into(),
            doc: doc.into(),
            ports: Vec::new(),
            params: Vec::new(),
            variables: Vec::new(),
            equations: Vec::new(),
        }
    }
    /// Adds a port.
    pub fn port(mut self, p: PortDecl) -> Self {
        self.ports.push(p);
        self
    }
    /// Adds a parameter.
    pub fn param(mut self, p: ParamDecl) -> Self {
        self.params.push(p);
        self
    }
    /// Adds a documented variable.
    pub fn var(mut self, name: &str, unit: &str, doc: &str) -> Self {
        self.variables.push(VarDoc {
            name: name.into(),
            unit: unit.into(),
            doc: doc.into(),
        });
        self
    }
    /// Adds equations (documentation text).
    pub fn equations(mut self, eqs: &[&str]) -> Self {
        self.equations.extend(eqs.iter().map(|s| s.to_string()));
        self
    }

    /// The port named `name`.
    pub fn find_port(&self, name: &str) -> Option<&PortDecl> {
        self.ports.iter().find(|p| p.name == name)
    }

    /// The parameter named `name`.
    pub fn find_param(&self, name: &str) -> Option<&ParamDecl> {
        self.params.iter().find(|p| p.name == name)
    }

    /// The one-line summary.
    pub fn summary(&self) -> &str {
        self.doc.lines().next().unwrap_or("")
    }

    /// Documentation as Markdown, generated from the declaration (used by `t2t info` and
    /// `docs/components.md`).
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "### `{}` ({})\n", self.name, self.category);
        let _ = writeln!(s, "{}\n", self.doc.trim());
        if !self.ports.is_empty() {
            let _ = writeln!(s, "| port | domain | medium | meaning |\n|---|---|---|---|");
            for p in &self.ports {
                let medium = match &p.medium {
                    MediumSpec::None => "".to_string(),
                    MediumSpec::Fixed(m) => m.clone(),
                    MediumSpec::Param(m) => format!("param `{m}`"),
                };
                let _ = writeln!(
                    s,
                    "| `{}` | {} | {} | {} |",
                    p.name, p.domain, medium, p.doc
                );
            }
            s.push('\n');
        }
        if !self.params.is_empty() {
            let _ = writeln!(
                s,
                "| parameter | unit | default | range | meaning |\n|---|---|---|---|---|"
            );
            for p in &self.params {
                let default = match &p.default {
                    ParamDefault::Required => "required".to_string(),
                    ParamDefault::Number(v) => format!("{v}"),
                    ParamDefault::Text(t) => format!("\"{t}\""),
                    ParamDefault::List(v) => format!("{v:?}"),
                    ParamDefault::Matrix(_) => "matrix".to_string(),
                };
                let range = match (p.min, p.max) {
                    (None, None) => String::new(),
                    (Some(a), None) if a == f64::MIN_POSITIVE => "> 0".into(),
                    (Some(a), None) => format!(">= {a}"),
                    (None, Some(b)) => format!("<= {b}"),
                    (Some(a), Some(b)) => format!("[{a}, {b}]"),
                };
                let _ = writeln!(
                    s,
                    "| `{}` | {} | {} | {} | {} |",
                    p.name, p.unit, default, range, p.doc
                );
            }
            s.push('\n');
        }
        if !self.variables.is_empty() {
            let _ = writeln!(s, "| variable | unit | meaning |\n|---|---|---|");
            for v in &self.variables {
                let _ = writeln!(s, "| `{}` | {} | {} |", v.name, v.unit, v.doc);
            }
            s.push('\n');
        }
        if !self.equations.is_empty() {
            s.push_str("Equations:\n\n```text\n");
            for e in &self.equations {
                let _ = writeln!(s, "{e}");
            }
            s.push_str("```\n");
        }
        s
    }

    /// Ports of a domain.
    pub fn ports_of(&self, domain: Domain) -> impl Iterator<Item = &PortDecl> {
        self.ports.iter().filter(move |p| p.domain == domain)
    }
}
