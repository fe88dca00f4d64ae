//! Code generation: the residual program, the exact sparse Jacobian program, event indicators
//! and the output (reconstruction) program of a compiled model.
//!
//! Programs read three input banks: `y` (bank 0), `y'` (bank 1) and parameters (bank 2).
//! The Jacobian program writes `dF/dy` entries and `dF/dy'` entries separately; the iteration
//! matrix `dF/dy + cj dF/dy'` is assembled from them into the CSC pattern by
//! [`CompiledModel::assemble_jacobian`], so the differentiation is done once, at compile time:
//! the Jacobian program is derived from the residual program's instructions
//! ([`Program::jacobian`], forward mode over the tape), not from the expression DAG.

use t2t_domain::EqOrigin;
use t2t_expr::{
    EvalContext, ExprId, Program, ProgramJacobian, RelationTable, Slot, SymId, Workspace,
};

use crate::analyze::{Access, Dae};
use crate::error::CompileError;
use crate::flat::{FlatModel, Role};

/// Input bank of `y`.
pub const BANK_Y: u8 = 0;
/// Input bank of `y'`.
pub const BANK_YP: u8 = 1;
/// Input bank of parameters.
pub const BANK_P: u8 = 2;

/// Sizes and timings of a compilation.
#[derive(Clone, Debug, Default)]
pub struct CompileStats {
    /// Component instances.
    pub components: usize,
    /// Equations before alias elimination (including connection equations).
    pub flat_equations: usize,
    /// Variables before alias elimination.
    pub flat_variables: usize,
    /// Aliases removed (`a = ±b`).
    pub aliases: usize,
    /// Variables bound to constants.
    pub constants: usize,
    /// Equations of the DAE.
    pub equations: usize,
    /// Unknowns of the DAE.
    pub unknowns: usize,
    /// States.
    pub states: usize,
    /// Unknowns the solver iterates on after causalization.
    pub solver_unknowns: usize,
    /// Nonzeros of the iteration matrix.
    pub jacobian_nnz: usize,
    /// Event indicators.
    pub events: usize,
    /// Blocks of the BLT order, and the largest block.
    pub blocks: usize,
    /// Size of the largest block.
    pub largest_block: usize,
    /// Wall time per stage in seconds, in pipeline order.
    pub timings: Vec<(&'static str, f64)>,
    /// Expression arena size (nodes) after each stage, in pipeline order: `"flatten"` (as
    /// handed to [`crate::compile_flat`]), then the stages of [`CompileStats::timings`]. The
    /// differences show how many nodes each stage creates (the arena never shrinks).
    pub arena_nodes: Vec<(&'static str, usize)>,
}

/// A compiled model: everything a solver front end needs.
#[derive(Clone, Debug)]
pub struct CompiledModel {
    /// The flat model (names, attributes, expressions). Its equation list is empty: compilation
    /// moves the equations into [`CompiledModel::structure`].
    pub flat: FlatModel,
    /// The DAE the solver integrates (after causalization: states and iteration variables).
    pub dae: Dae,
    /// The sorted index-1 system before causalization: every block, for reports.
    pub structure: Dae,
    /// Column names.
    pub names: Vec<String>,
    /// Whether each column is differential.
    pub differential: Vec<bool>,
    /// Start values of `y`.
    pub y0: Vec<f64>,
    /// Whether the start value of each column is fixed (an initial condition).
    pub fixed: Vec<bool>,
    /// Nominal magnitude of each column.
    pub nominal: Vec<f64>,
    /// Parameter symbols, in bank order.
    pub param_syms: Vec<SymId>,
    /// Parameter values, in bank order.
    pub params: Vec<f64>,
    /// Residual program: one output per row.
    pub residual: Program,
    /// Jacobian programs (one, or two halves of the rows for a large model): together the
    /// `dF/dy` entries then the `dF/dy'` entries.
    pub jacobian: Vec<JacobianPart>,
    /// CSC column pointers of the iteration matrix.
    pub col_ptr: Vec<usize>,
    /// CSC row indices.
    pub row_idx: Vec<usize>,
    /// Position in the CSC value array of each `dF/dy` output.
    pub jac_y_pos: Vec<u32>,
    /// Position in the CSC value array of each `dF/dy'` output.
    pub jac_yp_pos: Vec<u32>,
    /// Event relations.
    pub relations: RelationTable,
    /// Event indicator program (`a - b` per relation).
    pub indicators: Program,
    /// Output program: one output per symbol in `output_syms`.
    pub outputs: Program,
    /// The variable of each output (every variable of the model, including eliminated ones);
    /// see [`CompiledModel::output_name`] and [`CompiledModel::output_unit`]. Symbols rather
    /// than copies of names and units: a large model has millions of outputs.
    pub output_syms: Vec<SymId>,
    /// Origin of each row.
    pub row_origin: Vec<EqOrigin>,
    /// Initial equations (hold at the start time only): residual program, one output per
    /// equation.
    pub init_residual: Program,
    /// Jacobian of the initial equations: outputs in the order of `init_entries`.
    pub init_jacobian: Program,
    /// `(row, access)` of each output of `init_jacobian`.
    pub init_entries: Vec<(u32, Access)>,
    /// Origin of each initial equation.
    pub init_origin: Vec<EqOrigin>,
    /// Statistics.
    pub stats: CompileStats,
}

/// Residual programs of at least this many instructions get their Jacobian derived in two
/// halves on two threads (below it, one thread is faster than splitting).
const SPLIT_JACOBIAN_AT: usize = 200_000;

/// One program of a model's Jacobian and where its outputs go.
#[derive(Debug, Clone)]
pub struct JacobianPart {
    /// Computes some of the Jacobian's entries.
    pub program: Program,
    /// For each output of `program`, its index in the order of
    /// [`CompiledModel::eval_jacobian_parts`].
    pub dest: Vec<u32>,
}

/// Per-column and per-row data of a compiled model that come straight from the flat model.
struct Columns {
    names: Vec<String>,
    y0: Vec<f64>,
    fixed: Vec<bool>,
    nominal: Vec<f64>,
    row_origin: Vec<EqOrigin>,
}

impl Columns {
    fn of(flat: &FlatModel, dae: &Dae) -> Self {
        let attrs = |s: &SymId| &flat.sym(*s).attrs;
        Columns {
            names: dae.columns.iter().map(|&s| flat.name_of(s)).collect(),
            y0: dae
                .columns
                .iter()
                .map(|s| attrs(s).start.unwrap_or(0.0))
                .collect(),
            fixed: dae.columns.iter().map(|s| attrs(s).fixed).collect(),
            nominal: dae
                .columns
                .iter()
                .map(|s| {
                    let a = attrs(s);
                    a.nominal
                        .unwrap_or_else(|| a.start.map_or(1.0, |v| v.abs().max(1.0)))
                })
                .collect(),
            row_origin: dae.equations.iter().map(|e| e.origin.clone()).collect(),
        }
    }
}

/// Whether a variable name is one the compiler made for itself rather than one of the model's:
/// an `inStream(...)` placeholder, or an `aux<k>` unknown of index reduction. Model variables
/// always carry an instance path (`auxPump.x`), so a component whose name merely starts with
/// `aux` keeps its outputs.
fn is_internal_name(name: &str) -> bool {
    name.starts_with("inStream(")
        || name
            .strip_prefix("aux")
            .is_some_and(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()))
}

/// Generates the programs for `dae`. `replacement` gives, by symbol, the expression of every
/// eliminated variable (for the outputs and initial equations); it is dropped as soon as those
/// are built, before the programs compile.
///
/// # Errors
/// When a symbol cannot be bound (an internal error) or differentiation fails.
pub fn generate(
    mut flat: FlatModel,
    dae: Dae,
    structure: Dae,
    replacement: Vec<Option<ExprId>>,
    mut stats: CompileStats,
) -> Result<CompiledModel, CompileError> {
    let n = dae.columns.len();
    let mut param_syms = Vec::new();
    let mut params = Vec::new();
    let mut param_slot = vec![u32::MAX; flat.syms.len()];
    for (i, s) in flat.syms.iter().enumerate() {
        if let Role::Parameter { value } = s.role {
            param_slot[i] = param_syms.len() as u32;
            param_syms.push(SymId(i as u32));
            params.push(value);
        }
    }
    let slot_of = |s: SymId| -> Option<Slot> {
        if let Some(a) = dae.access.get(s) {
            return Some(match a {
                Access::Y(c) => Slot {
                    bank: BANK_Y,
                    index: c,
                },
                Access::Yp(c) => Slot {
                    bank: BANK_YP,
                    index: c,
                },
            });
        }
        let p = *param_slot.get(s.0 as usize)?;
        (p != u32::MAX).then_some(Slot {
            bank: BANK_P,
            index: p,
        })
    };
    let residuals: Vec<ExprId> = dae.equations.iter().map(|e| e.residual).collect();
    let relations = RelationTable::collect(&flat.arena, &residuals);
    let unbound = |s: SymId, flat: &FlatModel| {
        CompileError::Internal(format!(
            "symbol `{}` has no slot in the generated code",
            flat.name_of(s)
        ))
    };

    let indicator_exprs = relations.indicators(&mut flat.arena);

    // Outputs: every variable of the model (kept or eliminated), in creation order; internal
    // in-stream placeholders are left out.
    let mut output_exprs = Vec::new();
    let mut output_syms = Vec::new();
    for i in 0..flat.syms.len() {
        let info = &flat.syms[i];
        if !matches!(info.role, Role::Variable) || is_internal_name(flat.name(SymId(i as u32))) {
            continue;
        }
        let s = SymId(i as u32);
        let e = match replacement.get(i).copied().flatten() {
            Some(r) => r,
            None if dae.access.contains_key(s) => flat.arena.sym(s),
            None => continue,
        };
        output_exprs.push(e);
        output_syms.push(s);
    }

    // Initial equations, rewritten over the kept unknowns.
    let init_roots: Vec<ExprId> = flat.initial_equations.iter().map(|e| e.residual).collect();
    // Without initial equations, skip the traversal: it would grow the arena's traversal buffers
    // to the (now largest) arena size for nothing.
    let init_res: Vec<ExprId> = if init_roots.is_empty() {
        Vec::new()
    } else {
        flat.arena.substitute_many(&init_roots, &mut |s| {
            replacement.get(s.0 as usize).copied().flatten()
        })
    };
    // Eight bytes per symbol, no reader left: not kept through the programs' compilation, the
    // compile's peak.
    drop(replacement);
    let init_origin: Vec<EqOrigin> = flat
        .initial_equations
        .iter()
        .map(|e| e.origin.clone())
        .collect();
    let mut init_entries = Vec::new();
    let mut init_jac_exprs = Vec::new();
    let mut syms = Vec::new();
    for (i, &r) in init_res.iter().enumerate() {
        syms.clear();
        flat.arena.symbols(r, &mut syms);
        for &s in &syms {
            let a = match dae.access.get(s) {
                Some(a) => a,
                None if param_slot.get(s.0 as usize).is_some_and(|&p| p != u32::MAX) => continue,
                None => {
                    return Err(CompileError::Initialization {
                        message: format!(
                            "initial equation `{}` uses `{}`, which is not an unknown of the simulated system",
                            init_origin[i].text,
                            flat.name_of(s)
                        ),
                        equations: vec![],
                        variables: vec![flat.name_of(s)],
                    })
                }
            };
            let d = flat
                .arena
                .diff(r, s)
                .map_err(|e| CompileError::Internal(e.to_string()))?;
            init_entries.push((i as u32, a));
            init_jac_exprs.push(d);
        }
    }

    // Every expression is built and the programs only read the arena: its traversal buffers
    // (8 bytes per node) and hash-consing table (8 to 16) would otherwise stay allocated through
    // the compilation's peak. A later query or new node makes them again.
    flat.arena.release_scratch();
    flat.arena.release_interning();
    // The residual program first: the Jacobian is derived from its instructions (forward-mode
    // differentiation of the tape, `Program::jacobian`) on a second thread while this one
    // compiles the other programs, in the order their errors were reported before. Deriving
    // it from the program instead of the expression DAG makes no expression nodes: for a large
    // model the symbolic Jacobian was most of the compile's work and memory.
    let bound = |p: Result<Program, t2t_expr::ProgramError>| {
        p.map_err(|t2t_expr::ProgramError::UnboundSymbol(s)| unbound(s, &flat))
    };
    let (residual, tape, [indicators, outputs, init_residual, init_jacobian], columns) = {
        let arena = &flat.arena;
        let relations = &relations;
        let slot_of = &slot_of;
        let compile =
            move |roots: &[ExprId]| Program::compile(arena, roots, &mut |s| slot_of(s), relations);
        let residual = bound(compile(&residuals))?;
        // Partials by `dF/dy` column `c` (key `c`) and `dF/dy'` column `c` (key `n + c`).
        let key = move |sl: Slot| match sl.bank {
            BANK_Y => Some(sl.index),
            BANK_YP => Some(n as u32 + sl.index),
            _ => None,
        };
        // A large residual program is differentiated in two halves of its rows, one per
        // thread, each with just the instructions its rows read (the few both read are then
        // evaluated twice); a small one on the second thread alone.
        let rows = residual.n_outputs();
        let split = residual.n_instructions() >= SPLIT_JACOBIAN_AT && rows >= 2;
        let (second, first, rest, columns) = std::thread::scope(|scope| {
            let residual = &residual;
            let second = scope.spawn(move || {
                let half = if split { rows / 2 } else { 0 };
                residual.jacobian_rows(half..rows, &mut |sl| key(sl))
            });
            let rest = [
                compile(&indicator_exprs),
                compile(&output_exprs),
                compile(&init_res),
                compile(&init_jac_exprs),
            ];
            // What does not need the Jacobian, while it is still being derived.
            let columns = Columns::of(&flat, &dae);
            let first = split.then(|| residual.jacobian_rows(0..rows / 2, &mut |sl| key(sl)));
            (second.join(), first, rest, columns)
        });
        let mut second = second
            .map_err(|_| CompileError::Internal("deriving the Jacobian program panicked".into()))?;
        let tape: Vec<ProgramJacobian> = match first {
            Some(first) => {
                let offset = (rows / 2) as u32;
                for e in &mut second.entries {
                    e.0 += offset;
                }
                vec![first, second]
            }
            None => vec![second],
        };
        let [indicators, outputs, init_residual, init_jacobian] = rest;
        (
            residual,
            tape,
            [
                bound(indicators)?,
                bound(outputs)?,
                bound(init_residual)?,
                bound(init_jacobian)?,
            ],
            columns,
        )
    };
    // The entries as `(row, column)` pairs in output order: the `dF/dy` entries, then the
    // `dF/dy'` ones (in 32 bits: millions of entries for a large model); each part's outputs
    // are scattered to their places in that order.
    // Sized exactly, and each part's destinations made in place: a large model's entries take
    // tens of megabytes.
    let total: usize = tape.iter().map(|p| p.entries.len()).sum();
    let n_y = tape
        .iter()
        .flat_map(|p| p.entries.iter())
        .filter(|&&(_, key)| (key as usize) < n)
        .count();
    let mut y_entries: Vec<(u32, u32)> = Vec::with_capacity(n_y);
    let mut yp_entries: Vec<(u32, u32)> = Vec::with_capacity(total - n_y);
    let mut dests: Vec<Vec<u32>> = tape.iter().map(|p| vec![0; p.entries.len()]).collect();
    for want_y in [true, false] {
        for (part, dest) in tape.iter().zip(&mut dests) {
            for (d, &(row, key)) in dest.iter_mut().zip(&part.entries) {
                let is_y = (key as usize) < n;
                if is_y != want_y {
                    continue;
                }
                *d = (y_entries.len() + yp_entries.len()) as u32;
                if is_y {
                    y_entries.push((row, key));
                } else {
                    yp_entries.push((row, key - n as u32));
                }
            }
        }
    }
    let mut jacobian = Vec::with_capacity(tape.len());
    for (part, dest) in tape.into_iter().zip(dests) {
        jacobian.push(JacobianPart {
            program: part.program,
            dest,
        });
    }
    // The CSC pattern: the rows of each column by a counting sort into one array (instead of a
    // vector per column), then sorted and deduplicated per column (a `dF/dy` and a `dF/dy'` entry
    // of the same row and column share a position).
    let mut col_ptr = vec![0usize; n + 1];
    for &(_, c) in y_entries.iter().chain(&yp_entries) {
        col_ptr[c as usize + 1] += 1;
    }
    for c in 0..n {
        col_ptr[c + 1] += col_ptr[c];
    }
    let mut rows = vec![0u32; col_ptr[n]];
    let mut fill = col_ptr[..n].to_vec();
    for &(i, c) in y_entries.iter().chain(&yp_entries) {
        rows[fill[c as usize]] = i;
        fill[c as usize] += 1;
    }
    drop(fill);
    let mut row_idx = Vec::with_capacity(rows.len());
    let mut start = 0;
    for c in 0..n {
        let col = &mut rows[start..col_ptr[c + 1]];
        start = col_ptr[c + 1];
        col.sort_unstable();
        let first = row_idx.len();
        for &i in col.iter() {
            if row_idx.len() == first || row_idx.last() != Some(&(i as usize)) {
                row_idx.push(i as usize);
            }
        }
        col_ptr[c + 1] = row_idx.len();
    }
    drop(rows);
    row_idx.shrink_to_fit();
    let pos = |i: u32, c: u32| -> u32 {
        let (a, b) = (col_ptr[c as usize], col_ptr[c as usize + 1]);
        (a + row_idx[a..b].binary_search(&(i as usize)).unwrap_or(0)) as u32
    };
    let jac_y_pos: Vec<u32> = y_entries.iter().map(|&(i, c)| pos(i, c)).collect();
    drop(y_entries);
    let jac_yp_pos: Vec<u32> = yp_entries.iter().map(|&(i, c)| pos(i, c)).collect();
    drop(yp_entries);

    stats.equations = structure.equations.len();
    stats.unknowns = structure.columns.len();
    stats.states = dae.differential.iter().filter(|&&d| d).count();
    stats.solver_unknowns = n;
    stats.jacobian_nnz = row_idx.len();
    stats.events = relations.len();
    stats.blocks = structure.block_sizes.len();
    stats.largest_block = structure.block_sizes.iter().copied().max().unwrap_or(0);
    let Columns {
        names,
        y0,
        fixed,
        nominal,
        row_origin,
    } = columns;
    Ok(CompiledModel {
        differential: dae.differential.clone(),
        flat,
        names,
        y0,
        fixed,
        nominal,
        param_syms,
        params,
        residual,
        jacobian,
        col_ptr,
        row_idx,
        jac_y_pos,
        jac_yp_pos,
        relations,
        indicators,
        outputs,
        output_syms,
        row_origin,
        init_residual,
        init_jacobian,
        init_entries,
        init_origin,
        stats,
        dae,
        structure,
    })
}

/// Runs `prog` over the banks `(y, y', params)`.
#[allow(clippy::too_many_arguments)]
fn run(
    prog: &Program,
    ws: &mut Workspace,
    params: &[f64],
    t: f64,
    y: &[f64],
    yp: &[f64],
    relations: Option<&[bool]>,
    out: &mut [f64],
) {
    let banks: [&[f64]; 3] = [y, yp, params];
    prog.eval(
        ws,
        &EvalContext {
            banks: &banks,
            time: t,
            relations,
        },
        out,
    );
}

/// Evaluation workspaces of a [`CompiledModel`], one per evaluating thread.
#[derive(Clone, Debug)]
pub struct Workspaces {
    init_residual: Workspace,
    init_jacobian: Workspace,
    residual: Workspace,
    /// Per Jacobian part: its workspace and its outputs.
    jacobian: Vec<(Workspace, Vec<f64>)>,
    indicators: Workspace,
    outputs: Workspace,
    jac_out: Vec<f64>,
}

impl CompiledModel {
    /// Number of unknowns.
    pub fn size(&self) -> usize {
        self.names.len()
    }

