//! The spring bench's calibration (E1.1, Fig 1.3e): each spring's viscous
//! coefficient is fitted to the thesis's structural-model SD; the fit is
//! unique above its lower bound, the observable is what the trials' truth
//! shows, and the Ch1 sweep's rig mounts each spring with its own value;
//! and the Experiment 1 calibration (Ch2) that fits the stiffness drift.
use std::path::{Path, PathBuf};

use springwing_lab::twins::observe;
use springwing_lab::twins::series::Rig;
use springwing_lab::*;

fn protocols() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/protocols")
}

fn bench(profile: Profile) -> Protocol {
    load_protocol(&protocols().join("spring_characterization.toml"), profile).unwrap()
}

fn with_viscous(p: &Protocol, spring: &str, c: f64) -> Protocol {
    let mut q = p.clone();
    q.twin
        .get_mut(&format!("spring_viscous_{spring}"))
        .expect("a per-spring viscous coefficient")
        .value = c;
    q
}

#[test]
fn spring_calibration_meets_its_targets() {
    let p = bench(Profile::Full);
    let c = calibrate(&p).unwrap().expect("a [calibration] table");
    println!("{c:?}");
    assert_eq!(c.targets.len(), 3);
    for t in &c.targets {
        assert!(
            (t.twin / t.thesis - 1.0).abs() < 0.01,
            "{}: twin {} vs thesis {}",
            t.quantity,
            t.twin,
            t.thesis
        );
    }
    // the fitted protocol's viscous-model SD is the twin's prediction: it
    // is computed, finite and far above the structural one (the thesis's
    // reason to prefer the structural model)
    let q = apply_calibration(&p, &c).unwrap();
    for s in ["K1", "K2", "K3"] {
        let v = observe(&q, &format!("viscous_cv_percent_{s}")).unwrap();
        let g = observe(&q, &format!("structural_cv_percent_{s}")).unwrap();
        assert!(
            v.is_finite() && v > 2.0 * g,
            "{s}: viscous {v} vs structural {g}"
        );
    }
}

/// Above the search's lower bound (1e-4 N m s/rad) the structural SD rises
/// strictly with the viscous coefficient for every spring, so each target
/// has one solution there; below it the SD first falls (the Maxwell
/// branches alone make γ fall slightly with frequency).
#[test]
fn structural_spread_rises_with_the_viscous_part_above_the_bound() {
    let p = bench(Profile::Full);
    for s in ["K1", "K2", "K3"] {
        let q = format!("structural_cv_percent_{s}");
        let cv = |c: f64| observe(&with_viscous(&p, s, c), &q).unwrap();
        let mut last = cv(1e-4);
        for k in 1..=20 {
            let c = 1e-4 * 10f64.powf(k as f64 / 10.0);
            let now = cv(c);
            assert!(now > last, "{s}: SD {now} at c = {c} not above {last}");
            last = now;
        }
        assert!(cv(1e-6) > cv(3e-5), "{s}: SD should first fall with c");
    }
}

/// The observable is the spread of the loss factors the trials' truth
/// records (each test draws its own stiffness, so only nearly).
#[test]
fn structural_spread_observable_is_the_trials_truth_spread() {
    let p = bench(Profile::Quick);
    let gammas: Vec<f64> = plan(&p)
        .unwrap()
        .iter()
        .filter(|t| t.id.contains("cyclic"))
        .flat_map(|t| run_trial_with_truth(&p, t, 7).unwrap().1)
        .filter(|v| v.quantity == "loss_factor")
        .map(|v| v.value)
        .collect();
    assert!(gammas.len() >= 3, "{gammas:?}");
    let n = gammas.len() as f64;
    let mean = gammas.iter().sum::<f64>() / n;
    let sd = (gammas.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let from_truth = 100.0 * sd / mean;
    let observed = observe(&p, "structural_cv_percent_K2").unwrap();
    assert!(
        (observed / from_truth - 1.0).abs() < 0.03,
        "observable {observed} vs truth {from_truth}"
    );
    // a spring the design does not mount has no observable
    assert!(observe(&p, "structural_cv_percent_K9").is_err());
}

/// The Ch1 sweep mounts each spring with its own viscous part; a protocol
/// that gives a spring none is rejected when loaded.
#[test]
fn sweep_rig_mounts_each_spring_with_its_own_viscous_part() {
    let p = load_protocol(&protocols().join("ch1_sweep.toml"), Profile::Quick).unwrap();
    let q = with_viscous(&with_viscous(&p, "K3", 1.5e-3), "K2", 2.5e-4);
    let k3 = Rig::new(&q, "K3", 0.632, 10.5e-4, None).unwrap();
    let k2 = Rig::new(&q, "K2", 0.416, 10.5e-4, None).unwrap();
    assert_eq!(k3.spring.c_visc, 1.5e-3);
    assert_eq!(k2.spring.c_visc, 2.5e-4);
    let text = std::fs::read_to_string(protocols().join("ch1_sweep.toml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("ch1_sweep.toml");
    let cut: String = text
        .lines()
        .filter(|l| !l.starts_with("spring_viscous_K2"))
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(&f, cut).unwrap();
    let e = load_protocol(&f, Profile::Quick).unwrap_err();
    assert!(e.to_string().contains("spring_viscous"), "{e}");
}

/// The Experiment 1 calibration meets both its targets: the start-up t̂95
/// slope (Eq 2.26) and the spread of N at goal N = 10 (Table 2.3).
#[test]
fn step_calibration_meets_its_targets() {
    let p = load_protocol(&protocols().join("ch2_step.toml"), Profile::Full).unwrap();
    let c = calibrate(&p).unwrap().expect("a [calibration] table");
    println!("{c:?}");
    for t in &c.targets {
        assert!(
            (t.twin / t.thesis - 1.0).abs() < 0.02,
            "{}: twin {} vs thesis {}",
            t.quantity,
            t.twin,
            t.thesis
        );
    }
}
