//! Internal-flow heat transfer and friction correlations, with C1 blends through transition.
//!
//! - Gnielinski (1976): `Nu = (f/8)(Re − 1000) Pr / [1 + 12.7 (f/8)^½ (Pr^⅔ − 1)]`, Darcy `f`,
//!   valid 3000 ≤ Re ≤ 5·10⁶, 0.5 ≤ Pr ≤ 2000 (Incropera et al., *Fundamentals of Heat and Mass
//!   Transfer*, Eq. 8.62). The paper's Eq. 22 prints `f/2` and omits the square root; with the
//!   Darcy factor both must be `f/8` and `(f/8)^½` (see docs/physics/corrections.md).
//! - Gnielinski's simplified forms (paper Eqs. 23, 24; VDI Heat Atlas):
//!   `Nu = 0.0214 (Re^0.8 − 100) Pr^0.4` (0.5 ≤ Pr ≤ 1.5, 10⁴ ≤ Re ≤ 5·10⁶) and
//!   `Nu = 0.012 (Re^0.87 − 280) Pr^0.4` (1.5 ≤ Pr ≤ 500, 3·10³ ≤ Re ≤ 10⁶), each optionally times
//!   the entrance factor `1 + (D_h/L)^⅔`.
//! - Petukhov friction `f = (0.790 ln Re − 1.64)^−2` (3000 ≤ Re ≤ 5·10⁶, smooth tubes).
//! - Haaland (1983): `1/√f = −1.8 log10[(ε/D/3.7)^1.11 + 6.9/Re]`.
//! - Colebrook–White: `1/√f = −2 log10(ε/D/3.7 + 2.51/(Re √f))`, solved by Newton.
//! - Laminar fully developed (Shah & London 1978): tube Nu_T = 3.66, Nu_H = 48/11; rectangular
//!   ducts of aspect ratio α = short/long side:
//!   `Nu_H1 = 8.235 (1 − 2.0421α + 3.0853α² − 2.4765α³ + 1.0578α⁴ − 0.1861α⁵)`,
//!   `Nu_T = 7.541 (1 − 2.610α + 4.970α² − 5.119α³ + 2.702α⁴ − 0.548α⁵)`,
//!   `f·Re = 96 (1 − 1.3553α + 1.9467α² − 1.7012α³ + 0.9564α⁴ − 0.2537α⁵)`.
//! - Transition: between [`RE_LAMINAR`] = 2300 and [`RE_TURBULENT`] = 3000 the laminar and
//!   turbulent values are blended with the cubic smoothstep `w = 3x² − 2x³`, which is C1.

use std::sync::Arc;

use t2t_expr::ExternalFunction;

use crate::ad::{lift_root, smoothstep, AdFn, Kernel, Scalar};
use crate::error::{check_range, range_str, MediaError};

/// Upper Reynolds number of purely laminar flow in the blends.
pub const RE_LAMINAR: f64 = 2300.0;
/// Lower Reynolds number of purely turbulent flow in the blends.
pub const RE_TURBULENT: f64 = 3000.0;
/// Laminar fully developed Nusselt number of a circular tube, constant wall temperature.
pub const NU_TUBE_T: f64 = 3.66;
/// Laminar fully developed Nusselt number of a circular tube, constant heat flux (48/11).
pub const NU_TUBE_H: f64 = 48.0 / 11.0;

