//! Chapter 3 simulation figures: the effect of the phase-2 gain K2 on work
//! and power (Fig 3.6), the bumblebee parameters (Table 3.1) and the
//! limit-cycle sweep of the asynchronous spring-wing (Fig 3.7).

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use springwing_figures::{Heatmap, LineChart, Series, SeriesStyle};
use springwing_simulation::async_wing::LimitCycle;
use springwing_simulation::async_wing::{
    AsyncWingParams, Fig37Grid, LimitCycleSettings, hopf_boundary, simulate_limit_cycle,
    sweep_fig37, transmission_from_stroke,
};
use springwing_simulation::async_wing_findings::{
    amplitude_rises_with_mu, boundary_divides, frequency_side,
};
use springwing_simulation::dsa::{DsaParams, frequency_response};
use springwing_simulation::ode::Tolerances;

use super::evidence;
use super::figure::{self, Source, TableBody};
use crate::rules::{
    MAX_POINTS, Rule, at_least, at_most, below, between, increasing, non_negative, positive,
};
use crate::stage::{Ctx, NoParams, Params, Stage};
use crate::table::{self, Col};
use springwing_simulation::single::MAX_CYCLES;

// ---------------------------------------------------------------------------
// Fig 3.6: work and power against frequency for several phase-2 gains.

/// Fig 3.6: the dSA model of §3.2 with phase 2, "r3 = 100, μ = 1", ψ = 5, κ = 0.1.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fig36 {
    /// r3 (s⁻¹). The text's "r3 = 100" read as 100 s⁻¹ (frequencies are then
    /// reported as ω/r3, which does not depend on the reading).
    pub r3: f64,
    pub psi: f64,
    pub kappa: f64,
    /// Phase-2 gains drawn (the text gives none); K3 = K4 = 1, C = 0.
    pub k2: Vec<f64>,
    /// ω/r3 range (log-spaced) and samples.
    pub w_min: f64,
    pub w_max: f64,
    pub frequencies: usize,
}

impl Default for Fig36 {
    fn default() -> Self {
        Self {
            r3: 100.0,
            psi: 5.0,
            kappa: 0.1,
            k2: vec![0.0, 0.5, 1.0, 2.0, 4.0],
            w_min: 0.01,
            w_max: 100.0,
            frequencies: 400,
        }
    }
}

impl Params for Fig36 {
    fn check(&self) -> Rule {
        positive("r3", self.r3)?;
        positive("psi", self.psi)?;
        positive("kappa", self.kappa)?;
        match self.k2.iter().find(|k| !(**k >= 0.0)) {
            Some(k) => non_negative("k2", *k),
            None => at_least("k2", self.k2.len(), 1),
        }?;
        positive("w_min", self.w_min)?;
        below(("w_min", self.w_min), ("w_max", self.w_max))?;
        // a response curve needs two frequencies at least
        at_least("frequencies", self.frequencies, 2)?;
        at_most("frequencies", self.frequencies, MAX_POINTS)
    }
}

pub fn fig3_6() -> Stage {
    Stage::new("fig3_6", file!(), run_fig3_6).outputs(&figure::OUTPUTS)
}

