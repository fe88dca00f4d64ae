//! Consistent initial conditions, steady states, and typed errors on bad input.

use t2t_solve::problems::{akzo_nobel, robertson};
use t2t_solve::{
    steady_state, DaeProblem, Integrator, NewtonOptions, Options, ResidualError, SolverError,
    Sparsity, VarKind,
};

#[test]
fn calc_ic_computes_algebraic_values_and_derivatives() {
    // Akzo Nobel: perturb the algebraic y6 and zero all y'; calc_ic must restore y6 = Ks y1 y4
    // and y' = f(y) for the differential components, keeping y1..y5.
    let s = akzo_nobel::setup();
    let mut y0 = s.y0.clone();
    y0[5] *= 1.5;
    let yp0 = vec![0.0; 6];
    let mut sim = Integrator::new(s.problem, 0.0, &y0, &yp0, Options::default()).unwrap();
    let rep = sim.calc_ic().unwrap();
    let (y, yp) = sim.current_state();
    for i in 0..5 {
        assert_eq!(y[i], s.y0[i]);
        assert!(
            (yp[i] - s.yp0[i]).abs() <= 1e-10 * (1.0 + s.yp0[i].abs()),
            "yp[{i}] {} vs {}",
            yp[i],
            s.yp0[i]
        );
    }
    assert!((y[5] - s.y0[5]).abs() < 1e-12, "y6 = {}", y[5]);
    assert!(rep.iterations <= 10);
    // Robertson: y3 from the algebraic constraint.
    let r = robertson::setup();
    let mut sim = Integrator::new(
        r.problem,
        0.0,
        &[1.0, 0.0, 0.3],
        &[0.0; 3],
        Options::default(),
    )
    .unwrap();
    sim.calc_ic().unwrap();
    let (y, yp) = sim.current_state();
    assert!(y[2].abs() < 1e-14);
    assert!((yp[0] + 0.04).abs() < 1e-12 && (yp[1] - 0.04).abs() < 1e-12);
}

/// x^2 = 4, and y with 2y = x (steady state of y' = ...).
struct Quad;
impl DaeProblem for Quad {
    fn size(&self) -> usize {
        2
    }
    fn var_kinds(&self, k: &mut [VarKind]) {
        k.fill(VarKind::Differential);
    }
    fn residual(
        &mut self,
        _t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), ResidualError> {
        if y[0] < 0.0 {
            return Err(ResidualError::Recoverable("x < 0".into()));
        }
        r[0] = yp[0] + y[0] * y[0] - 4.0;
        r[1] = yp[1] + 2.0 * y[1] - y[0];
        Ok(())
    }
    fn jacobian_pattern(&self) -> Sparsity {
        Sparsity::from_entries(2, &[(0, 0), (1, 0), (1, 1)])
    }
    fn jacobian(
        &mut self,
        _t: f64,
        y: &[f64],
        _yp: &[f64],
        cj: f64,
        v: &mut [f64],
    ) -> Result<(), ResidualError> {
        v[0] = 2.0 * y[0] + cj;
        v[1] = -1.0;
        v[2] = 2.0 + cj;
        Ok(())
    }
}

#[test]
fn steady_state_damped_newton() {
    let mut y = [50.0, 0.0];
    let rep = steady_state(&mut Quad, 0.0, &mut y, &NewtonOptions::default()).unwrap();
    assert!(
        (y[0] - 2.0).abs() < 1e-12 && (y[1] - 1.0).abs() < 1e-12,
        "{y:?} {rep:?}"
    );
    // A singular Jacobian names the variable: x starts at 0 where d(x^2)/dx = 0 ... use a
    // problem whose column is identically zero instead.
    struct Sing;
    impl DaeProblem for Sing {
        fn size(&self) -> usize {
            2
        }
        fn var_kinds(&self, k: &mut [VarKind]) {
            k.fill(VarKind::Algebraic);
        }
        fn residual(
            &mut self,
            _t: f64,
            y: &[f64],
            _yp: &[f64],
            r: &mut [f64],
        ) -> Result<(), ResidualError> {
            r[0] = y[0] - 1.0;
            r[1] = y[0] + 2.0;
            Ok(())
        }
        fn jacobian_pattern(&self) -> Sparsity {
            Sparsity::dense(2)
        }
        fn jacobian(
            &mut self,
            _t: f64,
            _y: &[f64],
            _yp: &[f64],
            _cj: f64,
            v: &mut [f64],
        ) -> Result<(), ResidualError> {
            v.copy_from_slice(&[1.0, 1.0, 0.0, 0.0]);
            Ok(())
        }
    }
    let mut y = [0.0, 0.0];
    match steady_state(&mut Sing, 0.0, &mut y, &NewtonOptions::default()) {
        Err(SolverError::SingularMatrix { col, .. }) => assert_eq!(col, Some(1)),
        other => panic!("expected singular matrix, got {other:?}"),
    }
}

