//! CSV import: a lab's own logs become the same MCAP layout.
use std::path::Path;

use springwing_ingest::*;

const MAPPING: &str = r#"
experiment = "ch1_sweep"
rig = "roboflapper"
header = true
[time]
column = "time"
unit = "s"
[[channel]]
column = "motor counts"
topic = "/roboflapper/motor_encoder"
kind = "encoder"
counts_per_rev = 4096
[[channel]]
column = 3
topic = "/roboflapper/wing_encoder"
kind = "encoder"
counts_per_rev = 4096
count_scale = -1
[[channel]]
column = "torque_mNm"
topic = "/roboflapper/torque"
kind = "scalar"
unit = "N m"
scale = 0.001
[metadata]
k_s = "0.416"
[files."run_017.csv"]
phi0_deg = "40"
f_hz = "1.7"
"#;

#[test]
fn imports_matlab_style_csv() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("run_017.csv");
    let mut text = String::from("% saved by MATLAB\ntime,motor counts,wing counts,torque_mNm\n");
    for k in 0..3000 {
        let t = 12.5 + k as f64 * 0.001;
        text.push_str(&format!(
            "{t:.6},{},{},{:.4}\n",
            (k % 100) - 50,
            -(k % 37),
            k as f64 * 0.01
        ));
    }
    std::fs::write(&csv, text).unwrap();
    let mpath = dir.path().join("mapping.toml");
    std::fs::write(&mpath, MAPPING).unwrap();
    let m = load_mapping(&mpath).unwrap();
    let out = dir.path().join("raw");
    let files = import_logs(&m, std::slice::from_ref(&csv), &out).unwrap();
    assert_eq!(files, vec![out.join("ch1_sweep/run_017.mcap")]);
    let t = read_log(&files[0]).unwrap();
    assert_eq!(t.trial_id, "run_017");
    assert_eq!(t.source, "import");
    assert_eq!(t.param("phi0_deg").unwrap(), "40");
    assert_eq!(t.param("k_s").unwrap(), "0.416");
    let w = t.channel("/roboflapper/wing_encoder").unwrap();
    assert_eq!(w.len(), 3000);
    assert_eq!(w.time_ns[0], 0);
    assert_eq!(w.time_ns[2999], 2_999_000_000);
    assert_eq!(w.values[5], 5.0 * std::f64::consts::TAU / 4096.0);
    let m2 = t.channel("/roboflapper/motor_encoder").unwrap();
    assert_eq!(m2.values[0], -50.0 * std::f64::consts::TAU / 4096.0);
    let q = t.channel("/roboflapper/torque").unwrap();
    assert_eq!(q.unit, "N m");
    assert!((q.values[100] - 0.001).abs() < 1e-9);
}

#[test]
fn bad_mapping_and_csv_name_the_field() {
    let p = Path::new("m.toml");
    let e = parse_mapping(&MAPPING.replace("unit = \"s\"", "unit = \"min\""), p).unwrap_err();
    assert_eq!(e.field(), Some("time.unit"), "{e}");
    let e = parse_mapping(
        &MAPPING.replace("counts_per_rev = 4096\ncount_scale", "count_scale"),
        p,
    )
    .unwrap_err();
    assert_eq!(e.field(), Some("channel[1].counts_per_rev"), "{e}");
    let e = parse_mapping(&format!("bogus = 1\n{MAPPING}"), p).unwrap_err();
    assert!(e.to_string().contains("bogus"), "{e}");
    let e = parse_mapping(
        &MAPPING.replace("/roboflapper/torque", "/robobee/torque"),
        p,
    )
    .unwrap_err();
    assert_eq!(e.field(), Some("channel[2].topic"), "{e}");

    let m = parse_mapping(MAPPING, p).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("x.csv");
    std::fs::write(
        &csv,
        "time,motor counts,wing counts,torque_mNm\n0,1,2,3\n0.001,1.5,2,3\n",
    )
    .unwrap();
    let e = csv_to_trial(&m, &csv).unwrap_err();
    assert_eq!(e.kind(), "csv");
    assert_eq!(e.field(), Some("motor counts"));
    assert!(e.to_string().contains("line 3"), "{e}");
    std::fs::write(&csv, "time,motor counts,wing counts\n0,1,3\n").unwrap();
    let e = csv_to_trial(&m, &csv).unwrap_err();
    assert_eq!(e.field(), Some("torque_mNm"), "{e}");
    std::fs::write(&csv, "time,motor counts,wing counts,torque_mNm\n0,1,3\n").unwrap();
    let e = csv_to_trial(&m, &csv).unwrap_err();
    assert!(e.to_string().contains("only 3 fields"), "{e}");
}

