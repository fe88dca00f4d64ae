//! Dummy-derivative static state selection (Mattsson & Söderlind 1993), structural version.

use rustc_hash::FxHashMap;

use crate::error::{Result, StructureError};
use crate::{EqId, PantelidesResult, VarId};

/// Per-variable state preference, like Modelica's `StateSelect`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub enum StatePriority {
    /// Must not be a state: its derivative must become a dummy derivative.
    Never,
    /// Prefer not to be a state: its derivative is made dummy first.
    Avoid,
    /// No preference.
    #[default]
    Default,
    /// Prefer to be a state: its derivative is made dummy last.
    Prefer,
    /// Must be a state: its derivative is never made dummy.
    Always,
}

/// The selection made at one differentiation level.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LevelChoice {
    /// Level, 1 = highest differentiation order.
    pub level: u32,
    /// Differentiated equations of this level (rows), ascending.
    pub eqs: Vec<EqId>,
    /// Candidate derivative variables (columns), in the order they were tried.
    pub candidates: Vec<VarId>,
    /// The chosen dummy derivatives (`eqs.len()` of them), ascending.
    pub selected: Vec<VarId>,
}

/// Result of [`dummy_derivatives`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DummyDerivatives {
    /// Variables that become dummy (algebraic) derivatives, ascending.
    pub dummies: Vec<VarId>,
    /// `is_dummy[v]` over all variables of the Pantelides result.
    pub is_dummy: Vec<bool>,
    /// The states: non-dummy variables whose derivative exists and is not dummy, ascending.
    pub states: Vec<VarId>,
    /// Per-level record, level 1 first.
    pub levels: Vec<LevelChoice>,
}

impl DummyDerivatives {
    /// Unknown mask of the index-reduced system: every variable except the states (dummy
    /// derivatives, derivatives of states and algebraic variables are unknowns). Together with
    /// *all* equations of the Pantelides result (original and differentiated) this is the
    /// square, structurally nonsingular system the compiler sorts with matching + BLT; pass it
    /// as `MatchOptions::allowed_vars`. `O(n)`.
    pub fn unknown_mask(&self) -> Vec<bool> {
        let mut m = vec![true; self.is_dummy.len()];
        for s in &self.states {
            m[s.idx()] = false;
        }
        m
    }
}

/// Dummy derivatives with no numeric check. See [`dummy_derivatives_checked`].
pub fn dummy_derivatives(
    p: &PantelidesResult,
    priority: &[StatePriority],
) -> Result<DummyDerivatives> {
    dummy_derivatives_checked(p, priority, |_| true)
}

