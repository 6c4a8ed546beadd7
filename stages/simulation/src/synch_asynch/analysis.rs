//! Steady-state metrics of §D.1.4: emergent frequency (FFT peak of the
//! analysis window), power (∮F dφ over whole cycles / elapsed time),
//! stroke-to-stroke amplitude variation (SD of peak-to-peak angles).

use super::model::{HybridModel, SimOptions};
use realfft::RealFftPlanner;
use realfft::num_complex::Complex;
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
    /// FFT input, output and scratch, reused by every summary of a thread.
    static FFT_BUFS: std::cell::RefCell<FftBufs> = std::cell::RefCell::new(FftBufs::default());
}

#[derive(Default)]
struct FftBufs {
    input: Vec<f64>,
    output: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
}

/// An empty buffer with room for `n` samples, recycled per thread.
pub(crate) fn take_buf(n: usize) -> Vec<f64> {
    let mut v = POOL.with(|p| p.borrow_mut().pop()).unwrap_or_default();
    v.clear();
    v.reserve(n);
    v
}

/// Return a buffer to this thread's pool.
pub(crate) fn give_buf(v: Vec<f64>) {
    if v.capacity() == 0 {
        return;
    }
    POOL.with(|p| {
        let mut p = p.borrow_mut();
        if p.len() < 64 {
            p.push(v);
        }
    });
}

/// The net muscle force of each sample of a window.
#[derive(Clone, Copy)]
pub(crate) enum ForceSamples<'a> {
    /// Stored sample by sample.
    Stored(&'a [f64]),
    /// `sync_amp · sine[i] + async_force[i]`, evaluated exactly as the
    /// simulation evaluated the force it applied.
    SyncPlusAsync { sync_amp: f64, sine: &'a [f64] },
}

/// Running statistics of a window, accumulated sample by sample in order:
/// Σφ (so the mean equals a sum over the stored samples), max/min φ, and
/// the max dSA force.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WindowStats {
    pub sum_phi: f64,
    pub max_phi: f64,
    pub min_phi: f64,
    pub max_async: f64,
}

impl Default for WindowStats {
    fn default() -> Self {
        Self {
            // the start value of `Iterator::sum` for floats
            sum_phi: -0.0,
            max_phi: f64::NEG_INFINITY,
            min_phi: f64::INFINITY,
            max_async: f64::NEG_INFINITY,
        }
    }
}

impl WindowStats {
    #[inline(always)]
    pub fn push(&mut self, phi: f64, async_force: f64) {
        self.sum_phi += phi;
        self.max_phi = self.max_phi.max(phi);
        self.min_phi = self.min_phi.min(phi);
        self.max_async = self.max_async.max(async_force);
    }
}

/// Samples of one analysis window, Δt apart.
#[derive(Clone, Copy)]
pub(crate) struct WindowView<'a> {
    pub dt: f64,
    pub phi: &'a [f64],
    pub phi_dot: &'a [f64],
    pub async_force: &'a [f64],
    pub force: ForceSamples<'a>,
    /// Statistics gathered while the samples were stored (else computed
    /// here).
    pub stats: Option<WindowStats>,
}

