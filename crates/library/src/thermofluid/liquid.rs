//! Liquid components with media properties (`h = h(T)` of the medium as the stream variable).

use std::sync::Arc;

use t2t_domain::{BuildError, Builder, ComponentDecl, Domain, ParamDecl, PortDecl, VarAttrs};
use t2t_media::flow::liquid_orifice_function;
use t2t_media::heat::{correlation_function, Correlation};
use t2t_media::LiquidProp;

use super::{
    eqs_smooth, let_const, let_text, liquid_medium, liquid_medium_param, liquid_port, liquid_prop,
    smooth_upwind,
};
use crate::util::{component, invalid};

fn t_start_param(default: f64) -> ParamDecl {
    ParamDecl::real("T_start", "K", default, "initial temperature").positive()
}

/// Cumulative mass and enthalpy delivered by a boundary into the system (states `m_total`,
/// `H_total`, both starting at 0).
fn totalizers(b: &mut Builder<'_>, h_own: &str) -> Result<(), BuildError> {
    b.var(
        "m_total",
        VarAttrs::new("kg")
            .fixed_start(0.0)
            .nominal(1.0)
            .doc("mass delivered into the system since t = 0"),
    );
    b.var(
        "H_total",
        VarAttrs::new("J")
            .fixed_start(0.0)
            .nominal(1e5)
            .doc("enthalpy delivered into the system since t = 0"),
    );
    b.eq_text("der(m_total) = -port.m_flow")?;
    b.eq_text(&smooth_upwind(&format!(
        "der(H_total) = -(max(port.m_flow, 0)*inStream(port.h_outflow) + min(port.m_flow, 0)*{h_own})"
    )))
}

fn totalizer_docs(d: ComponentDecl) -> ComponentDecl {
    d.var("m_total", "kg", "mass delivered into the system since t = 0 (state)")
        .var(
            "H_total",
            "J",
            "enthalpy delivered into the system since t = 0 (state)",
        )
        .equations(&[
            "der(m_total) = -port.m_flow",
            "der(H_total) = -(max(port.m_flow, 0)*inStream(port.h_outflow) + min(port.m_flow, 0)*h_of(T))",
        ])
}

const LIQUID_BOUNDARY_P_T_EQS: &[&str] = &["port.p = p", "port.h_outflow = h_of(T)"];

component!(
    /// A liquid reservoir at fixed pressure and temperature.
    LiquidBoundaryPT,
    decl: totalizer_docs(ComponentDecl::new(
        "LiquidBoundaryPT",
        "thermofluid",
        "Liquid boundary (infinite reservoir) at fixed pressure and temperature.\n\n\
         Liquid leaving the boundary has h = h_of(T) of the medium; liquid entering is \
         absorbed. Totalizers m_total and H_total integrate the mass and enthalpy delivered \
         into the system (negative when the system discharges into the boundary), for \
         conservation checks.",
    )
    .port(liquid_port("port", "liquid port at pressure p"))
    .param(ParamDecl::real("p", "Pa", 101325.0, "pressure").positive())
    .param(ParamDecl::real("T", "K", 293.15, "temperature of liquid leaving the boundary").positive())
    .param(liquid_medium_param("PAO"))
    .equations(LIQUID_BOUNDARY_P_T_EQS)),
    build: |this, b| {
        liquid_medium(b, "medium", "")?;
        b.eqs(LIQUID_BOUNDARY_P_T_EQS)?;
        totalizers(b, "h_of(T)")
    }
);

const LIQUID_PRESSURE_SOURCE_EQS: &[&str] = &["port.p = p_in.u", "port.h_outflow = h_of(T)"];

component!(
    /// A liquid reservoir whose pressure follows a signal.
    LiquidPressureSource,
    decl: totalizer_docs(ComponentDecl::new(
        "LiquidPressureSource",
        "thermofluid",
        "Liquid boundary at the pressure given by signal `p_in` [Pa] and a fixed temperature.\n\n\
         Same as LiquidBoundaryPT with p from a signal (e.g. a Ramp to reverse a flow).",
    )
    .port(liquid_port("port", "liquid port at pressure p_in"))
    .port(PortDecl::new("p_in", Domain::SignalIn, "pressure [Pa]"))
    .param(ParamDecl::real("T", "K", 293.15, "temperature of liquid leaving the boundary").positive())
    .param(liquid_medium_param("PAO"))
    .equations(LIQUID_PRESSURE_SOURCE_EQS)),
    build: |this, b| {
        liquid_medium(b, "medium", "")?;
        b.eqs(LIQUID_PRESSURE_SOURCE_EQS)?;
        totalizers(b, "h_of(T)")
    }
);

const LIQUID_BOUNDARY_MASS_FLOW_T_EQS: &[&str] =
    &["port.m_flow = -m_flow", "port.h_outflow = h_of(T)"];

component!(
    /// A liquid source with prescribed mass flow and temperature.
    LiquidBoundaryMassFlowT,
    decl: totalizer_docs(ComponentDecl::new(
        "LiquidBoundaryMassFlowT",
        "thermofluid",
        "Liquid boundary pushing a fixed mass flow into the system at a fixed temperature \
         (m_flow < 0 extracts liquid, e.g. fuel burned by the engine).\n\n\
         The pressure is whatever the system imposes.",
    )
    .port(liquid_port("port", "liquid port the mass flow leaves through"))
    .param(ParamDecl::real("m_flow", "kg/s", 0.0, "mass flow leaving the boundary into the system"))
    .param(ParamDecl::real("T", "K", 293.15, "temperature of liquid leaving the boundary").positive())
    .param(liquid_medium_param("PAO"))
    .equations(LIQUID_BOUNDARY_MASS_FLOW_T_EQS)),
    build: |this, b| {
        liquid_medium(b, "medium", "")?;
        b.eqs(LIQUID_BOUNDARY_MASS_FLOW_T_EQS)?;
        totalizers(b, "h_of(T)")
    }
);

