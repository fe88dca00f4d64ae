//! Randomised property tests on small systems: no panics, verifiers pass, documented
//! guarantees hold.

use t2t_structure::verify::*;
use t2t_structure::*;

fn lcg(s: &mut u64) -> u32 {
    *s = s
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*s >> 33) as u32
}

fn random_inc(s: &mut u64, ne: usize, nv: usize, max_row: u32) -> Incidence {
    let rows: Vec<Vec<(VarId, bool)>> = (0..ne)
        .map(|_| {
            let k = lcg(s) % (max_row + 1);
            (0..k)
                .map(|_| (VarId(lcg(s) % nv as u32), lcg(s) % 2 == 0))
                .collect()
        })
        .collect();
    Incidence::from_flagged_lists(nv, &rows).unwrap()
}

#[test]
fn dm_partitions_and_offending_sets() {
    let mut s = 99u64;
    for _ in 0..500 {
        let ne = (lcg(&mut s) % 10) as usize;
        let nv = (lcg(&mut s) % 10) as usize + 1;
        let inc = random_inc(&mut s, ne, nv, 3);
        let m = maximum_matching(&inc, &MatchOptions::default()).unwrap();
        verify_maximum(&inc, &m, None).unwrap();
        let d = dulmage_mendelsohn(&inc, &m, None).unwrap();
        // Partition of equations and variables.
        let mut all_e: Vec<EqId> = [&d.over_eqs[..], &d.under_eqs, &d.well_eqs].concat();
        all_e.sort();
        assert_eq!(all_e, inc.eqs().collect::<Vec<_>>());
        let mut all_v: Vec<VarId> = [&d.over_vars[..], &d.under_vars, &d.well_vars].concat();
        all_v.sort();
        assert_eq!(all_v, (0..nv as u32).map(VarId).collect::<Vec<_>>());
        // Sizes: over has more eqs than vars, under more vars than eqs, well is square.
        assert_eq!(
            d.over_eqs.len() - d.over_vars.len(),
            m.unmatched_eqs().len()
        );
        assert_eq!(
            d.under_vars.len() - d.under_eqs.len(),
            m.unmatched_vars().len()
        );
        assert_eq!(d.well_eqs.len(), d.well_vars.len());
        // Over-determined equations contain only over-determined variables (Hall violation).
        for &e in &d.over_eqs {
            for v in inc.vars(e) {
                assert!(d.over_vars.contains(v));
            }
        }
        if let Some(o) = smallest_offending_subset(&inc, &m, None).unwrap() {
            match o.kind {
                OffendingKind::OverDetermined => {
                    assert_eq!(o.eqs.len(), o.vars.len() + 1);
                    for &e in &o.eqs {
                        for v in inc.vars(e) {
                            assert!(o.vars.contains(v));
                        }
                    }
                }
                OffendingKind::UnderDetermined => {
                    assert_eq!(o.vars.len(), o.eqs.len() + 1);
                    let t = inc.transpose();
                    for &v in &o.vars {
                        for e in t.eqs(v) {
                            assert!(o.eqs.contains(e));
                        }
                    }
                }
            }
        } else {
            assert!(d.is_well_determined());
        }
        if m.covers_all_eqs() {
            let b = blt(&inc, &m).unwrap();
            verify_blt(&inc, &m, &b).unwrap();
            for bl in b.blocks() {
                let t = tear(&inc, bl.eqs, bl.vars).unwrap();
                verify_tearing(&inc, bl.eqs, bl.vars, &t).unwrap();
            }
        }
    }
}

#[test]
fn pantelides_terminates_iff_precheck_passes() {
    let mut s = 5u64;
    let mut ok = 0;
    let mut reduced = 0;
    for _ in 0..2000 {
        // nb base variables; the first nd of them have an (original) derivative variable.
        let nb = (lcg(&mut s) % 5) as usize + 1;
        let nd = (lcg(&mut s) as usize) % (nb + 1);
        let nv = nb + nd;
        let mut der = vec![None; nv];
        for (i, d) in der.iter_mut().enumerate().take(nd) {
            *d = Some(VarId((nb + i) as u32));
        }
        let ne = nb; // square in unknowns: highest derivatives = nb
        let inc = random_inc(&mut s, ne, nv, 3);
        match pantelides(&inc, &der, &PantelidesOptions::default()) {
            Ok(r) => {
                ok += 1;
                verify_pantelides(&r).unwrap();
                if r.diff_count.iter().any(|&c| c > 0) {
                    reduced += 1;
                }
                let d = dummy_derivatives(&r, &vec![StatePriority::Default; nv]).unwrap();
                let rows: usize = d.levels.iter().map(|l| l.eqs.len()).sum();
                assert_eq!(rows, d.dummies.len());
                // The index-reduced system (all equations, all non-state variables) is square
                // and structurally nonsingular.
                let mask = d.unknown_mask();
                assert_eq!(mask.iter().filter(|&&u| u).count(), r.incidence.n_eqs());
                let m = maximum_matching(
                    &r.incidence,
                    &MatchOptions {
                        allowed_vars: Some(&mask),
                        ..Default::default()
                    },
                )
                .unwrap();
                assert!(m.covers_all_eqs());
                // Each highest eq is matched to a highest var.
                for e in r.highest_eqs() {
                    let v = r.matching.var_of(e).unwrap();
                    assert!(r.der_of[v.idx()].is_none());
                }
            }
            Err(StructureError::StructurallySingular { eqs, vars }) => {
                assert_eq!(eqs.len(), vars.len() + 1);
            }
            Err(e) => panic!("unexpected error {e:?}"),
        }
    }
    assert!(ok > 100, "too few solvable samples: {ok}");
    assert!(reduced > 20, "too few index reductions: {reduced}");
}
