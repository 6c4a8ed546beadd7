//! springwing-signal — the signal processing of §A.4.3, §1.3.3 and
//! §2.3.3–2.3.4 of *Springs and Wings* as pure functions on slices.
//!
//! - [`butterworth`]: Butterworth low/high-pass design (`scipy.signal.butter`).
//! - [`filtfilt`]: `lfilter`, `lfilter_zi`, zero-phase `filtfilt` /
//!   `sosfiltfilt` with scipy's edge handling.
//! - [`findpeaks`]: peaks as runs of rises and falls (R's `pracma::findpeaks`).
//! - [`moving_average`]: centred moving average (one-period ripple removal).
//! - [`resample`]: linear interpolation onto a uniform grid.
//! - [`gradient`]: `numpy.gradient`-compatible differentiation.
//! - [`sine_fit`]: nonlinear least squares `A sin(ωt + ψ) + c`.
//! - [`peaks`]: `find_peaks`-style detection and the `θ0(1 − e^(−λt))` fit.
//! - [`curve_fit`]: bounded nonlinear least squares of any closure model with 95 % CIs.
//! - [`fits`]: linear / polynomial / power-law regression with 95 % CIs.
//! - [`pipeline`]: the §A.4.3 chain (resample → filter → differentiate).
//!
//! Every fallible function returns [`SignalError`], whose variants name the
//! reason a trial must be excluded (too short, saturated, not converged, out of
//! band, …).

// `!(x > 0.0)` is deliberate: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

pub mod butterworth;
pub mod curve_fit;
pub mod filtfilt;
pub mod findpeaks;
pub mod fits;
pub mod gradient;
pub mod moving_average;
mod nls;
pub mod peaks;
pub mod pipeline;
pub mod resample;
pub mod sine_fit;

use serde::Serialize;

/// Why a signal could not be processed. `Serialize` so the pipeline can write
/// the exclusion reason next to the trial.
#[derive(Debug, Clone, PartialEq, thiserror::Error, Serialize)]
#[serde(tag = "reason", content = "detail", rename_all = "snake_case")]
pub enum SignalError {
    #[error("too short: need at least {needed} samples, got {got}")]
    TooShort { needed: usize, got: usize },
    #[error("record covers {periods:.2} periods, need at least {needed}")]
    TooFewPeriods { periods: f64, needed: f64 },
    #[error(
        "saturated: extreme held for {plateau_samples} samples ({period_samples:.1} samples per period)"
    )]
    Saturated {
        plateau_samples: usize,
        period_samples: f64,
    },
    #[error("fit did not converge: {0}")]
    NotConverged(String),
    #[error("frequency {frequency_hz:.3} Hz outside the band [{lo}, {hi}] Hz")]
    OutOfBand { frequency_hz: f64, lo: f64, hi: f64 },
    #[error("signal has no oscillation (constant or zero spectrum)")]
    NoOscillation,
    #[error("input contains NaN or infinite values")]
    NonFinite,
    #[error("length mismatch: {left} vs {right}")]
    LengthMismatch { left: usize, right: usize },
    #[error("degenerate problem: {0}")]
    Degenerate(&'static str),
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
}