const VOL_EQS: &[&str] = &[
    "m = V*rho_of(T)*(1 + (p - p_ref)/K_bulk)",
    "U = m*h_of(T)",
    "der(m) = a.m_flow + b.m_flow",
    "der(U) = max(a.m_flow, 0)*inStream(a.h_outflow) + min(a.m_flow, 0)*h_of(T) \
     + max(b.m_flow, 0)*inStream(b.h_outflow) + min(b.m_flow, 0)*h_of(T) + heat.Q_flow",
    "a.p = p",
    "b.p = p",
    "a.h_outflow = h_of(T)",
    "b.h_outflow = h_of(T)",
    "heat.T = T",
];

component!(
    /// A rigid liquid volume with compliance (bulk modulus), mass and energy balance.
    LiquidVolume,
    decl: ComponentDecl::new(
        "LiquidVolume",
        "thermofluid",
        "Well-mixed liquid volume with compliance: mass and energy balance, heat port; states \
         m and U.\n\n\
         Density rho = rho_of(T)*(1 + (p - p_ref)/K_bulk) (linearized bulk modulus), so the \
         pressure follows from the stored mass; U = m*h_of(T) (flow work p/rho neglected). \
         Both ports are bidirectional. Mass and energy are states, so they are conserved to \
         the nonlinear-solve accuracy; p and T are algebraic (T by Newton on U = m*h(T)). \
         Leave the heat port unconnected for an adiabatic volume. A closed liquid loop needs \
         at least one compliant volume to set its pressure level.",
    )
    .port(liquid_port("a", "liquid port (bidirectional)"))
    .port(liquid_port("b", "liquid port (bidirectional)"))
    .port(PortDecl::new("heat", Domain::Heat, "heat port at the liquid temperature"))
    .param(ParamDecl::required("V", "m3", "volume").positive())
    .param(ParamDecl::real("K_bulk", "Pa", 1.5e9, "bulk modulus of liquid and container").positive())
    .param(ParamDecl::real("p_ref", "Pa", 101325.0, "pressure at which rho = rho_of(T)").positive())
    .param(ParamDecl::real("p_start", "Pa", 101325.0, "initial pressure").positive())
    .param(t_start_param(293.15))
    .param(liquid_medium_param("PAO"))
    .var("m", "kg", "liquid mass (state)")
    .var("U", "J", "stored energy m*h(T) (state)")
    .var("p", "Pa", "pressure")
    .var("T", "K", "temperature")
    .equations(VOL_EQS),
    build: |this, b| {
        let l = liquid_medium(b, "medium", "")?;
        let (v, k, pref) = (b.value("V")?, b.value("K_bulk")?, b.value("p_ref")?);
        let (p0, t0) = (b.value("p_start")?, b.value("T_start")?);
        let rho0 = liquid_prop(&l, LiquidProp::Rho, t0, "T_start")?;
        let h0 = liquid_prop(&l, LiquidProp::H, t0, "T_start")?;
        let cp0 = liquid_prop(&l, LiquidProp::Cp, t0, "T_start")?;
        let m0 = v * rho0 * (1.0 + (p0 - pref) / k);
        if !(m0 > 0.0 && m0.is_finite()) {
            return Err(invalid("p_start", "gives a non-positive initial mass"));
        }
        b.var("m", VarAttrs::new("kg").fixed_start(m0).nominal(m0).doc("liquid mass"));
        b.var(
            "U",
            VarAttrs::new("J").fixed_start(m0 * h0).nominal(m0 * cp0 * 10.0).doc("stored energy m*h(T)"),
        );
        b.var("p", VarAttrs::new("Pa").start(p0).nominal(p0.max(1e5)).doc("pressure"));
        b.var("T", VarAttrs::new("K").start(t0).nominal(t0).doc("temperature"));
        eqs_smooth(b, VOL_EQS)
    }
);

const TANK_EQS: &[&str] = &[
    "U = m*h_of(T)",
    "der(m) = inlet.m_flow + outlet.m_flow + ret.m_flow",
    "der(U) = max(inlet.m_flow, 0)*inStream(inlet.h_outflow) + min(inlet.m_flow, 0)*h_of(T) \
     + max(outlet.m_flow, 0)*inStream(outlet.h_outflow) + min(outlet.m_flow, 0)*h_of(T) \
     + max(ret.m_flow, 0)*inStream(ret.h_outflow) + min(ret.m_flow, 0)*h_of(T) + heat.Q_flow",
    "inlet.p = p",
    "outlet.p = p",
    "ret.p = p",
    "inlet.h_outflow = h_of(T)",
    "outlet.h_outflow = h_of(T)",
    "ret.h_outflow = h_of(T)",
    "heat.T = T",
];

