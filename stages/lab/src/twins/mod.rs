//! Twin kinds: their typed designs, trial plans and runs.
use std::collections::BTreeMap;

use serde::Deserialize;
use springwing_ingest::{RawChannel, RawData, RawTrial};

use crate::TrialPlan;
use crate::protocol::{Axis, Protocol, ProtocolError, fmt_f};
use crate::rng::Rng;

pub mod series;
pub mod spring_tester;

/// A named hardware value (spring K1, inertia IA, ...).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Named {
    pub name: String,
    pub value: f64,
}

/// `ch1_sweep` design (E1.2).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch1Design {
    /// k_s, N m/rad.
    pub springs: Vec<Named>,
    /// Total inertia I_t (system + added mass), kg m².
    pub inertias: Vec<Named>,
    pub amplitudes_deg: Axis,
    pub frequencies_hz: Axis,
    pub duration_s: f64,
}

/// One Table 2.2 configuration.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch2Config {
    pub n: u32,
    pub spring: String,
    pub inertia: String,
    /// Target wing amplitude (half peak-to-peak), deg.
    pub amplitude_deg: f64,
    pub frequency_hz: f64,
}

/// Calibration program settings (E2.0).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    pub periods: f64,
    pub tolerance_deg: f64,
    pub max_iterations: usize,
}

/// `ch2_step` design (E2.1).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch2StepDesign {
    pub springs: Vec<Named>,
    pub inertias: Vec<Named>,
    pub configs: Vec<Ch2Config>,
    /// Which N values run (all by default).
    pub n_values: Vec<u32>,
    pub periods_before: f64,
    pub periods_after: f64,
    pub step_factor: f64,
    pub repeats: u32,
    pub calibration: Calibration,
}

/// `ch2_crossflow` design (E2.2).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch2FlowDesign {
    pub springs: Vec<Named>,
    pub inertias: Vec<Named>,
    pub configs: Vec<Ch2Config>,
    pub n_values: Vec<u32>,
    /// Periods per pump state.
    pub periods: f64,
    pub pump: Vec<String>,
    pub repeats: u32,
    pub calibration: Calibration,
}

/// `spring_tester` design (E1.1).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringDesign {
    pub springs: Vec<Named>,
    /// Static load test: twist levels visited in order, deg.
    pub static_angles_deg: Axis,
    pub static_hold_s: f64,
    pub static_ramp_deg_s: f64,
    pub cyclic_amplitudes_deg: Axis,
    pub cyclic_frequencies_hz: Axis,
    pub cyclic_cycles: f64,
    pub cyclic_warmup_cycles: f64,
}

#[derive(Debug, Clone)]
pub(crate) enum Job {
    Series {
        k_s: f64,
        i_t: f64,
        drive: series::Drive,
        duration: f64,
        rate: f64,
        calibrate: Option<(f64, Calibration)>,
    },
    SpringStatic {
        k_s: f64,
        angles: Vec<f64>,
        hold: f64,
        ramp: f64,
    },
    SpringCyclic {
        k_s: f64,
        amp: f64,
        f: f64,
        cycles: f64,
        warmup: f64,
    },
}

fn err(p: &Protocol, key: &str, detail: impl Into<String>) -> ProtocolError {
    ProtocolError {
        file: p.file.clone(),
        key: key.to_string(),
        detail: detail.into(),
    }
}

fn lookup(p: &Protocol, list: &[Named], name: &str, key: &str) -> Result<f64, ProtocolError> {
    list.iter()
        .find(|n| n.name == name)
        .map(|n| n.value)
        .ok_or_else(|| err(p, key, format!("`{name}` is not listed")))
}

pub(crate) fn validate(p: &Protocol) -> Result<(), ProtocolError> {
    match p.experiment.kind.as_str() {
        "ch1_sweep" | "ch2_step" | "ch2_crossflow" => p.expect_params(series::PARAMS)?,
        "spring_tester" => p.expect_params(spring_tester::PARAMS)?,
        k => {
            return Err(err(
                p,
                "experiment.kind",
                format!(
                    "unknown twin kind `{k}` (known: {})",
                    crate::KINDS.join(", ")
                ),
            ));
        }
    }
    let trials = plan(p)?;
    let mut seen = std::collections::HashSet::new();
    for t in &trials {
        if !seen.insert(t.id.clone()) {
            return Err(err(p, "design", format!("duplicate trial id `{}`", t.id)));
        }
    }
    if trials.is_empty() {
        return Err(err(p, "design", "the design has no trials"));
    }
    Ok(())
}

fn md(pairs: &[(&str, String)]) -> BTreeMap<String, String> {
    pairs
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect()
}

