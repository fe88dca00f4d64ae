//! # t2t: load, compile and simulate RON models
//!
//! The facade that tool builders use instead of the pipeline crates: [`load`] a RON netlist,
//! [`compile`] it to a DAE, [`simulate`] it, read [`Results`] as columns.
//!
//! ```
//! let model = t2t::load_str("rc.ron", r#"Model(
//!     components: {
//!         "V": (type: "ConstantVoltage", params: { "V": 1.0 }),
//!         "R": (type: "Resistor", params: { "R": 1.0 }),
//!         "C": (type: "Capacitor", params: { "C": 1.0 }, start: { "v": 0.0 }, fixed: ["v"]),
//!         "G": (type: "Ground"),
//!     },
//!     connections: [["V.p", "R.p"], ["R.n", "C.p"], ["C.n", "V.n", "G.p"]],
//! )"#).map_err(|f| f.to_string())?;
//! let compiled = t2t::compile(&model, &t2t::CompileOptions::default()).map_err(|f| f.to_string())?;
//! let opts = t2t::SimOptions { stop_time: 1.0, rtol: 1e-8, atol: 1e-10, ..Default::default() };
//! let out = t2t::simulate(&compiled, &opts, &mut |_| true);
//! assert!(out.error.is_none());
//! let v = out.results.column("C.v").unwrap();
//! let exact = 1.0 - (-1.0f64).exp();
//! assert!((v[v.len() - 1] - exact).abs() < 1e-6);
//! # Ok::<(), String>(())
//! ```
//!
//! **Owns:** the glue between stages (netlist diagnostics, compile errors rendered against the
//! source, the solver problem over a compiled model, the simulation loop with events and output).
//!
//! **Never:** contains modeling or numerical algorithms itself; those live in the stage crates.

mod init;
pub mod results;

use std::fmt::Write as _;
use std::path::Path;
use std::sync::OnceLock;
use std::time::Instant;

pub use results::Results;
pub use t2t_compile::CompiledModel;
use t2t_compile::{ModelInfo, SpanIndex};
use t2t_domain::Registry;
use t2t_netlist::{Diagnostic, Netlist, SourceMap};
use t2t_solve::{
    DaeProblem, Direction, Integrator, Options, Outcome, ResidualError, Sparsity, VarKind,
};

/// The standard component registry.
pub fn registry() -> &'static Registry {
    static REG: OnceLock<Registry> = OnceLock::new();
    REG.get_or_init(t2t_library::standard_registry)
}

/// A model error: every diagnostic, already rendered with file:line:col, netlist path and hint.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Failure {
    /// Rendered diagnostics.
    pub diagnostics: Vec<String>,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.diagnostics.join("\n"))
    }
}

impl std::error::Error for Failure {}

/// A loaded (parsed and checked) model.
#[derive(Debug, Clone)]
pub struct Model {
    netlist: Netlist,
}

impl Model {
    /// The netlist.
    pub fn netlist(&self) -> &Netlist {
        &self.netlist
    }
}

fn render(diags: &[Diagnostic], net: &Netlist) -> Vec<String> {
    diags.iter().map(|d| d.render(&net.sources)).collect()
}

fn finish_load(net: Option<Netlist>, diags: Vec<Diagnostic>) -> Result<Model, Failure> {
    match net {
        Some(n) if !t2t_netlist::has_errors(&diags) => Ok(Model { netlist: n }),
        Some(n) => Err(Failure {
            diagnostics: render(&diags, &n),
        }),
        None => Err(Failure {
            diagnostics: diags.iter().map(ToString::to_string).collect(),
        }),
    }
}

/// Loads a RON model file (and the subsystem files it includes).
///
/// # Errors
/// Every problem in the files, rendered.
pub fn load(path: &Path) -> Result<Model, Failure> {
    let (net, diags) = t2t_netlist::load(path);
    finish_load(net, diags)
}

/// Loads a model from text (for tests and tools; subsystem files resolve relative to the current
/// directory).
///
/// # Errors
/// Every problem in the text, rendered.
pub fn load_str(name: &str, text: &str) -> Result<Model, Failure> {
    let (net, diags) = t2t_netlist::load_str(name, text);
    finish_load(net, diags)
}

