//! Plans, checks and runs the DAG of stages against the store.
//!
//! * [`key`]: a stage's key parts and why they differ ([`Dirty`]);
//! * [`graph`]: dependency order and scheduling priorities;
//! * [`schedule`]: the run itself, on a pool of workers;
//! * [`manifest`]: exports, the manifest, the run log.
//!
//! This module holds the project and what happens to one stage.

mod graph;
pub mod key;
mod manifest;
mod schedule;

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use serde::Serialize;

pub use key::{Dirty, KeyParts, path_digest};
use manifest::RunLog;

use crate::code_version;
use crate::config::Config;
use crate::rules::Refusal;
use crate::stage::{Ctx, Input, Stage};
use crate::store::{self, Check, Store};

/// A stage's standing before a run.
#[derive(Debug, Clone, PartialEq)]
pub enum Standing {
    Fresh { key: String },
    Stale { reasons: Vec<Dirty> },
}

/// Whether a stage computed its outputs in a run or reused them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Ran,
    Cached,
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(match self {
            Status::Ran => "ran",
            Status::Cached => "cached",
        })
    }
}

/// How a stage ended in a run.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    pub stage: String,
    pub key: String,
    pub status: Status,
    pub seconds: f64,
    pub parts: KeyParts,
    pub outputs: BTreeMap<String, String>,
}

pub struct RunOptions {
    pub jobs: usize,
    /// Share the store with other runs (the members of an ensemble, each
    /// with its own output directory) instead of taking it alone.
    pub shared: bool,
    pub force: Vec<String>,
    /// Re-hash every cached file rather than trusting unchanged size and mtime.
    pub verify: bool,
    pub quiet: bool,
}

/// A project: its root, configuration, chosen profile, stages and store.
pub struct Project {
    pub root: PathBuf,
    pub config: Config,
    pub profile: String,
    pub stages: Vec<Stage>,
    index: HashMap<String, usize>,
    params: Vec<serde_json::Value>,
    pub store: Store,
}

impl Project {
    pub fn new(
        root: &Path,
        config: Config,
        profile: Option<&str>,
        stages: Vec<Stage>,
    ) -> Result<Self> {
        let profile = profile
            .map(str::to_string)
            .unwrap_or_else(|| config.default_profile.clone());
        let mut index = HashMap::new();
        for (i, s) in stages.iter().enumerate() {
            if index.insert(s.name.clone(), i).is_some() {
                bail!("two stages are named `{}`", s.name);
            }
            if code_version::of_file(s.defined_in).is_none() {
                bail!(
                    "stage `{}` is defined in {}, which has no derived code version (stages live in pipeline/src/stages/)",
                    s.name,
                    s.defined_in
                );
            }
        }
        for s in &stages {
            for input in &s.inputs {
                if let Input::Stage { stage: up, output } = input {
                    let Some(&j) = index.get(up) else {
                        bail!("stage `{}` reads from unknown stage `{up}`", s.name);
                    };
                    if output != "metrics.json" && !stages[j].outputs.contains(output) {
                        bail!(
                            "stage `{}` reads `{up}:{output}`, but `{up}` has outputs {:?}",
                            s.name,
                            stages[j].outputs
                        );
                    }
                }
            }
        }
        let sections: BTreeSet<&str> = stages.iter().map(|s| s.section.as_str()).collect();
        config.check_sections(&sections.iter().copied().collect::<Vec<_>>())?;
        config.section("", &profile)?; // an unknown profile is named first
        let mut params = Vec::new();
        for s in &stages {
            // every profile's values are checked, not only this run's: a bad
            // value is reported where it is written, whichever profile runs
            for p in config.profiles() {
                let value = s
                    .resolve_params(&config.section(&s.section, p)?)
                    .map_err(|e| {
                        let at = e
                            .downcast_ref::<Refusal>()
                            .map(|r| config.locate(&s.section, p, &r.key));
                        match at {
                            Some(at) => e.context(at),
                            None => e,
                        }
                    })?;
                if p == profile {
                    params.push(value);
                }
            }
        }
        let store = Store::open(&root.join(&config.cache_dir))?;
        let project = Project {
            root: root.to_path_buf(),
            config,
            profile,
            stages,
            index,
            params,
            store,
        };
        project.topo_order(&project.all_names())?;
        Ok(project)
    }

