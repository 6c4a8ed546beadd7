//! Spring damping-model selection (Fig 1.3e, §A.2): fit the torque–angle loop
//! of each cyclic test with `τ = kθ + cθ̇ + τ0` (ordinary least squares), read
//! the damping coefficient either as viscous (`c` constant across frequency)
//! or structural (`γ = cω/k`, Eq 1.5), and compare their coefficient of
//! variation (SD as % of mean) across frequencies; the model that varies less
//! is kept (the text finds structural: 11.7/6/22.3 % vs viscous 74.8/83.2/62.1 %).

use serde::Serialize;
use springwing_signal::fits::regress;

use crate::{MetricError, check_len};

/// One cyclic test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LoopFit {
    pub frequency_hz: f64,
    /// Stiffness k (N m/rad).
    pub stiffness: f64,
    /// Viscous coefficient c (N m s/rad).
    pub viscous: f64,
    /// Structural loss factor γ = cω/k.
    pub loss_factor: f64,
    pub r_squared: f64,
}

/// Fit one torque–angle loop.
pub fn fit_loop(
    theta: &[f64],
    theta_dot: &[f64],
    torque: &[f64],
    frequency_hz: f64,
) -> Result<LoopFit, MetricError> {
    check_len(theta.len(), theta_dot.len())?;
    check_len(theta.len(), torque.len())?;
    let ones = vec![1.0; theta.len()];
    let (est, gof) = regress(&[theta, theta_dot, &ones], torque)?;
    let (k, c) = (est[0].value, est[1].value);
    Ok(LoopFit {
        frequency_hz,
        stiffness: k,
        viscous: c,
        loss_factor: c * 2.0 * std::f64::consts::PI * frequency_hz / k,
        r_squared: gof.r_squared,
    })
}

/// Mean, sample SD and SD as % of mean.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    pub mean: f64,
    pub sd: f64,
    pub cv_percent: f64,
    pub n: usize,
}

/// Sample statistics (SD with n − 1) of the finite values.
pub fn spread(v: &[f64]) -> Spread {
    let s = crate::spread::spread(v);
    Spread {
        mean: s.mean,
        sd: s.sd,
        cv_percent: 100.0 * s.sd / s.mean.abs(),
        n: s.n,
    }
}

/// Viscous vs structural comparison for one spring over its tests.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DampingComparison {
    pub fits: Vec<LoopFit>,
    pub viscous: Spread,
    pub structural: Spread,
    pub stiffness: Spread,
    /// "structural" or "viscous": the model with the smaller CV.
    pub preferred: &'static str,
}

pub fn compare_models(fits: Vec<LoopFit>) -> Result<DampingComparison, MetricError> {
    if fits.len() < 2 {
        return Err(MetricError::TooFewPoints {
            needed: 2,
            got: fits.len(),
        });
    }
    let c: Vec<f64> = fits.iter().map(|f| f.viscous).collect();
    let g: Vec<f64> = fits.iter().map(|f| f.loss_factor).collect();
    let k: Vec<f64> = fits.iter().map(|f| f.stiffness).collect();
    let (viscous, structural) = (spread(&c), spread(&g));
    Ok(DampingComparison {
        preferred: if structural.cv_percent <= viscous.cv_percent {
            "structural"
        } else {
            "viscous"
        },
        fits,
        viscous,
        structural,
        stiffness: spread(&k),
    })
}
