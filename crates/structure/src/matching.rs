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

/// Checks that `opts.allowed_vars`, if given, has one flag per variable of `inc`.
fn check_allowed(inc: &Incidence, opts: &MatchOptions<'_>) -> Result<()> {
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
    Ok(())
}

/// The matching a search starts from: `opts.seed` (checked to be a matching of `inc` that
/// uses only allowed variables), or the empty one.
fn start_matching(inc: &Incidence, opts: &MatchOptions<'_>) -> Result<Matching> {
    let Some(s) = opts.seed else {
        return Ok(Matching::new(inc.n_eqs(), inc.n_vars()));
    };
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
    Ok(s.clone())
}

/// Maximum matching of equations to (allowed) variables, Hopcroft-Karp.
///
/// Deterministic: the greedy start visits equations in `eq_order` and takes the first free
/// allowed variable in row order; augmentation phases also follow these orders.
///
/// Complexity `O(E sqrt(V))` worst case, typically `O(E)` on sparse models; memory `O(V + E)`.
/// Fully iterative (no recursion), so million-long augmenting paths are fine.
pub fn maximum_matching(inc: &Incidence, opts: &MatchOptions<'_>) -> Result<Matching> {
    check_allowed(inc, opts)?;
    let n_eqs = inc.n_eqs();
    // The identity order is not materialized: the loops below map a position to an equation.
    let order = match opts.eq_order {
        Some(g) => Some(eq_order(n_eqs, Some(g))?),
        None => None,
    };

    let mut m = start_matching(inc, opts)?;
    // One instance per variable filter, so the unrestricted case tests nothing per entry.
    match opts.allowed_vars {
        None => hopcroft_karp(inc, order.as_deref(), |_| true, &mut m),
        Some(a) => hopcroft_karp(inc, order.as_deref(), |v| a[v], &mut m),
    }
    Ok(m)
}

