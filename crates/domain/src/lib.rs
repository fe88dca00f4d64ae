//! # t2t-domain: physical domains, ports and the component interface
//!
//! **Owns:** the port domains (gas, liquid, heat, shaft, electrical, signal) and their variables,
//! the [`Component`] trait through which a component declares ports, parameters, variables and
//! equations, and the registry that maps type names to components.
//!
//! **Never:** reads files or knows about the netlist format; never does numerics.

mod build;
mod decl;
mod port;
mod registry;
mod text;

pub use build::{
    intern, BuildError, Builder, Component, EqOrigin, ParamValue, Sink, VarAttrs, VarOverrides,
};
pub use decl::{ComponentDecl, ParamDecl, ParamDefault, ParamKind, StateSelect, VarDoc};
pub use port::{Domain, MediumSpec, PortDecl, PortVar, VarKind};
pub use registry::Registry;
pub use text::TextComponent;
