//! Linear solvers for the Newton iteration matrix: a small dense LU with partial pivoting and a
//! faer sparse LU whose symbolic analysis is computed once and numerically refactorized.

use crate::problem::Sparsity;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuRef, NumericLu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par};

/// Which linear solver the Newton iteration uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LinearSolverKind {
    /// Dense LU when `n <= 32`, sparse LU otherwise.
    #[default]
    Auto,
    /// Dense LU with partial pivoting (O(n^2) memory).
    Dense,
    /// faer sparse LU (symbolic analysis once, numeric refactorization per Jacobian).
    Sparse,
}

/// Rejects a forced dense solver for systems too large for n^2 storage.
pub(crate) fn check_kind(n: usize, kind: LinearSolverKind) -> Result<(), crate::SolverError> {
    if kind == LinearSolverKind::Dense && n > 8192 {
        return Err(crate::SolverError::InvalidInput(format!(
            "dense linear solver requested for n = {n} (n^2 storage); use the sparse solver"
        )));
    }
    Ok(())
}

/// A singular matrix: the equation (row) and variable (column) involved, when identifiable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Singular {
    pub row: Option<usize>,
    pub col: Option<usize>,
}

struct DenseLu {
    n: usize,
    a: Vec<f64>,
    piv: Vec<usize>,
}

struct SparseLu {
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    factor_mem: MemBuffer,
    solve_mem: MemBuffer,
    factored: bool,
}

enum Inner {
    Dense(DenseLu),
    Sparse(Box<SparseLu>),
}

/// LU factorization of a CSC matrix with a fixed pattern.
pub(crate) struct LinearSolver {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    row_nz: Vec<bool>,
    inner: Inner,
}

impl LinearSolver {
    /// Builds the solver for `pattern` (validated by the caller).
    pub fn new(pattern: &Sparsity, kind: LinearSolverKind) -> Result<Self, String> {
        let n = pattern.n;
        let dense = match kind {
            LinearSolverKind::Auto => n <= 32,
            LinearSolverKind::Dense => true,
            LinearSolverKind::Sparse => false,
        };
        let inner = if dense || n == 0 {
            Inner::Dense(DenseLu {
                n,
                a: vec![0.0; n * n],
                piv: vec![0; n],
            })
        } else {
            let sym = SymbolicSparseColMatRef::new_checked(
                n,
                n,
                &pattern.col_ptr,
                None,
                &pattern.row_idx,
            );
            let symbolic = factorize_symbolic_lu(sym, Default::default())
                .map_err(|e| format!("symbolic LU failed: {e:?}"))?;
            let freq = symbolic.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default());
            let sreq = symbolic.solve_in_place_scratch::<f64>(1, Par::Seq);
            Inner::Sparse(Box::new(SparseLu {
                symbolic,
                numeric: NumericLu::new(),
                factor_mem: MemBuffer::try_new(freq).map_err(|_| "out of memory".to_string())?,
                solve_mem: MemBuffer::try_new(sreq).map_err(|_| "out of memory".to_string())?,
                factored: false,
            }))
        };
        Ok(LinearSolver {
            n,
            col_ptr: pattern.col_ptr.clone(),
            row_idx: pattern.row_idx.clone(),
            row_nz: vec![false; n],
            inner,
        })
    }

    /// Whether the dense path is used.
    pub fn is_dense(&self) -> bool {
        matches!(self.inner, Inner::Dense(_))
    }

    /// Factorizes the matrix with the given values (pattern order).
    pub fn factor(&mut self, values: &[f64]) -> Result<(), Singular> {
        // Non-finite entries: name the entry.
        for j in 0..self.n {
            for k in self.col_ptr[j]..self.col_ptr[j + 1] {
                if !values[k].is_finite() {
                    return Err(Singular {
                        row: Some(self.row_idx[k]),
                        col: Some(j),
                    });
                }
            }
        }
        let n = self.n;
        match &mut self.inner {
            Inner::Dense(d) => {
                d.a.fill(0.0);
                for j in 0..n {
                    for k in self.col_ptr[j]..self.col_ptr[j + 1] {
                        d.a[self.row_idx[k] + j * n] = values[k];
                    }
                }
                d.factor().map_err(|(row, col)| {
                    // Prefer a structurally/numerically empty row or column if there is one.
                    diagnose(n, &self.col_ptr, &self.row_idx, values, &mut self.row_nz).unwrap_or(
                        Singular {
                            row: Some(row),
                            col: Some(col),
                        },
                    )
                })
            }
            Inner::Sparse(s) => {
                // faer accepts zero pivots silently: catch empty rows/columns first (O(nnz)).
                if let Some(sing) =
                    diagnose(n, &self.col_ptr, &self.row_idx, values, &mut self.row_nz)
                {
                    s.factored = false;
                    return Err(sing);
                }
                let mat = SparseColMatRef::new(
                    SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx),
                    values,
                );
                s.factored = false;
                let res = s.symbolic.factorize_numeric_lu(
                    &mut s.numeric,
                    mat,
                    Par::Seq,
                    MemStack::new(&mut s.factor_mem),
                    Default::default(),
                );
                match res {
                    Ok(_) => {
                        s.factored = true;
                        Ok(())
                    }
                    Err(e) => {
                        let col = match e {
                            faer::sparse::linalg::LuError::SymbolicSingular { index } => {
                                let (fwd, _) = s.symbolic.col_perm().arrays();
                                fwd.get(index).copied()
                            }
                            _ => None,
                        };
                        Err(Singular { row: None, col })
                    }
                }
            }
        }
    }

    /// Solves A x = b in place (after a successful [`LinearSolver::factor`]).
    pub fn solve(&mut self, b: &mut [f64]) {
        match &mut self.inner {
            Inner::Dense(d) => d.solve(b),
            Inner::Sparse(s) => {
                if !s.factored {
                    return;
                }
                let n = self.n;
                let rhs = MatMut::from_column_major_slice_mut(b, n, 1);
                LuRef::new_unchecked(&s.symbolic, &s.numeric).solve_in_place_with_conj(
                    Conj::No,
                    rhs,
                    Par::Seq,
                    MemStack::new(&mut s.solve_mem),
                );
            }
        }
    }
}

