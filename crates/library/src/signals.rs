//! Signal blocks (real signals: output ports `y` of domain `signal_out`, inputs `u`, `u1`, `u2`
//! of domain `signal_in`; the variable of a signal port is `u`, so an output is `y.u`).

use std::sync::Arc;

use t2t_domain::{ComponentDecl, Domain, ParamDecl, PortDecl, VarAttrs};
use t2t_expr::{Extrapolation, Table1D};

use crate::util::{component, invalid};

fn out(d: ComponentDecl) -> ComponentDecl {
    d.port(PortDecl::new("y", Domain::SignalOut, "output"))
}

const CONST_EQS: &[&str] = &["y.u = k"];

component!(
    /// A constant signal.
    Constant,
    decl: out(ComponentDecl::new("Constant", "signals", "Constant output y = k."))
        .param(ParamDecl::required("k", "", "output value"))
        .equations(CONST_EQS),
    build: |this, b| { b.eqs(CONST_EQS) }
);

const STEP_EQS: &[&str] = &["y.u = offset + (if time >= start_time then height else 0)"];

component!(
    /// A step signal.
    Step,
    decl: out(ComponentDecl::new(
        "Step",
        "signals",
        "Step: y = offset before start_time, offset + height from start_time on.\n\n\
         The switch is a time event at start_time.",
    ))
    .param(ParamDecl::real("height", "", 1.0, "step height"))
    .param(ParamDecl::real("offset", "", 0.0, "output before the step"))
    .param(ParamDecl::real("start_time", "s", 0.0, "time of the step"))
    .equations(STEP_EQS),
    build: |this, b| { b.eqs(STEP_EQS) }
);

const RAMP_EQS: &[&str] = &["y.u = offset + (if time < start_time then 0 \
     elseif time < start_time + duration then height*(time - start_time)/duration \
     else height)"];

component!(
    /// A ramp signal.
    Ramp,
    decl: out(ComponentDecl::new(
        "Ramp",
        "signals",
        "Ramp: y rises linearly from offset to offset + height between start_time and \
         start_time + duration.\n\n\
         Continuous; the two corners are time events so the integrator restarts there.",
    ))
    .param(ParamDecl::real("height", "", 1.0, "total rise"))
    .param(ParamDecl::real("duration", "s", 1.0, "duration of the rise").positive())
    .param(ParamDecl::real("offset", "", 0.0, "output before the ramp"))
    .param(ParamDecl::real("start_time", "s", 0.0, "start of the ramp"))
    .equations(RAMP_EQS),
    build: |this, b| { b.eqs(RAMP_EQS) }
);

const TABLE_EQS: &[&str] = &["y.u = table(time)"];

component!(
    /// A signal interpolated linearly in a time table.
    TimeTable,
    decl: out(ComponentDecl::new(
        "TimeTable",
        "signals",
        "Piecewise-linear signal y(time) through the points (time[i], values[i]).\n\n\
         Linear interpolation; before the first and after the last point the end value is \
         held. Breakpoints must strictly increase. The kinks at the breakpoints are not events.",
    ))
    .param(ParamDecl::list("time", "s", None, "breakpoint times, strictly increasing"))
    .param(ParamDecl::list("values", "", None, "output at each breakpoint"))
    .equations(TABLE_EQS),
    build: |this, b| {
        let t = b.list("time")?.to_vec();
        let v = b.list("values")?.to_vec();
        if t.is_empty() {
            return Err(invalid("time", "needs at least one breakpoint"));
        }
        let table =
            Table1D::new(t, v, Extrapolation::Hold).map_err(|e| invalid("values", e.to_string()))?;
        b.function("table", Arc::new(table));
        b.eqs(TABLE_EQS)
    }
);

const GAIN_EQS: &[&str] = &["y.u = k*u.u"];

component!(
    /// A gain.
    Gain,
    decl: out(ComponentDecl::new("Gain", "signals", "Gain: y = k*u."))
        .port(PortDecl::new("u", Domain::SignalIn, "input"))
        .param(ParamDecl::real("k", "", 1.0, "gain"))
        .equations(GAIN_EQS),
    build: |this, b| { b.eqs(GAIN_EQS) }
);

const ADD_EQS: &[&str] = &["y.u = k1*u1.u + k2*u2.u"];

component!(
    /// A weighted sum of two signals.
    Add,
    decl: out(ComponentDecl::new("Add", "signals", "Weighted sum: y = k1*u1 + k2*u2."))
        .port(PortDecl::new("u1", Domain::SignalIn, "first input"))
        .port(PortDecl::new("u2", Domain::SignalIn, "second input"))
        .param(ParamDecl::real("k1", "", 1.0, "weight of u1"))
        .param(ParamDecl::real("k2", "", 1.0, "weight of u2"))
        .equations(ADD_EQS),
    build: |this, b| { b.eqs(ADD_EQS) }
);

const FB_EQS: &[&str] = &["y.u = u1.u - u2.u"];

component!(
    /// A feedback difference.
    Feedback,
    decl: out(ComponentDecl::new(
        "Feedback",
        "signals",
        "Feedback difference: y = u1 - u2 (u1 the reference, u2 the feedback).",
    ))
    .port(PortDecl::new("u1", Domain::SignalIn, "reference"))
    .port(PortDecl::new("u2", Domain::SignalIn, "feedback (subtracted)"))
    .equations(FB_EQS),
    build: |this, b| { b.eqs(FB_EQS) }
);

