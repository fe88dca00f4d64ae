//! Dulmage-Mendelsohn decomposition and small offending subsets for diagnostics.

use crate::error::{Result, StructureError};
use crate::incidence::Transpose;
use crate::{EqId, Incidence, Matching, VarId};

/// Coarse Dulmage-Mendelsohn decomposition of a system with respect to a maximum matching.
/// All lists are ascending.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct DmDecomposition {
    /// Equations reachable by alternating paths from unmatched equations (over-determined).
    pub over_eqs: Vec<EqId>,
    /// Variables on those paths (all matched, to over-determined equations).
    pub over_vars: Vec<VarId>,
    /// Equations reachable by alternating paths from unmatched variables (under-determined).
    pub under_eqs: Vec<EqId>,
    /// Variables on those paths, including the unmatched ones.
    pub under_vars: Vec<VarId>,
    /// The well-determined (square, perfectly matched) rest: equations.
    pub well_eqs: Vec<EqId>,
    /// The well-determined rest: variables.
    pub well_vars: Vec<VarId>,
}

impl DmDecomposition {
    /// Whether the system is structurally nonsingular (no over- or under-determined part).
    pub fn is_well_determined(&self) -> bool {
        self.over_eqs.is_empty() && self.under_vars.is_empty()
    }
}

/// Kind of an [`Offending`] set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum OffendingKind {
    /// `eqs.len() == vars.len() + 1`: these equations contain only these variables.
    OverDetermined,
    /// `vars.len() == eqs.len() + 1`: these variables occur only in these equations.
    UnderDetermined,
}

/// A small over- or under-determined subsystem, for error reporting. Lists are ascending.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Offending {
    /// Over or under.
    pub kind: OffendingKind,
    /// Equations of the subset.
    pub eqs: Vec<EqId>,
    /// Variables of the subset.
    pub vars: Vec<VarId>,
}

/// Generation-stamped visited marks, so repeated searches need no `O(n)` reset.
struct Marks {
    eq: Vec<u32>,
    var: Vec<u32>,
    gen: u32,
}

impl Marks {
    fn new(n_eqs: usize, n_vars: usize) -> Self {
        Self {
            eq: vec![0; n_eqs],
            var: vec![0; n_vars],
            gen: 0,
        }
    }
    fn next(&mut self) {
        self.gen += 1;
        if self.gen == u32::MAX {
            self.eq.iter_mut().for_each(|x| *x = 0);
            self.var.iter_mut().for_each(|x| *x = 0);
            self.gen = 1;
        }
    }
}

fn check_allowed(inc: &Incidence, allowed: Option<&[bool]>) -> Result<()> {
    if let Some(a) = allowed {
        if a.len() != inc.n_vars() {
            return Err(StructureError::LengthMismatch {
                what: "allowed_vars",
                expected: inc.n_vars(),
                got: a.len(),
            });
        }
    }
    Ok(())
}

/// BFS over alternating paths from unmatched equations (or from `start` only), eq -> allowed var
/// -> its matched eq. Errors with `NotMaximum` if an unmatched allowed variable is reached.
/// `limit`: abort (returning `Ok(None)`) once more than `limit` equations are visited.
fn over_bfs(
    inc: &Incidence,
    m: &Matching,
    allowed: Option<&[bool]>,
    starts: &[EqId],
    marks: &mut Marks,
    limit: usize,
) -> Result<Option<(Vec<EqId>, Vec<VarId>)>> {
    marks.next();
    let g = marks.gen;
    let mut eqs: Vec<EqId> = Vec::new();
    let mut vars = Vec::new();
    for &s in starts {
        if marks.eq[s.idx()] != g {
            marks.eq[s.idx()] = g;
            eqs.push(s);
        }
    }
    let mut head = 0;
    while head < eqs.len() {
        if eqs.len() > limit {
            return Ok(None);
        }
        let e = eqs[head];
        head += 1;
        for &v in inc.vars(e) {
            if allowed.is_some_and(|a| !a[v.idx()]) || marks.var[v.idx()] == g {
                continue;
            }
            marks.var[v.idx()] = g;
            vars.push(v);
            match m.eq_of(v) {
                None => {
                    return Err(StructureError::NotMaximum {
                        eq: starts.first().copied().unwrap_or_default(),
                        var: v,
                    })
                }
                Some(f) => {
                    if marks.eq[f.idx()] != g {
                        marks.eq[f.idx()] = g;
                        eqs.push(f);
                    }
                }
            }
        }
    }
    eqs.sort_unstable();
    vars.sort_unstable();
    Ok(Some((eqs, vars)))
}

