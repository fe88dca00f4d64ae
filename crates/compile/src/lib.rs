//! # t2t-compile: from a netlist to a compiled DAE
//!
//! **Owns:** instantiation and flattening, connection sets, alias elimination, structural analysis
//! (through t2t-structure), index reduction, code generation of the residual and Jacobian programs.
//!
//! **Never:** integrates in time; never reads anything but what the netlist loader hands it.
//!
//! **Pipeline:** [`Flattener`] (instances and connections -> [`FlatModel`]) -> [`alias::eliminate`]
//! -> [`analyze::analyze`] (balance, Pantelides, dummy derivatives, BLT) -> [`codegen::generate`]
//! ([`CompiledModel`] with residual, Jacobian, indicator and output programs). [`compile_flat`]
//! runs the stages after flattening.

pub mod alias;
pub mod analyze;
pub mod codegen;
mod connect;
mod error;
mod flat;

pub use analyze::{Access, Dae, DaeEquation};
pub use codegen::{CompileStats, CompiledModel, Workspaces, BANK_P, BANK_Y, BANK_YP};
pub use connect::MIXING_EPS;
pub use error::{Anchor, CompileError, EqRef};
pub use flat::{FlatEquation, FlatModel, Flattener, InstanceInfo, PortInfo, Role, SymInfo};

use std::time::Instant;

use t2t_expr::SymId;

/// Compiles a flat model: alias elimination, structural analysis and index reduction, code
/// generation.
///
/// # Errors
/// Structural problems (over- or under-determined, failed index reduction) and conflicting
/// fixed start values.
pub fn compile_flat(mut flat: FlatModel) -> Result<CompiledModel, Vec<CompileError>> {
    let mut stats = CompileStats {
        components: flat.instances.len(),
        flat_equations: flat.equations.len(),
        flat_variables: flat
            .syms
            .iter()
            .filter(|s| matches!(s.role, Role::Variable))
            .count(),
        ..CompileStats::default()
    };
    let t = Instant::now();
    let aliases = alias::eliminate(&mut flat).map_err(|e| vec![e])?;
    stats.aliases = aliases.n_aliases;
    stats.constants = aliases.n_constants;
    let kept_roots: Vec<t2t_expr::ExprId> = aliases
        .kept
        .iter()
        .map(|&i| flat.equations[i].residual)
        .collect();
    let repl = &aliases.replacement;
    let substituted = flat.arena.substitute_many(&kept_roots, &mut |s| {
        repl.get(s.0 as usize).copied().flatten()
    });
    let equations: Vec<_> = aliases
        .kept
        .iter()
        .zip(substituted)
        .map(|(&i, r)| (r, flat.equations[i].origin.clone()))
        .collect();
    let unknowns: Vec<SymId> = (0..flat.syms.len())
        .filter(|&i| {
            matches!(flat.syms[i].role, Role::Variable) && aliases.replacement[i].is_none()
        })
        .map(|i| SymId(i as u32))
        .collect();
    stats.timings.push(("alias", t.elapsed().as_secs_f64()));
    let t = Instant::now();
    let dae = analyze::analyze(&mut flat, equations, &unknowns).map_err(|e| vec![e])?;
    stats.timings.push(("structure", t.elapsed().as_secs_f64()));
    let t = Instant::now();
    let mut compiled =
        codegen::generate(flat, dae, &aliases.replacement, stats).map_err(|e| vec![e])?;
    compiled
        .stats
        .timings
        .push(("codegen", t.elapsed().as_secs_f64()));
    Ok(compiled)
}
