//! Chapter 2: energetic and control tradeoffs in spring-wing systems: the
//! Weis-Fogh diagram (Fig 2.1a, computed in `ch2_theory`), the
//! linear oscillator's transients (Fig 2.2), the hardware and configurations
//! of the experiments (Tables 2.1, 2.2); the closed forms on the thesis's
//! own inputs are `ch2_closed_forms`.

use anyhow::Result;
use serde::{Deserialize, Serialize};
use serde_json::json;
use springwing_figures::ch2 as charts;
use springwing_metrics::ch2::table_2_2_check::{
    HEADER, ReproducedRow, Table22Params, reproduce_table_2_2,
};
use springwing_metrics::ch2::{table_2_1_inertias, table_2_1_springs};
use springwing_simulation::oscillator::{
    RiseTimeCurve, StepPanel, fig2_2_panels, q_grid, rise_time_curves, rise_time_slope,
};

use super::ch2_theory::{StrokeTorque, WEIS_FOGH_STROKE, WeisFoghStroke};
use super::figure::{self, Caption, Source, TableBody};
use crate::rules::{
    MAX_POINTS, Rule, all_positive, at_least, at_most, below, between, non_negative, positive,
};
use crate::stage::{Ctx, NoParams, Params, Stage};
use crate::table::Col;

const TABLE_SOURCE: &str = "Lynch 2023, Springs and Wings, Ch. 2 (hardware values as printed)";

pub fn fig2_1a() -> Stage {
    Stage::new("fig2_1a", file!(), run_fig2_1a)
        .section("weis_fogh_stroke")
        .reads(&WEIS_FOGH_STROKE)
        .outputs(&figure::OUTPUTS)
}

fn run_fig2_1a(ctx: &Ctx, p: &WeisFoghStroke) -> Result<()> {
    let rows = WEIS_FOGH_STROKE.read(ctx)?;
    let col = |f: fn(&StrokeTorque) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    let (q, aero, inertial) = (col(|r| r.q), col(|r| r.aero), col(|r| r.inertial));
    let (elastic, structural) = (col(|r| r.elastic), col(|r| r.structural));
    let with_spring = col(|r| r.actuator_with_spring);
    let without_spring = col(|r| r.actuator_without_spring);
    let peak = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let svg = charts::weis_fogh_stroke(&charts::StrokeTorques {
        q: &q,
        aero: &aero,
        inertial: &inertial,
        elastic: &elastic,
        structural: &structural,
        with_spring: &with_spring,
        without_spring: &without_spring,
        n: p.n,
    })
    .map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 2.1a",
        "Weis-Fogh diagram: the torques over a wing stroke",
        Caption::template(json!({
            "n": p.n, "gamma": p.gamma,
            "peak_with_spring": peak(&with_spring), "peak_without_spring": peak(&without_spring),
        })),
        Source::Analytic {
            equations: "Eq. 1.26".into(),
        },
        &svg,
        vec![
            Col::f64("q", q),
            Col::f64("aero", aero),
            Col::f64("inertial", inertial),
            Col::f64("elastic", elastic),
            Col::f64("structural", structural),
            Col::f64("actuator_with_spring", with_spring),
            Col::f64("actuator_without_spring", without_spring),
        ],
    )
}

/// Fig 2.2: transients of a linear spring-mass-damper forced at resonance.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RiseTime {
    /// Quality factors of the two step-response panels (a, b).
    pub q_panels: Vec<f64>,
    /// Fractions p of the steady amplitude that define the rise time t_p (panel c).
    pub p_values: Vec<f64>,
    /// Q range of panel c.
    pub q_min: f64,
    pub q_max: f64,
    pub q_points: usize,
}

impl Default for RiseTime {
    fn default() -> Self {
        // Fig 2.2a–b: Q = 2 and Q = 8 (caption); the p values of panel c are not stated.
        Self {
            q_panels: vec![2.0, 8.0],
            p_values: vec![0.9, 0.95, 0.99],
            q_min: 0.5,
            q_max: 20.0,
            q_points: 80,
        }
    }
}

impl Params for RiseTime {
    fn check(&self) -> Rule {
        all_positive("q_panels", &self.q_panels)?;
        match self.p_values.iter().find(|p| !(**p > 0.0 && **p < 1.0)) {
            Some(p) => between("p_values", *p, f64::MIN_POSITIVE, 1.0 - f64::EPSILON),
            None => at_least("p_values", self.p_values.len(), 1),
        }?;
        positive("q_min", self.q_min)?;
        below(("q_min", self.q_min), ("q_max", self.q_max))?;
        at_least("q_points", self.q_points, 2)?;
        at_most("q_points", self.q_points, MAX_POINTS)
    }
}

