//! Regression with statistics: ordinary least squares via QR, linear fits with
//! 95 % confidence intervals (Student t), polynomial fits, and the power-law
//! fits `A·N⁻¹ + C` (closed form) and `A·N^(−B) + C` (Levenberg–Marquardt) of
//! §2.4.2.
//!
//! Conventions: `R² = 1 − SSE/SST` (SST about the mean of `y`, also when the
//! model has no free intercept, as MATLAB's `fit` reports it);
//! `rmse = √(SSE/n)`, `rmse_dfe = √(SSE/(n − p))`; confidence intervals are
//! `estimate ± t(0.975, n − p)·se` with `se` from `s²(XᵀX)⁻¹`
//! (`s² = SSE/(n − p)`), i.e. MATLAB `confint` / statsmodels `conf_int`.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

use crate::SignalError;
use crate::nls::{self, Model};

/// Least-squares solution of `m·x ≈ rhs` via Householder QR; `None` if `m`
/// is rank deficient or has fewer rows than columns.
pub fn lstsq(m: &DMatrix<f64>, rhs: &DVector<f64>) -> Option<DVector<f64>> {
    if m.nrows() < m.ncols() {
        return None;
    }
    let qr = m.clone().qr();
    let r = qr.r();
    let scale = r.diagonal().iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if r.diagonal().iter().any(|v| v.abs() <= 1e-13 * scale) {
        return None;
    }
    let qtb = qr.q().transpose() * rhs;
    r.solve_upper_triangular(&qtb)
}

/// Two-sided Student-t quantile `t(1 − α/2, dof)`.
pub fn t_quantile(confidence: f64, dof: usize) -> Result<f64, SignalError> {
    if dof == 0 {
        return Err(SignalError::TooShort { needed: 1, got: 0 });
    }
    let d = StudentsT::new(0.0, 1.0, dof as f64)
        .map_err(|e| SignalError::InvalidParameter(e.to_string()))?;
    Ok(d.inverse_cdf(0.5 + confidence / 2.0))
}

/// Goodness of fit of predictions `yhat` to data `y`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GoodnessOfFit {
    pub n: usize,
    /// Number of fitted parameters (0 for a curve evaluated without fitting).
    pub n_params: usize,
    pub sse: f64,
    pub sst: f64,
    /// 1 − SSE/SST.
    pub r_squared: f64,
    /// √(SSE/n).
    pub rmse: f64,
    /// √(SSE/(n − p)); NaN if n ≤ p.
    pub rmse_dfe: f64,
}

impl GoodnessOfFit {
    /// Compare `y` with `yhat` for a model with `n_params` fitted parameters.
    pub fn new(y: &[f64], yhat: &[f64], n_params: usize) -> Result<Self, SignalError> {
        if y.len() != yhat.len() {
            return Err(SignalError::LengthMismatch {
                left: y.len(),
                right: yhat.len(),
            });
        }
        let n = y.len();
        if n == 0 {
            return Err(SignalError::TooShort { needed: 1, got: 0 });
        }
        let mean = y.iter().sum::<f64>() / n as f64;
        let sst = y.iter().map(|v| (v - mean).powi(2)).sum::<f64>();
        let sse = y
            .iter()
            .zip(yhat)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>();
        Ok(Self {
            n,
            n_params,
            sse,
            sst,
            r_squared: 1.0 - sse / sst,
            rmse: (sse / n as f64).sqrt(),
            rmse_dfe: if n > n_params {
                (sse / (n - n_params) as f64).sqrt()
            } else {
                f64::NAN
            },
        })
    }
}

/// A fitted coefficient with standard error and 95 % confidence interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    pub value: f64,
    pub se: f64,
    /// `[value − t·se, value + t·se]`.
    pub ci95: [f64; 2],
}

impl Estimate {
    fn new(value: f64, se: f64, t: f64) -> Self {
        Self {
            value,
            se,
            ci95: [value - t * se, value + t * se],
        }
    }
    /// Half-width of the 95 % interval (the "±" of Eq 1.24).
    pub fn half_width(&self) -> f64 {
        0.5 * (self.ci95[1] - self.ci95[0])
    }
}

