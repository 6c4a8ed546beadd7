//! Ch3 asynchronous spring-wing: Hopf boundary, eigenvalues, reference run.
use springwing_simulation::async_wing::*;

#[test]
fn characteristic_polynomial_matches_jacobian() {
    let mut p = AsyncWingParams::bumblebee();
    for &(r, mu) in &[(0.5, -20.0), (2.55, 175.0), (4.0, 10.0)] {
        p.r3 = r * p.omega_n();
        p.mu = mu;
        let cp = poly::char_poly(&p.jacobian());
        let eq = p.characteristic_polynomial();
        for i in 0..5 {
            let scale = eq[i].abs().max(1.0);
            assert!(
                (cp[i] - eq[i]).abs() < 1e-9 * scale,
                "coef {i}: {} vs {}",
                cp[i],
                eq[i]
            );
        }
        // roots really are roots
        for z in p.eigenvalues() {
            let v = eq
                .iter()
                .fold(realfft::num_complex::Complex64::new(0.0, 0.0), |acc, &c| {
                    acc * z + c
                });
            assert!(v.norm() < 1e-6 * eq[4].abs(), "{v}");
        }
    }
}

#[test]
fn eq3_31_is_the_eigenvalue_boundary() {
    let base = AsyncWingParams::bumblebee();
    let wn = base.omega_n();
    for &r in &[0.3, 1.0, 2.0, 2.55, 3.5, 4.0, 5.0] {
        let mut p = base;
        p.r3 = r * wn;
        p.mu = p.hopf_mu();
        // on the boundary: a pair of eigenvalues on the imaginary axis at ω = √κ r3
        let ev = p.eigenvalues();
        let on_axis = ev.iter().filter(|z| z.re.abs() < 1e-6 * wn).count();
        assert!(on_axis >= 2, "r = {r}: {ev:?}");
        let w = ev.iter().map(|z| z.im.abs()).fold(0.0, f64::max);
        let crit = ev
            .iter()
            .filter(|z| z.re.abs() < 1e-6 * wn)
            .map(|z| z.im.abs())
            .fold(0.0, f64::max);
        assert!(
            (crit - p.kappa.sqrt() * p.r3).abs() < 1e-6 * wn,
            "r = {r}: {crit} {w}"
        );
        // crossing the boundary: more μ destabilises when r3 ≠ ω_n/√κ
        let dmu = 0.5;
        let mut hi = p;
        hi.mu += dmu;
        let mut lo = p;
        lo.mu -= dmu;
        // crossing the boundary changes the sign of the growth rate; above
        // r3* larger μ destabilises, below r3* smaller (more negative) μ does
        let (gh, gl) = (hi.growth_rate(), lo.growth_rate());
        assert!(gh * gl < 0.0, "r = {r}: {gh} {gl}");
        assert_eq!(gh > 0.0, r > 1.0 / p.kappa.sqrt(), "r = {r}");
    }
    // μ̂ = 0 (Eq 3.30) boundary: eigenvalues ±iω_n
    let mut p = base;
    p.mu = 0.0;
    p.r3 = 2.0 * wn;
    assert!(
        p.eigenvalues()
            .iter()
            .any(|z| z.re.abs() < 1e-9 * wn && (z.im.abs() - wn).abs() < 1e-6 * wn)
    );
    // intercepts Eq 3.32 and the μ̂ of the headline (§X.5: 1.96e6)
    let (r3s, muh) = base.hopf_intercepts();
    assert!((r3s / wn - 10f64.sqrt()).abs() < 1e-12);
    assert!((muh * base.ilt2() + 26.40).abs() < 0.01);
    assert!((base.mu_hat() - 1.9596e6).abs() < 1e3);
}

