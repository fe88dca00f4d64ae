//! Incompressible liquids: property curves of temperature, built-in aircraft fluids and
//! user tables.
//!
//! Each property is a [`Curve`] of temperature (K). Tabulated data use a monotone piecewise-cubic
//! Hermite interpolant (Fritsch–Carlson / PCHIP: C1, no overshoot), extended linearly with the end
//! slope outside the table (C1); viscosity tables are interpolated in `ln μ`. Enthalpy is the exact
//! integral of the cp curve, `h(T) = ∫_{298.15 K}^{T} cp dT` (J/kg, zero at 298.15 K), so
//! `dh/dT = cp` holds to rounding.
//!
//! Built-in fluids and their sources are listed in `docs/physics/media.md` and on each constructor.

use std::sync::Arc;

use t2t_expr::ExternalFunction;

use crate::ad::{AdFn, Kernel, Scalar};
use crate::error::{check_range, range_str, MediaError};

/// Reference temperature of liquid enthalpies (h = 0), K.
pub const T_REF_LIQUID: f64 = 298.15;
const C_TO_K: f64 = 273.15;

/// Monotone piecewise-cubic Hermite interpolant (Fritsch–Carlson, with the three-point end
/// slopes of Fritsch & Butland as in SciPy's `PchipInterpolator`), linear outside the knots.
#[derive(Clone, Debug, PartialEq)]
pub struct Pchip {
    x: Vec<f64>,
    y: Vec<f64>,
    d: Vec<f64>,
    /// Integral from x[0] to x[i].
    cum: Vec<f64>,
}

