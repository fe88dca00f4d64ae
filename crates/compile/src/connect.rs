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

use std::sync::Arc;

use petgraph::unionfind::UnionFind;
use rustc_hash::FxHashMap;
use t2t_domain::{Domain, EqOrigin, VarKind};
use t2t_expr::{did_you_mean, ExprId, SymId};

use crate::error::CompileError;
use crate::flat::{ConnectionAlias, ConnectionText, FlatEquation, FlatModel};

/// The mass flow (kg/s) below which stream mixing regularizes: small against any flow of
/// interest, large against round-off.
pub const MIXING_EPS: f64 = 1e-7;

/// Generates all connection equations into `m`; returns every problem found.
pub(crate) fn connect(m: &mut FlatModel) -> Vec<CompileError> {
    let mut errors = Vec::new();
    let n = m.ports.len();
    let mut uf: UnionFind<usize> = UnionFind::new(n);
    let mut in_any = vec![false; n];
    let mut sets = std::mem::take(&mut m.connections);
    // Ends given as path text (`Flattener::connect`) are looked up once, through a map borrowing
    // the port paths; ends from the netlist arrive as port indices already.
    if sets.has_paths() {
        let mut by_path: FxHashMap<&str, u32> = FxHashMap::default();
        by_path.reserve(n);
        for (i, p) in m.ports.iter().enumerate() {
            by_path.insert(p.path.as_str(), i as u32);
        }
        sets.resolve(|p| by_path.get(p).copied());
    }
    let mut ids = Vec::new();
    for k in 0..sets.len() {
        ids.clear();
        for end in sets.set(k) {
            match end {
                Ok(i) => {
                    let i = i as usize;
                    if ids.contains(&i) {
                        errors.push(CompileError::DuplicatePort {
                            port: m.ports[i].path.clone(),
                        });
                    }
                    ids.push(i);
                }
                Err(p) => {
                    let suggestion = did_you_mean(p, m.ports.iter().map(|q| q.path.as_str()))
                        .map(str::to_string);
                    errors.push(CompileError::UnknownPort {
                        port: p.to_string(),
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
    // At most one alias per port variable (a set of k ports gives k - 1 across aliases, one
    // flow alias for two ports, one stream alias per `inStream` placeholder): reserved once, the
    // untouched rest costs no memory, and a list this long that grows is copied over and over.
    m.connection_aliases
        .reserve(n.saturating_mul(crate::flat::MAX_PORT_VARS));
    let mut out = Out {
        m,
        text: String::new(),
        no_component: Arc::from(""),
    };
    // The sets' members grouped by a counting sort over their roots (one array, not a vector per
    // set): set `g` is `members[start[g]..start[g + 1]]`, sets in the order of their first
    // member, members ascending, as the unconnected ports are visited.
    const NONE: u32 = u32::MAX;
    let mut group_of_root = vec![NONE; n];
    let mut group_of_port = vec![NONE; n];
    let mut sizes: Vec<u32> = Vec::new();
    for (i, &connected) in in_any.iter().enumerate() {
        if connected {
            let r = uf.find(i);
            if group_of_root[r] == NONE {
                group_of_root[r] = sizes.len() as u32;
                sizes.push(0);
            }
            let g = group_of_root[r];
            group_of_port[i] = g;
            sizes[g as usize] += 1;
        } else {
            unconnected(&mut out, i, &mut errors);
        }
    }
    drop(group_of_root);
    let mut start = Vec::with_capacity(sizes.len() + 1);
    let mut total = 0usize;
    for &k in &sizes {
        start.push(total);
        total += k as usize;
    }
    start.push(total);
    let mut fill = start.clone();
    let mut members = vec![0usize; total];
    for (i, &g) in group_of_port.iter().enumerate() {
        if g != NONE {
            members[fill[g as usize]] = i;
            fill[g as usize] += 1;
        }
    }
    for g in 0..sizes.len() {
        connection_set(&mut out, &members[start[g]..start[g + 1]], &mut errors);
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
                medium_a: ma.to_string(),
                b: pb.path.clone(),
                medium_b: mb.to_string(),
            });
        }
    }
}

/// Where connection equations go, with a reused buffer for their texts.
struct Out<'a> {
    m: &'a mut FlatModel,
    /// The text of the equation being made (cleared before each).
    text: String,
    /// The (empty) component of every connection equation, shared.
    no_component: Arc<str>,
}

impl Out<'_> {
    /// The expression of symbol `s`.
    fn sym(&mut self, s: SymId) -> ExprId {
        self.m.arena.sym(s)
    }

    /// Appends `port.var` of port `i` to the text.
    fn name(&mut self, i: usize, var: &str) {
        self.text.push_str(&self.m.ports[i].path);
        self.text.push('.');
        self.text.push_str(var);
    }

    /// Adds the alias `a = b` (`a = -b` if `negate`), or `a = 0` when `b` is `None`.
    fn alias(&mut self, a: SymId, b: Option<SymId>, negate: bool, text: ConnectionText) {
        self.m
            .connection_aliases
            .push(ConnectionAlias { a, b, negate, text });
    }

    /// Adds `residual = 0` with the text built in `self.text`.
    fn push(&mut self, residual: ExprId) {
        self.m.equations.push(FlatEquation {
            residual,
            origin: EqOrigin {
                component: self.no_component.clone(),
                text: Arc::from(self.text.as_str()),
                tag: None,
            },
        });
    }
}

fn unconnected(o: &mut Out<'_>, i: usize, errors: &mut Vec<CompileError>) {
    let domain = o.m.ports[i].domain;
    if domain == Domain::SignalIn {
        errors.push(CompileError::UnconnectedInput {
            input: o.m.ports[i].path.clone(),
        });
        return;
    }
    for (k, v) in domain.variables().iter().enumerate() {
        match v.kind {
            VarKind::Flow => {
                let a = o.m.ports[i].vars[k];
                let text = ConnectionText::UnconnectedFlow {
                    port: i as u32,
                    var: k as u8,
                };
                o.alias(a, None, false, text);
            }
            VarKind::Stream => {
                if let Some(is) = o.m.ports[i].in_stream[k] {
                    let b = o.m.ports[i].vars[k];
                    let text = ConnectionText::UnconnectedStream {
                        port: i as u32,
                        var: k as u8,
                    };
                    o.alias(is, Some(b), false, text);
                }
            }
            VarKind::Across | VarKind::Signal => {}
        }
    }
}

fn connection_set(o: &mut Out<'_>, g: &[usize], errors: &mut Vec<CompileError>) {
    let domain = o.m.ports[g[0]].domain;
    if domain.is_signal() {
        let outputs: Vec<usize> = g
            .iter()
            .copied()
            .filter(|&i| o.m.ports[i].domain == Domain::SignalOut)
            .collect();
        let inputs: Vec<usize> = g
            .iter()
            .copied()
            .filter(|&i| o.m.ports[i].domain == Domain::SignalIn)
            .collect();
        match outputs.len() {
            0 => errors.push(CompileError::NoDriver {
                inputs: inputs.iter().map(|&i| o.m.ports[i].path.clone()).collect(),
            }),
            1 => {
                let out = outputs[0];
                for &i in &inputs {
                    let (a, b) = (o.m.ports[i].vars[0], o.m.ports[out].vars[0]);
                    let text = ConnectionText::Signal {
                        input: i as u32,
                        output: out as u32,
                    };
                    o.alias(a, Some(b), false, text);
                }
            }
            _ => errors.push(CompileError::MultipleDrivers {
                input: inputs
                    .first()
                    .map(|&i| o.m.ports[i].path.clone())
                    .unwrap_or_default(),
                outputs: outputs.iter().map(|&i| o.m.ports[i].path.clone()).collect(),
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
                    let (a, b) = (o.m.ports[g[0]].vars[k], o.m.ports[i].vars[k]);
                    let text = ConnectionText::Across {
                        pa: g[0] as u32,
                        pb: i as u32,
                        var: k as u8,
                    };
                    o.alias(a, Some(b), false, text);
                }
            }
            VarKind::Flow if g.len() == 2 => {
                let (a, b) = (o.m.ports[g[0]].vars[k], o.m.ports[g[1]].vars[k]);
                let text = ConnectionText::Flow {
                    pa: g[0] as u32,
                    pb: g[1] as u32,
                    var: k as u8,
                };
                o.alias(a, Some(b), true, text);
            }
            VarKind::Flow => {
                let mut terms: Vec<ExprId> = Vec::with_capacity(g.len());
                for &i in g {
                    terms.push(o.sym(o.m.ports[i].vars[k]));
                }
                let r = o.m.arena.sum(terms);
                o.text.clear();
                for (n, &i) in g.iter().enumerate() {
                    if n > 0 {
                        o.text.push_str(" + ");
                    }
                    o.name(i, v.name);
                }
                o.text.push_str(" = 0");
                o.push(r);
            }
            VarKind::Stream => {
                for &i in g {
                    let Some(is) = o.m.ports[i].in_stream[k] else {
                        continue;
                    };
                    // Two ports (nearly every set): the other one, without a list of them.
                    if g.len() == 2 {
                        let other = if g[0] == i { g[1] } else { g[0] };
                        let b = o.m.ports[other].vars[k];
                        let text = ConnectionText::InStream {
                            port: i as u32,
                            var: k as u8,
                        };
                        o.alias(is, Some(b), false, text);
                        continue;
                    }
                    let others: Vec<usize> = g.iter().copied().filter(|&j| j != i).collect();
                    if others.len() == 1 {
                        let b = o.m.ports[others[0]].vars[k];
                        let text = ConnectionText::InStream {
                            port: i as u32,
                            var: k as u8,
                        };
                        o.alias(is, Some(b), false, text);
                        continue;
                    }
                    let mix = {
                        let fk = flow_k.unwrap_or(0);
                        let mut num = Vec::new();
                        let mut den = Vec::new();
                        for &j in &others {
                            let f = o.sym(o.m.ports[j].vars[fk]);
                            let nf = o.m.arena.neg(f);
                            let w = o.m.arena.smooth_positive(nf, MIXING_EPS);
                            let s = o.sym(o.m.ports[j].vars[k]);
                            num.push(o.m.arena.mul(w, s));
                            den.push(w);
                        }
                        let n = o.m.arena.sum(num);
                        let d = o.m.arena.sum(den);
                        o.m.arena.div(n, d)
                    };
                    let a = o.sym(is);
                    let r = o.m.arena.sub(a, mix);
                    o.text.clear();
                    o.text.push_str("inStream(");
                    o.name(i, v.name);
                    o.text.push_str(") = mix of the other ports");
                    o.push(r);
                }
            }
            VarKind::Signal => {}
        }
    }
}