    /// Number of outputs (see [`CompiledModel::output_syms`]).
    pub fn n_outputs(&self) -> usize {
        self.output_syms.len()
    }

    /// The variable name of output `k`.
    pub fn output_name(&self, k: usize) -> String {
        self.flat.name_of(self.output_syms[k])
    }

    /// The unit of output `k`.
    pub fn output_unit(&self, k: usize) -> &str {
        &self.flat.sym(self.output_syms[k]).attrs.unit
    }

    /// Fresh workspaces.
    pub fn workspaces(&self) -> Workspaces {
        Workspaces {
            init_residual: self.init_residual.workspace(),
            init_jacobian: self.init_jacobian.workspace(),
            residual: self.residual.workspace(),
            jacobian: self
                .jacobian
                .iter()
                .map(|p| (p.program.workspace(), vec![0.0; p.program.n_outputs()]))
                .collect(),
            indicators: self.indicators.workspace(),
            outputs: self.outputs.workspace(),
            jac_out: vec![0.0; self.jacobian.iter().map(|p| p.dest.len()).sum()],
        }
    }

    /// Evaluates the residual `F(t, y, y')`.
    pub fn eval_residual(
        &self,
        ws: &mut Workspaces,
        t: f64,
        y: &[f64],
        yp: &[f64],
        rel: Option<&[bool]>,
        out: &mut [f64],
    ) {
        run(
            &self.residual,
            &mut ws.residual,
            &self.params,
            t,
            y,
            yp,
            rel,
            out,
        );
    }

