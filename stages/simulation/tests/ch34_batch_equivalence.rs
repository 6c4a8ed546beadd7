//! The lock-step batch integrator and its lean analysis window against an
//! independent path: one cell at a time with the full trajectory recorded
//! at every step, whose last `window` fraction is fed sample by sample into
//! an `analysis::Window` and summarised there.
use springwing_simulation::synch_asynch::analysis::Window;
use springwing_simulation::synch_asynch::model::*;
use springwing_simulation::synch_asynch::run::*;
use springwing_simulation::synch_asynch::sweep::*;
use springwing_simulation::synch_asynch::*;

/// Asynchronous gain tuned by `tune_async_gain` (as in ch34_synch_asynch.rs).
const TUNED_GAIN: f64 = 0.103368643590339;

/// The Fig 4.3 runs: 10 s at 10 kHz, thesis options otherwise.
fn fig43_options() -> SimOptions {
    SimOptions {
        duration: 10.0,
        ..SimOptions::thesis()
    }
}

/// Summary of one cell from its full trajectory, without the batch window.
fn reference(model: &HybridModel, opt: &SimOptions) -> SteadyState {
    let keep = Keep {
        trajectory_every: 1,
        spectrum_max_hz: None,
    };
    let tr = simulate(model, opt, &keep).trajectory.expect("trajectory");
    let n = opt.steps();
    // the analysis window is the last `window` fraction of the n + 1 samples
    let n_win = ((opt.window * n as f64) as usize).clamp(2, n + 1);
    let start = n + 1 - n_win;
    let ok = tr.t.len() == n + 1 && tr.phi.iter().chain(&tr.phi_dot).all(|v| v.is_finite());
    let mut w = Window::with_capacity(n_win, opt.dt);
    for i in start..tr.t.len() {
        w.push(
            tr.t[i],
            tr.phi[i],
            tr.phi_dot[i],
            tr.force[i],
            tr.async_force[i],
        );
    }
    w.summarize(model, opt, ok)
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a == b || (a - b).abs() <= rel * a.abs().max(b.abs())
}

fn assert_same(what: &str, a: &SteadyState, b: &SteadyState) {
    let rel = 1e-9;
    let fields = [
        ("k_r", a.k_r, b.k_r),
        ("t0_over_tn", a.t0_over_tn, b.t0_over_tn),
        ("r3", a.r3, b.r3),
        ("t0", a.t0, b.t0),
        ("frequency_hz", a.frequency_hz, b.frequency_hz),
        (
            "frequency_refined_hz",
            a.frequency_refined_hz,
            b.frequency_refined_hz,
        ),
        ("f_over_fs", a.f_over_fs, b.f_over_fs),
        ("amplitude_pp_deg", a.amplitude_pp_deg, b.amplitude_pp_deg),
        ("amplitude_sd_deg", a.amplitude_sd_deg, b.amplitude_sd_deg),
        ("range_pp_deg", a.range_pp_deg, b.range_pp_deg),
        ("power_w", a.power_w, b.power_w),
        ("power_held_w", a.power_held_w, b.power_held_w),
        ("aero_power_w", a.aero_power_w, b.aero_power_w),
        (
            "max_async_force_n",
            a.max_async_force_n,
            b.max_async_force_n,
        ),
        (
            "fft_peak_amplitude",
            a.fft_peak_amplitude,
            b.fft_peak_amplitude,
        ),
    ];
    for (name, x, y) in fields {
        assert!(close(x, y, rel), "{what}: {name} {x} vs {y}");
    }
    assert_eq!(a.n_strokes, b.n_strokes, "{what}: n_strokes");
    assert_eq!(a.power_cycles, b.power_cycles, "{what}: power_cycles");
    assert_eq!(a.ok, b.ok, "{what}: ok");
}

/// A sweep (rows of one t0/T_n in lock-step batches sharing one kernel and
/// one sine) against the one-cell trajectory path, over the Fig 4.3 ranges:
/// K_r = 0 with no wingbeat at short t0, entrained (synchronous) cells,
/// asynchronous and mixed ones.
#[test]
fn sweep_cells_match_trajectory_analysis() {
    let base = HybridModel::hawkmoth(0.5, 0.2, TUNED_GAIN);
    let opt = fig43_options();
    let grid = HybridGrid {
        k_r: (0.0, 1.0),
        n_kr: 10,
        t0_over_tn: (0.01, 1.0),
        n_t0: 3,
        t0_spacing: Spacing::Log,
    };
    let cells = sweep(&base, &grid, &opt);
    assert_eq!(cells.len(), grid.len());
    let mut kinds = [0usize; 3]; // no wingbeat, entrained, not entrained
    for (idx, s) in cells.iter().enumerate() {
        let (j, i) = (idx / grid.n_kr, idx % grid.n_kr);
        let m = base.with_point(grid.k_r_at(i), grid.t0_at(j));
        let r = reference(&m, &opt);
        assert_same(&format!("cell ({i}, {j})"), s, &r);
        assert!(s.ok);
        if s.amplitude_pp_deg < 1e-6 {
            kinds[0] += 1;
        } else if (s.f_over_fs - 1.0).abs() < 1e-3 {
            kinds[1] += 1;
        } else {
            kinds[2] += 1;
        }
    }
    // the handful covers all three behaviours
    assert!(kinds.iter().all(|&k| k > 0), "{kinds:?}");
}