component!(
    /// A vented, well-mixed fuel tank with variable mass and temperature.
    LiquidTank,
    decl: ComponentDecl::new(
        "LiquidTank",
        "thermofluid",
        "Well-mixed vented tank (the fuel tank of paper Fig. 13) with variable mass and \
         temperature; ports for inflow (refuel), outflow (feed) and hot return; states m, U.\n\n\
         All ports are at the tank pressure p (ullage pressure; liquid head neglected). \
         Fuel burned by the engine is the feed flow that does not return: it leaves the \
         system through the outflow path. U = m*h_of(T). The mass must stay positive \
         (an empty tank is outside the model). Unconnected ports carry no flow.",
    )
    .port(liquid_port("inlet", "inflow (refuel or transfer)"))
    .port(liquid_port("outlet", "outflow to the engine feed"))
    .port(liquid_port("ret", "hot return flow"))
    .port(PortDecl::new("heat", Domain::Heat, "heat port at the tank temperature (skin heat)"))
    .param(ParamDecl::real("p", "Pa", 101325.0, "tank (ullage) pressure").positive())
    .param(ParamDecl::required("m_start", "kg", "initial liquid mass").positive())
    .param(t_start_param(293.15))
    .param(liquid_medium_param("JP8"))
    .var("m", "kg", "liquid mass (state)")
    .var("U", "J", "stored energy m*h(T) (state)")
    .var("T", "K", "temperature")
    .equations(TANK_EQS),
    build: |this, b| {
        let l = liquid_medium(b, "medium", "")?;
        let (m0, t0) = (b.value("m_start")?, b.value("T_start")?);
        let h0 = liquid_prop(&l, LiquidProp::H, t0, "T_start")?;
        let cp0 = liquid_prop(&l, LiquidProp::Cp, t0, "T_start")?;
        b.var("m", VarAttrs::new("kg").fixed_start(m0).nominal(m0).doc("liquid mass"));
        b.var(
            "U",
            VarAttrs::new("J").fixed_start(m0 * h0).nominal(m0 * cp0 * 10.0).doc("stored energy m*h(T)"),
        );
        b.var("T", VarAttrs::new("K").start(t0).nominal(t0).doc("temperature"));
        eqs_smooth(b, TANK_EQS)
    }
);

/// Registers the all-regime friction and Nusselt correlations.
fn register_correlations(b: &mut Builder<'_>) {
    b.function("fric", correlation_function(Correlation::FrictionBlend));
    b.function("nusselt", correlation_function(Correlation::NusseltBlend));
}

/// Darcy pressure drop `a.p - b.p` of a circular pipe for mass flow `m_flow` at temperature `T_f`,
/// written as `fRe*mu*L*m/(2*rho*A*D^2)` with `fRe = f(Re)*Re` (64 when laminar), which is smooth
/// through zero flow.
const PIPE_DP: &str =
    "a.p - b.p = fric(Re_e, roughness/D, 64)*Re_e*mu_of(T_f)*L*m_flow/(2*rho_of(T_f)*A_flow*D^2)";

fn pipe_decl() -> ComponentDecl {
    ComponentDecl::new(
        "LiquidPipe",
        "thermofluid",
        "Circular liquid pipe with Darcy friction (laminar 64/Re, Colebrook turbulent, smooth \
         blend 2300-3000 from t2t-media) and optional wall thermal mass.\n\n\
         dp = f(Re)*L/D*rho*v*|v|/2, written as fRe*mu*L*m/(2*rho*A*D^2) with fRe = f*Re (= 64 \
         laminar): linear at low flow, smooth through zero and reversal. Without wall \
         (wall_mass = 0) the pipe stores nothing and is isenthalpic in both directions; \
         properties at T_f with h_of(T_f) = mean of the two inStream enthalpies. With \
         wall_mass > 0 the pipe is one well-mixed fluid node of fixed mass rho(T_start)*V (state \
         U) exchanging hA*(T - T_w) with a wall of heat capacity wall_mass*c_wall (state T_w), \
         hA = Nu*k/D*pi*D*L with Nu from the all-regime blend (laminar 3.66, Gnielinski \
         turbulent); the outer wall is adiabatic. Static head and friction heating are \
         neglected (pump work is already counted as heat, see the module notes).",
    )
    .port(liquid_port("a", "port a (m_flow > 0 from a to b)"))
    .port(liquid_port("b", "port b"))
    .param(ParamDecl::required("L", "m", "length").positive())
    .param(ParamDecl::required("D", "m", "inner diameter").positive())
    .param(ParamDecl::real("roughness", "m", 1.5e-6, "absolute wall roughness").range(Some(0.0), None))
    .param(ParamDecl::real("wall_mass", "kg", 0.0, "wall mass (0: no wall, no storage)").range(Some(0.0), None))
    .param(ParamDecl::real("c_wall", "J/(kg.K)", 900.0, "wall specific heat (aluminium 900)").positive())
    .param(t_start_param(293.15))
    .param(liquid_medium_param("PAO"))
    .var("m_flow", "kg/s", "mass flow from a to b")
    .var("T_f", "K", "fluid temperature for properties (no wall)")
    .var("T", "K", "fluid node temperature (with wall)")
    .var("U", "J", "fluid node energy (state, with wall)")
    .var("T_w", "K", "wall temperature (state, with wall)")
    .var("Q_w", "W", "heat from the fluid into the wall (with wall)")
    .equations(&[
        "A_flow := pi*D^2/4;  Re := abs(m_flow)*D/(A_flow*mu_of(T_f));  Re_e := max(Re, 1)",
        "a.m_flow = m_flow",
        "a.m_flow + b.m_flow = 0",
        PIPE_DP,
        "no wall: h_of(T_f) = (inStream(a.h_outflow) + inStream(b.h_outflow))/2",
        "no wall: a.h_outflow = inStream(b.h_outflow);  b.h_outflow = inStream(a.h_outflow)",
        "wall: T_f = T;  U = rho_of(T_start)*A_flow*L*h_of(T)",
        "wall: der(U) = max(a.m_flow,0)*inStream(a.h_outflow) + min(a.m_flow,0)*h_of(T) + (same for b) - Q_w",
        "wall: Q_w = nusselt(Re_e, Pr, 3.66)*k_of(T)/D*pi*D*L*(T - T_w);  wall_mass*c_wall*der(T_w) = Q_w",
        "wall: a.h_outflow = h_of(T);  b.h_outflow = h_of(T)",
    ])
}

