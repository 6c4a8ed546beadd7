//! Appendix C charts (and Fig 4.2d, which reads the same fits): Molloy et
//! al.'s digitised stretch-hold curves (Fig C.1), with their Eq C.1 fits (Fig C.2), the fitted
//! parameters per insect (Fig C.3) and r3 against wingbeat frequency.

use crate::{ErrorBarChart, ErrorSeries, LineChart, Series, SeriesStyle, panels};

/// One insect's digitised curve and its fitted model at the same times.
#[derive(Debug, Clone, Copy)]
pub struct Curve<'a> {
    pub name: &'a str,
    pub t: &'a [f64],
    pub tension: &'a [f64],
    pub model: &'a [f64],
}

/// Fig C.2: one panel per insect, data as points and the fit as a line.
pub fn stretch_hold_fits(curves: &[Curve]) -> Result<String, String> {
    let charts: Vec<(String, LineChart)> = curves
        .iter()
        .map(|c| {
            let mut data = Series::line("digitised", c.t.to_vec(), c.tension.to_vec());
            data.style = SeriesStyle::Points;
            let chart = LineChart {
                x_label: "time after stretch (s)".into(),
                y_label: "tension".into(),
                series: vec![
                    data,
                    Series::line("Eq C.1 fit", c.t.to_vec(), c.model.to_vec()),
                ],
                ..Default::default()
            };
            (c.name.to_string(), chart)
        })
        .collect();
    panels::small_multiples_of(&charts)
}

/// Fig C.1: one panel per insect, the digitised tension as points
/// (`(name, time s, tension)`).
pub fn digitised_traces(curves: &[(&str, &[f64], &[f64])]) -> Result<String, String> {
    let charts: Vec<(String, LineChart)> = curves
        .iter()
        .map(|(name, t, y)| {
            let mut data = Series::line("digitised", t.to_vec(), y.to_vec());
            data.style = SeriesStyle::Points;
            let chart = LineChart {
                x_label: "time after stretch (s)".into(),
                y_label: "tension".into(),
                series: vec![data],
                ..Default::default()
            };
            (name.to_string(), chart)
        })
        .collect();
    panels::small_multiples_of(&charts)
}

/// One parameter across the insects: its values and interval half-widths.
#[derive(Debug, Clone, Copy)]
pub struct Parameter<'a> {
    pub name: &'a str,
    pub values: &'a [f64],
    pub half_widths: &'a [f64],
}

/// Fig C.3: one panel per parameter, the insects (`insects`, in order)
/// along x with 95 % intervals as bars.
pub fn fit_parameters(insects: &[&str], params: &[Parameter]) -> Result<String, String> {
    let x: Vec<f64> = (1..=insects.len()).map(|i| i as f64).collect();
    let charts: Vec<(String, ErrorBarChart)> = params
        .iter()
        .map(|p| {
            let chart = ErrorBarChart {
                x_label: insects.join(", "),
                y_label: p.name.to_string(),
                points: vec![ErrorSeries {
                    label: p.name.to_string(),
                    x: x.clone(),
                    y: p.values.to_vec(),
                    y_err: Some(p.half_widths.to_vec()),
                    colour: Some(7),
                    ..Default::default()
                }],
                x_range: Some((0.5, insects.len() as f64 + 0.5)),
                ..Default::default()
            };
            (p.name.to_string(), chart)
        })
        .collect();
    panels::small_multiples_of(&charts)
}

/// The M. sexta wingbeat frequency (Hz) at which Fig 4.2d places its r3.
pub const MANDUCA_WINGBEAT_HZ: f64 = 25.0;

/// Fig 4.2d: the M. sexta r3 (mean ± SD) at its wingbeat frequency and the
/// literature insects' r3 (`literature` = wingbeat Hz, r3), axes from zero.
pub fn r3_against_wingbeat(
    (r3, sd): (f64, f64),
    literature: &[(f64, f64)],
) -> Result<String, String> {
    let mut points = vec![ErrorSeries {
        label: "M. sexta (this run), 25 Hz".into(),
        x: vec![MANDUCA_WINGBEAT_HZ],
        y: vec![r3],
        y_err: Some(vec![sd]),
        colour: Some(0),
        ..Default::default()
    }];
    if !literature.is_empty() {
        points.push(ErrorSeries {
            label: "Molloy et al. curves (Eq C.1 r3, not temperature-scaled)".into(),
            x: literature.iter().map(|l| l.0).collect(),
            y: literature.iter().map(|l| l.1).collect(),
            colour: Some(7),
            ..Default::default()
        });
    }
    // From zero, so the M. sexta point sits where a regression through the
    // literature points would be read.
    let f_max = literature.iter().map(|l| l.0).fold(50.0, f64::max);
    let r_max = std::iter::once(r3 + if sd.is_finite() { sd } else { 0.0 })
        .chain(literature.iter().map(|l| l.1))
        .filter(|v| v.is_finite())
        .fold(1.0, f64::max);
    ErrorBarChart {
        x_label: "wingbeat frequency (Hz)".into(),
        y_label: "r3 (1/s)".into(),
        points,
        legend: true,
        x_range: Some((0.0, 1.1 * f_max)),
        // headroom for the legend in the upper left
        y_range: Some((0.0, 1.6 * r_max)),
        ..Default::default()
    }
    .to_svg()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_appendix_c_charts_draw() {
        let (t, y) = ([0.0, 0.1, 0.2], [1.0, 2.0, 2.5]);
        let c = Curve {
            name: "fruitfly",
            t: &t,
            tension: &y,
            model: &y,
        };
        assert!(stretch_hold_fits(&[c]).unwrap().contains("fruitfly"));
        let p = Parameter {
            name: "r3",
            values: &[120.0],
            half_widths: &[10.0],
        };
        assert!(fit_parameters(&["fruitfly"], &[p]).is_ok());
        assert!(r3_against_wingbeat((123.0, 50.0), &[(200.0, 400.0)]).is_ok());
        assert!(r3_against_wingbeat((f64::NAN, f64::NAN), &[]).is_ok());
    }
}
