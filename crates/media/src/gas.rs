//! Ideal gases from NASA Glenn 9-coefficient polynomials: dry air and lean kerosene combustion
//! products as a function of fuel-air ratio.
//!
//! # Data
//!
//! Coefficients `a1..a7, b1, b2` for N2, O2, Ar, CO2 and H2O in 200–1000 K and 1000–6000 K are
//! from McBride, Zehe & Gordon, *NASA Glenn Coefficients for Calculating Thermodynamic Properties
//! of Individual Species*, NASA TP-2002-211556 (2002), as transcribed in pyCycle
//! (`OpenMDAO/pyCycle`, `pycycle/thermo/cea/thermo_data/janaf.py`):
//!
//! - `cp/R = a1 T⁻² + a2 T⁻¹ + a3 + a4 T + a5 T² + a6 T³ + a7 T⁴`
//! - `h/(R) = −a1/T + a2 ln T + a3 T + a4 T²/2 + a5 T³/3 + a6 T⁴/4 + a7 T⁵/5 + b1` (K)
//! - `s°/R = −a1/(2T²) − a2/T + a3 ln T + a4 T + a5 T²/2 + a6 T³/3 + a7 T⁴/4 + b2`
//!
//! Enthalpies are absolute (they include the enthalpy of formation at 298.15 K, the CEA
//! convention: h(298.15 K) = 0 for N2, O2, Ar, −393.5 kJ/mol for CO2, −241.8 kJ/mol for H2O), so
//! a combustor energy balance needs only the fuel's enthalpy of formation. The standard-state
//! pressure is 1 bar = 10⁵ Pa ([`P_REF`]), R = 8.314510 J/(mol·K) (the value used in TP-2002-211556).
//!
//! # Joining the ranges at 1000 K
//!
//! The two NASA ranges agree in value at 1000 K to about 1e-5 relative but not in the slope of cp.
//! `h` and `s°` are blended between 950 and 1050 K with the quintic smootherstep
//! `w = 6x⁵ − 15x⁴ + 10x³`, and cp is defined as `dh/dT` of the blended `h` (so energy is exactly
//! consistent); `h` is C2 and cp C1 everywhere. Outside 200–6000 K cp is held constant (linear `h`,
//! logarithmic `s°`), a C1 extension that keeps the Newton inverses well defined for any input.
//!
//! # Combustion products
//!
//! Fuel CnHm (default C12H23, pyCycle's `Jet-A(g)`), complete lean combustion
//! `CnHm + (n + m/4) O2 → n CO2 + m/2 H2O`. Per kg of air, burning `far` kg of fuel removes O2
//! and adds CO2 and H2O; the mixture mass fractions are `(y_air + far·Δy)/(1 + far)`. Valid for
//! `0 ≤ far ≤ far_stoich` (0.0682 for C12H23).
//!
//! # Transport
//!
//! Species viscosity and conductivity from the NASA CEA fits `ln X = A ln T + B/T + C/T² + D`
//! (CEA2 `trans.inp`), mixed with Wilke's rule (viscosity) and the Wassiljewa form with Wilke's
//! Φ (conductivity), 200–5000 K. The air-only USSA-76 laws (Sutherland `μ = 1.458e-6 T^1.5/(T +
//! 110.4)`, `k = 2.64638e-3 T^1.5/(T + 245.4·10^(−12/T))`; NOAA-S/T 76-1562 Eqs. 51 and 53) are
//! available as [`sutherland_mu`] and [`ussa_k`].

use std::sync::Arc;

use t2t_expr::ExternalFunction;

use crate::ad::{lift_root, max_order, smootherstep, AdFn, Kernel, Scalar};
use crate::error::{check_range, range_str, MediaError};

/// Universal gas constant used with the NASA data, J/(kmol·K) (TP-2002-211556).
pub const R_UNIVERSAL: f64 = 8314.51;
/// Standard-state pressure of the NASA entropies, Pa.
pub const P_REF: f64 = 1.0e5;
/// Lower temperature bound of the NASA data, K.
pub const T_MIN: f64 = 200.0;
/// Upper temperature bound of the NASA data used here, K.
pub const T_MAX: f64 = 6000.0;
const T_MID: f64 = 1000.0;
const BLEND_HALF: f64 = 50.0;

/// Species index in the mixture vectors.
const NSP: usize = 5;
/// Species names, in mixture-vector order.
pub const SPECIES: [&str; NSP] = ["N2", "O2", "Ar", "CO2", "H2O"];
/// Molar masses, kg/kmol (TP-2002-211556).
pub const MOLAR_MASS: [f64; NSP] = [28.01348, 31.9988, 39.948, 44.0095, 18.01528];
/// Atomic masses of C and H, kg/kmol (consistent with the CO2 and H2O molar masses above).
const M_C: f64 = 12.0107;
const M_H: f64 = 1.00794;

