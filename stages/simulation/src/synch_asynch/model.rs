//! Body mechanics (Eq 4.2), antagonistic muscles with synchronous and
//! delayed-stretch-activated forcing (Eq 4.1, D.6–D.7), and one fixed-step
//! simulation in the manner of the Simulink model of §D.1.4.

use super::analysis::{self, SteadyState};
use super::kernel::{
    AnyFilter, DirectFir, DsaFilter, FirConvention, FirKernel, Kernel, RecursiveFir,
};
use crate::ode::{self, FixedMethod};
use serde::Serialize;

/// Spring-wing mechanics of Eq 4.2: F_m/T = Iφ̈ + Γ|φ̇|φ̇ + (k/T²)φ (+ c_v φ̇).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Mechanics {
    /// Stiffness k (N m⁻¹, or N m rad⁻¹ when T = 1).
    pub k: f64,
    /// Inertia I (kg m²).
    pub inertia: f64,
    /// Quadratic drag coefficient Γ (kg m²).
    pub gamma: f64,
    /// Transmission ratio T (rad m⁻¹; 1 for the robots).
    pub transmission: f64,
    /// Optional linear damping c_v (N m s rad⁻¹); 0 in the thesis.
    pub viscous: f64,
}

impl Mechanics {
    /// Table D.1 (*M. sexta*): k = 2582 N m⁻¹, I = 5.69e-8, Γ = 3.69e-8,
    /// T = 2230 rad m⁻¹.
    pub fn hawkmoth() -> Self {
        Self {
            k: 2582.0,
            inertia: 5.69e-8,
            gamma: 3.69e-8,
            transmission: 2230.0,
            viscous: 0.0,
        }
    }
    /// Table D.2 roboflapper: k = 0.525 N m rad⁻¹, I = 0.0023, Γ = 0.0017, T = 1.
    pub fn roboflapper() -> Self {
        Self {
            k: 0.525,
            inertia: 0.0023,
            gamma: 0.0017,
            transmission: 1.0,
            viscous: 0.0,
        }
    }
    /// Table D.3 robobee: k = 197.7 (read as N m⁻¹), I = 5.55e-11,
    /// Γ = 5.68e-11, T = 3333 rad m⁻¹.
    pub fn robobee() -> Self {
        Self {
            k: 197.7,
            inertia: 5.55e-11,
            gamma: 5.68e-11,
            transmission: 3333.0,
            viscous: 0.0,
        }
    }
    /// Rotational stiffness k/T².
    pub fn k_rot(&self) -> f64 {
        self.k / (self.transmission * self.transmission)
    }
    pub fn omega_n(&self) -> f64 {
        (self.k_rot() / self.inertia).sqrt()
    }
    /// Natural period, Eq 4.3 with the rotational stiffness k/T² (§X.40).
    pub fn natural_period(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.omega_n()
    }
}

/// How the dSA convolution is evaluated.
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
pub enum DsaImpl {
    /// Direct FIR tap sum (§D.1.3), O(taps) per step.
    Fir,
    /// Exact O(1) recursive equivalent of the truncated FIR.
    Recursive,
    /// O(1) recursion of the untruncated sampled kernel.
    RecursiveUntruncated,
}

/// Which velocity the filter sees.
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
pub enum VelocityInput {
    /// The integrator's angular velocity at each step (the text: "the wing
    /// rotational velocity is then an input").
    Exact,
    /// Backward difference of the position, 0 at t = 0 (Simulink Derivative
    /// block, reference code).
    BackwardDifference,
}

/// Where the tension-only saturation sits in each muscle block.
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
pub enum Saturation {
    /// §D.1.4: the synchronous and the asynchronous force of each muscle are
    /// saturated separately, then weighted and summed.
    Separate,
    /// Fig 4.4b caption: the weighted sum is saturated.
    Sum,
}

/// Numerical and modelling options of one run.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct SimOptions {
    /// Fixed step Δt (s); also the FIR sample time.
    pub dt: f64,
    /// Duration (s).
    pub duration: f64,
    /// Initial wing angle (rad).
    pub phi0: f64,
    pub method: FixedMethod,
    pub dsa: DsaImpl,
    pub fir: FirConvention,
    pub velocity: VelocityInput,
    pub saturation: Saturation,
    /// Analysis window: the last `window` fraction of the run.
    pub window: f64,
    /// Whole cycles used for the power integral.
    pub power_cycles: usize,
}

