//! Gas components with a constant-property (calorically perfect) ideal gas: `p = rho*R*T`,
//! `h = cp*T`, `u = (cp - R)*T`. Gas ports carry across `p` [Pa], flow `m_flow` [kg/s] positive
//! into the component, and the stream variables `h_outflow` [J/kg] and `far_outflow` [1].
//!
//! These components do not use the media crate yet: `cp`, `R` (and `gamma`) are parameters and
//! the `medium` text parameter only labels the ports.

use std::sync::{Arc, OnceLock};

use t2t_domain::{ComponentDecl, Domain, ParamDecl, PortDecl, VarAttrs};
use t2t_expr::{ExprFunction, ExternalFunction};

use crate::util::{component, invalid};

pub(crate) fn gas_port(name: &str, doc: &str) -> PortDecl {
    PortDecl::fluid(name, Domain::Gas, "medium", doc)
}

fn medium_param() -> ParamDecl {
    ParamDecl::text(
        "medium",
        "Air",
        "medium name (labels the ports; properties are cp, R)",
    )
}

pub(crate) fn cp_param() -> ParamDecl {
    ParamDecl::real(
        "cp",
        "J/(kg.K)",
        1004.5,
        "specific heat at constant pressure",
    )
    .positive()
}

pub(crate) fn r_param() -> ParamDecl {
    ParamDecl::real("R", "J/(kg.K)", 287.05, "specific gas constant").positive()
}

fn far_param() -> ParamDecl {
    ParamDecl::real(
        "far",
        "1",
        0.0,
        "fuel-air ratio of gas leaving the boundary",
    )
    .range(Some(0.0), None)
}

const PT_EQS: &[&str] = &[
    "port.p = p",
    "port.h_outflow = cp*T",
    "port.far_outflow = far",
];

component!(
    /// A gas reservoir at fixed pressure and temperature.
    GasBoundaryPT,
    decl: ComponentDecl::new(
        "GasBoundaryPT",
        "fluid",
        "Gas boundary (infinite reservoir) at fixed pressure and temperature.\n\n\
         Assumptions: gas leaving the boundary has h = cp*T and fuel-air ratio `far`; gas \
         entering is absorbed whatever its state. Supplies or absorbs any mass flow.",
    )
    .port(gas_port("port", "gas port at pressure p"))
    .param(ParamDecl::real("p", "Pa", 101325.0, "pressure").positive())
    .param(ParamDecl::real("T", "K", 288.15, "temperature of gas leaving the boundary").positive())
    .param(cp_param())
    .param(far_param())
    .param(medium_param())
    .equations(PT_EQS),
    build: |this, b| {
        b.text("medium")?;
        b.eqs(PT_EQS)
    }
);

const MT_EQS: &[&str] = &[
    "port.m_flow = -m_flow",
    "port.h_outflow = cp*T",
    "port.far_outflow = far",
];

component!(
    /// A gas source with prescribed mass flow and temperature.
    GasBoundaryMassFlowT,
    decl: ComponentDecl::new(
        "GasBoundaryMassFlowT",
        "fluid",
        "Gas boundary with a fixed mass flow leaving it into the system, at fixed temperature.\n\n\
         Assumptions: m_flow > 0 pushes gas at h = cp*T into the connected component \
         (m_flow < 0 extracts gas); the pressure is whatever the system imposes.",
    )
    .port(gas_port("port", "gas port the mass flow leaves through"))
    .param(ParamDecl::real("m_flow", "kg/s", 0.0, "mass flow leaving the boundary into the system"))
    .param(ParamDecl::real("T", "K", 288.15, "temperature of gas leaving the boundary").positive())
    .param(cp_param())
    .param(far_param())
    .param(medium_param())
    .equations(MT_EQS),
    build: |this, b| {
        b.text("medium")?;
        b.eqs(MT_EQS)
    }
);

