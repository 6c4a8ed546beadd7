//! Chapter 3: self-excited flapping in asynchronous spring-wings (the dSA
//! muscle model's analytic curves).

use anyhow::Result;
use serde::{Deserialize, Serialize};
use serde_json::json;
use springwing_figures::ch3;
use std::f64::consts::TAU;

use springwing_simulation::dsa::{
    DsaParams, FrequencyPoint, critical_kappa, first_max, frequency_response, positive_work_band,
    step_response_table,
};

use super::figure::{self, Caption, Source};
use crate::rules::{
    MAX_POINTS, Rule, all_positive, at_least, at_most, below, non_negative, positive,
};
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
}

impl Default for Dsa {
    fn default() -> Self {
        Self {
            r3: 628.0,
            psi: 5.0,
            kappa: 0.1,
            t_max: 0.05,
            samples: 500,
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
        at_most("samples", self.samples, MAX_POINTS)
    }
}

impl Dsa {
    fn params(&self) -> DsaParams {
        DsaParams::unit_gains(self.r3, self.psi, self.kappa)
    }
}

pub fn fig3_3() -> Stage {
    Stage::new("fig3_3", file!(), run_fig3_3)
        .section("dsa")
        .outputs(&figure::OUTPUTS)
}

fn run_fig3_3(ctx: &Ctx, p: &Dsa) -> Result<()> {
    let rows = step_response_table(&p.params(), p.t_max, p.samples);
    let t: Vec<f64> = rows.iter().map(|r| r.t * 1e3).collect();
    let with: Vec<f64> = rows.iter().map(|r| r.with_phase2).collect();
    let without: Vec<f64> = rows.iter().map(|r| r.without_phase2).collect();
    let (i_peak, peak) = first_max(without.iter().copied());
    ctx.metric("t_peak_without_phase2_ms", t[i_peak])?;
    ctx.metric("peak_tension_without_phase2", peak)?;
    let svg = ch3::fig3_3(&t, &with, &without).map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 3.3",
        "Example delayed-stretch-activation step responses",
        Caption::template(json!({ "r3": p.r3, "psi": p.psi, "kappa": p.kappa })),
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

/// A log-spaced frequency axis (Hz) of the modulus, work and power curves:
/// lowest and highest frequency and the number of frequencies.
struct FrequencyAxis(f64, f64, usize);

impl FrequencyAxis {
    fn check(&self) -> Rule {
        positive("f_min_hz", self.0)?;
        below(("f_min_hz", self.0), ("f_max_hz", self.1))?;
        at_least("frequencies", self.2, 2)?;
        at_most("frequencies", self.2, MAX_POINTS)
    }

    /// The response of `p` at gain μ and unit strain amplitude.
    fn response(&self, p: &DsaParams, mu: f64) -> Vec<FrequencyPoint> {
        frequency_response(p, self.0, self.1, self.2, 1.0, mu)
    }
}

/// Fig 3.4b–c: the dynamic modulus at the caption's parameters, and for
/// several phase-2 gains K2.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fig34 {
    /// r3 (s⁻¹): the caption's "r_1 = 100 Hz", read as r3 = 2π·100 (§3.2.3).
    pub r3: f64,
    pub psi: f64,
    pub kappa: f64,
    /// Panel c's phase-2 gains (the text gives none); K3 = K4 = 1, C = 0.
    pub k2: Vec<f64>,
    /// Frequency range (Hz) and samples.
    pub f_min_hz: f64,
    pub f_max_hz: f64,
    pub frequencies: usize,
}

impl Default for Fig34 {
    fn default() -> Self {
        Self {
            r3: 628.0,
            psi: 5.0,
            kappa: 0.1,
            k2: vec![0.0, 1.0, 2.0, 4.0],
            f_min_hz: 1.0,
            f_max_hz: 1000.0,
            frequencies: 300,
        }
    }
}

impl Fig34 {
    fn axis(&self) -> FrequencyAxis {
        FrequencyAxis(self.f_min_hz, self.f_max_hz, self.frequencies)
    }
}

impl Params for Fig34 {
    fn check(&self) -> Rule {
        positive("r3", self.r3)?;
        positive("psi", self.psi)?;
        positive("kappa", self.kappa)?;
        at_least("k2", self.k2.len(), 1)?;
        self.k2.iter().try_for_each(|k| non_negative("k2", *k))?;
        self.axis().check()
    }
}

pub fn fig3_4() -> Stage {
    Stage::new("fig3_4", file!(), run_fig3_4).outputs(&figure::OUTPUTS)
}

fn run_fig3_4(ctx: &Ctx, p: &Fig34) -> Result<()> {
    let unit = DsaParams::unit_gains(p.r3, p.psi, p.kappa);
    let pts = p.axis().response(&unit, 1.0);
    let f: Vec<f64> = pts.iter().map(|q| q.freq_hz).collect();
    // Frequency of the most negative loss modulus (greatest work output).
    let i = first_max(pts.iter().map(|q| -q.loss)).0;
    ctx.metric("f_min_loss_modulus_hz", f[i])?;
    // (b) the loss modulus changes sign between r4 and r3 and between r3 and r2
    let crossings = unit.loss_zero_crossings(unit.r4(), unit.r2());
    for (k, w) in crossings.iter().enumerate() {
        ctx.metric(&format!("loss_zero_crossing_{k}_hz"), w / TAU)?;
    }
    let nyquist = |pts: &[FrequencyPoint]| {
        let (e1, e2) = pts.iter().map(|q| (q.storage, q.loss)).unzip();
        (e1, e2)
    };
    let (storage, loss): (Vec<f64>, Vec<f64>) = nyquist(&pts);
    let mut cols = vec![
        Col::f64("f_hz", f),
        Col::f64("storage", storage.clone()),
        Col::f64("loss", loss.clone()),
    ];
    let mut family = Vec::new();
    let mut crossing_counts = Vec::new();
    for &k2 in &p.k2 {
        let d = DsaParams { k2, ..unit };
        let (e1, e2) = nyquist(&p.axis().response(&d, 1.0));
        let lo_hi = (TAU * p.f_min_hz, TAU * p.f_max_hz);
        crossing_counts
            .push(json!({ "k2": k2, "crossings": d.loss_zero_crossings(lo_hi.0, lo_hi.1).len() }));
        cols.push(Col::f64(format!("storage_k2_{k2}"), e1.clone()));
        cols.push(Col::f64(format!("loss_k2_{k2}"), e2.clone()));
        family.push((k2, e1, e2));
    }
    let svg = ch3::fig3_4((&storage, &loss), &family).map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 3.4",
        "Dynamic modulus of the dSA model",
        Caption::template(json!({
            "f_min_hz": p.f_min_hz, "f_max_hz": p.f_max_hz, "r3": p.r3, "psi": p.psi,
            "kappa": p.kappa, "crossings_hz": crossings.iter().map(|w| w / TAU).collect::<Vec<_>>(),
            "k2": crossing_counts,
        })),
        Source::Analytic {
            equations: "Eq. 3.10–3.15".into(),
        },
        &svg,
        cols,
    )
}