fn run_fig3_6(ctx: &Ctx, p: &Fig36) -> Result<()> {
    let two_pi = 2.0 * std::f64::consts::PI;
    let (f_lo, f_hi) = (p.w_min * p.r3 / two_pi, p.w_max * p.r3 / two_pi);
    let mut series = Vec::new();
    let mut cols = Vec::new();
    let mut curves = Vec::new();
    for &k2 in &p.k2 {
        let mut d = DsaParams::unit_gains(p.r3, p.psi, p.kappa);
        d.k2 = k2;
        let pts = frequency_response(&d, f_lo, f_hi, p.frequencies, 1.0, 1.0);
        let w: Vec<f64> = pts.iter().map(|q| q.omega / p.r3).collect();
        let work: Vec<f64> = pts.iter().map(|q| q.work_per_cycle).collect();
        let power: Vec<f64> = pts.iter().map(|q| q.power).collect();
        let (lo, hi) = (p.w_min * p.r3, p.w_max * p.r3);
        let positive = work.iter().any(|&v| v > 0.0);
        let w_max_work = if positive {
            d.max_work_frequency(lo, hi) / p.r3
        } else {
            f64::NAN
        };
        let crossings: Vec<f64> = d
            .loss_zero_crossings(lo, hi)
            .iter()
            .map(|w| w / p.r3)
            .collect();
        let tag = format!("{k2}").replace('.', "p");
        ctx.metric(&format!("max_work_w_over_r3_k2_{tag}"), w_max_work)?;
        // crossovers of the work sign (lower, upper; NaN where there is none)
        let at = |i: usize| crossings.get(i).copied().unwrap_or(f64::NAN);
        ctx.metric(&format!("work_crossover_lo_w_over_r3_k2_{tag}"), at(0))?;
        ctx.metric(&format!("work_crossover_hi_w_over_r3_k2_{tag}"), at(1))?;
        curves.push((k2, w, work, power));
    }
    // One scale for all curves: the largest positive work (power) of any K2.
    let max_w = curves
        .iter()
        .flat_map(|c| c.2.iter().copied())
        .fold(1e-300, f64::max);
    let max_p = curves
        .iter()
        .flat_map(|c| c.3.iter().copied())
        .fold(1e-300, f64::max);
    for (i, (k2, w, work, power)) in curves.iter().enumerate() {
        let x: Vec<f64> = w.iter().map(|v| v.log10()).collect();
        series.push(Series {
            label: format!("work, K2 = {k2}"),
            x: x.clone(),
            y: work.iter().map(|v| v / max_w).collect(),
            style: SeriesStyle::Line,
            colour: Some(i),
        });
        series.push(Series {
            label: format!("power, K2 = {k2}"),
            x,
            y: power.iter().map(|v| v / max_p).collect(),
            style: SeriesStyle::Dashed,
            colour: Some(i),
        });
        let tag = format!("{k2}");
        cols.push(Col::f64(format!("w_over_r3_k2_{tag}"), w.clone()));
        cols.push(Col::f64(format!("work_k2_{tag}"), work.clone()));
        cols.push(Col::f64(format!("power_k2_{tag}"), power.clone()));
    }
    let chart = LineChart {
        x_label: "log10 ω / r3".into(),
        y_label: "work per cycle, power (normalised)".into(),
        series,
        y_range: Some((-1.0, 1.05)),
        legend: true,
        ..Default::default()
    };
    let svg = chart.to_svg().map_err(anyhow::Error::msg)?;
    let k2s =
        p.k2.iter()
            .map(|k| k.to_string())
            .collect::<Vec<_>>()
            .join(", ");
    figure::publish(
        ctx,
        "Figure 3.6",
        "Effect of the phase-2 gain K2 on work and power",
        &format!(
            "Work per cycle (solid, Eq. 3.18) and cycle-averaged power (dashed, Eq. 3.19) done by the dSA muscle (Eq. 3.10 with phase 2) on a unit sinusoidal strain, against ω/r#sub[3], for K#sub[2] = {k2s} with K#sub[3] = K#sub[4] = 1, ψ = {}, κ = {}, μ = 1. Work and power are each divided by their largest positive value over all curves. The text gives neither the K#sub[2] values nor the strain amplitude; we chose them. A large K#sub[2] leaves no positive work; K#sub[2] = 0 removes the upper crossover. The crossovers and the frequency of greatest work are in the stage's metrics.",
            p.psi, p.kappa
        ),
        Source::Analytic {
            equations: "Eq. 3.10, 3.18–3.19".into(),
        },
        &svg,
        cols,
    )
}

// ---------------------------------------------------------------------------
// Table 3.1: the bumblebee mechanics of the nonlinear simulation.

pub fn table3_1() -> Stage {
    Stage::new("table3_1", file!(), run_table3_1).outputs(&figure::TABLE_OUTPUTS)
}

