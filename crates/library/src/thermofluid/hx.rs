//! Counter-flow plate-fin heat exchangers: an N-node model with wall thermal mass (paper Eqs.
//! 18-25 with the Eq. 19 correction) for gas-gas, gas-liquid and liquid-liquid pairs, and an
//! effectiveness-NTU form for quick studies.

use t2t_domain::{
    BuildError, Builder, ComponentDecl, Domain, MediumSpec, ParamDecl, PortDecl, VarAttrs,
};
use t2t_media::heat::{correlation_function, Correlation};
use t2t_media::LiquidProp;

use super::{let_const, let_text, liquid_medium, liquid_prop, smooth_upwind};
use crate::util::{component, invalid};

/// Which kind of fluid a stream is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Side {
    /// Calorically perfect gas, h = cp*T, transport properties from t2t-media.
    Gas,
    /// Liquid, h = h(T) of the medium.
    Liquid,
}

fn port(name: &str, side: Side, stream: &str, doc: &str) -> PortDecl {
    let domain = match side {
        Side::Gas => Domain::Gas,
        Side::Liquid => Domain::Liquid,
    };
    PortDecl {
        name: name.into(),
        domain,
        medium: MediumSpec::Param(format!("medium_{stream}")),
        doc: doc.into(),
    }
}

fn side_params(mut d: ComponentDecl, side: Side, s: &str, t0: f64) -> ComponentDecl {
    d = d.param(ParamDecl::text(
        &format!("medium_{s}"),
        match side {
            Side::Gas => "Air",
            Side::Liquid => "PAO",
        },
        &format!(
            "{s} medium ({}; transport properties from t2t-media)",
            match side {
                Side::Gas => "gas: h = cp*T with the cp param",
                Side::Liquid => "liquid",
            }
        ),
    ));
    if side == Side::Gas {
        d = d
            .param(
                ParamDecl::real(
                    &format!("cp_{s}"),
                    "J/(kg.K)",
                    1004.5,
                    &format!("{s} gas specific heat"),
                )
                .positive(),
            )
            .param(
                ParamDecl::real(
                    &format!("R_{s}"),
                    "J/(kg.K)",
                    287.05,
                    &format!("{s} gas constant"),
                )
                .positive(),
            )
            .param(
                ParamDecl::real(
                    &format!("p_nom_{s}"),
                    "Pa",
                    101325.0,
                    &format!("{s} pressure for the stored gas mass"),
                )
                .positive(),
            );
    }
    d.param(
        ParamDecl::real(
            &format!("Dh_{s}"),
            "m",
            2e-3,
            &format!("{s} channel hydraulic diameter"),
        )
        .positive(),
    )
    .param(
        ParamDecl::real(
            &format!("Nu_lam_{s}"),
            "1",
            3.66,
            &format!("{s} laminar Nusselt number"),
        )
        .positive(),
    )
    .param(
        ParamDecl::real(
            &format!("hA_{s}"),
            "W/K",
            0.0,
            &format!("{s} total conductance override (0: from the correlation)"),
        )
        .range(Some(0.0), None),
    )
    .param(
        ParamDecl::real(
            &format!("T_start_{s}"),
            "K",
            t0,
            &format!("{s} initial temperature"),
        )
        .positive(),
    )
}

const NODE_DOCS: &[(&str, &str, &str)] = &[
    ("T_h", "K", "hot fluid temperature of node i"),
    ("U_h", "J", "hot fluid energy of node i (state)"),
    (
        "Q_h",
        "W",
        "heat from the hot fluid into the wall at node i",
    ),
    ("T_w", "K", "wall temperature of node i (state)"),
    (
        "Q_c",
        "W",
        "heat from the wall into the cold fluid at node i",
    ),
    ("T_c", "K", "cold fluid temperature of node i"),
    ("U_c", "J", "cold fluid energy of node i (state)"),
];

const TOTAL_DOCS: &[(&str, &str, &str)] = &[
    ("Q_hot", "W", "total heat from the hot stream into the wall"),
    (
        "Q_cold",
        "W",
        "total heat from the wall into the cold stream",
    ),
    ("U_hot", "J", "energy stored in the hot fluid"),
    ("U_cold", "J", "energy stored in the cold fluid"),
    ("U_wall", "J", "energy stored in the wall (sum of C_w*T_w)"),
    ("E_hot", "J", "heat from the hot stream since t = 0 (state)"),
    (
        "E_cold",
        "J",
        "heat into the cold stream since t = 0 (state)",
    ),
    (
        "m_core",
        "kg",
        "core (wall) mass rho_wall*metal_fraction*L*W*H",
    ),
    ("V_core", "m3", "core volume L*W*H"),
];

