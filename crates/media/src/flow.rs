//! Compressible flow: isentropic relations and the orifice / valve mass-flow law.
//!
//! # Orifice (paper Eqs. 13–17, corrected)
//!
//! Upstream stagnation state (p0, T0), back pressure pb, pr = pb/p0, critical ratio
//! `pr* = (2/(γ+1))^(γ/(γ−1))`:
//!
//! `ṁ = Cd A p0 sqrt( 2γ/((γ−1) R T0) · Ψ(max(pr, pr*)) )`, `Ψ(r) = r^(2/γ) − r^((γ+1)/γ)`.
//!
//! For pr ≤ pr* this equals the choked form `Cd A p0/√T0 · √(γ/R) · (2/(γ+1))^((γ+1)/(2(γ−1)))`.
//! Ψ has its maximum at pr*, so the clamp is C1 (the slope is zero on both sides of pr*).
//!
//! Near pb = p0 the slope `dṁ/dΔp ~ 1/√Δp` is unbounded; inside `|Δp| < δ`,
//! `δ = dp_reg_rel · (p1 + p2)/2`, each half of the band is a cubic Hermite through `ṁ = 0` with
//! slope `s0` at Δp = 0 and the exact value and slope at `Δp = ±δ` (the odd-cubic slope
//! `(3ṁ − ṁ'δ)/(2δ)` averaged over both sides). The result is C1, strictly monotone in Δp,
//! exactly zero at Δp = 0 and exact for `|Δp| ≥ δ`. Reverse flow (p2 > p1) swaps the roles of the
//! two sides and uses T2 as the upstream temperature; the sign of ṁ is the flow direction 1 → 2.

use std::sync::Arc;

use t2t_expr::ExternalFunction;

use crate::ad::{AdFn, Kernel, Scalar};
use crate::error::{check_range, range_str, MediaError};

/// Critical (choking) pressure ratio `(2/(γ+1))^(γ/(γ−1))`; 0.5282818 for γ = 1.4.
pub fn critical_pressure_ratio(gamma: f64) -> f64 {
    (2.0 / (gamma + 1.0)).powf(gamma / (gamma - 1.0))
}
/// Static-to-total temperature ratio `T/Tt = 1/(1 + (γ−1)/2 M²)`.
pub fn t_ratio<S: Scalar>(mach: S, gamma: f64) -> S {
    (mach * mach * (0.5 * (gamma - 1.0)) + 1.0).recip()
}
/// Static-to-total pressure ratio `p/pt = (T/Tt)^(γ/(γ−1))`.
pub fn p_ratio<S: Scalar>(mach: S, gamma: f64) -> S {
    t_ratio(mach, gamma).powf(gamma / (gamma - 1.0))
}
/// Static-to-total density ratio `ρ/ρt = (T/Tt)^(1/(γ−1))`.
pub fn rho_ratio<S: Scalar>(mach: S, gamma: f64) -> S {
    t_ratio(mach, gamma).powf(1.0 / (gamma - 1.0))
}
/// Area ratio `A/A* = (1/M) [(2/(γ+1)) (1 + (γ−1)/2 M²)]^((γ+1)/(2(γ−1)))`.
pub fn area_ratio<S: Scalar>(mach: S, gamma: f64) -> S {
    let base = (mach * mach * (0.5 * (gamma - 1.0)) + 1.0) * (2.0 / (gamma + 1.0));
    base.powf((gamma + 1.0) / (2.0 * (gamma - 1.0))) / mach
}
/// Mach number from the static-to-total pressure ratio `p/pt` (0 < p/pt ≤ 1):
/// `M = sqrt(2/(γ−1) ((p/pt)^(−(γ−1)/γ) − 1))` (paper Eq. 14 with the ratio the right way up).
pub fn mach_from_p_ratio<S: Scalar>(p_over_pt: S, gamma: f64) -> S {
    let x = p_over_pt.powf(-(gamma - 1.0) / gamma) - 1.0;
    if x.re() <= 0.0 {
        return S::cst(0.0);
    }
    (x * (2.0 / (gamma - 1.0))).sqrt()
}
/// Mass-flow function `ṁ √(R Tt)/(A pt) = √γ M (1 + (γ−1)/2 M²)^(−(γ+1)/(2(γ−1)))`
/// (NASA Glenn "mass flow choking" page).
pub fn mass_flow_parameter<S: Scalar>(mach: S, gamma: f64) -> S {
    mach * gamma.sqrt()
        * (mach * mach * (0.5 * (gamma - 1.0)) + 1.0).powf(-(gamma + 1.0) / (2.0 * (gamma - 1.0)))
}

