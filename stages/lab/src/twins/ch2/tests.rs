use super::*;
use crate::truth::Truth;
use crate::twins::{Ch2FlowDesign, Ch2StepDesign};

#[test]
fn fundamental_of_a_sine_with_offset_and_harmonic() {
    let (rate, f) = (1000.0, 2.0);
    let x: Vec<f64> = (0..2000)
        .map(|i| {
            let t = i as f64 / rate;
            0.7 * (TAU * f * t + 0.3).sin() + 0.05 + 0.02 * (3.0 * TAU * f * t).sin()
        })
        .collect();
    let s = fundamental(&x, rate, f);
    assert!((s.amplitude - 0.7).abs() < 1e-12);
    assert!((s.mean - 0.05).abs() < 1e-12);
    // harmonic alone: RMS 0.02/√2; with the mean: √(0.05² + 0.02²/2)
    assert!((s.rms_about_sine_and_mean - 0.02 / 2f64.sqrt()).abs() < 1e-12);
    assert!((s.rms_about_sine - (0.05f64.powi(2) + 0.0002).sqrt()).abs() < 1e-12);
    let pure: Vec<f64> = (0..1000).map(|i| (TAU * i as f64 / 500.0).sin()).collect();
    assert!(fundamental(&pure, 1000.0, 2.0).nrmse() < 1e-12);
}

#[test]
fn rise_time_of_an_exponential_envelope() {
    // x = (1 − e^(−λt)) sin(ωt): half-stroke peaks near the sine's peaks;
    // the envelope reaches 95 % at −ln(0.05)/λ
    let (rate, f, lam) = (2000.0, 1.0, 0.8);
    let x: Vec<f64> = (0..(20.0 * rate) as usize)
        .map(|i| {
            let t = i as f64 / rate;
            (1.0 - (-lam * t).exp()) * (TAU * f * t).sin()
        })
        .collect();
    let peaks = half_stroke_peaks(&x, rate);
    assert_eq!(peaks.len(), 39);
    let t95 = rise_time(&peaks, 0.0, 0.0, 1.0, 0.95).unwrap();
    let exact = -(0.05f64).ln() / lam;
    // linear between half strokes: within a few percent of a stroke
    assert!((t95 - exact).abs() < 0.05, "{t95} vs {exact}");
    assert!(rise_time(&peaks, 0.0, 0.0, 2.0, 0.95).is_none());
    // a falling envelope
    let fall = [(1.0, 0.8), (2.0, 0.4), (3.0, 0.2)];
    // level 1 + 0.5 (0.2 − 1) = 0.6, halfway from (1, 0.8) to (2, 0.4)
    let t = rise_time(&fall, 0.0, 1.0, 0.2, 0.5).unwrap();
    assert!((t - 1.5).abs() < 1e-12, "{t}");
}

#[test]
fn exp_rise_rate_recovers_an_exact_exponential() {
    let pts: Vec<(f64, f64)> = (1..30)
        .map(|i| {
            let t = 0.1 * i as f64;
            (t, 0.6 * (1.0 - (-1.7 * t).exp()))
        })
        .collect();
    let l = exp_rise_rate(&pts, 0.6).unwrap();
    assert!((l - 1.7).abs() < 1e-7, "{l}");
    assert!(exp_rise_rate(&pts, 0.0).is_none());
    assert!(exp_rise_rate(&[(0.0, 0.1)], 0.6).is_none());
}

/// The truth of a trajectory whose envelope is exactly exponential in
/// both portions is the exponential's own t95, to within what half
/// strokes of a sine can resolve; the crossing agrees with it there.
#[test]
fn step_portions_of_exponential_envelopes() {
    let (rate, f, t_step) = (2000.0, 1.5, 10.0);
    let (a0, a1, l0, l1) = (0.5, 0.75, 1.2, 0.8);
    let x: Vec<f64> = (0..(2.0 * t_step * rate) as usize)
        .map(|i| {
            let t = i as f64 / rate;
            let env = if t < t_step {
                a0 * (1.0 - (-l0 * t).exp())
            } else {
                let a = a0 * (1.0 - (-l0 * t_step).exp());
                a + (a1 - a) * (1.0 - (-l1 * (t - t_step)).exp())
            };
            env * (TAU * f * t).sin()
        })
        .collect();
    let (start, step) = step_portions(&x, rate, f, t_step);
    let want = |l: f64| -(0.05f64).ln() / l * f;
    assert!(
        (start.t95_strokes / want(l0) - 1.0).abs() < 0.02,
        "{start:?}"
    );
    assert!((step.t95_strokes / want(l1) - 1.0).abs() < 0.02, "{step:?}");
    assert!((start.crossing_strokes - want(l0)).abs() < 0.5, "{start:?}");
    assert!((step.crossing_strokes - want(l1)).abs() < 0.5, "{step:?}");
}

