//! Torques from measured kinematics (Eq 1.17–1.20) and dynamic efficiency
//! with rectified motor work (Eq 1.21–1.23).
//!
//! Sign convention: every torque is the torque acting **on the wing**. The
//! spring transmits the motor's torque, so the motor torque on the wing is
//! `T_motor = k_s(φ − θ)` (Eq 1.19 writes `T_elast = −T_motor = k_s(φ − θ)`,
//! i.e. the same magnitude with the spring's reaction sign).
//!
//! Eq 1.20 is printed `(k_sγ/ω)(φ(t) − θ̇(t))`; Eq 1.5 defines the series
//! spring's rate as `β̇ = φ̇ − θ̇`, which is used here (§X.28).
//!
//! Work: Eq 1.22–1.23 integrate over `dθ` from −θ0 to θ0 (one half-stroke,
//! θ̇ > 0). Over whole cycles this is generalised to time integrals of power:
//! `W_aero = ∫ T_aero θ̇ dt`, `W_tot = ∫ R(T_motor v) dt` with the
//! rectification `R(x) = max(x, 0)` and `v = φ̇` (the motor's own velocity,
//! default) or `v = θ̇` (Eq 1.23 as printed, `dθ`). On a half-stroke with
//! θ̇ > 0 the `v = θ̇` form equals Eq 1.23 exactly.
//!
//! Why the default is `φ̇`: for a lossless series spring-wing moving as
//! `θ0 sin ωt` at the resonance of Eq A.15 (K̂ = √(1 + 4/N²)), the actuator
//! power `T_motor φ̇` is never negative (App A.5), so `η = 1`, as the text
//! states for γ = 0 (§1.5.3). With `dθ` the rectified integral also counts
//! the positive half of the inertial power and gives η < 1 even then:
//! 0.880, 0.574, 0.408, 0.233 at N = 1, 3, 5, 10 (closed form
//! `∫|cos|³ / ∫ max(|cos|cos² − N sin cos, 0)` over a cycle).

use serde::{Deserialize, Serialize};

use crate::{MetricError, check_len};

/// Mechanical parameters of the series spring-wing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SeriesParams {
    /// Total inertia I_t (kg m²).
    pub inertia: f64,
    /// Drag-torque coefficient Γ (kg m²).
    pub drag_coefficient: f64,
    /// Series stiffness k_s (N m/rad).
    pub stiffness: f64,
    /// Structural loss factor γ.
    pub loss_factor: f64,
}

/// Torque time series on the wing (N m).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Torques {
    /// `Γ|θ̇|θ̇` (Eq 1.17).
    pub aero: Vec<f64>,
    /// `I θ̈` (Eq 1.18).
    pub inertial: Vec<f64>,
    /// `k_s(φ − θ)` (Eq 1.19) — the motor torque transmitted to the wing.
    pub elastic: Vec<f64>,
    /// `(k_sγ/ω)(φ̇ − θ̇)` (Eq 1.20 corrected).
    pub damping: Vec<f64>,
}

/// Torques from filtered wing angle θ, its derivatives, motor angle φ and
/// its derivative, at driving angular frequency `omega`.
pub fn torques(
    theta: &[f64],
    theta_dot: &[f64],
    theta_ddot: &[f64],
    phi: &[f64],
    phi_dot: &[f64],
    omega: f64,
    p: &SeriesParams,
) -> Result<Torques, MetricError> {
    let n = theta.len();
    for l in [theta_dot.len(), theta_ddot.len(), phi.len(), phi_dot.len()] {
        check_len(n, l)?;
    }
    let c = p.stiffness * p.loss_factor / omega;
    Ok(Torques {
        aero: theta_dot
            .iter()
            .map(|v| p.drag_coefficient * v.abs() * v)
            .collect(),
        inertial: theta_ddot.iter().map(|a| p.inertia * a).collect(),
        elastic: phi
            .iter()
            .zip(theta)
            .map(|(f, t)| p.stiffness * (f - t))
            .collect(),
        damping: phi_dot
            .iter()
            .zip(theta_dot)
            .map(|(f, t)| c * (f - t))
            .collect(),
    })
}

/// Velocity that multiplies the motor torque in the motor work.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum WorkVariable {
    /// `dθ`, as Eq 1.23 is printed.
    Wing,
    /// `dφ`, the motor's displacement (default; see the module docs).
    #[default]
    Motor,
}

