//! Peak detection in the manner of `scipy.signal.find_peaks` / MATLAB
//! `findpeaks` (height, prominence, minimum distance), and the exponential
//! envelope fit `θ0(1 − e^(−λt))` to the peaks of `|θ|` (§2.3.3).

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::SignalError;
use crate::fits::{Estimate, GoodnessOfFit, t_quantile};
use crate::nls::{self, Model};

/// Selection criteria; `None` disables a criterion. Applied in scipy's order:
/// height, distance, prominence.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PeakOptions {
    /// Minimum peak value.
    pub height: Option<f64>,
    /// Minimum peak prominence.
    pub prominence: Option<f64>,
    /// Minimum distance in samples between peaks (≥ 1); lower peaks within the
    /// distance of a higher one are removed.
    pub distance: Option<usize>,
}

/// A detected peak.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Peak {
    pub index: usize,
    pub value: f64,
    pub prominence: f64,
}

/// Local maxima, including flat plateaus (reported at their middle sample,
/// rounded down), as `scipy.signal._peak_finding_utils._local_maxima_1d`.
fn local_maxima(x: &[f64]) -> Vec<usize> {
    let n = x.len();
    let mut peaks = Vec::new();
    if n < 3 {
        return peaks;
    }
    let mut i = 1;
    let i_max = n - 1;
    while i < i_max {
        if x[i - 1] < x[i] {
            let mut ahead = i + 1;
            while ahead < i_max && x[ahead] == x[i] {
                ahead += 1;
            }
            if x[ahead] < x[i] {
                let left = i;
                let right = ahead - 1;
                peaks.push((left + right) / 2);
                i = ahead;
            }
        }
        i += 1;
    }
    peaks
}

/// Prominence of `peak` (scipy `peak_prominences`, no window).
fn prominence(x: &[f64], peak: usize) -> f64 {
    let h = x[peak];
    let mut left_min = h;
    let mut i = peak as isize;
    while i >= 0 && x[i as usize] <= h {
        left_min = left_min.min(x[i as usize]);
        i -= 1;
    }
    let mut right_min = h;
    let mut j = peak;
    while j < x.len() && x[j] <= h {
        right_min = right_min.min(x[j]);
        j += 1;
    }
    h - left_min.max(right_min)
}

/// Keep the highest peaks at least `distance` samples apart (scipy
/// `_select_by_peak_distance`; ties resolved towards the later peak).
fn select_by_distance(peaks: &[usize], x: &[f64], distance: usize) -> Vec<bool> {
    let n = peaks.len();
    let mut keep = vec![true; n];
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| x[peaks[a]].total_cmp(&x[peaks[b]]).then(a.cmp(&b)));
    for &j in order.iter().rev() {
        if !keep[j] {
            continue;
        }
        let mut k = j;
        while k > 0 && peaks[j] - peaks[k - 1] < distance {
            keep[k - 1] = false;
            k -= 1;
        }
        let mut k = j + 1;
        while k < n && peaks[k] - peaks[j] < distance {
            keep[k] = false;
            k += 1;
        }
    }
    keep
}

/// Find peaks of `x` satisfying `opts`.
pub fn find_peaks(x: &[f64], opts: &PeakOptions) -> Result<Vec<Peak>, SignalError> {
    if x.iter().any(|v| !v.is_finite()) {
        return Err(SignalError::NonFinite);
    }
    let mut peaks = local_maxima(x);
    if let Some(h) = opts.height {
        peaks.retain(|&p| x[p] >= h);
    }
    if let Some(d) = opts.distance {
        if d == 0 {
            return Err(SignalError::InvalidParameter("distance must be ≥ 1".into()));
        }
        let keep = select_by_distance(&peaks, x, d);
        peaks = peaks
            .into_iter()
            .zip(keep)
            .filter_map(|(p, k)| k.then_some(p))
            .collect();
    }
    let mut out: Vec<Peak> = peaks
        .into_iter()
        .map(|p| Peak {
            index: p,
            value: x[p],
            prominence: prominence(x, p),
        })
        .collect();
    if let Some(pr) = opts.prominence {
        out.retain(|p| p.prominence >= pr);
    }
    Ok(out)
}

/// Peaks of `|x|` (the flapping peaks of both half-strokes) at times `t`:
/// returns `(times, values)`.
pub fn abs_peaks(
    t: &[f64],
    x: &[f64],
    opts: &PeakOptions,
) -> Result<(Vec<f64>, Vec<f64>), SignalError> {
    if t.len() != x.len() {
        return Err(SignalError::LengthMismatch {
            left: t.len(),
            right: x.len(),
        });
    }
    let ax: Vec<f64> = x.iter().map(|v| v.abs()).collect();
    let p = find_peaks(&ax, opts)?;
    Ok((
        p.iter().map(|p| t[p.index]).collect(),
        p.iter().map(|p| p.value).collect(),
    ))
}

