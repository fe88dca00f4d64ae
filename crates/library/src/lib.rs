//! # t2t-library: the standard component library
//!
//! **Owns:** built-in components for every domain, implemented through [`t2t_domain::Component`].
//!
//! **Never:** reaches into the compiler or solver; a component only declares itself.
