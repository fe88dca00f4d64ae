//! 1-D and 2-D lookup tables with linear interpolation, as [`ExternalFunction`]s so that
//! expressions using them keep exact (piecewise) derivatives.
//!
//! **Extrapolation** is chosen per table: [`Extrapolation::Hold`] keeps the end value (slope 0
//! outside the breakpoints), [`Extrapolation::Linear`] continues the end segment. Between
//! breakpoints the slope is that of the segment; exactly at an interior breakpoint the right-hand
//! segment is used.

use std::hash::{Hash, Hasher};
use std::sync::Arc;

use crate::external::ExternalFunction;

/// What a table does outside its breakpoints.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Extrapolation {
    /// Hold the end value.
    Hold,
    /// Continue the end segment linearly.
    #[default]
    Linear,
}

/// Error in table data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    /// Breakpoints must strictly increase.
    #[error("breakpoints must strictly increase: entry {index} ({value}) is not greater than the one before")]
    NotIncreasing {
        /// Index of the offending breakpoint.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// Sizes disagree.
    #[error("table has {breakpoints} breakpoint(s) but {values} value(s)")]
    SizeMismatch {
        /// Breakpoints.
        breakpoints: usize,
        /// Values.
        values: usize,
    },
    /// A value is NaN or infinite.
    #[error("table entry {index} is not finite")]
    NotFinite {
        /// Index of the entry.
        index: usize,
    },
    /// Too few breakpoints.
    #[error("a table needs at least one breakpoint")]
    Empty,
}

fn check_axis(x: &[f64]) -> Result<(), TableError> {
    if x.is_empty() {
        return Err(TableError::Empty);
    }
    for (i, v) in x.iter().enumerate() {
        if !v.is_finite() {
            return Err(TableError::NotFinite { index: i });
        }
        if i > 0 && *v <= x[i - 1] {
            return Err(TableError::NotIncreasing {
                index: i,
                value: *v,
            });
        }
    }
    Ok(())
}

fn content_hash(parts: &[&[f64]], extra: u64) -> u64 {
    let mut h = rustc_hash::FxHasher::default();
    for p in parts {
        p.len().hash(&mut h);
        for v in *p {
            v.to_bits().hash(&mut h);
        }
    }
    extra.hash(&mut h);
    h.finish()
}

/// Locates `v` on axis `x`: segment index `i` (so the segment is `x[i]..x[i+1]`) and the local
/// coordinate `u` in `[0, 1]` inside, or beyond when extrapolating linearly. For a single
/// breakpoint returns `(0, 0)`.
fn locate(x: &[f64], v: f64, ex: Extrapolation) -> (usize, f64) {
    let n = x.len();
    if n == 1 {
        return (0, 0.0);
    }
    let i = match x.partition_point(|&b| b <= v) {
        0 => 0,
        k if k >= n => n - 2,
        k => k - 1,
    };
    let mut u = (v - x[i]) / (x[i + 1] - x[i]);
    if ex == Extrapolation::Hold {
        u = u.clamp(0.0, 1.0);
    }
    (i, u)
}

fn outside(x: &[f64], v: f64) -> bool {
    v < x[0] || v > x[x.len() - 1]
}

#[derive(Debug)]
struct Table1Data {
    names: [String; 2],
    x: Vec<f64>,
    y: Vec<f64>,
    ex: Extrapolation,
}

/// A 1-D table `y(x)`. Build with [`Table1D::new`], use as an [`ExternalFunction`] of one
/// argument.
#[derive(Debug, Clone)]
pub struct Table1D {
    data: Arc<Table1Data>,
}

impl Table1D {
    /// A table through the points `(x[i], y[i])`.
    ///
    /// # Errors
    /// When the breakpoints do not strictly increase, sizes differ or values are not finite.
    pub fn new(x: Vec<f64>, y: Vec<f64>, extrapolation: Extrapolation) -> Result<Self, TableError> {
        check_axis(&x)?;
        if x.len() != y.len() {
            return Err(TableError::SizeMismatch {
                breakpoints: x.len(),
                values: y.len(),
            });
        }
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(TableError::NotFinite { index: i });
        }
        let h = content_hash(&[&x, &y], extrapolation as u64);
        let names = [
            format!("table1d#{h:016x}"),
            format!("table1d#{h:016x}.slope"),
        ];
        Ok(Self {
            data: Arc::new(Table1Data {
                names,
                x,
                y,
                ex: extrapolation,
            }),
        })
    }

    /// Evaluates the table at `v`.
    pub fn value(&self, v: f64) -> f64 {
        let d = &self.data;
        if d.x.len() == 1 {
            return d.y[0];
        }
        let (i, u) = locate(&d.x, v, d.ex);
        d.y[i] + u * (d.y[i + 1] - d.y[i])
    }

    /// The slope of the table at `v` (zero outside when holding).
    pub fn slope(&self, v: f64) -> f64 {
        let d = &self.data;
        if d.x.len() == 1 || (d.ex == Extrapolation::Hold && outside(&d.x, v)) {
            return 0.0;
        }
        let (i, _) = locate(&d.x, v, d.ex);
        (d.y[i + 1] - d.y[i]) / (d.x[i + 1] - d.x[i])
    }
}

