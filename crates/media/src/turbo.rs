//! Compressor and turbine exit states from pressure ratio and isentropic efficiency
//! (paper Eqs. 8–9, corrected; Saravanamuttoo et al., *Gas Turbine Theory*, ch. 2; Walsh &
//! Fletcher, *Gas Turbine Performance*, ch. 5).
//!
//! Enthalpy form, `h_s = h(s_in, p_out)`:
//! - compressor `h_out = h_in + (h_s − h_in)/η`,
//! - turbine `h_out = h_in − η (h_in − h_s)`.
//!
//! Constant γ (perfect gas) this reduces to
//! `T_out = T_in [1 + (PR^((γ−1)/γ) − 1)/η]` and `T_out = T_in [1 − η (1 − PR^((γ−1)/γ))]`
//! with `PR = p_out/p_in` (> 1 for a compressor, < 1 for a turbine).
//! The variable-cp versions use the NASA polynomials of [`crate::gas`]: `T_s` from
//! `s°(T_s) = s°(T_in) + R ln PR`, then `T_out = T(h_out)`.

use std::sync::Arc;

use t2t_expr::ExternalFunction;

use crate::ad::{AdFn, Kernel, Scalar};
use crate::error::{check_range, range_str, MediaError};
use crate::gas::Gas;

/// Compressor exit temperature, constant γ.
pub fn compressor_t_out_const_gamma<S: Scalar>(t_in: S, pr: S, eta: S, gamma: f64) -> S {
    t_in * ((pr.powf((gamma - 1.0) / gamma) - 1.0) / eta + 1.0)
}
/// Turbine exit temperature, constant γ (`pr = p_out/p_in < 1`).
pub fn turbine_t_out_const_gamma<S: Scalar>(t_in: S, pr: S, eta: S, gamma: f64) -> S {
    t_in * (S::cst(1.0) - eta * (S::cst(1.0) - pr.powf((gamma - 1.0) / gamma)))
}

fn machine<S: Scalar>(gas: &Gas, t_in: S, pr: S, eta: S, far: S, compressor: bool) -> S {
    let h_in = gas.h_g(t_in, far);
    let t_s = gas.t_isentropic(t_in, pr, far);
    let h_s = gas.h_g(t_s, far);
    let h_out = if compressor {
        h_in + (h_s - h_in) / eta
    } else {
        h_in - eta * (h_in - h_s)
    };
    gas.t_from_h_g(h_out, far)
}

fn check_args(
    what: &str,
    t_in: f64,
    pr: f64,
    eta: f64,
    compressor: bool,
) -> Result<(), MediaError> {
    check_range(what, "T_in", t_in, 200.0, 3000.0)?;
    if compressor {
        check_range(what, "PR", pr, 1.0, 100.0)?;
    } else {
        check_range(what, "PR", pr, 0.005, 1.0)?;
    }
    check_range(what, "eta", eta, 0.05, 1.0)
}

/// Compressor exit temperature with variable cp (NASA), K. `far` is ignored for air.
pub fn compressor_t_out(
    gas: &Gas,
    t_in: f64,
    pr: f64,
    eta: f64,
    far: f64,
) -> Result<f64, MediaError> {
    check_args("compressor", t_in, pr, eta, true)?;
    check_range(gas.name(), "far", far, 0.0, gas.far_stoich())?;
    let far = if gas.has_far() { far } else { 0.0 };
    Ok(machine(gas, t_in, pr, eta, far, true))
}
/// Turbine exit temperature with variable cp (NASA), K (`pr = p_out/p_in < 1`).
pub fn turbine_t_out(gas: &Gas, t_in: f64, pr: f64, eta: f64, far: f64) -> Result<f64, MediaError> {
    check_args("turbine", t_in, pr, eta, false)?;
    check_range(gas.name(), "far", far, 0.0, gas.far_stoich())?;
    let far = if gas.has_far() { far } else { 0.0 };
    Ok(machine(gas, t_in, pr, eta, far, false))
}
/// Isentropic exit temperature `T_s(T_in, PR)` with variable cp, K.
pub fn isentropic_t_out(gas: &Gas, t_in: f64, pr: f64, far: f64) -> Result<f64, MediaError> {
    check_range("isentropic process", "T_in", t_in, 200.0, 3000.0)?;
    check_range("isentropic process", "PR", pr, 0.005, 100.0)?;
    let far = if gas.has_far() { far } else { 0.0 };
    Ok(gas.t_isentropic(t_in, pr, far))
}

struct TurboKernel {
    gas: Option<Gas>,
    gamma: f64,
    compressor: bool,
}
impl Kernel for TurboKernel {
    fn arity(&self) -> usize {
        match &self.gas {
            Some(g) if g.has_far() => 4,
            _ => 3,
        }
    }
    fn eval<S: Scalar>(&self, a: &[S]) -> S {
        match &self.gas {
            None => {
                if self.compressor {
                    compressor_t_out_const_gamma(a[0], a[1], a[2], self.gamma)
                } else {
                    turbine_t_out_const_gamma(a[0], a[1], a[2], self.gamma)
                }
            }
            Some(g) => {
                let far = if g.has_far() { a[3] } else { S::cst(0.0) };
                machine(g, a[0], a[1], a[2], far, self.compressor)
            }
        }
    }
    fn check(&self, a: &[f64]) -> Result<(), String> {
        let w = if self.compressor {
            "compressor"
        } else {
            "turbine"
        };
        check_args(w, a[0], a[1], a[2], self.compressor).map_err(|e| e.to_string())?;
        if let Some(g) = &self.gas {
            if g.has_far() {
                range_str(g.name(), "far", a[3], 0.0, g.far_stoich())?;
            }
        }
        Ok(())
    }
}

/// Compressor (`compressor = true`) or turbine exit temperature as an [`ExternalFunction`] of
/// `(T_in, PR, eta)` with constant `gamma`; named `"compressor_T_out(gamma=1.4)"` etc.
pub fn machine_t_out_const_gamma_function(
    compressor: bool,
    gamma: f64,
) -> Arc<dyn ExternalFunction> {
    let w = if compressor { "compressor" } else { "turbine" };
    AdFn::new(
        format!("{w}_T_out(gamma={gamma})"),
        TurboKernel {
            gas: None,
            gamma,
            compressor,
        },
    )
    .shared()
}
/// Variable-cp compressor/turbine exit temperature as an [`ExternalFunction`] of
/// `(T_in, PR, eta[, far])` (far only for combustion gas); named `"compressor_T_out(Air)"` etc.
pub fn machine_t_out_function(gas: &Gas, compressor: bool) -> Arc<dyn ExternalFunction> {
    let w = if compressor { "compressor" } else { "turbine" };
    AdFn::new(
        format!("{w}_T_out({})", gas.name()),
        TurboKernel {
            gas: Some(gas.clone()),
            gamma: 0.0,
            compressor,
        },
    )
    .shared()
}
