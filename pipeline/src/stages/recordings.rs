//! Real recordings: the Aurora DMC files of `data/recordings/aurora/` (not
//! hawkmoth data: a twitch and a tetanus from workloopR's examples) read and
//! timed as `springwing muscle` does, drawn with their timing marks.

use anyhow::Result;
use springwing_figures::panels;
use springwing_figures::recordings::{Mark, isometric_trace};

use super::figure::{self, Source};
use crate::muscle::analyse;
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
        let report = analyse(&dir.join(file), &[10.0, 90.0], &[90.0, 50.0])?;
        let rec = springwing_ingest::ddf::read_ddf(&dir.join(file))?;
        let (_, f, _) = rec.length_force_stim()?;
        let t = &report.timing;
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
            isometric_trace(&rec.time_s(), &f, &marks, window).map_err(anyhow::Error::msg)?,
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
    let svg = panels::grid(&svgs, 2).map_err(anyhow::Error::msg)?;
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
            description: "Aurora DMC files from workloopR, not hawkmoth data".into(),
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