impl Pchip {
    /// Builds the interpolant; `x` must be strictly increasing with at least two points.
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Result<Pchip, String> {
        let n = x.len();
        if n < 2 || y.len() != n {
            return Err(format!(
                "need at least two points with matching lengths (got {n})"
            ));
        }
        for i in 1..n {
            if x[i] <= x[i - 1] || !x[i].is_finite() {
                return Err(format!(
                    "abscissae not strictly increasing at point {} ({} after {})",
                    i + 1,
                    x[i],
                    x[i - 1]
                ));
            }
        }
        let h: Vec<f64> = (0..n - 1).map(|i| x[i + 1] - x[i]).collect();
        let del: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
        let mut d = vec![0.0; n];
        if n == 2 {
            d[0] = del[0];
            d[1] = del[0];
        } else {
            for k in 1..n - 1 {
                if del[k - 1] * del[k] <= 0.0 {
                    d[k] = 0.0;
                } else {
                    let w1 = 2.0 * h[k] + h[k - 1];
                    let w2 = h[k] + 2.0 * h[k - 1];
                    d[k] = (w1 + w2) / (w1 / del[k - 1] + w2 / del[k]);
                }
            }
            let edge = |h0: f64, h1: f64, m0: f64, m1: f64| {
                let dd = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1);
                if dd.signum() != m0.signum() {
                    0.0
                } else if m0.signum() != m1.signum() && dd.abs() > 3.0 * m0.abs() {
                    3.0 * m0
                } else {
                    dd
                }
            };
            d[0] = edge(h[0], h[1], del[0], del[1]);
            d[n - 1] = edge(h[n - 2], h[n - 3], del[n - 2], del[n - 3]);
        }
        let mut p = Pchip {
            x,
            y,
            d,
            cum: vec![0.0; n],
        };
        for i in 1..n {
            p.cum[i] = p.cum[i - 1] + p.piece_integral(i - 1, p.x[i]);
        }
        Ok(p)
    }
    fn piece_integral<S: Scalar>(&self, i: usize, t: S) -> S {
        let h = self.x[i + 1] - self.x[i];
        let s = (t - self.x[i]) / h;
        let s2 = s * s;
        let s3 = s2 * s;
        let s4 = s3 * s;
        let i00 = s4 * 0.5 - s3 + s;
        let i10 = s4 * 0.25 - s3 * (2.0 / 3.0) + s2 * 0.5;
        let i01 = s3 - s4 * 0.5;
        let i11 = s4 * 0.25 - s3 * (1.0 / 3.0);
        (i00 * self.y[i] + i10 * (h * self.d[i]) + i01 * self.y[i + 1] + i11 * (h * self.d[i + 1]))
            * h
    }
    fn interval(&self, t: f64) -> usize {
        let n = self.x.len();
        match self.x.partition_point(|&xi| xi <= t) {
            0 => 0,
            k if k >= n => n - 2,
            k => k - 1,
        }
    }
    /// Value at `t`.
    pub fn eval<S: Scalar>(&self, t: S) -> S {
        let n = self.x.len();
        let tr = t.re();
        if tr <= self.x[0] {
            return (t - self.x[0]) * self.d[0] + self.y[0];
        }
        if tr >= self.x[n - 1] {
            return (t - self.x[n - 1]) * self.d[n - 1] + self.y[n - 1];
        }
        let i = self.interval(tr);
        let h = self.x[i + 1] - self.x[i];
        let s = (t - self.x[i]) / h;
        let s2 = s * s;
        let s3 = s2 * s;
        let h00 = s3 * 2.0 - s2 * 3.0 + 1.0;
        let h10 = s3 - s2 * 2.0 + s;
        let h01 = s2 * 3.0 - s3 * 2.0;
        let h11 = s3 - s2;
        h00 * self.y[i] + h10 * (h * self.d[i]) + h01 * self.y[i + 1] + h11 * (h * self.d[i + 1])
    }
    /// `∫_{x[0]}^{t}` of the interpolant (with its linear extensions).
    pub fn integral<S: Scalar>(&self, t: S) -> S {
        let n = self.x.len();
        let tr = t.re();
        if tr <= self.x[0] {
            let u = t - self.x[0];
            return u * self.y[0] + u * u * (0.5 * self.d[0]);
        }
        if tr >= self.x[n - 1] {
            let u = t - self.x[n - 1];
            return u * self.y[n - 1] + u * u * (0.5 * self.d[n - 1]) + self.cum[n - 1];
        }
        let i = self.interval(tr);
        self.piece_integral(i, t) + self.cum[i]
    }
    /// Knot abscissae.
    pub fn knots(&self) -> &[f64] {
        &self.x
    }
}

/// A property as a function of temperature (K).
#[derive(Clone, Debug, PartialEq)]
pub enum Curve {
    /// Polynomial `Σ c_i (T − t0)^i`.
    Poly {
        /// Expansion point, K.
        t0: f64,
        /// Coefficients, lowest order first.
        c: Vec<f64>,
    },
    /// Monotone cubic interpolation of a table.
    Pchip(Pchip),
    /// `exp` of a monotone cubic interpolation of `ln y` (for viscosities).
    LogPchip(Pchip),
    /// `Σ a_i exp(b_i (T − t0))`.
    ExpSum {
        /// Reference temperature, K.
        t0: f64,
        /// `(a_i, b_i)` pairs.
        terms: Vec<(f64, f64)>,
    },
    /// ASTM D341 (Walther) kinematic viscosity `log10 log10(ν + 0.7) = a − b log10 T`
    /// (ν in cSt, T in K); evaluates to ν in m²/s.
    Walther {
        /// Intercept.
        a: f64,
        /// Slope.
        b: f64,
    },
}