/// §2.3.2: "we require the forcing frequency be at the resonant
/// frequency, defined by Eq. A.15", ω_r² = ω_n²/√(1 + 4/N²). Every
/// configuration both Chapter 2 protocols run must be driven there (to
/// the two decimals Table 2.2 prints), with θ0 = I/(ΓN) (to its one).
#[test]
fn every_configuration_is_driven_at_its_series_resonance() {
    for name in ["ch2_step", "ch2_crossflow"] {
        let f = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(format!("../../data/protocols/{name}.toml"));
        let p = crate::load_protocol(&f, crate::Profile::Full).unwrap();
        let (springs, inertias, configs) = if name == "ch2_crossflow" {
            let d: Ch2FlowDesign = p.design().unwrap();
            (d.springs, d.inertias, d.configs)
        } else {
            let d: Ch2StepDesign = p.design().unwrap();
            (d.springs, d.inertias, d.configs)
        };
        let gamma = p.param("drag_coefficient_gamma").unwrap();
        assert_eq!(configs.len(), 10);
        for c in &configs {
            let k = lookup(&p, &springs, &c.spring, "s").unwrap();
            let i = lookup(&p, &inertias, &c.inertia, "i").unwrap();
            let n = f64::from(c.n);
            let f_r = (k / i).sqrt() / (1.0 + 4.0 / (n * n)).powf(0.25) / TAU;
            assert!(
                (f_r - c.frequency_hz).abs() < 0.011,
                "{name} N = {n}: {}+{} resonates at {f_r:.3} Hz, driven at {}",
                c.spring,
                c.inertia,
                c.frequency_hz
            );
            // N = 7's printed 36.8° is N = 6.93 (Table 2.3: 6.9)
            let theta0 = (i / (gamma * n)).to_degrees();
            let tol = if c.n == 7 { 0.5 } else { 0.15 };
            assert!(
                (theta0 - c.amplitude_deg).abs() < tol,
                "{name} N = {n}: θ0 {theta0:.2}"
            );
        }
    }
}

/// The Experiment 1 observables parse their configuration and refuse
/// what they do not know.
#[test]
fn step_observables() {
    let f =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/protocols/ch2_step.toml");
    let p = crate::load_protocol(&f, crate::Profile::Full).unwrap();
    let (start, step) = step_pair(&p, 2).unwrap();
    assert_eq!(
        step_observe(&p, "t95_start_strokes_N2").unwrap(),
        start.t95_strokes
    );
    assert_eq!(
        step_observe(&p, "t95_step_strokes_N2").unwrap(),
        step.t95_strokes
    );
    // a low-N system is at full amplitude within a few strokes
    assert!(
        start.t95_strokes > 0.0 && start.t95_strokes < 3.0,
        "{start:?}"
    );
    assert!(step_observe(&p, "t95_start_strokes_N11").is_err());
    assert!(step_observe(&p, "rise").is_err());
}

/// The linearised spread of N is the spread the twin's own trial draws
/// give: a Monte Carlo of repeats (each rig drawn as a trial draws it,
/// the nominal E2.0 input kept) at N = 10 agrees with it, it grows with
/// the stiffness CV in proportion when the stiffness draw dominates, and
/// it vanishes without draws.
#[test]
fn spread_of_n_is_the_spread_of_the_trial_draws() {
    let f =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/protocols/ch2_step.toml");
    let p = crate::load_protocol(&f, crate::Profile::Full).unwrap();
    let sd = step_sd_n(&p, 10).unwrap();
    assert_eq!(step_observe(&p, "sd_n_start_N10").unwrap(), sd);
    let d: Ch2StepDesign = p.design().unwrap();
    let (c, _, phi0) =
        nominal(&p, &d.configs, &d.springs, &d.inertias, &d.calibration, 10).unwrap();
    let k_s = lookup(&p, &d.springs, &c.spring, "k").unwrap();
    let i_t = lookup(&p, &d.inertias, &c.inertia, "i").unwrap();
    let gamma = p.param("drag_coefficient_gamma").unwrap();
    let f_hz = c.frequency_hz;
    let rate = p.rate_hz(f_hz).unwrap();
    let drive = series::Drive {
        phi0,
        f_hz,
        step: None,
        jet: false,
    };
    let mut rng = crate::rng::Rng::from_seed(11);
    let ns: Vec<f64> = (0..24)
        .map(|_| {
            let rig = series::Rig::new(&p, &c.spring, k_s, i_t, Some(&mut rng)).unwrap();
            let o = series::simulate(&rig, &drive, d.periods_before / f_hz, rate, None);
            i_t / (gamma * series::steady_amplitude(&o, rate, f_hz, 5.0))
        })
        .collect();
    let m = ns.iter().sum::<f64>() / ns.len() as f64;
    let mc = (ns.iter().map(|n| (n - m).powi(2)).sum::<f64>() / (ns.len() - 1) as f64).sqrt();
    // 24 repeats estimate an SD to about ±15 % (1 SD)
    assert!(
        (mc / sd - 1.0).abs() < 0.45,
        "Monte Carlo {mc} vs linearised {sd}"
    );
    let with = |key: &str, v: f64| {
        let mut q = p.clone();
        q.twin.get_mut(key).unwrap().value = v;
        q
    };
    let cv = p.param("trial_stiffness_cv").unwrap();
    let twice = step_sd_n(&with("trial_stiffness_cv", 2.0 * cv), 10).unwrap();
    assert!((twice / sd - 2.0).abs() < 0.05, "{twice} vs 2 x {sd}");
    let none = with("trial_stiffness_cv", 0.0);
    let none = with_all(
        &none,
        &[("trial_viscosity_cv", 0.0), ("trial_friction_cv", 0.0)],
    );
    assert_eq!(step_sd_n(&none, 10).unwrap(), 0.0);
    assert!(step_observe(&p, "sd_n_start_N11").is_err());
}

