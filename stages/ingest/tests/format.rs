//! Round trip and corruption cases of the raw-log format.
use std::collections::BTreeMap;
use std::path::Path;

use springwing_ingest::*;

mod common;
use common::sample_trial;

fn p() -> &'static Path {
    Path::new("test.mcap")
}

#[test]
fn round_trip_exact() {
    let t = sample_trial(2500);
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("a/b/trial.mcap");
    write_log(&f, &t, &WriteConfig::default()).unwrap();
    let back = read_raw(&f).unwrap();
    assert_eq!(back, t);
    let phys = read_log(&f).unwrap();
    assert_eq!(phys.trial_id, "K2_I1_a040_f1.70");
    assert_eq!(phys.rig, "roboflapper");
    let w = phys.channel("/roboflapper/wing_encoder").unwrap();
    assert_eq!(w.unit, "rad");
    assert_eq!(w.len(), 2500);
    let RawData::Encoder { counts, .. } = &t.channels[0].data else {
        panic!()
    };
    for (v, c) in w.values.iter().zip(counts) {
        assert_eq!(*v, *c as f64 * std::f64::consts::TAU / 4096.0);
    }
    assert_eq!(w.time_ns, t.channels[0].time_ns);
    let q = phys.channel("/roboflapper/motor_torque").unwrap();
    assert_eq!(q.unit, "N m");
    assert_eq!(phys.param_f64("k_s").unwrap(), 0.416);
    assert!(phys.param("nope").is_err());
    // Batch size does not change the content.
    let small = write_log_to_vec(
        &t,
        &WriteConfig {
            batch: 7,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(read_raw_bytes(&small, p()).unwrap(), t);
}

#[test]
fn has_summary_and_chunk_crcs() {
    let bytes = write_log_to_vec(&sample_trial(5000), &WriteConfig::default()).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("summary section");
    assert!(!summary.chunk_indexes.is_empty());
    for ci in &summary.chunk_indexes {
        assert_eq!(ci.compression, "zstd");
    }
    assert_eq!(summary.channels.len(), 2);
    assert_eq!(summary.stats.as_ref().unwrap().metadata_count, 1);
}

/// Offsets of the top-level records: (opcode, start, body length).
fn records(bytes: &[u8]) -> Vec<(u8, usize, usize)> {
    let mut out = Vec::new();
    let mut at = 8;
    while at + 9 <= bytes.len() - 8 {
        let op = bytes[at];
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        out.push((op, at, len));
        at += 9 + len;
    }
    out
}

#[test]
fn truncated_file() {
    let bytes = write_log_to_vec(&sample_trial(3000), &WriteConfig::default()).unwrap();
    for cut in [
        0,
        4,
        100,
        bytes.len() / 2,
        bytes.len() - 30,
        bytes.len() - 1,
    ] {
        let e = read_log_bytes(&bytes[..cut], Path::new("cut.mcap")).unwrap_err();
        assert_eq!(e.kind(), "truncated", "cut at {cut}: {e}");
        assert_eq!(e.file(), Path::new("cut.mcap"));
        let msg = e.to_string();
        assert!(msg.contains("cut.mcap"), "{msg}");
        if cut > 200 {
            // the metadata record comes first, so the trial is known
            assert_eq!(e.trial(), Some("K2_I1_a040_f1.70"), "{msg}");
        }
    }
}

#[test]
fn corrupted_chunk_crc() {
    let bytes = write_log_to_vec(&sample_trial(3000), &WriteConfig::default()).unwrap();
    let (_, start, _) = *records(&bytes).iter().find(|r| r.0 == 0x06).unwrap();
    // uncompressed_crc field: opcode, len, start time, end time, size
    let crc_at = start + 1 + 8 + 8 + 8 + 8;
    let mut bad = bytes.clone();
    bad[crc_at] ^= 0x5a;
    let e = read_log_bytes(&bad, p()).unwrap_err();
    assert_eq!(e.kind(), "corrupt_chunk", "{e}");
    assert!(e.to_string().contains("CRC"), "{e}");
    assert_eq!(e.trial(), Some("K2_I1_a040_f1.70"));
    // A flipped byte inside the compressed data.
    let mut bad = bytes.clone();
    let (_, start, len) = *records(&bytes).iter().find(|r| r.0 == 0x06).unwrap();
    bad[start + 9 + len / 2] ^= 0x01;
    let e = read_log_bytes(&bad, p()).unwrap_err();
    assert_eq!(e.kind(), "corrupt_chunk", "{e}");
}

#[test]
fn missing_channel() {
    let mut t = sample_trial(100);
    t.metadata.insert(
        "channels".into(),
        "/roboflapper/wing_encoder,/roboflapper/motor_encoder".into(),
    );
    let bytes = write_log_to_vec(&t, &WriteConfig::default()).unwrap();
    let e = read_log_bytes(&bytes, p()).unwrap_err();
    assert_eq!(e.kind(), "missing_channel");
    assert_eq!(e.field(), Some("/roboflapper/motor_encoder"));
    assert!(e.to_string().contains("K2_I1_a040_f1.70"));
    // and on demand
    let ok = write_log_to_vec(&sample_trial(100), &WriteConfig::default()).unwrap();
    let t = read_log_bytes(&ok, p()).unwrap();
    let e = t.channel("/roboflapper/motor_encoder").unwrap_err();
    assert_eq!(e.kind(), "missing_channel");
}

/// Writes a file with the mcap crate directly (as another tool would).
fn foreign(md: BTreeMap<String, String>, schema: &str, encoding: &str) -> Vec<u8> {
    let mut cur = std::io::Cursor::new(Vec::new());
    {
        let mut w = mcap::Writer::new(&mut cur).unwrap();
        w.write_metadata(&mcap::records::Metadata {
            name: TRIAL_METADATA.into(),
            metadata: md,
        })
        .unwrap();
        let s = w.add_schema(schema, encoding, b"x").unwrap();
        let c = w
            .add_channel(s, "/roboflapper/wing_encoder", encoding, &BTreeMap::new())
            .unwrap();
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: c,
                sequence: 0,
                log_time: 0,
                publish_time: 0,
            },
            b"\x01\x02",
        )
        .unwrap();
        w.finish().unwrap();
    }
    cur.into_inner()
}

