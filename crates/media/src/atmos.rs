//! U.S. Standard Atmosphere 1976 (NOAA-S/T 76-1562) from −5 km to 86 km geometric altitude, and
//! flight-condition helpers.
//!
//! Two altitude conventions, named in every function:
//! - **geopotential** altitude `H` (m′), the variable of the USSA-76 layer formulas;
//! - **geometric** altitude `z` (m), converted with `H = r0 z / (r0 + z)`, r0 = 6 356 766 m.
//!
//! They differ by 0.37 % in pressure at 40 kft (18823.0 Pa geometric vs 18753.9 Pa geopotential).
//!
//! Constants (USSA-76 Table 1): g0 = 9.80665 m/s², R* = 8314.32 J/(kmol·K),
//! M0 = 28.9644 kg/kmol, T0 = 288.15 K, p0 = 101 325 Pa, γ = 1.4. Layers (H in km′, lapse in K/km′):
//! 0 −6.5, 11 0, 20 +1.0, 32 +2.8, 47 0, 51 −2.8, 71 −2.0, up to 84.852. Above 80 km the returned
//! temperature is the molecular-scale temperature T_M (USSA-76 kinetic temperature differs by the
//! factor M/M0 ≥ 0.99958 there; pressure, density and speed of sound are exact).
//!
//! Hot/cold days: a temperature offset `delta_t` is added to the standard temperature at the same
//! pressure (pressure altitude preserved); density and speed of sound follow from the offset
//! temperature. Temperature has slope discontinuities at layer boundaries (a property of the
//! standard), so derivatives are one-sided there.

use std::sync::Arc;

use t2t_expr::ExternalFunction;

use crate::ad::{AdFn, Scalar};
use crate::error::{check_range, range_str, MediaError};

/// Standard gravity, m/s².
pub const G0: f64 = 9.80665;
/// USSA-76 universal gas constant, J/(kmol·K).
pub const R_STAR: f64 = 8314.32;
/// Sea-level mean molar mass of air, kg/kmol.
pub const M0: f64 = 28.9644;
/// Gas constant of air used by USSA-76, J/(kg·K).
pub const R_AIR: f64 = R_STAR / M0;
/// Ratio of specific heats used for the speed of sound.
pub const GAMMA_AIR: f64 = 1.4;
/// Effective Earth radius for the geopotential conversion, m.
pub const R0_EARTH: f64 = 6_356_766.0;
/// Lowest and highest geopotential altitude, m′.
pub const H_RANGE: (f64, f64) = (-5000.0, 84852.0);
/// Lowest and highest geometric altitude, m.
pub const Z_RANGE: (f64, f64) = (-5004.0, 86000.0);

const HB: [f64; 8] = [
    0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0, 84852.0,
];
const LB: [f64; 7] = [-0.0065, 0.0, 0.001, 0.0028, 0.0, -0.0028, -0.002];

/// Base temperatures and pressures of the layers, computed from the layer formulas.
fn bases() -> ([f64; 7], [f64; 7]) {
    let mut t = [0.0; 7];
    let mut p = [0.0; 7];
    t[0] = 288.15;
    p[0] = 101325.0;
    for i in 1..7 {
        let (tt, pp) = layer::<f64>(i - 1, HB[i], t[i - 1], p[i - 1]);
        t[i] = tt;
        p[i] = pp;
    }
    (t, p)
}

fn layer<S: Scalar>(i: usize, h: S, tb: f64, pb: f64) -> (S, S) {
    let gmr = G0 * M0 / R_STAR;
    let dh = h - HB[i];
    if LB[i] == 0.0 {
        (S::cst(tb), (dh * (-gmr / tb)).exp() * pb)
    } else {
        let t = dh * LB[i] + tb;
        let p = (t / tb).powf(-gmr / LB[i]) * pb;
        (t, p)
    }
}

fn layer_index(h: f64) -> usize {
    let mut i = 0;
    while i < 6 && h >= HB[i + 1] {
        i += 1;
    }
    i
}

/// `(T, p)` at geopotential altitude `h` (generic for derivatives).
fn tp_geopotential<S: Scalar>(h: S) -> (S, S) {
    // Base values are constants; computing them is cheap (7 layer evaluations) and allocation-free.
    let (tb, pb) = bases();
    let i = layer_index(h.re());
    layer(i, h, tb[i], pb[i])
}

fn to_geopotential<S: Scalar>(z: S) -> S {
    z * R0_EARTH / (z + R0_EARTH)
}

/// Geopotential altitude H (m′) from geometric altitude z (m).
pub fn geopotential_from_geometric(z: f64) -> f64 {
    to_geopotential(z)
}
/// Geometric altitude z (m) from geopotential altitude H (m′).
pub fn geometric_from_geopotential(h: f64) -> f64 {
    R0_EARTH * h / (R0_EARTH - h)
}

