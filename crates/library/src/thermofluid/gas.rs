//! Gas-side components (calorically perfect gas, `h = cp*T`, as the plenum and boundaries of
//! `fluid.rs`), with the compressible orifice law, atmosphere and flight-condition functions of
//! `t2t-media`.

use t2t_domain::{BuildError, Builder, ComponentDecl, Domain, ParamDecl, PortDecl, VarAttrs};
use t2t_media::atmos::{atmosphere_function, flight_function, AtmosQuantity, FlightQuantity};
use t2t_media::flow::{orifice_function, OrificeGas};

use super::liquid::junction_stream_eqs;
use super::{let_text, smooth_upwind};
use crate::fluid::{cp_param, gas_port, r_param};
use crate::util::{component, invalid};

fn medium_param() -> ParamDecl {
    ParamDecl::text(
        "medium",
        "Air",
        "medium name (labels the ports; properties are cp, R, gamma)",
    )
}

fn gamma_param() -> ParamDecl {
    ParamDecl::real(
        "gamma",
        "1",
        1.4,
        "ratio of specific heats of the flow law (1 < gamma <= 5/3)",
    )
    .range(Some(1.0), Some(5.0 / 3.0))
}

/// Registers `orifice(p1, p2, T1, T2, area, cd)` from the media crate.
fn orifice(b: &mut Builder<'_>) -> Result<(), BuildError> {
    let gamma = b.value("gamma")?;
    if gamma <= 1.0 {
        return Err(invalid("gamma", "must exceed 1"));
    }
    let gas = OrificeGas {
        gamma,
        r: b.value("R")?,
        dp_reg_rel: b.value("dp_reg_rel")?,
    };
    b.function("orifice", orifice_function(gas));
    Ok(())
}

fn dp_reg_param() -> ParamDecl {
    ParamDecl::real(
        "dp_reg_rel",
        "1",
        0.005,
        "regularization half-width around dp = 0, relative to the mean pressure",
    )
    .range(Some(1e-6), Some(0.1))
}

const PASS: &[&str] = &[
    "a.m_flow = m_flow",
    "a.m_flow + b.m_flow = 0",
    "a.h_outflow = inStream(b.h_outflow)",
    "b.h_outflow = inStream(a.h_outflow)",
    "a.far_outflow = inStream(b.far_outflow)",
    "b.far_outflow = inStream(a.far_outflow)",
];

fn pass_through(b: &mut Builder<'_>) -> Result<(), BuildError> {
    b.var(
        "m_flow",
        VarAttrs::new("kg/s")
            .start(0.0)
            .nominal(1.0)
            .doc("mass flow from a to b"),
    );
    b.eqs(PASS)
}

const VALVE_FLOW: &str =
    "m_flow = orifice(a.p, b.p, inStream(a.h_outflow)/cp, inStream(b.h_outflow)/cp, \
     A*(leak + (1 - leak)*min(max(pos.u, 0), 1)), Cd)";

component!(
    /// A variable-area compressible valve driven by a position signal.
    GasValve,
    decl: ComponentDecl::new(
        "GasValve",
        "thermofluid",
        "Variable-area compressible valve (e.g. the IPP speed-control valve, paper Eqs. 13-17): \
         the media crate's orifice law with area A*(leak + (1 - leak)*pos), pos clamped to \
         [0, 1].\n\n\
         Flow from the upstream stagnation state (p0, T0 = inStream(h)/cp): subsonic isentropic \
         nozzle flow, choked below the critical pressure ratio (continuous and C1 across \
         choking), a C1 Hermite blend within |dp| < dp_reg_rel*p_mean (finite slope at dp = 0), \
         reverse flow by symmetry. Isenthalpic; fuel-air ratio passes through.",
    )
    .port(gas_port("a", "port a (m_flow > 0 from a to b)"))
    .port(gas_port("b", "port b"))
    .port(PortDecl::new("pos", Domain::SignalIn, "valve position, 0 closed .. 1 open"))
    .param(ParamDecl::required("A", "m2", "throat area fully open").positive())
    .param(ParamDecl::real("Cd", "1", 1.0, "discharge coefficient").range(Some(f64::MIN_POSITIVE), Some(1.0)))
    .param(ParamDecl::real("leak", "1", 1e-6, "open-area fraction when closed").range(Some(0.0), Some(1.0)))
    .param(gamma_param())
    .param(r_param())
    .param(cp_param())
    .param(dp_reg_param())
    .param(medium_param())
    .var("m_flow", "kg/s", "mass flow from a to b")
    .equations(&[VALVE_FLOW])
    .equations(PASS),
    build: |this, b| {
        b.text("medium")?;
        orifice(b)?;
        pass_through(b)?;
        b.eq_text(VALVE_FLOW)
    }
);

