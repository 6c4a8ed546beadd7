//! `springwing muscle FILE`: the analyses of one muscle-lever recording
//! outside the report, as `simulate` and `asr` run one model: read the
//! Aurora `.ddf` file, tell a twitch, tetanus or work loop from its protocol,
//! and time it (isometric) or give each cycle's work and power (work loop).

use std::path::Path;

use anyhow::{Result, bail};
use serde::Serialize;
use springwing_ingest::ddf::{Experiment, read_ddf};
use springwing_metrics::muscle::isometric::{IsometricTiming, isometric_timing};
use springwing_metrics::muscle::work_loop::{
    WorkLoopCycle, WorkLoopOptions, stimulus_phase, work_loop,
};

/// What `springwing muscle` reports of one recording.
#[derive(Debug, Serialize)]
pub struct MuscleReport {
    pub file: String,
    pub experiment: &'static str,
    pub sample_hz: f64,
    /// A twitch's or tetanus's timing.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub timing: Option<IsometricTiming>,
    /// A work loop's cycle frequency (Hz, from its sine-wave command).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cycle_hz: Option<f64>,
    /// A work loop's stimulus phase, percent of a cycle from the length
    /// peak (wrapped to ±50 %; workloopR's `phase` with `phase_from_peak`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stimulus_phase_pct: Option<f64>,
    /// How a work loop was cut into cycles (`lo`, `p2p`, `t2t`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cycle_def: Option<&'static str>,
    /// A work loop's kept cycles.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub cycles: Vec<WorkLoopCycle>,
}

/// What to compute: the isometric set points (percent; a tetanus takes no
/// relaxing points, as in workloopR) and the work-loop options.
#[derive(Debug, Clone, Default)]
pub struct MuscleOptions {
    pub rising: Vec<f64>,
    pub relaxing: Vec<f64>,
    pub work_loop: WorkLoopOptions,
}

/// The cycle frequency of a work loop: the first field of its `Sine Wave`
/// command (frequency, amplitude, cycles), as workloopR reads it.
fn cycle_hz(rec: &springwing_ingest::ddf::Recording, path: &Path) -> Result<f64> {
    let sine = rec
        .protocol
        .iter()
        .find(|s| s.action.contains("Sine"))
        .ok_or_else(|| {
            anyhow::anyhow!(
                "{}: a work loop without a Sine Wave command",
                path.display()
            )
        })?;
    let first = sine.parameters.split(',').next().unwrap_or("").trim();
    match first.parse::<f64>() {
        Ok(f) if f > 0.0 => Ok(f),
        _ => bail!(
            "{}: Sine Wave command {:?}: its first field (the cycle frequency) is not a positive number",
            path.display(),
            sine.parameters
        ),
    }
}

/// Reads a recording and analyses it as its protocol says it is.
pub fn analyse(path: &Path, opts: &MuscleOptions) -> Result<MuscleReport> {
    let rec = read_ddf(path)?;
    let (length, force, stim) = rec.length_force_stim()?;
    let named = |e: &dyn std::fmt::Display| anyhow::anyhow!("{}: {e}", path.display());
    let (mut timing, mut cycles, mut hz, mut phase) = (None, Vec::new(), None, None);
    match rec.experiment {
        Experiment::Twitch | Experiment::Tetanus => {
            let relaxing: &[f64] = match rec.experiment {
                Experiment::Twitch => &opts.relaxing,
                _ => &[],
            };
            timing = Some(
                isometric_timing(&rec.time_s(), &force, &stim, &opts.rising, relaxing)
                    .map_err(|e| named(&e))?,
            );
        }
        Experiment::WorkLoop => {
            let f = cycle_hz(&rec, path)?;
            cycles = work_loop(&length, &force, rec.sample_hz, f, &opts.work_loop)
                .map_err(|e| named(&e))?;
            phase = Some(
                stimulus_phase(&length, &stim, rec.sample_hz, f, true).map_err(|e| named(&e))?,
            );
            hz = Some(f);
        }
    }
    Ok(MuscleReport {
        file: path
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .into(),
        experiment: rec.experiment.name(),
        sample_hz: rec.sample_hz,
        timing,
        cycle_hz: hz,
        stimulus_phase_pct: phase,
        cycle_def: hz.map(|_| opts.work_loop.cycle_def.name()),
        cycles,
    })
}

