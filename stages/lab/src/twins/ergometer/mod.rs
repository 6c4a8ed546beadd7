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
//!
//! The muscle and lever are in [`muscle`]; what the twin knows of each
//! individual's response (its truth and calibration observables) in
//! [`stretch_response`]; this module draws the individuals, plans the trials
//! and logs them.
use std::collections::BTreeMap;
use std::f64::consts::TAU;

use serde::Deserialize;
use springwing_ingest::{RawChannel, RawData, RawTrial};

use crate::daq::{Adc, sample_times};
use crate::protocol::{Protocol, ProtocolError, fmt_f};
use crate::rng::Rng;
use crate::truth::Truth;

pub mod muscle;
pub mod stretch_response;
#[cfg(test)]
mod tests;

use muscle::{EPS, N, Timeline, integrate};
pub use muscle::{ModelTrace, Muscle, model_trace};
use stretch_response::best_phase34;
pub use stretch_response::{DsaTruth, dsa_truth, truths};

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