/// [`load_str`] of a text the model keeps (as its source, for diagnostics) instead of a copy.
///
/// # Errors
/// Every problem in the text, rendered.
pub fn load_string(name: &str, text: String) -> Result<Model, Failure> {
    let (net, diags) = t2t_netlist::load_string(name, text);
    finish_load(net, diags)
}

/// Tunes the C allocator of this process for compiling large models; says whether it did.
///
/// A compile builds and drops large tables stage after stage. By default glibc's malloc gives
/// each block above an adaptive threshold (at most 32 MiB) a memory mapping of its own, unmapped
/// when freed, and returns the heap's free top to the system: the next stage's tables then touch
/// fresh pages, and each first touch of a 4 KiB page is a page fault (about 3.5 us on the
/// virtual machines of `docs/performance.md`, a third of a large compile). With this, blocks up
/// to 64 MiB come from the heap and the freed heap stays mapped, so later stages reuse pages
/// already touched (the gas chain of 1e5 plenums: 16 % fewer page faults, 60 MiB more peak).
/// The cost is memory the process keeps after a peak, which its later allocations reuse.
/// Larger blocks (the biggest tables of a 1e5-node model) keep their own mappings: in the heap
/// they would raise the peak by their size.
///
/// Process-wide, so a library never does it on its own: a program calls it once at its start
/// (the `t2t` command line and `t2t-bench` do). Elsewhere than Linux with glibc it does nothing
/// and returns `false`.
pub fn tune_allocator() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    #[allow(unsafe_code)]
    {
        // SAFETY: `mallopt` only sets malloc parameters (under malloc's own locks); it reads
        // and writes no memory of ours.
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, 64 << 20) == 1
                && libc::mallopt(libc::M_TRIM_THRESHOLD, i32::MAX) == 1
        }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}

/// Options of [`compile`].
#[derive(Debug, Clone, Default)]
pub struct CompileOptions {
    /// Parameter overrides by netlist path, e.g. `("R1.R", 2000.0)` or a model parameter `("R", 2.0)`.
    pub set: Vec<(String, f64)>,
    /// Component parameters to trim (full paths such as `valve.A`): each becomes an unknown
    /// constant in time that the initial system determines, so that the model's initial
    /// equations (the targets) hold. Combine with `steady_state` for a trimmed steady state.
    pub free: Vec<String>,
}

/// Experiment settings of the model file (each optional).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Experiment {
    /// Stop time in s.
    pub stop_time: Option<f64>,
    /// Relative tolerance.
    pub rtol: Option<f64>,
    /// Absolute tolerance.
    pub atol: Option<f64>,
    /// Output interval in s.
    pub output_interval: Option<f64>,
    /// Largest step in s.
    pub max_step: Option<f64>,
}

/// Structure summary of a compiled model.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Summary {
    /// Component instances.
    pub components: usize,
    /// Equations of the DAE.
    pub equations: usize,
    /// Unknowns of the DAE.
    pub unknowns: usize,
    /// States.
    pub states: usize,
    /// Algebraic blocks (strongly connected components of size > 1).
    pub algebraic_blocks: usize,
    /// Event indicators.
    pub events: usize,
    /// Unknowns the solver iterates on after causalization (states plus tear variables).
    pub solver_unknowns: usize,
    /// Equations and variables before alias elimination.
    pub flat_equations: usize,
    /// Aliases and constants removed.
    pub eliminated: usize,
}

/// A compiled model ready to simulate.
#[derive(Debug, Clone)]
pub struct Compiled {
    model: CompiledModel,
    info: ModelInfo,
    /// Wall time of compilation in seconds.
    pub compile_s: f64,
}

impl Compiled {
    /// The compiled DAE (programs, names, structure) for tools that go deeper.
    pub fn model(&self) -> &CompiledModel {
        &self.model
    }

    /// The structure summary.
    pub fn summary(&self) -> Summary {
        let s = &self.model.stats;
        Summary {
            components: s.components,
            equations: s.equations,
            unknowns: s.unknowns,
            states: s.states,
            algebraic_blocks: self
                .model
                .structure
                .block_sizes
                .iter()
                .filter(|&&b| b > 1)
                .count(),
            events: s.events,
            solver_unknowns: s.solver_unknowns,
            flat_equations: s.flat_equations,
            eliminated: s.aliases + s.constants,
        }
    }