component!(
    /// A liquid pipe with Darcy friction and optional wall thermal mass.
    LiquidPipe,
    decl: pipe_decl(),
    build: |this, b| {
        let l = liquid_medium(b, "medium", "")?;
        register_correlations(b);
        let (d, len) = (b.value("D")?, b.value("L")?);
        if b.value("roughness")? / d > 0.05 {
            return Err(invalid("roughness", "relative roughness roughness/D must be <= 0.05"));
        }
        let a_flow = std::f64::consts::PI * d * d / 4.0;
        let_const(b, "A_flow", a_flow);
        let t0 = b.value("T_start")?;
        b.var("m_flow", VarAttrs::new("kg/s").start(0.0).nominal(1.0).doc("mass flow from a to b"));
        let wall = b.value("wall_mass")? > 0.0;
        if wall {
            let rho0 = liquid_prop(&l, LiquidProp::Rho, t0, "T_start")?;
            let h0 = liquid_prop(&l, LiquidProp::H, t0, "T_start")?;
            let cp0 = liquid_prop(&l, LiquidProp::Cp, t0, "T_start")?;
            let mf = rho0 * a_flow * len;
            let_const(b, "M_f", mf);
            b.var("T", VarAttrs::new("K").start(t0).nominal(t0).doc("fluid node temperature"));
            b.var("U", VarAttrs::new("J").fixed_start(mf * h0).nominal((mf * cp0 * 10.0).max(1.0)).doc("fluid node energy"));
            b.var("T_w", VarAttrs::new("K").fixed_start(t0).nominal(t0).doc("wall temperature"));
            b.var("Q_w", VarAttrs::new("W").start(0.0).nominal(1e3).doc("heat from the fluid into the wall"));
            let t = b.local("T").ok_or_else(|| invalid("T", "internal"))?;
            b.let_expr("T_f", t);
        } else {
            b.var("T_f", VarAttrs::new("K").start(t0).nominal(t0).doc("fluid temperature for properties"));
        }
        let_text(b, "Re", "abs(m_flow)*D/(A_flow*mu_of(T_f))")?;
        let_text(b, "Re_e", "max(Re, 1)")?;
        b.eqs(&["a.m_flow = m_flow", "a.m_flow + b.m_flow = 0", PIPE_DP])?;
        if wall {
            let_text(b, "Pr", "mu_of(T)*cp_of(T)/k_of(T)")?;
            eqs_smooth(b, &[
                "U = M_f*h_of(T)",
                "der(U) = max(a.m_flow, 0)*inStream(a.h_outflow) + min(a.m_flow, 0)*h_of(T) \
                 + max(b.m_flow, 0)*inStream(b.h_outflow) + min(b.m_flow, 0)*h_of(T) - Q_w",
                "Q_w = nusselt(Re_e, Pr, 3.66)*k_of(T)*pi*L*(T - T_w)",
                "wall_mass*c_wall*der(T_w) = Q_w",
                "a.h_outflow = h_of(T)",
                "b.h_outflow = h_of(T)",
            ])
        } else {
            b.eqs(&[
                "h_of(T_f) = (inStream(a.h_outflow) + inStream(b.h_outflow))/2",
                "a.h_outflow = inStream(b.h_outflow)",
                "b.h_outflow = inStream(a.h_outflow)",
            ])
        }
    }
);

const VALVE_EQS: &[&str] = &[
    "h_of(T_f) = (inStream(a.h_outflow) + inStream(b.h_outflow))/2",
    "m_flow = orifice(a.p - b.p, rho_of(T_f), A*(leak + (1 - leak)*min(max(pos.u, 0), 1)), Cd)",
    "a.m_flow = m_flow",
    "a.m_flow + b.m_flow = 0",
    "a.h_outflow = inStream(b.h_outflow)",
    "b.h_outflow = inStream(a.h_outflow)",
];

component!(
    /// A liquid valve whose opening follows a position signal.
    LiquidValve,
    decl: ComponentDecl::new(
        "LiquidValve",
        "thermofluid",
        "Incompressible valve m = Cd*A_eff*sqrt(2*rho*|dp|)*sign(dp) with A_eff = \
         A*(leak + (1 - leak)*pos), pos clamped to [0, 1].\n\n\
         The square root is replaced within |dp| < dp_reg by the C1 odd cubic of \
         t2t-media's `liquid_orifice` (finite slope, smooth reversal). Isenthalpic; density at \
         T_f with h_of(T_f) = mean of the two inStream enthalpies. `leak` keeps a closed valve \
         from making the network singular.",
    )
    .port(liquid_port("a", "port a (m_flow > 0 from a to b)"))
    .port(liquid_port("b", "port b"))
    .port(PortDecl::new("pos", Domain::SignalIn, "valve position, 0 closed .. 1 open"))
    .param(ParamDecl::required("A", "m2", "flow area fully open").positive())
    .param(ParamDecl::real("Cd", "1", 0.7, "discharge coefficient").positive().range(Some(f64::MIN_POSITIVE), Some(1.0)))
    .param(ParamDecl::real("leak", "1", 1e-6, "open-area fraction when closed").range(Some(0.0), Some(1.0)))
    .param(ParamDecl::real("dp_reg", "Pa", 100.0, "regularization half-width around dp = 0").positive())
    .param(liquid_medium_param("PAO"))
    .var("m_flow", "kg/s", "mass flow from a to b")
    .var("T_f", "K", "fluid temperature for properties")
    .equations(VALVE_EQS),
    build: |this, b| {
        liquid_medium(b, "medium", "")?;
        b.function("orifice", liquid_orifice_function(b.value("dp_reg")?));
        b.var("m_flow", VarAttrs::new("kg/s").start(0.0).nominal(1.0).doc("mass flow from a to b"));
        b.var("T_f", VarAttrs::new("K").start(293.15).nominal(300.0).doc("fluid temperature for properties"));
        b.eqs(VALVE_EQS)
    }
);