/// BFS from unmatched variables (or `starts`): var -> eq containing it -> that eq's matched var.
fn under_bfs(
    t: &Transpose,
    m: &Matching,
    starts: &[VarId],
    marks: &mut Marks,
    limit: usize,
) -> Result<Option<(Vec<EqId>, Vec<VarId>)>> {
    marks.next();
    let g = marks.gen;
    let mut vars: Vec<VarId> = Vec::new();
    let mut eqs = Vec::new();
    for &s in starts {
        if marks.var[s.idx()] != g {
            marks.var[s.idx()] = g;
            vars.push(s);
        }
    }
    let mut head = 0;
    while head < vars.len() {
        if vars.len() > limit {
            return Ok(None);
        }
        let v = vars[head];
        head += 1;
        for &e in t.eqs(v) {
            if marks.eq[e.idx()] == g {
                continue;
            }
            marks.eq[e.idx()] = g;
            eqs.push(e);
            match m.var_of(e) {
                None => {
                    return Err(StructureError::NotMaximum {
                        eq: e,
                        var: starts.first().copied().unwrap_or_default(),
                    })
                }
                Some(w) => {
                    if marks.var[w.idx()] != g {
                        marks.var[w.idx()] = g;
                        vars.push(w);
                    }
                }
            }
        }
    }
    eqs.sort_unstable();
    vars.sort_unstable();
    Ok(Some((eqs, vars)))
}

/// Over-determined reach from all unmatched equations (or one start), used by the verifier.
pub(crate) fn over_reach(
    inc: &Incidence,
    m: &Matching,
    allowed: Option<&[bool]>,
    start: Option<EqId>,
) -> Result<(Vec<EqId>, Vec<VarId>)> {
    let starts: Vec<EqId> = match start {
        Some(s) => vec![s],
        None => m.unmatched_eqs(),
    };
    let mut marks = Marks::new(inc.n_eqs(), inc.n_vars());
    Ok(over_bfs(inc, m, allowed, &starts, &mut marks, usize::MAX)?.unwrap_or_default())
}

/// Dulmage-Mendelsohn decomposition of `inc` w.r.t. the maximum matching `m`. Variables with
/// `allowed[v] == false` are treated as known and excluded from all parts.
///
/// Errors with `NotMaximum` if `m` is not maximum. `O(E + n)`.
pub fn dulmage_mendelsohn(
    inc: &Incidence,
    m: &Matching,
    allowed: Option<&[bool]>,
) -> Result<DmDecomposition> {
    crate::verify::verify_matching(inc, m)?;
    check_allowed(inc, allowed)?;
    let mut marks = Marks::new(inc.n_eqs(), inc.n_vars());
    let (over_eqs, over_vars) =
        over_bfs(inc, m, allowed, &m.unmatched_eqs(), &mut marks, usize::MAX)?.unwrap_or_default();
    let t = inc.transpose();
    let free_vars: Vec<VarId> = m
        .unmatched_vars()
        .into_iter()
        .filter(|v| allowed.is_none_or(|a| a[v.idx()]))
        .collect();
    let (under_eqs, under_vars) =
        under_bfs(&t, m, &free_vars, &mut marks, usize::MAX)?.unwrap_or_default();
    let mut in_eq = vec![false; inc.n_eqs()];
    for e in over_eqs.iter().chain(&under_eqs) {
        in_eq[e.idx()] = true;
    }
    let mut in_var = vec![false; inc.n_vars()];
    for v in over_vars.iter().chain(&under_vars) {
        in_var[v.idx()] = true;
    }
    let well_eqs = inc.eqs().filter(|e| !in_eq[e.idx()]).collect();
    let well_vars = (0..inc.n_vars())
        .filter(|&v| !in_var[v] && allowed.is_none_or(|a| a[v]))
        .map(VarId::from_idx)
        .collect();
    Ok(DmDecomposition {
        over_eqs,
        over_vars,
        under_eqs,
        under_vars,
        well_eqs,
        well_vars,
    })
}

