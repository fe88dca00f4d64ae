//! Pantelides index reduction, structural part (Pantelides 1988).

use std::borrow::Cow;

use crate::error::{Result, StructureError};
use crate::ids::MAX_IDS;
use crate::{maximum_matching, EqId, Incidence, MatchOptions, Matching, VarId};

/// What a differentiation callback is told about the equation being differentiated.
#[derive(Clone, Copy, Debug)]
pub struct DiffRequest<'a> {
    /// The equation being differentiated (an original equation or an earlier derivative).
    pub eq: EqId,
    /// The id the derivative `d/dt eq` will get.
    pub new_eq: EqId,
    /// The original equation at the root of `eq`'s derivative chain.
    pub original: EqId,
    /// Differentiation order of `new_eq` with respect to `original` (1 for a first derivative).
    pub order: u32,
    /// Incidence of `eq`.
    pub vars: &'a [VarId],
    /// The default structural incidence of `d/dt eq`: `vars` followed by the derivatives of
    /// `vars` (every one exists when the callback runs).
    pub structural: &'a [VarId],
    /// Current derivative table over all variables (`der_of[v] = Some(w)`: `w = der(v)`),
    /// including variables created in this round.
    pub der_of: &'a [Option<VarId>],
}

/// Options for [`pantelides`].
#[derive(Clone, Copy, Debug)]
pub struct PantelidesOptions {
    /// Upper bound on how often any one original equation may be differentiated; a safety net
    /// on top of the structural-singularity pre-check.
    pub max_differentiations: u32,
}

impl Default for PantelidesOptions {
    fn default() -> Self {
        Self {
            max_differentiations: 100,
        }
    }
}

/// Output of [`pantelides`]. Equation and variable ids of the input are kept; new equations and
/// variables are appended after them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PantelidesResult {
    /// Incidence over all equations (original + differentiated) and all variables.
    pub incidence: Incidence,
    /// `der_of[v] = Some(w)`: `w = der(v)`, over all variables.
    pub der_of: Vec<Option<VarId>>,
    /// Inverse of `der_of`: `anti_der[w] = Some(v)` when `w = der(v)`.
    pub anti_der: Vec<Option<VarId>>,
    /// `eq_der[e] = Some(f)`: `f = d/dt e`.
    pub eq_der: Vec<Option<EqId>>,
    /// Inverse of `eq_der`.
    pub eq_anti: Vec<Option<EqId>>,
    /// For each original equation, how many times it was differentiated.
    pub diff_count: Vec<u32>,
    /// Final matching: every highest-order equation (no `eq_der`) is matched to a
    /// highest-derivative variable (no `der_of`); nothing else is matched.
    pub matching: Matching,
    /// Number of equations in the input.
    pub n_orig_eqs: usize,
    /// Number of variables in the input.
    pub n_orig_vars: usize,
}

impl PantelidesResult {
    /// Highest-order equations (those not differentiated further), ascending. `O(n)`.
    pub fn highest_eqs(&self) -> Vec<EqId> {
        (0..self.eq_der.len())
            .filter(|&e| self.eq_der[e].is_none())
            .map(EqId::from_idx)
            .collect()
    }

    /// Highest-derivative variables (the unknowns of the index-reduced system), ascending.
    pub fn highest_vars(&self) -> Vec<VarId> {
        (0..self.der_of.len())
            .filter(|&v| self.der_of[v].is_none())
            .map(VarId::from_idx)
            .collect()
    }

    /// `[e, d/dt e, d2/dt2 e, ...]` for any equation `e` (empty if out of range).
    pub fn eq_chain(&self, e: EqId) -> Vec<EqId> {
        let mut out = Vec::new();
        let mut cur = (e.idx() < self.eq_der.len()).then_some(e);
        while let Some(c) = cur {
            if out.len() > self.eq_der.len() {
                break; // corrupted (cyclic) tables; never loop forever
            }
            out.push(c);
            cur = self.eq_der.get(c.idx()).copied().flatten();
        }
        out
    }