    /// The experiment settings of the model file.
    pub fn experiment(&self) -> Experiment {
        let e = self.info.experiment.as_ref();
        let get = |f: fn(&t2t_netlist::Experiment) -> Option<f64>| e.and_then(f);
        Experiment {
            stop_time: get(|e| e.stop_time.as_ref().map(|v| v.value)),
            rtol: get(|e| e.rtol.as_ref().map(|v| v.value)),
            atol: get(|e| e.atol.as_ref().map(|v| v.value)),
            output_interval: get(|e| e.output_interval.as_ref().map(|v| v.value)),
            max_step: get(|e| e.max_step.as_ref().map(|v| v.value)),
        }
    }

    /// The block report: every block of the sorted index-1 system with its size, unknowns and
    /// the components involved, plus what index reduction did.
    pub fn structure_report(&self) -> String {
        let m = &self.model;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{} equations, {} unknowns, {} states",
            m.stats.equations, m.stats.unknowns, m.stats.states
        );
        if !m.dae.differentiated.is_empty() {
            let _ = writeln!(s, "index reduction differentiated:");
            for (text, k) in &m.dae.differentiated {
                let _ = writeln!(s, "  {k}x  {text}");
            }
            let _ = writeln!(
                s,
                "dummy derivatives (made algebraic): {}",
                m.dae.dummies.join(", ")
            );
        }
        let st = &m.structure;
        let col_names: Vec<String> = st.columns.iter().map(|&c| m.flat.name_of(c)).collect();
        let states: Vec<&str> = col_names
            .iter()
            .zip(&st.differential)
            .filter(|(_, &d)| d)
            .map(|(n, _)| n.as_str())
            .collect();
        let _ = writeln!(s, "states: {}", states.join(", "));
        let _ = writeln!(
            s,
            "solver unknowns after causalization: {} ({})",
            m.size(),
            m.names.join(", ")
        );
        let _ = writeln!(s, "blocks in evaluation order:");
        for (i, (rows, cols)) in st.blocks.iter().enumerate() {
            let unknowns: Vec<String> = cols
                .iter()
                .map(|&c| {
                    let n = &col_names[c as usize];
                    if st.differential[c as usize] {
                        format!("der({n})")
                    } else {
                        n.clone()
                    }
                })
                .collect();
            let mut comps: Vec<&str> = rows
                .iter()
                .map(|&r| {
                    let c = st.equations[r as usize].origin.component.as_ref();
                    if c.is_empty() {
                        "(connection)"
                    } else {
                        c
                    }
                })
                .collect();
            comps.sort_unstable();
            comps.dedup();
            let linear = if rows.len() > 1 {
                if self.block_is_linear(rows, cols) {
                    " linear"
                } else {
                    " nonlinear"
                }
            } else {
                ""
            };
            let _ = writeln!(
                s,
                "  block {i}: size {}{linear}; unknowns {}; components {}",
                rows.len(),
                unknowns.join(", "),
                comps.join(", ")
            );
            if rows.len() > 1 {
                if let Some((tears, residuals)) = self.tear_block(rows, cols) {
                    let names: Vec<&str> = tears
                        .iter()
                        .map(|&c| col_names[c as usize].as_str())
                        .collect();
                    let _ = writeln!(
                        s,
                        "    torn: {} tear variable(s) [{}], {} residual equation(s), {} computed in sequence",
                        tears.len(),
                        names.join(", "),
                        residuals,
                        rows.len() - residuals
                    );
                }
            }
        }
        s
    }

    /// Tears a block: an entry is solvable when the equation is linear in the unknown with a
    /// coefficient free of unknowns. Returns the tear columns and the number of residuals.
    fn tear_block(&self, rows: &[u32], cols: &[u32]) -> Option<(Vec<u32>, usize)> {
        let m = &self.model;
        let mut arena = m.flat.arena.clone();
        let syms: Vec<t2t_expr::SymId> = cols.iter().map(|&c| self.block_sym(c)).collect();
        let mut lists = Vec::with_capacity(rows.len());
        for &r in rows {
            let res = m.structure.equations[r as usize].residual;
            let mut used = Vec::new();
            arena.symbols(res, &mut used);
            let mut l = Vec::new();
            for (j, &sym) in syms.iter().enumerate() {
                if !used.contains(&sym) {
                    continue;
                }
                let d = arena.diff(res, sym).ok()?;
                let mut dused = Vec::new();
                arena.symbols(d, &mut dused);
                let free_of_unknowns = !dused.iter().any(|u| m.structure.access.contains_key(*u));
                let solvable = arena.as_const(d) != Some(0.0) && free_of_unknowns;
                l.push((t2t_structure::VarId(j as u32), solvable));
            }
            lists.push(l);
        }
        let inc = t2t_structure::Incidence::from_flagged_lists(cols.len(), &lists).ok()?;
        let eqs: Vec<t2t_structure::EqId> =
            (0..rows.len() as u32).map(t2t_structure::EqId).collect();
        let vars: Vec<t2t_structure::VarId> =
            (0..cols.len() as u32).map(t2t_structure::VarId).collect();
        let t = t2t_structure::tear(&inc, &eqs, &vars).ok()?;
        Some((
            t.tear_vars.iter().map(|v| cols[v.idx()]).collect(),
            t.residuals.len(),
        ))
    }

    /// The symbol a block column stands for: the derivative symbol for a state (blocks solve for
    /// state derivatives), the variable otherwise.
    fn block_sym(&self, c: u32) -> t2t_expr::SymId {
        let m = &self.model;
        if m.structure.differential[c as usize] {
            if let Some((k, _)) = m
                .structure
                .access
                .iter()
                .find(|&(_, a)| a == t2t_compile::Access::Yp(c))
            {
                return k;
            }
        }
        m.structure.columns[c as usize]
    }

    fn block_is_linear(&self, rows: &[u32], cols: &[u32]) -> bool {
        // Linear in the block's unknowns when every partial with respect to them is free of them.
        let m = &self.model;
        let mut arena = m.flat.arena.clone();
        let syms: Vec<t2t_expr::SymId> = cols.iter().map(|&c| self.block_sym(c)).collect();
        for &r in rows {
            let res = m.structure.equations[r as usize].residual;
            for &s in &syms {
                let Ok(d) = arena.diff(res, s) else {
                    return false;
                };
                let mut used = Vec::new();
                arena.symbols(d, &mut used);
                if used.iter().any(|u| syms.contains(u)) {
                    return false;
                }
            }
        }
        true
    }

    /// The component graph as Graphviz DOT; subsystems are clusters.
    pub fn graph_dot(&self) -> String {
        let mut s = String::from("graph model {\n  node [shape=box, fontname=\"Helvetica\"];\n");
        let subsystems: Vec<&(String, std::sync::Arc<str>, bool)> =
            self.info.instances.iter().filter(|i| i.2).collect();
        let comps: Vec<&(String, std::sync::Arc<str>, bool)> =
            self.info.instances.iter().filter(|i| !i.2).collect();
        let parent = |p: &str| p.rsplit_once('.').map(|x| x.0.to_string());
        // Emit clusters recursively by path prefix.
        fn emit(
            s: &mut String,
            scope: Option<&str>,
            subs: &[&(String, std::sync::Arc<str>, bool)],
            comps: &[&(String, std::sync::Arc<str>, bool)],
            parent: &dyn Fn(&str) -> Option<String>,
            depth: usize,
        ) {
            let pad = "  ".repeat(depth + 1);
            for c in comps.iter().filter(|c| parent(&c.0).as_deref() == scope) {
                let _ = writeln!(
                    s,
                    "{pad}\"{}\" [label=\"{}\\n{}\"];",
                    c.0,
                    c.0.rsplit('.').next().unwrap_or(&c.0),
                    c.1
                );
            }
            for sub in subs.iter().filter(|c| parent(&c.0).as_deref() == scope) {
                let _ = writeln!(
                    s,
                    "{pad}subgraph \"cluster_{}\" {{\n{pad}  label=\"{} ({})\";",
                    sub.0, sub.0, sub.1
                );
                emit(s, Some(&sub.0), subs, comps, parent, depth + 1);
                let _ = writeln!(s, "{pad}}}");
            }
        }
        emit(&mut s, None, &subsystems, &comps, &parent, 0);
        let comp_of = |port: &str| -> String {
            let mut best = String::new();
            for c in &comps {
                if port.starts_with(&format!("{}.", c.0)) && c.0.len() > best.len() {
                    best = c.0.clone();
                }
            }
            best
        };
        let flat = &self.model.flat;
        for set in flat.connections.iter() {
            let paths: Vec<&str> = set
                .iter()
                .map(|&p| flat.ports[p as usize].path.as_str())
                .collect();
            for w in paths.windows(2) {
                let (a, b) = (comp_of(w[0]), comp_of(w[1]));
                let la = &w[0][a.len().min(w[0].len())..].trim_start_matches('.');
                let lb = &w[1][b.len().min(w[1].len())..].trim_start_matches('.');
                let _ = writeln!(
                    s,
                    "  \"{a}\" -- \"{b}\" [taillabel=\"{la}\", headlabel=\"{lb}\", fontsize=8];"
                );
            }
        }
        s.push_str("}\n");
        s
    }
}