/// NASA 9 coefficients `[a1..a7, b1, b2]` for 200–1000 K and 1000–6000 K.
const NASA: [[[f64; 9]; 2]; NSP] = [
    // N2
    [
        [
            2.210371497e+04,
            -3.818461820e+02,
            6.082738360e+00,
            -8.530914410e-03,
            1.384646189e-05,
            -9.625793620e-09,
            2.519705809e-12,
            7.108460860e+02,
            -1.076003316e+01,
        ],
        [
            5.877124060e+05,
            -2.239249073e+03,
            6.066949220e+00,
            -6.139685500e-04,
            1.491806679e-07,
            -1.923105485e-11,
            1.061954386e-15,
            1.283210415e+04,
            -1.586639599e+01,
        ],
    ],
    // O2
    [
        [
            -3.425563420e+04,
            4.847000970e+02,
            1.119010961e+00,
            4.293889240e-03,
            -6.836300520e-07,
            -2.023372700e-09,
            1.039040018e-12,
            -3.391454870e+03,
            1.849699470e+01,
        ],
        [
            -1.037939022e+06,
            2.344830282e+03,
            1.819732036e+00,
            1.267847582e-03,
            -2.188067988e-07,
            2.053719572e-11,
            -8.193467050e-16,
            -1.689010929e+04,
            1.738716506e+01,
        ],
    ],
    // Ar
    [
        [
            0.0,
            0.0,
            2.5,
            0.0,
            0.0,
            0.0,
            0.0,
            -7.453750000e+02,
            4.379674910e+00,
        ],
        [
            2.010538475e+01,
            -5.992661070e-02,
            2.500069401e+00,
            -3.992141160e-08,
            1.205272140e-11,
            -1.819015576e-15,
            1.078576636e-19,
            -7.449939610e+02,
            4.379180110e+00,
        ],
    ],
    // CO2
    [
        [
            4.943650540e+04,
            -6.264116010e+02,
            5.301725240e+00,
            2.503813816e-03,
            -2.127308728e-07,
            -7.689988780e-10,
            2.849677801e-13,
            -4.528198460e+04,
            -7.048279440e+00,
        ],
        [
            1.176962419e+05,
            -1.788791477e+03,
            8.291523190e+00,
            -9.223156780e-05,
            4.863676880e-09,
            -1.891053312e-12,
            6.330036590e-16,
            -3.908350590e+04,
            -2.652669281e+01,
        ],
    ],
    // H2O
    [
        [
            -3.947960830e+04,
            5.755731020e+02,
            9.317826530e-01,
            7.222712860e-03,
            -7.342557370e-06,
            4.955043490e-09,
            -1.336933246e-12,
            -3.303974310e+04,
            1.724205775e+01,
        ],
        [
            1.034972096e+06,
            -2.412698562e+03,
            4.646110780e+00,
            2.291998307e-03,
            -6.836830480e-07,
            9.426468930e-11,
            -4.822380530e-15,
            -1.384286509e+04,
            -7.978148510e+00,
        ],
    ],
];

/// Dry-air mole fractions N2, O2, Ar, CO2 (normalised on use).
pub const AIR_MOLE_FRACTIONS: [f64; 4] = [0.78084, 0.209476, 0.00934, 0.000314];

fn poly_cp<S: Scalar>(a: &[f64; 9], t: S) -> S {
    let ti = t.recip();
    ti * ti * a[0] + ti * a[1] + (t * (t * (t * (t * a[6] + a[5]) + a[4]) + a[3]) + a[2])
}
fn poly_h<S: Scalar>(a: &[f64; 9], t: S) -> S {
    // h/R in K
    let ti = t.recip();
    -ti * a[0]
        + t.ln() * a[1]
        + t * (t * (t * (t * (t * (a[6] / 5.0) + a[5] / 4.0) + a[4] / 3.0) + a[3] / 2.0) + a[2])
        + a[7]
}
fn poly_s<S: Scalar>(a: &[f64; 9], t: S) -> S {
    let ti = t.recip();
    -ti * ti * (a[0] / 2.0) - ti * a[1]
        + t.ln() * a[2]
        + t * (t * (t * (t * (a[6] / 4.0) + a[5] / 3.0) + a[4] / 2.0) + a[3])
        + a[8]
}

