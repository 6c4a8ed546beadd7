//! The Ch4 combined forcing as both robots' controllers run it (App D.1.4):
//! K_r·(synchronous drive) − (1 − K_r)·A·(FIR of the velocity with the dSA
//! kernel e^(−r4 t) − e^(−r3 t), unit area), K_r piecewise linear in time.
use std::collections::VecDeque;

/// K_r at time `t` of a schedule of (time, K_r) points: linear between
/// them, held before the first and after the last (0 for an empty one).
pub(crate) fn kr_at(s: &[(f64, f64)], t: f64) -> f64 {
    if s.is_empty() {
        return 0.0;
    }
    let i = s.partition_point(|k| k.0 <= t);
    if i == 0 {
        return s[0].1;
    }
    if i >= s.len() {
        return s[s.len() - 1].1;
    }
    let (t0, a) = s[i - 1];
    let (t1, b) = s[i];
    a + (b - a) * (t - t0) / (t1 - t0).max(1e-12)
}

/// The dSA kernel (unit area at step `dt`) with time to peak `t0` and rate
/// ratio r4/r3, cut after it falls below 1 % of its peak.
pub fn kernel(t0: f64, r4_ratio: f64, dt: f64) -> Vec<f64> {
    let r3 = (1.0 / r4_ratio).ln() / ((1.0 - r4_ratio) * t0);
    let r4 = r4_ratio * r3;
    let mut k = Vec::new();
    let mut peak = 0.0f64;
    for j in 0..200_000 {
        let t = j as f64 * dt;
        let v = (-r4 * t).exp() - (-r3 * t).exp();
        peak = peak.max(v);
        k.push(v);
        if t > t0 && v < 0.01 * peak {
            break;
        }
    }
    let area: f64 = k.iter().sum::<f64>() * dt;
    k.iter().map(|v| v / area).collect()
}

/// The kernel's FIR over a controller's velocity history (newest first).
pub(crate) struct KernelFir {
    kern: Vec<f64>,
    hist: VecDeque<f64>,
    dt: f64,
}

impl KernelFir {
    /// The filter of the controller ticking every `dt` s, its history at rest.
    pub(crate) fn new(t0: f64, r4_ratio: f64, dt: f64) -> Self {
        let kern = kernel(t0, r4_ratio, dt);
        let hist = VecDeque::from(vec![0.0; kern.len()]);
        KernelFir { kern, hist, dt }
    }

    /// Takes the newest velocity; the filtered velocity.
    pub(crate) fn push(&mut self, vel: f64) -> f64 {
        self.hist.pop_back();
        self.hist.push_front(vel);
        self.kern
            .iter()
            .zip(self.hist.iter())
            .map(|(a, b)| a * b)
            .sum::<f64>()
            * self.dt
    }
}