/// Dummy-derivative state selection on a Pantelides result.
///
/// Level 1: rows = highest-order equations that are derivatives of other equations; columns =
/// highest-derivative variables that are derivatives. Select `rows` columns that admit a
/// matching (structurally nonsingular square subset, the structural analogue of MS's
/// nonsingular `M_i`); they become dummy derivatives. Level `i+1`: rows = antiderivatives of
/// level-`i` rows that are themselves derivatives; columns = antiderivatives of the level-`i`
/// selection that are themselves derivatives. Repeat until no rows remain.
///
/// `priority` is indexed by variable; it may cover only the original variables, new
/// (Pantelides-created) variables inherit from the variable they are the derivative of. A
/// candidate `der(x)` is ranked by `x`'s priority (making it dummy means `x` is not a state):
/// `Never`, `Avoid`, `Default`, `Prefer` in that order, `Always` excluded; ties go to the
/// highest variable id (keeps original variables and lower derivatives as states, and the
/// first-declared of otherwise equal variables). Selection is the matroid greedy algorithm on
/// the transversal matroid, so it is the lexicographically best structurally valid choice.
///
/// `accept` is called with each level's structural choice; returning `false` means the caller's
/// numeric check (Jacobian) finds it unusable, i.e. dynamic state selection is needed, and yields
/// `DynamicStateSelection`. `StateSelection` is returned if no structurally valid choice
/// honours the priorities (`Always` variables would have to lose their state, or a `Never`
/// variable would end up a state).
///
/// Complexity: per level `O(C * E_l)` worst case for `C` candidates and `E_l` entries in the
/// level's rows (one augmenting search per candidate, stopped once all rows are covered);
/// levels are small (differentiated constraint equations), so this is near-linear overall.
pub fn dummy_derivatives_checked<F>(
    p: &PantelidesResult,
    priority: &[StatePriority],
    mut accept: F,
) -> Result<DummyDerivatives>
where
    F: FnMut(&LevelChoice) -> bool,
{
    crate::verify::verify_pantelides(p)?;
    let nv = p.der_of.len();
    if priority.len() != p.n_orig_vars && priority.len() != nv {
        return Err(StructureError::LengthMismatch {
            what: "priority",
            expected: p.n_orig_vars,
            got: priority.len(),
        });
    }
    let prio = |v: VarId| -> StatePriority {
        let mut cur = v;
        loop {
            if let Some(&q) = priority.get(cur.idx()) {
                return q;
            }
            match p.anti_der[cur.idx()] {
                Some(a) => cur = a,
                None => return StatePriority::Default,
            }
        }
    };
    let inc = &p.incidence;
    let mut is_dummy = vec![false; nv];
    let mut levels = Vec::new();

    let mut rows: Vec<EqId> = p
        .highest_eqs()
        .into_iter()
        .filter(|e| p.eq_anti[e.idx()].is_some())
        .collect();
    let mut cand_set: Vec<VarId> = {
        let mut c: Vec<VarId> = rows
            .iter()
            .flat_map(|&e| inc.vars(e).iter().copied())
            .filter(|v| p.der_of[v.idx()].is_none() && p.anti_der[v.idx()].is_some())
            .collect();
        c.sort_unstable();
        c.dedup();
        c
    };
    let mut level = 1u32;
    while !rows.is_empty() {
        // Rank candidates.
        let mut excluded_always = Vec::new();
        let mut cands: Vec<VarId> = Vec::with_capacity(cand_set.len());
        for &z in &cand_set {
            let owner = p.anti_der[z.idx()].unwrap_or(z);
            if prio(owner) == StatePriority::Always {
                excluded_always.push(z);
            } else {
                cands.push(z);
            }
        }
        cands.sort_by_key(|&z| {
            let owner = p.anti_der[z.idx()].unwrap_or(z);
            (prio(owner), std::cmp::Reverse(z))
        });
        let selected = select_columns(p, &rows, &cands);
        if selected.len() < rows.len() {
            let reason = if excluded_always.is_empty() {
                "no structurally nonsingular choice of dummy derivatives"
            } else {
                "StateSelect.always variables would have to lose their state"
            };
            let mut vars = cand_set.clone();
            vars.sort_unstable();
            return Err(StructureError::StateSelection {
                reason,
                eqs: rows.clone(),
                vars,
            });
        }
        let mut sel_sorted = selected.clone();
        sel_sorted.sort_unstable();
        let choice = LevelChoice {
            level,
            eqs: rows.clone(),
            candidates: cands.clone(),
            selected: sel_sorted,
        };
        if !accept(&choice) {
            return Err(StructureError::DynamicStateSelection {
                eqs: choice.eqs,
                candidates: choice.candidates,
                chosen: choice.selected,
            });
        }
        for &z in &choice.selected {
            is_dummy[z.idx()] = true;
        }
        // Next level.
        rows = rows
            .iter()
            .filter_map(|e| p.eq_anti[e.idx()])
            .filter(|a| p.eq_anti[a.idx()].is_some())
            .collect();
        rows.sort_unstable();
        cand_set = choice
            .selected
            .iter()
            .filter_map(|z| p.anti_der[z.idx()])
            .filter(|a| p.anti_der[a.idx()].is_some())
            .collect();
        cand_set.sort_unstable();
        levels.push(choice);
        level += 1;
    }

    let dummies: Vec<VarId> = (0..nv)
        .filter(|&v| is_dummy[v])
        .map(VarId::from_idx)
        .collect();
    let states: Vec<VarId> = (0..nv)
        .filter(|&v| !is_dummy[v] && p.der_of[v].is_some_and(|d| !is_dummy[d.idx()]))
        .map(VarId::from_idx)
        .collect();
    let never: Vec<VarId> = states
        .iter()
        .copied()
        .filter(|&s| prio(s) == StatePriority::Never)
        .collect();
    if !never.is_empty() {
        return Err(StructureError::StateSelection {
            reason: "StateSelect.never variables would have to be states",
            eqs: Vec::new(),
            vars: never,
        });
    }
    Ok(DummyDerivatives {
        dummies,
        is_dummy,
        states,
        levels,
    })
}