/// `(cp/R, h/R, s°/R, d(s°/R)/dT)` of one species on the blended, extended NASA curve.
fn species<S: Scalar>(sp: usize, t: S) -> [S; 4] {
    let lo = &NASA[sp][0];
    let hi = &NASA[sp][1];
    let tr = t.re();
    if tr < T_MIN {
        let tb = S::cst(T_MIN);
        let cp = poly_cp(lo, tb);
        let h = poly_h(lo, tb) + cp * (t - T_MIN);
        let s = poly_s(lo, tb) + cp * (t / T_MIN).ln();
        return [cp, h, s, cp / t];
    }
    if tr > T_MAX {
        let tb = S::cst(T_MAX);
        let cp = poly_cp(hi, tb);
        let h = poly_h(hi, tb) + cp * (t - T_MAX);
        let s = poly_s(hi, tb) + cp * (t / T_MAX).ln();
        return [cp, h, s, cp / t];
    }
    if tr <= T_MID - BLEND_HALF {
        let cp = poly_cp(lo, t);
        return [cp, poly_h(lo, t), poly_s(lo, t), cp / t];
    }
    if tr >= T_MID + BLEND_HALF {
        let cp = poly_cp(hi, t);
        return [cp, poly_h(hi, t), poly_s(hi, t), cp / t];
    }
    let x = (t - (T_MID - BLEND_HALF)) / (2.0 * BLEND_HALF);
    let w = smootherstep(x);
    // dw/dT = 30 x²(1-x)² / width
    let one_m = S::cst(1.0) - x;
    let dw = x * x * one_m * one_m * (30.0 / (2.0 * BLEND_HALF));
    let (cl, hl, sl) = (poly_cp(lo, t), poly_h(lo, t), poly_s(lo, t));
    let (ch, hh, sh) = (poly_cp(hi, t), poly_h(hi, t), poly_s(hi, t));
    let one_w = S::cst(1.0) - w;
    let h = one_w * hl + w * hh;
    let cp = one_w * cl + w * ch + dw * (hh - hl);
    let s = one_w * sl + w * sh;
    let ds = (one_w * cl + w * ch) / t + dw * (sh - sl);
    [cp, h, s, ds]
}

/// Composition model of an ideal-gas mixture: air plus complete lean combustion products.
#[derive(Clone, Debug)]
struct Mix {
    /// Mass fractions of the species in air.
    y_air: [f64; NSP],
    /// Change of species mass per kg of fuel burnt.
    dy_fuel: [f64; NSP],
    far_stoich: f64,
}

impl Mix {
    fn new(n_c: f64, n_h: f64) -> Mix {
        let mut x = [0.0; NSP];
        let sum: f64 = AIR_MOLE_FRACTIONS.iter().sum();
        for i in 0..4 {
            x[i] = AIR_MOLE_FRACTIONS[i] / sum;
        }
        let m_air: f64 = (0..NSP).map(|i| x[i] * MOLAR_MASS[i]).sum();
        let mut y_air = [0.0; NSP];
        for i in 0..NSP {
            y_air[i] = x[i] * MOLAR_MASS[i] / m_air;
        }
        let m_f = n_c * M_C + n_h * M_H;
        let mut dy = [0.0; NSP];
        dy[1] = -(n_c + n_h / 4.0) * MOLAR_MASS[1] / m_f;
        dy[3] = n_c * MOLAR_MASS[3] / m_f;
        dy[4] = n_h / 2.0 * MOLAR_MASS[4] / m_f;
        let far_stoich = if dy[1] < 0.0 {
            -y_air[1] / dy[1]
        } else {
            f64::INFINITY
        };
        Mix {
            y_air,
            dy_fuel: dy,
            far_stoich,
        }
    }
    /// `R_u y_i / M_i` per kg of mixture.
    fn weights<S: Scalar>(&self, far: S) -> [S; NSP] {
        let inv = (far + 1.0).recip();
        let mut w = [S::cst(0.0); NSP];
        for (i, wi) in w.iter_mut().enumerate() {
            *wi = (far * self.dy_fuel[i] + self.y_air[i]) * inv * (R_UNIVERSAL / MOLAR_MASS[i]);
        }
        w
    }
    fn r<S: Scalar>(&self, far: S) -> S {
        let w = self.weights(far);
        w.iter().fold(S::cst(0.0), |acc, &x| acc + x)
    }
    /// `[cp, h, s°, ds°/dT]`, mass specific.
    fn props<S: Scalar>(&self, t: S, far: S) -> [S; 4] {
        let w = self.weights(far);
        let mut out = [S::cst(0.0); 4];
        for (i, wi) in w.iter().enumerate() {
            if self.y_air[i] == 0.0 && self.dy_fuel[i] == 0.0 {
                continue;
            }
            let p = species(i, t);
            out[0] = out[0] + *wi * p[0];
            out[1] = out[1] + *wi * p[1];
            out[2] = out[2] + *wi * p[2];
            out[3] = out[3] + *wi * p[3];
        }
        out
    }
    fn cp<S: Scalar>(&self, t: S, far: S) -> S {
        self.props(t, far)[0]
    }
    fn h<S: Scalar>(&self, t: S, far: S) -> S {
        self.props(t, far)[1]
    }
    fn s0<S: Scalar>(&self, t: S, far: S) -> S {
        self.props(t, far)[2]
    }

