//! Chapter 1–2 simulation benchmarks (`cargo bench -p springwing-simulation --bench ch12`).
//! Prints seconds per simulation and whole-sweep times; no assertions.

use springwing_simulation::spring_wing::sweep::{
    Ch1Grid, NondimFigureGrid, ch1_resonances, ch1_sweep, ch1_sweep_for_each, efficiency_map,
    linear_fit, resonance_efficiency, run_ch1_point, sum_sq_difference,
};
use springwing_simulation::spring_wing::{Arrangement, NondimOptions};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

fn main() {
    let quick = std::env::args().any(|a| a == "--quick")
        || std::env::var_os("SPRINGWING_BENCH_QUICK").is_some();
    let threads = rayon::current_num_threads();
    println!("ch12 benchmarks ({threads} rayon threads)");

    // One Ch1 simulation (30 s of a 2.9 Hz drive at the thesis tolerances).
    let grid = Ch1Grid::thesis_3249();
    let idx = (0..grid.len())
        .find(|&i| {
            let p = grid.point(i);
            p.spring_index == 1
                && p.inertia_index == 0
                && (p.wing.motor_amplitude.to_degrees() - 31.0).abs() < 1e-9
                && (p.wing.frequency - 2.9).abs() < 1e-9
        })
        .unwrap();
    let reps = if quick { 5 } else { 50 };
    let mut times = vec![];
    let mut steps = 0;
    for _ in 0..reps {
        let t = Instant::now();
        let r = run_ch1_point(&grid, idx);
        times.push(t.elapsed().as_secs_f64());
        steps = r.steps;
    }
    times.sort_by(f64::total_cmp);
    println!(
        "ch1 single simulation (K2, I=10.5e-4, 31 deg, 2.9 Hz, 30 s): median {:.3e} s, {steps} steps",
        times[times.len() / 2]
    );

    for (name, g) in [
        ("ch1 sweep thesis_3249", Ch1Grid::thesis_3249()),
        ("ch1 sweep printed_1944", Ch1Grid::printed_1944()),
        ("ch1 sweep quick", Ch1Grid::quick()),
    ] {
        if quick && name != "ch1 sweep quick" {
            continue;
        }
        let n = AtomicUsize::new(0);
        let steps = AtomicUsize::new(0);
        let t = Instant::now();
        ch1_sweep_for_each(&g, |r| {
            n.fetch_add(1, Ordering::Relaxed);
            steps.fetch_add(r.steps, Ordering::Relaxed);
        });
        let dt = t.elapsed().as_secs_f64();
        let n = n.into_inner();
        println!(
            "{name}: {n} simulations in {dt:.3} s ({:.3e} s per simulation wall, {} steps total)",
            dt / n as f64,
            steps.into_inner()
        );
    }

    // Eq 1.24 from the simulated sweep (not timed).
    let g = if quick {
        Ch1Grid::quick()
    } else {
        Ch1Grid::thesis_3249()
    };
    let recs = ch1_sweep(&g);
    let res = ch1_resonances(&g, &recs);
    let n: Vec<f64> = res.iter().map(|r| r.weis_fogh).collect();
    for (label, q) in [
        (
            "half maximum",
            res.iter().map(|r| r.quality_factor).collect::<Vec<f64>>(),
        ),
        (
            "upper half maximum x2",
            res.iter().map(|r| r.quality_factor_upper).collect(),
        ),
        (
            "half power",
            res.iter().map(|r| r.quality_factor_half_power).collect(),
        ),
    ] {
        let nq: Vec<f64> = n
            .iter()
            .zip(&q)
            .filter(|(_, q)| q.is_finite())
            .map(|(n, _)| *n)
            .collect();
        if let Some((c1, c2, m)) = linear_fit(&n, &q) {
            let nmin = nq.iter().cloned().fold(f64::INFINITY, f64::min);
            let nmax = nq.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            println!(
                "eq1.24 from simulation ({label}): Q = {c1:.4} N + {c2:.4} over {m} of {} resonances (N {nmin:.2}..{nmax:.2}); thesis 0.18 N + 1.11",
                res.len()
            );
        }
    }
    let worst = res
        .iter()
        .map(|r| {
            (r.resonant_frequency_hz - r.closed_form_frequency_hz).abs()
                / r.closed_form_frequency_hz
        })
        .fold(0.0f64, f64::max);
    println!("simulated vs Eq A.15 resonance frequency: max relative difference {worst:.4}");

    let opts = NondimOptions::default();
    let fg = if quick {
        NondimFigureGrid::quick()
    } else {
        NondimFigureGrid::full()
    };
    let t = Instant::now();
    let (mut pts, mut bad) = (0, 0);
    for &g in &fg.map_gammas {
        let m = efficiency_map(Arrangement::Series, &fg.map_n, &fg.map_khat, g, &opts);
        pts += m.len();
        bad += m.iter().filter(|r| !r.converged).count();
    }
    println!(
        "fig1.10a maps: {} x {} x {} = {pts} points in {:.3} s ({bad} not converged)",
        fg.map_gammas.len(),
        fg.map_n.len(),
        fg.map_khat.len(),
        t.elapsed().as_secs_f64()
    );
    let t = Instant::now();
    let r = resonance_efficiency(&fg.curve_n, &fg.curve_gammas, &opts);
    println!(
        "fig1.10b resonance curves: {} points in {:.3} s",
        r.len(),
        t.elapsed().as_secs_f64()
    );
    for (g, ssd, n) in sum_sq_difference(&r) {
        println!(
            "fig1.10c gamma {g:.2}: sum sq (eta_series - eta_parallel) = {ssd:.4e} over {n} N"
        );
    }
}