impl Curve {
    /// Linear function of Celsius temperature `c0 + c1 (T − 273.15)`.
    pub fn linear_celsius(c0: f64, c1: f64) -> Curve {
        Curve::Poly {
            t0: C_TO_K,
            c: vec![c0, c1],
        }
    }
    /// Monotone cubic through `(T °C, value)` points.
    pub fn pchip_celsius(points: &[(f64, f64)]) -> Curve {
        Curve::Pchip(Self::mk(points, false))
    }
    /// Log-monotone cubic through `(T °C, value)` points.
    pub fn log_pchip_celsius(points: &[(f64, f64)]) -> Curve {
        Curve::LogPchip(Self::mk(points, true))
    }
    fn mk(points: &[(f64, f64)], log: bool) -> Pchip {
        let x = points.iter().map(|p| p.0 + C_TO_K).collect();
        let y = points
            .iter()
            .map(|p| if log { p.1.ln() } else { p.1 })
            .collect();
        // Built-in data are strictly increasing; a failure here is a programming error caught by
        // the tests, so fall back to a constant rather than panic.
        Pchip::new(x, y).unwrap_or_else(|_| Pchip {
            x: vec![0.0, 1.0],
            y: vec![f64::NAN, f64::NAN],
            d: vec![0.0, 0.0],
            cum: vec![0.0, 0.0],
        })
    }
    /// Walther line through two `(T K, ν cSt)` points.
    pub fn walther_through(p1: (f64, f64), p2: (f64, f64)) -> Curve {
        let z = |nu: f64| (nu + 0.7).log10().log10();
        let b = (z(p1.1) - z(p2.1)) / (p2.0.log10() - p1.0.log10());
        let a = z(p1.1) + b * p1.0.log10();
        Curve::Walther { a, b }
    }
    /// Value at temperature `t` (K).
    pub fn eval<S: Scalar>(&self, t: S) -> S {
        match self {
            Curve::Poly { t0, c } => {
                let u = t - *t0;
                c.iter().rev().fold(S::cst(0.0), |acc, &ci| acc * u + ci)
            }
            Curve::Pchip(p) => p.eval(t),
            Curve::LogPchip(p) => p.eval(t).exp(),
            Curve::ExpSum { t0, terms } => {
                let u = t - *t0;
                terms
                    .iter()
                    .fold(S::cst(0.0), |acc, &(a, b)| acc + (u * b).exp() * a)
            }
            Curve::Walther { a, b } => {
                let ln10 = std::f64::consts::LN_10;
                let z = S::cst(*a) - t.ln() * (*b / ln10);
                let y = (z * ln10).exp();
                ((y * ln10).exp() - 0.7) * 1e-6
            }
        }
    }
    /// `∫_{298.15 K}^{t}` of the curve; only for polynomial and PCHIP curves (others: `None`).
    fn integral_from_ref<S: Scalar>(&self, t: S) -> Option<S> {
        match self {
            Curve::Poly { t0, c } => {
                let prim = |u: S| {
                    let mut acc = S::cst(0.0);
                    for (i, &ci) in c.iter().enumerate().rev() {
                        acc = acc * u + ci / (i as f64 + 1.0);
                    }
                    acc * u
                };
                Some(prim(t - *t0) - prim(S::cst(T_REF_LIQUID - *t0)))
            }
            Curve::Pchip(p) => Some(p.integral(t) - p.integral(S::cst(T_REF_LIQUID))),
            _ => None,
        }
    }
}

/// How a liquid's viscosity is given.
#[derive(Clone, Debug, PartialEq)]
pub enum Viscosity {
    /// Dynamic viscosity μ(T), Pa·s.
    Dynamic(Curve),
    /// Kinematic viscosity ν(T), m²/s; μ = ν ρ.
    Kinematic(Curve),
}

/// A liquid medium: density, cp (and its integral h), viscosity and conductivity of T.
#[derive(Clone, Debug, PartialEq)]
pub struct Liquid {
    /// Registry name.
    pub name: String,
    /// Source of the data (citation), shown in docs and reports.
    pub source: String,
    /// Lowest valid temperature, K.
    pub t_min: f64,
    /// Highest valid temperature, K.
    pub t_max: f64,
    /// Density, kg/m³.
    pub rho: Curve,
    /// Specific heat, J/(kg·K); must be a polynomial or PCHIP curve (so h is its exact integral).
    pub cp: Curve,
    /// Viscosity.
    pub mu: Viscosity,
    /// Thermal conductivity, W/(m·K).
    pub k: Curve,
}

