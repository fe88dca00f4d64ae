//! Externally defined functions: scalar functions of several arguments that supply their own
//! partial derivatives, so that expressions using them keep exact Jacobians.
//!
//! Media properties, correlations and lookup tables implement [`ExternalFunction`]. A partial
//! derivative is itself an [`ExternalFunction`] of the same arguments, so second derivatives (needed
//! when index reduction differentiates an equation and the Jacobian then differentiates it again)
//! come from the same mechanism.

use std::fmt;
use std::sync::Arc;

/// A scalar function `f(a_0, ..., a_{n-1})` with exact partial derivatives.
///
/// Implementations must be pure (same arguments, same result) and must not allocate in
/// [`ExternalFunction::eval`]: it runs inside the residual program on every Newton iteration.
pub trait ExternalFunction: Send + Sync {
    /// A stable name, used in diagnostics and to hash-cons calls (two calls with the same name and
    /// the same argument expressions are the same node). Include every parameter that changes the
    /// function's values in the name, e.g. `"air.h_of_T"` or `"table1d#3"`.
    fn name(&self) -> &str;

    /// Number of arguments.
    fn arity(&self) -> usize;

    /// Value at `args` (`args.len() == self.arity()`). Outside the valid range, return the best
    /// continuous extension (never NaN if avoidable); range checks belong in
    /// [`ExternalFunction::check`].
    fn eval(&self, args: &[f64]) -> f64;

    /// The partial derivative with respect to argument `i`, as a function of the same arguments.
    /// `None` means the function is constant in that argument (the partial is zero).
    fn partial(&self, i: usize) -> Option<Arc<dyn ExternalFunction>>;

    /// Validity check of the arguments: `Err(message)` if they lie outside the range where the
    /// function is defined or validated. Used by callers that want to report, never in the
    /// residual program's hot path.
    fn check(&self, _args: &[f64]) -> Result<(), String> {
        Ok(())
    }
}

impl fmt::Debug for dyn ExternalFunction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "ExternalFunction({}/{})", self.name(), self.arity())
    }
}

type ValueFn = Box<dyn Fn(&[f64]) -> f64 + Send + Sync>;

/// An [`ExternalFunction`] built from closures: the quickest way to wrap a plain Rust function.
///
/// ```
/// use std::sync::Arc;
/// use t2t_expr::{ExternalFunction, FnExternal};
/// // f(x) = x^3 with f' = 3x^2 and f'' = 6x.
/// let f2 = FnExternal::new("cube''", 1, |a| 6.0 * a[0], vec![None]);
/// let f1 = FnExternal::new("cube'", 1, |a| 3.0 * a[0] * a[0], vec![Some(Arc::new(f2) as _)]);
/// let f = FnExternal::new("cube", 1, |a| a[0].powi(3), vec![Some(Arc::new(f1) as _)]);
/// assert_eq!(f.eval(&[2.0]), 8.0);
/// assert_eq!(f.partial(0).unwrap().eval(&[2.0]), 12.0);
/// ```
pub struct FnExternal {
    name: String,
    arity: usize,
    value: ValueFn,
    partials: Vec<Option<Arc<dyn ExternalFunction>>>,
}

impl FnExternal {
    /// A function `name` of `arity` arguments with value `value` and one entry per argument in
    /// `partials` (`None` for a zero partial).
    pub fn new(
        name: impl Into<String>,
        arity: usize,
        value: impl Fn(&[f64]) -> f64 + Send + Sync + 'static,
        partials: Vec<Option<Arc<dyn ExternalFunction>>>,
    ) -> Self {
        assert_eq!(partials.len(), arity, "one partial per argument");
        Self {
            name: name.into(),
            arity,
            value: Box::new(value),
            partials,
        }
    }
}

impl ExternalFunction for FnExternal {
    fn name(&self) -> &str {
        &self.name
    }
    fn arity(&self) -> usize {
        self.arity
    }
    fn eval(&self, args: &[f64]) -> f64 {
        (self.value)(args)
    }
    fn partial(&self, i: usize) -> Option<Arc<dyn ExternalFunction>> {
        self.partials.get(i).cloned().flatten()
    }
}

/// Checks every partial of `f` against a central finite difference at `args`; returns the largest
/// relative error `|exact - fd| / max(|exact|, |fd|, floor)`. Property tests of media and
/// correlations use this.
pub fn max_partial_error(f: &dyn ExternalFunction, args: &[f64], floor: f64) -> f64 {
    let mut worst: f64 = 0.0;
    let mut work = args.to_vec();
    for i in 0..f.arity() {
        let exact = f.partial(i).map_or(0.0, |p| p.eval(args));
        let step = 1e-6 * args[i].abs().max(1e-3);
        work[i] = args[i] + step;
        let up = f.eval(&work);
        work[i] = args[i] - step;
        let down = f.eval(&work);
        work[i] = args[i];
        let fd = (up - down) / (2.0 * step);
        let scale = exact.abs().max(fd.abs()).max(floor);
        worst = worst.max((exact - fd).abs() / scale);
    }
    worst
}
