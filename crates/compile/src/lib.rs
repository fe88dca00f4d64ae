//! # t2t-compile: from a netlist to a compiled DAE
//!
//! **Owns:** instantiation and flattening, connection sets, alias elimination, structural analysis
//! (through t2t-structure), index reduction, code generation of the residual and Jacobian programs.
//!
//! **Never:** integrates in time; never reads anything but what the netlist loader hands it.
//!
//! **Pipeline:** [`Flattener`] (instances and connections -> [`FlatModel`]) -> [`alias::eliminate_all`]
//! -> [`analyze::analyze`] (balance, Pantelides, dummy derivatives, BLT) -> [`codegen::generate`]
//! ([`CompiledModel`] with residual, Jacobian, indicator and output programs). [`compile_flat`]
//! runs the stages after flattening.

pub mod alias;
pub mod analyze;
mod bits;
pub mod codegen;
mod connect;
mod error;
mod flat;
pub mod instantiate;
pub mod reduce;

pub use analyze::{Access, Dae, DaeBlocks, DaeEquation};
pub use codegen::{CompileStats, CompiledModel, Workspaces, BANK_P, BANK_Y, BANK_YP};
pub use connect::MIXING_EPS;
pub use error::{Anchor, CompileError, EqRef};
pub use flat::{
    ConnectionAlias, ConnectionText, FlatEquation, FlatModel, Flattener, InstanceInfo, PortInfo,
    PortVars, Role, SymInfo, MAX_PORT_VARS,
};
pub use instantiate::{instantiate, instantiate_with, ModelInfo, SpanIndex};

use std::time::Instant;

use t2t_expr::SymId;

use crate::bits::Bits;

/// The kept equations' residuals with their origins, moved out of the flat equation list
/// (`kept` ascending, as alias elimination returns it): a clone would touch the two shared
/// reference counts of each of hundreds of thousands of origins once more, for nothing.
fn kept_origins(
    flat_equations: Vec<FlatEquation>,
    kept: &[usize],
    residuals: Vec<t2t_expr::ExprId>,
) -> Vec<(t2t_expr::ExprId, t2t_domain::EqOrigin)> {
    if !kept.windows(2).all(|w| w[0] < w[1]) {
        return kept
            .iter()
            .zip(residuals)
            .map(|(&i, r)| (r, flat_equations[i].origin.clone()))
            .collect();
    }
    let mut out = Vec::with_capacity(kept.len());
    let mut all = flat_equations.into_iter().enumerate();
    for (&i, r) in kept.iter().zip(residuals) {
        if let Some((_, eq)) = all.by_ref().find(|&(j, _)| j == i) {
            out.push((r, eq.origin));
        }
    }
    out
}