fn with_all(p: &Protocol, values: &[(&str, f64)]) -> Protocol {
    let mut q = p.clone();
    for (k, v) in values {
        q.twin.get_mut(*k).unwrap().value = *v;
    }
    q
}

/// The start-up slope observable is the least-squares line through the
/// configurations' own noise-free (N, t̂95), computed here independently
/// from two configurations (a line through two points is exact), and the
/// higher-N system takes longer (§2.4.1).
#[test]
fn startup_slope_is_the_line_through_the_configurations() {
    let f =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/protocols/ch2_step.toml");
    let mut p = crate::load_protocol(&f, crate::Profile::Full).unwrap();
    let mut d: Ch2StepDesign = p.design().unwrap();
    d.n_values = vec![2, 8];
    p.design.insert(
        "n_values".into(),
        toml::Value::Array(vec![toml::Value::Integer(2), toml::Value::Integer(8)]),
    );
    let gamma = p.param("drag_coefficient_gamma").unwrap();
    let point = |n: u32| {
        let c = d.configs.iter().find(|c| c.n == n).unwrap();
        let i = lookup(&p, &d.inertias, &c.inertia, "i").unwrap();
        let (start, _) = step_pair(&p, n).unwrap();
        (i / (gamma * start.amplitude), start.t95_strokes)
    };
    let (a, b) = (point(2), point(8));
    let want = (b.1 - a.1) / (b.0 - a.0);
    let (slope, intercept) = step_startup_line(&p).unwrap();
    assert!(
        (slope - want).abs() < 1e-9 * want.abs(),
        "{slope} vs {want}"
    );
    assert!((intercept - (a.1 - want * a.0)).abs() < 1e-9, "{intercept}");
    assert!(slope > 0.0, "{slope}");
    assert_eq!(step_observe(&p, "t95_start_slope").unwrap(), slope);
    // one configuration has no line
    p.design.insert(
        "n_values".into(),
        toml::Value::Array(vec![toml::Value::Integer(2)]),
    );
    assert!(step_startup_line(&p).is_err());
}

/// The cross-flow error observables are the pump-on steady state's, and
/// removing the mean can only lower the RMS about the fundamental.
#[test]
fn flow_error_observables() {
    let f = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/protocols/ch2_crossflow.toml");
    let p = crate::load_protocol(&f, crate::Profile::Full).unwrap();
    let (off, on) = flow_pair(&p, 2).unwrap();
    let free = flow_observe(&p, "sine_fit_nrmse_free_offset_flow_N2").unwrap();
    let with_mean = flow_observe(&p, "sine_fit_nrmse_flow_N2").unwrap();
    assert_eq!(free, on.nrmse_free_offset());
    assert_eq!(with_mean, on.nrmse());
    assert!(free <= with_mean, "{free} {with_mean}");
    // the jet makes the strokes less sinusoidal than without it
    assert!(free > off.nrmse_free_offset(), "{free} vs {off:?}");
    assert!(flow_observe(&p, "sine_fit_nrmse_free_offset_flow_N11").is_err());
}

#[test]
fn flow_ratios_pair_pump_states() {
    let v = vec![
        Truth::new("amplitude_rad", "N01_off_r1", 0.5),
        Truth::new("amplitude_rad", "N01_on_r1", 0.4),
        Truth::new("amplitude_rad", "N02_on_r1", 0.4),
    ];
    let r = flow_ratios(&v);
    assert_eq!(r, vec![Truth::new("relative_amplitude", "N01_r1", 0.8)]);
}