/// One batch of unrelated cells (different kernels, one different f_s, one
/// run that diverges) — the per-lane filter and per-lane sine path — and
/// batches padded to the lane width, against one-cell trajectory runs.
#[test]
fn mixed_batch_matches_trajectory_analysis() {
    let base = HybridModel::hawkmoth(0.5, 0.2, TUNED_GAIN);
    let opt = fig43_options();
    let mut off_freq = base.with_point(0.8, 0.5);
    off_freq.forcing.freq_sync = 27.0;
    // the gain the reference FIR normalisation (DC gain ≈ f_sample) would
    // need, applied to unit-DC-gain taps: the run blows up
    let mut diverging = base.with_point(0.0, 0.01);
    diverging.forcing.async_gain = TUNED_GAIN * 1e4;
    let models = vec![
        base.with_point(0.0, 0.01),    // no wingbeat
        base.with_point(0.128, 0.041), // mixed
        base.with_point(0.103, 0.307), // asynchronous, irregular strokes
        base.with_point(0.0, 0.5),     // purely asynchronous
        base.with_point(0.69, 0.215),  // entrained
        base.with_point(1.0, 0.066),   // purely synchronous
        off_freq,
        diverging,
    ];
    let refs: Vec<SteadyState> = models.iter().map(|m| reference(m, &opt)).collect();
    assert!(!refs[7].ok, "the strong-gain cell should diverge");
    assert!(refs[..7].iter().all(|r| r.ok));
    let batch = simulate_batch(&models, &opt, &Keep::default());
    for (k, (b, r)) in batch.iter().zip(&refs).enumerate() {
        assert_same(&format!("mixed batch lane {k}"), &b.summary, r);
    }
    // smaller batches (padded lanes) and another order
    for take in [1, 2, 3, 5] {
        let sub: Vec<HybridModel> = models.iter().rev().take(take).cloned().collect();
        let out = simulate_batch(&sub, &opt, &Keep::default());
        assert_eq!(out.len(), take);
        for (k, o) in out.iter().enumerate() {
            assert_same(
                &format!("batch of {take}, lane {k}"),
                &o.summary,
                &refs[models.len() - 1 - k],
            );
        }
    }
}

/// Trajectories and spectra kept by a batch equal those of one-cell runs,
/// for every integrator and dSA form.
#[test]
fn batch_trajectories_and_spectra_match_single_runs() {
    use springwing_simulation::ode::FixedMethod;
    let base = HybridModel::hawkmoth(0.5, 0.2, TUNED_GAIN);
    let models: Vec<HybridModel> = (0..5)
        .map(|i| base.with_point(i as f64 / 4.0, 0.3))
        .collect();
    let keep = Keep {
        trajectory_every: 3,
        spectrum_max_hz: Some(100.0),
    };
    for method in [FixedMethod::Euler, FixedMethod::Ode3, FixedMethod::Rk4] {
        for dsa in [
            DsaImpl::Recursive,
            DsaImpl::RecursiveUntruncated,
            DsaImpl::Fir,
        ] {
            for velocity in [VelocityInput::Exact, VelocityInput::BackwardDifference] {
                let opt = SimOptions {
                    duration: 0.6,
                    method,
                    dsa,
                    velocity,
                    ..SimOptions::thesis()
                };
                let batch = simulate_batch(&models, &opt, &keep);
                for (m, b) in models.iter().zip(&batch) {
                    let one = simulate(m, &opt, &keep);
                    let what = format!("{method:?} {dsa:?} {velocity:?}");
                    assert_eq!(b.trajectory, one.trajectory, "{what}");
                    assert_eq!(b.spectrum, one.spectrum, "{what}");
                    assert_eq!(b.fir_taps, one.fir_taps, "{what}");
                    assert_same(&what, &b.summary, &one.summary);
                    let tr = b.trajectory.as_ref().unwrap();
                    assert_eq!(tr.t.len(), opt.steps() / 3 + 1);
                }
            }
        }
    }
}
