//! Numerical integrators shared by every simulation model.
//!
//! * [`dopri5`] / [`dopri5_dense`] / [`dopri5_uniform`]: adaptive Dormand–Prince 5(4),
//!   the method of MATLAB's `ode45`, with `ode45`'s error control (mixed
//!   absolute/relative, infinity norm, `threshold = abs/rel`), its step-size
//!   update and its initial-step heuristic, and `ode45`'s 4th-order dense output
//!   (`ntrp45`) for observation on a requested time grid. The thesis (§1.3.2)
//!   uses `ode45` with absolute tolerance 1e-3 and relative tolerance 1e-6:
//!   [`Tolerances::THESIS`].
//! * [`ode3_step`], [`rk4_step`], [`euler_step`], [`fixed_step`]: fixed-step
//!   explicit Runge–Kutta methods. `ode3` is Bogacki–Shampine 3(2) used as a
//!   fixed-step 3rd-order method (Simulink's `ode3`, the solver the Ch4 models
//!   resolve to at Δt = 1e-4 s).
//!
//! Written here rather than taken from a crate: `ode_solvers` (the obvious
//! candidate) keeps every output sample in a `Vec` (no streaming observer),
//! uses Hairer's RMS error norm rather than `ode45`'s infinity norm (which
//! matters at the thesis's loose absolute tolerance), and works on `nalgebra`
//! vectors, which the slice-based models here would have to convert to on every
//! call and which costs compile time on a 2-core builder.

use serde::{Deserialize, Serialize};
use std::fmt;

/// A first-order ODE system `dy/dt = f(t, y)`.
pub trait System {
    /// Number of state variables.
    fn dim(&self) -> usize;
    /// Write `f(t, y)` into `dydt` (both of length [`System::dim`]).
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]);
}

impl<S: System + ?Sized> System for &S {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        (**self).rhs(t, y, dydt)
    }
}

/// A [`System`] made from a closure `f(t, y, dydt)` and a dimension.
pub struct FnSystem<F> {
    pub dim: usize,
    pub f: F,
}

impl<F: Fn(f64, &[f64], &mut [f64])> FnSystem<F> {
    pub fn new(dim: usize, f: F) -> Self {
        Self { dim, f }
    }
}

impl<F: Fn(f64, &[f64], &mut [f64])> System for FnSystem<F> {
    fn dim(&self) -> usize {
        self.dim
    }
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        (self.f)(t, y, dydt)
    }
}

/// Error tolerances of the adaptive integrator (`ode45`'s `AbsTol`, `RelTol`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Tolerances {
    pub abs: f64,
    pub rel: f64,
}

impl Tolerances {
    /// Thesis §1.3.2: "absolute and relative error tolerances set at 10^-3 and 10^-6".
    pub const THESIS: Tolerances = Tolerances {
        abs: 1e-3,
        rel: 1e-6,
    };
    /// MATLAB `ode45` defaults (AbsTol 1e-6, RelTol 1e-3).
    pub const MATLAB_DEFAULT: Tolerances = Tolerances {
        abs: 1e-6,
        rel: 1e-3,
    };
    pub const fn new(abs: f64, rel: f64) -> Self {
        Self { abs, rel }
    }
}

impl Default for Tolerances {
    fn default() -> Self {
        Self::THESIS
    }
}

/// Counters of one adaptive integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected (retried) steps.
    pub rejected: usize,
    /// Right-hand-side evaluations.
    pub rhs_evals: usize,
}

/// Failure of an integration.
#[derive(Debug, Clone, PartialEq)]
pub enum OdeError {
    /// The step size fell below the minimum (`16 eps(t)`) at time `t`.
    StepSizeTooSmall { t: f64 },
    /// More than `max_steps` steps were attempted; integration stopped at `t`.
    TooManySteps { t: f64, max_steps: usize },
    /// The solution or its derivative became non-finite at time `t`.
    NonFinite { t: f64 },
    /// Bad arguments (length mismatch, non-monotone grid, bad tolerances ...).
    InvalidInput(String),
}

impl fmt::Display for OdeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OdeError::StepSizeTooSmall { t } => {
                write!(f, "step size below the minimum at t = {t}")
            }
            OdeError::TooManySteps { t, max_steps } => {
                write!(f, "more than {max_steps} steps, stopped at t = {t}")
            }
            OdeError::NonFinite { t } => write!(f, "non-finite state at t = {t}"),
            OdeError::InvalidInput(s) => write!(f, "invalid input: {s}"),
        }
    }
}