fn scalar_mapping() -> ImportMapping {
    parse_mapping(
        r#"
experiment = "ch1_sweep"
rig = "roboflapper"
header = true
[time]
column = 1
unit = "s"
[[channel]]
column = 2
topic = "/roboflapper/a"
kind = "scalar"
unit = "V"
[[channel]]
column = 3
topic = "/roboflapper/b"
kind = "scalar"
unit = "V"
"#,
        Path::new("m.toml"),
    )
    .unwrap()
}

#[test]
fn a_quoted_field_holding_the_delimiter_is_one_field() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("q.csv");
    std::fs::write(&csv, "\"t\",\"a, volts\",\"b\"\n\"0.001\",\"3,5\",\"4\"\n").unwrap();
    // `3,5` (a decimal comma) is not a number: a named error, not a = 3, b = 5
    let e = csv_to_trial(&scalar_mapping(), &csv)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("q.csv") && e.contains("line 2") && e.contains("`3,5`"),
        "{e}"
    );
    std::fs::write(&csv, "\"t\",\"a, volts\",\"b\"\n\"0.001\",\"3.5\",\"4\"\n").unwrap();
    let t = csv_to_trial(&scalar_mapping(), &csv).unwrap();
    let values = |i: usize| match &t.channels[i].data {
        RawData::Scalar { values, .. } => values.clone(),
        _ => panic!(),
    };
    assert_eq!((values(0), values(1)), (vec![3.5], vec![4.0]));
}

#[test]
fn an_experiment_name_cannot_leave_the_output_folder_and_stems_cannot_collide() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let a = dir.path().join("a");
    std::fs::create_dir_all(&a).unwrap();
    let b = dir.path().join("b");
    std::fs::create_dir_all(&b).unwrap();
    for d in [&a, &b] {
        std::fs::write(d.join("run.csv"), "t,x,y\n0,1,2\n0.001,1,2\n").unwrap();
    }
    let mut m = scalar_mapping();
    m.experiment = "../../etc".into();
    let e = import_logs(&m, &[a.join("run.csv")], &out)
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a plain experiment name"), "{e}");
    let m = scalar_mapping();
    let e = import_logs(&m, &[a.join("run.csv"), b.join("run.csv")], &out)
        .unwrap_err()
        .to_string();
    assert!(e.contains("two inputs would write one log"), "{e}");
    // nothing was written for either
    assert!(!out.exists());
}

/// MATLAB's other text exports: `save -ascii` (whitespace, leading blanks,
/// exponent notation, no header) and `writetable(..., 'Delimiter', '\t')`
/// (tab separated, a header line, names that hold blanks).
#[test]
fn matlab_ascii_and_tab_separated_exports_import() {
    let dir = tempfile::tempdir().unwrap();
    let ascii = dir.path().join("ascii.txt");
    std::fs::write(
        &ascii,
        "   1.0000000e-03   3.5000000e+00  -4.2500000e+01\n   2.0000000e-03   3.7500000e+00  -4.0000000e+01\n",
    )
    .unwrap();
    let mut m = scalar_mapping();
    m.header = false;
    let t = csv_to_trial(&m, &ascii).unwrap();
    let values = |t: &RawTrial, i: usize| match &t.channels[i].data {
        RawData::Scalar { values, .. } => values.clone(),
        _ => panic!(),
    };
    assert_eq!(t.channels[0].time_ns, vec![0, 1_000_000]);
    assert_eq!(
        (values(&t, 0), values(&t, 1)),
        (vec![3.5, 3.75], vec![-42.5, -40.0])
    );

    let tab = dir.path().join("tab.txt");
    std::fs::write(
        &tab,
        "time s\tforce mN\tlength mm\n0.5\t1.25\t-2\n0.75\t1.5\t-3\n",
    )
    .unwrap();
    let mut m = scalar_mapping();
    m.time = Some(TimeColumn {
        column: ColumnRef::Name("time s".into()),
        unit: "s".into(),
    });
    m.channels[0].column = ColumnRef::Name("force mN".into());
    m.channels[1].column = ColumnRef::Name("length mm".into());
    let t = csv_to_trial(&m, &tab).unwrap();
    assert_eq!(t.channels[0].time_ns, vec![0, 250_000_000]);
    assert_eq!(
        (values(&t, 0), values(&t, 1)),
        (vec![1.25, 1.5], vec![-2.0, -3.0])
    );
}