    pub fn all_names(&self) -> Vec<String> {
        self.stages.iter().map(|s| s.name.clone()).collect()
    }

    pub fn stage(&self, name: &str) -> Result<&Stage> {
        self.index
            .get(name)
            .map(|&i| &self.stages[i])
            .ok_or_else(|| {
                anyhow!(
                    "unknown stage `{name}`; stages are: {}",
                    self.all_names().join(", ")
                )
            })
    }

    pub fn params_of(&self, name: &str) -> &serde_json::Value {
        &self.params[self.index[name]]
    }

    pub fn out_dir(&self) -> PathBuf {
        self.root.join(&self.config.out_dir)
    }

    /// The key parts of a stage given the digests of its upstream outputs.
    fn parts(
        &self,
        stage: &Stage,
        upstream: &HashMap<String, BTreeMap<String, String>>,
    ) -> Result<KeyParts> {
        let mut inputs = BTreeMap::new();
        for input in &stage.inputs {
            let digest = match input {
                Input::Stage { stage: up, output } => upstream
                    .get(up)
                    .and_then(|o| o.get(output).cloned())
                    .ok_or_else(|| anyhow!("output `{up}:{output}` is not available"))?,
                Input::Path {
                    path,
                    optional: true,
                    ..
                } if !self.root.join(path).exists() => "absent".to_string(),
                Input::Path { path, exts, .. } => path_digest(&self.root.join(path), exts)
                    .with_context(|| {
                        format!("input {} of stage `{}`", path.display(), stage.name)
                    })?,
            };
            inputs.insert(input.id(), digest);
        }
        Ok(KeyParts {
            stage: stage.name.clone(),
            code: code_version::of_file(stage.defined_in)
                .expect("checked at load")
                .to_string(),
            toolchain: code_version::toolchain(stage.defined_in),
            params: self.params_of(&stage.name).clone(),
            inputs,
            seed: stage.uses_seed.then_some(self.config.seed),
            context: stage.context.clone(),
        })
    }

    /// The stage's exported files that are missing from the output directory
    /// or differ from the outputs they were copied from.
    fn unpublished(&self, stage: &Stage, outputs: &BTreeMap<String, String>) -> Vec<Dirty> {
        stage
            .exports
            .iter()
            .filter_map(|(output, dest)| {
                let path = self.out_dir().join(dest);
                let file = path
                    .strip_prefix(&self.root)
                    .unwrap_or(&path)
                    .display()
                    .to_string();
                if !path.is_file() {
                    return Some(Dirty::Unpublished {
                        file,
                        missing: true,
                    });
                }
                let same = store::hash_file(&path).ok().as_ref() == outputs.get(output);
                (!same).then_some(Dirty::Unpublished {
                    file,
                    missing: false,
                })
            })
            .collect()
    }

    fn last_parts(&self, stage: &str) -> Option<KeyParts> {
        let text = fs::read_to_string(self.store.state_path(stage)).ok()?;
        serde_json::from_str(&text).ok()
    }

