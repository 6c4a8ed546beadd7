//! Trials of the spring tester (E1.1): per spring, one static load test
//! and a cyclic test per amplitude and frequency.
use super::md;
use crate::TrialPlan;
use crate::protocol::{Protocol, ProtocolError, fmt_f};
use crate::twins::{Job, SpringDesign};

pub(super) fn spring_tester(p: &Protocol) -> Result<Vec<TrialPlan>, ProtocolError> {
    let mut out = Vec::new();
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
    Ok(out)
}
