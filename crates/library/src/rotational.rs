//! One-dimensional rotational mechanics (shaft flanges: across `w` [rad/s], flow `tau` [N.m]
//! positive into the component).

use t2t_domain::{ComponentDecl, Domain, ParamDecl, PortDecl, VarAttrs};

use crate::util::component;

fn two_flange(d: ComponentDecl) -> ComponentDecl {
    d.port(PortDecl::new("a", Domain::Shaft, "flange a"))
        .port(PortDecl::new("b", Domain::Shaft, "flange b"))
}

const J_EQS: &[&str] = &["a.w = w", "b.w = w", "J*der(w) = a.tau + b.tau"];

component!(
    /// A rigid rotating inertia.
    Inertia,
    decl: two_flange(ComponentDecl::new(
        "Inertia",
        "rotational",
        "Rigid rotational inertia with two rigidly joined flanges.\n\n\
         Assumptions: constant moment of inertia; no friction (add a Damper). State: the speed \
         `w` (start 0).",
    ))
    .param(ParamDecl::required("J", "kg.m2", "moment of inertia").positive())
    .var("w", "rad/s", "angular speed (state)")
    .equations(J_EQS),
    build: |this, b| {
        b.var("w", VarAttrs::new("rad/s").start(0.0).doc("angular speed"));
        b.eqs(J_EQS)
    }
);

const SPRING_EQS: &[&str] = &[
    "der(phi_rel) = a.w - b.w",
    "a.tau = c*(phi_rel - phi_rel0)",
    "a.tau + b.tau = 0",
];

component!(
    /// A linear torsional spring.
    Spring,
    decl: two_flange(ComponentDecl::new(
        "Spring",
        "rotational",
        "Linear torsional spring between two flanges.\n\n\
         Assumptions: massless, linear stiffness. State: the relative angle \
         `phi_rel = phi_a - phi_b` (start 0); the torque into flange a is \
         c*(phi_rel - phi_rel0).",
    ))
    .param(ParamDecl::required("c", "N.m/rad", "torsional stiffness").positive())
    .param(ParamDecl::real("phi_rel0", "rad", 0.0, "unstretched relative angle"))
    .var("phi_rel", "rad", "relative angle phi_a - phi_b (state)")
    .equations(SPRING_EQS),
    build: |this, b| {
        b.var(
            "phi_rel",
            VarAttrs::new("rad").start(0.0).doc("relative angle phi_a - phi_b"),
        );
        b.eqs(SPRING_EQS)
    }
);

const DAMPER_EQS: &[&str] = &["a.tau = d*(a.w - b.w)", "a.tau + b.tau = 0"];

component!(
    /// A linear rotational damper.
    Damper,
    decl: two_flange(ComponentDecl::new(
        "Damper",
        "rotational",
        "Linear viscous damper between two flanges.\n\n\
         Assumptions: massless; torque proportional to the relative speed. Connect b to a \
         Fixed for bearing friction.",
    ))
    .param(ParamDecl::required("d", "N.m.s/rad", "damping coefficient").range(Some(0.0), None))
    .equations(DAMPER_EQS),
    build: |this, b| { b.eqs(DAMPER_EQS) }
);

const TS_EQS: &[&str] = &["flange.tau = -u.u"];

component!(
    /// A torque set by a signal.
    TorqueSource,
    decl: ComponentDecl::new(
        "TorqueSource",
        "rotational",
        "Ideal torque source: applies the input torque to the connected flange.\n\n\
         Assumptions: the reaction torque goes to ground (no support flange).",
    )
    .port(PortDecl::new("flange", Domain::Shaft, "flange the torque is applied to"))
    .port(PortDecl::new("u", Domain::SignalIn, "torque applied to the flange [N.m]"))
    .equations(TS_EQS),
    build: |this, b| { b.eqs(TS_EQS) }
);

const CT_EQS: &[&str] = &["flange.tau = -tau"];

component!(
    /// A constant torque.
    ConstantTorque,
    decl: ComponentDecl::new(
        "ConstantTorque",
        "rotational",
        "Constant torque applied to the connected flange.\n\n\
         Assumptions: the reaction torque goes to ground (no support flange).",
    )
    .port(PortDecl::new("flange", Domain::Shaft, "flange the torque is applied to"))
    .param(ParamDecl::required("tau", "N.m", "torque applied to the flange"))
    .equations(CT_EQS),
    build: |this, b| { b.eqs(CT_EQS) }
);

const SS_EQS: &[&str] = &["flange.w = u.u"];

component!(
    /// A speed set by a signal.
    SpeedSource,
    decl: ComponentDecl::new(
        "SpeedSource",
        "rotational",
        "Ideal speed source: the flange speed is the input signal.\n\n\
         Assumptions: supplies any torque. Driving an Inertia makes a higher-index problem \
         (the inertia's speed is prescribed, so its torque needs der(u)); the compiler's index \
         reduction handles it, which needs the input to be differentiable.",
    )
    .port(PortDecl::new("flange", Domain::Shaft, "flange driven at speed u"))
    .port(PortDecl::new("u", Domain::SignalIn, "speed [rad/s]"))
    .equations(SS_EQS),
    build: |this, b| { b.eqs(SS_EQS) }
);

const FIXED_EQS: &[&str] = &["flange.w = 0"];

component!(
    /// A flange fixed to ground.
    Fixed,
    decl: ComponentDecl::new(
        "Fixed",
        "rotational",
        "Flange fixed to the housing: w = 0.\n\n\
         Takes any reaction torque.",
    )
    .port(PortDecl::new("flange", Domain::Shaft, "fixed flange"))
    .equations(FIXED_EQS),
    build: |this, b| { b.eqs(FIXED_EQS) }
);

const SPS_EQS: &[&str] = &["flange.tau = 0", "y.u = flange.w"];

component!(
    /// An ideal speed sensor.
    SpeedSensor,
    decl: ComponentDecl::new(
        "SpeedSensor",
        "rotational",
        "Ideal speed sensor: the output is the flange speed.\n\n\
         Assumptions: takes no torque.",
    )
    .port(PortDecl::new("flange", Domain::Shaft, "measured flange"))
    .port(PortDecl::new("y", Domain::SignalOut, "angular speed [rad/s]"))
    .equations(SPS_EQS),
    build: |this, b| { b.eqs(SPS_EQS) }
);

const TQS_EQS: &[&str] = &["a.w = b.w", "a.tau + b.tau = 0", "y.u = a.tau"];

component!(
    /// An ideal torque sensor.
    TorqueSensor,
    decl: ComponentDecl::new(
        "TorqueSensor",
        "rotational",
        "Ideal torque sensor in series: the output is the torque transmitted from a to b.\n\n\
         Assumptions: rigid (a.w = b.w), massless.",
    )
    .port(PortDecl::new("a", Domain::Shaft, "flange a"))
    .port(PortDecl::new("b", Domain::Shaft, "flange b"))
    .port(PortDecl::new("y", Domain::SignalOut, "torque into flange a [N.m]"))
    .equations(TQS_EQS),
    build: |this, b| { b.eqs(TQS_EQS) }
);
