//! Series-elastic roboflapper (Ch1, Ch2): a position-controlled servo drives
//! the wing shaft through a silicone torsion spring; wing in water.
//!
//! Physics (all of it the twin's own, integrated with fixed-step RK4):
//! * servo: step/direction command quantised to the servo's input
//!   resolution, updated (zero-order hold) at each DAQ tick, smoothed by the
//!   drive's command filter, tracked by a saturating PID on the rotor inertia
//!   loaded by the spring torque (finite bandwidth);
//! * spring: [`crate::spring::SpringModel`] (structural hysteresis, stiffening);
//! * bearings: LuGre friction (Coulomb + stiction/Stribeck + presliding)
//!   plus viscous drag;
//! * fluid: quadratic drag split into an instantaneous part and a part that
//!   follows the velocity with a wake/circulation lag, with a drag
//!   coefficient that depends on the Reynolds number and on the stroke
//!   amplitude in chords (Keulegan–Carpenter-like), constant added mass, and
//!   an optional cross-flow jet that acts on part of the stroke;
//! * sensing: two 4096-CPR quadrature encoders (motor, wing) with read-head
//!   noise, sampled by a DAQ with timing jitter.
use std::f64::consts::{FRAC_PI_2, TAU};

use crate::daq::{Encoder, Rhs, hermite, rk4_with, sample_times};
use crate::friction::bristle_rate;
use crate::protocol::{Protocol, ProtocolError};
use crate::rng::Rng;
use crate::spring::{NB, SpringModel};
use crate::twins::water::Water;

/// Twin parameters this kind needs in `[twin]`.
pub const PARAMS: &[&str] = &[
    "drag_coefficient_gamma",
    "added_mass",
    "encoder_cpr",
    "wing_span",
    "wing_chord",
    "servo_inertia",
    "servo_bandwidth_hz",
    "servo_damping_ratio",
    "servo_integral_hz",
    "servo_torque_limit",
    "servo_steps_per_rev",
    "servo_smoothing_hz",
    "servo_viscous",
    "coulomb_torque",
    "stiction_ratio",
    "stribeck_velocity",
    "presliding_angle",
    "bearing_viscous",
    "spring_loss_factor",
    "spring_stiffening",
    "wake_lag",
    "wake_fraction",
    "water_viscosity",
    "drag_re_exponent",
    "drag_re_ref",
    "drag_kc_coeff",
    "drag_kc_ref",
    "amplitude_filter",
    "jet_torque",
    "jet_center_deg",
    "jet_width_deg",
    "encoder_noise_counts",
    "daq_jitter",
    "daq_tick_ns",
    "sim_dt",
    "trial_viscosity_cv",
    "trial_stiffness_cv",
    "trial_friction_cv",
];

/// The rig in one configuration (spring, inertia) for one trial.
#[derive(Debug, Clone)]
pub struct Rig {
    pub gamma: f64,
    pub added_mass: f64,
    /// Total inertia I_t (system + added mass), kg m².
    pub inertia_total: f64,
    pub spring: SpringModel,
    pub cpr: u32,
    pub span: f64,
    pub chord: f64,
    pub i_m: f64,
    pub kp: f64,
    pub kd: f64,
    pub ki: f64,
    pub t_max: f64,
    pub steps_per_rev: f64,
    pub w_r: f64,
    pub b_m: f64,
    pub t_c: f64,
    pub t_s: f64,
    pub v_s: f64,
    pub sigma0: f64,
    pub sigma1: f64,
    pub b_v: f64,
    pub water: Water,
    pub jet_v: f64,
    pub jet_c: f64,
    pub jet_w: f64,
    pub enc_noise: f64,
    pub jitter: f64,
    pub tick_ns: u64,
    pub dt: f64,
}