fn run_table3_1(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let b = AsyncWingParams::bumblebee();
    let wn = b.omega_n();
    ctx.metric("omega_n_rad_s", wn)?;
    ctx.metric("ilt2", b.ilt2())?;
    ctx.metric("mu_hat_bumblebee", b.mu_hat())?;
    // the printed inputs, and T from the stroke and strain it is based on (§3.2.7)
    ctx.metric("stiffness_n_per_m", b.k)?;
    ctx.metric("inertia_kg_m2", b.inertia)?;
    ctx.metric("drag_kg_m2", b.gamma)?;
    ctx.metric("transmission_rad_per_m", b.transmission)?;
    ctx.metric(
        "transmission_from_stroke_and_strain",
        transmission_from_stroke(140.0, 0.02, b.length),
    )?;
    let rows: Vec<(&str, String, &str, f64)> = vec![
        ("Stiffness k", "5400".into(), "N m#super[−1]", b.k),
        (
            "Inertia I",
            "2.4 × 10#super[−11]".into(),
            "kg m#super[2]",
            b.inertia,
        ),
        (
            "Drag Γ",
            "1.4 × 10#super[−11]".into(),
            "kg m#super[2]",
            b.gamma,
        ),
        (
            "Transmission T",
            "30500".into(),
            "rad m#super[−1]",
            b.transmission,
        ),
    ];
    let derived: Vec<(&str, String, &str, f64)> = vec![
        (
            "Resting muscle length L (§3.2.7)",
            format!("{}", b.length * 1e3),
            "mm",
            b.length,
        ),
        (
            "κ = r#sub[4]/r#sub[3] (§3.2.7)",
            format!("{}", b.kappa),
            "",
            b.kappa,
        ),
        (
            "ω#sub[n] = √(k/(I T#super[2])) (derived)",
            format!("{wn:.1}"),
            "rad s#super[−1]",
            wn,
        ),
        (
            "f#sub[n] (derived)",
            format!("{:.2}", wn / (2.0 * std::f64::consts::PI)),
            "Hz",
            wn / (2.0 * std::f64::consts::PI),
        ),
        (
            "I L T#super[2] (μ = μ̂ I L T#super[2], derived)",
            format!("{:.3e}", b.ilt2()),
            "kg m#super[3]",
            b.ilt2(),
        ),
    ];
    let all: Vec<_> = rows.into_iter().chain(derived).collect();
    let body = TableBody {
        header: vec!["Parameter".into(), "Value".into(), "Units".into()],
        rows: all
            .iter()
            .map(|(n, v, u, _)| vec![n.to_string(), v.clone(), u.to_string()])
            .collect(),
    };
    figure::publish_table(
        ctx,
        "Table 3.1",
        "Nonlinear simulation mechanical parameters (bumblebee)",
        "The four mechanical parameters of Table 3.1 as printed, with the muscle constants of §3.2.7 and values derived from them (marked). T follows from a 140° peak-to-peak stroke over a 2 % peak-to-peak strain of a 4 mm muscle (30 543 rad m#super[−1]); the thesis rounds it to 30 500.",
        Source::Literature {
            citation: "Table 3.1 (values approximating a bumblebee; no sources cited)".into(),
        },
        &body,
        vec![
            Col::str("parameter", all.iter().map(|r| r.0.to_string()).collect()),
            Col::f64("value_si", all.iter().map(|r| r.3).collect()),
            Col::str("unit", all.iter().map(|r| r.2.to_string()).collect()),
        ],
    )
}

// ---------------------------------------------------------------------------
// Fig 3.7: limit-cycle amplitude and frequency over r3 × μ.

/// The Fig 3.7 sweep of Eq 3.25 with the Table 3.1 bumblebee.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fig37 {
    /// Grid points along r3/ω_n (0–5) and μ (−40–200); the text: "100 steps each".
    pub n_r3: usize,
    pub n_mu: usize,
    pub r3_over_wn: (f64, f64),
    pub mu: (f64, f64),
    /// Initial wing angle (rad); the other states start at rest (not stated).
    pub theta0: f64,
    /// Run length in natural periods and the measured final fraction (not stated).
    pub periods: f64,
    pub window: f64,
    pub samples_per_period: usize,
    /// Dormand–Prince tolerances.
    pub abs_tol: f64,
    pub rel_tol: f64,
    /// The bumblebee point of §3.2.7.
    pub bumblebee_r3_over_wn: f64,
    pub bumblebee_mu: f64,
}

impl Default for Fig37 {
    fn default() -> Self {
        let s = LimitCycleSettings::default();
        Self {
            n_r3: 100,
            n_mu: 100,
            r3_over_wn: (0.0, 5.0),
            mu: (-40.0, 200.0),
            theta0: s.theta0,
            periods: s.periods,
            window: s.window,
            samples_per_period: s.samples_per_period,
            abs_tol: s.tol.abs,
            rel_tol: s.tol.rel,
            bumblebee_r3_over_wn: 2.55,
            bumblebee_mu: 175.0,
        }
    }
}

