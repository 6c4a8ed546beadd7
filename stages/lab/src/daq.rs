//! Shared sensor and DAQ models: sample timing with jitter, quadrature
//! encoders, ADC quantisation, and interpolation of the integrated state at
//! the (jittered) sample instants.
use crate::rng::Rng;

/// Sample instants of a DAQ at `rate_hz` for `duration_s`: nominal k/rate
/// plus Gaussian timing jitter (kept monotonic), and their log times in ns
/// (rounded to the DAQ timebase `tick_ns`).
pub fn sample_times(
    rate_hz: f64,
    duration_s: f64,
    jitter_s: f64,
    tick_ns: u64,
    rng: &mut Rng,
) -> (Vec<f64>, Vec<u64>) {
    let n = (duration_s * rate_hz).round() as usize;
    let dt = 1.0 / rate_hz;
    let mut t = Vec::with_capacity(n);
    let mut ns = Vec::with_capacity(n);
    let mut last = -1.0;
    for k in 0..n {
        let j = if k == 0 {
            0.0
        } else {
            (jitter_s * rng.normal()).clamp(-0.4 * dt, 0.4 * dt)
        };
        let mut tk = k as f64 * dt + j;
        if tk <= last {
            tk = last + 1e-9;
        }
        last = tk;
        t.push(tk);
        let tick = tick_ns.max(1);
        ns.push(((tk * 1e9 / tick as f64).round() as u64) * tick);
    }
    (t, ns)
}

/// A quadrature encoder: counts from zero at power-up, with read-head noise
/// (in counts) before the edge decision.
#[derive(Debug, Clone)]
pub struct Encoder {
    pub cpr: u32,
    pub noise_counts: f64,
    /// Fractional position within a count at power-up, in counts [0, 1).
    pub phase: f64,
}

impl Encoder {
    pub fn new(cpr: u32, noise_counts: f64, rng: &mut Rng) -> Self {
        Encoder {
            cpr,
            noise_counts,
            phase: rng.uniform(),
        }
    }

    /// Count for a true angle (rad, relative to the power-up angle).
    pub fn count(&self, angle: f64, rng: &mut Rng) -> i32 {
        let c = angle * self.cpr as f64 / std::f64::consts::TAU
            + self.phase
            + self.noise_counts * rng.normal();
        (c.floor() - self.phase.floor()) as i32
    }
}

/// An ADC channel: Gaussian noise, then quantisation to `bits` over ±range.
#[derive(Debug, Clone)]
pub struct Adc {
    pub range: f64,
    pub bits: u32,
    pub noise: f64,
}

impl Adc {
    pub fn read(&self, x: f64, rng: &mut Rng) -> f32 {
        let lsb = 2.0 * self.range / (1u64 << self.bits) as f64;
        let v = (x + self.noise * rng.normal()).clamp(-self.range, self.range - lsb);
        ((v / lsb).round() * lsb) as f32
    }
}

/// Cubic Hermite interpolation of a position between two integrator steps.
#[inline]
pub fn hermite(x0: f64, v0: f64, x1: f64, v1: f64, h: f64, s: f64) -> f64 {
    let s2 = s * s;
    let s3 = s2 * s;
    (2.0 * s3 - 3.0 * s2 + 1.0) * x0
        + (s3 - 2.0 * s2 + s) * h * v0
        + (-2.0 * s3 + 3.0 * s2) * x1
        + (s3 - s2) * h * v1
}

/// A right-hand side dx/dt = f(t, x) for [`rk4_with`]. A twin implements it
/// with `#[inline(always)]` so that the four stages are inlined into the
/// step (a closure is too large for the inliner, and the out-of-line call
/// writes the derivative element by element just before the step reads it
/// back in pairs, which stalls store-to-load forwarding).
pub trait Rhs<const N: usize> {
    fn eval(&mut self, t: f64, x: &[f64; N], dx: &mut [f64; N]);
}

/// Adapter: a closure as a [`Rhs`].
struct FnRhs<'a, F>(&'a mut F);

impl<const N: usize, F: FnMut(f64, &[f64; N], &mut [f64; N])> Rhs<N> for FnRhs<'_, F> {
    #[inline(always)]
    fn eval(&mut self, t: f64, x: &[f64; N], dx: &mut [f64; N]) {
        (self.0)(t, x, dx)
    }
}

/// Classic fourth-order Runge–Kutta step for a fixed-size state.
#[inline]
pub fn rk4<const N: usize>(
    x: &[f64; N],
    t: f64,
    h: f64,
    f: &mut impl FnMut(f64, &[f64; N], &mut [f64; N]),
) -> [f64; N] {
    rk4_with(x, t, h, &mut FnRhs(f))
}

/// [`rk4`] for a [`Rhs`]: the same operations in the same order.
#[inline(always)]
pub fn rk4_with<const N: usize>(x: &[f64; N], t: f64, h: f64, f: &mut impl Rhs<N>) -> [f64; N] {
    let mut k1 = [0.0; N];
    let mut k2 = [0.0; N];
    let mut k3 = [0.0; N];
    let mut k4 = [0.0; N];
    let mut tmp = [0.0; N];
    f.eval(t, x, &mut k1);
    for i in 0..N {
        tmp[i] = x[i] + 0.5 * h * k1[i];
    }
    f.eval(t + 0.5 * h, &tmp, &mut k2);
    for i in 0..N {
        tmp[i] = x[i] + 0.5 * h * k2[i];
    }
    f.eval(t + 0.5 * h, &tmp, &mut k3);
    for i in 0..N {
        tmp[i] = x[i] + h * k3[i];
    }
    f.eval(t + h, &tmp, &mut k4);
    let mut out = [0.0; N];
    for i in 0..N {
        out[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    out
}
