//! `springwing ensemble`: the pipeline for many seeds, so a reader can tell a
//! result of the physics from one seed's noise. Each seed is an ordinary run
//! with that seed (its exports under `ensemble/seed-<n>/`); stages that use
//! no seed have the same key in every member and run once, through the
//! cache, and a member already computed is not computed again (an
//! interrupted ensemble resumes). `ensemble.csv` gives, for every numeric
//! metric of a seeded stage, its spread over the seeds, and for every tested
//! finding the share of seeds in which it holds.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use springwing_metrics::spread::spread;

use crate::engine::{Outcome, Project, RunOptions};
use crate::project;
use crate::stages::evidence;
use crate::store::write_atomic;

/// One row of `ensemble.csv`.
struct Row {
    kind: &'static str,
    stage: String,
    name: String,
    values: Vec<f64>,
}

/// Runs `targets` (all when empty) once per seed and writes
/// `<out>/ensemble/ensemble.csv`; returns its path.
pub fn run(
    root: &Path,
    config_path: Option<&Path>,
    profile: Option<&str>,
    seeds: &[u64],
    targets: &[String],
    opts: &RunOptions,
) -> Result<PathBuf> {
    let base = project::load_config(root, config_path)?;
    let dir = root.join(&base.out_dir).join("ensemble");
    let mut members: Vec<(u64, Project, Vec<Outcome>)> = Vec::new();
    for (i, &seed) in seeds.iter().enumerate() {
        eprintln!("ensemble: seed {seed} ({} of {})", i + 1, seeds.len());
        let mut config = base.clone();
        config.seed = seed;
        config.out_dir = dir.join(format!("seed-{seed}"));
        let project = project::open_with(root, config, profile)?;
        let all = if targets.is_empty() {
            project.all_names()
        } else {
            targets.to_vec()
        };
        let outcomes = project
            .run(&all, opts)
            .with_context(|| format!("ensemble member with seed {seed}"))?;
        members.push((seed, project, outcomes));
    }
    let rows = summarise(&members)?;
    let path = dir.join("ensemble.csv");
    write_atomic(&path, to_csv(&rows).as_bytes())?;
    Ok(path)
}

/// Every numeric metric of the seeded stages and every finding, over the members.
fn summarise(members: &[(u64, Project, Vec<Outcome>)]) -> Result<Vec<Row>> {
    let mut rows: BTreeMap<(&'static str, String, String), Vec<f64>> = BTreeMap::new();
    for (_, project, outcomes) in members {
        let mut memo = BTreeMap::new();
        for o in outcomes {
            if !seed_dependent(project, &o.stage, &mut memo)? {
                continue;
            }
            let outputs = project.store.outputs_dir(&o.key);
            let metrics: serde_json::Value = read_json(&outputs.join("metrics.json"))?;
            for (name, value) in metrics.as_object().into_iter().flatten() {
                if let Some(x) = value.as_f64() {
                    rows.entry(("metric", o.stage.clone(), name.clone()))
                        .or_default()
                        .push(x);
                }
            }
            let findings = outputs.join(evidence::FINDINGS);
            if o.stage != "findings" && findings.is_file() {
                let list: Vec<serde_json::Value> =
                    serde_json::from_value(read_json(&findings)?).unwrap_or_default();
                for f in list {
                    let name = format!(
                        "{}: {}",
                        f["figure"].as_str().unwrap_or(""),
                        f["finding"].as_str().unwrap_or("")
                    );
                    let holds = if f["holds"].as_bool() == Some(true) {
                        1.0
                    } else {
                        0.0
                    };
                    rows.entry(("finding", o.stage.clone(), name))
                        .or_default()
                        .push(holds);
                }
            }
        }
    }
    Ok(rows
        .into_iter()
        .map(|((kind, stage, name), values)| Row {
            kind,
            stage,
            name,
            values,
        })
        .collect())
}

/// Whether a stage's result can change with the seed: it uses the seed, or
/// reads the output of a stage that can.
fn seed_dependent(
    project: &Project,
    name: &str,
    memo: &mut BTreeMap<String, bool>,
) -> Result<bool> {
    if let Some(&known) = memo.get(name) {
        return Ok(known);
    }
    let stage = project.stage(name)?;
    let mut dependent = stage.uses_seed;
    for up in stage.upstream() {
        if dependent {
            break;
        }
        dependent = seed_dependent(project, up, memo)?;
    }
    memo.insert(name.to_string(), dependent);
    Ok(dependent)
}

fn read_json(path: &Path) -> Result<serde_json::Value> {
    serde_json::from_slice(&std::fs::read(path)?)
        .with_context(|| format!("reading {}", path.display()))
}

/// `kind, stage, name, seeds, mean, sd, q05, q95, holds`: for a finding,
/// `holds` is the share of seeds in which it holds and the spread is empty.
fn to_csv(rows: &[Row]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let num = |x: f64| {
        if x.is_finite() {
            format!("{x:?}")
        } else {
            String::new()
        }
    };
    w.write_record([
        "kind", "stage", "name", "seeds", "mean", "sd", "q05", "q95", "holds",
    ])
    .expect("in memory");
    for r in rows {
        let s = spread(&r.values);
        let record = if r.kind == "finding" {
            [
                r.kind.to_string(),
                r.stage.clone(),
                r.name.clone(),
                r.values.len().to_string(),
                String::new(),
                String::new(),
                String::new(),
                String::new(),
                num(s.mean),
            ]
        } else {
            [
                r.kind.to_string(),
                r.stage.clone(),
                r.name.clone(),
                s.n.to_string(),
                num(s.mean),
                num(s.sd),
                num(s.q05),
                num(s.q95),
                String::new(),
            ]
        };
        w.write_record(&record).expect("in memory");
    }
    String::from_utf8(w.into_inner().expect("in memory")).expect("utf-8")
}
