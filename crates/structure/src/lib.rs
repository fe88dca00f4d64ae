//! # t2t-structure: structural analysis of equation systems
//!
//! **Owns:** graph algorithms on the bipartite incidence structure of equations and unknowns:
//! maximum matching, block lower triangular ordering, Dulmage-Mendelsohn decomposition, Pantelides
//! index reduction (structural part), dummy-derivative state selection, tearing.
//!
//! **Never:** touches expressions, names, files or numerics; it sees only integer ids and
//! incidence lists, so every algorithm here is testable on hand-made graphs.
