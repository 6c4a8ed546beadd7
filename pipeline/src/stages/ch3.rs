//! Chapter 3: self-excited flapping in asynchronous spring-wings (the dSA
//! muscle model's analytic curves).

use anyhow::Result;
use serde::{Deserialize, Serialize};
use springwing_figures::{LineChart, Series, SeriesStyle};
use springwing_metrics::dimensionless::natural_frequency_hz;
use springwing_simulation::dsa::{DsaParams, frequency_response, step_response_table};
use springwing_simulation::synch_asynch::Mechanics;

use super::figure::{self, Source};
use crate::rules::{MAX_POINTS, Rule, at_least, at_most, below, positive};
use crate::stage::{Ctx, Params, Stage};
use crate::table::Col;

/// The dSA model of §3.2 with the Fig 3.3 example parameters.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dsa {
    /// Stretch-activation rate r3 (s⁻¹); 628 s⁻¹ = 100 Hz.
    pub r3: f64,
    /// ψ = r2/r3 and κ = r4/r3.
    pub psi: f64,
    pub kappa: f64,
    /// Time span of the step response (s) and samples.
    pub t_max: f64,
    pub samples: usize,
    /// Frequency range (Hz) of the modulus, work and power curves.
    pub f_min_hz: f64,
    pub f_max_hz: f64,
    pub frequencies: usize,
}

impl Default for Dsa {
    fn default() -> Self {
        Self {
            r3: 628.0,
            psi: 5.0,
            kappa: 0.1,
            t_max: 0.05,
            samples: 500,
            f_min_hz: 1.0,
            f_max_hz: 1000.0,
            frequencies: 300,
        }
    }
}

impl Params for Dsa {
    fn check(&self) -> Rule {
        positive("r3", self.r3)?;
        positive("psi", self.psi)?;
        positive("kappa", self.kappa)?;
        positive("t_max", self.t_max)?;
        at_least("samples", self.samples, 2)?;
        at_most("samples", self.samples, MAX_POINTS)?;
        positive("f_min_hz", self.f_min_hz)?;
        below(("f_min_hz", self.f_min_hz), ("f_max_hz", self.f_max_hz))?;
        at_least("frequencies", self.frequencies, 2)?;
        at_most("frequencies", self.frequencies, MAX_POINTS)
    }
}

impl Dsa {
    fn params(&self) -> DsaParams {
        DsaParams::unit_gains(self.r3, self.psi, self.kappa)
    }
}

const GAPS: &str = "The thesis does not state the gains K2–K4 or the final tension; we use unit gains and zero offset.";

pub fn fig3_3() -> Stage {
    Stage::new("fig3_3", file!(), run_fig3_3)
        .section("dsa")
        .outputs(&figure::OUTPUTS)
}

/// Index and value of the first largest value (0 and −∞ if there is none).
fn argmax(values: impl Iterator<Item = f64>) -> (usize, f64) {
    values
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |best, (i, v)| {
            if v > best.1 { (i, v) } else { best }
        })
}

fn run_fig3_3(ctx: &Ctx, p: &Dsa) -> Result<()> {
    let rows = step_response_table(&p.params(), p.t_max, p.samples);
    let t: Vec<f64> = rows.iter().map(|r| r.t * 1e3).collect();
    let with: Vec<f64> = rows.iter().map(|r| r.with_phase2).collect();
    let without: Vec<f64> = rows.iter().map(|r| r.without_phase2).collect();
    let (i_peak, peak) = argmax(without.iter().copied());
    ctx.metric("t_peak_without_phase2_ms", t[i_peak])?;
    ctx.metric("peak_tension_without_phase2", peak)?;
    let chart = LineChart {
        x_label: "time after stretch (ms)".into(),
        y_label: "tension (normalised)".into(),
        series: vec![
            Series {
                label: "with phase 2".into(),
                x: t.clone(),
                y: with.clone(),
                style: SeriesStyle::Line,
                colour: Some(0),
            },
            Series {
                label: "without phase 2".into(),
                x: t.clone(),
                y: without.clone(),
                style: SeriesStyle::Dashed,
                colour: Some(1),
            },
        ],
        legend: true,
        ..Default::default()
    };
    let svg = chart.to_svg().map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 3.3",
        "Example delayed-stretch-activation step responses",
        &format!(
            "Tension after a step stretch (Eq. 3.1–3.2) with r#sub[3] = {} s#super[−1], ψ = {}, κ = {}, with and without the phase-2 term. {GAPS}",
            p.r3, p.psi, p.kappa
        ),
        Source::Analytic {
            equations: "Eq. 3.1–3.2".into(),
        },
        &svg,
        vec![
            Col::f64("t_ms", t),
            Col::f64("with_phase2", with),
            Col::f64("without_phase2", without),
        ],
    )
}

pub fn fig3_4() -> Stage {
    Stage::new("fig3_4", file!(), run_fig3_4)
        .section("dsa")
        .outputs(&figure::OUTPUTS)
}