const CHECK_LETS: &[(&str, &str)] = &[
    ("x", "min(max((a.p - b.p)/dp_crack, 0), 1)"),
    ("opening", "leak + (1 - leak)*x^2*(3 - 2*x)"),
];
const CHECK_FLOW: &str =
    "m_flow = orifice(a.p, b.p, inStream(a.h_outflow)/cp, inStream(b.h_outflow)/cp, A*opening, Cd)";

component!(
    /// A gas check valve (opens for a > b, leaks in reverse).
    GasCheckValve,
    decl: ComponentDecl::new(
        "GasCheckValve",
        "thermofluid",
        "Gas check valve: the orifice law with an opening that rises smoothly (C1 smoothstep) \
         from `leak` at a.p - b.p <= 0 to 1 at a.p - b.p >= dp_crack.\n\n\
         Reverse flow is limited to the leak area, which keeps the model regular. \
         Isenthalpic; fuel-air ratio passes through.",
    )
    .port(gas_port("a", "inlet (free flow from a to b)"))
    .port(gas_port("b", "outlet"))
    .param(ParamDecl::required("A", "m2", "throat area open").positive())
    .param(ParamDecl::real("Cd", "1", 1.0, "discharge coefficient").range(Some(f64::MIN_POSITIVE), Some(1.0)))
    .param(ParamDecl::real("dp_crack", "Pa", 1000.0, "pressure difference for full opening").positive())
    .param(ParamDecl::real("leak", "1", 1e-4, "open-area fraction when closed").range(Some(0.0), Some(1.0)))
    .param(gamma_param())
    .param(r_param())
    .param(cp_param())
    .param(dp_reg_param())
    .param(medium_param())
    .var("m_flow", "kg/s", "mass flow from a to b")
    .equations(&[
        "x := min(max((a.p - b.p)/dp_crack, 0), 1)",
        "opening := leak + (1 - leak)*x^2*(3 - 2*x)",
        CHECK_FLOW,
    ])
    .equations(PASS),
    build: |this, b| {
        b.text("medium")?;
        orifice(b)?;
        pass_through(b)?;
        for (n, t) in CHECK_LETS {
            let_text(b, n, t)?;
        }
        b.eq_text(CHECK_FLOW)
    }
);

const DUCT_LETS: &[(&str, &str)] = &[
    (
        "T_m",
        "max((inStream(a.h_outflow) + inStream(b.h_outflow))/(2*cp), 1)",
    ),
    ("rho_m", "max(a.p + b.p, 2)/(2*R*T_m)"),
];
const DUCT_FLOW: &str = "m_flow = A*sqrt(2*rho_m/zeta)*regRoot(a.p - b.p, dp_small)";

component!(
    /// A gas duct with a loss coefficient.
    GasDuct,
    decl: ComponentDecl::new(
        "GasDuct",
        "thermofluid",
        "Gas duct with a pressure loss dp = zeta*m*|m|/(2*rho*A^2) (incompressible loss, valid \
         for dp << p), solved for the flow with regRoot: m = A*sqrt(2*rho/zeta)*regRoot(dp, \
         dp_small), smooth through zero and reversal.\n\n\
         rho at the mean pressure and the mean of the two inStream temperatures. Isenthalpic; \
         fuel-air ratio passes through.",
    )
    .port(gas_port("a", "port a (m_flow > 0 from a to b)"))
    .port(gas_port("b", "port b"))
    .param(ParamDecl::required("A", "m2", "flow area").positive())
    .param(ParamDecl::real("zeta", "1", 1.0, "loss coefficient (dynamic heads)").positive())
    .param(ParamDecl::real("dp_small", "Pa", 10.0, "regularization pressure difference").positive())
    .param(r_param())
    .param(cp_param())
    .param(medium_param())
    .var("m_flow", "kg/s", "mass flow from a to b")
    .equations(&[
        "T_m := max((inStream(a.h_outflow) + inStream(b.h_outflow))/(2*cp), 1)",
        "rho_m := max(a.p + b.p, 2)/(2*R*T_m)",
        DUCT_FLOW,
    ])
    .equations(PASS),
    build: |this, b| {
        b.text("medium")?;
        pass_through(b)?;
        for (n, t) in DUCT_LETS {
            let_text(b, n, t)?;
        }
        b.eq_text(DUCT_FLOW)
    }
);