    /// Writes `dF/dy + cj dF/dy'` in CSC order into `values`.
    #[allow(clippy::too_many_arguments)]
    pub fn assemble_jacobian(
        &self,
        ws: &mut Workspaces,
        t: f64,
        y: &[f64],
        yp: &[f64],
        rel: Option<&[bool]>,
        cj: f64,
        values: &mut [f64],
    ) {
        self.eval_parts_into(&mut ws.jacobian, t, y, yp, rel, &mut ws.jac_out);
        values.fill(0.0);
        let ny = self.jac_y_pos.len();
        for (k, &p) in self.jac_y_pos.iter().enumerate() {
            values[p as usize] += ws.jac_out[k];
        }
        for (k, &p) in self.jac_yp_pos.iter().enumerate() {
            values[p as usize] += cj * ws.jac_out[ny + k];
        }
    }

    /// Evaluates the raw Jacobian outputs: the `dF/dy` entries (positions `jac_y_pos`) followed
    /// by the `dF/dy'` entries (positions `jac_yp_pos`).
    pub fn eval_jacobian_parts(
        &self,
        ws: &mut Workspaces,
        t: f64,
        y: &[f64],
        yp: &[f64],
        rel: Option<&[bool]>,
        out: &mut [f64],
    ) {
        self.eval_parts_into(&mut ws.jacobian, t, y, yp, rel, out);
    }