pub fn fig2_2ab() -> Stage {
    Stage::new("fig2_2ab", file!(), run_fig2_2ab)
        .section("rise_time")
        .outputs(&figure::OUTPUTS)
}

fn run_fig2_2ab(ctx: &Ctx, p: &RiseTime) -> Result<()> {
    let panels = fig2_2_panels(&p.q_panels);
    for panel in &panels {
        ctx.metric(
            &format!("t95_over_q_measured_Q{}", panel.q),
            panel.t95_over_q,
        )?;
    }
    let drawn: Vec<charts::Transient> = panels
        .iter()
        .map(|p| charts::Transient {
            q: p.q,
            t: &p.response.t,
            x_deg: &p.response.x_deg,
            envelope_deg: &p.response.envelope_deg,
        })
        .collect();
    let svg = charts::oscillator_transients(&drawn).map_err(anyhow::Error::msg)?;
    let each = |f: fn(&StepPanel) -> Vec<f64>| panels.iter().flat_map(f).collect::<Vec<f64>>();
    figure::publish(
        ctx,
        "Figure 2.2a–b",
        "Start-up and step response of a linear spring-mass-damper at resonance",
        Caption::template(json!({ "q_panels": p.q_panels })),
        Source::Analytic {
            equations: "Eq. 2.8–2.13".into(),
        },
        &svg,
        vec![
            Col::f64("Q", each(|p| vec![p.q; p.response.t.len()])),
            Col::f64("t_periods", each(|p| p.response.t.clone())),
            Col::f64("x_deg", each(|p| p.response.x_deg.clone())),
        ],
    )
}

pub fn fig2_2c() -> Stage {
    Stage::new("fig2_2c", file!(), run_fig2_2c)
        .section("rise_time")
        .outputs(&figure::OUTPUTS)
}

fn run_fig2_2c(ctx: &Ctx, p: &RiseTime) -> Result<()> {
    let curves = rise_time_curves(&q_grid(p.q_min, p.q_max, p.q_points), &p.p_values);
    // Slope of t̂_p against Q for p = 0.95: Eq 2.18 gives −ln(0.05)/π.
    if let Some(slope) = rise_time_slope(&curves, 0.95) {
        ctx.metric("t95_slope_per_Q", slope)?;
    }
    let drawn: Vec<(f64, &[f64], &[f64])> = curves
        .iter()
        .map(|c| (c.p, c.q.as_slice(), c.t_hat.as_slice()))
        .collect();
    let svg = charts::rise_times(&drawn).map_err(anyhow::Error::msg)?;
    let each = |f: fn(&RiseTimeCurve) -> Vec<f64>| curves.iter().flat_map(f).collect::<Vec<f64>>();
    figure::publish(
        ctx,
        "Figure 2.2c",
        "Rise time grows linearly with the quality factor",
        Caption::template(json!({ "p_values": p.p_values })),
        Source::Analytic {
            equations: "Eq. 2.18".into(),
        },
        &svg,
        vec![
            Col::f64("p", each(|c| vec![c.p; c.q.len()])),
            Col::f64("Q", each(|c| c.q.clone())),
            Col::f64("t_hat", each(|c| c.t_hat.clone())),
        ],
    )
}

pub fn table2_1() -> Stage {
    Stage::new("table2_1", file!(), run_table2_1).outputs(&figure::TABLE_OUTPUTS)
}

fn run_table2_1(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let (inertias, springs) = (table_2_1_inertias(), table_2_1_springs());
    let rows: Vec<Vec<String>> = (0..inertias.len().max(springs.len()))
        .map(|i| {
            let cell = |v: Option<&springwing_metrics::ch2::Labeled>| {
                v.map_or((String::new(), String::new()), |l| {
                    (l.label.clone(), format!("{}", l.value))
                })
            };
            let (il, iv) = cell(inertias.get(i));
            let (sl, sv) = cell(springs.get(i));
            vec![il, iv, sl, sv]
        })
        .collect();
    let all = || inertias.iter().chain(&springs);
    let kinds: Vec<String> = inertias
        .iter()
        .map(|_| "inertia (kg m²)".to_string())
        .chain(springs.iter().map(|_| "stiffness (N m/rad)".to_string()))
        .collect();
    figure::publish_table(
        ctx,
        "Table 2.1",
        "Inertia and spring stiffness values for the roboflapper",
        Caption::template(json!({})),
        Source::Literature {
            citation: TABLE_SOURCE.into(),
        },
        &TableBody {
            header: ["Inertia", "Value (kg m²)", "Spring", "Value (N m rad⁻¹)"]
                .map(String::from)
                .to_vec(),
            rows,
        },
        vec![
            Col::str("label", all().map(|l| l.label.clone()).collect()),
            Col::str("kind", kinds),
            Col::f64("value", all().map(|l| l.value).collect()),
        ],
    )
}

