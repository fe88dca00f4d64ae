//! # t2t-domain: physical domains, ports and the component interface
//!
//! **Owns:** the port domains (gas, liquid, heat, shaft, electrical, signal) and their variables,
//! the [`Component`] trait through which a component declares ports, parameters, variables and
//! equations, and the registry that maps type names to components.
//!
//! **Never:** reads files or knows about the netlist format; never does numerics.
