//! # t2t-compile: from a netlist to a compiled DAE
//!
//! **Owns:** instantiation and flattening, connection sets, alias elimination, structural analysis
//! (through t2t-structure), index reduction, code generation of the residual and Jacobian programs.
//!
//! **Never:** integrates in time; never reads anything but what the netlist loader hands it.
