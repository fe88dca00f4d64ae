//! Analog electrical components (pins: across `v` [V], flow `i` [A] positive into the
//! component).

use t2t_domain::{ComponentDecl, Domain, ParamDecl, PortDecl, VarAttrs};

use crate::util::component;

fn two_pin(d: ComponentDecl) -> ComponentDecl {
    d.port(PortDecl::new(
        "p",
        Domain::Electrical,
        "positive pin (current into p is positive)",
    ))
    .port(PortDecl::new("n", Domain::Electrical, "negative pin"))
}

const R_EQS: &[&str] = &["v = p.v - n.v", "i = p.i", "p.i + n.i = 0", "v = R*i"];

component!(
    /// An ideal linear resistor.
    Resistor,
    decl: two_pin(ComponentDecl::new(
        "Resistor",
        "electrical",
        "Ideal linear resistor (Ohm's law).\n\n\
         Assumptions: constant resistance, no temperature dependence, no inductance.",
    ))
    .param(ParamDecl::required("R", "Ohm", "resistance").positive())
    .var("v", "V", "voltage drop p.v - n.v")
    .var("i", "A", "current from p to n through the resistor")
    .equations(R_EQS),
    build: |this, b| {
        b.var("v", VarAttrs::new("V").doc("voltage drop p.v - n.v"));
        b.var("i", VarAttrs::new("A").doc("current from p to n"));
        b.eqs(R_EQS)
    }
);

const C_EQS: &[&str] = &["v = p.v - n.v", "i = p.i", "p.i + n.i = 0", "C*der(v) = i"];

component!(
    /// An ideal linear capacitor.
    Capacitor,
    decl: two_pin(ComponentDecl::new(
        "Capacitor",
        "electrical",
        "Ideal linear capacitor.\n\n\
         Assumptions: constant capacitance, no leakage. State: the voltage `v` (start 0).",
    ))
    .param(ParamDecl::required("C", "F", "capacitance").positive())
    .var("v", "V", "voltage p.v - n.v (state)")
    .var("i", "A", "current from p to n")
    .equations(C_EQS),
    build: |this, b| {
        b.var("v", VarAttrs::new("V").start(0.0).doc("voltage p.v - n.v"));
        b.var("i", VarAttrs::new("A").doc("current from p to n"));
        b.eqs(C_EQS)
    }
);

const L_EQS: &[&str] = &["v = p.v - n.v", "i = p.i", "p.i + n.i = 0", "L*der(i) = v"];

component!(
    /// An ideal linear inductor.
    Inductor,
    decl: two_pin(ComponentDecl::new(
        "Inductor",
        "electrical",
        "Ideal linear inductor.\n\n\
         Assumptions: constant inductance, no winding resistance, no saturation. State: the \
         current `i` (start 0).",
    ))
    .param(ParamDecl::required("L", "H", "inductance").positive())
    .var("v", "V", "voltage p.v - n.v")
    .var("i", "A", "current from p to n (state)")
    .equations(L_EQS),
    build: |this, b| {
        b.var("v", VarAttrs::new("V").doc("voltage p.v - n.v"));
        b.var("i", VarAttrs::new("A").start(0.0).doc("current from p to n"));
        b.eqs(L_EQS)
    }
);

const CV_EQS: &[&str] = &["p.v - n.v = V", "p.i + n.i = 0"];

component!(
    /// An ideal constant voltage source.
    ConstantVoltage,
    decl: two_pin(ComponentDecl::new(
        "ConstantVoltage",
        "electrical",
        "Ideal constant voltage source: p.v - n.v = V.\n\n\
         Assumptions: zero internal resistance; supplies any current.",
    ))
    .param(ParamDecl::required("V", "V", "source voltage p.v - n.v"))
    .equations(CV_EQS),
    build: |this, b| { b.eqs(CV_EQS) }
);

const SV_EQS: &[&str] = &["p.v - n.v = u.u", "p.i + n.i = 0"];

component!(
    /// An ideal voltage source driven by a signal.
    SignalVoltage,
    decl: two_pin(ComponentDecl::new(
        "SignalVoltage",
        "electrical",
        "Ideal voltage source whose voltage p.v - n.v is the input signal.\n\n\
         Assumptions: zero internal resistance; supplies any current.",
    ))
    .port(PortDecl::new("u", Domain::SignalIn, "voltage p.v - n.v [V]"))
    .equations(SV_EQS),
    build: |this, b| { b.eqs(SV_EQS) }
);

const CI_EQS: &[&str] = &["p.i = I", "p.i + n.i = 0"];

component!(
    /// An ideal constant current source.
    ConstantCurrent,
    decl: two_pin(ComponentDecl::new(
        "ConstantCurrent",
        "electrical",
        "Ideal constant current source: current I flows from p through the source to n.\n\n\
         Assumptions: infinite internal resistance; supplies any voltage. As in Modelica, a \
         positive I leaves the source at n into the external circuit.",
    ))
    .param(ParamDecl::required("I", "A", "current from p to n through the source"))
    .equations(CI_EQS),
    build: |this, b| { b.eqs(CI_EQS) }
);

const G_EQS: &[&str] = &["p.v = 0"];

component!(
    /// The electrical reference potential.
    Ground,
    decl: ComponentDecl::new(
        "Ground",
        "electrical",
        "Ground: the reference potential v = 0.\n\n\
         Every electrical circuit needs at least one ground.",
    )
    .port(PortDecl::new("p", Domain::Electrical, "ground pin"))
    .equations(G_EQS),
    build: |this, b| { b.eqs(G_EQS) }
);

const VS_EQS: &[&str] = &["p.i = 0", "n.i = 0", "y.u = p.v - n.v"];

component!(
    /// An ideal voltmeter.
    VoltageSensor,
    decl: two_pin(ComponentDecl::new(
        "VoltageSensor",
        "electrical",
        "Ideal voltage sensor: the output is p.v - n.v.\n\n\
         Assumptions: infinite input resistance (draws no current).",
    ))
    .port(PortDecl::new("y", Domain::SignalOut, "voltage p.v - n.v [V]"))
    .equations(VS_EQS),
    build: |this, b| { b.eqs(VS_EQS) }
);

const CS_EQS: &[&str] = &["p.v = n.v", "p.i + n.i = 0", "y.u = p.i"];

component!(
    /// An ideal ammeter.
    CurrentSensor,
    decl: two_pin(ComponentDecl::new(
        "CurrentSensor",
        "electrical",
        "Ideal current sensor in series: the output is the current from p to n.\n\n\
         Assumptions: zero resistance (p.v = n.v).",
    ))
    .port(PortDecl::new("y", Domain::SignalOut, "current from p to n [A]"))
    .equations(CS_EQS),
    build: |this, b| { b.eqs(CS_EQS) }
);