/// Where the aerodynamic work comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum AeroWork {
    /// `∫ Γ|θ̇|θ̇ θ̇ dt` with the model's Γ (Eq 1.17, 1.22). If the rig's
    /// real drag is below the model's (Re, stroke amplitude, wake), this
    /// exceeds what the motor delivers and η comes out above 1.
    QuasiSteady,
    /// Inverse dynamics (default): the torque the water takes from the wing
    /// is what the spring delivers minus the wing's inertial torque,
    /// `T_aero = T_motor − I θ̈` (Eq 1.2 solved for T_aero), so
    /// `W_aero = ∫ (T_motor − I θ̈) θ̇ dt`. Over whole steady cycles this is
    /// the motor's net work less the spring's own loss; it needs no drag
    /// model and cannot exceed the rectified motor work, so η ≤ 1. (Bearing
    /// friction is counted with the water.)
    #[default]
    InverseDynamics,
    /// Inverse dynamics less the bearings' dry friction (default). The
    /// dissipative torque on the wing, `T_d = T_motor − I θ̈`, is the
    /// water's and the bearings'. Dry (Coulomb) friction does not depend on
    /// speed, the water's drag grows with its square, so the least-squares
    /// fit `T_d ≈ a |θ̇|θ̇ + b sgn θ̇` over the window tells them apart;
    /// `W_aero = ∫ T_d θ̇ dt − b ∫ |θ̇| dt` (b ≥ 0). At low frequency and
    /// amplitude the bearings take as much as the water and counting them
    /// with it nearly doubles η. Not the default: it holds only if the
    /// water's torque is exactly quadratic in the speed. On the virtual
    /// rig, whose drag coefficient varies with Reynolds number and stroke
    /// amplitude and lags with the wake, the fit read part of the drag as
    /// dry friction (η 7 % low in the median, 25 % at 4 Hz, where the
    /// drag's third harmonic is above the 10 Hz filter and the two columns
    /// become nearly collinear).
    InverseDynamicsLessFriction,
}

/// Options of [`dynamic_efficiency`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EfficiencyOptions {
    pub work_variable: WorkVariable,
    /// Add the structural damping torque to the transmitted motor torque
    /// (the text uses `T_motor = −T_elast` only; the spring transmits both,
    /// so this is the default).
    pub include_damping: bool,
    pub aero: AeroWork,
}

impl Default for EfficiencyOptions {
    fn default() -> Self {
        Self {
            work_variable: WorkVariable::Motor,
            include_damping: true,
            aero: AeroWork::InverseDynamics,
        }
    }
}

/// Works over the analysed window (J) and the dynamic efficiency.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Efficiency {
    /// `∫ T_aero θ̇ dt` (Eq 1.22).
    pub w_aero: f64,
    /// `∫ R(T_motor v) dt` (Eq 1.23).
    pub w_total: f64,
    /// `∫ T_motor v dt` without rectification.
    pub w_motor_net: f64,
    /// `∫ T_inert θ̇ dt` (≈ 0 over whole cycles).
    pub w_inertial: f64,
    /// `η = W_aero/W_tot` (Eq 1.21).
    pub eta: f64,
    /// Dry-friction torque of the bearings separated from the water's
    /// (N m; 0 unless [`AeroWork::InverseDynamicsLessFriction`]).
    pub coulomb_torque: f64,
}

fn trapz(y: &[f64], dt: f64) -> f64 {
    if y.len() < 2 {
        return 0.0;
    }
    dt * (y.iter().sum::<f64>() - 0.5 * (y[0] + y[y.len() - 1]))
}

/// The two columns of the dry-friction fit for velocity `v`: `|v|v` and
/// `sgn v`.
pub fn friction_basis(v: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let sgn = |x: f64| {
        if x > 0.0 {
            1.0
        } else if x < 0.0 {
            -1.0
        } else {
            0.0
        }
    };
    (
        v.iter().map(|x| x.abs() * x).collect(),
        v.iter().map(|&x| sgn(x)).collect(),
    )
}

