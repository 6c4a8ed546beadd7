//! `pipeline.toml`: the seed, the stores, each stage's parameters and profiles.
//!
//! ```toml
//! seed = 20230601
//! [stages.efficiency_theory]          # the parameter section of one stage
//! gamma_step = 0.05
//! [profile.quick.stages.efficiency_theory]   # overrides under `--profile quick`
//! n_points = 21
//! ```
//! Effective parameters are the stage's defaults, overlaid with its section,
//! overlaid with the chosen profile's section. Unknown sections and unknown
//! keys are errors that list what is valid.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::Deserialize;

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// One seed for everything random; each stage derives its own streams.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Profile used when `--profile` is not given.
    #[serde(default = "default_profile")]
    pub default_profile: String,
    /// Cache store location, relative to the project root.
    #[serde(default = "default_cache")]
    pub cache_dir: PathBuf,
    /// A directory of real (imported) MCAP logs to analyse instead of the
    /// virtual lab's, relative to the project root.
    #[serde(default)]
    pub raw_data: Option<PathBuf>,
    /// Where published outputs (the PDF, manifest) go.
    #[serde(default = "default_out")]
    pub out_dir: PathBuf,
    #[serde(default)]
    pub stages: BTreeMap<String, toml::Table>,
    #[serde(default)]
    pub profile: BTreeMap<String, Profile>,
    /// How `springwing ensemble --executor slurm` asks for its array tasks.
    #[serde(default)]
    pub executor: Executors,
    /// The file's name and text, to say on which line a key is written.
    #[serde(skip)]
    pub source: Option<(PathBuf, String)>,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    #[serde(default)]
    pub description: String,
    #[serde(default)]
    pub stages: BTreeMap<String, toml::Table>,
}

/// `[executor.*]` sections.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Executors {
    #[serde(default)]
    pub slurm: Slurm,
}

/// `[executor.slurm]`: what each array task asks for (`sbatch` options);
/// unset ones are left to the cluster's defaults.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Slurm {
    pub partition: Option<String>,
    /// Wall-clock limit, as sbatch reads it (e.g. `1:00:00`).
    pub time: Option<String>,
    /// Memory per task, as sbatch reads it (e.g. `4G`).
    pub mem: Option<String>,
    pub cpus_per_task: Option<u32>,
    /// At most this many tasks of the array at once (`--array=…%K`).
    pub max_tasks: Option<u32>,
}

fn default_seed() -> u64 {
    20230601
}
fn default_profile() -> String {
    "full".into()
}
fn default_cache() -> PathBuf {
    ".springwing/cache".into()
}
fn default_out() -> PathBuf {
    "reports/out".into()
}

impl Config {
    pub fn load(path: &Path) -> Result<Self> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let mut config = Self::parse(&text).with_context(|| format!("in {}", path.display()))?;
        config.source = Some((path.to_path_buf(), text));
        Ok(config)
    }

    pub fn parse(text: &str) -> Result<Self> {
        Ok(toml::from_str(text)?)
    }

    /// The raw parameter table of one section under a profile (section, then profile overrides).
    pub fn section(&self, section: &str, profile: &str) -> Result<toml::Table> {
        let mut table = self.stages.get(section).cloned().unwrap_or_default();
        let prof = self.profile(profile)?;
        if let Some(over) = prof.and_then(|p| p.stages.get(section)) {
            for (k, v) in over {
                table.insert(k.clone(), v.clone());
            }
        }
        Ok(table)
    }

    /// The profiles a section can be read under: `full` (the stages'
    /// defaults and their sections) and every profile of the file.
    pub fn profiles(&self) -> Vec<&str> {
        let mut names = vec!["full"];
        names.extend(
            self.profile
                .keys()
                .map(String::as_str)
                .filter(|p| *p != "full"),
        );
        names
    }

    /// Where `key` of `section` is written under `profile`: the table header
    /// that sets it (the profile's override, else the section) and, when the
    /// file is known, its line, e.g. `pipeline.toml:42 [profile.quick.stages.x]`.
    pub fn locate(&self, section: &str, profile: &str, key: &str) -> String {
        let overridden = self
            .profile
            .get(profile)
            .and_then(|p| p.stages.get(section))
            .is_some_and(|t| t.contains_key(key));
        let header = if overridden {
            format!("[profile.{profile}.stages.{section}]")
        } else {
            format!("[stages.{section}]")
        };
        let line = self
            .source
            .as_ref()
            .and_then(|(path, text)| Some((path, line_of(text, &header, key)?)));
        match line {
            Some((path, n)) => format!(
                "{}:{n} {header}",
                path.file_name().unwrap_or_default().to_string_lossy()
            ),
            None => header,
        }
    }

    fn profile(&self, name: &str) -> Result<Option<&Profile>> {
        match self.profile.get(name) {
            Some(p) => Ok(Some(p)),
            // `full` is the paper's resolution: the stage defaults, so it needs no table.
            None if name == "full" => Ok(None),
            None => {
                let mut known: Vec<&str> = self.profile.keys().map(String::as_str).collect();
                if !known.contains(&"full") {
                    known.push("full");
                }
                bail!(
                    "unknown profile `{name}`; profiles are: {}",
                    known.join(", ")
                )
            }
        }
    }

    /// Every section named in the file (top level or in a profile) must belong to a stage.
    pub fn check_sections(&self, known: &[&str]) -> Result<()> {
        let named = self
            .stages
            .keys()
            .map(|k| (k, "[stages.".to_string()))
            .chain(self.profile.iter().flat_map(|(p, prof)| {
                prof.stages
                    .keys()
                    .map(move |k| (k, format!("[profile.{p}.stages.")))
            }));
        for (section, prefix) in named {
            if !known.contains(&section.as_str()) {
                bail!(
                    "unknown parameter section {prefix}{section}]; sections are: {}",
                    known.join(", ")
                );
            }
        }
        Ok(())
    }
}

