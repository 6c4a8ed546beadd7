//! The twin's own muscle (the physics listed in [`super`]): its state,
//! rates and force, the lever's length protocol, and the integration of
//! lever and muscle from rest.
use std::f64::consts::TAU;

use super::{ErgoDesign, Moth};
use crate::daq::rk4;
use crate::protocol::{Protocol, ProtocolError};

/// Number of state variables of the muscle model.
pub(super) const N: usize = 9;
// State indices.
pub(super) const EPS: usize = 0; // lever strain (lengthening +, from the operating length)
const EPS_DOT: usize = 1; // its rate
const CA: usize = 2; // calcium (units of the activation constant)
const W: usize = 3; // fraction of regulatory units on, not force-generating
const S: usize = 4; // fraction strongly bound, force-generating
const MX_F: usize = 5; // fast Maxwell branch: dashpot position
const MX_S: usize = 6; // slow Maxwell branch: dashpot position
const XB: usize = 7; // mean strain of the attached cross-bridges
const TETHER: usize = 8; // anchorage of the stretch-sensing tether (strain)

/// The muscle model of one individual (rates in s⁻¹, strains as fractions).
#[derive(Debug, Clone)]
pub struct Muscle {
    /// Tetanic force at saturating calcium (N).
    pub f0: f64,
    pub csa: f64,
    pub tau_c: f64,
    /// Calcium added per stimulus pulse and the half-activation level.
    pub ca_quantum: f64,
    pub kact: f64,
    /// O → W rate at unit activation and zero tether strain; W → O rate.
    pub k_on: f64,
    pub k_off: f64,
    /// W → S and S → W.
    pub f_att: f64,
    pub g_det: f64,
    pub eps_s: f64,
    pub creep: f64,
    /// Share of the tether's stretch that its anchorage can take up by creep.
    pub creep_fraction: f64,
    pub x0: f64,
    pub r2: f64,
    pub ecc: f64,
    pub fl_w: f64,
    pub preshorten: f64,
    pub tau_f: f64,
    pub e_p: f64,
    pub e_f: f64,
    pub tau_fa: f64,
    pub e_s: f64,
    pub tau_sl: f64,
    /// S at unit activation, zero strain, steady state (force normaliser).
    pub s_ref: f64,
}

impl Muscle {
    pub fn new(p: &Protocol, d: &ErgoDesign, m: &Moth) -> Result<Self, ProtocolError> {
        let g = |k: &str| p.param(k);
        let p_on = g("ca_on_fraction")?;
        if !(p_on > 0.0 && p_on < 1.0) {
            return Err(ProtocolError {
                file: p.file.clone(),
                key: "twin.ca_on_fraction".into(),
                detail: format!("{p_on} must lie in (0, 1)"),
            });
        }
        let k_off = g("regulatory_rate")? * m.kinetics;
        let f_att = g("attach_rate")? * m.kinetics;
        let g_det = g("detach_rate")? * m.kinetics;
        let j = f_att / g_det;
        // Steady O : W : S = 1 : K : K J with K = k_on / k_off; the on
        // fraction (W + S) = K (1 + J) / (1 + K (1 + J)) equals p_on at unit
        // activation and zero tether strain.
        let kk = p_on / ((1.0 - p_on) * (1.0 + j));
        let mut muscle = Muscle {
            f0: 1.0,
            csa: m.csa,
            tau_c: g("calcium_tau")?,
            ca_quantum: g("calcium_quantum")?,
            kact: g("activation_k")?,
            k_on: kk * k_off,
            k_off,
            f_att,
            g_det,
            eps_s: m.stretch_sensitivity,
            // the anchorage slips by the bridges' own detachment (see the protocol)
            creep: g_det,
            creep_fraction: g("tether_creep_fraction")?,
            x0: g("xb_strain")?,
            r2: g("xb_relax_rate")?,
            ecc: g("eccentric_max")?,
            fl_w: g("force_length_width")?,
            preshorten: d.preshorten,
            tau_f: g("fatigue_tau")?,
            e_p: g("passive_modulus")?,
            e_f: g("maxwell_modulus_fast")?,
            tau_fa: g("maxwell_tau_fast")?,
            e_s: g("maxwell_modulus_slow")?,
            tau_sl: g("maxwell_tau_slow")?,
            s_ref: p_on * j / (1.0 + j),
        };
        // The individual's tetanic stress is the plateau it reaches under the
        // protocol's stimulation at 0 % strain (what §4.3.1 reports), so the
        // force scale is set from the twin's own noise-free pre-stretch hold.
        let plateau = muscle.plateau(d, TAU * g("lever_bandwidth_hz")?, g("sim_dt")?);
        if !(plateau > 0.0) {
            return Err(ProtocolError {
                file: p.file.clone(),
                key: "twin".into(),
                detail: format!("the muscle develops no tetanic force ({plateau})"),
            });
        }
        muscle.f0 = m.stress * m.csa / plateau;
        Ok(muscle)
    }