fn ch2_configs<'a>(
    p: &Protocol,
    configs: &'a [Ch2Config],
    n_values: &[u32],
) -> Result<Vec<&'a Ch2Config>, ProtocolError> {
    n_values
        .iter()
        .map(|n| {
            configs
                .iter()
                .find(|c| c.n == *n)
                .ok_or_else(|| err(p, "design.n_values", format!("no config for N = {n}")))
        })
        .collect()
}

pub(crate) fn plan(p: &Protocol) -> Result<Vec<TrialPlan>, ProtocolError> {
    let mut out = Vec::new();
    match p.experiment.kind.as_str() {
        "ch1_sweep" => {
            let d: Ch1Design = p.design()?;
            let rate = p.rate_hz(1.0)?;
            for s in &d.springs {
                for i in &d.inertias {
                    for a in d.amplitudes_deg.values() {
                        for f in d.frequencies_hz.values() {
                            let id = format!("{}_{}_a{:02}_f{:.2}", s.name, i.name, a, f);
                            out.push(TrialPlan {
                                id,
                                metadata: md(&[
                                    ("spring", s.name.clone()),
                                    ("k_s", fmt_f(s.value)),
                                    ("inertia", i.name.clone()),
                                    ("i_t", fmt_f(i.value)),
                                    ("phi0_deg", fmt_f(a)),
                                    ("f_hz", fmt_f(f)),
                                    ("duration_s", fmt_f(d.duration_s)),
                                    ("rate_hz", fmt_f(rate)),
                                ]),
                                job: Job::Series {
                                    k_s: s.value,
                                    i_t: i.value,
                                    drive: series::Drive {
                                        phi0: a.to_radians(),
                                        f_hz: f,
                                        step: None,
                                        jet: false,
                                    },
                                    duration: d.duration_s,
                                    rate,
                                    calibrate: None,
                                },
                            });
                        }
                    }
                }
            }
        }
        "ch2_step" => {
            let d: Ch2StepDesign = p.design()?;
            for c in ch2_configs(p, &d.configs, &d.n_values)? {
                let k_s = lookup(p, &d.springs, &c.spring, "design.configs.spring")?;
                let i_t = lookup(p, &d.inertias, &c.inertia, "design.configs.inertia")?;
                let rate = p.rate_hz(c.frequency_hz)?;
                let t_step = d.periods_before / c.frequency_hz;
                let duration = (d.periods_before + d.periods_after) / c.frequency_hz;
                for r in 1..=d.repeats {
                    out.push(TrialPlan {
                        id: format!("N{:02}_r{}", c.n, r),
                        metadata: md(&[
                            ("n_target", c.n.to_string()),
                            ("spring", c.spring.clone()),
                            ("k_s", fmt_f(k_s)),
                            ("inertia", c.inertia.clone()),
                            ("i_t", fmt_f(i_t)),
                            ("theta0_target_deg", fmt_f(c.amplitude_deg)),
                            ("f_hz", fmt_f(c.frequency_hz)),
                            ("repeat", r.to_string()),
                            ("periods_before", fmt_f(d.periods_before)),
                            ("periods_after", fmt_f(d.periods_after)),
                            ("step_factor", fmt_f(d.step_factor)),
                            ("step_time_s", fmt_f(t_step)),
                            ("rate_hz", fmt_f(rate)),
                        ]),
                        job: Job::Series {
                            k_s,
                            i_t,
                            drive: series::Drive {
                                phi0: 0.0,
                                f_hz: c.frequency_hz,
                                step: Some((t_step, d.step_factor)),
                                jet: false,
                            },
                            duration,
                            rate,
                            calibrate: Some((c.amplitude_deg.to_radians(), d.calibration.clone())),
                        },
                    });
                }
            }
        }
        "ch2_crossflow" => {
            let d: Ch2FlowDesign = p.design()?;
            for c in ch2_configs(p, &d.configs, &d.n_values)? {
                let k_s = lookup(p, &d.springs, &c.spring, "design.configs.spring")?;
                let i_t = lookup(p, &d.inertias, &c.inertia, "design.configs.inertia")?;
                let rate = p.rate_hz(c.frequency_hz)?;
                for pump in &d.pump {
                    let jet = match pump.as_str() {
                        "off" => false,
                        "on" => true,
                        x => {
                            return Err(err(p, "design.pump", format!("`{x}` is not on/off")));
                        }
                    };
                    for r in 1..=d.repeats {
                        out.push(TrialPlan {
                            id: format!("N{:02}_{}_r{}", c.n, pump, r),
                            metadata: md(&[
                                ("n_target", c.n.to_string()),
                                ("spring", c.spring.clone()),
                                ("k_s", fmt_f(k_s)),
                                ("inertia", c.inertia.clone()),
                                ("i_t", fmt_f(i_t)),
                                ("theta0_target_deg", fmt_f(c.amplitude_deg)),
                                ("f_hz", fmt_f(c.frequency_hz)),
                                ("pump", pump.clone()),
                                ("repeat", r.to_string()),
                                ("periods", fmt_f(d.periods)),
                                ("rate_hz", fmt_f(rate)),
                            ]),
                            job: Job::Series {
                                k_s,
                                i_t,
                                drive: series::Drive {
                                    phi0: 0.0,
                                    f_hz: c.frequency_hz,
                                    step: None,
                                    jet,
                                },
                                duration: d.periods / c.frequency_hz,
                                rate,
                                calibrate: Some((
                                    c.amplitude_deg.to_radians(),
                                    d.calibration.clone(),
                                )),
                            },
                        });
                    }
                }
            }
        }
        "spring_tester" => {
            let d: SpringDesign = p.design()?;
            for s in &d.springs {
                out.push(TrialPlan {
                    id: format!("{}_static", s.name),
                    metadata: md(&[
                        ("spring", s.name.clone()),
                        ("k_nominal", fmt_f(s.value)),
                        ("test", "static".into()),
                        ("hold_s", fmt_f(d.static_hold_s)),
                        (
                            "angles_deg",
                            d.static_angles_deg
                                .values()
                                .iter()
                                .map(|a| fmt_f(*a))
                                .collect::<Vec<_>>()
                                .join(","),
                        ),
                    ]),
                    job: Job::SpringStatic {
                        k_s: s.value,
                        angles: d.static_angles_deg.values(),
                        hold: d.static_hold_s,
                        ramp: d.static_ramp_deg_s,
                    },
                });
                for a in d.cyclic_amplitudes_deg.values() {
                    for f in d.cyclic_frequencies_hz.values() {
                        out.push(TrialPlan {
                            id: format!("{}_cyclic_a{:02}_f{:05.2}", s.name, a, f),
                            metadata: md(&[
                                ("spring", s.name.clone()),
                                ("k_nominal", fmt_f(s.value)),
                                ("test", "cyclic".into()),
                                ("amplitude_deg", fmt_f(a)),
                                ("f_hz", fmt_f(f)),
                                ("cycles", fmt_f(d.cyclic_cycles)),
                                ("warmup_cycles", fmt_f(d.cyclic_warmup_cycles)),
                            ]),
                            job: Job::SpringCyclic {
                                k_s: s.value,
                                amp: a,
                                f,
                                cycles: d.cyclic_cycles,
                                warmup: d.cyclic_warmup_cycles,
                            },
                        });
                    }
                }
            }
        }
        k => {
            return Err(err(
                p,
                "experiment.kind",
                format!("unknown twin kind `{k}`"),
            ));
        }
    }
    Ok(out)
}

