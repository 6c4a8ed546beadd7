//! Body mechanics (Eq 4.2), antagonistic muscles with synchronous and
//! delayed-stretch-activated forcing (Eq 4.1, D.6–D.7), and one fixed-step
//! simulation in the manner of the Simulink model of §D.1.4.

use super::analysis::{self, SteadyState};
use super::kernel::{
    AnyFilter, DirectFir, DsaFilter, FirConvention, FirKernel, Kernel, RecursiveFir,
};
use crate::ode::FixedMethod;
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

/// The dSA filters of all lanes, fed one sample per lane and step: for
/// lane `c`, `z = filter.lane(c, u, old[c])` with `old = filter.old()` read
/// before the step's lane loop and `filter.advance(&u)` after it.
trait LaneDsa<const B: usize> {
    /// The inputs leaving the truncated kernel at this step (0 if none).
    fn old(&self) -> [f64; B];
    fn lane(&mut self, c: usize, u: f64, old: f64) -> f64;
    fn advance(&mut self, u: &[f64; B]);
}

/// Truncated recursion (the same arithmetic as [`RecursiveFir::push`]) with
/// one tap count for every lane (the lanes of a sweep row share their
/// kernel): one ring of lane rows, one position.
struct RecursiveLanes<const B: usize> {
    amp: [f64; B],
    q3: [f64; B],
    q4: [f64; B],
    q3m: [f64; B],
    q4m: [f64; B],
    s3: [f64; B],
    s4: [f64; B],
    delay: Vec<[f64; B]>,
    pos: usize,
}

impl<const B: usize> RecursiveLanes<B> {
    /// None unless every lane has the same tap count.
    fn new(firs: &[&FirKernel]) -> Option<Self> {
        let m = firs[0].len();
        if firs.iter().any(|f| f.len() != m) {
            return None;
        }
        let col =
            |g: &dyn Fn(&FirKernel) -> f64| -> [f64; B] { std::array::from_fn(|c| g(firs[c])) };
        Some(Self {
            amp: col(&|f| f.amp),
            q3: col(&|f| f.q3),
            q4: col(&|f| f.q4),
            // as RecursiveFir: q^M with M the tap count
            q3m: col(&|f| f.q3.powi(f.len() as i32)),
            q4m: col(&|f| f.q4.powi(f.len() as i32)),
            s3: [0.0; B],
            s4: [0.0; B],
            delay: vec![[0.0; B]; m.max(1)],
            pos: 0,
        })
    }
}

impl<const B: usize> LaneDsa<B> for RecursiveLanes<B> {
    #[inline(always)]
    fn old(&self) -> [f64; B] {
        self.delay[self.pos]
    }
    #[inline(always)]
    fn lane(&mut self, c: usize, u: f64, old: f64) -> f64 {
        self.s3[c] = self.q3[c] * self.s3[c] + u - self.q3m[c] * old;
        self.s4[c] = self.q4[c] * self.s4[c] + u - self.q4m[c] * old;
        self.amp[c] * (self.s4[c] - self.s3[c])
    }
    #[inline(always)]
    fn advance(&mut self, u: &[f64; B]) {
        self.delay[self.pos] = *u;
        self.pos += 1;
        if self.pos == self.delay.len() {
            self.pos = 0;
        }
    }
}

/// Untruncated recursion ([`RecursiveFir`] with `truncate = false`).
struct UntruncatedLanes<const B: usize> {
    amp: [f64; B],
    q3: [f64; B],
    q4: [f64; B],
    s3: [f64; B],
    s4: [f64; B],
}

impl<const B: usize> LaneDsa<B> for UntruncatedLanes<B> {
    #[inline(always)]
    fn old(&self) -> [f64; B] {
        [0.0; B]
    }
    #[inline(always)]
    fn lane(&mut self, c: usize, u: f64, _old: f64) -> f64 {
        self.s3[c] = self.q3[c] * self.s3[c] + u;
        self.s4[c] = self.q4[c] * self.s4[c] + u;
        self.amp[c] * (self.s4[c] - self.s3[c])
    }
    #[inline(always)]
    fn advance(&mut self, _u: &[f64; B]) {}
}

