//! The problem interface: an implicit DAE F(t, y, y') = 0 with an exact sparse iteration matrix.

use std::fmt;

/// Whether a component of `y` appears differentiated (`y'_i` enters F) or only algebraically.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarKind {
    /// `y'_i` appears in F: the component is integrated by BDF and error-controlled.
    Differential,
    /// `y'_i` does not appear in F: the component is determined by the algebraic equations.
    Algebraic,
}

/// Which sign changes of an event indicator are reported.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Direction {
    /// Report crossings from negative to non-negative values.
    Rising,
    /// Report crossings from positive to non-positive values.
    Falling,
    /// Report every crossing.
    #[default]
    Both,
}

/// A failure reported by a problem callback (residual, Jacobian or event function).
#[derive(Clone, Debug, PartialEq)]
pub enum ResidualError {
    /// The callback cannot be evaluated at this point (domain error such as the square root of a
    /// negative number); the integrator reacts as to a Newton convergence failure and cuts the step.
    Recoverable(String),
    /// The callback cannot continue at all; integration stops with an error.
    Unrecoverable(String),
}

impl fmt::Display for ResidualError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ResidualError::Recoverable(m) => write!(f, "recoverable: {m}"),
            ResidualError::Unrecoverable(m) => write!(f, "unrecoverable: {m}"),
        }
    }
}

impl std::error::Error for ResidualError {}

/// A compressed-sparse-column pattern of an `n x n` matrix (the iteration matrix dF/dy + cj dF/dy').
///
/// `col_ptr` has `n + 1` entries; the row indices of column `j` are
/// `row_idx[col_ptr[j]..col_ptr[j + 1]]`, strictly increasing. Values written by
/// [`DaeProblem::jacobian`] follow the same order.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Sparsity {
    /// Matrix dimension.
    pub n: usize,
    /// Column pointers, length `n + 1`.
    pub col_ptr: Vec<usize>,
    /// Row indices, length `col_ptr[n]`.
    pub row_idx: Vec<usize>,
}

impl Sparsity {
    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Builds a pattern from (row, column) pairs in any order; duplicates are merged.
    pub fn from_entries(n: usize, entries: &[(usize, usize)]) -> Self {
        let mut cols: Vec<Vec<usize>> = vec![Vec::new(); n];
        for &(r, c) in entries {
            if r < n && c < n {
                cols[c].push(r);
            }
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(entries.len());
        col_ptr.push(0);
        for c in cols.iter_mut() {
            c.sort_unstable();
            c.dedup();
            row_idx.extend_from_slice(c);
            col_ptr.push(row_idx.len());
        }
        Sparsity {
            n,
            col_ptr,
            row_idx,
        }
    }

    /// A fully dense `n x n` pattern (column-major order).
    pub fn dense(n: usize) -> Self {
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(n * n);
        col_ptr.push(0);
        for _ in 0..n {
            row_idx.extend(0..n);
            col_ptr.push(row_idx.len());
        }
        Sparsity {
            n,
            col_ptr,
            row_idx,
        }
    }

    /// Position of entry (row, col) in the value array, if it is in the pattern.
    pub fn position(&self, row: usize, col: usize) -> Option<usize> {
        if col >= self.n {
            return None;
        }
        let (a, b) = (self.col_ptr[col], self.col_ptr[col + 1]);
        self.row_idx[a..b].binary_search(&row).ok().map(|k| a + k)
    }

    /// Checks the invariants (lengths, bounds, strictly increasing rows per column).
    pub fn validate(&self) -> Result<(), String> {
        if self.col_ptr.len() != self.n + 1 {
            return Err(format!(
                "col_ptr has {} entries, expected n + 1 = {}",
                self.col_ptr.len(),
                self.n + 1
            ));
        }
        if self.col_ptr[0] != 0 || self.col_ptr[self.n] != self.row_idx.len() {
            return Err("col_ptr must start at 0 and end at row_idx.len()".into());
        }
        for j in 0..self.n {
            let (a, b) = (self.col_ptr[j], self.col_ptr[j + 1]);
            if a > b || b > self.row_idx.len() {
                return Err(format!("col_ptr not monotone at column {j}"));
            }
            for k in a..b {
                if self.row_idx[k] >= self.n {
                    return Err(format!(
                        "row index {} out of range in column {j}",
                        self.row_idx[k]
                    ));
                }
                if k > a && self.row_idx[k] <= self.row_idx[k - 1] {
                    return Err(format!("row indices of column {j} not strictly increasing"));
                }
            }
        }
        Ok(())
    }
}

/// An implicit DAE F(t, y, y') = 0 of dimension `n`.
///
/// Methods take `&mut self` so implementations may keep scratch space. All slices have length
/// [`DaeProblem::size`] (event slices: [`DaeProblem::num_events`]).
pub trait DaeProblem {
    /// Number of unknowns `n`.
    fn size(&self) -> usize;

    /// Writes the kind of every component into `kinds` (length `n`).
    fn var_kinds(&self, kinds: &mut [VarKind]);

    /// Evaluates the residual F(t, y, y') into `res`.
    fn residual(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        res: &mut [f64],
    ) -> Result<(), ResidualError>;

    /// The CSC pattern of dF/dy + cj dF/dy' (must contain every structurally non-zero entry of
    /// both matrices). Called once at setup.
    fn jacobian_pattern(&self) -> Sparsity;

    /// Writes the values of dF/dy + cj dF/dy' at (t, y, y'), in pattern order, into `values`
    /// (length `nnz`). Entries of the pattern that are zero must be written as zero.
    fn jacobian(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        cj: f64,
        values: &mut [f64],
    ) -> Result<(), ResidualError>;

    /// Number of event indicators (zero if the problem has no events).
    fn num_events(&self) -> usize {
        0
    }

    /// Evaluates the event indicators g(t, y, y') into `g` (length `num_events`).
    fn events(
        &mut self,
        _t: f64,
        _y: &[f64],
        _yp: &[f64],
        _g: &mut [f64],
    ) -> Result<(), ResidualError> {
        Ok(())
    }

    /// Which crossings of each indicator are reported (length `num_events`); default: both.
    fn event_directions(&self, dirs: &mut [Direction]) {
        dirs.fill(Direction::Both);
    }

    /// Nominal magnitude of each component (length `n`), used to scale Newton iterations in the
    /// steady-state and initial-condition solvers; default 1.
    fn nominal(&self, nominal: &mut [f64]) {
        nominal.fill(1.0);
    }
}