impl Params for Fig37 {
    fn check(&self) -> Rule {
        at_least("n_r3", self.n_r3, 2)?;
        at_least("n_mu", self.n_mu, 2)?;
        at_most(
            "n_r3 × n_mu",
            self.n_r3.saturating_mul(self.n_mu),
            MAX_POINTS,
        )?;
        increasing("r3_over_wn", self.r3_over_wn)?;
        non_negative("r3_over_wn", self.r3_over_wn.0)?;
        increasing("mu", self.mu)?;
        positive("theta0", self.theta0)?;
        positive("periods", self.periods)?;
        at_most("periods", self.periods as usize, MAX_CYCLES as usize)?;
        between("window", self.window, f64::MIN_POSITIVE, 1.0)?;
        at_least("samples_per_period", self.samples_per_period, 4)?;
        positive("abs_tol", self.abs_tol)?;
        positive("rel_tol", self.rel_tol)?;
        non_negative("bumblebee_r3_over_wn", self.bumblebee_r3_over_wn)?;
        between("bumblebee_mu", self.bumblebee_mu, -1e6, 1e6)
    }
}

impl Fig37 {
    fn settings(&self) -> LimitCycleSettings {
        LimitCycleSettings {
            theta0: self.theta0,
            periods: self.periods,
            window: self.window,
            samples_per_period: self.samples_per_period,
            tol: Tolerances::new(self.abs_tol, self.rel_tol),
            ..LimitCycleSettings::default()
        }
    }
    fn grid(&self) -> Fig37Grid {
        Fig37Grid {
            r3_over_wn: self.r3_over_wn,
            mu: self.mu,
            n_r3: self.n_r3,
            n_mu: self.n_mu,
        }
    }
}

const FIG37_MODEL: &str = "asynchronous spring-wing, Eq. 3.25, Table 3.1 bumblebee, κ = 0.1, L = 4 mm (Dormand–Prince 5(4))";

pub fn fig3_7_sweep() -> Stage {
    Stage::new("fig3_7_sweep", file!(), run_fig3_7_sweep)
        .section("fig3_7")
        .outputs(&["cells.parquet"])
}

fn run_fig3_7_sweep(ctx: &Ctx, p: &Fig37) -> Result<()> {
    let base = AsyncWingParams::bumblebee();
    let wn = base.omega_n();
    let settings = p.settings();
    // The headline point, simulated on its own (it need not lie on the grid).
    let mut bee = base;
    bee.r3 = p.bumblebee_r3_over_wn * wn;
    bee.mu = p.bumblebee_mu;
    let lc = simulate_limit_cycle(&bee, &settings);
    ctx.metric("bumblebee_amplitude_pp_deg", lc.amplitude_pp_deg)?;
    ctx.metric(
        "bumblebee_frequency_hz",
        lc.frequency_hz.unwrap_or(f64::NAN),
    )?;
    ctx.metric("bumblebee_steady", lc.steady)?;
    ctx.metric("bumblebee_mu_hat", bee.mu_hat())?;
    let bar = ctx.progress(1, "Fig 3.7 sweep");
    let cells = sweep_fig37(&base, &p.grid(), &settings);
    bar.finish_and_clear();
    ctx.metric("cells", cells.len())?;
    ctx.metric("cells_failed", cells.iter().filter(|c| !c.ok).count())?;
    ctx.metric(
        "cells_oscillating",
        cells.iter().filter(|c| c.frequency_hz.is_some()).count(),
    )?;
    // Linear stability against the simulation: cells the Jacobian calls
    // unstable (growth rate > 0) that oscillate, and stable ones that rest.
    let agree = cells
        .iter()
        .filter(|c| c.ok && ((c.linear_growth_rate > 0.0) == (c.frequency_hz.is_some())))
        .count();
    ctx.metric("cells_matching_linear_stability", agree)?;
    table::write(
        &ctx.output("cells.parquet")?,
        vec![
            Col::f64("r3_over_wn", cells.iter().map(|c| c.r3_over_wn).collect()),
            Col::f64("mu", cells.iter().map(|c| c.mu).collect()),
            Col::f64(
                "amplitude_pp_deg",
                cells.iter().map(|c| c.amplitude_pp_deg).collect(),
            ),
            Col::f64(
                "amplitude_pp_deg_clipped",
                cells.iter().map(|c| c.amplitude_pp_deg_clipped).collect(),
            ),
            Col::f64(
                "frequency_hz",
                cells
                    .iter()
                    .map(|c| c.frequency_hz.unwrap_or(f64::NAN))
                    .collect(),
            ),
            Col::f64(
                "amplitude_ratio",
                cells.iter().map(|c| c.amplitude_ratio).collect(),
            ),
            Col::i64("steady", cells.iter().map(|c| c.steady as i64).collect()),
            Col::f64(
                "linear_growth_rate",
                cells.iter().map(|c| c.linear_growth_rate).collect(),
            ),
            Col::f64(
                "ratio_from_small",
                cells.iter().map(|c| c.ratio_from_small).collect(),
            ),
            Col::i64("ok", cells.iter().map(|c| c.ok as i64).collect()),
        ],
    )
}

