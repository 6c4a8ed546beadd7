//! Thin wrapper around the `levenberg-marquardt` crate for dynamically sized
//! curve-fitting problems, plus the parameter covariance at the optimum.
//!
//! Every nonlinear fit in this crate (sine, exponential envelope, free power
//! law) goes through [`solve`]; nothing here is a hand-rolled optimiser.

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt, TerminationReason};
use nalgebra::{DMatrix, DVector, Dyn, Owned};

/// A model `y ≈ f(x; p)` evaluated on fixed data.
pub(crate) trait Model {
    /// Number of parameters.
    fn n_params(&self) -> usize;
    /// Residuals `f(x_i; p) - y_i` written into `out`.
    fn residuals(&self, p: &[f64], out: &mut [f64]);
    /// Jacobian of the residuals, row-major `n_data × n_params` written into `jac`
    /// (`jac[(i, j)]`).
    fn jacobian(&self, p: &[f64], jac: &mut DMatrix<f64>);
    /// Number of data points.
    fn n_data(&self) -> usize;
}

struct Problem<'a, M: Model> {
    model: &'a M,
    p: DVector<f64>,
}

impl<M: Model> LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_, M> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.p.copy_from(x);
    }

    fn params(&self) -> DVector<f64> {
        self.p.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let mut r = DVector::zeros(self.model.n_data());
        self.model.residuals(self.p.as_slice(), r.as_mut_slice());
        r.iter().all(|v| v.is_finite()).then_some(r)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let mut j = DMatrix::zeros(self.model.n_data(), self.model.n_params());
        self.model.jacobian(self.p.as_slice(), &mut j);
        j.iter().all(|v| v.is_finite()).then_some(j)
    }
}

/// Outcome of a nonlinear least-squares solve.
#[derive(Debug)]
pub(crate) struct NlsOutcome {
    pub params: Vec<f64>,
    pub sse: f64,
    pub evaluations: usize,
    pub termination: TerminationReason,
    /// Parameter covariance `s² (JᵀJ)⁻¹`, `s² = SSE/(n − p)`; `None` if singular.
    pub covariance: Option<DMatrix<f64>>,
}

impl NlsOutcome {
    pub fn converged(&self) -> bool {
        self.termination.was_successful()
    }
}

/// Minimise the sum of squared residuals of `model` from `p0`.
pub(crate) fn solve<M: Model>(
    model: &M,
    p0: &[f64],
    patience: usize,
    with_covariance: bool,
) -> NlsOutcome {
    let problem = Problem {
        model,
        p: DVector::from_column_slice(p0),
    };
    let lm = LevenbergMarquardt::new()
        .with_patience(patience)
        .with_ftol(1e-10)
        .with_xtol(1e-10)
        .with_gtol(1e-12);
    let (problem, report) = lm.minimize(problem);
    let params: Vec<f64> = problem.p.iter().copied().collect();
    let mut r = vec![0.0; model.n_data()];
    model.residuals(&params, &mut r);
    let sse: f64 = r.iter().map(|v| v * v).sum();
    let covariance = if with_covariance {
        covariance(model, &params, sse)
    } else {
        None
    };
    NlsOutcome {
        params,
        sse,
        evaluations: report.number_of_evaluations,
        termination: report.termination,
        covariance,
    }
}

/// `s² (JᵀJ)⁻¹` at `p`.
pub(crate) fn covariance<M: Model>(model: &M, p: &[f64], sse: f64) -> Option<DMatrix<f64>> {
    let n = model.n_data();
    let k = model.n_params();
    if n <= k {
        return None;
    }
    let mut j = DMatrix::zeros(n, k);
    model.jacobian(p, &mut j);
    let jtj = j.transpose() * &j;
    let inv = jtj.try_inverse()?;
    let s2 = sse / (n - k) as f64;
    Some(inv * s2)
}
