//! Validation against independent numbers. Every test names its source.

use std::process::Command;

use t2t_media::atmos::{atmosphere_geometric, atmosphere_geopotential};
use t2t_media::flow::{critical_pressure_ratio, orifice_mdot, OrificeGas};
use t2t_media::heat::{
    gnielinski, gnielinski_petukhov, petukhov_f, shah_london_nu_h1, NU_TUBE_H, NU_TUBE_T,
};
use t2t_media::turbo::{compressor_t_out_const_gamma, turbine_t_out_const_gamma};
use t2t_media::{medium, Gas, LiquidProp};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

// ---------------------------------------------------------------------------------------------
// U.S. Standard Atmosphere 1976.

/// Source: USSA-76 (NOAA-S/T 76-1562) layer formulas; values as tabulated by av8n.com
/// (https://www.av8n.com/physics/altimetry.htm): 11 000 m′: 216.65 K, 22632.06 Pa, 0.36392 kg/m³;
/// 20 000 m′: 5474.89 Pa, 0.088035 kg/m³.
#[test]
fn ussa76_geopotential_11_and_20_km() {
    let s = atmosphere_geopotential(11_000.0, 0.0).unwrap();
    assert!(rel(s.t, 216.65) < 1e-4, "T = {}", s.t);
    assert!(rel(s.p, 22632.06) < 1e-4, "p = {}", s.p);
    assert!(rel(s.rho, 0.36392) < 1e-4, "rho = {}", s.rho);
    let s = atmosphere_geopotential(20_000.0, 0.0).unwrap();
    assert!(rel(s.t, 216.65) < 1e-4, "T = {}", s.t);
    assert!(rel(s.p, 5474.89) < 1e-4, "p = {}", s.p);
    assert!(rel(s.rho, 0.088035) < 1e-4, "rho = {}", s.rho);
    // Sea level: USSA-76 Table I, 1.2250 kg/m³ and 340.294 m/s.
    let s = atmosphere_geopotential(0.0, 0.0).unwrap();
    assert!(
        rel(s.rho, 1.2250) < 1e-4 && rel(s.a, 340.294) < 1e-5,
        "{s:?}"
    );
}

/// Source: ambiance 1.3 (ICAO Doc 7488, geometric altitude input), 11 000 m geometric:
/// 216.774 K, 22699.937 Pa, 0.36480 kg/m³; 5000 m: 255.676 K, 54048.262 Pa.
#[test]
fn ussa76_geometric_11_km() {
    let s = atmosphere_geometric(11_000.0, 0.0).unwrap();
    assert!(rel(s.t, 216.774) < 1e-4, "T = {}", s.t);
    assert!(rel(s.p, 22699.94) < 1e-4, "p = {}", s.p);
    assert!(rel(s.rho, 0.36480) < 1e-4, "rho = {}", s.rho);
    let s = atmosphere_geometric(5_000.0, 0.0).unwrap();
    assert!(
        rel(s.t, 255.676) < 1e-5 && rel(s.p, 54048.262) < 1e-5,
        "{s:?}"
    );
}

/// Source: ambiance (geometric) and the USSA-76 layer formulas (geopotential) at 40 kft =
/// 12 192 m: 18823.0 Pa vs 18753.9 Pa, a 0.37 % difference; 35 kft: 23908.9 / 23842.3 Pa
/// (pyCycle's geopotential US1976 table gives 3.45803 psia = 23842 Pa).
#[test]
fn ussa76_geometric_vs_geopotential_40kft() {
    let z = 40_000.0 * 0.3048;
    let pg = atmosphere_geometric(z, 0.0).unwrap().p;
    let ph = atmosphere_geopotential(z, 0.0).unwrap().p;
    assert!(rel(pg, 18823.0) < 1e-4, "{pg}");
    assert!(rel(ph, 18753.9) < 1e-4, "{ph}");
    assert!((pg / ph - 1.0 - 0.0037).abs() < 2e-4, "{}", pg / ph - 1.0);
    let z = 35_000.0 * 0.3048;
    assert!(rel(atmosphere_geometric(z, 0.0).unwrap().p, 23908.9) < 1e-4);
    assert!(rel(atmosphere_geopotential(z, 0.0).unwrap().p, 23842.3) < 1e-4);
}

