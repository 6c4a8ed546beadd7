//! Chapter 1 spring-wing models: closed forms, energy balance, consistency of
//! the dimensional and non-dimensional forms, reference trajectories.

use springwing_simulation::ode::{Dopri5Options, Tolerances};
use springwing_simulation::spring_wing::sweep::{
    Ch1Grid, ch1_sweep, ch1_sweep_for_each, efficiency_map, resonance_efficiency, sum_sq_difference,
};
use springwing_simulation::spring_wing::{
    Arrangement, GAMMA_DRAG, NondimOptions, NondimWing, ParallelWing, SeriesWing, SteadyOptions,
    parallel_efficiency, series_resonance_khat, solve_unit_amplitude, steady_state, trajectory,
};
use std::f64::consts::PI;
use std::sync::Mutex;

#[test]
fn parallel_efficiency_at_resonance_matches_eq_1_30() {
    let opts = NondimOptions::default();
    for &n in &[1.0, 3.0, 8.0] {
        for &g in &[0.0, 0.1, 0.3] {
            let r = solve_unit_amplitude(Arrangement::Parallel, n, 1.0, g, &opts).unwrap();
            let closed = parallel_efficiency(n, g);
            let eta = r.steady.efficiency;
            eprintln!(
                "parallel N={n} γ={g}: η_sim={eta:.5} Eq1.30={closed:.5} (iter {}, amp {:.6})",
                r.iterations, r.steady.amplitude
            );
            assert!(r.converged);
            // The simulated wing motion is not exactly sinusoidal (quadratic
            // drag), Eq 1.30 assumes it is: agreement to 1 %.
            assert!(
                (eta - closed).abs() < 0.01 * closed,
                "N={n} γ={g}: {eta} vs {closed}"
            );
        }
    }
}

#[test]
fn series_undamped_resonance_is_fully_efficient() {
    // §1.5.3: γ = 0 → η = 1 along K̂ = √(1 + 4/N²).
    let opts = NondimOptions::default();
    for &n in &[1.0, 2.0, 5.0, 10.0] {
        let kh = series_resonance_khat(n);
        let r = solve_unit_amplitude(Arrangement::Series, n, kh, 0.0, &opts).unwrap();
        eprintln!("series N={n} K̂={kh:.4}: η={:.5}", r.steady.efficiency);
        assert!(r.converged);
        assert!(r.steady.efficiency > 0.98, "N={n}: {}", r.steady.efficiency);
    }
    // Off the resonance line the series wing loses efficiency.
    let r = solve_unit_amplitude(Arrangement::Series, 5.0, 0.6, 0.0, &opts).unwrap();
    assert!(r.steady.efficiency < 0.8, "{}", r.steady.efficiency);
}

#[test]
fn energy_balance_over_steady_cycles() {
    // Input work = aerodynamic + damping work (+ stored-energy drift ≈ 0).
    let mut w = SeriesWing::ch1(0.416, 10.5e-4, 31.0, 2.9);
    w.loss_factor = 0.1;
    let mut o = SteadyOptions::for_duration(w.frequency, 30.0, 10.0);
    o.ode = Dopri5Options::new(Tolerances::new(1e-9, 1e-9));
    let s = steady_state(&w, &[0.0, 0.0], &o).unwrap();
    eprintln!(
        "series energy: W_in={:.6e} W_aero={:.6e} W_damp={:.6e} drift={:.2e} residual={:.2e} η={:.4}",
        s.work_input, s.work_aero, s.work_damping, s.energy_drift, s.energy_residual, s.efficiency
    );
    assert!(s.energy_residual.abs() < 1e-4, "{}", s.energy_residual);
    assert!(s.work_damping > 0.0 && s.work_aero > 0.0);

    // At the thesis tolerances the balance still holds to ~1e-3.
    let o2 = SteadyOptions::for_duration(w.frequency, 30.0, 10.0);
    let s2 = steady_state(&w, &[0.0, 0.0], &o2).unwrap();
    eprintln!(
        "series energy at THESIS tolerances: residual={:.2e}",
        s2.energy_residual
    );
    assert!(s2.energy_residual.abs() < 5e-3, "{}", s2.energy_residual);

    let p = ParallelWing {
        inertia: 15.9e-4,
        stiffness: 0.416,
        drag: GAMMA_DRAG,
        loss_factor: 0.2,
        torque_amplitude: 0.01,
        frequency: 2.5,
    };
    let mut op = SteadyOptions::for_duration(p.frequency, 30.0, 10.0);
    op.ode = Dopri5Options::new(Tolerances::new(1e-9, 1e-9));
    let sp = steady_state(&p, &[0.0, 0.0], &op).unwrap();
    eprintln!(
        "parallel energy: residual={:.2e} η={:.4}",
        sp.energy_residual, sp.efficiency
    );
    assert!(sp.energy_residual.abs() < 1e-4);
}