/// The over-determined subset rooted at the unmatched equation `eq`: `eq` plus every equation
/// and variable on its alternating-path tree. These `k + 1` equations contain only these `k`
/// variables (a Hall-condition violation). `O(size of the tree's rows)`.
pub fn over_determined_subset(
    inc: &Incidence,
    m: &Matching,
    allowed: Option<&[bool]>,
    eq: EqId,
) -> Result<Offending> {
    crate::verify::verify_matching(inc, m)?;
    check_allowed(inc, allowed)?;
    inc.check_eq(eq)?;
    if m.var_of(eq).is_some() {
        return Err(StructureError::InvalidMatching(format!(
            "{eq} is matched; an over-determined subset starts at an unmatched equation"
        )));
    }
    let (eqs, vars) = over_reach(inc, m, allowed, Some(eq))?;
    Ok(Offending {
        kind: OffendingKind::OverDetermined,
        eqs,
        vars,
    })
}

/// The under-determined subset rooted at the unmatched variable `var`: these `k + 1` variables
/// occur only in these `k` equations. `O(E)` (builds the transpose).
pub fn under_determined_subset(inc: &Incidence, m: &Matching, var: VarId) -> Result<Offending> {
    crate::verify::verify_matching(inc, m)?;
    inc.check_var(var)?;
    if m.eq_of(var).is_some() {
        return Err(StructureError::InvalidMatching(format!(
            "{var} is matched; an under-determined subset starts at an unmatched variable"
        )));
    }
    let t = inc.transpose();
    let mut marks = Marks::new(inc.n_eqs(), inc.n_vars());
    let (eqs, vars) = under_bfs(&t, m, &[var], &mut marks, usize::MAX)?.unwrap_or_default();
    Ok(Offending {
        kind: OffendingKind::UnderDetermined,
        eqs,
        vars,
    })
}