/// Source: USSA-76 Table I at 86 km geometric: p = 3.7338e-1 Pa, ρ = 6.958e-6 kg/m³.
#[test]
fn ussa76_top_86_km() {
    let s = atmosphere_geometric(86_000.0, 0.0).unwrap();
    assert!(rel(s.p, 0.37338) < 1e-3, "p = {}", s.p);
    assert!(rel(s.rho, 6.958e-6) < 1e-3, "rho = {}", s.rho);
    assert!(atmosphere_geometric(86_001.0, 0.0).is_err());
}

/// Hot day: ISA + 15 K at sea level keeps p = 101325 Pa and gives ρ = p/(R·303.15 K).
#[test]
fn hot_day_offset() {
    let s = atmosphere_geopotential(0.0, 15.0).unwrap();
    assert_eq!(s.p, 101_325.0);
    assert!(rel(s.t, 303.15) < 1e-12);
    assert!(rel(s.rho, 101_325.0 / (287.0531 * 303.15)) < 1e-5);
}

// ---------------------------------------------------------------------------------------------
// Compressible flow.

/// Source: physics reference [RUN] and fluids.compressible.P_critical_flow(500e3, 1.4) =
/// 264140.89 Pa; textbook pr* = (2/(γ+1))^(γ/(γ−1)) = 0.5282818 at γ = 1.4.
#[test]
fn critical_pressure_ratio_gamma_1_4() {
    let pr = critical_pressure_ratio(1.4);
    assert!((pr - 0.5282818).abs() < 5e-8, "{pr}");
    assert!(rel(500e3 * pr, 264_140.89) < 1e-7);
}

/// Source: textbook orifice law (NASA Glenn mass-flow page; Saad, *Compressible Fluid Flow*),
/// worked example p0 = 500 kPa, T0 = 400 K, A = 1 cm², Cd = 1, γ = 1.4, R = 287.05:
/// 0.101037 kg/s choked, 0.099884 at 300 kPa, 0.082730 at 400 kPa, 0.062355 at 450 kPa,
/// 0.029194 at 490 kPa.
#[test]
fn orifice_worked_example() {
    let gas = OrificeGas {
        gamma: 1.4,
        r: 287.05,
        dp_reg_rel: 0.005,
    };
    let m = |pb: f64| orifice_mdot(500e3, pb, 400.0, 400.0, 1e-4, 1.0, &gas);
    // The brief's two reference points, 1e-5 relative.
    assert!(rel(m(100e3), 0.101037) < 1e-5, "{}", m(100e3));
    assert!(rel(m(400e3), 0.082730) < 1e-5, "{}", m(400e3));
    // The other tabulated points, to half a unit of their last printed digit (5e-7 kg/s).
    for (pb, expect) in [
        (264.141e3, 0.101037),
        (300e3, 0.099884),
        (450e3, 0.062355),
        (490e3, 0.029194),
    ] {
        assert!(
            (m(pb) - expect).abs() <= 5e-7,
            "pb = {pb}: {} vs {expect}",
            m(pb)
        );
    }
    // Reverse flow is the mirror image, using the other side's temperature.
    let r = orifice_mdot(400e3, 500e3, 300.0, 400.0, 1e-4, 1.0, &gas);
    assert!(rel(-r, 0.082730) < 1e-5, "{r}");
    // Cd scales linearly; zero Δp gives zero flow.
    assert!(
        rel(
            orifice_mdot(500e3, 400e3, 400.0, 400.0, 1e-4, 0.6, &gas),
            0.6 * 0.082730
        ) < 1e-5
    );
    assert_eq!(
        orifice_mdot(500e3, 500e3, 400.0, 350.0, 1e-4, 1.0, &gas),
        0.0
    );
}

