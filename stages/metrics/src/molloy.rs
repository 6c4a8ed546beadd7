//! Appendix C: the Eq C.1 sum-of-exponentials fits to Molloy et al.'s
//! (1987) digitised stretch-hold tension curves, per insect, as Figs C.2,
//! C.3 and 4.2d read them.

use serde::{Deserialize, Serialize};

use crate::muscle::{SumExpFit, SumExpOptions, fit_sum_of_exponentials};

/// What is missing when no digitised curve is present.
pub const MISSING: &str = "the digitised Molloy et al. (1987) stretch-hold traces (giant waterbug, cranefly, hoverfly, fruitfly) are not distributed with the thesis or here; add them as CSVs listed in data/literature/molloy1987/curves.toml to fit them";

/// The four insects whose traces the thesis digitised (Fig C.1), in its order.
pub const THESIS_INSECTS: [&str; 4] = ["giant waterbug", "cranefly", "hoverfly", "fruitfly"];

/// The insects of [`THESIS_INSECTS`] none of the `listed` curve names
/// matches (ignoring case and spaces: "Giant Waterbug", "crane fly").
pub fn missing_insects(listed: &[&str]) -> Vec<&'static str> {
    let key = |s: &str| s.to_lowercase().replace([' ', '-'], "");
    THESIS_INSECTS
        .into_iter()
        .filter(|i| !listed.iter().any(|l| key(l) == key(i)))
        .collect()
}

/// The parameters of Eq C.1 in the order of [`SumExpFit::params`].
pub const PARAMETERS: [&str; 7] = ["K2", "r2", "K3", "r3", "K4", "r4", "c"];

/// A fitted parameter; `None` where it or its interval is undefined (JSON
/// has no NaN).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Param {
    pub name: String,
    pub value: Option<f64>,
    pub ci95: Option<[f64; 2]>,
}

impl Param {
    pub fn new(name: &str, value: f64, ci95: [f64; 2]) -> Self {
        Self {
            name: name.into(),
            value: value.is_finite().then_some(value),
            ci95: ci95.iter().all(|v| v.is_finite()).then_some(ci95),
        }
    }
    pub fn value(&self) -> f64 {
        self.value.unwrap_or(f64::NAN)
    }
    pub fn ci(&self) -> [f64; 2] {
        self.ci95.unwrap_or([f64::NAN; 2])
    }
    /// Half the width of the 95 % interval (NaN without one).
    pub fn half_width(&self) -> f64 {
        0.5 * (self.ci()[1] - self.ci()[0])
    }
}

/// One insect's fit: K2, r2, K3, r3, K4, r4, c, then λ = r2/r3 (no
/// interval) and κ = r4/r3.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InsectFit {
    pub name: String,
    /// Wingbeat frequency (Hz), for Fig 4.2d.
    pub wingbeat_hz: Option<f64>,
    pub params: Vec<Param>,
    pub r_squared: f64,
    pub rmse: f64,
}

impl InsectFit {
    pub fn from_fit(name: &str, wingbeat_hz: Option<f64>, fit: &SumExpFit) -> Self {
        let v = fit.values();
        let mut params: Vec<Param> = PARAMETERS
            .iter()
            .zip(&fit.params)
            .map(|(n, e)| Param::new(n, e.value, e.ci95))
            .collect();
        params.push(Param::new("λ = r2/r3", v[1] / v[3], [f64::NAN; 2]));
        params.push(Param::new("κ = r4/r3", fit.kappa.value, fit.kappa.ci95));
        Self {
            name: name.into(),
            wingbeat_hz,
            params,
            r_squared: fit.r_squared,
            rmse: fit.rmse,
        }
    }
    /// The phase-3 rate r3 (1/s; NaN if undefined).
    pub fn r3(&self) -> f64 {
        self.params
            .iter()
            .find(|p| p.name == "r3")
            .map_or(f64::NAN, Param::value)
    }
}

/// One digitised curve fitted: the data, the model at the data's times and
/// the fit.
#[derive(Debug, Clone)]
pub struct FittedCurve {
    pub t: Vec<f64>,
    pub tension: Vec<f64>,
    pub model: Vec<f64>,
    pub fit: SumExpFit,
}

/// Fit Eq C.1 to one curve and evaluate the model at its times.
pub fn fit_curve(
    t: Vec<f64>,
    tension: Vec<f64>,
    opts: &SumExpOptions,
) -> Result<FittedCurve, crate::MetricError> {
    let fit = fit_sum_of_exponentials(&t, &tension, opts)?;
    let model = t.iter().map(|&x| fit.eval(x)).collect();
    Ok(FittedCurve {
        t,
        tension,
        model,
        fit,
    })
}

/// `(t, tension)` rows of a two-column CSV text; a header line is skipped
/// and blank lines are ignored. The error names the line and the field.
pub fn parse_curve(text: &str) -> Result<(Vec<f64>, Vec<f64>), String> {
    let (mut t, mut y) = (Vec::new(), Vec::new());
    for (i, line) in text.lines().enumerate() {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if line.trim().is_empty() || (i == 0 && cells[0].parse::<f64>().is_err()) {
            continue;
        }
        let num = |k: usize, what: &str| -> Result<f64, String> {
            cells
                .get(k)
                .and_then(|c| c.parse().ok())
                .ok_or_else(|| format!("line {}: field `{what}` is not a number: {line:?}", i + 1))
        };
        t.push(num(0, "time_s")?);
        y.push(num(1, "tension")?);
    }
    Ok((t, y))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_insects_not_listed_are_missing() {
        assert_eq!(missing_insects(&[]), THESIS_INSECTS.to_vec());
        assert_eq!(
            missing_insects(&["Giant Waterbug", "crane fly", "honeybee"]),
            vec!["hoverfly", "fruitfly"]
        );
        assert!(missing_insects(&THESIS_INSECTS).is_empty());
    }

    #[test]
    fn a_curve_parses_past_its_header_and_names_a_bad_field() {
        let (t, y) = parse_curve("time_s,tension\n0,1\n\n0.5, 2\n").unwrap();
        assert_eq!((t, y), (vec![0.0, 0.5], vec![1.0, 2.0]));
        let e = parse_curve("0,1\n0.1,x\n").unwrap_err();
        assert!(e.contains("line 2") && e.contains("tension"), "{e}");
    }

    #[test]
    fn undefined_values_and_intervals_are_none() {
        let p = Param::new("λ", f64::NAN, [f64::NAN; 2]);
        assert_eq!((p.value, p.ci95), (None, None));
        assert!(p.value().is_nan() && p.half_width().is_nan());
        let q = Param::new("r3", 100.0, [90.0, 110.0]);
        assert_eq!(q.half_width(), 10.0);
    }
}