/// Compiles a loaded model.
///
/// # Errors
/// Every model error found (unknown types and parameters, connection problems, unbalanced or
/// singular systems), rendered against the source.
pub fn compile(model: &Model, opts: &CompileOptions) -> Result<Compiled, Failure> {
    let t = Instant::now();
    let net = &model.netlist;
    let (flat, diags, index, info) =
        t2t_compile::instantiate_with(net, registry(), &opts.set, &opts.free);
    let Some(flat) = flat else {
        return Err(Failure {
            diagnostics: render(&diags, net),
        });
    };
    finish_compile(flat, &index, info, &net.sources, t)
}

/// [`compile`] for a caller that does not need the model afterwards (a command-line run, a
/// benchmark): the netlist's components, connections and parameter texts are freed once the
/// flat model is built, before the structural stages reach the compile's peak memory (a large
/// netlist holds hundreds of megabytes). Only the source texts stay, for the diagnostics. The
/// result is the same as that of [`compile`].
///
/// # Errors
/// As [`compile`].
pub fn compile_owned(model: Model, opts: &CompileOptions) -> Result<Compiled, Failure> {
    let t = Instant::now();
    let net = model.netlist;
    let (flat, diags, index, info) =
        t2t_compile::instantiate_with(&net, registry(), &opts.set, &opts.free);
    let Some(flat) = flat else {
        return Err(Failure {
            diagnostics: render(&diags, &net),
        });
    };
    let Netlist { files, sources, .. } = net;
    // Hundreds of thousands of small blocks for a large model: freed on the other core while
    // this one runs the structural stages (which use one core), and waited for before
    // returning, so no work outlives the call.
    let freeing = std::thread::Builder::new()
        .name("t2t-free-netlist".into())
        .spawn(move || drop(files))
        .ok();
    let compiled = finish_compile(flat, &index, info, &sources, t);
    if let Some(f) = freeing {
        // A panic in a destructor is not this compile's failure: the result stands.
        let _ = f.join();
    }
    compiled
}