impl SimOptions {
    /// §D.1.4: Δt = 1e-4 s, 5 s, φ(0) = 0.1 rad, ode3, analysis of the last
    /// 2.5 s, power over 5 periods; FIR per the text with the O(1) exact
    /// recursion; the integrator's velocity.
    pub fn thesis() -> Self {
        Self {
            dt: 1e-4,
            duration: 5.0,
            phi0: 0.1,
            method: FixedMethod::Ode3,
            dsa: DsaImpl::Recursive,
            fir: FirConvention::Text,
            velocity: VelocityInput::Exact,
            saturation: Saturation::Separate,
            window: 0.5,
            power_cycles: 5,
        }
    }
    /// Public-code conventions (reference-notes.md): 10 s at 10 kHz, backward
    /// difference velocity, reference FIR normalisation, power over 5 periods
    /// (10 zero-crossing intervals), FFT over the last half (the reference
    /// uses the whole trace; see [`analysis`]).
    pub fn reference() -> Self {
        Self {
            duration: 10.0,
            fir: FirConvention::Reference,
            velocity: VelocityInput::BackwardDifference,
            ..Self::thesis()
        }
    }
    pub fn steps(&self) -> usize {
        (self.duration / self.dt).round() as usize
    }
}

/// Forcing of Eq 4.1 for one run.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Forcing {
    /// Interpolation factor K_r ∈ [0, 1].
    pub k_r: f64,
    /// Synchronous amplitude F_s (N), zero-to-peak.
    pub f_sync: f64,
    /// Synchronous frequency f_s (Hz).
    pub freq_sync: f64,
    /// Asynchronous gain μF_a/(LT) of Eq D.7 (N per unit filter output, i.e.
    /// N rad⁻¹ with [`FirConvention::Text`]).
    pub async_gain: f64,
    /// dSA kernel.
    pub kernel: Kernel,
}

/// A full Ch4 model: mechanics + forcing.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct HybridModel {
    pub mech: Mechanics,
    pub forcing: Forcing,
}

/// Default asynchronous gain for the hawkmoth with the text convention: the
/// public code's starting value asynch_gain = 1/75000 times its gain constant
/// (≈ F_s) times fs, i.e. 2.72/75000·1e4 ≈ 0.363 N rad⁻¹. The thesis tunes
/// this (§D.1.4); see [`super::tuning`].
pub const HAWKMOTH_ASYNC_GAIN_START: f64 = 2.72 / 75000.0 * 1e4;

impl HybridModel {
    /// *M. sexta*: Table D.1 mechanics, F_s = 2.72 N, f_s = 25 Hz, κ = 0.62,
    /// the given K_r, t0/T_n and asynchronous gain.
    pub fn hawkmoth(k_r: f64, t0_over_tn: f64, async_gain: f64) -> Self {
        let mech = Mechanics::hawkmoth();
        let t0 = t0_over_tn * mech.natural_period();
        Self {
            mech,
            forcing: Forcing {
                k_r,
                f_sync: 2.72,
                freq_sync: 25.0,
                async_gain,
                kernel: Kernel::from_t0(t0, super::kernel::KAPPA_MSEXTA),
            },
        }
    }
    /// Any mechanics (e.g. [`Mechanics::roboflapper`], [`Mechanics::robobee`])
    /// with synchronous amplitude/frequency, gain and κ given explicitly (the
    /// text gives no F_s, f_s or gains for the robots' simulations).
    #[allow(clippy::too_many_arguments)]
    pub fn with_mechanics(
        mech: Mechanics,
        k_r: f64,
        t0_over_tn: f64,
        f_sync: f64,
        freq_sync: f64,
        async_gain: f64,
        kappa: f64,
    ) -> Self {
        Self {
            mech,
            forcing: Forcing {
                k_r,
                f_sync,
                freq_sync,
                async_gain,
                kernel: Kernel::from_t0(t0_over_tn * mech.natural_period(), kappa),
            },
        }
    }
    /// Same model with another K_r and t0/T_n.
    pub fn with_point(mut self, k_r: f64, t0_over_tn: f64) -> Self {
        self.forcing.k_r = k_r;
        self.forcing.kernel = Kernel::from_t0(
            t0_over_tn * self.mech.natural_period(),
            self.forcing.kernel.kappa,
        );
        self
    }
    pub fn t0_over_tn(&self) -> f64 {
        self.forcing.kernel.t0() / self.mech.natural_period()
    }
}

