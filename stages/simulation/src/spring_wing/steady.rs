//! The steady state of a driven spring-wing: a run over whole drive cycles,
//! the last ones observed on a uniform grid, and from them the sine fit at
//! the drive frequency (Eq 1.13–1.14), the works per cycle and dynamic
//! efficiency (Eq 1.21–1.23) and an energy balance; also the sampled
//! trajectory of a run.

use super::{DrivenWing, reduced_stiffness, weis_fogh_number};
use crate::ode::{Dopri5Options, OdeError, Stats, Tolerances, dopri5_dense, dopri5_uniform};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// How long to run and which cycles to analyse.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SteadyOptions {
    /// Whole drive cycles simulated from the initial state.
    pub total_cycles: usize,
    /// Last whole cycles analysed (≤ total_cycles).
    pub measure_cycles: usize,
    /// Uniform samples per cycle used for the fits and work integrals.
    pub samples_per_cycle: usize,
    pub ode: Dopri5Options,
}

impl SteadyOptions {
    /// Thesis-like protocol for a drive of `frequency` Hz: a run of `duration`
    /// seconds (30 s in §1.3.1) truncated to whole cycles, analysing the whole
    /// cycles of the last `window` seconds (at least one), ode45 tolerances of
    /// §1.3.2. [inference: the analysed portion is not stated in the text.]
    pub fn for_duration(frequency: f64, duration: f64, window: f64) -> Self {
        let total = ((duration * frequency).floor() as usize).max(2);
        let measure = ((window * frequency).floor() as usize).clamp(1, total - 1);
        Self {
            total_cycles: total,
            measure_cycles: measure,
            samples_per_cycle: 128,
            ode: Dopri5Options::new(Tolerances::THESIS),
        }
    }
    /// Default for the non-dimensional models: up to 60 cycles, last 4 analysed,
    /// tolerances 1e-7 (the text states none for these runs).
    pub fn nondim() -> Self {
        Self {
            total_cycles: 60,
            measure_cycles: 4,
            samples_per_cycle: 128,
            ode: Dopri5Options::new(Tolerances::new(1e-7, 1e-7)),
        }
    }
}

/// Steady-state summary of one run (model units; per cycle for works).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SteadyState {
    /// Drive frequency in cycles per model time unit (Hz for dimensional models).
    pub frequency: f64,
    /// First-harmonic (sine-fit) wing amplitude θ_o (Eq 1.14).
    pub amplitude: f64,
    /// Phase ψ of θ = θ_o sin(ωt + ψ) relative to the drive sin ωt (rad, (−π, π]).
    pub phase: f64,
    /// Mean wing angle over the analysed cycles.
    pub mean: f64,
    /// Half the peak-to-peak wing excursion.
    pub half_range: f64,
    /// RMS of (θ − sine fit) / θ_o: non-sinusoidality.
    pub fit_error: f64,
    /// Drive amplitude (φ0, T0 or â).
    pub drive_amplitude: f64,
    /// amplitude / drive_amplitude: the kinematic gain G_K (Eq 1.15) for the
    /// series models.
    pub gain: f64,
    /// Weis-Fogh number of the motion, I/(Γ θ_o) (Eq 1.6).
    pub weis_fogh: f64,
    /// Reduced stiffness k/(I ω²) (Eq 1.9).
    pub reduced_stiffness: f64,
    /// Net actuator work per cycle.
    pub work_input: f64,
    /// Rectified (positive-only) actuator work per cycle (Eq 1.23).
    pub work_input_positive: f64,
    /// Aerodynamic work per cycle (Eq 1.22).
    pub work_aero: f64,
    /// Structural-damping work per cycle.
    pub work_damping: f64,
    /// Change of stored energy per cycle over the analysed window.
    pub energy_drift: f64,
    /// (W_in − W_aero − W_damp − ΔE) / W_in: energy-balance residual.
    pub energy_residual: f64,
    /// Dynamic efficiency η = W_aero / W_tot (Eq 1.21), W_tot rectified.
    pub efficiency: f64,
    /// Eq 1.23 taken literally, W_tot = ∮ R(T_motor) dθ = ∮ R(T_motor θ') dt
    /// (the actuator torque against the *wing* angle; equal to `efficiency`
    /// for the parallel wing).
    pub efficiency_wing_angle: f64,
    /// Mean actuator power (W_in × frequency).
    pub mean_power: f64,
    /// Cycles analysed.
    pub cycles: usize,
    /// State at the end of the run.
    pub final_state: Vec<f64>,
    /// Integrator counters.
    pub stats: Stats,
}

