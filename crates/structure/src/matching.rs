//! Maximum bipartite matching (Hopcroft-Karp, fully iterative).

use crate::error::{Result, StructureError};
use crate::{EqId, Incidence, VarId};

/// A (partial) matching between equations and variables, stored both ways.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Matching {
    eq_to_var: Vec<Option<VarId>>,
    var_to_eq: Vec<Option<EqId>>,
}

impl Matching {
    /// Empty matching for `n_eqs` equations and `n_vars` variables.
    pub fn new(n_eqs: usize, n_vars: usize) -> Self {
        Self {
            eq_to_var: vec![None; n_eqs],
            var_to_eq: vec![None; n_vars],
        }
    }

    /// Build from an `eq -> var` table, validating range and injectivity. `O(n)`.
    pub fn from_eq_to_var(eq_to_var: Vec<Option<VarId>>, n_vars: usize) -> Result<Self> {
        let mut var_to_eq = vec![None; n_vars];
        for (e, v) in eq_to_var.iter().enumerate() {
            if let Some(v) = *v {
                let slot = var_to_eq
                    .get_mut(v.idx())
                    .ok_or(StructureError::VarOutOfRange { var: v, n_vars })?;
                if let Some(other) = *slot {
                    return Err(StructureError::InvalidMatching(format!(
                        "{v} matched to both {other} and {}",
                        EqId::from_idx(e)
                    )));
                }
                *slot = Some(EqId::from_idx(e));
            }
        }
        Ok(Self {
            eq_to_var,
            var_to_eq,
        })
    }

    /// Variable matched to `eq` (None if unmatched or out of range). `O(1)`.
    #[inline]
    pub fn var_of(&self, eq: EqId) -> Option<VarId> {
        self.eq_to_var.get(eq.idx()).copied().flatten()
    }

    /// Equation matched to `var` (None if unmatched or out of range). `O(1)`.
    #[inline]
    pub fn eq_of(&self, var: VarId) -> Option<EqId> {
        self.var_to_eq.get(var.idx()).copied().flatten()
    }

    /// The `eq -> var` table.
    pub fn eq_to_var(&self) -> &[Option<VarId>] {
        &self.eq_to_var
    }

    /// The `var -> eq` table.
    pub fn var_to_eq(&self) -> &[Option<EqId>] {
        &self.var_to_eq
    }

    /// Number of matched pairs. `O(n_eqs)`.
    pub fn size(&self) -> usize {
        self.eq_to_var.iter().filter(|x| x.is_some()).count()
    }

    /// Number of equations the matching is sized for.
    pub fn n_eqs(&self) -> usize {
        self.eq_to_var.len()
    }

    /// Number of variables the matching is sized for.
    pub fn n_vars(&self) -> usize {
        self.var_to_eq.len()
    }

    /// Unmatched equations, ascending.
    pub fn unmatched_eqs(&self) -> Vec<EqId> {
        (0..self.eq_to_var.len())
            .filter(|&e| self.eq_to_var[e].is_none())
            .map(EqId::from_idx)
            .collect()
    }

    /// Unmatched variables, ascending (including variables excluded from matching).
    pub fn unmatched_vars(&self) -> Vec<VarId> {
        (0..self.var_to_eq.len())
            .filter(|&v| self.var_to_eq[v].is_none())
            .map(VarId::from_idx)
            .collect()
    }

    /// Whether every equation is matched.
    pub fn covers_all_eqs(&self) -> bool {
        self.eq_to_var.iter().all(|x| x.is_some())
    }

    /// Whether every equation and every variable is matched.
    pub fn is_perfect(&self) -> bool {
        self.covers_all_eqs() && self.var_to_eq.iter().all(|x| x.is_some())
    }

    /// Match `eq` with `var`, unmatching their previous partners. Ids must be in range.
    pub(crate) fn set(&mut self, eq: EqId, var: VarId) {
        if let Some(old) = self.eq_to_var[eq.idx()] {
            self.var_to_eq[old.idx()] = None;
        }
        if let Some(old) = self.var_to_eq[var.idx()] {
            self.eq_to_var[old.idx()] = None;
        }
        self.eq_to_var[eq.idx()] = Some(var);
        self.var_to_eq[var.idx()] = Some(eq);
    }

