//! Reproduces reference solutions of the Test Set for IVP Solvers
//! (F. Mazzia, C. Magherini, Univ. of Bari, release 2.4, <https://archimede.uniba.it/~testset/>;
//! values as in its Fortran sources `robersol`, `hiressol`, `transamp.F`, `chemakzo.F`, cross-checked
//! with R deTestSet `reference()`), plus the heat DAE with its exact semi-discrete solution.

mod common;

use common::*;
use t2t_solve::problems::{akzo_nobel, heat1d, hires, robertson, transistor_amplifier};
use t2t_solve::{Options, Tolerance};

fn rober_opts(rtol: f64) -> Options {
    // y1 ends near 2e-8 and y2 near 8e-14: absolute tolerances far below those values.
    let mut o = Options::with_tolerances(rtol, 0.0);
    o.atol = Tolerance::Vector(vec![rtol * 1e-6, rtol * 1e-10, rtol * 1e-6]);
    o
}

#[test]
fn robertson_dae_to_1e11() {
    let r = robertson::REFERENCE_1E11;
    let (y, st) = run(robertson::setup(), rober_opts(1e-6));
    let e6 = max_abs_err(&y, &r);
    eprintln!("robertson rtol 1e-6: err {e6:e} y {y:?} {st:?}");
    assert!(e6 <= 1e-10, "max abs error {e6:e}");
    // y1 and y3 to several digits (y2 ~ 8e-14 is below the absolute tolerance scale).
    assert!(((y[0] - r[0]) / r[0]).abs() < 1e-3);
    let (y4, _) = run(robertson::setup(), rober_opts(1e-4));
    let (y8, _) = run(robertson::setup(), rober_opts(1e-8));
    let (e4, e8) = (max_abs_err(&y4, &r), max_abs_err(&y8, &r));
    eprintln!("robertson e4 {e4:e} e8 {e8:e}");
    assert!(
        e4 / e8 >= 100.0,
        "error ratio 1e-4 -> 1e-8 only {}",
        e4 / e8
    );
}

#[test]
fn hires_reference() {
    let r = hires::REFERENCE;
    let (y, st) = run(hires::setup(), Options::with_tolerances(1e-6, 1e-10));
    let d = min_digits(&y, &r);
    eprintln!("hires rtol 1e-6: digits {d:.2} {st:?}");
    assert!(d >= 4.0, "only {d:.2} significant digits");
    let (y4, _) = run(hires::setup(), Options::with_tolerances(1e-4, 1e-8));
    let (y8, _) = run(hires::setup(), Options::with_tolerances(1e-8, 1e-12));
    let (e4, e8) = (max_rel_err(&y4, &r), max_rel_err(&y8, &r));
    eprintln!("hires e4 {e4:e} e8 {e8:e}");
    assert!(e4 / e8 >= 100.0, "error ratio {}", e4 / e8);
}

#[test]
fn transistor_amplifier_reference() {
    let r = transistor_amplifier::REFERENCE;
    // As in the Test Set runs: atol = rtol.
    let (y, st) = run(
        transistor_amplifier::setup(),
        Options::with_tolerances(1e-6, 1e-6),
    );
    let d = min_digits(&y, &r);
    eprintln!("transamp rtol 1e-6: digits {d:.2} {st:?}");
    assert!(d >= 4.0, "only {d:.2} significant digits");
    let (y4, _) = run(
        transistor_amplifier::setup(),
        Options::with_tolerances(1e-4, 1e-4),
    );
    let (y8, _) = run(
        transistor_amplifier::setup(),
        Options::with_tolerances(1e-8, 1e-8),
    );
    let (e4, e8) = (max_abs_err(&y4, &r), max_abs_err(&y8, &r));
    eprintln!("transamp e4 {e4:e} e8 {e8:e}");
    assert!(e4 / e8 >= 100.0, "error ratio {}", e4 / e8);
}

#[test]
fn akzo_nobel_reference() {
    let r = akzo_nobel::REFERENCE;
    let (y, st) = run(akzo_nobel::setup(), Options::with_tolerances(1e-6, 1e-10));
    let d = min_digits(&y, &r);
    eprintln!("akzo rtol 1e-6: digits {d:.2} {st:?}");
    assert!(d >= 4.0, "only {d:.2} significant digits");
    let (y4, _) = run(akzo_nobel::setup(), Options::with_tolerances(1e-4, 1e-8));
    let (y8, _) = run(akzo_nobel::setup(), Options::with_tolerances(1e-8, 1e-12));
    let (e4, e8) = (max_rel_err(&y4, &r), max_rel_err(&y8, &r));
    eprintln!("akzo e4 {e4:e} e8 {e8:e}");
    assert!(e4 / e8 >= 100.0, "error ratio {}", e4 / e8);
}

#[test]
fn heat_dae_exact_solution() {
    for n in [10usize, 100, 1000] {
        let s = heat1d::setup(n);
        let r = s.reference.clone().unwrap();
        let (y, st) = run(s, Options::with_tolerances(1e-6, 1e-10));
        let e = max_rel_err(&y, &r);
        eprintln!("heat N={n} rtol 1e-6: rel err {e:e} {st:?}");
        assert!(e <= 2e-6, "N={n}: max rel error {e:e}");
    }
    let s = heat1d::setup(100);
    let r = s.reference.clone().unwrap();
    let (y4, _) = run(s.clone(), Options::with_tolerances(1e-4, 1e-8));
    let (y8, _) = run(s, Options::with_tolerances(1e-8, 1e-12));
    let (e4, e8) = (max_rel_err(&y4, &r), max_rel_err(&y8, &r));
    eprintln!("heat e4 {e4:e} e8 {e8:e}");
    assert!(e4 / e8 >= 100.0, "error ratio {}", e4 / e8);
}

#[test]
fn heat_dae_with_algebraic_components_excluded_from_error_test() {
    let s = heat1d::setup(100);
    let r = s.reference.clone().unwrap();
    let mut o = Options::with_tolerances(1e-6, 1e-10);
    o.suppress_alg = true;
    let (y, _) = run(s, o);
    let e = max_rel_err(&y, &r);
    assert!(e <= 2e-6, "suppress_alg: max rel error {e:e}");
}