#[test]
fn bad_inputs_give_typed_errors() {
    let r = robertson::setup();
    let e = Integrator::new(
        r.problem.clone(),
        0.0,
        &[1.0, 0.0],
        &r.yp0,
        Options::default(),
    )
    .err()
    .unwrap();
    assert!(matches!(e, SolverError::InvalidInput(_)), "{e}");
    let o = Options {
        atol: vec![1e-8; 2].into(),
        ..Options::default()
    };
    let e = Integrator::new(r.problem.clone(), 0.0, &r.y0, &r.yp0, o)
        .err()
        .unwrap();
    assert!(matches!(e, SolverError::InvalidInput(_)), "{e}");
    let mut sim =
        Integrator::new(r.problem.clone(), 0.0, &r.y0, &r.yp0, Options::default()).unwrap();
    assert!(matches!(
        sim.advance(-1.0),
        Err(SolverError::InvalidInput(_))
    ));
    assert!(matches!(
        sim.advance(f64::NAN),
        Err(SolverError::InvalidInput(_))
    ));
    assert!(matches!(
        sim.reinit(0.0, &[1.0], &[0.0]),
        Err(SolverError::InvalidInput(_))
    ));
    let mut y = [0.0; 3];
    assert!(matches!(
        sim.interpolate(0.0, &mut y[..2], &mut [0.0; 3]),
        Err(SolverError::InvalidInput(_))
    ));
    struct BadPattern;
    impl DaeProblem for BadPattern {
        fn size(&self) -> usize {
            2
        }
        fn var_kinds(&self, _k: &mut [VarKind]) {}
        fn residual(
            &mut self,
            _t: f64,
            _y: &[f64],
            _yp: &[f64],
            _r: &mut [f64],
        ) -> Result<(), ResidualError> {
            Ok(())
        }
        fn jacobian_pattern(&self) -> Sparsity {
            Sparsity {
                n: 2,
                col_ptr: vec![0, 2, 1],
                row_idx: vec![0],
            }
        }
        fn jacobian(
            &mut self,
            _t: f64,
            _y: &[f64],
            _yp: &[f64],
            _cj: f64,
            _v: &mut [f64],
        ) -> Result<(), ResidualError> {
            Ok(())
        }
    }
    let e = Integrator::new(BadPattern, 0.0, &[0.0; 2], &[0.0; 2], Options::default())
        .err()
        .unwrap();
    assert!(matches!(e, SolverError::InvalidPattern(_)), "{e}");
}

/// y' = -1 from y = 1 with a residual that fails unrecoverably below 0.5 and recoverably
/// (domain error) for y < 0.
struct Failing {
    unrecoverable: bool,
}
impl DaeProblem for Failing {
    fn size(&self) -> usize {
        1
    }
    fn var_kinds(&self, k: &mut [VarKind]) {
        k[0] = VarKind::Differential;
    }
    fn residual(
        &mut self,
        _t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), ResidualError> {
        if self.unrecoverable && y[0] < 0.5 {
            return Err(ResidualError::Unrecoverable(
                "model asserted y >= 0.5".into(),
            ));
        }
        if y[0] < 0.0 {
            return Err(ResidualError::Recoverable("sqrt of negative".into()));
        }
        r[0] = yp[0] + y[0].sqrt();
        Ok(())
    }
    fn jacobian_pattern(&self) -> Sparsity {
        Sparsity::dense(1)
    }
    fn jacobian(
        &mut self,
        _t: f64,
        y: &[f64],
        _yp: &[f64],
        cj: f64,
        v: &mut [f64],
    ) -> Result<(), ResidualError> {
        v[0] = cj + 0.5 / y[0].max(1e-300).sqrt();
        Ok(())
    }
}

#[test]
fn residual_failures_are_reported_or_recovered() {
    let mut sim = Integrator::new(
        Failing {
            unrecoverable: true,
        },
        0.0,
        &[1.0],
        &[-1.0],
        Options::default(),
    )
    .unwrap();
    match sim.advance(10.0) {
        Err(SolverError::ResidualFailure { t, message }) => {
            assert!(t > 0.0 && message.contains("asserted"));
        }
        other => panic!("{other:?}"),
    }
    // Recoverable: y = (1 - t/2)^2 reaches 0 at t = 2; the solver cuts steps near the domain edge.
    let mut sim = Integrator::new(
        Failing {
            unrecoverable: false,
        },
        0.0,
        &[1.0],
        &[-1.0],
        Options::with_tolerances(1e-8, 1e-10),
    )
    .unwrap();
    sim.advance(1.5).unwrap();
    let y = sim.solution().1[0];
    assert!((y - 0.0625).abs() < 1e-6, "{y}");
}

