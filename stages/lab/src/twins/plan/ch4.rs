//! Trials of the roboflapper's Ch4 protocols: the K_r × t0/T_n grid
//! (E4.2), the transitions (E4.4) and the entrainment runs (E4.3).
use std::collections::BTreeMap;

use super::{kr_schedule_md, md, pulses_md};
use crate::TrialPlan;
use crate::protocol::{Protocol, ProtocolError, fmt_f};
use crate::twins::{
    Ch4EntrainDesign, Ch4Gains, Ch4GridDesign, Ch4Rig, Ch4TransDesign, Job, torque,
};

fn ch4_job(
    rig: &Ch4Rig,
    g: &Ch4Gains,
    t0: f64,
    f_s: f64,
    kr: Vec<(f64, f64)>,
    sync_fixed: f64,
    duration: f64,
) -> Job {
    Job::Torque(torque::Run {
        stiffness: rig.stiffness,
        inertia: rig.inertia,
        duration,
        controller: torque::Controller::Combined {
            t0,
            r4_ratio: rig.r4_ratio,
            async_gain: g.async_gain,
            sync_torque: g.sync_torque,
            f_s,
            kr,
            sync_fixed,
        },
        pulses: rig.pulses.clone(),
        inertia_change: None,
        obstacle: None,
    })
}

fn rig_md(rig: &Ch4Rig, g: &Ch4Gains) -> BTreeMap<String, String> {
    md(&[
        ("pulses", pulses_md(&rig.pulses)),
        ("stiffness", fmt_f(rig.stiffness)),
        ("inertia", fmt_f(rig.inertia)),
        ("t_n", fmt_f(rig.natural_period())),
        ("r4_ratio", fmt_f(rig.r4_ratio)),
        ("async_gain", fmt_f(g.async_gain)),
        ("sync_torque", fmt_f(g.sync_torque)),
    ])
}

/// `ch4_grid`: every K_r × t0/T_n at one forcing frequency.
pub(super) fn grid(p: &Protocol) -> Result<Vec<TrialPlan>, ProtocolError> {
    let mut out = Vec::new();
    let d: Ch4GridDesign = p.design()?;
    let (tn, g) = (d.rig.natural_period(), d.rig.gains(p)?);
    for kr in d.kr.values() {
        for r in d.t0_over_tn.values() {
            let mut m = rig_md(&d.rig, &g);
            m.extend(md(&[
                ("kr", fmt_f(kr)),
                ("t0_over_tn", fmt_f(r)),
                ("t0_s", fmt_f(r * tn)),
                ("f_s_hz", fmt_f(d.f_s_hz)),
                ("duration_s", fmt_f(d.duration_s)),
            ]));
            out.push(TrialPlan {
                id: format!("kr{kr:.3}_t0r{r:.4}"),
                metadata: m,
                job: ch4_job(
                    &d.rig,
                    &g,
                    r * tn,
                    d.f_s_hz,
                    vec![(0.0, kr)],
                    0.0,
                    d.duration_s,
                ),
            });
        }
    }
    Ok(out)
}

/// `ch4_transitions`: K_r cycled between 0 and 1, one run per f_s/f_a.
pub(super) fn transitions(p: &Protocol) -> Result<Vec<TrialPlan>, ProtocolError> {
    let mut out = Vec::new();
    let d: Ch4TransDesign = p.design()?;
    let (tn, g) = (d.rig.natural_period(), d.rig.gains(p)?);
    // K_r: 0 for hold_async, ramp to 1, hold_sync, ramp back; `cycles` times
    let mut kr = vec![(0.0, 0.0)];
    let mut t = 0.0;
    for _ in 0..d.cycles {
        t += d.hold_async_s;
        kr.push((t, 0.0));
        t += d.ramp_s;
        kr.push((t, 1.0));
        t += d.hold_sync_s;
        kr.push((t, 1.0));
        t += d.ramp_s;
        kr.push((t, 0.0));
    }
    t += d.hold_async_s;
    for ratio in &d.ratios {
        let f_s = ratio * d.f_a_hz;
        let mut m = rig_md(&d.rig, &g);
        m.extend(md(&[
            ("fs_over_fa", fmt_f(*ratio)),
            ("f_a_hz", fmt_f(d.f_a_hz)),
            ("f_s_hz", fmt_f(f_s)),
            ("t0_over_tn", fmt_f(g.t0_over_tn)),
            ("kr_schedule", kr_schedule_md(&kr)),
            ("duration_s", fmt_f(t)),
        ]));
        out.push(TrialPlan {
            id: format!("ratio{ratio:.2}"),
            metadata: m,
            job: ch4_job(&d.rig, &g, g.t0_over_tn * tn, f_s, kr.clone(), 0.0, t),
        });
    }
    Ok(out)
}

/// `ch4_entrainment`: each forcing level F_s*/F_s × forcing frequency.
pub(super) fn entrainment(p: &Protocol) -> Result<Vec<TrialPlan>, ProtocolError> {
    let mut out = Vec::new();
    let d: Ch4EntrainDesign = p.design()?;
    let (tn, g) = (d.rig.natural_period(), d.rig.gains(p)?);
    for lv in &d.levels {
        for f in d.f_s_hz.values() {
            let mut m = rig_md(&d.rig, &g);
            m.extend(md(&[
                ("fs_star_over_fs", fmt_f(*lv)),
                ("f_s_hz", fmt_f(f)),
                ("t0_over_tn", fmt_f(g.t0_over_tn)),
                ("duration_s", fmt_f(d.duration_s)),
            ]));
            out.push(TrialPlan {
                id: format!("F{lv:.1}_fs{f:.3}"),
                metadata: m,
                job: ch4_job(
                    &d.rig,
                    &g,
                    g.t0_over_tn * tn,
                    f,
                    vec![(0.0, 0.0)],
                    lv * g.sync_torque,
                    d.duration_s,
                ),
            });
        }
    }
    Ok(out)
}
