//! Every stage of springwing, listed once, in thesis order (each is defined
//! in its chapter's compute or figure file under `stages/`).

use crate::stage::Stage;
use crate::stages::report::RunFacts;
use crate::stages::{app_c, ch3_4_experiment, ch3_4_figures, ch3_limit_cycles};
use crate::stages::{app_d_tables, ch4_muscle_figures, ch4_robobee_figures, ch4_sim_figures};
use crate::stages::{
    ch1, ch1_experiment, ch2, ch3, ch4_phylogeny, ch4_phylogeny_figures, lab, report, scorecard,
};
use crate::stages::{
    ch1_figures, ch1_sim_figures, ch1_simulation, ch1_theory, ch2_experiment, ch2_figures,
};
use crate::stages::{ch1_springs, ingest, placeholders, recordings, recovery, recovery_figures};
use crate::stages::{ch2_closed_forms, ch2_theory, ch2_tradeoffs, ch3_theory};
use crate::stages::{ch3_simulation, ch4_muscle, ch4_robobee, ch4_simulation};

pub fn stages(facts: &RunFacts) -> Vec<Stage> {
    let thesis = [chapter1(), chapter2(), chapter3(), chapter4(), appendices()];
    let all: Vec<Stage> = thesis.into_iter().flatten().collect();
    // Every rendered figure is also written to <out>/figures/, so a run's
    // output directory is enough for `springwing diff` to compare pixels.
    // Raw data: per experiment, the virtual lab's calibration and logs (or
    // real ones), read and checked.
    let mut raw = Vec::new();
    for e in lab::EXPERIMENTS {
        let calibrated = facts.calibrated.contains(e);
        if calibrated {
            raw.push(lab::calibrate_stage(e));
        }
        raw.push(lab::lab(e, calibrated));
        raw.push(ingest::ingest(e, facts.raw_data.as_deref()));
    }
    let mut all: Vec<Stage> = raw
        .into_iter()
        .chain(all)
        .into_iter()
        .map(|s| {
            if s.outputs.iter().any(|o| o == "figure.svg") {
                let dest = format!("figures/{}.svg", s.name);
                s.export("figure.svg", &dest)
            } else {
                s
            }
        })
        .collect();
    // Recovery and findings gather every stage's estimates and findings; the
    // scorecard reads every stage's metrics; the report, all of them.
    let recovery = recovery::recovery(&all);
    all.push(recovery);
    all.push(recovery_figures::recovery_figures());
    let findings = recovery::findings(&all);
    all.push(findings);
    let scorecard = scorecard::scorecard(&all);
    all.push(scorecard);
    let report = report::report(&all, facts);
    all.push(report);
    all
}

/// Chapter 1: dimensional analysis of spring-wing systems (Figs 1.1–1.11).
fn chapter1() -> Vec<Stage> {
    vec![
        // Chapter 1 — dimensional analysis of spring-wing systems
        ch1_theory::efficiency_theory(),
        ch1_theory::ch1_wing_constants(),
        // Chapter 1 — photo/diagram figures, spring characterisation (Figs 1.1a–1.3)
        placeholders::figure("fig1_1a"),
        placeholders::figure("fig1_2"),
        placeholders::figure("fig1_3a"),
        ch1_springs::spring_tests(),
        ch1_figures::fig1_3(),
        ch1_experiment::ch1_trials(),
        ch1_experiment::ch1_resonance(),
        ch1_experiment::ch1_example(),
        ch1_figures::fig1_4(),
        // Chapter 1 — the matching simulations, analysed as the experiment (Figs 1.5–1.7)
        ch1_simulation::ch1_sim_sweep(),
        ch1_simulation::ch1_sim_resonance(),
        // after the simulation whose parameters (its Γ) it also reads, so a
        // bad value is reported against the simulation
        ch1_figures::fig1_5(),
        ch1_sim_figures::fig1_5_sim(),
        ch1_sim_figures::fig1_6a(),
        ch1_sim_figures::fig1_6b(),
        ch1_sim_figures::fig1_6c(),
        ch1_figures::fig1_7(),
        ch1_sim_figures::fig1_7_sim(),
        ch1_figures::fig1_8a(),
        ch1_figures::fig1_8b(),
        ch1::fig1_9a(),
        ch1::fig1_9b(),
        // Chapter 1 — efficiency of the non-dimensional series wing (Fig 1.10)
        ch1_simulation::ch1_nondim_maps(),
        ch1_sim_figures::fig1_10a(),
        ch1_simulation::ch1_nondim_curves(),
        ch1_sim_figures::fig1_10b(),
        ch1_sim_figures::fig1_10c(),
        placeholders::figure("fig1_11"),
    ]
}

