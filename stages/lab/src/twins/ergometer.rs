//! *M. sexta* DLM on a dual-mode muscle ergometer (E4.1): the lever imposes
//! the stretch-hold-release-hold length protocol while a 150 Hz stimulator
//! keeps the muscle in tetanus; force and lever length are logged.
//!
//! Physics (the twin's own muscle, not Eq D.1): calcium transient per
//! stimulus pulse driving a Hill-type saturating activation (fused tetanus
//! with ripple); active force × force–length curve × slow fatigue; delayed
//! stretch activation as a recruitment state that follows strain through two
//! first-order processes (rise r3, fall r4), saturating (tanh); passive
//! parallel elasticity with two viscoelastic (Maxwell) branches giving the
//! initial transient; lever position servo with finite bandwidth; force
//! transducer noise; per-individual variation of size and properties.
use std::collections::BTreeMap;
use std::f64::consts::TAU;

use serde::Deserialize;
use springwing_ingest::{RawChannel, RawData, RawTrial};

use crate::daq::{Adc, rk4, sample_times};
use crate::protocol::{Protocol, ProtocolError, fmt_f};
use crate::rng::Rng;

pub const PARAMS: &[&str] = &[
    "length_mean",
    "length_sd",
    "csa_mean",
    "csa_sd",
    "tetanic_stress_mean",
    "tetanic_stress_cv",
    "dsa_gain_mean",
    "dsa_gain_cv",
    "r3_mean",
    "r3_cv",
    "kappa",
    "dsa_saturation",
    "calcium_tau",
    "calcium_quantum",
    "activation_k",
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
    pub stress: f64,
    pub dsa_gain: f64,
    pub r3: f64,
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
        dsa_gain: rng.vary(g("dsa_gain_mean")?, g("dsa_gain_cv")?),
        r3: rng.vary(g("r3_mean")?, g("r3_cv")?),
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

pub fn run(p: &Protocol, d: &ErgoDesign, rng: &mut Rng) -> Result<RawTrial, ProtocolError> {
    let g = |k: &str| p.param(k);
    let moth = individual(p, &mut rng.fork("individual"))?;
    let mut rt = rng.fork("daq");
    let mut rf = rng.fork("force");
    let rate = p.rate_hz(1.0)?;
    let ramp = 1.0 / (TAU * d.strain_rate_f_hz); // ε / (2π f ε)
    let t_s = d.pre_hold_s;
    let t_h = t_s + ramp;
    let t_r = t_h + d.hold_s;
    let t_e = t_r + ramp;
    let stim_off = t_e + d.post_hold_s;
    let duration = stim_off + d.rest_after_s;
    let strain_cmd = |t: f64| -> f64 {
        let e = if t < t_s {
            0.0
        } else if t < t_h {
            (t - t_s) / ramp
        } else if t < t_r {
            1.0
        } else if t < t_e {
            1.0 - (t - t_r) / ramp
        } else {
            0.0
        };
        d.strain * e
    };
    let (ts, time_ns) = sample_times(
        rate,
        duration,
        g("daq_jitter")?,
        g("daq_tick_ns")? as u64,
        &mut rt,
    );
    let adc = Adc {
        range: g("force_range")?,
        bits: g("force_bits")? as u32,
        noise: g("force_noise")?,
    };
    let w = TAU * g("lever_bandwidth_hz")?;
    let (tau_c, q, kact) = (g("calcium_tau")?, g("calcium_quantum")?, g("activation_k")?);
    let fl_w = g("force_length_width")?;
    let tau_f = g("fatigue_tau")?;
    let r3 = moth.r3;
    let r4 = g("kappa")? * r3;
    let sat = g("dsa_saturation")?;
    let (e_p, e_f, tau_fa, e_s, tau_sl) = (
        g("passive_modulus")?,
        g("maxwell_modulus_fast")?,
        g("maxwell_tau_fast")?,
        g("maxwell_modulus_slow")?,
        g("maxwell_tau_slow")?,
    );
    let h = g("sim_dt")?;
    let f0 = moth.stress * moth.csa; // tetanic force, N
    // state: lever strain, rate, calcium, s3, s4, maxwell fast, maxwell slow
    let mut x = [0.0f64; 7];
    let mut t = 0.0;
    let mut next_pulse = 0.0;
    let mut length = Vec::with_capacity(ts.len());
    let mut force = Vec::with_capacity(ts.len());
    let mut stim = Vec::with_capacity(ts.len());
    let mut k = 0;
    let force_of = |s: &[f64; 7], t: f64| -> f64 {
        let e = s[0];
        let c = s[2].max(0.0);
        let a = c * c / (c * c + kact * kact);
        // force-length optimum at the zero-force length (+preshorten)
        let fl = (1.0 - ((e - d.preshorten) / fl_w).powi(2)).max(0.0);
        let fat = (-t / tau_f).exp();
        let dsa = sat * (moth.dsa_gain * (s[3] - s[4]) / sat).tanh();
        let active = f0 * a * fl * fat * (1.0 + dsa);
        let passive = moth.csa * (e_p * e + e_f * (e - s[5]) + e_s * (e - s[6]));
        active + passive
    };
    while k < ts.len() {
        if t < stim_off && t + h > next_pulse {
            x[2] += q;
            next_pulse += 1.0 / d.stim_hz;
        }
        let mut f = |tt: f64, s: &[f64; 7], dd: &mut [f64; 7]| {
            dd[0] = s[1];
            dd[1] = w * w * (strain_cmd(tt) - s[0]) - 2.0 * 0.8 * w * s[1];
            dd[2] = -s[2] / tau_c;
            dd[3] = r3 * (s[0] - s[3]);
            dd[4] = r4 * (s[0] - s[4]);
            dd[5] = (s[0] - s[5]) / tau_fa;
            dd[6] = (s[0] - s[6]) / tau_sl;
        };
        let x1 = rk4(&x, t, h, &mut f);
        while k < ts.len() && ts[k] <= t + h {
            let sfrac = ((ts[k] - t) / h).clamp(0.0, 1.0);
            let mut xi = [0.0; 7];
            for i in 0..7 {
                xi[i] = x[i] + sfrac * (x1[i] - x[i]);
            }
            length.push((xi[0] * moth.length) as f32);
            force.push(adc.read(force_of(&xi, ts[k]), &mut rf));
            let phase = (ts[k] * d.stim_hz).fract() / d.stim_hz;
            stim.push(if ts[k] < stim_off && phase < d.stim_pulse_s {
                5.0
            } else {
                0.0
            });
            k += 1;
        }
        x = x1;
        t += h;
    }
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
    Ok(RawTrial {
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
    })
}