    /// Unmatch `eq` (and its partner). Id must be in range.
    pub(crate) fn unset_eq(&mut self, eq: EqId) {
        if let Some(v) = self.eq_to_var[eq.idx()].take() {
            self.var_to_eq[v.idx()] = None;
        }
    }

    /// Grow to `n_eqs` x `n_vars` (new entries unmatched); never shrinks.
    pub(crate) fn grow(&mut self, n_eqs: usize, n_vars: usize) {
        if n_eqs > self.eq_to_var.len() {
            self.eq_to_var.resize(n_eqs, None);
        }
        if n_vars > self.var_to_eq.len() {
            self.var_to_eq.resize(n_vars, None);
        }
    }
}

/// Options for [`maximum_matching`]. All fields optional; `Default` = all variables allowed,
/// equations in id order, greedy start.
#[derive(Clone, Copy, Debug, Default)]
pub struct MatchOptions<'a> {
    /// `allowed_vars[v]`: whether `v` may be matched (e.g. only highest derivatives in
    /// Pantelides). Length must be `n_vars`.
    pub allowed_vars: Option<&'a [bool]>,
    /// Order in which equations are seeded / searched (a permutation of a subset of the
    /// equations; equations not listed come afterwards in id order). Earlier = higher priority.
    pub eq_order: Option<&'a [EqId]>,
    /// Starting matching (must be valid and use only allowed variables); it is extended to a
    /// maximum one, never reduced. Its size must equal the incidence's.
    pub seed: Option<&'a Matching>,
}

const INF: u32 = u32::MAX;

/// Maximum matching of equations to (allowed) variables, Hopcroft-Karp.
///
/// Deterministic: the greedy start visits equations in `eq_order` and takes the first free
/// allowed variable in row order; augmentation phases also follow these orders.
///
/// Complexity `O(E sqrt(V))` worst case, typically `O(E)` on sparse models; memory `O(V + E)`.
/// Fully iterative (no recursion), so million-long augmenting paths are fine.
pub fn maximum_matching(inc: &Incidence, opts: &MatchOptions<'_>) -> Result<Matching> {
    let n_eqs = inc.n_eqs();
    let n_vars = inc.n_vars();
    if let Some(a) = opts.allowed_vars {
        if a.len() != n_vars {
            return Err(StructureError::LengthMismatch {
                what: "allowed_vars",
                expected: n_vars,
                got: a.len(),
            });
        }
    }
    let allowed = |v: VarId| opts.allowed_vars.is_none_or(|a| a[v.idx()]);
    let order = eq_order(n_eqs, opts.eq_order)?;

    let mut m = match opts.seed {
        Some(s) => {
            crate::verify::verify_matching(inc, s)?;
            if let Some(a) = opts.allowed_vars {
                for (v, e) in s.var_to_eq().iter().enumerate() {
                    if e.is_some() && !a[v] {
                        return Err(StructureError::InvalidMatching(format!(
                            "seed matches disallowed {}",
                            VarId::from_idx(v)
                        )));
                    }
                }
            }
            s.clone()
        }
        None => Matching::new(n_eqs, n_vars),
    };

    // Greedy start.
    for &e in &order {
        if m.eq_to_var[e.idx()].is_some() {
            continue;
        }
        for &v in inc.vars(e) {
            if allowed(v) && m.var_to_eq[v.idx()].is_none() {
                m.set(e, v);
                break;
            }
        }
    }

    // Hopcroft-Karp phases.
    let mut dist = vec![INF; n_eqs];
    let mut queue: Vec<EqId> = Vec::with_capacity(n_eqs);
    let mut iter_pos = vec![0u32; n_eqs];
    let mut stack: Vec<(EqId, VarId)> = Vec::new();
    loop {
        // BFS from free equations over alternating paths.
        queue.clear();
        for &e in &order {
            if m.eq_to_var[e.idx()].is_none() {
                dist[e.idx()] = 0;
                queue.push(e);
            } else {
                dist[e.idx()] = INF;
            }
        }
        let mut found = false;
        let mut head = 0;
        let mut limit = INF;
        while head < queue.len() {
            let e = queue[head];
            head += 1;
            let d = dist[e.idx()];
            if d >= limit {
                continue;
            }
            for &v in inc.vars(e) {
                if !allowed(v) {
                    continue;
                }
                match m.var_to_eq[v.idx()] {
                    None => {
                        found = true;
                        limit = d + 1;
                    }
                    Some(w) => {
                        if dist[w.idx()] == INF {
                            dist[w.idx()] = d + 1;
                            queue.push(w);
                        }
                    }
                }
            }
        }
        if !found {
            break;
        }
        // DFS phase: vertex-disjoint shortest augmenting paths.
        iter_pos.iter_mut().for_each(|p| *p = 0);
        for &root in &order {
            if m.eq_to_var[root.idx()].is_some() || dist[root.idx()] != 0 {
                continue;
            }
            stack.clear();
            let mut cur = root;
            loop {
                let row = inc.vars(cur);
                let mut advanced = false;
                while (iter_pos[cur.idx()] as usize) < row.len() {
                    let v = row[iter_pos[cur.idx()] as usize];
                    iter_pos[cur.idx()] += 1;
                    if !allowed(v) {
                        continue;
                    }
                    match m.var_to_eq[v.idx()] {
                        None => {
                            if dist[cur.idx()] + 1 == limit {
                                // Augment along the stack.
                                m.set(cur, v);
                                while let Some((e, via)) = stack.pop() {
                                    m.set(e, via);
                                }
                                advanced = true;
                                break;
                            }
                        }
                        Some(w) => {
                            if dist[w.idx()] != INF && dist[w.idx()] == dist[cur.idx()] + 1 {
                                stack.push((cur, v));
                                cur = w;
                                advanced = true;
                                break;
                            }
                        }
                    }
                }
                if !advanced {
                    // Dead end: never revisit.
                    dist[cur.idx()] = INF;
                    match stack.pop() {
                        Some((e, _)) => cur = e,
                        None => break,
                    }
                    continue;
                }
                if m.eq_to_var[root.idx()].is_some() {
                    break; // augmented
                }
            }
        }
    }
    Ok(m)
}

