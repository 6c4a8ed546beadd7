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
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    #[serde(default)]
    pub description: String,
    #[serde(default)]
    pub stages: BTreeMap<String, toml::Table>,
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
        Self::parse(&text).with_context(|| format!("in {}", path.display()))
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
    fn unknown_top_level_key_is_rejected() {
        let err = Config::parse("sed = 3\n").unwrap_err().to_string();
        assert!(
            err.contains("unknown field `sed`") && err.contains("seed"),
            "{err}"
        );
    }
}