pub(crate) fn hx_decl(name: &str, hot: Side, cold: Side) -> ComponentDecl {
    let mut d = ComponentDecl::new(
        name,
        "thermofluid",
        "Counter-flow plate-fin heat exchanger discretized into N nodes, each a hot fluid \
         node, an aluminium wall node and a cold fluid node (paper Eqs. 18-21 with the Eq. 19 \
         correction: the hot-stream balance uses dT_hot).\n\n\
         Hot flows hot_a -> node 1 -> ... -> node N -> hot_b; cold flows cold_a -> node N -> ... \
         -> node 1 -> cold_b (counter-flow). Per node: M_h*dh_h/dt = m_h*(h_h,i-1 - h_h,i) - \
         Q_h,i; C_w*dT_w,i/dt = Q_h,i - Q_c,i; M_c*dh_c/dt = m_c*(h_c,i+1 - h_c,i) + Q_c,i; \
         Q_h,i = hA_h,i*(T_h,i - T_w,i), Q_c,i = hA_c,i*(T_w,i - T_c,i) (Eq. 21), written with \
         energy states U = M*h(T) and first-order upwinding through actualStream (both flow \
         directions). Geometry: core L (flow length) x W x H; metal_fraction of it is wall \
         (m_core = rho_wall*metal_fraction*V_core, C_w = m_core*c_wall/N); the void is shared \
         hot_share : (1 - hot_share) between the streams; each stream has flow area V_s/L and \
         heat-transfer area 4*V_s/Dh_s. Convection per node and stream: Re = |m|*Dh/(A*mu(T)), \
         Nu from t2t-media's all-regime blend (Nu_lam below Re 2300, Gnielinski-Petukhov above \
         3000, C1 smoothstep between), h = Nu*k/Dh (Eq. 25); a non-zero hA_hot / hA_cold \
         overrides the correlation with a fixed total conductance (split evenly). Stored fluid \
         masses are fixed (liquid rho(T_start), gas p_nom/(R*T_start)). Pressure drop per \
         stream: Darcy with fRe = 64 laminar / Colebrook smooth, at the mean node temperature. \
         m_core and V_core are output variables for the aircraft mass budget. Gas streams use \
         h = cp*T (cp param) and pass the fuel-air ratio through. Variable names continue \
         T_h_4, ... for N > 3.",
    )
    .port(port(
        "hot_a",
        hot,
        "hot",
        "hot inlet (m_flow > 0 into hot_a)",
    ))
    .port(port("hot_b", hot, "hot", "hot outlet"))
    .port(port(
        "cold_a",
        cold,
        "cold",
        "cold inlet (m_flow > 0 into cold_a)",
    ))
    .port(port("cold_b", cold, "cold", "cold outlet"))
    .param(ParamDecl::integer("N", 3, "number of nodes").range(Some(1.0), Some(200.0)))
    .param(ParamDecl::real("L", "m", 0.3, "core length along the flow").positive())
    .param(ParamDecl::real("W", "m", 0.2, "core width").positive())
    .param(ParamDecl::real("H", "m", 0.1, "core stack height").positive())
    .param(
        ParamDecl::real(
            "metal_fraction",
            "1",
            0.3,
            "wall metal share of the core volume",
        )
        .range(Some(1e-6), Some(0.99)),
    )
    .param(
        ParamDecl::real("hot_share", "1", 0.5, "hot-stream share of the void volume")
            .range(Some(1e-6), Some(1.0 - 1e-6)),
    )
    .param(ParamDecl::real("rho_wall", "kg/m3", 2700.0, "wall density (aluminium)").positive())
    .param(
        ParamDecl::real(
            "c_wall",
            "J/(kg.K)",
            900.0,
            "wall specific heat (aluminium)",
        )
        .positive(),
    )
    .param(ParamDecl::real("T_start_wall", "K", 300.0, "initial wall temperature").positive());
    d = side_params(d, hot, "hot", 350.0);
    d = side_params(d, cold, "cold", 300.0);
    for i in 1..=3 {
        for (n, u, doc) in NODE_DOCS {
            d = d.var(
                &format!("{n}_{i}"),
                u,
                &doc.replace("node i", &format!("node {i}")),
            );
        }
    }
    for (n, u, doc) in TOTAL_DOCS {
        d = d.var(n, u, doc);
    }
    d.equations(&[
        "U_h_i = M_h*h_hot(T_h_i);  U_c_i = M_c*h_cold(T_c_i)",
        "der(U_h_i) = F_h,i-1 - F_h,i - Q_h_i,  F_h,i = max(m_h,0)*h_hot(T_h_i) + min(m_h,0)*h_hot(T_h_i+1) (ports at the ends)",
        "C_w*der(T_w_i) = Q_h_i - Q_c_i",
        "der(U_c_i) = G_i - G_i-1 + Q_c_i,  G_i = max(m_c,0)*h_cold(T_c_i+1) + min(m_c,0)*h_cold(T_c_i)",
        "Q_h_i = hA_h_i*(T_h_i - T_w_i);  Q_c_i = hA_c_i*(T_w_i - T_c_i)",
        "hA_s_i = nusselt(Re_s_i, Pr_s_i, Nu_lam_s)*k_s(T_s_i)/Dh_s*A_ht_s/N  (or hA_s/N)",
        "hot_a.m_flow + hot_b.m_flow = 0;  cold_a.m_flow + cold_b.m_flow = 0",
        "hot_a.p - hot_b.p = fric(Re_e, 0, 64)*Re_e*mu*L*m_h/(2*rho*A_flow_hot*Dh_hot^2)  (same for cold)",
        "hot_a.h_outflow = h_hot(T_h_1);  hot_b.h_outflow = h_hot(T_h_N);  cold_a.h_outflow = h_cold(T_c_N);  cold_b.h_outflow = h_cold(T_c_1)",
        "Q_hot = sum(Q_h_i);  Q_cold = sum(Q_c_i);  der(E_hot) = Q_hot;  der(E_cold) = Q_cold",
        "U_hot = sum(U_h_i);  U_cold = sum(U_c_i);  U_wall = sum(C_w*T_w_i);  m_core = ...;  V_core = L*W*H",
    ])
}

