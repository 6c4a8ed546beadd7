//! What a stage is: its name, code version, parameters, inputs and outputs,
//! and the context it runs in.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use anyhow::{Context, Result, anyhow, bail};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::rules::{Refusal, Rule};

/// A stage's parameters: a typed section of `pipeline.toml`.
///
/// Implementors derive `Deserialize` with `#[serde(deny_unknown_fields)]`
/// and `Default` with the thesis's values (the `full` profile), and state
/// their range rules in [`Params::check`].
pub trait Params: Serialize + DeserializeOwned + Default + 'static {
    /// The range rules (see [`crate::rules`]), checked when the project loads,
    /// so a value outside its range is refused before anything runs.
    fn check(&self) -> Rule;
}

/// Parameters for stages that have none.
#[derive(Debug, Default, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoParams {}

impl Params for NoParams {
    fn check(&self) -> Rule {
        Ok(())
    }
}

/// Where an input comes from.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum Input {
    /// An output of another stage.
    Stage { stage: String, output: String },
    /// A file or directory of the project (path relative to the project root);
    /// for a directory, every file below it with one of `exts` (all if empty).
    /// An `optional` path may be absent (its digest then says so).
    Path {
        path: PathBuf,
        exts: Vec<String>,
        optional: bool,
    },
}

impl Input {
    /// The name under which the key records this input.
    pub fn id(&self) -> String {
        match self {
            Input::Stage { stage, output } => format!("{stage}:{output}"),
            Input::Path { path, .. } => path.to_string_lossy().replace('\\', "/"),
        }
    }
}

type RunFn = Box<dyn Fn(&Ctx, &serde_json::Value) -> Result<()> + Send + Sync>;
type ParseFn = fn(&toml::Table) -> Result<serde_json::Value, Refusal>;

/// A stage of the DAG.
pub struct Stage {
    pub name: String,
    /// The parameter section of `pipeline.toml` (default: the stage's name).
    pub section: String,
    /// Source file that defines the stage; its code version derives from it.
    pub defined_in: &'static str,
    pub inputs: Vec<Input>,
    /// Output names: files, or directories when they end in `/`.
    pub outputs: Vec<String>,
    /// Outputs copied to the output directory after a run: (output, destination).
    pub exports: Vec<(String, String)>,
    pub uses_seed: bool,
    /// Values from the environment the output depends on (e.g. the git revision);
    /// they are part of the key like parameters.
    pub context: BTreeMap<String, String>,
    parse: ParseFn,
    defaults: fn() -> serde_json::Value,
    run: RunFn,
}

impl Stage {
    /// A stage named `name` with parameters `P`, running `run`. Call with `file!()`.
    pub fn new<P: Params>(
        name: &str,
        defined_in: &'static str,
        run: fn(&Ctx, &P) -> Result<()>,
    ) -> Self {
        Stage {
            name: name.to_string(),
            section: name.to_string(),
            defined_in,
            inputs: Vec::new(),
            outputs: Vec::new(),
            exports: Vec::new(),
            uses_seed: false,
            context: BTreeMap::new(),
            parse: parse_params::<P>,
            defaults: || serde_json::to_value(P::default()).expect("defaults serialize"),
            run: Box::new(move |ctx: &Ctx, value: &serde_json::Value| {
                let params: P = serde_json::from_value(value.clone())?;
                run(ctx, &params)
            }),
        }
    }

    pub fn section(mut self, section: &str) -> Self {
        self.section = section.to_string();
        self
    }
    pub fn input(mut self, stage: &str, output: &str) -> Self {
        self.inputs.push(Input::Stage {
            stage: stage.into(),
            output: output.into(),
        });
        self
    }
    pub fn path(mut self, path: &str, exts: &[&str]) -> Self {
        self.inputs.push(Input::Path {
            path: path.into(),
            exts: exts.iter().map(|e| e.to_string()).collect(),
            optional: false,
        });
        self
    }
    /// A project path that may not exist (e.g. an experiment with no imported logs).
    pub fn optional_path(mut self, path: &str, exts: &[&str]) -> Self {
        self.inputs.push(Input::Path {
            path: path.into(),
            exts: exts.iter().map(|e| e.to_string()).collect(),
            optional: true,
        });
        self
    }
    pub fn outputs(mut self, names: &[&str]) -> Self {
        self.outputs.extend(names.iter().map(|n| n.to_string()));
        self
    }
    pub fn export(mut self, output: &str, dest: &str) -> Self {
        self.exports.push((output.into(), dest.into()));
        self
    }
    pub fn seeded(mut self) -> Self {
        self.uses_seed = true;
        self
    }
    pub fn context(mut self, key: &str, value: impl Into<String>) -> Self {
        self.context.insert(key.into(), value.into());
        self
    }

    /// Validates a parameter table and returns the effective parameters
    /// (defaults overlaid with the table) in canonical form. A refused value
    /// is a [`Refusal`] under the error's context, naming its key.
    pub fn resolve_params(&self, table: &toml::Table) -> Result<serde_json::Value> {
        let context = || format!("parameters of stage `{}`", self.name);
        (self.parse)(table).context(context())
    }

    pub fn default_params(&self) -> serde_json::Value {
        (self.defaults)()
    }

    pub fn execute(&self, ctx: &Ctx, params: &serde_json::Value) -> Result<()> {
        (self.run)(ctx, params)
    }