fn encoder_channel(topic: &str, sensor: &str, t: &[u64], cpr: u32, c: Vec<i32>) -> RawChannel {
    RawChannel {
        topic: topic.to_string(),
        metadata: BTreeMap::from([("sensor".to_string(), sensor.to_string())]),
        time_ns: t.to_vec(),
        data: RawData::Encoder {
            counts_per_rev: cpr,
            counts: c,
        },
    }
}

pub(crate) fn run(p: &Protocol, t: &TrialPlan, rng: &mut Rng) -> Result<RawTrial, ProtocolError> {
    let rig = &p.experiment.rig;
    match &t.job {
        Job::Series {
            k_s,
            i_t,
            drive,
            duration,
            rate,
            calibrate,
        } => {
            let mut drive = drive.clone();
            let mut extra = BTreeMap::new();
            if let Some((target, cal)) = calibrate {
                let nominal = series::Rig::new(p, *k_s, *i_t, None)?;
                let (phi0, got, it) = series::calibrate(
                    &nominal,
                    drive.f_hz,
                    *target,
                    cal.periods,
                    cal.tolerance_deg.to_radians(),
                    cal.max_iterations,
                );
                drive.phi0 = phi0;
                extra.insert("phi0_deg".to_string(), fmt_f(phi0.to_degrees()));
                extra.insert(
                    "calibration_theta0_deg".to_string(),
                    fmt_f(got.to_degrees()),
                );
                extra.insert("calibration_iterations".to_string(), it.to_string());
            }
            let r = series::Rig::new(p, *k_s, *i_t, Some(rng))?;
            let o = series::simulate(&r, &drive, *duration, *rate, Some(rng));
            let sensor = format!("optical quadrature encoder {} CPR", r.cpr);
            let channels = vec![
                encoder_channel(
                    &format!("/{rig}/motor_encoder"),
                    &sensor,
                    &o.time_ns,
                    r.cpr,
                    o.motor_counts,
                ),
                encoder_channel(
                    &format!("/{rig}/wing_encoder"),
                    &sensor,
                    &o.time_ns,
                    r.cpr,
                    o.wing_counts,
                ),
            ];
            // calibration results are trial metadata
            Ok(RawTrial {
                metadata: extra,
                channels,
            })
        }
        Job::SpringStatic { .. } | Job::SpringCyclic { .. } => spring_tester::run(p, &t.job, rng),
    }
}