const BYPASS_EQS: &[&str] = &[
    "x := frac_closed + (frac_open - frac_closed)*min(max(pos.u, 0), 1)",
    "out_hx.m_flow = -x*inlet.m_flow",
    "inlet.m_flow + out_hx.m_flow + out_bypass.m_flow = 0",
    "inlet.p = out_hx.p",
    "out_hx.h_outflow = inStream(inlet.h_outflow)",
    "out_bypass.h_outflow = inStream(inlet.h_outflow)",
    "inlet.h_outflow = x*inStream(out_hx.h_outflow) + (1 - x)*inStream(out_bypass.h_outflow)",
];

component!(
    /// A three-way bypass valve whose position sets the heat-exchanger fraction of the flow.
    LiquidBypassValve,
    decl: ComponentDecl::new(
        "LiquidBypassValve",
        "thermofluid",
        "Three-way bypass valve (the paper's valve 2) as an ideal flow divider: the fraction \
         x of the inlet flow sent to `out_hx` is frac_open when pos = 1 (fully open: 20 % \
         through the heat exchanger) and frac_closed when pos = 0 (closed: 100 %), linear in \
         between; pos clamped to [0, 1].\n\n\
         The heat-exchanger leg sees no valve loss (inlet.p = out_hx.p); the bypass leg's \
         pressure is free, i.e. the valve throttles the bypass leg by whatever pressure \
         difference its prescribed flow needs. Enthalpy passes through; in reverse flow the \
         inlet receives the x-weighted mix of the two legs (exactly conservative).",
    )
    .port(liquid_port("inlet", "inlet"))
    .port(liquid_port("out_hx", "outlet to the heat exchanger"))
    .port(liquid_port("out_bypass", "outlet to the bypass"))
    .port(PortDecl::new("pos", Domain::SignalIn, "valve position, 0 closed .. 1 open"))
    .param(ParamDecl::real("frac_open", "1", 0.2, "fraction through the HX when fully open").range(Some(0.0), Some(1.0)))
    .param(ParamDecl::real("frac_closed", "1", 1.0, "fraction through the HX when closed").range(Some(0.0), Some(1.0)))
    .param(liquid_medium_param("PAO"))
    .equations(BYPASS_EQS),
    build: |this, b| {
        liquid_medium(b, "medium", "")?;
        let_text(b, "x", "frac_closed + (frac_open - frac_closed)*min(max(pos.u, 0), 1)")?;
        b.eqs(&BYPASS_EQS[1..])
    }
);

/// Equations of a three-port ideal junction for stream `var` (`h_outflow`).
pub(crate) fn junction_stream_eqs(var: &str) -> Vec<String> {
    let ports = ["a", "b", "c"];
    let mut v = Vec::new();
    for (i, p) in ports.iter().enumerate() {
        let o: Vec<&str> = ports
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, q)| *q)
            .collect();
        let (x, y) = (o[0], o[1]);
        v.push(format!(
            "{p}.{var} = (max({x}.m_flow, 0)*inStream({x}.{var}) + max({y}.m_flow, 0)*inStream({y}.{var}) \
             + m_small*(inStream({x}.{var}) + inStream({y}.{var}))/2)/(max({x}.m_flow, 0) + max({y}.m_flow, 0) + m_small)"
        ));
    }
    v
}

fn junction_decl() -> ComponentDecl {
    let mut eqs = vec![
        "a.m_flow + b.m_flow + c.m_flow = 0".to_string(),
        "a.p = b.p".to_string(),
        "a.p = c.p".to_string(),
    ];
    eqs.extend(junction_stream_eqs("h_outflow"));
    let mut d = ComponentDecl::new(
        "LiquidJunction",
        "thermofluid",
        "Ideal three-port junction (splitter or mixer): equal pressures, mass balance, and each \
         port gives the flow-weighted mix of the liquid entering through the other two.\n\n\
         The mix weights are max(m_flow, 0) (exactly conservative), regularized by m_small so \
         that it stays defined at zero flow. Any port may be inlet or outlet. Use it instead \
         of joining three ports in one connection set when exact energy bookkeeping matters \
         (connection-set mixing regularizes with smooth weights).",
    )
    .port(liquid_port("a", "port a"))
    .port(liquid_port("b", "port b"))
    .port(liquid_port("c", "port c"))
    .param(ParamDecl::real("m_small", "kg/s", 1e-10, "mixing regularization flow").positive())
    .param(liquid_medium_param("PAO"));
    d.equations = eqs;
    d
}

component!(
    /// A three-port liquid junction.
    LiquidJunction,
    decl: junction_decl(),
    build: |this, b| {
        liquid_medium(b, "medium", "")?;
        for e in this.decl.equations.clone() {
            b.eq_text(&smooth_upwind(&e))?;
        }
        Ok(())
    }
);