/// Gnielinski Nusselt number with a given Darcy friction factor `f`.
pub fn gnielinski<S: Scalar>(re: S, pr: S, f: S) -> S {
    let f8 = f / 8.0;
    f8 * (re - 1000.0) * pr / (f8.sqrt() * (pr.powf(2.0 / 3.0) - 1.0) * 12.7 + 1.0)
}
/// Petukhov Darcy friction factor for smooth tubes.
pub fn petukhov_f<S: Scalar>(re: S) -> S {
    (re.ln() * 0.790 - 1.64).powi(-2)
}
/// Gnielinski with the Petukhov friction factor.
pub fn gnielinski_petukhov<S: Scalar>(re: S, pr: S) -> S {
    gnielinski(re, pr, petukhov_f(re))
}
/// Entrance factor `1 + (D_h/L)^⅔` of paper Eqs. 22–24.
pub fn entrance_factor<S: Scalar>(dh_over_l: S) -> S {
    if dh_over_l.re() <= 0.0 {
        return S::cst(1.0);
    }
    dh_over_l.powf(2.0 / 3.0) + 1.0
}
/// Gnielinski simplified form for gases (paper Eq. 23), without entrance factor.
pub fn gnielinski_gas<S: Scalar>(re: S, pr: S) -> S {
    (re.powf(0.8) - 100.0) * pr.powf(0.4) * 0.0214
}
/// Gnielinski simplified form for liquids (paper Eq. 24), without entrance factor.
pub fn gnielinski_liquid<S: Scalar>(re: S, pr: S) -> S {
    (re.powf(0.87) - 280.0) * pr.powf(0.4) * 0.012
}
/// Haaland Darcy friction factor, relative roughness `rr = ε/D`.
pub fn haaland_f<S: Scalar>(re: S, rr: S) -> S {
    let a = if rr.re() > 0.0 {
        (rr / 3.7).powf(1.11)
    } else {
        S::cst(0.0)
    };
    let x = (a + re.recip() * 6.9).ln() * (-1.8 / std::f64::consts::LN_10);
    x.powi(-2)
}
/// Colebrook–White Darcy friction factor (Newton on `x = 1/√f` from the Haaland start; the
/// derivatives come from the implicit function theorem).
pub fn colebrook_f<S: Scalar>(re: S, rr: S) -> S {
    let (re0, rr0) = (re.re(), rr.re().max(0.0));
    let c = -2.0 / std::f64::consts::LN_10;
    let g = |x: f64| {
        let arg = rr0 / 3.7 + 2.51 * x / re0;
        (x - c * arg.ln(), 1.0 - c * (2.51 / re0) / arg)
    };
    let mut x = haaland_f(re0, rr0).powf(-0.5);
    for _ in 0..50 {
        let (r, d) = g(x);
        let dx = r / d;
        x -= dx;
        if dx.abs() <= 1e-15 * x.abs() {
            break;
        }
    }
    let order = re.order().max(rr.order());
    let rr_s = if rr.re() > 0.0 { rr } else { S::cst(0.0) };
    let xs = lift_root(x, order, |xs: S| {
        let arg = rr_s / 3.7 + xs * re.recip() * 2.51;
        (
            xs - arg.ln() * c,
            S::cst(1.0) - re.recip() * (2.51 * c) / arg,
        )
    });
    xs.powi(-2)
}
/// Laminar Darcy friction factor `fRe/Re` (64/Re for a tube).
pub fn laminar_f<S: Scalar>(re: S, f_re: S) -> S {
    f_re / re
}
/// Shah & London fully developed laminar Nusselt number, constant heat flux (H1), rectangular
/// duct with aspect ratio `alpha` = short/long side in [0, 1] (0: parallel plates, 8.235).
pub fn shah_london_nu_h1<S: Scalar>(alpha: S) -> S {
    poly5(alpha, 8.235, &[-2.0421, 3.0853, -2.4765, 1.0578, -0.1861])
}
/// Shah & London fully developed laminar Nusselt number, constant wall temperature (T).
pub fn shah_london_nu_t<S: Scalar>(alpha: S) -> S {
    poly5(alpha, 7.541, &[-2.610, 4.970, -5.119, 2.702, -0.548])
}
/// Shah & London laminar friction constant `f·Re` (Darcy) of a rectangular duct (96 for plates).
pub fn shah_london_f_re<S: Scalar>(alpha: S) -> S {
    poly5(alpha, 96.0, &[-1.3553, 1.9467, -1.7012, 0.9564, -0.2537])
}
fn poly5<S: Scalar>(a: S, scale: f64, c: &[f64; 5]) -> S {
    let a = if a.re() < 0.0 {
        S::cst(0.0)
    } else if a.re() > 1.0 {
        a.recip()
    } else {
        a
    };
    (a * (a * (a * (a * (a * c[4] + c[3]) + c[2]) + c[1]) + c[0]) + 1.0) * scale
}

/// Blend weight of the turbulent correlation: 0 below 2300, 1 above 3000, smoothstep between.
pub fn transition_weight<S: Scalar>(re: S) -> S {
    smoothstep((re - RE_LAMINAR) / (RE_TURBULENT - RE_LAMINAR))
}

fn re_floor<S: Scalar>(re: S) -> S {
    if re.re() < 1e-3 {
        S::cst(1e-3)
    } else {
        re
    }
}

/// Darcy friction factor through all regimes: laminar `f_re/Re` below 2300, Colebrook with
/// relative roughness `rr` above 3000, C1 smoothstep blend between. `Re` is floored at 1e-3.
pub fn friction_factor<S: Scalar>(re: S, rr: S, f_re: S) -> S {
    let re = re_floor(re);
    let w = transition_weight(re);
    if w.re() <= 0.0 {
        return laminar_f(re, f_re);
    }
    let turb = colebrook_f(re.max_re(RE_TURBULENT * 0.5), rr);
    if w.re() >= 1.0 {
        return turb;
    }
    laminar_f(re, f_re) * (S::cst(1.0) - w) + turb * w
}