impl Rig {
    /// Builds the rig from the protocol's twin table. With `rng`, applies the
    /// per-trial variations (water temperature, spring temperature, bearing
    /// state); without, the nominal rig (used by the calibration program).
    /// `spring` names the mounted spring (its viscous part may be its own,
    /// see [`super::spring_tester::spring_viscous`]).
    pub fn new(
        p: &Protocol,
        spring: &str,
        k_s: f64,
        inertia_total: f64,
        rng: Option<&mut Rng>,
    ) -> Result<Rig, ProtocolError> {
        let g = |k: &str| p.param(k);
        let (cv_nu, cv_k, cv_f) = (
            g("trial_viscosity_cv")?,
            g("trial_stiffness_cv")?,
            g("trial_friction_cv")?,
        );
        let (m_nu, m_k, m_f) = match rng {
            Some(r) => (r.vary(1.0, cv_nu), r.vary(1.0, cv_k), r.vary(1.0, cv_f)),
            None => (1.0, 1.0, 1.0),
        };
        let gamma = g("drag_coefficient_gamma")?;
        let added_mass = g("added_mass")?;
        let i_m = g("servo_inertia")?;
        let wn = TAU * g("servo_bandwidth_hz")?;
        let zeta = g("servo_damping_ratio")?;
        let kp = i_m * wn * wn;
        let i_wing = (inertia_total - added_mass).max(1e-6);
        let t_c = g("coulomb_torque")? * m_f;
        let presl = g("presliding_angle")?;
        let sigma0 = t_c / presl;
        let jet_torque = g("jet_torque")?;
        Ok(Rig {
            gamma,
            added_mass,
            inertia_total,
            spring: SpringModel::new(
                k_s * m_k,
                g("spring_loss_factor")?,
                g("spring_stiffening")?,
                super::spring_tester::spring_viscous(p, spring)?,
            ),
            cpr: g("encoder_cpr")? as u32,
            span: g("wing_span")?,
            chord: g("wing_chord")?,
            i_m,
            kp,
            kd: 2.0 * zeta * (kp * i_m).sqrt(),
            ki: kp * TAU * g("servo_integral_hz")?,
            t_max: g("servo_torque_limit")?,
            steps_per_rev: g("servo_steps_per_rev")?,
            w_r: TAU * g("servo_smoothing_hz")?,
            b_m: g("servo_viscous")?,
            t_c,
            t_s: t_c * g("stiction_ratio")?,
            v_s: g("stribeck_velocity")?,
            sigma0,
            sigma1: 0.5 * 2.0 * (sigma0 * i_wing).sqrt(),
            b_v: g("bearing_viscous")?,
            water: Water::new(p, m_nu)?,
            jet_v: (jet_torque / gamma).sqrt(),
            jet_c: g("jet_center_deg")?.to_radians(),
            jet_w: g("jet_width_deg")?.to_radians(),
            enc_noise: g("encoder_noise_counts")?,
            jitter: g("daq_jitter")?,
            tick_ns: g("daq_tick_ns")? as u64,
            dt: g("sim_dt")?,
        })
    }
}

/// What the DAQ commands.
#[derive(Debug, Clone)]
pub struct Drive {
    /// Motor amplitude, rad.
    pub phi0: f64,
    pub f_hz: f64,
    /// (time, factor): multiply the amplitude by `factor` from `time` on.
    pub step: Option<(f64, f64)>,
    /// Cross-flow pump on.
    pub jet: bool,
}

impl Drive {
    fn command(&self, t: f64) -> f64 {
        let a = match self.step {
            Some((ts, fac)) if t >= ts => self.phi0 * fac,
            _ => self.phi0,
        };
        a * (TAU * self.f_hz * t).sin()
    }
}

/// Logged output of one run.
pub struct Output {
    pub time_ns: Vec<u64>,
    pub motor_counts: Vec<i32>,
    pub wing_counts: Vec<i32>,
    /// True wing angle at the samples (for the calibration program only).
    pub wing_true: Vec<f64>,
}

const N: usize = 10 + NB;

/// The rig's equations of motion during one integrator step (command and
/// drag multiplier held over the step).
struct SeriesRhs<'a> {
    rig: &'a Rig,
    drive: &'a Drive,
    cmd: f64,
    gam: f64,
    i_w: f64,
}

