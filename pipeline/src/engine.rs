//! Plans, checks and runs the DAG of stages against the store.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Condvar, Mutex};
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use serde::{Deserialize, Serialize};

use crate::code_version;
use crate::config::Config;
use crate::stage::{Ctx, Input, Stage};
use crate::store::{self, Check, Store};

/// Everything that determines a stage's output. Its digest is the cache key.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct KeyParts {
    pub stage: String,
    pub code: String,
    pub toolchain: String,
    pub params: serde_json::Value,
    pub inputs: BTreeMap<String, String>,
    pub seed: Option<u64>,
    pub context: BTreeMap<String, String>,
}

impl KeyParts {
    pub fn key(&self) -> String {
        // serde_json maps are sorted, so this is canonical.
        blake3::hash(
            serde_json::to_string(self)
                .expect("key serializes")
                .as_bytes(),
        )
        .to_hex()
        .to_string()
    }

    /// Why `self` differs from the parts of a previous run.
    pub fn reasons(&self, old: &KeyParts) -> Vec<String> {
        let mut why = Vec::new();
        if self.code != old.code {
            why.push(format!(
                "code changed ({} → {})",
                short(&old.code),
                short(&self.code)
            ));
        }
        if self.toolchain != old.toolchain {
            why.push("toolchain or dependency versions changed".into());
        }
        diff_json("parameter ", &old.params, &self.params, &mut why);
        for (id, d) in &self.inputs {
            match old.inputs.get(id) {
                None => why.push(format!("new input {id}")),
                Some(o) if o != d => {
                    why.push(format!("input {id} changed ({} → {})", short(o), short(d)))
                }
                _ => {}
            }
        }
        for id in old.inputs.keys().filter(|k| !self.inputs.contains_key(*k)) {
            why.push(format!("input {id} removed"));
        }
        if self.seed != old.seed {
            why.push(format!("seed: {} → {}", opt(old.seed), opt(self.seed)));
        }
        for (k, v) in &self.context {
            if old.context.get(k) != Some(v) {
                why.push(format!(
                    "{k}: {} → {v}",
                    old.context.get(k).map_or("none", String::as_str)
                ));
            }
        }
        why
    }
}

fn short(d: &str) -> &str {
    &d[..d.len().min(10)]
}
fn opt(s: Option<u64>) -> String {
    s.map_or("none".into(), |v| v.to_string())
}

fn diff_json(
    prefix: &str,
    old: &serde_json::Value,
    new: &serde_json::Value,
    out: &mut Vec<String>,
) {
    use serde_json::Value::Object;
    match (old, new) {
        (Object(a), Object(b)) => {
            let keys: BTreeSet<&String> = a.keys().chain(b.keys()).collect();
            for k in keys {
                let null = serde_json::Value::Null;
                let (x, y) = (a.get(k).unwrap_or(&null), b.get(k).unwrap_or(&null));
                if x != y {
                    diff_json(&format!("{prefix}{k}."), x, y, out);
                }
            }
        }
        _ if old != new => out.push(format!("{}: {old} → {new}", prefix.trim_end_matches('.'))),
        _ => {}
    }
}

/// A stage's standing before a run.
#[derive(Debug, Clone, PartialEq)]
pub enum Standing {
    Fresh { key: String },
    Stale { reasons: Vec<String> },
}

/// How a stage ended in a run.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    pub stage: String,
    pub key: String,
    pub status: String,
    pub seconds: f64,
    pub parts: KeyParts,
    pub outputs: BTreeMap<String, String>,
}