/// One filter per lane (direct FIR, or truncated recursions of different
/// lengths).
struct PerLane(Vec<AnyFilter>);

impl<const B: usize> LaneDsa<B> for PerLane {
    #[inline(always)]
    fn old(&self) -> [f64; B] {
        [0.0; B]
    }
    #[inline(always)]
    fn lane(&mut self, c: usize, u: f64, _old: f64) -> f64 {
        self.0[c].push(u)
    }
    #[inline(always)]
    fn advance(&mut self, _u: &[f64; B]) {}
}

/// Per-lane constants of the right-hand side and the sine rotation.
struct LaneConsts<const B: usize> {
    /// −K_r F_s
    bs: [f64; B],
    /// −(1−K_r)·gain
    ba: [f64; B],
    i_inv: [f64; B],
    inv_t: [f64; B],
    gamma: [f64; B],
    k_rot: [f64; B],
    viscous: [f64; B],
    w_s: [f64; B],
    /// sin/cos of one step's phase advance.
    rot_s: [f64; B],
    rot_c: [f64; B],
    /// sin/cos of the phase advance to each stage of the method.
    stage_s: [[f64; B]; 4],
    stage_c: [[f64; B]; 4],
}

/// Eq 4.2 for lane `c` at one stage: the held dSA force `hold`, the sine
/// of the stage time `sine`, state (x, v) → φ̈ (φ̇ is v itself).
#[inline(always)]
fn accel<const B: usize>(k: &LaneConsts<B>, c: usize, sine: f64, hold: f64, x: f64, v: f64) -> f64 {
    let net = k.bs[c] * sine + hold;
    k.i_inv[c] * (net * k.inv_t[c] - k.gamma[c] * v.abs() * v - k.k_rot[c] * x - k.viscous[c] * v)
}

// One step of lane `c` from (x0, v0) with the stage sines `sn` and the held
// dSA force: the stages and coefficients of `ode::euler_step`,
// `ode::ode3_step` and `ode::rk4_step`.

#[inline(always)]
fn euler_lane<const B: usize>(
    k: &LaneConsts<B>,
    c: usize,
    sn: &[f64; 4],
    hold: f64,
    x0: f64,
    v0: f64,
    dt: f64,
) -> (f64, f64) {
    let k1v = accel(k, c, sn[0], hold, x0, v0);
    (x0 + dt * v0, v0 + dt * k1v)
}

#[inline(always)]
fn ode3_lane<const B: usize>(
    k: &LaneConsts<B>,
    c: usize,
    sn: &[f64; 4],
    hold: f64,
    x0: f64,
    v0: f64,
    dt: f64,
) -> (f64, f64) {
    let (h1, h2) = (0.5 * dt, 0.75 * dt);
    let k1x = v0;
    let k1v = accel(k, c, sn[0], hold, x0, v0);
    let (tx, tv) = (x0 + h1 * k1x, v0 + h1 * k1v);
    let k2x = tv;
    let k2v = accel(k, c, sn[1], hold, tx, tv);
    let (tx, tv) = (x0 + h2 * k2x, v0 + h2 * k2v);
    let k3x = tv;
    let k3v = accel(k, c, sn[2], hold, tx, tv);
    (
        x0 + dt * (2.0 / 9.0 * k1x + 1.0 / 3.0 * k2x + 4.0 / 9.0 * k3x),
        v0 + dt * (2.0 / 9.0 * k1v + 1.0 / 3.0 * k2v + 4.0 / 9.0 * k3v),
    )
}

