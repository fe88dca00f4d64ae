//! Scale tests: matching + BLT on a 1e6-equation chain and a 1e5-node grid must run in seconds
//! even in the debug (opt-level 1) profile, and must not overflow the stack.

use std::time::{Duration, Instant};
use t2t_structure::verify::{verify_blt, verify_matching};
use t2t_structure::*;

#[test]
fn chain_1e6_long_augmenting_path() {
    let n: u32 = 1_000_000;
    // e_i: {v_i, v_{i+1}} for i < n-1; e_{n-1}: {v_0}. Greedy matches e_i - v_i for all i < n-1,
    // so e_{n-1} needs a single augmenting path of length n; the dependency graph is then a
    // chain of n singleton blocks (deep DFS for Tarjan).
    let t0 = Instant::now();
    let mut b = IncidenceBuilder::new(n as usize).unwrap();
    for i in 0..n - 1 {
        b.push_eq(&[VarId(i), VarId(i + 1)]).unwrap();
    }
    b.push_eq(&[VarId(0)]).unwrap();
    let inc = b.finish();
    let m = maximum_matching(&inc, &MatchOptions::default()).unwrap();
    assert!(m.is_perfect());
    assert_eq!(m.var_of(EqId(n - 1)), Some(VarId(0)));
    assert_eq!(m.var_of(EqId(0)), Some(VarId(1)));
    let blt = blt(&inc, &m).unwrap();
    assert_eq!(blt.n_blocks(), n as usize);
    assert_eq!(blt.block(0).eqs, &[EqId(n - 1)]);
    assert_eq!(blt.block(1).eqs, &[EqId(0)]);
    let elapsed = t0.elapsed();
    verify_matching(&inc, &m).unwrap();
    verify_blt(&inc, &m, &blt).unwrap();
    assert!(elapsed < Duration::from_secs(10), "took {elapsed:?}");
}

#[test]
fn grid_1e5_single_block() {
    let side: u32 = 317; // ~1e5 nodes
    let id = |r: u32, c: u32| r * side + c;
    let t0 = Instant::now();
    let mut b = IncidenceBuilder::new((side * side) as usize).unwrap();
    let mut row = Vec::with_capacity(5);
    for r in 0..side {
        for c in 0..side {
            row.clear();
            // Neighbours first so the greedy start is not trivially the diagonal.
            if r > 0 {
                row.push(VarId(id(r - 1, c)));
            }
            if c > 0 {
                row.push(VarId(id(r, c - 1)));
            }
            if c + 1 < side {
                row.push(VarId(id(r, c + 1)));
            }
            if r + 1 < side {
                row.push(VarId(id(r + 1, c)));
            }
            row.push(VarId(id(r, c)));
            b.push_eq(&row).unwrap();
        }
    }
    let inc = b.finish();
    let m = maximum_matching(&inc, &MatchOptions::default()).unwrap();
    assert!(m.is_perfect());
    let blt = blt(&inc, &m).unwrap();
    let elapsed = t0.elapsed();
    verify_blt(&inc, &m, &blt).unwrap();
    // A connected grid Laplacian-like pattern is one strongly connected block.
    assert_eq!(blt.n_blocks(), 1);
    assert!(elapsed < Duration::from_secs(10), "took {elapsed:?}");
}

/// Many independent index-3 pendulums through Pantelides and dummy derivatives.
#[test]
fn pendulums_20k_pantelides_and_dummy() {
    let k: u32 = 20_000;
    let t0 = Instant::now();
    let mut b = IncidenceBuilder::new(9 * k as usize).unwrap();
    let mut der = vec![None; 9 * k as usize];
    for p in 0..k {
        let o = 9 * p;
        let v = |i: u32| VarId(o + i);
        // x0 y1 vx2 vy3 F4 dx5 dy6 dvx7 dvy8
        b.push_eq_flags(&[(v(5), true), (v(2), true)]).unwrap();
        b.push_eq_flags(&[(v(6), true), (v(3), true)]).unwrap();
        b.push_eq_flags(&[(v(7), true), (v(0), false), (v(4), false)])
            .unwrap();
        b.push_eq_flags(&[(v(8), true), (v(1), false), (v(4), false)])
            .unwrap();
        b.push_eq(&[v(0), v(1)]).unwrap();
        for i in 0..4 {
            der[(o + i) as usize] = Some(v(5 + i));
        }
    }
    let inc = b.finish();
    let r = pantelides(&inc, &der, &PantelidesOptions::default()).unwrap();
    assert_eq!(r.incidence.n_eqs(), 9 * k as usize);
    let d = dummy_derivatives(&r, &vec![StatePriority::Default; 9 * k as usize]).unwrap();
    assert_eq!(d.states.len(), 2 * k as usize);
    let elapsed = t0.elapsed();
    t2t_structure::verify::verify_pantelides(&r).unwrap();
    assert!(elapsed < Duration::from_secs(10), "took {elapsed:?}");
}

/// A 2e5-state index-1 ODE chain: Pantelides must do no differentiation and stay linear.
#[test]
fn ode_chain_2e5_pantelides() {
    let n: u32 = 200_000;
    // vars x_i = i, dx_i = n + i ; eq i: dx_i = f(x_i, x_{i+1}).
    let mut b = IncidenceBuilder::new(2 * n as usize).unwrap();
    let mut der = vec![None; 2 * n as usize];
    for i in 0..n {
        let mut row = vec![VarId(n + i), VarId(i)];
        if i + 1 < n {
            row.push(VarId(i + 1));
        }
        b.push_eq(&row).unwrap();
        der[i as usize] = Some(VarId(n + i));
    }
    let inc = b.finish();
    let t0 = Instant::now();
    let r = pantelides(&inc, &der, &PantelidesOptions::default()).unwrap();
    assert!(r.diff_count.iter().all(|&c| c == 0));
    assert!(t0.elapsed() < Duration::from_secs(10));
}

/// Tearing a ~1e5 grid block (each equation solvable only for its own variable).
#[test]
fn grid_1e5_tearing() {
    let side: u32 = 317;
    let id = |r: u32, c: u32| r * side + c;
    let mut b = IncidenceBuilder::new((side * side) as usize).unwrap();
    let mut row = Vec::with_capacity(5);
    for r in 0..side {
        for c in 0..side {
            row.clear();
            row.push((VarId(id(r, c)), true));
            if r > 0 {
                row.push((VarId(id(r - 1, c)), false));
            }
            if c > 0 {
                row.push((VarId(id(r, c - 1)), false));
            }
            if c + 1 < side {
                row.push((VarId(id(r, c + 1)), false));
            }
            if r + 1 < side {
                row.push((VarId(id(r + 1, c)), false));
            }
            b.push_eq_flags(&row).unwrap();
        }
    }
    let inc = b.finish();
    let eqs: Vec<EqId> = inc.eqs().collect();
    let vars: Vec<VarId> = (0..inc.n_vars() as u32).map(VarId).collect();
    let t0 = Instant::now();
    let t = tear(&inc, &eqs, &vars).unwrap();
    let elapsed = t0.elapsed();
    t2t_structure::verify::verify_tearing(&inc, &eqs, &vars, &t).unwrap();
    assert_eq!(t.tear_vars.len(), t.residuals.len());
    assert!(t.tear_vars.len() < vars.len());
    assert!(elapsed < Duration::from_secs(10), "took {elapsed:?}");
}