/// Least-squares `T ≈ a q + b c` over the columns `q` (the water's `|v|v`)
/// and `c` (`sgn v`): returns `b`, the speed-independent (dry-friction)
/// part, clamped at 0 (friction only dissipates); 0 when the two columns
/// cannot be told apart.
pub fn coulomb_part(torque: &[f64], q: &[f64], c: &[f64]) -> f64 {
    let (mut s11, mut s12, mut s22, mut y1, mut y2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for ((&t, &q), &c) in torque.iter().zip(q).zip(c) {
        s11 += q * q;
        s12 += q * c;
        s22 += c * c;
        y1 += q * t;
        y2 += c * t;
    }
    let det = s11 * s22 - s12 * s12;
    if !(det > 1e-9 * s11 * s22) {
        return 0.0;
    }
    ((s11 * y2 - s12 * y1) / det).max(0.0)
}

/// Dynamic efficiency over uniformly sampled data (rate `fs`); pass a window
/// of whole cycles (see [`whole_cycles`]).
pub fn dynamic_efficiency(
    t: &Torques,
    theta_dot: &[f64],
    phi_dot: &[f64],
    fs: f64,
    opts: &EfficiencyOptions,
) -> Result<Efficiency, MetricError> {
    let (q, c) = friction_basis(theta_dot);
    dynamic_efficiency_with_basis(t, theta_dot, phi_dot, fs, opts, (&q, &c))
}

/// [`dynamic_efficiency`] with the dry-friction fit's columns given
/// (`|θ̇|θ̇` and `sgn θ̇`, see [`friction_basis`]). The torques come from
/// low-passed kinematics, which also low-passes the torque's harmonics;
/// the columns must pass through the same filter, or the filter's cut of
/// the drag's third harmonic reads as dry friction.
pub fn dynamic_efficiency_with_basis(
    t: &Torques,
    theta_dot: &[f64],
    phi_dot: &[f64],
    fs: f64,
    opts: &EfficiencyOptions,
    basis: (&[f64], &[f64]),
) -> Result<Efficiency, MetricError> {
    let n = theta_dot.len();
    check_len(n, basis.0.len())?;
    check_len(n, basis.1.len())?;
    for l in [
        phi_dot.len(),
        t.aero.len(),
        t.elastic.len(),
        t.damping.len(),
        t.inertial.len(),
    ] {
        check_len(n, l)?;
    }
    if n < 2 {
        return Err(MetricError::TooFewPoints { needed: 2, got: n });
    }
    let dt = 1.0 / fs;
    let v = match opts.work_variable {
        WorkVariable::Wing => theta_dot,
        WorkVariable::Motor => phi_dot,
    };
    let motor: Vec<f64> = (0..n)
        .map(|i| {
            t.elastic[i]
                + if opts.include_damping {
                    t.damping[i]
                } else {
                    0.0
                }
        })
        .collect();
    let dissipative: Vec<f64> = (0..n).map(|i| motor[i] - t.inertial[i]).collect();
    let coulomb = match opts.aero {
        AeroWork::InverseDynamicsLessFriction => coulomb_part(&dissipative, basis.0, basis.1),
        _ => 0.0,
    };
    let p_aero: Vec<f64> = match opts.aero {
        AeroWork::QuasiSteady => (0..n).map(|i| t.aero[i] * theta_dot[i]).collect(),
        AeroWork::InverseDynamics | AeroWork::InverseDynamicsLessFriction => (0..n)
            .map(|i| dissipative[i] * theta_dot[i] - coulomb * theta_dot[i].abs())
            .collect(),
    };
    let p_motor: Vec<f64> = (0..n).map(|i| motor[i] * v[i]).collect();
    let p_rect: Vec<f64> = p_motor.iter().map(|p| p.max(0.0)).collect();
    let p_inert: Vec<f64> = (0..n).map(|i| t.inertial[i] * theta_dot[i]).collect();
    let w_aero = trapz(&p_aero, dt);
    let w_total = trapz(&p_rect, dt);
    Ok(Efficiency {
        w_aero,
        w_total,
        w_motor_net: trapz(&p_motor, dt),
        w_inertial: trapz(&p_inert, dt),
        eta: w_aero / w_total,
        coulomb_torque: coulomb,
    })
}

/// Sample range covering the last `cycles` whole periods of frequency `f_hz`
/// in a record of `n` samples at rate `fs` (shortened to the whole periods
/// that fit). Returns `None` if not even one period fits.
pub fn whole_cycles(n: usize, fs: f64, f_hz: f64, cycles: usize) -> Option<std::ops::Range<usize>> {
    let per = fs / f_hz;
    let fit = ((n as f64 - 1.0) / per).floor() as usize;
    let k = cycles.min(fit);
    if k == 0 {
        return None;
    }
    let len = (k as f64 * per).round() as usize + 1;
    Some(n - len..n)
}
