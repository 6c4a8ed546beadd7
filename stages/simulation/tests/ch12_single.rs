//! One-off simulations (`springwing simulate`): every model runs with its
//! defaults, `--set` values change the result as the physics says, and bad
//! input is refused with a useful message.
use springwing_simulation::async_wing::AsyncWingParams;
use springwing_simulation::oscillator::LinearOscillator;
use springwing_simulation::single::{SimulateError, models, simulate};
use springwing_simulation::spring_wing::parallel_efficiency;

fn sets(kv: &[(&str, &str)]) -> Vec<(String, String)> {
    kv.iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

#[test]
fn every_model_runs_with_its_defaults() {
    let all = models();
    assert_eq!(all.len(), 8);
    for m in &all {
        let run = simulate(m.name, &[], false).unwrap_or_else(|e| panic!("{}: {e}", m.name));
        let s = &run.summary;
        eprintln!(
            "{}: A={:.4} f={:?} ψ={:?} G={:?} P={:?} ok={}",
            m.name, s.amplitude, s.frequency_hz, s.phase, s.kinematic_gain, s.power, s.ok
        );
        assert!(s.ok, "{}: {s:?}", m.name);
        assert!(s.amplitude.is_finite() && s.amplitude > 0.0, "{}", m.name);
        let f = s.frequency_hz.expect("oscillates");
        assert!(f.is_finite() && f > 0.0, "{}", m.name);
        for x in [
            s.phase,
            s.kinematic_gain,
            s.power,
            s.efficiency,
            s.weis_fogh,
        ]
        .into_iter()
        .flatten()
        {
            assert!(x.is_finite(), "{}: {s:?}", m.name);
        }
        assert!(run.trajectory.is_none());
        // Every documented parameter appears in the effective parameters with
        // its default.
        for p in &m.parameters {
            assert_eq!(run.parameters[&p.name], p.default, "{}.{}", m.name, p.name);
        }
        serde_json::to_string(&run).unwrap();
    }
}

#[test]
fn linear_oscillator_matches_its_closed_form() {
    // Default: ω_n = 2π, Q = 2, forced at resonance for unit amplitude.
    let run = simulate("linear-oscillator", &[], false).unwrap();
    assert!(
        (run.summary.amplitude - 1.0).abs() < 1e-6,
        "{:?}",
        run.summary
    );
    assert!((run.summary.phase.unwrap() + std::f64::consts::FRAC_PI_2).abs() < 1e-6);
    // Dynamic amplification = Q at resonance.
    assert!((run.summary.kinematic_gain.unwrap() - 2.0).abs() < 1e-5);
    // Off resonance with another Q: Eq 2.12–2.13.
    let run = simulate(
        "linear-oscillator",
        &sets(&[("q", "5"), ("omega", "4.0"), ("f_m", "3")]),
        false,
    )
    .unwrap();
    let o = LinearOscillator {
        q: 5.0,
        omega: 4.0,
        f_m: 3.0,
        ..LinearOscillator::default()
    };
    assert!(
        (run.summary.amplitude - o.steady_amplitude()).abs() < 1e-6 * o.steady_amplitude(),
        "{} vs {}",
        run.summary.amplitude,
        o.steady_amplitude()
    );
    assert!((run.summary.phase.unwrap() + o.steady_phase()).abs() < 1e-6);
    assert!((run.summary.frequency_hz.unwrap() - 4.0 / (2.0 * std::f64::consts::PI)).abs() < 1e-12);
    assert_eq!(run.parameters["q"], 5.0);
    // Power balance: mean input power = damping dissipation (ω_n/Q)⟨x'²⟩.
    let c = o.omega_n / o.q;
    let v = o.steady_amplitude() * o.omega;
    assert!((run.summary.power.unwrap() - 0.5 * c * v * v).abs() < 1e-6 * c * v * v);
}

#[test]
fn spring_wing_settings_change_the_result_as_the_physics_says() {
    // Series wing: larger motor amplitude → larger wing amplitude but lower
    // kinematic gain (quadratic drag, Fig 1.5).
    let a = simulate("series-wing", &[], false).unwrap().summary;
    let b = simulate("series-wing", &sets(&[("motor_amplitude", "1.0")]), false)
        .unwrap()
        .summary;
    assert!(b.amplitude > a.amplitude);
    assert!(b.kinematic_gain.unwrap() < a.kinematic_gain.unwrap());
    // Parallel wing at its natural frequency with structural damping: Eq 1.30.
    let p = simulate("parallel-wing", &sets(&[("loss_factor", "0.1")]), false)
        .unwrap()
        .summary;
    let eta = parallel_efficiency(p.weis_fogh.unwrap(), 0.1);
    assert!((p.efficiency.unwrap() - eta).abs() < 0.02, "{p:?} vs {eta}");
    assert!(p.kinematic_gain.is_none());
    // Non-dimensional: the drive is iterated to unit amplitude in either
    // arrangement, names case-insensitive.
    for arr in ["series", "Parallel"] {
        let n = simulate(
            "nondim_wing",
            &sets(&[("arrangement", arr), ("n", "2")]),
            false,
        )
        .unwrap();
        assert!(
            (n.summary.amplitude - 1.0).abs() < 1e-3,
            "{arr}: {:?}",
            n.summary
        );
        assert!((n.summary.weis_fogh.unwrap() - 2.0).abs() < 1e-2);
    }
}

#[test]
fn self_excited_models_respond_to_their_parameters() {
    // Below the Hopf boundary (Eq 3.31) the asynchronous wing does not
    // oscillate.
    let mut p = AsyncWingParams::bumblebee();
    p.r3 = 4.0 * p.omega_n();
    p.mu = 5.0; // below the Eq 3.31 value 15.8
    assert!(p.growth_rate() < 0.0 && p.hopf_mu() > p.mu);
    let r3 = p.r3.to_string();
    let r = simulate("async-wing", &sets(&[("r3", &r3), ("mu", "5")]), false).unwrap();
    assert_eq!(r.parameters["r3"], p.r3);
    assert!(r.summary.frequency_hz.is_none(), "{:?}", r.summary);
    assert!(r.summary.amplitude < 1e-3);
    // Fully synchronous Ch4 hawkmoth (K_r = 1) beats at f_s.
    let r = simulate("hybrid-hawkmoth", &sets(&[("k_r", "1")]), false).unwrap();
    assert!(
        (r.summary.frequency_hz.unwrap() - 25.0).abs() < 0.1,
        "{:?}",
        r.summary
    );
    let r = simulate(
        "hybrid-hawkmoth",
        &sets(&[("freq_sync", "20"), ("k_r", "1")]),
        false,
    )
    .unwrap();
    assert!(
        (r.summary.frequency_hz.unwrap() - 20.0).abs() < 0.1,
        "{:?}",
        r.summary
    );
}

#[test]
fn trajectories_have_named_columns_of_equal_length() {
    for m in models() {
        let run = simulate(m.name, &[], true).unwrap();
        let tr = run.trajectory.expect("trajectory kept");
        assert_eq!(tr.columns[0].0, "t", "{}", m.name);
        assert!(tr.len() > 100, "{}", m.name);
        for (name, c) in &tr.columns {
            assert_eq!(c.len(), tr.len(), "{}.{name}", m.name);
            assert!(c.iter().all(|v| v.is_finite()), "{}.{name}", m.name);
        }
        let t = tr.column("t").unwrap();
        assert!(t.windows(2).all(|w| w[1] > w[0]), "{}", m.name);
    }
}

#[test]
fn bad_input_is_refused_with_the_choices() {
    match simulate("no-such-model", &[], false) {
        Err(e @ SimulateError::UnknownModel { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("series-wing") && msg.contains("hybrid-robobee"),
                "{msg}"
            );
        }
        other => panic!("{other:?}"),
    }
    match simulate("series-wing", &sets(&[("stifness", "0.4")]), false) {
        Err(e @ SimulateError::UnknownParameter { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("stifness") && msg.contains("stiffness") && msg.contains("duration"),
                "{msg}"
            );
        }
        other => panic!("{other:?}"),
    }
    for (model, key, value) in [
        ("series-wing", "inertia", "heavy"),
        ("series-wing", "frequency", "true"),
        ("nondim-wing", "arrangement", "diagonal"),
        ("nondim-wing", "cycles", "2.5"),
        ("linear-oscillator", "q", "-1"),
        ("async-wing", "mu", "lots"),
        ("hybrid-robobee", "duration", "0"),
        ("series-wing", "frequency", "nan"),
    ] {
        match simulate(model, &sets(&[(key, value)]), false) {
            Err(e @ SimulateError::BadValue { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains(key) && msg.contains(value), "{msg}");
            }
            other => panic!("{model} {key}={value}: {other:?}"),
        }
    }
}
