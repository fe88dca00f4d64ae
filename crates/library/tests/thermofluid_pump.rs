//! Map pump (paper Eqs. 26-28): flow from the bilinear map, work, temperature rise; the map from
//! a CSV file gives the same answer; malformed or non-monotone files are errors naming the file
//! and the cell.

mod tf_common;

use tf_common::{last, results_of_text, root, t_of_h};

const MODEL: &str = "models/tests/tf_pump.ron";

/// Bilinear interpolation of the map of tf_pump.ron.
fn map(pr: f64, n: f64) -> f64 {
    let prs = [1.0, 1.5, 2.0, 3.0];
    let ns = [0.0, 5000.0, 10000.0];
    let f = [
        [0.0, 0.8, 1.6],
        [0.0, 0.5, 1.3],
        [0.0, 0.2, 1.0],
        [0.0, 0.0, 0.6],
    ];
    let i = (0..3).find(|&i| pr <= prs[i + 1]).unwrap();
    let j = (0..2).find(|&j| n <= ns[j + 1]).unwrap();
    let (u, v) = (
        (pr - prs[i]) / (prs[i + 1] - prs[i]),
        (n - ns[j]) / (ns[j + 1] - ns[j]),
    );
    f[i][j] * (1.0 - u) * (1.0 - v)
        + f[i + 1][j] * u * (1.0 - v)
        + f[i][j + 1] * (1.0 - u) * v
        + f[i + 1][j + 1] * u * v
}

fn check(r: &t2t::Results, what: &str) {
    let jp8 = t2t_media::medium("JP8").unwrap();
    let l = jp8.as_liquid().unwrap();
    let p_out = last(r, "pipe.a.p");
    let m = last(r, "pump.m_flow");
    let w = last(r, "pump.W");
    let t_out = last(r, "Tout.T");
    let pr = p_out / 1e5;
    let m_exact = map(pr, 6000.0);
    let w_exact = m_exact * (p_out - 1e5) / (0.65 * l.rho(300.0).unwrap());
    let t_exact = t_of_h(l, l.h(300.0).unwrap() + w_exact / m_exact);
    eprintln!("pump ({what}): PR {pr:.6}, m {m:.9} (map {m_exact:.9}) kg/s, W {w:.6} W, T_out {t_out:.6} K (Eq. 28 {t_exact:.6} K)");
    assert!(
        pr > 1.0 && pr < 3.0,
        "operating point outside the map: {pr}"
    );
    assert!((m - m_exact).abs() < 1e-9 * m_exact);
    assert!((w - w_exact).abs() < 1e-9 * w_exact);
    assert!((t_out - t_exact).abs() < 1e-6);
}

fn with_file(csv_path: &str) -> String {
    let text = std::fs::read_to_string(root().join(MODEL)).unwrap();
    text.replace(
        "\"pr\": [1.0, 1.5, 2.0, 3.0]",
        &format!("\"map_file\": \"{csv_path}\", \"pr\": [1.0, 1.5, 2.0, 3.0]"),
    )
}

#[test]
fn pump_follows_map_work_and_temperature_rise() {
    let text = std::fs::read_to_string(root().join(MODEL)).unwrap();
    check(&results_of_text(MODEL, &text), "inline map");
    // The same map from the CSV file (absolute path; the inline lists are then ignored, so
    // spoil them to prove it).
    let csv = root().join("models/tests/tf_pump_map.csv");
    let text = with_file(csv.to_str().unwrap()).replace("0.0, 0.8, 1.6,", "0.0, 9.8, 9.6,");
    check(&results_of_text(MODEL, &text), "map_file");
    let ron = root().join("models/tests/tf_pump_map.ron");
    let text = with_file(ron.to_str().unwrap()).replace("0.0, 0.8, 1.6,", "0.0, 9.8, 9.6,");
    check(&results_of_text(MODEL, &text), "RON map_file");
}

#[test]
fn malformed_maps_are_errors_naming_file_and_cell() {
    let dir = std::env::temp_dir().join(format!("t2t_tf_pump_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        (
            "bad_cell.csv",
            "pr, 0, 5000\n1.0, 0.0, abc\n2.0, 0.0, 0.5\n",
            "line 2, column 3",
        ),
        (
            "not_monotone.csv",
            "pr, 0, 5000\n2.0, 0.0, 1.0\n1.0, 0.0, 0.5\n",
            "strictly increase",
        ),
        (
            "rising_flow.csv",
            "pr, 0, 5000\n1.0, 0.0, 0.5\n2.0, 0.0, 0.7\n",
            "row 2, column 2",
        ),
    ];
    for (name, body, needle) in cases {
        let path = dir.join(name);
        std::fs::write(&path, body).unwrap();
        let text = with_file(path.to_str().unwrap());
        let model = t2t::load_str(MODEL, &text).unwrap();
        let err = t2t::compile(&model, &t2t::CompileOptions::default())
            .err()
            .unwrap_or_else(|| panic!("{name} accepted"))
            .to_string();
        eprintln!("{name}: {err}");
        assert!(err.contains(name) && err.contains(needle), "{name}: {err}");
    }
    let missing = with_file("/nonexistent/map.csv");
    let err = t2t::compile(
        &t2t::load_str(MODEL, &missing).unwrap(),
        &t2t::CompileOptions::default(),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(err.contains("/nonexistent/map.csv"), "{err}");
}

#[test]
fn shaft_driven_pump_matches_and_draws_w_over_omega() {
    // Same operating point with the pump on a shaft turning at 7500 rpm (gear 0.8).
    let text = std::fs::read_to_string(root().join(MODEL)).unwrap();
    let w = 7500.0 * std::f64::consts::PI / 30.0;
    let text = text
        .replace("(type: \"LiquidPump\",", "(type: \"LiquidPumpShaft\",")
        .replace(
            "\"n\": (type: \"Constant\", params: { \"k\": 7500.0 }),",
            &format!("\"n\": (type: \"Constant\", params: {{ \"k\": {w} }}), \"drive\": (type: \"SpeedSource\"),"),
        )
        .replace("[\"n.y\", \"pump.N_in\"]", "[\"n.y\", \"drive.u\"], [\"drive.flange\", \"pump.shaft\"]");
    let r = results_of_text(MODEL, &text);
    check(&r, "shaft");
    let (pw, tau) = (last(&r, "pump.W"), last(&r, "pump.shaft.tau"));
    // tau = W*w/(w^2 + w_small^2), w_small = 1 rad/s.
    let exact = pw * w / (w * w + 1.0);
    eprintln!("pump shaft: tau {tau:.9} N.m (W/w {:.9})", pw / w);
    assert!((tau - exact).abs() < 1e-9 * exact);
}