/// Fig 3.5b–d: work and power of the dSA muscle against frequency.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fig35 {
    /// Panel b: r3/2π (Hz) of the two insects, the wingbeat frequencies of
    /// Drosophila (218 Hz, black) and Lethocerus (40 Hz, red).
    pub r3_compare_hz: Vec<f64>,
    /// Panels c–d: r3 (s⁻¹; the caption's "r3 = 100") with ψ and κ as in
    /// Fig 3.4, unit gains.
    pub r3: f64,
    pub psi: f64,
    pub kappa: f64,
    /// Panel c: gains μ of the work curves and the r3 values (s⁻¹) of the
    /// power curves (the text gives neither).
    pub mu: Vec<f64>,
    pub r3_scaled: Vec<f64>,
    /// Panel d: ψ values of (i); κ values of (ii), drawn for each ψ of
    /// `psi_pair` (solid, dashed: the caption's ψ = 5 and 10).
    pub psi_values: Vec<f64>,
    pub kappa_values: Vec<f64>,
    pub psi_pair: Vec<f64>,
    /// Frequency range (Hz) and samples.
    pub f_min_hz: f64,
    pub f_max_hz: f64,
    pub frequencies: usize,
}

impl Default for Fig35 {
    fn default() -> Self {
        Self {
            r3_compare_hz: vec![218.0, 40.0],
            r3: 100.0,
            psi: 5.0,
            kappa: 0.1,
            mu: vec![0.5, 1.0, 2.0],
            r3_scaled: vec![50.0, 100.0, 200.0],
            psi_values: vec![2.0, 5.0, 10.0],
            kappa_values: vec![0.1, 0.2, 0.3, 0.4],
            psi_pair: vec![5.0, 10.0],
            f_min_hz: 1.0,
            f_max_hz: 1000.0,
            frequencies: 300,
        }
    }
}

