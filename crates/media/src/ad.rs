//! Exact derivatives for every media function: each property is written once, generically over a
//! [`Scalar`], and evaluated either on `f64` (the value) or on a hyper-dual number [`Hd`] (exact
//! mixed partial derivatives up to order [`MAX_ORDER`]).
//!
//! A hyper-dual number carries one nilpotent perturbation `ε_j` (with `ε_j² = 0`) per requested
//! derivative direction; the coefficient of `ε_1⋯ε_k` in `f(x + Σ ε_j e_{i_j})` is exactly
//! `∂^k f / ∂x_{i_1}⋯∂x_{i_k}` (no truncation error, only rounding). Elementary functions are
//! lifted through their Taylor series, which terminates because the perturbation is nilpotent.
//! Implicit functions (Newton inverses such as `T(h)`) are lifted by running a few Newton steps in
//! hyper-dual arithmetic from the converged real root, which is the implicit function theorem
//! applied order by order.
//!
//! [`AdFn`] wraps a [`Kernel`] into a [`t2t_expr::ExternalFunction`] whose partials are again
//! [`AdFn`]s with one more derivative direction, so derivatives of any order exist.

use std::fmt::Write as _;
use std::ops::{Add, Div, Mul, Neg, Sub};
use std::sync::Arc;

use t2t_expr::ExternalFunction;

/// Highest derivative order evaluated exactly with hyper-dual numbers. Order `MAX_ORDER + 1`
/// (never needed by the solver, which uses at most second derivatives) is a central finite
/// difference of the exact order-`MAX_ORDER` partial; `partial` of that returns `None`.
pub const MAX_ORDER: usize = 4;
const NC: usize = 1 << MAX_ORDER;
/// Largest number of arguments of a media kernel.
pub const MAX_ARITY: usize = 8;

/// Numbers media functions are generic over: `f64` for values, [`Hd`] for derivatives.
pub trait Scalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// A constant (zero derivatives).
    fn cst(x: f64) -> Self;
    /// The real part (the value).
    fn re(self) -> f64;
    /// Derivative order carried (0 for `f64`).
    fn order(self) -> usize;
    /// Exponential.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// Real power with constant exponent.
    fn powf(self, p: f64) -> Self;
    /// Integer power.
    fn powi(self, n: i32) -> Self;
    /// Square root.
    fn sqrt(self) -> Self {
        self.powf(0.5)
    }
    /// Reciprocal.
    fn recip(self) -> Self {
        self.powi(-1)
    }
    /// Power with variable exponent, `self^e = exp(e ln self)`.
    fn pow(self, e: Self) -> Self {
        (self.ln() * e).exp()
    }
}

