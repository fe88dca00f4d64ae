//! End-to-end structural pipeline on the index-3 pendulum, as documented in docs/structure.md.

use t2t_structure::verify::*;
use t2t_structure::*;

#[test]
fn pendulum_pipeline() {
    let v = VarId;
    // x0 y1 vx2 vy3 F4 dx5 dy6 dvx7 dvy8
    let inc = Incidence::from_flagged_lists(
        9,
        [
            vec![(v(5), true), (v(2), true)],
            vec![(v(6), true), (v(3), true)],
            vec![(v(7), true), (v(0), false), (v(4), false)],
            vec![(v(8), true), (v(1), false), (v(4), false)],
            vec![(v(0), false), (v(1), false)],
        ],
    )
    .unwrap();
    let mut der = vec![None; 9];
    for (i, d) in der.iter_mut().enumerate().take(4) {
        *d = Some(v(5 + i as u32));
    }
    let p = pantelides(&inc, &der, &PantelidesOptions::default()).unwrap();
    verify_pantelides(&p).unwrap();
    assert_eq!(p.diff_count, vec![1, 1, 0, 0, 2]);
    let d = dummy_derivatives(&p, &[StatePriority::Default; 9]).unwrap();
    assert_eq!(d.states, vec![v(0), v(2)]);
    let mask = d.unknown_mask();
    let m = maximum_matching(
        &p.incidence,
        &MatchOptions {
            allowed_vars: Some(&mask),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(m.covers_all_eqs());
    let b = blt(&p.incidence, &m).unwrap();
    verify_blt(&p.incidence, &m, &b).unwrap();
    assert_eq!(b.block_sizes(), vec![1, 1, 1, 1, 5]);
    let big = b.block(4);
    let mut bv = big.vars.to_vec();
    bv.sort();
    assert_eq!(bv, vec![v(4), v(7), v(8), v(9), v(10)]);
    let t = tear(&p.incidence, big.eqs, big.vars).unwrap();
    verify_tearing(&p.incidence, big.eqs, big.vars, &t).unwrap();
    assert_eq!(t.tear_vars, vec![v(4)]);
    assert_eq!(t.residuals.len(), 1);
    assert_eq!(p.original_eq(t.residuals[0]), EqId(4));
    assert_eq!(p.eq_order(t.residuals[0]), 2);
}
