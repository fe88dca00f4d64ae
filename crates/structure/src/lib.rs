//! # t2t-structure: structural analysis of equation systems
//!
//! **Owns:** graph algorithms on the bipartite incidence structure of equations and unknowns:
//! maximum matching, block lower triangular ordering, Dulmage-Mendelsohn decomposition, Pantelides
//! index reduction (structural part), dummy-derivative state selection, tearing.
//!
//! **Never:** touches expressions, names, files or numerics; it sees only integer ids and
//! incidence lists, so every algorithm here is testable on hand-made graphs.
//!
//! Every algorithm is iterative (no recursion) and near-linear in the number of incidence
//! entries; see each function's doc comment for its complexity, and `docs/structure.md` for the
//! papers and a worked example (the index-3 pendulum).
//!
//! ```
//! use t2t_structure::*;
//! // Pendulum: x0 y1 vx2 vy3 F4 dx5 dy6 dvx7 dvy8.
//! let v = VarId;
//! let inc = Incidence::from_lists(9, [
//!     vec![v(5), v(2)],       // der(x) = vx
//!     vec![v(6), v(3)],       // der(y) = vy
//!     vec![v(7), v(0), v(4)], // der(vx) = -x F
//!     vec![v(8), v(1), v(4)], // der(vy) = -y F - g
//!     vec![v(0), v(1)],       // x^2 + y^2 = L^2
//! ])?;
//! let mut der = vec![None; 9];
//! for i in 0..4 { der[i] = Some(v(5 + i as u32)); }
//! let p = pantelides(&inc, &der, &PantelidesOptions::default())?;
//! assert_eq!(p.diff_count, vec![1, 1, 0, 0, 2]);
//! let d = dummy_derivatives(&p, &[StatePriority::Default; 9])?;
//! assert_eq!(d.states, vec![v(0), v(2)]); // x, vx
//! // Sort the index-1 system: all equations, all non-state variables.
//! let mask = d.unknown_mask();
//! let m = maximum_matching(&p.incidence, &MatchOptions { allowed_vars: Some(&mask), ..Default::default() })?;
//! let b = blt(&p.incidence, &m)?;
//! verify::verify_blt(&p.incidence, &m, &b)?;
//! for block in b.blocks().filter(|b| b.len() > 1) {
//!     let t = tear(&p.incidence, block.eqs, block.vars)?;
//!     verify::verify_tearing(&p.incidence, block.eqs, block.vars, &t)?;
//! }
//! # Ok::<(), StructureError>(())
//! ```

mod blt;
mod dm;
mod dummy;
mod error;
mod ids;
mod incidence;
mod matching;
pub(crate) mod pantelides;
mod tearing;
pub mod verify;

pub use blt::{blt, dependency_graph, Block, Blt};
pub use dm::{
    dulmage_mendelsohn, over_determined_subset, smallest_offending_subset, under_determined_subset,
    DmDecomposition, Offending, OffendingKind,
};
pub use dummy::{
    dummy_derivatives, dummy_derivatives_checked, DummyDerivatives, LevelChoice, StatePriority,
};
pub use error::{Result, StructureError};
pub use ids::{EqId, VarId, MAX_IDS};
pub use incidence::{Incidence, IncidenceBuilder, Transpose};
pub use matching::{maximum_matching, MatchOptions, Matching};
pub use pantelides::{
    derivative_inverse, pantelides, pantelides_with, pantelides_with_flags, pantelides_with_owned,
    DiffRequest, PantelidesOptions, PantelidesResult,
};
pub use tearing::{tear, TearingResult};