#[test]
fn headline_bumblebee_point() {
    // §3.2.7: 140° peak-to-peak at 180 Hz for r3 = 2.55 ω_n, μ = 175.
    let p = AsyncWingParams::bumblebee();
    let lc = simulate_limit_cycle(&p, &LimitCycleSettings::default());
    assert!(lc.ok);
    assert!((lc.amplitude_pp_deg - 140.0).abs() < 3.0, "{lc:?}");
    assert!((lc.frequency_hz.unwrap() - 180.0).abs() < 2.0, "{lc:?}");
    assert!((lc.amplitude_ratio - 1.0).abs() < 1e-3 && lc.steady);
    // fixed reference values of this implementation
    assert!(
        (lc.amplitude_pp_deg - 138.2406).abs() < 2e-3,
        "{}",
        lc.amplitude_pp_deg
    );
    assert!(
        (lc.frequency_hz.unwrap() - 180.0764).abs() < 2e-3,
        "{:?}",
        lc.frequency_hz
    );
}

#[test]
fn stationary_below_boundary() {
    let mut p = AsyncWingParams::bumblebee();
    p.r3 = 4.0 * p.omega_n();
    p.mu = 5.0; // below the Eq 3.31 value 15.8
    let lc = simulate_limit_cycle(&p, &LimitCycleSettings::default());
    assert!(
        lc.frequency_hz.is_none() && lc.amplitude_pp_deg == 0.0 && !lc.steady,
        "{lc:?}"
    );
}

#[test]
fn small_sweep_runs() {
    let p = AsyncWingParams::bumblebee();
    let g = Fig37Grid::thesis(3);
    let s = LimitCycleSettings {
        periods: 60.0,
        ..Default::default()
    };
    let cells = sweep_fig37(&p, &g, &s);
    assert_eq!(cells.len(), 9);
    assert!(cells.iter().all(|c| c.ok));
    // r3 = 0: the muscle has no gain, the wing decays
    assert!(!cells[0].steady && cells[0].amplitude_ratio < 1.0);
    assert!(cells[8].steady, "{:?}", cells[8]);
    let b = hopf_boundary(&p, &[0.0, 10f64.sqrt()]);
    assert!(b[1].mu.abs() < 1e-9);
}

#[test]
fn table_3_1_transmission_follows_from_stroke_and_strain() {
    // §3.2.7: 140° = 2.443 rad over 0.02 × 4 mm = 80 µm (figures.md: 30 543)
    let t = transmission_from_stroke(140.0, 0.02, 4e-3);
    assert!((t - 30543.0).abs() < 1.0, "{t}");
    // twice the strain, half the ratio; Table 3.1 rounds it to 30 500
    assert!((transmission_from_stroke(140.0, 0.04, 4e-3) - t / 2.0).abs() < 1e-9);
    assert!((t - AsyncWingParams::bumblebee().transmission).abs() / t < 0.002);
}

#[test]
fn an_unstable_cell_decays_onto_a_limit_cycle_smaller_than_its_start() {
    // r3 = 3 ω_n, μ = 0.8: just above Eq 3.31 (the linearisation grows), the
    // limit cycle (under 1° peak-to-peak) is far below the 0.1 rad start, so
    // the first run still decays at its end; from 100 × smaller it grows.
    let mut p = AsyncWingParams::bumblebee();
    p.r3 = 3.0 * p.omega_n();
    p.mu = 0.8;
    assert!(p.growth_rate() > 0.0);
    let s = LimitCycleSettings::default();
    let lc = simulate_from_both_sides(&p, &s);
    assert!(lc.ok && lc.amplitude_ratio < 0.99, "{lc:?}");
    assert!(lc.ratio_from_small > 1.0, "{lc:?}");
    // below the boundary (Eq 3.31: 15.8 at r3 = 4 ω_n) both runs decay
    p.r3 = 4.0 * p.omega_n();
    p.mu = 5.0;
    assert!(p.growth_rate() < 0.0);
    let lc = simulate_from_both_sides(&p, &s);
    assert!(!(lc.ratio_from_small > 1.0), "{lc:?}");
}
