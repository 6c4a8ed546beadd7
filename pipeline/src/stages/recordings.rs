//! Real recordings: the Aurora DMC files of `data/recordings/aurora/` (not
//! hawkmoth data: a twitch, a tetanus and a work loop from workloopR's
//! examples) read and analysed as `springwing muscle` does: the isometric
//! traces with their timing marks (Figure R.1), the work loop's cycles with
//! their work and power (Figure R.2).

use anyhow::{Context, Result};
use springwing_figures::panels;
use springwing_figures::recordings::{LoopCycle, Mark, isometric_trace, work_loop_trace};
use springwing_metrics::muscle::work_loop::WorkLoopOptions;

use super::figure::{self, Source};
use crate::muscle::{MuscleOptions, analyse};
use crate::stage::{Ctx, NoParams, Stage};
use crate::table::Col;

const DIR: &str = "data/recordings/aurora";

pub fn real_recordings() -> Stage {
    Stage::new("real_recordings", file!(), run)
        .path(DIR, &[".ddf"])
        .outputs(&figure::OUTPUTS)
}

fn run(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let dir = ctx.path(DIR)?;
    let mut svgs = Vec::new();
    let mut sentences = Vec::new();
    let (mut name, mut mark, mut time, mut force) = (vec![], vec![], vec![], vec![]);
    for (file, window) in [("twitch.ddf", (0.09, 0.2)), ("tetanus.ddf", (0.09, 0.45))] {
        let points = MuscleOptions {
            rising: vec![10.0, 90.0],
            relaxing: vec![90.0, 50.0],
            ..Default::default()
        };
        let report = analyse(&dir.join(file), &points)?;
        let rec = springwing_ingest::ddf::read_ddf(&dir.join(file))?;
        let (_, f, _) = rec.length_force_stim()?;
        let t = report
            .timing
            .as_ref()
            .with_context(|| format!("{file} is not an isometric recording"))?;
        let mut marks = vec![
            Mark {
                label: "stimulus".into(),
                time_s: t.time_stim_s,
                force: t.force_stim,
            },
            Mark {
                label: "peak".into(),
                time_s: t.time_peak_s,
                force: t.force_peak,
            },
        ];
        marks.extend(t.rising.iter().map(|p| Mark {
            label: format!("rising {} %", p.percent),
            time_s: p.time_s,
            force: p.force,
        }));
        marks.extend(t.relaxing.iter().map(|p| Mark {
            label: format!("relaxing {} %", p.percent),
            time_s: p.time_s,
            force: p.force,
        }));
        for m in &marks {
            name.push(file.to_string());
            mark.push(m.label.clone());
            time.push(m.time_s);
            force.push(m.force);
        }
        svgs.push((
            report.experiment.to_string(),
            isometric_trace(&rec.time_s(), &f, &marks, window),
        ));
        sentences.push(format!(
            "{}: stimulus at {:.4} s, peak {:.1} mN at {:.4} s ({:.1} ms after the stimulus)",
            report.experiment,
            t.time_stim_s,
            t.force_peak,
            t.time_peak_s,
            t.time_to_peak_s() * 1e3
        ));
    }
    let svg = panels::small_multiples_of(&svgs).map_err(anyhow::Error::msg)?;
    let caption = format!(
        "Force of two real recordings from an Aurora Scientific dual-mode lever (the instrument of App. D.1.2), \
         read from the DMC `.ddf` files as written and timed as the reference package workloopR times them \
         (stimulus and peak at the first maximum of each trace; the rising 10 and 90 % points the first samples \
         above those shares of the rise, the relaxing 90 and 50 % points the last; a tetanus has none). \
         {}. These are not hawkmoth data: they are workloopR's example files (GPL ≥ 3), shown so that the \
         muscle analyses run on real recordings in the rig's own format.",
        sentences.join("; ")
    );
    figure::publish(
        ctx,
        "Figure R.1",
        "A twitch and a tetanus recorded on an Aurora muscle lever",
        &caption,
        Source::Recorded {
            description: "Aurora DMC files from workloopR (rOpenSci), GPL ≥ 3, not hawkmoth data"
                .into(),
        },
        &svg,
        vec![
            Col::str("file", name),
            Col::str("mark", mark),
            Col::f64("time_s", time),
            Col::f64("force_mN", force),
        ],
    )
}

/// The lever's gear ratio in `workloop.ddf`: "this experiment involved
/// using a gear ratio of 2" (workloopR's vignette "Analyzing work loop
/// experiments"); the file itself does not record it.
const WORK_LOOP_GEAR_RATIO: f64 = 2.0;

pub fn real_work_loop() -> Stage {
    Stage::new("real_work_loop", file!(), run_work_loop)
        .path(DIR, &[".ddf"])
        .outputs(&figure::OUTPUTS)
}

fn run_work_loop(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let path = ctx.path(DIR)?.join("workloop.ddf");
    let opts = MuscleOptions {
        work_loop: WorkLoopOptions {
            gear_ratio: WORK_LOOP_GEAR_RATIO,
            ..Default::default()
        },
        ..Default::default()
    };
    let report = analyse(&path, &opts)?;
    let rec = springwing_ingest::ddf::read_ddf(&path)?;
    let (length, force, _) = rec.length_force_stim()?;
    let gr = WORK_LOOP_GEAR_RATIO;
    let cycles: Vec<LoopCycle> = report
        .cycles
        .iter()
        .map(|c| LoopCycle {
            label: format!("cycle {}", c.label),
            length_mm: length[c.start..c.end].iter().map(|l| l / gr).collect(),
            force: force[c.start..c.end].iter().map(|f| f * gr).collect(),
        })
        .collect();
    let svg = work_loop_trace(&cycles).map_err(anyhow::Error::msg)?;
    let each: Vec<String> = report
        .cycles
        .iter()
        .map(|c| {
            format!(
                "cycle {} (the recording's {}th) {:.3} mJ and {:.1} mW",
                c.label,
                c.number,
                c.work_j * 1e3,
                c.net_power_w * 1e3
            )
        })
        .collect();
    let caption = format!(
        "A real work loop from the same Aurora lever: the muscle lengthened and shortened sinusoidally at \
         {} Hz and stimulated in each cycle, split into cycles from L0 to L0 and analysed as workloopR's \
         `select_cycles` and `analyze_workloop` do (gear ratio {gr}; work is −∮F dL, net power the mean of \
         force times filtered shortening velocity): {}. workloopR's example file (GPL ≥ 3), not hawkmoth data.",
        report.cycle_hz.unwrap_or(f64::NAN),
        each.join("; ")
    );
    figure::publish(
        ctx,
        "Figure R.2",
        "A work loop recorded on an Aurora muscle lever",
        &caption,
        Source::Recorded {
            description: "Aurora DMC file from workloopR (rOpenSci), GPL ≥ 3, not hawkmoth data"
                .into(),
        },
        &svg,
        vec![
            Col::str(
                "cycle",
                report.cycles.iter().map(|c| c.label.to_string()).collect(),
            ),
            Col::f64("work_J", report.cycles.iter().map(|c| c.work_j).collect()),
            Col::f64(
                "net_power_W",
                report.cycles.iter().map(|c| c.net_power_w).collect(),
            ),
        ],
    )
}