// ---------------------------------------------------------------------------------------------
// Heat transfer.

/// Source: ht 1.2.0 docstring of `turbulent_Gnielinski(Re=1E5, Pr=1.2, fd=0.0185)` =
/// 254.62682749359632.
#[test]
fn gnielinski_ht_regression() {
    let nu = gnielinski(1e5, 1.2, 0.0185);
    assert!(rel(nu, 254.626827) < 1e-8, "{nu}");
}

/// Source: ht 1.2.0 `turbulent_Gnielinski` with the Petukhov friction factor (physics reference
/// table [RUN]).
#[test]
fn gnielinski_petukhov_table() {
    for (re, pr, f, nu) in [
        (3_000.0, 0.7, 0.045559, 10.001),
        (10_000.0, 0.7, 0.031480, 29.817),
        (50_000.0, 0.7, 0.020958, 104.188),
        (10_000.0, 5.0, 0.031480, 69.912),
        (20_000.0, 30.0, 0.026151, 255.790),
        (100_000.0, 1.2, 0.017992, 247.886),
    ] {
        assert!(
            rel(petukhov_f(re), f) < 2e-5,
            "f({re}) = {}",
            petukhov_f(re)
        );
        assert!(rel(gnielinski_petukhov(re, pr), nu) < 1e-4, "Nu({re},{pr})");
    }
}

/// Source: Shah & London (1978) via ht 1.2.0 `Nu_laminar_rectangular_Shan_London`: aspect
/// ratio 1 → 3.6102, 0.5 → 4.1258, 0.25 → 5.3327, 0.125 → 6.4922, 0 → 8.235; tube 3.66, 4.3636.
#[test]
fn shah_london_laminar() {
    for (a, nu) in [
        (1.0, 3.6102),
        (0.5, 4.1258),
        (0.25, 5.3327),
        (0.125, 6.4922),
        (0.0, 8.235),
    ] {
        assert!(
            rel(shah_london_nu_h1(a), nu) < 1e-4,
            "alpha {a}: {}",
            shah_london_nu_h1(a)
        );
    }
    assert_eq!(NU_TUBE_T, 3.66);
    assert!(rel(NU_TUBE_H, 4.3636) < 1e-4);
}

// ---------------------------------------------------------------------------------------------
// Turbomachinery.

/// Source: Saravanamuttoo et al., *Gas Turbine Theory*, ch. 2 (isentropic efficiency
/// definitions); worked values 603.66 K (288.15 K, PR 10, η 0.85, γ 1.4) and 1058.48 K
/// (1500 K, PR 0.25, η 0.9). Wrong variants (η multiplied: 516.10 K) must not match.
#[test]
fn compressor_and_turbine_exit_constant_gamma() {
    let tc = compressor_t_out_const_gamma(288.15, 10.0, 0.85, 1.4);
    assert!((tc - 603.66).abs() < 0.01, "{tc}");
    assert!((tc - 516.10).abs() > 50.0);
    let tt = turbine_t_out_const_gamma(1500.0, 0.25, 0.9, 1.4);
    assert!((tt - 1058.48).abs() < 0.01, "{tt}");
}