/// Which isentropic relation an [`isentropic_function`] evaluates (argument: M, or p/pt for
/// `MachFromPRatio`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isentropic {
    /// T/Tt(M).
    TRatio,
    /// p/pt(M).
    PRatio,
    /// ρ/ρt(M).
    RhoRatio,
    /// A/A*(M).
    AreaRatio,
    /// M(p/pt).
    MachFromPRatio,
    /// ṁ√(R Tt)/(A pt) (M).
    MassFlowParameter,
}

struct IsenKernel(Isentropic, f64);
impl Kernel for IsenKernel {
    fn arity(&self) -> usize {
        1
    }
    fn eval<S: Scalar>(&self, a: &[S]) -> S {
        let g = self.1;
        match self.0 {
            Isentropic::TRatio => t_ratio(a[0], g),
            Isentropic::PRatio => p_ratio(a[0], g),
            Isentropic::RhoRatio => rho_ratio(a[0], g),
            Isentropic::AreaRatio => area_ratio(a[0], g),
            Isentropic::MachFromPRatio => mach_from_p_ratio(a[0], g),
            Isentropic::MassFlowParameter => mass_flow_parameter(a[0], g),
        }
    }
    fn check(&self, a: &[f64]) -> Result<(), String> {
        match self.0 {
            Isentropic::MachFromPRatio => range_str("isentropic M(p/pt)", "p/pt", a[0], 1e-6, 1.0),
            Isentropic::AreaRatio => range_str("isentropic A/A*", "M", a[0], 1e-6, 20.0),
            _ => range_str("isentropic relation", "M", a[0], 0.0, 20.0),
        }
    }
}

/// An isentropic relation with constant `gamma` as an [`ExternalFunction`] of one argument,
/// named `"isentropic.<Variant>(gamma=..)"`.
pub fn isentropic_function(rel: Isentropic, gamma: f64) -> Arc<dyn ExternalFunction> {
    AdFn::new(
        format!("isentropic.{rel:?}(gamma={gamma})"),
        IsenKernel(rel, gamma),
    )
    .shared()
}

/// Gas and regularisation parameters of an orifice.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrificeGas {
    /// Ratio of specific heats.
    pub gamma: f64,
    /// Gas constant, J/(kg·K).
    pub r: f64,
    /// Half-width of the regularisation band around Δp = 0, relative to the mean pressure
    /// (clamped to 1e-6..0.1). Default 0.005.
    pub dp_reg_rel: f64,
}

impl Default for OrificeGas {
    fn default() -> Self {
        OrificeGas {
            gamma: 1.4,
            r: crate::atmos::R_AIR,
            dp_reg_rel: 0.005,
        }
    }
}

