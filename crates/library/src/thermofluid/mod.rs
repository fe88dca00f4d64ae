//! Thermo-fluid component library (issue 7): liquid loops with media properties, gas-side
//! valves, ducts and inlets, counter-flow heat exchangers, engine oil bearing nodes, sensors.
//!
//! Conventions shared by every component here:
//!
//! - Liquid ports carry `h_outflow = h(T)` with `h` the medium's enthalpy from `t2t-media`
//!   (`∫cp dT` from 298.15 K). Components that need a temperature from an enthalpy introduce a
//!   local temperature `T_x` with the algebraic equation `h_of(T_x) = ...` (Newton inverts it).
//! - Gas components (like those of `fluid.rs`) use a calorically perfect gas with `h = cp*T` and
//!   `cp`, `R` parameters; transport properties (mu, k) come from the media crate.
//! - Storage components use mass `m` and internal energy `U` as states, so that mass and energy
//!   are conserved to the accuracy of the nonlinear solve (linear invariants of BDF), not only to
//!   the truncation error; `p` and `T` are algebraic.
//! - Energy is stored as `U = m*h(T)` (the `p/rho` flow-work term of a liquid is neglected, as is
//!   pressure energy). A pump's whole shaft work is put into the fluid enthalpy (paper Eq. 28)
//!   and pipes and valves are isenthalpic, so the loop energy balance is
//!   `dU/dt = Q_in + W_pump - Q_out` exactly.
//! - Stream mixing of storage nodes uses `max(m_flow, 0)*inStream(h) + min(m_flow, 0)*h_own`
//!   (Modelica's `m_flow*actualStream(h)`), continuous through flow reversal without events.
//!   `max`/`min` of a flow are evaluated as the smooth pair `0.5*(m ± sqrt(m^2 + eps^2))`,
//!   eps = 1e-7 kg/s, which still sums to `m` (exactly conservative between two storage
//!   components) but has no kink at zero flow. Where a storage node meets a pass-through
//!   component at exactly zero flow, the pair exchanges eps/2*(h_in - h) (a tiny diffusion the
//!   pass-through does not see): a bounded energy error of 5e-8 kg/s times the enthalpy
//!   difference.

pub(crate) mod gas;
pub(crate) mod hx;
pub(crate) mod liquid;
pub(crate) mod table;

use std::sync::Arc;

use t2t_domain::{BuildError, Builder, Domain, ParamDecl, PortDecl};
use t2t_media::{Liquid, LiquidProp};

use crate::util::invalid;

/// The liquid named by text parameter `param`, with its property functions registered in the
/// builder under `<prefix>h_of`, `<prefix>rho_of`, `<prefix>cp_of`, `<prefix>mu_of`,
/// `<prefix>k_of` (argument T in K).
pub(crate) fn liquid_medium(
    b: &mut Builder<'_>,
    param: &str,
    prefix: &str,
) -> Result<Arc<Liquid>, BuildError> {
    let name = b.text(param)?.to_string();
    let m = t2t_media::medium(&name).map_err(|e| invalid(param, e.to_string()))?;
    let l = m
        .as_liquid()
        .ok_or_else(|| {
            invalid(
                param,
                format!("`{name}` is a gas; this component needs a liquid medium"),
            )
        })?
        .clone();
    for (f, p) in [
        ("h_of", LiquidProp::H),
        ("rho_of", LiquidProp::Rho),
        ("cp_of", LiquidProp::Cp),
        ("mu_of", LiquidProp::Mu),
        ("k_of", LiquidProp::K),
    ] {
        b.function(&format!("{prefix}{f}"), l.function(p));
    }
    Ok(l)
}

/// A property of `l` at `t`, as a build error naming `param` when `t` is out of range.
pub(crate) fn liquid_prop(
    l: &Liquid,
    prop: LiquidProp,
    t: f64,
    param: &str,
) -> Result<f64, BuildError> {
    let v = l.get(prop, t).map_err(|e| invalid(param, e.to_string()))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(
            param,
            format!("property {prop:?} is not finite at {t} K"),
        ))
    }
}

/// A liquid port whose medium is the `medium` parameter.
pub(crate) fn liquid_port(name: &str, doc: &str) -> PortDecl {
    PortDecl::fluid(name, Domain::Liquid, "medium", doc)
}