/// Validate a user-supplied equation order and complete it with the missing equations.
pub(crate) fn eq_order(n_eqs: usize, given: Option<&[EqId]>) -> Result<Vec<EqId>> {
    let Some(given) = given else {
        return Ok((0..n_eqs).map(EqId::from_idx).collect());
    };
    let mut seen = vec![false; n_eqs];
    let mut order = Vec::with_capacity(n_eqs);
    for &e in given {
        if e.idx() >= n_eqs {
            return Err(StructureError::EqOutOfRange { eq: e, n_eqs });
        }
        if !seen[e.idx()] {
            seen[e.idx()] = true;
            order.push(e);
        }
    }
    for (e, s) in seen.iter().enumerate() {
        if !s {
            order.push(EqId::from_idx(e));
        }
    }
    Ok(order)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::verify::{verify_matching, verify_maximum};

    fn inc(n_vars: usize, rows: &[&[u32]]) -> Incidence {
        Incidence::from_u32_lists(n_vars, rows).unwrap()
    }

    #[test]
    fn greedy_needs_augmentation() {
        // e0:{v0,v1}, e1:{v0}: greedy gives e0-v0, HK must fix to e0-v1, e1-v0.
        let i = inc(2, &[&[0, 1], &[0]]);
        let m = maximum_matching(&i, &MatchOptions::default()).unwrap();
        assert!(m.is_perfect());
        assert_eq!(m.var_of(EqId(0)), Some(VarId(1)));
        assert_eq!(m.var_of(EqId(1)), Some(VarId(0)));
        verify_matching(&i, &m).unwrap();
        verify_maximum(&i, &m, None).unwrap();
    }

    #[test]
    fn mtk_1358_perfect() {
        // v1 = sin(2 pi t); v1 - v2 = i1; v2 = i2; i1 = i2. vars v1=0 v2=1 i1=2 i2=3.
        let i = inc(4, &[&[0], &[0, 1, 2], &[1, 3], &[2, 3]]);
        let m = maximum_matching(&i, &MatchOptions::default()).unwrap();
        assert!(m.is_perfect());
        verify_matching(&i, &m).unwrap();
    }

    #[test]
    fn restricted_vars() {
        let i = inc(3, &[&[0, 1], &[1, 2]]);
        let allowed = [false, true, true];
        let m = maximum_matching(
            &i,
            &MatchOptions {
                allowed_vars: Some(&allowed),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(m.var_of(EqId(0)), Some(VarId(1)));
        assert_eq!(m.var_of(EqId(1)), Some(VarId(2)));
        verify_maximum(&i, &m, Some(&allowed)).unwrap();
        // Only v0 allowed -> one matched.
        let allowed = [true, false, false];
        let m = maximum_matching(
            &i,
            &MatchOptions {
                allowed_vars: Some(&allowed),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(m.size(), 1);
        assert_eq!(m.unmatched_eqs(), vec![EqId(1)]);
    }

    #[test]
    fn eq_order_is_priority() {
        // Both want v0 only; whichever comes first wins.
        let i = inc(1, &[&[0], &[0]]);
        let m = maximum_matching(&i, &MatchOptions::default()).unwrap();
        assert_eq!(m.var_of(EqId(0)), Some(VarId(0)));
        let order = [EqId(1)];
        let m = maximum_matching(
            &i,
            &MatchOptions {
                eq_order: Some(&order),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(m.var_of(EqId(1)), Some(VarId(0)));
        assert_eq!(m.var_of(EqId(0)), None);
    }

    #[test]
    fn seed_is_extended() {
        let i = inc(2, &[&[0, 1], &[0]]);
        let seed = Matching::from_eq_to_var(vec![Some(VarId(0)), None], 2).unwrap();
        let m = maximum_matching(
            &i,
            &MatchOptions {
                seed: Some(&seed),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(m.is_perfect());
        // Invalid seed rejected.
        let bad = Matching::from_eq_to_var(vec![None, Some(VarId(1))], 2).unwrap();
        assert!(maximum_matching(
            &i,
            &MatchOptions {
                seed: Some(&bad),
                ..Default::default()
            }
        )
        .is_err());
    }

    #[test]
    fn bad_inputs() {
        let i = inc(2, &[&[0, 1]]);
        assert!(maximum_matching(
            &i,
            &MatchOptions {
                allowed_vars: Some(&[true]),
                ..Default::default()
            }
        )
        .is_err());
        assert!(maximum_matching(
            &i,
            &MatchOptions {
                eq_order: Some(&[EqId(3)]),
                ..Default::default()
            }
        )
        .is_err());
        assert!(Matching::from_eq_to_var(vec![Some(VarId(0)), Some(VarId(0))], 2).is_err());
    }

    /// Small deterministic pseudo-random generator for property tests.
    pub(crate) fn lcg(state: &mut u64) -> u32 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 33) as u32
    }

    #[test]
    fn random_graphs_are_maximum() {
        let mut s = 7u64;
        for _ in 0..300 {
            let ne = (lcg(&mut s) % 12) as usize;
            let nv = (lcg(&mut s) % 12) as usize + 1;
            let rows: Vec<Vec<VarId>> = (0..ne)
                .map(|_| {
                    let k = lcg(&mut s) % 4;
                    (0..k).map(|_| VarId(lcg(&mut s) % nv as u32)).collect()
                })
                .collect();
            let i = Incidence::from_lists(nv, &rows).unwrap();
            let m = maximum_matching(&i, &MatchOptions::default()).unwrap();
            verify_matching(&i, &m).unwrap();
            verify_maximum(&i, &m, None).unwrap();
            assert_eq!(m.size(), brute_force_size(&i));
        }
    }

    fn brute_force_size(i: &Incidence) -> usize {
        // Simple Kuhn's algorithm (recursive; tiny graphs only) as an oracle.
        fn try_eq(i: &Incidence, e: usize, seen: &mut [bool], mv: &mut [Option<usize>]) -> bool {
            for &v in i.vars(EqId::from_idx(e)) {
                if seen[v.idx()] {
                    continue;
                }
                seen[v.idx()] = true;
                if mv[v.idx()].is_none_or(|w| try_eq(i, w, seen, mv)) {
                    mv[v.idx()] = Some(e);
                    return true;
                }
            }
            false
        }
        let mut mv = vec![None; i.n_vars()];
        (0..i.n_eqs())
            .filter(|&e| try_eq(i, e, &mut vec![false; i.n_vars()], &mut mv))
            .count()
    }
}