/// Forces of the two antagonistic muscles (tension ≥ 0) and the net force
/// on the wing coordinate (positive = +φ).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct MuscleForces {
    pub upstroke: f64,
    pub downstroke: f64,
    pub net: f64,
}

/// Muscle blocks of Fig 4.4b–c. `sync_phase` = 2π f_s t; `filtered` =
/// (g * φ̇)(t) (filter output for the upstroke muscle, whose length grows
/// with +φ). Stretch produces tension; the upstroke muscle pulls towards −φ
/// and its sine has phase 0, the downstroke muscle pulls towards +φ, sees
/// −φ̇ and has phase π.
pub fn muscle_forces(f: &Forcing, sync_phase: f64, filtered: f64, sat: Saturation) -> MuscleForces {
    let s_up = f.f_sync * sync_phase.sin();
    let s_dn = -s_up; // sin(θ + π) = −sin θ
    let a_up = f.async_gain * filtered;
    let a_dn = -a_up;
    let (kr, ka) = (f.k_r, 1.0 - f.k_r);
    let (up, dn) = match sat {
        Saturation::Separate => (
            kr * s_up.max(0.0) + ka * a_up.max(0.0),
            kr * s_dn.max(0.0) + ka * a_dn.max(0.0),
        ),
        Saturation::Sum => (
            (kr * s_up + ka * a_up).max(0.0),
            (kr * s_dn + ka * a_dn).max(0.0),
        ),
    };
    MuscleForces {
        upstroke: up,
        downstroke: dn,
        net: dn - up,
    }
}

/// Net force on φ given s = sin(2π f_s t) and the filter output: equal (to
/// rounding) to `muscle_forces(..).net` for either saturation placement,
/// since max(0, x) − max(0, −x) = x.
#[inline]
pub fn net_force(f: &Forcing, sync_sin: f64, filtered: f64) -> f64 {
    -(f.k_r * f.f_sync * sync_sin + (1.0 - f.k_r) * f.async_gain * filtered)
}

/// Optional recorded trajectory (decimated).
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct Trajectory {
    pub t: Vec<f64>,
    pub phi: Vec<f64>,
    pub phi_dot: Vec<f64>,
    /// Net muscle force F_m (N).
    pub force: Vec<f64>,
    /// Asynchronous part of the net force, (1−K_r)·(−gain·filtered) (N).
    pub async_force: Vec<f64>,
}

/// What to keep besides the summary.
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Default)]
pub struct Keep {
    /// Record every n-th sample of the whole run (0 = none).
    pub trajectory_every: usize,
    /// Keep the FFT magnitude of the analysis window up to this frequency (Hz).
    pub spectrum_max_hz: Option<f64>,
}

/// Result of one run.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct HybridRun {
    pub summary: SteadyState,
    pub spectrum: Option<analysis::Spectrum>,
    pub trajectory: Option<Trajectory>,
    pub fir_taps: usize,
}

/// Simulate one configuration. Memory: the analysis window only (plus the
/// optional decimated trajectory).
pub fn simulate(model: &HybridModel, opt: &SimOptions, keep: &Keep) -> HybridRun {
    simulate_batch(std::slice::from_ref(model), opt, keep)
        .pop()
        .expect("one run")
}

/// Largest batch advanced together (2 states each; 16 states keep the
/// integrator's scratch on the stack).
pub const MAX_BATCH: usize = 8;

