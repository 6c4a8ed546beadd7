//! *M. sexta* DLM on a dual-mode muscle ergometer (E4.1): the lever imposes
//! the stretch-hold-release-hold length protocol while a 150 Hz stimulator
//! keeps the muscle in tetanus; force and lever length are logged.
//!
//! Physics (the twin's own muscle, not Eq D.1 / D.2):
//! - a calcium transient per stimulus pulse (fused tetanus with ripple) sets
//!   the rate at which thin-filament regulatory units switch on;
//! - each regulatory unit passes through three states, off (O) → on but not
//!   force-generating (W, sites exposed, heads weakly bound) → strongly
//!   bound, force-generating (S), with S → W detachment. Force ∝ S, so a
//!   change of the O → W rate reaches the force only through the
//!   intermediate W: the recruited force rises sigmoidally, with a delay;
//! - delayed stretch activation: the O → W rate is tilted (Boltzmann-like,
//!   exp(s/ε_s)) by the strain s of a stretch-sensitive tether (the
//!   connecting filaments linking thick filament and troponin). The tether
//!   transmits tension only (slack on shortening: no shortening
//!   deactivation below the calcium level), and its anchorage creeps, so the
//!   sensed strain — and with it the recruited force — declines during the
//!   hold (phase 4). The anchorage is a standard linear solid: it slips, at
//!   the bridges' own detach rate, by a share of the stretch only, so the
//!   rest of the tether keeps a sustained stretch activation;
//! - the attached cross-bridges are elastic: their mean strain follows the
//!   imposed strain rate and relaxes by strain-dependent detachment and
//!   reattachment (phases 1 and 2 of the active force); the force of a
//!   lengthened bridge population saturates (eccentric force plateau), that
//!   of a shortened one cannot go below zero (force–velocity);
//! - force–length curve × slow fatigue; passive parallel elasticity with two
//!   viscoelastic (Maxwell) branches; lever position servo with finite
//!   bandwidth; force transducer noise and quantisation; per-individual
//!   variation of size, strength, stretch sensitivity and kinetics.
use std::collections::BTreeMap;
use std::f64::consts::TAU;

use serde::Deserialize;
use springwing_ingest::{RawChannel, RawData, RawTrial};

use crate::daq::{Adc, rk4, sample_times};
use crate::protocol::{Protocol, ProtocolError, fmt_f};
use crate::rng::Rng;
use crate::truth::Truth;

pub const PARAMS: &[&str] = &[
    "length_mean",
    "length_sd",
    "csa_mean",
    "csa_sd",
    "tetanic_stress_mean",
    "tetanic_stress_cv",
    "calcium_tau",
    "calcium_quantum",
    "activation_k",
    "ca_on_fraction",
    "regulatory_rate",
    "attach_rate",
    "detach_rate",
    "kinetics_cv",
    "stretch_sensitivity",
    "stretch_sensitivity_cv",
    "tether_creep_fraction",
    "xb_strain",
    "xb_relax_rate",
    "eccentric_max",
    "force_length_width",
    "fatigue_tau",
    "passive_modulus",
    "maxwell_modulus_fast",
    "maxwell_tau_fast",
    "maxwell_modulus_slow",
    "maxwell_tau_slow",
    "lever_bandwidth_hz",
    "force_range",
    "force_bits",
    "force_noise",
    "daq_jitter",
    "daq_tick_ns",
    "sim_dt",
];

/// `ergometer` design.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ErgoDesign {
    pub individuals: u32,
    pub stim_hz: f64,
    pub stim_pulse_s: f64,
    /// Pre-shortening from zero-force length (fraction, 0.02).
    pub preshorten: f64,
    pub pre_hold_s: f64,
    pub strain: f64,
    /// Strain-rate frequency f: ε̇ = 2π f ε.
    pub strain_rate_f_hz: f64,
    pub hold_s: f64,
    pub post_hold_s: f64,
    pub rest_after_s: f64,
}