impl Scalar for f64 {
    fn cst(x: f64) -> Self {
        x
    }
    fn re(self) -> f64 {
        self
    }
    fn order(self) -> usize {
        0
    }
    fn exp(self) -> Self {
        f64::exp(self)
    }
    fn ln(self) -> Self {
        f64::ln(self)
    }
    fn powf(self, p: f64) -> Self {
        f64::powf(self, p)
    }
    fn powi(self, n: i32) -> Self {
        f64::powi(self, n)
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    fn recip(self) -> Self {
        1.0 / self
    }
}

/// Hyper-dual number with up to [`MAX_ORDER`] nilpotent perturbations. Component `c[m]` is the
/// coefficient of `Π_{j in m} ε_j` (bit mask `m`).
#[derive(Clone, Copy, Debug)]
pub struct Hd {
    c: [f64; NC],
    /// Number of perturbations carried (0..=MAX_ORDER); components with mask >= 1<<k are zero.
    k: u8,
}

impl Hd {
    /// A variable with value `x` perturbed in the directions given by bit mask `mask`, within an
    /// algebra of `k` perturbations.
    pub fn var(x: f64, mask: usize, k: usize) -> Self {
        let mut c = [0.0; NC];
        c[0] = x;
        for j in 0..k {
            if mask & (1 << j) != 0 {
                c[1 << j] += 1.0;
            }
        }
        Hd { c, k: k as u8 }
    }
    /// The coefficient of the product of the first `k` perturbations: the mixed partial
    /// derivative of order `k` (zero if the number carries fewer perturbations, e.g. a constant
    /// branch).
    pub fn top(&self, k: usize) -> f64 {
        if k > self.k as usize {
            return 0.0;
        }
        self.c[(1usize << k) - 1]
    }
    fn n(&self) -> usize {
        1 << self.k
    }
    /// `f(self)` given `d[j] = f^(j)(re)` for `j = 0..=k`.
    fn lift(self, d: &[f64; MAX_ORDER + 1]) -> Self {
        let k = self.k as usize;
        let mut delta = self;
        delta.c[0] = 0.0;
        let mut out = Hd {
            c: [0.0; NC],
            k: self.k,
        };
        out.c[0] = d[0];
        let mut pw = delta; // delta^j
        let mut fact = 1.0;
        for (j, dj) in d.iter().enumerate().take(k + 1).skip(1) {
            fact *= j as f64;
            let s = dj / fact;
            for m in 1..self.n() {
                out.c[m] += s * pw.c[m];
            }
            if j < k {
                pw = pw * delta;
            }
        }
        out
    }
}

impl Add for Hd {
    type Output = Hd;
    fn add(mut self, o: Hd) -> Hd {
        let k = self.k.max(o.k);
        for m in 0..(1usize << o.k) {
            self.c[m] += o.c[m];
        }
        self.k = k;
        self
    }
}
impl Sub for Hd {
    type Output = Hd;
    fn sub(mut self, o: Hd) -> Hd {
        let k = self.k.max(o.k);
        for m in 0..(1usize << o.k) {
            self.c[m] -= o.c[m];
        }
        self.k = k;
        self
    }
}
impl Mul for Hd {
    type Output = Hd;
    fn mul(self, o: Hd) -> Hd {
        if o.k == 0 {
            return self * o.c[0];
        }
        if self.k == 0 {
            return o * self.c[0];
        }
        let k = self.k.max(o.k);
        let n = 1usize << k;
        let mut c = [0.0; NC];
        for a in 0..(1usize << self.k) {
            let xa = self.c[a];
            if xa == 0.0 {
                continue;
            }
            let rest = (n - 1) & !a;
            // Iterate over all submasks b of `rest` (disjoint from a).
            let mut b = rest;
            loop {
                c[a | b] += xa * o.c[b];
                if b == 0 {
                    break;
                }
                b = (b - 1) & rest;
            }
        }
        Hd { c, k }
    }
}
impl Div for Hd {
    type Output = Hd;
    fn div(self, o: Hd) -> Hd {
        if o.k == 0 {
            return self / o.c[0];
        }
        self * o.recip()
    }
}
impl Neg for Hd {
    type Output = Hd;
    fn neg(mut self) -> Hd {
        for v in self.c.iter_mut() {
            *v = -*v;
        }
        self
    }
}
impl Add<f64> for Hd {
    type Output = Hd;
    fn add(mut self, o: f64) -> Hd {
        self.c[0] += o;
        self
    }
}
impl Sub<f64> for Hd {
    type Output = Hd;
    fn sub(mut self, o: f64) -> Hd {
        self.c[0] -= o;
        self
    }
}
impl Mul<f64> for Hd {
    type Output = Hd;
    fn mul(mut self, o: f64) -> Hd {
        for v in self.c.iter_mut() {
            *v *= o;
        }
        self
    }
}
impl Div<f64> for Hd {
    type Output = Hd;
    fn div(mut self, o: f64) -> Hd {
        for v in self.c.iter_mut() {
            *v /= o;
        }
        self
    }
}

impl Scalar for Hd {
    fn cst(x: f64) -> Self {
        let mut c = [0.0; NC];
        c[0] = x;
        Hd { c, k: 0 }
    }
    fn re(self) -> f64 {
        self.c[0]
    }
    fn order(self) -> usize {
        self.k as usize
    }
    fn exp(self) -> Self {
        let e = self.c[0].exp();
        self.lift(&[e; MAX_ORDER + 1])
    }
    fn ln(self) -> Self {
        let x = self.c[0];
        let mut d = [0.0; MAX_ORDER + 1];
        d[0] = x.ln();
        // d^j ln x = (-1)^(j-1) (j-1)! / x^j
        let mut f = 1.0;
        for (j, dj) in d.iter_mut().enumerate().skip(1) {
            if j > 1 {
                f *= -((j - 1) as f64);
            }
            *dj = f / x.powi(j as i32);
        }
        self.lift(&d)
    }
    fn powf(self, p: f64) -> Self {
        let x = self.c[0];
        let mut d = [0.0; MAX_ORDER + 1];
        let mut coef = 1.0;
        for (j, dj) in d.iter_mut().enumerate() {
            *dj = coef * x.powf(p - j as f64);
            coef *= p - j as f64;
        }
        self.lift(&d)
    }
    fn powi(self, n: i32) -> Self {
        let x = self.c[0];
        let mut d = [0.0; MAX_ORDER + 1];
        let mut coef = 1.0;
        for (j, dj) in d.iter_mut().enumerate() {
            *dj = if coef == 0.0 {
                0.0
            } else {
                coef * x.powi(n - j as i32)
            };
            coef *= (n - j as i32) as f64;
        }
        self.lift(&d)
    }
    fn sqrt(self) -> Self {
        self.powf(0.5)
    }
    fn recip(self) -> Self {
        self.powi(-1)
    }
}

/// Smooth (C1) cubic "smoothstep" `3x² − 2x³` on `[0, 1]`, clamped to 0 below and 1 above.
pub fn smoothstep<S: Scalar>(x: S) -> S {
    if x.re() <= 0.0 {
        S::cst(0.0)
    } else if x.re() >= 1.0 {
        S::cst(1.0)
    } else {
        x * x * (S::cst(3.0) - x * 2.0)
    }
}

/// C2 quintic "smootherstep" `6x⁵ − 15x⁴ + 10x³` on `[0, 1]`, clamped outside.
pub fn smootherstep<S: Scalar>(x: S) -> S {
    if x.re() <= 0.0 {
        S::cst(0.0)
    } else if x.re() >= 1.0 {
        S::cst(1.0)
    } else {
        x * x * x * (x * (x * 6.0 - 15.0) + 10.0)
    }
}

/// Lifts a real root `x0` of `g(x) = 0` (found by the caller in `f64`) to the scalar type `S`:
/// `g` returns `(g(x), dg/dx(x))` evaluated in `S` arithmetic (its parameters carry the
/// perturbations). Newton in nilpotent arithmetic doubles the number of correct derivative orders
/// per step, so `ceil(log2(order + 1))` steps give every derivative exactly.
pub fn lift_root<S: Scalar>(x0: f64, order: usize, mut g: impl FnMut(S) -> (S, S)) -> S {
    let mut x = S::cst(x0);
    let steps = match order {
        0 => 0,
        1 => 1,
        2 | 3 => 2,
        _ => 3,
    };
    for _ in 0..steps {
        let (r, d) = g(x);
        // Keep the real part at the converged root; only the perturbation parts are updated.
        let upd = r / d;
        x = x - (upd - upd.re());
    }
    x
}

/// The largest derivative order carried by any of `args`.
pub fn max_order<S: Scalar>(args: &[S]) -> usize {
    args.iter().map(|a| a.order()).max().unwrap_or(0)
}

/// A media function written once, generically over [`Scalar`].
pub trait Kernel: Send + Sync + 'static {
    /// Number of arguments (at most [`MAX_ARITY`]).
    fn arity(&self) -> usize;
    /// The function value.
    fn eval<S: Scalar>(&self, a: &[S]) -> S;
    /// Validity check (range of arguments).
    fn check(&self, _a: &[f64]) -> Result<(), String> {
        Ok(())
    }
}