/// Expressions of one stream's properties as text of a temperature `T`.
struct Props {
    side: Side,
    s: &'static str,
    gas_far: bool,
}

impl Props {
    fn h(&self, t: &str) -> String {
        match self.side {
            Side::Gas => format!("cp_{}*{t}", self.s),
            Side::Liquid => format!("{}_h_of({t})", self.s),
        }
    }
    fn cp(&self, t: &str) -> String {
        match self.side {
            Side::Gas => format!("cp_{}", self.s),
            Side::Liquid => format!("{}_cp_of({t})", self.s),
        }
    }
    fn mu(&self, t: &str) -> String {
        match (self.side, self.gas_far) {
            (Side::Gas, false) => format!("{}_mu({t})", self.s),
            (Side::Gas, true) => format!("{}_mu({t}, 0)", self.s),
            (Side::Liquid, _) => format!("{}_mu_of({t})", self.s),
        }
    }
    fn k(&self, t: &str) -> String {
        match (self.side, self.gas_far) {
            (Side::Gas, false) => format!("{}_k({t})", self.s),
            (Side::Gas, true) => format!("{}_k({t}, 0)", self.s),
            (Side::Liquid, _) => format!("{}_k_of({t})", self.s),
        }
    }
    fn rho(&self, t: &str) -> String {
        match self.side {
            Side::Gas => format!("max({s}_a.p + {s}_b.p, 2)/(2*R_{s}*{t})", s = self.s),
            Side::Liquid => format!("{}_rho_of({t})", self.s),
        }
    }
}

