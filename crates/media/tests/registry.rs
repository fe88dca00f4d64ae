//! Medium registry, table files, CLI reports and robustness (no panic, no NaN in reports).

use std::path::PathBuf;

use t2t_media::{
    atmos_report, medium, medium_names, props_report, register_table_file, MediaError, MediumKind,
};

fn tmp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("t2t-media-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn builtin_media_and_kinds() {
    let names = medium_names();
    for n in [
        "Air",
        "CombustionGas",
        "JP8",
        "PAO",
        "PAO-Sleiti",
        "Oil-23699",
        "Hydraulic-83282",
    ] {
        assert!(names.iter().any(|x| x == n), "{n} missing from {names:?}");
    }
    assert_eq!(medium("Air").unwrap().kind(), MediumKind::Gas);
    assert_eq!(medium("CombustionGas").unwrap().kind(), MediumKind::Gas);
    assert_eq!(medium("PAO").unwrap().kind(), MediumKind::Liquid);
    assert_eq!(medium("air").unwrap().name(), "Air");
    assert!(medium("Air").unwrap().same_as(&medium("air").unwrap()));
    assert!(!medium("Air")
        .unwrap()
        .same_as(&medium("CombustionGas").unwrap()));
    match medium("Unobtainium") {
        Err(MediaError::UnknownMedium { name, known }) => {
            assert_eq!(name, "Unobtainium");
            assert!(known.contains("PAO-Sleiti"));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn csv_table_registers_and_interpolates() {
    let p = tmp(
        "coolant_x.csv",
        "# name: Coolant-X\n# source: test data\nT,rho,cp,mu,k\n250,850,1900,0.02,0.14\n300,815,2050,0.006,0.135\n350,780,2200,0.002,0.13\n",
    );
    let m = register_table_file(&p).unwrap();
    assert_eq!(m.name(), "Coolant-X");
    assert_eq!(m.kind(), MediumKind::Liquid);
    let l = medium("Coolant-X").unwrap();
    let l = l.as_liquid().unwrap();
    assert!((l.rho(300.0).unwrap() - 815.0).abs() < 1e-9);
    assert!((l.mu(300.0).unwrap() - 0.006).abs() < 1e-12);
    assert!(l.rho(275.0).unwrap() < 850.0 && l.rho(275.0).unwrap() > 815.0);
    // h = ∫cp: the trapezoid-like estimate over the data is close to the exact integral.
    let dh = l.h(350.0).unwrap() - l.h(250.0).unwrap();
    assert!((dh - 205_000.0).abs() < 2_000.0, "{dh}");
    assert!(l.rho(360.0).is_err());
    // Columns in another order, name from the file stem.
    let p = tmp(
        "reordered.csv",
        "k;mu;cp;rho;T\n0.14;0.02;1900;850;250\n0.13;0.002;2200;780;350\n",
    );
    let m = register_table_file(&p).unwrap();
    assert_eq!(m.name(), "reordered");
    assert!((m.as_liquid().unwrap().cp(250.0).unwrap() - 1900.0).abs() < 1e-9);
}

#[test]
fn ron_table_registers() {
    let p = tmp(
        "coolant_y.ron",
        r#"(name: "Coolant-Y", source: "vendor sheet", rows: [
            (250.0, 850.0, 1900.0, 0.02, 0.14),
            (300.0, 815.0, 2050.0, 0.006, 0.135),
        ])"#,
    );
    let m = register_table_file(&p).unwrap();
    assert_eq!(m.name(), "Coolant-Y");
    assert_eq!(m.as_liquid().unwrap().source, "vendor sheet");
    let r = props_report("Coolant-Y", 275.0, None, None).unwrap();
    assert!(r.iter().any(|(k, v)| *k == "Pr" && *v > 0.0));
}

fn table_err(name: &str, text: &str) -> String {
    let p = tmp(name, text);
    match register_table_file(&p) {
        Err(e @ MediaError::Table { .. }) => {
            let s = e.to_string();
            assert!(s.contains(name), "error does not name the file: {s}");
            s
        }
        other => panic!("expected a table error for {name}, got {other:?}"),
    }
}

#[test]
fn malformed_tables_name_file_row_and_cell() {
    let s = table_err(
        "bad_cell.csv",
        "T,rho,cp,mu,k\n250,850,1900,0.02,0.14\n300,815,abc,0.006,0.135\n",
    );
    assert!(
        s.contains("row 2") && s.contains("`cp`") && s.contains("abc"),
        "{s}"
    );
    let s = table_err("not_monotone.csv", "T,rho,cp,mu,k\n250,850,1900,0.02,0.14\n300,815,2050,0.006,0.135\n290,800,2100,0.004,0.13\n");
    assert!(
        s.contains("row 3") && s.contains("`T`") && s.contains("increase"),
        "{s}"
    );
    let s = table_err("missing_col.csv", "T,rho,cp,k\n250,850,1900,0.14\n");
    assert!(s.contains("`mu`"), "{s}");
    let s = table_err(
        "negative.csv",
        "T,rho,cp,mu,k\n250,850,1900,-0.02,0.14\n300,815,2050,0.006,0.135\n",
    );
    assert!(s.contains("row 1") && s.contains("`mu`"), "{s}");
    let s = table_err("short_row.csv", "T,rho,cp,mu,k\n250,850,1900\n");
    assert!(s.contains("row 1") && s.contains("missing"), "{s}");
    let s = table_err("one_row.csv", "T,rho,cp,mu,k\n250,850,1900,0.02,0.14\n");
    assert!(s.contains("two"), "{s}");
    let s = table_err("bad.ron", "(rows: [(250.0, 850.0, 1900.0, 0.02)])");
    assert!(s.contains("line 1"), "{s}");
    let s = table_err(
        "desc.ron",
        "(rows: [(300.0, 850.0, 1900.0, 0.02, 0.14), (250.0, 850.0, 1900.0, 0.02, 0.14)])",
    );
    assert!(s.contains("row 2") && s.contains("`T`"), "{s}");
    let s = table_err("table.txt", "T,rho,cp,mu,k\n");
    assert!(s.contains("unknown table format"), "{s}");
    // A built-in name cannot be overwritten.
    let s = table_err(
        "pao.csv",
        "# name: PAO\nT,rho,cp,mu,k\n250,850,1900,0.02,0.14\n300,815,2050,0.006,0.135\n",
    );
    assert!(s.contains("built-in"), "{s}");
    // A missing file.
    let p = std::env::temp_dir().join("t2t-media-definitely-missing.csv");
    assert!(matches!(
        register_table_file(&p),
        Err(MediaError::Table { .. })
    ));
}

#[test]
fn props_report_gas_and_liquid() {
    let r = props_report("Air", 300.0, Some(101_325.0), None).unwrap();
    let get = |r: &[(&str, f64)], k: &str| r.iter().find(|(n, _)| *n == k).map(|x| x.1).unwrap();
    for k in ["rho", "cp", "h", "mu", "k", "gamma", "Pr"] {
        assert!(get(&r, k).is_finite(), "{k}");
    }
    assert!((get(&r, "rho") - 101_325.0 / (287.055 * 300.0)).abs() < 1e-3);
    assert!((get(&r, "gamma") - 1.4).abs() < 1e-3);
    let r = props_report("CombustionGas", 1500.0, Some(1e6), Some(0.02)).unwrap();
    assert!(get(&r, "gamma") < 1.31);
    let r = props_report("PAO", 293.15, None, None).unwrap();
    assert!((get(&r, "rho") - 794.4).abs() < 0.1);
    assert!((get(&r, "Pr") - 7.485e-3 * 2201.0 / 0.1444).abs() < 1.0);
    // Typed errors, naming value and range.
    match props_report("PAO", 500.0, None, None) {
        Err(MediaError::OutOfRange {
            quantity,
            value,
            min,
            max,
            ..
        }) => {
            assert_eq!((quantity, value, min, max), ("T", 500.0, 233.15, 373.15));
        }
        other => panic!("{other:?}"),
    }
    let e = props_report("Air", 7000.0, None, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("7000") && e.contains("6000"), "{e}");
    assert!(props_report("Air", 300.0, None, Some(0.01)).is_err());
    assert!(props_report("CombustionGas", 1500.0, None, Some(0.2)).is_err());
    assert!(props_report("JP8", 300.0, None, Some(0.01)).is_err());
}

#[test]
fn atmos_report_values() {
    let r = atmos_report(11_000.0, false, None, 0.0).unwrap();
    let names: Vec<&str> = r.iter().map(|x| x.0).collect();
    assert_eq!(names, ["T", "p", "rho", "a"]);
    let r = atmos_report(10_668.0, true, Some(0.8), 0.0).unwrap();
    let get = |k: &str| r.iter().find(|(n, _)| *n == k).unwrap().1;
    assert!((get("TAS") - 0.8 * get("a")).abs() < 1e-9);
    assert!((get("Tt") / get("T") - 1.128).abs() < 1e-12);
    assert!((get("pt") / get("p") - 1.128f64.powf(3.5)).abs() < 1e-12);
    assert!((get("q") - 0.7 * get("p") * 0.64).abs() < 1e-9);
    assert!(atmos_report(90_000.0, true, None, 0.0).is_err());
    assert!(atmos_report(1000.0, false, Some(-0.5), 0.0).is_err());
    assert!(atmos_report(1000.0, false, None, 500.0).is_err());
}

/// No panics and no NaN in reports on any input: garbage gives typed errors.
#[test]
fn garbage_inputs_give_errors_not_nan_or_panic() {
    let bad = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        -1.0,
        0.0,
        1e300,
        -1e300,
    ];
    for name in medium_names() {
        for &t in &bad {
            for p in [None, Some(f64::NAN), Some(-5.0), Some(1e5)] {
                if let Ok(r) = props_report(&name, t, p, None) {
                    assert!(
                        r.iter().all(|(_, v)| v.is_finite()),
                        "{name} {t} {p:?}: {r:?}"
                    );
                }
            }
        }
        for t in [250.0, 300.0, 350.0] {
            if let Ok(r) = props_report(&name, t, None, None) {
                assert!(r.iter().all(|(_, v)| v.is_finite()), "{name} {t}: {r:?}");
            }
        }
    }
    for &a in &bad {
        for geometric in [false, true] {
            for mach in [None, Some(f64::NAN), Some(0.8)] {
                if let Ok(r) = atmos_report(a, geometric, mach, 0.0) {
                    assert!(r.iter().all(|(_, v)| v.is_finite()), "{a} {r:?}");
                }
            }
        }
    }
}