    /// Real root of `f(T) = target` where `f` is h (mode 0) or s° (mode 1); both increase with T.
    fn solve_real(&self, mode: usize, target: f64, far: f64) -> f64 {
        let eval = |t: f64| {
            let p = self.props(t, far);
            if mode == 0 {
                (p[1], p[0])
            } else {
                (p[2], p[3])
            }
        };
        let (flo, dlo) = eval(T_MIN);
        let (fhi, dhi) = eval(T_MAX);
        if !target.is_finite() {
            return f64::NAN;
        }
        if target <= flo {
            // Outside the data: closed form of the constant-cp extension.
            return if mode == 0 {
                T_MIN + (target - flo) / dlo
            } else {
                T_MIN * ((target - flo) / (dlo * T_MIN)).exp()
            };
        }
        if target >= fhi {
            return if mode == 0 {
                T_MAX + (target - fhi) / dhi
            } else {
                T_MAX * ((target - fhi) / (dhi * T_MAX)).exp()
            };
        }
        let (mut a, mut b) = (T_MIN, T_MAX);
        let mut t = T_MIN + (target - flo) / (fhi - flo) * (T_MAX - T_MIN);
        for _ in 0..100 {
            let (f, d) = eval(t);
            let r = f - target;
            if r > 0.0 {
                b = t;
            } else {
                a = t;
            }
            let mut tn = t - r / d;
            if !(tn > a && tn < b) {
                tn = 0.5 * (a + b);
            }
            if (tn - t).abs() <= 1e-13 * t {
                return tn;
            }
            t = tn;
        }
        t
    }
    fn t_from_h<S: Scalar>(&self, h: S, far: S) -> S {
        let t0 = self.solve_real(0, h.re(), far.re());
        let order = max_order(&[h, far]);
        lift_root(t0, order, |t: S| {
            let p = self.props(t, far);
            (p[1] - h, p[0])
        })
    }
    /// Temperature with `s°(T) − R ln(p/P_REF) = s`.
    fn t_from_s<S: Scalar>(&self, s: S, p: S, far: S) -> S {
        let target = s + self.r(far) * (p / P_REF).ln();
        self.t_from_s0(target, far)
    }
    fn t_from_s0<S: Scalar>(&self, s0: S, far: S) -> S {
        let t0 = self.solve_real(1, s0.re(), far.re());
        let order = max_order(&[s0, far]);
        lift_root(t0, order, |t: S| {
            let p = self.props(t, far);
            (p[2] - s0, p[3])
        })
    }
    /// Mole fractions.
    fn mole_fractions<S: Scalar>(&self, far: S) -> [S; NSP] {
        let w = self.weights(far);
        let tot = w.iter().fold(S::cst(0.0), |a, &b| a + b);
        let mut x = w;
        for xi in x.iter_mut() {
            *xi = *xi / tot;
        }
        x
    }
    /// Mixture viscosity (`conductivity = false`) or conductivity by Wilke's rule (Wilke 1950,
    /// J. Chem. Phys. 18:517), with Wilke's Φ_ij for both (the Wassiljewa form with the
    /// Mason–Saxena factor 1).
    fn transport<S: Scalar>(&self, t: S, far: S, conductivity: bool) -> S {
        let x = self.mole_fractions(far);
        let mut ln_mu = [S::cst(0.0); NSP];
        let mut mu = [S::cst(0.0); NSP];
        for i in 0..NSP {
            ln_mu[i] = species_ln_transport(&TRANS_MU[i], TRANS_TMID[i], t);
            mu[i] = ln_mu[i].exp();
        }
        let mut out = S::cst(0.0);
        for i in 0..NSP {
            if x[i].re() == 0.0 && x[i].order() == 0 {
                continue;
            }
            let mut den = S::cst(0.0);
            for j in 0..NSP {
                // Φ_ij = [1 + (μi/μj)^½ (Mj/Mi)^¼]² / sqrt(8 (1 + Mi/Mj))
                let ratio = ((ln_mu[i] - ln_mu[j]) * 0.5).exp()
                    * (MOLAR_MASS[j] / MOLAR_MASS[i]).powf(0.25);
                let num = ratio + 1.0;
                let phi = num * num / (8.0 * (1.0 + MOLAR_MASS[i] / MOLAR_MASS[j])).sqrt();
                den = den + x[j] * phi;
            }
            let prop = if conductivity {
                species_ln_transport(&TRANS_K[i], TRANS_TMID[i], t).exp() * 1e-4
            } else {
                mu[i] * 1e-7
            };
            out = out + x[i] * prop / den;
        }
        out
    }
}

