//! Ingest: one stage per experiment reads its raw logs (the virtual lab's,
//! or a lab's own imported logs under `raw_data/<experiment>/`), checks each
//! file, turns each trial into a table in physical units, and lists the
//! trials and the files left out. An analysis reads only the tables of the
//! experiments it analyses ([`reads`], [`experiment_files`]).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use rayon::prelude::*;
use springwing_ingest::{Exclusion, list_logs, read_log, table_path, write_table};

use crate::stage::{Ctx, NoParams, Stage};
use crate::stages::lab;
use crate::table::{self, Col};

/// The ingest stage of an experiment.
pub fn stage_name(experiment: &str) -> String {
    format!("ingest_{experiment}")
}

/// `stage` reads the trial tables of `experiments`.
pub fn reads(mut stage: Stage, experiments: &[&str]) -> Stage {
    for e in experiments {
        stage = stage
            .input(&stage_name(e), "samples/")
            .input(&stage_name(e), "trials.parquet");
    }
    stage
}

/// The trial tables of one experiment: the directory they are in and each
/// table's path relative to it, in index order.
pub fn experiment_files(ctx: &Ctx, experiment: &str) -> Result<(PathBuf, Vec<String>)> {
    let name = stage_name(experiment);
    let index_path = ctx.input(&name, "trials.parquet")?;
    let index = table::read(index_path)?;
    let files = table::strs(&index, "file", index_path)?;
    Ok((ctx.input(&name, "samples/")?.to_path_buf(), files))
}

/// The index of one experiment's trials (`trials.parquet`).
pub fn index_path<'c>(ctx: &'c Ctx, experiment: &str) -> Result<&'c Path> {
    ctx.input(&stage_name(experiment), "trials.parquet")
}

/// Where one experiment's logs come from: its virtual-lab stage, or the
/// experiment's folder of real (imported) logs under `raw_data`.
pub fn ingest(experiment: &str, raw_data: Option<&Path>) -> Stage {
    let stage = Stage::new(&stage_name(experiment), file!(), run_ingest)
        .section("ingest")
        .context("experiment", experiment)
        .outputs(&["samples/", "trials.parquet", "exclusions.parquet"]);
    match raw_data {
        Some(dir) => {
            let dir = dir.join(experiment);
            stage
                .optional_path(&dir.to_string_lossy(), &[])
                .context("raw_data", dir.to_string_lossy())
        }
        None => stage
            .input(&lab::stage_name(experiment), "logs/")
            .context("raw_data", "virtual lab"),
    }
}

/// Reads every log into a table in physical units (`samples/`, one Parquet
/// file per trial, see [`springwing_ingest::write_table`]), lists the trials
/// and the files left out.
fn run_ingest(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let experiment = ctx.context("experiment")?;
    let (dir, files) = logs(ctx, experiment)?;
    let bar = ctx.progress(files.len() as u64, "logs read");
    let out = ctx.output("samples/")?;
    let mut index = TrialIndex::default();
    let mut excluded: Vec<Exclusion> = Vec::new();
    // In batches, so memory stays bounded by one batch of trials.
    for batch in files.chunks(64) {
        // a bad log is an exclusion; a failed write stops the stage
        let read: Vec<Result<Result<springwing_ingest::Trial, Exclusion>>> = batch
            .par_iter()
            .map(|file| {
                bar.inc(1);
                read_trial(file, experiment, &dir, &out)
            })
            .collect();
        for (file, result) in batch.iter().zip(read) {
            let rel = file.strip_prefix(&dir).unwrap_or(file);
            match result? {
                Ok(trial) => match index.log_of(&trial.trial_id) {
                    // the first log (in path order) keeps the id; a second is left out
                    Some(first) => {
                        std::fs::remove_file(out.join(table_path(rel)))?;
                        excluded.push(Exclusion {
                            file: file.clone(),
                            trial: Some(trial.trial_id.clone()),
                            kind: "duplicate".into(),
                            field: Some("trial_id".into()),
                            message: format!(
                                "trial id `{}` is also the id of {first}",
                                trial.trial_id
                            ),
                        });
                    }
                    None => index.push(rel, &trial),
                },
                Err(e) => excluded.push(e),
            }
        }
    }
    bar.finish_and_clear();
    ctx.metric("trials", index.file.len())?;
    ctx.metric("excluded", excluded.len())?;
    ctx.metric("samples", index.samples.iter().sum::<i64>())?;
    table::write(&ctx.output("trials.parquet")?, index.columns())?;
    table::write(
        &ctx.output("exclusions.parquet")?,
        exclusion_columns(&excluded, &dir),
    )
}