impl std::error::Error for OdeError {}

/// Options of the adaptive integrator beyond the tolerances.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Dopri5Options {
    pub tol: Tolerances,
    /// Largest step; `None` = `ode45`'s default `0.1 |t1 - t0|`.
    pub max_step: Option<f64>,
    /// First trial step; `None` = `ode45`'s heuristic.
    pub initial_step: Option<f64>,
    /// Bound on attempted steps (accepted + rejected).
    pub max_steps: usize,
}

impl Dopri5Options {
    pub fn new(tol: Tolerances) -> Self {
        Self {
            tol,
            max_step: None,
            initial_step: None,
            max_steps: 10_000_000,
        }
    }
}

impl Default for Dopri5Options {
    fn default() -> Self {
        Self::new(Tolerances::THESIS)
    }
}

// Dormand–Prince 5(4) tableau (as in ode45.m).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error weights E = b5 - b4 (ode45's E vector).
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output (ntrp45): y(t + s h) = y + h * sum_j K_j * (BI[j] . [s, s^2, s^3, s^4]).
const BI: [[f64; 4]; 7] = [
    [1.0, -183.0 / 64.0, 37.0 / 12.0, -145.0 / 128.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 1500.0 / 371.0, -1000.0 / 159.0, 1000.0 / 371.0],
    [0.0, -125.0 / 32.0, 125.0 / 12.0, -375.0 / 64.0],
    [0.0, 9477.0 / 3392.0, -729.0 / 106.0, 25515.0 / 6784.0],
    [0.0, -11.0 / 7.0, 11.0 / 3.0, -55.0 / 28.0],
    [0.0, 3.0 / 2.0, -4.0, 5.0 / 2.0],
];

/// When to call the observer.
enum Output<'a> {
    /// At `t0` and at the end of every accepted step.
    Steps,
    /// At each time of a non-decreasing grid inside `[t0, t1]`, by dense output.
    Grid(&'a [f64]),
}

/// Integrate `sys` from `t0` to `t1` (either direction) with Dormand–Prince 5(4),
/// calling `observer(t, y)` at `t0` and after every accepted step.
pub fn dopri5<S: System>(
    sys: &S,
    t0: f64,
    t1: f64,
    y0: &[f64],
    tol: Tolerances,
    observer: impl FnMut(f64, &[f64]),
) -> Result<Stats, OdeError> {
    integrate(
        sys,
        t0,
        t1,
        y0,
        &Dopri5Options::new(tol),
        Output::Steps,
        observer,
    )
}

/// As [`dopri5`] with full options.
pub fn dopri5_with<S: System>(
    sys: &S,
    t0: f64,
    t1: f64,
    y0: &[f64],
    opts: &Dopri5Options,
    observer: impl FnMut(f64, &[f64]),
) -> Result<Stats, OdeError> {
    integrate(sys, t0, t1, y0, opts, Output::Steps, observer)
}

/// Integrate from `t0` to the last time of `grid` and call `observer(t, y)` at
/// each time of `grid` (monotone in the direction of integration, every entry
/// on the far side of or at `t0`), using `ode45`'s dense output between steps
/// — the equivalent of `ode45(f, [t0 grid...], y0)`. The step sequence does not
/// depend on the grid (as in `ode45` with a long `tspan`, except that `ode45`
/// derives its first trial step from `tspan(2) - tspan(1)`; here the default
/// initial step uses `|t1 - t0|`, set [`Dopri5Options::initial_step`] to mimic).
pub fn dopri5_dense<S: System>(
    sys: &S,
    t0: f64,
    y0: &[f64],
    grid: &[f64],
    opts: &Dopri5Options,
    observer: impl FnMut(f64, &[f64]),
) -> Result<Stats, OdeError> {
    let Some(&t1) = grid.last() else {
        return Ok(Stats::default());
    };
    integrate(sys, t0, t1, y0, opts, Output::Grid(grid), observer)
}

/// Observe on the uniform grid `t0, t0 + dt, ..., t0 + n dt` (`n + 1` samples).
/// Times are computed as `t0 + i dt` (no accumulated rounding).
pub fn dopri5_uniform<S: System>(
    sys: &S,
    t0: f64,
    dt: f64,
    n: usize,
    y0: &[f64],
    opts: &Dopri5Options,
    observer: impl FnMut(f64, &[f64]),
) -> Result<Stats, OdeError> {
    let grid: Vec<f64> = (0..=n).map(|i| t0 + i as f64 * dt).collect();
    dopri5_dense(sys, t0, y0, &grid, opts, observer)
}

