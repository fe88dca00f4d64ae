//! 1-D Brusselator (Hairer & Wanner II, Sec. IV.1 constants; same definition as R deTestSet's
//! `brusselator1D` example): small N against an independent scipy Radau reference
//! (tests/data/brusselator_reference.py, rtol 1e-12), large N runs and behaves.

mod common;

use common::*;
use t2t_solve::problems::brusselator1d;
use t2t_solve::{LinearSolverKind, Options};

fn reference_n20() -> Vec<f64> {
    include_str!("data/brusselator_n20_t10.txt")
        .lines()
        .map(|l| l.trim().parse::<f64>().unwrap())
        .collect()
}

#[test]
fn brusselator_n20_matches_radau_reference() {
    let r = reference_n20();
    assert_eq!(r.len(), 40);
    let mut errs = Vec::new();
    for rtol in [1e-4, 1e-6, 1e-8] {
        for kind in [LinearSolverKind::Dense, LinearSolverKind::Sparse] {
            let mut o = Options::with_tolerances(rtol, rtol * 1e-2);
            o.linear_solver = kind;
            let (y, st) = run(brusselator1d::setup(20), o);
            let e = max_abs_err(&y, &r);
            eprintln!(
                "bruss N=20 rtol {rtol:e} {kind:?}: err {e:e} steps {}",
                st.steps
            );
            if kind == LinearSolverKind::Sparse {
                errs.push(e);
            }
        }
    }
    assert!(errs[1] <= 1e-4, "rtol 1e-6 error {:e}", errs[1]);
    assert!(
        errs[0] / errs[2] >= 100.0,
        "error ratio {}",
        errs[0] / errs[2]
    );
}

#[test]
fn brusselator_n10000_runs_and_stays_bounded() {
    let s = brusselator1d::setup(10_000);
    let (y, st) = run(s, Options::with_tolerances(1e-6, 1e-8));
    eprintln!("bruss N=1e4: {st:?}");
    assert!(y.iter().all(|v| v.is_finite() && *v > 0.0 && *v < 10.0));
    // The solution is smooth in x: compare with the N=20 reference by interpolation at its
    // grid points (discretization error O(h^2) on the coarse grid dominates).
    let r = reference_n20();
    let n = 10_000usize;
    for k in 0..20 {
        let x = (k as f64 + 1.0) / 21.0;
        let pos = x * (n as f64 + 1.0) - 1.0;
        let i = pos.floor() as usize;
        let w = pos - i as f64;
        let u = (1.0 - w) * y[2 * i] + w * y[2 * i + 2];
        assert!(
            (u - r[2 * k]).abs() < 0.05,
            "u at x={x}: {u} vs coarse {}",
            r[2 * k]
        );
    }
    assert!(st.steps < 2000);
}
