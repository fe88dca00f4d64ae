//! # t2t-media: media, atmosphere, compressible flow and heat-transfer correlations
//!
//! **Owns:** thermophysical properties of gases and liquids, the U.S. Standard Atmosphere 1976,
//! flight-condition helpers, orifice and isentropic flow laws, heat-transfer and friction
//! correlations, each as plain Rust functions and as [`t2t_expr::ExternalFunction`]s with exact
//! partial derivatives.
//!
//! **Never:** knows about components, ports or netlists.
//!
//! Units are SI everywhere: K, Pa, kg/m³, J/kg, J/(kg·K), Pa·s, W/(m·K), kg/s.
//!
//! Every function is written once, generically over [`ad::Scalar`]; the `f64` instance is the
//! plain Rust function and the hyper-dual instance gives exact partial derivatives of any order
//! (see [`ad`]). Physics, sources and validation: `docs/physics/media.md`.
//!
//! ```
//! use t2t_media::{medium, Gas, GasProp};
//! // Plain functions.
//! let air = Gas::air();
//! let cp = air.cp(300.0, 0.0).unwrap();
//! assert!((cp - 1004.83).abs() < 0.01);
//! // The same property as an ExternalFunction with exact partials.
//! let h = air.function(GasProp::H);
//! assert!((h.partial(0).unwrap().eval(&[300.0]) - cp).abs() < 1e-9);
//! // By medium name, with a kind for port checks.
//! let pao = medium("PAO").unwrap();
//! let (mu, args) = pao.function("mu").unwrap();
//! assert_eq!(args, ["T"]);
//! assert!(mu.eval(&[293.15]) > 0.0);
//! ```

pub mod ad;
pub mod atmos;
pub mod error;
pub mod flow;
pub mod gas;
pub mod heat;
pub mod liquid;
pub mod registry;
pub mod report;
pub mod turbo;

pub use error::MediaError;
pub use gas::{Gas, GasProp};
pub use liquid::{Liquid, LiquidProp};
pub use registry::{
    medium, medium_names, register_liquid, register_table_file, Medium, MediumKind,
};
pub use report::{atmos_report, props_report};
