//! Chapter 2 closed forms that a figure draws: the Weis-Fogh diagram of
//! Fig 2.1a, the Eq 1.26 torques over a stroke with the actuator torque
//! with and without a resonant spring (drawn in `ch2`).

use anyhow::Result;
use serde::{Deserialize, Serialize};
use springwing_simulation::spring_wing::weis_fogh_torques;

use crate::artifact::Artifact;
use crate::rules::{MAX_POINTS, Rule, at_least, at_most, non_negative, positive};
use crate::stage::{Ctx, Params, Stage};

/// One normalised angle q of the stroke: the torques of Eq 1.26 and the
/// actuator torque with a resonant parallel spring (K̂ = 1) and without
/// any spring (K̂ = 0, so neither elastic nor structural torque).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StrokeTorque {
    pub q: f64,
    pub aero: f64,
    pub inertial: f64,
    pub elastic: f64,
    pub structural: f64,
    pub actuator_with_spring: f64,
    pub actuator_without_spring: f64,
}

/// Fig 2.1a's stroke.
pub const WEIS_FOGH_STROKE: Artifact<StrokeTorque> =
    Artifact::new("weis_fogh_stroke", "stroke.parquet");

/// Fig 2.1a: the thesis draws the diagram conceptually and states no N or
/// γ; these are our choice (K̂ = 1: the spring is tuned to resonance).
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeisFoghStroke {
    pub n: f64,
    pub gamma: f64,
    pub points: usize,
}

impl Default for WeisFoghStroke {
    fn default() -> Self {
        Self {
            n: 3.0,
            gamma: 0.1,
            points: 201,
        }
    }
}

impl Params for WeisFoghStroke {
    fn check(&self) -> Rule {
        positive("n", self.n)?;
        non_negative("gamma", self.gamma)?;
        at_least("points", self.points, 2)?;
        at_most("points", self.points, MAX_POINTS)
    }
}

pub fn weis_fogh_stroke() -> Stage {
    Stage::new("weis_fogh_stroke", file!(), run_weis_fogh_stroke).writes(&WEIS_FOGH_STROKE)
}

fn run_weis_fogh_stroke(ctx: &Ctx, p: &WeisFoghStroke) -> Result<()> {
    let rows: Vec<StrokeTorque> = (0..p.points)
        .map(|i| {
            let q = -1.0 + 2.0 * i as f64 / (p.points - 1) as f64;
            let sprung = weis_fogh_torques(q, p.n, 1.0, p.gamma, 0.0);
            let bare = weis_fogh_torques(q, p.n, 0.0, p.gamma, 0.0);
            StrokeTorque {
                q,
                aero: sprung.aero,
                inertial: sprung.inertial,
                elastic: sprung.elastic,
                structural: sprung.structural,
                actuator_with_spring: sprung.actuator(),
                actuator_without_spring: bare.actuator(),
            }
        })
        .collect();
    // The peaks the diagram shows: 1 + γN with the spring, N (N ≥ 2) without.
    let peak = |f: fn(&StrokeTorque) -> f64| rows.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
    ctx.metric(
        "peak_actuator_with_spring",
        peak(|r| r.actuator_with_spring),
    )?;
    ctx.metric(
        "peak_actuator_without_spring",
        peak(|r| r.actuator_without_spring),
    )?;
    ctx.metric("peak_inertial", peak(|r| r.inertial.abs()))?;
    WEIS_FOGH_STROKE.write(ctx, &rows)
}
