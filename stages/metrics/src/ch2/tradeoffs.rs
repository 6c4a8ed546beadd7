//! Fig 2.7: the tradeoffs of the Weis-Fogh number N, gathered from this
//! project's own results (the Ch1 resonances, the Experiment 1 start-ups,
//! the Experiment 2 cross-flow pairs) and the N of insects the sources give
//! (panel e, `Flier`).

use serde::{Deserialize, Serialize};
use springwing_signal::fits::{LinearFit, linear_fit};

use super::cross_flow::PumpPair;
use super::step_response::StepTrialRow;
use crate::ch1_sweep::ResonanceRow;
use crate::dimensionless::weis_fogh_from_powers;

/// A quantity against N with its least-squares line (an error when too few
/// points or no spread in N).
#[derive(Debug, Clone)]
pub struct Trend {
    pub n: Vec<f64>,
    pub y: Vec<f64>,
    pub fit: Result<LinearFit, String>,
}

impl Trend {
    fn new(points: impl Iterator<Item = (f64, f64)>) -> Self {
        let (n, y): (Vec<f64>, Vec<f64>) = points
            .filter(|(n, y)| n.is_finite() && y.is_finite())
            .unzip();
        let fit = linear_fit(&n, &y).map_err(|e| e.to_string());
        Trend { n, y, fit }
    }

    /// The sign of the fitted slope when its 95 % interval excludes zero:
    /// `Some(true)` rising with N, `Some(false)` falling, `None` neither.
    pub fn direction(&self) -> Option<bool> {
        let f = self.fit.as_ref().ok()?;
        let (lo, hi) = (f.slope.ci95[0], f.slope.ci95[1]);
        if lo > 0.0 {
            Some(true)
        } else if hi < 0.0 {
            Some(false)
        } else {
            None
        }
    }
}

/// Panels a, c and d of Fig 2.7.
#[derive(Debug, Clone)]
pub struct Tradeoffs {
    /// (a) kinematic gain θ0/φ0 at resonance against N (Ch1 sweep).
    pub amplitude: Trend,
    /// (c) t̂95 from rest against N (Experiment 1, Fig 2.4b).
    pub response: Trend,
    /// (d) the sine-fit error with cross-flow against pump-off N
    /// (Experiment 2, Fig 2.5c), and without it at the same N.
    pub perturbed: Trend,
    pub unperturbed: Trend,
}

/// Fig 2.7a, c, d from the analysed rows of the three experiments.
pub fn tradeoffs(
    resonances: &[ResonanceRow],
    steps: &[StepTrialRow],
    pairs: &[PumpPair],
) -> Tradeoffs {
    let bracketed = resonances.iter().filter(|r| r.status == "ok");
    let pairs = || pairs.iter().filter(|p| p.ok());
    Tradeoffs {
        amplitude: Trend::new(bracketed.map(|r| (r.n, r.peak_gain))),
        response: Trend::new(
            steps
                .iter()
                .filter(|r| r.ok())
                .map(|r| (r.start_N, r.start_t95)),
        ),
        perturbed: Trend::new(pairs().map(|p| (p.n_no_flow, p.nrmse_flow))),
        unperturbed: Trend::new(pairs().map(|p| (p.n_no_flow, p.nrmse_no_flow))),
    }
}

/// An insect or robot whose Weis-Fogh number a source gives, either as a
/// number or through its peak inertial and aerodynamic powers (Eq B.6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Flier {
    pub name: String,
    /// N as printed.
    pub n: Option<f64>,
    /// The source bounds N from above ("N ≤ 1") rather than giving it.
    #[serde(default)]
    pub upper_bound: bool,
    /// Peak mass-specific powers (W kg⁻¹), when N is computed from them.
    pub inertial_power_w_kg: Option<f64>,
    pub aero_power_w_kg: Option<f64>,
    /// Body mass (kg) and its standard deviation, when the source gives it.
    pub body_mass_kg: Option<f64>,
    pub body_mass_sd_kg: Option<f64>,
    /// Where the values are printed (section and the work it cites).
    pub source: String,
}