impl Fig35 {
    fn axis(&self) -> FrequencyAxis {
        FrequencyAxis(self.f_min_hz, self.f_max_hz, self.frequencies)
    }
}

impl Params for Fig35 {
    fn check(&self) -> Rule {
        all_positive("r3_compare_hz", &self.r3_compare_hz)?;
        positive("r3", self.r3)?;
        positive("psi", self.psi)?;
        positive("kappa", self.kappa)?;
        all_positive("mu", &self.mu)?;
        all_positive("r3_scaled", &self.r3_scaled)?;
        all_positive("psi_values", &self.psi_values)?;
        all_positive("kappa_values", &self.kappa_values)?;
        all_positive("psi_pair", &self.psi_pair)?;
        self.axis().check()
    }
}

/// One curve of Fig 3.5: the value varied, the ψ it is drawn at, and the
/// work per cycle and power at each frequency.
struct Curve {
    value: f64,
    psi: f64,
    pts: Vec<FrequencyPoint>,
}

impl Curve {
    fn trace(&self, label: String, colour: usize, f: fn(&FrequencyPoint) -> f64) -> ch3::Trace {
        let x = self.pts.iter().map(|q| q.freq_hz.log10()).collect();
        ch3::Trace::new(label, x, self.pts.iter().map(f).collect(), colour)
    }
}

pub fn fig3_5() -> Stage {
    Stage::new("fig3_5", file!(), run_fig3_5).outputs(&figure::OUTPUTS)
}

