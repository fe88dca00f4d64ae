//! Tearing of an algebraic strong component (greedy Otter-Elmqvist / Carpanzano-style).

use rustc_hash::FxHashMap;

use crate::error::{Result, StructureError};
use crate::{EqId, Incidence, VarId};

/// Result of [`tear`]: solve the block by iterating on `tear_vars` with `residuals` as the
/// residual functions, computing everything else explicitly by `assignments` in order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TearingResult {
    /// Tear (iteration) variables, in the order they were chosen.
    pub tear_vars: Vec<VarId>,
    /// Residual equations, in the order they became fully determined.
    pub residuals: Vec<EqId>,
    /// `(eq, var)`: solve `eq` explicitly for `var`, in this order. Each uses only tear
    /// variables, variables assigned earlier and variables outside the block.
    pub assignments: Vec<(EqId, VarId)>,
}

/// Tear the block `(eqs, vars)` of `inc` (typically one BLT block; need not be square).
///
/// Greedy: causalize every equation left with exactly one unknown block variable for which it
/// is flagged `solvable`; when stuck, tear the unknown variable with the most occurrences in the
/// block (ties: earliest in `vars`), and continue. Equations whose block variables all become
/// known without being used for an assignment are residuals. A block with no solvable entries
/// is torn completely. Variables not in `vars` are treated as known.
///
/// Complexity `O(E_b + n_b log n_b)` for `E_b` entries in the block's rows (a hash map localises
/// ids, so cost does not depend on the size of the whole system).
pub fn tear(inc: &Incidence, eqs: &[EqId], vars: &[VarId]) -> Result<TearingResult> {
    let mut var_local: FxHashMap<VarId, u32> = FxHashMap::default();
    var_local.reserve(vars.len());
    for (j, &v) in vars.iter().enumerate() {
        inc.check_var(v)?;
        if var_local.insert(v, j as u32).is_some() {
            return Err(StructureError::InvalidBlock(format!("{v} listed twice")));
        }
    }
    let mut seen_eq: FxHashMap<EqId, ()> = FxHashMap::default();
    for &e in eqs {
        inc.check_eq(e)?;
        if seen_eq.insert(e, ()).is_some() {
            return Err(StructureError::InvalidBlock(format!("{e} listed twice")));
        }
    }
    let (ne, nv) = (eqs.len(), vars.len());
    // Local rows: (local var, solvable).
    let mut row_off = Vec::with_capacity(ne + 1);
    row_off.push(0u32);
    let mut row_ent: Vec<(u32, bool)> = Vec::new();
    let mut col_cnt = vec![0u32; nv + 1];
    for &e in eqs {
        for (v, s) in inc.entries(e) {
            if let Some(&j) = var_local.get(&v) {
                row_ent.push((j, s));
                col_cnt[j as usize + 1] += 1;
            }
        }
        row_off.push(row_ent.len() as u32);
    }
    for j in 0..nv {
        col_cnt[j + 1] += col_cnt[j];
    }
    let col_off = col_cnt.clone();
    let mut fill = col_cnt;
    let mut col_ent = vec![0u32; row_ent.len()];
    for i in 0..ne {
        for &(j, _) in &row_ent[row_off[i] as usize..row_off[i + 1] as usize] {
            col_ent[fill[j as usize] as usize] = i as u32;
            fill[j as usize] += 1;
        }
    }

    let mut unknown = vec![0u32; ne];
    for i in 0..ne {
        unknown[i] = row_off[i + 1] - row_off[i];
    }
    let mut done = vec![false; ne];
    let mut known = vec![false; nv];
    let mut out = TearingResult::default();
    let mut queue: std::collections::VecDeque<u32> = std::collections::VecDeque::new();
    for i in 0..ne {
        match unknown[i] {
            0 => {
                done[i] = true;
                out.residuals.push(eqs[i]);
            }
            1 => queue.push_back(i as u32),
            _ => {}
        }
    }
    // Tear order: most non-solvable occurrences first (the variable cannot be computed from
    // those equations anyway), then most occurrences, then block order. An equation is only
    // retired once at most one of its block variables is unknown, so for the still-unknown
    // variables these counts never change: a static order is exact.
    let mut nonsolv = vec![0u32; nv];
    for &(j, sol) in &row_ent {
        if !sol {
            nonsolv[j as usize] += 1;
        }
    }
    let mut tear_order: Vec<u32> = (0..nv as u32).collect();
    tear_order.sort_by_key(|&j| {
        let c = col_off[j as usize + 1] - col_off[j as usize];
        (
            std::cmp::Reverse(nonsolv[j as usize]),
            std::cmp::Reverse(c),
            j,
        )
    });
    let mut next_tear = 0usize;

    let mark_known = |j: u32,
                      known: &mut Vec<bool>,
                      unknown: &mut Vec<u32>,
                      done: &mut Vec<bool>,
                      queue: &mut std::collections::VecDeque<u32>,
                      out: &mut TearingResult| {
        known[j as usize] = true;
        for &i in &col_ent[col_off[j as usize] as usize..col_off[j as usize + 1] as usize] {
            let iu = i as usize;
            if done[iu] {
                continue;
            }
            unknown[iu] -= 1;
            match unknown[iu] {
                0 => {
                    done[iu] = true;
                    out.residuals.push(eqs[iu]);
                }
                1 => queue.push_back(i),
                _ => {}
            }
        }
    };

    loop {
        while let Some(i) = queue.pop_front() {
            let iu = i as usize;
            if done[iu] || unknown[iu] != 1 {
                continue;
            }
            let row = &row_ent[row_off[iu] as usize..row_off[iu + 1] as usize];
            let Some(&(j, solvable)) = row.iter().find(|(j, _)| !known[*j as usize]) else {
                continue;
            };
            if !solvable {
                continue; // wait until j is known some other way; then a residual
            }
            done[iu] = true;
            out.assignments.push((eqs[iu], vars[j as usize]));
            mark_known(j, &mut known, &mut unknown, &mut done, &mut queue, &mut out);
        }
        while next_tear < nv && known[tear_order[next_tear] as usize] {
            next_tear += 1;
        }
        if next_tear == nv {
            break;
        }
        let j = tear_order[next_tear];
        out.tear_vars.push(vars[j as usize]);
        mark_known(j, &mut known, &mut unknown, &mut done, &mut queue, &mut out);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::verify::verify_tearing;

    fn ids(n: u32) -> (Vec<EqId>, Vec<VarId>) {
        ((0..n).map(EqId).collect(), (0..n).map(VarId).collect())
    }

    #[test]
    fn mtk_tearing_chain() {
        // 0 = u1 - sin(u5); u2 - cos(u1); u3 - hypot(u1,u2); u4 - hypot(u2,u3); u5 - hypot(u4,u1)
        let v = VarId;
        let inc = Incidence::from_flagged_lists(
            5,
            [
                vec![(v(0), true), (v(4), false)],
                vec![(v(1), true), (v(0), false)],
                vec![(v(2), true), (v(0), false), (v(1), false)],
                vec![(v(3), true), (v(1), false), (v(2), false)],
                vec![(v(4), true), (v(3), false), (v(0), false)],
            ],
        )
        .unwrap();
        let (e, vs) = ids(5);
        let t = tear(&inc, &e, &vs).unwrap();
        verify_tearing(&inc, &e, &vs, &t).unwrap();
        assert_eq!(t.tear_vars, vec![VarId(0)]);
        assert_eq!(t.residuals, vec![EqId(0)]);
        assert_eq!(
            t.assignments,
            vec![
                (EqId(1), VarId(1)),
                (EqId(2), VarId(2)),
                (EqId(3), VarId(3)),
                (EqId(4), VarId(4))
            ]
        );
    }

    #[test]
    fn pendulum_acceleration_block_one_tear() {
        // Index-reduced pendulum, acceleration-level block: e2: dvx = -x F ; e3: dvy = -y F - g ;
        // e6: d2/dt2 constraint (linear in ddx, ddy with coefficients x, y) ; e7: ddx = dvx ;
        // e8: ddy = dvy.  Block vars ddx=v9, ddy=v10, dvy=v8, F=v4, dvx=v7 (known: x,y,dx,dy).
        let v = VarId;
        let mut rows = vec![Vec::new(); 9];
        rows[2] = vec![(v(7), true), (v(0), false), (v(4), false)];
        rows[3] = vec![(v(8), true), (v(1), false), (v(4), false)];
        rows[6] = vec![
            (v(0), false),
            (v(1), false),
            (v(5), false),
            (v(6), false),
            (v(9), false),
            (v(10), false),
        ];
        rows[7] = vec![(v(5), false), (v(2), false), (v(9), true), (v(7), true)];
        rows[8] = vec![(v(6), false), (v(3), false), (v(10), true), (v(8), true)];
        let inc = Incidence::from_flagged_lists(11, &rows).unwrap();
        let eqs = [EqId(7), EqId(6), EqId(8), EqId(3), EqId(2)];
        let vars = [v(9), v(10), v(8), v(4), v(7)];
        let t = tear(&inc, &eqs, &vars).unwrap();
        verify_tearing(&inc, &eqs, &vars, &t).unwrap();
        assert_eq!(t.tear_vars, vec![v(4)]);
        assert_eq!(t.residuals, vec![EqId(6)]);
        assert_eq!(t.assignments.len(), 4);
    }

    #[test]
    fn nothing_solvable_tears_everything() {
        let inc = Incidence::from_u32_lists(3, &[&[0, 1, 2], &[0, 1], &[1, 2]]).unwrap();
        let (e, vs) = ids(3);
        let t = tear(&inc, &e, &vs).unwrap();
        verify_tearing(&inc, &e, &vs, &t).unwrap();
        assert_eq!(t.tear_vars.len(), 3);
        assert_eq!(t.residuals.len(), 3);
        assert!(t.assignments.is_empty());
        assert_eq!(t.tear_vars[0], VarId(1)); // highest incidence first
    }

    #[test]
    fn triangular_needs_no_tearing() {
        let v = VarId;
        let inc = Incidence::from_flagged_lists(
            3,
            [
                vec![(v(0), true)],
                vec![(v(0), false), (v(1), true)],
                vec![(v(1), false), (v(2), true)],
            ],
        )
        .unwrap();
        let (e, vs) = ids(3);
        let t = tear(&inc, &e, &vs).unwrap();
        verify_tearing(&inc, &e, &vs, &t).unwrap();
        assert!(t.tear_vars.is_empty() && t.residuals.is_empty());
        assert_eq!(t.assignments.len(), 3);
    }

    #[test]
    fn blt_block_of_mtk_1358() {
        // v1 = sin(2 pi t); v1 - v2 = i1; v2 = i2; i1 = i2 -- all linear, unit coefficients.
        let v = VarId;
        let inc = Incidence::from_flagged_lists(
            4,
            [
                vec![(v(0), true)],
                vec![(v(0), true), (v(1), true), (v(2), true)],
                vec![(v(1), true), (v(3), true)],
                vec![(v(2), true), (v(3), true)],
            ],
        )
        .unwrap();
        let m = crate::maximum_matching(&inc, &Default::default()).unwrap();
        let b = crate::blt(&inc, &m).unwrap();
        let big = b.block(1);
        let t = tear(&inc, big.eqs, big.vars).unwrap();
        verify_tearing(&inc, big.eqs, big.vars, &t).unwrap();
        assert_eq!(t.tear_vars.len(), 1);
        assert_eq!(t.residuals.len(), 1);
        assert_eq!(t.assignments.len(), 2);
    }

    #[test]
    fn verifier_catches_bad_results() {
        let v = VarId;
        let inc = Incidence::from_flagged_lists(
            2,
            [
                vec![(v(0), true), (v(1), false)],
                vec![(v(1), true), (v(0), true)],
            ],
        )
        .unwrap();
        let (e, vs) = ids(2);
        let good = tear(&inc, &e, &vs).unwrap();
        verify_tearing(&inc, &e, &vs, &good).unwrap();
        // Assignment order violating causality.
        let bad = TearingResult {
            tear_vars: vec![],
            residuals: vec![],
            assignments: vec![(EqId(0), VarId(0)), (EqId(1), VarId(1))],
        };
        assert!(verify_tearing(&inc, &e, &vs, &bad).is_err());
        // Non-solvable assignment.
        let bad = TearingResult {
            tear_vars: vec![VarId(0)],
            residuals: vec![EqId(1)],
            assignments: vec![(EqId(0), VarId(1))],
        };
        assert!(verify_tearing(&inc, &e, &vs, &bad).is_err());
        // Variable never determined.
        let bad = TearingResult {
            tear_vars: vec![VarId(1)],
            residuals: vec![EqId(0), EqId(1)],
            assignments: vec![],
        };
        assert!(verify_tearing(&inc, &e, &vs, &bad).is_err());
    }

    #[test]
    fn invalid_blocks_rejected() {
        let inc = Incidence::from_u32_lists(2, &[&[0, 1]]).unwrap();
        assert!(tear(&inc, &[EqId(0), EqId(0)], &[VarId(0)]).is_err());
        assert!(tear(&inc, &[EqId(0)], &[VarId(0), VarId(0)]).is_err());
        assert!(tear(&inc, &[EqId(3)], &[VarId(0)]).is_err());
        assert!(tear(&inc, &[EqId(0)], &[VarId(7)]).is_err());
    }
}