impl Rhs<N> for SeriesRhs<'_> {
    #[inline(always)]
    fn eval(&mut self, _t: f64, s: &[f64; N], d: &mut [f64; N]) {
        let (rig, drive) = (self.rig, self.drive);
        let (r, rd, phi, phid, ie, th, thd, z, wf, a) =
            (s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8], s[9]);
        // drive command filter
        d[0] = rd;
        d[1] = rig.w_r * rig.w_r * (self.cmd - r) - 2.0 * rig.w_r * rd;
        // servo PID with saturation and anti-windup
        let e = r - phi;
        let u_raw = rig.kp * e + rig.ki * ie + rig.kd * (rd - phid);
        let u = u_raw.clamp(-rig.t_max, rig.t_max);
        d[4] = if u != u_raw && u_raw.signum() == e.signum() {
            0.0
        } else {
            e
        };
        // spring
        let tw = phi - th;
        let twd = phid - thd;
        let ts_ = rig.spring.torque(tw, twd, &s[10..]);
        rig.spring.rates(tw, &s[10..], &mut d[10..]);
        d[2] = phid;
        d[3] = (u - ts_ - rig.b_m * phid) / rig.i_m;
        // bearing friction (LuGre)
        let g = rig.t_c + (rig.t_s - rig.t_c) * exp_or_zero(-(thd / rig.v_s).powi(2));
        let zd = bristle_rate(thd, z, g, rig.sigma0);
        let tf = rig.sigma0 * z + rig.sigma1 * zd + rig.b_v * thd;
        d[7] = zd;
        // fluid
        let vj = if drive.jet {
            let q = (th - rig.jet_c) / rig.jet_w;
            rig.jet_v * (-0.5 * q * q).exp()
        } else {
            0.0
        };
        let u_i = thd - vj;
        let u_l = wf - vj;
        let ta = self.gam
            * ((1.0 - rig.water.alpha_w) * u_i.abs() * u_i + rig.water.alpha_w * u_l.abs() * u_l);
        d[8] = (thd - wf) / rig.water.tau_w;
        d[9] = (FRAC_PI_2 * th.abs() - a) / rig.water.tau_a;
        d[5] = thd;
        d[6] = (ts_ - ta - tf) / self.i_w;
    }
}

/// Below this argument `exp` is exactly zero in double precision: e^-746 is
/// about 2^-1076.2, under half the smallest subnormal (2^-1075), and glibc's
/// exp (documented error < 0.51 ulp, subnormal results included; below -1024
/// it returns the underflow value 0 outright) rounds it to +0. The test
/// `exact_shortcuts` checks this ulp by ulp below the threshold.
pub const EXP_ZERO_BELOW: f64 = -746.0;

/// `x.exp()`, skipping the call where it underflows to exactly +0 (the
/// Stribeck term at wing speeds beyond ~30 Stribeck velocities, i.e. most
/// of a stroke, where libm takes its slow underflow path): bit-identical to
/// `x.exp()` for every `x`, NaN included.
#[inline]
pub fn exp_or_zero(x: f64) -> f64 {
    if x < EXP_ZERO_BELOW { 0.0 } else { x.exp() }
}

/// Reynolds-number drag multiplier `ratio^e` (ratio = Re_ref/Re), clamped to
/// [0.85, 1.5]. About a third of the steps of the Ch1 sweep sit on the lower
/// clamp (fast strokes); there the `powf` call is skipped. Bit-identical to
/// `ratio.powf(e).clamp(0.85, 1.5)`: the skip needs `0 <= ratio <
/// 0.85^(1/e) (1 - 1e-6)`, where the true power is below 0.85 (1 - 1e-6 e),
/// some 10^6 ulp under 0.85 for `e >= 1e-3`, so libm's pow (error < 1 ulp)
/// gives a value the clamp maps to 0.85 anyway.
#[derive(Debug, Clone, Copy)]
pub struct ReFactor {
    exp: f64,
    /// Ratios below this (and >= 0) give exactly the lower clamp.
    lo_ratio: f64,
}