impl ExternalFunction for Table1D {
    fn name(&self) -> &str {
        &self.data.names[0]
    }
    fn arity(&self) -> usize {
        1
    }
    fn eval(&self, args: &[f64]) -> f64 {
        self.value(args[0])
    }
    fn partial(&self, _i: usize) -> Option<Arc<dyn ExternalFunction>> {
        Some(Arc::new(Table1DSlope(self.clone())))
    }
    fn check(&self, args: &[f64]) -> Result<(), String> {
        if self.data.ex == Extrapolation::Hold || !outside(&self.data.x, args[0]) {
            Ok(())
        } else {
            Err(format!(
                "{} is outside the table's range [{}, {}] (extrapolating linearly)",
                args[0],
                self.data.x[0],
                self.data.x[self.data.x.len() - 1]
            ))
        }
    }
}

/// The slope of a [`Table1D`], a function with its own name.
#[derive(Debug)]
struct Table1DSlope(Table1D);

impl ExternalFunction for Table1DSlope {
    fn name(&self) -> &str {
        &self.0.data.names[1]
    }
    fn arity(&self) -> usize {
        1
    }
    fn eval(&self, args: &[f64]) -> f64 {
        self.0.slope(args[0])
    }
    fn partial(&self, _i: usize) -> Option<Arc<dyn ExternalFunction>> {
        None
    }
}

#[derive(Debug)]
struct Table2Data {
    names: [String; 4],
    x1: Vec<f64>,
    x2: Vec<f64>,
    /// Row-major: `f[i * x2.len() + j] = f(x1[i], x2[j])`.
    f: Vec<f64>,
    ex: Extrapolation,
}

/// Which function of a 2-D table: the value or one of its derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Part {
    Value,
    D1,
    D2,
    D12,
}

/// A 2-D table `f(x1, x2)` with bilinear interpolation. Build with [`Table2D::new`], use as an
/// [`ExternalFunction`] of two arguments.
#[derive(Debug, Clone)]
pub struct Table2D {
    data: Arc<Table2Data>,
    part: Part,
}

impl Table2D {
    /// A table on the grid `x1 x x2` with values `f` in row-major order
    /// (`f[i * x2.len() + j] = f(x1[i], x2[j])`).
    ///
    /// # Errors
    /// When an axis does not strictly increase, sizes differ or values are not finite.
    pub fn new(
        x1: Vec<f64>,
        x2: Vec<f64>,
        f: Vec<f64>,
        extrapolation: Extrapolation,
    ) -> Result<Self, TableError> {
        check_axis(&x1)?;
        check_axis(&x2)?;
        if f.len() != x1.len() * x2.len() {
            return Err(TableError::SizeMismatch {
                breakpoints: x1.len() * x2.len(),
                values: f.len(),
            });
        }
        if let Some(i) = f.iter().position(|v| !v.is_finite()) {
            return Err(TableError::NotFinite { index: i });
        }
        let h = content_hash(&[&x1, &x2, &f], extrapolation as u64);
        let names = [
            format!("table2d#{h:016x}"),
            format!("table2d#{h:016x}.d1"),
            format!("table2d#{h:016x}.d2"),
            format!("table2d#{h:016x}.d12"),
        ];
        Ok(Self {
            data: Arc::new(Table2Data {
                names,
                x1,
                x2,
                f,
                ex: extrapolation,
            }),
            part: Part::Value,
        })
    }

    fn with(&self, part: Part) -> Arc<dyn ExternalFunction> {
        Arc::new(Table2D {
            data: self.data.clone(),
            part,
        })
    }