/// The structural stages and code generation of an instantiated model, with errors rendered
/// against `sources`; `t` is when the compilation started.
fn finish_compile(
    flat: t2t_compile::FlatModel,
    index: &SpanIndex,
    info: ModelInfo,
    sources: &SourceMap,
    t: Instant,
) -> Result<Compiled, Failure> {
    let compiled = t2t_compile::compile_flat(flat).map_err(|errors| Failure {
        diagnostics: errors
            .iter()
            .map(|e| diagnostic_of(index, e).render(sources))
            .collect(),
    })?;
    Ok(Compiled {
        model: compiled,
        info,
        compile_s: t.elapsed().as_secs_f64(),
    })
}

fn diagnostic_of(index: &SpanIndex, e: &t2t_compile::CompileError) -> Diagnostic {
    index.diagnostic(e)
}

/// Options of [`simulate`].
#[derive(Debug, Clone)]
pub struct SimOptions {
    /// Stop time in s (start time is 0).
    pub stop_time: f64,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Output interval in s (`None`: 500 intervals).
    pub output_interval: Option<f64>,
    /// Variables to record, as glob patterns (`C1.*`, `*.T`); empty records every variable.
    pub vars: Vec<String>,
    /// Largest step in s.
    pub max_step: Option<f64>,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            stop_time: 1.0,
            rtol: 1e-6,
            atol: 1e-8,
            output_interval: None,
            vars: Vec::new(),
            max_step: None,
        }
    }
}