fn inf_norm_scaled(err: &[f64], y: &[f64], ynew: &[f64], threshold: f64) -> f64 {
    let mut m = 0.0f64;
    for i in 0..err.len() {
        let sc = y[i].abs().max(ynew[i].abs()).max(threshold);
        let v = (err[i] / sc).abs();
        if v > m || v.is_nan() {
            m = v;
        }
    }
    m
}

fn eps_at(t: f64) -> f64 {
    // Spacing of f64 at |t| (MATLAB's eps(t)).
    let a = t.abs();
    if a < f64::MIN_POSITIVE {
        return f64::MIN_POSITIVE;
    }
    let e = a.log2().floor();
    2f64.powf(e - 52.0)
}

fn integrate<S: System>(
    sys: &S,
    t0: f64,
    t1: f64,
    y0: &[f64],
    opts: &Dopri5Options,
    output: Output<'_>,
    mut observer: impl FnMut(f64, &[f64]),
) -> Result<Stats, OdeError> {
    let n = sys.dim();
    if y0.len() != n {
        return Err(OdeError::InvalidInput(format!(
            "y0 has length {} but the system has dimension {n}",
            y0.len()
        )));
    }
    let tol = opts.tol;
    if !(tol.rel > 0.0 && tol.abs > 0.0) {
        return Err(OdeError::InvalidInput("tolerances must be positive".into()));
    }
    if !(t0.is_finite() && t1.is_finite()) {
        return Err(OdeError::InvalidInput("non-finite time span".into()));
    }
    let rtol = tol.rel.max(100.0 * f64::EPSILON);
    let threshold = tol.abs / rtol;
    let dir = if t1 >= t0 { 1.0 } else { -1.0 };
    if let Output::Grid(g) = output {
        let mut prev = t0;
        for &tg in g {
            if !tg.is_finite() || dir * (tg - prev) < 0.0 {
                return Err(OdeError::InvalidInput(
                    "output grid must be finite and monotone from t0".into(),
                ));
            }
            prev = tg;
        }
    }
    let mut stats = Stats::default();
    let mut y = y0.to_vec();
    let mut ynew = vec![0.0; n];
    let mut ytmp = vec![0.0; n];
    let mut err = vec![0.0; n];
    let mut k: Vec<Vec<f64>> = (0..7).map(|_| vec![0.0; n]).collect();
    let mut yout = vec![0.0; n];

    let mut grid_idx = 0usize;
    let mut emit_grid = |t_left: f64,
                         h: f64,
                         t_right: f64,
                         y: &[f64],
                         ynew: &[f64],
                         k: &[Vec<f64>],
                         yout: &mut [f64],
                         observer: &mut dyn FnMut(f64, &[f64]),
                         last: bool| {
        if let Output::Grid(g) = output {
            while grid_idx < g.len() {
                let tg = g[grid_idx];
                if dir * (tg - t_right) > 0.0 && !last {
                    break;
                }
                if tg == t_right || h == 0.0 {
                    observer(tg, ynew);
                } else if tg == t_left {
                    observer(tg, y);
                } else {
                    let s = (tg - t_left) / h;
                    let s2 = s * s;
                    let s3 = s2 * s;
                    let s4 = s3 * s;
                    for i in 0..yout.len() {
                        let mut acc = 0.0;
                        for (j, bi) in BI.iter().enumerate() {
                            if j == 1 {
                                continue;
                            }
                            acc += k[j][i] * (bi[0] * s + bi[1] * s2 + bi[2] * s3 + bi[3] * s4);
                        }
                        yout[i] = y[i] + h * acc;
                    }
                    observer(tg, yout);
                }
                grid_idx += 1;
            }
        }
    };

    if t0 == t1 {
        match output {
            Output::Steps => observer(t0, &y),
            Output::Grid(_) => emit_grid(t0, 0.0, t0, &y, &y, &k, &mut yout, &mut observer, true),
        }
        return Ok(stats);
    }

    sys.rhs(t0, &y, &mut k[0]);
    stats.rhs_evals += 1;
    if k[0].iter().any(|v| !v.is_finite()) {
        return Err(OdeError::NonFinite { t: t0 });
    }
    if let Output::Steps = output {
        observer(t0, &y);
    }

    let span = (t1 - t0).abs();
    let hmax = opts.max_step.unwrap_or(0.1 * span).min(span).abs();
    let pow = 1.0 / 5.0;
    let mut t = t0;
    let mut absh = match opts.initial_step {
        Some(h) => h.abs().min(hmax),
        None => {
            let mut absh = hmax.min(span);
            let mut rh = 0.0f64;
            for i in 0..n {
                rh = rh.max((k[0][i] / y[i].abs().max(threshold)).abs());
            }
            rh /= 0.8 * rtol.powf(pow);
            if absh * rh > 1.0 {
                absh = 1.0 / rh;
            }
            absh.max(16.0 * eps_at(t))
        }
    };

    let mut done = false;
    while !done {
        let hmin = 16.0 * eps_at(t);
        absh = absh.min(hmax).max(hmin);
        let mut h = dir * absh;
        if 1.1 * absh >= (t1 - t).abs() {
            h = t1 - t;
            absh = h.abs();
            done = true;
        }
        let mut nofailed = true;
        let (tnew, errn) = loop {
            if stats.accepted + stats.rejected >= opts.max_steps {
                return Err(OdeError::TooManySteps {
                    t,
                    max_steps: opts.max_steps,
                });
            }
            // Stages 2..7.
            for i in 0..n {
                ytmp[i] = y[i] + h * (A21 * k[0][i]);
            }
            sys.rhs(t + C2 * h, &ytmp, &mut k[1]);
            for i in 0..n {
                ytmp[i] = y[i] + h * (A31 * k[0][i] + A32 * k[1][i]);
            }
            sys.rhs(t + C3 * h, &ytmp, &mut k[2]);
            for i in 0..n {
                ytmp[i] = y[i] + h * (A41 * k[0][i] + A42 * k[1][i] + A43 * k[2][i]);
            }
            sys.rhs(t + C4 * h, &ytmp, &mut k[3]);
            for i in 0..n {
                ytmp[i] =
                    y[i] + h * (A51 * k[0][i] + A52 * k[1][i] + A53 * k[2][i] + A54 * k[3][i]);
            }
            sys.rhs(t + C5 * h, &ytmp, &mut k[4]);
            for i in 0..n {
                ytmp[i] = y[i]
                    + h * (A61 * k[0][i]
                        + A62 * k[1][i]
                        + A63 * k[2][i]
                        + A64 * k[3][i]
                        + A65 * k[4][i]);
            }
            sys.rhs(t + h, &ytmp, &mut k[5]);
            let tnew = if done { t1 } else { t + h };
            // Purify h (ode45): the step actually taken.
            let hp = tnew - t;
            for i in 0..n {
                ynew[i] = y[i]
                    + hp * (B1 * k[0][i]
                        + B3 * k[2][i]
                        + B4 * k[3][i]
                        + B5 * k[4][i]
                        + B6 * k[5][i]);
            }
            sys.rhs(tnew, &ynew, &mut k[6]);
            stats.rhs_evals += 6;
            for i in 0..n {
                err[i] = E1 * k[0][i]
                    + E3 * k[2][i]
                    + E4 * k[3][i]
                    + E5 * k[4][i]
                    + E6 * k[5][i]
                    + E7 * k[6][i];
            }
            let errn = hp.abs() * inf_norm_scaled(&err, &y, &ynew, threshold);
            let finite = ynew.iter().chain(k[6].iter()).all(|v| v.is_finite());
            if finite && errn <= rtol {
                break (tnew, errn);
            }
            stats.rejected += 1;
            if absh <= hmin {
                if !finite {
                    return Err(OdeError::NonFinite { t });
                }
                return Err(OdeError::StepSizeTooSmall { t });
            }
            if nofailed && finite {
                nofailed = false;
                absh = hmin.max(absh * 0.1f64.max(0.8 * (rtol / errn).powf(pow)));
            } else {
                absh = hmin.max(0.5 * absh);
            }
            h = dir * absh;
            done = false;
            if 1.1 * absh >= (t1 - t).abs() {
                h = t1 - t;
                absh = h.abs();
                done = true;
            }
        };
        stats.accepted += 1;
        let h = tnew - t;
        match output {
            Output::Steps => observer(tnew, &ynew),
            Output::Grid(_) => emit_grid(t, h, tnew, &y, &ynew, &k, &mut yout, &mut observer, done),
        }
        if nofailed {
            let temp = 1.25 * (errn / rtol).powf(pow);
            if temp > 0.2 {
                absh /= temp;
            } else {
                absh *= 5.0;
            }
        }
        t = tnew;
        std::mem::swap(&mut y, &mut ynew);
        // FSAL: the last stage is the first stage of the next step.
        k.swap(0, 6);
    }
    Ok(stats)
}

