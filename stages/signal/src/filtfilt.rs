//! Causal filtering (`lfilter`, `sosfilt`) and zero-phase forward–backward
//! filtering (`filtfilt`, `sosfiltfilt`) with scipy's default edge handling:
//! odd extension of `padlen` samples at both ends and steady-state initial
//! conditions from `lfilter_zi` scaled by the first sample of each pass.

use nalgebra::{DMatrix, DVector};

use crate::SignalError;
use crate::butterworth::{Sos, TransferFunction};

fn normalise(b: &[f64], a: &[f64]) -> Result<(Vec<f64>, Vec<f64>), SignalError> {
    let mut a: Vec<f64> = a.to_vec();
    while a.len() > 1 && a[0] == 0.0 {
        a.remove(0);
    }
    if a.is_empty() || a[0] == 0.0 || b.is_empty() {
        return Err(SignalError::InvalidParameter(
            "filter has no leading coefficient".into(),
        ));
    }
    let a0 = a[0];
    let n = a.len().max(b.len());
    let mut bn: Vec<f64> = b.iter().map(|v| v / a0).collect();
    let mut an: Vec<f64> = a.iter().map(|v| v / a0).collect();
    bn.resize(n, 0.0);
    an.resize(n, 0.0);
    Ok((bn, an))
}

/// Steady-state initial conditions of the direct-form-II-transposed filter for
/// a unit step input (`scipy.signal.lfilter_zi`).
pub fn lfilter_zi(b: &[f64], a: &[f64]) -> Result<Vec<f64>, SignalError> {
    let (b, a) = normalise(b, a)?;
    let n = a.len();
    if n < 2 {
        return Ok(Vec::new());
    }
    let m = n - 1;
    // I - companion(a).T : first column a[1:], superdiagonal -1, diagonal +1
    let mut mat = DMatrix::<f64>::identity(m, m);
    for i in 0..m {
        mat[(i, 0)] += a[i + 1];
        if i + 1 < m {
            mat[(i, i + 1)] -= 1.0;
        }
    }
    let rhs = DVector::from_iterator(m, (0..m).map(|i| b[i + 1] - a[i + 1] * b[0]));
    let zi = mat
        .lu()
        .solve(&rhs)
        .ok_or_else(|| SignalError::InvalidParameter("singular lfilter_zi system".into()))?;
    Ok(zi.iter().copied().collect())
}

/// Direct-form-II-transposed IIR filter (`scipy.signal.lfilter`). `zi`, if
/// given, is the initial state (length `max(len(a), len(b)) − 1`). Returns the
/// output and the final state.
pub fn lfilter(
    b: &[f64],
    a: &[f64],
    x: &[f64],
    zi: Option<&[f64]>,
) -> Result<(Vec<f64>, Vec<f64>), SignalError> {
    let (b, a) = normalise(b, a)?;
    let m = a.len() - 1;
    let mut z = match zi {
        Some(zi) if zi.len() == m => zi.to_vec(),
        Some(zi) => {
            return Err(SignalError::InvalidParameter(format!(
                "zi has length {}, expected {m}",
                zi.len()
            )));
        }
        None => vec![0.0; m],
    };
    let mut y = Vec::with_capacity(x.len());
    for &xn in x {
        let yn = if m > 0 { b[0] * xn + z[0] } else { b[0] * xn };
        for i in 0..m {
            let next = if i + 1 < m { z[i + 1] } else { 0.0 };
            z[i] = b[i + 1] * xn + next - a[i + 1] * yn;
        }
        y.push(yn);
    }
    Ok((y, z))
}

/// Odd extension (`scipy.signal._arraytools.odd_ext`).
fn odd_ext(x: &[f64], n: usize) -> Vec<f64> {
    let len = x.len();
    let mut out = Vec::with_capacity(len + 2 * n);
    let (first, last) = (x[0], x[len - 1]);
    for i in (1..=n).rev() {
        out.push(2.0 * first - x[i]);
    }
    out.extend_from_slice(x);
    for i in 1..=n {
        out.push(2.0 * last - x[len - 1 - i]);
    }
    out
}

