//! The thermo-fluid library benchmark network (`models/bench/pao_fuel_network.ron`, run by
//! `t2t-bench library`) compiles, simulates its 2 h experiment without failure, and conserves
//! mass: the fuel tank loses exactly the fuel burned by the engine (the burn boundary's
//! totalizer), the closed PAO loop keeps its mass (all of it compliant storage is in the
//! accumulator), and every open oil circuit returns to its sump what its source delivers.

use std::path::Path;

/// First and last value of a recorded variable.
fn ends(r: &t2t::Results, name: &str) -> (f64, f64) {
    let c = r
        .column(name)
        .unwrap_or_else(|| panic!("`{name}` not recorded"));
    (c[0], c[c.len() - 1])
}

#[test]
fn pao_fuel_network_conserves_fuel_mass() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/bench/pao_fuel_network.ron");
    let model = t2t::load(&path).unwrap_or_else(|f| panic!("{f}"));
    let compiled =
        t2t::compile(&model, &t2t::CompileOptions::default()).unwrap_or_else(|f| panic!("{f}"));
    let opts = t2t::SimOptions::from_experiment(&compiled.experiment());
    assert_eq!(opts.stop_time, 7200.0);
    assert_eq!(opts.rtol, 1e-6);
    let out = t2t::simulate(&compiled, &opts, &mut |_t| true);
    assert!(out.error.is_none(), "{:?}", out.error);
    assert!(!out.interrupted);
    let r = &out.results;
    assert_eq!(*r.time.last().unwrap(), 7200.0);

    // Fuel: the tank mass falls by the mass burned (burn.m_total < 0: mass leaving).
    let (m0, m1) = ends(r, "tank.m");
    let (_, burned) = ends(r, "burn.m_total");
    assert!(
        (burned + 0.2 * 7200.0).abs() < 1e-9 * 1440.0,
        "burn total {burned}"
    );
    let err = ((m1 - m0) - burned).abs() / burned.abs();
    assert!(
        err < 1e-6,
        "tank {m0} -> {m1}, burned {burned}: rel. error {err:e}"
    );

    // The closed PAO loop keeps its mass.
    let (a0, a1) = ends(r, "acc.m");
    assert!((a1 - a0).abs() < 1e-6 * a0, "PAO accumulator {a0} -> {a1}");

    // Open oil circuits: what each source delivers leaves through its sump.
    for (src, sink) in [
        ("eo_in", "eo_sump"),
        ("idg_in", "idg_sump"),
        ("hyd_in", "hyd_res"),
    ] {
        let (_, d) = ends(r, &format!("{src}.m_total"));
        let (_, s) = ends(r, &format!("{sink}.m_total"));
        assert!(
            d > 0.0 && (d + s).abs() < 1e-6 * d,
            "{src} {d} vs {sink} {s}"
        );
    }

    // Physically plausible end state: the fuel warms but stays inside the JP8 table
    // (-40..100 C), and the PAO loop stays pumped.
    let (t0, t1) = ends(r, "tank.T");
    assert!(t1 > t0 && t1 < 373.15, "tank {t0} -> {t1} K");
    let (_, q) = ends(r, "pao_pump.m_flow");
    assert!(q > 0.5, "PAO flow {q}");
}
