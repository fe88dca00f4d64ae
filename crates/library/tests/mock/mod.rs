//! A mock [`Sink`] for building components without the compiler.
#![allow(dead_code)]

use std::collections::HashMap;
use std::sync::Arc;

use t2t_domain::{
    BuildError, Builder, Component, EqOrigin, ParamDefault, ParamKind, ParamValue, Sink, VarAttrs,
    VarOverrides,
};
use t2t_expr::{Arena, ExprId, SymId};

/// Collects what a component builds.
#[derive(Default)]
pub struct Mock {
    /// The expression arena.
    pub arena: Arena,
    /// Symbol names by index.
    pub names: Vec<String>,
    /// Local variables (full path, attributes, symbol).
    pub vars: Vec<(String, VarAttrs, SymId)>,
    /// Port variables by `path.port.var`.
    pub ports: HashMap<String, SymId>,
    /// In-stream placeholders by `path.port.var`.
    pub in_streams: HashMap<String, SymId>,
    /// Derivative symbols by the symbol differentiated.
    pub ders: HashMap<SymId, SymId>,
    /// Parameter symbols by name, with values.
    pub params: HashMap<String, (SymId, f64)>,
    /// Equations (residuals).
    pub equations: Vec<(ExprId, EqOrigin)>,
    /// Initial equations.
    pub initial_equations: Vec<(ExprId, EqOrigin)>,
}

impl Mock {
    fn new_sym(&mut self, name: String) -> SymId {
        self.names.push(name);
        SymId(self.names.len() as u32 - 1)
    }

    fn is_param(&self, s: SymId) -> bool {
        self.params.values().any(|(p, _)| *p == s)
    }

    /// Symbol by name (variable, port variable `inst.port.var`, `inStream(inst.port.var)`,
    /// `der(name)`, `param:name`).
    pub fn sym(&self, name: &str) -> SymId {
        SymId(
            self.names
                .iter()
                .position(|n| n == name)
                .unwrap_or_else(|| panic!("no symbol {name}; have {:?}", self.names))
                as u32,
        )
    }

    /// Evaluates `e` with named values; parameters default to their values.
    pub fn eval(&self, e: ExprId, values: &HashMap<String, f64>, time: f64) -> f64 {
        let mut f = |s: SymId| {
            let n = &self.names[s.0 as usize];
            if let Some(v) = values.get(n) {
                return *v;
            }
            if let Some(p) = n.strip_prefix("param:") {
                return self.params[p].1;
            }
            panic!("no value for {n}");
        };
        self.arena.eval(e, &mut f, time)
    }

    /// The residual of the equation whose text starts with `prefix`.
    pub fn equation(&self, prefix: &str) -> ExprId {
        self.equations
            .iter()
            .find(|(_, o)| o.text.starts_with(prefix))
            .unwrap_or_else(|| panic!("no equation starting {prefix}"))
            .0
    }
}

impl Sink for Mock {
    fn arena(&mut self) -> &mut Arena {
        &mut self.arena
    }
    fn new_variable(&mut self, path: String, attrs: VarAttrs) -> SymId {
        let s = self.new_sym(path.clone());
        self.vars.push((path, attrs, s));
        s
    }
    fn port_variable(&mut self, port_path: &str, var: &str) -> Result<SymId, String> {
        let key = format!("{port_path}.{var}");
        if let Some(&s) = self.ports.get(&key) {
            return Ok(s);
        }
        let s = self.new_sym(key.clone());
        self.ports.insert(key, s);
        Ok(s)
    }
    fn in_stream(&mut self, port_path: &str, var: &str) -> Result<ExprId, String> {
        let key = format!("{port_path}.{var}");
        let s = match self.in_streams.get(&key) {
            Some(&s) => s,
            None => {
                let s = self.new_sym(format!("inStream({key})"));
                self.in_streams.insert(key, s);
                s
            }
        };
        Ok(self.arena.sym(s))
    }
    fn derivative(&mut self, s: SymId) -> Result<ExprId, String> {
        if self.is_param(s) {
            return Ok(self.arena.zero());
        }
        let d = match self.ders.get(&s) {
            Some(&d) => d,
            None => {
                let d = self.new_sym(format!("der({})", self.names[s.0 as usize]));
                self.ders.insert(s, d);
                d
            }
        };
        Ok(self.arena.sym(d))
    }
    fn equation(&mut self, residual: ExprId, origin: EqOrigin) {
        self.equations.push((residual, origin));
    }
    fn initial_equation(&mut self, residual: ExprId, origin: EqOrigin) {
        self.initial_equations.push((residual, origin));
    }
}

/// A parameter override for [`build`].
#[derive(Clone, Debug)]
pub enum P {
    /// Real.
    R(f64),
    /// Integer.
    I(i64),
    /// Text.
    T(&'static str),
    /// List.
    L(Vec<f64>),
}

/// Builds `c` as instance `path` with default parameters, `required` fallbacks and `over`rides.
pub fn build(c: &Arc<dyn Component>, path: &str, over: &[(&str, P)]) -> Result<Mock, BuildError> {
    let decl = c.decl().clone();
    let mut m = Mock::default();
    let mut values = Vec::new();
    for p in &decl.params {
        let given = over
            .iter()
            .find(|(n, _)| *n == p.name)
            .map(|(_, v)| v.clone());
        let v = match given {
            Some(v) => v,
            None => match (&p.default, p.kind) {
                (ParamDefault::Number(x), ParamKind::Integer) => P::I(*x as i64),
                (ParamDefault::Number(x), _) => P::R(*x),
                (ParamDefault::Text(t), _) => P::T(Box::leak(t.clone().into_boxed_str())),
                (ParamDefault::List(l), _) => P::L(l.clone()),
                (ParamDefault::Required, ParamKind::List) => P::L(vec![0.0, 1.0, 2.0]),
                (ParamDefault::Required, _) => P::R(1.0),
                (ParamDefault::Matrix(_), _) => unreachable!("no matrix parameters yet"),
            },
        };
        values.push(match v {
            P::R(x) => {
                let s = m.new_sym(format!("param:{}", p.name));
                m.params.insert(p.name.clone(), (s, x));
                ParamValue::Real {
                    value: x,
                    expr: m.arena.sym(s),
                }
            }
            P::I(i) => ParamValue::Integer(i),
            P::T(t) => ParamValue::Text(t.to_string()),
            P::L(l) => ParamValue::List(l),
        });
    }
    let ov = VarOverrides::default();
    {
        let mut b = Builder::new(&mut m, path, &decl, &values, &ov);
        c.build(&mut b)?;
    }
    Ok(m)
}

/// Named values.
pub fn vals(v: &[(&str, f64)]) -> HashMap<String, f64> {
    v.iter().map(|(k, x)| (k.to_string(), *x)).collect()
}