#[test]
fn missing_metadata_key() {
    let mut t = sample_trial(100);
    t.metadata.remove("twin_seed");
    let bytes = write_log_to_vec(&t, &WriteConfig::default()).unwrap();
    let e = read_log_bytes(&bytes, p()).unwrap_err();
    assert_eq!(e.kind(), "missing_metadata");
    assert_eq!(e.field(), Some("twin_seed"));
    assert_eq!(e.trial(), Some("K2_I1_a040_f1.70"));
    // A foreign file without `rig`.
    let mut md = sample_trial(1).metadata;
    md.remove("rig");
    let e = read_log_bytes(&foreign(md, SCHEMA_ENCODER, "protobuf"), p()).unwrap_err();
    // the placeholder schema data decodes as nothing useful: either error is
    // acceptable as long as it names the field
    assert!(
        e.kind() == "missing_metadata" || e.kind() == "decode",
        "{e}"
    );
    // No metadata record at all.
    let mut cur = std::io::Cursor::new(Vec::new());
    {
        let mut w = mcap::Writer::new(&mut cur).unwrap();
        w.finish().unwrap();
    }
    let e = read_log_bytes(&cur.into_inner(), Path::new("K9.mcap")).unwrap_err();
    assert_eq!(e.kind(), "missing_metadata");
    assert_eq!(e.field(), Some(TRIAL_METADATA));
    assert_eq!(e.trial(), Some("K9"));
}

#[test]
fn unknown_schema() {
    let md = sample_trial(1).metadata;
    let e = read_log_bytes(&foreign(md.clone(), "foo.Bar", "protobuf"), p()).unwrap_err();
    assert_eq!(e.kind(), "unknown_schema", "{e}");
    assert_eq!(e.field(), Some("/roboflapper/wing_encoder"));
    assert!(e.to_string().contains("foo.Bar"));
    let e = read_log_bytes(&foreign(md, SCHEMA_ENCODER, "ros2msg"), p()).unwrap_err();
    assert_eq!(e.kind(), "unknown_schema", "{e}");
}

#[test]
fn errors_name_file_on_disk() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("gone.mcap");
    let e = read_log(&f).unwrap_err();
    assert_eq!(e.kind(), "io");
    assert!(e.to_string().contains("gone.mcap"));
    let bytes = write_log_to_vec(&sample_trial(2000), &WriteConfig::default()).unwrap();
    let g = dir.path().join("half.mcap");
    std::fs::write(&g, &bytes[..bytes.len() / 3]).unwrap();
    let r = read_logs(&[g.clone(), f]);
    assert_eq!(r[0].as_ref().unwrap_err().kind(), "truncated");
    assert_eq!(r[0].as_ref().unwrap_err().file(), g.as_path());
}

#[test]
fn ingest_dir_keeps_going_and_lists_exclusions() {
    let dir = tempfile::tempdir().unwrap();
    let good = sample_trial(1200);
    write_log(
        &dir.path().join("exp/a.mcap"),
        &good,
        &WriteConfig::default(),
    )
    .unwrap();
    let bytes = write_log_to_vec(&good, &WriteConfig::default()).unwrap();
    std::fs::create_dir_all(dir.path().join("exp")).unwrap();
    std::fs::write(dir.path().join("exp/b.mcap"), &bytes[..bytes.len() - 40]).unwrap();
    std::fs::write(dir.path().join("exp/notes.txt"), "ignored").unwrap();
    let (trials, excl) = ingest_dir(dir.path()).unwrap();
    assert_eq!(trials.len(), 1);
    assert_eq!(excl.len(), 1);
    assert_eq!(excl[0].kind, "truncated");
    assert_eq!(excl[0].trial.as_deref(), Some("K2_I1_a040_f1.70"));
    assert!(excl[0].file.ends_with("exp/b.mcap"));
}