impl ReFactor {
    pub const LO: f64 = 0.85;
    pub const HI: f64 = 1.5;

    pub fn new(exp: f64) -> Self {
        let lo_ratio = if exp.is_finite() && exp >= 1e-3 {
            Self::LO.powf(1.0 / exp) * (1.0 - 1e-6)
        } else {
            f64::NEG_INFINITY
        };
        ReFactor { exp, lo_ratio }
    }

    #[inline]
    pub fn eval(&self, ratio: f64) -> f64 {
        if ratio >= 0.0 && ratio < self.lo_ratio {
            Self::LO
        } else {
            ratio.powf(self.exp).clamp(Self::LO, Self::HI)
        }
    }
}

/// Runs the rig: from rest, `duration` seconds, sampled at `rate_hz`.
/// `rng = None` gives a noise-free, jitter-free run.
pub fn simulate(
    rig: &Rig,
    drive: &Drive,
    duration: f64,
    rate_hz: f64,
    rng: Option<&mut Rng>,
) -> Output {
    simulate_accounted(rig, drive, duration, rate_hz, rng, None).0
}

/// The rig's own energy and motion account over a window of a run (the
/// twin's truth of what the Ch1 analysis estimates), integrated on the
/// integrator's steps (rectangle rule on the step starts of the window).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Account {
    /// Window actually accounted, s.
    pub from_s: f64,
    pub to_s: f64,
    /// ∫ T_fluid θ̇ dt: work the wing does on the water (drag, wake, jet).
    pub w_fluid: f64,
    /// ∫ max(T_spring φ̇, 0) dt: the motor's rectified work into the spring.
    pub w_motor_rectified: f64,
    /// ∫ T_spring φ̇ dt.
    pub w_motor_net: f64,
    /// ∫ T_friction θ̇ dt (bearings).
    pub w_friction: f64,
    /// Fourier sums of the true wing and motor angles at the drive
    /// frequency: (Σ x sin ωt, Σ x cos ωt, count).
    pub wing_sc: (f64, f64),
    pub motor_sc: (f64, f64),
    pub count: usize,
    /// Drive frequency, Hz.
    pub f_hz: f64,
}

impl Account {
    /// Amplitude of the fundamental of (Σ sin, Σ cos) over `count` samples.
    fn amp(&self, sc: (f64, f64)) -> f64 {
        2.0 * (sc.0 * sc.0 + sc.1 * sc.1).sqrt() / self.count as f64
    }
    /// Fundamental amplitude of the true wing angle, rad.
    pub fn wing_amplitude(&self) -> f64 {
        self.amp(self.wing_sc)
    }
    /// Fundamental amplitude of the true motor angle, rad.
    pub fn motor_amplitude(&self) -> f64 {
        self.amp(self.motor_sc)
    }
    /// Dynamic efficiency W_aero / W_tot (Eq 1.21) of the rig itself.
    pub fn dynamic_efficiency(&self) -> f64 {
        self.w_fluid / self.w_motor_rectified
    }
}