    /// Mean active force over the last stimulation period before the
    /// stretch (noise-free, at the current force scale).
    fn plateau(&self, d: &ErgoDesign, w_lever: f64, h: f64) -> f64 {
        let tl = Timeline::new(d);
        let from = tl.t_s - 1.0 / d.stim_hz;
        let (mut sum, mut dur) = (0.0, 0.0);
        integrate(self, d, &tl, w_lever, h, tl.t_s, |_, _, t1, x1| {
            if t1 > from && t1 <= tl.t_s {
                sum += self.force(x1, t1).0 * h;
                dur += h;
            }
            true
        });
        sum / dur
    }

    /// Activation by calcium (Hill coefficient 2).
    fn activation(&self, c: f64) -> f64 {
        let c = c.max(0.0);
        c * c / (c * c + self.kact * self.kact)
    }

    /// Strain of the stretch-sensing tether (tension only).
    pub fn tether_strain(s: &[f64; N]) -> f64 {
        (s[EPS] - s[TETHER]).max(0.0)
    }

    /// Force factor of the attached bridges' mean strain.
    fn bridge_factor(&self, x: f64) -> f64 {
        let u = x / self.x0;
        if u >= 0.0 {
            let e = self.ecc - 1.0;
            1.0 + e * (u / e).tanh()
        } else {
            (1.0 + u).max(0.0)
        }
    }

    /// Muscle state derivatives (the lever rows are set by the caller).
    fn derivs(&self, s: &[f64; N], dd: &mut [f64; N]) {
        dd[CA] = -s[CA] / self.tau_c;
        let a = self.activation(s[CA]);
        // The tether's work tilts the O ⇌ W free-energy difference by
        // s/ε_s (kT units), split evenly between the two rates (Bell/Eyring).
        let half_tilt = (0.5 * Self::tether_strain(s) / self.eps_s).exp();
        let (w, st) = (s[W], s[S]);
        let o = (1.0 - w - st).max(0.0);
        let k_on = self.k_on * a * half_tilt;
        let k_off = self.k_off / half_tilt;
        dd[W] = k_on * o - k_off * w - self.f_att * w + self.g_det * st;
        dd[S] = self.f_att * w - self.g_det * st;
        dd[MX_F] = (s[EPS] - s[MX_F]) / self.tau_fa;
        dd[MX_S] = (s[EPS] - s[MX_S]) / self.tau_sl;
        dd[XB] = s[EPS_DOT] - self.r2 * s[XB];
        // the anchorage creeps towards its share of the strain (a standard
        // linear solid: the elastic rest of the tether keeps a sustained strain)
        dd[TETHER] = self.creep * (self.creep_fraction * s[EPS] - s[TETHER]);
    }

    /// Active and passive force (N) at state `s`, time `t`.
    pub fn force(&self, s: &[f64; N], t: f64) -> (f64, f64) {
        let e = s[EPS];
        // force-length optimum at the zero-force length (operating length + preshorten)
        let fl = (1.0 - ((e - self.preshorten) / self.fl_w).powi(2)).max(0.0);
        let fat = (-t / self.tau_f).exp();
        let active = self.f0 * (s[S].max(0.0) / self.s_ref) * fl * fat * self.bridge_factor(s[XB]);
        let passive =
            self.csa * (self.e_p * e + self.e_f * (e - s[MX_F]) + self.e_s * (e - s[MX_S]));
        (active, passive)
    }
}

