//! # t2t-solve: numerics for implicit DAEs
//!
//! **Owns:** the variable-order BDF integrator for F(t, y, y') = 0, Newton iterations, sparse and
//! dense linear algebra, event location, consistent initialization and steady-state solves.
//!
//! **Never:** depends on the modeling crates (expressions, components, netlists). A tool builder
//! hands it any implicit DAE through its problem trait.
