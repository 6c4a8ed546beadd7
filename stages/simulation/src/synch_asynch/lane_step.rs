//! Eq 4.2 stepped for every lane of a batch ([`super::run`]) at once: the
//! per-lane constants, the acceleration, one Euler, ode3 or RK4 step with the
//! dSA force held over it (the stages and coefficients of `crate::ode`'s
//! fixed-step methods), and the synchronous sine advanced by rotation.

use super::lane_dsa::LaneDsa;

/// Per-lane constants of the right-hand side and the sine rotation.
pub(super) struct LaneConsts<const B: usize> {
    /// −K_r F_s
    pub(super) bs: [f64; B],
    /// −(1−K_r)·gain
    pub(super) ba: [f64; B],
    pub(super) i_inv: [f64; B],
    pub(super) inv_t: [f64; B],
    pub(super) gamma: [f64; B],
    pub(super) k_rot: [f64; B],
    pub(super) viscous: [f64; B],
    pub(super) w_s: [f64; B],
    /// sin/cos of one step's phase advance.
    pub(super) rot_s: [f64; B],
    pub(super) rot_c: [f64; B],
    /// sin/cos of the phase advance to each stage of the method.
    pub(super) stage_s: [[f64; B]; 4],
    pub(super) stage_c: [[f64; B]; 4],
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
pub(super) const EULER: u8 = 0;
pub(super) const ODE3: u8 = 1;
pub(super) const RK4: u8 = 2;

/// Rows φ, φ̇, dSA force, sine of one sample of every lane.
pub(super) type Row<const B: usize> = [[f64; B]; 4];

/// One sample and one step of every lane, as one loop over the lanes (so it
/// is vectorised across them): filter input u → dSA force (held over the
/// step) → the sample's row → the method's step → the sine rotated by Δt.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn sample_and_step<const B: usize, const METHOD: u8, F: LaneDsa<B>>(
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
