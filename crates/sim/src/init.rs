//! Consistent initialization: the initial system F(t0, y, y') = 0 together with one condition
//! per state, solved for all of `y` and the derivatives of the states by damped Newton.
//!
//! Conditions, in order of precedence:
//! 1. initial equations (RON `initial_equations`, or a type's `initial_equations`);
//! 2. steady state `der(x) = 0` for the states of the components and subsystems listed in
//!    `steady_state` (`"*"` or `""` for the whole model); their start values become guesses;
//! 3. fixed start values of states;
//! 4. where that leaves a state undetermined, its start value (as Modelica tools do).
//!
//! Fixed start values of variables that are not states after index reduction become guesses;
//! once the system is solved they are checked, and a value the solution contradicts is an error
//! that names the conflicting equations. Too many conditions (more than the states) is an error
//! naming the over-determined subset. Nominal values scale the Newton iteration.

use t2t_compile::CompiledModel;
use t2t_solve::{solve_nonlinear, NewtonOptions, NonlinearSystem, ResidualError, Sparsity};
use t2t_structure as st;

#[derive(Clone, Debug)]
enum Cond {
    InitEq(usize),
    Steady(usize),
    Fixed(usize, f64),
    Start(usize, f64),
}

struct InitSystem<'a> {
    m: &'a CompiledModel,
    ws: t2t_compile::Workspaces,
    rel: &'a [bool],
    t0: f64,
    n: usize,
    /// Column of y' in z for each y column (states only).
    yp_col: Vec<Option<usize>>,
    conds: Vec<Cond>,
    pattern: Sparsity,
    /// Position in the pattern of each Jacobian part output (F: y then y'), each init output.
    pos_f: Vec<usize>,
    pos_init: Vec<usize>,
    pos_cond: Vec<usize>,
    y: Vec<f64>,
    yp: Vec<f64>,
    fbuf: Vec<f64>,
    ibuf: Vec<f64>,
    jbuf: Vec<f64>,
    ijbuf: Vec<f64>,
}

impl InitSystem<'_> {
    fn split(&mut self, z: &[f64]) {
        self.y.copy_from_slice(&z[..self.n]);
        for (c, k) in self.yp_col.iter().enumerate() {
            self.yp[c] = k.map_or(0.0, |k| z[k]);
        }
    }
}

impl NonlinearSystem for InitSystem<'_> {
    fn size(&self) -> usize {
        self.pattern.n
    }
    fn residual(&mut self, z: &[f64], g: &mut [f64]) -> Result<(), ResidualError> {
        self.split(z);
        let (m, t) = (self.m, self.t0);
        m.eval_residual(
            &mut self.ws,
            t,
            &self.y,
            &self.yp,
            Some(self.rel),
            &mut self.fbuf,
        );
        g[..self.n].copy_from_slice(&self.fbuf);
        m.eval_init(
            &mut self.ws,
            t,
            &self.y,
            &self.yp,
            Some(self.rel),
            &mut self.ibuf,
        );
        for (r, c) in self.conds.iter().enumerate() {
            g[self.n + r] = match *c {
                Cond::InitEq(k) => self.ibuf[k],
                Cond::Steady(col) => self.yp[col],
                Cond::Fixed(col, v) | Cond::Start(col, v) => self.y[col] - v,
            };
        }
        if let Some(i) = g.iter().position(|v| !v.is_finite()) {
            return Err(ResidualError::Recoverable(format!(
                "initial residual {i} is not finite"
            )));
        }
        Ok(())
    }
    fn jacobian_pattern(&self) -> Sparsity {
        self.pattern.clone()
    }
    fn jacobian(&mut self, z: &[f64], values: &mut [f64]) -> Result<(), ResidualError> {
        self.split(z);
        let (m, t) = (self.m, self.t0);
        values.fill(0.0);
        m.eval_jacobian_parts(
            &mut self.ws,
            t,
            &self.y,
            &self.yp,
            Some(self.rel),
            &mut self.jbuf,
        );
        for (k, &p) in self.pos_f.iter().enumerate() {
            if p != usize::MAX {
                values[p] += self.jbuf[k];
            }
        }
        m.eval_init_jacobian(
            &mut self.ws,
            t,
            &self.y,
            &self.yp,
            Some(self.rel),
            &mut self.ijbuf,
        );
        for (k, &p) in self.pos_init.iter().enumerate() {
            if p != usize::MAX {
                values[p] += self.ijbuf[k];
            }
        }
        for &p in &self.pos_cond {
            values[p] += 1.0;
        }
        if values.iter().any(|v| !v.is_finite()) {
            return Err(ResidualError::Recoverable(
                "initial Jacobian is not finite".into(),
            ));
        }
        Ok(())
    }
    fn nominal(&self, nominal: &mut [f64]) {
        nominal[..self.n].copy_from_slice(&self.m.nominal);
        for (c, k) in self.yp_col.iter().enumerate() {
            if let Some(k) = k {
                nominal[*k] = self.m.nominal[c];
            }
        }
    }
}