/// Noise-free model output of one trial on a fixed grid of step `h`
/// (diagnostics and tests): time, strain, active force, passive force,
/// fraction strongly bound.
pub struct ModelTrace {
    pub t: Vec<f64>,
    pub strain: Vec<f64>,
    pub active: Vec<f64>,
    pub passive: Vec<f64>,
    pub bound: Vec<f64>,
    /// Instants: stretch start, stretch end, release start, release end, stimulation off.
    pub marks: [f64; 5],
}

pub(super) struct Timeline {
    pub(super) t_s: f64,
    pub(super) t_h: f64,
    pub(super) t_r: f64,
    pub(super) t_e: f64,
    pub(super) stim_off: f64,
    pub(super) duration: f64,
    pub(super) ramp: f64,
    pub(super) strain: f64,
}

impl Timeline {
    pub(super) fn new(d: &ErgoDesign) -> Self {
        let ramp = 1.0 / (TAU * d.strain_rate_f_hz); // ε / (2π f ε)
        let t_s = d.pre_hold_s;
        let t_h = t_s + ramp;
        let t_r = t_h + d.hold_s;
        let t_e = t_r + ramp;
        let stim_off = t_e + d.post_hold_s;
        Timeline {
            t_s,
            t_h,
            t_r,
            t_e,
            stim_off,
            duration: stim_off + d.rest_after_s,
            ramp,
            strain: d.strain,
        }
    }

    fn cmd(&self, t: f64) -> f64 {
        let e = if t < self.t_s {
            0.0
        } else if t < self.t_h {
            (t - self.t_s) / self.ramp
        } else if t < self.t_r {
            1.0
        } else if t < self.t_e {
            1.0 - (t - self.t_r) / self.ramp
        } else {
            0.0
        };
        self.strain * e
    }
}

/// Integrates the lever + muscle from rest with stimulation from t = 0;
/// calls `out(t0, x0, t1, x1)` after every step.
pub(super) fn integrate(
    m: &Muscle,
    d: &ErgoDesign,
    tl: &Timeline,
    w_lever: f64,
    h: f64,
    until: f64,
    mut out: impl FnMut(f64, &[f64; N], f64, &[f64; N]) -> bool,
) {
    let mut x = [0.0f64; N];
    let mut t = 0.0;
    let mut next_pulse = 0.0;
    while t < until {
        if t < tl.stim_off && t + h > next_pulse {
            x[CA] += m.ca_quantum;
            next_pulse += 1.0 / d.stim_hz;
        }
        let mut f = |tt: f64, s: &[f64; N], dd: &mut [f64; N]| {
            dd[EPS] = s[EPS_DOT];
            dd[EPS_DOT] =
                w_lever * w_lever * (tl.cmd(tt) - s[EPS]) - 2.0 * 0.8 * w_lever * s[EPS_DOT];
            m.derivs(s, dd);
        };
        let x1 = rk4(&x, t, h, &mut f);
        if !out(t, &x, t + h, &x1) {
            return;
        }
        x = x1;
        t += h;
    }
}

/// The noise-free model trace of the protocol's trial for `moth`.
pub fn model_trace(
    p: &Protocol,
    d: &ErgoDesign,
    moth: &Moth,
    h_out: f64,
) -> Result<ModelTrace, ProtocolError> {
    let g = |k: &str| p.param(k);
    let m = Muscle::new(p, d, moth)?;
    let tl = Timeline::new(d);
    let w = TAU * g("lever_bandwidth_hz")?;
    let h = g("sim_dt")?;
    let mut tr = ModelTrace {
        t: vec![],
        strain: vec![],
        active: vec![],
        passive: vec![],
        bound: vec![],
        marks: [tl.t_s, tl.t_h, tl.t_r, tl.t_e, tl.stim_off],
    };
    let mut next = 0.0;
    integrate(&m, d, &tl, w, h, tl.duration, |t0, x0, t1, x1| {
        while next <= t1 {
            let sfrac = ((next - t0) / h).clamp(0.0, 1.0);
            let xi: [f64; N] = std::array::from_fn(|i| x0[i] + sfrac * (x1[i] - x0[i]));
            let (a, pf) = m.force(&xi, next);
            tr.t.push(next);
            tr.strain.push(xi[EPS]);
            tr.active.push(a);
            tr.passive.push(pf);
            tr.bound.push(xi[S]);
            next += h_out;
        }
        true
    });
    Ok(tr)
}
