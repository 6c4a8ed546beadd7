//! Steady-state metrics of §D.1.4: emergent frequency (FFT peak of the
//! analysis window), power (∮F dφ over whole cycles / elapsed time),
//! stroke-to-stroke amplitude variation (SD of peak-to-peak angles).

use super::model::{HybridModel, SimOptions};
use realfft::RealFftPlanner;
use serde::Serialize;

thread_local! {
    static PLANNER: std::cell::RefCell<RealFftPlanner<f64>> = std::cell::RefCell::new(RealFftPlanner::new());
}

/// Summary of one run.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct SteadyState {
    pub k_r: f64,
    pub t0_over_tn: f64,
    pub r3: f64,
    pub t0: f64,
    /// FFT-peak frequency of the window (Hz), bin resolution 1/window.
    pub frequency_hz: f64,
    /// Same, refined by parabolic interpolation of the log magnitude.
    pub frequency_refined_hz: f64,
    /// frequency_refined_hz / f_s. (A 2.5 s window has 0.4 Hz bins and
    /// 25 Hz falls between two of them, so the bin frequency alone would
    /// read an entrained 25 Hz wingbeat as 24.8 or 25.2 Hz.)
    pub f_over_fs: f64,
    /// Mean peak-to-peak wing amplitude (deg).
    pub amplitude_pp_deg: f64,
    /// Sample standard deviation of peak-to-peak amplitudes (deg) (Fig D.8b).
    pub amplitude_sd_deg: f64,
    /// max − min of φ over the window (deg).
    pub range_pp_deg: f64,
    pub n_strokes: usize,
    /// Cycle-averaged muscle power ∮(F_m/T) dφ / elapsed (W).
    pub power_w: f64,
    /// Same cycles, the work the simulated force actually did: the held
    /// (zero-order-hold) dSA force times each step's Δφ plus the trapezoid
    /// of the continuous synchronous part (W). Differs from `power_w` by the
    /// trapezoid-vs-hold error of the dSA part (a few % at high frequency).
    pub power_held_w: f64,
    /// Aerodynamic dissipation over the same cycles, ∫Γ|φ̇|³dt / elapsed (W).
    pub aero_power_w: f64,
    /// Cycles actually used for the power (≤ requested).
    pub power_cycles: usize,
    /// Max of the net asynchronous force over the window (N) (Eq D.12).
    pub max_async_force_n: f64,
    /// Amplitude of the FFT peak (rad, single-sided: 2|X_k|/N).
    pub fft_peak_amplitude: f64,
    pub ok: bool,
}

/// FFT magnitude of the window, single-sided amplitude (rad), 0..fmax.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Spectrum {
    pub df_hz: f64,
    pub amplitude: Vec<f64>,
}

thread_local! {
    static POOL: std::cell::RefCell<Vec<Vec<f64>>> = const { std::cell::RefCell::new(Vec::new()) };
}

fn take_buf(n: usize) -> Vec<f64> {
    let mut v = POOL.with(|p| p.borrow_mut().pop()).unwrap_or_default();
    v.clear();
    v.reserve(n);
    v
}

/// The retained analysis window (buffers are recycled per thread).
#[derive(Debug, Default)]
pub struct Window {
    dt: f64,
    t0: f64,
    phi: Vec<f64>,
    phi_dot: Vec<f64>,
    force: Vec<f64>,
    async_force: Vec<f64>,
}

impl Window {
    pub fn with_capacity(n: usize, dt: f64) -> Self {
        Self {
            dt,
            t0: f64::NAN,
            phi: take_buf(n),
            phi_dot: take_buf(n),
            force: take_buf(n),
            async_force: take_buf(n),
        }
    }
    /// Append a sample; samples are Δt apart, the first at `t`.
    pub fn push(&mut self, t: f64, phi: f64, phi_dot: f64, force: f64, async_force: f64) {
        if self.phi.is_empty() {
            self.t0 = t;
        }
        self.phi.push(phi);
        self.phi_dot.push(phi_dot);
        self.force.push(force);
        self.async_force.push(async_force);
    }

    fn fft_mag(&self) -> (Vec<f64>, f64) {
        let n = self.phi.len();
        let mean = self.phi.iter().sum::<f64>() / n as f64;
        let r2c = PLANNER.with(|p| p.borrow_mut().plan_fft_forward(n));
        let mut input: Vec<f64> = self.phi.iter().map(|v| v - mean).collect();
        let mut out = r2c.make_output_vec();
        r2c.process(&mut input, &mut out).expect("fft sizes");
        let sc = 2.0 / n as f64;
        let mag: Vec<f64> = out.iter().map(|c| c.norm_sqr().sqrt() * sc).collect();
        (mag, 1.0 / (n as f64 * self.dt))
    }

    pub fn spectrum(&self, fmax: f64) -> Spectrum {
        let (mag, df) = self.fft_mag();
        let kmax = ((fmax / df).floor() as usize + 1).min(mag.len());
        Spectrum {
            df_hz: df,
            amplitude: mag[..kmax].to_vec(),
        }
    }