const LIM_EQS: &[&str] = &["y.u = min(max(u.u, u_min), u_max)"];

component!(
    /// A saturation.
    Limiter,
    decl: out(ComponentDecl::new(
        "Limiter",
        "signals",
        "Saturation: y = min(max(u, u_min), u_max).\n\n\
         Continuous (min/max, not events); the derivative is that of the active branch.",
    ))
    .port(PortDecl::new("u", Domain::SignalIn, "input"))
    .param(ParamDecl::required("u_max", "", "upper limit"))
    .param(ParamDecl::required("u_min", "", "lower limit (<= u_max)"))
    .equations(LIM_EQS),
    build: |this, b| {
        if b.value("u_min")? > b.value("u_max")? {
            return Err(invalid("u_min", "must not exceed u_max"));
        }
        b.eqs(LIM_EQS)
    }
);

const PI_EQS: &[&str] = &[
    "e = u_s.u - u_m.u",
    "v = k*(e + x/Ti)",
    "y.u = min(max(v, y_min), y_max)",
    "der(x) = e + (y.u - v)/(k*Ni)",
];

component!(
    /// A PI controller with output limits and back-calculation anti-windup.
    PI,
    decl: out(ComponentDecl::new(
        "PI",
        "signals",
        "PI controller, ideal (parallel-gain) form, with output limits and anti-windup.\n\n\
         Unsaturated output v = k*(e + x/Ti) with e = u_s - u_m and integrator state x \
         (start 0); output y = min(max(v, y_min), y_max). \
         Anti-windup is back-calculation (as Modelica's LimPID): \
         der(x) = e + (y - v)/(k*Ni), i.e. the integral of the error is corrected by the \
         saturation excess with tracking time constant Ni*Ti. While not saturated y = v and \
         this is plain integration. \
         Chosen over event-driven conditional integration because the switched form \
         chatters (sliding mode) whenever the proportional part drives v back and forth across \
         a limit; back-calculation is continuous, needs no events and bounds the wind-up to \
         v - y = k*e at steady saturation. \
         k may be negative (reverse acting) but not zero.",
    ))
    .port(PortDecl::new("u_s", Domain::SignalIn, "setpoint"))
    .port(PortDecl::new("u_m", Domain::SignalIn, "measurement"))
    .param(ParamDecl::real("k", "", 1.0, "proportional gain (non-zero)"))
    .param(ParamDecl::real("Ti", "s", 1.0, "integral time").positive())
    .param(ParamDecl::real("Ni", "", 0.9, "anti-windup tracking time / Ti").positive())
    .param(ParamDecl::real("y_max", "", 1e15, "upper output limit (default: no limit)"))
    .param(ParamDecl::real("y_min", "", -1e15, "lower output limit, < y_max (default: no limit)"))
    .var("e", "", "control error u_s - u_m")
    .var("v", "", "unsaturated output")
    .var("x", "", "integral of the (corrected) error, unit of e times s (state)")
    .equations(PI_EQS),
    build: |this, b| {
        if b.value("k")? == 0.0 {
            return Err(invalid("k", "must not be zero"));
        }
        if b.value("y_min")? >= b.value("y_max")? {
            return Err(invalid("y_min", "must be below y_max"));
        }
        b.var("e", VarAttrs::new("").doc("control error u_s - u_m"));
        b.var("v", VarAttrs::new("").doc("unsaturated output"));
        b.var("x", VarAttrs::new("").start(0.0).doc("integral of the error"));
        b.eqs(PI_EQS)
    }
);

const INT_EQS: &[&str] = &["der(x) = k*u.u", "y.u = x"];

component!(
    /// An integrator.
    Integrator,
    decl: out(ComponentDecl::new(
        "Integrator",
        "signals",
        "Integrator: dx/dt = k*u, y = x.\n\n\
         State: `x` (start 0; set `start`/`fixed` on `x` for another initial output).",
    ))
    .port(PortDecl::new("u", Domain::SignalIn, "input"))
    .param(ParamDecl::real("k", "1/s", 1.0, "integration gain"))
    .var("x", "", "integral (state)")
    .equations(INT_EQS),
    build: |this, b| {
        b.var("x", VarAttrs::new("").start(0.0).doc("integral"));
        b.eqs(INT_EQS)
    }
);

const FO_EQS: &[&str] = &["T*der(x) = k*u.u - x", "y.u = x"];

component!(
    /// A first-order lag.
    FirstOrder,
    decl: out(ComponentDecl::new(
        "FirstOrder",
        "signals",
        "First-order lag: T*dx/dt = k*u - x, y = x.\n\n\
         State: `x` (start 0). Use it for sensor or actuator dynamics.",
    ))
    .port(PortDecl::new("u", Domain::SignalIn, "input"))
    .param(ParamDecl::real("k", "", 1.0, "static gain"))
    .param(ParamDecl::required("T", "s", "time constant").positive())
    .var("x", "", "lagged output (state)")
    .equations(FO_EQS),
    build: |this, b| {
        b.var("x", VarAttrs::new("").start(0.0).doc("lagged output"));
        b.eqs(FO_EQS)
    }
);