/// The `medium` parameter of liquid components.
pub(crate) fn liquid_medium_param(default: &str) -> ParamDecl {
    ParamDecl::text(
        "medium",
        default,
        "liquid medium name from t2t-media (JP8, PAO, PAO-Sleiti, Oil-23699, Hydraulic-83282, or a registered table)",
    )
}

/// A fresh constant expression named `name` in the builder.
pub(crate) fn let_const(b: &mut Builder<'_>, name: &str, v: f64) {
    let e = b.arena().constant(v);
    b.let_expr(name, e);
}

/// Names `name := text` in the builder.
pub(crate) fn let_text(b: &mut Builder<'_>, name: &str, text: &str) -> Result<(), BuildError> {
    let e = b.expr(text)?;
    b.let_expr(name, e);
    Ok(())
}

/// The square of eps = 1e-7 kg/s, the half-width of the smooth upwind split (see
/// [`smooth_upwind`]), as equation text.
const M_EPS2: &str = "1e-14";

/// Rewrites `max(m, 0)` and `min(m, 0)` of a mass flow `m` (a name ending in `m_flow`, or the
/// HX stream flows `m_h`, `m_c`) as the smooth pair `0.5*(m ± sqrt(m^2 + eps^2))`, eps =
/// 1e-7 kg/s. The pair still sums to `m` and `up(-m) = -down(m)`, so upwind fluxes of two
/// connected components cancel exactly and energy stays conserved, while the residual has no
/// kink at zero flow (a kink there can stall Newton's line search when flows start at 0).
pub(crate) fn smooth_upwind(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + 64);
    let mut rest = text;
    loop {
        let i_max = rest.find("max(");
        let i_min = rest.find("min(");
        let (i, up) = match (i_max, i_min) {
            (None, None) => break,
            (Some(a), None) => (a, true),
            (None, Some(b)) => (b, false),
            (Some(a), Some(b)) => {
                if a < b {
                    (a, true)
                } else {
                    (b, false)
                }
            }
        };
        let after = &rest[i + 4..];
        let flow = after.find(", 0)").map(|j| &after[..j]).filter(|tok| {
            !tok.contains(['(', ')', ',', ' '])
                && (tok.ends_with("m_flow") || *tok == "m_h" || *tok == "m_c")
        });
        out.push_str(&rest[..i]);
        match flow {
            Some(tok) => {
                // Both branches are the same function; each is the cancellation-free form on
                // its side (the small value is computed as eps^2/(2*(|m| + sqrt(m^2 + eps^2)))).
                let s = format!("sqrt({tok}^2 + {M_EPS2})");
                out.push_str(&if up {
                    format!("noEvent(if {tok} >= 0 then 0.5*({tok} + {s}) else 0.5*{M_EPS2}/({s} - {tok}))")
                } else {
                    format!("noEvent(if {tok} <= 0 then 0.5*({tok} - {s}) else -0.5*{M_EPS2}/({s} + {tok}))")
                });
                rest = &after[tok.len() + 4..];
            }
            None => {
                out.push_str(&rest[i..i + 4]);
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

/// Adds equations after [`smooth_upwind`].
pub(crate) fn eqs_smooth(b: &mut Builder<'_>, texts: &[&str]) -> Result<(), BuildError> {
    for t in texts {
        b.eq_text(&smooth_upwind(t))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::smooth_upwind;

    #[test]
    fn smooth_upwind_rewrites_only_flows() {
        let t =
            smooth_upwind("der(U) = max(a.m_flow, 0)*h + min(m_h, 0)*g + min(max(pos.u, 0), 1)");
        assert_eq!(
            t,
            "der(U) = noEvent(if a.m_flow >= 0 then 0.5*(a.m_flow + sqrt(a.m_flow^2 + 1e-14)) \
             else 0.5*1e-14/(sqrt(a.m_flow^2 + 1e-14) - a.m_flow))*h + noEvent(if m_h <= 0 then \
             0.5*(m_h - sqrt(m_h^2 + 1e-14)) else -0.5*1e-14/(sqrt(m_h^2 + 1e-14) + m_h))*g \
             + min(max(pos.u, 0), 1)"
        );
    }
}