    /// The original equation `e` was derived from (itself if original).
    pub fn original_eq(&self, e: EqId) -> EqId {
        let mut cur = e;
        for _ in 0..=self.eq_anti.len() {
            match self.eq_anti.get(cur.idx()).copied().flatten() {
                Some(a) => cur = a,
                None => break,
            }
        }
        cur
    }

    /// Number of differentiations from the original equation to `e`.
    pub fn eq_order(&self, e: EqId) -> u32 {
        let mut cur = e;
        let mut k = 0;
        while let Some(a) = self.eq_anti.get(cur.idx()).copied().flatten() {
            if k as usize > self.eq_anti.len() {
                break; // corrupted (cyclic) tables
            }
            cur = a;
            k += 1;
        }
        k
    }

    /// The base variable of `v`'s derivative chain (`v` itself if it is no derivative).
    pub fn base_var(&self, v: VarId) -> VarId {
        let mut cur = v;
        for _ in 0..=self.anti_der.len() {
            match self.anti_der.get(cur.idx()).copied().flatten() {
                Some(a) => cur = a,
                None => break,
            }
        }
        cur
    }
}

/// Validate `der_of` (length, range, injective, acyclic) and return `anti_der`. `O(n)`.
pub(crate) fn check_der_chains(
    n_vars: usize,
    der_of: &[Option<VarId>],
) -> Result<Vec<Option<VarId>>> {
    if der_of.len() != n_vars {
        return Err(StructureError::LengthMismatch {
            what: "der_of",
            expected: n_vars,
            got: der_of.len(),
        });
    }
    let mut anti = vec![None; n_vars];
    for (v, d) in der_of.iter().enumerate() {
        if let Some(d) = *d {
            if d.idx() >= n_vars {
                return Err(StructureError::VarOutOfRange { var: d, n_vars });
            }
            if d.idx() == v || anti[d.idx()].is_some() {
                return Err(StructureError::InvalidDerivativeChain(d));
            }
            anti[d.idx()] = Some(VarId::from_idx(v));
        }
    }
    // Walk chains from their bases; anything unreached lies on a cycle.
    let mut reached = vec![false; n_vars];
    for (v, a) in anti.iter().enumerate() {
        if a.is_none() {
            let mut cur = Some(VarId::from_idx(v));
            while let Some(c) = cur {
                reached[c.idx()] = true;
                cur = der_of[c.idx()];
            }
        }
    }
    if let Some(v) = reached.iter().position(|r| !r) {
        return Err(StructureError::InvalidDerivativeChain(VarId::from_idx(v)));
    }
    Ok(anti)
}

/// The inverse of a derivative table (`anti[w] = Some(v)` when `der_of[v] = Some(w)`), validated
/// exactly as the Pantelides functions validate their `der_of` (in range, injective, acyclic),
/// with the same errors. `O(n)`.
pub fn derivative_inverse(der_of: &[Option<VarId>]) -> Result<Vec<Option<VarId>>> {
    check_der_chains(der_of.len(), der_of)
}

/// Pantelides index reduction with the default structural differentiation rule: the incidence
/// of `d/dt e` is every variable `v` of `e` plus `der(v)`. See [`pantelides_with`].
pub fn pantelides(
    inc: &Incidence,
    der_of: &[Option<VarId>],
    opts: &PantelidesOptions,
) -> Result<PantelidesResult> {
    pantelides_with(inc, der_of, opts, |r: &DiffRequest<'_>| {
        r.structural.to_vec()
    })
}

