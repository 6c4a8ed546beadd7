//! Trials of the series-elastic rig's protocols: the Ch1 frequency sweep
//! (E1.2), the Ch2 start-up and step (E2.1) and cross-flow (E2.2) runs.
use std::collections::BTreeMap;

use super::md;
use crate::TrialPlan;
use crate::protocol::{Protocol, ProtocolError, fmt_f};
use crate::twins::{
    Calibration, Ch1Design, Ch2Config, Ch2FlowDesign, Ch2StepDesign, Job, Named, SeriesRun, err,
    lookup, series,
};

/// `ch1_sweep`: every spring × inertia × amplitude × frequency.
pub(super) fn ch1_sweep(p: &Protocol) -> Result<Vec<TrialPlan>, ProtocolError> {
    let mut out = Vec::new();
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
                        job: Job::Series(SeriesRun {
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
                            // steady state: transients of Q <~ 5 at
                            // >= 0.5 Hz have decayed after a third
                            truth_from: Some(d.duration_s / 3.0),
                        }),
                    });
                }
            }
        }
    }
    Ok(out)
}

/// `ch2_step`: each N's configuration, stepped in amplitude mid-run.
pub(super) fn ch2_step(p: &Protocol) -> Result<Vec<TrialPlan>, ProtocolError> {
    let mut out = Vec::new();
    let d: Ch2StepDesign = p.design()?;
    for c in ch2_configs(p, &d.configs, &d.n_values)? {
        let run = Ch2Run::new(p, &d.springs, &d.inertias, c)?;
        let t_step = d.periods_before / c.frequency_hz;
        let duration = (d.periods_before + d.periods_after) / c.frequency_hz;
        for r in 1..=d.repeats {
            out.push(TrialPlan {
                id: format!("N{:02}_r{}", c.n, r),
                metadata: run.metadata(&[
                    ("repeat", r.to_string()),
                    ("periods_before", fmt_f(d.periods_before)),
                    ("periods_after", fmt_f(d.periods_after)),
                    ("step_factor", fmt_f(d.step_factor)),
                    ("step_time_s", fmt_f(t_step)),
                ]),
                job: run.job(
                    Some((t_step, d.step_factor)),
                    false,
                    duration,
                    &d.calibration,
                ),
            });
        }
    }
    Ok(out)
}

/// `ch2_crossflow`: each N's configuration with the pump off and on.
pub(super) fn ch2_crossflow(p: &Protocol) -> Result<Vec<TrialPlan>, ProtocolError> {
    let mut out = Vec::new();
    let d: Ch2FlowDesign = p.design()?;
    for c in ch2_configs(p, &d.configs, &d.n_values)? {
        let run = Ch2Run::new(p, &d.springs, &d.inertias, c)?;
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
                    metadata: run.metadata(&[
                        ("pump", pump.clone()),
                        ("repeat", r.to_string()),
                        ("periods", fmt_f(d.periods)),
                    ]),
                    job: run.job(None, jet, d.periods / c.frequency_hz, &d.calibration),
                });
            }
        }
    }
    Ok(out)
}

/// One Table 2.2 configuration as the rig runs it: its spring and inertia
/// looked up, the DAQ rate for its frequency.
struct Ch2Run<'a> {
    c: &'a Ch2Config,
    k_s: f64,
    i_t: f64,
    rate: f64,
}

impl<'a> Ch2Run<'a> {
    fn new(
        p: &Protocol,
        springs: &[Named],
        inertias: &[Named],
        c: &'a Ch2Config,
    ) -> Result<Self, ProtocolError> {
        Ok(Ch2Run {
            c,
            k_s: lookup(p, springs, &c.spring, "design.configs.spring")?,
            i_t: lookup(p, inertias, &c.inertia, "design.configs.inertia")?,
            rate: p.rate_hz(c.frequency_hz)?,
        })
    }

    /// The configuration's trial metadata, and the trial's own `extra`.
    fn metadata(&self, extra: &[(&str, String)]) -> BTreeMap<String, String> {
        let c = self.c;
        let mut m = md(&[
            ("n_target", c.n.to_string()),
            ("spring", c.spring.clone()),
            ("k_s", fmt_f(self.k_s)),
            ("inertia", c.inertia.clone()),
            ("i_t", fmt_f(self.i_t)),
            ("theta0_target_deg", fmt_f(c.amplitude_deg)),
            ("f_hz", fmt_f(c.frequency_hz)),
            ("rate_hz", fmt_f(self.rate)),
        ]);
        m.extend(md(extra));
        m
    }

    /// A run at the configuration's frequency, its drive amplitude
    /// calibrated to the target wing amplitude first.
    fn job(
        &self,
        step: Option<(f64, f64)>,
        jet: bool,
        duration: f64,
        calibration: &Calibration,
    ) -> Job {
        Job::Series(SeriesRun {
            k_s: self.k_s,
            i_t: self.i_t,
            drive: series::Drive {
                phi0: 0.0,
                f_hz: self.c.frequency_hz,
                step,
                jet,
            },
            duration,
            rate: self.rate,
            calibrate: Some((self.c.amplitude_deg.to_radians(), calibration.clone())),
            truth_from: None,
        })
    }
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
