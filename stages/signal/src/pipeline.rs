//! The kinematics chain of §A.4.3: interpolate to a constant sample rate,
//! low-pass with a zero-phase Butterworth filter (5th order, 10 Hz in the
//! thesis), differentiate the filtered position for velocity and the velocity
//! for acceleration.
//!
//! The thesis does not say whether the filter was causal or zero-phase
//! (Fig 1.4 gaps); zero-phase (`filtfilt`) is used because a causal filter
//! would shift the measured phase ψ.

use serde::{Deserialize, Serialize};

use crate::SignalError;
use crate::butterworth::{FilterKind, butter};
use crate::filtfilt::filtfilt;
use crate::gradient::velocity_acceleration;
use crate::resample::resample_uniform;

/// Parameters of the chain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KinematicsOptions {
    /// Uniform sampling rate to interpolate to (Hz).
    pub fs: f64,
    /// Butterworth order.
    pub order: usize,
    /// Low-pass cutoff (Hz).
    pub cutoff_hz: f64,
}

impl Default for KinematicsOptions {
    /// The thesis values: 1 kHz, 5th order, 10 Hz.
    fn default() -> Self {
        Self {
            fs: 1000.0,
            order: 5,
            cutoff_hz: 10.0,
        }
    }
}

/// Uniformly sampled filtered position, velocity and acceleration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Kinematics {
    pub t0: f64,
    pub fs: f64,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub acceleration: Vec<f64>,
}

impl Kinematics {
    pub fn times(&self) -> Vec<f64> {
        (0..self.position.len())
            .map(|i| self.t0 + i as f64 / self.fs)
            .collect()
    }
}

/// Run the chain on raw `(t, x)` samples.
pub fn kinematics(
    t: &[f64],
    x: &[f64],
    opts: &KinematicsOptions,
) -> Result<Kinematics, SignalError> {
    let u = resample_uniform(t, x, opts.fs)?;
    let tf = butter(opts.order, opts.cutoff_hz, opts.fs, FilterKind::LowPass)?;
    let position = filtfilt(&tf, &u.values, None)?;
    let (velocity, acceleration) = velocity_acceleration(&position, opts.fs)?;
    Ok(Kinematics {
        t0: u.t0,
        fs: u.fs,
        position,
        velocity,
        acceleration,
    })
}