/// NASA CEA transport fits `ln X = A ln T + B/T + C/T² + D` (viscosity in µP, conductivity in
/// µW/(cm·K)), low and high range, from CEA2 `trans.inp` (McBride & Gordon; species data of Bich
/// et al. 1990, Boushehri et al. 1987, Svehla 1994, Sengers & Watson 1986) as transcribed in
/// CFCFD-NG `lib/gas/species/*.lua`. The ranges join at [`TRANS_TMID`].
const TRANS_MU: [[[f64; 4]; 2]; NSP] = [
    [
        [0.62526577, -31.779652, -1640.7983, 1.7454992],
        [0.87395209, 561.52222, -173948.09, -0.39335958],
    ],
    [
        [0.60916180, -52.244847, -599.74009, 2.0410801],
        [0.72216486, 175.50839, -57974.816, 1.0901044],
    ],
    [
        [0.61205763, -67.714354, 190.40660, 2.1588272],
        [0.69357334, 70.953943, -28386.007, 1.4856447],
    ],
    [
        [0.51137258, -229.51321, 13710.678, 2.7075538],
        [0.63978285, -42.637076, -15522.605, 1.6628843],
    ],
    [
        [0.50019557, -697.12796, 88163.892, 3.0836508],
        [0.58988538, -537.69814, 54263.513, 2.3386375],
    ],
];
const TRANS_K: [[[f64; 4]; 2]; NSP] = [
    [
        [0.85439436, 105.73224, -12347.848, 0.47793128],
        [0.88407146, 133.57293, -11429.64, 0.24417019],
    ],
    [
        [0.77229167, 6.8463210, -5893.3377, 1.2210365],
        [0.90917351, 291.24182, -79650.171, 0.064851631],
    ],
    [
        [0.60968928, -70.892249, 584.20624, 1.9337152],
        [0.69075463, 62.676058, -25667.413, 1.2664189],
    ],
    [
        [0.48056568, -507.86720, 35088.811, 3.6747794],
        [0.69857277, -118.30477, -50688.859, 1.8650551],
    ],
    [
        [1.0966389, -555.13429, 106234.08, -0.24664550],
        [0.39367933, -2252.4226, 612174.58, 5.8011317],
    ],
];
/// Temperature where the two CEA transport ranges join, per species (K).
const TRANS_TMID: [f64; NSP] = [1000.0, 1000.0, 1000.0, 1000.0, 1073.2];
/// Validity range of the mixture transport properties, K.
pub const TRANSPORT_RANGE: (f64, f64) = (200.0, 5000.0);

fn cea_ln<S: Scalar>(c: &[f64; 4], t: S) -> S {
    let ti = t.recip();
    t.ln() * c[0] + ti * c[1] + ti * ti * c[2] + c[3]
}

/// `ln` of a species transport property on the CEA fit, the two ranges blended over ±50 K with
/// the smootherstep (the raw fits meet with ~1e-7 relative jumps in value). Temperatures are
/// clamped to 150–6000 K (outside the fits the 1/T² terms would overflow).
fn species_ln_transport<S: Scalar>(tab: &[[f64; 4]; 2], tmid: f64, t: S) -> S {
    let t = if t.re() < 150.0 {
        S::cst(150.0)
    } else if t.re() > 6000.0 {
        S::cst(6000.0)
    } else {
        t
    };
    let tr = t.re();
    if tr <= tmid - BLEND_HALF {
        return cea_ln(&tab[0], t);
    }
    if tr >= tmid + BLEND_HALF {
        return cea_ln(&tab[1], t);
    }
    let w = smootherstep((t - (tmid - BLEND_HALF)) / (2.0 * BLEND_HALF));
    cea_ln(&tab[0], t) * (S::cst(1.0) - w) + cea_ln(&tab[1], t) * w
}

/// Sutherland viscosity of air (USSA-76 Eq. 51), Pa·s.
pub fn sutherland_mu<S: Scalar>(t: S) -> S {
    t.powf(1.5) * 1.458e-6 / (t + 110.4)
}
/// Thermal conductivity of air (USSA-76 Eq. 53), W/(m·K).
pub fn ussa_k<S: Scalar>(t: S) -> S {
    // 10^(-12/T) = exp(-12 ln10 / T)
    let e = (t.recip() * (-12.0 * std::f64::consts::LN_10)).exp();
    t.powf(1.5) * 2.64638e-3 / (t + e * 245.4)
}