/// The standard-atmosphere state at one altitude.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AtmosState {
    /// Static temperature (with the hot/cold-day offset), K.
    pub t: f64,
    /// Static pressure, Pa.
    pub p: f64,
    /// Density, kg/m³.
    pub rho: f64,
    /// Speed of sound, m/s.
    pub a: f64,
}

fn state_from_tp(t_std: f64, p: f64, delta_t: f64) -> AtmosState {
    let t = t_std + delta_t;
    AtmosState {
        t,
        p,
        rho: p / (R_AIR * t),
        a: (GAMMA_AIR * R_AIR * t).sqrt(),
    }
}

fn check_dt(delta_t: f64) -> Result<(), MediaError> {
    check_range(
        "atmosphere temperature offset",
        "delta_t",
        delta_t,
        -100.0,
        100.0,
    )
}

/// USSA-76 state at **geopotential** altitude `h` (m′), temperature offset `delta_t` (K).
pub fn atmosphere_geopotential(h: f64, delta_t: f64) -> Result<AtmosState, MediaError> {
    check_range(
        "USSA-76 (geopotential altitude)",
        "H",
        h,
        H_RANGE.0,
        H_RANGE.1,
    )?;
    check_dt(delta_t)?;
    let (t, p) = tp_geopotential(h);
    Ok(state_from_tp(t, p, delta_t))
}

/// USSA-76 state at **geometric** altitude `z` (m), temperature offset `delta_t` (K).
pub fn atmosphere_geometric(z: f64, delta_t: f64) -> Result<AtmosState, MediaError> {
    check_range("USSA-76 (geometric altitude)", "z", z, Z_RANGE.0, Z_RANGE.1)?;
    check_dt(delta_t)?;
    let (t, p) = tp_geopotential(to_geopotential(z));
    Ok(state_from_tp(t, p, delta_t))
}

/// Which atmosphere quantity an [`atmosphere_function`] returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AtmosQuantity {
    /// Temperature T(alt, ΔT), K.
    T,
    /// Pressure p(alt), Pa (the offset does not change pressure; the argument is still taken).
    P,
    /// Density ρ(alt, ΔT), kg/m³.
    Rho,
    /// Speed of sound a(alt, ΔT), m/s.
    A,
}

struct AtmosKernel {
    q: AtmosQuantity,
    geometric: bool,
}

impl crate::ad::Kernel for AtmosKernel {
    fn arity(&self) -> usize {
        2
    }
    fn eval<S: Scalar>(&self, a: &[S]) -> S {
        let h = if self.geometric {
            to_geopotential(a[0])
        } else {
            a[0]
        };
        let (t, p) = tp_geopotential(h);
        let t = t + a[1];
        match self.q {
            AtmosQuantity::T => t,
            AtmosQuantity::P => p,
            AtmosQuantity::Rho => p / (t * R_AIR),
            AtmosQuantity::A => (t * (GAMMA_AIR * R_AIR)).sqrt(),
        }
    }
    fn check(&self, a: &[f64]) -> Result<(), String> {
        if self.geometric {
            range_str(
                "USSA-76 (geometric altitude)",
                "z",
                a[0],
                Z_RANGE.0,
                Z_RANGE.1,
            )?;
        } else {
            range_str(
                "USSA-76 (geopotential altitude)",
                "H",
                a[0],
                H_RANGE.0,
                H_RANGE.1,
            )?;
        }
        range_str(
            "atmosphere temperature offset",
            "delta_t",
            a[1],
            -100.0,
            100.0,
        )
    }
}

/// An atmosphere quantity as an [`ExternalFunction`] of `(altitude, delta_t)`; the altitude is
/// geometric (m) if `geometric`, else geopotential (m′). Names: `"ussa76.T_geopotential"`,
/// `"ussa76.p_geometric"`, ...
pub fn atmosphere_function(q: AtmosQuantity, geometric: bool) -> Arc<dyn ExternalFunction> {
    let tag = match q {
        AtmosQuantity::T => "T",
        AtmosQuantity::P => "p",
        AtmosQuantity::Rho => "rho",
        AtmosQuantity::A => "a",
    };
    let conv = if geometric {
        "geometric"
    } else {
        "geopotential"
    };
    AdFn::new(format!("ussa76.{tag}_{conv}"), AtmosKernel { q, geometric }).shared()
}

// ---------------------------------------------------------------------------------------------
// Flight conditions.

/// Flight-condition results at a Mach number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlightState {
    /// True airspeed, m/s.
    pub tas: f64,
    /// Dynamic pressure ½ρV² = ½γpM², Pa.
    pub q: f64,
    /// Total temperature, K.
    pub tt: f64,
    /// Total (isentropic stagnation) pressure, Pa.
    pub pt: f64,
}

