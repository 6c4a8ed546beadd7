//! Torsion-spring tester (E1.1): a stiff position servo twists one end of
//! the silicone spring; a reaction torque sensor holds the other end.
//! Physics: [`crate::spring::SpringModel`] (Maxwell branches = structural
//! hysteresis, cubic stiffening, viscous part), servo tracking lag
//! (second-order, finite bandwidth), encoder quantisation, torque-sensor
//! noise and ADC quantisation, DAQ jitter.
use std::collections::BTreeMap;
use std::f64::consts::TAU;

use springwing_ingest::{RawChannel, RawData, RawTrial};

use super::Job;
use crate::daq::{Adc, Encoder, rk4, sample_times};
use crate::protocol::{Protocol, ProtocolError};
use crate::rng::Rng;
use crate::spring::{NB, SpringModel};
use crate::truth::Truth;

pub const PARAMS: &[&str] = &[
    "encoder_cpr",
    "servo_bandwidth_hz",
    "torque_range",
    "torque_bits",
    "torque_noise",
    "spring_loss_factor",
    "spring_stiffening",
    "daq_jitter",
    "daq_tick_ns",
    "sim_dt",
    "trial_stiffness_cv",
    "encoder_noise_counts",
];

const N: usize = 2 + NB;

/// The viscous part of the spring's damping is a property of each spring
/// (the three silicone cylinders differ in size, so the viscous share of
/// their loss is not one number): a twin table may give it per spring as
/// `spring_viscous_<name>`, else one `spring_viscous` for all.
pub(crate) const VISCOUS: &str = "spring_viscous";

/// The spring's viscous coefficient (N m s/rad): its own key, else the
/// shared one.
pub(crate) fn spring_viscous(p: &Protocol, spring: &str) -> Result<f64, ProtocolError> {
    p.param(&format!("{VISCOUS}_{spring}"))
        .or_else(|_| p.param(VISCOUS))
}

/// Checks the twin table of a twin that mounts the silicone springs: the
/// `keys`, plus the viscous coefficient either shared or per spring (every
/// spring of `springs` must have one).
pub(crate) fn expect_params_with_springs(
    p: &Protocol,
    keys: &[&str],
    springs: &[String],
) -> Result<(), ProtocolError> {
    let mut all: Vec<String> = keys.iter().map(|k| k.to_string()).collect();
    all.extend(
        p.twin
            .keys()
            .filter(|k| *k == VISCOUS || k.starts_with(&format!("{VISCOUS}_")))
            .cloned(),
    );
    let refs: Vec<&str> = all.iter().map(|k| k.as_str()).collect();
    p.expect_params(&refs)?;
    for s in springs {
        spring_viscous(p, s)?;
    }
    Ok(())
}

/// Twist command as a function of time.
fn run_profile(
    p: &Protocol,
    spring_name: &str,
    k_s: f64,
    duration: f64,
    cmd: impl Fn(f64) -> f64,
    rng: &mut Rng,
) -> Result<(RawTrial, SpringModel), ProtocolError> {
    let g = |k: &str| p.param(k);
    let spring = SpringModel::new(
        rng.vary(k_s, g("trial_stiffness_cv")?),
        g("spring_loss_factor")?,
        g("spring_stiffening")?,
        spring_viscous(p, spring_name)?,
    );
    let rate = p.rate_hz(1.0)?;
    let mut rt = rng.fork("daq");
    let mut re = rng.fork("encoder");
    let mut rq = rng.fork("torque");
    let (ts, time_ns) = sample_times(
        rate,
        duration,
        g("daq_jitter")?,
        g("daq_tick_ns")? as u64,
        &mut rt,
    );
    let cpr = g("encoder_cpr")? as u32;
    let enc = Encoder::new(cpr, g("encoder_noise_counts")?, &mut re);
    let adc = Adc {
        range: g("torque_range")?,
        bits: g("torque_bits")? as u32,
        noise: g("torque_noise")?,
    };
    let w = TAU * g("servo_bandwidth_hz")?;
    let h = g("sim_dt")?;
    let mut x = [0.0; N];
    let mut t = 0.0;
    let mut counts = Vec::with_capacity(ts.len());
    let mut torque = Vec::with_capacity(ts.len());
    let mut k = 0;
    while k < ts.len() {
        let mut f = |tt: f64, s: &[f64; N], d: &mut [f64; N]| {
            d[0] = s[1];
            d[1] = w * w * (cmd(tt) - s[0]) - 2.0 * 0.9 * w * s[1];
            spring.rates(s[0], &s[2..], &mut d[2..]);
        };
        let x1 = rk4(&x, t, h, &mut f);
        while k < ts.len() && ts[k] <= t + h {
            let s = ((ts[k] - t) / h).clamp(0.0, 1.0);
            let mut xi = [0.0; N];
            for i in 0..N {
                xi[i] = x[i] + s * (x1[i] - x[i]);
            }
            let tq = spring.torque(xi[0], xi[1], &xi[2..]);
            counts.push(enc.count(xi[0], &mut re));
            torque.push(adc.read(tq, &mut rq));
            k += 1;
        }
        x = x1;
        t += h;
    }
    let rig = &p.experiment.rig;
    let raw = RawTrial {
        metadata: BTreeMap::new(),
        channels: vec![
            RawChannel {
                topic: format!("/{rig}/angle_encoder"),
                metadata: BTreeMap::from([(
                    "sensor".into(),
                    format!("optical quadrature encoder {cpr} CPR on the twisting shaft"),
                )]),
                time_ns: time_ns.clone(),
                data: RawData::Encoder {
                    counts_per_rev: cpr,
                    counts,
                },
            },
            RawChannel {
                topic: format!("/{rig}/torque"),
                metadata: BTreeMap::from([(
                    "sensor".into(),
                    "reaction torque sensor at the fixed end".into(),
                )]),
                time_ns,
                data: RawData::Scalar {
                    unit: "N m".into(),
                    values: torque,
                },
            },
        ],
    };
    Ok((raw, spring))
}