/// Variable-cp versions are self-consistent: η = 1 gives the isentropic state (equal entropy),
/// and the energy balance h_out − h_in = (h_s − h_in)/η holds.
#[test]
fn compressor_and_turbine_exit_variable_cp() {
    let air = Gas::air();
    let t_s = t2t_media::turbo::isentropic_t_out(&air, 288.15, 10.0, 0.0).unwrap();
    let s_in = air.s(288.15, 1e5, 0.0).unwrap();
    let s_out = air.s(t_s, 1e6, 0.0).unwrap();
    assert!((s_in - s_out).abs() < 1e-9, "{s_in} {s_out}");
    let t2 = t2t_media::turbo::compressor_t_out(&air, 288.15, 10.0, 0.85, 0.0).unwrap();
    let (h1, hs, h2) = (
        air.h(288.15, 0.0).unwrap(),
        air.h(t_s, 0.0).unwrap(),
        air.h(t2, 0.0).unwrap(),
    );
    assert!(rel(h2 - h1, (hs - h1) / 0.85) < 1e-10);
    // Variable cp lowers the exit temperature versus γ = 1.4 (cp rises with T).
    assert!(t2 < 603.66 && t2 > 590.0, "{t2}");
    let cg = Gas::combustion(12.0, 23.0);
    let t4 = t2t_media::turbo::turbine_t_out(&cg, 1500.0, 0.25, 0.9, 0.02).unwrap();
    let t4s = t2t_media::turbo::isentropic_t_out(&cg, 1500.0, 0.25, 0.02).unwrap();
    let h = |t: f64| cg.h(t, 0.02).unwrap();
    assert!(rel(h(1500.0) - h(t4), 0.9 * (h(1500.0) - h(t4s))) < 1e-10);
}

// ---------------------------------------------------------------------------------------------
// Gas properties against CoolProp (called for real).