/// A [`Kernel`] (or one of its partial derivatives) as a [`t2t_expr::ExternalFunction`].
pub struct AdFn<K: Kernel> {
    kernel: Arc<K>,
    name: String,
    dirs: Vec<usize>,
}

impl<K: Kernel> AdFn<K> {
    /// The function itself (no derivative), named `name`.
    pub fn new(name: impl Into<String>, kernel: K) -> Self {
        AdFn {
            kernel: Arc::new(kernel),
            name: name.into(),
            dirs: Vec::new(),
        }
    }
    /// Wraps into an `Arc<dyn ExternalFunction>`.
    pub fn shared(self) -> Arc<dyn ExternalFunction> {
        Arc::new(self)
    }
    fn eval_dirs(&self, args: &[f64], dirs: &[usize]) -> f64 {
        let n = self.kernel.arity();
        if args.len() != n || n > MAX_ARITY {
            return f64::NAN;
        }
        let k = dirs.len();
        let mut hd = [Hd::cst(0.0); MAX_ARITY];
        for (i, h) in hd.iter_mut().enumerate().take(n) {
            let mut mask = 0;
            for (j, &d) in dirs.iter().enumerate() {
                if d == i {
                    mask |= 1 << j;
                }
            }
            *h = Hd::var(args[i], mask, k);
        }
        self.kernel.eval(&hd[..n]).top(k)
    }
}

impl<K: Kernel> ExternalFunction for AdFn<K> {
    fn name(&self) -> &str {
        &self.name
    }
    fn arity(&self) -> usize {
        self.kernel.arity()
    }
    fn eval(&self, args: &[f64]) -> f64 {
        if self.dirs.is_empty() {
            if args.len() != self.kernel.arity() {
                return f64::NAN;
            }
            return self.kernel.eval(args);
        }
        if self.dirs.len() <= MAX_ORDER {
            return self.eval_dirs(args, &self.dirs);
        }
        // Beyond MAX_ORDER: central difference of the MAX_ORDER partial in the last direction.
        let (base, last) = self.dirs.split_at(MAX_ORDER);
        let i = last[0];
        let mut w = [0.0; MAX_ARITY];
        let n = args.len().min(MAX_ARITY);
        w[..n].copy_from_slice(&args[..n]);
        let h = 1e-5 * args[i].abs().max(1e-3);
        w[i] = args[i] + h;
        let up = self.eval_dirs(&w[..n], base);
        w[i] = args[i] - h;
        let dn = self.eval_dirs(&w[..n], base);
        (up - dn) / (2.0 * h)
    }
    fn partial(&self, i: usize) -> Option<Arc<dyn ExternalFunction>> {
        // Orders 1..=MAX_ORDER are exact, MAX_ORDER + 1 is a finite difference of the exact
        // MAX_ORDER partial; nothing higher is offered.
        if i >= self.kernel.arity() || self.dirs.len() > MAX_ORDER {
            return None;
        }
        let mut dirs = self.dirs.clone();
        dirs.push(i);
        let mut name = self.name.clone();
        let _ = write!(name, "/d{i}");
        Some(Arc::new(AdFn {
            kernel: self.kernel.clone(),
            name,
            dirs,
        }))
    }
    fn check(&self, args: &[f64]) -> Result<(), String> {
        self.kernel.check(args)
    }
}
