//! # t2t-library: the standard component library
//!
//! **Owns:** built-in components for every domain, implemented through [`t2t_domain::Component`].
//!
//! **Never:** reaches into the compiler or solver; a component only declares itself.
//!
//! ## Balance rule
//!
//! Every component is *locally balanced* in the sense of Modelica's balanced-model rule: the
//! number of equations it adds equals
//!
//! ```text
//! #local variables
//!   + #flow variables of its ports          (m_flow, Q_flow, tau, i)
//!   + #stream variables of its fluid ports  (h_outflow, far_outflow)
//!   + #output signal ports                  (y.u of each `signal_out` port)
//! ```
//!
//! Across variables (p, T, w, v) and input signals are determined by the connections: a
//! connection set of k physical ports gives k-1 across equalities plus one flow balance, and an
//! input is equal to the output driving it. The tests check this rule for every registered
//! component.
//!
//! ## Sign conventions
//!
//! Flow variables are positive *into* the component through the port (see `t2t_domain`).
//! Sources therefore write e.g. `port.Q_flow = -u.u`: a positive input heats whatever is
//! connected.

mod electrical;
mod fluid;
mod rotational;
mod signals;
mod thermal;
mod thermofluid;
mod util;

use std::sync::Arc;

use t2t_domain::{Component, Registry};

pub use electrical::{
    Capacitor, ConstantCurrent, ConstantVoltage, CurrentSensor, Ground, Inductor, Resistor,
    SignalVoltage, VoltageSensor,
};
pub use fluid::{GasBoundaryMassFlowT, GasBoundaryPT, GasOrifice, GasPlenum};
pub use rotational::{
    ConstantTorque, Damper, Fixed, Inertia, SpeedSensor, SpeedSource, Spring, TorqueSensor,
    TorqueSource,
};
pub use signals::{
    Add, Constant, Feedback, FirstOrder, Gain, Integrator, Limiter, Ramp, Step, TimeTable, PI,
};
pub use thermal::{
    FixedHeatFlow, FixedTemperature, HeatFlowSensor, PrescribedHeatFlow, PrescribedTemperature,
    TemperatureSensor, ThermalConductor, ThermalMass,
};
pub use thermofluid::gas::{
    GasCheckValve, GasDuct, GasJunction, GasMassFlowSensor, GasMassFlowSource, GasPressureSensor,
    GasTemperatureSensor, GasValve, RamAirInlet,
};
pub use thermofluid::hx::{
    HeatExchangerGasGas, HeatExchangerGasLiquid, HeatExchangerLiquidLiquid, HeatExchangerNTU,
};
pub use thermofluid::liquid::{
    BearingNode, ColdPlate, LiquidBoundaryMassFlowT, LiquidBoundaryPT, LiquidBypassValve,
    LiquidJunction, LiquidMassFlowSensor, LiquidPipe, LiquidPressureSensor, LiquidPressureSource,
    LiquidPump, LiquidPumpShaft, LiquidTank, LiquidTemperatureSensor, LiquidValve, LiquidVolume,
};