fn check_len(x: &[f64], padlen: usize) -> Result<(), SignalError> {
    if x.iter().any(|v| !v.is_finite()) {
        return Err(SignalError::NonFinite);
    }
    if x.len() <= padlen {
        return Err(SignalError::TooShort {
            needed: padlen + 1,
            got: x.len(),
        });
    }
    Ok(())
}

/// Zero-phase filtering (`scipy.signal.filtfilt(b, a, x)` with the defaults
/// `padtype='odd'`, `padlen=3*max(len(a), len(b))`, `method='pad'`).
/// `padlen = None` uses the default.
pub fn filtfilt(
    tf: &TransferFunction,
    x: &[f64],
    padlen: Option<usize>,
) -> Result<Vec<f64>, SignalError> {
    let padlen = padlen.unwrap_or(3 * tf.a.len().max(tf.b.len()));
    check_len(x, padlen)?;
    let zi = lfilter_zi(&tf.b, &tf.a)?;
    let ext = if padlen > 0 {
        odd_ext(x, padlen)
    } else {
        x.to_vec()
    };
    let z0: Vec<f64> = zi.iter().map(|v| v * ext[0]).collect();
    let (mut y, _) = lfilter(&tf.b, &tf.a, &ext, Some(&z0))?;
    y.reverse();
    let z1: Vec<f64> = zi.iter().map(|v| v * y[0]).collect();
    let (mut y, _) = lfilter(&tf.b, &tf.a, &y, Some(&z1))?;
    y.reverse();
    Ok(y[padlen..y.len() - padlen].to_vec())
}

/// Steady-state initial conditions for a cascade of sections
/// (`scipy.signal.sosfilt_zi`), shape `n_sections × 2`.
pub fn sosfilt_zi(sos: &Sos) -> Result<Vec<[f64; 2]>, SignalError> {
    let mut scale = 1.0;
    let mut out = Vec::with_capacity(sos.sections.len());
    for s in &sos.sections {
        let zi = lfilter_zi(&s[..3], &s[3..])?;
        let mut z = [0.0; 2];
        for (i, v) in zi.iter().enumerate().take(2) {
            z[i] = scale * v;
        }
        out.push(z);
        scale *= (s[0] + s[1] + s[2]) / (s[3] + s[4] + s[5]);
    }
    Ok(out)
}

/// Cascade of second-order sections (`scipy.signal.sosfilt`).
pub fn sosfilt(sos: &Sos, x: &[f64], zi: Option<&[[f64; 2]]>) -> Vec<f64> {
    let mut y = x.to_vec();
    for (k, s) in sos.sections.iter().enumerate() {
        let (b0, b1, b2) = (s[0] / s[3], s[1] / s[3], s[2] / s[3]);
        let (a1, a2) = (s[4] / s[3], s[5] / s[3]);
        let mut z = zi.map(|z| z[k]).unwrap_or([0.0; 2]);
        for v in y.iter_mut() {
            let xn = *v;
            let yn = b0 * xn + z[0];
            z[0] = b1 * xn - a1 * yn + z[1];
            z[1] = b2 * xn - a2 * yn;
            *v = yn;
        }
    }
    y
}