/// [`simulate`], also accounting the window `[from, from + whole periods]`
/// (`window = Some((from_s, to_s))`, shortened to whole drive periods).
pub fn simulate_accounted(
    rig: &Rig,
    drive: &Drive,
    duration: f64,
    rate_hz: f64,
    mut rng: Option<&mut Rng>,
    window: Option<(f64, f64)>,
) -> (Output, Option<Account>) {
    let mut acc = window.map(|(a, b)| {
        let periods = ((b - a) * drive.f_hz).floor();
        Account {
            from_s: a,
            to_s: a + periods / drive.f_hz,
            f_hz: drive.f_hz,
            ..Default::default()
        }
    });
    let (mut r_time, mut r_menc, mut r_wenc) = match rng.as_deref_mut() {
        Some(r) => (
            r.fork("daq"),
            r.fork("motor_encoder"),
            r.fork("wing_encoder"),
        ),
        None => (Rng::from_seed(0), Rng::from_seed(1), Rng::from_seed(2)),
    };
    let noisy = rng.is_some();
    let jitter = if noisy { rig.jitter } else { 0.0 };
    let (ts, time_ns) = sample_times(rate_hz, duration, jitter, rig.tick_ns, &mut r_time);
    let menc = Encoder::new(
        rig.cpr,
        if noisy { rig.enc_noise } else { 0.0 },
        &mut r_menc,
    );
    let wenc = Encoder::new(
        rig.cpr,
        if noisy { rig.enc_noise } else { 0.0 },
        &mut r_wenc,
    );
    let n = ts.len();
    let mut out = Output {
        time_ns,
        motor_counts: Vec::with_capacity(n),
        wing_counts: Vec::with_capacity(n),
        wing_true: Vec::with_capacity(n),
    };
    let step_rad = TAU / rig.steps_per_rev;
    let i_w = rig.inertia_total; // wing + added mass
    let r2 = 0.6 * rig.span;
    let re_factor = ReFactor::new(rig.water.re_exp);
    let mut cmd = 0.0;
    let mut next_tick = 0usize; // next DAQ tick at which the command updates
    let mut x = [0.0f64; N];
    let mut t = 0.0;
    let h = rig.dt;
    let mut k = 0usize; // next sample to emit
    let dt_nom = 1.0 / rate_hz;
    while k < n {
        // Command update at DAQ ticks (value computed at the nominal time).
        while next_tick < n && ts[next_tick] <= t + 0.5 * h {
            let c = drive.command(next_tick as f64 * dt_nom);
            cmd = (c / step_rad).round() * step_rad;
            next_tick += 1;
        }
        // Drag-coefficient multipliers (Reynolds number, stroke amplitude in
        // chords) change slowly: evaluated once per step.
        let gam = {
            let vj = if drive.jet {
                let q = (x[5] - rig.jet_c) / rig.jet_w;
                rig.jet_v * (-0.5 * q * q).exp()
            } else {
                0.0
            };
            let re = ((x[6] - vj).abs() * rig.span * rig.chord / rig.water.nu).max(50.0);
            let m_re = re_factor.eval(rig.water.re_ref / re);
            let kc = (2.0 * x[9] * r2 / rig.chord).max(0.3);
            let m_kc = (1.0 + rig.water.kc_c / kc) / (1.0 + rig.water.kc_c / rig.water.kc_ref);
            rig.gamma * m_re * m_kc
        };
        if let Some(a) = acc.as_mut() {
            if t >= a.from_s - 1e-12 && t < a.to_s - 1e-12 {
                account_step(a, rig, drive, &x, t, h, gam);
            }
        }
        let x1 = rk4_with(
            &x,
            t,
            h,
            &mut SeriesRhs {
                rig,
                drive,
                cmd,
                gam,
                i_w,
            },
        );
        let t1 = t + h;
        while k < n && ts[k] <= t1 {
            let s = ((ts[k] - t) / h).clamp(0.0, 1.0);
            let phi = hermite(x[2], x[3], x1[2], x1[3], h, s);
            let th = hermite(x[5], x[6], x1[5], x1[6], h, s);
            out.motor_counts.push(menc.count(phi, &mut r_menc));
            out.wing_counts.push(wenc.count(th, &mut r_wenc));
            out.wing_true.push(th);
            k += 1;
        }
        x = x1;
        t = t1;
    }
    (out, acc)
}

