//! Connection semantics: from connection sets to equations.
//!
//! Ports joined by connections (transitively) form a connection set. For each set:
//! - *across* variables are equal: `p1.x = pk.x`;
//! - *flow* variables sum to zero: `sum pk.f = 0`;
//! - for each *stream* variable, `inStream(pk.s)` is the mix of what the other ports give,
//!   weighted by how much flows out of them into the junction:
//!   `inStream(pk.s) = sum_{j != k} w_j pj.s / sum_{j != k} w_j`, `w_j = pos(-pj.m_flow)`, with a
//!   smooth positive part `pos(x) = (x + sqrt(x^2 + eps^2))/2` so the mix stays defined at zero
//!   and reversed flow. For two ports this is exactly `inStream(p1.s) = p2.s`;
//! - a signal set has exactly one output, and every input equals it.
//!
//! An unconnected physical port has zero flow, and `inStream` of it is its own outflow value. An
//! unconnected signal input is an error.

use petgraph::unionfind::UnionFind;
use rustc_hash::FxHashMap;
use t2t_domain::{Domain, EqOrigin, VarKind};
use t2t_expr::{did_you_mean, ExprId};

use crate::error::CompileError;
use crate::flat::{FlatEquation, FlatModel};

/// The mass flow (kg/s) below which stream mixing regularizes: small against any flow of
/// interest, large against round-off.
pub const MIXING_EPS: f64 = 1e-7;

/// Generates all connection equations into `m`; returns every problem found.
pub fn connect(m: &mut FlatModel) -> Vec<CompileError> {
    let mut errors = Vec::new();
    let n = m.ports.len();
    let mut uf: UnionFind<usize> = UnionFind::new(n);
    let mut in_any = vec![false; n];
    let sets = std::mem::take(&mut m.connections);
    for set in &sets {
        let mut ids = Vec::with_capacity(set.len());
        for p in set {
            match m.port_index.get(p.as_str()) {
                Some(&i) => {
                    if ids.contains(&(i as usize)) {
                        errors.push(CompileError::DuplicatePort { port: p.clone() });
                    }
                    ids.push(i as usize);
                }
                None => {
                    let suggestion = did_you_mean(p, m.ports.iter().map(|q| q.path.as_str()))
                        .map(str::to_string);
                    errors.push(CompileError::UnknownPort {
                        port: p.clone(),
                        suggestion,
                    });
                }
            }
        }
        for w in ids.windows(2) {
            check_pair(m, w[0], w[1], &mut errors);
            uf.union(w[0], w[1]);
        }
        for &i in &ids {
            in_any[i] = true;
        }
    }
    m.connections = sets;
    if !errors.is_empty() {
        return errors;
    }
    let mut groups: FxHashMap<usize, Vec<usize>> = FxHashMap::default();
    let mut order = Vec::new();
    for (i, &connected) in in_any.iter().enumerate() {
        if connected {
            let r = uf.find(i);
            let g = groups.entry(r).or_default();
            if g.is_empty() {
                order.push(r);
            }
            g.push(i);
        } else {
            unconnected(m, i, &mut errors);
        }
    }
    for r in order {
        let g = groups.remove(&r).unwrap_or_default();
        connection_set(m, &g, &mut errors);
    }
    errors
}

fn check_pair(m: &FlatModel, a: usize, b: usize, errors: &mut Vec<CompileError>) {
    let (pa, pb) = (&m.ports[a], &m.ports[b]);
    if !pa.domain.connects_to(pb.domain) {
        errors.push(CompileError::DomainMismatch {
            a: pa.path.clone(),
            domain_a: pa.domain.to_string(),
            b: pb.path.clone(),
            domain_b: pb.domain.to_string(),
        });
    } else if let (Some(ma), Some(mb)) = (&pa.medium, &pb.medium) {
        if ma != mb {
            errors.push(CompileError::MediumMismatch {
                a: pa.path.clone(),
                medium_a: ma.clone(),
                b: pb.path.clone(),
                medium_b: mb.clone(),
            });
        }
    }
}

fn push(m: &mut FlatModel, residual: ExprId, text: String) {
    m.equations.push(FlatEquation {
        residual,
        origin: EqOrigin {
            component: "".into(),
            text: text.into(),
            tag: None,
        },
    });
}