fn python_coolprop(script: &str) -> Vec<f64> {
    let have = Command::new("python3")
        .args(["-c", "import CoolProp"])
        .status();
    match have {
        Ok(s) if s.success() => {}
        Ok(_) => {
            let inst = Command::new("python3")
                .args(["-m", "pip", "install", "--quiet", "CoolProp"])
                .status();
            assert!(
                matches!(inst, Ok(s) if s.success()),
                "CoolProp is not importable and `python3 -m pip install --quiet CoolProp` failed: \
                 install CoolProp for python3 to run this validation test"
            );
        }
        Err(e) => panic!("cannot run python3 for the CoolProp validation: {e}"),
    }
    let out = Command::new("python3")
        .args(["-c", script])
        .output()
        .expect("python3 runs");
    assert!(
        out.status.success(),
        "CoolProp script failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .split_whitespace()
        .map(|s| s.parse::<f64>().expect("CoolProp printed a number"))
        .collect()
}

/// Source: CoolProp (Lemmon et al. 2000 air model) `PropsSI('Cpmass','T',T,'P',101325,'Air')`,
/// 400–2000 K: the NASA 9-coefficient ideal-gas mixture is within 0.1 %.
#[test]
fn air_cp_vs_coolprop() {
    let temps: Vec<f64> = (0..=16).map(|i| 400.0 + 100.0 * i as f64).collect();
    let list = temps
        .iter()
        .map(|t| format!("{t}"))
        .collect::<Vec<_>>()
        .join(",");
    let script = format!(
        "import CoolProp.CoolProp as CP\nfor T in [{list}]: print(CP.PropsSI('Cpmass','T',T,'P',101325,'Air'))"
    );
    let cp_ref = python_coolprop(&script);
    assert_eq!(cp_ref.len(), temps.len());
    let air = Gas::air();
    for (t, c) in temps.iter().zip(cp_ref) {
        let cp = air.cp(*t, 0.0).unwrap();
        assert!(
            rel(cp, c) < 1e-3,
            "T = {t}: NASA {cp} vs CoolProp {c} ({:.3} %)",
            100.0 * rel(cp, c)
        );
    }
}

/// Source: CoolProp ideal-gas cp (`Cp0mass`) of the pure species N2, O2, Ar, CO2, H2O, mixed by
/// mass fractions computed here from the stoichiometry of C12H23 at far = 0.03: the combustion
/// gas cp is within 0.1 % from 400 to 2000 K.
#[test]
fn combustion_gas_cp_vs_coolprop_species() {
    let far = 0.03;
    let temps = [400.0, 700.0, 1000.0, 1300.0, 1600.0, 2000.0];
    let list = temps
        .iter()
        .map(|t| format!("{t}"))
        .collect::<Vec<_>>()
        .join(",");
    let script = format!(
        r#"import CoolProp.CoolProp as CP
x = {{'N2':0.78084,'O2':0.209476,'Ar':0.00934,'CO2':0.000314}}
s = sum(x.values()); x = {{k: v/s for k, v in x.items()}}
M = {{'N2':28.0134,'O2':31.9988,'Ar':39.948,'CO2':44.0095,'H2O':18.01528}}
Mair = sum(x[k]*M[k] for k in x)
m = {{k: x[k]*M[k]/Mair for k in x}}; m['H2O'] = 0.0
Mf = 12*12.0107 + 23*1.00794
far = {far}
m['O2'] -= far*(12+23/4)*M['O2']/Mf
m['CO2'] += far*12*M['CO2']/Mf
m['H2O'] += far*23/2*M['H2O']/Mf
names = {{'N2':'Nitrogen','O2':'Oxygen','Ar':'Argon','CO2':'CarbonDioxide','H2O':'Water'}}
for T in [{list}]:
    print(sum(m[k]*CP.PropsSI('Cp0mass','T',T,'P',1000.0,names[k]) for k in m)/(1+far))
"#
    );
    let cp_ref = python_coolprop(&script);
    let cg = Gas::combustion(12.0, 23.0);
    for (t, c) in temps.iter().zip(cp_ref) {
        let cp = cg.cp(*t, far).unwrap();
        assert!(rel(cp, c) < 1e-3, "T = {t}: NASA {cp} vs CoolProp {c}");
    }
}

/// Source: CoolProp viscosity and conductivity of Air at 1 atm (Lemmon & Jacobsen 2004), against
/// the CEA species fits mixed by Wilke's rule, 200–1500 K: μ within 0.5 %, k within 3.5 % (the
/// CEA N2 and O2 conductivity fits themselves differ from Lemmon & Jacobsen by up to 2 %).
#[test]
fn air_transport_vs_coolprop() {
    let air = Gas::air();
    let temps = [200.0, 300.0, 400.0, 600.0, 800.0, 1000.0, 1200.0, 1500.0];
    let list = temps
        .iter()
        .map(|t| format!("{t}"))
        .collect::<Vec<_>>()
        .join(",");
    let script = format!(
        "import CoolProp.CoolProp as CP\nfor T in [{list}]:\n    print(CP.PropsSI('V','T',T,'P',101325,'Air'), CP.PropsSI('L','T',T,'P',101325,'Air'))"
    );
    let v = python_coolprop(&script);
    for (i, t) in temps.iter().enumerate() {
        let (mu_ref, k_ref) = (v[2 * i], v[2 * i + 1]);
        let mu = air.mu(*t, 0.0).unwrap();
        let k = air.k(*t, 0.0).unwrap();
        assert!(rel(mu, mu_ref) < 5e-3, "T {t}: mu {mu} vs {mu_ref}");
        assert!(rel(k, k_ref) < 0.035, "T {t}: k {k} vs {k_ref}");
    }
    // Combustion products: same as air at far = 0; water vapour raises k at 1500 K.
    let cg = Gas::combustion(12.0, 23.0);
    assert!(rel(cg.mu(1500.0, 0.0).unwrap(), air.mu(1500.0, 0.0).unwrap()) < 1e-12);
    assert!(cg.k(1500.0, 0.03).unwrap() > cg.k(1500.0, 0.0).unwrap());
}

/// Source: ambiance (USSA-76 laws) at 288.15 K: μ = 1.7894e-5 Pa·s, k = 0.02534 W/(m·K); at
/// 216.65 K: 1.4216e-5 Pa·s, 0.01952 W/(m·K).
#[test]
fn ussa76_transport_laws() {
    use t2t_media::gas::{sutherland_mu, ussa_k};
    assert!(rel(sutherland_mu(288.15), 1.7894e-5) < 1e-4);
    assert!(rel(ussa_k(288.15), 0.02534) < 1e-3);
    assert!(rel(sutherland_mu(216.65), 1.4216e-5) < 1e-4);
    assert!(rel(ussa_k(216.65), 0.01952) < 1e-3);
}

/// Source: NASA TP-2002-211556 data imply h(298.15 K) = 0 for N2/O2/Ar and the formation
/// enthalpies of CO2 (−393.510 kJ/mol) and H2O(g) (−241.826 kJ/mol); stoichiometric C12H23
/// fuel-air ratio from the dry-air O2 fraction: 0.0682.
#[test]
fn nasa_reference_states_and_stoichiometry() {
    // Air at 298.15 K: only the CO2 fraction (314 ppm) contributes its formation enthalpy.
    let air = Gas::air();
    let y_co2 = 0.000314 * 44.0095 / 28.9648;
    let expect = y_co2 * (-393_510.0) / 44.0095e-3;
    assert!((air.h(298.15, 0.0).unwrap() - expect).abs() < 5.0);
    let cg = Gas::combustion(12.0, 23.0);
    assert!(
        (cg.far_stoich() - 0.0682).abs() < 2e-4,
        "{}",
        cg.far_stoich()
    );
    // R of air: 287.05 J/(kg K).
    assert!((air.r(0.0) - 287.05).abs() < 0.01);
}

// ---------------------------------------------------------------------------------------------
// Liquids.

/// Source: the CoolProp Brine.h PAO correlation evaluated in the physics reference (table 1.6a):
/// ρ 835.6 / 794.4 / 739.4 kg/m³, cp 1.997 / 2.201 / 2.472 kJ/(kg·K), μ 227.0 / 7.485 / 0.885
/// mPa·s at −40 / 20 / 100 °C.
#[test]
fn pao_correlation_values() {
    let m = medium("PAO").unwrap();
    let l = m.as_liquid().unwrap();
    for (tc, rho, cp, mu) in [
        (-40.0, 835.6, 1997.0, 227.0e-3),
        (20.0, 794.4, 2201.0, 7.485e-3),
        (100.0, 739.4, 2472.0, 0.885e-3),
    ] {
        let t = tc + 273.15;
        assert!(rel(l.rho(t).unwrap(), rho) < 1e-3);
        assert!(rel(l.cp(t).unwrap(), cp) < 1e-3);
        assert!(
            rel(l.mu(t).unwrap(), mu) < 2e-3,
            "{tc}: {}",
            l.mu(t).unwrap()
        );
    }
}

/// Source: NIST/CRC JP-8 table (ThermoS JP8.mo): the interpolant reproduces the data points;
/// density 775–840 kg/m³ spec range at 15 °C.
#[test]
fn jp8_reproduces_data() {
    let m = medium("JP8").unwrap();
    let l = m.as_liquid().unwrap();
    for (tc, rho) in [(-40.0, 850.0), (0.0, 822.0), (20.0, 808.0), (90.0, 760.0)] {
        assert!(rel(l.rho(tc + 273.15).unwrap(), rho) < 1e-12);
    }
    for (tc, mu) in [(20.0, 1.368e-3), (50.0, 0.8657e-3), (100.0, 0.4939e-3)] {
        assert!(rel(l.mu(tc + 273.15).unwrap(), mu) < 1e-12);
    }
    assert!(rel(l.cp(60.0 + 273.15).unwrap(), 2125.0) < 1e-12);
    let rho15 = l.rho(288.15).unwrap();
    assert!((775.0..=840.0).contains(&rho15), "{rho15}");
    assert!(medium("Jet-A").unwrap().same_as(&m));
}

/// Source: MIL-PRF-23699F §1.1 nominal 5 cSt at 100 °C (model passes through 5.1 cSt, the Mobil
/// Jet Oil II data-sheet value); MIL-PRF-83282 minimum 3.45 cSt at 100 °C and 14.0 cSt at 40 °C.
#[test]
fn oil_and_hydraulic_viscosity_anchors() {
    let oil = medium("Oil-23699").unwrap();
    let l = oil.as_liquid().unwrap();
    assert!(rel(l.eval(LiquidProp::Nu, 373.15) * 1e6, 5.1) < 1e-9);
    let hy = medium("Hydraulic-83282").unwrap();
    let l = hy.as_liquid().unwrap();
    assert!(rel(l.eval(LiquidProp::Nu, 373.15) * 1e6, 3.45) < 1e-9);
    assert!(rel(l.eval(LiquidProp::Nu, 313.15) * 1e6, 14.0) < 1e-9);
}

/// The two PAO data sets differ in viscosity by about 2× at 40 °C (physics reference §1.6):
/// both are selectable; `"PAO"` is the CoolProp correlation.
#[test]
fn pao_data_sets_are_selectable() {
    let a = medium("PAO").unwrap();
    let b = medium("PAO-Sleiti").unwrap();
    let t = 313.15;
    let ma = a.as_liquid().unwrap().mu(t).unwrap();
    let mb = b.as_liquid().unwrap().mu(t).unwrap();
    assert!(mb / ma > 1.5 && mb / ma < 2.5, "{ma} {mb}");
    assert!(!a.same_as(&b));
    assert!(medium("PAO-CoolProp").unwrap().same_as(&a));
}

/// Source: CoolProp Air (Lemmon et al. 2000, real gas): compressor 288.15 K / 1 atm, PR 10,
/// η 0.85 → 597.92 K; turbine 1500 K / 10 bar, PR 0.25, η 0.9 → 1115.55 K, computed from
/// h(s_in, p_out) with CoolProp's own state functions. The NASA ideal-gas versions agree to
/// 0.1 % (the difference is the real-gas effect).
#[test]
fn variable_cp_machines_vs_coolprop() {
    let script = "import CoolProp.CoolProp as CP\n\
p1=101325.0; T1=288.15\n\
h1=CP.PropsSI('H','T',T1,'P',p1,'Air'); s1=CP.PropsSI('S','T',T1,'P',p1,'Air')\n\
hs=CP.PropsSI('H','S',s1,'P',10*p1,'Air'); h2=h1+(hs-h1)/0.85\n\
print(CP.PropsSI('T','H',h2,'P',10*p1,'Air'))\n\
p1=1e6; T1=1500.0\n\
h1=CP.PropsSI('H','T',T1,'P',p1,'Air'); s1=CP.PropsSI('S','T',T1,'P',p1,'Air')\n\
hs=CP.PropsSI('H','S',s1,'P',0.25*p1,'Air'); h2=h1-0.9*(h1-hs)\n\
print(CP.PropsSI('T','H',h2,'P',0.25*p1,'Air'))\n";
    let v = python_coolprop(script);
    let air = Gas::air();
    let tc = t2t_media::turbo::compressor_t_out(&air, 288.15, 10.0, 0.85, 0.0).unwrap();
    let tt = t2t_media::turbo::turbine_t_out(&air, 1500.0, 0.25, 0.9, 0.0).unwrap();
    assert!(rel(tc, v[0]) < 1e-3, "{tc} vs {}", v[0]);
    assert!(rel(tt, v[1]) < 1e-3, "{tt} vs {}", v[1]);
}

/// The paper's Eqs. 8 and 9 as printed are wrong: Eq. 8 gives a different compressor exit
/// temperature, Eq. 9 makes a turbine heat the gas. (Documented in docs/physics/corrections.md.)
#[test]
fn paper_eqs_8_9_as_printed_disagree() {
    let k = 0.4 / 1.4;
    let eq8 = 288.15 * (1.0 + 10.0 / 0.85_f64).powf(k);
    let eq9 = 1500.0 * (1.0 + 0.9 * 4.0_f64).powf(k);
    assert!((eq8 - 603.66).abs() > 5.0, "{eq8}");
    assert!(eq9 > 1500.0, "{eq9}");
}

/// The paper's Eqs. 13–16 chain (throat Mach from p_in/p_out, throat density and temperature,
/// ṁ = A M ρ_th a_th) equals the textbook unchoked orifice law when p_in is the stagnation and
/// p_out the back pressure, but past the critical ratio it gives M > 1 and a mass flow that
/// falls again; the clamp at pr* (Eq. 17) is required. Cd is absent from the paper.
#[test]
fn paper_eqs_13_17_chain_vs_textbook() {
    let (g, r, t0, p0, a) = (1.4, 287.05, 400.0, 500e3, 1e-4);
    let gas = OrificeGas {
        gamma: g,
        r,
        dp_reg_rel: 0.005,
    };
    let chain = |pb: f64| {
        let m2 = 2.0 / (g - 1.0) * ((p0 / pb).powf((g - 1.0) / g) - 1.0);
        let rho0 = p0 / (r * t0);
        let fac = 1.0 / (1.0 + 0.5 * (g - 1.0) * m2);
        let rho_th = rho0 * fac.powf(1.0 / (g - 1.0));
        let t_th = t0 * fac;
        (a * m2.sqrt() * rho_th * (g * r * t_th).sqrt(), m2.sqrt())
    };
    for pb in [300e3, 400e3, 480e3] {
        let (m, mach) = chain(pb);
        assert!(mach < 1.0);
        assert!(rel(m, orifice_mdot(p0, pb, t0, t0, a, 1.0, &gas)) < 1e-12);
    }
    let (m_low, mach_low) = chain(100e3);
    assert!(mach_low > 1.0);
    assert!(m_low < 0.9 * orifice_mdot(p0, 100e3, t0, t0, a, 1.0, &gas));
}

/// The paper's Eq. 22 as printed (no square root on f/2 in the denominator) versus Gnielinski:
/// with the Fanning factor f_F = f_D/4 the numerator f/2 is right, the missing root is not.
#[test]
fn paper_eq_22_as_printed_disagrees() {
    let (re, pr, fd): (f64, f64, f64) = (1e5, 1.2, 0.0185);
    let ff = fd / 4.0;
    let printed =
        (ff / 2.0) * (re - 1000.0) * pr / (1.0 + 12.7 * (ff / 2.0) * (pr.powf(2.0 / 3.0) - 1.0));
    let with_root = (ff / 2.0) * (re - 1000.0) * pr
        / (1.0 + 12.7 * (ff / 2.0).sqrt() * (pr.powf(2.0 / 3.0) - 1.0));
    assert!(rel(with_root, 254.626827) < 1e-8);
    assert!(rel(printed, 254.626827) > 0.05, "{printed}");
}

/// Incompressible orifice (T-MATS `Vol_Valve`: ṁ = Cd A sqrt(2 ρ Δp)): Δp 1 bar, ρ 800 kg/m³,
/// A 1 cm², Cd 0.7 → 0.7e-4 · sqrt(1.6e8) = 0.885438 kg/s; reverse flow is antisymmetric.
#[test]
fn liquid_orifice_value() {
    use t2t_media::flow::liquid_orifice_mdot;
    let m = liquid_orifice_mdot(1e5, 800.0, 1e-4, 0.7, 100.0);
    assert!(rel(m, 0.7e-4 * 1.6e8_f64.sqrt()) < 1e-14);
    assert!(rel(m, 0.885438) < 1e-6);
    assert_eq!(liquid_orifice_mdot(-1e5, 800.0, 1e-4, 0.7, 100.0), -m);
    assert_eq!(liquid_orifice_mdot(0.0, 800.0, 1e-4, 0.7, 100.0), 0.0);
}