/// Finds an all-zero column or row of the matrix, naming the variable or equation.
fn diagnose(
    n: usize,
    col_ptr: &[usize],
    row_idx: &[usize],
    values: &[f64],
    row_nz: &mut [bool],
) -> Option<Singular> {
    row_nz.fill(false);
    let mut zero_col = None;
    for j in 0..n {
        let mut any = false;
        for k in col_ptr[j]..col_ptr[j + 1] {
            if values[k] != 0.0 {
                any = true;
                row_nz[row_idx[k]] = true;
            }
        }
        if !any && zero_col.is_none() {
            zero_col = Some(j);
        }
    }
    let zero_row = row_nz.iter().position(|&b| !b);
    if zero_col.is_some() || zero_row.is_some() {
        Some(Singular {
            row: zero_row,
            col: zero_col,
        })
    } else {
        None
    }
}

impl DenseLu {
    /// In-place LU with partial pivoting; on failure returns (row, col) of the zero pivot.
    fn factor(&mut self) -> Result<(), (usize, usize)> {
        let n = self.n;
        let a = &mut self.a;
        // Track which original row sits at each position, to name the equation on failure.
        for k in 0..n {
            let mut p = k;
            let mut best = a[k + k * n].abs();
            for i in k + 1..n {
                let v = a[i + k * n].abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            self.piv[k] = p;
            if best == 0.0 || !best.is_finite() {
                return Err((p, k));
            }
            if p != k {
                for j in 0..n {
                    a.swap(k + j * n, p + j * n);
                }
            }
            let inv = 1.0 / a[k + k * n];
            for i in k + 1..n {
                a[i + k * n] *= inv;
            }
            let (left, right) = a.split_at_mut((k + 1) * n);
            let lcol = &left[k * n + k + 1..k * n + n];
            for j in 0..n - k - 1 {
                let col = &mut right[j * n..(j + 1) * n];
                let akj = col[k];
                if akj != 0.0 {
                    for (x, l) in col[k + 1..].iter_mut().zip(lcol) {
                        *x -= l * akj;
                    }
                }
            }
        }
        Ok(())
    }

    fn solve(&self, b: &mut [f64]) {
        let n = self.n;
        let a = &self.a;
        for k in 0..n {
            let p = self.piv[k];
            if p != k {
                b.swap(k, p);
            }
        }
        for j in 0..n {
            let bj = b[j];
            if bj != 0.0 {
                for i in j + 1..n {
                    b[i] -= a[i + j * n] * bj;
                }
            }
        }
        for j in (0..n).rev() {
            b[j] /= a[j + j * n];
            let bj = b[j];
            if bj != 0.0 {
                for i in 0..j {
                    b[i] -= a[i + j * n] * bj;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(kind: LinearSolverKind) {
        // 3x3 tridiagonal-ish matrix [[4,1,0],[1,3,1],[0,2,5]] in CSC.
        let p =
            Sparsity::from_entries(3, &[(0, 0), (1, 0), (0, 1), (1, 1), (2, 1), (1, 2), (2, 2)]);
        let vals = [4.0, 1.0, 1.0, 3.0, 2.0, 1.0, 5.0];
        let mut s = LinearSolver::new(&p, kind).unwrap();
        s.factor(&vals).unwrap();
        let x = [1.0, -2.0, 3.0];
        let mut b = [
            4.0 * x[0] + x[1],
            x[0] + 3.0 * x[1] + x[2],
            2.0 * x[1] + 5.0 * x[2],
        ];
        s.solve(&mut b);
        for i in 0..3 {
            assert!((b[i] - x[i]).abs() < 1e-12, "{kind:?} {b:?}");
        }
    }

    #[test]
    fn dense_and_sparse_solve() {
        check(LinearSolverKind::Dense);
        check(LinearSolverKind::Sparse);
    }

    #[test]
    fn singular_names_zero_column() {
        let p = Sparsity::from_entries(3, &[(0, 0), (1, 1), (2, 1), (2, 2)]);
        let vals = [1.0, 1.0, 0.0, 0.0];
        for kind in [LinearSolverKind::Dense, LinearSolverKind::Sparse] {
            let mut s = LinearSolver::new(&p, kind).unwrap();
            let e = s.factor(&vals).unwrap_err();
            assert_eq!(e.col, Some(2), "{kind:?}");
            assert_eq!(e.row, Some(2), "{kind:?}");
        }
    }
}