#[inline(always)]
fn rk4_lane<const B: usize>(
    k: &LaneConsts<B>,
    c: usize,
    sn: &[f64; 4],
    hold: f64,
    x0: f64,
    v0: f64,
    dt: f64,
) -> (f64, f64) {
    let h1 = 0.5 * dt;
    let k1x = v0;
    let k1v = accel(k, c, sn[0], hold, x0, v0);
    let (tx, tv) = (x0 + h1 * k1x, v0 + h1 * k1v);
    let k2x = tv;
    let k2v = accel(k, c, sn[1], hold, tx, tv);
    let (tx, tv) = (x0 + h1 * k2x, v0 + h1 * k2v);
    let k3x = tv;
    let k3v = accel(k, c, sn[2], hold, tx, tv);
    let (tx, tv) = (x0 + dt * k3x, v0 + dt * k3v);
    let k4x = tv;
    let k4v = accel(k, c, sn[3], hold, tx, tv);
    let h6 = dt / 6.0;
    (
        x0 + h6 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x),
        v0 + h6 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
    )
}

/// `METHOD` of [`sample_and_step`].
const EULER: u8 = 0;
const ODE3: u8 = 1;
const RK4: u8 = 2;

/// Rows φ, φ̇, dSA force, sine of one sample of every lane.
type Row<const B: usize> = [[f64; B]; 4];

/// One sample and one step of every lane, as one loop over the lanes (so it
/// is vectorised across them): filter input u → dSA force (held over the
/// step) → the sample's row → the method's step → the sine rotated by Δt.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn sample_and_step<const B: usize, const METHOD: u8, F: LaneDsa<B>>(
    k: &LaneConsts<B>,
    filter: &mut F,
    u: &[f64; B],
    x: &mut [f64; B],
    v: &mut [f64; B],
    sin_t: &mut [f64; B],
    cos_t: &mut [f64; B],
    row: &mut Row<B>,
    dt: f64,
) {
    let old = filter.old();
    for c in 0..B {
        let (x0, v0, s0, c0) = (x[c], v[c], sin_t[c], cos_t[c]);
        let z = filter.lane(c, u[c], old[c]);
        let hold = k.ba[c] * z;
        row[0][c] = x0;
        row[1][c] = v0;
        row[2][c] = hold;
        row[3][c] = s0;
        let sn: [f64; 4] = std::array::from_fn(|j| s0 * k.stage_c[j][c] + c0 * k.stage_s[j][c]);
        (x[c], v[c]) = match METHOD {
            EULER => euler_lane(k, c, &sn, hold, x0, v0, dt),
            ODE3 => ode3_lane(k, c, &sn, hold, x0, v0, dt),
            _ => rk4_lane(k, c, &sn, hold, x0, v0, dt),
        };
        sin_t[c] = s0 * k.rot_c[c] + c0 * k.rot_s[c];
        cos_t[c] = c0 * k.rot_c[c] - s0 * k.rot_s[c];
    }
    filter.advance(u);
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

/// The filter of every lane, by kind (each kind gets its own loop).
enum Filters<const B: usize> {
    Recursive(RecursiveLanes<B>),
    Untruncated(UntruncatedLanes<B>),
    PerLane(PerLane),
}

impl<const B: usize> Filters<B> {
    fn new(dsa: DsaImpl, firs: &[&FirKernel]) -> Self {
        let col =
            |g: &dyn Fn(&FirKernel) -> f64| -> [f64; B] { std::array::from_fn(|c| g(firs[c])) };
        match dsa {
            DsaImpl::Recursive => match RecursiveLanes::new(firs) {
                Some(r) => Filters::Recursive(r),
                None => Filters::PerLane(PerLane(
                    firs.iter()
                        .map(|f| AnyFilter::Recursive(RecursiveFir::new(f, true)))
                        .collect(),
                )),
            },
            DsaImpl::RecursiveUntruncated => Filters::Untruncated(UntruncatedLanes {
                amp: col(&|f| f.amp),
                q3: col(&|f| f.q3),
                q4: col(&|f| f.q4),
                s3: [0.0; B],
                s4: [0.0; B],
            }),
            DsaImpl::Fir => Filters::PerLane(PerLane(
                firs.iter()
                    .map(|f| AnyFilter::Direct(DirectFir::new(f)))
                    .collect(),
            )),
        }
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