/// x0^2 + x1^2 = 25, x0 = 3 x1 / 4 + ... : a general nonlinear system (solution (4, 3)).
struct Circle;
impl t2t_solve::NonlinearSystem for Circle {
    fn size(&self) -> usize {
        2
    }
    fn residual(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), ResidualError> {
        g[0] = x[0] * x[0] + x[1] * x[1] - 25.0;
        g[1] = 3.0 * x[0] - 4.0 * x[1];
        Ok(())
    }
    fn jacobian_pattern(&self) -> Sparsity {
        Sparsity::dense(2)
    }
    fn jacobian(&mut self, x: &[f64], v: &mut [f64]) -> Result<(), ResidualError> {
        v.copy_from_slice(&[2.0 * x[0], 3.0, 2.0 * x[1], -4.0]);
        Ok(())
    }
}

#[test]
fn general_nonlinear_system_and_failure_report() {
    let mut x = [100.0, 1.0];
    let rep = t2t_solve::solve_nonlinear(&mut Circle, &mut x, &NewtonOptions::default()).unwrap();
    assert!(
        (x[0] - 4.0).abs() < 1e-12 && (x[1] - 3.0).abs() < 1e-12,
        "{x:?} {rep:?}"
    );
    // Too few iterations: a typed failure naming the worst equation.
    let opts = NewtonOptions {
        max_iters: 1,
        ..NewtonOptions::default()
    };
    let mut x = [100.0, 1.0];
    match t2t_solve::solve_nonlinear(&mut Circle, &mut x, &opts) {
        Err(SolverError::NonlinearSolveFailed {
            iterations,
            worst_equation,
            ..
        }) => {
            assert_eq!(iterations, 1);
            assert_eq!(worst_equation, 0);
        }
        other => panic!("{other:?}"),
    }
    let mut x = [1.0];
    assert!(matches!(
        t2t_solve::solve_nonlinear(&mut Circle, &mut x, &NewtonOptions::default()),
        Err(SolverError::InvalidInput(_))
    ));
}

/// 40 unknowns (sparse path): y_i' = -y_i for i < 39, but the last equation 0 = y_0 - 1 does
/// not involve y_39, so variable 39 appears in no equation (structurally singular).
struct Dangling;
impl DaeProblem for Dangling {
    fn size(&self) -> usize {
        40
    }
    fn var_kinds(&self, k: &mut [VarKind]) {
        k.fill(VarKind::Differential);
        k[39] = VarKind::Algebraic;
    }
    fn residual(
        &mut self,
        _t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), ResidualError> {
        for i in 0..39 {
            r[i] = yp[i] + y[i];
        }
        r[39] = y[0] - 1.0;
        Ok(())
    }
    fn jacobian_pattern(&self) -> Sparsity {
        let mut e: Vec<(usize, usize)> = (0..39).map(|i| (i, i)).collect();
        e.push((39, 0));
        Sparsity::from_entries(40, &e)
    }
    fn jacobian(
        &mut self,
        _t: f64,
        _y: &[f64],
        _yp: &[f64],
        cj: f64,
        v: &mut [f64],
    ) -> Result<(), ResidualError> {
        // Column 0 holds rows 0 and 39, columns 1..38 their diagonal; column 39 is empty.
        v[0] = 1.0 + cj;
        v[1] = 1.0;
        for x in v[2..].iter_mut() {
            *x = 1.0 + cj;
        }
        Ok(())
    }
}

#[test]
fn structurally_singular_sparse_system_names_the_variable() {
    let mut y0 = vec![1.0; 40];
    y0[39] = 0.0;
    let mut yp0 = vec![-1.0; 40];
    yp0[39] = 0.0;
    let mut sim = Integrator::new(Dangling, 0.0, &y0, &yp0, Options::default()).unwrap();
    assert!(!sim.uses_dense_solver());
    match sim.advance(1.0) {
        Err(SolverError::SingularMatrix { col, row, .. }) => {
            assert_eq!(col, Some(39));
            assert_eq!(row, None);
        }
        other => panic!("expected a singular matrix error, got {other:?}"),
    }
}