/// Result of [`linear_fit`], `y = slope·x + intercept`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LinearFit {
    pub slope: Estimate,
    pub intercept: Estimate,
    pub gof: GoodnessOfFit,
}

impl LinearFit {
    pub fn eval(&self, x: f64) -> f64 {
        self.slope.value * x + self.intercept.value
    }
}

fn check_xy(x: &[f64], y: &[f64], needed: usize) -> Result<(), SignalError> {
    if x.len() != y.len() {
        return Err(SignalError::LengthMismatch {
            left: x.len(),
            right: y.len(),
        });
    }
    if x.len() < needed {
        return Err(SignalError::TooShort {
            needed,
            got: x.len(),
        });
    }
    if x.iter().chain(y).any(|v| !v.is_finite()) {
        return Err(SignalError::NonFinite);
    }
    Ok(())
}

/// Ordinary least squares `y ≈ X·β` with standard errors and 95 % CIs.
pub fn ols(x: &DMatrix<f64>, y: &[f64]) -> Result<(Vec<Estimate>, GoodnessOfFit), SignalError> {
    let n = x.nrows();
    let p = x.ncols();
    if y.len() != n {
        return Err(SignalError::LengthMismatch {
            left: n,
            right: y.len(),
        });
    }
    if n <= p {
        return Err(SignalError::TooShort {
            needed: p + 1,
            got: n,
        });
    }
    let rhs = DVector::from_column_slice(y);
    let beta = lstsq(x, &rhs).ok_or(SignalError::Degenerate("design matrix is rank deficient"))?;
    let yhat = x * &beta;
    let gof = GoodnessOfFit::new(y, yhat.as_slice(), p)?;
    let s2 = gof.sse / (n - p) as f64;
    let xtx_inv = (x.transpose() * x)
        .try_inverse()
        .ok_or(SignalError::Degenerate("XᵀX is singular"))?;
    let t = t_quantile(0.95, n - p)?;
    let est = (0..p)
        .map(|j| Estimate::new(beta[j], (s2 * xtx_inv[(j, j)]).sqrt(), t))
        .collect();
    Ok((est, gof))
}

/// Ordinary least squares on regressor columns (add a column of ones for an
/// intercept), with standard errors and 95 % CIs.
pub fn regress(
    columns: &[&[f64]],
    y: &[f64],
) -> Result<(Vec<Estimate>, GoodnessOfFit), SignalError> {
    let n = y.len();
    for c in columns {
        if c.len() != n {
            return Err(SignalError::LengthMismatch {
                left: n,
                right: c.len(),
            });
        }
    }
    if columns.iter().any(|c| c.iter().any(|v| !v.is_finite())) || y.iter().any(|v| !v.is_finite())
    {
        return Err(SignalError::NonFinite);
    }
    let m = DMatrix::from_fn(n, columns.len(), |i, j| columns[j][i]);
    ols(&m, y)
}

/// Straight-line fit with 95 % CIs on slope and intercept (t with n − 2 dof).
pub fn linear_fit(x: &[f64], y: &[f64]) -> Result<LinearFit, SignalError> {
    check_xy(x, y, 3)?;
    let m = DMatrix::from_fn(x.len(), 2, |i, j| if j == 0 { x[i] } else { 1.0 });
    let (est, gof) = ols(&m, y)?;
    Ok(LinearFit {
        slope: est[0],
        intercept: est[1],
        gof,
    })
}

/// A polynomial stored in the scaled variable `u = (x − shift)/scale` for
/// conditioning; coefficients lowest power first.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Polynomial {
    pub shift: f64,
    pub scale: f64,
    /// `p(x) = Σ coeffs[k]·u^k`.
    pub coeffs: Vec<f64>,
}

impl Polynomial {
    pub fn degree(&self) -> usize {
        self.coeffs.len().saturating_sub(1)
    }

    pub fn eval(&self, x: f64) -> f64 {
        let u = (x - self.shift) / self.scale;
        self.coeffs.iter().rev().fold(0.0, |acc, c| acc * u + c)
    }