/// The property a liquid [`ExternalFunction`] computes (argument: T in K).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LiquidProp {
    /// Density, kg/m³.
    Rho,
    /// Specific heat, J/(kg·K).
    Cp,
    /// Enthalpy ∫cp dT from 298.15 K, J/kg.
    H,
    /// Dynamic viscosity, Pa·s.
    Mu,
    /// Kinematic viscosity, m²/s.
    Nu,
    /// Thermal conductivity, W/(m·K).
    K,
    /// Prandtl number μ cp / k.
    Pr,
}

impl LiquidProp {
    fn tag(self) -> &'static str {
        match self {
            LiquidProp::Rho => "rho",
            LiquidProp::Cp => "cp",
            LiquidProp::H => "h",
            LiquidProp::Mu => "mu",
            LiquidProp::Nu => "nu",
            LiquidProp::K => "k",
            LiquidProp::Pr => "Pr",
        }
    }
}

impl Liquid {
    /// Validates the definition (cp integrable, range ordered).
    pub fn validate(&self) -> Result<(), MediaError> {
        let bad = |m: &str| MediaError::InvalidInput {
            what: self.name.clone(),
            message: m.into(),
        };
        if !(self.t_min.is_finite() && self.t_max.is_finite() && self.t_min < self.t_max) {
            return Err(bad("t_min must be below t_max"));
        }
        if self.cp.integral_from_ref(300.0).is_none() {
            return Err(bad(
                "cp must be a polynomial or table curve so that h = ∫cp dT",
            ));
        }
        Ok(())
    }
    /// Generic property evaluation (no range check).
    pub fn eval<S: Scalar>(&self, prop: LiquidProp, t: S) -> S {
        let mu = |t: S| match &self.mu {
            Viscosity::Dynamic(c) => c.eval(t),
            Viscosity::Kinematic(c) => c.eval(t) * self.rho.eval(t),
        };
        match prop {
            LiquidProp::Rho => self.rho.eval(t),
            LiquidProp::Cp => self.cp.eval(t),
            LiquidProp::H => self.cp.integral_from_ref(t).unwrap_or(S::cst(f64::NAN)),
            LiquidProp::Mu => mu(t),
            LiquidProp::Nu => match &self.mu {
                Viscosity::Dynamic(c) => c.eval(t) / self.rho.eval(t),
                Viscosity::Kinematic(c) => c.eval(t),
            },
            LiquidProp::K => self.k.eval(t),
            LiquidProp::Pr => mu(t) * self.cp.eval(t) / self.k.eval(t),
        }
    }
    /// Property value with the range check `t_min ≤ T ≤ t_max`.
    pub fn get(&self, prop: LiquidProp, t: f64) -> Result<f64, MediaError> {
        check_range(&self.name, "T", t, self.t_min, self.t_max)?;
        Ok(self.eval(prop, t))
    }
    /// Density, kg/m³.
    pub fn rho(&self, t: f64) -> Result<f64, MediaError> {
        self.get(LiquidProp::Rho, t)
    }
    /// Specific heat, J/(kg·K).
    pub fn cp(&self, t: f64) -> Result<f64, MediaError> {
        self.get(LiquidProp::Cp, t)
    }
    /// Enthalpy relative to 298.15 K, J/kg.
    pub fn h(&self, t: f64) -> Result<f64, MediaError> {
        self.get(LiquidProp::H, t)
    }
    /// Dynamic viscosity, Pa·s.
    pub fn mu(&self, t: f64) -> Result<f64, MediaError> {
        self.get(LiquidProp::Mu, t)
    }
    /// Thermal conductivity, W/(m·K).
    pub fn k(&self, t: f64) -> Result<f64, MediaError> {
        self.get(LiquidProp::K, t)
    }
    /// Prandtl number.
    pub fn pr(&self, t: f64) -> Result<f64, MediaError> {
        self.get(LiquidProp::Pr, t)
    }
    /// The property as an [`ExternalFunction`] of T, named `"<medium>.<prop>"`.
    pub fn function(self: &Arc<Self>, prop: LiquidProp) -> Arc<dyn ExternalFunction> {
        AdFn::new(
            format!("{}.{}", self.name, prop.tag()),
            LiquidKernel {
                liq: self.clone(),
                prop,
            },
        )
        .shared()
    }
}

