//! CSR incidence matrix (equations x variables) with optional per-entry `solvable` flags.

use crate::error::{Result, StructureError};
use crate::ids::MAX_IDS;
use crate::{EqId, VarId};

/// Sparse incidence of equations (rows) on variables (columns), stored CSR.
///
/// The entries of a row keep the order in which the caller supplied them (duplicates removed);
/// matching uses that order as a tie-break, so it is part of the deterministic contract.
///
/// Each entry optionally carries a `solvable` flag: the equation can be solved explicitly for that
/// variable (e.g. it appears linearly with a nonzero constant coefficient). Only tearing uses it;
/// without flags every entry is treated as not solvable.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Incidence {
    n_vars: usize,
    offsets: Vec<u32>,
    vars: Vec<VarId>,
    solvable: Option<Vec<bool>>,
}

/// Incremental builder for [`Incidence`]; push one equation at a time. `O(entries)` total.
#[derive(Clone, Debug)]
pub struct IncidenceBuilder {
    inc: Incidence,
    /// stamp[v] == current row + 1 when v already in the row (dedup in O(1)).
    stamp: Vec<u32>,
}

impl IncidenceBuilder {
    /// New builder over `n_vars` variables. Fails if `n_vars` exceeds the id range.
    pub fn new(n_vars: usize) -> Result<Self> {
        if n_vars > MAX_IDS {
            return Err(StructureError::TooLarge {
                what: "n_vars",
                got: n_vars,
                max: MAX_IDS,
            });
        }
        Ok(Self {
            inc: Incidence {
                n_vars,
                offsets: vec![0],
                vars: Vec::new(),
                solvable: None,
            },
            stamp: vec![0; n_vars],
        })
    }

    /// Append an equation with the given variables (none solvable). Duplicates are merged.
    /// Returns the new equation's id. `O(len)`.
    pub fn push_eq(&mut self, vars: &[VarId]) -> Result<EqId> {
        self.push_iter(vars.iter().map(|&v| (v, false)))
    }

    /// Append an equation with `(variable, solvable)` entries. Duplicates are merged (solvable if
    /// any duplicate says so). Returns the new equation's id. `O(len)`.
    pub fn push_eq_flags(&mut self, entries: &[(VarId, bool)]) -> Result<EqId> {
        self.push_iter(entries.iter().copied())
    }

    fn push_iter(&mut self, it: impl Iterator<Item = (VarId, bool)>) -> Result<EqId> {
        let row = self.inc.n_eqs();
        if row >= MAX_IDS {
            return Err(StructureError::TooLarge {
                what: "n_eqs",
                got: row + 1,
                max: MAX_IDS,
            });
        }
        let start = self.inc.vars.len();
        let mark = row as u32 + 1;
        for (v, s) in it {
            if v.idx() >= self.inc.n_vars {
                // Roll back the partial row.
                self.inc.vars.truncate(start);
                if let Some(f) = &mut self.inc.solvable {
                    f.truncate(start);
                }
                for st in self.stamp.iter_mut().filter(|x| **x == mark) {
                    *st = 0;
                }
                return Err(StructureError::VarOutOfRange {
                    var: v,
                    n_vars: self.inc.n_vars,
                });
            }
            if self.stamp[v.idx()] == mark {
                if s {
                    let pos = self.inc.vars[start..]
                        .iter()
                        .position(|&w| w == v)
                        .map(|p| p + start);
                    if let (Some(p), Some(f)) = (pos, &mut self.inc.solvable) {
                        f[p] = true;
                    }
                }
                continue;
            }
            self.stamp[v.idx()] = mark;
            if s && self.inc.solvable.is_none() {
                self.inc.solvable = Some(vec![false; self.inc.vars.len()]);
            }
            self.inc.vars.push(v);
            if let Some(f) = &mut self.inc.solvable {
                f.push(s);
            }
        }
        if self.inc.vars.len() > MAX_IDS {
            return Err(StructureError::TooLarge {
                what: "entries",
                got: self.inc.vars.len(),
                max: MAX_IDS,
            });
        }
        self.inc.offsets.push(self.inc.vars.len() as u32);
        Ok(EqId::from_idx(row))
    }