fn pump_decl(name: &str, shaft: bool) -> ComponentDecl {
    let mut d = ComponentDecl::new(
        name,
        "thermofluid",
        if shaft {
            "Quasi-steady liquid pump driven by a shaft: mass flow from a map m = f(p_out/p_in, \
             N) with N = gear*w*30/pi (rpm), work and temperature rise (paper Eqs. 26-28).\n\n\
             W = m*(p_out - p_in)/(eta*rho(T_in)) (Eq. 27) is drawn from the shaft \
             (tau = W*w/(w^2 + w_small^2), i.e. W/w away from standstill) and all of it heats \
             the fluid: h_out = h_in + (p_out - p_in)/(eta*rho) (Eq. 28 in enthalpy form). \
             Map: bilinear Table2D over (pressure ratio, speed), linear extrapolation, from the \
             list params or a CSV `map_file` (see LiquidPump). No inertia."
        } else {
            "Quasi-steady liquid pump: mass flow from a map m = f(p_out/p_in, N) with N = \
             gear*N_in (rpm), work and temperature rise (paper Eqs. 26-28).\n\n\
             W = m*(p_out - p_in)/(eta*rho(T_in)) (Eq. 27); all of it heats the fluid: \
             h_out = h_in + (p_out - p_in)/(eta*rho) (Eq. 28 in enthalpy form, exactly energy \
             conservative; equals T_out = T_in + W/(m*cp) for constant cp). E integrates W. \
             Reverse flow passes enthalpy through unchanged. Map: bilinear Table2D over \
             (pressure ratio, speed in rpm) with linear extrapolation, from the list params \
             `pr`, `speed`, `m_flow_map` (row-major, one row per pressure ratio) or, when \
             `map_file` is not empty, from a file (absolute or relative to the current \
             directory): `.ron` as `(pr: [...], speed: [...], m_flow: [[...], ...])` (one list \
             per pressure ratio), otherwise CSV (`#` comments; header `label, N_1, N_2, ...`; \
             rows `pr_i, m_i1, m_i2, ...`). Breakpoints must strictly increase and the flow must not increase with \
             pressure ratio; errors name the file, row and column."
        },
    )
    .port(liquid_port("inlet", "suction"))
    .port(liquid_port("outlet", "discharge"));
    d = if shaft {
        d.port(PortDecl::new("shaft", Domain::Shaft, "drive shaft"))
            .param(
                ParamDecl::real(
                    "w_small",
                    "rad/s",
                    1.0,
                    "speed regularizing the torque at standstill",
                )
                .positive(),
            )
    } else {
        d.port(PortDecl::new("N_in", Domain::SignalIn, "drive speed [rpm]"))
    };
    d.param(ParamDecl::real("gear", "1", 1.0, "pump speed / drive speed").positive())
        .param(ParamDecl::real("eta", "1", 0.7, "pump efficiency").range(Some(f64::MIN_POSITIVE), Some(1.0)))
        .param(ParamDecl::list("pr", "1", Some(vec![1.0, 5.0, 10.0]), "map pressure-ratio breakpoints"))
        .param(ParamDecl::list("speed", "rpm", Some(vec![0.0, 5000.0, 10000.0]), "map speed breakpoints"))
        .param(ParamDecl::list(
            "m_flow_map",
            "kg/s",
            Some(vec![0.0, 1.0, 2.0, 0.0, 0.5, 1.5, 0.0, 0.0, 1.0]),
            "map mass flow, row-major (len(pr) rows of len(speed))",
        ))
        .param(ParamDecl::text("map_file", "", "map file, .ron or CSV (empty: use the list params)"))
        .param(liquid_medium_param("JP8"))
        .var("T_in", "K", "inlet temperature (h_of(T_in) = inStream(inlet.h_outflow))")
        .var("m_flow", "kg/s", "mass flow from inlet to outlet")
        .var("W", "W", "pump work rate (Eq. 27)")
        .var("E", "J", "work delivered since t = 0 (state)")
        .equations(&[
            "h_of(T_in) = inStream(inlet.h_outflow)",
            if shaft { "m_flow = map(outlet.p/inlet.p, gear*shaft.w*30/pi)" } else { "m_flow = map(outlet.p/inlet.p, gear*N_in.u)" },
            "inlet.m_flow = m_flow",
            "inlet.m_flow + outlet.m_flow = 0",
            "W = m_flow*(outlet.p - inlet.p)/(eta*rho_of(T_in))",
            "outlet.h_outflow = inStream(inlet.h_outflow) + (outlet.p - inlet.p)/(eta*rho_of(T_in))",
            "inlet.h_outflow = inStream(outlet.h_outflow)",
            "der(E) = W",
        ])
        .equations(if shaft { SHAFT_EQ } else { &[] })
}

const SHAFT_EQ: &[&str] = &["shaft.tau = W*shaft.w/(shaft.w^2 + w_small^2)"];

fn pump_build(b: &mut Builder<'_>, shaft: bool) -> Result<(), BuildError> {
    liquid_medium(b, "medium", "")?;
    let map = super::table::pump_map(b)?;
    b.function("map", Arc::new(map));
    b.var(
        "T_in",
        VarAttrs::new("K")
            .start(293.15)
            .nominal(300.0)
            .doc("inlet temperature"),
    );
    b.var(
        "m_flow",
        VarAttrs::new("kg/s")
            .start(0.0)
            .nominal(1.0)
            .doc("mass flow from inlet to outlet"),
    );
    b.var(
        "W",
        VarAttrs::new("W")
            .start(0.0)
            .nominal(1e3)
            .doc("pump work rate"),
    );
    b.var(
        "E",
        VarAttrs::new("J")
            .fixed_start(0.0)
            .nominal(1e5)
            .doc("work delivered since t = 0"),
    );
    b.eqs(&[
        "h_of(T_in) = inStream(inlet.h_outflow)",
        if shaft {
            "m_flow = map(outlet.p/inlet.p, gear*shaft.w*30/pi)"
        } else {
            "m_flow = map(outlet.p/inlet.p, gear*N_in.u)"
        },
        "inlet.m_flow = m_flow",
        "inlet.m_flow + outlet.m_flow = 0",
        "W = m_flow*(outlet.p - inlet.p)/(eta*rho_of(T_in))",
        "outlet.h_outflow = inStream(inlet.h_outflow) + (outlet.p - inlet.p)/(eta*rho_of(T_in))",
        "inlet.h_outflow = inStream(outlet.h_outflow)",
        "der(E) = W",
    ])?;
    if shaft {
        b.eq_text("shaft.tau = W*shaft.w/(shaft.w^2 + w_small^2)")?;
    }
    Ok(())
}

