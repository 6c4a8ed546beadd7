//! What a twin knows beyond a single trial's run: true values of a
//! protocol's configurations (from its model, noise-free), and those that
//! need several trials' truths.
use rayon::prelude::*;

use super::{Ch1Design, ch2, series, torque_truth};
use crate::TrialPlan;
use crate::protocol::{Protocol, ProtocolError};
use crate::truth::Truth;

/// What a twin knows about a protocol as a whole: true values of
/// configurations shared by several trials (a configuration's natural
/// frequency, N and Q), computed from the twin's own model, noise-free.
pub(crate) fn truth(p: &Protocol) -> Result<Vec<Truth>, ProtocolError> {
    match p.experiment.kind.as_str() {
        "ch1_sweep" => {
            // Natural frequency of each configuration: the spring's storage
            // stiffness (which rises with frequency) against the total
            // inertia, added mass included; nominal rig, small twists.
            let d: Ch1Design = p.design()?;
            let mut out = Vec::new();
            let mut curves = Vec::new();
            for s in &d.springs {
                for i in &d.inertias {
                    let rig = series::Rig::new(p, &s.name, s.value, i.value, None)?;
                    out.push(Truth::new(
                        "natural_frequency_hz",
                        format!("{}_{}", s.name, i.name),
                        rig.spring.natural_frequency_hz(rig.inertia_total),
                    ));
                    for a in d.amplitudes_deg.values() {
                        curves.push((format!("{}_{}_a{:02}", s.name, i.name, a), rig.clone(), a));
                    }
                }
            }
            // Each resonance curve's peak frequency f_r and Q as §1.3.3
            // defines it (f_r/Δf at half power), on the noise-free rig's own
            // gain curve: the analysis
            // estimates this width from 0.2 Hz steps. (2π × kinetic energy
            // over the energy lost per cycle is not what a width measures
            // when the damping grows with amplitude: under quadratic drag the
            // half-power width is √(3/2) times the linear one.)
            let mut scan = d.frequencies_hz.values();
            scan.sort_by(f64::total_cmp);
            let qs: Vec<Vec<Truth>> =
                curves
                    .par_iter()
                    .map(|(id, rig, a)| {
                        let phi0 = a.to_radians();
                        series::half_power_q(&|f| series::steady_gain(rig, phi0, f), &scan)
                            .map_or_else(Vec::new, |(f_r, q)| {
                                vec![
                                    Truth::new("resonant_frequency_hz", id.clone(), f_r),
                                    Truth::new("half_power_q", id.clone(), q),
                                ]
                            })
                    })
                    .collect();
            out.extend(qs.into_iter().flatten());
            Ok(out)
        }
        _ => Ok(Vec::new()),
    }
}

/// Truths that need every trial of the protocol (the entrained band of each
/// forcing level, from the trials' own truth).
pub(crate) fn summarise(p: &Protocol, trials: &[TrialPlan], values: &mut Vec<Truth>) {
    if p.experiment.kind != "ch4_entrainment" {
        return;
    }
    let locked: Vec<(f64, f64, bool)> = trials
        .iter()
        .filter_map(|t| {
            let g = |k: &str| t.metadata.get(k)?.parse::<f64>().ok();
            let e = values
                .iter()
                .find(|v| v.trial == t.id && v.quantity == "entrained")?;
            Some((g("fs_star_over_fs")?, g("f_s_hz")?, e.value == 1.0))
        })
        .collect();
    values.extend(torque_truth::entrained_bands(&locked));
}

/// True values that need several trials' truths (a cross-flow
/// configuration's pump-on over pump-off amplitude).
pub(crate) fn derived(p: &Protocol, values: &[Truth]) -> Vec<Truth> {
    match p.experiment.kind.as_str() {
        "ch2_crossflow" => ch2::flow_ratios(values),
        _ => Vec::new(),
    }
}
