//! `.ddf` recordings (Aurora DMC, the muscle lever of App D.1.2) imported
//! into the raw MCAP layout and read back as every other log is.

use std::path::{Path, PathBuf};

use springwing_ingest::ddf::read_ddf;
use springwing_ingest::*;

const MAP: &str = r#"
experiment = "aurora_lever"
rig = "lever"
[[channel]]
column = "AI0"
topic = "/lever/length"
kind = "scalar"
unit = "mm"
[[channel]]
column = "AI1"
topic = "/lever/force"
kind = "scalar"
unit = "N"
scale = 0.001
[[channel]]
column = "Stim"
topic = "/lever/stimulus"
kind = "scalar"
unit = "TTL"
[metadata]
source_note = "workloopR example recordings"
"#;

fn recordings() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/recordings/aurora")
}

#[test]
fn the_three_recordings_import_and_read_back_in_physical_units() {
    let m = parse_mapping(MAP, Path::new("map.toml")).unwrap();
    let out = tempfile::tempdir().unwrap();
    let files: Vec<PathBuf> = ["twitch.ddf", "tetanus.ddf", "workloop.ddf"]
        .iter()
        .map(|f| recordings().join(f))
        .collect();
    let written = import_logs(&m, &files, out.path()).unwrap();
    assert_eq!(written.len(), 3);
    for file in &files {
        // one log per recording, named by its stem
        let stem = file.file_stem().unwrap().to_string_lossy().to_string();
        let log = written
            .iter()
            .find(|w| w.file_stem().unwrap().to_string_lossy() == stem)
            .unwrap();
        let rec = read_ddf(file).unwrap();
        let raw = read_raw(log).unwrap();
        let trial = read_log(log).unwrap();
        assert_eq!(trial.metadata[keys::EXPERIMENT], "aurora_lever");
        assert_eq!(raw.metadata["ddf.experiment"], rec.experiment.name());
        assert_eq!(raw.metadata["ddf.AI1.units"], "mN");
        assert!(
            raw.metadata["ddf.protocol"].contains("Stimulus"),
            "{:?}",
            raw.metadata
        );
        let channel = |topic: &str| raw.channels.iter().find(|c| c.topic == topic).unwrap();
        let (length, force, stim) = rec.length_force_stim().unwrap();
        // the sample clock of the file, and the values through f32
        let l = channel("/lever/length");
        assert_eq!(l.time_ns.len(), length.len());
        assert_eq!(
            l.time_ns[1] - l.time_ns[0],
            (1e9 / rec.sample_hz).round() as u64
        );
        let close = |ch: &RawChannel, want: &[f64], scale: f64, unit: &str| match &ch.data {
            RawData::Scalar { unit: u, values } => {
                assert_eq!(u, unit);
                for (got, w) in values.iter().zip(want) {
                    assert_eq!(*got, (w * scale) as f32);
                }
            }
            other => panic!("{other:?}"),
        };
        close(l, &length, 1.0, "mm");
        close(channel("/lever/force"), &force, 0.001, "N");
        close(channel("/lever/stimulus"), &stim, 1.0, "TTL");
    }
}

#[test]
fn each_malformed_recording_is_its_own_named_error_and_writes_nothing() {
    let m = parse_mapping(MAP, Path::new("map.toml")).unwrap();
    for (name, expected) in [
        ("bad_units.ddf", "channel AI0 is in \"inch\""),
        ("invalid_exp.ddf", "Stimulus-Strange"),
        ("non-numeric.ddf", "is not a number"),
    ] {
        let out = tempfile::tempdir().unwrap();
        let files = [
            recordings().join("twitch.ddf"),
            recordings().join("bad").join(name),
        ];
        let e = import_logs(&m, &files, out.path()).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains(expected), "{name}: {e}");
        // checked before anything is written: not even the good one
        assert_eq!(std::fs::read_dir(out.path()).unwrap().count(), 0, "{name}");
    }
}

#[test]
fn a_unit_change_without_a_scale_or_an_unknown_channel_is_named() {
    let out = tempfile::tempdir().unwrap();
    let file = [recordings().join("twitch.ddf")];
    let no_scale = MAP.replace("scale = 0.001\n", "");
    let m = parse_mapping(&no_scale, Path::new("map.toml")).unwrap();
    let e = import_logs(&m, &file, out.path()).unwrap_err().to_string();
    assert!(e.contains("AI1") && e.contains("records it in mN"), "{e}");
    let unknown = MAP.replace("column = \"AI0\"", "column = \"AI9\"");
    let m = parse_mapping(&unknown, Path::new("map.toml")).unwrap();
    let e = import_logs(&m, &file, out.path()).unwrap_err().to_string();
    assert!(e.contains("AI9") && e.contains("no such channel"), "{e}");
}