/// Registers the property functions of one stream; returns (props, stored density, h at T0,
/// cp at T0).
fn stream_setup(
    b: &mut Builder<'_>,
    side: Side,
    s: &'static str,
) -> Result<(Props, f64, f64, f64), BuildError> {
    let t0 = b.value(&format!("T_start_{s}"))?;
    let param = format!("medium_{s}");
    match side {
        Side::Liquid => {
            let l = liquid_medium(b, &param, &format!("{s}_"))?;
            let rho = liquid_prop(&l, LiquidProp::Rho, t0, &format!("T_start_{s}"))?;
            let h = liquid_prop(&l, LiquidProp::H, t0, &format!("T_start_{s}"))?;
            let cp = liquid_prop(&l, LiquidProp::Cp, t0, &format!("T_start_{s}"))?;
            Ok((
                Props {
                    side,
                    s,
                    gas_far: false,
                },
                rho,
                h,
                cp,
            ))
        }
        Side::Gas => {
            let name = b.text(&param)?.to_string();
            let m = t2t_media::medium(&name).map_err(|e| invalid(&param, e.to_string()))?;
            let gas = m.as_gas().ok_or_else(|| {
                invalid(
                    &param,
                    format!("`{name}` is a liquid; this stream needs a gas"),
                )
            })?;
            let far = gas.has_far();
            for (f, p) in [("mu", "mu"), ("k", "k")] {
                let (func, _) = m.function(p).map_err(|e| invalid(&param, e.to_string()))?;
                b.function(&format!("{s}_{f}"), func);
            }
            let cp = b.value(&format!("cp_{s}"))?;
            let r = b.value(&format!("R_{s}"))?;
            if cp <= r {
                return Err(invalid(&format!("cp_{s}"), "must exceed R"));
            }
            let rho = b.value(&format!("p_nom_{s}"))? / (r * t0);
            Ok((
                Props {
                    side,
                    s,
                    gas_far: far,
                },
                rho,
                cp * t0,
                cp,
            ))
        }
    }
}