/// Fixed-step explicit Runge–Kutta methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FixedMethod {
    /// Forward Euler (Simulink `ode1`).
    Euler,
    /// Bogacki–Shampine 3rd order (Simulink `ode3`).
    Ode3,
    /// Classical 4th-order Runge–Kutta (Simulink `ode4`).
    Rk4,
}

impl FixedMethod {
    /// Order of accuracy.
    pub fn order(self) -> u32 {
        match self {
            FixedMethod::Euler => 1,
            FixedMethod::Ode3 => 3,
            FixedMethod::Rk4 => 4,
        }
    }
}

const STACK_DIM: usize = 16;

/// Run `body` with `m` scratch slices of length `n`, on the stack when small.
#[inline]
fn with_scratch<const M: usize, R>(n: usize, body: impl FnOnce(&mut [&mut [f64]; M]) -> R) -> R {
    if n <= STACK_DIM {
        let mut bufs = [[0.0f64; STACK_DIM]; M];
        let mut it = bufs.iter_mut();
        let mut refs: [&mut [f64]; M] = std::array::from_fn(|_| &mut it.next().unwrap()[..n]);
        body(&mut refs)
    } else {
        let mut bufs: Vec<Vec<f64>> = (0..M).map(|_| vec![0.0; n]).collect();
        let mut it = bufs.iter_mut();
        let mut refs: [&mut [f64]; M] = std::array::from_fn(|_| it.next().unwrap().as_mut_slice());
        body(&mut refs)
    }
}