#[derive(Clone, Copy)]
struct Hot {
    bs: f64,
    hold: f64,
    i_inv: f64,
    inv_t: f64,
    gamma: f64,
    k_rot: f64,
    viscous: f64,
    sines: [f64; 4],
}

/// Per-cell constants and state of a batch.
struct Cell {
    i_inv: f64,
    gamma: f64,
    k_rot: f64,
    viscous: f64,
    inv_t: f64,
    /// −K_r F_s
    bs: f64,
    /// −(1−K_r)·gain
    ba: f64,
    w_s: f64,
    rot: (f64, f64),
    stage: [(f64, f64); 4],
    sc: (f64, f64),
    sines: [f64; 4],
    hold: f64,
    phi_prev: f64,
    filter: AnyFilter,
    win: analysis::Window,
    traj: Option<Trajectory>,
    ok: bool,
    taps: usize,
}

/// Simulate several configurations in lock step as one system of dimension
/// 2·len (same Δt, duration and options; any mechanics, forcing, kernel).
/// Each cell's arithmetic is element-wise, so results are bit-identical to
/// running the cells one by one; batching only interleaves the cells'
/// dependency chains (≈3× throughput). Batches larger than [`MAX_BATCH`] are
/// split.
pub fn simulate_batch(models: &[HybridModel], opt: &SimOptions, keep: &Keep) -> Vec<HybridRun> {
    if models.len() > MAX_BATCH {
        return models
            .chunks(MAX_BATCH)
            .flat_map(|c| simulate_batch(c, opt, keep))
            .collect();
    }
    let b = models.len();
    let n = opt.steps();
    let dt = opt.dt;
    let n_win = ((opt.window * n as f64) as usize).clamp(2, n + 1);
    let start = n + 1 - n_win;
    // stage offsets of the fixed-step method, in call order
    let offsets: &[f64] = match opt.method {
        FixedMethod::Euler => &[0.0],
        FixedMethod::Ode3 => &[0.0, 0.5, 0.75],
        FixedMethod::Rk4 => &[0.0, 0.5, 0.5, 1.0],
    };
    let _ = opt.saturation; // the net force is the same for both placements
    let mut cells: Vec<Cell> = models
        .iter()
        .map(|model| {
            let m = model.mech;
            let f = model.forcing;
            let fir = FirKernel::build(&f.kernel, dt, opt.duration, opt.fir);
            let filter = match opt.dsa {
                DsaImpl::Fir => AnyFilter::Direct(DirectFir::new(&fir)),
                DsaImpl::Recursive => AnyFilter::Recursive(RecursiveFir::new(&fir, true)),
                DsaImpl::RecursiveUntruncated => {
                    AnyFilter::Recursive(RecursiveFir::new(&fir, false))
                }
            };
            let w_s = 2.0 * std::f64::consts::PI * f.freq_sync;
            let mut stage = [(0.0, 1.0); 4];
            for (k, &o) in offsets.iter().enumerate() {
                stage[k] = (w_s * o * dt).sin_cos();
            }
            Cell {
                i_inv: 1.0 / m.inertia,
                gamma: m.gamma,
                k_rot: m.k_rot(),
                viscous: m.viscous,
                inv_t: 1.0 / m.transmission,
                bs: -f.k_r * f.f_sync,
                ba: -(1.0 - f.k_r) * f.async_gain,
                w_s,
                rot: (w_s * dt).sin_cos(),
                stage,
                sc: (0.0, 1.0),
                sines: [0.0; 4],
                hold: 0.0,
                phi_prev: opt.phi0,
                filter,
                win: analysis::Window::with_capacity(n_win, dt),
                traj: (keep.trajectory_every > 0).then(Trajectory::default),
                ok: true,
                taps: fir.len(),
            }
        })
        .collect();
    // compact per-cell constants read by the right-hand side
    let mut hot: Vec<Hot> = cells
        .iter()
        .map(|c| Hot {
            bs: c.bs,
            hold: 0.0,
            i_inv: c.i_inv,
            inv_t: c.inv_t,
            gamma: c.gamma,
            k_rot: c.k_rot,
            viscous: c.viscous,
            sines: [0.0; 4],
        })
        .collect();
    let mut y = vec![0.0; 2 * b];
    for c in 0..b {
        y[2 * c] = opt.phi0;
    }
    let call = &std::cell::Cell::new(0usize);
    let shared = cells.iter().all(|c| c.w_s == cells[0].w_s);
    for i in 0..=n {
        let t = i as f64 * dt;
        if shared {
            // one sine for the whole batch (same f_s): identical values to
            // the per-cell computation
            let c0 = &mut cells[0];
            if i % 1024 == 0 {
                c0.sc = (c0.w_s * t).sin_cos();
            }
            let (s0, co) = c0.sc;
            for k in 0..offsets.len() {
                let (sd, cd) = c0.stage[k];
                c0.sines[k] = s0 * cd + co * sd;
            }
            let (sc, sines) = (c0.sc, c0.sines);
            for cell in cells.iter_mut().skip(1) {
                cell.sc = sc;
                cell.sines = sines;
            }
        }
        for (c, cell) in cells.iter_mut().enumerate() {
            let (phi, vel) = (y[2 * c], y[2 * c + 1]);
            // sin/cos(2π f_s t) by rotation, re-anchored every 1024 steps
            if !shared && i % 1024 == 0 {
                cell.sc = (cell.w_s * t).sin_cos();
            }
            let u = match opt.velocity {
                VelocityInput::Exact => vel,
                VelocityInput::BackwardDifference => {
                    if i == 0 {
                        0.0
                    } else {
                        (phi - cell.phi_prev) / dt
                    }
                }
            };
            let z = cell.filter.push(u);
            let async_net = cell.ba * z;
            let net_now = cell.bs * cell.sc.0 + async_net;
            if i >= start {
                cell.win.push(t, phi, vel, net_now, async_net);
            }
            if let Some(tr) = cell.traj.as_mut()
                && i % keep.trajectory_every == 0
            {
                tr.t.push(t);
                tr.phi.push(phi);
                tr.phi_dot.push(vel);
                tr.force.push(net_now);
                tr.async_force.push(async_net);
            }
            if !(phi.is_finite() && vel.is_finite()) {
                cell.ok = false;
            }
            cell.phi_prev = phi;
            cell.hold = async_net;
            if !shared {
                let (s0, c0) = cell.sc;
                for k in 0..offsets.len() {
                    let (sd, cd) = cell.stage[k];
                    cell.sines[k] = s0 * cd + c0 * sd;
                }
            }
        }
        if i == n {
            break;
        }
        if cells.iter().all(|c| !c.ok) {
            break;
        }
        // one step of the whole batch: each cell's dSA output is held
        // (zero-order hold); its sine is evaluated at the stage times by
        // angle addition, stages counted by `call`
        call.set(0);
        for (h, cell) in hot.iter_mut().zip(&cells) {
            h.sines = cell.sines;
            h.hold = cell.hold;
        }
        let hot_ref = &hot;
        let rhs = move |_tt: f64, st: &[f64], d: &mut [f64]| {
            let k = call.get() & 3;
            call.set(k + 1);
            for (c, h) in hot_ref.iter().enumerate() {
                let net = h.bs * h.sines[k] + h.hold;
                let (x, v) = (st[2 * c], st[2 * c + 1]);
                d[2 * c] = v;
                d[2 * c + 1] =
                    h.i_inv * (net * h.inv_t - h.gamma * v.abs() * v - h.k_rot * x - h.viscous * v);
            }
        };
        ode::step_with(opt.method, rhs, t, &mut y, dt);
        for cell in cells.iter_mut().take(if shared { 1 } else { b }) {
            let (s0, c0) = cell.sc;
            let (rs, rc) = cell.rot;
            cell.sc = (s0 * rc + c0 * rs, c0 * rc - s0 * rs);
        }
    }
    cells
        .into_iter()
        .zip(models)
        .map(|(cell, model)| {
            let summary = cell.win.summarize(model, opt, cell.ok);
            let spectrum = keep.spectrum_max_hz.map(|fmax| cell.win.spectrum(fmax));
            HybridRun {
                summary,
                spectrum,
                trajectory: cell.traj,
                fir_taps: cell.taps,
            }
        })
        .collect()
}
