//! Physical domains and their port variables.
//!
//! Sign convention (as in Modelica): a *flow* variable is positive when the quantity flows **into
//! the component** through the port. A connection makes *across* variables equal and makes the
//! *flow* variables of the connected ports sum to zero. *Stream* variables (specific enthalpy,
//! fuel-air ratio) are the values a component would give the fluid leaving it through the port;
//! the value entering is `inStream(...)`, the flow-weighted mix of what the other ports of the
//! connection set give.

use std::fmt;

/// How a port variable behaves in a connection.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VarKind {
    /// Equal across a connection (potential: pressure, temperature, voltage, speed).
    Across,
    /// Sums to zero in a connection, positive into the component (mass flow, heat flow, current,
    /// torque).
    Flow,
    /// Carried with a flow (specific enthalpy, composition): see the module documentation.
    Stream,
    /// A signal value: an output drives every input connected to it.
    Signal,
}

/// Declaration of one variable of a port.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PortVar {
    /// Name, e.g. `p` or `m_flow`.
    pub name: &'static str,
    /// Behaviour in connections.
    pub kind: VarKind,
    /// SI unit.
    pub unit: &'static str,
    /// Default nominal magnitude (scales Newton iterations and error tests).
    pub nominal: f64,
    /// One-line meaning.
    pub doc: &'static str,
}

/// The physical domain of a port.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Domain {
    /// Compressible gas: pressure, mass flow, specific enthalpy and fuel-air ratio.
    Gas,
    /// Liquid: pressure, mass flow, specific enthalpy.
    Liquid,
    /// Heat: temperature and heat flow.
    Heat,
    /// Rotational shaft: angular speed and torque.
    Shaft,
    /// Electrical pin: voltage and current.
    Electrical,
    /// Real signal into the component.
    SignalIn,
    /// Real signal out of the component.
    SignalOut,
}

const GAS: &[PortVar] = &[
    PortVar {
        name: "p",
        kind: VarKind::Across,
        unit: "Pa",
        nominal: 1e5,
        doc: "pressure",
    },
    PortVar {
        name: "m_flow",
        kind: VarKind::Flow,
        unit: "kg/s",
        nominal: 1.0,
        doc: "mass flow into the component",
    },
    PortVar {
        name: "h_outflow",
        kind: VarKind::Stream,
        unit: "J/kg",
        nominal: 1e5,
        doc: "specific enthalpy of gas leaving the component",
    },
    PortVar {
        name: "far_outflow",
        kind: VarKind::Stream,
        unit: "1",
        nominal: 0.01,
        doc: "fuel-air ratio of gas leaving the component",
    },
];
const LIQUID: &[PortVar] = &[
    PortVar {
        name: "p",
        kind: VarKind::Across,
        unit: "Pa",
        nominal: 1e5,
        doc: "pressure",
    },
    PortVar {
        name: "m_flow",
        kind: VarKind::Flow,
        unit: "kg/s",
        nominal: 1.0,
        doc: "mass flow into the component",
    },
    PortVar {
        name: "h_outflow",
        kind: VarKind::Stream,
        unit: "J/kg",
        nominal: 1e5,
        doc: "specific enthalpy of liquid leaving the component",
    },
];
const HEAT: &[PortVar] = &[
    PortVar {
        name: "T",
        kind: VarKind::Across,
        unit: "K",
        nominal: 300.0,
        doc: "temperature",
    },
    PortVar {
        name: "Q_flow",
        kind: VarKind::Flow,
        unit: "W",
        nominal: 1e3,
        doc: "heat flow into the component",
    },
];
const SHAFT: &[PortVar] = &[
    PortVar {
        name: "w",
        kind: VarKind::Across,
        unit: "rad/s",
        nominal: 100.0,
        doc: "angular speed",
    },
    PortVar {
        name: "tau",
        kind: VarKind::Flow,
        unit: "N.m",
        nominal: 10.0,
        doc: "torque into the component",
    },
];
const ELECTRICAL: &[PortVar] = &[
    PortVar {
        name: "v",
        kind: VarKind::Across,
        unit: "V",
        nominal: 1.0,
        doc: "electric potential",
    },
    PortVar {
        name: "i",
        kind: VarKind::Flow,
        unit: "A",
        nominal: 1.0,
        doc: "current into the component",
    },
];
const SIGNAL: &[PortVar] = &[PortVar {
    name: "u",
    kind: VarKind::Signal,
    unit: "",
    nominal: 1.0,
    doc: "signal value",
}];

impl Domain {
    /// The variables of a port of this domain.
    pub fn variables(self) -> &'static [PortVar] {
        match self {
            Domain::Gas => GAS,
            Domain::Liquid => LIQUID,
            Domain::Heat => HEAT,
            Domain::Shaft => SHAFT,
            Domain::Electrical => ELECTRICAL,
            Domain::SignalIn | Domain::SignalOut => SIGNAL,
        }
    }

    /// Whether ports of this domain carry a medium.
    pub fn is_fluid(self) -> bool {
        matches!(self, Domain::Gas | Domain::Liquid)
    }

    /// Whether this is a signal domain.
    pub fn is_signal(self) -> bool {
        matches!(self, Domain::SignalIn | Domain::SignalOut)
    }

    /// Whether a port of domain `self` may be connected to one of `other`.
    pub fn connects_to(self, other: Domain) -> bool {
        self == other || (self.is_signal() && other.is_signal())
    }

    /// The name used in RON files.
    pub fn keyword(self) -> &'static str {
        match self {
            Domain::Gas => "gas",
            Domain::Liquid => "liquid",
            Domain::Heat => "heat",
            Domain::Shaft => "shaft",
            Domain::Electrical => "electrical",
            Domain::SignalIn => "signal_in",
            Domain::SignalOut => "signal_out",
        }
    }

    /// Every domain, in a stable order.
    pub const ALL: [Domain; 7] = [
        Domain::Gas,
        Domain::Liquid,
        Domain::Heat,
        Domain::Shaft,
        Domain::Electrical,
        Domain::SignalIn,
        Domain::SignalOut,
    ];

    /// Parses a RON domain keyword.
    pub fn from_keyword(s: &str) -> Option<Domain> {
        Domain::ALL.into_iter().find(|d| d.keyword() == s)
    }
}

impl fmt::Display for Domain {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.keyword())
    }
}

/// Where a fluid port's medium comes from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum MediumSpec {
    /// Not a fluid port.
    None,
    /// A fixed medium name.
    Fixed(String),
    /// The value of the named text parameter of the component (e.g. `medium`).
    Param(String),
}

/// Declaration of a port of a component type.
#[derive(Clone, Debug, PartialEq)]
pub struct PortDecl {
    /// Port name, e.g. `inlet`.
    pub name: String,
    /// Domain.
    pub domain: Domain,
    /// Medium of a fluid port.
    pub medium: MediumSpec,
    /// One-line meaning.
    pub doc: String,
}

impl PortDecl {
    /// A port of a non-fluid domain.
    pub fn new(name: &str, domain: Domain, doc: &str) -> Self {
        Self {
            name: name.into(),
            domain,
            medium: MediumSpec::None,
            doc: doc.into(),
        }
    }

    /// A fluid port whose medium is the component's text parameter `param`.
    pub fn fluid(name: &str, domain: Domain, param: &str, doc: &str) -> Self {
        Self {
            name: name.into(),
            domain,
            medium: MediumSpec::Param(param.into()),
            doc: doc.into(),
        }
    }
}