/// One individual's properties.
#[derive(Debug, Clone)]
pub struct Moth {
    pub length: f64,
    pub csa: f64,
    /// Tetanic stress at saturating calcium (Pa).
    pub stress: f64,
    /// Strain for an e-fold increase of the regulatory on-rate.
    pub stretch_sensitivity: f64,
    /// Multiplier of the regulatory and cross-bridge rates.
    pub kinetics: f64,
}

pub fn individual(p: &Protocol, rng: &mut Rng) -> Result<Moth, ProtocolError> {
    let g = |k: &str| p.param(k);
    Ok(Moth {
        length: rng
            .gauss(g("length_mean")?, g("length_sd")?)
            .max(0.5 * g("length_mean")?),
        csa: rng
            .gauss(g("csa_mean")?, g("csa_sd")?)
            .max(0.3 * g("csa_mean")?),
        stress: rng.vary(g("tetanic_stress_mean")?, g("tetanic_stress_cv")?),
        stretch_sensitivity: rng.vary(g("stretch_sensitivity")?, g("stretch_sensitivity_cv")?),
        kinetics: rng.vary(1.0, g("kinetics_cv")?),
    })
}

/// Plans the trials (one per individual).
pub fn plan(d: &ErgoDesign) -> Vec<(String, BTreeMap<String, String>)> {
    (1..=d.individuals)
        .map(|i| {
            (
                format!("moth{i:02}"),
                BTreeMap::from([
                    ("individual".to_string(), i.to_string()),
                    ("stim_hz".to_string(), fmt_f(d.stim_hz)),
                    ("strain".to_string(), fmt_f(d.strain)),
                    ("strain_rate_f_hz".to_string(), fmt_f(d.strain_rate_f_hz)),
                    ("pre_hold_s".to_string(), fmt_f(d.pre_hold_s)),
                    ("hold_s".to_string(), fmt_f(d.hold_s)),
                    ("post_hold_s".to_string(), fmt_f(d.post_hold_s)),
                    ("preshorten".to_string(), fmt_f(d.preshorten)),
                ]),
            )
        })
        .collect()
}

/// Number of state variables of the muscle model.
const N: usize = 9;
// State indices.
const EPS: usize = 0; // lever strain (lengthening +, from the operating length)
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

struct Timeline {
    t_s: f64,
    t_h: f64,
    t_r: f64,
    t_e: f64,
    stim_off: f64,
    duration: f64,
    ramp: f64,
    strain: f64,
}

