//! Chapter 2 linear spring-mass-damper: Eq 2.18 against simulated rise times,
//! Eq 2.20 bias against a simulated flow, Fig 2.2 data.

use springwing_simulation::ode::{Dopri5Options, Tolerances, dopri5_uniform};
use springwing_simulation::oscillator::{
    FIG2_2C_P, LinearOscillator, StepResponseSpec, fit_rise_time, rise_time, rise_time_curves,
    rise_time_normalized, step_response,
};
use std::f64::consts::PI;

fn simulate(osc: &LinearOscillator, periods: f64, spp: usize) -> (Vec<f64>, Vec<f64>) {
    let tn = osc.natural_period();
    let n = (periods * spp as f64) as usize;
    let (mut t, mut x) = (vec![], vec![]);
    dopri5_uniform(
        osc,
        0.0,
        tn / spp as f64,
        n,
        &[0.0, 0.0],
        &Dopri5Options::new(Tolerances::new(1e-10, 1e-10)),
        |tt, y| {
            t.push(tt);
            x.push(y[0]);
        },
    )
    .unwrap();
    (t, x)
}

#[test]
fn simulated_t95_matches_eq_2_18() {
    for q in [2.0, 4.0, 8.0, 16.0] {
        let mut osc = LinearOscillator::at_resonance(2.0 * PI * 1.5, q, 0.0);
        osc.f_m = osc.forcing_for_amplitude(45f64.to_radians());
        let (t, x) = simulate(&osc, 8.0 * q, 400);
        let fit = fit_rise_time(&t, &x, osc.steady_amplitude(), 0.95, 1e-3).unwrap();
        let t95_hat = fit.t_p / osc.natural_period();
        let closed = rise_time_normalized(q, 0.95);
        eprintln!(
            "Q={q}: simulated t̂95 = {t95_hat:.4} ({} peaks), Eq 2.18 = {closed:.4}, λ = {:.5} vs ω_n/2Q = {:.5}",
            fit.n_peaks,
            fit.lambda,
            osc.decay_rate()
        );
        // Start from rest at ω = ω_n: the peak envelope is 1 − e^{−λt} up to
        // the beat between ω_d and ω_n and the (λ/ω_d) sin term, an O(1/Q²)
        // effect. Observed: −8.6 % (Q = 2), −2.1 % (4), −0.5 % (8), −0.13 % (16).
        let tol = 0.5 / (q * q);
        assert!((t95_hat - closed).abs() < tol * closed, "Q={q}");
        assert!((fit.t_p - rise_time(q, 0.95, osc.omega_n)).abs() < tol * fit.t_p);
    }
}

#[test]
fn crossflow_bias_matches_eq_2_20() {
    for q in [1.0, 4.0] {
        let mut osc = LinearOscillator::at_resonance(2.0 * PI, q, 0.0);
        osc.f_m = osc.forcing_for_amplitude(1.0);
        osc.flow = 0.3;
        let (_, x) = simulate(&osc, 40.0 * q.max(1.0), 200);
        // Mean over the last 10 whole periods.
        let tail = &x[x.len() - 1 - 2000..x.len() - 1];
        let mean = tail.iter().sum::<f64>() / tail.len() as f64;
        eprintln!(
            "Q={q}: simulated bias {mean:.6}, Eq 2.20 {:.6}",
            osc.flow_bias()
        );
        assert!((mean - osc.flow_bias()).abs() < 1e-6);
        assert!((osc.flow_bias() - 0.3 / (q * 2.0 * PI)).abs() < 1e-15);
    }
}

#[test]
fn closed_form_matches_simulation_for_step_response() {
    let spec = StepResponseSpec::fig2_2(2.0);
    let r = step_response(&spec);
    assert_eq!(r.t.len(), 4001);
    // Before the step the closed form equals a simulation from rest.
    let mut osc = LinearOscillator::at_resonance(spec.omega_n, spec.q, 0.0);
    osc.f_m = osc.forcing_for_amplitude(spec.amp1_deg);
    let (_, x) = simulate(&osc, 20.0, 100);
    for i in (0..2000).step_by(37) {
        assert!((x[i] - r.x_deg[i]).abs() < 1e-6, "i={i}");
    }
    // Final amplitudes 45° and 90° reached.
    let max1 = r.x_deg[1500..2000]
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let max2 = r.x_deg[3500..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(
        (max1 - 45.0).abs() < 0.1 && (max2 - 90.0).abs() < 0.1,
        "{max1} {max2}"
    );
    // Higher Q rises more slowly (Fig 2.2a vs b).
    let r8 = step_response(&StepResponseSpec::fig2_2(8.0));
    let first_above = |r: &springwing_simulation::oscillator::StepResponse| {
        r.t.iter()
            .zip(&r.x_deg)
            .find(|(_, x)| x.abs() > 0.9 * 45.0)
            .map(|(t, _)| *t)
            .unwrap()
    };
    assert!(first_above(&r8) > first_above(&r));
    let curves = rise_time_curves(&[1.0, 2.0, 4.0, 8.0], &FIG2_2C_P);
    assert_eq!(curves.len(), 3);
    assert!((curves[1].t_hat[3] - 0.9536 * 8.0).abs() < 1e-3);
}