/// Nusselt number through all regimes: `nu_lam` below 2300, Gnielinski–Petukhov above 3000,
/// C1 smoothstep blend between; Re floored at 1e-3.
pub fn nusselt<S: Scalar>(re: S, pr: S, nu_lam: S) -> S {
    let re = re_floor(re);
    let w = transition_weight(re);
    if w.re() <= 0.0 {
        return nu_lam;
    }
    let turb = gnielinski_petukhov(re, pr);
    if w.re() >= 1.0 {
        return turb;
    }
    nu_lam * (S::cst(1.0) - w) + turb * w
}

trait MaxRe {
    fn max_re(self, lo: f64) -> Self;
}
impl<S: Scalar> MaxRe for S {
    fn max_re(self, lo: f64) -> Self {
        if self.re() < lo {
            S::cst(lo)
        } else {
            self
        }
    }
}

/// Convective heat transfer coefficient `h = Nu k / D_h` (paper Eq. 25), W/(m²·K).
pub fn htc<S: Scalar>(nu: S, k: S, dh: S) -> S {
    nu * k / dh
}

/// Hydraulic diameter `4 A / P` from flow area and wetted perimeter, m.
pub fn hydraulic_diameter<S: Scalar>(area: S, wetted_perimeter: S) -> S {
    area * 4.0 / wetted_perimeter
}
/// Hydraulic diameter of a rectangular passage `2ab/(a+b)` (plain plate-fin channel of clear
/// fin spacing `a` and fin height `b`), m.
pub fn hydraulic_diameter_rect<S: Scalar>(a: S, b: S) -> S {
    a * b * 2.0 / (a + b)
}
/// Hydraulic diameter of an offset-strip-fin passage (Manglik & Bergles 1995, Exp. Therm. Fluid
/// Sci. 10:171): `D_h = 4 s h l / [2(s l + h l + t h) + t s]` with clear spacing `s`, clear height
/// `h`, strip length `l` and fin thickness `t`, m.
pub fn hydraulic_diameter_offset_strip<S: Scalar>(s: S, h: S, l: S, t: S) -> S {
    s * h * l * 4.0 / ((s * l + h * l + t * h) * 2.0 + t * s)
}
/// Aspect ratio (short/long side, in (0, 1]) of a rectangular passage.
pub fn aspect_ratio(a: f64, b: f64) -> f64 {
    if a <= b {
        a / b
    } else {
        b / a
    }
}

/// Checked Gnielinski–Petukhov Nusselt number (3000 ≤ Re ≤ 5e6, 0.5 ≤ Pr ≤ 2000).
pub fn gnielinski_petukhov_checked(re: f64, pr: f64) -> Result<f64, MediaError> {
    check_range("Gnielinski", "Re", re, 3000.0, 5e6)?;
    check_range("Gnielinski", "Pr", pr, 0.5, 2000.0)?;
    Ok(gnielinski_petukhov(re, pr))
}

/// Which correlation a [`correlation_function`] evaluates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Correlation {
    /// Gnielinski Nu(Re, Pr, f).
    Gnielinski,
    /// Gnielinski with Petukhov f: Nu(Re, Pr).
    GnielinskiPetukhov,
    /// Paper Eq. 23: Nu(Re, Pr, D_h/L).
    GnielinskiGas,
    /// Paper Eq. 24: Nu(Re, Pr, D_h/L).
    GnielinskiLiquid,
    /// Petukhov f(Re).
    PetukhovF,
    /// Haaland f(Re, ε/D).
    HaalandF,
    /// Colebrook f(Re, ε/D).
    ColebrookF,
    /// All-regime friction f(Re, ε/D, fRe_laminar).
    FrictionBlend,
    /// All-regime Nusselt Nu(Re, Pr, Nu_laminar).
    NusseltBlend,
    /// Shah & London Nu_H1(α).
    ShahLondonNuH1,
    /// Shah & London Nu_T(α).
    ShahLondonNuT,
    /// Shah & London fRe(α).
    ShahLondonFRe,
    /// Heat transfer coefficient h(Nu, k, D_h) (paper Eq. 25).
    Htc,
    /// Entrance factor 1 + (D_h/L)^⅔ of (D_h/L).
    EntranceFactor,
    /// Hydraulic diameter 4A/P of (A, P).
    HydraulicDiameter,
    /// Rectangular-passage hydraulic diameter of (a, b).
    HydraulicDiameterRect,
    /// Offset-strip-fin hydraulic diameter of (s, h, l, t).
    HydraulicDiameterOffsetStrip,
}

