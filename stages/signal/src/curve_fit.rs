//! General bounded nonlinear least squares `y ≈ f(x; p)` for models given as a
//! closure, with standard errors and 95 % confidence intervals (Student t,
//! `s²(JᵀJ)⁻¹` at the optimum, as MATLAB `fit`/`confint` report them).
//!
//! Bounds are imposed by the usual change of variables (MINUIT's): a
//! parameter bounded on both sides is `lo + (hi − lo)(1 + sin u)/2`, one
//! bounded below is `lo − 1 + √(u² + 1)`, one bounded above `hi + 1 − √(u² + 1)`;
//! Levenberg–Marquardt ([`crate::nls`]) runs on `u`. The Jacobian is by central
//! differences. The covariance is evaluated in the original parameters, so a
//! parameter that ends on a bound gets the interval of the unconstrained
//! linearisation (flagged by [`CurveFit::at_bound`]).

use nalgebra::DMatrix;
use serde::Serialize;

use crate::SignalError;
use crate::fits::{Estimate, GoodnessOfFit, t_quantile};
use crate::nls::{self, Model};

/// Bounds of one parameter (`f64::NEG_INFINITY` / `f64::INFINITY` for none).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Bound {
    pub lo: f64,
    pub hi: f64,
}

impl Bound {
    pub const FREE: Bound = Bound {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };
    pub fn positive() -> Self {
        Bound {
            lo: 0.0,
            hi: f64::INFINITY,
        }
    }
    pub fn between(lo: f64, hi: f64) -> Self {
        Bound { lo, hi }
    }
    fn to_internal(&self, p: f64) -> f64 {
        match (self.lo.is_finite(), self.hi.is_finite()) {
            (true, true) => {
                let s = (2.0 * (p - self.lo) / (self.hi - self.lo) - 1.0).clamp(-1.0, 1.0);
                s.asin()
            }
            (true, false) => {
                let v = (p - self.lo + 1.0).max(1.0);
                (v * v - 1.0).sqrt()
            }
            (false, true) => {
                let v = (self.hi - p + 1.0).max(1.0);
                (v * v - 1.0).sqrt()
            }
            (false, false) => p,
        }
    }
    fn to_external(&self, u: f64) -> f64 {
        match (self.lo.is_finite(), self.hi.is_finite()) {
            (true, true) => self.lo + (self.hi - self.lo) * (1.0 + u.sin()) / 2.0,
            (true, false) => self.lo - 1.0 + (u * u + 1.0).sqrt(),
            (false, true) => self.hi + 1.0 - (u * u + 1.0).sqrt(),
            (false, false) => u,
        }
    }
}

/// Result of [`curve_fit`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CurveFit {
    pub params: Vec<Estimate>,
    pub gof: GoodnessOfFit,
    /// Parameters within 1e-6 (relative to the bound width or 1) of a bound.
    pub at_bound: Vec<bool>,
    pub evaluations: usize,
    /// Parameter covariance `s²(JᵀJ)⁻¹` (row-major), `None` if singular.
    pub covariance: Option<Vec<Vec<f64>>>,
}

impl CurveFit {
    pub fn values(&self) -> Vec<f64> {
        self.params.iter().map(|e| e.value).collect()
    }
}

type ModelFn<'a> = dyn Fn(f64, &[f64]) -> f64 + 'a;

struct Closure<'a> {
    f: &'a ModelFn<'a>,
    x: &'a [f64],
    y: &'a [f64],
    bounds: &'a [Bound],
    internal: bool,
}

impl Closure<'_> {
    fn external(&self, p: &[f64]) -> Vec<f64> {
        if self.internal {
            p.iter()
                .zip(self.bounds)
                .map(|(&u, b)| b.to_external(u))
                .collect()
        } else {
            p.to_vec()
        }
    }
}

impl Model for Closure<'_> {
    fn n_params(&self) -> usize {
        self.bounds.len()
    }
    fn n_data(&self) -> usize {
        self.x.len()
    }
    fn residuals(&self, p: &[f64], out: &mut [f64]) {
        let q = self.external(p);
        for i in 0..self.x.len() {
            out[i] = (self.f)(self.x[i], &q) - self.y[i];
        }
    }
    fn jacobian(&self, p: &[f64], jac: &mut DMatrix<f64>) {
        let mut lo = p.to_vec();
        let mut hi = p.to_vec();
        let (mut rl, mut rh) = (vec![0.0; self.x.len()], vec![0.0; self.x.len()]);
        for j in 0..p.len() {
            let h = 1e-6 * p[j].abs().max(1e-3);
            lo[j] = p[j] - h;
            hi[j] = p[j] + h;
            self.residuals(&lo, &mut rl);
            self.residuals(&hi, &mut rh);
            for i in 0..self.x.len() {
                jac[(i, j)] = (rh[i] - rl[i]) / (2.0 * h);
            }
            lo[j] = p[j];
            hi[j] = p[j];
        }
    }
}