impl WindowView<'_> {
    #[inline]
    fn force(&self, i: usize) -> f64 {
        match self.force {
            ForceSamples::Stored(f) => f[i],
            ForceSamples::SyncPlusAsync { sync_amp, sine } => {
                sync_amp * sine[i] + self.async_force[i]
            }
        }
    }

    /// FFT of the mean-removed angle handed to `body` with the scale of the
    /// single-sided amplitude (2/N) and the bin width (buffers are recycled
    /// per thread).
    fn with_fft<R>(&self, mean: f64, body: impl FnOnce(&[Complex<f64>], f64, f64) -> R) -> R {
        let n = self.phi.len();
        let r2c = PLANNER.with(|p| p.borrow_mut().plan_fft_forward(n));
        FFT_BUFS.with(|b| {
            let b = &mut *b.borrow_mut();
            b.input.clear();
            b.input.extend(self.phi.iter().map(|v| v - mean));
            b.output.resize(r2c.complex_len(), Complex::new(0.0, 0.0));
            b.scratch
                .resize(r2c.get_scratch_len(), Complex::new(0.0, 0.0));
            r2c.process_with_scratch(&mut b.input, &mut b.output, &mut b.scratch)
                .expect("fft sizes");
            body(&b.output, 2.0 / n as f64, 1.0 / (n as f64 * self.dt))
        })
    }

    /// Single-sided FFT amplitude (rad) of the mean-removed angle and the
    /// bin width.
    fn with_fft_mag<R>(&self, mean: f64, body: impl FnOnce(&[f64], f64) -> R) -> R {
        self.with_fft(mean, |out, sc, df| {
            let mag: Vec<f64> = out.iter().map(|c| amplitude(c, sc)).collect();
            body(&mag, df)
        })
    }

    fn mean(&self) -> f64 {
        let sum = match self.stats {
            Some(st) => st.sum_phi,
            None => self.phi.iter().sum::<f64>(),
        };
        sum / self.phi.len() as f64
    }

    pub fn spectrum(&self, fmax: f64) -> Spectrum {
        self.with_fft_mag(self.mean(), |mag, df| {
            let kmax = ((fmax / df).floor() as usize + 1).min(mag.len());
            Spectrum {
                df_hz: df,
                amplitude: mag[..kmax].to_vec(),
            }
        })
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
        let phi = self.phi;
        let n = phi.len();
        if !ok || n < 8 {
            return s;
        }
        let mean = self.mean();
        // frequency: the first bin ≥ 1 of largest amplitude
        self.with_fft(mean, |out, sc, df| {
            let len = out.len();
            let mag = |i: usize| amplitude(&out[i], sc);
            let k = peak_bin(out, sc);
            s.frequency_hz = k as f64 * df;
            s.fft_peak_amplitude = mag(k);
            s.frequency_refined_hz = if k > 0 && k + 1 < len && mag(k - 1) > 0.0 && mag(k + 1) > 0.0
            {
                let (a, b, c) = (mag(k - 1).ln(), mag(k).ln(), mag(k + 1).ln());
                let den = a - 2.0 * b + c;
                let d = if den != 0.0 { 0.5 * (a - c) / den } else { 0.0 };
                (k as f64 + d.clamp(-0.5, 0.5)) * df
            } else {
                s.frequency_hz
            };
        });
        s.f_over_fs = s.frequency_refined_hz / f.freq_sync;
        // amplitude: positive peaks above the mean, trough = minimum between
        // consecutive peaks
        let (mx, mn) = match self.stats {
            Some(st) => (st.max_phi, st.min_phi),
            None => (max_of(phi), min_of(phi)),
        };
        s.range_pp_deg = (mx - mn).to_degrees();
        let peaks = find_peaks(phi, mean);
        let mut pp = Vec::new();
        for w in peaks.windows(2) {
            let lo = min_of(&phi[w[0]..w[1]]);
            pp.push(phi[w[0]] - lo);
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
            if phi[i - 1] < mean && phi[i] >= mean {
                ups.push(i);
            }
        }
        let inv_t = 1.0 / model.mech.transmission;
        if ups.len() >= 2 && s.range_pp_deg > 1e-6 {
            let cyc = opt.power_cycles.min(ups.len() - 1);
            let (a, b) = (ups[ups.len() - 1 - cyc], ups[ups.len() - 1]);
            let (af, pd) = (self.async_force, self.phi_dot);
            let mut w = 0.0;
            let mut wh = 0.0;
            let mut wa = 0.0;
            for i in a + 1..=b {
                let dphi = phi[i] - phi[i - 1];
                let (f1, f0) = (self.force(i), self.force(i - 1));
                w += 0.5 * (f1 + f0) * inv_t * dphi;
                let (s1, s0) = (f1 - af[i], f0 - af[i - 1]);
                wh += (0.5 * (s1 + s0) + af[i - 1]) * inv_t * dphi;
                let p = |j: usize| model.mech.gamma * pd[j].abs().powi(3);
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
        s.max_async_force_n = match self.stats {
            Some(st) => st.max_async,
            None => max_of(self.async_force),
        };
        s
    }
}

/// A retained analysis window, sample by sample (buffers are recycled per
/// thread). [`super::run::simulate_batch`] keeps a leaner window of its
/// own and summarises it with the same code.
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
    /// Time of the first sample (NaN while empty).
    pub fn start_time(&self) -> f64 {
        self.t0
    }
    pub fn len(&self) -> usize {
        self.phi.len()
    }
    pub fn is_empty(&self) -> bool {
        self.phi.is_empty()
    }

    fn view(&self) -> WindowView<'_> {
        WindowView {
            dt: self.dt,
            phi: &self.phi,
            phi_dot: &self.phi_dot,
            async_force: &self.async_force,
            force: ForceSamples::Stored(&self.force),
            stats: None,
        }
    }

    pub fn spectrum(&self, fmax: f64) -> Spectrum {
        self.view().spectrum(fmax)
    }

    pub fn summarize(&self, model: &HybridModel, opt: &SimOptions, ok: bool) -> SteadyState {
        self.view().summarize(model, opt, ok)
    }
}

