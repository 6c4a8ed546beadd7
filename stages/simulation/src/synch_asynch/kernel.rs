//! The one-parameter dSA kernel of App D.1.3 (Eq D.2–D.5) and its discrete
//! implementations: the FIR filter of §D.1.3 and an exact recursive
//! (state-space) equivalent.

use serde::Serialize;

/// κ = r4/r3 measured for *M. sexta* (§D.1.3).
pub const KAPPA_MSEXTA: f64 = 0.62;

/// Continuous kernel g(t) = (1/g0)(−e^{−r3 t} + e^{−r4 t}), r4 = κ r3 (Eq D.2).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Kernel {
    pub r3: f64,
    pub kappa: f64,
}

impl Kernel {
    pub fn new(r3: f64, kappa: f64) -> Self {
        Self { r3, kappa }
    }
    /// Kernel with the given time to peak t0 (inverse of Eq D.4).
    pub fn from_t0(t0: f64, kappa: f64) -> Self {
        Self {
            r3: r3_from_t0(t0, kappa),
            kappa,
        }
    }
    pub fn r4(&self) -> f64 {
        self.kappa * self.r3
    }
    /// Eq D.3/D.4: t0 = ln(r3/r4)/(r3 − r4) = ln κ/(r3(κ − 1)).
    pub fn t0(&self) -> f64 {
        self.kappa.ln() / (self.r3 * (self.kappa - 1.0))
    }
    /// Un-normalised shape −e^{−r3 t} + e^{−r4 t}.
    pub fn shape(&self, t: f64) -> f64 {
        (-self.r4() * t).exp() - (-self.r3 * t).exp()
    }
    /// Exact area of the shape, (1−κ)/(κ r3) (s).
    pub fn area(&self) -> f64 {
        (1.0 - self.kappa) / (self.kappa * self.r3)
    }
    /// Unit-area kernel g(t) (Eq D.2 with the exact g0).
    pub fn g(&self, t: f64) -> f64 {
        self.shape(t) / self.area()
    }
}

/// c in t0 = c/r3 (Eq D.5: 1.258 for κ = 0.62).
pub fn t0_coefficient(kappa: f64) -> f64 {
    kappa.ln() / (kappa - 1.0)
}

/// r3 from t0 (Eq D.5 generalised): r3 = ln(1/κ)/((1−κ) t0).
pub fn r3_from_t0(t0: f64, kappa: f64) -> f64 {
    t0_coefficient(kappa) / t0
}

/// How the sampled kernel is normalised and applied.
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
pub enum FirConvention {
    /// §D.1.3 as written: g sampled at t = iΔt over the run, g0 = trapezoid
    /// area with step Δt (before truncation), then truncated where g falls
    /// below 1 % of its peak; the convolution is a Riemann sum
    /// y = Σ Δt g_i u_{n−i} (unit DC gain up to the truncated tail).
    Text,
    /// Public MATLAB/Simulink code (reference-notes.md): cut one sample after
    /// the kernel first falls below 1 % of its peak, resample on
    /// linspace(0, t_end, t_end·fs), normalise to unit trapezoid area with that
    /// grid's step t_end/(N−1), and use the taps without a Δt factor (DC gain
    /// ≈ fs, absorbed into the gain constant).
    Reference,
}

/// Sampled, truncated, normalised FIR taps: tap i = `amp·(q4^i − q3^i)`.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FirKernel {
    pub taps: Vec<f64>,
    /// Amplitude `amp` and the per-tap decay factors of the two exponentials
    /// (the taps are exactly `amp·(q4^i − q3^i)`).
    pub amp: f64,
    pub q3: f64,
    pub q4: f64,
    /// Sampling step of the taps (s); equals Δt for [`FirConvention::Text`].
    pub tap_step: f64,
    pub convention: FirConvention,
}

impl FirKernel {
    /// Build the FIR of §D.1.3 for a filter running at step `dt` over a run of
    /// `duration` seconds.
    pub fn build(k: &Kernel, dt: f64, duration: f64, conv: FirConvention) -> Self {
        let n_run = ((duration / dt).round() as usize).max(2);
        let (r3, r4) = (k.r3, k.r4());
        let peak = k.shape(k.t0());
        // first sample index after the peak where the kernel is below 1 % of peak
        let i_peak = (k.t0() / dt).ceil() as usize;
        let mut i_cut = n_run;
        for i in i_peak..n_run {
            if k.shape(i as f64 * dt) < 0.01 * peak {
                i_cut = i;
                break;
            }
        }
        match conv {
            FirConvention::Text => {
                // area over the whole run (trapezoid, step dt), before
                // truncation; closed form of the trapezoid sum of
                // f_i = q4^i − q3^i, i = 0..n_run−1
                let q3 = (-r3 * dt).exp();
                let q4 = (-r4 * dt).exp();
                let geo = |q: f64| (1.0 - q.powi(n_run as i32)) / (1.0 - q);
                let last = q4.powi(n_run as i32 - 1) - q3.powi(n_run as i32 - 1);
                let area = (geo(q4) - geo(q3) - 0.5 * last) * dt;
                // keep samples while g ≥ 1 % of peak: indices 0..i_cut
                let amp = dt / area;
                let taps = geometric_taps(amp, q3, q4, i_cut);
                Self {
                    taps,
                    amp,
                    q3,
                    q4,
                    tap_step: dt,
                    convention: conv,
                }
            }
            FirConvention::Reference => {
                // one sample after falling below 1 %: t_end = i_cut·dt
                let t_end = (i_cut as f64) * dt;
                let n = ((t_end / dt).round() as usize).max(2);
                let h = t_end / (n - 1) as f64;
                let q3 = (-r3 * h).exp();
                let q4 = (-r4 * h).exp();
                let raw: Vec<f64> = (0..n)
                    .map(|i| q4.powi(i as i32) - q3.powi(i as i32))
                    .collect();
                let mut area = 0.0;
                for i in 1..n {
                    area += 0.5 * (raw[i - 1] + raw[i]) * h;
                }
                let amp = 1.0 / area;
                Self {
                    taps: raw.iter().map(|v| v * amp).collect(),
                    amp,
                    q3,
                    q4,
                    tap_step: h,
                    convention: conv,
                }
            }
        }
    }

