//! MATLAB `.mat` logs imported into the raw MCAP layout and read back as
//! every other log is. The fixtures are written by an independent writer,
//! scipy's `savemat`, with `tools/fixtures/write_mat_fixtures.py`, which
//! also writes the values it saved to `expected.json`.

use std::path::{Path, PathBuf};
use std::process::Command;

use springwing_ingest::*;

const MAP: &str = r#"
experiment = "matlab_lever"
rig = "lever"
[time]
column = "t"
unit = "s"
[[channel]]
column = "length_mm"
topic = "/lever/length"
kind = "scalar"
unit = "m"
scale = 0.001
[[channel]]
column = "force_mN"
topic = "/lever/force"
kind = "scalar"
unit = "mN"
[[channel]]
column = "stim"
topic = "/lever/stimulus"
kind = "scalar"
unit = "TTL"
[[channel]]
column = "counts"
topic = "/lever/encoder"
kind = "encoder"
counts_per_rev = 4096
count_scale = -1
[metadata]
source_note = "scipy-written fixture"
"#;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/mat")
}

fn expected(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("expected.json")).unwrap()).unwrap()
}

fn floats(v: &serde_json::Value, key: &str) -> Vec<f64> {
    v[key]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Imports `lever_v6.mat` and `lever_v7.mat` of `dir` and checks every
/// channel against the values the writer saved.
fn import_and_check(dir: &Path) {
    let want = expected(dir);
    let m = parse_mapping(MAP, Path::new("map.toml")).unwrap();
    let out = tempfile::tempdir().unwrap();
    let files = [dir.join("lever_v6.mat"), dir.join("lever_v7.mat")];
    let written = import_logs(&m, &files, out.path()).unwrap();
    assert_eq!(written.len(), 2);
    let n = want["samples"].as_u64().unwrap() as usize;
    let t = floats(&want, "t");
    for log in &written {
        let raw = read_raw(log).unwrap();
        let trial = read_log(log).unwrap();
        assert_eq!(trial.metadata[keys::EXPERIMENT], "matlab_lever");
        assert_eq!(trial.metadata[keys::SOURCE], "import");
        assert_eq!(trial.metadata["source_note"], "scipy-written fixture");
        assert!(raw.metadata["mat.header"].starts_with("MATLAB 5.0 MAT-file"));
        let vars = &raw.metadata["mat.variables"];
        assert!(
            vars.contains("force_mN 400x1 single") && vars.contains("note 1x37 char"),
            "{vars}"
        );
        let ch = |topic: &str| raw.channels.iter().find(|c| c.topic == topic).unwrap();
        // the trial clock starts at the first sample, in ns
        let l = ch("/lever/length");
        assert_eq!(l.time_ns.len(), n);
        for (got, ti) in l.time_ns.iter().zip(&t) {
            assert_eq!(*got, ((ti - t[0]) * 1e9).round() as u64);
        }
        let scalar = |topic: &str, want: Vec<f64>, scale: f64, unit: &str| {
            let RawData::Scalar { unit: u, values } = &ch(topic).data else {
                panic!("{topic} is not scalar")
            };
            assert_eq!(u, unit, "{topic}");
            assert_eq!(values.len(), n, "{topic}");
            for (got, w) in values.iter().zip(&want) {
                assert_eq!(*got, (w * scale) as f32, "{topic}");
            }
        };
        scalar("/lever/length", floats(&want, "length_mm"), 0.001, "m");
        scalar("/lever/force", floats(&want, "force_mN"), 1.0, "mN");
        scalar("/lever/stimulus", floats(&want, "stim"), 1.0, "TTL");
        let RawData::Encoder {
            counts,
            counts_per_rev,
        } = &ch("/lever/encoder").data
        else {
            panic!("encoder")
        };
        assert_eq!(*counts_per_rev, 4096);
        let want_counts: Vec<i32> = floats(&want, "counts")
            .iter()
            .map(|c| -(*c as i32))
            .collect();
        assert_eq!(counts, &want_counts);
        // and in physical units through the reader ingest uses
        let enc = trial
            .channels
            .iter()
            .find(|c| c.topic == "/lever/encoder")
            .unwrap();
        assert!(
            (enc.values[5] - want_counts[5] as f64 * std::f64::consts::TAU / 4096.0).abs() < 1e-12
        );
    }
}

#[test]
fn scipy_written_logs_import_with_the_values_the_writer_saved() {
    import_and_check(&fixtures());
}

#[test]
fn a_matrix_column_is_a_channel_as_matlab_indexes_it() {
    let want = expected(&fixtures());
    let map = MAP
        .replace("column = \"t\"", "column = \"data(:,1)\"")
        .replace("column = \"force_mN\"", "column = \"data(:,3)\"");
    let m = parse_mapping(&map, Path::new("map.toml")).unwrap();
    let t = mat_to_trial(&m, &fixtures().join("lever_v7.mat")).unwrap();
    let RawData::Scalar { values, .. } = &t.channels[1].data else {
        panic!()
    };
    for (got, w) in values.iter().zip(floats(&want, "force_mN")) {
        assert_eq!(*got, w as f32);
    }
    let bad = MAP.replace("column = \"force_mN\"", "column = \"data(:,4)\"");
    let m = parse_mapping(&bad, Path::new("map.toml")).unwrap();
    let e = mat_to_trial(&m, &fixtures().join("lever_v7.mat"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("400x3 double") && e.contains("no column 4"),
        "{e}"
    );
    let whole = MAP.replace("column = \"force_mN\"", "column = \"data\"");
    let m = parse_mapping(&whole, Path::new("map.toml")).unwrap();
    let e = mat_to_trial(&m, &fixtures().join("lever_v6.mat"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("name one column as `data(:,k)`"), "{e}");
}

#[test]
fn each_malformed_log_is_its_own_named_error_and_writes_nothing() {
    let m = parse_mapping(MAP, Path::new("map.toml")).unwrap();
    let unknown = parse_mapping(
        &MAP.replace("column = \"stim\"", "column = \"stimulus\""),
        Path::new("map.toml"),
    )
    .unwrap();
    for (mapping, file, expected) in [
        (&m, "bad/truncated.mat", "truncated: the element declares"),
        (
            &m,
            "bad/non_numeric.mat",
            "variable `force_mN`: is a 1x400 cell, not a numeric array",
        ),
        (&m, "bad/v73.mat", "MATLAB v7.3 MAT-file (HDF5"),
        (
            &unknown,
            "lever_v6.mat",
            "variable `stimulus`: no such variable in the file (it has t (1x400 double), length_mm",
        ),
    ] {
        let out = tempfile::tempdir().unwrap();
        // a good file first: nothing may be written when any input is bad
        // (the unknown variable is unknown in every file: the first is named)
        let files = if file.starts_with("bad/") {
            vec![fixtures().join("lever_v7.mat"), fixtures().join(file)]
        } else {
            vec![fixtures().join(file), fixtures().join("lever_v7.mat")]
        };
        let e = import_logs(mapping, &files, out.path()).unwrap_err();
        let text = e.to_string();
        let name = Path::new(file).file_name().unwrap().to_string_lossy();
        assert!(
            text.contains(&*name) && text.contains(expected),
            "{file}: {text}"
        );
        assert_eq!(e.kind(), "mat", "{file}: {text}");
        assert_eq!(std::fs::read_dir(out.path()).unwrap().count(), 0, "{file}");
    }
    // a text variable named in the map is not numbers either
    let text = parse_mapping(
        &MAP.replace("column = \"stim\"", "column = \"note\""),
        Path::new("map.toml"),
    )
    .unwrap();
    let e = mat_to_trial(&text, &fixtures().join("lever_v6.mat"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("is a 1x37 char, not a numeric array"), "{e}");
}

#[test]
fn a_truncated_file_is_refused_wherever_it_is_cut() {
    // matfile alone would return the variables before the cut; every cut
    // inside the elements must be an error, never a shorter log
    let bytes = std::fs::read(fixtures().join("lever_v6.mat")).unwrap();
    let p = Path::new("cut.mat");
    assert!(mat::parse_mat(&bytes, p).is_ok());
    for cut in (129..bytes.len() - 1).step_by(97) {
        let e = mat::parse_mat(&bytes[..cut], p).unwrap_err().to_string();
        assert!(e.contains("truncated"), "cut at {cut}: {e}");
    }
}

/// The fixture script runs with the scipy of `tools/prerequisites.sh` and
/// what it writes imports to the values it says it wrote. A missing scipy
/// fails: a skipped check is not a pass.
#[test]
fn the_fixture_script_writes_logs_that_import_to_its_values() {
    let probe = Command::new("python3")
        .args(["-c", "import scipy.io, numpy"])
        .output();
    match probe {
        Ok(o) if o.status.success() => {}
        _ => panic!(
            "python3 with scipy and numpy is needed (tools/prerequisites.sh, run by `make test`, installs them)"
        ),
    }
    let dir = tempfile::tempdir().unwrap();
    let script =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tools/fixtures/write_mat_fixtures.py");
    let out = Command::new("python3")
        .arg(&script)
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // the committed values are the script's
    assert_eq!(expected(dir.path()), expected(&fixtures()));
    import_and_check(dir.path());
}

/// Files MATLAB itself wrote (`fixtures/mat/matlab/SOURCE.md`), read to the
/// values scipy's `loadmat` (an independent reader) gives, and refused
/// where a variable cannot be a channel.
#[test]
fn files_written_by_matlab_read_as_scipy_reads_them() {
    let dir = fixtures().join("matlab");
    let log = |f: &str| mat::read_mat(&dir.join(f)).unwrap();
    let two = log("two_arrays.mat");
    assert!(
        two.header
            .starts_with("MATLAB 5.0 MAT-file, Platform: PCWIN64")
    );
    let names: Vec<String> = two.variables.iter().map(|v| v.describe()).collect();
    assert_eq!(names, ["2x2 double", "2x3 double"]);
    assert!(two.variables.iter().all(|v| v.compressed));
    assert_eq!(two.column("B(:,1)").unwrap(), [-5.0, 8.0]);
    assert_eq!(two.column("B(:,3)").unwrap(), [7.0, 10.0]);
    assert_eq!(two.column("A(:,2)").unwrap(), [2.0, 4.0]);
    // MATLAB stores these doubles as int16; they read back as the doubles
    assert_eq!(
        log("double_as_int16.mat").column("S").unwrap(),
        [-1.0, 0.0, 3.0]
    );
    let e = log("character.mat").column("chr").unwrap_err();
    assert!(e.contains("1x13 char, not a numeric array"), "{e}");
    let e = log("single_complex.mat").column("C(:,1)").unwrap_err();
    assert!(
        e.contains("10x10 single complex") && e.contains("real numbers"),
        "{e}"
    );
    let e = log("multidimensional.mat").column("A").unwrap_err();
    assert!(e.contains("3x3x2 double"), "{e}");
    // and a whole import: time from one column, a channel from another
    let map = r#"
experiment = "matlab_written"
rig = "lever"
[time]
column = "B(:,2)"
unit = "ms"
[[channel]]
column = "B(:,3)"
topic = "/lever/force"
kind = "scalar"
unit = "mN"
"#;
    let m = parse_mapping(map, Path::new("map.toml")).unwrap();
    let t = mat_to_trial(&m, &dir.join("two_arrays.mat")).unwrap();
    assert_eq!(t.channels[0].time_ns, [0, 3_000_000]);
    assert_eq!(
        t.channels[0].data,
        RawData::Scalar {
            unit: "mN".into(),
            values: vec![7.0, 10.0]
        }
    );
}