    /// Number of equations pushed so far.
    pub fn n_eqs(&self) -> usize {
        self.inc.n_eqs()
    }

    /// Finish building.
    pub fn finish(self) -> Incidence {
        self.inc
    }
}

impl Incidence {
    /// Build from one variable list per equation (entries not solvable). `O(entries)`.
    pub fn from_lists<L: AsRef<[VarId]>>(
        n_vars: usize,
        lists: impl IntoIterator<Item = L>,
    ) -> Result<Self> {
        let mut b = IncidenceBuilder::new(n_vars)?;
        for l in lists {
            b.push_eq(l.as_ref())?;
        }
        Ok(b.finish())
    }

    /// Build from CSR arrays, taking ownership of them: row `e` is
    /// `vars[offsets[e]..offsets[e + 1]]` (entries not solvable). The result equals
    /// [`Incidence::from_lists`] on those rows (duplicates within a row merged, first occurrence
    /// kept) without copying the entries into a second buffer. `O(entries)`; rows given strictly
    /// ascending (the usual case) are checked for duplicates without a per-variable table.
    pub fn from_csr(n_vars: usize, mut offsets: Vec<u32>, mut vars: Vec<VarId>) -> Result<Self> {
        if n_vars > MAX_IDS {
            return Err(StructureError::TooLarge {
                what: "n_vars",
                got: n_vars,
                max: MAX_IDS,
            });
        }
        if vars.len() > MAX_IDS {
            return Err(StructureError::TooLarge {
                what: "entries",
                got: vars.len(),
                max: MAX_IDS,
            });
        }
        if offsets.first() != Some(&0) || offsets.last().map(|&o| o as usize) != Some(vars.len()) {
            return Err(StructureError::LengthMismatch {
                what: "offsets (last entry)",
                expected: vars.len(),
                got: offsets.last().map_or(0, |&o| o as usize),
            });
        }
        let n_eqs = offsets.len() - 1;
        if n_eqs > MAX_IDS {
            return Err(StructureError::TooLarge {
                what: "n_eqs",
                got: n_eqs,
                max: MAX_IDS,
            });
        }
        // Entries are compacted in place (`w` trails the read position) once a row had
        // duplicates. A strictly ascending row has none and is only moved; any other row is
        // deduplicated with `stamp[v] == e + 1` marking `v` as seen in row `e` (the table is
        // allocated for the first such row only).
        let mut stamp: Vec<u32> = Vec::new();
        let mut w = 0usize;
        let mut lo = 0usize;
        for e in 0..n_eqs {
            let hi = offsets[e + 1] as usize;
            if hi < lo {
                return Err(StructureError::LengthMismatch {
                    what: "offsets (descending)",
                    expected: lo,
                    got: hi,
                });
            }
            let row = &vars[lo..hi];
            if let Some(&var) = row.iter().find(|v| v.idx() >= n_vars) {
                return Err(StructureError::VarOutOfRange { var, n_vars });
            }
            if row.windows(2).all(|p| p[0] < p[1]) {
                if w != lo {
                    vars.copy_within(lo..hi, w);
                }
                w += hi - lo;
            } else {
                if stamp.is_empty() {
                    stamp = vec![0; n_vars];
                }
                let mark = e as u32 + 1;
                for k in lo..hi {
                    let v = vars[k];
                    if stamp[v.idx()] != mark {
                        stamp[v.idx()] = mark;
                        vars[w] = v;
                        w += 1;
                    }
                }
            }
            lo = hi;
            offsets[e + 1] = w as u32;
        }
        vars.truncate(w);
        Ok(Self {
            n_vars,
            offsets,
            vars,
            solvable: None,
        })
    }

    /// Build from one `(variable, solvable)` list per equation. `O(entries)`.
    pub fn from_flagged_lists<L: AsRef<[(VarId, bool)]>>(
        n_vars: usize,
        lists: impl IntoIterator<Item = L>,
    ) -> Result<Self> {
        let mut b = IncidenceBuilder::new(n_vars)?;
        for l in lists {
            b.push_eq_flags(l.as_ref())?;
        }
        Ok(b.finish())
    }