/// Matroid greedy: try columns in order, keep a column iff an augmenting path from it to a free
/// row exists among the kept columns. Returns kept columns (in order tried).
fn select_columns(p: &PantelidesResult, rows: &[EqId], cands: &[VarId]) -> Vec<VarId> {
    let inc = &p.incidence;
    let col_of: FxHashMap<VarId, usize> = cands.iter().enumerate().map(|(i, &v)| (v, i)).collect();
    // Column -> rows (local indices).
    let mut col_rows: Vec<Vec<u32>> = vec![Vec::new(); cands.len()];
    for (r, &e) in rows.iter().enumerate() {
        for v in inc.vars(e) {
            if let Some(&c) = col_of.get(v) {
                col_rows[c].push(r as u32);
            }
        }
    }
    let mut row_match: Vec<Option<usize>> = vec![None; rows.len()];
    let mut row_seen = vec![0u32; rows.len()];
    let mut gen = 0u32;
    let mut kept = Vec::new();
    let mut matched = 0usize;
    // DFS stack of (column, position in its row list); path rows recorded per level.
    let mut stack: Vec<(usize, usize)> = Vec::new();
    let mut path_rows: Vec<u32> = Vec::new();
    for (c0, &cand) in cands.iter().enumerate() {
        if matched == rows.len() {
            break;
        }
        gen += 1;
        stack.clear();
        path_rows.clear();
        stack.push((c0, 0));
        let mut found: Option<u32> = None;
        while let Some(&mut (c, ref mut pos)) = stack.last_mut() {
            let mut next = None;
            while *pos < col_rows[c].len() {
                let r = col_rows[c][*pos];
                *pos += 1;
                if row_seen[r as usize] == gen {
                    continue;
                }
                row_seen[r as usize] = gen;
                match row_match[r as usize] {
                    None => {
                        found = Some(r);
                        break;
                    }
                    Some(c2) => {
                        next = Some((r, c2));
                        break;
                    }
                }
            }
            if found.is_some() {
                break;
            }
            match next {
                Some((r, c2)) => {
                    path_rows.push(r);
                    stack.push((c2, 0));
                }
                None => {
                    stack.pop();
                    path_rows.pop();
                }
            }
        }
        if let Some(r) = found {
            // path_rows[i] links stack[i] to stack[i+1] (it was stack[i+1]'s row): shift every
            // column on the path one row along; the top takes the free row `r`.
            let top = stack.len() - 1;
            for i in 0..=top {
                let c = stack[i].0;
                let row = if i == top { r } else { path_rows[i] };
                row_match[row as usize] = Some(c);
            }
            matched += 1;
            kept.push(cand);
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pantelides::tests::pendulum;
    use crate::{pantelides, PantelidesOptions};

    fn pend() -> PantelidesResult {
        let (inc, der) = pendulum();
        pantelides(&inc, &der, &PantelidesOptions::default()).unwrap()
    }

    const DEF: StatePriority = StatePriority::Default;

    #[test]
    fn pendulum_default_states_x_vx() {
        let p = pend();
        let d = dummy_derivatives(&p, &[DEF; 9]).unwrap();
        assert_eq!(d.levels.len(), 2);
        assert_eq!(d.levels[0].eqs.len(), 3);
        // Level 1: der(dy), der(dx), der(vy) dummy; level 2: dy dummy.
        assert_eq!(d.levels[0].selected, vec![VarId(8), VarId(9), VarId(10)]);
        assert_eq!(d.levels[1].selected, vec![VarId(6)]);
        assert_eq!(d.states, vec![VarId(0), VarId(2)]);
        assert_eq!(d.dummies, vec![VarId(6), VarId(8), VarId(9), VarId(10)]);
    }

    #[test]
    fn pendulum_index1_system_is_sortable() {
        let p = pend();
        let d = dummy_derivatives(&p, &[DEF; 9]).unwrap();
        let mask = d.unknown_mask();
        assert_eq!(mask.iter().filter(|&&u| u).count(), p.incidence.n_eqs());
        let m = crate::maximum_matching(
            &p.incidence,
            &crate::MatchOptions {
                allowed_vars: Some(&mask),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(m.covers_all_eqs());
        let b = crate::blt(&p.incidence, &m).unwrap();
        crate::verify::verify_blt(&p.incidence, &m, &b).unwrap();
    }

    #[test]
    fn pendulum_prefer_y_vy() {
        let p = pend();
        let mut pr = [DEF; 9];
        pr[1] = StatePriority::Prefer;
        pr[3] = StatePriority::Prefer;
        let d = dummy_derivatives(&p, &pr).unwrap();
        assert_eq!(d.states, vec![VarId(1), VarId(3)]);
        // Avoid on x, vx gives the same.
        let mut pr = [DEF; 9];
        pr[0] = StatePriority::Avoid;
        pr[2] = StatePriority::Avoid;
        let d2 = dummy_derivatives(&p, &pr).unwrap();
        assert_eq!(d2.states, vec![VarId(1), VarId(3)]);
    }

    #[test]
    fn pendulum_always_conflict() {
        let p = pend();
        let mut pr = [DEF; 9];
        pr[0] = StatePriority::Always;
        pr[1] = StatePriority::Always;
        match dummy_derivatives(&p, &pr) {
            Err(StructureError::StateSelection { vars, .. }) => {
                assert_eq!(vars, vec![VarId(5), VarId(6)]);
            }
            other => panic!("expected StateSelection, got {other:?}"),
        }
    }

    #[test]
    fn never_state_is_error() {
        // Plain ODE x' = -x: nothing differentiated, x is a state; Never on x is unsatisfiable.
        let inc = crate::Incidence::from_u32_lists(2, &[&[1, 0]]).unwrap();
        let p = pantelides(&inc, &[Some(VarId(1)), None], &PantelidesOptions::default()).unwrap();
        let d = dummy_derivatives(&p, &[DEF, DEF]).unwrap();
        assert_eq!(d.states, vec![VarId(0)]);
        assert!(d.dummies.is_empty());
        assert!(matches!(
            dummy_derivatives(&p, &[StatePriority::Never, DEF]),
            Err(StructureError::StateSelection { .. })
        ));
    }

    #[test]
    fn dynamic_selection_flag() {
        let p = pend();
        let e = dummy_derivatives_checked(&p, &[DEF; 9], |c| c.level < 2);
        match e {
            Err(StructureError::DynamicStateSelection { candidates, .. }) => {
                assert_eq!(candidates, vec![VarId(6), VarId(5)]);
            }
            other => panic!("expected DynamicStateSelection, got {other:?}"),
        }
    }

    #[test]
    fn priority_length_checked() {
        let p = pend();
        assert!(dummy_derivatives(&p, &[DEF; 3]).is_err());
        // Full-length (all variables) priorities are accepted too.
        assert!(dummy_derivatives(&p, &[DEF; 11]).is_ok());
    }
}
