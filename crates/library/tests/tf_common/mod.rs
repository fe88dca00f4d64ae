//! Helpers shared by the thermo-fluid validation tests.
#![allow(dead_code)]

use std::path::Path;

/// Loads, compiles and simulates a model (path relative to the workspace root) with its
/// experiment settings; panics with the diagnostics on failure.
pub fn run(rel: &str) -> t2t::Results {
    run_with(rel, |_| {})
}

/// As [`run`], letting the caller adjust the simulation options.
pub fn run_with(rel: &str, adjust: impl FnOnce(&mut t2t::SimOptions)) -> t2t::Results {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel);
    let model = t2t::load(&path).unwrap_or_else(|f| panic!("{rel}: {f}"));
    let compiled = t2t::compile(&model, &t2t::CompileOptions::default())
        .unwrap_or_else(|f| panic!("{rel}: {f}"));
    let mut opts = t2t::SimOptions::from_experiment(&compiled.experiment());
    adjust(&mut opts);
    let out = t2t::simulate(&compiled, &opts, &mut |_| true);
    if let Some(e) = &out.error {
        panic!("{rel}: simulation failed: {e}");
    }
    out.results
}

/// Inverts the liquid enthalpy h(T) by bisection (to 1e-12 K).
pub fn t_of_h(l: &t2t_media::Liquid, h: f64) -> f64 {
    let (mut lo, mut hi) = (150.0, 600.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if l.eval(t2t_media::LiquidProp::H, mid) < h {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-12 {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// The last value of a column.
pub fn last(r: &t2t::Results, name: &str) -> f64 {
    *r.column(name)
        .unwrap_or_else(|| panic!("no column {name}"))
        .last()
        .unwrap()
}

/// The workspace root.
pub fn root() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Loads a model from text (named `name` for diagnostics) and simulates it with its experiment.
pub fn results_of_text(name: &str, text: &str) -> t2t::Results {
    let model = t2t::load_str(name, text).unwrap_or_else(|f| panic!("{name}: {f}"));
    let compiled = t2t::compile(&model, &t2t::CompileOptions::default())
        .unwrap_or_else(|f| panic!("{name}: {f}"));
    let opts = t2t::SimOptions::from_experiment(&compiled.experiment());
    let out = t2t::simulate(&compiled, &opts, &mut |_| true);
    if let Some(e) = &out.error {
        panic!("{name}: simulation failed: {e}");
    }
    out.results
}