component!(
    /// A map-based liquid pump driven by a speed signal through a gear ratio.
    LiquidPump,
    decl: pump_decl("LiquidPump", false),
    build: |this, b| { pump_build(b, false) }
);

component!(
    /// A map-based liquid pump driven by a shaft.
    LiquidPumpShaft,
    decl: pump_decl("LiquidPumpShaft", true),
    build: |this, b| { pump_build(b, true) }
);

const NODE_EQS: &[&str] = &[
    "U = M*h_of(T)",
    "der(U) = max(a.m_flow, 0)*inStream(a.h_outflow) + min(a.m_flow, 0)*h_of(T) \
     + max(b.m_flow, 0)*inStream(b.h_outflow) + min(b.m_flow, 0)*h_of(T) + heat.Q_flow",
    "a.p = b.p",
    "a.m_flow + b.m_flow = 0",
    "a.h_outflow = h_of(T)",
    "b.h_outflow = h_of(T)",
    "heat.T = T",
];

component!(
    /// A cold plate: a heat load into a liquid stream through a well-mixed fluid node.
    ColdPlate,
    decl: ComponentDecl::new(
        "ColdPlate",
        "thermofluid",
        "Cold plate / heat load into a liquid stream: one well-mixed fluid node of fixed mass \
         M = rho(T_start)*V receiving the heat port's heat flow; states U.\n\n\
         Connect a FixedHeatFlow or PrescribedHeatFlow (the load) or a ThermalMass (the \
         plate) to `heat`. The outlet carries the node enthalpy, so the model stays defined \
         at zero flow. No pressure loss (put a LiquidPipe or LiquidValve in series).",
    )
    .port(liquid_port("a", "port a"))
    .port(liquid_port("b", "port b"))
    .port(PortDecl::new("heat", Domain::Heat, "heat port at the fluid temperature"))
    .param(ParamDecl::real("V", "m3", 1e-4, "fluid volume").positive())
    .param(t_start_param(293.15))
    .param(liquid_medium_param("PAO"))
    .var("U", "J", "fluid energy M*h(T) (state)")
    .var("T", "K", "fluid temperature")
    .equations(NODE_EQS),
    build: |this, b| {
        let l = liquid_medium(b, "medium", "")?;
        let t0 = b.value("T_start")?;
        let mf = b.value("V")? * liquid_prop(&l, LiquidProp::Rho, t0, "T_start")?;
        let h0 = liquid_prop(&l, LiquidProp::H, t0, "T_start")?;
        let cp0 = liquid_prop(&l, LiquidProp::Cp, t0, "T_start")?;
        let_const(b, "M", mf);
        b.var("U", VarAttrs::new("J").fixed_start(mf * h0).nominal((mf * cp0 * 10.0).max(1.0)).doc("fluid energy"));
        b.var("T", VarAttrs::new("K").start(t0).nominal(t0).doc("fluid temperature"));
        eqs_smooth(b, NODE_EQS)
    }
);

const BEARING_EQS: &[&str] = &[
    "R_T = (T_node_design - T_out_design)/(m_flow_design*(h_of(T_out_design) - h_of(T_in_design)))",
    "U = M*h_of(T)",
    "der(U) = max(a.m_flow, 0)*inStream(a.h_outflow) + min(a.m_flow, 0)*h_of(T) \
     + max(b.m_flow, 0)*inStream(b.h_outflow) + min(b.m_flow, 0)*h_of(T) + Q",
    "Q = (node.T - T)/R_T",
    "node.Q_flow = Q",
    "a.p - b.p = dp_design*a.m_flow/m_flow_design",
    "a.m_flow + b.m_flow = 0",
    "a.h_outflow = h_of(T)",
    "b.h_outflow = h_of(T)",
];