/// One forward-Euler step in place.
pub fn euler_step(f: impl Fn(f64, &[f64], &mut [f64]), t: f64, y: &mut [f64], dt: f64) {
    with_scratch::<1, _>(y.len(), |[k1]| {
        f(t, y, k1);
        for i in 0..y.len() {
            y[i] += dt * k1[i];
        }
    })
}

/// One Bogacki–Shampine (Simulink `ode3`) step in place:
/// `k1 = f(t, y)`, `k2 = f(t + h/2, y + h k1/2)`, `k3 = f(t + 3h/4, y + 3h k2/4)`,
/// `y += h (2 k1 + 3 k2 + 4 k3) / 9`.
pub fn ode3_step(f: impl Fn(f64, &[f64], &mut [f64]), t: f64, y: &mut [f64], dt: f64) {
    with_scratch::<4, _>(y.len(), |[k1, k2, k3, tmp]| {
        let n = y.len();
        f(t, y, k1);
        for i in 0..n {
            tmp[i] = y[i] + 0.5 * dt * k1[i];
        }
        f(t + 0.5 * dt, tmp, k2);
        for i in 0..n {
            tmp[i] = y[i] + 0.75 * dt * k2[i];
        }
        f(t + 0.75 * dt, tmp, k3);
        for i in 0..n {
            y[i] += dt * (2.0 / 9.0 * k1[i] + 1.0 / 3.0 * k2[i] + 4.0 / 9.0 * k3[i]);
        }
    })
}