pub(crate) fn hx_build(b: &mut Builder<'_>, hot: Side, cold: Side) -> Result<(), BuildError> {
    let n = b.integer("N")?;
    if !(1..=200).contains(&n) {
        return Err(invalid("N", "must be in 1..=200"));
    }
    let n = n as usize;
    b.function("nusselt", correlation_function(Correlation::NusseltBlend));
    b.function("fric", correlation_function(Correlation::FrictionBlend));
    let (ph, rho_h, h0_h, cp0_h) = stream_setup(b, hot, "hot")?;
    let (pc, rho_c, h0_c, cp0_c) = stream_setup(b, cold, "cold")?;
    // Geometry.
    let (l, w, hgt) = (b.value("L")?, b.value("W")?, b.value("H")?);
    let mf = b.value("metal_fraction")?;
    let share = b.value("hot_share")?;
    let v_core = l * w * hgt;
    let m_core = b.value("rho_wall")? * mf * v_core;
    let c_w = m_core * b.value("c_wall")? / n as f64;
    let v_void = (1.0 - mf) * v_core;
    let v = [share * v_void, (1.0 - share) * v_void];
    let dh = [b.value("Dh_hot")?, b.value("Dh_cold")?];
    let a_flow = [v[0] / l, v[1] / l];
    let a_ht = [4.0 * v[0] / dh[0], 4.0 * v[1] / dh[1]];
    let m_node = [rho_h * v[0] / n as f64, rho_c * v[1] / n as f64];
    for (name, val) in [
        ("M_h", m_node[0]),
        ("M_c", m_node[1]),
        ("C_w", c_w),
        ("A_flow_hot", a_flow[0]),
        ("A_flow_cold", a_flow[1]),
        ("A_ht_hot", a_ht[0]),
        ("A_ht_cold", a_ht[1]),
    ] {
        if !(val > 0.0 && val.is_finite()) {
            return Err(invalid(
                "L",
                format!("derived {name} = {val} is not positive"),
            ));
        }
        let_const(b, name, val);
    }
    let t0h = b.value("T_start_hot")?;
    let t0c = b.value("T_start_cold")?;
    let t0w = b.value("T_start_wall")?;
    // Variables.
    for i in 1..=n {
        b.var(
            &format!("T_h_{i}"),
            VarAttrs::new("K")
                .start(t0h)
                .nominal(t0h)
                .doc("hot fluid temperature"),
        );
        b.var(
            &format!("U_h_{i}"),
            VarAttrs::new("J")
                .fixed_start(m_node[0] * h0_h)
                .nominal((m_node[0] * cp0_h * 10.0).max(1e-3))
                .doc("hot fluid energy"),
        );
        b.var(
            &format!("Q_h_{i}"),
            VarAttrs::new("W")
                .start(0.0)
                .nominal(1e3)
                .doc("heat from the hot fluid into the wall"),
        );
        b.var(
            &format!("T_w_{i}"),
            VarAttrs::new("K")
                .fixed_start(t0w)
                .nominal(t0w)
                .doc("wall temperature"),
        );
        b.var(
            &format!("Q_c_{i}"),
            VarAttrs::new("W")
                .start(0.0)
                .nominal(1e3)
                .doc("heat from the wall into the cold fluid"),
        );
        b.var(
            &format!("T_c_{i}"),
            VarAttrs::new("K")
                .start(t0c)
                .nominal(t0c)
                .doc("cold fluid temperature"),
        );
        b.var(
            &format!("U_c_{i}"),
            VarAttrs::new("J")
                .fixed_start(m_node[1] * h0_c)
                .nominal((m_node[1] * cp0_c * 10.0).max(1e-3))
                .doc("cold fluid energy"),
        );
    }
    for (name, unit, doc) in TOTAL_DOCS {
        let attrs = VarAttrs::new(unit).doc(doc);
        let attrs = if name.starts_with("E_") {
            attrs.fixed_start(0.0).nominal(1e3)
        } else {
            attrs.start(0.0).nominal(1e3)
        };
        b.var(name, attrs);
    }
    let_text(b, "m_h", "hot_a.m_flow")?;
    let_text(b, "m_c", "cold_a.m_flow")?;
    let mut eqs: Vec<String> = Vec::new();
    for (p, mvar, nodes, ports, tvar, sidx) in [
        (&ph, "m_h", "h", ("hot_a", "hot_b"), "T_h", 0usize),
        (&pc, "m_c", "c", ("cold_a", "cold_b"), "T_c", 1usize),
    ] {
        let s = p.s;
        let hh = |i: usize| p.h(&format!("{tvar}_{i}"));
        // Node storage.
        for i in 1..=n {
            eqs.push(format!("U_{nodes}_{i} = M_{nodes}*{}", hh(i)));
        }
        // Conductances.
        let override_ha = b.value(&format!("hA_{s}"))?;
        for i in 1..=n {
            let t = format!("{tvar}_{i}");
            let ha = if override_ha > 0.0 {
                format!("hA_{s}/{n}")
            } else {
                format!(
                    "nusselt(max(abs({mvar})*Dh_{s}/(A_flow_{s}*{mu}), 0.001), {mu}*{cp}/{k}, Nu_lam_{s})*{k}/Dh_{s}*A_ht_{s}/{n}",
                    mu = p.mu(&t),
                    cp = p.cp(&t),
                    k = p.k(&t)
                )
            };
            if sidx == 0 {
                eqs.push(format!("Q_h_{i} = ({ha})*(T_h_{i} - T_w_{i})"));
            } else {
                eqs.push(format!("Q_c_{i} = ({ha})*(T_w_{i} - T_c_{i})"));
            }
        }
        // Pressure drop at the mean node temperature.
        let tm = format!(
            "(({}))/{n}",
            (1..=n)
                .map(|i| format!("{tvar}_{i}"))
                .collect::<Vec<_>>()
                .join(" + ")
        );
        let re_e = format!("max(abs({mvar})*Dh_{s}/(A_flow_{s}*{}), 1)", p.mu(&tm));
        eqs.push(format!(
            "{a}.p - {bb}.p = fric({re_e}, 0, 64)*{re_e}*{mu}*L*{mvar}/(2*{rho}*A_flow_{s}*Dh_{s}^2)",
            a = ports.0,
            bb = ports.1,
            mu = p.mu(&tm),
            rho = p.rho(&tm)
        ));
        eqs.push(format!("{}.m_flow + {}.m_flow = 0", ports.0, ports.1));
        if p.side == Side::Gas {
            eqs.push(format!(
                "{}.far_outflow = inStream({}.far_outflow)",
                ports.0, ports.1
            ));
            eqs.push(format!(
                "{}.far_outflow = inStream({}.far_outflow)",
                ports.1, ports.0
            ));
        }
    }
    // Hot advection: hot_a -> 1 -> ... -> N -> hot_b.
    let fh = |i: usize| -> String {
        if i == 0 {
            format!(
                "(max(m_h, 0)*inStream(hot_a.h_outflow) + min(m_h, 0)*{})",
                ph.h("T_h_1")
            )
        } else if i == n {
            format!(
                "(max(m_h, 0)*{} + min(m_h, 0)*inStream(hot_b.h_outflow))",
                ph.h(&format!("T_h_{n}"))
            )
        } else {
            format!(
                "(max(m_h, 0)*{} + min(m_h, 0)*{})",
                ph.h(&format!("T_h_{i}")),
                ph.h(&format!("T_h_{}", i + 1))
            )
        }
    };
    // Cold advection: cold_a -> N -> ... -> 1 -> cold_b; g(i) is the flux into node i from
    // node i+1 (g(n) from cold_a), g(0) the flux out of node 1 into cold_b.
    let gc = |i: usize| -> String {
        if i == n {
            format!(
                "(max(m_c, 0)*inStream(cold_a.h_outflow) + min(m_c, 0)*{})",
                pc.h(&format!("T_c_{n}"))
            )
        } else if i == 0 {
            format!(
                "(max(m_c, 0)*{} + min(m_c, 0)*inStream(cold_b.h_outflow))",
                pc.h("T_c_1")
            )
        } else {
            format!(
                "(max(m_c, 0)*{} + min(m_c, 0)*{})",
                pc.h(&format!("T_c_{}", i + 1)),
                pc.h(&format!("T_c_{i}"))
            )
        }
    };
    for i in 1..=n {
        eqs.push(format!(
            "der(U_h_{i}) = {} - {} - Q_h_{i}",
            fh(i - 1),
            fh(i)
        ));
        eqs.push(format!("C_w*der(T_w_{i}) = Q_h_{i} - Q_c_{i}"));
        eqs.push(format!(
            "der(U_c_{i}) = {} - {} + Q_c_{i}",
            gc(i),
            gc(i - 1)
        ));
    }
    eqs.push(format!("hot_a.h_outflow = {}", ph.h("T_h_1")));
    eqs.push(format!("hot_b.h_outflow = {}", ph.h(&format!("T_h_{n}"))));
    eqs.push(format!("cold_a.h_outflow = {}", pc.h(&format!("T_c_{n}"))));
    eqs.push(format!("cold_b.h_outflow = {}", pc.h("T_c_1")));
    let sum = |f: &dyn Fn(usize) -> String| (1..=n).map(f).collect::<Vec<_>>().join(" + ");
    eqs.push(format!("Q_hot = {}", sum(&|i| format!("Q_h_{i}"))));
    eqs.push(format!("Q_cold = {}", sum(&|i| format!("Q_c_{i}"))));
    eqs.push(format!("U_hot = {}", sum(&|i| format!("U_h_{i}"))));
    eqs.push(format!("U_cold = {}", sum(&|i| format!("U_c_{i}"))));
    eqs.push(format!("U_wall = C_w*({})", sum(&|i| format!("T_w_{i}"))));
    eqs.push("der(E_hot) = Q_hot".into());
    eqs.push("der(E_cold) = Q_cold".into());
    eqs.push(format!("m_core = {m_core:e}"));
    eqs.push(format!("V_core = {v_core:e}"));
    for e in &eqs {
        b.eq_text(&smooth_upwind(e))?;
    }
    Ok(())
}