fn cond_text(m: &CompiledModel, c: &Cond) -> String {
    match *c {
        Cond::InitEq(k) => format!("initial equation `{}`", m.init_origin[k].text),
        Cond::Steady(col) => format!("steady state der({}) = 0", m.names[col]),
        Cond::Fixed(col, v) => format!("fixed start {} = {v}", m.names[col]),
        Cond::Start(col, v) => format!("start value {} = {v}", m.names[col]),
    }
}

fn row_text(m: &CompiledModel, r: usize) -> String {
    let o = &m.row_origin[r];
    let comp = if o.component.is_empty() {
        "connection"
    } else {
        &o.component
    };
    format!("`{}` ({comp})", o.text)
}

/// Solves the initial system; returns consistent `(y, y')` at `t0`.
pub(crate) fn initialize(
    m: &CompiledModel,
    steady: &[String],
    rel: &[bool],
    t0: f64,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    // Steady states and initial equations often have a singular Jacobian at crude guesses (zero
    // flows make every temperature a steady state). Start them from the consistent point with
    // every state at its start value: that is the classic initial-value problem, cheap and
    // well-posed, and it makes the algebraic guesses (flows, forces) physical.
    let plain_is_final = steady.is_empty() && m.init_origin.is_empty();
    let guess = if plain_is_final {
        m.y0.clone()
    } else {
        match solve_init(m, steady, rel, t0, &m.y0, true) {
            Ok((y, _)) => y,
            Err(_) => m.y0.clone(),
        }
    };
    solve_init(m, steady, rel, t0, &guess, false)
}

/// Consistent algebraic unknowns and derivatives for the states `y` at `t` (after an event
/// changed the discrete state): the states are kept, everything else is solved.
pub(crate) fn reinitialize(
    m: &CompiledModel,
    rel: &[bool],
    t: f64,
    y: &[f64],
) -> Result<(Vec<f64>, Vec<f64>), String> {
    solve_init(m, &[], rel, t, y, true)
}