    /// Evaluates the table (or the derivative this function stands for) at `(a, b)`.
    pub fn value(&self, a: f64, b: f64) -> f64 {
        let d = &self.data;
        let n2 = d.x2.len();
        let (i, u) = locate(&d.x1, a, d.ex);
        let (j, v) = locate(&d.x2, b, d.ex);
        let i1 = (i + 1).min(d.x1.len() - 1);
        let j1 = (j + 1).min(n2 - 1);
        let f00 = d.f[i * n2 + j];
        let f10 = d.f[i1 * n2 + j];
        let f01 = d.f[i * n2 + j1];
        let f11 = d.f[i1 * n2 + j1];
        let h1 = if i1 > i {
            d.x1[i1] - d.x1[i]
        } else {
            f64::INFINITY
        };
        let h2 = if j1 > j {
            d.x2[j1] - d.x2[j]
        } else {
            f64::INFINITY
        };
        let hold1 = d.ex == Extrapolation::Hold && outside(&d.x1, a);
        let hold2 = d.ex == Extrapolation::Hold && outside(&d.x2, b);
        match self.part {
            Part::Value => {
                (1.0 - u) * (1.0 - v) * f00
                    + u * (1.0 - v) * f10
                    + (1.0 - u) * v * f01
                    + u * v * f11
            }
            Part::D1 => {
                if hold1 {
                    0.0
                } else {
                    ((1.0 - v) * (f10 - f00) + v * (f11 - f01)) / h1
                }
            }
            Part::D2 => {
                if hold2 {
                    0.0
                } else {
                    ((1.0 - u) * (f01 - f00) + u * (f11 - f10)) / h2
                }
            }
            Part::D12 => {
                if hold1 || hold2 {
                    0.0
                } else {
                    (f11 - f01 - f10 + f00) / (h1 * h2)
                }
            }
        }
    }
}

impl ExternalFunction for Table2D {
    fn name(&self) -> &str {
        let k = match self.part {
            Part::Value => 0,
            Part::D1 => 1,
            Part::D2 => 2,
            Part::D12 => 3,
        };
        &self.data.names[k]
    }
    fn arity(&self) -> usize {
        2
    }
    fn eval(&self, args: &[f64]) -> f64 {
        self.value(args[0], args[1])
    }
    fn partial(&self, i: usize) -> Option<Arc<dyn ExternalFunction>> {
        match (self.part, i) {
            (Part::Value, 0) => Some(self.with(Part::D1)),
            (Part::Value, _) => Some(self.with(Part::D2)),
            (Part::D1, 1) | (Part::D2, 0) => Some(self.with(Part::D12)),
            _ => None,
        }
    }
    fn check(&self, args: &[f64]) -> Result<(), String> {
        let d = &self.data;
        if d.ex == Extrapolation::Linear && (outside(&d.x1, args[0]) || outside(&d.x2, args[1])) {
            return Err(format!(
                "({}, {}) is outside the table's grid (extrapolating linearly)",
                args[0], args[1]
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::external::max_partial_error;

    #[test]
    fn table1d_interpolates_and_extrapolates() {
        let t = Table1D::new(
            vec![0.0, 1.0, 3.0],
            vec![0.0, 2.0, 3.0],
            Extrapolation::Linear,
        )
        .unwrap();
        assert_eq!(t.eval(&[0.5]), 1.0);
        assert_eq!(t.eval(&[2.0]), 2.5);
        assert_eq!(t.eval(&[4.0]), 3.5);
        assert_eq!(t.eval(&[-1.0]), -2.0);
        assert_eq!(t.partial(0).unwrap().eval(&[2.0]), 0.5);
        let h = Table1D::new(vec![0.0, 1.0], vec![1.0, 2.0], Extrapolation::Hold).unwrap();
        assert_eq!(h.eval(&[5.0]), 2.0);
        assert_eq!(h.partial(0).unwrap().eval(&[5.0]), 0.0);
        assert!(matches!(
            Table1D::new(vec![0.0, 0.0], vec![1.0, 2.0], Extrapolation::Hold),
            Err(TableError::NotIncreasing { index: 1, .. })
        ));
    }

    #[test]
    fn table2d_bilinear_with_exact_partials() {
        let x1 = vec![0.0, 1.0, 2.0];
        let x2 = vec![0.0, 2.0];
        // f = x1 * x2 + x1 is bilinear: the table reproduces it exactly.
        let f: Vec<f64> = x1
            .iter()
            .flat_map(|a| x2.iter().map(move |b| a * b + a))
            .collect();
        let t = Table2D::new(x1, x2, f, Extrapolation::Linear).unwrap();
        assert!((t.eval(&[0.5, 1.0]) - 1.0).abs() < 1e-14);
        assert!(max_partial_error(&t, &[0.3, 0.7], 1e-9) < 1e-6);
        let d1 = t.partial(0).unwrap();
        assert!(max_partial_error(d1.as_ref(), &[0.3, 0.7], 1e-9) < 1e-6);
        assert_ne!(t.name(), d1.name());
    }
}
