//! `springwing study --set SECTION.KEY=v1,v2,…`: a parameter study. Every
//! point of the grid of values is an ordinary run with those parameters
//! (its exports under `reports/out/study/point-<i>/`); a stage the values do
//! not reach has the same key at every point and is computed once.
//! `study.csv` lists, as `diff` does between two runs, every metric whose
//! value differs between the points, one column per point.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::engine::RunOptions;
use crate::project;
use crate::store::write_atomic;

/// One `--set SECTION.KEY=v1,v2,…`.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub section: String,
    pub key: String,
    pub values: Vec<toml::Value>,
}

/// Reads `SECTION.KEY=v1,v2,…`; each value is read as TOML (`60`, `0.5`,
/// `"rk4"`), a bare word as text.
pub fn parse_axis(text: &str) -> Result<Axis> {
    let (name, values) = text
        .split_once('=')
        .with_context(|| format!("--set {text}: expected SECTION.KEY=v1,v2,…"))?;
    let (section, key) = name
        .trim()
        .split_once('.')
        .with_context(|| format!("--set {text}: expected SECTION.KEY before `=`"))?;
    let values: Vec<toml::Value> = values
        .split(',')
        .map(|v| {
            let v = v.trim();
            toml::from_str::<toml::Table>(&format!("v = {v}"))
                .ok()
                .and_then(|mut t| t.remove("v"))
                .unwrap_or_else(|| toml::Value::String(v.to_string()))
        })
        .collect();
    if values.is_empty() || section.is_empty() || key.is_empty() {
        bail!("--set {text}: expected SECTION.KEY=v1,v2,…");
    }
    Ok(Axis {
        section: section.to_string(),
        key: key.to_string(),
        values,
    })
}

/// Every combination of the axes' values, first axis slowest.
pub fn grid(axes: &[Axis]) -> Vec<Vec<(usize, toml::Value)>> {
    let mut points: Vec<Vec<(usize, toml::Value)>> = vec![Vec::new()];
    for (a, axis) in axes.iter().enumerate() {
        points = points
            .into_iter()
            .flat_map(|p| {
                axis.values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push((a, v.clone()));
                    q
                })
            })
            .collect();
    }
    points
}

/// Runs `targets` (all when empty) at every grid point and writes
/// `<out>/study/study.csv`; returns its path.
pub fn run(
    root: &Path,
    config_path: Option<&Path>,
    profile: Option<&str>,
    axes: &[Axis],
    targets: &[String],
    opts: &RunOptions,
) -> Result<PathBuf> {
    let base = project::load_config(root, config_path)?;
    let chosen = profile.map_or(base.default_profile.clone(), str::to_string);
    let dir = root.join(&base.out_dir).join("study");
    let points = grid(axes);
    let mut labels = Vec::new();
    // (stage, metric) → its value at each point
    let mut table: BTreeMap<(String, String), Vec<Option<String>>> = BTreeMap::new();
    for (i, point) in points.iter().enumerate() {
        let mut config = base.clone();
        let mut label = Vec::new();
        for (a, value) in point {
            let axis = &axes[*a];
            // the run's profile overrides a section, so the value goes where it wins
            let section = match config.profile.get_mut(&chosen) {
                Some(p) => p.stages.entry(axis.section.clone()).or_default(),
                None => config.stages.entry(axis.section.clone()).or_default(),
            };
            section.insert(axis.key.clone(), value.clone());
            label.push(format!("{}.{}={value}", axis.section, axis.key));
        }
        config.out_dir = dir.join(format!("point-{i}"));
        // a refused value came from the command line, not from a line of the file
        config.source = None;
        eprintln!(
            "study: point {} of {}: {}",
            i + 1,
            points.len(),
            label.join(" ")
        );
        let project = project::open_with(root, config, profile)?;
        let all = if targets.is_empty() {
            project.all_names()
        } else {
            targets.to_vec()
        };
        let outcomes = project
            .run(&all, opts)
            .with_context(|| format!("study point {}", label.join(" ")))?;
        for o in &outcomes {
            let path = project.store.outputs_dir(&o.key).join("metrics.json");
            let metrics: serde_json::Value = serde_json::from_slice(&std::fs::read(&path)?)
                .with_context(|| format!("reading {}", path.display()))?;
            for (name, value) in metrics.as_object().into_iter().flatten() {
                let cells = table
                    .entry((o.stage.clone(), name.clone()))
                    .or_insert_with(|| vec![None; points.len()]);
                cells[i] = Some(value.to_string());
            }
        }
        labels.push(label.join(" "));
    }
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["stage".to_string(), "metric".to_string()];
    header.extend(labels);
    w.write_record(&header)?;
    for ((stage, metric), cells) in &table {
        // only what the study moved
        if cells.iter().all(|c| c == &cells[0]) {
            continue;
        }
        let mut row = vec![stage.clone(), metric.clone()];
        row.extend(cells.iter().map(|c| c.clone().unwrap_or_default()));
        w.write_record(&row)?;
    }
    let path = dir.join("study.csv");
    write_atomic(&path, &w.into_inner().context("writing study.csv")?)?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_axis_reads_numbers_words_and_names_what_is_wrong() {
        let a = parse_axis("fig3_6.frequencies=60, 80").unwrap();
        assert_eq!(
            (a.section.as_str(), a.key.as_str()),
            ("fig3_6", "frequencies")
        );
        assert_eq!(
            a.values,
            [toml::Value::Integer(60), toml::Value::Integer(80)]
        );
        let b = parse_axis("ch4_sim.method=rk4,\"ode3\",0.5").unwrap();
        assert_eq!(
            b.values,
            [
                toml::Value::String("rk4".into()),
                toml::Value::String("ode3".into()),
                toml::Value::Float(0.5)
            ]
        );
        for bad in ["frequencies=60", "fig3_6.frequencies", ".k=1"] {
            assert!(parse_axis(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_grid_is_every_combination_first_axis_slowest() {
        let a = parse_axis("s.a=1,2").unwrap();
        let b = parse_axis("s.b=3,4,5").unwrap();
        let g = grid(&[a, b]);
        assert_eq!(g.len(), 6);
        let first: Vec<i64> = g.iter().map(|p| p[0].1.as_integer().unwrap()).collect();
        assert_eq!(first, [1, 1, 1, 2, 2, 2]);
        let second: Vec<i64> = g.iter().map(|p| p[1].1.as_integer().unwrap()).collect();
        assert_eq!(second, [3, 4, 5, 3, 4, 5]);
    }
}
