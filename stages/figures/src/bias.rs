//! The recovery bias chart: the relative error of every estimate of a
//! quantity the virtual lab knows, one column per quantity.

use crate::errorbar::{ErrorBarChart, ErrorSeries};

/// One quantity's estimates: relative errors (fractions) and the half-width
/// of each 95 % interval relative to the truth (NaN without one).
#[derive(Clone, Debug, Default)]
pub struct QuantityBias {
    pub quantity: String,
    pub relative_errors: Vec<f64>,
    pub interval_half_widths: Vec<f64>,
}

/// Relative error (%) per estimate, the trials of a quantity spread across
/// its column, with the interval as an error bar where there is one; `None`
/// when no estimate has a finite error.
pub fn bias_chart(quantities: &[QuantityBias]) -> Result<Option<String>, String> {
    let mut points = Vec::new();
    for (i, q) in quantities.iter().enumerate() {
        let n = q.relative_errors.len().max(1) as f64;
        let mut s = ErrorSeries {
            label: format!("{} {}", i + 1, q.quantity),
            colour: Some(i),
            ..Default::default()
        };
        let mut err = Vec::new();
        for (j, (&e, &h)) in q
            .relative_errors
            .iter()
            .zip(&q.interval_half_widths)
            .enumerate()
        {
            if !e.is_finite() {
                continue;
            }
            s.x.push(i as f64 + 1.0 + 0.6 * ((j as f64 + 0.5) / n - 0.5));
            s.y.push(100.0 * e);
            err.push(100.0 * h);
        }
        if s.x.is_empty() {
            continue;
        }
        if err.iter().any(|e| e.is_finite()) {
            s.y_err = Some(err);
        }
        points.push(s);
    }
    if points.is_empty() {
        return Ok(None);
    }
    ErrorBarChart {
        x_label: "quantity (numbered as in the table)".into(),
        y_label: "(estimate − truth) / truth (%)".into(),
        points,
        x_range: Some((0.5, quantities.len() as f64 + 0.5)),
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
    fn a_chart_only_when_some_error_is_finite() {
        let none = QuantityBias {
            quantity: "f".into(),
            relative_errors: vec![f64::NAN],
            interval_half_widths: vec![f64::NAN],
        };
        assert_eq!(bias_chart(&[none.clone()]).unwrap(), None);
        let some = QuantityBias {
            quantity: "k".into(),
            relative_errors: vec![0.01, -0.02],
            interval_half_widths: vec![0.03, f64::NAN],
        };
        let svg = bias_chart(&[none, some]).unwrap().unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("truth"));
    }
}