impl Params for Table22Params {
    fn check(&self) -> Rule {
        positive("kinematic_viscosity", self.kinematic_viscosity)?;
        non_negative("min_amplitude_deg", self.min_amplitude_deg)
    }
}

pub fn table2_2() -> Stage {
    Stage::new("table2_2", file!(), run_table2_2).outputs(&figure::TABLE_OUTPUTS)
}

fn run_table2_2(ctx: &Ctx, p: &Table22Params) -> Result<()> {
    let r = reproduce_table_2_2(&p.constraints(), p.policy);
    let counts = [
        ("rows_policy_reproduced", r.count(|c| c.policy_matches)),
        (
            "rows_amplitude_reproduced",
            r.count(|c| c.amplitude_matches),
        ),
        (
            "rows_frequency_reproduced",
            r.count(|c| c.frequency_matches),
        ),
        ("rows_printed_survive", r.count(|c| c.printed_survives)),
    ];
    for (key, n) in counts {
        ctx.metric(key, n)?;
    }
    if let Some(w) = r.reynolds_window {
        ctx.metric("reynolds_window", w)?;
    }
    let strs = |f: fn(&ReproducedRow) -> String| r.rows.iter().map(f).collect::<Vec<String>>();
    let nums = |f: fn(&ReproducedRow) -> f64| r.rows.iter().map(f).collect::<Vec<f64>>();
    // Columns in name order, as the table has always been written.
    let data = vec![
        Col::str("our_inertia", strs(|x| x.inertia.clone())),
        Col::str("our_spring", strs(|x| x.spring.clone())),
        Col::str("printed_inertia", strs(|x| x.printed.inertia.into())),
        Col::str("printed_spring", strs(|x| x.printed.spring.into())),
        Col::str("status", strs(|x| x.status.clone())),
        Col::f64("N", nums(|x| x.printed.n)),
        Col::f64("our_amplitude_deg", nums(|x| x.amplitude_deg)),
        Col::f64("our_frequency_hz", nums(|x| x.frequency_hz)),
        Col::f64("our_reynolds", nums(|x| x.reynolds)),
        Col::f64("printed_amplitude_deg", nums(|x| x.printed.amplitude_deg)),
        Col::f64(
            "printed_config_amplitude_deg",
            nums(|x| x.check.amplitude_deg),
        ),
        Col::f64(
            "printed_config_frequency_hz",
            nums(|x| x.check.frequency_hz),
        ),
        Col::f64("printed_frequency_hz", nums(|x| x.printed.frequency_hz)),
    ];
    figure::publish_table(
        ctx,
        "Table 2.2",
        "Configurations for each value of N: as printed and as the selection of §2.3.2 gives them",
        Caption::template(json!({
            "policy": format!("{:?}", p.policy), "tip_speed": format!("{:?}", p.tip_speed),
            "kinematic_viscosity": p.kinematic_viscosity, "rows": r.rows.len(),
            "policy_rows": counts[0].1, "amplitude_rows": counts[1].1, "frequency_rows": counts[2].1,
        })),
        Source::Analytic {
            equations: "θ0 = I/(ΓN), Eq. A.15, Re filter (§2.3.2)".into(),
        },
        &TableBody {
            header: HEADER.map(String::from).to_vec(),
            rows: r.rows.iter().map(ReproducedRow::cells).collect(),
        },
        data,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_2_2_defaults_are_the_metrics_defaults() {
        let p = Table22Params::default();
        let c = springwing_metrics::ch2::SelectionConstraints::default();
        assert_eq!(p.tip_speed, c.tip_speed);
        assert_eq!(p.kinematic_viscosity, c.kinematic_viscosity);
        assert_eq!(Some(p.min_amplitude_deg), c.min_amplitude_deg);
        // and the default policy reproduces 7 of the 10 printed rows (metrics report)
        let r = reproduce_table_2_2(&c, p.policy);
        assert_eq!(r.count(|k| k.policy_matches), 7);
    }
}