    /// dp/dx.
    pub fn derivative(&self) -> Polynomial {
        let coeffs = if self.coeffs.len() <= 1 {
            vec![0.0]
        } else {
            self.coeffs
                .iter()
                .enumerate()
                .skip(1)
                .map(|(k, c)| k as f64 * c / self.scale)
                .collect()
        };
        Polynomial {
            shift: self.shift,
            scale: self.scale,
            coeffs,
        }
    }

    /// Coefficients in powers of `x`, highest first (numpy `polyfit` order).
    pub fn power_basis(&self) -> Vec<f64> {
        let d = self.degree();
        let mut out = vec![0.0; d + 1]; // lowest first
        // u^k = Σ_j C(k, j) x^j (−shift)^(k−j) / scale^k
        for (k, c) in self.coeffs.iter().enumerate() {
            let mut binom = 1.0;
            for j in 0..=k {
                if j > 0 {
                    binom = binom * (k - j + 1) as f64 / j as f64;
                }
                out[j] +=
                    c * binom * (-self.shift).powi((k - j) as i32) / self.scale.powi(k as i32);
            }
        }
        out.reverse();
        out
    }

    /// Location and value of the maximum on `[lo, hi]`: dense grid (2001
    /// points) then golden-section refinement around the best grid point.
    pub fn argmax(&self, lo: f64, hi: f64) -> (f64, f64) {
        let m = 2000;
        let h = (hi - lo) / m as f64;
        let (mut best_i, mut best) = (0usize, f64::NEG_INFINITY);
        for i in 0..=m {
            let v = self.eval(lo + i as f64 * h);
            if v > best {
                best = v;
                best_i = i;
            }
        }
        let mut a = lo + best_i.saturating_sub(1) as f64 * h;
        let mut b = (lo + (best_i + 1) as f64 * h).min(hi);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..80 {
            let c = b - g * (b - a);
            let d = a + g * (b - a);
            if self.eval(c) >= self.eval(d) {
                b = d;
            } else {
                a = c;
            }
        }
        let x = 0.5 * (a + b);
        let v = self.eval(x);
        if v >= best {
            (x, v)
        } else {
            (lo + best_i as f64 * h, best)
        }
    }
}

/// Result of [`polyfit`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PolyFit {
    pub poly: Polynomial,
    pub gof: GoodnessOfFit,
}

/// Least-squares polynomial of degree `deg` (QR on the Vandermonde matrix of
/// the centred and scaled abscissa); same fitted curve as `numpy.polyfit`.
pub fn polyfit(x: &[f64], y: &[f64], deg: usize) -> Result<PolyFit, SignalError> {
    check_xy(x, y, deg + 1)?;
    let n = x.len() as f64;
    let shift = x.iter().sum::<f64>() / n;
    let spread = x.iter().fold(0.0f64, |a, v| a.max((v - shift).abs()));
    let scale = if spread > 0.0 { spread } else { 1.0 };
    let m = DMatrix::from_fn(x.len(), deg + 1, |i, j| {
        ((x[i] - shift) / scale).powi(j as i32)
    });
    let rhs = DVector::from_column_slice(y);
    let c = lstsq(&m, &rhs).ok_or(SignalError::Degenerate(
        "polynomial design matrix is rank deficient",
    ))?;
    let poly = Polynomial {
        shift,
        scale,
        coeffs: c.iter().copied().collect(),
    };
    let yhat: Vec<f64> = x.iter().map(|&v| poly.eval(v)).collect();
    let gof = GoodnessOfFit::new(y, &yhat, deg + 1)?;
    Ok(PolyFit { poly, gof })
}

/// Result of the power-law fits `y = A·N^(−B) + C`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PowerLawFit {
    pub a: Estimate,
    /// Exponent B; for [`power_law_inverse`] fixed at 1 with `se = 0`.
    pub b: Estimate,
    /// Offset C; `se = 0` when it was held fixed.
    pub c: Estimate,
    pub b_fixed: bool,
    pub c_fixed: bool,
    pub gof: GoodnessOfFit,
}

impl PowerLawFit {
    pub fn eval(&self, n: f64) -> f64 {
        self.a.value * n.powf(-self.b.value) + self.c.value
    }
}

fn fixed(value: f64) -> Estimate {
    Estimate {
        value,
        se: 0.0,
        ci95: [value, value],
    }
}