/// The cycles of `--cycles`: `A:B` (inclusive, as R's `4:6`), `A,B,...`,
/// or one number, each from 1.
pub fn parse_cycles(spec: &str) -> Result<Vec<usize>> {
    let number = |s: &str| -> Result<usize> {
        match s.trim().parse::<usize>() {
            Ok(n) if n >= 1 => Ok(n),
            _ => {
                bail!("--cycles {spec:?}: `{s}` is not a cycle number (cycles are numbered from 1)")
            }
        }
    };
    if let Some((a, b)) = spec.split_once(':') {
        let (a, b) = (number(a)?, number(b)?);
        if a > b {
            bail!("--cycles {spec:?}: the range runs backwards");
        }
        return Ok((a..=b).collect());
    }
    spec.split(',').map(number).collect()
}

/// The report as a table, one row per mark or per cycle.
pub fn format(r: &MuscleReport) -> String {
    let mut out = format!("{} ({}, {} Hz)\n", r.file, r.experiment, r.sample_hz);
    if let Some(def) = r.cycle_def {
        out.push_str(&format!(
            "cycles {def} at {} Hz; stimulus phase {:.2} % of a cycle after the length peak\n",
            r.cycle_hz.unwrap_or(f64::NAN),
            r.stimulus_phase_pct.unwrap_or(f64::NAN)
        ));
    }
    if !r.cycles.is_empty() {
        out.push_str("cycle  number  samples          work (J)     net power (W)\n");
        for c in &r.cycles {
            out.push_str(&format!(
                "{:<6} {:>6}  {:>6}–{:<6}  {:>12.9} {:>14.8}\n",
                c.label, c.number, c.start, c.end, c.work_j, c.net_power_w
            ));
        }
    }
    let Some(t) = &r.timing else {
        return out;
    };
    out.push_str("mark                time (s)   force (mN)\n");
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
    use springwing_metrics::muscle::work_loop::CycleDef;

    fn recording(name: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../data/recordings/aurora")
            .join(name)
    }

    /// workloopR 1.1.4's own results for its shipped recordings, printed in
    /// its vignette "Calculating twitch kinetics" (docs/articles/
    /// Calculating-twitch-kinetics.html, repository ropensci/workloopR,
    /// commit 2ed0f7f): rounded there to 4 decimals (times to the sample).
    fn points(rising: &[f64], relaxing: &[f64]) -> MuscleOptions {
        MuscleOptions {
            rising: rising.to_vec(),
            relaxing: relaxing.to_vec(),
            ..Default::default()
        }
    }

    /// workloopR's results for its shipped work loop, printed in its vignette
    /// "Analyzing work loop experiments" (docs/articles/Analyzing-workloops.html,
    /// ropensci/workloopR): `read_ddf() |> fix_GR(2) |> select_cycles("lo",
    /// 4:6) |> analyze_workloop(GR = 1, simplify = TRUE)`, printed to 7
    /// significant digits.
    #[test]
    fn work_loop_cycles_match_workloopr() {
        let opts = MuscleOptions {
            work_loop: WorkLoopOptions {
                gear_ratio: 2.0,
                ..Default::default()
            },
            ..Default::default()
        };
        let r = analyse(&recording("workloop.ddf"), &opts).unwrap();
        assert_eq!((r.experiment, r.cycle_hz), ("workloop", Some(28.0)));
        let published = [
            ('a', 0.003007098, 0.09085517),
            ('b', 0.003282334, 0.09870268),
            ('c', 0.003601049, 0.09812219),
        ];
        assert_eq!(r.cycles.len(), 3);
        for (c, (label, work, power)) in r.cycles.iter().zip(published) {
            let close = |ours: f64, theirs: f64| (ours - theirs).abs() <= 5e-7 * theirs.abs();
            assert!(
                c.label == label && close(c.work_j, work) && close(c.net_power_w, power),
                "{c:?} vs workloopR {label} {work} J {power} W"
            );
        }
    }

    /// workloopR's results for the same file cut peak to peak, printed in
    /// its reference page of `analyze_workloop` (Examples:
    /// docs.ropensci.org/workloopR/reference/analyze_workloop.html, also
    /// man/analyze_workloop.Rd of ropensci/workloopR): `select_cycles(wl_dat,
    /// cycle_def = "p2p", keep_cycles = 3:5) |> analyze_workloop(GR = 2)`,
    /// its summary table to 7 significant digits, "Total Cycles
    /// (peak-to-peak): 6", and 357 samples in each kept cycle
    /// (`select_cycles`' own example).
    #[test]
    fn peak_to_peak_cycles_match_workloopr() {
        let opts = MuscleOptions {
            work_loop: WorkLoopOptions {
                gear_ratio: 2.0,
                cycle_def: CycleDef::PeakToPeak,
                keep_cycles: vec![3, 4, 5],
                ..Default::default()
            },
            ..Default::default()
        };
        let r = analyse(&recording("workloop.ddf"), &opts).unwrap();
        let published = [
            ('a', 0.002785397, 0.07639783),
            ('b', 0.003147250, 0.08661014),
            ('c', 0.003305744, 0.09122522),
        ];
        assert_eq!(r.cycles.len(), 3);
        let phase = r.stimulus_phase_pct.unwrap();
        assert!((-50.0..50.0).contains(&phase), "{phase}");
        for (c, (label, work, power)) in r.cycles.iter().zip(published) {
            let close = |ours: f64, theirs: f64| (ours - theirs).abs() <= 5e-7 * theirs.abs();
            assert!(
                c.label == label
                    && c.end - c.start == 357
                    && close(c.work_j, work)
                    && close(c.net_power_w, power),
                "{c:?} vs workloopR {label} {work} J {power} W"
            );
        }
        // a cycle past the last is ignored, as workloopR ignores it
        let mut past = opts.clone();
        past.work_loop.keep_cycles = vec![6, 7];
        let r = analyse(&recording("workloop.ddf"), &past).unwrap();
        assert_eq!(r.cycles.iter().map(|c| c.number).collect::<Vec<_>>(), [6]);
    }

    #[test]
    fn twitch_and_tetanus_match_workloopr() {
        let close = |ours: f64, theirs: f64| (ours - theirs).abs() <= 1e-4 * theirs.abs().max(1.0);
        let r = analyse(
            &recording("twitch.ddf"),
            &points(&[5.0, 10.0, 25.0, 50.0, 75.0, 90.0, 95.0], &[90.0, 50.0]),
        )
        .unwrap();
        assert_eq!(r.experiment, "twitch");
        let t = r.timing.as_ref().unwrap();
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

        let r = analyse(
            &recording("tetanus.ddf"),
            &points(&[25.0, 50.0, 75.0], &[90.0]),
        )
        .unwrap();
        assert_eq!(r.experiment, "tetanus");
        let t = r.timing.as_ref().unwrap();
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
    fn cycles_are_a_range_or_a_list_from_one() {
        assert_eq!(parse_cycles("4:6").unwrap(), [4, 5, 6]);
        assert_eq!(parse_cycles("3").unwrap(), [3]);
        assert_eq!(parse_cycles("2,5").unwrap(), [2, 5]);
        for bad in ["0:2", "6:4", "a:b", "", "1:"] {
            assert!(parse_cycles(bad).is_err(), "{bad}");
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
            let e = format!(
                "{:#}",
                analyse(&recording(name), &points(&[10.0], &[])).unwrap_err()
            );
            assert!(
                e.contains(name.trim_start_matches("bad/")) && e.contains(expected),
                "{name}: {e}"
            );
        }
    }
}