/// Pantelides index reduction (structural part).
///
/// `inc` covers all variables; `der_of[v] = Some(w)` means `w = der(v)`. The unknowns matched
/// are the highest-derivative variables (no `der_of`); algebraic variables are their own highest
/// derivative. For each equation an augmenting path restricted to highest-derivative variables
/// is sought; on failure every visited equation is differentiated and every visited variable
/// gets a new derivative (ids appended), the assignment is shifted to the derivatives, and the
/// search repeats from the derivative of the equation.
///
/// `diff` returns the true incidence of each differentiated equation (the compiler does real
/// symbolic differentiation, so terms can cancel); it must be a subset of
/// [`DiffRequest::structural`], else `InvalidDifferentiatedIncidence`. Solvable flags of new
/// rows: `der(v)` is solvable in `d/dt e` iff `v` was solvable in `e` (a constant coefficient
/// survives differentiation); other entries are not solvable.
///
/// Before starting, a maximum matching on the system with each variable identified with all its
/// derivatives must cover every equation; otherwise Pantelides would loop forever and
/// `StructurallySingular` is returned with a small offending subset. `max_differentiations` is
/// an additional guard.
///
/// Complexity: one Hopcroft-Karp matching (`O(E sqrt V)`, typically linear), then one
/// iterative DFS per equation left unmatched, each costing the size of the region it visits
/// (generation-stamped colours, no `O(n)` reset). Worst case `O(n E)` as in the paper; in
/// practice linear in the size of the final (differentiated) system.
pub fn pantelides_with<F>(
    inc: &Incidence,
    der_of: &[Option<VarId>],
    opts: &PantelidesOptions,
    mut diff: F,
) -> Result<PantelidesResult>
where
    F: FnMut(&DiffRequest<'_>) -> Vec<VarId>,
{
    run(Cow::Borrowed(inc), der_of, opts, |r| {
        diff(r).into_iter().map(|v| (v, None)).collect()
    })
}

/// [`pantelides_with`] taking the incidence by value: the result's incidence grows from it in
/// place instead of from a copy (for callers that have no further use for it). Same result.
pub fn pantelides_with_owned<F>(
    inc: Incidence,
    der_of: &[Option<VarId>],
    opts: &PantelidesOptions,
    mut diff: F,
) -> Result<PantelidesResult>
where
    F: FnMut(&DiffRequest<'_>) -> Vec<VarId>,
{
    run(Cow::Owned(inc), der_of, opts, |r| {
        diff(r).into_iter().map(|v| (v, None)).collect()
    })
}

/// Like [`pantelides_with`], but the callback also returns each entry's `solvable` flag for
/// the differentiated equation (the compiler knows it from the derivative expression).
/// Same complexity.
pub fn pantelides_with_flags<F>(
    inc: &Incidence,
    der_of: &[Option<VarId>],
    opts: &PantelidesOptions,
    mut diff: F,
) -> Result<PantelidesResult>
where
    F: FnMut(&DiffRequest<'_>) -> Vec<(VarId, bool)>,
{
    run(Cow::Borrowed(inc), der_of, opts, |r| {
        diff(r).into_iter().map(|(v, s)| (v, Some(s))).collect()
    })
}

fn run<F>(
    inc: Cow<'_, Incidence>,
    der_of: &[Option<VarId>],
    opts: &PantelidesOptions,
    mut diff: F,
) -> Result<PantelidesResult>
where
    F: FnMut(&DiffRequest<'_>) -> Vec<(VarId, Option<bool>)>,
{
    let n_eqs0 = inc.n_eqs();
    let n_vars0 = inc.n_vars();
    let mut anti_der = check_der_chains(n_vars0, der_of)?;
    let mut der_of = der_of.to_vec();

    // Initial maximum matching on highest-derivative variables.
    let allowed: Vec<bool> = der_of.iter().map(|d| d.is_none()).collect();
    let mut m = maximum_matching(
        &inc,
        &MatchOptions {
            allowed_vars: Some(&allowed),
            ..Default::default()
        },
    )?;
    drop(allowed);
    // Every derivative chain has exactly one highest derivative, so a matching that already
    // covers every equation maps injectively onto the chains: the pre-check's collapsed system
    // then has a covering matching too and cannot fail. Only otherwise (index reduction ahead)
    // is it run, before any differentiation, as before.
    if !m.covers_all_eqs() {
        structural_precheck(&inc, &der_of, &anti_der)?;
    }

    let mut inc = inc.into_owned();
    let mut eq_der: Vec<Option<EqId>> = vec![None; n_eqs0];
    let mut eq_anti: Vec<Option<EqId>> = vec![None; n_eqs0];
    let mut eq_root: Vec<EqId> = (0..n_eqs0).map(EqId::from_idx).collect();
    let mut eq_ord: Vec<u32> = vec![0; n_eqs0];
    let mut diff_count = vec![0u32; n_eqs0];

    // Colour stamps.
    let mut eq_col: Vec<u32> = vec![0; n_eqs0];
    let mut var_col: Vec<u32> = vec![0; n_vars0];
    let mut gen = 0u32;
    let mut col_eqs: Vec<EqId> = Vec::new();
    let mut col_vars: Vec<VarId> = Vec::new();
    // DFS stack: (eq, position in row), and the variable used to enter each non-root eq.
    let mut stack: Vec<(EqId, u32)> = Vec::new();
    let mut via: Vec<VarId> = Vec::new();
    // Scratch for building rows.
    let mut row_stamp: Vec<u64> = vec![0; n_vars0];
    let mut row_gen = 0u64;
    let mut structural: Vec<VarId> = Vec::new();
    let mut entries: Vec<(VarId, bool)> = Vec::new();
    let mut solv_vars: Vec<VarId> = Vec::new();
    let mut solv_mark: Vec<bool> = vec![false; n_vars0];

    for k0 in 0..n_eqs0 {
        let mut k = EqId::from_idx(k0);
        // Follow k to its current highest derivative.
        while let Some(d) = eq_der[k.idx()] {
            k = d;
        }
        if m.var_of(k).is_some() {
            continue;
        }
        loop {
            // --- augmenting path search from k, restricted to highest-derivative vars ---
            gen = gen.wrapping_add(1);
            if gen == 0 {
                eq_col.iter_mut().for_each(|x| *x = 0);
                var_col.iter_mut().for_each(|x| *x = 0);
                gen = 1;
            }
            col_eqs.clear();
            col_vars.clear();
            stack.clear();
            via.clear();
            eq_col[k.idx()] = gen;
            col_eqs.push(k);
            stack.push((k, 0));
            let mut success = false;
            'dfs: while let Some(&(e, pos)) = stack.last() {
                let row = inc.vars(e);
                if pos == 0 {
                    // Look-ahead: a free highest-derivative variable ends the path.
                    if let Some(&f) = row
                        .iter()
                        .find(|v| der_of[v.idx()].is_none() && m.eq_of(**v).is_none())
                    {
                        m.set(e, f);
                        for i in (0..via.len()).rev() {
                            m.set(stack[i].0, via[i]);
                        }
                        success = true;
                        break 'dfs;
                    }
                }
                let mut p = pos as usize;
                let mut next = None;
                while p < row.len() {
                    let v = row[p];
                    p += 1;
                    if der_of[v.idx()].is_some() || var_col[v.idx()] == gen {
                        continue;
                    }
                    var_col[v.idx()] = gen;
                    col_vars.push(v);
                    if let Some(w) = m.eq_of(v) {
                        if eq_col[w.idx()] != gen {
                            next = Some((v, w));
                            break;
                        }
                    }
                }
                if let Some(top) = stack.last_mut() {
                    top.1 = p as u32;
                }
                match next {
                    Some((v, w)) => {
                        eq_col[w.idx()] = gen;
                        col_eqs.push(w);
                        via.push(v);
                        stack.push((w, 0));
                    }
                    None => {
                        stack.pop();
                        via.pop();
                    }
                }
            }
            if success {
                break;
            }

            // --- failure: differentiate coloured equations, create derivatives of coloured vars
            for &v in &col_vars {
                let nv = der_of.len();
                if nv >= MAX_IDS {
                    return Err(StructureError::TooLarge {
                        what: "n_vars",
                        got: nv + 1,
                        max: MAX_IDS,
                    });
                }
                let dv = VarId::from_idx(nv);
                der_of[v.idx()] = Some(dv);
                der_of.push(None);
                anti_der.push(Some(v));
                var_col.push(0);
                row_stamp.push(0);
                solv_mark.push(false);
            }
            inc.grow_vars(der_of.len());
            for &e in &col_eqs {
                let root = eq_root[e.idx()];
                let order = eq_ord[e.idx()] + 1;
                if order > opts.max_differentiations {
                    return Err(StructureError::DifferentiationLimit {
                        eq: root,
                        limit: opts.max_differentiations,
                    });
                }
                // Make sure every variable of e has a derivative (true by construction for a
                // failed search; kept for robustness with callers' incidence).
                for i in 0..inc.vars(e).len() {
                    let v = inc.vars(e)[i];
                    if der_of[v.idx()].is_none() {
                        let dv = VarId::from_idx(der_of.len());
                        der_of[v.idx()] = Some(dv);
                        der_of.push(None);
                        anti_der.push(Some(v));
                        var_col.push(0);
                        row_stamp.push(0);
                        solv_mark.push(false);
                    }
                }
                inc.grow_vars(der_of.len());
                let new_eq = EqId::from_idx(inc.n_eqs());
                if new_eq.idx() >= MAX_IDS {
                    return Err(StructureError::TooLarge {
                        what: "n_eqs",
                        got: new_eq.idx() + 1,
                        max: MAX_IDS,
                    });
                }
                structural.clear();
                structural.extend_from_slice(inc.vars(e));
                for i in 0..inc.vars(e).len() {
                    let v = inc.vars(e)[i];
                    if let Some(d) = der_of[v.idx()] {
                        structural.push(d);
                    }
                }
                // Dedupe structural (e may contain both v and der(v)).
                row_gen += 1;
                structural.retain(|v| {
                    let fresh = row_stamp[v.idx()] != row_gen;
                    row_stamp[v.idx()] = row_gen;
                    fresh
                });
                let req = DiffRequest {
                    eq: e,
                    new_eq,
                    original: root,
                    order,
                    vars: inc.vars(e),
                    structural: &structural,
                    der_of: &der_of,
                };
                let actual = diff(&req);
                // Solvable entries of e, for O(1) flag propagation.
                solv_vars.clear();
                solv_vars.extend(inc.entries(e).filter(|x| x.1).map(|x| x.0));
                for &sv in &solv_vars {
                    solv_mark[sv.idx()] = true;
                }
                // Validate against structural (stamped with row_gen) and dedupe.
                let check_gen = row_gen;
                row_gen += 1;
                entries.clear();
                for &(v, flag) in &actual {
                    let st = row_stamp.get(v.idx()).copied();
                    if st == Some(row_gen) {
                        continue; // duplicate
                    }
                    if st != Some(check_gen) {
                        return Err(StructureError::InvalidDifferentiatedIncidence {
                            eq: e,
                            var: v,
                        });
                    }
                    row_stamp[v.idx()] = row_gen;
                    let solv = flag
                        .unwrap_or_else(|| anti_der[v.idx()].is_some_and(|a| solv_mark[a.idx()]));
                    entries.push((v, solv));
                }
                for &sv in &solv_vars {
                    solv_mark[sv.idx()] = false;
                }
                let got = inc.push_row_raw(&entries);
                debug_assert_eq!(got, new_eq);
                eq_der[e.idx()] = Some(new_eq);
                eq_der.push(None);
                eq_anti.push(Some(e));
                eq_root.push(root);
                eq_ord.push(order);
                eq_col.push(0);
                diff_count[root.idx()] = diff_count[root.idx()].max(order);
            }
            m.grow(inc.n_eqs(), inc.n_vars());
            // Shift the assignment to the derivatives.
            for &v in &col_vars {
                if let Some(e) = m.eq_of(v) {
                    let (Some(de), Some(dv)) = (eq_der[e.idx()], der_of[v.idx()]) else {
                        continue;
                    };
                    m.set(de, dv);
                }
            }
            // Unmatch anything that is no longer highest order (old assignments).
            for &e in &col_eqs {
                m.unset_eq(e);
            }
            k = match eq_der[k.idx()] {
                Some(d) => d,
                None => break,
            };
        }
    }

    Ok(PantelidesResult {
        incidence: inc,
        der_of,
        anti_der,
        eq_der,
        eq_anti,
        diff_count,
        matching: m,
        n_orig_eqs: n_eqs0,
        n_orig_vars: n_vars0,
    })
}

/// Pre-check: identify each variable with its whole derivative chain and require a matching
/// covering every equation. `O(E sqrt V)`.
fn structural_precheck(
    inc: &Incidence,
    der_of: &[Option<VarId>],
    anti_der: &[Option<VarId>],
) -> Result<()> {
    let n = der_of.len();
    let mut base = vec![VarId(0); n];
    for (v, a) in anti_der.iter().enumerate() {
        if a.is_none() {
            let mut cur = Some(VarId::from_idx(v));
            while let Some(c) = cur {
                base[c.idx()] = VarId::from_idx(v);
                cur = der_of[c.idx()];
            }
        }
    }
    let mut offsets = Vec::with_capacity(inc.n_eqs() + 1);
    offsets.push(0u32);
    let mut vars = Vec::with_capacity(inc.n_entries());
    for e in inc.eqs() {
        vars.extend(inc.vars(e).iter().map(|v| base[v.idx()]));
        offsets.push(vars.len() as u32);
    }
    // Rows of `inc` have at most `MAX_IDS` entries in all, so the offsets fit.
    let collapsed = Incidence::from_csr(n, offsets, vars)?;
    let m = maximum_matching(&collapsed, &MatchOptions::default())?;
    if let Some(&e) = m.unmatched_eqs().first() {
        let o = crate::over_determined_subset(&collapsed, &m, None, e)?;
        return Err(StructureError::StructurallySingular {
            eqs: o.eqs,
            vars: o.vars,
        });
    }
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::verify::verify_pantelides;

    /// Pendulum, first-order form. vars: x0 y1 vx2 vy3 F4 dx5 dy6 dvx7 dvy8.
    /// e0: dx = vx ; e1: dy = vy ; e2: dvx = -x F ; e3: dvy = -y F - g ; e4: x^2 + y^2 = L^2.
    pub(crate) fn pendulum() -> (Incidence, Vec<Option<VarId>>) {
        let v = VarId;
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
        der[0] = Some(v(5));
        der[1] = Some(v(6));
        der[2] = Some(v(7));
        der[3] = Some(v(8));
        (inc, der)
    }

    #[test]
    fn pendulum_index3() {
        let (inc, der) = pendulum();
        let r = pantelides(&inc, &der, &PantelidesOptions::default()).unwrap();
        verify_pantelides(&r).unwrap();
        // Constraint twice, dx = vx and dy = vy once, dynamics not at all.
        assert_eq!(r.diff_count, vec![1, 1, 0, 0, 2]);
        // New vars: der(dx) = v9, der(dy) = v10.
        assert_eq!(r.der_of[5], Some(VarId(9)));
        assert_eq!(r.der_of[6], Some(VarId(10)));
        assert_eq!(r.der_of.len(), 11);
        // Equations: e5 = d/dt e4, then e6 = d e5, e7 = d e0, e8 = d e1 (DFS colour order).
        assert_eq!(r.eq_chain(EqId(4)).len(), 3);
        let hi = r.highest_eqs();
        assert_eq!(hi.len(), 5);
        let hv = r.highest_vars();
        assert_eq!(hv, vec![VarId(4), VarId(7), VarId(8), VarId(9), VarId(10)]);
        // Final matching is perfect between highest eqs and highest vars; F by a dynamics eq.
        for &e in &hi {
            assert!(r.matching.var_of(e).is_some());
        }
        assert_eq!(r.matching.eq_of(VarId(4)), Some(EqId(2)));
        let dd = r.eq_chain(EqId(4))[2];
        let mut row: Vec<u32> = r.incidence.vars(dd).iter().map(|v| v.0).collect();
        row.sort();
        assert_eq!(row, vec![0, 1, 5, 6, 9, 10]);
        // Solvable flag propagation: d/dt(dx = vx) is solvable for der(dx) and der(vx).
        let e0d = r.eq_der[0].unwrap();
        assert!(r.incidence.is_solvable(e0d, VarId(9)));
        assert!(r.incidence.is_solvable(e0d, VarId(7)));
    }

    #[test]
    fn index1_untouched() {
        // x' = -x + y ; 0 = y - x. vars x0, dx1, y2.
        let inc = Incidence::from_u32_lists(3, &[&[1, 0, 2], &[2, 0]]).unwrap();
        let der = vec![Some(VarId(1)), None, None];
        let r = pantelides(&inc, &der, &PantelidesOptions::default()).unwrap();
        assert_eq!(r.diff_count, vec![0, 0]);
        assert_eq!(r.incidence.n_eqs(), 2);
        verify_pantelides(&r).unwrap();
    }

    #[test]
    fn callback_incidence_used_and_validated() {
        let (inc, der) = pendulum();
        let mut calls = Vec::new();
        let r = pantelides_with(&inc, &der, &PantelidesOptions::default(), |q| {
            calls.push((q.eq, q.new_eq, q.original, q.order));
            // Drop the non-derivative part of each row: keep only derivatives.
            q.structural
                .iter()
                .copied()
                .filter(|v| q.der_of.contains(&Some(*v)) && !q.vars.contains(v))
                .collect()
        })
        .unwrap();
        assert_eq!(calls[0], (EqId(4), EqId(5), EqId(4), 1));
        assert!(calls.iter().any(|c| c.2 == EqId(4) && c.3 == 2));
        let d1 = r.eq_der[4].unwrap();
        let mut row: Vec<u32> = r.incidence.vars(d1).iter().map(|v| v.0).collect();
        row.sort();
        assert_eq!(row, vec![5, 6]);
        // A callback inventing a variable is rejected.
        let e = pantelides_with(&inc, &der, &PantelidesOptions::default(), |_| {
            vec![VarId(4)]
        });
        assert!(matches!(
            e,
            Err(StructureError::InvalidDifferentiatedIncidence { .. })
        ));
    }

    #[test]
    fn verifier_catches_corruption() {
        let (inc, der) = pendulum();
        let good = pantelides(&inc, &der, &PantelidesOptions::default()).unwrap();
        verify_pantelides(&good).unwrap();
        let mut bad = good.clone();
        bad.diff_count[4] = 1;
        assert!(verify_pantelides(&bad).is_err());
        let mut bad = good.clone();
        bad.matching.unset_eq(EqId(2));
        assert!(verify_pantelides(&bad).is_err());
        let mut bad = good.clone();
        // Cycle e0 -> e7 -> e0.
        let e7 = bad.eq_der[0].unwrap();
        bad.eq_der[e7.idx()] = Some(EqId(0));
        bad.eq_anti[0] = Some(e7);
        assert!(verify_pantelides(&bad).is_err());
        assert!(bad.eq_chain(EqId(0)).len() <= bad.eq_der.len() + 1);
        let _ = bad.original_eq(EqId(0));
        let mut bad = good.clone();
        bad.der_of[9] = Some(VarId(5)); // der(der(dx)) = dx: cycle
        bad.anti_der[5] = Some(VarId(9));
        assert!(verify_pantelides(&bad).is_err());
        assert!(crate::dummy_derivatives(&bad, &[crate::StatePriority::Default; 9]).is_err());
    }

    #[test]
    fn callback_flags_used() {
        let (inc, der) = pendulum();
        let r = pantelides_with_flags(&inc, &der, &PantelidesOptions::default(), |q| {
            q.structural.iter().map(|&v| (v, false)).collect()
        })
        .unwrap();
        let e0d = r.eq_der[0].unwrap();
        assert!(!r.incidence.is_solvable(e0d, VarId(9)));
        assert_eq!(r.diff_count, vec![1, 1, 0, 0, 2]);
    }

    #[test]
    fn singular_detected_before_looping() {
        // x' = 1 ; x = 2  with an extra x = 3: 3 eqs on {x, x'} collapsed to one var.
        let inc = Incidence::from_u32_lists(2, &[&[1], &[0], &[0]]).unwrap();
        let der = vec![Some(VarId(1)), None];
        match pantelides(&inc, &der, &PantelidesOptions::default()) {
            Err(StructureError::StructurallySingular { eqs, vars }) => {
                assert_eq!(vars, vec![VarId(0)]);
                assert_eq!(eqs.len(), 2);
            }
            other => panic!("expected singular, got {other:?}"),
        }
        // Two eqs in y only, y algebraic: singular as well.
        let inc = Incidence::from_u32_lists(1, &[&[0], &[0]]).unwrap();
        assert!(matches!(
            pantelides(&inc, &[None], &PantelidesOptions::default()),
            Err(StructureError::StructurallySingular { .. })
        ));
    }

    #[test]
    fn differentiation_limit() {
        let (inc, der) = pendulum();
        let e = pantelides(
            &inc,
            &der,
            &PantelidesOptions {
                max_differentiations: 1,
            },
        );
        assert_eq!(
            e,
            Err(StructureError::DifferentiationLimit {
                eq: EqId(4),
                limit: 1
            })
        );
    }

    #[test]
    fn bad_chains() {
        let inc = Incidence::from_u32_lists(2, &[&[0, 1]]).unwrap();
        let opts = PantelidesOptions::default();
        assert!(pantelides(&inc, &[Some(VarId(1)), Some(VarId(0))], &opts).is_err());
        assert!(pantelides(&inc, &[Some(VarId(0)), None], &opts).is_err());
        assert!(pantelides(&inc, &[Some(VarId(5)), None], &opts).is_err());
        assert!(pantelides(&inc, &[None], &opts).is_err());
    }

    #[test]
    fn high_index_chain() {
        // x1' = x2, x2' = x3, ..., constraint x1 = sin t: an index-(n+1) system.
        // vars: x_i = i (0..n), dx_i = n + i.  eqs: dx_i = x_{i+1} (i < n-1), dx_{n-1} = u (var 2n),
        // constraint x_0 = f(t).
        let n = 5u32;
        let mut rows: Vec<Vec<VarId>> = Vec::new();
        for i in 0..n - 1 {
            rows.push(vec![VarId(n + i), VarId(i + 1)]);
        }
        rows.push(vec![VarId(2 * n - 1), VarId(2 * n)]);
        rows.push(vec![VarId(0)]);
        let inc = Incidence::from_lists(2 * n as usize + 1, &rows).unwrap();
        let mut der = vec![None; 2 * n as usize + 1];
        for i in 0..n {
            der[i as usize] = Some(VarId(n + i));
        }
        let r = pantelides(&inc, &der, &PantelidesOptions::default()).unwrap();
        verify_pantelides(&r).unwrap();
        assert_eq!(r.diff_count[n as usize], n);
        for i in 0..n as usize {
            assert_eq!(r.diff_count[i], n - 1 - i as u32);
        }
    }
}
