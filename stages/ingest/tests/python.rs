//! The files decode with the official Python MCAP reader
//! (`pip install mcap mcap-protobuf-support`; `make test` installs it). A
//! missing reader fails the test: a skipped check is not a pass.
use std::process::Command;

use springwing_ingest::*;

mod common;

#[test]
fn python_reader_decodes() {
    let probe = Command::new("python3")
        .args(["-c", "import mcap, mcap_protobuf.decoder"])
        .output();
    match probe {
        Ok(o) if o.status.success() => {}
        _ => panic!(
            "python3 with `mcap` and `mcap-protobuf-support` is needed \
             (tools/prerequisites.sh, run by `make test`, installs them)"
        ),
    }
    let dir = tempfile::tempdir().unwrap();
    let t = common::sample_trial(4321);
    let f = dir.path().join("trial.mcap");
    write_log(&f, &t, &WriteConfig::default()).unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/python_reader.py");
    let out = Command::new("python3")
        .arg(script)
        .arg(&f)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "python reader failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = String::from_utf8(out.stdout).unwrap();
    assert!(s.contains("\"trial_id\": \"K2_I1_a040_f1.70\""), "{s}");
    assert!(s.contains("\"twin_seed\": \"42\""), "{s}");
    let RawData::Encoder { counts, .. } = &t.channels[0].data else {
        panic!()
    };
    let sum: i64 = counts.iter().map(|&c| c as i64).sum();
    let enc = format!(
        "\"/roboflapper/wing_encoder\": {{\"first_ns\": 0, \"last_ns\": {}, \"n\": 4321, \"schema\": \"springwing.raw.v1.EncoderSamples\", \"sum\": {}.0}}",
        t.channels[0].time_ns[4320], sum
    );
    assert!(s.contains(&enc), "{s}\nexpected {enc}");
}