/// Chapter 2: energetic and control tradeoffs, the experiments and App. B.1.
fn chapter2() -> Vec<Stage> {
    vec![
        // Chapter 2 — energetic and control tradeoffs
        ch2_theory::weis_fogh_stroke(),
        ch2::fig2_1a(),
        placeholders::figure("fig2_1bc"),
        ch2::fig2_2ab(),
        ch2::fig2_2c(),
        ch2_closed_forms::ch2_closed_forms(),
        placeholders::figure("fig2_3"),
        // Chapter 2 — experiments: configurations, responsiveness, cross-flow (App. B.1)
        ch2::table2_1(),
        ch2::table2_2(),
        ch2_experiment::ch2_transients(),
        ch2_figures::fig2_4a(),
        ch2_figures::fig2_4b(),
        ch2_figures::fig2_4c(),
        ch2_figures::table2_3(),
        ch2_experiment::ch2_crossflow(),
        placeholders::figure("fig2_5a"),
        ch2_figures::fig2_5b(),
        ch2_figures::fig2_5c(),
        ch2_figures::fig2_5d(),
        ch2_figures::fig2_6(),
        ch2_tradeoffs::fig2_7(),
        ch2_figures::fig_b1(),
    ]
}

/// Chapter 3: self-excited flapping, the dSA model and its robots.
fn chapter3() -> Vec<Stage> {
    vec![
        // Chapter 3 — self-excited flapping: the dSA model
        placeholders::figure("fig3_1"),
        placeholders::figure("fig3_2ab"),
        ch3::fig3_3(),
        ch3::fig3_4(),
        ch3::fig3_5(),
        ch3_theory::dsa_rate_ratios(),
        // Chapter 3 — work and power, the bumblebee limit cycles (Figs 3.6–3.7, Table 3.1)
        ch3_simulation::fig3_6(),
        ch3_simulation::table3_1(),
        ch3_limit_cycles::fig3_7_sweep(),
        ch3_simulation::fig3_7a(),
        ch3_simulation::fig3_7b(),
        placeholders::figure("fig3_8"),
        // Chapter 3 — the asynchronous roboflapper and robobee experiments (Figs 3.9–3.12c)
        ch3_4_experiment::ch3_4_trials(),
        ch3_4_figures::fig3_9(),
        ch3_4_figures::fig3_10(),
        ch3_4_figures::fig3_11(),
        placeholders::figure("fig3_12ab"),
        ch3_4_figures::fig3_12c(),
    ]
}

/// Chapter 4 and App. D: synchronous and asynchronous flight muscle, the hawkmoth muscle, robots and phylogeny.
fn chapter4() -> Vec<Stage> {
    vec![
        // Chapter 4 / App. D — the hawkmoth synch-asynch simulations and parameter tables
        app_d_tables::table_d1(),
        app_d_tables::table_d2(),
        app_d_tables::table_d3(),
        ch4_simulation::ch4_tuning(),
        ch4_simulation::ch4_estimates(),
        placeholders::figure("fig4_2a"),
        // Chapter 4 — hawkmoth muscle on the ergometer (Fig 4.2)
        ch4_muscle::moth_trials(),
        ch4_muscle::moth_fits(),
        ch4_muscle_figures::fig4_2(),
        ch4_simulation::ch4_estimates_lab(),
        app_c::fig4_2d(),
        placeholders::figure("fig4_3adg"),
        ch4_simulation::fig4_3_sweep(),
        ch4_sim_figures::fig4_3b(),
        ch4_sim_figures::fig4_3c(),
        // Chapter 4 — robot sweeps, transitions and entrainment (Figs 4.3e–f, 4.6, D.5, D.6)
        ch3_4_figures::fig4_3ef(),
        ch4_robobee::robobee_analysis(),
        ch4_robobee_figures::fig4_3hi(),
        ch4_sim_figures::fig4_4a(),
        placeholders::figure("fig4_4bc"),
        ch4_simulation::fig4_5_spectra(),
        ch4_sim_figures::fig4_5(),
        ch3_4_figures::fig4_6(),
        ch3_4_figures::fig_d5(),
        ch4_robobee_figures::fig_d6(),
        ch4_simulation::fig_d7_runs(),
        ch4_sim_figures::fig_d7(),
        ch4_simulation::fig_d8_traces(),
        ch4_sim_figures::fig_d8a(),
        ch4_sim_figures::fig_d8b(),
        // Chapter 4 — phylogenetic reconstruction of flight-muscle type (App. D.1.1)
        placeholders::figure("fig4_1a"),
        placeholders::figure("fig4_1b"),
        ch4_phylogeny::asr(),
        ch4_phylogeny_figures::fig4_1c(),
        ch4_phylogeny_figures::asr_stochastic_map(),
        ch4_phylogeny_figures::fig4_1d(),
        ch4_phylogeny_figures::fig_d1(),
        ch4_phylogeny_figures::fig_d2(),
        ch4_phylogeny_figures::fig_d3(),
        ch4_phylogeny_figures::table_s2(),
        ch4_phylogeny::asr_models(),
    ]
}

