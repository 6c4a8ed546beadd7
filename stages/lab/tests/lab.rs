use std::path::{Path, PathBuf};

use springwing_ingest::{RawData, read_log};
use springwing_lab::*;

fn protocols() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/protocols")
}

#[test]
fn all_protocols_load_in_both_profiles() {
    for prof in [Profile::Full, Profile::Quick] {
        let ps = load_all(&protocols(), prof).unwrap();
        assert!(ps.len() >= 4);
        for p in &ps {
            let n = plan(p).unwrap().len();
            println!("{} {}: {} trials", p.experiment.id, prof.name(), n);
            if prof == Profile::Quick {
                // small, but the Ch1 sweep needs a few whole resonance curves
                assert!(n <= 32, "{} quick has {n} trials", p.experiment.id);
            }
        }
    }
    let ch1 = load_protocol(&protocols().join("ch1_sweep.toml"), Profile::Full).unwrap();
    assert_eq!(plan(&ch1).unwrap().len(), 3249);
}

fn with_text(name: &str, edit: impl Fn(String) -> String) -> Result<Protocol, ProtocolError> {
    let text = std::fs::read_to_string(protocols().join(name)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join(name);
    std::fs::write(&f, edit(text)).unwrap();
    load_protocol(&f, Profile::Quick)
}

#[test]
fn unknown_and_missing_keys_name_file_and_key() {
    let e = with_text("ch1_sweep.toml", |t| {
        t.replace("duration_s = 30.0", "duration_s = 30.0\nduraton = 1")
    })
    .unwrap_err();
    assert!(e.to_string().contains("ch1_sweep.toml"), "{e}");
    assert!(e.to_string().contains("duraton"), "{e}");
    // the line named is the offending key's own line, with its column
    let text = std::fs::read_to_string(protocols().join("ch1_sweep.toml")).unwrap();
    let line = text
        .lines()
        .position(|l| l.contains("duration_s = 30.0"))
        .unwrap()
        + 2;
    assert!(
        e.to_string().contains(&format!("line {line}, column 1")),
        "{e}"
    );
    let e = with_text("ch1_sweep.toml", |t| {
        t.replace("rate_hz = 1000.0", "rate_hz = 1000.0\nrate = 3")
    })
    .unwrap_err();
    assert!(e.to_string().contains("rate"), "{e}");
    let e = with_text("ch1_sweep.toml", |t| {
        t.lines()
            .filter(|l| !l.starts_with("wake_lag"))
            .collect::<Vec<_>>()
            .join("\n")
    })
    .unwrap_err();
    assert_eq!(e.key, "twin.wake_lag", "{e}");
    let e = with_text("ch1_sweep.toml", |t| {
        t.replace("wake_lag = {", "wake_lagg = {")
    })
    .unwrap_err();
    assert!(e.key.contains("wake_lag"), "{e}");
    let e = with_text("ch1_sweep.toml", |t| {
        t.replace("why = \"water at ~20 C\"", "")
    })
    .unwrap_err();
    assert_eq!(e.key, "twin.water_viscosity", "{e}");
    let e = with_text("ch1_sweep.toml", |t| {
        t.replace("[quick]\n", "[quick]\nbogus = 2\n")
    })
    .unwrap_err();
    assert_eq!(e.key, "quick.bogus", "{e}");
}

#[test]
fn quick_profile_writes_readable_deterministic_logs() {
    let dir = tempfile::tempdir().unwrap();
    let seed = 20230601;
    for p in load_all(&protocols(), Profile::Quick).unwrap() {
        let files = run_protocol(&p, seed, dir.path(), &|_| {}).unwrap();
        assert_eq!(files.len(), plan(&p).unwrap().len());
        for f in &files {
            let t = read_log(&f.path).unwrap();
            assert_eq!(t.experiment, p.experiment.id);
            assert_eq!(t.param_u64("twin_seed").unwrap(), seed);
            for c in &p.logging.channels {
                let ch = t.channel(c).unwrap();
                assert!(ch.len() > 100);
                assert!(ch.time_ns.windows(2).all(|w| w[0] < w[1]));
            }
        }
        // one trial run alone (other order, other thread) gives the same log
        let plans = plan(&p).unwrap();
        let last = plans.last().unwrap();
        let alone = run_trial(&p, last, seed).unwrap();
        let back = springwing_ingest::read_raw(&files.last().unwrap().path).unwrap();
        assert_eq!(alone, back);
        let other = run_trial(&p, last, seed + 1).unwrap();
        assert_ne!(
            alone.channels, other.channels,
            "another seed gives other noise"
        );
    }
}

fn amp(raw: &springwing_ingest::RawTrial, topic: &str, tail: usize) -> f64 {
    let c = raw.channels.iter().find(|c| c.topic == topic).unwrap();
    let RawData::Encoder {
        counts,
        counts_per_rev,
    } = &c.data
    else {
        panic!()
    };
    let s = &counts[counts.len() - tail..];
    let (lo, hi) = (*s.iter().min().unwrap(), *s.iter().max().unwrap());
    0.5 * (hi - lo) as f64 * 360.0 / *counts_per_rev as f64
}

#[test]
fn series_twin_shows_a_resonance_and_tracks_the_motor() {
    let p = load_protocol(&protocols().join("ch1_sweep.toml"), Profile::Quick).unwrap();
    let plans = plan(&p).unwrap();
    // K2, I1 (10.5e-4): omega_n = sqrt(0.416/1.05e-3) = 19.9 rad/s = 3.2 Hz
    let a = |id: &str| {
        let t = plans.iter().find(|t| t.id == id).unwrap();
        let r = run_trial(&p, t, 1).unwrap();
        (
            amp(&r, "/roboflapper/motor_encoder", 2000),
            amp(&r, "/roboflapper/wing_encoder", 2000),
        )
    };
    let (m1, w1) = a("K2_I1_a25_f1.70");
    let (m2, w2) = a("K2_I1_a25_f2.90");
    println!("f1.7: motor {m1:.2} wing {w1:.2}; f2.9: motor {m2:.2} wing {w2:.2}");
    assert!(
        (m1 - 25.0).abs() < 1.0 && (m2 - 25.0).abs() < 1.0,
        "servo tracks the command"
    );
    assert!(w2 > w1, "gain rises towards resonance");
}

#[test]
fn series_integrator_step_is_converged() {
    use springwing_lab::twins::series::{Drive, Rig, simulate, steady_amplitude};
    let p = load_protocol(&protocols().join("ch1_sweep.toml"), Profile::Quick).unwrap();
    // hardest corner: stiff spring, light wing, large fast stroke
    let mut rig = Rig::new(&p, "K3", 0.632, 10.5e-4, None).unwrap();
    let d = Drive {
        phi0: 64f64.to_radians(),
        f_hz: 4.1,
        step: None,
        jet: false,
    };
    let a = steady_amplitude(&simulate(&rig, &d, 4.0, 1000.0, None), 1000.0, 4.1, 3.0);
    rig.dt = 5e-5;
    let b = steady_amplitude(&simulate(&rig, &d, 4.0, 1000.0, None), 1000.0, 4.1, 3.0);
    println!(
        "amplitude dt=2.5e-4: {:.4} deg, dt=5e-5: {:.4} deg",
        a.to_degrees(),
        b.to_degrees()
    );
    assert!((a - b).abs() / b < 2e-3, "{a} vs {b}");
}

/// A frictionless bearing (Coulomb torque 0) is a rig the series twin can
/// be: its motion stays finite (the bristle rate was 0/0) and is the limit
/// of a vanishing friction, and its truth is finite.
#[test]
fn a_frictionless_series_rig_is_the_limit_of_vanishing_friction() {
    use springwing_lab::twins::series::{Drive, Rig, simulate, steady_amplitude};
    let frictionless = |c: &str| {
        with_text("ch1_sweep.toml", |t| {
            let key = "coulomb_torque = { value = 4e-4,";
            assert!(t.contains(key));
            t.replace(key, &format!("coulomb_torque = {{ value = {c},"))
        })
        .unwrap()
    };
    let d = Drive {
        phi0: 25f64.to_radians(),
        f_hz: 2.9,
        step: None,
        jet: false,
    };
    let amp = |p: &Protocol| {
        let rig = Rig::new(p, "K2", 0.416, 10.5e-4, None).unwrap();
        steady_amplitude(&simulate(&rig, &d, 4.0, 1000.0, None), 1000.0, 2.9, 3.0)
    };
    let (zero, tiny) = (amp(&frictionless("0.0")), amp(&frictionless("1e-9")));
    assert!(
        zero.is_finite() && zero > 0.1,
        "frictionless amplitude {zero}"
    );
    assert!((zero - tiny).abs() < 1e-6 * zero, "{zero} vs {tiny}");
    let p = frictionless("0.0");
    let dir = tempfile::tempdir().unwrap();
    let (_, truth) = run_protocol_with_truth(&p, 1, dir.path(), &|_| {}).unwrap();
    assert!(truth.values.iter().all(|t| t.value.is_finite()));
}

fn tail_amp(raw: &springwing_ingest::RawTrial, n: usize) -> f64 {
    amp(raw, "/roboflapper/wing_encoder", n)
}

#[test]
fn dsa_twin_self_excites_above_a_threshold() {
    let p = load_protocol(&protocols().join("ch3_mu_sweep.toml"), Profile::Full).unwrap();
    let mut amps = Vec::new();
    for t in plan(&p).unwrap() {
        let r = run_trial(&p, &t, 3).unwrap();
        let a = tail_amp(&r, 3000);
        println!("{}: tail amplitude {a:.2} deg", t.id);
        amps.push(a);
    }
    assert!(amps[0] < 1.0, "mu = 1 decays");
    assert!(
        amps[amps.len() - 1] > 10.0,
        "the largest mu (10) oscillates"
    );
}

/// Every quick Ch3/Ch4 torque-rig trial runs and ends with a finite wing
/// motion inside the rig's mechanical range.
#[test]
fn torque_rig_protocols_run_within_the_stroke_range() {
    let p = load_protocol(&protocols().join("ch4_grid.toml"), Profile::Quick).unwrap();
    for t in plan(&p).unwrap() {
        let r = run_trial(&p, &t, 3).unwrap();
        let a = tail_amp(&r, 3000);
        assert!(
            a.is_finite() && a < 360.0,
            "{}: tail amplitude {a} deg",
            t.id
        );
    }
    for name in [
        "ch3_collision.toml",
        "ch3_inertia.toml",
        "ch4_transitions.toml",
        "ch4_entrainment.toml",
    ] {
        let p = load_protocol(&protocols().join(name), Profile::Quick).unwrap();
        for t in plan(&p).unwrap() {
            let r = run_trial(&p, &t, 3).unwrap();
            let a = tail_amp(&r, 2000);
            assert!(
                a.is_finite() && a < 360.0,
                "{name} {}: tail amplitude {a} deg",
                t.id
            );
        }
    }
}

#[test]
fn ergometer_shows_tetanus_and_delayed_stretch_activation() {
    let p = load_protocol(&protocols().join("moth_ergometer.toml"), Profile::Quick).unwrap();
    let t = &plan(&p).unwrap()[0];
    let r = run_trial(&p, t, 5).unwrap();
    let f = r
        .channels
        .iter()
        .find(|c| c.topic == "/ergometer/force")
        .unwrap();
    let RawData::Scalar { values, .. } = &f.data else {
        panic!()
    };
    let at = |s: f64| values[(s * 1e4) as usize] as f64;
    let plateau = at(0.19);
    let after = (0..150)
        .map(|i| at(0.21 + i as f64 * 1e-3))
        .fold(f64::MIN, f64::max);
    println!(
        "plateau {plateau:.3} N, peak after stretch {after:.3} N, end {:.3} N",
        at(0.6)
    );
    assert!(plateau > 0.5 && after > plateau && at(0.6) < 0.2 * plateau);
}

#[test]
fn robobee_twin_has_a_mu_threshold() {
    let mut pp = std::collections::HashMap::new();
    for name in ["robobee_dsa.toml", "robobee_transitions.toml"] {
        let p = load_protocol(&protocols().join(name), Profile::Full).unwrap();
        for t in plan(&p).unwrap() {
            let r = run_trial(&p, &t, 3).unwrap();
            let c = &r.channels[0];
            let RawData::Scalar { values, .. } = &c.data else {
                panic!()
            };
            let n = values.len();
            let span = |a: usize, b: usize| {
                let s = &values[a..b];
                s.iter().cloned().fold(f32::MIN, f32::max)
                    - s.iter().cloned().fold(f32::MAX, f32::min)
            };
            let RawData::Scalar { values: dv, .. } = &r.channels[1].data else {
                panic!()
            };
            let sat = dv.iter().filter(|v| **v <= 0.0 || **v >= 199.9).count();
            println!(
                "{name} {}: sensor p-p early {:.3} V, late {:.3} V, saturated {sat}/{n}",
                t.id,
                span(n / 10, n / 5),
                span(n - n / 10, n)
            );
            pp.insert(t.id.clone(), span(n - n / 10, n));
        }
    }
    assert!(
        pp["mu_low"] < 0.1,
        "below threshold the perturbation decays"
    );
    assert!(pp["mu_high"] > 0.3, "above threshold it oscillates");
}

#[test]
fn run_all_quick_then_list_and_read_everything() {
    let dir = tempfile::tempdir().unwrap();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let res = run_all(&protocols(), Profile::Quick, 7, dir.path(), &|_| {
        done.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    let n: usize = res.iter().map(|r| r.1.len()).sum();
    assert_eq!(done.into_inner(), n);
    let files = springwing_ingest::list_logs(dir.path()).unwrap();
    assert_eq!(files.len(), n);
    for (f, r) in files.iter().zip(springwing_ingest::read_logs(&files)) {
        let t = r.unwrap();
        assert_eq!(f.file_stem().unwrap().to_str().unwrap(), t.trial_id);
        // every trial carries what its experiment's analysis reads
        springwing_ingest::schema::check_metadata(&t).unwrap();
    }

    for p in load_all(&protocols(), Profile::Quick).unwrap() {
        for f in planned_paths(&p, dir.path()).unwrap() {
            assert!(f.exists(), "{}", f.display());
        }
    }
    // the official Python reader decodes every experiment's logs
    let probe = std::process::Command::new("python3")
        .args(["-c", "import mcap, mcap_protobuf.decoder"])
        .output();
    // a prerequisite of `make test` (tools/prerequisites.sh installs it):
    // missing, the check fails rather than passing as skipped
    assert!(
        probe.is_ok_and(|o| o.status.success()),
        "the official Python MCAP reader is missing: run tools/prerequisites.sh \
         (pip install mcap mcap-protobuf-support)"
    );
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ingest/tests/python_reader.py");
    let out = std::process::Command::new("python3")
        .arg(script)
        .args(&files)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines = String::from_utf8(out.stdout).unwrap();
    assert_eq!(lines.lines().count(), files.len());
    assert!(lines.lines().all(|l| l.contains("\"twin_seed\": \"7\"")));
}

#[test]
fn a_comment_leaves_the_protocol_hash_and_a_value_changes_it() {
    let plain = with_text("ch1_sweep.toml", |t| t).unwrap();
    let commented = with_text("ch1_sweep.toml", |t| {
        format!(
            "# a note on the sweep\n{}\n\n# trailing remark\n",
            t.replace("[logging]", "[logging]   # DAQ")
        )
    })
    .unwrap();
    assert_eq!(plain.hash, commented.hash);
    let changed = with_text("ch1_sweep.toml", |t| {
        t.replace("duration_s = 30.0", "duration_s = 31.0")
    })
    .unwrap();
    assert_ne!(plain.hash, changed.hash);
}

/// A protocol with a `[calibration]` of one of its unknowns.
fn calibrated(table: &str) -> Result<Protocol, ProtocolError> {
    with_text("ch1_sweep.toml", |t| format!("{t}\n[calibration]\n{table}"))
}

#[test]
fn a_calibration_must_fit_unknowns_within_bounds() {
    let ok = calibrated(
        "procedure = \"p\"\nparameters = [{ name = \"wake_lag\", lower = 0.001, upper = 0.1 }]\n\
         targets = [{ quantity = \"q\", value = 1.0, where = \"§1\" }]\n",
    )
    .unwrap();
    assert_eq!(ok.calibration.unwrap().parameters[0].name, "wake_lag");
    // a value the thesis gives is never calibrated
    let e = calibrated(
        "procedure = \"p\"\nparameters = [{ name = \"added_mass\", lower = 0.0, upper = 1.0 }]\n\
         targets = [{ quantity = \"q\", value = 1.0, where = \"§1\" }]\n",
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("calibration.parameters.added_mass"),
        "{e}"
    );
    assert!(e.to_string().contains("the thesis gives this value"), "{e}");
    // the start must lie within the bounds, and names must exist
    let e = calibrated(
        "procedure = \"p\"\nparameters = [{ name = \"wake_lag\", lower = 0.5, upper = 1.0 }]\n\
         targets = [{ quantity = \"q\", value = 1.0, where = \"§1\" }]\n",
    )
    .unwrap_err();
    assert!(e.to_string().contains("outside"), "{e}");
    let e = calibrated(
        "procedure = \"p\"\nparameters = [{ name = \"wake_lagg\", lower = 0.0, upper = 1.0 }]\n\
         targets = [{ quantity = \"q\", value = 1.0, where = \"§1\" }]\n",
    )
    .unwrap_err();
    assert!(e.to_string().contains("not a [twin] parameter"), "{e}");
}

#[test]
fn an_injected_value_needs_its_thesis_source() {
    let e = with_text("ch1_sweep.toml", |t| {
        t.replace(
            "wake_lag = { value = 0.02, unit = \"s\",",
            "wake_lag = { value = 0.02, unit = \"s\", injected = true,",
        )
    })
    .unwrap_err();
    assert!(e.to_string().contains("twin.wake_lag"), "{e}");
    assert!(e.to_string().contains("needs the `source`"), "{e}");
}
