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

mod dense;
mod dopri5;
mod dormand_prince;
mod fixed;

pub use dopri5::{dopri5, dopri5_dense, dopri5_uniform, dopri5_with};
pub use fixed::{FixedMethod, euler_step, fixed_step, ode3_step, rk4_step, step_with};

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