struct LiquidKernel {
    liq: Arc<Liquid>,
    prop: LiquidProp,
}
impl Kernel for LiquidKernel {
    fn arity(&self) -> usize {
        1
    }
    fn eval<S: Scalar>(&self, a: &[S]) -> S {
        self.liq.eval(self.prop, a[0])
    }
    fn check(&self, a: &[f64]) -> Result<(), String> {
        range_str(&self.liq.name, "T", a[0], self.liq.t_min, self.liq.t_max)
    }
}

/// JP-8 / Jet-A from the NIST/CRC data (Bruno et al., NISTIR 6659, 2010; CRC *Handbook of
/// Aviation Fuel Properties*, 2004) as tabulated in ravi6/ThermoS `Media/JP8.mo`; −40…100 °C.
/// Outside the data of each property (cp below 31.3 °C, μ below 20 °C) the curves are extended
/// linearly (ln μ linearly).
pub fn jp8() -> Liquid {
    Liquid {
        name: "JP8".into(),
        source: "NISTIR 6659 (2010) / CRC Handbook of Aviation Fuel Properties (2004), via ThermoS JP8.mo".into(),
        t_min: 233.15,
        t_max: 373.15,
        rho: Curve::pchip_celsius(&[(-40.0, 850.0), (0.0, 822.0), (20.0, 808.0), (90.0, 760.0)]),
        cp: Curve::pchip_celsius(&[(31.3, 2000.0), (60.0, 2125.0), (100.0, 2300.0), (183.0, 2660.0)]),
        mu: Viscosity::Dynamic(Curve::log_pchip_celsius(&[
            (20.0, 1.368e-3),
            (30.0, 1.156e-3),
            (40.0, 0.9933e-3),
            (50.0, 0.8657e-3),
            (60.0, 0.7632e-3),
            (70.0, 0.6785e-3),
            (80.0, 0.6050e-3),
            (90.0, 0.5451e-3),
            (100.0, 0.4939e-3),
        ])),
        k: Curve::pchip_celsius(&[(-6.8, 0.120), (49.3, 0.101), (118.0, 0.098), (219.5, 0.0803)]),
    }
}

/// PAO coolant (MIL-PRF-87252), correlation of the early CoolProp brine library
/// (ibell/coolprop `CoolProp/Brine.h`, class `PAO`); −40…100 °C. This is the default `"PAO"`.
pub fn pao_coolprop() -> Liquid {
    Liquid {
        name: "PAO".into(),
        source: "CoolProp Brine.h PAO correlation (ibell/coolprop)".into(),
        t_min: 233.15,
        t_max: 373.15,
        rho: Curve::linear_celsius(808.1, -0.6872),
        cp: Curve::linear_celsius(2133.0, 3.391),
        mu: Viscosity::Dynamic(Curve::ExpSum {
            t0: C_TO_K,
            terms: vec![(0.004166, -0.09615), (0.01148, -0.02563)],
        }),
        k: Curve::linear_celsius(0.1466, -0.0001088),
    }
}