component!(
    /// Counter-flow N-node heat exchanger, gas hot stream and gas cold stream.
    HeatExchangerGasGas,
    decl: hx_decl("HeatExchangerGasGas", Side::Gas, Side::Gas),
    build: |this, b| { hx_build(b, Side::Gas, Side::Gas) }
);

component!(
    /// Counter-flow N-node heat exchanger, gas hot stream and liquid cold stream.
    HeatExchangerGasLiquid,
    decl: hx_decl("HeatExchangerGasLiquid", Side::Gas, Side::Liquid),
    build: |this, b| { hx_build(b, Side::Gas, Side::Liquid) }
);

component!(
    /// Counter-flow N-node heat exchanger, liquid hot stream and liquid cold stream.
    HeatExchangerLiquidLiquid,
    decl: hx_decl("HeatExchangerLiquidLiquid", Side::Liquid, Side::Liquid),
    build: |this, b| { hx_build(b, Side::Liquid, Side::Liquid) }
);

const NTU_LETS: &[(&str, &str)] = &[
    ("C_h", "max(hot_a.m_flow, m_small)*hot_cp_of(T_hin)"),
    ("C_c", "max(cold_a.m_flow, m_small)*cold_cp_of(T_cin)"),
    ("C_min", "min(C_h, C_c)"),
    ("C_r", "C_min/max(C_h, C_c)"),
    ("NTU", "UA/C_min"),
    (
        "eff",
        "noEvent(if C_r < 0.999999 then (1 - exp(-NTU*(1 - C_r)))/(1 - C_r*exp(-NTU*(1 - C_r))) else NTU/(1 + NTU))",
    ),
];