/// `y = A·N⁻¹ + C` by linear least squares (closed form). `c = Some(C)` holds
/// the offset fixed (§2.4.2 uses C = 0.0076, the no-flow baseline error).
pub fn power_law_inverse(n: &[f64], y: &[f64], c: Option<f64>) -> Result<PowerLawFit, SignalError> {
    check_xy(n, y, if c.is_some() { 2 } else { 3 })?;
    if n.iter().any(|v| *v <= 0.0) {
        return Err(SignalError::InvalidParameter("N must be > 0".into()));
    }
    let inv: Vec<f64> = n.iter().map(|v| 1.0 / v).collect();
    match c {
        Some(c0) => {
            let yc: Vec<f64> = y.iter().map(|v| v - c0).collect();
            let m = DMatrix::from_column_slice(inv.len(), 1, &inv);
            let (est, _) = ols(&m, &yc)?;
            let yhat: Vec<f64> = inv.iter().map(|x| est[0].value * x + c0).collect();
            Ok(PowerLawFit {
                a: est[0],
                b: fixed(1.0),
                c: fixed(c0),
                b_fixed: true,
                c_fixed: true,
                gof: GoodnessOfFit::new(y, &yhat, 1)?,
            })
        }
        None => {
            let lf = linear_fit(&inv, y)?;
            Ok(PowerLawFit {
                a: lf.slope,
                b: fixed(1.0),
                c: lf.intercept,
                b_fixed: true,
                c_fixed: false,
                gof: lf.gof,
            })
        }
    }
}

struct PowerLaw<'a> {
    n: &'a [f64],
    y: &'a [f64],
    c: Option<f64>,
}

impl Model for PowerLaw<'_> {
    fn n_params(&self) -> usize {
        if self.c.is_some() { 2 } else { 3 }
    }
    fn n_data(&self) -> usize {
        self.y.len()
    }
    fn residuals(&self, p: &[f64], out: &mut [f64]) {
        let c = self.c.unwrap_or_else(|| p[2]);
        for ((o, &n), &y) in out.iter_mut().zip(self.n).zip(self.y) {
            *o = p[0] * n.powf(-p[1]) + c - y;
        }
    }
    fn jacobian(&self, p: &[f64], jac: &mut DMatrix<f64>) {
        for (i, &n) in self.n.iter().enumerate() {
            let v = n.powf(-p[1]);
            jac[(i, 0)] = v;
            jac[(i, 1)] = -p[0] * v * n.ln();
            if self.c.is_none() {
                jac[(i, 2)] = 1.0;
            }
        }
    }
}

/// `y = A·N^(−B) + C` by nonlinear least squares (Levenberg–Marquardt),
/// started from the `B = 1` closed-form solution; `c = Some(C)` holds C fixed.
/// CIs from the Jacobian at the optimum with t(0.975, n − p).
pub fn power_law(n: &[f64], y: &[f64], c: Option<f64>) -> Result<PowerLawFit, SignalError> {
    let k = if c.is_some() { 2 } else { 3 };
    check_xy(n, y, k + 1)?;
    let start = power_law_inverse(n, y, c)?;
    let model = PowerLaw { n, y, c };
    let mut p0 = vec![start.a.value, 1.0];
    if c.is_none() {
        p0.push(start.c.value);
    }
    let out = nls::solve(&model, &p0, 2000, true);
    if !out.converged() {
        return Err(SignalError::NotConverged(format!("{:?}", out.termination)));
    }
    let cov = out
        .covariance
        .ok_or(SignalError::Degenerate("singular power-law Jacobian"))?;
    let t = t_quantile(0.95, n.len() - k)?;
    let est = |j: usize| Estimate::new(out.params[j], cov[(j, j)].sqrt(), t);
    let c_est = match c {
        Some(c0) => fixed(c0),
        None => est(2),
    };
    let a = est(0);
    let b = est(1);
    let yhat: Vec<f64> = n
        .iter()
        .map(|&v| a.value * v.powf(-b.value) + c_est.value)
        .collect();
    Ok(PowerLawFit {
        a,
        b,
        c: c_est,
        b_fixed: false,
        c_fixed: c.is_some(),
        gof: GoodnessOfFit::new(y, &yhat, k)?,
    })
}