impl OrificeGas {
    fn rel(&self) -> f64 {
        if self.dp_reg_rel.is_finite() {
            self.dp_reg_rel.clamp(1e-6, 0.1)
        } else {
            0.005
        }
    }
    fn psi<S: Scalar>(&self, r: S) -> S {
        let g = self.gamma;
        r.powf(2.0 / g) - r.powf((g + 1.0) / g)
    }
    fn dpsi<S: Scalar>(&self, r: S) -> S {
        let g = self.gamma;
        r.powf(2.0 / g - 1.0) * (2.0 / g) - r.powf(1.0 / g) * ((g + 1.0) / g)
    }
    /// Forward flow per unit Cd·A, pu ≥ pd assumed: returns (ṁ/(Cd A), d/dΔp at fixed mean).
    fn fwd<S: Scalar>(&self, pu: S, pd: S, tu: S) -> (S, S) {
        let g = self.gamma;
        let prc = critical_pressure_ratio(g);
        let c = (tu * ((g - 1.0) * self.r)).recip() * (2.0 * g);
        let r = pd / pu;
        if r.re() <= prc {
            let psi = S::cst(self.psi(prc));
            let m = pu * (c * psi).sqrt();
            // dṁ/dΔp at fixed mean: ½∂/∂pu − ½∂/∂pd = ½ ṁ/pu.
            return (m, m / pu * 0.5);
        }
        // ṁ = sqrt(c G), G = pu² Ψ(pd/pu).
        let psi = self.psi(r);
        let dpsi = self.dpsi(r);
        let gg = pu * pu * psi;
        let m = (c * gg).sqrt();
        let dg_dpu = pu * psi * 2.0 - pd * dpsi;
        let dg_dpd = pu * dpsi;
        let dm = (dg_dpu - dg_dpd) * c * 0.5 / (m * 2.0);
        (m, dm)
    }
    /// Signed mass flow 1 → 2 per unit Cd·A.
    fn flow<S: Scalar>(&self, p1: S, p2: S, t1: S, t2: S) -> S {
        let p1 = if p1.re() < 1.0 { S::cst(1.0) } else { p1 };
        let p2 = if p2.re() < 1.0 { S::cst(1.0) } else { p2 };
        let t1 = if t1.re() < 1.0 { S::cst(1.0) } else { t1 };
        let t2 = if t2.re() < 1.0 { S::cst(1.0) } else { t2 };
        let x = p1 - p2;
        let pm = (p1 + p2) * 0.5;
        let d = pm * self.rel();
        if x.re() >= d.re() {
            return self.fwd(p1, p2, t1).0;
        }
        if x.re() <= -d.re() {
            return -self.fwd(p2, p1, t2).0;
        }
        let hi = pm + d * 0.5;
        let lo = pm - d * 0.5;
        let (mp, dmp) = self.fwd(hi, lo, t1);
        let (mr, dmr) = self.fwd(hi, lo, t2);
        let ap = (mp * 3.0 - dmp * d) / (d * 2.0);
        let ar = (mr * 3.0 - dmr * d) / (d * 2.0);
        let s0 = (ap + ar) * 0.5;
        // Hermite basis on t in [0, 1].
        let herm = |t: S, m: S, dm: S| {
            let t2_ = t * t;
            let t3 = t2_ * t;
            let h10 = t3 - t2_ * 2.0 + t;
            let h01 = t2_ * 3.0 - t3 * 2.0;
            let h11 = t3 - t2_;
            h10 * d * s0 + h01 * m + h11 * d * dm
        };
        if x.re() >= 0.0 {
            herm(x / d, mp, dmp)
        } else {
            -herm(-x / d, mr, dmr)
        }
    }
}

/// Orifice mass flow from side 1 to side 2 (kg/s, negative for reverse flow): pressures `p1`,
/// `p2` (Pa, stagnation upstream), temperatures `t1`, `t2` (K; the upstream one is used), flow
/// area `area` (m²) and discharge coefficient `cd`. See the module docs for the regularisation.
pub fn orifice_mdot(
    p1: f64,
    p2: f64,
    t1: f64,
    t2: f64,
    area: f64,
    cd: f64,
    gas: &OrificeGas,
) -> f64 {
    cd * area * gas.flow(p1, p2, t1, t2)
}

/// [`orifice_mdot`] with range checks (pressures 1 Pa–100 MPa, temperatures 1–6000 K,
/// area ≥ 0, 0 ≤ cd ≤ 1).
pub fn orifice_mdot_checked(
    p1: f64,
    p2: f64,
    t1: f64,
    t2: f64,
    area: f64,
    cd: f64,
    gas: &OrificeGas,
) -> Result<f64, MediaError> {
    check_orifice(&[p1, p2, t1, t2, area, cd]).map_err(|message| MediaError::InvalidInput {
        what: "orifice".into(),
        message,
    })?;
    Ok(orifice_mdot(p1, p2, t1, t2, area, cd, gas))
}