/// The smallest single-root offending subset over all unmatched equations and (allowed)
/// unmatched variables, or `None` if `m` is perfect on the allowed variables. This is what the
/// compiler reports as "the smallest over- or under-determined set".
///
/// Each search is cut off as soon as it exceeds the best found so far, so the common case
/// (few, small defects) is `O(E)`; worst case `O(k E)` for `k` defects. Ties: over-determined
/// first, then by smallest root id.
pub fn smallest_offending_subset(
    inc: &Incidence,
    m: &Matching,
    allowed: Option<&[bool]>,
) -> Result<Option<Offending>> {
    crate::verify::verify_matching(inc, m)?;
    check_allowed(inc, allowed)?;
    let mut marks = Marks::new(inc.n_eqs(), inc.n_vars());
    let mut best: Option<Offending> = None;
    let size = |o: &Offending| o.eqs.len() + o.vars.len();
    for e in m.unmatched_eqs() {
        let limit = best
            .as_ref()
            .map_or(usize::MAX, |b| b.eqs.len().saturating_sub(1));
        if let Some((eqs, vars)) = over_bfs(inc, m, allowed, &[e], &mut marks, limit)? {
            let cand = Offending {
                kind: OffendingKind::OverDetermined,
                eqs,
                vars,
            };
            if best.as_ref().is_none_or(|b| size(&cand) < size(b)) {
                best = Some(cand);
            }
        }
    }
    let free: Vec<VarId> = m
        .unmatched_vars()
        .into_iter()
        .filter(|v| allowed.is_none_or(|a| a[v.idx()]))
        .collect();
    if !free.is_empty() {
        let t = inc.transpose();
        for v in free {
            let limit = best
                .as_ref()
                .map_or(usize::MAX, |b| b.vars.len().saturating_sub(1));
            if let Some((eqs, vars)) = under_bfs(&t, m, &[v], &mut marks, limit)? {
                let cand = Offending {
                    kind: OffendingKind::UnderDetermined,
                    eqs,
                    vars,
                };
                if best.as_ref().is_none_or(|b| size(&cand) < size(b)) {
                    best = Some(cand);
                }
            }
        }
    }
    Ok(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{maximum_matching, MatchOptions};

    fn setup(n_vars: usize, rows: &[&[u32]]) -> (Incidence, Matching) {
        let i = Incidence::from_u32_lists(n_vars, rows).unwrap();
        let m = maximum_matching(&i, &MatchOptions::default()).unwrap();
        (i, m)
    }

    #[test]
    fn mtk_1358_well_determined() {
        let (i, m) = setup(4, &[&[0], &[0, 1, 2], &[1, 3], &[2, 3]]);
        let d = dulmage_mendelsohn(&i, &m, None).unwrap();
        assert!(d.is_well_determined());
        assert_eq!(d.well_eqs.len(), 4);
        assert_eq!(d.well_vars.len(), 4);
        assert_eq!(smallest_offending_subset(&i, &m, None).unwrap(), None);
    }

    #[test]
    fn over_determined() {
        // e0: x ; e1: x, y ; e2: y ; e3: x, z ; e4: z, w  -- e0,e1,e2 over-determined on {x, y}.
        // vars x=0 y=1 z=2 w=3 ; w also free -> under part {e4?}.
        let (i, m) = setup(4, &[&[0], &[0, 1], &[1], &[0, 2]]);
        let d = dulmage_mendelsohn(&i, &m, None).unwrap();
        assert_eq!(d.over_eqs, vec![EqId(0), EqId(1), EqId(2)]);
        assert_eq!(d.over_vars, vec![VarId(0), VarId(1)]);
        assert_eq!(d.under_vars, vec![VarId(3)]);
        assert!(d.under_eqs.is_empty());
        assert_eq!(d.well_eqs, vec![EqId(3)]);
        assert_eq!(d.well_vars, vec![VarId(2)]);
        let unmatched = m.unmatched_eqs();
        assert_eq!(unmatched.len(), 1);
        let o = over_determined_subset(&i, &m, None, unmatched[0]).unwrap();
        assert_eq!(o.kind, OffendingKind::OverDetermined);
        assert_eq!(o.eqs.len(), o.vars.len() + 1);
        assert_eq!(o.vars, vec![VarId(0), VarId(1)]);
        // Smallest is the unused variable w (1 var, 0 eqs).
        let s = smallest_offending_subset(&i, &m, None).unwrap().unwrap();
        assert_eq!(s.kind, OffendingKind::UnderDetermined);
        assert_eq!(s.vars, vec![VarId(3)]);
    }

    #[test]
    fn under_determined() {
        // e0: a, b ; e1: b, c ; e2: d   (vars a,b,c,d): {a,b,c} in {e0,e1} under-determined.
        let (i, m) = setup(4, &[&[0, 1], &[1, 2], &[3]]);
        let d = dulmage_mendelsohn(&i, &m, None).unwrap();
        assert!(d.over_eqs.is_empty());
        assert_eq!(d.under_eqs, vec![EqId(0), EqId(1)]);
        assert_eq!(d.under_vars, vec![VarId(0), VarId(1), VarId(2)]);
        assert_eq!(d.well_eqs, vec![EqId(2)]);
        let free = m.unmatched_vars();
        let o = under_determined_subset(&i, &m, free[0]).unwrap();
        assert_eq!(o.vars.len(), o.eqs.len() + 1);
        assert_eq!(o.eqs, vec![EqId(0), EqId(1)]);
        assert!(under_determined_subset(&i, &m, VarId(3)).is_err());
    }

    #[test]
    fn smallest_picks_smaller_over_set() {
        // Two over-determined groups: {e0,e1} on {x}; {e2,e3,e4} on {y,z}.
        let (i, m) = setup(3, &[&[0], &[0], &[1, 2], &[1, 2], &[1, 2]]);
        let s = smallest_offending_subset(&i, &m, None).unwrap().unwrap();
        assert_eq!(s.kind, OffendingKind::OverDetermined);
        assert_eq!(s.eqs, vec![EqId(0), EqId(1)]);
        assert_eq!(s.vars, vec![VarId(0)]);
    }

    #[test]
    fn not_maximum_detected() {
        let i = Incidence::from_u32_lists(2, &[&[0, 1], &[0]]).unwrap();
        let m = Matching::from_eq_to_var(vec![Some(VarId(0)), None], 2).unwrap();
        assert!(matches!(
            dulmage_mendelsohn(&i, &m, None),
            Err(StructureError::NotMaximum { .. })
        ));
    }
}