/// Every standard component type, in documentation order (by category).
pub fn standard_components() -> Vec<Arc<dyn Component>> {
    vec![
        // electrical
        Arc::new(Resistor::new()),
        Arc::new(Capacitor::new()),
        Arc::new(Inductor::new()),
        Arc::new(ConstantVoltage::new()),
        Arc::new(SignalVoltage::new()),
        Arc::new(ConstantCurrent::new()),
        Arc::new(Ground::new()),
        Arc::new(VoltageSensor::new()),
        Arc::new(CurrentSensor::new()),
        // thermal
        Arc::new(ThermalMass::new()),
        Arc::new(ThermalConductor::new()),
        Arc::new(PrescribedHeatFlow::new()),
        Arc::new(PrescribedTemperature::new()),
        Arc::new(FixedTemperature::new()),
        Arc::new(FixedHeatFlow::new()),
        Arc::new(TemperatureSensor::new()),
        Arc::new(HeatFlowSensor::new()),
        // rotational
        Arc::new(Inertia::new()),
        Arc::new(Spring::new()),
        Arc::new(Damper::new()),
        Arc::new(TorqueSource::new()),
        Arc::new(ConstantTorque::new()),
        Arc::new(SpeedSource::new()),
        Arc::new(Fixed::new()),
        Arc::new(SpeedSensor::new()),
        Arc::new(TorqueSensor::new()),
        // signals
        Arc::new(Constant::new()),
        Arc::new(Step::new()),
        Arc::new(Ramp::new()),
        Arc::new(TimeTable::new()),
        Arc::new(Gain::new()),
        Arc::new(Add::new()),
        Arc::new(Feedback::new()),
        Arc::new(Limiter::new()),
        Arc::new(PI::new()),
        Arc::new(Integrator::new()),
        Arc::new(FirstOrder::new()),
        // fluid
        Arc::new(GasBoundaryPT::new()),
        Arc::new(GasBoundaryMassFlowT::new()),
        Arc::new(GasPlenum::new()),
        Arc::new(GasOrifice::new()),
        // thermofluid: gas side
        Arc::new(GasValve::new()),
        Arc::new(GasCheckValve::new()),
        Arc::new(GasDuct::new()),
        Arc::new(GasJunction::new()),
        Arc::new(RamAirInlet::new()),
        Arc::new(GasMassFlowSource::new()),
        Arc::new(GasTemperatureSensor::new()),
        Arc::new(GasPressureSensor::new()),
        Arc::new(GasMassFlowSensor::new()),
        // thermofluid: liquid side
        Arc::new(LiquidBoundaryPT::new()),
        Arc::new(LiquidPressureSource::new()),
        Arc::new(LiquidBoundaryMassFlowT::new()),
        Arc::new(LiquidVolume::new()),
        Arc::new(LiquidTank::new()),
        Arc::new(LiquidPipe::new()),
        Arc::new(LiquidValve::new()),
        Arc::new(LiquidBypassValve::new()),
        Arc::new(LiquidJunction::new()),
        Arc::new(LiquidPump::new()),
        Arc::new(LiquidPumpShaft::new()),
        Arc::new(ColdPlate::new()),
        Arc::new(BearingNode::new()),
        Arc::new(LiquidTemperatureSensor::new()),
        Arc::new(LiquidPressureSensor::new()),
        Arc::new(LiquidMassFlowSensor::new()),
        // thermofluid: heat exchangers
        Arc::new(HeatExchangerGasGas::new()),
        Arc::new(HeatExchangerGasLiquid::new()),
        Arc::new(HeatExchangerLiquidLiquid::new()),
        Arc::new(HeatExchangerNTU::new()),
    ]
}

/// The registry of every standard component type, by name.
pub fn standard_registry() -> Registry {
    let mut r = Registry::new();
    for c in standard_components() {
        r.register(c);
    }
    r
}

/// Markdown documentation of every standard component (the content of `docs/components.md`),
/// grouped by category.
pub fn components_markdown() -> String {
    let comps = standard_components();
    let mut s = String::from(
        "# Standard components\n\n\
         Generated from the component declarations by `t2t_library::components_markdown()`; do \
         not edit by hand (re-generate with `T2T_BLESS=1 cargo test -p t2t-library`).\n\n\
         Sign convention: flow variables (m_flow, Q_flow, tau, i) are positive *into* the \
         component through the port. Every component is locally balanced: #equations = \
         #local variables + #port flow variables + #port stream variables + #output signals.\n",
    );
    let mut category = String::new();
    for c in &comps {
        let d = c.decl();
        if d.category != category {
            category = d.category.clone();
            s.push_str(&format!("\n## {category}\n"));
        }
        s.push('\n');
        s.push_str(&d.markdown());
    }
    s
}