/// Result of [`exp_rise_fit`]: `y = θ0(1 − e^(−λt))`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ExpRiseFit {
    /// Final amplitude θ0 (`se = 0` if held fixed).
    pub theta0: Estimate,
    pub theta0_fixed: bool,
    /// Rate λ (1/s).
    pub lambda: Estimate,
    pub gof: GoodnessOfFit,
    pub evaluations: usize,
}

impl ExpRiseFit {
    pub fn eval(&self, t: f64) -> f64 {
        self.theta0.value * (1.0 - (-self.lambda.value * t).exp())
    }
    /// Time to reach the fraction `p` of θ0: `−ln(1 − p)/λ`.
    pub fn time_to_fraction(&self, p: f64) -> f64 {
        -(1.0 - p).ln() / self.lambda.value
    }
}

struct ExpRise<'a> {
    t: &'a [f64],
    y: &'a [f64],
    theta0: Option<f64>,
}

impl ExpRise<'_> {
    fn unpack(&self, p: &[f64]) -> (f64, f64) {
        match self.theta0 {
            Some(th) => (th, p[0]),
            None => (p[0], p[1]),
        }
    }
}

impl Model for ExpRise<'_> {
    fn n_params(&self) -> usize {
        if self.theta0.is_some() { 1 } else { 2 }
    }
    fn n_data(&self) -> usize {
        self.y.len()
    }
    fn residuals(&self, p: &[f64], out: &mut [f64]) {
        let (th, l) = self.unpack(p);
        for ((o, &t), &y) in out.iter_mut().zip(self.t).zip(self.y) {
            *o = th * (1.0 - (-l * t).exp()) - y;
        }
    }
    fn jacobian(&self, p: &[f64], jac: &mut DMatrix<f64>) {
        let (th, l) = self.unpack(p);
        for (i, &t) in self.t.iter().enumerate() {
            let e = (-l * t).exp();
            match self.theta0 {
                Some(_) => jac[(i, 0)] = th * t * e,
                None => {
                    jac[(i, 0)] = 1.0 - e;
                    jac[(i, 1)] = th * t * e;
                }
            }
        }
    }
}

/// Fit `θ0(1 − e^(−λt))` to envelope points `(t, y)` (times measured from the
/// start of the portion). `theta0 = Some(θ0)` holds the final amplitude fixed
/// (e.g. at the sine-fit amplitude of the last periods); otherwise it is
/// fitted too. The starting λ is `−ln 0.05 / t₉₅` with `t₉₅` the first time the
/// envelope reaches 95 % of the (starting) θ0.
pub fn exp_rise_fit(t: &[f64], y: &[f64], theta0: Option<f64>) -> Result<ExpRiseFit, SignalError> {
    if t.len() != y.len() {
        return Err(SignalError::LengthMismatch {
            left: t.len(),
            right: y.len(),
        });
    }
    let k = if theta0.is_some() { 1 } else { 2 };
    if t.len() < k + 1 {
        return Err(SignalError::TooShort {
            needed: k + 1,
            got: t.len(),
        });
    }
    if t.iter().chain(y).any(|v| !v.is_finite()) {
        return Err(SignalError::NonFinite);
    }
    let th0 = theta0.unwrap_or_else(|| y.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b)));
    if !(th0 > 0.0) {
        return Err(SignalError::NoOscillation);
    }
    let t95 = t
        .iter()
        .zip(y)
        .find(|(_, v)| **v >= 0.95 * th0)
        .map(|(t, _)| *t)
        .filter(|t| *t > 0.0)
        .unwrap_or_else(|| t[t.len() - 1].max(1e-12));
    let l0 = -(0.05f64).ln() / t95;
    let model = ExpRise { t, y, theta0 };
    let p0 = if theta0.is_some() {
        vec![l0]
    } else {
        vec![th0, l0]
    };
    let out = nls::solve(&model, &p0, 1000, true);
    if !out.converged() {
        return Err(SignalError::NotConverged(format!("{:?}", out.termination)));
    }
    let (th, l) = model.unpack(&out.params);
    if !(l > 0.0) {
        return Err(SignalError::NotConverged(format!(
            "non-positive rate λ = {l}"
        )));
    }
    let yhat: Vec<f64> = t.iter().map(|&tt| th * (1.0 - (-l * tt).exp())).collect();
    let gof = GoodnessOfFit::new(y, &yhat, k)?;
    let dof = t.len() - k;
    let tq = if dof > 0 {
        t_quantile(0.95, dof)?
    } else {
        f64::NAN
    };
    let se = |j: usize| {
        out.covariance
            .as_ref()
            .map_or(f64::NAN, |c| c[(j, j)].sqrt())
    };
    let mk = |v: f64, s: f64| Estimate {
        value: v,
        se: s,
        ci95: [v - tq * s, v + tq * s],
    };
    let (theta0_est, lambda) = match theta0 {
        Some(v) => (mk(v, 0.0), mk(l, se(0))),
        None => (mk(th, se(0)), mk(l, se(1))),
    };
    Ok(ExpRiseFit {
        theta0: theta0_est,
        theta0_fixed: theta0.is_some(),
        lambda,
        gof,
        evaluations: out.evaluations,
    })
}