/// Adds one integrator step's powers (at the step's start state) and
/// Fourier terms to the account; the torques are those of [`SeriesRhs`].
fn account_step(a: &mut Account, rig: &Rig, drive: &Drive, s: &[f64; N], t: f64, h: f64, gam: f64) {
    let (phi, phid, th, thd, z, wf) = (s[2], s[3], s[5], s[6], s[7], s[8]);
    let ts_ = rig.spring.torque(phi - th, phid - thd, &s[10..]);
    let g = rig.t_c + (rig.t_s - rig.t_c) * exp_or_zero(-(thd / rig.v_s).powi(2));
    let zd = bristle_rate(thd, z, g, rig.sigma0);
    let tf = rig.sigma0 * z + rig.sigma1 * zd + rig.b_v * thd;
    let vj = if drive.jet {
        let q = (th - rig.jet_c) / rig.jet_w;
        rig.jet_v * (-0.5 * q * q).exp()
    } else {
        0.0
    };
    let (u_i, u_l) = (thd - vj, wf - vj);
    let ta =
        gam * ((1.0 - rig.water.alpha_w) * u_i.abs() * u_i + rig.water.alpha_w * u_l.abs() * u_l);
    let pm = ts_ * phid;
    a.w_fluid += ta * thd * h;
    a.w_motor_net += pm * h;
    a.w_motor_rectified += pm.max(0.0) * h;
    a.w_friction += tf * thd * h;
    let (sn, cs) = (TAU * drive.f_hz * t).sin_cos();
    a.wing_sc.0 += th * sn;
    a.wing_sc.1 += th * cs;
    a.motor_sc.0 += phi * sn;
    a.motor_sc.1 += phi * cs;
    a.count += 1;
}

/// Steady wing amplitude (half peak-to-peak) over the last `periods`.
pub fn steady_amplitude(out: &Output, rate_hz: f64, f_hz: f64, periods: f64) -> f64 {
    let n = out.wing_true.len();
    let m = ((periods / f_hz) * rate_hz) as usize;
    let s = &out.wing_true[n.saturating_sub(m)..];
    let (lo, hi) = s
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    0.5 * (hi - lo)
}

/// The calibration program (E2.0): iterates the input amplitude on the
/// nominal rig until the steady wing amplitude matches `target` (rad).
/// Returns (motor amplitude, achieved wing amplitude, iterations).
pub fn calibrate(
    rig: &Rig,
    f_hz: f64,
    target: f64,
    periods: f64,
    tol: f64,
    max_iter: usize,
) -> (f64, f64, usize) {
    let rate = 200.0 * f_hz;
    let run = |phi0: f64| {
        let d = Drive {
            phi0,
            f_hz,
            step: None,
            jet: false,
        };
        let o = simulate(rig, &d, periods / f_hz, rate, None);
        steady_amplitude(&o, rate, f_hz, 5.0)
    };
    // First guess from the linear series resonance gain of the nominal rig.
    let mut x0 = target * 0.5;
    let mut y0 = run(x0) - target;
    let mut x1 = target;
    let mut y1 = run(x1) - target;
    let mut it = 2;
    while it < max_iter && y1.abs() > tol {
        let slope = (y1 - y0) / (x1 - x0);
        let x2 = if slope.abs() > 1e-9 {
            (x1 - y1 / slope).clamp(0.05 * target, 4.0 * target)
        } else {
            x1 * 1.2
        };
        x0 = x1;
        y0 = y1;
        x1 = x2;
        y1 = run(x1) - target;
        it += 1;
    }
    (x1, y1 + target, it)
}

/// Length of a noise-free run that measures the rig's steady gain at one
/// frequency (s), and the start of its window: transients of Q ≲ 5 at
/// ≥ 0.5 Hz and the spring's slowest branch (1 s) have decayed by then.
pub const GAIN_RUN_S: f64 = 12.0;
pub const GAIN_FROM_S: f64 = 6.0;

/// Kinematic gain θ0/φ0 (fundamentals of the true wing and motor angles) of
/// the noise-free rig driven at `phi0` (rad) and `f_hz`.
pub fn steady_gain(rig: &Rig, phi0: f64, f_hz: f64) -> f64 {
    let d = Drive {
        phi0,
        f_hz,
        step: None,
        jet: false,
    };
    let (_, acc) = simulate_accounted(
        rig,
        &d,
        GAIN_RUN_S,
        1000.0,
        None,
        Some((GAIN_FROM_S, GAIN_RUN_S)),
    );
    acc.map_or(f64::NAN, |a| a.wing_amplitude() / a.motor_amplitude())
}