impl Flier {
    /// N as printed, or from the powers by Eq B.6; an error naming the
    /// flier when it gives both, neither, or one power only.
    pub fn weis_fogh(&self) -> Result<f64, String> {
        let positive = |v: f64| v > 0.0 && v.is_finite();
        match (self.n, self.inertial_power_w_kg, self.aero_power_w_kg) {
            (Some(n), None, None) if positive(n) => Ok(n),
            (None, Some(i), Some(a)) if positive(i) && positive(a) => {
                Ok(weis_fogh_from_powers(i, a))
            }
            _ => Err(format!(
                "{}: give either a positive n or both positive powers (inertial_power_w_kg, aero_power_w_kg)",
                self.name
            )),
        }
    }
}

/// The fliers with their N, split into those a body mass places on Fig
/// 2.7e's mass axis and those without one (each in the given order).
pub type Placement<'a> = (Vec<(&'a Flier, f64)>, Vec<(&'a Flier, f64)>);

/// Splits `fliers` by whether they give a body mass; the first flier
/// whose N cannot be had is the error.
pub fn place(fliers: &[Flier]) -> Result<Placement<'_>, String> {
    let mut out: Placement = (Vec::new(), Vec::new());
    for f in fliers {
        let n = f.weis_fogh()?;
        match f.body_mass_kg {
            Some(_) => out.0.push((f, n)),
            None => out.1.push((f, n)),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flier(n: Option<f64>, powers: (Option<f64>, Option<f64>)) -> Flier {
        Flier {
            name: "x".into(),
            n,
            upper_bound: false,
            inertial_power_w_kg: powers.0,
            aero_power_w_kg: powers.1,
            body_mass_kg: None,
            body_mass_sd_kg: None,
            source: "s".into(),
        }
    }

    #[test]
    fn n_is_printed_or_from_powers_and_never_both() {
        // App B.2: Paratuposa placentis, 7.8 and 110 W/kg, N ≈ 0.14 (0.1418)
        let p = flier(None, (Some(7.8), Some(110.0)));
        assert!((p.weis_fogh().unwrap() - 0.14182).abs() < 1e-5);
        assert_eq!(flier(Some(3.6), (None, None)).weis_fogh(), Ok(3.6));
        for bad in [
            flier(Some(3.6), (Some(7.8), Some(110.0))),
            flier(None, (Some(7.8), None)),
            flier(None, (None, None)),
            flier(Some(-1.0), (None, None)),
        ] {
            assert!(bad.weis_fogh().unwrap_err().starts_with("x:"));
        }
    }

    #[test]
    fn only_fliers_with_a_body_mass_are_placed() {
        let mut p = flier(None, (Some(7.8), Some(110.0)));
        p.body_mass_kg = Some(2.43e-9);
        let h = flier(Some(3.6), (None, None));
        let both = [h.clone(), p.clone()];
        let (placed, unplaced) = place(&both).unwrap();
        assert_eq!(placed.len(), 1);
        assert_eq!(placed[0].0, &p);
        assert_eq!(unplaced, vec![(&h, 3.6)]);
        assert!(place(&[flier(None, (None, None))]).is_err());
    }

    #[test]
    fn trends_read_their_direction_from_the_slope_interval() {
        let rising = Trend::new((0..6).map(|i| (i as f64, 2.0 * i as f64 + 0.01 * (i % 2) as f64)));
        assert_eq!(rising.direction(), Some(true));
        let falling = Trend::new((1..7).map(|i| (i as f64, 1.0 / i as f64)));
        assert_eq!(falling.direction(), Some(false));
        // non-finite points are left out; too few points give no fit
        let few = Trend::new([(1.0, 1.0), (2.0, f64::NAN), (3.0, 2.0)].into_iter());
        assert_eq!(few.n, vec![1.0, 3.0]);
        assert!(few.fit.is_err() && few.direction().is_none());
    }
}
