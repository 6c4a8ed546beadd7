//! The ensemble's spread chart: each scorecard row over many seeds, relative
//! to the thesis's number, beside the tolerance it is scored against.

use crate::errorbar::{ErrorBarChart, ErrorSeries};
use crate::line::{Series, SeriesStyle};

/// One scorecard row over the seeds, as ratios to the thesis's number.
#[derive(Clone, Debug, Default)]
pub struct RowSpread {
    /// Mean of ours / thesis over the seeds.
    pub mean: f64,
    /// Standard deviation of ours / thesis over the seeds.
    pub sd: f64,
    /// The tolerance relative to the thesis's number.
    pub tolerance: f64,
}

/// Rows numbered 1, 2, … along x (as in the ensemble's table): the tolerance
/// as a grey bar around 1 and the seeds' mean ± SD beside it; `None` when no
/// row is finite. Nothing is clipped: the axis takes every bar.
pub fn spread_chart(rows: &[RowSpread]) -> Result<Option<String>, String> {
    let finite = |r: &&(usize, &RowSpread)| r.1.mean.is_finite();
    let rows: Vec<(usize, &RowSpread)> = rows.iter().enumerate().collect();
    let shown: Vec<&(usize, &RowSpread)> = rows.iter().filter(finite).collect();
    if shown.is_empty() {
        return Ok(None);
    }
    let x = |i: usize, dx: f64| i as f64 + 1.0 + dx;
    let tolerance = ErrorSeries {
        label: "tolerance".into(),
        x: shown.iter().map(|(i, _)| x(*i, -0.15)).collect(),
        y: vec![1.0; shown.len()],
        y_err: Some(shown.iter().map(|(_, r)| r.tolerance.abs()).collect()),
        colour: Some(7),
        ..Default::default()
    };
    let seeds = ErrorSeries {
        label: "seeds: mean ± SD".into(),
        x: shown.iter().map(|(i, _)| x(*i, 0.15)).collect(),
        y: shown.iter().map(|(_, r)| r.mean).collect(),
        y_err: Some(shown.iter().map(|(_, r)| r.sd).collect()),
        colour: Some(0),
        ..Default::default()
    };
    let n = rows.len() as f64;
    let thesis = Series {
        label: "thesis".into(),
        x: vec![0.5, n + 0.5],
        y: vec![1.0, 1.0],
        style: SeriesStyle::Dashed,
        colour: Some(7),
    };
    ErrorBarChart {
        x_label: "scorecard row (numbered as in Table E.1)".into(),
        y_label: "ours / thesis".into(),
        points: vec![tolerance, seeds],
        lines: vec![thesis],
        x_range: Some((0.5, n + 0.5)),
        legend: false,
        ..Default::default()
    }
    .to_svg()
    .map(Some)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chart_of_finite_rows_and_none_without_any() {
        let row = |mean| RowSpread {
            mean,
            sd: 0.1,
            tolerance: 0.05,
        };
        let svg = spread_chart(&[row(1.02), row(f64::NAN), row(-3.0)])
            .unwrap()
            .unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("ours / thesis"));
        assert!(spread_chart(&[row(f64::NAN)]).unwrap().is_none());
        assert!(spread_chart(&[]).unwrap().is_none());
    }
}