/// The resonance of a gain curve as §1.3.3 defines it, on the curve itself
/// rather than on tested points: the peak frequency f_r (golden-section
/// search around the largest of `scan`), and `Q = f_r / Δf` with Δf the
/// width where the gain is 1/√2 of its peak (half power), each crossing
/// bisected between two scanned frequencies. `None` when the peak or a
/// crossing is not bracketed by `scan` (sorted frequencies, Hz).
pub fn half_power_q(gain: &dyn Fn(f64) -> f64, scan: &[f64]) -> Option<(f64, f64)> {
    if scan.len() < 3 {
        return None;
    }
    let g: Vec<f64> = scan.iter().map(|&f| gain(f)).collect();
    let i = (0..g.len()).max_by(|&a, &b| g[a].total_cmp(&g[b]))?;
    if i == 0 || i == g.len() - 1 {
        return None;
    }
    // golden section on [f_{i-1}, f_{i+1}]
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (scan[i - 1], scan[i + 1]);
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    let (mut gc, mut gd) = (gain(c), gain(d));
    for _ in 0..14 {
        if gc > gd {
            b = d;
            d = c;
            gd = gc;
            c = b - r * (b - a);
            gc = gain(c);
        } else {
            a = c;
            c = d;
            gc = gd;
            d = a + r * (b - a);
            gd = gain(d);
        }
    }
    let (f_r, g_pk) = if gc > gd { (c, gc) } else { (d, gd) };
    let g_pk = g_pk.max(g[i]);
    let level = g_pk * std::f64::consts::FRAC_1_SQRT_2;
    let cross = |mut lo: f64, mut hi: f64, rising: bool| {
        // invariant: below the level at `lo` if rising, else at `hi`
        for _ in 0..12 {
            let m = 0.5 * (lo + hi);
            if (gain(m) < level) == rising {
                lo = m;
            } else {
                hi = m;
            }
        }
        0.5 * (lo + hi)
    };
    let lo = (0..i).rev().find(|&j| g[j] < level)?;
    let hi = (i + 1..g.len()).find(|&j| g[j] < level)?;
    let f_lo = cross(scan[lo], scan[lo + 1], true);
    let f_hi = cross(scan[hi - 1], scan[hi], false);
    Some((f_r, f_r / (f_hi - f_lo)))
}

#[cfg(test)]
mod resonance_tests {
    use super::half_power_q;

    /// A linear oscillator's gain 1/√((1 − r²)² + (r/Q)²): its half-power
    /// width is found where |G|² halves, closed form
    /// r² = s* ± √(s*² − 1 + 2(1/Q² − 1/(4Q⁴))), s* = 1 − 1/(2Q²).
    #[test]
    fn half_power_q_of_a_linear_oscillator() {
        for q in [1.5, 3.0, 10.0] {
            let f_n = 2.0;
            let gain = move |f: f64| {
                let r: f64 = f / f_n;
                1.0 / ((1.0 - r * r).powi(2) + (r / q).powi(2)).sqrt()
            };
            let scan: Vec<f64> = (0..19).map(|i| 0.5 + 0.2 * i as f64).collect();
            let (f_r, got) = half_power_q(&gain, &scan).unwrap();
            let s = 1.0 - 1.0 / (2.0 * q * q);
            let m: f64 = 1.0 / (q * q) - 1.0 / (4.0 * q.powi(4));
            let disc = (s * s - 1.0 + 2.0 * m).sqrt();
            let want = s.sqrt() / ((s + disc).sqrt() - (s - disc).sqrt());
            assert!(
                (f_r / (f_n * s.sqrt()) - 1.0).abs() < 1e-4,
                "Q {q}: f_r {f_r}"
            );
            assert!((got / want - 1.0).abs() < 1e-3, "Q {q}: {got} vs {want}");
        }
        // a peak at the edge of the scan is not bracketed
        let rising = |f: f64| f;
        assert!(half_power_q(&rising, &[1.0, 2.0, 3.0]).is_none());
    }
}
