//! Trials of the torque-controlled roboflapper's Ch3 protocol (E3.1-E3.3):
//! the mu and inertia sweeps and the design's explicit trials.
use super::{md, pulses_md};
use crate::TrialPlan;
use crate::protocol::{Protocol, ProtocolError, fmt_f};
use crate::twins::{Ch3Design, Ch3Trial, Job, err, torque};

/// `ch3_async`: the mu sweep, the inertia sweep, then the explicit trials.
pub(super) fn ch3_async(p: &Protocol) -> Result<Vec<TrialPlan>, ProtocolError> {
    let mut out = Vec::new();
    let d: Ch3Design = p.design()?;
    let mut trials: Vec<Ch3Trial> = Vec::new();
    let blank = |id: String, mu: f64| Ch3Trial {
        id,
        mu,
        inertia: None,
        duration_s: None,
        controller: None,
        sync_torque: None,
        sync_f_hz: None,
        pulses: None,
        inertia_change: None,
        obstacle: None,
    };
    for mu in &d.mu_sweep {
        trials.push(blank(format!("mu_{mu:.2}"), *mu));
    }
    if !d.inertia_sweep.is_empty() {
        let mu = d
            .mu_fixed
            .ok_or_else(|| err(p, "design.mu_fixed", "required with inertia_sweep"))?;
        for i in &d.inertia_sweep {
            let mut t = blank(format!("I_{:.2}e-3", i * 1e3), mu);
            t.inertia = Some(*i);
            trials.push(t);
        }
    }
    trials.extend(d.trials.iter().cloned());
    for t in trials {
        let inertia = t.inertia.unwrap_or(d.inertia);
        let duration = t.duration_s.unwrap_or(d.duration_s);
        let controller = match t.controller.as_deref().unwrap_or("dsa") {
            "dsa" => torque::Controller::Dsa {
                mu: t.mu,
                r3: d.r3,
                kappa: d.kappa,
            },
            "sync" => torque::Controller::Sync {
                torque: t
                    .sync_torque
                    .ok_or_else(|| err(p, "design.trials.sync_torque", "required for sync"))?,
                f_hz: t
                    .sync_f_hz
                    .ok_or_else(|| err(p, "design.trials.sync_f_hz", "required for sync"))?,
            },
            x => {
                return Err(err(
                    p,
                    "design.trials.controller",
                    format!("`{x}` is not dsa/sync"),
                ));
            }
        };
        let mut m = md(&[
            (
                "controller",
                t.controller.clone().unwrap_or_else(|| "dsa".into()),
            ),
            ("mu", fmt_f(t.mu)),
            ("r3", fmt_f(d.r3)),
            ("kappa", fmt_f(d.kappa)),
            ("stiffness", fmt_f(d.stiffness)),
            ("inertia", fmt_f(inertia)),
            ("duration_s", fmt_f(duration)),
        ]);
        if let (Some(a), Some(f)) = (t.sync_torque, t.sync_f_hz) {
            m.insert("sync_torque".into(), fmt_f(a));
            m.insert("sync_f_hz".into(), fmt_f(f));
        }
        if let Some(ic) = &t.inertia_change {
            m.insert("inertia_change_s".into(), fmt_f(ic.time_s));
            m.insert("inertia_after".into(), fmt_f(ic.inertia));
        }
        if let Some(o) = &t.obstacle {
            m.insert("obstacle_insert_s".into(), fmt_f(o.insert_s));
            m.insert("obstacle_remove_s".into(), fmt_f(o.remove_s));
            m.insert("obstacle_angle_deg".into(), fmt_f(o.angle_deg));
        }
        let pulses = t.pulses.clone().unwrap_or_else(|| d.pulses.clone());
        m.insert("pulses".into(), pulses_md(&pulses));
        out.push(TrialPlan {
            id: t.id.clone(),
            metadata: m,
            job: Job::Torque(torque::Run {
                stiffness: d.stiffness,
                inertia,
                duration,
                controller,
                pulses,
                inertia_change: t.inertia_change.clone(),
                obstacle: t.obstacle.clone(),
            }),
        });
    }
    Ok(out)
}