fn gas_junction_decl() -> ComponentDecl {
    let mut eqs = vec![
        "a.m_flow + b.m_flow + c.m_flow = 0".to_string(),
        "a.p = b.p".to_string(),
        "a.p = c.p".to_string(),
    ];
    eqs.extend(junction_stream_eqs("h_outflow"));
    eqs.extend(junction_stream_eqs("far_outflow"));
    let mut d = ComponentDecl::new(
        "GasJunction",
        "thermofluid",
        "Ideal three-port gas junction (splitter or mixer): equal pressures, mass balance, and \
         each port gives the flow-weighted mix (enthalpy and fuel-air ratio) of the gas \
         entering through the other two.\n\n\
         Weights max(m_flow, 0), regularized by m_small (exactly conservative). No storage.",
    )
    .port(gas_port("a", "port a"))
    .port(gas_port("b", "port b"))
    .port(gas_port("c", "port c"))
    .param(ParamDecl::real("m_small", "kg/s", 1e-10, "mixing regularization flow").positive())
    .param(medium_param());
    d.equations = eqs;
    d
}

component!(
    /// A three-port gas junction.
    GasJunction,
    decl: gas_junction_decl(),
    build: |this, b| {
        b.text("medium")?;
        for e in this.decl.equations.clone() {
            b.eq_text(&smooth_upwind(&e))?;
        }
        Ok(())
    }
);

const RAM_EQS: &[&str] = &[
    "T_amb = atm_T(alt.u, dT_isa)",
    "p_amb = atm_p(alt.u, dT_isa)",
    "T_t = flight_Tt(T_amb, mach.u)",
    "p_t = p_amb + eta_ram*(flight_pt(p_amb, mach.u) - p_amb)",
    "port.p = p_t",
    "port.h_outflow = cp*T_t",
    "port.far_outflow = 0",
];

component!(
    /// A ram-air inlet: total pressure and temperature from altitude and Mach signals.
    RamAirInlet,
    decl: ComponentDecl::new(
        "RamAirInlet",
        "thermofluid",
        "Ram-air inlet boundary: the U.S. Standard Atmosphere 1976 at altitude `alt` (with ISA \
         offset dT_isa) and flight Mach number `mach` give the total temperature \
         T_t = T*(1 + (gamma-1)/2*M^2) and total pressure p_t = p*(1 + (gamma-1)/2*M^2)^(gamma/(gamma-1)) \
         (t2t-media), with a ram recovery eta_ram applied to the dynamic part.\n\n\
         `geometric` = 1 reads alt as geometric height, 0 (default) as geopotential. Air \
         leaves at h = cp*T_t, far = 0; air entering (reverse flow) is absorbed.",
    )
    .port(gas_port("port", "air supply at (p_t, T_t)"))
    .port(PortDecl::new("alt", Domain::SignalIn, "altitude [m]"))
    .port(PortDecl::new("mach", Domain::SignalIn, "flight Mach number"))
    .param(ParamDecl::real("eta_ram", "1", 1.0, "ram pressure recovery of the dynamic part").range(Some(0.0), Some(1.0)))
    .param(ParamDecl::real("dT_isa", "K", 0.0, "ISA temperature offset"))
    .param(ParamDecl::integer("geometric", 0, "1: altitude is geometric, 0: geopotential").range(Some(0.0), Some(1.0)))
    .param(ParamDecl::real("gamma", "1", 1.4, "ratio of specific heats for the total state").range(Some(1.0), Some(5.0 / 3.0)))
    .param(r_param())
    .param(cp_param())
    .param(medium_param())
    .var("T_amb", "K", "static ambient temperature")
    .var("p_amb", "Pa", "static ambient pressure")
    .var("T_t", "K", "total temperature")
    .var("p_t", "Pa", "total pressure delivered")
    .equations(RAM_EQS),
    build: |this, b| {
        b.text("medium")?;
        let gamma = b.value("gamma")?;
        if gamma <= 1.0 {
            return Err(invalid("gamma", "must exceed 1"));
        }
        let geo = b.value("geometric")?;
        if geo != 0.0 && geo != 1.0 {
            return Err(invalid("geometric", "must be 0 or 1"));
        }
        let r = b.value("R")?;
        b.function("atm_T", atmosphere_function(AtmosQuantity::T, geo == 1.0));
        b.function("atm_p", atmosphere_function(AtmosQuantity::P, geo == 1.0));
        b.function("flight_Tt", flight_function(FlightQuantity::Tt, gamma, r));
        b.function("flight_pt", flight_function(FlightQuantity::Pt, gamma, r));
        b.var("T_amb", VarAttrs::new("K").start(288.15).nominal(250.0).doc("static ambient temperature"));
        b.var("p_amb", VarAttrs::new("Pa").start(101325.0).nominal(5e4).doc("static ambient pressure"));
        b.var("T_t", VarAttrs::new("K").start(288.15).nominal(250.0).doc("total temperature"));
        b.var("p_t", VarAttrs::new("Pa").start(101325.0).nominal(5e4).doc("total pressure delivered"));
        b.eqs(RAM_EQS)
    }
);