fn unconnected(m: &mut FlatModel, i: usize, errors: &mut Vec<CompileError>) {
    let port = m.ports[i].clone();
    if port.domain == Domain::SignalIn {
        errors.push(CompileError::UnconnectedInput { input: port.path });
        return;
    }
    for (k, v) in port.domain.variables().iter().enumerate() {
        match v.kind {
            VarKind::Flow => {
                let e = m.arena.sym(port.vars[k]);
                push(m, e, format!("{}.{} = 0 (unconnected)", port.path, v.name));
            }
            VarKind::Stream => {
                if let Some(is) = port.in_stream[k] {
                    let a = m.arena.sym(is);
                    let b = m.arena.sym(port.vars[k]);
                    let r = m.arena.sub(a, b);
                    push(
                        m,
                        r,
                        format!(
                            "inStream({0}.{1}) = {0}.{1} (unconnected)",
                            port.path, v.name
                        ),
                    );
                }
            }
            VarKind::Across | VarKind::Signal => {}
        }
    }
}

fn connection_set(m: &mut FlatModel, g: &[usize], errors: &mut Vec<CompileError>) {
    let domain = m.ports[g[0]].domain;
    if domain.is_signal() {
        let outputs: Vec<usize> = g
            .iter()
            .copied()
            .filter(|&i| m.ports[i].domain == Domain::SignalOut)
            .collect();
        let inputs: Vec<usize> = g
            .iter()
            .copied()
            .filter(|&i| m.ports[i].domain == Domain::SignalIn)
            .collect();
        match outputs.len() {
            0 => errors.push(CompileError::NoDriver {
                inputs: inputs.iter().map(|&i| m.ports[i].path.clone()).collect(),
            }),
            1 => {
                let out = outputs[0];
                for &i in &inputs {
                    let a = m.arena.sym(m.ports[i].vars[0]);
                    let b = m.arena.sym(m.ports[out].vars[0]);
                    let r = m.arena.sub(a, b);
                    let text = format!("{}.u = {}.u", m.ports[i].path, m.ports[out].path);
                    push(m, r, text);
                }
            }
            _ => errors.push(CompileError::MultipleDrivers {
                input: inputs
                    .first()
                    .map(|&i| m.ports[i].path.clone())
                    .unwrap_or_default(),
                outputs: outputs.iter().map(|&i| m.ports[i].path.clone()).collect(),
            }),
        }
        return;
    }
    let vars = domain.variables();
    let flow_k = vars.iter().position(|v| v.kind == VarKind::Flow);
    for (k, v) in vars.iter().enumerate() {
        match v.kind {
            VarKind::Across => {
                for &i in &g[1..] {
                    let a = m.arena.sym(m.ports[g[0]].vars[k]);
                    let b = m.arena.sym(m.ports[i].vars[k]);
                    let r = m.arena.sub(a, b);
                    let text = format!(
                        "{}.{} = {}.{}",
                        m.ports[g[0]].path, v.name, m.ports[i].path, v.name
                    );
                    push(m, r, text);
                }
            }
            VarKind::Flow => {
                let terms: Vec<ExprId> =
                    g.iter().map(|&i| m.arena.sym(m.ports[i].vars[k])).collect();
                let r = m.arena.sum(terms);
                let names: Vec<String> = g
                    .iter()
                    .map(|&i| format!("{}.{}", m.ports[i].path, v.name))
                    .collect();
                push(m, r, format!("{} = 0", names.join(" + ")));
            }
            VarKind::Stream => {
                for &i in g {
                    let Some(is) = m.ports[i].in_stream[k] else {
                        continue;
                    };
                    let others: Vec<usize> = g.iter().copied().filter(|&j| j != i).collect();
                    let mix = if others.len() == 1 {
                        m.arena.sym(m.ports[others[0]].vars[k])
                    } else {
                        let fk = flow_k.unwrap_or(0);
                        let mut num = Vec::new();
                        let mut den = Vec::new();
                        for &j in &others {
                            let f = m.arena.sym(m.ports[j].vars[fk]);
                            let nf = m.arena.neg(f);
                            let w = m.arena.smooth_positive(nf, MIXING_EPS);
                            let s = m.arena.sym(m.ports[j].vars[k]);
                            num.push(m.arena.mul(w, s));
                            den.push(w);
                        }
                        let n = m.arena.sum(num);
                        let d = m.arena.sum(den);
                        m.arena.div(n, d)
                    };
                    let a = m.arena.sym(is);
                    let r = m.arena.sub(a, mix);
                    let text = format!(
                        "inStream({}.{}) = mix of the other ports",
                        m.ports[i].path, v.name
                    );
                    push(m, r, text);
                }
            }
            VarKind::Signal => {}
        }
    }
}