/// Zero-phase filtering with second-order sections (`scipy.signal.sosfiltfilt`
/// defaults: odd padding, `padlen = 3·(2·n_sections + 1 − #sections with
/// b2 = a2 = 0)`).
pub fn sosfiltfilt(sos: &Sos, x: &[f64], padlen: Option<usize>) -> Result<Vec<f64>, SignalError> {
    let n_sec = sos.sections.len();
    let zb = sos.sections.iter().filter(|s| s[2] == 0.0).count();
    let za = sos.sections.iter().filter(|s| s[5] == 0.0).count();
    let ntaps = 2 * n_sec + 1 - zb.min(za);
    let padlen = padlen.unwrap_or(3 * ntaps);
    check_len(x, padlen)?;
    let zi = sosfilt_zi(sos)?;
    let ext = if padlen > 0 {
        odd_ext(x, padlen)
    } else {
        x.to_vec()
    };
    let scaled = |x0: f64| -> Vec<[f64; 2]> { zi.iter().map(|z| [z[0] * x0, z[1] * x0]).collect() };
    let mut y = sosfilt(sos, &ext, Some(&scaled(ext[0])));
    y.reverse();
    let z1 = scaled(y[0]);
    let mut y = sosfilt(sos, &y, Some(&z1));
    y.reverse();
    Ok(y[padlen..y.len() - padlen].to_vec())
}

/// Zero-phase filtering as R's `signal::filtfilt` (0.7-x, after Octave's
/// 1999 version) does it, which workloopR uses: zero initial state, the end
/// padded with `2 max(len(a), len(b))` zeros, filtered forward, reversed,
/// filtered again and cut back to `x`'s length. No padding at the start, so
/// the first samples carry the filter's start-up transient; matching the
/// reference package's cycle boundaries needs exactly this.
pub fn filtfilt_zero_padded(tf: &TransferFunction, x: &[f64]) -> Result<Vec<f64>, SignalError> {
    let pad = 2 * tf.a.len().max(tf.b.len());
    let mut ext = x.to_vec();
    ext.resize(x.len() + pad, 0.0);
    let (mut y, _) = lfilter(&tf.b, &tf.a, &ext, None)?;
    y.reverse();
    let (mut y, _) = lfilter(&tf.b, &tf.a, &y, None)?;
    y.reverse();
    y.truncate(x.len());
    Ok(y)
}

#[cfg(test)]
mod zero_padded_tests {
    use super::*;
    use crate::butterworth::{FilterKind, butter};

    /// Brute force: the same two passes written as explicit difference
    /// equations, y[n] = Σ b x[n−k] − Σ a y[n−k] with zero history.
    fn difference_equation(b: &[f64], a: &[f64], x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; x.len()];
        for n in 0..x.len() {
            let mut acc = 0.0;
            for (k, bk) in b.iter().enumerate() {
                if n >= k {
                    acc += bk * x[n - k];
                }
            }
            for (k, ak) in a.iter().enumerate().skip(1) {
                if n >= k {
                    acc -= ak * y[n - k];
                }
            }
            y[n] = acc / a[0];
        }
        y
    }

    #[test]
    fn equals_the_two_explicit_passes_with_zeros_appended() {
        // R's butter(2, 0.05): the cutoff as a fraction of Nyquist (fs = 2)
        let tf = butter(2, 0.05, 2.0, FilterKind::LowPass).unwrap();
        let x: Vec<f64> = (0..300).map(|i| (i as f64 * 0.07).sin() + 0.3).collect();
        let mut ext = x.clone();
        ext.extend([0.0; 6]);
        let mut y = difference_equation(&tf.b, &tf.a, &ext);
        y.reverse();
        let mut y = difference_equation(&tf.b, &tf.a, &y);
        y.reverse();
        let got = filtfilt_zero_padded(&tf, &x).unwrap();
        assert_eq!(got.len(), x.len());
        for (g, w) in got.iter().zip(&y) {
            assert!((g - w).abs() < 1e-12, "{g} vs {w}");
        }
        // scipy's odd extension differs at the start (the zero history's
        // transient) and agrees away from the edges
        let scipy = filtfilt(&tf, &x, None).unwrap();
        assert!((got[0] - scipy[0]).abs() > 1e-3, "{} {}", got[0], scipy[0]);
        assert!(
            (got[150] - scipy[150]).abs() < 1e-6,
            "{} {}",
            got[150],
            scipy[150]
        );
    }
}