/// True airspeed `M·sqrt(γ R T)`, m/s.
pub fn true_airspeed<S: Scalar>(mach: S, t: S, gamma: f64, r: f64) -> S {
    mach * (t * (gamma * r)).sqrt()
}
/// Dynamic pressure `½ γ p M²`, Pa.
pub fn dynamic_pressure<S: Scalar>(p: S, mach: S, gamma: f64) -> S {
    p * mach * mach * (0.5 * gamma)
}
/// Total temperature `T (1 + (γ−1)/2 M²)`, K.
pub fn total_temperature<S: Scalar>(t: S, mach: S, gamma: f64) -> S {
    t * (mach * mach * (0.5 * (gamma - 1.0)) + 1.0)
}
/// Total pressure `p (1 + (γ−1)/2 M²)^(γ/(γ−1))`, Pa.
pub fn total_pressure<S: Scalar>(p: S, mach: S, gamma: f64) -> S {
    p * (mach * mach * (0.5 * (gamma - 1.0)) + 1.0).powf(gamma / (gamma - 1.0))
}
/// Inlet ram recovery `pt2/pt0` of MIL-E-5007D: 1 for M ≤ 1, `1 − 0.075 (M − 1)^1.35` for M > 1
/// (C1 at M = 1 because the exponent exceeds 1).
pub fn ram_recovery_mil_e_5007<S: Scalar>(mach: S) -> S {
    if mach.re() <= 1.0 {
        S::cst(1.0)
    } else {
        S::cst(1.0) - (mach - 1.0).powf(1.35) * 0.075
    }
}

/// Flight condition from a static atmosphere state and Mach number `mach` (0 to 5), air with
/// γ = 1.4 and the USSA-76 gas constant.
pub fn flight_condition(s: &AtmosState, mach: f64) -> Result<FlightState, MediaError> {
    check_range("flight condition", "Mach", mach, 0.0, 5.0)?;
    Ok(FlightState {
        tas: true_airspeed(mach, s.t, GAMMA_AIR, R_AIR),
        q: dynamic_pressure(s.p, mach, GAMMA_AIR),
        tt: total_temperature(s.t, mach, GAMMA_AIR),
        pt: total_pressure(s.p, mach, GAMMA_AIR),
    })
}

/// Which flight-condition quantity a [`flight_function`] returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FlightQuantity {
    /// TAS(M, T), m/s.
    Tas,
    /// q(p, M), Pa.
    Q,
    /// Tt(T, M), K.
    Tt,
    /// pt(p, M), Pa.
    Pt,
    /// Ram recovery η(M) (MIL-E-5007D).
    RamRecovery,
}

struct FlightKernel {
    q: FlightQuantity,
    gamma: f64,
    r: f64,
}
impl crate::ad::Kernel for FlightKernel {
    fn arity(&self) -> usize {
        if self.q == FlightQuantity::RamRecovery {
            1
        } else {
            2
        }
    }
    fn eval<S: Scalar>(&self, a: &[S]) -> S {
        match self.q {
            FlightQuantity::Tas => true_airspeed(a[0], a[1], self.gamma, self.r),
            FlightQuantity::Q => dynamic_pressure(a[0], a[1], self.gamma),
            FlightQuantity::Tt => total_temperature(a[0], a[1], self.gamma),
            FlightQuantity::Pt => total_pressure(a[0], a[1], self.gamma),
            FlightQuantity::RamRecovery => ram_recovery_mil_e_5007(a[0]),
        }
    }
    fn check(&self, a: &[f64]) -> Result<(), String> {
        let m = match self.q {
            FlightQuantity::Tas => a[0],
            FlightQuantity::RamRecovery => a[0],
            _ => a[1],
        };
        range_str("flight condition", "Mach", m, 0.0, 5.0)
    }
}

/// A flight-condition quantity as an [`ExternalFunction`], with constant `gamma` and gas constant
/// `r`. Arguments: `Tas` (M, T), `Q` (p, M), `Tt` (T, M), `Pt` (p, M), `RamRecovery` (M).
pub fn flight_function(q: FlightQuantity, gamma: f64, r: f64) -> Arc<dyn ExternalFunction> {
    let tag = match q {
        FlightQuantity::Tas => "tas",
        FlightQuantity::Q => "q",
        FlightQuantity::Tt => "Tt",
        FlightQuantity::Pt => "pt",
        FlightQuantity::RamRecovery => "ram_recovery_mil_e_5007",
    };
    AdFn::new(
        format!("flight.{tag}(gamma={gamma},R={r})"),
        FlightKernel { q, gamma, r },
    )
    .shared()
}