/// Run `sys` from `y0` at t = 0 for `opts.total_cycles` drive cycles and
/// analyse the last `opts.measure_cycles` (see [`SteadyState`]).
pub fn steady_state<W: DrivenWing>(
    sys: &W,
    y0: &[f64],
    opts: &SteadyOptions,
) -> Result<SteadyState, OdeError> {
    let w = sys.omega();
    let period = 2.0 * PI / w;
    let total = opts.total_cycles.max(1);
    let m = opts.measure_cycles.clamp(1, total);
    let spc = opts.samples_per_cycle.max(8);
    let t_end = total as f64 * period;
    let t_start = (total - m) as f64 * period;
    let n_samples = m * spc;
    let dt = period / spc as f64;
    let grid: Vec<f64> = (0..=n_samples)
        .map(|i| {
            if i == n_samples {
                t_end
            } else {
                t_start + i as f64 * dt
            }
        })
        .collect();
    let mut sums = WindowSums::new(n_samples, y0);
    let stats = dopri5_dense(sys, 0.0, y0, &grid, &opts.ode, |t, y| {
        sums.observe(sys, w, t, y)
    })?;
    Ok(sums.steady_state(sys, w, m, dt, stats))
}

/// What the analysed window's samples add up to, gathered as they arrive.
struct WindowSums {
    /// Samples observed so far, and the window's samples (its end excluded).
    idx: usize,
    n_samples: usize,
    /// Σθ sin ωt, Σθ cos ωt, Σθ (the sine fit's projections).
    sa: f64,
    ca: f64,
    sum: f64,
    /// Trapezoidal sums of the input power, its positive part, the positive
    /// part of the actuator torque times θ', and the aerodynamic and
    /// structural dissipation.
    wi: f64,
    wip: f64,
    wth: f64,
    wa: f64,
    wd: f64,
    lo: f64,
    hi: f64,
    /// (ωt, θ) of each sample, for the fit's residual.
    thetas: Vec<(f64, f64)>,
    e_start: f64,
    e_end: f64,
    final_state: Vec<f64>,
}

impl WindowSums {
    fn new(n_samples: usize, y0: &[f64]) -> Self {
        Self {
            idx: 0,
            n_samples,
            sa: 0.0,
            ca: 0.0,
            sum: 0.0,
            wi: 0.0,
            wip: 0.0,
            wth: 0.0,
            wa: 0.0,
            wd: 0.0,
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
            thetas: Vec::with_capacity(n_samples),
            e_start: 0.0,
            e_end: 0.0,
            final_state: y0.to_vec(),
        }
    }

    /// One sample of the window, at drive frequency `w`.
    fn observe<W: DrivenWing>(&mut self, sys: &W, w: f64, t: f64, y: &[f64]) {
        let (idx, n_samples) = (self.idx, self.n_samples);
        if idx == 0 {
            self.e_start = sys.stored_energy(t, y);
        }
        // Works by the trapezoidal rule over the window (end samples weighted
        // 1/2): exact to spectral accuracy for periodic motion and O(dt²) when
        // a transient at another frequency remains.
        let wt = if idx == 0 || idx == n_samples {
            0.5
        } else {
            1.0
        };
        let p = sys.powers(t, y);
        self.wi += wt * p.input;
        self.wip += wt * p.input.max(0.0);
        self.wth += wt * (sys.actuator_torque(t, y) * y[1]).max(0.0);
        self.wa += wt * p.aero;
        self.wd += wt * p.damping;
        if idx < n_samples {
            let ph = w * t;
            let (s, c) = ph.sin_cos();
            self.sa += y[0] * s;
            self.ca += y[0] * c;
            self.sum += y[0];
            self.lo = self.lo.min(y[0]);
            self.hi = self.hi.max(y[0]);
            self.thetas.push((ph, y[0]));
        } else {
            self.e_end = sys.stored_energy(t, y);
            self.final_state.copy_from_slice(y);
        }
        self.idx += 1;
    }