/// Every external function evaluates garbage arguments without panicking.
#[test]
fn external_functions_do_not_panic() {
    use t2t_media::atmos::*;
    use t2t_media::flow::*;
    use t2t_media::heat::*;
    use t2t_media::turbo::*;
    use t2t_media::{Gas, GasProp, LiquidProp};
    let mut fs = Vec::new();
    for g in [Gas::air(), Gas::combustion(12.0, 23.0)] {
        for p in [
            GasProp::Cp,
            GasProp::H,
            GasProp::S0,
            GasProp::S,
            GasProp::Gamma,
            GasProp::R,
            GasProp::Rho,
            GasProp::TFromH,
            GasProp::TFromS,
            GasProp::Mu,
            GasProp::K,
        ] {
            fs.push(g.function(p));
        }
        fs.push(machine_t_out_function(&g, true));
        fs.push(machine_t_out_function(&g, false));
    }
    for q in [
        AtmosQuantity::T,
        AtmosQuantity::P,
        AtmosQuantity::Rho,
        AtmosQuantity::A,
    ] {
        fs.push(atmosphere_function(q, true));
    }
    fs.push(orifice_function(OrificeGas::default()));
    fs.push(correlation_function(Correlation::FrictionBlend));
    fs.push(correlation_function(Correlation::NusseltBlend));
    fs.push(correlation_function(Correlation::ColebrookF));
    fs.push(isentropic_function(Isentropic::MachFromPRatio, 1.4));
    for n in medium_names() {
        if let Some(l) = medium(&n).unwrap().as_liquid() {
            fs.push(l.function(LiquidProp::Mu));
            fs.push(l.function(LiquidProp::H));
        }
    }
    let vals = [f64::NAN, f64::INFINITY, -1.0, 0.0, 1e-300, 1e300, 300.0];
    for f in &fs {
        for &v in &vals {
            let args = vec![v; f.arity()];
            let _ = f.eval(&args);
            let _ = f.check(&args);
            if let Some(d) = f.partial(0) {
                let _ = d.eval(&args);
            }
        }
        // Wrong arity: no panic either.
        let _ = f.eval(&[]);
    }
}

#[test]
fn medium_functions_by_name() {
    for name in medium_names() {
        let m = medium(&name).unwrap();
        for prop in m.property_names() {
            let (f, args) = m.function(prop).unwrap();
            assert_eq!(f.arity(), args.len(), "{name}.{prop}");
            assert!(
                f.name().contains(prop) || *prop == "T_of_s_p" || *prop == "T_of_h",
                "{}",
                f.name()
            );
        }
        assert!(m.function("viscosity").is_err());
    }
    let (f, args) = medium("CombustionGas")
        .unwrap()
        .function("T_of_s_p")
        .unwrap();
    assert_eq!(args, ["s", "p", "far"]);
    assert_eq!(f.arity(), 3);
    let (f, args) = medium("Air").unwrap().function("h").unwrap();
    assert_eq!(args, ["T"]);
    assert!((f.partial(0).unwrap().eval(&[300.0]) - 1004.83).abs() < 0.01);
}