/// Appendices A and C, the remaining photo figures, and the real recordings.
fn appendices() -> Vec<Stage> {
    vec![
        // Appendix C — Eq C.1 fits to Molloy et al.'s curves (when digitised curves are given)
        app_c::fig_c1(),
        app_c::fig_c2(),
        app_c::fig_c3(),
        // Appendices — photo/diagram figures (Figs A.1, C.4, D.4)
        placeholders::figure("fig_a1"),
        placeholders::figure("fig_c4"),
        placeholders::figure("fig_d4"),
        // Real recordings in the ergometer's own format (not thesis figures)
        recordings::real_recordings(),
        recordings::real_work_loop(),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stage::Input;

    fn facts() -> RunFacts {
        RunFacts {
            revision: "r".into(),
            date: "2023-06-01".into(),
            profile: "quick".into(),
            raw_data: None,
            calibrated: lab::EXPERIMENTS.iter().map(|e| e.to_string()).collect(),
        }
    }

    /// A figure style, a caption or the report's layout reruns figures and
    /// the report, never an analysis: only stages that draw (a figure or a
    /// table) or lay out the report may reach the figures or report crates.
    #[test]
    fn only_drawing_stages_reach_figure_code() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .parent()
            .unwrap();
        let versions = crate::stage_versions::stage_versions(root);
        let mut offenders = Vec::new();
        for s in stages(&facts()) {
            let file = s.defined_in.replace('\\', "/");
            let v = versions
                .iter()
                .find(|v| file.ends_with(&v.file))
                .unwrap_or_else(|| panic!("no code version for {file}"));
            let draws = s
                .outputs
                .iter()
                // a figure, a table, the recovery section's bias figures, the report
                .any(|o| {
                    ["figure.svg", "table.json", "bias/", "springwing.pdf"].contains(&o.as_str())
                });
            let reaches: Vec<&str> = ["figures", "report"]
                .into_iter()
                .filter(|c| v.crates.contains(*c))
                .collect();
            if !draws && !reaches.is_empty() {
                offenders.push(format!("{} ({}: {})", s.name, v.file, reaches.join(", ")));
            }
        }
        assert!(
            offenders.is_empty(),
            "stages that draw nothing but rerun on a figure or report change:\n{}",
            offenders.join("\n")
        );
    }

    #[test]
    fn only_recovery_reads_the_twins_truth() {
        let readers: Vec<String> = stages(&facts())
            .iter()
            .filter(|s| {
                s.inputs
                    .iter()
                    .any(|i| matches!(i, Input::Stage { output, .. } if output == "truth.json"))
            })
            .map(|s| s.name.clone())
            .collect();
        assert_eq!(readers, ["recovery"]);
    }

    #[test]
    fn every_protocol_file_is_an_experiment_of_the_lab() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/protocols");
        let mut files: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| {
                let p = e.unwrap().path();
                (p.extension()? == "toml").then(|| p.file_stem().unwrap().to_string_lossy().into())
            })
            .collect();
        files.sort();
        let mut known: Vec<String> = lab::EXPERIMENTS.iter().map(|e| e.to_string()).collect();
        known.sort();
        assert_eq!(files, known);
    }

    #[test]
    fn an_analysis_reads_only_its_own_experiments_tables() {
        let all = stages(&facts());
        let reads = |name: &str| -> Vec<String> {
            let s = all.iter().find(|s| s.name == name).unwrap();
            let mut v: Vec<String> = s
                .upstream()
                .filter(|u| u.starts_with("ingest_"))
                .map(String::from)
                .collect();
            v.dedup();
            v
        };
        assert_eq!(reads("ch1_trials"), ["ingest_ch1_sweep"]);
        assert_eq!(reads("moth_trials"), ["ingest_moth_ergometer"]);
        assert_eq!(reads("spring_tests"), ["ingest_spring_characterization"]);
    }

    /// A numeric value of every kind a hand-edited file may hold.
    fn any_number() -> impl proptest::strategy::Strategy<Value = toml::Value> {
        use proptest::prelude::*;
        prop_oneof![
            prop::sample::select(vec![
                0.0,
                -0.0,
                -1.0,
                1.0,
                0.5,
                1e-300,
                1e300,
                -1e300,
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ])
            .prop_map(toml::Value::Float),
            any::<f64>().prop_map(toml::Value::Float),
            (-1.0e6..1.0e6f64).prop_map(toml::Value::Float),
            prop::sample::select(vec![0i64, -1, 1, 2, 3, 1 << 40, i64::MAX, i64::MIN])
                .prop_map(toml::Value::Integer),
            (-1000i64..100_000).prop_map(toml::Value::Integer),
            Just(toml::Value::String("ten".into())),
        ]
    }

    fn numbers(v: &serde_json::Value) -> Option<Vec<f64>> {
        match v {
            serde_json::Value::Number(n) => Some(vec![n.as_f64()?]),
            serde_json::Value::Array(items) => items.iter().map(|x| x.as_f64()).collect(),
            _ => None,
        }
    }

    /// Every numeric parameter of every stage, set to any value (alone, or
    /// as one element of its list): the project takes it exactly as written
    /// or refuses it with an error that names the key, and never panics.
    #[test]
    fn any_value_of_any_parameter_is_taken_as_written_or_refused_naming_its_key() {
        use proptest::test_runner::{Config, TestCaseError, TestRunner};
        let all = stages(&facts());
        let mut slots: Vec<(usize, String, Vec<f64>)> = Vec::new();
        for (i, s) in all.iter().enumerate() {
            let defaults = s.default_params();
            for (key, value) in defaults.as_object().into_iter().flatten() {
                if let Some(numbers) = numbers(value) {
                    slots.push((i, key.clone(), numbers));
                }
            }
        }
        assert!(slots.len() > 150, "{} numeric parameters", slots.len());
        let cases = std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|c| c.parse().ok())
            .unwrap_or(2000);
        let mut runner = TestRunner::new(Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        });
        let input = (
            0..slots.len(),
            any_number(),
            proptest::prelude::any::<proptest::sample::Index>(),
        );
        runner
            .run(&input, |(slot, x, at)| {
                let (i, key, defaults) = &slots[slot];
                let stage = &all[*i];
                // a list keeps its other elements; a scalar is replaced
                let given = if defaults.len() > 1 || stage.default_params()[key].is_array() {
                    let mut items: Vec<toml::Value> =
                        defaults.iter().map(|d| toml::Value::Float(*d)).collect();
                    if !items.is_empty() {
                        items[at.index(defaults.len())] = x;
                    }
                    toml::Value::Array(items)
                } else {
                    x
                };
                let table = toml::Table::from_iter([(key.clone(), given.clone())]);
                let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    stage.resolve_params(&table)
                }))
                .map_err(|_| {
                    TestCaseError::fail(format!("{}: `{key}` = {given} panicked", stage.name))
                })?;
                match result {
                    Err(e) => {
                        let text = format!("{e:#}");
                        proptest::prop_assert!(
                            text.contains(key.as_str()) && text.contains(stage.name.as_str()),
                            "{}: `{key}` = {given}: the error does not name it: {text}",
                            stage.name
                        );
                    }
                    Ok(resolved) => {
                        let written = numbers(&serde_json::to_value(&given).unwrap());
                        proptest::prop_assert_eq!(
                            numbers(&resolved[key]),
                            written,
                            "{}: `{}`",
                            stage.name,
                            key
                        );
                    }
                }
                Ok(())
            })
            .unwrap();
    }

    #[test]
    fn every_stage_accepts_its_own_defaults() {
        for s in stages(&facts()) {
            s.resolve_params(&toml::Table::new())
                .unwrap_or_else(|e| panic!("{}: {e:#}", s.name));
        }
    }
}