    pub fn summarize(&self, model: &HybridModel, opt: &SimOptions, ok: bool) -> SteadyState {
        let f = &model.forcing;
        let mut s = SteadyState {
            k_r: f.k_r,
            t0_over_tn: model.t0_over_tn(),
            r3: f.kernel.r3,
            t0: f.kernel.t0(),
            frequency_hz: f64::NAN,
            frequency_refined_hz: f64::NAN,
            f_over_fs: f64::NAN,
            amplitude_pp_deg: f64::NAN,
            amplitude_sd_deg: f64::NAN,
            range_pp_deg: f64::NAN,
            n_strokes: 0,
            power_w: f64::NAN,
            power_held_w: f64::NAN,
            aero_power_w: f64::NAN,
            power_cycles: 0,
            max_async_force_n: f64::NAN,
            fft_peak_amplitude: f64::NAN,
            ok,
        };
        let n = self.phi.len();
        if !ok || n < 8 {
            return s;
        }
        // frequency
        let (mag, df) = self.fft_mag();
        let mut k = 1;
        for i in 1..mag.len() {
            if mag[i] > mag[k] {
                k = i;
            }
        }
        s.frequency_hz = k as f64 * df;
        s.fft_peak_amplitude = mag[k];
        s.frequency_refined_hz =
            if k > 0 && k + 1 < mag.len() && mag[k - 1] > 0.0 && mag[k + 1] > 0.0 {
                let (a, b, c) = (mag[k - 1].ln(), mag[k].ln(), mag[k + 1].ln());
                let den = a - 2.0 * b + c;
                let d = if den != 0.0 { 0.5 * (a - c) / den } else { 0.0 };
                (k as f64 + d.clamp(-0.5, 0.5)) * df
            } else {
                s.frequency_hz
            };
        s.f_over_fs = s.frequency_refined_hz / f.freq_sync;
        // amplitude: positive peaks above the mean, trough = minimum between
        // consecutive peaks
        let mean = self.phi.iter().sum::<f64>() / n as f64;
        let (mx, mn) = self
            .phi
            .iter()
            .fold((f64::NEG_INFINITY, f64::INFINITY), |(a, b), &v| {
                (a.max(v), b.min(v))
            });
        s.range_pp_deg = (mx - mn).to_degrees();
        let peaks = find_peaks(&self.phi, mean);
        let mut pp = Vec::new();
        for w in peaks.windows(2) {
            let lo = self.phi[w[0]..w[1]]
                .iter()
                .cloned()
                .fold(f64::INFINITY, f64::min);
            pp.push(self.phi[w[0]] - lo);
        }
        s.n_strokes = pp.len();
        if !pp.is_empty() {
            let m = pp.iter().sum::<f64>() / pp.len() as f64;
            s.amplitude_pp_deg = m.to_degrees();
            s.amplitude_sd_deg = if pp.len() > 1 {
                (pp.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (pp.len() - 1) as f64)
                    .sqrt()
                    .to_degrees()
            } else {
                0.0
            };
        } else {
            s.amplitude_pp_deg = 0.0;
            s.amplitude_sd_deg = 0.0;
        }
        // power over the last `power_cycles` whole cycles (upward mean
        // crossings), ∮ (F/T) dφ by the trapezoid rule on φ
        let mut ups = Vec::new();
        for i in 1..n {
            if self.phi[i - 1] < mean && self.phi[i] >= mean {
                ups.push(i);
            }
        }
        let inv_t = 1.0 / model.mech.transmission;
        if ups.len() >= 2 && s.range_pp_deg > 1e-6 {
            let cyc = opt.power_cycles.min(ups.len() - 1);
            let (a, b) = (ups[ups.len() - 1 - cyc], ups[ups.len() - 1]);
            let mut w = 0.0;
            let mut wh = 0.0;
            let mut wa = 0.0;
            for i in a + 1..=b {
                let dphi = self.phi[i] - self.phi[i - 1];
                w += 0.5 * (self.force[i] + self.force[i - 1]) * inv_t * dphi;
                let sync = |j: usize| self.force[j] - self.async_force[j];
                wh += (0.5 * (sync(i) + sync(i - 1)) + self.async_force[i - 1]) * inv_t * dphi;
                let p = |j: usize| model.mech.gamma * self.phi_dot[j].abs().powi(3);
                wa += 0.5 * (p(i) + p(i - 1)) * self.dt;
            }
            let el = (b - a) as f64 * self.dt;
            s.power_w = w / el;
            s.power_held_w = wh / el;
            s.aero_power_w = wa / el;
            s.power_cycles = cyc;
        } else {
            s.power_w = 0.0;
            s.power_held_w = 0.0;
            s.aero_power_w = 0.0;
        }
        s.max_async_force_n = self
            .async_force
            .iter()
            .cloned()
            .fold(f64::NEG_INFINITY, f64::max);
        s
    }
}

impl Drop for Window {
    fn drop(&mut self) {
        POOL.with(|p| {
            let mut p = p.borrow_mut();
            for v in [
                std::mem::take(&mut self.phi),
                std::mem::take(&mut self.phi_dot),
                std::mem::take(&mut self.force),
                std::mem::take(&mut self.async_force),
            ] {
                if v.capacity() > 0 && p.len() < 64 {
                    p.push(v);
                }
            }
        });
    }
}

/// Indices of strict local maxima above `level` (plateaus: first sample).
pub fn find_peaks(x: &[f64], level: f64) -> Vec<usize> {
    let mut out = Vec::new();
    let n = x.len();
    let mut i = 1;
    while i + 1 < n {
        if x[i] > x[i - 1] {
            let mut j = i;
            while j + 1 < n && x[j + 1] == x[i] {
                j += 1;
            }
            if j + 1 < n && x[j + 1] < x[i] && x[i] > level {
                out.push(i);
            }
            i = j + 1;
        } else {
            i += 1;
        }
    }
    out
}