    /// Runs every Jacobian part in its workspace and scatters its outputs into `out`.
    fn eval_parts_into(
        &self,
        parts_ws: &mut [(Workspace, Vec<f64>)],
        t: f64,
        y: &[f64],
        yp: &[f64],
        rel: Option<&[bool]>,
        out: &mut [f64],
    ) {
        for (part, (pws, pout)) in self.jacobian.iter().zip(parts_ws) {
            run(&part.program, pws, &self.params, t, y, yp, rel, pout);
            for (&d, &v) in part.dest.iter().zip(pout.iter()) {
                out[d as usize] = v;
            }
        }
    }

    /// `(row, column)` of a position in the CSC value array.
    pub fn entry_at(&self, pos: usize) -> (usize, usize) {
        let col = self.col_ptr.partition_point(|&p| p <= pos) - 1;
        (self.row_idx[pos], col)
    }

    /// Evaluates the initial equations (one value per equation).
    pub fn eval_init(
        &self,
        ws: &mut Workspaces,
        t: f64,
        y: &[f64],
        yp: &[f64],
        rel: Option<&[bool]>,
        out: &mut [f64],
    ) {
        run(
            &self.init_residual,
            &mut ws.init_residual,
            &self.params,
            t,
            y,
            yp,
            rel,
            out,
        );
    }