    /// Each stage's standing, in dependency order, without running anything.
    pub fn status(&self, targets: &[String]) -> Result<Vec<(String, Standing)>> {
        let mut known: HashMap<String, BTreeMap<String, String>> = HashMap::new();
        let mut out = Vec::new();
        for name in self.topo_order(targets)? {
            let stage = self.stage(&name)?;
            let stale_up: Vec<&str> = stage
                .upstream()
                .filter(|u| !known.contains_key(*u))
                .collect();
            let standing = if !stale_up.is_empty() {
                let mut ups: Vec<&str> = stale_up;
                ups.dedup();
                Standing::Stale {
                    reasons: ups
                        .iter()
                        .map(|u| Dirty::UpstreamReruns {
                            stage: u.to_string(),
                        })
                        .collect(),
                }
            } else {
                let parts = self.parts(stage, &known)?;
                let key = parts.key();
                match self.store.check(&key, false) {
                    Check::Valid => {
                        let entry = self.store.load(&key).expect("valid entry loads");
                        let unpublished = self.unpublished(stage, &entry.outputs);
                        known.insert(name.clone(), entry.outputs);
                        if unpublished.is_empty() {
                            Standing::Fresh { key }
                        } else {
                            Standing::Stale {
                                reasons: unpublished,
                            }
                        }
                    }
                    Check::Corrupt(why) => Standing::Stale {
                        reasons: vec![Dirty::Corrupt { why }],
                    },
                    Check::Missing => {
                        let reasons = match self.last_parts(&name) {
                            None => vec![Dirty::NeverRun],
                            Some(old) => {
                                let r = parts.reasons(&old);
                                if r.is_empty() {
                                    vec![Dirty::EntryRemoved]
                                } else {
                                    r
                                }
                            }
                        };
                        Standing::Stale { reasons }
                    }
                }
            };
            out.push((name, standing));
        }
        Ok(out)
    }

    fn run_one(
        &self,
        name: &str,
        upstream: &HashMap<String, BTreeMap<String, String>>,
        up_keys: &HashMap<String, String>,
        opts: &RunOptions,
        multi: &indicatif::MultiProgress,
        log: &RunLog,
    ) -> Result<Outcome> {
        let stage = self.stage(name)?;
        let parts = self.parts(stage, upstream)?;
        let key = parts.key();
        let forced = opts.force.iter().any(|f| f == name);
        // one run at a time computes an entry; another waits, then finds it
        let _computing = self.store.entry_lock(&key)?;
        let mut corrupt = None;
        if !forced {
            match self.reuse(stage, &key, opts.verify, multi, log)? {
                Reuse::Cached(outputs) => {
                    return Ok(Outcome {
                        stage: name.into(),
                        key,
                        status: Status::Cached,
                        seconds: 0.0,
                        parts,
                        outputs,
                    });
                }
                Reuse::Recompute(dirty) => corrupt = dirty,
            }
        }
        let reasons: Vec<String> = if forced {
            vec![Dirty::Forced]
        } else if let Some(c) = corrupt {
            vec![c]
        } else {
            self.last_parts(name)
                .map_or(vec![Dirty::NeverRun], |old| parts.reasons(&old))
        }
        .iter()
        .map(|r| r.to_string())
        .collect();
        log.event(
            &serde_json::json!({"event": "start", "stage": name, "key": key, "why": reasons}),
        );
        let (outputs, seconds) = self.compute(stage, &key, &parts, up_keys, multi)?;
        if !opts.quiet {
            say(
                multi,
                format!(
                    "  ran     {name:<28} {seconds:>8.2} s   ({})",
                    reasons.join("; ")
                ),
            );
        }
        log.event(
            &serde_json::json!({"event": "ran", "stage": name, "key": key, "seconds": seconds}),
        );
        Ok(Outcome {
            stage: name.into(),
            key,
            status: Status::Ran,
            seconds,
            parts,
            outputs,
        })
    }

    /// Whether the store's entry for `key` can be reused: a corrupt entry is
    /// evicted (and named as the reason to recompute).
    fn reuse(
        &self,
        stage: &Stage,
        key: &str,
        verify: bool,
        multi: &indicatif::MultiProgress,
        log: &RunLog,
    ) -> Result<Reuse> {
        let name = &stage.name;
        // exported outputs are re-hashed whatever their size and mtime:
        // damaged bytes must never reach the output directory
        let exported: Vec<&str> = stage.exports.iter().map(|(o, _)| o.as_str()).collect();
        let check = match self.store.check(key, verify) {
            Check::Valid => self.store.check_outputs(key, &exported),
            other => other,
        };
        Ok(match check {
            Check::Valid => {
                let entry = self.store.load(key).expect("valid entry loads");
                log.event(&serde_json::json!({"event": "cached", "stage": name, "key": key}));
                Reuse::Cached(entry.outputs)
            }
            Check::Corrupt(why) => {
                say(multi, format!("  corrupt {name}: {why}; recomputing"));
                log.event(
                    &serde_json::json!({"event": "corrupt", "stage": name, "key": key, "why": why}),
                );
                self.store.evict(key)?;
                Reuse::Recompute(Some(Dirty::Corrupt { why }))
            }
            Check::Missing => Reuse::Recompute(None),
        })
    }