    /// Convenience for tests and examples: rows of raw `u32` variable indices.
    pub fn from_u32_lists(n_vars: usize, lists: &[&[u32]]) -> Result<Self> {
        let mut b = IncidenceBuilder::new(n_vars)?;
        for l in lists {
            let row: Vec<VarId> = l.iter().map(|&v| VarId(v)).collect();
            b.push_eq(&row)?;
        }
        Ok(b.finish())
    }

    /// Number of equations (rows).
    pub fn n_eqs(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Number of variables (columns).
    pub fn n_vars(&self) -> usize {
        self.n_vars
    }

    /// Number of stored entries.
    pub fn n_entries(&self) -> usize {
        self.vars.len()
    }

    /// Whether any solvable flags were supplied.
    pub fn has_solvable_flags(&self) -> bool {
        self.solvable.is_some()
    }

    #[inline]
    fn range(&self, eq: EqId) -> std::ops::Range<usize> {
        self.offsets[eq.idx()] as usize..self.offsets[eq.idx() + 1] as usize
    }

    /// Variables of `eq`, in caller order. Returns an empty slice for out-of-range ids
    /// (use [`Incidence::check_eq`] to validate). `O(1)`.
    #[inline]
    pub fn vars(&self, eq: EqId) -> &[VarId] {
        if eq.idx() >= self.n_eqs() {
            return &[];
        }
        &self.vars[self.range(eq)]
    }

    /// Solvable flags of `eq`, parallel to [`Incidence::vars`]; `None` if no flags were supplied
    /// or `eq` is out of range. `O(1)`.
    #[inline]
    pub fn solvable(&self, eq: EqId) -> Option<&[bool]> {
        if eq.idx() >= self.n_eqs() {
            return None;
        }
        self.solvable.as_ref().map(|f| &f[self.range(eq)])
    }

    /// `(variable, solvable)` entries of `eq`.
    pub fn entries(&self, eq: EqId) -> impl Iterator<Item = (VarId, bool)> + '_ {
        let vars = self.vars(eq);
        let flags = self.solvable(eq);
        vars.iter()
            .enumerate()
            .map(move |(i, &v)| (v, flags.is_some_and(|f| f[i])))
    }

    /// Whether `var` occurs in `eq`. `O(row length)`.
    pub fn contains(&self, eq: EqId, var: VarId) -> bool {
        self.vars(eq).contains(&var)
    }

    /// Whether `var` occurs in `eq` with the solvable flag. `O(row length)`.
    pub fn is_solvable(&self, eq: EqId, var: VarId) -> bool {
        self.entries(eq).any(|(v, s)| v == var && s)
    }

    /// Error unless `eq < n_eqs`.
    pub fn check_eq(&self, eq: EqId) -> Result<()> {
        if eq.idx() < self.n_eqs() {
            Ok(())
        } else {
            Err(StructureError::EqOutOfRange {
                eq,
                n_eqs: self.n_eqs(),
            })
        }
    }

    /// Error unless `var < n_vars`.
    pub fn check_var(&self, var: VarId) -> Result<()> {
        if var.idx() < self.n_vars {
            Ok(())
        } else {
            Err(StructureError::VarOutOfRange {
                var,
                n_vars: self.n_vars,
            })
        }
    }

    /// Iterator over all equation ids.
    pub fn eqs(&self) -> impl ExactSizeIterator<Item = EqId> {
        (0..self.n_eqs() as u32).map(EqId)
    }

    /// The raw CSR arrays (row offsets, entries) for hot loops that index rows directly.
    #[inline]
    pub(crate) fn csr(&self) -> (&[u32], &[VarId]) {
        (&self.offsets, &self.vars)
    }

    /// Grow the column count (new variables have no entries). Crate-internal.
    pub(crate) fn grow_vars(&mut self, n_vars: usize) {
        if n_vars > self.n_vars {
            self.n_vars = n_vars;
        }
    }