    /// Evaluates the partials of the initial equations, in the order of
    /// [`CompiledModel::init_entries`].
    pub fn eval_init_jacobian(
        &self,
        ws: &mut Workspaces,
        t: f64,
        y: &[f64],
        yp: &[f64],
        rel: Option<&[bool]>,
        out: &mut [f64],
    ) {
        run(
            &self.init_jacobian,
            &mut ws.init_jacobian,
            &self.params,
            t,
            y,
            yp,
            rel,
            out,
        );
    }

    /// Evaluates the event indicators.
    pub fn eval_indicators(
        &self,
        ws: &mut Workspaces,
        t: f64,
        y: &[f64],
        yp: &[f64],
        out: &mut [f64],
    ) {
        run(
            &self.indicators,
            &mut ws.indicators,
            &self.params,
            t,
            y,
            yp,
            None,
            out,
        );
    }

    /// Evaluates every output variable.
    pub fn eval_outputs(
        &self,
        ws: &mut Workspaces,
        t: f64,
        y: &[f64],
        yp: &[f64],
        rel: Option<&[bool]>,
        out: &mut [f64],
    ) {
        run(
            &self.outputs,
            &mut ws.outputs,
            &self.params,
            t,
            y,
            yp,
            rel,
            out,
        );
    }

    /// Live values of the event relations at a point (for initialization and after events).
    pub fn eval_relations(
        &self,
        ws: &mut Workspaces,
        t: f64,
        y: &[f64],
        yp: &[f64],
        out: &mut [bool],
    ) {
        let mut g = vec![0.0; self.relations.len()];
        self.eval_indicators(ws, t, y, yp, &mut g);
        for (k, o) in out.iter_mut().enumerate() {
            let (_, op, _, _) = self.relations.get(k);
            *o = op.holds(g[k], 0.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::is_internal_name;

    #[test]
    fn only_compiler_made_names_are_internal() {
        for internal in ["inStream(P0.inlet.h_outflow)", "aux0", "aux17"] {
            assert!(is_internal_name(internal), "{internal}");
        }
        for model in [
            "auxC.v",
            "aux",
            "auxiliary.T",
            "aux1.p.v",
            "P0.aux3",
            "C1.v",
        ] {
            assert!(!is_internal_name(model), "{model}");
        }
    }
}