impl SimOptions {
    /// Options from the experiment settings of a compiled model, with defaults for what is unset.
    pub fn from_experiment(e: &Experiment) -> Self {
        let d = Self::default();
        Self {
            stop_time: e.stop_time.unwrap_or(d.stop_time),
            rtol: e.rtol.unwrap_or(d.rtol),
            atol: e.atol.unwrap_or(d.atol),
            output_interval: e.output_interval,
            vars: Vec::new(),
            max_step: e.max_step,
        }
    }
}

/// Statistics of a simulation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SimStats {
    /// Accepted steps.
    pub steps: usize,
    /// Residual evaluations.
    pub res_evals: usize,
    /// Jacobian evaluations.
    pub jac_evals: usize,
    /// Events handled.
    pub events: usize,
    /// Wall time of the simulation in seconds.
    pub wall_s: f64,
}

/// What [`simulate`] returns: always the results computed, and the failure if there was one.
#[derive(Debug, Clone)]
pub struct SimOutcome {
    /// Results up to the stop time, the failure or the interruption.
    pub results: Results,
    /// Statistics.
    pub stats: SimStats,
    /// Solver failure (where and why), if any.
    pub error: Option<String>,
    /// Whether the progress callback stopped the run.
    pub interrupted: bool,
}

/// The solver's view of a compiled model.
struct Problem<'a> {
    m: &'a CompiledModel,
    ws: t2t_compile::Workspaces,
    relations: Vec<bool>,
}

impl DaeProblem for Problem<'_> {
    fn size(&self) -> usize {
        self.m.size()
    }
    fn var_kinds(&self, kinds: &mut [VarKind]) {
        for (k, &d) in kinds.iter_mut().zip(&self.m.differential) {
            *k = if d {
                VarKind::Differential
            } else {
                VarKind::Algebraic
            };
        }
    }
    fn residual(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        res: &mut [f64],
    ) -> Result<(), ResidualError> {
        self.m
            .eval_residual(&mut self.ws, t, y, yp, Some(&self.relations), res);
        if let Some(i) = res.iter().position(|r| !r.is_finite()) {
            let o = &self.m.row_origin[i];
            return Err(ResidualError::Recoverable(format!(
                "equation `{}` of {} is not finite",
                o.text,
                if o.component.is_empty() {
                    "a connection"
                } else {
                    &o.component
                }
            )));
        }
        Ok(())
    }
    fn jacobian_pattern(&self) -> Sparsity {
        Sparsity {
            n: self.m.size(),
            col_ptr: self.m.col_ptr.clone(),
            row_idx: self.m.row_idx.clone(),
        }
    }
    fn jacobian(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        cj: f64,
        values: &mut [f64],
    ) -> Result<(), ResidualError> {
        self.m
            .assemble_jacobian(&mut self.ws, t, y, yp, Some(&self.relations), cj, values);
        if values.iter().any(|v| !v.is_finite()) {
            return Err(ResidualError::Recoverable("Jacobian is not finite".into()));
        }
        Ok(())
    }
    fn num_events(&self) -> usize {
        self.m.relations.len()
    }
    fn events(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        g: &mut [f64],
    ) -> Result<(), ResidualError> {
        self.m.eval_indicators(&mut self.ws, t, y, yp, g);
        Ok(())
    }
    fn event_directions(&self, dirs: &mut [Direction]) {
        dirs.fill(Direction::Both);
    }
    fn nominal(&self, nominal: &mut [f64]) {
        nominal.copy_from_slice(&self.m.nominal);
    }
}