/// The directory the experiment's logs are listed under, and the logs (an
/// empty list is an error naming where they were looked for).
fn logs(ctx: &Ctx, experiment: &str) -> Result<(PathBuf, Vec<PathBuf>)> {
    let source = ctx.context("raw_data")?;
    let dir: PathBuf = if source == "virtual lab" {
        ctx.input(&lab::stage_name(experiment), "logs/")?
            .to_path_buf()
    } else {
        // logs are listed relative to raw_data, as `<experiment>/<file>`
        ctx.path(source)?
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default()
    };
    let files = if source == "virtual lab" || ctx.path(source)?.is_dir() {
        list_logs(&dir.join(experiment))
            .with_context(|| format!("listing logs in {}", dir.join(experiment).display()))?
    } else {
        Vec::new()
    };
    if files.is_empty() {
        anyhow::bail!("no logs found in {}", dir.join(experiment).display());
    }
    Ok((dir, files))
}

/// One log read, checked and written as its table under `out`: the trial,
/// or why it is left out (an error only when the table cannot be written).
fn read_trial(
    file: &Path,
    experiment: &str,
    dir: &Path,
    out: &Path,
) -> Result<Result<springwing_ingest::Trial, Exclusion>> {
    let trial = match read_log(file) {
        Ok(trial) => trial,
        Err(e) => return Ok(Err(Exclusion::from(&e))),
    };
    if trial.experiment != experiment {
        return Ok(Err(Exclusion {
            file: file.to_path_buf(),
            trial: Some(trial.trial_id.clone()),
            kind: "experiment".into(),
            field: Some("experiment".into()),
            message: format!(
                "the log is a `{}` trial but lies in the `{experiment}` folder",
                trial.experiment
            ),
        }));
    }
    if let Err(e) = springwing_ingest::schema::check_metadata(&trial) {
        return Ok(Err(Exclusion::from(&e)));
    }
    let rel = file.strip_prefix(dir).unwrap_or(file);
    write_table(&out.join(table_path(rel)), &trial)?;
    Ok(Ok(trial))
}

/// `exclusions.parquet`: each left-out file (relative to `dir`), its trial,
/// the kind and field of the problem, and the message.
fn exclusion_columns(excluded: &[Exclusion], dir: &Path) -> Vec<Col> {
    vec![
        Col::str(
            "file",
            excluded
                .iter()
                .map(|e| {
                    e.file
                        .strip_prefix(dir)
                        .unwrap_or(&e.file)
                        .display()
                        .to_string()
                })
                .collect(),
        ),
        Col::str(
            "trial",
            excluded
                .iter()
                .map(|e| e.trial.clone().unwrap_or_default())
                .collect(),
        ),
        Col::str("kind", excluded.iter().map(|e| e.kind.clone()).collect()),
        Col::str(
            "field",
            excluded
                .iter()
                .map(|e| e.field.clone().unwrap_or_default())
                .collect(),
        ),
        Col::str(
            "message",
            // relative paths only: the same bad log gives the same table
            // (and report) in any checkout
            excluded
                .iter()
                .map(|e| e.message.replace(&format!("{}/", dir.display()), ""))
                .collect(),
        ),
    ]
}

/// One row per readable trial: its table, its log, what it is, and its metadata.
#[derive(Default)]
struct TrialIndex {
    file: Vec<String>,
    log: Vec<String>,
    experiment: Vec<String>,
    trial: Vec<String>,
    rig: Vec<String>,
    source: Vec<String>,
    samples: Vec<i64>,
    metadata: Vec<String>,
}

impl TrialIndex {
    /// The log already listed under `trial`, if any.
    fn log_of(&self, trial: &str) -> Option<&str> {
        self.trial
            .iter()
            .position(|t| t == trial)
            .map(|i| self.log[i].as_str())
    }

    fn push(&mut self, log: &Path, t: &springwing_ingest::Trial) {
        let slashed = |p: &Path| p.to_string_lossy().replace('\\', "/");
        self.file.push(slashed(&table_path(log)));
        self.log.push(slashed(log));
        self.experiment.push(t.experiment.clone());
        self.trial.push(t.trial_id.clone());
        self.rig.push(t.rig.clone());
        self.source.push(t.source.clone());
        self.samples.push(t.n_samples() as i64);
        self.metadata
            .push(serde_json::to_string(&t.metadata).unwrap_or_default());
    }
    fn columns(self) -> Vec<Col> {
        vec![
            Col::str("file", self.file),
            Col::str("log", self.log),
            Col::str("experiment", self.experiment),
            Col::str("trial_id", self.trial),
            Col::str("rig", self.rig),
            Col::str("source", self.source),
            Col::i64("samples", self.samples),
            Col::str("metadata", self.metadata),
        ]
    }
}