fn run_fig3_4(ctx: &Ctx, p: &Dsa) -> Result<()> {
    let pts = frequency_response(&p.params(), p.f_min_hz, p.f_max_hz, p.frequencies, 1.0, 1.0);
    let storage: Vec<f64> = pts.iter().map(|q| q.storage).collect();
    let loss: Vec<f64> = pts.iter().map(|q| q.loss).collect();
    let f: Vec<f64> = pts.iter().map(|q| q.freq_hz).collect();
    // Frequency of the most negative loss modulus (greatest work output).
    let i = argmax(loss.iter().map(|v| -v)).0;
    ctx.metric("f_min_loss_modulus_hz", f[i])?;
    let chart = LineChart {
        x_label: "elastic (storage) modulus E′".into(),
        y_label: "viscous (loss) modulus E″".into(),
        series: vec![Series {
            label: "G′(iω), 1–1000 Hz".into(),
            x: storage.clone(),
            y: loss.clone(),
            style: SeriesStyle::Line,
            colour: Some(0),
        }],
        legend: true,
        ..Default::default()
    };
    let svg = chart.to_svg().map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 3.4",
        "Dynamic modulus of the dSA model",
        &format!(
            "Nyquist plot of the dynamic modulus (storage against loss) of the dSA transfer function (Eq. 3.10–3.15) over {}–{} Hz; a negative loss modulus means the muscle does net positive work. {GAPS}",
            p.f_min_hz, p.f_max_hz
        ),
        Source::Analytic {
            equations: "Eq. 3.10–3.15".into(),
        },
        &svg,
        vec![
            Col::f64("f_hz", f),
            Col::f64("storage", storage),
            Col::f64("loss", loss),
        ],
    )
}

pub fn fig3_5() -> Stage {
    Stage::new("fig3_5", file!(), run_fig3_5)
        .section("dsa")
        .outputs(&figure::OUTPUTS)
}

fn run_fig3_5(ctx: &Ctx, p: &Dsa) -> Result<()> {
    let pts = frequency_response(&p.params(), p.f_min_hz, p.f_max_hz, p.frequencies, 1.0, 1.0);
    let f: Vec<f64> = pts.iter().map(|q| q.freq_hz.log10()).collect();
    let work: Vec<f64> = pts.iter().map(|q| q.work_per_cycle).collect();
    let max_w = work.iter().copied().fold(f64::MIN, f64::max).max(1e-300);
    let power: Vec<f64> = pts.iter().map(|q| q.power).collect();
    let max_p = power.iter().copied().fold(f64::MIN, f64::max).max(1e-300);
    let ip = argmax(power.iter().copied()).0;
    ctx.metric("f_peak_power_hz", pts[ip].freq_hz)?;
    let chart = LineChart {
        x_label: "log10 frequency (Hz)".into(),
        y_label: "normalised work per cycle, power".into(),
        series: vec![
            Series {
                label: "work per cycle / max".into(),
                x: f.clone(),
                y: work.iter().map(|w| w / max_w).collect(),
                style: SeriesStyle::Line,
                colour: Some(0),
            },
            Series {
                label: "power / max".into(),
                x: f.clone(),
                y: power.iter().map(|w| w / max_p).collect(),
                style: SeriesStyle::Dashed,
                colour: Some(1),
            },
        ],
        legend: true,
        ..Default::default()
    };
    let svg = chart.to_svg().map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 3.5",
        "Work and power of the dSA model against frequency",
        &format!(
            "Work per cycle (Eq. 3.18) and cycle-averaged power (Eq. 3.19) for unit strain amplitude and gain, each normalised by its maximum. {GAPS}"
        ),
        Source::Analytic {
            equations: "Eq. 3.18–3.19".into(),
        },
        &svg,
        vec![
            Col::f64("log10_f_hz", f),
            Col::f64("work_per_cycle", work),
            Col::f64("power", power),
        ],
    )
}

/// The dSA rates of the two robots against their natural frequencies:
/// §3.3.2 "r3 = 35 s⁻¹ = 2.4ω_n" (k = 0.416 N m rad⁻¹, I = 1.96 × 10⁻³ kg m²)
/// and §3.4 "r3 = 225 Hz (~3ω_n)" with the Table D.3 robobee.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DsaRateRatios {
    pub roboflapper_r3: f64,
    pub roboflapper_k: f64,
    pub roboflapper_inertia: f64,
    /// Read as cycles per second (r3 = 2π × 225 s⁻¹).
    pub robobee_r3_hz: f64,
}

impl Default for DsaRateRatios {
    fn default() -> Self {
        Self {
            roboflapper_r3: 35.0,
            roboflapper_k: 0.416,
            roboflapper_inertia: 1.96e-3,
            robobee_r3_hz: 225.0,
        }
    }
}

impl Params for DsaRateRatios {
    fn check(&self) -> Rule {
        positive("roboflapper_r3", self.roboflapper_r3)?;
        positive("roboflapper_k", self.roboflapper_k)?;
        positive("roboflapper_inertia", self.roboflapper_inertia)?;
        positive("robobee_r3_hz", self.robobee_r3_hz)
    }
}

pub fn dsa_rate_ratios() -> Stage {
    Stage::new("dsa_rate_ratios", file!(), run_dsa_rate_ratios)
}

fn run_dsa_rate_ratios(ctx: &Ctx, p: &DsaRateRatios) -> Result<()> {
    let two_pi = 2.0 * std::f64::consts::PI;
    let wn = two_pi * natural_frequency_hz(p.roboflapper_k, p.roboflapper_inertia);
    ctx.metric("roboflapper_r3_over_wn", p.roboflapper_r3 / wn)?;
    let bee = Mechanics::robobee();
    ctx.metric("robobee_natural_frequency_hz", 1.0 / bee.natural_period())?;
    ctx.metric("robobee_r3_over_wn", p.robobee_r3_hz * bee.natural_period())?;
    Ok(())
}