/// Simulates from time 0 to `opts.stop_time`. `progress(t)` is called at every output time;
/// returning `false` stops the run (results so far are kept).
///
/// Never panics on a failing model: a solver failure is reported in [`SimOutcome::error`] with
/// every result computed up to it.
pub fn simulate(
    c: &Compiled,
    opts: &SimOptions,
    progress: &mut dyn FnMut(f64) -> bool,
) -> SimOutcome {
    let t0 = Instant::now();
    let m = &c.model;
    let keep: Vec<usize> = (0..m.n_outputs())
        .filter(|&i| {
            opts.vars.is_empty()
                || opts
                    .vars
                    .iter()
                    .any(|p| results::glob_match(p, &m.output_name(i)))
        })
        .collect();
    let names: Vec<String> = keep.iter().map(|&i| m.output_name(i)).collect();
    let units: Vec<String> = keep.iter().map(|&i| m.output_unit(i).to_string()).collect();
    let mut results = Results::new(names, units);
    let outcome =
        |results: Results, stats: SimStats, error: Option<String>, interrupted: bool| SimOutcome {
            results,
            stats,
            error,
            interrupted,
        };
    if !(opts.stop_time > 0.0 && opts.stop_time.is_finite()) {
        return outcome(
            results,
            SimStats::default(),
            Some(format!("stop time {} must be positive", opts.stop_time)),
            false,
        );
    }
    let interval = opts
        .output_interval
        .filter(|d| *d > 0.0 && d.is_finite())
        .unwrap_or(opts.stop_time / 500.0);
    let mut ws = m.workspaces();
    let n = m.size();
    if n == 0 {
        // Everything is an explicit function of time: evaluate the outputs on the grid.
        let mut all = vec![0.0; m.n_outputs()];
        let mut row = vec![0.0; keep.len()];
        let mut k = 0u64;
        loop {
            let t = (k as f64 * interval).min(opts.stop_time);
            m.eval_outputs(&mut ws, t, &[], &[], None, &mut all);
            for (r, &i) in row.iter_mut().zip(&keep) {
                *r = all[i];
            }
            results.push_row(t, &row);
            if !progress(t) {
                return outcome(results, SimStats::default(), None, true);
            }
            if t >= opts.stop_time {
                break;
            }
            k += 1;
        }
        let stats = SimStats {
            wall_s: t0.elapsed().as_secs_f64(),
            ..SimStats::default()
        };
        return outcome(results, stats, None, false);
    }
    let mut relations = vec![false; m.relations.len()];
    m.eval_relations(&mut ws, 0.0, &m.y0, &vec![0.0; n], &mut relations);
    let (y0, yp0) = match init::initialize(m, &c.info.steady_state, &relations, 0.0) {
        Ok(v) => v,
        Err(e) => {
            return outcome(
                results,
                SimStats::default(),
                Some(format!("initialization failed at t = 0: {e}")),
                false,
            )
        }
    };
    m.eval_relations(&mut ws, 0.0, &y0, &yp0, &mut relations);
    let problem = Problem { m, ws, relations };
    let mut sopts = Options::with_tolerances(opts.rtol, opts.atol);
    sopts.tstop = Some(opts.stop_time);
    // After index reduction the dummy derivatives (accelerations, constraint forces) are
    // algebraic unknowns of a higher-index origin; like IDA's advice for such systems, they are
    // kept out of the local error test (the states still are tested).
    let suppress_alg = !m.dae.differentiated.is_empty();
    sopts.suppress_alg = suppress_alg;
    if let Some(h) = opts.max_step {
        sopts.max_step = h;
    }
    let mut out_ws = m.workspaces();
    let mut all = vec![0.0; m.n_outputs()];
    let mut row = vec![0.0; keep.len()];
    let mut record = |results: &mut Results, t: f64, y: &[f64], yp: &[f64], rel: &[bool]| {
        m.eval_outputs(&mut out_ws, t, y, yp, Some(rel), &mut all);
        for (r, &i) in row.iter_mut().zip(&keep) {
            *r = all[i];
        }
        results.push_row(t, &row);
    };
    let mut sim = match Integrator::new(problem, 0.0, &y0, &yp0, sopts) {
        Ok(s) => s,
        Err(e) => {
            return outcome(
                results,
                SimStats::default(),
                Some(format!("solver setup failed: {e}")),
                false,
            )
        }
    };
    let stats_of = |sim: &Integrator<Problem<'_>>, t0: &Instant| {
        let s = sim.stats();
        SimStats {
            steps: s.steps,
            res_evals: s.residual_evals,
            jac_evals: s.jacobian_evals,
            events: s.events,
            wall_s: t0.elapsed().as_secs_f64(),
        }
    };
    {
        let (t, y, yp) = sim.solution();
        let rel = sim.problem().relations.clone();
        record(&mut results, t, y, yp, &rel);
    }
    let mut k = 1u64;
    let mut t_next = interval.min(opts.stop_time);
    // With algebraic unknowns outside the error test (after index reduction), their interpolated
    // values between steps are not error-controlled: land a step on every output time instead,
    // where the algebraic equations hold to Newton tolerance.
    let exact_outputs = suppress_alg;
    loop {
        if exact_outputs {
            sim.set_tstop(Some(t_next));
        }
        match sim.advance(t_next) {
            Ok(Outcome::Reached(t)) | Ok(Outcome::StopTime(t)) | Ok(Outcome::Step(t)) => {
                let (_, y, yp) = sim.solution();
                let rel = sim.problem().relations.clone();
                record(&mut results, t, y, yp, &rel);
                if !progress(t) {
                    return outcome(results, stats_of(&sim, &t0), None, true);
                }
                if t >= opts.stop_time * (1.0 - 1e-12) {
                    break;
                }
                k += 1;
                t_next = (k as f64 * interval).min(opts.stop_time);
            }
            Ok(Outcome::Event(t)) => {
                let (_, y, yp) = sim.solution();
                let (y, yp) = (y.to_vec(), yp.to_vec());
                let hits = sim.events().to_vec();
                let mut rel = sim.problem().relations.clone();
                record(&mut results, t, &y, &yp, &rel);
                for h in hits {
                    let (_, op, _, _) = m.relations.get(h.index);
                    let upward_true = matches!(op, t2t_expr::RelOp::Gt | t2t_expr::RelOp::Ge);
                    rel[h.index] = if h.rising { upward_true } else { !upward_true };
                }
                sim.problem_mut().relations.clone_from(&rel);
                // The states are kept; algebraic unknowns and derivatives follow the new
                // discrete state.
                let restart = init::reinitialize(m, &rel, t, &y)
                    .and_then(|(y1, yp1)| sim.reinit(t, &y1, &yp1).map_err(|e| e.to_string()));
                if let Err(e) = restart {
                    let _ = yp;
                    return outcome(
                        results,
                        stats_of(&sim, &t0),
                        Some(format!("restart after the event at t = {t} failed: {e}")),
                        false,
                    );
                }
                let (_, y2, yp2) = sim.solution();
                let (y2, yp2) = (y2.to_vec(), yp2.to_vec());
                record(&mut results, t, &y2, &yp2, &rel);
                // An event on an output time: the rows just written stand for that output.
                while t_next <= t * (1.0 + 1e-14) && t < opts.stop_time {
                    k += 1;
                    t_next = (k as f64 * interval).min(opts.stop_time);
                }
                if t >= opts.stop_time * (1.0 - 1e-12) {
                    break;
                }
            }
            Err(e) => {
                return outcome(
                    results,
                    stats_of(&sim, &t0),
                    Some(describe_solver_error(m, &e)),
                    false,
                );
            }
        }
    }
    outcome(results, stats_of(&sim, &t0), None, false)
}

fn describe_solver_error(m: &CompiledModel, e: &t2t_solve::SolverError) -> String {
    let mut s = e.to_string();
    if let t2t_solve::SolverError::SingularMatrix { row, col, .. } = e {
        if let Some(r) = row {
            if let Some(o) = m.row_origin.get(*r) {
                let _ = write!(
                    s,
                    "; equation: `{}` ({})",
                    o.text,
                    if o.component.is_empty() {
                        "connection"
                    } else {
                        &o.component
                    }
                );
            }
        }
        if let Some(c) = col {
            if let Some(n) = m.names.get(*c) {
                let _ = write!(s, "; variable: {n}");
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    /// glibc accepts both settings (a release that bounds them differently would make the
    /// command line silently slower on large models; this says so instead).
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    #[test]
    fn glibc_accepts_the_allocator_tuning() {
        assert!(super::tune_allocator());
        // Allocating and freeing a block above and below the threshold still works.
        for size in [1 << 20, 80 << 20] {
            let v = vec![1u8; size];
            assert_eq!(v.iter().map(|&b| usize::from(b)).sum::<usize>(), size);
        }
    }
}