impl Drop for Window {
    fn drop(&mut self) {
        for v in [
            std::mem::take(&mut self.phi),
            std::mem::take(&mut self.phi_dot),
            std::mem::take(&mut self.force),
            std::mem::take(&mut self.async_force),
        ] {
            give_buf(v);
        }
    }
}

/// Single-sided amplitude of one FFT bin.
#[inline]
fn amplitude(c: &Complex<f64>, sc: f64) -> f64 {
    c.norm_sqr().sqrt() * sc
}

/// The first bin k ≥ 1 whose amplitude (`amplitude(out[k], sc)`) is the
/// largest, found on |X|² (the amplitude is a non-decreasing function of
/// it); bins whose |X|² is smaller but whose rounded amplitude ties the
/// peak's are taken into account, so the bin is the one a scan of the
/// amplitudes picks.
fn peak_bin(out: &[Complex<f64>], sc: f64) -> usize {
    let mut kn = 1;
    let mut best = out[1].norm_sqr();
    for (i, c) in out.iter().enumerate().skip(2) {
        let p = c.norm_sqr();
        if p > best {
            best = p;
            kn = i;
        }
    }
    let top = amplitude(&out[kn], sc);
    // an amplitude can only round to `top` if |X|² is within a few ulps
    let floor = best * (1.0 - 1e-9);
    (1..=kn)
        .find(|&i| out[i].norm_sqr() >= floor && amplitude(&out[i], sc) == top)
        .unwrap_or(kn)
}

/// Largest value of a slice of finite values (−∞ if empty). The maximum is
/// exact whatever the order, so it is taken over interleaved partial maxima.
pub(crate) fn max_of(x: &[f64]) -> f64 {
    interleaved(x, f64::NEG_INFINITY, f64::max)
}

/// Smallest value of a slice of finite values (+∞ if empty), as [`max_of`].
pub(crate) fn min_of(x: &[f64]) -> f64 {
    interleaved(x, f64::INFINITY, f64::min)
}

/// `x` folded by an order-free `op` over four interleaved accumulators,
/// which lets the compiler keep four lanes in flight.
#[inline(always)]
fn interleaved(x: &[f64], init: f64, op: impl Fn(f64, f64) -> f64) -> f64 {
    let mut acc = [init; 4];
    let mut it = x.chunks_exact(4);
    for c in &mut it {
        for j in 0..4 {
            acc[j] = op(acc[j], c[j]);
        }
    }
    for &v in it.remainder() {
        acc[0] = op(acc[0], v);
    }
    op(op(acc[0], acc[1]), op(acc[2], acc[3]))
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
