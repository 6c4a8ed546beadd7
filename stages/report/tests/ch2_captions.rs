//! The Chapter 2 and Appendix C caption templates (`reports/captions/ch2.typ`,
//! `app_c.typ`) render every branch: fits present and absent, findings
//! tested, failed and untestable, values the run did not compute (JSON
//! null), exclusions listed.

use std::collections::BTreeMap;
use std::path::Path;

use springwing_report::{Document, compile_html};

fn report_files() -> BTreeMap<String, Vec<u8>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../reports");
    let mut files = BTreeMap::new();
    for dir in ["lib", "captions"] {
        for e in std::fs::read_dir(root.join(dir)).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            files.insert(format!("{dir}/{name}"), std::fs::read(&p).unwrap());
        }
    }
    files
}

const CASES: &str = r#"[
  {"number": "Figure 2.2a–b", "vars": {"q_panels": [2.0, 8.0]}},
  {"number": "Figure 2.2c", "vars": {"p_values": [0.9, 0.95, 0.99]}},
  {"number": "Table 2.1", "vars": {}},
  {"number": "Table 2.2", "vars": {"policy": "MinReynoldsRangeMaxFrequency", "tip_speed": "TwoThetaFR",
    "kinematic_viscosity": 1e-6, "rows": 10, "policy_rows": 7, "amplitude_rows": 9, "frequency_rows": 8}},
  {"number": "Table 2.3", "vars": {"fit_last_periods": 5.0,
    "excluded": [{"file": "N01_r2.parquet", "status": "excluded: too short"}]}},
  {"number": "Figure 2.4a", "vars": {"trial": "N05_r1", "n_target": 5.0, "spring": "K2", "inertia": "IC",
    "f_hz": 2.05, "filter_order": 2, "cutoff_hz": 10.0, "fix_theta0": false, "fit_last_periods": 5.0,
    "start_t95": 2.1234, "start_n": 4.98, "step_t95": null, "step_n": 3.3}},
  {"number": "Figure 2.4b", "vars": {"fit": {"slope": 0.4861, "intercept": -0.2431, "ci95": [0.45, 0.52],
    "r_squared": 0.987}, "fit_error": null, "trials": 30, "thesis": {"slope": 0.486, "intercept": -0.243},
    "excluded": [], "found": [
      {"figure": "Figure 2.4b", "finding": "t95 increases linearly with N", "where": "§2.4.1", "holds": true,
       "detail": "R² 0.99"},
      {"error": "too short"}]}},
  {"number": "Figure 2.4c", "vars": {"fit": null, "fit_error": "too short", "trials": 2,
    "thesis": {"slope": 0.503, "intercept": -0.376}, "excluded": [], "found": []}},
  {"number": "Figure 2.6", "vars": {"trend": {"slope": 0.49, "intercept": 0.462, "r_squared": 0.99},
    "trend_error": null, "excluded": [], "found": [
      {"figure": "Figure 2.6", "finding": "arrows point down", "where": "§2.4.1", "holds": false,
       "detail": "2 of 3"}]}},
  {"number": "Figure B.1", "vars": {"excluded": [], "found": []}},
  {"number": "Figure 2.5b", "vars": {"phase_plot_periods": 2.0, "drawn": [1.0, 2.5], "found": []}},
  {"number": "Figure 2.5c", "vars": {"fit_periods": 10.0, "free_offset": false, "c": null,
    "inverse": null, "inverse_error": "singular", "power": {"a": 0.07, "b": 1.7, "r_squared": 0.97},
    "power_error": null, "excluded": [{"goal": 3.0, "status": "excluded: no pump-on trial"}], "found": []}},
  {"number": "Figure 2.5d", "vars": {"mean": null, "reduction": null, "excluded": [], "found": []}},
  {"number": "Figure C.2", "vars": {"kappa_max": 0.5, "c_below_last": false, "fits": [], "missing": "the traces are absent"}},
  {"number": "Figure C.2", "vars": {"kappa_max": 0.5, "c_below_last": true, "missing": "-",
    "fits": [{"name": "fruitfly", "r_squared": 0.9931, "rmse": 0.26}]}},
  {"number": "Figure C.3", "vars": {"drawn": false, "missing": "the traces are absent"}},
  {"number": "Figure C.3", "vars": {"drawn": true, "missing": "-"}},
  {"number": "Figure 4.2d", "vars": {"r3": 123.44, "sd": null, "literature": false, "citation": "Molloy 1987"}}
]"#;

#[test]
fn every_ch2_and_appendix_c_caption_renders_each_branch() {
    let mut files = report_files();
    files.insert("cases.json".into(), CASES.as_bytes().to_vec());
    let main = "#import \"/captions/captions.typ\": captions\n#for c in json(\"/cases.json\") [#c.number: #(captions.at(c.number))(c.vars)\n\n]\n";
    files.insert("main.typ".into(), main.as_bytes().to_vec());
    let html = compile_html(&Document {
        main: "main.typ".into(),
        files,
        date: (2023, 6, 1),
        ident: "ch2-captions".into(),
    })
    .unwrap();
    for want in [
        "stepped to 90°, one panel per quality factor, (a) <math><mi>𝑄</mi>",
        "we draw 0.9, 0.95 and 0.99.",
        "7 of 10 rows",
        "Excluded from the fits: N01_r2.parquet (excluded: too short).",
        "2nd-order Butterworth",
        "fitted, started from",
        "Linear fit:",
        "holds on this run: R² 0.99.",
        "could not be tested on this run (too short).",
        "No linear fit (too short; 2 trials); the thesis reports",
        "does not hold on this run: 2 of 3.",
        "No trial was excluded.",
        "for goal",
        "no offset",
        "Excluded: goal",
        "not computed",
        "not drawn, because the traces are absent.",
        "fruitfly:",
        "has no interval.",
        "123.4 ±",
        "; thesis 123.4",
        "Literature: Molloy 1987.",
    ] {
        assert!(html.contains(want), "{want:?} missing from\n{html}");
    }
    // a sign is text, never a list marker
    assert!(!html.contains("<ol"), "{html}");
}