/// The sweep read back as heatmap axes and the Eq 3.31 boundary lines.
struct Fig37Data {
    r3: Vec<f64>,
    mu: Vec<f64>,
    cells_r3: Vec<f64>,
    cells_mu: Vec<f64>,
    amp: Vec<f64>,
    freq: Vec<f64>,
    /// The cells as the sweep summarised them, for the findings.
    cells: Vec<LimitCycle>,
}

fn read_fig37(ctx: &Ctx) -> Result<Fig37Data> {
    let path = ctx.input("fig3_7_sweep", "cells.parquet")?;
    let df = table::read(path)?;
    let cells_r3 = table::f64s(&df, "r3_over_wn", path)?;
    let cells_mu = table::f64s(&df, "mu", path)?;
    let uniq = |v: &[f64]| {
        let mut u = v.to_vec();
        u.sort_by(|a, b| a.total_cmp(b));
        u.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        u
    };
    let amp = table::f64s(&df, "amplitude_pp_deg_clipped", path)?;
    let freq = table::f64s(&df, "frequency_hz", path)?;
    let raw_amp = table::f64s(&df, "amplitude_pp_deg", path)?;
    let ratio = table::f64s(&df, "amplitude_ratio", path)?;
    let growth = table::f64s(&df, "linear_growth_rate", path)?;
    let steady = table::i64s(&df, "steady", path)?;
    let ok = table::i64s(&df, "ok", path)?;
    let from_small = table::f64s(&df, "ratio_from_small", path)?;
    let wn = AsyncWingParams::bumblebee().omega_n();
    let cells = (0..cells_r3.len())
        .map(|k| LimitCycle {
            r3: cells_r3[k] * wn,
            mu: cells_mu[k],
            r3_over_wn: cells_r3[k],
            amplitude_pp_deg: raw_amp[k],
            amplitude_pp_deg_clipped: amp[k],
            frequency_hz: freq[k].is_finite().then_some(freq[k]),
            amplitude_ratio: ratio[k],
            steady: steady[k] != 0,
            linear_growth_rate: growth[k],
            ratio_from_small: from_small[k],
            ok: ok[k] != 0,
        })
        .collect();
    Ok(Fig37Data {
        r3: uniq(&cells_r3),
        mu: uniq(&cells_mu),
        amp,
        freq,
        cells_r3,
        cells_mu,
        cells,
    })
}

impl Fig37Data {
    /// z[iμ][ir3] of one cell quantity.
    fn grid(&self, v: &[f64]) -> Result<Vec<Vec<f64>>> {
        let mut z = vec![vec![f64::NAN; self.r3.len()]; self.mu.len()];
        for k in 0..v.len() {
            let i = self
                .r3
                .iter()
                .position(|&x| (x - self.cells_r3[k]).abs() < 1e-12)
                .context("r3 off the grid")?;
            let j = self
                .mu
                .iter()
                .position(|&x| (x - self.cells_mu[k]).abs() < 1e-12)
                .context("μ off the grid")?;
            z[j][i] = v[k];
        }
        Ok(z)
    }
    /// Dashed lines: Eq 3.31 in μ units (clipped to the plotted μ range) and μ = 0.
    fn boundaries(&self) -> Vec<Series> {
        let base = AsyncWingParams::bumblebee();
        let (lo, hi) = (self.r3[0], self.r3[self.r3.len() - 1]);
        let xs: Vec<f64> = (0..200)
            .map(|i| lo + (hi - lo) * i as f64 / 199.0)
            .collect();
        let (mlo, mhi) = (self.mu[0], self.mu[self.mu.len() - 1]);
        let pts: Vec<(f64, f64)> = hopf_boundary(&base, &xs)
            .iter()
            .map(|b| (b.r3_over_wn, b.mu))
            .filter(|&(_, m)| m >= mlo && m <= mhi)
            .collect();
        vec![
            Series {
                label: "Eq. 3.31".into(),
                x: pts.iter().map(|p| p.0).collect(),
                y: pts.iter().map(|p| p.1).collect(),
                style: SeriesStyle::Dashed,
                colour: None,
            },
            Series {
                label: "μ = 0".into(),
                x: vec![lo, hi],
                y: vec![0.0, 0.0],
                style: SeriesStyle::Dashed,
                colour: None,
            },
        ]
    }
}