/// The property a gas [`ExternalFunction`] computes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GasProp {
    /// cp(T[, far]), J/(kg·K).
    Cp,
    /// h(T[, far]), J/kg (absolute, CEA convention).
    H,
    /// s°(T[, far]), J/(kg·K), at [`P_REF`], no entropy of mixing.
    S0,
    /// s(T, p[, far]) = s° − R ln(p/P_REF), J/(kg·K).
    S,
    /// γ(T[, far]) = cp/(cp − R).
    Gamma,
    /// R(far) (no argument for air), J/(kg·K).
    R,
    /// Density ρ(T, p[, far]) = p/(R T), kg/m³.
    Rho,
    /// T(h[, far]), K (Newton inverse of h).
    TFromH,
    /// T(s, p[, far]), K (Newton inverse of s).
    TFromS,
    /// Dynamic viscosity μ(T[, far]), Pa·s.
    Mu,
    /// Thermal conductivity k(T[, far]), W/(m·K).
    K,
}

impl GasProp {
    fn tag(self) -> &'static str {
        match self {
            GasProp::Cp => "cp",
            GasProp::H => "h",
            GasProp::S0 => "s0",
            GasProp::S => "s",
            GasProp::Gamma => "gamma",
            GasProp::R => "R",
            GasProp::Rho => "rho",
            GasProp::TFromH => "T_of_h",
            GasProp::TFromS => "T_of_s_p",
            GasProp::Mu => "mu",
            GasProp::K => "k",
        }
    }
    /// Number of state arguments before the optional `far` argument.
    fn n_state(self) -> usize {
        match self {
            GasProp::R => 0,
            GasProp::S | GasProp::Rho | GasProp::TFromS => 2,
            _ => 1,
        }
    }
    /// Argument names, in order, for a gas with (`true`) or without a `far` argument.
    pub fn arg_names(self, with_far: bool) -> Vec<&'static str> {
        let mut v: Vec<&'static str> = match self {
            GasProp::R => vec![],
            GasProp::S | GasProp::Rho => vec!["T", "p"],
            GasProp::TFromS => vec!["s", "p"],
            GasProp::TFromH => vec!["h"],
            _ => vec!["T"],
        };
        if with_far {
            v.push("far");
        }
        v
    }
}

/// An ideal-gas medium: dry air, or air plus the lean combustion products of a CnHm fuel.
#[derive(Clone, Debug)]
pub struct Gas {
    name: String,
    mix: Arc<Mix>,
    with_far: bool,
}

struct GasKernel {
    gas: Gas,
    prop: GasProp,
}

impl Kernel for GasKernel {
    fn arity(&self) -> usize {
        self.gas.arity(self.prop)
    }
    fn eval<S: Scalar>(&self, a: &[S]) -> S {
        let ns = self.prop.n_state();
        let far = if self.gas.with_far {
            a[ns]
        } else {
            S::cst(0.0)
        };
        self.gas.eval_prop(self.prop, a, far)
    }
    fn check(&self, a: &[f64]) -> Result<(), String> {
        let what = format!("{}.{}", self.gas.name, self.prop.tag());
        let ns = self.prop.n_state();
        let far = if self.gas.with_far { a[ns] } else { 0.0 };
        range_str(&what, "far", far, 0.0, self.gas.mix.far_stoich)?;
        match self.prop {
            GasProp::Cp | GasProp::H | GasProp::S0 | GasProp::Gamma => {
                range_str(&what, "T", a[0], T_MIN, T_MAX)
            }
            GasProp::S | GasProp::Rho => {
                range_str(&what, "T", a[0], T_MIN, T_MAX)?;
                range_str(&what, "p", a[1], 1.0, 1.0e8)
            }
            GasProp::Mu | GasProp::K => {
                range_str(&what, "T", a[0], TRANSPORT_RANGE.0, TRANSPORT_RANGE.1)
            }
            GasProp::R => Ok(()),
            GasProp::TFromH | GasProp::TFromS => {
                let t = if self.prop == GasProp::TFromH {
                    self.gas.mix.t_from_h(a[0], far)
                } else {
                    range_str(&what, "p", a[1], 1.0, 1.0e8)?;
                    self.gas.mix.t_from_s(a[0], a[1], far)
                };
                range_str(&what, "T (result)", t, T_MIN, T_MAX)
            }
        }
    }
}