struct CorrKernel(Correlation);
impl Kernel for CorrKernel {
    fn arity(&self) -> usize {
        use Correlation::*;
        match self.0 {
            PetukhovF | ShahLondonNuH1 | ShahLondonNuT | ShahLondonFRe | EntranceFactor => 1,
            GnielinskiPetukhov
            | HaalandF
            | ColebrookF
            | HydraulicDiameter
            | HydraulicDiameterRect => 2,
            HydraulicDiameterOffsetStrip => 4,
            _ => 3,
        }
    }
    fn eval<S: Scalar>(&self, a: &[S]) -> S {
        use Correlation::*;
        match self.0 {
            Gnielinski => gnielinski(a[0], a[1], a[2]),
            GnielinskiPetukhov => gnielinski_petukhov(a[0], a[1]),
            GnielinskiGas => gnielinski_gas(a[0], a[1]) * entrance_factor(a[2]),
            GnielinskiLiquid => gnielinski_liquid(a[0], a[1]) * entrance_factor(a[2]),
            PetukhovF => petukhov_f(a[0]),
            HaalandF => haaland_f(a[0], a[1]),
            ColebrookF => colebrook_f(a[0], a[1]),
            FrictionBlend => friction_factor(a[0], a[1], a[2]),
            NusseltBlend => nusselt(a[0], a[1], a[2]),
            ShahLondonNuH1 => shah_london_nu_h1(a[0]),
            ShahLondonNuT => shah_london_nu_t(a[0]),
            ShahLondonFRe => shah_london_f_re(a[0]),
            Htc => htc(a[0], a[1], a[2]),
            EntranceFactor => entrance_factor(a[0]),
            HydraulicDiameter => hydraulic_diameter(a[0], a[1]),
            HydraulicDiameterRect => hydraulic_diameter_rect(a[0], a[1]),
            HydraulicDiameterOffsetStrip => hydraulic_diameter_offset_strip(a[0], a[1], a[2], a[3]),
        }
    }
    fn check(&self, a: &[f64]) -> Result<(), String> {
        use Correlation::*;
        let w = format!("{:?}", self.0);
        match self.0 {
            Gnielinski | GnielinskiPetukhov => {
                range_str(&w, "Re", a[0], 3000.0, 5e6)?;
                range_str(&w, "Pr", a[1], 0.5, 2000.0)
            }
            GnielinskiGas => {
                range_str(&w, "Re", a[0], 1e4, 5e6)?;
                range_str(&w, "Pr", a[1], 0.5, 1.5)
            }
            GnielinskiLiquid => {
                range_str(&w, "Re", a[0], 3e3, 1e6)?;
                range_str(&w, "Pr", a[1], 1.5, 500.0)
            }
            PetukhovF => range_str(&w, "Re", a[0], 3000.0, 5e6),
            HaalandF | ColebrookF => {
                range_str(&w, "Re", a[0], 4000.0, 1e8)?;
                range_str(&w, "eps/D", a[1], 0.0, 0.05)
            }
            FrictionBlend => {
                range_str(&w, "Re", a[0], 1e-3, 1e8)?;
                range_str(&w, "eps/D", a[1], 0.0, 0.05)
            }
            NusseltBlend => {
                range_str(&w, "Re", a[0], 1e-3, 5e6)?;
                range_str(&w, "Pr", a[1], 0.5, 2000.0)
            }
            ShahLondonNuH1 | ShahLondonNuT | ShahLondonFRe => {
                range_str(&w, "alpha", a[0], 0.0, 1.0)
            }
            Htc => {
                range_str(&w, "k", a[1], 0.0, 1e3)?;
                range_str(&w, "D_h", a[2], 1e-9, 1e3)
            }
            EntranceFactor => range_str(&w, "D_h/L", a[0], 0.0, 1.0),
            HydraulicDiameter | HydraulicDiameterRect | HydraulicDiameterOffsetStrip => {
                for v in a {
                    range_str(&w, "dimension", *v, 1e-9, 1e3)?;
                }
                Ok(())
            }
        }
    }
}

/// A correlation as an [`ExternalFunction`] (arguments as listed on [`Correlation`]), named
/// `"corr.<Variant>"`.
pub fn correlation_function(c: Correlation) -> Arc<dyn ExternalFunction> {
    AdFn::new(format!("corr.{c:?}"), CorrKernel(c)).shared()
}
