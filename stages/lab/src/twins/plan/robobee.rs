//! Trials of the RoboBee twin: the dSA runs (E3.4) and the synchronous to
//! asynchronous transitions (E4.5).
use super::{kr_schedule_md, md};
use crate::TrialPlan;
use crate::protocol::{Protocol, ProtocolError, fmt_f};
use crate::twins::{BeeDsaDesign, BeeTransDesign, Job, robobee};

/// `robobee_dsa`: the design's trials, mu given per unit inertia.
pub(super) fn dsa(p: &Protocol) -> Result<Vec<TrialPlan>, ProtocolError> {
    let mut out = Vec::new();
    let d: BeeDsaDesign = p.design()?;
    let inertia = p.param("inertia")?;
    for t in &d.trials {
        let dur = t.duration_s.unwrap_or(d.duration_s);
        let end = t.mu_hat_end.unwrap_or(t.mu_hat);
        let vort = t.vortices.clone().unwrap_or_else(|| d.vortices.clone());
        out.push(TrialPlan {
            id: t.id.clone(),
            metadata: md(&[
                ("mu_hat", fmt_f(t.mu_hat)),
                ("mu_hat_end", fmt_f(end)),
                ("mu", fmt_f(t.mu_hat * inertia)),
                ("r3", fmt_f(d.r3)),
                ("kappa", fmt_f(d.kappa)),
                ("v_max", fmt_f(d.v_max)),
                ("duration_s", fmt_f(dur)),
                (
                    "vortex_times_s",
                    vort.iter()
                        .map(|v| fmt_f(v.time_s))
                        .collect::<Vec<_>>()
                        .join(","),
                ),
            ]),
            job: Job::Bee(robobee::BeeRun {
                duration: dur,
                v_max: d.v_max,
                law: robobee::Law::Dsa {
                    mu: t.mu_hat * inertia,
                    mu_end: end * inertia,
                    r3: d.r3,
                    kappa: d.kappa,
                },
                vortices: vort,
                theta0: d.theta0_deg.to_radians(),
            }),
        });
    }
    Ok(out)
}

/// `robobee_transitions`: one run per synchronous frequency, K_r ramped
/// from 1 to 0.
pub(super) fn transitions(p: &Protocol) -> Result<Vec<TrialPlan>, ProtocolError> {
    let mut out = Vec::new();
    let d: BeeTransDesign = p.design()?;
    let t0 = d.t0();
    let (async_gain, sync_force) = (p.param("async_gain")?, p.param("sync_force")?);
    let kr = vec![(0.0, 1.0), (d.sync_s, 1.0), (d.sync_s + d.ramp_s, 0.0)];
    let dur = d.sync_s + d.ramp_s + d.async_s;
    for f in &d.f_s_hz {
        out.push(TrialPlan {
            id: format!("fs{f:03.0}"),
            metadata: md(&[
                ("f_s_hz", fmt_f(*f)),
                ("r3", fmt_f(d.r3)),
                ("r4_ratio", fmt_f(d.r4_ratio)),
                ("t0_s", fmt_f(t0)),
                ("async_gain", fmt_f(async_gain)),
                ("sync_force", fmt_f(sync_force)),
                ("v_max", fmt_f(d.v_max)),
                ("kr_schedule", kr_schedule_md(&kr)),
                ("duration_s", fmt_f(dur)),
            ]),
            job: Job::Bee(robobee::BeeRun {
                duration: dur,
                v_max: d.v_max,
                law: robobee::Law::Combined {
                    t0,
                    r4_ratio: d.r4_ratio,
                    async_gain,
                    sync_force,
                    f_s: *f,
                    kr: kr.clone(),
                },
                vortices: vec![],
                theta0: d.theta0_deg.to_radians(),
            }),
        });
    }
    Ok(out)
}