#[test]
fn dimensional_and_nondimensional_series_agree() {
    // Simulate the dimensional wing, read off θ_o, then run Eq 1.11 with
    // N = I/(Γθ_o), K̂ = k/(Iω²), â = φ0/θ_o: unit amplitude, same η and phase.
    let mut w = SeriesWing::ch1(0.163, 23.2e-4, 22.0, 1.3);
    w.loss_factor = 0.15;
    let mut o = SteadyOptions::for_duration(w.frequency, 60.0, 15.0);
    o.ode = Dopri5Options::new(Tolerances::new(1e-10, 1e-10));
    let s = steady_state(&w, &[0.0, 0.0], &o).unwrap();
    let nd = NondimWing {
        arrangement: Arrangement::Series,
        n: s.weis_fogh,
        khat: s.reduced_stiffness,
        gamma: w.loss_factor,
        drive: w.motor_amplitude / s.amplitude,
    };
    let mut on = SteadyOptions::nondim();
    on.total_cycles = o.total_cycles;
    on.measure_cycles = o.measure_cycles;
    on.ode = o.ode;
    let sn = steady_state(&nd, &[0.0, 0.0], &on).unwrap();
    eprintln!(
        "dimensional: θo={:.5} rad η={:.6} ψ={:.6}; nondim: amp={:.6} η={:.6} ψ={:.6}",
        s.amplitude, s.efficiency, s.phase, sn.amplitude, sn.efficiency, sn.phase
    );
    assert!((sn.amplitude - 1.0).abs() < 1e-6);
    assert!((sn.efficiency - s.efficiency).abs() < 1e-6);
    assert!((sn.phase - s.phase).abs() < 1e-6);
}

#[test]
fn resonance_sweep_and_map_shapes() {
    let opts = NondimOptions::default();
    let ns = [1.0, 4.0, 8.0];
    let recs = resonance_efficiency(&ns, &[0.0, 0.1, 0.2], &opts);
    assert_eq!(recs.len(), 9);
    // η decreases with N for γ > 0, and with γ at fixed N.
    for g in [0.1, 0.2] {
        let e: Vec<f64> = recs
            .iter()
            .filter(|r| r.gamma == g)
            .map(|r| r.efficiency)
            .collect();
        eprintln!("series on resonance γ={g}: {e:?}");
        assert!(e[0] > e[1] && e[1] > e[2]);
    }
    let ssd = sum_sq_difference(&recs);
    eprintln!("Σ(η_s − η_p)²: {ssd:?}");
    assert_eq!(ssd.len(), 3);
    let map = efficiency_map(
        Arrangement::Series,
        &[2.0, 6.0],
        &[0.8, 1.2, 1.6],
        0.1,
        &opts,
    );
    assert_eq!(map.len(), 6);
    assert!(
        map.iter()
            .all(|r| r.converged && r.efficiency > 0.0 && r.efficiency <= 1.0)
    );
    // At γ = 0, η ≈ 1 on a band around K̂ = √(1 + 4/N²) (flat ridge); with
    // structural damping the ridge moves to stiffer springs than the undamped
    // resonance (the dashed lines of Fig 1.10a).
    let ks: Vec<f64> = (0..17).map(|i| 0.9 + 0.1 * i as f64).collect();
    for (g, ns) in [(0.0, [2.0, 4.0]), (0.2, [4.0, 7.0])] {
        let m = efficiency_map(Arrangement::Series, &ns, &ks, g, &opts);
        for (n, k, e) in springwing_simulation::spring_wing::sweep::efficiency_ridge(&m, ks.len()) {
            eprintln!(
                "γ={g} ridge: N={n} K̂={k:.3} (Eq 1.25: {:.3}) η={e:.4}",
                series_resonance_khat(n)
            );
            if g == 0.0 {
                assert!(e > 0.99);
            } else {
                assert!(k > series_resonance_khat(n) + 0.2, "N={n}: {k}");
            }
        }
    }
}

#[test]
fn ch1_sweep_streams_and_collects_identically() {
    let mut g = Ch1Grid::quick();
    g.springs.truncate(1);
    g.inertias.truncate(2);
    g.frequencies_hz = vec![1.5, 2.5];
    let all = ch1_sweep(&g);
    assert_eq!(all.len(), g.len());
    assert!(all.iter().all(|r| r.ok));
    let got = Mutex::new(vec![]);
    ch1_sweep_for_each(&g, |r| got.lock().unwrap().push(r));
    let mut got = got.into_inner().unwrap();
    got.sort_by_key(|r| r.index);
    assert_eq!(got, all);
    // G_K > 1 near resonance at low amplitude, and the thesis trend: gain falls
    // as motor amplitude rises.
    let r10 = all
        .iter()
        .find(|r| r.inertia_index == 1 && r.motor_amplitude_deg == 10.0 && r.frequency_hz == 1.5)
        .unwrap();
    let r64 = all
        .iter()
        .find(|r| r.inertia_index == 1 && r.motor_amplitude_deg == 64.0 && r.frequency_hz == 1.5)
        .unwrap();
    assert!(r10.gain > r64.gain, "{} {}", r10.gain, r64.gain);
}