/// Fit `f(x, p)` to `(x, y)` from `p0` within `bounds` (one per parameter).
pub fn curve_fit(
    f: &ModelFn<'_>,
    x: &[f64],
    y: &[f64],
    p0: &[f64],
    bounds: &[Bound],
) -> Result<CurveFit, SignalError> {
    if x.len() != y.len() {
        return Err(SignalError::LengthMismatch {
            left: x.len(),
            right: y.len(),
        });
    }
    if bounds.len() != p0.len() {
        return Err(SignalError::InvalidParameter(format!(
            "{} bounds for {} parameters",
            bounds.len(),
            p0.len()
        )));
    }
    if x.len() <= p0.len() {
        return Err(SignalError::TooShort {
            needed: p0.len() + 1,
            got: x.len(),
        });
    }
    if x.iter().chain(y).chain(p0).any(|v| !v.is_finite()) {
        return Err(SignalError::NonFinite);
    }
    for (b, &p) in bounds.iter().zip(p0) {
        if !(b.lo < b.hi) || p < b.lo || p > b.hi {
            return Err(SignalError::InvalidParameter(format!(
                "start {p} outside bounds [{}, {}]",
                b.lo, b.hi
            )));
        }
    }
    let model = Closure {
        f,
        x,
        y,
        bounds,
        internal: true,
    };
    let u0: Vec<f64> = p0
        .iter()
        .zip(bounds)
        .map(|(&p, b)| b.to_internal(p))
        .collect();
    let out = nls::solve(&model, &u0, 200, false);
    if !out.converged() && !out.sse.is_finite() {
        return Err(SignalError::NotConverged(format!("{:?}", out.termination)));
    }
    let p = model.external(&out.params);
    if p.iter().any(|v| !v.is_finite()) {
        return Err(SignalError::NotConverged("non-finite parameters".into()));
    }
    let plain = Closure {
        f,
        x,
        y,
        bounds,
        internal: false,
    };
    let mut r = vec![0.0; x.len()];
    plain.residuals(&p, &mut r);
    let yhat: Vec<f64> = r.iter().zip(y).map(|(ri, yi)| ri + yi).collect();
    let gof = GoodnessOfFit::new(y, &yhat, p.len())?;
    let cov = nls::covariance(&plain, &p, gof.sse);
    let t = t_quantile(0.95, x.len() - p.len())?;
    let params = (0..p.len())
        .map(|j| {
            let se = cov.as_ref().map_or(f64::NAN, |c| c[(j, j)].max(0.0).sqrt());
            Estimate {
                value: p[j],
                se,
                ci95: [p[j] - t * se, p[j] + t * se],
            }
        })
        .collect();
    let at_bound = p
        .iter()
        .zip(bounds)
        .map(|(&v, b)| {
            let w = if (b.hi - b.lo).is_finite() {
                b.hi - b.lo
            } else {
                1.0
            };
            (b.lo.is_finite() && (v - b.lo).abs() <= 1e-6 * w)
                || (b.hi.is_finite() && (b.hi - v).abs() <= 1e-6 * w)
        })
        .collect();
    let covariance = cov.map(|c| {
        (0..p.len())
            .map(|i| (0..p.len()).map(|j| c[(i, j)]).collect())
            .collect()
    });
    Ok(CurveFit {
        params,
        gof,
        at_bound,
        evaluations: out.evaluations,
        covariance,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_exponential_with_bounds_and_ci_covers_truth() {
        let x: Vec<f64> = (0..200).map(|i| i as f64 * 0.01).collect();
        // Deterministic pseudo-noise.
        let noise = |i: usize| ((i as f64 * 12.9898).sin() * 43758.5453).rem_euclid(1.0) - 0.5;
        let y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, &t)| 3.0 * (-2.0 * t).exp() + 0.5 + 0.01 * noise(i))
            .collect();
        let f = |t: f64, p: &[f64]| p[0] * (-p[1] * t).exp() + p[2];
        let fit = curve_fit(
            &f,
            &x,
            &y,
            &[1.0, 0.5, 0.0],
            &[Bound::positive(), Bound::between(0.0, 10.0), Bound::FREE],
        )
        .unwrap();
        let truth = [3.0, 2.0, 0.5];
        for (e, &tv) in fit.params.iter().zip(&truth) {
            assert!((e.value - tv).abs() < 0.02, "{e:?} vs {tv}");
            assert!(
                e.ci95[0] < tv && tv < e.ci95[1],
                "{e:?} does not cover {tv}"
            );
        }
        assert!(fit.gof.r_squared > 0.999);
    }

    #[test]
    fn bound_holds_when_the_optimum_is_outside() {
        // y = -x: the best slope is -1 but the bound says slope >= 0.
        let x: Vec<f64> = (0..20).map(|i| i as f64).collect();
        let y: Vec<f64> = x.iter().map(|v| -v).collect();
        let f = |t: f64, p: &[f64]| p[0] * t;
        let fit = curve_fit(&f, &x, &y, &[1.0], &[Bound::positive()]).unwrap();
        assert!(fit.params[0].value >= 0.0 && fit.params[0].value < 1e-3);
        assert!(fit.at_bound[0]);
    }

    #[test]
    fn rejects_bad_input() {
        let f = |t: f64, p: &[f64]| p[0] * t;
        assert!(curve_fit(&f, &[1.0, 2.0], &[1.0], &[1.0], &[Bound::FREE]).is_err());
        assert!(curve_fit(&f, &[1.0], &[1.0], &[1.0], &[Bound::FREE]).is_err());
        assert!(
            curve_fit(
                &f,
                &[1.0, 2.0, 3.0],
                &[1.0, 2.0, 3.0],
                &[-1.0],
                &[Bound::positive()]
            )
            .is_err()
        );
    }
}
