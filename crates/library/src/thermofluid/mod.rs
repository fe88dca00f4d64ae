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
        Err(invalid(param, format!("property {prop:?} is not finite at {t} K")))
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
