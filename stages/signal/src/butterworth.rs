//! Digital Butterworth filter design, following `scipy.signal.butter`
//! (analog prototype → frequency transform → bilinear transform with
//! pre-warping), in transfer-function (`b`, `a`) or second-order-section form.

use nalgebra::Complex;
use serde::{Deserialize, Serialize};

use crate::SignalError;

type C = Complex<f64>;

/// Low- or high-pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FilterKind {
    LowPass,
    HighPass,
}

/// A filter in transfer-function form, `H(z) = B(z)/A(z)` with coefficients
/// in increasing powers of `z⁻¹` and `a[0] = 1` (scipy's `b, a`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TransferFunction {
    pub b: Vec<f64>,
    pub a: Vec<f64>,
}

/// Second-order sections, each `[b0, b1, b2, a0, a1, a2]` with `a0 = 1`
/// (scipy's `sos` layout). Poles are paired as complex-conjugate pairs; the
/// overall response equals the transfer function's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sos {
    pub sections: Vec<[f64; 6]>,
}

/// Zeros, poles and gain of a digital filter.
#[derive(Debug, Clone)]
pub struct Zpk {
    pub z: Vec<C>,
    pub p: Vec<C>,
    pub k: f64,
}

fn check(order: usize, cutoff_hz: f64, fs: f64) -> Result<(), SignalError> {
    if order == 0 {
        return Err(SignalError::InvalidParameter(
            "filter order must be ≥ 1".into(),
        ));
    }
    if !(fs.is_finite() && fs > 0.0) {
        return Err(SignalError::InvalidParameter(format!(
            "sampling rate {fs} must be > 0"
        )));
    }
    if !(cutoff_hz.is_finite() && cutoff_hz > 0.0 && cutoff_hz < fs / 2.0) {
        return Err(SignalError::InvalidParameter(format!(
            "cutoff {cutoff_hz} Hz must lie in (0, fs/2 = {})",
            fs / 2.0
        )));
    }
    Ok(())
}

/// Digital Butterworth zeros/poles/gain exactly as scipy (`output='zpk'`).
pub fn butter_zpk(
    order: usize,
    cutoff_hz: f64,
    fs: f64,
    kind: FilterKind,
) -> Result<Zpk, SignalError> {
    check(order, cutoff_hz, fs)?;
    let n = order as i64;
    // scipy.signal.buttap: p = -exp(1j*pi*m/(2N)), m = -N+1, -N+3, ..., N-1
    let proto: Vec<C> = (0..order)
        .map(|i| {
            let m = (-n + 1 + 2 * i as i64) as f64;
            -C::from_polar(1.0, std::f64::consts::PI * m / (2.0 * n as f64))
        })
        .collect();
    // scipy normalises Wn = 2*cutoff/fs and uses fs = 2 internally.
    let wn = 2.0 * cutoff_hz / fs;
    let fs_int = 2.0;
    let warped = 2.0 * fs_int * (std::f64::consts::PI * wn / fs_int).tan();
    let (z_a, p_a, k_a): (Vec<C>, Vec<C>, f64) = match kind {
        FilterKind::LowPass => {
            // lp2lp_zpk: p*wo, k*wo^degree (no zeros)
            let p: Vec<C> = proto.iter().map(|p| p * warped).collect();
            (Vec::new(), p, warped.powi(order as i32))
        }
        FilterKind::HighPass => {
            // lp2hp_zpk: p_hp = wo/p, zeros at origin, k*real(prod(-z)/prod(-p)) with no z
            let p: Vec<C> = proto.iter().map(|p| C::new(warped, 0.0) / p).collect();
            let prod_neg_p = proto.iter().fold(C::new(1.0, 0.0), |acc, p| acc * (-p));
            let k = (C::new(1.0, 0.0) / prod_neg_p).re;
            (vec![C::new(0.0, 0.0); order], p, k)
        }
    };
    // bilinear_zpk
    let fs2 = C::new(2.0 * fs_int, 0.0);
    let mut z: Vec<C> = z_a.iter().map(|z| (fs2 + z) / (fs2 - z)).collect();
    let p: Vec<C> = p_a.iter().map(|p| (fs2 + p) / (fs2 - p)).collect();
    let degree = p_a.len() - z_a.len();
    z.extend(std::iter::repeat_n(C::new(-1.0, 0.0), degree));
    let num = z_a.iter().fold(C::new(1.0, 0.0), |acc, z| acc * (fs2 - z));
    let den = p_a.iter().fold(C::new(1.0, 0.0), |acc, p| acc * (fs2 - p));
    let k = k_a * (num / den).re;
    Ok(Zpk { z, p, k })
}