impl Gas {
    /// Dry air (N2 78.084 %, O2 20.9476 %, Ar 0.934 %, CO2 0.0314 % by volume, normalised):
    /// M = 28.9648 kg/kmol, R = 287.054 J/(kg·K). Functions take no `far` argument.
    pub fn air() -> Gas {
        Gas {
            name: "Air".into(),
            mix: Arc::new(Mix::new(12.0, 23.0)),
            with_far: false,
        }
    }
    /// Air plus complete lean combustion products of fuel C`n_c`H`n_h`; every function takes the
    /// fuel-air ratio `far` (kg fuel / kg air) as its last argument.
    pub fn combustion(n_c: f64, n_h: f64) -> Gas {
        let name = if n_c == 12.0 && n_h == 23.0 {
            "CombustionGas".to_string()
        } else {
            format!("CombustionGas(C{n_c}H{n_h})")
        };
        Gas {
            name,
            mix: Arc::new(Mix::new(n_c, n_h)),
            with_far: true,
        }
    }
    /// The medium name (`"Air"`, `"CombustionGas"`, ...).
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Whether the functions take a fuel-air-ratio argument.
    pub fn has_far(&self) -> bool {
        self.with_far
    }
    /// Stoichiometric fuel-air ratio of the fuel (kg/kg).
    pub fn far_stoich(&self) -> f64 {
        self.mix.far_stoich
    }
    fn arity(&self, p: GasProp) -> usize {
        p.n_state() + usize::from(self.with_far)
    }
    fn eval_prop<S: Scalar>(&self, prop: GasProp, a: &[S], far: S) -> S {
        let m = &*self.mix;
        match prop {
            GasProp::Cp => m.cp(a[0], far),
            GasProp::H => m.h(a[0], far),
            GasProp::S0 => m.s0(a[0], far),
            GasProp::S => m.s0(a[0], far) - m.r(far) * (a[1] / P_REF).ln(),
            GasProp::Gamma => {
                let cp = m.cp(a[0], far);
                cp / (cp - m.r(far))
            }
            GasProp::R => m.r(far),
            GasProp::Rho => a[1] / (m.r(far) * a[0]),
            GasProp::TFromH => m.t_from_h(a[0], far),
            GasProp::TFromS => m.t_from_s(a[0], a[1], far),
            GasProp::Mu => m.transport(a[0], far, false),
            GasProp::K => m.transport(a[0], far, true),
        }
    }

    /// The property `prop` as an [`ExternalFunction`] with exact partials. Arguments are given by
    /// [`GasProp::arg_names`]; e.g. `Gas::air().function(GasProp::H)` is `h(T)` named `"Air.h"`,
    /// `Gas::combustion(12.0, 23.0).function(GasProp::TFromS)` is `T(s, p, far)`.
    pub fn function(&self, prop: GasProp) -> Arc<dyn ExternalFunction> {
        AdFn::new(
            format!("{}.{}", self.name, prop.tag()),
            GasKernel {
                gas: self.clone(),
                prop,
            },
        )
        .shared()
    }