/// Reference values at t = 1, 2, 5 s of the Ch1 series wing (K2, 10.5e-4,
/// φ0 = 31°, f = 2.9 Hz, γ = 0, rest start) from scipy's solve_ivp (DOP853,
/// rtol = atol = 1e-13). At the thesis tolerances the deviation is ~1e-4 rad.
#[test]
fn series_reference_trajectory() {
    let w = SeriesWing::ch1(0.416, 10.5e-4, 31.0, 2.9);
    let tr = trajectory(
        &w,
        &[0.0, 0.0],
        0.001,
        5000,
        &Dopri5Options::new(Tolerances::THESIS),
    )
    .unwrap();
    let at = |t: f64| tr.wing_angle[(t / 0.001).round() as usize];
    let got = [at(1.0), at(2.0), at(5.0)];
    eprintln!("series reference: {got:?}");
    let reference = SERIES_REF;
    for (g, r) in got.iter().zip(reference) {
        assert!((g - r).abs() < 5e-4, "{got:?} vs {reference:?}");
    }
    // Tight tolerances reproduce the reference to 1e-7.
    let tight = trajectory(
        &w,
        &[0.0, 0.0],
        0.001,
        5000,
        &Dopri5Options::new(Tolerances::new(1e-11, 1e-11)),
    )
    .unwrap();
    for (t, r) in [1.0, 2.0, 5.0].iter().zip(SERIES_REF) {
        let g = tight.wing_angle[(t / 0.001f64).round() as usize];
        assert!((g - r).abs() < 1e-7, "t={t}: {g} vs {r}");
    }
    assert!((tr.drive[250] - 31f64.to_radians() * (2.0 * PI * 2.9 * 0.25).sin()).abs() < 1e-12);
}

const SERIES_REF: [f64; 3] = [-0.7764678196, -0.4362666704, 0.8465946088];

#[test]
fn parallel_reference_trajectory() {
    let p = ParallelWing {
        inertia: 15.9e-4,
        stiffness: 0.416,
        drag: GAMMA_DRAG,
        loss_factor: 0.1,
        torque_amplitude: 0.02,
        frequency: 2.5,
    };
    let tr = trajectory(
        &p,
        &[0.0, 0.0],
        0.001,
        5000,
        &Dopri5Options::new(Tolerances::THESIS),
    )
    .unwrap();
    let at = |t: f64| tr.wing_angle[(t / 0.001).round() as usize];
    let got = [at(1.0), at(2.0), at(5.0)];
    eprintln!("parallel reference: {got:?}");
    for (g, r) in got.iter().zip(PARALLEL_REF) {
        assert!((g - r).abs() < 5e-4, "{got:?} vs {PARALLEL_REF:?}");
    }
    let tight = trajectory(
        &p,
        &[0.0, 0.0],
        0.001,
        5000,
        &Dopri5Options::new(Tolerances::new(1e-11, 1e-11)),
    )
    .unwrap();
    for (t, r) in [1.0, 2.0, 5.0].iter().zip(PARALLEL_REF) {
        let g = tight.wing_angle[(t / 0.001f64).round() as usize];
        assert!((g - r).abs() < 1e-7, "t={t}: {g} vs {r}");
    }
}

const PARALLEL_REF: [f64; 3] = [0.1922707661, -0.2085438045, 0.2089815724];