/// One classical Runge–Kutta 4 step in place.
pub fn rk4_step(f: impl Fn(f64, &[f64], &mut [f64]), t: f64, y: &mut [f64], dt: f64) {
    with_scratch::<5, _>(y.len(), |[k1, k2, k3, k4, tmp]| {
        let n = y.len();
        f(t, y, k1);
        for i in 0..n {
            tmp[i] = y[i] + 0.5 * dt * k1[i];
        }
        f(t + 0.5 * dt, tmp, k2);
        for i in 0..n {
            tmp[i] = y[i] + 0.5 * dt * k2[i];
        }
        f(t + 0.5 * dt, tmp, k3);
        for i in 0..n {
            tmp[i] = y[i] + dt * k3[i];
        }
        f(t + dt, tmp, k4);
        for i in 0..n {
            y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    })
}

/// One step of `method` in place.
pub fn step_with(
    method: FixedMethod,
    f: impl Fn(f64, &[f64], &mut [f64]),
    t: f64,
    y: &mut [f64],
    dt: f64,
) {
    match method {
        FixedMethod::Euler => euler_step(f, t, y, dt),
        FixedMethod::Ode3 => ode3_step(f, t, y, dt),
        FixedMethod::Rk4 => rk4_step(f, t, y, dt),
    }
}

/// Integrate `n_steps` fixed steps of size `dt` from `(t0, y0)`, calling
/// `observer(t, y)` at `t0` and after every step (`n_steps + 1` calls). Times are
/// `t0 + i dt`.
pub fn fixed_step<S: System>(
    method: FixedMethod,
    sys: &S,
    t0: f64,
    dt: f64,
    n_steps: usize,
    y0: &[f64],
    mut observer: impl FnMut(f64, &[f64]),
) {
    let mut y = y0.to_vec();
    observer(t0, &y);
    let f = |t: f64, y: &[f64], d: &mut [f64]| sys.rhs(t, y, d);
    for i in 0..n_steps {
        let t = t0 + i as f64 * dt;
        step_with(method, f, t, &mut y, dt);
        observer(t0 + (i + 1) as f64 * dt, &y);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Decay;
    impl System for Decay {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, _t: f64, y: &[f64], d: &mut [f64]) {
            d[0] = -y[0];
        }
    }

    #[test]
    fn dense_coefficients_reduce_to_b_at_s1() {
        let b = [B1, 0.0, B3, B4, B5, B6, 0.0];
        for j in 0..7 {
            let s: f64 = BI[j].iter().sum();
            assert!((s - b[j]).abs() < 1e-14, "row {j}");
        }
    }

    #[test]
    fn exponential_decay() {
        let mut last = (0.0, 0.0);
        let st = dopri5(
            &Decay,
            0.0,
            5.0,
            &[1.0],
            Tolerances::new(1e-12, 1e-10),
            |t, y| last = (t, y[0]),
        )
        .unwrap();
        assert_eq!(last.0, 5.0);
        assert!((last.1 - (-5.0f64).exp()).abs() < 1e-10);
        assert!(st.accepted > 0);
    }

    #[test]
    fn backward_integration() {
        let mut last = 0.0;
        dopri5(
            &Decay,
            1.0,
            0.0,
            &[1.0],
            Tolerances::new(1e-12, 1e-10),
            |_, y| last = y[0],
        )
        .unwrap();
        assert!((last - 1f64.exp()).abs() < 1e-9);
    }

    #[test]
    fn dense_grid_includes_endpoints() {
        let mut ts = vec![];
        let stats = dopri5_uniform(
            &Decay,
            0.0,
            0.1,
            30,
            &[1.0],
            &Dopri5Options::new(Tolerances::new(1e-10, 1e-10)),
            |t, y| {
                assert!((y[0] - (-t).exp()).abs() < 1e-8, "t = {t}");
                ts.push(t);
            },
        )
        .unwrap();
        assert_eq!(ts.len(), 31);
        assert_eq!(ts[0], 0.0);
        assert!((ts[30] - 3.0).abs() < 1e-15);
        assert!(stats.accepted > 0);
    }

    #[test]
    fn bad_input_rejected() {
        let r = dopri5(&Decay, 0.0, 1.0, &[1.0, 2.0], Tolerances::THESIS, |_, _| {});
        assert!(matches!(r, Err(OdeError::InvalidInput(_))));
    }
    #[test]
    fn large_system_uses_heap_scratch() {
        // dim > STACK_DIM exercises the heap path of the fixed-step helpers.
        let n = 20;
        let f = |_t: f64, y: &[f64], d: &mut [f64]| {
            for i in 0..y.len() {
                d[i] = -(i as f64 + 1.0) * 0.1 * y[i];
            }
        };
        for m in [FixedMethod::Euler, FixedMethod::Ode3, FixedMethod::Rk4] {
            let mut y = vec![1.0; n];
            for i in 0..1000 {
                step_with(m, f, i as f64 * 1e-3, &mut y, 1e-3);
            }
            for (i, v) in y.iter().enumerate() {
                let exact = (-(i as f64 + 1.0) * 0.1).exp();
                assert!((v - exact).abs() < 1e-3, "{m:?} {i}");
            }
        }
    }
}