    /// Runs the stage in a scratch directory and publishes its outputs (and
    /// its metrics) under `key`: the published digests and the seconds taken.
    fn compute(
        &self,
        stage: &Stage,
        key: &str,
        parts: &KeyParts,
        up_keys: &HashMap<String, String>,
        multi: &indicatif::MultiProgress,
    ) -> Result<(BTreeMap<String, String>, f64)> {
        let name = stage.name.as_str();
        let work = self.store.begin(key)?;
        let mut inputs = BTreeMap::new();
        for input in &stage.inputs {
            let path = match input {
                Input::Stage { stage: up, output } => {
                    self.store.outputs_dir(&up_keys[up]).join(output)
                }
                Input::Path { path, .. } => self.root.join(path),
            };
            inputs.insert(input.id(), (path, parts.inputs[&input.id()].clone()));
        }
        let ctx = Ctx {
            stage: name.into(),
            key: key.to_string(),
            inputs,
            out_dir: work.join("outputs"),
            outputs: stage.outputs.clone(),
            seed: parts.seed,
            params_digest: blake3::hash(parts.params.to_string().as_bytes())
                .to_hex()
                .to_string(),
            context: stage.context.clone(),
            progress: multi.clone(),
            metrics: Mutex::new(BTreeMap::new()),
        };
        let started = Instant::now();
        // A panic inside a stage fails that stage, like an error: the run
        // goes on with the others and ends, releasing the store's lock.
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            stage.execute(&ctx, &parts.params)
        }))
        .unwrap_or_else(|panic| Err(anyhow!("panicked: {}", panic_message(&*panic))));
        if let Err(e) = result {
            let _ = fs::remove_dir_all(&work);
            return Err(e);
        }
        let metrics = ctx.metrics.into_inner().unwrap();
        fs::write(
            work.join("outputs/metrics.json"),
            serde_json::to_string_pretty(&metrics)?,
        )?;
        // a stage killed mid-publication
        fault_point(name);
        let seconds = started.elapsed().as_secs_f64();
        let mut outputs = stage.outputs.clone();
        outputs.push("metrics.json".into());
        let entry = self.store.publish(&work, name, key, &outputs, seconds)?;
        store::write_atomic(
            &self.store.state_path(name),
            serde_json::to_string_pretty(parts)?.as_bytes(),
        )?;
        Ok((entry.outputs, seconds))
    }
}

/// What the store holds for a stage's key.
enum Reuse {
    /// A valid entry: its outputs' digests.
    Cached(BTreeMap<String, String>),
    /// Nothing to reuse; `Some` when the entry was corrupt.
    Recompute(Option<Dirty>),
}

/// The message a panic carried (a `&str` or `String` payload).
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}

/// Fault injection for tests: `SPRINGWING_FAULT_ABORT=<point>` makes the
/// process die as a `kill -9` would at that point: a stage's name (after it
/// ran, before its entry is published), `@manifest` (manifest written, outputs
/// not yet exported), `@export` (outputs exported, end not yet logged),
/// `@member-<seed>` (an ensemble's member finished, the next not started).
pub(crate) fn fault_point(point: &str) {
    if std::env::var("SPRINGWING_FAULT_ABORT").is_ok_and(|s| s == point) {
        std::process::abort();
    }
}

/// A line for whoever runs the pipeline: above the progress bars on a
/// terminal, else on stderr, so logs of unattended runs keep it.
pub(crate) fn say(multi: &indicatif::MultiProgress, line: String) {
    if multi.is_hidden() {
        eprintln!("{line}");
    } else {
        let _ = multi.println(line);
    }
}
