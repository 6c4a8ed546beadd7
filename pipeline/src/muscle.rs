//! `springwing muscle FILE`: the analyses of one muscle-lever recording
//! outside the report, as `simulate` and `asr` run one model: read the
//! Aurora `.ddf` file, tell a twitch or tetanus from its protocol, time it.

use std::path::Path;

use anyhow::{Result, bail};
use serde::Serialize;
use springwing_ingest::ddf::{Experiment, read_ddf};
use springwing_metrics::muscle::isometric::{IsometricTiming, isometric_timing};

/// What `springwing muscle` reports of one recording.
#[derive(Debug, Serialize)]
pub struct MuscleReport {
    pub file: String,
    pub experiment: &'static str,
    pub sample_hz: f64,
    pub timing: IsometricTiming,
}

/// Reads and times an isometric recording at the given set points (percent);
/// a tetanus takes no relaxing points, as in workloopR.
pub fn analyse(path: &Path, rising: &[f64], relaxing: &[f64]) -> Result<MuscleReport> {
    let rec = read_ddf(path)?;
    let (_, force, stim) = rec.length_force_stim()?;
    let relaxing = match rec.experiment {
        Experiment::Twitch => relaxing,
        Experiment::Tetanus => &[],
        Experiment::WorkLoop => bail!(
            "{}: a work-loop recording; `springwing muscle` times twitches and tetani so far",
            path.display()
        ),
    };
    let timing = isometric_timing(&rec.time_s(), &force, &stim, rising, relaxing)
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    Ok(MuscleReport {
        file: path
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .into(),
        experiment: rec.experiment.name(),
        sample_hz: rec.sample_hz,
        timing,
    })
}

/// The report as a table, one row per mark.
pub fn format(r: &MuscleReport) -> String {
    let t = &r.timing;
    let mut out = format!(
        "{} ({}, {} Hz)\nmark                time (s)   force (mN)\n",
        r.file, r.experiment, r.sample_hz
    );
    let mut row = |mark: String, time: f64, force: f64| {
        out.push_str(&format!("{mark:<18} {time:>9.4} {force:>12.4}\n"));
    };
    row("stimulus".into(), t.time_stim_s, t.force_stim);
    row("peak".into(), t.time_peak_s, t.force_peak);
    for p in &t.rising {
        row(format!("rising {} %", p.percent), p.time_s, p.force);
    }
    for p in &t.relaxing {
        row(format!("relaxing {} %", p.percent), p.time_s, p.force);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn recording(name: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../data/recordings/aurora")
            .join(name)
    }

    /// workloopR 1.1.4's own results for its shipped recordings, printed in
    /// its vignette "Calculating twitch kinetics" (docs/articles/
    /// Calculating-twitch-kinetics.html, repository ropensci/workloopR,
    /// commit 2ed0f7f): rounded there to 4 decimals (times to the sample).
    #[test]
    fn twitch_and_tetanus_match_workloopr() {
        let close = |ours: f64, theirs: f64| (ours - theirs).abs() <= 1e-4 * theirs.abs().max(1.0);
        let r = analyse(
            &recording("twitch.ddf"),
            &[5.0, 10.0, 25.0, 50.0, 75.0, 90.0, 95.0],
            &[90.0, 50.0],
        )
        .unwrap();
        assert_eq!(r.experiment, "twitch");
        let t = &r.timing;
        for (ours, theirs) in [
            (t.time_stim_s, 0.1002),
            (t.force_stim, 224.067),
            (t.time_peak_s, 0.1141),
            (t.force_peak, 412.4495),
            (t.time_to_peak_s(), 0.0139),
        ] {
            assert!(close(ours, theirs), "{ours} vs workloopR {theirs}");
        }
        let rising = [
            (0.1044, 234.712),
            (0.1048, 244.389),
            (0.1057, 273.743),
            (0.107, 321.0),
            (0.1087, 366.1605),
            (0.1107, 393.9015),
            (0.1118, 403.579),
        ];
        for (p, (time, force)) in t.rising.iter().zip(rising) {
            assert!(
                close(p.time_s, time) && close(p.force, force),
                "{p:?} vs {time}, {force}"
            );
        }
        let relaxing = [(0.1198, 394.063), (0.1311, 318.2585)];
        for (p, (time, force)) in t.relaxing.iter().zip(relaxing) {
            assert!(
                close(p.time_s, time) && close(p.force, force),
                "{p:?} vs {time}, {force}"
            );
        }

        let r = analyse(&recording("tetanus.ddf"), &[25.0, 50.0, 75.0], &[90.0]).unwrap();
        assert_eq!(r.experiment, "tetanus");
        let t = &r.timing;
        assert!(t.relaxing.is_empty());
        for (ours, theirs) in [
            (t.time_stim_s, 0.1002),
            (t.force_stim, 141.0045),
            (t.time_peak_s, 0.1364),
            (t.force_peak, 2626.289),
            (t.rising[0].time_s, 0.1135),
            (t.rising[0].force, 763.4095),
            (t.rising[1].time_s, 0.1184),
            (t.rising[1].force, 1391.462),
            (t.rising[2].time_s, 0.1236),
            (t.rising[2].force, 2013.873),
        ] {
            assert!(close(ours, theirs), "{ours} vs workloopR {theirs}");
        }
    }

    #[test]
    fn each_malformed_recording_gets_its_own_named_error() {
        for (name, expected) in [
            (
                "bad/bad_units.ddf",
                "line 8: Units: channel AI0 is in \"inch\"",
            ),
            (
                "bad/invalid_exp.ddf",
                "the first stimulus command is Some(\"Stimulus-Strange\")",
            ),
            ("bad/non-numeric.ddf", "AI5: \"\\\"a\\\"\" is not a number"),
        ] {
            let e = format!("{:#}", analyse(&recording(name), &[10.0], &[]).unwrap_err());
            assert!(
                e.contains(name.trim_start_matches("bad/")) && e.contains(expected),
                "{name}: {e}"
            );
        }
    }
}
