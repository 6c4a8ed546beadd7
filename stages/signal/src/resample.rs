//! Resampling of irregularly timed samples onto a uniform grid.
//!
//! Linear interpolation (`numpy.interp` on the new grid). The thesis
//! (§A.4.3) only says positions were "interpolated to a constant sample rate";
//! linear interpolation is exact for the encoder's piecewise-constant steps at
//! the sample instants and introduces no overshoot. The grid starts at the
//! first timestamp and has spacing exactly `1/fs`; it ends at the last grid
//! point not after the last timestamp.

use serde::Serialize;

use crate::SignalError;

/// A uniformly sampled signal.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Uniform {
    /// Time of the first sample (s).
    pub t0: f64,
    /// Sampling rate (Hz).
    pub fs: f64,
    /// Samples.
    pub values: Vec<f64>,
}

impl Uniform {
    /// Time of sample `i`.
    pub fn time(&self, i: usize) -> f64 {
        self.t0 + i as f64 / self.fs
    }

    /// All sample times.
    pub fn times(&self) -> Vec<f64> {
        (0..self.values.len()).map(|i| self.time(i)).collect()
    }
}

/// Linear interpolation of `(t, x)` at the points `tq` (`numpy.interp`:
/// values outside `[t[0], t[n-1]]` are clamped to the end values). `t` must be
/// strictly increasing.
pub fn interp(tq: &[f64], t: &[f64], x: &[f64]) -> Result<Vec<f64>, SignalError> {
    validate(t, x)?;
    let n = t.len();
    let mut out = Vec::with_capacity(tq.len());
    let mut j = 0usize;
    for &q in tq {
        if q <= t[0] {
            out.push(x[0]);
            continue;
        }
        if q >= t[n - 1] {
            out.push(x[n - 1]);
            continue;
        }
        // increasing queries walk j forward; otherwise binary search
        if t[j] <= q {
            let mut steps = 0;
            while q >= t[j + 1] && steps < 8 {
                j += 1;
                steps += 1;
            }
        }
        if !(t[j] <= q && q < t[j + 1]) {
            j = match t.binary_search_by(|v| v.total_cmp(&q)) {
                Ok(k) => k.min(n - 2),
                Err(k) => k - 1,
            };
        }
        let w = (q - t[j]) / (t[j + 1] - t[j]);
        out.push(x[j] + w * (x[j + 1] - x[j]));
    }
    Ok(out)
}

fn validate(t: &[f64], x: &[f64]) -> Result<(), SignalError> {
    if t.len() != x.len() {
        return Err(SignalError::LengthMismatch {
            left: t.len(),
            right: x.len(),
        });
    }
    if t.len() < 2 {
        return Err(SignalError::TooShort {
            needed: 2,
            got: t.len(),
        });
    }
    if t.iter().chain(x).any(|v| !v.is_finite()) {
        return Err(SignalError::NonFinite);
    }
    if t.windows(2).any(|w| w[1] <= w[0]) {
        return Err(SignalError::InvalidParameter(
            "timestamps must be strictly increasing".into(),
        ));
    }
    Ok(())
}

/// Resample `(t, x)` onto the uniform grid `t[0] + k/fs`, `k = 0, 1, …` by
/// linear interpolation.
pub fn resample_uniform(t: &[f64], x: &[f64], fs: f64) -> Result<Uniform, SignalError> {
    if !(fs.is_finite() && fs > 0.0) {
        return Err(SignalError::InvalidParameter(format!(
            "sampling rate {fs} must be > 0"
        )));
    }
    validate(t, x)?;
    let span = t[t.len() - 1] - t[0];
    // small tolerance so that a grid point landing on the last stamp is kept
    let n = (span * fs + 1e-9).floor() as usize + 1;
    let tq: Vec<f64> = (0..n).map(|k| t[0] + k as f64 / fs).collect();
    Ok(Uniform {
        t0: t[0],
        fs,
        values: interp(&tq, t, x)?,
    })
}
