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
    pantelides, pantelides_with, pantelides_with_flags, DiffRequest, PantelidesOptions,
    PantelidesResult,
};
pub use tearing::{tear, TearingResult};