    /// Append a row of already deduplicated, in-range entries. Crate-internal; the caller
    /// guarantees the invariants and the id range.
    pub(crate) fn push_row_raw(&mut self, entries: &[(VarId, bool)]) -> EqId {
        let row = self.n_eqs();
        let any_flag = entries.iter().any(|e| e.1);
        if any_flag && self.solvable.is_none() {
            self.solvable = Some(vec![false; self.vars.len()]);
        }
        for &(v, f) in entries {
            self.vars.push(v);
            if let Some(fl) = &mut self.solvable {
                fl.push(f);
            }
        }
        self.offsets.push(self.vars.len() as u32);
        EqId::from_idx(row)
    }

    /// Column view: for each variable, the equations containing it (ascending). `O(entries)`.
    pub fn transpose(&self) -> Transpose {
        let mut counts = vec![0u32; self.n_vars + 1];
        for v in &self.vars {
            counts[v.idx() + 1] += 1;
        }
        for i in 0..self.n_vars {
            counts[i + 1] += counts[i];
        }
        let offsets = counts.clone();
        let mut next = counts;
        let mut eqs = vec![EqId(0); self.vars.len()];
        let mut solvable = self.solvable.as_ref().map(|_| vec![false; self.vars.len()]);
        for e in 0..self.n_eqs() {
            let r = self.range(EqId::from_idx(e));
            for k in r {
                let v = self.vars[k].idx();
                let pos = next[v] as usize;
                next[v] += 1;
                eqs[pos] = EqId::from_idx(e);
                if let (Some(dst), Some(src)) = (&mut solvable, &self.solvable) {
                    dst[pos] = src[k];
                }
            }
        }
        Transpose {
            n_eqs: self.n_eqs(),
            offsets,
            eqs,
            solvable,
        }
    }

    /// Sub-incidence on the given equations (new row `i` = `eqs[i]`) keeping only variables
    /// with `keep_var[v]`, renumbered densely. Returns the sub-incidence and the map from new
    /// variable index to old id. `O(entries of the selected rows + n_vars)`.
    pub fn restrict(&self, eqs: &[EqId], keep_var: &[bool]) -> Result<(Incidence, Vec<VarId>)> {
        if keep_var.len() != self.n_vars {
            return Err(StructureError::LengthMismatch {
                what: "keep_var",
                expected: self.n_vars,
                got: keep_var.len(),
            });
        }
        let mut new_id = vec![u32::MAX; self.n_vars];
        let mut old = Vec::new();
        for (v, &k) in keep_var.iter().enumerate() {
            if k {
                new_id[v] = old.len() as u32;
                old.push(VarId::from_idx(v));
            }
        }
        let mut b = IncidenceBuilder::new(old.len())?;
        let mut row = Vec::new();
        for &e in eqs {
            self.check_eq(e)?;
            row.clear();
            row.extend(
                self.entries(e)
                    .filter(|(v, _)| new_id[v.idx()] != u32::MAX)
                    .map(|(v, s)| (VarId(new_id[v.idx()]), s)),
            );
            b.push_eq_flags(&row)?;
        }
        Ok((b.finish(), old))
    }
}

/// Column-major view of an [`Incidence`] (variables -> equations), produced by
/// [`Incidence::transpose`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Transpose {
    n_eqs: usize,
    offsets: Vec<u32>,
    eqs: Vec<EqId>,
    solvable: Option<Vec<bool>>,
}

impl Transpose {
    /// Equations containing `var`, ascending; empty for out-of-range ids. `O(1)`.
    #[inline]
    pub fn eqs(&self, var: VarId) -> &[EqId] {
        if var.idx() + 1 >= self.offsets.len() {
            return &[];
        }
        &self.eqs[self.offsets[var.idx()] as usize..self.offsets[var.idx() + 1] as usize]
    }

    /// Solvable flags parallel to [`Transpose::eqs`], if supplied.
    pub fn solvable(&self, var: VarId) -> Option<&[bool]> {
        if var.idx() + 1 >= self.offsets.len() {
            return None;
        }
        let r = self.offsets[var.idx()] as usize..self.offsets[var.idx() + 1] as usize;
        self.solvable.as_ref().map(|f| &f[r])
    }