    /// The summary of `m` analysed cycles sampled `dt` apart.
    fn steady_state<W: DrivenWing>(
        self,
        sys: &W,
        w: f64,
        m: usize,
        dt: f64,
        stats: Stats,
    ) -> SteadyState {
        let nf = self.n_samples as f64;
        // Least-squares sine fit at the drive frequency = Fourier projection
        // over whole, uniformly sampled cycles: θ ≈ mean + a sin ωt + b cos ωt.
        let a = 2.0 * self.sa / nf;
        let b = 2.0 * self.ca / nf;
        let mean = self.sum / nf;
        let amplitude = a.hypot(b);
        let phase = b.atan2(a);
        let mut se = 0.0;
        for &(ph, th) in &self.thetas {
            let r = th - mean - a * ph.sin() - b * ph.cos();
            se += r * r;
        }
        let fit_error = if amplitude > 0.0 {
            (se / nf).sqrt() / amplitude
        } else {
            0.0
        };
        let mf = m as f64;
        let per_cycle = dt / mf;
        let (work_input, work_input_positive, work_aero, work_damping) = (
            self.wi * per_cycle,
            self.wip * per_cycle,
            self.wa * per_cycle,
            self.wd * per_cycle,
        );
        let energy_drift = (self.e_end - self.e_start) / mf;
        let energy_residual = if work_input != 0.0 {
            (work_input - work_aero - work_damping - energy_drift) / work_input
        } else {
            0.0
        };
        let (inertia, drag) = sys.inertia_and_drag();
        let drive_amplitude = sys.drive_amplitude();
        SteadyState {
            frequency: w / (2.0 * PI),
            amplitude,
            phase,
            mean,
            half_range: 0.5 * (self.hi - self.lo),
            fit_error,
            drive_amplitude,
            gain: amplitude / drive_amplitude,
            weis_fogh: weis_fogh_number(inertia, drag, amplitude),
            reduced_stiffness: reduced_stiffness(sys.stiffness(), inertia, w),
            work_input,
            work_input_positive,
            work_aero,
            work_damping,
            energy_drift,
            energy_residual,
            efficiency: if work_input_positive > 0.0 {
                work_aero / work_input_positive
            } else {
                0.0
            },
            efficiency_wing_angle: if self.wth > 0.0 {
                work_aero / (self.wth * per_cycle)
            } else {
                0.0
            },
            mean_power: work_input * w / (2.0 * PI),
            cycles: m,
            final_state: self.final_state,
            stats,
        }
    }
}

/// Sampled trajectory (for plots, `--trajectory` and reference tests).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Trajectory {
    pub t: Vec<f64>,
    /// Wing angle θ (or q).
    pub wing_angle: Vec<f64>,
    /// Wing angular velocity.
    pub wing_velocity: Vec<f64>,
    /// Drive: motor angle φ (series) or torque (parallel).
    pub drive: Vec<f64>,
    /// Actuator torque.
    pub actuator_torque: Vec<f64>,
}

/// Sample `sys` from `y0` at t = 0 on `t = 0, dt, ..., n dt`.
pub fn trajectory<W: DrivenWing>(
    sys: &W,
    y0: &[f64],
    dt: f64,
    n: usize,
    ode: &Dopri5Options,
) -> Result<Trajectory, OdeError> {
    let mut out = Trajectory::default();
    dopri5_uniform(sys, 0.0, dt, n, y0, ode, |t, y| {
        out.t.push(t);
        out.wing_angle.push(y[0]);
        out.wing_velocity.push(y[1]);
        out.drive.push(sys.drive(t));
        out.actuator_torque.push(sys.actuator_torque(t, y));
    })?;
    Ok(out)
}
