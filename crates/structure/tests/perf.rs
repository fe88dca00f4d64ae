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