const PLENUM_COMMON: &[&str] = &[
    "m = p*V/(R*T)",
    "der(m) = inlet.m_flow + outlet.m_flow",
    "der(m*far) = max(inlet.m_flow, 0)*inStream(inlet.far_outflow) + min(inlet.m_flow, 0)*far \
     + max(outlet.m_flow, 0)*inStream(outlet.far_outflow) + min(outlet.m_flow, 0)*far",
    "inlet.p = p",
    "outlet.p = p",
    "inlet.h_outflow = cp*T",
    "outlet.h_outflow = cp*T",
    "inlet.far_outflow = far",
    "outlet.far_outflow = far",
    "heat.T = T",
];

const PLENUM_ENERGY: &str = "(cp - R)/R*V*der(p) = max(inlet.m_flow, 0)*inStream(inlet.h_outflow) \
     + min(inlet.m_flow, 0)*cp*T + max(outlet.m_flow, 0)*inStream(outlet.h_outflow) \
     + min(outlet.m_flow, 0)*cp*T + heat.Q_flow";

fn plenum_decl() -> ComponentDecl {
    let mut d = ComponentDecl::new(
        "GasPlenum",
        "fluid",
        "Gas volume (plenum) with mass, energy and fuel-air-ratio balances; states p, T, far.\n\n\
         Assumptions: perfectly mixed, fixed volume, calorically perfect ideal gas \
         (m = p*V/(R*T), U = m*(cp - R)*T = (cp - R)/R*p*V), no kinetic energy, pressure \
         equal at both ports. States are p and T (well scaled, unlike m and U). \
         Both ports are bidirectional and equivalent. \
         Stream mixing uses actualStream written as `max(m_flow,0)*inStream(h) + \
         min(m_flow,0)*h_own`: exactly the Modelica `m_flow*actualStream(h)` product, continuous \
         through flow reversal and without events (the if-form would switch h, and raise an \
         event, at every zero crossing of a port flow although the product is continuous). \
         With `isothermal = 1` the temperature is held at T_start and the energy balance is \
         dropped, giving dp/dt = R*T/V*(sum of port mass flows); the heat port then only \
         reports T (leave it unconnected). The fuel-air ratio is balanced as a mass-weighted \
         scalar, der(m*far) = sum of m_flow*actualStream(far), consistent with how inStream \
         mixes it.",
    )
    .port(gas_port("inlet", "gas port (bidirectional)"))
    .port(gas_port("outlet", "gas port (bidirectional)"))
    .port(PortDecl::new(
        "heat",
        Domain::Heat,
        "heat port at the gas temperature (leave unconnected for an adiabatic plenum)",
    ))
    .param(ParamDecl::required("V", "m3", "volume").positive())
    .param(r_param())
    .param(cp_param())
    .param(
        ParamDecl::real(
            "p_start",
            "Pa",
            101325.0,
            "initial pressure (start value of p)",
        )
        .positive(),
    )
    .param(
        ParamDecl::real(
            "T_start",
            "K",
            288.15,
            "initial temperature (start value of T); the fixed T if isothermal",
        )
        .positive(),
    )
    .param(ParamDecl::real("far_start", "1", 0.0, "initial fuel-air ratio").range(Some(0.0), None))
    .param(
        ParamDecl::integer("isothermal", 0, "1: hold T = T_start (no energy balance)")
            .range(Some(0.0), Some(1.0)),
    )
    .param(medium_param())
    .var("p", "Pa", "pressure (state)")
    .var(
        "T",
        "K",
        "temperature (state; the parameter T_start if isothermal)",
    )
    .var("far", "1", "fuel-air ratio (state)")
    .var("m", "kg", "mass (m = p*V/(R*T), not a separate variable)")
    .equations(PLENUM_COMMON);
    d.equations
        .push(format!("{PLENUM_ENERGY}    (not if isothermal)"));
    d.equations
        .push("T = T_start    (isothermal: T is the parameter)".into());
    d
}

