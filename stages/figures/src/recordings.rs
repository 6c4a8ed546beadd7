//! Charts of real muscle-lever recordings: a force trace with the timing
//! marks of its analysis.

use crate::line::{LineChart, Series, SeriesStyle};

/// One timing mark: what it is, its time (s) and force (mN).
pub struct Mark {
    pub label: String,
    pub time_s: f64,
    pub force: f64,
}

/// Force against time (ms) over `window_s`, the marks as points with their
/// own legend entries.
pub fn isometric_trace(
    time_s: &[f64],
    force: &[f64],
    marks: &[Mark],
    window_s: (f64, f64),
) -> LineChart {
    let inside = |t: &f64| *t >= window_s.0 && *t <= window_s.1;
    let (t, f): (Vec<f64>, Vec<f64>) = time_s
        .iter()
        .zip(force)
        .filter(|(t, _)| inside(t))
        .map(|(t, f)| (t * 1e3, *f))
        .unzip();
    let mut series = vec![Series {
        colour: Some(0),
        ..Series::line("force", t, f)
    }];
    series.extend(marks.iter().enumerate().map(|(i, m)| Series {
        label: m.label.clone(),
        x: vec![m.time_s * 1e3],
        y: vec![m.force],
        style: SeriesStyle::Points,
        colour: Some(i + 1),
    }));
    LineChart {
        x_label: "time (ms)".into(),
        y_label: "force (mN)".into(),
        series,
        x_range: Some((window_s.0 * 1e3, window_s.1 * 1e3)),
        legend: true,
        ..Default::default()
    }
}

/// One cycle of a work loop: its label and its length (mm) and force (mN).
pub struct LoopCycle {
    pub label: String,
    pub length_mm: Vec<f64>,
    pub force: Vec<f64>,
}

/// Force against length, one closed loop per cycle (a loop traversed
/// anticlockwise does net work on the lever).
pub fn work_loop_trace(cycles: &[LoopCycle]) -> Result<String, String> {
    LineChart {
        x_label: "length (mm, after the gear ratio)".into(),
        y_label: "force (mN)".into(),
        series: cycles
            .iter()
            .enumerate()
            .map(|(i, c)| Series {
                colour: Some(i),
                ..Series::line(c.label.clone(), c.length_mm.clone(), c.force.clone())
            })
            .collect(),
        legend: true,
        ..Default::default()
    }
    .to_svg()
}