const SRC_EQS: &[&str] = &[
    "port.m_flow = -m_flow.u",
    "port.h_outflow = cp*T.u",
    "port.far_outflow = far",
];

component!(
    /// A gas source whose mass flow and temperature follow signals.
    GasMassFlowSource,
    decl: ComponentDecl::new(
        "GasMassFlowSource",
        "thermofluid",
        "Gas boundary pushing the mass flow of signal `m_flow` [kg/s] into the system at the \
         temperature of signal `T` [K] (h = cp*T).\n\n\
         The pressure is whatever the system imposes; a negative flow extracts gas.",
    )
    .port(gas_port("port", "gas port the flow leaves through"))
    .port(PortDecl::new("m_flow", Domain::SignalIn, "mass flow into the system [kg/s]"))
    .port(PortDecl::new("T", Domain::SignalIn, "temperature [K]"))
    .param(cp_param())
    .param(ParamDecl::real("far", "1", 0.0, "fuel-air ratio").range(Some(0.0), None))
    .param(medium_param())
    .equations(SRC_EQS),
    build: |this, b| {
        b.text("medium")?;
        b.eqs(SRC_EQS)
    }
);

const GAS_TEMPERATURE_SENSOR_EQS: &[&str] = &[
    "y.u = inStream(port.h_outflow)/cp",
    "port.m_flow = 0",
    "port.h_outflow = inStream(port.h_outflow)",
    "port.far_outflow = inStream(port.far_outflow)",
];

component!(
    /// Gas temperature at a port, as a signal.
    GasTemperatureSensor,
    decl: ComponentDecl::new(
        "GasTemperatureSensor",
        "thermofluid",
        "Ideal one-port gas temperature sensor: y = inStream(port.h_outflow)/cp. No flow.",
    )
    .port(gas_port("port", "sensed port (no flow)"))
    .port(PortDecl::new("y", Domain::SignalOut, "temperature [K]"))
    .param(cp_param())
    .param(medium_param())
    .equations(GAS_TEMPERATURE_SENSOR_EQS),
    build: |this, b| {
        b.text("medium")?;
        b.eqs(GAS_TEMPERATURE_SENSOR_EQS)
    }
);

const GAS_PRESSURE_SENSOR_EQS: &[&str] = &[
    "y.u = port.p",
    "port.m_flow = 0",
    "port.h_outflow = inStream(port.h_outflow)",
    "port.far_outflow = inStream(port.far_outflow)",
];

component!(
    /// Gas pressure at a port, as a signal.
    GasPressureSensor,
    decl: ComponentDecl::new(
        "GasPressureSensor",
        "thermofluid",
        "Ideal one-port gas pressure sensor: y = port.p. No flow.",
    )
    .port(gas_port("port", "sensed port (no flow)"))
    .port(PortDecl::new("y", Domain::SignalOut, "pressure [Pa]"))
    .param(medium_param())
    .equations(GAS_PRESSURE_SENSOR_EQS),
    build: |this, b| {
        b.text("medium")?;
        b.eqs(GAS_PRESSURE_SENSOR_EQS)
    }
);

const GMF_EQS: &[&str] = &[
    "y.u = a.m_flow",
    "a.m_flow + b.m_flow = 0",
    "a.p = b.p",
    "a.h_outflow = inStream(b.h_outflow)",
    "b.h_outflow = inStream(a.h_outflow)",
    "a.far_outflow = inStream(b.far_outflow)",
    "b.far_outflow = inStream(a.far_outflow)",
];

component!(
    /// Gas mass flow through a line, as a signal.
    GasMassFlowSensor,
    decl: ComponentDecl::new(
        "GasMassFlowSensor",
        "thermofluid",
        "Ideal in-line gas mass-flow sensor: y = a.m_flow (from a to b); no loss.",
    )
    .port(gas_port("a", "port a"))
    .port(gas_port("b", "port b"))
    .port(PortDecl::new("y", Domain::SignalOut, "mass flow a to b [kg/s]"))
    .param(medium_param())
    .equations(GMF_EQS),
    build: |this, b| {
        b.text("medium")?;
        b.eqs(GMF_EQS)
    }
);