fn check_orifice(a: &[f64]) -> Result<(), String> {
    range_str("orifice", "p1", a[0], 1.0, 1e8)?;
    range_str("orifice", "p2", a[1], 1.0, 1e8)?;
    range_str("orifice", "T1", a[2], 1.0, 6000.0)?;
    range_str("orifice", "T2", a[3], 1.0, 6000.0)?;
    range_str("orifice", "area", a[4], 0.0, 1e3)?;
    range_str("orifice", "cd", a[5], 0.0, 1.0)
}

struct OrificeKernel(OrificeGas);
impl Kernel for OrificeKernel {
    fn arity(&self) -> usize {
        6
    }
    fn eval<S: Scalar>(&self, a: &[S]) -> S {
        a[5] * a[4] * self.0.flow(a[0], a[1], a[2], a[3])
    }
    fn check(&self, a: &[f64]) -> Result<(), String> {
        check_orifice(a)
    }
}

/// The orifice law as an [`ExternalFunction`] of `(p1, p2, T1, T2, area, cd)`, named
/// `"orifice(gamma=..,R=..,reg=..)"`.
pub fn orifice_function(gas: OrificeGas) -> Arc<dyn ExternalFunction> {
    AdFn::new(
        format!("orifice(gamma={},R={},reg={})", gas.gamma, gas.r, gas.rel()),
        OrificeKernel(gas),
    )
    .shared()
}

/// Checks the γ argument of the isentropic helpers.
pub fn check_gamma(gamma: f64) -> Result<(), MediaError> {
    check_range(
        "isentropic relation",
        "gamma",
        gamma,
        1.0 + 1e-9,
        5.0 / 3.0 + 1e-9,
    )
}

/// Incompressible (liquid) orifice / valve: `ṁ = Cd A sqrt(2 ρ |Δp|) sign(Δp)` (T-MATS
/// `Vol_Valve` form), `Δp = p1 − p2`. Inside `|Δp| < dp_reg` (Pa) the square root is replaced by
/// the odd cubic `a Δp + b Δp³` matching value and slope at ±dp_reg (C1, monotone, zero at 0).
pub fn liquid_orifice_mdot<S: Scalar>(dp: S, rho: S, area: S, cd: S, dp_reg: f64) -> S {
    let d = if dp_reg.is_finite() && dp_reg > 0.0 {
        dp_reg
    } else {
        1.0
    };
    let rho = if rho.re() < 0.0 { S::cst(0.0) } else { rho };
    let k = cd * area * (rho * 2.0).sqrt();
    let x = dp.re();
    if x >= d {
        k * dp.sqrt()
    } else if x <= -d {
        -(k * (-dp).sqrt())
    } else {
        // a = 1.25 K/√δ, b = −0.25 K/δ^2.5
        k * (dp * (1.25 / d.sqrt()) - dp * dp * dp * (0.25 / d.powf(2.5)))
    }
}

struct LiquidOrificeKernel(f64);
impl Kernel for LiquidOrificeKernel {
    fn arity(&self) -> usize {
        4
    }
    fn eval<S: Scalar>(&self, a: &[S]) -> S {
        liquid_orifice_mdot(a[0], a[1], a[2], a[3], self.0)
    }
    fn check(&self, a: &[f64]) -> Result<(), String> {
        range_str("liquid orifice", "dp", a[0], -1e9, 1e9)?;
        range_str("liquid orifice", "rho", a[1], 1e-3, 2e4)?;
        range_str("liquid orifice", "area", a[2], 0.0, 1e3)?;
        range_str("liquid orifice", "cd", a[3], 0.0, 1.0)
    }
}

/// [`liquid_orifice_mdot`] as an [`ExternalFunction`] of `(dp, rho, area, cd)` with
/// regularisation half-width `dp_reg` (Pa), named `"liquid_orifice(reg=..)"`.
pub fn liquid_orifice_function(dp_reg: f64) -> Arc<dyn ExternalFunction> {
    AdFn::new(
        format!("liquid_orifice(reg={dp_reg})"),
        LiquidOrificeKernel(dp_reg),
    )
    .shared()
}
