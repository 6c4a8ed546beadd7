//! One fixed-step run of the Ch4 model in the manner of the Simulink model of
//! §D.1.4, and batches of runs advanced in lock step as vector lanes: the
//! public entry points, the step loop, and the analysis window it fills
//! (summarised by [`super::analysis`]).

use super::analysis::{self, SteadyState};
use super::kernel::FirKernel;
use super::lane_dsa::{Filters, LaneDsa};
use super::lane_step::{EULER, LaneConsts, ODE3, RK4, Row, sample_and_step};
use super::model::{HybridModel, SimOptions, VelocityInput};
use crate::ode::FixedMethod;
use serde::Serialize;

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

/// Largest batch advanced together (lanes of one lock-step integration).
pub const MAX_BATCH: usize = 8;

/// Simulate several configurations in lock step (same Δt, duration and
/// options; any mechanics, forcing, kernel). The state is kept as
/// struct-of-arrays lanes and every operation is element-wise per lane, in
/// the same order as a one-cell run, so results are bit-identical to
/// running the cells one by one; batching only interleaves the cells'
/// dependency chains (and lets the lanes share vector instructions).
/// Batches larger than [`MAX_BATCH`] are split; smaller ones are padded with
/// copies of the last model, whose results are discarded.
pub fn simulate_batch(models: &[HybridModel], opt: &SimOptions, keep: &Keep) -> Vec<HybridRun> {
    if models.len() > MAX_BATCH {
        return models
            .chunks(MAX_BATCH)
            .flat_map(|c| simulate_batch(c, opt, keep))
            .collect();
    }
    match models.len() {
        0 => Vec::new(),
        1 => run_lanes::<1>(models, opt, keep),
        2..=4 => run_lanes::<4>(models, opt, keep),
        _ => run_lanes::<MAX_BATCH>(models, opt, keep),
    }
}

/// The analysis window of the real lanes: φ, φ̇ and the dSA force per lane,
/// and the sine of the synchronous drive (one for the batch when every lane
/// has the same f_s); the net force is recomputed from them exactly.
struct LaneWindows {
    phi: Vec<Vec<f64>>,
    phi_dot: Vec<Vec<f64>>,
    async_force: Vec<Vec<f64>>,
    sine: Vec<Vec<f64>>,
    /// Σφ in sample order, max/min φ and max dSA force, kept as the
    /// samples arrive.
    stats: Vec<analysis::WindowStats>,
}

impl LaneWindows {
    fn new(lanes: usize, sines: usize, n: usize) -> Self {
        let bufs = |k: usize| (0..k).map(|_| analysis::take_buf(n)).collect();
        Self {
            phi: bufs(lanes),
            phi_dot: bufs(lanes),
            async_force: bufs(lanes),
            sine: bufs(sines),
            stats: vec![analysis::WindowStats::default(); lanes],
        }
    }
    fn view(&self, c: usize, sync_amp: f64, dt: f64) -> analysis::WindowView<'_> {
        analysis::WindowView {
            dt,
            phi: &self.phi[c],
            phi_dot: &self.phi_dot[c],
            async_force: &self.async_force[c],
            force: analysis::ForceSamples::SyncPlusAsync {
                sync_amp,
                sine: &self.sine[c.min(self.sine.len() - 1)],
            },
            stats: Some(self.stats[c]),
        }
    }
}

impl Drop for LaneWindows {
    fn drop(&mut self) {
        for set in [
            &mut self.phi,
            &mut self.phi_dot,
            &mut self.async_force,
            &mut self.sine,
        ] {
            for v in set.drain(..) {
                analysis::give_buf(v);
            }
        }
    }
}

/// Everything [`integrate`] reads.
struct LaneRun<'a, const B: usize> {
    k: &'a LaneConsts<B>,
    /// Real lanes (the rest are padding).
    lanes: usize,
    steps: usize,
    /// First step stored in the analysis window.
    start: usize,
    dt: f64,
    opt: &'a SimOptions,
    keep: &'a Keep,
}

/// Samples buffered as lane rows before they are appended to the per-lane
/// windows (a few kB, stays in L1).
const CHUNK: usize = 64;