    /// Stages this one reads outputs of.
    pub fn upstream(&self) -> impl Iterator<Item = &str> {
        self.inputs.iter().filter_map(|i| match i {
            Input::Stage { stage, .. } => Some(stage.as_str()),
            _ => None,
        })
    }
}

fn parse_params<P: Params>(table: &toml::Table) -> Result<serde_json::Value, Refusal> {
    let defaults =
        toml::Table::try_from(P::default()).map_err(|e| Refusal::new("", e.to_string()))?;
    for (key, value) in table {
        if has_non_finite(value) {
            // serde_json has no NaN or infinity: refuse here, naming the key
            return Err(Refusal::new(
                key,
                format!("= {value}: must be a finite number"),
            ));
        }
    }
    let overlay = |keys: &mut dyn Iterator<Item = (&String, &toml::Value)>| {
        let mut merged = defaults.clone();
        for (k, v) in keys {
            merged.insert(k.clone(), v.clone());
        }
        merged
            .try_into::<P>()
            .map_err(|e: toml::de::Error| e.message().to_string())
    };
    match overlay(&mut table.iter()) {
        Ok(typed) => {
            typed.check()?;
            serde_json::to_value(typed).map_err(|e| Refusal::new("", e.to_string()))
        }
        // name the key whose value alone is refused (a wrong type, an unknown key)
        Err(message) => Err(table
            .iter()
            .find_map(|(k, v)| {
                overlay(&mut std::iter::once((k, v)))
                    .err()
                    .map(|m| Refusal::new(k, format!("= {v}: {m}")))
            })
            .unwrap_or_else(|| Refusal::new("", message))),
    }
}

fn has_non_finite(value: &toml::Value) -> bool {
    match value {
        toml::Value::Float(x) => !x.is_finite(),
        toml::Value::Array(items) => items.iter().any(has_non_finite),
        toml::Value::Table(t) => t.values().any(has_non_finite),
        _ => false,
    }
}

/// What a running stage sees: its resolved inputs, where to write outputs,
/// the seed (if declared), progress and metrics.
pub struct Ctx {
    pub stage: String,
    /// The stage's cache key (hex), for provenance lines.
    pub key: String,
    pub(crate) inputs: BTreeMap<String, (PathBuf, String)>,
    pub(crate) out_dir: PathBuf,
    pub(crate) outputs: Vec<String>,
    pub(crate) seed: Option<u64>,
    pub(crate) params_digest: String,
    pub(crate) context: BTreeMap<String, String>,
    pub(crate) progress: indicatif::MultiProgress,
    pub(crate) metrics: Mutex<BTreeMap<String, serde_json::Value>>,
}

impl Ctx {
    /// Path of another stage's output.
    pub fn input(&self, stage: &str, output: &str) -> Result<&Path> {
        self.inputs
            .get(&format!("{stage}:{output}"))
            .map(|(p, _)| p.as_path())
            .ok_or_else(|| {
                anyhow!(
                    "stage `{}` reads `{stage}:{output}` but does not declare it as an input",
                    self.stage
                )
            })
    }

    /// Path of a declared project file or directory input.
    pub fn path(&self, rel: &str) -> Result<&Path> {
        self.inputs
            .get(rel)
            .map(|(p, _)| p.as_path())
            .ok_or_else(|| {
                anyhow!(
                    "stage `{}` reads `{rel}` but does not declare it as an input",
                    self.stage
                )
            })
    }

    /// Every declared input with its digest, for provenance.
    pub fn input_digests(&self) -> BTreeMap<String, String> {
        self.inputs
            .iter()
            .map(|(k, (_, d))| (k.clone(), d.clone()))
            .collect()
    }

    /// Where to write a declared output (its parent directories exist).
    pub fn output(&self, name: &str) -> Result<PathBuf> {
        let declared = self
            .outputs
            .iter()
            .any(|o| o == name || (o.ends_with('/') && name.starts_with(o.as_str())));
        if !declared {
            bail!(
                "stage `{}` writes `{name}`, which is not among its outputs {:?}",
                self.stage,
                self.outputs
            );
        }
        let path = self.out_dir.join(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)?;
        }
        Ok(path)
    }

    /// The run's seed; only stages declared `seeded()` may ask for it.
    pub fn seed(&self) -> Result<u64> {
        self.seed.ok_or_else(|| {
            anyhow!(
                "stage `{}` uses the seed but is not declared seeded()",
                self.stage
            )
        })
    }

    pub fn params_digest(&self) -> &str {
        &self.params_digest
    }

    /// A context value declared with `Stage::context`.
    pub fn context(&self, key: &str) -> Result<&str> {
        self.context.get(key).map(String::as_str).ok_or_else(|| {
            anyhow!(
                "stage `{}` reads context `{key}` it did not declare",
                self.stage
            )
        })
    }

    /// A progress bar for long work (hidden when output is not a terminal).
    pub fn progress(&self, len: u64, what: &str) -> indicatif::ProgressBar {
        let bar = self.progress.add(indicatif::ProgressBar::new(len));
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{prefix:>24} [{bar:30}] {pos}/{len} {msg} ({eta})",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        bar.set_prefix(self.stage.clone());
        bar.set_message(what.to_string());
        bar
    }

    /// Records a headline number for the scorecard and `diff`.
    pub fn metric(&self, key: &str, value: impl Serialize) -> Result<()> {
        self.metrics
            .lock()
            .unwrap()
            .insert(key.to_string(), serde_json::to_value(value)?);
        Ok(())
    }
}
