//! The robobee transitions' calibration (E4.5, App D.1.6): the fitted
//! experimenter's gains reach the declared targets on the noise-free twin,
//! and a noisy trial at those gains flaps as the calibration says.
use std::path::Path;

use springwing_lab::twins::observe;
use springwing_lab::*;

fn calibrated() -> (Protocol, Calibrated) {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/protocols/robobee_transitions.toml");
    let p = load_protocol(&path, Profile::Full).unwrap();
    let c = calibrate(&p).unwrap().expect("a [calibration] table");
    (apply_calibration(&p, &c).unwrap(), c)
}

#[test]
fn robobee_calibration_meets_its_targets_and_the_trials_follow() {
    let (p, c) = calibrated();
    println!("{c:?}");
    for t in &c.targets {
        assert!(
            (t.twin / t.thesis - 1.0).abs() < 0.02,
            "{}: twin {} vs {}",
            t.quantity,
            t.twin,
            t.thesis
        );
    }
    let f_a = observe(&p, "free_f_hz").unwrap();
    // the dSA term only stiffens the wing: f_a above f_n = 90.1 Hz (Table D.3)
    assert!(f_a > 90.1, "f_a = {f_a}");
    // a noisy trial's fully asynchronous phase flaps near the free amplitude
    let plans = plan(&p).unwrap();
    let t = plans
        .iter()
        .find(|t| t.id == "fs100")
        .expect("the f_s = 100 Hz trial");
    let (_, truth) = run_trial_with_truth(&p, t, 20230601).unwrap();
    let pp = truth
        .iter()
        .find(|v| v.quantity == "pp_deg")
        .expect("it oscillates in the asynchronous phase")
        .value;
    println!("f_a {f_a:.1} Hz, asynchronous phase of fs100: {pp:.1} deg");
    assert!((pp / 50.0 - 1.0).abs() < 0.1, "{pp}");
}

#[test]
fn robobee_observables_are_named() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/protocols/robobee_transitions.toml");
    let p = load_protocol(&path, Profile::Full).unwrap();
    let e = observe(&p, "sync_pp_deg").unwrap_err();
    assert!(e.to_string().contains("sync_over_free_pp"), "{e}");
}