#[test]
fn ch1_resonances_follow_the_thesis_trends() {
    use springwing_simulation::spring_wing::natural_frequency_hz;
    use springwing_simulation::spring_wing::sweep::ch1_resonances;
    let mut g = Ch1Grid::thesis_3249();
    g.springs = vec![0.416];
    g.inertias = vec![10.5e-4];
    g.amplitudes_deg = vec![10.0, 31.0, 64.0];
    g.duration_s = 20.0;
    g.window_s = 5.0;
    let recs = ch1_sweep(&g);
    let res = ch1_resonances(&g, &recs);
    assert_eq!(res.len(), 3);
    let fnat = natural_frequency_hz(0.416, 10.5e-4);
    for r in &res {
        eprintln!(
            "φ0={} f_r={:.3} (A.15 line {:.3}, f_n {fnat:.3}) G={:.3} N={:.2} K̂={:.3} η={:.3}",
            r.motor_amplitude_deg,
            r.resonant_frequency_hz,
            r.closed_form_frequency_hz,
            r.peak_gain,
            r.weis_fogh,
            r.reduced_stiffness,
            r.efficiency
        );
        assert!(r.resonant_frequency_hz < fnat);
        // The gain peak lies above Bennett's power-based resonance (Eq A.15).
        assert!(r.resonant_frequency_hz > r.closed_form_frequency_hz);
        // η ≈ 1 at resonance without structural damping.
        assert!(r.efficiency > 0.97);
    }
    // Resonant frequency and peak gain fall as motor amplitude rises (Fig 1.5).
    assert!(res[0].resonant_frequency_hz > res[1].resonant_frequency_hz);
    assert!(res[1].resonant_frequency_hz > res[2].resonant_frequency_hz);
    assert!(res[0].peak_gain > res[1].peak_gain && res[1].peak_gain > res[2].peak_gain);
}

#[test]
fn dimensional_parallel_at_natural_frequency_matches_eq_1_30() {
    // Dimensional Eq 1.7 driven at ω = ω_n (K̂ = 1): N follows from the
    // emergent amplitude, so no drive iteration is needed.
    use springwing_simulation::spring_wing::natural_frequency_hz;
    for (t0, gamma) in [(0.02, 0.1), (0.06, 0.2), (0.15, 0.3)] {
        let p = ParallelWing {
            inertia: 15.9e-4,
            stiffness: 0.416,
            drag: GAMMA_DRAG,
            loss_factor: gamma,
            torque_amplitude: t0,
            frequency: natural_frequency_hz(0.416, 15.9e-4),
        };
        let mut o = SteadyOptions::for_duration(p.frequency, 40.0, 10.0);
        o.ode = Dopri5Options::new(Tolerances::new(1e-9, 1e-9));
        let s = steady_state(&p, &[0.0, 0.0], &o).unwrap();
        let closed = parallel_efficiency(s.weis_fogh, gamma);
        eprintln!(
            "parallel T0={t0} γ={gamma}: N={:.3} K̂={:.4} η={:.5} Eq1.30={closed:.5}",
            s.weis_fogh, s.reduced_stiffness, s.efficiency
        );
        assert!((s.reduced_stiffness - 1.0).abs() < 1e-12);
        assert!((s.efficiency - closed).abs() < 0.01 * closed);
    }
}

#[test]
fn table_2_2_startups_rise_time_grows_with_n() {
    use springwing_simulation::spring_wing::startup::{startup, table_2_2, table_2_2_spec};
    use springwing_simulation::spring_wing::sweep::linear_fit;
    let (mut ns, mut ts) = (vec![], vec![]);
    for r in table_2_2()
        .iter()
        .filter(|r| [1.0, 3.0, 5.0, 8.0, 10.0].contains(&r.n))
    {
        let mut spec = table_2_2_spec(r, 0.0).unwrap();
        spec.samples_per_period = 200;
        let res = startup(&spec).unwrap();
        eprintln!(
            "N={} ({}+{} {:.2} Hz): φ0={:.2}°, start θ0={:.2}° N={:.2} t̂95={:.2} (direct {:.2}) strokes; step θ0={:.2}° N={:.2} t̂95={:.2}",
            r.n,
            r.spring,
            r.inertia,
            r.frequency_hz,
            spec.wing.motor_amplitude.to_degrees(),
            res.start.theta0.to_degrees(),
            res.start.weis_fogh,
            res.start.t95_strokes,
            res.start.t95_direct_strokes,
            res.step.theta0.to_degrees(),
            res.step.weis_fogh,
            res.step.t95_strokes
        );
        // The calibration reaches the Table 2.2 amplitude within 15 periods.
        assert!((res.start.theta0.to_degrees() - r.amplitude_deg).abs() < 0.02 * r.amplitude_deg);
        assert!(res.step.weis_fogh < res.start.weis_fogh);
        assert!(res.start.t95_direct_strokes.is_finite());
        if r.n == 1.0 {
            // "N = 1 or 2 reach full amplitude within a single wingstroke".
            assert!(res.start.t95_direct_strokes < 1.5);
        }
        if res.start.t95_strokes.is_finite() {
            ns.push(res.start.weis_fogh);
            ts.push(res.start.t95_strokes);
        }
    }
    let (c1, c2, _) = linear_fit(&ns, &ts).unwrap();
    eprintln!(
        "simulated start-up t̂95 = {c1:.3} N + {c2:.3} (experiment 0.486 N − 0.243; linear theory 0.95 Q)"
    );
    assert!(c1 > 0.1, "{c1}");
}
