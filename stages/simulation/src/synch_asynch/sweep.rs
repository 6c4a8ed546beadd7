//! K_r × t0/T_n sweeps (Fig 4.3b–c, 4.5, D.7, D.8), parallel, streaming.

use super::analysis::{Spectrum, SteadyState};
use super::model::{HybridModel, SimOptions};
use super::run::{Keep, MAX_BATCH, simulate, simulate_batch};
use rayon::prelude::*;
use serde::Serialize;

/// Spacing of the t0/T_n axis.
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
pub enum Spacing {
    Linear,
    /// Logarithmic (the public code: logspace(−2, 0, n)·T_n).
    Log,
}

/// Grid over K_r (linear, inclusive) and t0/T_n (inclusive).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct HybridGrid {
    pub k_r: (f64, f64),
    pub n_kr: usize,
    pub t0_over_tn: (f64, f64),
    pub n_t0: usize,
    pub t0_spacing: Spacing,
}

impl HybridGrid {
    /// §D.1.4 ranges: K_r 0–1, t0/T_n 0.01–1 (log), `n` × `n` (paper: 100).
    pub fn thesis(n: usize) -> Self {
        Self {
            k_r: (0.0, 1.0),
            n_kr: n,
            t0_over_tn: (0.01, 1.0),
            n_t0: n,
            t0_spacing: Spacing::Log,
        }
    }
    pub fn k_r_at(&self, i: usize) -> f64 {
        if self.n_kr < 2 {
            return self.k_r.0;
        }
        self.k_r.0 + (self.k_r.1 - self.k_r.0) * i as f64 / (self.n_kr - 1) as f64
    }
    pub fn t0_at(&self, j: usize) -> f64 {
        if self.n_t0 < 2 {
            return self.t0_over_tn.0;
        }
        let x = j as f64 / (self.n_t0 - 1) as f64;
        let (a, b) = self.t0_over_tn;
        match self.t0_spacing {
            Spacing::Linear => a + (b - a) * x,
            Spacing::Log => a * (b / a).powf(x),
        }
    }
    pub fn len(&self) -> usize {
        self.n_kr * self.n_t0
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Batches of up to [`MAX_BATCH`] consecutive cells (same t0/T_n row).
fn batches(grid: &HybridGrid) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for j in 0..grid.n_t0 {
        let mut i = 0;
        while i < grid.n_kr {
            let len = MAX_BATCH.min(grid.n_kr - i);
            out.push((j * grid.n_kr + i, len));
            i += len;
        }
    }
    out
}

fn run_batch(
    base: &HybridModel,
    grid: &HybridGrid,
    opt: &SimOptions,
    first: usize,
    len: usize,
) -> Vec<SteadyState> {
    let models: Vec<HybridModel> = (first..first + len)
        .map(|c| {
            let (j, i) = (c / grid.n_kr, c % grid.n_kr);
            base.with_point(grid.k_r_at(i), grid.t0_at(j))
        })
        .collect();
    simulate_batch(&models, opt, &Keep::default())
        .into_iter()
        .map(|r| r.summary)
        .collect()
}

/// Run every cell (ordered t0-major: index = j·n_kr + i) and keep only the
/// summaries. Cells of a row are advanced in lock-step batches
/// ([`simulate_batch`]; results identical to one-by-one runs).
pub fn sweep(base: &HybridModel, grid: &HybridGrid, opt: &SimOptions) -> Vec<SteadyState> {
    batches(grid)
        .into_par_iter()
        .flat_map_iter(|(first, len)| run_batch(base, grid, opt, first, len))
        .collect()
}

/// Streaming variant: `sink(index, summary)` is called once per finished
/// cell (any order, from worker threads); nothing is retained.
pub fn sweep_for_each(
    base: &HybridModel,
    grid: &HybridGrid,
    opt: &SimOptions,
    sink: impl Fn(usize, SteadyState) + Sync,
) {
    batches(grid).into_par_iter().for_each(|(first, len)| {
        for (k, s) in run_batch(base, grid, opt, first, len)
            .into_iter()
            .enumerate()
        {
            sink(first + k, s);
        }
    });
}

/// One row of Fig 4.5 right: spectra along K_r at a fixed t0/T_n.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct SpectrumRow {
    pub t0_over_tn: f64,
    pub k_r: Vec<f64>,
    pub spectra: Vec<Spectrum>,
}

/// Spectra (0..`fmax_hz`) at `n_kr` K_r values for each t0/T_n in `rows`.
pub fn spectrum_rows(
    base: &HybridModel,
    rows: &[f64],
    n_kr: usize,
    fmax_hz: f64,
    opt: &SimOptions,
) -> Vec<SpectrumRow> {
    let g = HybridGrid {
        k_r: (0.0, 1.0),
        n_kr,
        t0_over_tn: (0.01, 1.0),
        n_t0: 1,
        t0_spacing: Spacing::Linear,
    };
    rows.iter()
        .map(|&t0| {
            let spectra: Vec<Spectrum> = (0..n_kr)
                .into_par_iter()
                .map(|i| {
                    let m = base.with_point(g.k_r_at(i), t0);
                    let keep = Keep {
                        trajectory_every: 0,
                        spectrum_max_hz: Some(fmax_hz),
                    };
                    simulate(&m, opt, &keep)
                        .spectrum
                        .expect("spectrum requested")
                })
                .collect();
            SpectrumRow {
                t0_over_tn: t0,
                k_r: (0..n_kr).map(|i| g.k_r_at(i)).collect(),
                spectra,
            }
        })
        .collect()
}

/// t0/T_n values of the six Fig 4.5 rows in the public code's spectrum
/// figures (file names spectrum_0p02 … spectrum_0p792); the thesis does not
/// list them.
pub const FIG4_5_ROWS_REFERENCE: [f64; 6] = [0.02, 0.107, 0.129, 0.272, 0.433, 0.792];
