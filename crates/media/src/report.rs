//! CLI-facing property and atmosphere reports (`t2t props`, `t2t atmos`).

use crate::atmos;
use crate::error::{check_range, MediaError};
use crate::registry::{medium, Medium};

/// Default pressure of gas property reports when none is given, Pa.
pub const P_DEFAULT: f64 = 101_325.0;

/// Properties of medium `medium` at temperature `t` (K), pressure `p` (Pa, gases only; default
/// 101 325 Pa) and fuel-air ratio `far` (combustion gas only; default 0).
///
/// Returns `(name, value)` pairs in SI units: `T`, `p` (gases), `far` (combustion gas), `rho`,
/// `cp`, `h`, `mu`, `k`, `gamma` and `R` (gases), `Pr`. Inputs outside the medium's valid range
/// give [`MediaError::OutOfRange`]; `far` for a medium without it gives
/// [`MediaError::InvalidInput`].
pub fn props_report(
    medium_name: &str,
    t: f64,
    p: Option<f64>,
    far: Option<f64>,
) -> Result<Vec<(&'static str, f64)>, MediaError> {
    let m = medium(medium_name)?;
    match m {
        Medium::Gas(g) => {
            if far.is_some() && !g.has_far() {
                return Err(MediaError::InvalidInput {
                    what: g.name().to_string(),
                    message: "far (fuel-air ratio) applies only to CombustionGas".into(),
                });
            }
            let p = p.unwrap_or(P_DEFAULT);
            let f = far.unwrap_or(0.0);
            check_range(g.name(), "p", p, 1.0, 1e8)?;
            let cp = g.cp(t, f)?;
            let mu = g.mu(t, f)?;
            let k = g.k(t, f)?;
            let r = g.r(f);
            let mut v = vec![("T", t), ("p", p)];
            if g.has_far() {
                v.push(("far", f));
            }
            v.extend([
                ("rho", p / (r * t)),
                ("cp", cp),
                ("h", g.h(t, f)?),
                ("s", g.s(t, p, f)?),
                ("mu", mu),
                ("k", k),
                ("gamma", g.gamma(t, f)?),
                ("R", r),
                ("Pr", mu * cp / k),
            ]);
            Ok(v)
        }
        Medium::Liquid(l) => {
            if far.is_some() {
                return Err(MediaError::InvalidInput {
                    what: l.name.clone(),
                    message: "far (fuel-air ratio) applies only to CombustionGas".into(),
                });
            }
            if let Some(p) = p {
                check_range(&l.name, "p", p, 0.0, 1e9)?;
            }
            Ok(vec![
                ("T", t),
                ("rho", l.rho(t)?),
                ("cp", l.cp(t)?),
                ("h", l.h(t)?),
                ("mu", l.mu(t)?),
                ("k", l.k(t)?),
                ("Pr", l.pr(t)?),
            ])
        }
    }
}

/// U.S. Standard Atmosphere 1976 at `altitude_m` — geopotential (m′) unless `geometric` — with
/// hot/cold-day offset `delta_t` (K). Returns `T`, `p`, `rho`, `a` and, with a Mach number,
/// `TAS`, `q`, `Tt`, `pt` (SI units).
pub fn atmos_report(
    altitude_m: f64,
    geometric: bool,
    mach: Option<f64>,
    delta_t: f64,
) -> Result<Vec<(&'static str, f64)>, MediaError> {
    let s = if geometric {
        atmos::atmosphere_geometric(altitude_m, delta_t)?
    } else {
        atmos::atmosphere_geopotential(altitude_m, delta_t)?
    };
    let mut v = vec![("T", s.t), ("p", s.p), ("rho", s.rho), ("a", s.a)];
    if let Some(m) = mach {
        let f = atmos::flight_condition(&s, m)?;
        v.extend([("TAS", f.tas), ("q", f.q), ("Tt", f.tt), ("pt", f.pt)]);
    }
    Ok(v)
}