component!(
    /// An engine bearing node heating the oil through a design-point thermal resistance.
    BearingNode,
    decl: ComponentDecl::new(
        "BearingNode",
        "thermofluid",
        "Engine oil bearing node (paper Eqs. 29-30): heat Q = (T_node - T_out)/R_T from the \
         engine station temperature (heat port `node`) into the oil, with R_T from design-point \
         data.\n\n\
         R_T = (T_node - T_out)/(m_oil*(h(T_out) - h(T_in))) at design (Eq. 30 with the \
         medium's mean cp = (h(T_out) - h(T_in))/(T_out - T_in)), so the node reproduces the \
         design temperature rise exactly at the design point. The oil side is one well-mixed \
         node of fixed mass rho(T_out_design)*V (T = T_out at steady state), which keeps it \
         defined at zero flow. Pressure drop linear in flow, dp_design at the design flow, so \
         parallel nodes share the flow. Connect a PrescribedTemperature (engine model) or \
         FixedTemperature to `node`; four in parallel between LiquidJunctions model the \
         paper's fan, compressor, LPT and HPT bearings.",
    )
    .port(liquid_port("a", "oil in (port a)"))
    .port(liquid_port("b", "oil out (port b)"))
    .port(PortDecl::new("node", Domain::Heat, "engine station (bearing) temperature"))
    .param(ParamDecl::real("T_node_design", "K", 400.0, "node temperature at design").positive())
    .param(ParamDecl::real("T_in_design", "K", 340.0, "oil inlet temperature at design").positive())
    .param(ParamDecl::real("T_out_design", "K", 350.0, "oil outlet temperature at design").positive())
    .param(ParamDecl::real("m_flow_design", "kg/s", 0.1, "oil mass flow at design").positive())
    .param(ParamDecl::real("dp_design", "Pa", 1e4, "pressure drop at the design flow").positive())
    .param(ParamDecl::real("V", "m3", 1e-4, "oil volume of the node").positive())
    .param(liquid_medium_param("Oil-23699"))
    .var("R_T", "K/W", "thermal resistance from the design point (Eq. 30)")
    .var("U", "J", "oil energy (state)")
    .var("T", "K", "oil temperature (the outlet temperature)")
    .var("Q", "W", "heat from the node into the oil (Eq. 29)")
    .equations(BEARING_EQS),
    build: |this, b| {
        let l = liquid_medium(b, "medium", "")?;
        let (tn, ti, to) = (b.value("T_node_design")?, b.value("T_in_design")?, b.value("T_out_design")?);
        if to <= ti {
            return Err(invalid("T_out_design", "must exceed T_in_design (the oil is heated)"));
        }
        if tn <= to {
            return Err(invalid("T_node_design", "must exceed T_out_design (heat flows into the oil)"));
        }
        let dh = liquid_prop(&l, LiquidProp::H, to, "T_out_design")? - liquid_prop(&l, LiquidProp::H, ti, "T_in_design")?;
        let rt = (tn - to) / (b.value("m_flow_design")? * dh);
        if !(rt > 0.0 && rt.is_finite()) {
            return Err(invalid("m_flow_design", "gives no finite positive thermal resistance"));
        }
        let mf = b.value("V")? * liquid_prop(&l, LiquidProp::Rho, to, "T_out_design")?;
        let h0 = liquid_prop(&l, LiquidProp::H, to, "T_out_design")?;
        let cp0 = liquid_prop(&l, LiquidProp::Cp, to, "T_out_design")?;
        let_const(b, "M", mf);
        b.var("R_T", VarAttrs::new("K/W").start(rt).nominal(rt).doc("thermal resistance (Eq. 30)"));
        b.var("U", VarAttrs::new("J").fixed_start(mf * h0).nominal((mf * cp0 * 10.0).max(1.0)).doc("oil energy"));
        b.var("T", VarAttrs::new("K").start(to).nominal(to).doc("oil temperature"));
        b.var("Q", VarAttrs::new("W").start(0.0).nominal(1e3).doc("heat into the oil"));
        eqs_smooth(b, BEARING_EQS)
    }
);

const LIQUID_TEMPERATURE_SENSOR_EQS: &[&str] = &[
    "h_of(T) = inStream(port.h_outflow)",
    "y.u = T",
    "port.m_flow = 0",
    "port.h_outflow = h_of(T)",
];

component!(
    /// Temperature of the liquid at a port, as a signal.
    LiquidTemperatureSensor,
    decl: ComponentDecl::new(
        "LiquidTemperatureSensor",
        "thermofluid",
        "Ideal one-port temperature sensor: y = T with h_of(T) = inStream(port.h_outflow), \
         the mixed temperature of the liquid flowing into the connection set. No flow.",
    )
    .port(liquid_port("port", "sensed port (no flow)"))
    .port(PortDecl::new("y", Domain::SignalOut, "temperature [K]"))
    .param(liquid_medium_param("PAO"))
    .var("T", "K", "sensed temperature")
    .equations(LIQUID_TEMPERATURE_SENSOR_EQS),
    build: |this, b| {
        liquid_medium(b, "medium", "")?;
        b.var("T", VarAttrs::new("K").start(293.15).nominal(300.0).doc("sensed temperature"));
        b.eqs(LIQUID_TEMPERATURE_SENSOR_EQS)
    }
);

const LIQUID_PRESSURE_SENSOR_EQS: &[&str] = &[
    "y.u = port.p",
    "port.m_flow = 0",
    "port.h_outflow = inStream(port.h_outflow)",
];

component!(
    /// Pressure of a liquid port, as a signal.
    LiquidPressureSensor,
    decl: ComponentDecl::new(
        "LiquidPressureSensor",
        "thermofluid",
        "Ideal one-port pressure sensor: y = port.p. No flow.",
    )
    .port(liquid_port("port", "sensed port (no flow)"))
    .port(PortDecl::new("y", Domain::SignalOut, "pressure [Pa]"))
    .param(liquid_medium_param("PAO"))
    .equations(LIQUID_PRESSURE_SENSOR_EQS),
    build: |this, b| {
        liquid_medium(b, "medium", "")?;
        b.eqs(LIQUID_PRESSURE_SENSOR_EQS)
    }
);

const LIQUID_MASS_FLOW_SENSOR_EQS: &[&str] = &[
    "y.u = a.m_flow",
    "a.m_flow + b.m_flow = 0",
    "a.p = b.p",
    "a.h_outflow = inStream(b.h_outflow)",
    "b.h_outflow = inStream(a.h_outflow)",
];

component!(
    /// Mass flow through a liquid line, as a signal.
    LiquidMassFlowSensor,
    decl: ComponentDecl::new(
        "LiquidMassFlowSensor",
        "thermofluid",
        "Ideal in-line mass-flow sensor: y = a.m_flow (from a to b); no pressure loss, \
         enthalpy passes through.",
    )
    .port(liquid_port("a", "port a"))
    .port(liquid_port("b", "port b"))
    .port(PortDecl::new("y", Domain::SignalOut, "mass flow a to b [kg/s]"))
    .param(liquid_medium_param("PAO"))
    .equations(LIQUID_MASS_FLOW_SENSOR_EQS),
    build: |this, b| {
        liquid_medium(b, "medium", "")?;
        b.eqs(LIQUID_MASS_FLOW_SENSOR_EQS)
    }
);