/// Solves the initial system from the guess `y_guess`. With `plain`, the conditions are just the
/// start values of all states (no initial equations, no steady state, no consistency checks).
fn solve_init(
    m: &CompiledModel,
    steady: &[String],
    rel: &[bool],
    t0: f64,
    y_guess: &[f64],
    plain: bool,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    let n = m.size();
    let mut nz = n;
    let yp_col: Vec<Option<usize>> = m
        .differential
        .iter()
        .map(|&d| {
            d.then(|| {
                nz += 1;
                nz - 1
            })
        })
        .collect();
    let in_steady = |name: &str| {
        steady
            .iter()
            .any(|p| p.is_empty() || p == "*" || name.starts_with(&format!("{p}.")) || name == p)
    };
    // Conditions.
    let mut conds: Vec<Cond> = if plain {
        Vec::new()
    } else {
        (0..m.init_origin.len()).map(Cond::InitEq).collect()
    };
    let mut demoted = Vec::new();
    for (c, &guess) in y_guess.iter().enumerate().take(n) {
        if plain {
            if m.differential[c] {
                conds.push(Cond::Start(c, guess));
            }
        } else if m.differential[c] && in_steady(&m.names[c]) {
            conds.push(Cond::Steady(c));
        } else if m.differential[c] && m.fixed[c] {
            conds.push(Cond::Fixed(c, m.y0[c]));
        } else if !m.differential[c] && m.fixed[c] {
            demoted.push(c);
        }
    }
    // Structure of F over z.
    let ny = m.jac_y_pos.len();
    let mut f_entries: Vec<(usize, usize)> = Vec::with_capacity(ny + m.jac_yp_pos.len());
    for (k, &p) in m.jac_y_pos.iter().chain(&m.jac_yp_pos).enumerate() {
        let (r, c) = m.entry_at(p as usize);
        let zc = if k < ny { Some(c) } else { yp_col[c] };
        f_entries.push((r, zc.unwrap_or(usize::MAX)));
    }
    let init_entries: Vec<(usize, usize)> = m
        .init_entries
        .iter()
        .map(|&(r, a)| {
            let zc = match a {
                t2t_compile::Access::Y(c) => Some(c as usize),
                t2t_compile::Access::Yp(c) => yp_col[c as usize],
            };
            (r as usize, zc.unwrap_or(usize::MAX))
        })
        .collect();
    let cond_cols = |conds: &[Cond]| -> Vec<Vec<usize>> {
        conds
            .iter()
            .map(|c| match *c {
                Cond::InitEq(k) => init_entries
                    .iter()
                    .filter(|e| e.0 == k && e.1 != usize::MAX)
                    .map(|e| e.1)
                    .collect(),
                Cond::Steady(col) => yp_col[col].into_iter().collect(),
                Cond::Fixed(col, _) | Cond::Start(col, _) => vec![col],
            })
            .collect()
    };
    let mut rows_f: Vec<Vec<usize>> = vec![Vec::new(); n];
    for &(r, c) in &f_entries {
        if c != usize::MAX {
            rows_f[r].push(c);
        }
    }
    // An equation among fixed-start variables only must hold at those values: otherwise the
    // fixed starts contradict it (typically a constraint that index reduction differentiated).
    {
        let mut ws = m.workspaces();
        let mut f = vec![0.0; n];
        m.eval_residual(&mut ws, t0, &m.y0, &vec![0.0; n], Some(rel), &mut f);
        let has_yp: Vec<bool> = {
            let mut v = vec![false; n];
            for &p in &m.jac_yp_pos {
                v[m.entry_at(p as usize).0] = true;
            }
            v
        };
        for r in 0..n {
            if has_yp[r] || rows_f[r].is_empty() || !rows_f[r].iter().all(|&c| c < n && m.fixed[c])
            {
                continue;
            }
            let scale = rows_f[r]
                .iter()
                .map(|&c| m.y0[c].abs().max(m.nominal[c]))
                .fold(0.0, f64::max);
            if f[r].abs() > 1e-8 * scale.max(1e-300) {
                let vars: Vec<String> = rows_f[r]
                    .iter()
                    .map(|&c| format!("{} = {}", m.names[c], m.y0[c]))
                    .collect();
                return Err(format!(
                    "inconsistent initial conditions: the fixed start values {} contradict the equation {} (residual {:e})",
                    vars.join(", "),
                    row_text(m, r),
                    f[r]
                ));
            }
        }
    }
    // Complete with start values where states are left free; reject over-determination.
    let build = |conds: &[Cond]| -> Result<(st::Incidence, st::Matching), String> {
        let lists: Vec<Vec<st::VarId>> = rows_f
            .iter()
            .cloned()
            .chain(cond_cols(conds))
            .map(|l| {
                let mut v: Vec<st::VarId> = l.into_iter().map(|c| st::VarId(c as u32)).collect();
                v.sort_unstable();
                v.dedup();
                v
            })
            .collect();
        let inc = st::Incidence::from_lists(nz, &lists).map_err(|e| e.to_string())?;
        let mm =
            st::maximum_matching(&inc, &st::MatchOptions::default()).map_err(|e| e.to_string())?;
        Ok((inc, mm))
    };
    let (inc, mut mm) = build(&conds)?;
    if !mm.unmatched_eqs().is_empty() {
        let off = st::smallest_offending_subset(&inc, &mm, None).map_err(|e| e.to_string())?;
        let mut names = Vec::new();
        if let Some(o) = off {
            for e in o.eqs {
                let r = e.idx();
                names.push(if r < n {
                    row_text(m, r)
                } else {
                    cond_text(m, &conds[r - n])
                });
            }
        }
        return Err(format!(
            "the initial conditions are over-specified ({} conditions for {} states); these cannot all hold together: {}",
            conds.len(),
            m.differential.iter().filter(|&&d| d).count(),
            names.join("; ")
        ));
    }
    // States without a condition get their start value, one at a time, wherever that raises
    // the structural rank (the Modelica default for under-specified initial systems).
    if mm.size() < nz {
        let has_cond = |conds: &[Cond], c: usize| {
            conds.iter().any(
                |x| matches!(*x, Cond::Steady(k) | Cond::Fixed(k, _) | Cond::Start(k, _) if k == c),
            )
        };
        for c in 0..n {
            if mm.size() >= nz {
                break;
            }
            if !m.differential[c] || has_cond(&conds, c) {
                continue;
            }
            conds.push(Cond::Start(c, m.y0[c]));
            let (_, m2) = build(&conds)?;
            if m2.size() > mm.size() {
                mm = m2;
            } else {
                conds.pop();
            }
        }
        if mm.size() < nz {
            let names: Vec<String> = mm
                .unmatched_vars()
                .iter()
                .map(|v| {
                    if v.idx() < n {
                        m.names[v.idx()].clone()
                    } else {
                        format!("a derivative ({})", v.idx())
                    }
                })
                .collect();
            return Err(format!(
                "the initial system does not determine {}",
                names.join(", ")
            ));
        }
    }
    // Pattern and positions.
    let mut entries: Vec<(usize, usize)> = f_entries
        .iter()
        .filter(|e| e.1 != usize::MAX)
        .copied()
        .collect();
    for &(r, c) in &init_entries {
        if c != usize::MAX {
            if let Some(row) = conds
                .iter()
                .position(|x| matches!(x, Cond::InitEq(k) if *k == r))
            {
                entries.push((n + row, c));
            }
        }
    }
    let cc = cond_cols(&conds);
    for (row, c) in conds.iter().enumerate() {
        if !matches!(c, Cond::InitEq(_)) {
            entries.push((n + row, cc[row][0]));
        }
    }
    let pattern = Sparsity::from_entries(nz, &entries);
    let pos = |r: usize, c: usize| {
        if c == usize::MAX {
            usize::MAX
        } else {
            pattern.position(r, c).unwrap_or(usize::MAX)
        }
    };
    let pos_f: Vec<usize> = f_entries.iter().map(|&(r, c)| pos(r, c)).collect();
    let pos_init: Vec<usize> = init_entries
        .iter()
        .map(|&(r, c)| {
            conds
                .iter()
                .position(|x| matches!(x, Cond::InitEq(k) if *k == r))
                .map_or(usize::MAX, |row| pos(n + row, c))
        })
        .collect();
    let pos_cond: Vec<usize> = conds
        .iter()
        .enumerate()
        .filter(|(_, c)| !matches!(c, Cond::InitEq(_)))
        .map(|(row, _)| pos(n + row, cc[row][0]))
        .collect();
    let mut sys = InitSystem {
        m,
        ws: m.workspaces(),
        rel,
        t0,
        n,
        yp_col: yp_col.clone(),
        conds: conds.clone(),
        pattern,
        pos_f,
        pos_init,
        pos_cond,
        y: vec![0.0; n],
        yp: vec![0.0; n],
        fbuf: vec![0.0; n],
        ibuf: vec![0.0; m.init_origin.len()],
        jbuf: vec![0.0; m.jac_y_pos.len() + m.jac_yp_pos.len()],
        ijbuf: vec![0.0; m.init_entries.len()],
    };
    let mut z = vec![0.0; nz];
    z[..n].copy_from_slice(y_guess);
    let opts = NewtonOptions {
        max_iters: 100,
        rtol: 1e-8,
        atol: 1e-8,
        residual_tol: 1e-6,
        ..NewtonOptions::default()
    };
    let result = solve_nonlinear(&mut sys, &mut z, &opts);
    result.map_err(|e| {
        let detail = match &e {
            t2t_solve::SolverError::SingularMatrix { row: Some(r), .. } if *r < n => {
                format!(" (at {})", row_text(m, *r))
            }
            t2t_solve::SolverError::SingularMatrix { row: Some(r), .. } => {
                format!(" (at {})", cond_text(m, &conds[*r - n]))
            }
            _ => String::new(),
        };
        format!("the initial system could not be solved: {e}{detail}")
    })?;
    sys.split(&z);
    let (y, yp) = (sys.y.clone(), sys.yp.clone());
    // Fixed starts that became guesses must agree with the solution.
    for c in demoted {
        let want = m.y0[c];
        let tol = 1e-6 * want.abs().max(m.nominal[c]).max(1e-12);
        if (y[c] - want).abs() > tol {
            let mut eqs: Vec<String> = (0..n)
                .filter(|&r| rows_f[r].contains(&c))
                .map(|r| row_text(m, r))
                .collect();
            eqs.extend(
                conds
                    .iter()
                    .filter(|x| matches!(x, Cond::Fixed(..)))
                    .map(|x| cond_text(m, x)),
            );
            return Err(format!(
                "inconsistent initial conditions: `{}` has a fixed start value {want}, but it is not a state after index \
                 reduction and the other conditions give {}; conflicting equations: {}",
                m.names[c],
                y[c],
                eqs.join("; ")
            ));
        }
    }
    Ok((y, yp))
}