fn flush<const B: usize>(rows: &[Row<B>], win: &mut LaneWindows) {
    let lanes = win.phi.len();
    let mut st: [analysis::WindowStats; B] = std::array::from_fn(|c| win.stats[c.min(lanes - 1)]);
    for r in rows {
        for c in 0..B {
            st[c].push(r[0][c], r[2][c]);
        }
    }
    win.stats.copy_from_slice(&st[..lanes]);
    for c in 0..win.phi.len() {
        win.phi[c].extend(rows.iter().map(|r| r[0][c]));
        win.phi_dot[c].extend(rows.iter().map(|r| r[1][c]));
        win.async_force[c].extend(rows.iter().map(|r| r[2][c]));
    }
    for (c, s) in win.sine.iter_mut().enumerate() {
        s.extend(rows.iter().map(|r| r[3][c]));
    }
}

/// Run the lanes with the widest vector instructions the CPU has. Only the
/// instruction encoding differs: every operation is the same IEEE
/// operation in the same order (no fused multiply-add is ever formed), so
/// the results are bit-identical either way.
fn integrate_dispatch<const B: usize>(
    run: &LaneRun<'_, B>,
    filters: Filters<B>,
    win: &mut LaneWindows,
    traj: &mut [Option<Trajectory>],
) -> [bool; B] {
    #[cfg(target_arch = "x86_64")]
    if B >= 4 && std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        return unsafe { integrate_avx2(run, filters, win, traj) };
    }
    match filters {
        Filters::Recursive(mut f) => integrate(run, &mut f, win, traj),
        Filters::Untruncated(mut f) => integrate(run, &mut f, win, traj),
        Filters::PerLane(mut f) => integrate(run, &mut f, win, traj),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn integrate_avx2<const B: usize>(
    run: &LaneRun<'_, B>,
    filters: Filters<B>,
    win: &mut LaneWindows,
    traj: &mut [Option<Trajectory>],
) -> [bool; B] {
    match filters {
        Filters::Recursive(mut f) => integrate(run, &mut f, win, traj),
        Filters::Untruncated(mut f) => integrate(run, &mut f, win, traj),
        Filters::PerLane(mut f) => integrate(run, &mut f, win, traj),
    }
}

/// The fixed-step loop of all lanes; returns which lanes stayed finite.
#[inline(always)]
fn integrate<const B: usize, F: LaneDsa<B>>(
    run: &LaneRun<'_, B>,
    filter: &mut F,
    win: &mut LaneWindows,
    traj: &mut [Option<Trajectory>],
) -> [bool; B] {
    let &LaneRun {
        k,
        lanes: b,
        steps: n,
        start,
        dt,
        opt,
        keep,
    } = run;
    let every = keep.trajectory_every;
    let mut x = [opt.phi0; B];
    let mut v = [0.0; B];
    let mut phi_prev = [opt.phi0; B];
    let (mut sin_t, mut cos_t) = ([0.0; B], [1.0; B]);
    let mut ok = [true; B];
    let exact_velocity = opt.velocity == VelocityInput::Exact;
    let mut rows: [Row<B>; CHUNK] = [[[0.0; B]; 4]; CHUNK];
    let mut n_rows = 0;
    for i in 0..=n {
        let t = i as f64 * dt;
        // sin/cos(2π f_s t) by rotation, re-anchored every 1024 steps
        if i % 1024 == 0 {
            for c in 0..B {
                (sin_t[c], cos_t[c]) = (k.w_s[c] * t).sin_cos();
            }
        }
        let u: [f64; B] = if exact_velocity {
            v
        } else if i == 0 {
            [0.0; B]
        } else {
            std::array::from_fn(|c| (x[c] - phi_prev[c]) / dt)
        };
        phi_prev = x;
        // sample i (into `row`) and the step to i + 1; after the last
        // sample, or a break, the step's result is simply not used
        let row = &mut rows[n_rows];
        match opt.method {
            FixedMethod::Euler => sample_and_step::<B, EULER, F>(
                k, filter, &u, &mut x, &mut v, &mut sin_t, &mut cos_t, row, dt,
            ),
            FixedMethod::Ode3 => sample_and_step::<B, ODE3, F>(
                k, filter, &u, &mut x, &mut v, &mut sin_t, &mut cos_t, row, dt,
            ),
            FixedMethod::Rk4 => sample_and_step::<B, RK4, F>(
                k, filter, &u, &mut x, &mut v, &mut sin_t, &mut cos_t, row, dt,
            ),
        }
        let row = *row;
        if every > 0 && i % every == 0 {
            for (c, tr) in traj.iter_mut().enumerate() {
                let tr = tr.as_mut().expect("trajectory requested");
                tr.t.push(t);
                tr.phi.push(row[0][c]);
                tr.phi_dot.push(row[1][c]);
                tr.force.push(k.bs[c] * row[3][c] + row[2][c]);
                tr.async_force.push(row[2][c]);
            }
        }
        if i >= start {
            n_rows += 1;
            if n_rows == CHUNK {
                flush(&rows, win);
                n_rows = 0;
            }
        }
        // A non-finite state stays non-finite (every later value depends
        // on it through products and sums only), so checking every 1024
        // samples and the last one flags the same lanes as checking every
        // sample; with a trajectory every sample is checked, so that the
        // run stops at the same sample.
        if every > 0 || i % 1024 == 0 || i == n {
            for c in 0..B {
                ok[c] &= row[0][c].is_finite() & row[1][c].is_finite();
            }
            if i == n || !ok[..b].iter().any(|&o| o) {
                break;
            }
        }
    }
    flush(&rows[..n_rows], win);
    ok
}

/// [`simulate_batch`] with `B` lanes (`models.len() ≤ B`).
fn run_lanes<const B: usize>(
    models: &[HybridModel],
    opt: &SimOptions,
    keep: &Keep,
) -> Vec<HybridRun> {
    let b = models.len();
    debug_assert!(b >= 1 && b <= B);
    let lane_model = |c: usize| &models[c.min(b - 1)];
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
    // FIR of each real lane (lanes with the same kernel share one build)
    let mut firs: Vec<FirKernel> = Vec::with_capacity(b);
    let mut fir_of: Vec<usize> = Vec::with_capacity(b);
    for (c, m) in models.iter().enumerate() {
        if c > 0 && m.forcing.kernel == models[c - 1].forcing.kernel {
            fir_of.push(fir_of[c - 1]);
        } else {
            firs.push(FirKernel::build(
                &m.forcing.kernel,
                dt,
                opt.duration,
                opt.fir,
            ));
            fir_of.push(firs.len() - 1);
        }
    }
    let lane_fir = |c: usize| &firs[fir_of[c.min(b - 1)]];
    let lane_firs: Vec<&FirKernel> = (0..B).map(lane_fir).collect();
    let filters = Filters::<B>::new(opt.dsa, &lane_firs);
    let col =
        |g: &dyn Fn(&HybridModel) -> f64| -> [f64; B] { std::array::from_fn(|c| g(lane_model(c))) };
    let w_s = col(&|m| 2.0 * std::f64::consts::PI * m.forcing.freq_sync);
    let mut stage_s = [[0.0; B]; 4];
    let mut stage_c = [[1.0; B]; 4];
    for (j, &o) in offsets.iter().enumerate() {
        for c in 0..B {
            (stage_s[j][c], stage_c[j][c]) = (w_s[c] * o * dt).sin_cos();
        }
    }
    let k = LaneConsts::<B> {
        bs: col(&|m| -m.forcing.k_r * m.forcing.f_sync),
        ba: col(&|m| -(1.0 - m.forcing.k_r) * m.forcing.async_gain),
        i_inv: col(&|m| 1.0 / m.mech.inertia),
        inv_t: col(&|m| 1.0 / m.mech.transmission),
        gamma: col(&|m| m.mech.gamma),
        k_rot: col(&|m| m.mech.k_rot()),
        viscous: col(&|m| m.mech.viscous),
        w_s,
        rot_s: std::array::from_fn(|c| (w_s[c] * dt).sin()),
        rot_c: std::array::from_fn(|c| (w_s[c] * dt).cos()),
        stage_s,
        stage_c,
    };
    let shared = (0..b).all(|c| w_s[c] == w_s[0]);
    let mut win = LaneWindows::new(b, if shared { 1 } else { b }, n_win);
    let mut traj: Vec<Option<Trajectory>> = (0..b)
        .map(|_| (keep.trajectory_every > 0).then(Trajectory::default))
        .collect();
    let run = LaneRun {
        k: &k,
        lanes: b,
        steps: n,
        start,
        dt,
        opt,
        keep,
    };
    let ok = integrate_dispatch(&run, filters, &mut win, &mut traj);
    (0..b)
        .map(|c| {
            let model = &models[c];
            let view = win.view(c, k.bs[c], dt);
            HybridRun {
                summary: view.summarize(model, opt, ok[c]),
                spectrum: keep.spectrum_max_hz.map(|fmax| view.spectrum(fmax)),
                trajectory: traj[c].take(),
                fir_taps: lane_fir(c).len(),
            }
        })
        .collect()
}