/// What the tester knows about one test of its spring (as drawn for this
/// test): the static stiffness (trial named by the spring, the static test
/// being its only one), or the storage stiffness and loss factor of the
/// steady cyclic twist at the test's amplitude and frequency, from the
/// spring's closed-form complex stiffness ([`SpringModel::dynamic`]).
fn truth_of(job: &Job, spring: &SpringModel, spring_name: &str, trial: &str) -> Vec<Truth> {
    match job {
        Job::SpringStatic { .. } => vec![Truth::new(
            "static_stiffness_n_m_per_rad",
            spring_name,
            spring.k_inf,
        )],
        Job::SpringCyclic { amp, f, .. } => {
            let (k, gamma) = spring.dynamic(TAU * f, amp.to_radians());
            vec![
                Truth::new("storage_stiffness_n_m_per_rad", trial, k),
                Truth::new("loss_factor", trial, gamma),
            ]
        }
        _ => Vec::new(),
    }
}

pub(crate) fn run(
    p: &Protocol,
    job: &Job,
    spring_name: &str,
    trial: &str,
    rng: &mut Rng,
) -> Result<(RawTrial, Vec<Truth>), ProtocolError> {
    let (raw, spring) = run_job(p, job, spring_name, rng)?;
    let truth = truth_of(job, &spring, spring_name, trial);
    Ok((raw, truth))
}

fn run_job(
    p: &Protocol,
    job: &Job,
    spring_name: &str,
    rng: &mut Rng,
) -> Result<(RawTrial, SpringModel), ProtocolError> {
    match job {
        Job::SpringStatic {
            k_s,
            angles,
            hold,
            ramp,
        } => {
            // piecewise: ramp at `ramp` deg/s to each level, hold `hold` s
            let mut knots = vec![(0.0, 0.0)];
            let mut t = 0.0;
            let mut last = 0.0;
            for &a in angles {
                t += (a - last).abs() / ramp;
                knots.push((t, a));
                t += hold;
                knots.push((t, a));
                last = a;
            }
            t += last.abs() / ramp;
            knots.push((t, 0.0));
            let duration = t + 0.5;
            let cmd = move |tt: f64| {
                let i = knots.partition_point(|k| k.0 <= tt);
                if i == 0 {
                    return 0.0;
                }
                if i >= knots.len() {
                    return 0.0;
                }
                let (t0, a0) = knots[i - 1];
                let (t1, a1) = knots[i];
                let s = if t1 > t0 { (tt - t0) / (t1 - t0) } else { 1.0 };
                (a0 + s * (a1 - a0)).to_radians()
            };
            run_profile(p, spring_name, *k_s, duration, cmd, rng)
        }
        Job::SpringCyclic {
            k_s,
            amp,
            f,
            cycles,
            warmup,
        } => {
            let a = amp.to_radians();
            let f = *f;
            let w = *warmup;
            let duration = (cycles + warmup) / f;
            // amplitude ramps in over the warm-up cycles
            let cmd = move |tt: f64| {
                let ramp = (tt * f / w.max(1e-9)).min(1.0);
                ramp * a * (TAU * f * tt).sin()
            };
            run_profile(p, spring_name, *k_s, duration, cmd, rng)
        }
        _ => unreachable!("spring tester runs spring jobs only"),
    }
}

/// What the bench shows of one spring's damping over the protocol's cyclic
/// tests, from the spring's closed-form complex stiffness (noise-free, no
/// per-test draw): `structural_cv_percent_<spring>` and
/// `viscous_cv_percent_<spring>`, the SD (n − 1) across the tests as % of the
/// mean of the loss factor γ = loss/storage and of the viscous coefficient
/// c = loss/ω, as the Fig 1.3e analysis reads them from each loop's fit.
pub fn observe(p: &Protocol, quantity: &str) -> Result<Option<f64>, ProtocolError> {
    let (model, spring) = match quantity.rsplit_once('_') {
        Some((q @ ("structural_cv_percent" | "viscous_cv_percent"), s)) => (q, s),
        _ => return Ok(None),
    };
    let d: super::SpringDesign = p.design()?;
    let Some(named) = d.springs.iter().find(|s| s.name == spring) else {
        return Ok(None);
    };
    let g = |k: &str| p.param(k);
    let m = SpringModel::new(
        named.value,
        g("spring_loss_factor")?,
        g("spring_stiffening")?,
        spring_viscous(p, spring)?,
    );
    let mut v = Vec::new();
    for a in d.cyclic_amplitudes_deg.values() {
        for f in d.cyclic_frequencies_hz.values() {
            let w = TAU * f;
            let (storage, gamma) = m.dynamic(w, a.to_radians());
            v.push(if model == "structural_cv_percent" {
                gamma
            } else {
                gamma * storage / w
            });
        }
    }
    Ok(Some(cv_percent(&v)))
}

/// Sample SD (n − 1) as % of the mean.
fn cv_percent(v: &[f64]) -> f64 {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    100.0 * var.sqrt() / mean.abs()
}