fn run_fig3_5(ctx: &Ctx, p: &Fig35) -> Result<()> {
    let curve = |value: f64, psi: f64, r3: f64, kappa: f64, mu: f64| Curve {
        value,
        psi,
        pts: p
            .axis()
            .response(&DsaParams::unit_gains(r3, psi, kappa), mu),
    };
    let (psi, kappa) = (p.psi, p.kappa);
    let compare: Vec<Curve> = p
        .r3_compare_hz
        .iter()
        .map(|&hz| curve(hz, psi, TAU * hz, kappa, 1.0))
        .collect();
    let gains: Vec<Curve> =
        p.mu.iter()
            .map(|&m| curve(m, psi, p.r3, kappa, m))
            .collect();
    let rates: Vec<Curve> = p
        .r3_scaled
        .iter()
        .map(|&r| curve(r, psi, r, kappa, 1.0))
        .collect();
    let psis: Vec<Curve> = p
        .psi_values
        .iter()
        .map(|&s| curve(s, s, p.r3, kappa, 1.0))
        .collect();
    let kappas: Vec<Curve> = p
        .psi_pair
        .iter()
        .flat_map(|&s| p.kappa_values.iter().map(move |&k| (s, k)))
        .map(|(s, k)| curve(k, s, p.r3, k, 1.0))
        .collect();
    let peak_power_hz = |c: &Curve| c.pts[first_max(c.pts.iter().map(|q| q.power)).0].freq_hz;
    for c in &compare {
        ctx.metric(
            &format!("f_peak_power_hz_r3_{}hz", c.value),
            peak_power_hz(c),
        )?;
    }
    // (d) the band of positive work for each ψ and the κ at which it closes
    let bands: Vec<_> = p
        .psi_values
        .iter()
        .map(|&s| json!({ "psi": s, "band": positive_work_band(s, kappa) }))
        .collect();
    let critical: Vec<_> = p
        .psi_pair
        .iter()
        .map(|&s| {
            let k = critical_kappa(s, 1e-4);
            json!({ "psi": s, "kappa": k })
        })
        .collect();
    for c in &critical {
        if let Some(k) = c["kappa"].as_f64() {
            ctx.metric(&format!("critical_kappa_psi_{}", c["psi"]), k)?;
        }
    }
    let work = |q: &FrequencyPoint| q.work_per_cycle;
    let power = |q: &FrequencyPoint| q.power;
    let traces = |cs: &[Curve], name: &str, f: fn(&FrequencyPoint) -> f64| -> Vec<ch3::Trace> {
        cs.iter()
            .enumerate()
            .map(|(i, c)| c.trace(format!("{name} = {}", c.value), i, f))
            .collect()
    };
    let dashed = p.psi_pair.get(1).copied();
    let panels = ch3::WorkPower {
        compare_power: traces(&compare, "r3/2π (Hz)", power),
        compare_work: traces(&compare, "r3/2π (Hz)", work),
        gain_work: traces(&gains, "μ", work),
        rate_power: traces(&rates, "r3 (s⁻¹)", power),
        psi_work: traces(&psis, "ψ", work),
        kappa_work: kappas
            .iter()
            .map(|c| {
                let i = p
                    .kappa_values
                    .iter()
                    .position(|k| *k == c.value)
                    .unwrap_or(0);
                let label = format!("κ = {}, ψ = {}", c.value, c.psi);
                (c.trace(label, i, work), Some(c.psi) == dashed)
            })
            .collect(),
    };
    let svg = ch3::fig3_5(panels).map_err(anyhow::Error::msg)?;
    // every curve is sampled at the same frequencies
    let mut cols = vec![Col::f64(
        "f_hz",
        compare[0].pts.iter().map(|q| q.freq_hz).collect(),
    )];
    for (panel, cs) in [
        ("b", &compare),
        ("c_mu", &gains),
        ("c_r3", &rates),
        ("d_psi", &psis),
        ("d_kappa", &kappas),
    ] {
        for c in cs.iter() {
            let tag = format!("{panel}_{}_psi{}", c.value, c.psi);
            cols.push(Col::f64(
                format!("work_{tag}"),
                c.pts.iter().map(work).collect(),
            ));
            cols.push(Col::f64(
                format!("power_{tag}"),
                c.pts.iter().map(power).collect(),
            ));
        }
    }
    figure::publish(
        ctx,
        "Figure 3.5",
        "Work and power of the dSA model against frequency",
        Caption::template(json!({
            "r3_compare_hz": p.r3_compare_hz, "r3": p.r3, "psi": psi, "kappa": kappa, "mu": p.mu,
            "r3_scaled": p.r3_scaled, "psi_values": p.psi_values, "kappa_values": p.kappa_values,
            "psi_pair": p.psi_pair, "bands": bands, "critical": critical,
            "peak_power_hz": compare.iter().map(peak_power_hz).collect::<Vec<_>>(),
        })),
        Source::Analytic {
            equations: "Eq. 3.10, 3.18–3.19".into(),
        },
        &svg,
        cols,
    )
}
