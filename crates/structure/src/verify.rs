//! Invariant checkers (cranelift-style verifiers). Cheap enough (`O(E + n)`) to call from the
//! compiler in debug builds; every algorithm's tests use them.

use crate::error::{Result, StructureError};
use crate::{Blt, EqId, Incidence, Matching, TearingResult, VarId};

fn fail<T>(msg: String) -> Result<T> {
    Err(StructureError::Verify(msg))
}

/// Check that `m` is a valid matching for `inc`: sizes agree, both tables are mutually inverse,
/// and every matched pair is an entry of the incidence. `O(E + n)`.
pub fn verify_matching(inc: &Incidence, m: &Matching) -> Result<()> {
    if m.n_eqs() != inc.n_eqs() || m.n_vars() != inc.n_vars() {
        return Err(StructureError::InvalidMatching(format!(
            "matching is {}x{}, incidence is {}x{}",
            m.n_eqs(),
            m.n_vars(),
            inc.n_eqs(),
            inc.n_vars()
        )));
    }
    for (e, v) in m.eq_to_var().iter().enumerate() {
        let e = EqId::from_idx(e);
        if let Some(v) = *v {
            if m.eq_of(v) != Some(e) {
                return Err(StructureError::InvalidMatching(format!(
                    "{e}->{v} but {v}->{:?}",
                    m.eq_of(v)
                )));
            }
            if !inc.contains(e, v) {
                return Err(StructureError::InvalidMatching(format!(
                    "{e} matched to {v} which it does not contain"
                )));
            }
        }
    }
    for (v, e) in m.var_to_eq().iter().enumerate() {
        let v = VarId::from_idx(v);
        if let Some(e) = *e {
            if m.var_of(e) != Some(v) {
                return Err(StructureError::InvalidMatching(format!(
                    "{v}->{e} but {e}->{:?}",
                    m.var_of(e)
                )));
            }
        }
    }
    Ok(())
}

/// Check that `m` is valid and maximum (no augmenting path from an unmatched equation to an
/// unmatched allowed variable), by one alternating BFS. `O(E + n)`.
pub fn verify_maximum(inc: &Incidence, m: &Matching, allowed: Option<&[bool]>) -> Result<()> {
    verify_matching(inc, m)?;
    if let Some(a) = allowed {
        if a.len() != inc.n_vars() {
            return Err(StructureError::LengthMismatch {
                what: "allowed_vars",
                expected: inc.n_vars(),
                got: a.len(),
            });
        }
        for (v, e) in m.var_to_eq().iter().enumerate() {
            if e.is_some() && !a[v] {
                return fail(format!("disallowed {} is matched", VarId::from_idx(v)));
            }
        }
    }
    crate::dm::over_reach(inc, m, allowed, None).map(|_| ())
}

/// Check that `b` is a BLT order for `(inc, m)`: every matched equation appears in exactly one
/// block, each block's `vars` are the matched variables of its `eqs`, and every equation uses
/// only variables computed in its own or an earlier block (or unmatched variables). Only
/// topological validity is checked, not that blocks are minimal. `O(E + n)`.
pub fn verify_blt(inc: &Incidence, m: &Matching, b: &Blt) -> Result<()> {
    verify_matching(inc, m)?;
    let block_of = b.block_of_eq(inc.n_eqs());
    let mut seen = vec![false; inc.n_eqs()];
    for (bi, block) in b.blocks().enumerate() {
        if block.eqs.len() != block.vars.len() || block.is_empty() {
            return fail(format!("block {bi} malformed"));
        }
        for (&e, &v) in block.eqs.iter().zip(block.vars) {
            inc.check_eq(e)?;
            if std::mem::replace(&mut seen[e.idx()], true) {
                return fail(format!("{e} appears twice"));
            }
            if m.var_of(e) != Some(v) {
                return fail(format!(
                    "block {bi}: {e} listed with {v}, matched to {:?}",
                    m.var_of(e)
                ));
            }
        }
    }
    for e in inc.eqs() {
        if m.var_of(e).is_some() && !seen[e.idx()] {
            return fail(format!("matched {e} missing from BLT"));
        }
        let be = block_of[e.idx()];
        if be == u32::MAX {
            continue;
        }
        for &v in inc.vars(e) {
            if let Some(f) = m.eq_of(v) {
                let bf = block_of[f.idx()];
                if bf > be {
                    return fail(format!(
                        "{e} (block {be}) uses {v} computed by {f} in later block {bf}"
                    ));
                }
            }
        }
    }
    Ok(())
}