    pub fn len(&self) -> usize {
        self.taps.len()
    }
    pub fn is_empty(&self) -> bool {
        self.taps.is_empty()
    }
    /// Sum of the taps (DC gain of the filter per unit input).
    pub fn dc_gain(&self) -> f64 {
        self.taps.iter().sum()
    }
    /// DC gain of the same taps continued without truncation.
    pub fn untruncated_dc_gain(&self) -> f64 {
        self.amp * (1.0 / (1.0 - self.q4) - 1.0 / (1.0 - self.q3))
    }
}

fn geometric_taps(amp: f64, q3: f64, q4: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| amp * (q4.powi(i as i32) - q3.powi(i as i32)))
        .collect()
}

/// A causal discrete filter y_n = Σ_i w_i u_{n−i} fed one sample per step.
pub trait DsaFilter: Send {
    /// Push input u_n and return y_n.
    fn push(&mut self, u: f64) -> f64;
    fn reset(&mut self);
}

/// Either filter form, dispatched without a virtual call.
#[derive(Debug, Clone)]
pub enum AnyFilter {
    Direct(DirectFir),
    Recursive(RecursiveFir),
}

impl DsaFilter for AnyFilter {
    #[inline]
    fn push(&mut self, u: f64) -> f64 {
        match self {
            AnyFilter::Direct(f) => f.push(u),
            AnyFilter::Recursive(f) => f.push(u),
        }
    }
    fn reset(&mut self) {
        match self {
            AnyFilter::Direct(f) => f.reset(),
            AnyFilter::Recursive(f) => f.reset(),
        }
    }
}

/// Direct-form FIR (ring buffer, O(taps) per sample).
#[derive(Debug, Clone)]
pub struct DirectFir {
    taps: Vec<f64>,
    buf: Vec<f64>,
    pos: usize,
}

impl DirectFir {
    pub fn new(k: &FirKernel) -> Self {
        let n = k.taps.len().max(1);
        Self {
            taps: k.taps.clone(),
            buf: vec![0.0; n],
            pos: 0,
        }
    }
}

impl DsaFilter for DirectFir {
    fn push(&mut self, u: f64) -> f64 {
        let n = self.buf.len();
        self.pos = if self.pos == 0 { n - 1 } else { self.pos - 1 };
        self.buf[self.pos] = u;
        // y = Σ_i taps[i] · buf[(pos + i) mod n]
        let (a, b) = self.buf.split_at(self.pos);
        let mut y = 0.0;
        let m = b.len().min(self.taps.len());
        for i in 0..m {
            y += self.taps[i] * b[i];
        }
        for i in 0..a.len().min(self.taps.len().saturating_sub(m)) {
            y += self.taps[m + i] * a[i];
        }
        y
    }
    fn reset(&mut self) {
        self.buf.iter_mut().for_each(|v| *v = 0.0);
        self.pos = 0;
    }
}

/// Exact recursive equivalent of the truncated FIR: two one-pole recursions
/// s_n = q s_{n−1} + u_n − q^M u_{n−M}, y = amp (s4 − s3). O(1) per sample;
/// equals [`DirectFir`] up to rounding. With `truncate = false` the
/// `q^M u_{n−M}` terms are dropped: the untruncated sampled kernel (the
/// discrete state-space form of Eq D.2), which differs from the FIR only by
/// the < 1 %-of-peak tail.
#[derive(Debug, Clone)]
pub struct RecursiveFir {
    amp: f64,
    q3: f64,
    q4: f64,
    q3m: f64,
    q4m: f64,
    s3: f64,
    s4: f64,
    delay: Vec<f64>,
    pos: usize,
    truncate: bool,
}

impl RecursiveFir {
    pub fn new(k: &FirKernel, truncate: bool) -> Self {
        let m = k.taps.len();
        Self {
            amp: k.amp,
            q3: k.q3,
            q4: k.q4,
            q3m: k.q3.powi(m as i32),
            q4m: k.q4.powi(m as i32),
            s3: 0.0,
            s4: 0.0,
            delay: if truncate {
                vec![0.0; m.max(1)]
            } else {
                Vec::new()
            },
            pos: 0,
            truncate,
        }
    }
}

impl DsaFilter for RecursiveFir {
    #[inline]
    fn push(&mut self, u: f64) -> f64 {
        if self.truncate {
            let old = self.delay[self.pos];
            self.delay[self.pos] = u;
            self.pos += 1;
            if self.pos == self.delay.len() {
                self.pos = 0;
            }
            self.s3 = self.q3 * self.s3 + u - self.q3m * old;
            self.s4 = self.q4 * self.s4 + u - self.q4m * old;
        } else {
            self.s3 = self.q3 * self.s3 + u;
            self.s4 = self.q4 * self.s4 + u;
        }
        self.amp * (self.s4 - self.s3)
    }
    fn reset(&mut self) {
        self.s3 = 0.0;
        self.s4 = 0.0;
        self.delay.iter_mut().for_each(|v| *v = 0.0);
        self.pos = 0;
    }
}