/// Compiles a flat model: alias elimination, structural analysis and index reduction, code
/// generation.
///
/// # Errors
/// Structural problems (over- or under-determined, failed index reduction) and conflicting
/// fixed start values.
pub fn compile_flat(mut flat: FlatModel) -> Result<CompiledModel, Vec<CompileError>> {
    let mut stats = CompileStats {
        components: flat.instances.len(),
        flat_equations: flat.equations.len() + flat.connection_aliases.len(),
        flat_variables: flat
            .syms
            .iter()
            .filter(|s| matches!(s.role, Role::Variable))
            .count(),
        ..CompileStats::default()
    };
    stats.arena_nodes.push(("flatten", flat.arena.len()));
    let t = Instant::now();
    let residuals: Vec<t2t_expr::ExprId> = flat.equations.iter().map(|e| e.residual).collect();
    let alias::Eliminated {
        residuals,
        kept,
        mut replacement,
        n_aliases,
        n_constants,
    } = alias::eliminate_all(&mut flat, residuals, 8).map_err(|e| vec![e])?;
    stats.aliases += n_aliases;
    stats.constants += n_constants;
    // The equations move into the DAE here; the flat model's list (every equation before alias
    // elimination, about 50 bytes each) would otherwise stay allocated through code generation,
    // the compile's peak, with no reader left.
    let equations = kept_origins(std::mem::take(&mut flat.equations), &kept, residuals);
    let unknowns: Vec<SymId> = (0..flat.syms.len())
        .filter(|&i| matches!(flat.syms[i].role, Role::Variable) && replacement[i].is_none())
        .map(|i| SymId(i as u32))
        .collect();
    stats.timings.push(("alias", t.elapsed().as_secs_f64()));
    stats.arena_nodes.push(("alias", flat.arena.len()));
    let t = Instant::now();
    let (dae, incidence) =
        analyze::analyze_with_incidence(&mut flat, equations, &unknowns).map_err(|e| vec![e])?;
    stats.timings.push(("structure", t.elapsed().as_secs_f64()));
    stats.arena_nodes.push(("structure", flat.arena.len()));
    let t = Instant::now();
    let (reduced, eliminated) = reduce::reduce_with_incidence(&mut flat, &dae, &incidence);
    drop(incidence);
    replacement.resize(flat.syms.len(), None);
    if !eliminated.solved.is_empty() {
        // The earlier replacements in symbol order (no list of their symbols: millions of
        // entries in a large model), taken before the solved columns are written in.
        let roots: Vec<t2t_expr::ExprId> = replacement.iter().flatten().copied().collect();
        // The solved columns' map is `replacement` restricted to them, a bit per symbol instead
        // of a second dense table of expressions. `earlier_too` marks the solved symbols that
        // had a replacement already (none in practice: solved columns are unknowns): they are
        // among `roots`, and keep the solved expression.
        let mut solved = Bits::new(flat.syms.len());
        let mut earlier_too = Bits::new(flat.syms.len());
        for &(s, e) in &eliminated.solved {
            let i = s.0 as usize;
            if !solved.contains(i) && replacement[i].is_some() {
                earlier_too.set(i);
            }
            solved.set(i);
            replacement[i] = Some(e);
        }
        let rewritten = flat.arena.substitute_many(&roots, &mut |s| {
            if solved.contains(s.0 as usize) {
                replacement[s.0 as usize]
            } else {
                None
            }
        });
        drop(roots);
        let mut rewritten = rewritten.into_iter();
        for (i, r) in replacement.iter_mut().enumerate() {
            let Some(r) = r else { continue };
            if !solved.contains(i) {
                *r = rewritten
                    .next()
                    .expect("one rewritten replacement per earlier one");
            } else if earlier_too.contains(i) {
                rewritten.next();
            }
        }
    }
    stats.timings.push(("causalize", t.elapsed().as_secs_f64()));
    stats.arena_nodes.push(("causalize", flat.arena.len()));
    let t = Instant::now();
    let mut compiled =
        codegen::generate(flat, reduced, dae, replacement, stats).map_err(|e| vec![e])?;
    compiled
        .stats
        .timings
        .push(("codegen", t.elapsed().as_secs_f64()));
    let nodes = compiled.flat.arena.len();
    compiled.stats.arena_nodes.push(("codegen", nodes));
    Ok(compiled)
}

#[cfg(test)]
mod tests {
    use super::*;
    use t2t_domain::EqOrigin;
    use t2t_expr::ExprId;

    fn eqs(arena: &mut t2t_expr::Arena, n: u32) -> Vec<FlatEquation> {
        (0..n)
            .map(|i| FlatEquation {
                residual: arena.constant(f64::from(i)),
                origin: EqOrigin {
                    component: "c".into(),
                    text: format!("eq{i}").into(),
                    tag: Some(i),
                },
            })
            .collect()
    }

    #[test]
    fn kept_origins_pair_each_residual_with_its_equation() {
        let mut arena = t2t_expr::Arena::new();
        for kept in [vec![0, 2, 3, 6], vec![5, 1, 3], vec![], vec![6]] {
            let residuals: Vec<ExprId> = kept
                .iter()
                .map(|&i| arena.constant(100.0 + i as f64))
                .collect();
            let all = eqs(&mut arena, 7);
            let got = kept_origins(all, &kept, residuals.clone());
            let texts: Vec<String> = got.iter().map(|(_, o)| o.text.to_string()).collect();
            let want: Vec<String> = kept.iter().map(|i| format!("eq{i}")).collect();
            assert_eq!(texts, want, "{kept:?}");
            assert_eq!(got.iter().map(|e| e.0).collect::<Vec<_>>(), residuals);
        }
    }
}