/// Check a tearing result for the block `(eqs, vars)` of `inc`:
/// * tear vars, assigned vars partition `vars`; assigned eqs and residuals partition `eqs`;
/// * each assignment `(e, v)` has `v` solvable in `e`, and every other block variable of `e` is
///   a tear variable or assigned by an earlier assignment;
/// * `#residuals == #tears` when the block is square.
///
/// `O(entries of the block + n_vars)`.
pub fn verify_tearing(
    inc: &Incidence,
    eqs: &[EqId],
    vars: &[VarId],
    t: &TearingResult,
) -> Result<()> {
    const NOT_IN: u8 = 0;
    const PENDING: u8 = 1;
    const KNOWN: u8 = 2;
    let mut state = vec![NOT_IN; inc.n_vars()];
    for &v in vars {
        inc.check_var(v)?;
        if state[v.idx()] != NOT_IN {
            return fail(format!("{v} listed twice in block"));
        }
        state[v.idx()] = PENDING;
    }
    let mut eq_used = rustc_hash::FxHashMap::default();
    for &e in eqs {
        inc.check_eq(e)?;
        if eq_used.insert(e, false).is_some() {
            return fail(format!("{e} listed twice in block"));
        }
    }
    for &v in &t.tear_vars {
        if state.get(v.idx()) != Some(&PENDING) {
            return fail(format!("tear var {v} not a (fresh) block variable"));
        }
        state[v.idx()] = KNOWN;
    }
    for &(e, v) in &t.assignments {
        match eq_used.get_mut(&e) {
            Some(u) if !*u => *u = true,
            _ => return fail(format!("assignment uses {e}: not in block or used twice")),
        }
        if state.get(v.idx()) != Some(&PENDING) {
            return fail(format!("{v} assigned but not a pending block variable"));
        }
        if !inc.is_solvable(e, v) {
            return fail(format!("{e} is not solvable for {v}"));
        }
        for &w in inc.vars(e) {
            if w != v && state[w.idx()] == PENDING {
                return fail(format!("{e} computes {v} but needs {w}, not yet known"));
            }
        }
        state[v.idx()] = KNOWN;
    }
    for &r in &t.residuals {
        match eq_used.get_mut(&r) {
            Some(u) if !*u => *u = true,
            _ => return fail(format!("residual {r}: not in block or used twice")),
        }
    }
    if let Some((e, _)) = eq_used.iter().find(|(_, u)| !**u) {
        return fail(format!("{e} neither assigned nor residual"));
    }
    if let Some(&v) = vars.iter().find(|v| state[v.idx()] != KNOWN) {
        return fail(format!("{v} neither torn nor assigned"));
    }
    if eqs.len() == vars.len() && t.residuals.len() != t.tear_vars.len() {
        return fail(format!(
            "square block with {} residuals but {} tear vars",
            t.residuals.len(),
            t.tear_vars.len()
        ));
    }
    Ok(())
}

/// Check a Pantelides result: derivative tables are mutually inverse, each differentiated
/// equation's incidence is within `vars(e) ∪ der(vars(e))`, `diff_count` matches the chains,
/// and the matching is valid, pairs every highest-order equation with a highest-derivative
/// variable and matches nothing else. `O(E + n)`.
pub fn verify_pantelides(r: &crate::PantelidesResult) -> Result<()> {
    let inc = &r.incidence;
    let (ne, nv) = (inc.n_eqs(), inc.n_vars());
    if r.der_of.len() != nv
        || r.anti_der.len() != nv
        || r.eq_der.len() != ne
        || r.eq_anti.len() != ne
    {
        return fail("table sizes disagree with incidence".into());
    }
    if r.diff_count.len() != r.n_orig_eqs || r.n_orig_eqs > ne || r.n_orig_vars > nv {
        return fail("original sizes inconsistent".into());
    }
    crate::pantelides::check_der_chains(nv, &r.der_of)?;
    for v in 0..nv {
        if let Some(d) = r.der_of[v] {
            if r.anti_der.get(d.idx()) != Some(&Some(VarId::from_idx(v))) {
                return fail(format!("der_of/anti_der disagree at v{v}"));
            }
        }
        if let Some(a) = r.anti_der[v] {
            if r.der_of.get(a.idx()) != Some(&Some(VarId::from_idx(v))) {
                return fail(format!("anti_der/der_of disagree at v{v}"));
            }
        }
    }
    let mut stamp = vec![u32::MAX; nv];
    for e in 0..ne {
        let eid = EqId::from_idx(e);
        if let Some(d) = r.eq_der[e] {
            if r.eq_anti.get(d.idx()) != Some(&Some(eid)) {
                return fail(format!("eq_der/eq_anti disagree at {eid}"));
            }
            for &v in inc.vars(eid) {
                stamp[v.idx()] = e as u32;
                if let Some(dv) = r.der_of[v.idx()] {
                    stamp[dv.idx()] = e as u32;
                }
            }
            for &w in inc.vars(d) {
                if stamp[w.idx()] != e as u32 {
                    return fail(format!("{d} = d/dt {eid} contains unrelated {w}"));
                }
            }
        }
        if let Some(a) = r.eq_anti[e] {
            if r.eq_der.get(a.idx()) != Some(&Some(eid)) {
                return fail(format!("eq_anti/eq_der disagree at {eid}"));
            }
            if e < r.n_orig_eqs {
                return fail(format!("original equation {eid} has an antiderivative"));
            }
        } else if e >= r.n_orig_eqs {
            return fail(format!("new equation {eid} has no antiderivative"));
        }
    }
    // Every equation lies on a chain starting at an original one (no cycles).
    let mut reached = 0usize;
    for e in 0..r.n_orig_eqs {
        let mut cur = Some(EqId::from_idx(e));
        while let Some(c) = cur {
            reached += 1;
            if reached > ne {
                return fail("cycle in equation derivative chains".into());
            }
            cur = r.eq_der[c.idx()];
        }
    }
    if reached != ne {
        return fail("equation derivative chains do not cover all equations".into());
    }
    for (e, &c) in r.diff_count.iter().enumerate() {
        let len = r.eq_chain(EqId::from_idx(e)).len() as u32 - 1;
        if len != c {
            return fail(format!("diff_count[e{e}] = {c} but chain has {len}"));
        }
    }
    verify_matching(inc, &r.matching)?;
    for e in 0..ne {
        let eid = EqId::from_idx(e);
        let mv = r.matching.var_of(eid);
        match (r.eq_der[e].is_none(), mv) {
            (true, None) => return fail(format!("highest equation {eid} unmatched")),
            (false, Some(v)) => return fail(format!("differentiated {eid} still matched to {v}")),
            (true, Some(v)) if r.der_of[v.idx()].is_some() => {
                return fail(format!("{eid} matched to non-highest {v}"))
            }
            _ => {}
        }
    }
    Ok(())
}