    /// Number of variables (rows of the transpose).
    pub fn n_vars(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Number of equations (columns of the transpose).
    pub fn n_eqs(&self) -> usize {
        self.n_eqs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn build_dedup_and_transpose() {
        let mut b = IncidenceBuilder::new(3).unwrap();
        b.push_eq(&[VarId(2), VarId(0), VarId(2)]).unwrap();
        b.push_eq_flags(&[(VarId(1), true), (VarId(0), false)])
            .unwrap();
        b.push_eq(&[]).unwrap();
        let inc = b.finish();
        assert_eq!(inc.n_eqs(), 3);
        assert_eq!(inc.vars(EqId(0)), &[VarId(2), VarId(0)]);
        assert_eq!(inc.solvable(EqId(0)), Some(&[false, false][..]));
        assert!(inc.is_solvable(EqId(1), VarId(1)));
        assert!(!inc.is_solvable(EqId(1), VarId(0)));
        assert!(inc.vars(EqId(2)).is_empty());
        assert!(inc.vars(EqId(9)).is_empty());
        let t = inc.transpose();
        assert_eq!(t.eqs(VarId(0)), &[EqId(0), EqId(1)]);
        assert_eq!(t.eqs(VarId(1)), &[EqId(1)]);
        assert_eq!(t.eqs(VarId(2)), &[EqId(0)]);
        assert_eq!(t.solvable(VarId(1)), Some(&[true][..]));
    }

    #[test]
    fn out_of_range_rejected_and_rolled_back() {
        let mut b = IncidenceBuilder::new(2).unwrap();
        assert!(matches!(
            b.push_eq(&[VarId(0), VarId(5)]),
            Err(StructureError::VarOutOfRange { .. })
        ));
        assert_eq!(b.n_eqs(), 0);
        b.push_eq(&[VarId(0)]).unwrap();
        let inc = b.finish();
        assert_eq!(inc.n_entries(), 1);
        assert!(inc.check_eq(EqId(1)).is_err());
        assert!(inc.check_var(VarId(2)).is_err());
    }

    #[test]
    fn from_csr_matches_from_lists() {
        let rows: [&[u32]; 5] = [&[0, 2, 3], &[3, 1, 3, 0, 1], &[], &[2], &[1, 1]];
        let lists = Incidence::from_u32_lists(4, &rows).unwrap();
        let mut offsets = vec![0u32];
        let mut vars = Vec::new();
        for r in rows {
            vars.extend(r.iter().map(|&v| VarId(v)));
            offsets.push(vars.len() as u32);
        }
        let csr = Incidence::from_csr(4, offsets.clone(), vars.clone()).unwrap();
        assert_eq!(csr, lists);
        assert_eq!(csr.vars(EqId(1)), &[VarId(3), VarId(1), VarId(0)]);
        assert!(matches!(
            Incidence::from_csr(3, offsets.clone(), vars.clone()),
            Err(StructureError::VarOutOfRange { .. })
        ));
        let mut short = offsets.clone();
        short.pop();
        assert!(Incidence::from_csr(4, short, vars.clone()).is_err());
        let mut desc = offsets;
        desc[2] = 1;
        assert!(Incidence::from_csr(4, desc, vars).is_err());
        assert!(Incidence::from_csr(4, vec![], vec![]).is_err());
        assert_eq!(
            Incidence::from_csr(4, vec![0], vec![]).unwrap(),
            Incidence::from_u32_lists(4, &[]).unwrap()
        );
    }

    #[test]
    fn restrict_renumbers() {
        let inc = Incidence::from_u32_lists(4, &[&[0, 1, 3], &[2, 3]]).unwrap();
        let (sub, old) = inc
            .restrict(&[EqId(1), EqId(0)], &[false, true, true, true])
            .unwrap();
        assert_eq!(old, vec![VarId(1), VarId(2), VarId(3)]);
        assert_eq!(sub.vars(EqId(0)), &[VarId(1), VarId(2)]);
        assert_eq!(sub.vars(EqId(1)), &[VarId(0), VarId(2)]);
    }
}
