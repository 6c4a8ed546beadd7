//! Opening a springwing project: find its root, read `pipeline.toml`, gather
//! the run facts and build the stage DAG.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Result, bail};

use crate::config::Config;
use crate::engine::Project;
use crate::registry;
use crate::stages::report::RunFacts;

pub const CONFIG_FILE: &str = "pipeline.toml";

/// The nearest directory at or above `start` holding `pipeline.toml`.
pub fn find_root(start: &Path) -> Result<PathBuf> {
    let mut dir = start.canonicalize()?;
    loop {
        if dir.join(CONFIG_FILE).is_file() {
            return Ok(dir);
        }
        if !dir.pop() {
            bail!(
                "no {CONFIG_FILE} in {} or any parent directory",
                start.display()
            );
        }
    }
}

pub fn open(root: &Path, config_path: Option<&Path>, profile: Option<&str>) -> Result<Project> {
    open_with(root, load_config(root, config_path)?, profile)
}

/// `pipeline.toml` (or the file given) of the project at `root`.
pub fn load_config(root: &Path, config_path: Option<&Path>) -> Result<Config> {
    Config::load(&config_path.map_or_else(|| root.join(CONFIG_FILE), Path::to_path_buf))
}

/// The project at `root` with a configuration already read (and perhaps
/// changed, e.g. another seed for one member of an ensemble).
pub fn open_with(root: &Path, config: Config, profile: Option<&str>) -> Result<Project> {
    let chosen = profile.map_or(config.default_profile.clone(), str::to_string);
    let mut facts = run_facts(root, &chosen);
    facts.raw_data = config.raw_data.clone();
    facts.calibrated = calibrated_experiments(root);
    Project::new(root, config, profile, registry::stages(&facts))
}

/// Git revision and its date; outside git (or with SOURCE_DATE_EPOCH set) the
/// date comes from the environment so output stays reproducible.
fn run_facts(root: &Path, profile: &str) -> RunFacts {
    let git = |args: &[&str]| {
        Command::new("git")
            .args(args)
            .current_dir(root)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let mut revision =
        git(&["rev-parse", "--short=12", "HEAD"]).unwrap_or_else(|| "unknown".into());
    if git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty()) {
        revision.push_str("+modified");
    }
    let date = std::env::var("SOURCE_DATE_EPOCH")
        .ok()
        .and_then(|s| s.parse::<i64>().ok())
        .map(epoch_to_date)
        .or_else(|| git(&["log", "-1", "--format=%cs"]))
        .unwrap_or_else(|| "1970-01-01".into());
    RunFacts {
        revision,
        date,
        profile: profile.into(),
        raw_data: None,
        calibrated: Default::default(),
    }
}

/// Experiments whose protocol has a `[calibration]` table (each gets a
/// calibration stage). A protocol that does not parse is left to its lab
/// stage to report.
fn calibrated_experiments(root: &Path) -> std::collections::BTreeSet<String> {
    crate::stages::lab::EXPERIMENTS
        .iter()
        .filter(|e| {
            let path = root.join(crate::stages::lab::protocol_file(e));
            std::fs::read_to_string(path)
                .ok()
                .and_then(|t| t.parse::<toml::Table>().ok())
                .is_some_and(|t| t.contains_key("calibration"))
        })
        .map(|e| e.to_string())
        .collect()
}

/// Civil date of a Unix time (UTC), by Howard Hinnant's days-from-civil inverse.
fn epoch_to_date(secs: i64) -> String {
    let z = secs.div_euclid(86_400) + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + (m <= 2) as i64;
    format!("{y:04}-{m:02}-{d:02}")
}

#[cfg(test)]
mod tests {
    #[test]
    fn epoch_dates() {
        assert_eq!(super::epoch_to_date(0), "1970-01-01");
        assert_eq!(super::epoch_to_date(1_685_577_600), "2023-06-01");
        assert_eq!(super::epoch_to_date(951_782_400), "2000-02-29");
    }
}
