//! # t2t-media: media, atmosphere, compressible flow and heat-transfer correlations
//!
//! **Owns:** thermophysical properties of gases and liquids, the U.S. Standard Atmosphere 1976,
//! flight-condition helpers, orifice and isentropic flow laws, heat-transfer and friction
//! correlations, each as plain Rust functions and as [`t2t_expr::ExternalFunction`]s with exact
//! partial derivatives.
//!
//! **Never:** knows about components, ports or netlists.