component!(
    /// A gas volume with mass, energy and composition balances.
    GasPlenum,
    decl: plenum_decl(),
    build: |this, b| {
        b.text("medium")?;
        if b.value("cp")? <= b.value("R")? {
            return Err(invalid("cp", "must exceed R (cv = cp - R > 0)"));
        }
        // Accept the flag given as an integer or as a real 0/1.
        let flag = b.value("isothermal")?;
        if flag != 0.0 && flag != 1.0 {
            return Err(invalid("isothermal", "must be 0 or 1"));
        }
        let isothermal = flag == 1.0;
        let p_start = b.value("p_start")?;
        let t_start = b.value("T_start")?;
        let far_start = b.value("far_start")?;
        b.var(
            "p",
            VarAttrs::new("Pa")
                .start(p_start)
                .nominal(p_start)
                .range(Some(0.0), None)
                .doc("pressure"),
        );
        if isothermal {
            let t = b.param("T_start")?;
            b.let_expr("T", t);
        } else {
            b.var(
                "T",
                VarAttrs::new("K")
                    .start(t_start)
                    .nominal(t_start)
                    .range(Some(0.0), None)
                    .doc("temperature"),
            );
        }
        b.var(
            "far",
            VarAttrs::new("1")
                .start(far_start)
                .nominal(0.01)
                .range(Some(0.0), None)
                .doc("fuel-air ratio"),
        );
        let m = b.expr("p*V/(R*T)")?;
        b.let_expr("m", m);
        b.eqs(&PLENUM_COMMON[1..])?;
        if !isothermal {
            b.eq_text(PLENUM_ENERGY)?;
        }
        Ok(())
    }
);

/// Arguments of the orifice flow function: port pressures, upstream-candidate enthalpies
/// (`inStream` of each port) and the parameters.
const ORIFICE_FLOW_ARGS: &[&str] = &[
    "pa", "pb", "ha", "hb", "Cd", "A", "gamma", "R", "cp", "dp_small",
];

/// Named intermediate expressions of the orifice flow function, in definition order.
const ORIFICE_LETS: &[(&str, &str)] = &[
    ("pr_crit", "(2/(gamma + 1))^(gamma/(gamma - 1))"),
    ("T_a", "max(ha/cp, 1)"),
    ("T_b", "max(hb/cp, 1)"),
    ("s_lin", "min(max(0.5 + 0.5*(pa - pb)/dp_small, 0), 1)"),
    ("s_up", "s_lin^2*(3 - 2*s_lin)"),
    ("T_up", "T_b + (T_a - T_b)*s_up"),
    ("p_a", "max(pa, 1)"),
    ("p_b", "max(pb, 1)"),
    ("p_up", "max(p_a, p_b)"),
    ("pr_ab", "max(p_b/p_a, pr_crit)"),
    ("pr_ba", "max(p_a/p_b, pr_crit)"),
    (
        "psi",
        "noEvent(if p_a >= p_b then pr_ab^(2/gamma) - pr_ab^((gamma + 1)/gamma) \
         else -(pr_ba^(2/gamma) - pr_ba^((gamma + 1)/gamma)))",
    ),
    ("delta", "(gamma - 1)/gamma*dp_small/p_up"),
];

/// The value of the orifice flow function.
const ORIFICE_FLOW: &str = "Cd*A*p_up*sqrt(2*gamma/((gamma - 1)*R*T_up))*regRoot(psi, delta)";

const ORIFICE_EQS: &[&str] = &[
    "m_flow = orificeFlow(a.p, b.p, inStream(a.h_outflow), inStream(b.h_outflow), Cd, A, gamma, \
     R, cp, dp_small)",
    "a.m_flow = m_flow",
    "a.m_flow + b.m_flow = 0",
    "a.h_outflow = inStream(b.h_outflow)",
    "b.h_outflow = inStream(a.h_outflow)",
    "a.far_outflow = inStream(b.far_outflow)",
    "b.far_outflow = inStream(a.far_outflow)",
];

