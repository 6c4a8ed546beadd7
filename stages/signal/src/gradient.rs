//! Numerical differentiation compatible with `numpy.gradient`: second-order
//! central differences in the interior, one-sided differences of first
//! (`edge_order = 1`, numpy's default) or second order at the ends.
//!
//! §A.4.3: velocity is the derivative of the filtered position and
//! acceleration the derivative of the (filtered) velocity, i.e. apply
//! [`gradient`] twice.

use crate::SignalError;

/// Accuracy of the one-sided differences at the two ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EdgeOrder {
    #[default]
    First,
    Second,
}

/// Derivative of uniformly spaced samples `y` with spacing `dx`
/// (`numpy.gradient(y, dx, edge_order=...)`).
pub fn gradient(y: &[f64], dx: f64, edge: EdgeOrder) -> Result<Vec<f64>, SignalError> {
    let n = y.len();
    let min = match edge {
        EdgeOrder::First => 2,
        EdgeOrder::Second => 3,
    };
    if n < min {
        return Err(SignalError::TooShort {
            needed: min,
            got: n,
        });
    }
    if !(dx.is_finite() && dx > 0.0) {
        return Err(SignalError::InvalidParameter(format!(
            "spacing {dx} must be > 0"
        )));
    }
    let mut out = vec![0.0; n];
    for i in 1..n - 1 {
        out[i] = (y[i + 1] - y[i - 1]) / (2.0 * dx);
    }
    match edge {
        EdgeOrder::First => {
            out[0] = (y[1] - y[0]) / dx;
            out[n - 1] = (y[n - 1] - y[n - 2]) / dx;
        }
        EdgeOrder::Second => {
            out[0] = (-1.5 * y[0] + 2.0 * y[1] - 0.5 * y[2]) / dx;
            out[n - 1] = (0.5 * y[n - 3] - 2.0 * y[n - 2] + 1.5 * y[n - 1]) / dx;
        }
    }
    Ok(out)
}

/// Derivative of samples `y` at (possibly non-uniform, strictly increasing)
/// coordinates `x` (`numpy.gradient(y, x)`, `edge_order = 1`).
pub fn gradient_at(y: &[f64], x: &[f64]) -> Result<Vec<f64>, SignalError> {
    let n = y.len();
    if x.len() != n {
        return Err(SignalError::LengthMismatch {
            left: n,
            right: x.len(),
        });
    }
    if n < 2 {
        return Err(SignalError::TooShort { needed: 2, got: n });
    }
    if x.windows(2).any(|w| w[1] <= w[0]) {
        return Err(SignalError::InvalidParameter(
            "coordinates must be strictly increasing".into(),
        ));
    }
    let mut out = vec![0.0; n];
    for i in 1..n - 1 {
        let d1 = x[i] - x[i - 1];
        let d2 = x[i + 1] - x[i];
        let a = -d2 / (d1 * (d1 + d2));
        let b = (d2 - d1) / (d1 * d2);
        let c = d1 / (d2 * (d1 + d2));
        out[i] = a * y[i - 1] + b * y[i] + c * y[i + 1];
    }
    out[0] = (y[1] - y[0]) / (x[1] - x[0]);
    out[n - 1] = (y[n - 1] - y[n - 2]) / (x[n - 1] - x[n - 2]);
    Ok(out)
}

/// Velocity and acceleration from uniformly sampled (already filtered)
/// position: `v = gradient(x)`, `a = gradient(v)`.
pub fn velocity_acceleration(x: &[f64], fs: f64) -> Result<(Vec<f64>, Vec<f64>), SignalError> {
    let dx = 1.0 / fs;
    let v = gradient(x, dx, EdgeOrder::First)?;
    let a = gradient(&v, dx, EdgeOrder::First)?;
    Ok((v, a))
}