/// A small "+" at (x, y) drawn as two overlay segments (heatmaps take lines only).
pub(crate) fn marker(x: f64, y: f64, dx: f64, dy: f64) -> [Series; 2] {
    [
        Series {
            label: String::new(),
            x: vec![x - dx, x + dx],
            y: vec![y, y],
            style: SeriesStyle::Line,
            colour: None,
        },
        Series {
            label: String::new(),
            x: vec![x, x],
            y: vec![y - dy, y + dy],
            style: SeriesStyle::Line,
            colour: None,
        },
    ]
}

pub fn fig3_7a() -> Stage {
    Stage::new("fig3_7a", file!(), run_fig3_7a)
        .section("fig3_7")
        .input("fig3_7_sweep", "cells.parquet")
        .outputs(&[figure::OUTPUTS.as_slice(), &[evidence::FINDINGS]].concat())
}

pub fn fig3_7b() -> Stage {
    Stage::new("fig3_7b", file!(), run_fig3_7b)
        .section("fig3_7")
        .input("fig3_7_sweep", "cells.parquet")
        .outputs(&[figure::OUTPUTS.as_slice(), &[evidence::FINDINGS]].concat())
}

/// The §3.2.7 findings of one panel, written and summarised for its caption.
fn fig3_7_findings(ctx: &Ctx, p: &Fig37, d: &Fig37Data, amplitude: bool) -> Result<String> {
    let wn = AsyncWingParams::bumblebee().omega_n();
    let fn_hz = wn / (2.0 * std::f64::consts::PI);
    let window_s = p.window * p.periods * 2.0 * std::f64::consts::PI / wn;
    let tests: Vec<(&str, (bool, String))> = if amplitude {
        vec![
            (
                "The stability boundary in Eq. 3.31 does divide the plane into oscillatory and non-oscillatory regions",
                boundary_divides(&d.cells, window_s),
            ),
            (
                "When μ > 0, increasing μ always increases amplitude",
                amplitude_rises_with_mu(&d.cells, 0.005),
            ),
        ]
    } else {
        vec![
            (
                "Systems in the region where μ < 0 oscillate at frequencies below the natural frequency",
                frequency_side(&d.cells, fn_hz, true),
            ),
            (
                "When μ > 0, systems oscillate at frequencies above the natural frequency",
                frequency_side(&d.cells, fn_hz, false),
            ),
        ]
    };
    let figure = if amplitude {
        "Figure 3.7a"
    } else {
        "Figure 3.7b"
    };
    evidence::publish_findings(ctx, figure, "§3.2.7", &tests)
}