/// Greedy start and Hopcroft-Karp phases, extending `m` in place. `order[i]` (the identity
/// when `None`) is the `i`-th equation to seed and search from; `allowed(v)` filters variables.
///
/// The augmentations are exactly those of the textbook formulation with a level graph of
/// shortest alternating paths: a BFS from the free equations up to the first level `limit`
/// that reaches a free variable, then depth-first searches in `order` for vertex-disjoint
/// paths through strictly increasing levels. Equations at level `limit` itself can never lie on
/// such a path (only a free variable may follow level `limit - 1`), so they are neither queued
/// nor entered; that changes no augmentation, only the work spent proving dead ends.
#[inline(always)]
fn hopcroft_karp(
    inc: &Incidence,
    order: Option<&[EqId]>,
    allowed: impl Fn(usize) -> bool,
    m: &mut Matching,
) {
    let n_eqs = inc.n_eqs();
    if n_eqs == 0 {
        return;
    }
    let (offsets, entries) = inc.csr();
    let at = |i: usize| -> usize {
        match order {
            Some(o) => o[i].idx(),
            None => i,
        }
    };
    let Matching {
        eq_to_var: e2v,
        var_to_eq: v2e,
    } = m;

    // Greedy start.
    let mut free = 0usize;
    for i in 0..n_eqs {
        let e = at(i);
        if e2v[e].is_some() {
            continue;
        }
        let row = &entries[offsets[e] as usize..offsets[e + 1] as usize];
        match row
            .iter()
            .find(|v| allowed(v.idx()) && v2e[v.idx()].is_none())
        {
            Some(&v) => {
                e2v[e] = Some(v);
                v2e[v.idx()] = Some(EqId::from_idx(e));
            }
            None => free += 1,
        }
    }
    if free == 0 {
        return;
    }

    // Hopcroft-Karp phases.
    let mut dist = vec![INF; n_eqs];
    let mut queue: Vec<u32> = Vec::with_capacity(n_eqs);
    let mut iter_pos = vec![0u32; n_eqs];
    let mut stack: Vec<(u32, VarId)> = Vec::new();
    loop {
        // BFS from free equations over alternating paths.
        queue.clear();
        for i in 0..n_eqs {
            let e = at(i);
            if e2v[e].is_none() {
                dist[e] = 0;
                queue.push(e as u32);
            } else {
                dist[e] = INF;
            }
        }
        if queue.is_empty() {
            break;
        }
        let mut found = false;
        let mut head = 0;
        let mut limit = INF;
        while head < queue.len() {
            let e = queue[head] as usize;
            head += 1;
            let d = dist[e];
            if d >= limit {
                continue;
            }
            let next = d + 1;
            for &v in &entries[offsets[e] as usize..offsets[e + 1] as usize] {
                if !allowed(v.idx()) {
                    continue;
                }
                match v2e[v.idx()] {
                    None => {
                        found = true;
                        limit = next;
                    }
                    Some(w) => {
                        if next < limit && dist[w.idx()] == INF {
                            dist[w.idx()] = next;
                            queue.push(w.0);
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
        for i in 0..n_eqs {
            let root = at(i);
            if e2v[root].is_some() || dist[root] != 0 {
                continue;
            }
            stack.clear();
            let mut cur = root;
            loop {
                let lo = offsets[cur] as usize;
                let row = &entries[lo..offsets[cur + 1] as usize];
                let dc = dist[cur];
                let mut p = iter_pos[cur] as usize;
                let mut step = None;
                while p < row.len() {
                    let v = row[p];
                    p += 1;
                    if !allowed(v.idx()) {
                        continue;
                    }
                    match v2e[v.idx()] {
                        None => {
                            if dc + 1 == limit {
                                step = Some((v, None));
                                break;
                            }
                        }
                        Some(w) => {
                            let dw = dist[w.idx()];
                            if dw < limit && dw == dc + 1 {
                                step = Some((v, Some(w)));
                                break;
                            }
                        }
                    }
                }
                iter_pos[cur] = p as u32;
                match step {
                    Some((v, None)) => {
                        // Augment along the stack: each equation takes the variable after it.
                        e2v[cur] = Some(v);
                        v2e[v.idx()] = Some(EqId::from_idx(cur));
                        while let Some((e, via)) = stack.pop() {
                            e2v[e as usize] = Some(via);
                            v2e[via.idx()] = Some(EqId(e));
                        }
                        break;
                    }
                    Some((v, Some(w))) => {
                        stack.push((cur as u32, v));
                        cur = w.idx();
                    }
                    None => {
                        // Dead end: never revisit.
                        dist[cur] = INF;
                        match stack.pop() {
                            Some((e, _)) => cur = e as usize,
                            None => break,
                        }
                    }
                }
            }
        }
    }
}

/// The Hopcroft-Karp implementation the current one replaced, kept as an oracle: the tests
/// require identical matchings, since the BLT order and Pantelides follow the matched pairs.
#[cfg(test)]
pub(crate) fn maximum_matching_reference(
    inc: &Incidence,
    opts: &MatchOptions<'_>,
) -> Result<Matching> {
    check_allowed(inc, opts)?;
    let n_eqs = inc.n_eqs();
    let allowed = |v: VarId| opts.allowed_vars.is_none_or(|a| a[v.idx()]);
    let order = eq_order(n_eqs, opts.eq_order)?;

    let mut m = start_matching(inc, opts)?;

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

    #[test]
    fn identical_to_reference_implementation() {
        let mut s = 11u64;
        for round in 0..3000 {
            // Every tenth graph is larger, for longer augmenting paths and more phases.
            let size = if round % 10 == 0 { 400 } else { 40 };
            let ne = (lcg(&mut s) % size) as usize;
            let nv = (lcg(&mut s) % size) as usize + 1;
            let deg = lcg(&mut s) % 5 + 1;
            let rows: Vec<Vec<VarId>> = (0..ne)
                .map(|_| {
                    let k = lcg(&mut s) % (deg + 1);
                    (0..k).map(|_| VarId(lcg(&mut s) % nv as u32)).collect()
                })
                .collect();
            let i = Incidence::from_lists(nv, &rows).unwrap();
            let allowed: Vec<bool> = (0..nv).map(|_| lcg(&mut s) % 4 != 0).collect();
            let mut order: Vec<EqId> = (0..ne as u32).map(EqId).collect();
            for k in (1..order.len()).rev() {
                order.swap(k, lcg(&mut s) as usize % (k + 1));
            }
            order.truncate(order.len() / 2 + (round % 3));
            let plain = MatchOptions::default();
            let a = MatchOptions {
                allowed_vars: Some(&allowed),
                ..Default::default()
            };
            let o = MatchOptions {
                eq_order: Some(&order),
                ..Default::default()
            };
            let ao = MatchOptions {
                allowed_vars: Some(&allowed),
                eq_order: Some(&order),
                ..Default::default()
            };
            for opts in [plain, a, o, ao] {
                let new = maximum_matching(&i, &opts).unwrap();
                let old = maximum_matching_reference(&i, &opts).unwrap();
                assert_eq!(new, old, "round {round}");
                // Seeded with a partial matching: every other pair of the result.
                let mut seed = Matching::new(ne, nv);
                for e in (0..ne).step_by(2) {
                    if let Some(v) = new.var_of(EqId::from_idx(e)) {
                        seed.set(EqId::from_idx(e), v);
                    }
                }
                let seeded = MatchOptions {
                    seed: Some(&seed),
                    ..opts
                };
                assert_eq!(
                    maximum_matching(&i, &seeded).unwrap(),
                    maximum_matching_reference(&i, &seeded).unwrap(),
                    "round {round} seeded"
                );
            }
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
