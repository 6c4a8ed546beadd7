//! Every stage of springwing, in thesis order. Add a stage here and nowhere else.

use crate::stage::Stage;
use crate::stages::report::RunFacts;
use crate::stages::{app_c, ch3_4_experiment};
use crate::stages::{ch1, ch1_experiment, ch2, ch3, ch4_phylogeny, lab, report, scorecard};
use crate::stages::{ch1_simulation, ch2_experiment};
use crate::stages::{ch1_springs, ingest, placeholders, recovery};
use crate::stages::{ch3_simulation, ch4_muscle, ch4_robobee, ch4_simulation};

pub fn stages(facts: &RunFacts) -> Vec<Stage> {
    let all = vec![
        // Chapter 1 — dimensional analysis of spring-wing systems
        ch1::efficiency_theory(),
        ch1::ch1_wing_constants(),
        // Chapter 1 — photo/diagram figures, spring characterisation (Figs 1.1a–1.3)
        placeholders::figure("fig1_1a"),
        placeholders::figure("fig1_2"),
        placeholders::figure("fig1_3a"),
        ch1_springs::spring_tests(),
        ch1_springs::fig1_3(),
        ch1_experiment::ch1_trials(),
        ch1_experiment::ch1_resonance(),
        ch1_springs::fig1_4(),
        ch1_experiment::fig1_5(),
        // Chapter 1 — the matching simulations, analysed as the experiment (Figs 1.5–1.7)
        ch1_simulation::ch1_sim_sweep(),
        ch1_simulation::ch1_sim_resonance(),
        ch1_simulation::fig1_5_sim(),
        ch1_simulation::fig1_6a(),
        ch1_simulation::fig1_6b(),
        ch1_simulation::fig1_6c(),
        ch1_experiment::fig1_7(),
        ch1_simulation::fig1_7_sim(),
        ch1_experiment::fig1_8a(),
        ch1_experiment::fig1_8b(),
        ch1::fig1_9a(),
        ch1::fig1_9b(),
        // Chapter 1 — efficiency of the non-dimensional series wing (Fig 1.10)
        ch1_simulation::fig1_10a(),
        ch1_simulation::ch1_nondim_curves(),
        ch1_simulation::fig1_10b(),
        ch1_simulation::fig1_10c(),
        // Chapter 2 — energetic and control tradeoffs
        placeholders::figure("fig2_1bc"),
        ch2::fig2_2ab(),
        ch2::fig2_2c(),
        ch2::ch2_closed_forms(),
        placeholders::figure("fig2_3"),
        // Chapter 2 — experiments: configurations, responsiveness, cross-flow (App. B.1)
        ch2_experiment::table2_1(),
        ch2_experiment::table2_2(),
        ch2_experiment::ch2_transients(),
        ch2_experiment::fig2_4a(),
        ch2_experiment::fig2_4b(),
        ch2_experiment::fig2_4c(),
        ch2_experiment::table2_3(),
        ch2_experiment::ch2_crossflow(),
        placeholders::figure("fig2_5a"),
        ch2_experiment::fig2_5b(),
        ch2_experiment::fig2_5c(),
        ch2_experiment::fig2_5d(),
        ch2_experiment::fig2_6(),
        ch2_experiment::fig_b1(),
        // Chapter 3 — self-excited flapping: the dSA model
        placeholders::figure("fig3_1"),
        placeholders::figure("fig3_2ab"),
        ch3::fig3_3(),
        ch3::fig3_4(),
        ch3::fig3_5(),
        ch3::dsa_rate_ratios(),
        // Chapter 3 — work and power, the bumblebee limit cycles (Figs 3.6–3.7, Table 3.1)
        ch3_simulation::fig3_6(),
        ch3_simulation::table3_1(),
        ch3_simulation::fig3_7_sweep(),
        ch3_simulation::fig3_7a(),
        ch3_simulation::fig3_7b(),
        placeholders::figure("fig3_8"),
        // Chapter 3 — the asynchronous roboflapper and robobee experiments (Figs 3.9–3.12c)
        ch3_4_experiment::ch3_4_trials(),
        ch3_4_experiment::fig3_9(),
        ch3_4_experiment::fig3_10(),
        ch3_4_experiment::fig3_11(),
        placeholders::figure("fig3_12ab"),
        ch3_4_experiment::fig3_12c(),
        // Chapter 4 / App. D — the hawkmoth synch-asynch simulations and parameter tables
        ch4_simulation::table_d1(),
        ch4_simulation::table_d2(),
        ch4_simulation::table_d3(),
        ch4_simulation::ch4_tuning(),
        ch4_simulation::ch4_estimates(),
        placeholders::figure("fig4_2a"),
        // Chapter 4 — hawkmoth muscle on the ergometer (Fig 4.2)
        ch4_muscle::moth_trials(),
        ch4_muscle::fig4_2(),
        ch4_simulation::ch4_estimates_lab(),
        app_c::fig4_2d(),
        placeholders::figure("fig4_3adg"),
        ch4_simulation::fig4_3_sweep(),
        ch4_simulation::fig4_3b(),
        ch4_simulation::fig4_3c(),
        // Chapter 4 — robot sweeps, transitions and entrainment (Figs 4.3e–f, 4.6, D.5, D.6)
        ch3_4_experiment::fig4_3ef(),
        ch4_robobee::robobee_analysis(),
        ch4_robobee::fig4_3hi(),
        ch4_simulation::fig4_4a(),
        placeholders::figure("fig4_4bc"),
        ch4_simulation::fig4_5(),
        ch3_4_experiment::fig4_6(),
        ch3_4_experiment::fig_d5(),
        ch4_robobee::fig_d6(),
        ch4_simulation::fig_d7(),
        ch4_simulation::fig_d8a(),
        ch4_simulation::fig_d8b(),
        // Chapter 4 — phylogenetic reconstruction of flight-muscle type (App. D.1.1)
        placeholders::figure("fig4_1a"),
        placeholders::figure("fig4_1b"),
        ch4_phylogeny::asr(),
        ch4_phylogeny::fig4_1c(),
        ch4_phylogeny::asr_stochastic_map(),
        ch4_phylogeny::fig4_1d(),
        ch4_phylogeny::fig_d1(),
        ch4_phylogeny::fig_d2(),
        ch4_phylogeny::fig_d3(),
        ch4_phylogeny::table_s2(),
        ch4_phylogeny::asr_models(),
        // Appendix C — Eq C.1 fits to Molloy et al.'s curves (when digitised curves are given)
        app_c::fig_c2(),
        app_c::fig_c3(),
        // Appendices — photo/diagram figures (Figs A.1, C.4, D.4)
        placeholders::figure("fig_a1"),
        placeholders::figure("fig_c4"),
        placeholders::figure("fig_d4"),
    ];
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
    let findings = recovery::findings(&all);
    all.push(findings);
    let scorecard = scorecard::scorecard(&all);
    all.push(scorecard);
    let report = report::report(&all, facts);
    all.push(report);
    all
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
}