fn fig3_7_panel(ctx: &Ctx, p: &Fig37, amplitude: bool) -> Result<()> {
    let d = read_fig37(ctx)?;
    let verdicts = fig3_7_findings(ctx, p, &d, amplitude)?;
    let mut overlays = d.boundaries();
    overlays.extend(marker(p.bumblebee_r3_over_wn, p.bumblebee_mu, 0.12, 6.0));
    let (values, z_label, z_range, missing) = if amplitude {
        (
            &d.amp,
            "peak-to-peak amplitude (deg)",
            Some((0.0, 180.0)),
            Some("run failed".to_string()),
        )
    } else {
        (
            &d.freq,
            "frequency (Hz)",
            None,
            Some("stationary".to_string()),
        )
    };
    let map = Heatmap {
        x: d.r3.clone(),
        y: d.mu.clone(),
        z: d.grid(values)?,
        x_label: "r3 / ω_n".into(),
        y_label: "μ (N m rad⁻¹)".into(),
        z_label: z_label.into(),
        z_range,
        overlays,
        missing_label: missing,
    };
    let svg = map.to_svg().map_err(anyhow::Error::msg)?;
    let common = format!(
        "Grid of {} × {} points over r#sub[3] = {}–{} ω#sub[n] and μ = {}–{}; each run starts at θ = {} rad at rest and lasts {} natural periods, measured over the last {} % (duration, initial condition, window and tolerances — absolute {:e}, relative {:e} on the scaled state — are not in the text: our choices). Dashed: the Hopf boundary Eq. 3.31 in μ units and μ = 0 (Eq. 3.30); its r#sub[3] = 0 intercept is negative (μ = −26.4), Eq. 3.32 prints it positive. +: the bumblebee point r#sub[3] = {} ω#sub[n], μ = {}.",
        d.r3.len(),
        d.mu.len(),
        d.r3[0],
        d.r3[d.r3.len() - 1],
        d.mu[0],
        d.mu[d.mu.len() - 1],
        p.theta0,
        p.periods,
        p.window * 100.0,
        p.abs_tol,
        p.rel_tol,
        p.bumblebee_r3_over_wn,
        p.bumblebee_mu
    );
    let (number, title, what, col) = if amplitude {
        (
            "Figure 3.7a",
            "dSA parameter space: limit-cycle amplitude",
            "Peak-to-peak wing amplitude of the asynchronous spring-wing (Eq. 3.25, Table 3.1, κ = 0.1, L = 4 mm), saturated at 180° as in the thesis; 0 where oscillations die out.",
            "amplitude_pp_deg_clipped",
        )
    } else {
        (
            "Figure 3.7b",
            "dSA parameter space: limit-cycle frequency",
            "Oscillation frequency (upward zero crossings in the window) of the asynchronous spring-wing (Eq. 3.25, Table 3.1, κ = 0.1, L = 4 mm); grey where the wing comes to rest.",
            "frequency_hz",
        )
    };
    figure::publish(
        ctx,
        number,
        title,
        &format!("{what} {common} {verdicts}"),
        Source::Simulation {
            model: FIG37_MODEL.into(),
        },
        &svg,
        vec![
            Col::f64("r3_over_wn", d.cells_r3.clone()),
            Col::f64("mu", d.cells_mu.clone()),
            Col::f64(col, values.clone()),
        ],
    )
}

fn run_fig3_7a(ctx: &Ctx, p: &Fig37) -> Result<()> {
    fig3_7_panel(ctx, p, true)
}

fn run_fig3_7b(ctx: &Ctx, p: &Fig37) -> Result<()> {
    fig3_7_panel(ctx, p, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fig3_6_gains_show_the_texts_two_effects() {
        // §3.2.4: a large phase-2 gain leaves no positive work; K2 = 0 removes
        // the upper crossover (positive work up to arbitrarily high frequency).
        let p = Fig36::default();
        let (lo, hi) = (p.w_min * p.r3, p.w_max * p.r3);
        let with = |k2: f64| {
            let mut d = DsaParams::unit_gains(p.r3, p.psi, p.kappa);
            d.k2 = k2;
            d
        };
        let big = with(*p.k2.iter().max_by(|a, b| a.total_cmp(b)).unwrap());
        let n = 2000;
        let positive = |d: &DsaParams| {
            (0..=n)
                .any(|i| d.work_per_cycle(lo * (hi / lo).powf(i as f64 / n as f64), 1.0, 1.0) > 0.0)
        };
        assert!(!positive(&big));
        assert_eq!(with(0.0).loss_zero_crossings(lo, hi).len(), 1);
        assert_eq!(with(1.0).loss_zero_crossings(lo, hi).len(), 2);
        // and the frequency of greatest work rises as K2 → 0 (0.895 → 1.184 r3)
        let w1 = with(1.0).max_work_frequency(lo, 10.0 * p.r3) / p.r3;
        let w0 = with(0.0).max_work_frequency(lo, 10.0 * p.r3) / p.r3;
        assert!(
            (w1 - 0.895).abs() < 0.005 && (w0 - 1.184).abs() < 0.005,
            "{w1} {w0}"
        );
    }

    #[test]
    fn fig3_7_defaults_are_the_texts_grid() {
        let p = Fig37::default();
        let g = p.grid();
        assert_eq!((g.n_r3, g.n_mu), (100, 100));
        assert_eq!((g.r3_over_wn_at(0), g.r3_over_wn_at(99)), (0.0, 5.0));
        assert_eq!((g.mu_at(0), g.mu_at(99)), (-40.0, 200.0));
        assert_eq!(p.settings(), LimitCycleSettings::default());
    }
}