/// Polynomial with the given roots, highest power first (numpy `poly`).
fn poly(roots: &[C]) -> Vec<C> {
    let mut c = vec![C::new(1.0, 0.0)];
    for r in roots {
        let mut next = vec![C::new(0.0, 0.0); c.len() + 1];
        for (i, ci) in c.iter().enumerate() {
            next[i] += ci;
            next[i + 1] -= ci * r;
        }
        c = next;
    }
    c
}

/// Digital Butterworth filter in `b`, `a` form, as `scipy.signal.butter(order,
/// cutoff_hz, btype, fs=fs)`.
pub fn butter(
    order: usize,
    cutoff_hz: f64,
    fs: f64,
    kind: FilterKind,
) -> Result<TransferFunction, SignalError> {
    let zpk = butter_zpk(order, cutoff_hz, fs, kind)?;
    let b = poly(&zpk.z).iter().map(|c| c.re * zpk.k).collect();
    let a = poly(&zpk.p).iter().map(|c| c.re).collect();
    Ok(TransferFunction { b, a })
}

/// Digital Butterworth filter as second-order sections. Conjugate pole pairs
/// (and the real pole of odd orders, in a first-order section) are each given
/// two of the zeros at z = −1 (low-pass) or z = +1 (high-pass); the overall
/// gain is applied to the first section.
pub fn butter_sos(
    order: usize,
    cutoff_hz: f64,
    fs: f64,
    kind: FilterKind,
) -> Result<Sos, SignalError> {
    let zpk = butter_zpk(order, cutoff_hz, fs, kind)?;
    let zero = match kind {
        FilterKind::LowPass => -1.0,
        FilterKind::HighPass => 1.0,
    };
    // upper-half-plane poles, plus the real one if present
    let mut pairs: Vec<C> = zpk.p.iter().copied().filter(|p| p.im > 1e-14).collect();
    // order poles farthest from the unit circle first (scipy puts the poles
    // closest to the unit circle last); irrelevant to the overall response.
    pairs.sort_by(|a, b| {
        (1.0 - a.norm())
            .abs()
            .total_cmp(&(1.0 - b.norm()).abs())
            .reverse()
    });
    let real: Vec<C> = zpk
        .p
        .iter()
        .copied()
        .filter(|p| p.im.abs() <= 1e-14)
        .collect();
    let mut sections = Vec::new();
    for r in &real {
        // (1 - zero z^-1) / (1 - r z^-1)
        sections.push([1.0, -zero, 0.0, 1.0, -r.re, 0.0]);
    }
    for p in &pairs {
        sections.push([1.0, -2.0 * zero, 1.0, 1.0, -2.0 * p.re, p.norm_sqr()]);
    }
    if let Some(first) = sections.first_mut() {
        for v in first.iter_mut().take(3) {
            *v *= zpk.k;
        }
    }
    Ok(Sos { sections })
}

impl TransferFunction {
    /// Complex frequency response at `f_hz` for sampling rate `fs`.
    pub fn response(&self, f_hz: f64, fs: f64) -> C {
        let w = 2.0 * std::f64::consts::PI * f_hz / fs;
        let zinv = C::from_polar(1.0, -w);
        let eval = |c: &[f64]| {
            c.iter()
                .rev()
                .fold(C::new(0.0, 0.0), |acc, &ci| acc * zinv + ci)
        };
        eval(&self.b) / eval(&self.a)
    }

    /// |H(f)|.
    pub fn magnitude(&self, f_hz: f64, fs: f64) -> f64 {
        self.response(f_hz, fs).norm()
    }
}

impl Sos {
    /// Complex frequency response at `f_hz` for sampling rate `fs`.
    pub fn response(&self, f_hz: f64, fs: f64) -> C {
        let w = 2.0 * std::f64::consts::PI * f_hz / fs;
        let z1 = C::from_polar(1.0, -w);
        let z2 = z1 * z1;
        self.sections.iter().fold(C::new(1.0, 0.0), |acc, s| {
            acc * (z2 * s[2] + z1 * s[1] + s[0]) / (z2 * s[5] + z1 * s[4] + s[3])
        })
    }
}