impl Timeline {
    fn new(d: &ErgoDesign) -> Self {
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
fn integrate(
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

/// One trial's raw log and the twin's truth about it ([`truths`]).
pub fn run(
    p: &Protocol,
    d: &ErgoDesign,
    trial: &str,
    rng: &mut Rng,
) -> Result<(RawTrial, Vec<Truth>), ProtocolError> {
    let g = |k: &str| p.param(k);
    let moth = individual(p, &mut rng.fork("individual"))?;
    let mut rt = rng.fork("daq");
    let mut rf = rng.fork("force");
    let rate = p.rate_hz(1.0)?;
    let tl = Timeline::new(d);
    let (ts, time_ns) = sample_times(
        rate,
        tl.duration,
        g("daq_jitter")?,
        g("daq_tick_ns")? as u64,
        &mut rt,
    );
    let adc = Adc {
        range: g("force_range")?,
        bits: g("force_bits")? as u32,
        noise: g("force_noise")?,
    };
    let m = Muscle::new(p, d, &moth)?;
    let w = TAU * g("lever_bandwidth_hz")?;
    let h = g("sim_dt")?;
    let mut length = Vec::with_capacity(ts.len());
    let mut force = Vec::with_capacity(ts.len());
    let mut stim = Vec::with_capacity(ts.len());
    let mut k = 0;
    integrate(&m, d, &tl, w, h, f64::INFINITY, |t0, x0, t1, x1| {
        while k < ts.len() && ts[k] <= t1 {
            let sfrac = ((ts[k] - t0) / h).clamp(0.0, 1.0);
            let xi: [f64; N] = std::array::from_fn(|i| x0[i] + sfrac * (x1[i] - x0[i]));
            let (a, pf) = m.force(&xi, ts[k]);
            length.push((xi[EPS] * moth.length) as f32);
            force.push(adc.read(a + pf, &mut rf));
            let phase = (ts[k] * d.stim_hz).fract() / d.stim_hz;
            stim.push(if ts[k] < tl.stim_off && phase < d.stim_pulse_s {
                5.0
            } else {
                0.0
            });
            k += 1;
        }
        k < ts.len()
    });
    let rig = &p.experiment.rig;
    let ch = |name: &str, unit: &str, what: &str, v: Vec<f32>| RawChannel {
        topic: format!("/{rig}/{name}"),
        metadata: BTreeMap::from([("sensor".to_string(), what.to_string())]),
        time_ns: time_ns.clone(),
        data: RawData::Scalar {
            unit: unit.to_string(),
            values: v,
        },
    };
    let raw = RawTrial {
        metadata: BTreeMap::from([
            ("muscle_length_m".to_string(), fmt_f(moth.length)),
            ("csa_m2".to_string(), fmt_f(moth.csa)),
        ]),
        channels: vec![
            ch(
                "length",
                "m",
                "lever position: muscle length change from the operating length (lengthening +)",
                length,
            ),
            ch("force", "N", "lever force transducer", force),
            ch(
                "stimulus",
                "V",
                "stimulator output (150 Hz pulse train)",
                stim,
            ),
        ],
    };
    Ok((raw, truths(p, d, &moth, trial)?))
}

/// What the twin knows of one individual's stretch-hold response, from its
/// own noise-free kinetics, on the stress averaged over one stimulation
/// period (the fused-tetanus force level, without the 150 Hz ripple).
#[derive(Debug, Clone, PartialEq)]
pub struct DsaTruth {
    /// Tetanic stress: the individual's plateau at 0 % strain (Pa).
    pub tetanus_pa: f64,
    /// F_a: the phase-2 minimum after the stretch (the first local minimum
    /// after the phase-1 peak) to the following peak before the release (Pa).
    pub f_a_pa: f64,
    /// From the end of the commanded stretch to that peak, and to the minimum (s).
    pub delay_s: f64,
    pub t_min_s: f64,
    /// Cycle-averaged stress (Pa) from the minimum to one stimulation period
    /// before the release, its times from the minimum (s).
    pub hold: (Vec<f64>, Vec<f64>),
}

/// Samples per stimulation period of the twin's own measurements.
const PER_PERIOD: usize = 64;

/// The stimulation-period mean of `x` sampled `n` times per period, centred
/// (trapezoidal weights over exactly one period); the ends keep `x`.
fn period_mean(x: &[f64], n: usize) -> Vec<f64> {
    let half = n / 2;
    (0..x.len())
        .map(|i| {
            if i < half || i + half >= x.len() {
                return x[i];
            }
            let inner: f64 = x[i + 1 - half..i + half].iter().sum();
            (inner + 0.5 * (x[i - half] + x[i + half])) / n as f64
        })
        .collect()
}

/// The noise-free dSA response of `moth` (see [`DsaTruth`]).
pub fn dsa_truth(p: &Protocol, d: &ErgoDesign, moth: &Moth) -> Result<DsaTruth, ProtocolError> {
    let h = 1.0 / (d.stim_hz * PER_PERIOD as f64);
    let tr = model_trace(p, d, moth, h)?;
    let stress: Vec<f64> = tr
        .active
        .iter()
        .zip(&tr.passive)
        .map(|(a, b)| (a + b) / moth.csa)
        .collect();
    let avg = period_mean(&stress, PER_PERIOD);
    let idx = |t: f64| ((t / h).round() as usize).min(avg.len() - 1);
    let [_, t_h, t_r, _, _] = tr.marks;
    // the hold ends one stimulation period before the release: the period
    // mean of a later sample averages in the release's fall of force
    let (e, r) = (idx(t_h), idx(t_r - 1.0 / d.stim_hz));
    // up to the phase-1 peak, then down to the first local minimum
    let mut i = e;
    while i + 1 < r && avg[i + 1] >= avg[i] {
        i += 1;
    }
    while i + 1 < r && avg[i + 1] < avg[i] {
        i += 1;
    }
    if i + 2 >= r {
        // the force only falls during the hold: no delayed rise
        return Ok(DsaTruth {
            tetanus_pa: moth.stress,
            f_a_pa: 0.0,
            delay_s: f64::NAN,
            t_min_s: f64::NAN,
            hold: (Vec::new(), Vec::new()),
        });
    }
    let imin = i;
    let ipk = (imin..r)
        .max_by(|&a, &b| avg[a].total_cmp(&avg[b]))
        .unwrap();
    Ok(DsaTruth {
        tetanus_pa: moth.stress,
        f_a_pa: avg[ipk] - avg[imin],
        delay_s: tr.t[ipk] - t_h,
        t_min_s: tr.t[imin] - t_h,
        hold: (
            tr.t[imin..r].iter().map(|t| t - tr.t[imin]).collect(),
            avg[imin..r].to_vec(),
        ),
    })
}

/// The nominal individual (every property at its protocol mean).
pub fn nominal(p: &Protocol) -> Result<Moth, ProtocolError> {
    Ok(Moth {
        length: p.param("length_mean")?,
        csa: p.param("csa_mean")?,
        stress: p.param("tetanic_stress_mean")?,
        stretch_sensitivity: p.param("stretch_sensitivity")?,
        kinetics: 1.0,
    })
}

/// Calibration observables of the nominal individual, noise-free: F_a
/// (kN/m²), its delay (ms), and r3 (s⁻¹) and κ of its own Eq D.2 phase-3–4
/// form (as in [`truths`]; NaN when the response has no delayed rise).
pub fn observe(p: &Protocol, quantity: &str) -> Result<Option<f64>, ProtocolError> {
    let d: ErgoDesign = p.design()?;
    let truth = || dsa_truth(p, &d, &nominal(p)?);
    let kernel = || -> Result<(f64, f64), ProtocolError> {
        let t = truth()?;
        Ok(best_phase34(&t.hold.0, &t.hold.1).unwrap_or((f64::NAN, f64::NAN)))
    };
    Ok(match quantity {
        "f_a_kpa" => Some(truth()?.f_a_pa / 1e3),
        "dsa_delay_ms" => Some(truth()?.delay_s * 1e3),
        "r3_per_s" => Some(kernel()?.0),
        "kappa" => Some(kernel()?.1),
        _ => None,
    })
}

/// The individual's truth as the analysis names it: tetanic stress, F_a
/// (kN/m²), delay (ms), and r3, κ of the Eq D.2 phase-3–4 form
/// `b + K4 e^(−κ r3 t) − K3 e^(−r3 t)` that best fits (least squares) its
/// own cycle-averaged response from the minimum to the release.
pub fn truths(
    p: &Protocol,
    d: &ErgoDesign,
    moth: &Moth,
    trial: &str,
) -> Result<Vec<Truth>, ProtocolError> {
    let t = dsa_truth(p, d, moth)?;
    let mut out = vec![
        Truth::new("tetanic_stress_kpa", trial, t.tetanus_pa / 1e3),
        Truth::new("f_a_kpa", trial, t.f_a_pa / 1e3),
    ];
    if t.delay_s.is_finite() {
        out.push(Truth::new("dsa_delay_ms", trial, t.delay_s * 1e3));
    }
    if let Some((r3, kappa)) = best_phase34(&t.hold.0, &t.hold.1) {
        out.push(Truth::new("r3_per_s", trial, r3));
        out.push(Truth::new("kappa", trial, kappa));
    }
    Ok(out)
}

/// Least-squares amplitudes (b, K4, K3) of the phase-3–4 form at rates
/// (r3, κ r3) and the residual sum of squares (variable projection).
fn phase34_sse(t: &[f64], y: &[f64], r3: f64, kappa: f64) -> f64 {
    let cols = |x: f64| [1.0, (-kappa * r3 * x).exp(), -(-r3 * x).exp()];
    let mut a = [[0.0f64; 3]; 3];
    let mut rhs = [0.0f64; 3];
    for (&x, &v) in t.iter().zip(y) {
        let c = cols(x);
        for i in 0..3 {
            rhs[i] += c[i] * v;
            for j in 0..3 {
                a[i][j] += c[i] * c[j];
            }
        }
    }
    let Some(beta) = solve3(a, rhs) else {
        return f64::INFINITY;
    };
    t.iter()
        .zip(y)
        .map(|(&x, &v)| {
            let c = cols(x);
            let r = v - (0..3).map(|i| beta[i] * c[i]).sum::<f64>();
            r * r
        })
        .sum()
}

/// Gaussian elimination with partial pivoting of a 3×3 system.
fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> Option<[f64; 3]> {
    for k in 0..3 {
        let p = (k..3).max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))?;
        if a[p][k].abs() < 1e-300 {
            return None;
        }
        a.swap(k, p);
        b.swap(k, p);
        for i in k + 1..3 {
            let f = a[i][k] / a[k][k];
            for j in k..3 {
                a[i][j] -= f * a[k][j];
            }
            b[i] -= f * b[k];
        }
    }
    let mut x = [0.0; 3];
    for k in (0..3).rev() {
        x[k] = (b[k] - (k + 1..3).map(|j| a[k][j] * x[j]).sum::<f64>()) / a[k][k];
    }
    Some(x)
}

/// (r3, κ) minimising [`phase34_sse`]: the best point of a grid (r3 log-spaced
/// over 2–5000 s⁻¹, κ over 0.02–0.98), refined by Nelder–Mead in
/// (ln r3, logit κ).
fn best_phase34(t: &[f64], y: &[f64]) -> Option<(f64, f64)> {
    use argmin::core::{CostFunction, Error, Executor, State};
    use argmin::solver::neldermead::NelderMead;
    struct Sse<'a>(&'a [f64], &'a [f64]);
    impl CostFunction for Sse<'_> {
        type Param = Vec<f64>;
        type Output = f64;
        fn cost(&self, q: &Vec<f64>) -> Result<f64, Error> {
            let kappa = 1.0 / (1.0 + (-q[1]).exp());
            Ok(phase34_sse(self.0, self.1, q[0].exp(), kappa))
        }
    }
    if t.len() < 8 {
        return None;
    }
    let (lo, hi) = (2.0f64.ln(), 5000.0f64.ln());
    let logit = |k: f64| (k / (1.0 - k)).ln();
    let mut start = (0.0, 0.0, f64::INFINITY);
    for i in 0..=60 {
        let l = lo + i as f64 * (hi - lo) / 60.0;
        for j in 1..50 {
            let v = phase34_sse(t, y, l.exp(), j as f64 / 50.0);
            if v < start.2 {
                start = (l, logit(j as f64 / 50.0), v);
            }
        }
    }
    if !start.2.is_finite() {
        return None;
    }
    let (l, k) = (start.0, start.1);
    let simplex = vec![vec![l, k], vec![l + 0.05, k], vec![l, k + 0.1]];
    let solver = NelderMead::new(simplex).with_sd_tolerance(1e-12).ok()?;
    let res = Executor::new(Sse(t, y), solver)
        .configure(|c| c.max_iters(400))
        .run()
        .ok()?;
    let q = res.state().get_best_param()?.clone();
    Some((q[0].exp(), 1.0 / (1.0 + (-q[1]).exp())))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Profile, load_protocol};

    fn protocol() -> Protocol {
        let f = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../data/protocols/moth_ergometer.toml");
        load_protocol(&f, Profile::Quick).unwrap()
    }

    fn mean_moth(p: &Protocol) -> Moth {
        Moth {
            length: p.param("length_mean").unwrap(),
            csa: p.param("csa_mean").unwrap(),
            stress: p.param("tetanic_stress_mean").unwrap(),
            stretch_sensitivity: p.param("stretch_sensitivity").unwrap(),
            kinetics: 1.0,
        }
    }

    /// Phases of a force record after a step stretch ending at index `e`,
    /// released at index `r`: (phase-1 peak, phase-2 minimum index, phase-3
    /// peak index, level at the end of the hold).
    fn phases(f: &[f64], s: usize, e: usize, r: usize, win: usize) -> (f64, usize, usize, f64) {
        let p1 = f[s..e + win / 4].iter().cloned().fold(f64::MIN, f64::max);
        let imin = (e..e + win).min_by(|&a, &b| f[a].total_cmp(&f[b])).unwrap();
        let ipk = (imin..r).max_by(|&a, &b| f[a].total_cmp(&f[b])).unwrap();
        (p1, imin, ipk, f[r - 1])
    }

    #[test]
    fn step_stretch_shows_the_four_phases() {
        let p = protocol();
        let d: ErgoDesign = p.design().unwrap();
        let h = 1e-4;
        let tr = model_trace(&p, &d, &mean_moth(&p), h).unwrap();
        let idx = |t: f64| (t / h).round() as usize;
        let [t_s, t_h, t_r, _, _] = tr.marks;
        let (s, e, r) = (idx(t_s), idx(t_h), idx(t_r));
        let total: Vec<f64> = tr
            .active
            .iter()
            .zip(&tr.passive)
            .map(|(a, b)| a + b)
            .collect();
        let plateau = total[idx(t_s - 0.02)..s].iter().sum::<f64>() / (s - idx(t_s - 0.02)) as f64;
        for (name, f) in [("total", &total), ("active", &tr.active)] {
            // the minimum is searched in the 20 ms after the end of the stretch
            let (p1, imin, ipk, end) = phases(f, s, e, r, idx(0.02));
            println!(
                "{name}: plateau {plateau:.4} N, phase 1 {p1:.4}, minimum {:.4} at {:.1} ms, peak {:.4} at {:.1} ms, end of hold {end:.4}",
                f[imin],
                (imin - e) as f64 * h * 1e3,
                f[ipk],
                (ipk - e) as f64 * h * 1e3
            );
            // phase 1: force rises with the stretch above what follows
            assert!(p1 > f[imin] && p1 > plateau, "{name}: phase 1");
            // phase 2: a fall to an interior local minimum (not the window's end)
            assert!(imin > e && imin < e + idx(0.02) - 1, "{name}: phase 2");
            // phase 3: a later maximum above the minimum, clearly after it
            assert!(
                f[ipk] > f[imin] && ipk > imin + idx(0.002),
                "{name}: phase 3"
            );
            // phase 4: the force declines again during the hold
            assert!(end < f[ipk], "{name}: phase 4");
        }
        // the delayed rise is the recruitment: the strongly bound fraction
        // keeps rising after the end of the stretch and peaks during the hold
        let b = &tr.bound;
        let ib = (e..r).max_by(|&x, &y| b[x].total_cmp(&b[y])).unwrap();
        assert!(ib > e + idx(0.005) && ib < r - 1 && b[r - 1] < b[ib]);
    }

    #[test]
    fn without_stretch_sensitivity_there_is_no_delayed_rise() {
        let p = protocol();
        let d: ErgoDesign = p.design().unwrap();
        let h = 1e-4;
        let moth = Moth {
            stretch_sensitivity: 1e9,
            ..mean_moth(&p)
        };
        let tr = model_trace(&p, &d, &moth, h).unwrap();
        let idx = |t: f64| (t / h).round() as usize;
        let (e, r) = (idx(tr.marks[1]), idx(tr.marks[2]));
        // the bound fraction stays at its calcium level (no recruitment) ...
        let b0 = tr.bound[idx(tr.marks[0]) - 1];
        assert!(tr.bound[e..r].iter().all(|&v| (v - b0).abs() < 1e-3 * b0));
        // ... and after the phase-2 transient the force only declines
        let a = &tr.active;
        let start = e + idx(0.01);
        assert!((start..r).all(|i| a[i] <= a[start] + 1e-9 * a[start]));
    }

    #[test]
    fn no_delayed_shortening_deactivation() {
        let p = protocol();
        let d: ErgoDesign = p.design().unwrap();
        let h = 1e-4;
        let tr = model_trace(&p, &d, &mean_moth(&p), h).unwrap();
        let idx = |t: f64| (t / h).round() as usize;
        let [t_s, _, _, t_e, off] = tr.marks;
        // calcium level: the lowest point of the stimulation ripple before the stretch
        let b0 = tr.bound[idx(t_s - 0.02)..idx(t_s)]
            .iter()
            .cloned()
            .fold(f64::MAX, f64::min);
        // after the release the tether is slack: the bound fraction returns
        // to its calcium level from above and never drops below it
        let low = tr.bound[idx(t_e)..idx(off)]
            .iter()
            .cloned()
            .fold(f64::MAX, f64::min);
        assert!(low >= b0 * (1.0 - 1e-4), "{low} vs {b0}");
    }

    #[test]
    fn the_truths_hold_ends_before_the_release_reaches_its_period_mean() {
        let p = protocol();
        let d: ErgoDesign = p.design().unwrap();
        let m = nominal(&p).unwrap();
        let t = dsa_truth(&p, &d, &m).unwrap();
        let tl = Timeline::new(&d);
        // the last sample of the hold, plus half the averaging period, is
        // still before the release command
        let last = tl.t_h + t.t_min_s + t.hold.0.last().unwrap();
        assert!(
            last + 0.5 / d.stim_hz <= tl.t_r + 1e-9,
            "{last} vs {}",
            tl.t_r
        );
    }

    #[test]
    fn nominal_dsa_truth_is_a_delayed_rise() {
        let p = protocol();
        let d: ErgoDesign = p.design().unwrap();
        let m = nominal(&p).unwrap();
        let t = dsa_truth(&p, &d, &m).unwrap();
        let k = best_phase34(&t.hold.0, &t.hold.1);
        println!(
            "tetanus {:.1} kPa, F_a {:.2} kPa, t_min {:.2} ms, delay {:.2} ms, kernel {k:?}",
            t.tetanus_pa / 1e3,
            t.f_a_pa / 1e3,
            t.t_min_s * 1e3,
            t.delay_s * 1e3
        );
        assert!(t.f_a_pa > 0.0 && t.delay_s > t.t_min_s);
    }

    #[test]
    fn more_anchorage_creep_means_more_phase_four_decay() {
        // the calibration fits the creep share on kappa: that only works if
        // the share is what sets the decay of the recruited force against
        // its rise (kappa = r4/r3 of the response's own phase-3-4 form)
        let p = protocol();
        let at = |frac: f64| {
            let mut q = p.clone();
            q.twin.get_mut("tether_creep_fraction").unwrap().value = frac;
            observe(&q, "kappa").unwrap().unwrap()
        };
        let k: Vec<f64> = [0.0, 0.3, 0.6].iter().map(|&f| at(f)).collect();
        println!("kappa at creep share 0, 0.3, 0.6 (uncalibrated rates): {k:?}");
        assert!(k[0] < k[1] && k[1] < k[2], "{k:?}");
        // the observable is the truth the twin writes for the nominal individual
        let d: ErgoDesign = p.design().unwrap();
        let m = nominal(&p).unwrap();
        let truth = truths(&p, &d, &m, "nominal").unwrap();
        let tk = truth.iter().find(|t| t.quantity == "kappa").unwrap().value;
        assert_eq!(tk, observe(&p, "kappa").unwrap().unwrap());
        assert!(observe(&p, "no_such_quantity").unwrap().is_none());
    }
}