/// The 1-based line of `key = …` under the table `header` (or of the header
/// itself when the key is not written there).
fn line_of(text: &str, header: &str, key: &str) -> Option<usize> {
    let lines: Vec<&str> = text.lines().collect();
    let start = lines.iter().position(|l| l.trim() == header)?;
    let in_table = lines[start + 1..]
        .iter()
        .take_while(|l| !l.trim_start().starts_with('['))
        .position(|l| {
            l.trim_start()
                .strip_prefix(key)
                .is_some_and(|rest| rest.trim_start().starts_with('='))
        });
    Some(start + 1 + in_table.map_or(0, |i| i + 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profile_overrides_section() {
        let cfg =
            Config::parse("[stages.a]\nx = 1\ny = 2\n[profile.quick.stages.a]\ny = 3\n").unwrap();
        let t = cfg.section("a", "quick").unwrap();
        assert_eq!(t["x"].as_integer(), Some(1));
        assert_eq!(t["y"].as_integer(), Some(3));
        let full = cfg.section("a", "full").unwrap();
        assert_eq!(full["y"].as_integer(), Some(2));
    }

    #[test]
    fn unknown_profile_and_section_are_named() {
        let cfg = Config::parse("[stages.nope]\nx = 1\n").unwrap();
        let err = cfg.check_sections(&["a", "b"]).unwrap_err().to_string();
        assert!(
            err.contains("[stages.nope]") && err.contains("a, b"),
            "{err}"
        );
        let err = cfg.section("a", "fast").unwrap_err().to_string();
        assert!(err.contains("`fast`"), "{err}");
    }

    #[test]
    fn a_key_is_located_in_the_table_that_sets_it() {
        let text = "seed = 1\n[stages.a]\nx = 1\ny = 2\n[profile.quick.stages.a]\n y = 3\n";
        let mut cfg = Config::parse(text).unwrap();
        cfg.source = Some(("dir/pipeline.toml".into(), text.into()));
        assert_eq!(
            cfg.locate("a", "quick", "y"),
            "pipeline.toml:6 [profile.quick.stages.a]"
        );
        assert_eq!(cfg.locate("a", "quick", "x"), "pipeline.toml:3 [stages.a]");
        assert_eq!(cfg.locate("a", "full", "y"), "pipeline.toml:4 [stages.a]");
        // a key not written anywhere (a default) points at the section, or names it
        assert_eq!(cfg.locate("a", "full", "z"), "pipeline.toml:2 [stages.a]");
        assert_eq!(cfg.locate("b", "full", "z"), "[stages.b]");
        assert_eq!(cfg.profiles(), ["full", "quick"]);
    }

    #[test]
    fn unknown_top_level_key_is_rejected() {
        let err = Config::parse("sed = 3\n").unwrap_err().to_string();
        assert!(
            err.contains("unknown field `sed`") && err.contains("seed"),
            "{err}"
        );
    }
}