/// PAO coolant after Sleiti, J. Synthetic Lubrication 24:77–90 (2007), DOI 10.1002/jsl.30, as
/// tabulated in ravi6/ThermoS `Media/PAO.mo`; −50…100 °C (`"PAO-Sleiti"`).
pub fn pao_sleiti() -> Liquid {
    Liquid {
        name: "PAO-Sleiti".into(),
        source: "Sleiti, J. Synth. Lubr. 24:77-90 (2007), via ThermoS PAO.mo".into(),
        t_min: 223.15,
        t_max: 373.15,
        rho: Curve::pchip_celsius(&[
            (4.7, 800.0),
            (41.1, 779.0),
            (71.1, 759.0),
            (95.6, 742.0),
            (123.5, 723.0),
            (155.7, 702.0),
            (194.0, 673.0),
        ]),
        cp: Curve::pchip_celsius(&[
            (-0.6, 2103.0),
            (42.0, 2280.0),
            (95.0, 2466.0),
            (148.0, 2648.0),
            (204.0, 2835.0),
            (239.0, 2964.0),
        ]),
        mu: Viscosity::Dynamic(Curve::log_pchip_celsius(&[
            (-49.2, 0.497),
            (-26.9, 0.1264),
            (-1.36, 0.0436),
            (19.3, 0.0106),
            (40.6, 0.0079),
            (79.4, 0.00482),
            (100.0, 0.002164),
        ])),
        k: Curve::pchip_celsius(&[
            (60.4, 0.1444),
            (101.7, 0.1387),
            (161.4, 0.1313),
            (207.0, 0.1255),
            (242.6, 0.1212),
        ]),
    }
}

/// MIL-PRF-23699 turbine engine oil (`"Oil-23699"`), ENGINEERING ESTIMATE: ρ = 1003.5 kg/m³ at
/// 15 °C (Mobil Jet Oil II data sheet value) with expansion 7.5e-4/K, cp = 1900 + 3.5 T°C,
/// k = 0.145 − 7e-5 T°C, ν on an ASTM D341 line through 5.1 cSt at 100 °C (spec nominal 5 cSt)
/// and 27 cSt at 40 °C (typical, unverified); −40…200 °C.
pub fn oil_23699() -> Liquid {
    Liquid {
        name: "Oil-23699".into(),
        source: "ESTIMATE: MIL-PRF-23699F nominal 5 cSt at 100 C; Mobil Jet Oil II rho, k, cp; Walther line".into(),
        t_min: 233.15,
        t_max: 473.15,
        rho: Curve::linear_celsius(1003.5 * (1.0 + 7.5e-4 * 15.0), -1003.5 * 7.5e-4),
        cp: Curve::linear_celsius(1900.0, 3.5),
        mu: Viscosity::Kinematic(Curve::walther_through((373.15, 5.1), (313.15, 27.0))),
        k: Curve::linear_celsius(0.145, -7e-5),
    }
}

/// MIL-PRF-83282 hydraulic fluid (`"Hydraulic-83282"`, synthetic hydrocarbon / PAO base),
/// ENGINEERING ESTIMATE: ν on an ASTM D341 line through 14.0 cSt at 40 °C and 3.45 cSt at 100 °C
/// (the specification's minimum viscosities), ρ = 845 kg/m³ at 15 °C with expansion 7e-4/K,
/// cp and k of the PAO coolant correlation; −40…205 °C. Replace with vendor data before relying
/// on it.
pub fn hydraulic_83282() -> Liquid {
    Liquid {
        name: "Hydraulic-83282".into(),
        source:
            "ESTIMATE: MIL-PRF-83282 minimum viscosities (Walther line), PAO cp/k, rho 845 at 15 C"
                .into(),
        t_min: 233.15,
        t_max: 478.15,
        rho: Curve::linear_celsius(845.0 * (1.0 + 7e-4 * 15.0), -845.0 * 7e-4),
        cp: Curve::linear_celsius(2133.0, 3.391),
        mu: Viscosity::Kinematic(Curve::walther_through((313.15, 14.0), (373.15, 3.45))),
        k: Curve::linear_celsius(0.1466, -0.0001088),
    }
}