pub struct RunOptions {
    pub jobs: usize,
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
        let mut params = Vec::new();
        for s in &stages {
            params.push(s.resolve_params(&config.section(&s.section, &profile)?)?);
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

    /// `targets` and everything they depend on, in dependency order.
    pub fn topo_order(&self, targets: &[String]) -> Result<Vec<String>> {
        let mut order = Vec::new();
        let mut state: HashMap<&str, u8> = HashMap::new();
        fn visit<'a>(
            p: &'a Project,
            name: &'a str,
            state: &mut HashMap<&'a str, u8>,
            order: &mut Vec<String>,
            path: &mut Vec<&'a str>,
        ) -> Result<()> {
            match state.get(name) {
                Some(2) => return Ok(()),
                Some(1) => bail!("the stages form a cycle: {} → {name}", path.join(" → ")),
                _ => {}
            }
            state.insert(name, 1);
            path.push(name);
            let stage = p.stage(name)?;
            for up in stage.upstream() {
                visit(p, up, state, order, path)?;
            }
            path.pop();
            state.insert(name, 2);
            order.push(name.to_string());
            Ok(())
        }
        for t in targets {
            visit(self, t, &mut state, &mut order, &mut Vec::new())?;
        }
        Ok(order)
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
                        .map(|u| format!("upstream `{u}` will rerun"))
                        .collect(),
                }
            } else {
                let parts = self.parts(stage, &known)?;
                let key = parts.key();
                match self.store.check(&key, false) {
                    Check::Valid => {
                        let entry = self.store.load(&key).expect("valid entry loads");
                        known.insert(name.clone(), entry.outputs);
                        Standing::Fresh { key }
                    }
                    Check::Corrupt(why) => Standing::Stale {
                        reasons: vec![format!("cached entry is corrupt ({why})")],
                    },
                    Check::Missing => {
                        let reasons = match self.last_parts(&name) {
                            None => vec!["never run".to_string()],
                            Some(old) => {
                                let r = parts.reasons(&old);
                                if r.is_empty() {
                                    vec!["cached entry was removed".to_string()]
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

    /// Runs `targets` and their dependencies; returns every stage's outcome.
    pub fn run(&self, targets: &[String], opts: &RunOptions) -> Result<Vec<Outcome>> {
        for f in &opts.force {
            self.stage(f)?;
        }
        let order = self.topo_order(targets)?;
        let _lock = self.store.lock(true)?;
        let log = RunLog::open(&self.store.root().join("../runs"))?;
        let multi = indicatif::MultiProgress::new();
        if opts.quiet {
            multi.set_draw_target(indicatif::ProgressDrawTarget::hidden());
        }
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(opts.jobs.max(1))
            .build_global();

        struct Sched {
            pending: Vec<String>,
            running: usize,
            done: HashMap<String, BTreeMap<String, String>>,
            keys: HashMap<String, String>,
            failed: BTreeMap<String, String>,
            outcomes: Vec<Outcome>,
        }
        let sched = Mutex::new(Sched {
            pending: order.clone(),
            running: 0,
            done: HashMap::new(),
            keys: HashMap::new(),
            failed: BTreeMap::new(),
            outcomes: Vec::new(),
        });
        let wake = Condvar::new();

        std::thread::scope(|scope| {
            for _ in 0..opts.jobs.max(1) {
                scope.spawn(|| {
                    loop {
                        let mut s = sched.lock().unwrap();
                        let next = loop {
                            // Stages whose upstream failed are skipped, with the reason.
                            let blocked: Vec<(usize, String)> = s.pending.iter().enumerate().filter_map(|(i, n)| {
                                let st = self.stage(n).ok()?;
                                st.upstream().find(|u| s.failed.contains_key(*u)).map(|u| (i, format!("skipped: upstream `{u}` failed")))
                            }).collect();
                            for (i, why) in blocked.into_iter().rev() {
                                let n = s.pending.remove(i);
                                s.failed.insert(n, why);
                            }
                            let ready = s.pending.iter().position(|n| {
                                self.stage(n).map(|st| st.upstream().all(|u| s.done.contains_key(u))).unwrap_or(false)
                            });
                            if let Some(i) = ready {
                                s.running += 1;
                                break Some(s.pending.remove(i));
                            }
                            if s.pending.is_empty() || s.running == 0 {
                                break None;
                            }
                            s = wake.wait(s).unwrap();
                        };
                        let Some(name) = next else {
                            wake.notify_all();
                            return;
                        };
                        let upstream: HashMap<String, BTreeMap<String, String>> = {
                            let st = self.stage(&name).unwrap();
                            st.upstream().map(|u| (u.to_string(), s.done[u].clone())).collect()
                        };
                        let up_keys: HashMap<String, String> = s.keys.clone();
                        drop(s);
                        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                            self.run_one(&name, &upstream, &up_keys, opts, &multi, &log)
                        }))
                        .unwrap_or_else(|panic| Err(anyhow!("panicked: {}", panic_message(&*panic))));
                        let mut s = sched.lock().unwrap();
                        s.running -= 1;
                        match result {
                            Ok(outcome) => {
                                s.done.insert(name.clone(), outcome.outputs.clone());
                                s.keys.insert(name.clone(), outcome.key.clone());
                                s.outcomes.push(outcome);
                            }
                            Err(e) => {
                                let msg = format!("{e:#}");
                                let _ = multi.println(format!("  FAILED  {name}: {msg}"));
                                log.event(&serde_json::json!({"event": "failed", "stage": name, "error": msg}));
                                s.failed.insert(name, msg);
                            }
                        }
                        drop(s);
                        wake.notify_all();
                    }
                });
            }
        });

        let s = sched.into_inner().unwrap();
        let mut outcomes = s.outcomes;
        let pos: HashMap<&String, usize> = order.iter().enumerate().map(|(i, n)| (n, i)).collect();
        outcomes.sort_by_key(|o| pos[&o.stage]);
        if !opts.quiet {
            print_summary(&outcomes, &s.failed);
        }
        log.event(&serde_json::json!({"event": "end", "ran": outcomes.iter().filter(|o| o.status == "ran").count(), "cached": outcomes.iter().filter(|o| o.status == "cached").count(), "failed": s.failed.len()}));
        if !s.failed.is_empty() {
            let list: Vec<String> = s
                .failed
                .iter()
                .map(|(n, e)| format!("  {n}: {e}"))
                .collect();
            bail!(
                "{} stage(s) did not complete:\n{}",
                s.failed.len(),
                list.join("\n")
            );
        }
        self.export(&outcomes)?;
        self.write_manifest(&outcomes)?;
        Ok(outcomes)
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
        if !forced {
            match self.store.check(&key, opts.verify) {
                Check::Valid => {
                    let entry = self.store.load(&key).expect("valid entry loads");
                    log.event(&serde_json::json!({"event": "cached", "stage": name, "key": key}));
                    return Ok(Outcome {
                        stage: name.into(),
                        key,
                        status: "cached".into(),
                        seconds: 0.0,
                        parts,
                        outputs: entry.outputs,
                    });
                }
                Check::Corrupt(why) => {
                    let _ = multi.println(format!("  corrupt {name}: {why}; recomputing"));
                    log.event(&serde_json::json!({"event": "corrupt", "stage": name, "key": key, "why": why}));
                    self.store.evict(&key)?;
                }
                Check::Missing => {}
            }
        }
        let reasons = if forced {
            vec!["forced".to_string()]
        } else {
            self.last_parts(name)
                .map_or(vec!["never run".into()], |old| parts.reasons(&old))
        };
        log.event(
            &serde_json::json!({"event": "start", "stage": name, "key": key, "why": reasons}),
        );
        let work = self.store.begin(&key)?;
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
            key: key.clone(),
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
        if std::env::var("SPRINGWING_FAULT_ABORT").is_ok_and(|s| s == name) {
            // Fault injection for tests: die as a killed process would, mid-publication.
            std::process::abort();
        }
        let seconds = started.elapsed().as_secs_f64();
        let mut outputs = stage.outputs.clone();
        outputs.push("metrics.json".into());
        let entry = self.store.publish(&work, name, &key, &outputs, seconds)?;
        store::write_atomic(
            &self.store.state_path(name),
            serde_json::to_string_pretty(&parts)?.as_bytes(),
        )?;
        let _ = multi.println(format!(
            "  ran     {name:<28} {seconds:>8.2} s   ({})",
            reasons.join("; ")
        ));
        log.event(
            &serde_json::json!({"event": "ran", "stage": name, "key": key, "seconds": seconds}),
        );
        Ok(Outcome {
            stage: name.into(),
            key,
            status: "ran".into(),
            seconds,
            parts,
            outputs: entry.outputs,
        })
    }

    /// Copies exported outputs to the output directory (atomically, only when changed).
    fn export(&self, outcomes: &[Outcome]) -> Result<()> {
        for o in outcomes {
            let stage = self.stage(&o.stage)?;
            for (output, dest) in &stage.exports {
                let src = self.store.outputs_dir(&o.key).join(output);
                let dest = self.out_dir().join(dest);
                if dest.is_file() && store::hash_file(&dest).ok().as_ref() == o.outputs.get(output)
                {
                    continue;
                }
                store::write_atomic(&dest, &fs::read(&src)?)?;
            }
        }
        Ok(())
    }

    /// Provenance of everything in the run: `<out>/manifest.json`.
    fn write_manifest(&self, outcomes: &[Outcome]) -> Result<()> {
        let stages: Vec<serde_json::Value> = outcomes
            .iter()
            .map(|o| {
                let metrics: serde_json::Value =
                    fs::read(self.store.outputs_dir(&o.key).join("metrics.json"))
                        .ok()
                        .and_then(|b| serde_json::from_slice(&b).ok())
                        .unwrap_or_default();
                serde_json::json!({
                    "stage": o.stage,
                    "key": o.key,
                    "code_version": o.parts.code,
                    "parameters": o.parts.params,
                    "seed": o.parts.seed,
                    "context": o.parts.context,
                    "inputs": o.parts.inputs,
                    "outputs": o.outputs,
                    "metrics": metrics,
                    "exports": self.stage(&o.stage).map(|s| s.exports.clone()).unwrap_or_default(),
                })
            })
            .collect();
        let manifest = serde_json::json!({
            "profile": self.profile,
            "seed": self.config.seed,
            "tools": code_version::tools(),
            "stages": stages,
        });
        store::write_atomic(
            &self.out_dir().join("manifest.json"),
            serde_json::to_string_pretty(&manifest)?.as_bytes(),
        )
    }
}

/// The message a panic carried (a `&str` or `String` payload).
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}

/// Digest of a project file, or of every matching file below a directory.
pub fn path_digest(path: &Path, exts: &[String]) -> Result<String> {
    if path.is_file() {
        return store::hash_file(path);
    }
    if !path.is_dir() {
        bail!("{} does not exist", path.display());
    }
    let mut h = blake3::Hasher::new();
    for rel in store::walk(path)? {
        if rel.starts_with("out/")
            || (!exts.is_empty() && !exts.iter().any(|e| rel.ends_with(e.as_str())))
        {
            continue;
        }
        h.update(rel.as_bytes());
        h.update(store::hash_file(&path.join(&rel))?.as_bytes());
    }
    Ok(h.finalize().to_hex().to_string())
}

fn print_summary(outcomes: &[Outcome], failed: &BTreeMap<String, String>) {
    let ran = outcomes.iter().filter(|o| o.status == "ran").count();
    let total: f64 = outcomes.iter().map(|o| o.seconds).sum();
    println!("{:<30} {:>8} {:>10}", "stage", "status", "seconds");
    for o in outcomes {
        println!("{:<30} {:>8} {:>10.2}", o.stage, o.status, o.seconds);
    }
    for (n, e) in failed {
        println!("{n:<30} {:>8}   {e}", "failed");
    }
    println!(
        "{} stages: {ran} ran, {} cached, {} failed; {total:.2} s of stage time",
        outcomes.len() + failed.len(),
        outcomes.len() - ran,
        failed.len()
    );
}

/// The JSON-lines log of one run, under `.springwing/runs/`.
struct RunLog {
    file: Mutex<fs::File>,
}

impl RunLog {
    fn open(dir: &Path) -> Result<Self> {
        fs::create_dir_all(dir)?;
        let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH)?;
        let path = dir.join(format!("{}-{}.jsonl", now.as_secs(), std::process::id()));
        Ok(RunLog {
            file: Mutex::new(fs::File::create(path)?),
        })
    }
    fn event(&self, value: &serde_json::Value) {
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0.0, |d| d.as_secs_f64());
        let mut v = value.clone();
        v["time"] = now.into();
        let _ = writeln!(self.file.lock().unwrap(), "{v}");
    }
}