    fn check_t(&self, t: f64, far: f64) -> Result<(), MediaError> {
        check_range(&self.name, "T", t, T_MIN, T_MAX)?;
        check_range(&self.name, "far", far, 0.0, self.mix.far_stoich)
    }
    /// Gas constant R(far), J/(kg·K).
    pub fn r(&self, far: f64) -> f64 {
        self.mix.r(far)
    }
    /// Specific heat cp(T, far), J/(kg·K). `far` is ignored for air (pass 0).
    pub fn cp(&self, t: f64, far: f64) -> Result<f64, MediaError> {
        self.check_t(t, far)?;
        Ok(self.mix.cp(t, self.far(far)))
    }
    /// Specific enthalpy h(T, far), J/kg (absolute, includes enthalpy of formation).
    pub fn h(&self, t: f64, far: f64) -> Result<f64, MediaError> {
        self.check_t(t, far)?;
        Ok(self.mix.h(t, self.far(far)))
    }
    /// Standard-state specific entropy s°(T, far) at 1 bar, J/(kg·K).
    pub fn s0(&self, t: f64, far: f64) -> Result<f64, MediaError> {
        self.check_t(t, far)?;
        Ok(self.mix.s0(t, self.far(far)))
    }
    /// Specific entropy s(T, p, far) = s° − R ln(p/1 bar), J/(kg·K).
    pub fn s(&self, t: f64, p: f64, far: f64) -> Result<f64, MediaError> {
        self.check_t(t, far)?;
        check_range(&self.name, "p", p, 1.0, 1e8)?;
        let f = self.far(far);
        Ok(self.mix.s0(t, f) - self.mix.r(f) * (p / P_REF).ln())
    }
    /// Ratio of specific heats γ(T, far).
    pub fn gamma(&self, t: f64, far: f64) -> Result<f64, MediaError> {
        let cp = self.cp(t, far)?;
        Ok(cp / (cp - self.mix.r(self.far(far))))
    }
    /// Temperature from enthalpy (Newton), K.
    pub fn t_from_h(&self, h: f64, far: f64) -> Result<f64, MediaError> {
        check_range(&self.name, "far", far, 0.0, self.mix.far_stoich)?;
        let t = self.mix.t_from_h(h, self.far(far));
        check_range(&self.name, "T(h)", t, T_MIN, T_MAX)?;
        Ok(t)
    }
    /// Temperature from entropy and pressure (Newton), K.
    pub fn t_from_s(&self, s: f64, p: f64, far: f64) -> Result<f64, MediaError> {
        check_range(&self.name, "far", far, 0.0, self.mix.far_stoich)?;
        check_range(&self.name, "p", p, 1.0, 1e8)?;
        let t = self.mix.t_from_s(s, p, self.far(far));
        check_range(&self.name, "T(s,p)", t, T_MIN, T_MAX)?;
        Ok(t)
    }
    /// Dynamic viscosity μ(T, far), Pa·s: CEA species fits mixed by Wilke's rule, 200–5000 K.
    pub fn mu(&self, t: f64, far: f64) -> Result<f64, MediaError> {
        check_range(&self.name, "T", t, TRANSPORT_RANGE.0, TRANSPORT_RANGE.1)?;
        check_range(&self.name, "far", far, 0.0, self.mix.far_stoich)?;
        Ok(self.mix.transport(t, self.far(far), false))
    }
    /// Thermal conductivity k(T, far), W/(m·K): CEA species fits mixed by Wilke's rule,
    /// 200–5000 K.
    pub fn k(&self, t: f64, far: f64) -> Result<f64, MediaError> {
        check_range(&self.name, "T", t, TRANSPORT_RANGE.0, TRANSPORT_RANGE.1)?;
        check_range(&self.name, "far", far, 0.0, self.mix.far_stoich)?;
        Ok(self.mix.transport(t, self.far(far), true))
    }
    fn far(&self, far: f64) -> f64 {
        if self.with_far {
            far
        } else {
            0.0
        }
    }
    /// Isentropic exit temperature at pressure ratio `pr` from inlet temperature `t_in`
    /// (variable cp: `s°(T_s) = s°(T_in) + R ln pr`), generic for derivative propagation.
    pub(crate) fn t_isentropic<S: Scalar>(&self, t_in: S, pr: S, far: S) -> S {
        let m = &*self.mix;
        let s_target = m.s0(t_in, far) + m.r(far) * pr.ln();
        m.t_from_s0(s_target, far)
    }
    pub(crate) fn h_g<S: Scalar>(&self, t: S, far: S) -> S {
        self.mix.h(t, far)
    }
    pub(crate) fn t_from_h_g<S: Scalar>(&self, h: S, far: S) -> S {
        self.mix.t_from_h(h, far)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The raw NASA ranges meet at 1000 K with small value mismatches but different cp slopes,
    /// which is why h and s° are blended over 950–1050 K. Records the mismatch sizes quoted in
    /// docs/physics/media.md.
    #[test]
    fn raw_ranges_mismatch_at_1000_k() {
        let mut worst_cp: f64 = 0.0;
        let mut worst_h: f64 = 0.0;
        let mut worst_slope: f64 = 0.0;
        for sp in NASA.iter() {
            let (lo, hi) = (&sp[0], &sp[1]);
            let (cl, ch) = (poly_cp(lo, T_MID), poly_cp(hi, T_MID));
            worst_cp = worst_cp.max((cl - ch).abs() / ch);
            worst_h = worst_h.max((poly_h(lo, T_MID) - poly_h(hi, T_MID)).abs() / ch / T_MID);
            let d = |a: &[f64; 9]| (poly_cp(a, T_MID + 1e-3) - poly_cp(a, T_MID - 1e-3)) / 2e-3;
            worst_slope = worst_slope.max((d(lo) - d(hi)).abs() * T_MID / ch);
        }
        // Values agree to better than 1e-4 relative; the slopes do not.
        assert!(worst_cp < 1e-4, "{worst_cp}");
        assert!(worst_h < 1e-4, "{worst_h}");
        assert!(worst_slope > 1e-3, "{worst_slope}");
        eprintln!("cp {worst_cp:e}, h {worst_h:e}, T dcp/dT / cp {worst_slope:e}");
    }

    /// Inside the blend, ds°/dT differs from cp/T only by w'·[(s_hi − s_lo) − (h_hi − h_lo)/T],
    /// a thermodynamic inconsistency quoted in the docs; it must stay below 1e-5 relative.
    #[test]
    fn blend_gibbs_consistency() {
        let m = Mix::new(12.0, 23.0);
        let mut worst: f64 = 0.0;
        for far in [0.0, 0.03, 0.06] {
            for k in 0..=100 {
                let t = 950.0 + k as f64;
                let p = m.props(t, far);
                worst = worst.max((p[3] - p[0] / t).abs() / (p[0] / t));
            }
        }
        eprintln!("max |ds/dT - cp/T| / (cp/T) in blend: {worst:e}");
        assert!(worst < 1e-5, "{worst}");
    }
}
