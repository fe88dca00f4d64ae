//! Lumped thermal components (heat ports: across `T` [K], flow `Q_flow` [W] positive into the
//! component).

use t2t_domain::{ComponentDecl, Domain, ParamDecl, PortDecl, VarAttrs};

use crate::util::component;

const MASS_EQS: &[&str] = &["port.T = T", "C*der(T) = port.Q_flow"];

component!(
    /// A lumped heat capacity at uniform temperature.
    ThermalMass,
    decl: ComponentDecl::new(
        "ThermalMass",
        "thermal",
        "Lumped heat capacity at one uniform temperature.\n\n\
         Assumptions: constant heat capacity `C`; no internal temperature gradients (Biot \
         number << 1). State: `T` (start 293.15 K).",
    )
    .port(PortDecl::new("port", Domain::Heat, "heat port; Q_flow > 0 heats the mass"))
    .param(ParamDecl::required("C", "J/K", "heat capacity (mass * specific heat)").positive())
    .var("T", "K", "temperature of the mass (state)")
    .equations(MASS_EQS),
    build: |this, b| {
        b.var(
            "T",
            VarAttrs::new("K")
                .start(293.15)
                .nominal(300.0)
                .range(Some(0.0), None)
                .doc("temperature of the mass"),
        );
        b.eqs(MASS_EQS)
    }
);

const COND_EQS: &[&str] = &["a.Q_flow = G*(a.T - b.T)", "a.Q_flow + b.Q_flow = 0"];

component!(
    /// A linear thermal conductance between two heat ports.
    ThermalConductor,
    decl: ComponentDecl::new(
        "ThermalConductor",
        "thermal",
        "Linear heat conduction between two heat ports.\n\n\
         Assumptions: constant conductance `G` (= k*A/L for a slab); no heat storage.",
    )
    .port(PortDecl::new("a", Domain::Heat, "side a; heat flows from a to b when a.T > b.T"))
    .port(PortDecl::new("b", Domain::Heat, "side b"))
    .param(ParamDecl::required("G", "W/K", "thermal conductance").positive())
    .equations(COND_EQS),
    build: |this, b| { b.eqs(COND_EQS) }
);

const PHF_EQS: &[&str] = &["port.Q_flow = -u.u"];

component!(
    /// A heat flow set by a signal.
    PrescribedHeatFlow,
    decl: ComponentDecl::new(
        "PrescribedHeatFlow",
        "thermal",
        "Ideal heat source whose heat flow into the connected port is the input signal.\n\n\
         Assumptions: the heat flow is independent of the port temperature; u > 0 heats \
         whatever is connected to `port`.",
    )
    .port(PortDecl::new("port", Domain::Heat, "heat port the heat flow leaves through"))
    .port(PortDecl::new("u", Domain::SignalIn, "heat flow delivered to the port [W]"))
    .equations(PHF_EQS),
    build: |this, b| { b.eqs(PHF_EQS) }
);

const PT_EQS: &[&str] = &["port.T = u.u"];

component!(
    /// A temperature set by a signal.
    PrescribedTemperature,
    decl: ComponentDecl::new(
        "PrescribedTemperature",
        "thermal",
        "Ideal temperature source whose temperature is the input signal.\n\n\
         Assumptions: infinite heat capacity; supplies or absorbs any heat flow.",
    )
    .port(PortDecl::new("port", Domain::Heat, "heat port held at the temperature u"))
    .port(PortDecl::new("u", Domain::SignalIn, "temperature [K]"))
    .equations(PT_EQS),
    build: |this, b| { b.eqs(PT_EQS) }
);

const FT_EQS: &[&str] = &["port.T = T"];

component!(
    /// A fixed temperature boundary.
    FixedTemperature,
    decl: ComponentDecl::new(
        "FixedTemperature",
        "thermal",
        "Fixed-temperature boundary (ambient, heat sink).\n\n\
         Assumptions: infinite heat capacity; supplies or absorbs any heat flow.",
    )
    .port(PortDecl::new("port", Domain::Heat, "heat port held at T"))
    .param(ParamDecl::real("T", "K", 293.15, "temperature").range(Some(0.0), None))
    .equations(FT_EQS),
    build: |this, b| { b.eqs(FT_EQS) }
);

const FQ_EQS: &[&str] = &["port.Q_flow = -Q_flow"];

component!(
    /// A fixed heat flow source.
    FixedHeatFlow,
    decl: ComponentDecl::new(
        "FixedHeatFlow",
        "thermal",
        "Constant heat flow delivered to the connected port.\n\n\
         Assumptions: independent of the port temperature; Q_flow > 0 heats whatever is \
         connected.",
    )
    .port(PortDecl::new("port", Domain::Heat, "heat port the heat flow leaves through"))
    .param(ParamDecl::real("Q_flow", "W", 0.0, "heat flow delivered to the port"))
    .equations(FQ_EQS),
    build: |this, b| { b.eqs(FQ_EQS) }
);

const SENSOR_EQS: &[&str] = &["port.Q_flow = 0", "y.u = port.T"];

component!(
    /// An ideal temperature sensor.
    TemperatureSensor,
    decl: ComponentDecl::new(
        "TemperatureSensor",
        "thermal",
        "Ideal temperature sensor: the output is the port temperature.\n\n\
         Assumptions: draws no heat; no lag (add one in the signal path if needed).",
    )
    .port(PortDecl::new("port", Domain::Heat, "measured heat port"))
    .port(PortDecl::new("y", Domain::SignalOut, "temperature [K]"))
    .equations(SENSOR_EQS),
    build: |this, b| { b.eqs(SENSOR_EQS) }
);

const HFS_EQS: &[&str] = &["a.T = b.T", "a.Q_flow + b.Q_flow = 0", "y.u = a.Q_flow"];

component!(
    /// An ideal heat flow sensor.
    HeatFlowSensor,
    decl: ComponentDecl::new(
        "HeatFlowSensor",
        "thermal",
        "Ideal heat flow sensor in series: the output is the heat flow from a to b.\n\n\
         Assumptions: no thermal resistance (a.T = b.T).",
    )
    .port(PortDecl::new("a", Domain::Heat, "side the heat flow enters"))
    .port(PortDecl::new("b", Domain::Heat, "side the heat flow leaves"))
    .port(PortDecl::new("y", Domain::SignalOut, "heat flow from a to b [W]"))
    .equations(HFS_EQS),
    build: |this, b| { b.eqs(HFS_EQS) }
);