/// The orifice flow function, defined (parsed, compiled) once per process and called by every
/// orifice instance: one call node per instance instead of ~120 expression nodes, and its
/// partial derivatives derived once for all instances.
fn orifice_flow_function() -> Arc<dyn ExternalFunction> {
    static FLOW: OnceLock<Arc<dyn ExternalFunction>> = OnceLock::new();
    FLOW.get_or_init(|| {
        Arc::new(
            ExprFunction::new(
                "t2t.GasOrifice.orificeFlow",
                ORIFICE_FLOW_ARGS,
                ORIFICE_LETS,
                ORIFICE_FLOW,
            )
            .expect("the orifice flow function is well formed (checked by its unit test)"),
        )
    })
    .clone()
}

fn orifice_decl() -> ComponentDecl {
    let mut eqs: Vec<String> = ORIFICE_EQS.iter().map(|s| s.to_string()).collect();
    eqs.push(format!(
        "where orificeFlow({}) := {ORIFICE_FLOW}",
        ORIFICE_FLOW_ARGS.join(", ")
    ));
    eqs.extend(
        ORIFICE_LETS
            .iter()
            .map(|(n, e)| format!("  with {n} := {e}")),
    );
    let mut d = ComponentDecl::new(
        "GasOrifice",
        "fluid",
        "Compressible (isentropic nozzle) orifice between ports a and b, subsonic and choked, \
         both flow directions.\n\n\
         Flow from the upstream stagnation state (p0, T0) to the downstream pressure: \
         m = Cd*A*p0*sqrt(2*gamma/((gamma-1)*R*T0)*(pr^(2/gamma) - pr^((gamma+1)/gamma))) with \
         pr = p_down/p0 clamped below at the critical ratio (2/(gamma+1))^(gamma/(gamma-1)) \
         (choked flow; the clamp is C1 because the flow function has its maximum there). \
         Upstream is the higher-pressure port (T0 = inStream(h)/cp there); reverse flow by \
         symmetry, m_flow > 0 from a to b. \
         Near zero pressure difference the square root is regularized with \
         regRoot(psi, delta), delta = (gamma-1)/gamma*dp_small/p_up: linear (laminar-like) for \
         |dp| << dp_small, within 0.25 % of the square root for |dp| > 10*dp_small, smooth \
         through zero. The upstream temperature is blended with a C1 smoothstep over \
         |dp| < dp_small so the flow stays C1 at dp = 0 when the two sides have different \
         temperatures. The direction switch itself is `noEvent` (the flow is C1 across it). \
         Pressures are floored at 1 Pa and temperatures at 1 K inside the flow function, so it \
         stays finite at poor Newton guesses (e.g. port enthalpies still 0); this changes \
         nothing physical. Isenthalpic: enthalpy and fuel-air ratio pass through unchanged. No kinetic energy \
         at the ports (static = stagnation).",
    )
    .port(gas_port("a", "port a (m_flow > 0 from a to b)"))
    .port(gas_port("b", "port b"))
    .param(ParamDecl::real("Cd", "1", 1.0, "discharge coefficient").positive())
    .param(ParamDecl::required("A", "m2", "throat area").positive())
    .param(
        ParamDecl::real("gamma", "1", 1.4, "ratio of specific heats (> 1)").range(Some(1.0), None),
    )
    .param(r_param())
    .param(cp_param())
    .param(
        ParamDecl::real(
            "dp_small",
            "Pa",
            100.0,
            "pressure difference below which the flow is regularized",
        )
        .positive(),
    )
    .param(medium_param())
    .var("m_flow", "kg/s", "mass flow from a to b");
    d.equations = eqs;
    d
}

component!(
    /// A compressible orifice (subsonic and choked).
    GasOrifice,
    decl: orifice_decl(),
    build: |this, b| {
        b.text("medium")?;
        if b.value("gamma")? <= 1.0 {
            return Err(invalid("gamma", "must exceed 1"));
        }
        b.var(
            "m_flow",
            VarAttrs::new("kg/s").start(0.0).nominal(1.0).doc("mass flow from a to b"),
        );
        b.function("orificeFlow", orifice_flow_function());
        b.eqs(ORIFICE_EQS)
    }
);