const NTU_EQS: &[&str] = &[
    "hot_h_of(T_hin) = inStream(hot_a.h_outflow)",
    "cold_h_of(T_cin) = inStream(cold_a.h_outflow)",
    "Q = eff*C_min*(T_hin - T_cin)",
    "hot_a.m_flow + hot_b.m_flow = 0",
    "cold_a.m_flow + cold_b.m_flow = 0",
    "hot_a.p = hot_b.p",
    "cold_a.p = cold_b.p",
    "hot_b.h_outflow = inStream(hot_a.h_outflow) - Q/max(hot_a.m_flow, m_small)",
    "cold_b.h_outflow = inStream(cold_a.h_outflow) + Q/max(cold_a.m_flow, m_small)",
    "hot_a.h_outflow = inStream(hot_b.h_outflow)",
    "cold_a.h_outflow = inStream(cold_b.h_outflow)",
];

fn ntu_decl() -> ComponentDecl {
    let mut d = ComponentDecl::new(
        "HeatExchangerNTU",
        "thermofluid",
        "Liquid-liquid counter-flow heat exchanger in effectiveness-NTU form, for quick \
         studies: Q = eff*C_min*(T_hot,in - T_cold,in) with eff = (1 - exp(-NTU(1-Cr)))/(1 - \
         Cr*exp(-NTU(1-Cr))) (NTU/(1+NTU) at Cr = 1), NTU = UA/C_min.\n\n\
         No storage, no pressure loss. Forward flow only (hot_a -> hot_b, cold_a -> cold_b); \
         capacity rates use the inlet cp and flows floored at m_small, so zero flow gives \
         no heat. Reverse flow passes enthalpy through unchanged.",
    )
    .port(port("hot_a", Side::Liquid, "hot", "hot inlet"))
    .port(port("hot_b", Side::Liquid, "hot", "hot outlet"))
    .port(port("cold_a", Side::Liquid, "cold", "cold inlet"))
    .port(port("cold_b", Side::Liquid, "cold", "cold outlet"))
    .param(ParamDecl::required("UA", "W/K", "overall conductance").positive())
    .param(ParamDecl::real("m_small", "kg/s", 1e-6, "flow floor of the capacity rates").positive())
    .param(ParamDecl::text("medium_hot", "PAO", "hot liquid medium"))
    .param(ParamDecl::text("medium_cold", "JP8", "cold liquid medium"))
    .var("T_hin", "K", "hot inlet temperature")
    .var("T_cin", "K", "cold inlet temperature")
    .var("Q", "W", "heat from hot to cold");
    let mut eqs: Vec<String> = NTU_LETS
        .iter()
        .map(|(n, e)| format!("{n} := {e}"))
        .collect();
    eqs.extend(NTU_EQS.iter().map(|s| s.to_string()));
    d.equations = eqs;
    d
}

component!(
    /// Effectiveness-NTU counter-flow liquid-liquid heat exchanger.
    HeatExchangerNTU,
    decl: ntu_decl(),
    build: |this, b| {
        liquid_medium(b, "medium_hot", "hot_")?;
        liquid_medium(b, "medium_cold", "cold_")?;
        b.var("T_hin", VarAttrs::new("K").start(320.0).nominal(300.0).doc("hot inlet temperature"));
        b.var("T_cin", VarAttrs::new("K").start(290.0).nominal(300.0).doc("cold inlet temperature"));
        b.var("Q", VarAttrs::new("W").start(0.0).nominal(1e3).doc("heat from hot to cold"));
        for (n, t) in NTU_LETS {
            let_text(b, n, t)?;
        }
        b.eqs(NTU_EQS)
    }
);
