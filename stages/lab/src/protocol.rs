//! Typed protocol loader for `data/protocols/*.toml`.
//!
//! A protocol file has five tables:
//! * `[experiment]`: id, title, thesis source, rig, twin kind, decisions;
//! * `[logging]`: sample rate (or samples per period) and logged channels;
//! * `[design]`: the trials (grid axes, durations, repeats), typed per kind;
//! * `[quick]`: keys of `[design]` overridden in the quick profile (a small
//!   subset for tests and CI);
//! * `[twin]`: every twin parameter as `{ value, unit, source }` (given by
//!   the thesis) or `{ value, unit, why }` (a one-line justification); a
//!   property of the specimen that the thesis measured is marked
//!   `injected = true` (it is the twin's truth, taken from `source`), with
//!   the scorecard `headline` it is the thesis's number for;
//! * `[calibration]` (optional): unknowns fitted to thesis observations, see
//!   [`crate::calibration`].
//!
//! Unknown keys anywhere are errors naming the file and the key.
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use serde::de::DeserializeOwned;

use crate::calibration::CalibrationSpec;

/// Which subset of a protocol runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Profile {
    /// Everything the protocol describes.
    Full,
    /// `[design]` with `[quick]` merged over it.
    Quick,
}

impl Profile {
    pub fn name(self) -> &'static str {
        match self {
            Profile::Full => "full",
            Profile::Quick => "quick",
        }
    }
}

impl std::str::FromStr for Profile {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "full" => Ok(Profile::Full),
            "quick" => Ok(Profile::Quick),
            _ => Err(format!("unknown profile `{s}` (full | quick)")),
        }
    }
}

/// A protocol error naming the file and the key.
#[derive(Debug, thiserror::Error)]
#[error("{}: key `{key}`: {detail}", file.display())]
pub struct ProtocolError {
    pub file: PathBuf,
    pub key: String,
    pub detail: String,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Experiment id (= file stem), used in trial ids and output folders.
    pub id: String,
    pub title: String,
    /// Thesis sections and figures.
    pub source: String,
    /// Rig name: first element of every channel topic.
    pub rig: String,
    /// Twin kind that runs it (see [`crate::KINDS`]).
    pub kind: String,
    /// Decisions taken where the thesis is ambiguous.
    #[serde(default)]
    pub decisions: Vec<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Logging {
    /// Fixed DAQ rate.
    pub rate_hz: Option<f64>,
    /// Or a rate tied to the driving frequency.
    pub samples_per_period: Option<f64>,
    /// Channels written for every trial.
    pub channels: Vec<String>,
}

/// One twin parameter.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Param {
    pub value: f64,
    pub unit: String,
    /// Where the thesis gives it.
    pub source: Option<String>,
    /// One-line justification when the thesis does not give it.
    pub why: Option<String>,
    /// A specimen property the thesis measured, injected as the twin's truth.
    #[serde(default)]
    pub injected: bool,
    /// The scorecard headline an injected value is the thesis's number for.
    #[serde(default)]
    pub headline: Option<String>,
}

/// A grid axis: an explicit list or an inclusive range.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum Axis {
    List(Vec<f64>),
    Range(RangeAxis),
    Lin(LinAxis),
    Log(LogAxis),
}

/// `n` points evenly spaced from `from` to `to` inclusive.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LinAxis {
    pub from: f64,
    pub to: f64,
    pub n: usize,
}

/// `n` points log-spaced from `log_from` to `log_to` inclusive (both > 0).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LogAxis {
    pub log_from: f64,
    pub log_to: f64,
    pub n: usize,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RangeAxis {
    pub start: f64,
    pub stop: f64,
    pub step: f64,
}

impl Axis {
    /// The axis values (ranges inclusive of `stop`, rounded to 1e-9).
    pub fn values(&self) -> Vec<f64> {
        match self {
            Axis::List(v) => v.clone(),
            Axis::Range(r) => {
                if r.step <= 0.0 || r.stop < r.start {
                    return vec![];
                }
                let n = ((r.stop - r.start) / r.step + 1e-9).floor() as usize + 1;
                (0..n)
                    .map(|i| ((r.start + i as f64 * r.step) * 1e9).round() / 1e9)
                    .collect()
            }
            Axis::Lin(l) => (0..l.n)
                .map(|i| {
                    let s = if l.n > 1 {
                        i as f64 / (l.n - 1) as f64
                    } else {
                        0.0
                    };
                    ((l.from + s * (l.to - l.from)) * 1e9).round() / 1e9
                })
                .collect(),
            Axis::Log(l) => {
                if l.log_from <= 0.0 || l.log_to <= 0.0 {
                    return vec![];
                }
                let (a, b) = (l.log_from.ln(), l.log_to.ln());
                (0..l.n)
                    .map(|i| {
                        let s = if l.n > 1 {
                            i as f64 / (l.n - 1) as f64
                        } else {
                            0.0
                        };
                        (a + s * (b - a)).exp()
                    })
                    .collect()
            }
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProtocolFile {
    experiment: Experiment,
    logging: Logging,
    design: toml::Table,
    #[serde(default)]
    quick: toml::Table,
    #[serde(default)]
    twin: BTreeMap<String, Param>,
    #[serde(default)]
    calibration: Option<CalibrationSpec>,
}

/// A loaded protocol (one profile).
#[derive(Debug, Clone)]
pub struct Protocol {
    pub file: PathBuf,
    pub profile: Profile,
    pub experiment: Experiment,
    pub logging: Logging,
    /// `[design]`, with `[quick]` merged in for the quick profile.
    pub design: toml::Table,
    pub twin: BTreeMap<String, Param>,
    /// Unknowns fitted to thesis observations before the trials run.
    pub calibration: Option<CalibrationSpec>,
    /// Hash (FNV-1a, hex) of the file's content, recorded in every trial:
    /// of its parsed tables, so a comment or a layout change leaves the
    /// logs, and everything computed from them, as they were.
    pub hash: String,
}

impl Protocol {
    fn err(&self, key: &str, detail: impl Into<String>) -> ProtocolError {
        ProtocolError {
            file: self.file.clone(),
            key: key.to_string(),
            detail: detail.into(),
        }
    }

    /// Line and column (1-based) of the first line assigning `key`.
    fn line_of(&self, key: &str) -> Option<(usize, usize)> {
        let text = std::fs::read_to_string(&self.file).ok()?;
        text.lines().enumerate().find_map(|(i, l)| {
            let rest = l.trim_start().strip_prefix(key)?;
            rest.trim_start()
                .starts_with('=')
                .then(|| (i + 1, l.len() - l.trim_start().len() + 1))
        })
    }

    /// The typed design of this protocol's kind.
    pub fn design<T: DeserializeOwned>(&self) -> Result<T, ProtocolError> {
        toml::Value::Table(self.design.clone())
            .try_into()
            .map_err(|e: toml::de::Error| {
                let msg = e.message().to_string();
                let name = msg.split('`').nth(1);
                let key = name
                    .map(|k| format!("design.{k}"))
                    .unwrap_or_else(|| "design".into());
                // the design was parsed as a whole before, so its spans are
                // gone: name the line of the key's first assignment
                let place = name.and_then(|k| self.line_of(k));
                match place {
                    Some((line, col)) => {
                        self.err(&key, format!("line {line}, column {col}: {msg}"))
                    }
                    None => self.err(&key, msg),
                }
            })
    }

    /// A twin parameter's value.
    pub fn param(&self, key: &str) -> Result<f64, ProtocolError> {
        self.twin
            .get(key)
            .map(|p| p.value)
            .ok_or_else(|| self.err(&format!("twin.{key}"), "missing twin parameter"))
    }

    /// Checks that the twin table has exactly the given keys.
    pub fn expect_params(&self, keys: &[&str]) -> Result<(), ProtocolError> {
        for k in keys {
            self.param(k)?;
        }
        for k in self.twin.keys() {
            if !keys.contains(&k.as_str()) {
                return Err(self.err(
                    &format!("twin.{k}"),
                    format!(
                        "unknown twin parameter for kind `{}` (expected: {})",
                        self.experiment.kind,
                        keys.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Sample rate for a trial driven at `f_hz` (fixed rate or samples per period).
    pub fn rate_hz(&self, f_hz: f64) -> Result<f64, ProtocolError> {
        match (self.logging.rate_hz, self.logging.samples_per_period) {
            (Some(r), None) => Ok(r),
            (None, Some(n)) => Ok(n * f_hz),
            _ => Err(self.err(
                "logging.rate_hz",
                "give exactly one of rate_hz and samples_per_period",
            )),
        }
    }

    /// Metadata every trial of this protocol carries.
    pub fn base_metadata(&self, seed: u64) -> BTreeMap<String, String> {
        let mut m = BTreeMap::new();
        m.insert("experiment".into(), self.experiment.id.clone());
        m.insert("rig".into(), self.experiment.rig.clone());
        m.insert("source".into(), "twin".into());
        m.insert("twin_seed".into(), seed.to_string());
        m.insert("twin_kind".into(), self.experiment.kind.clone());
        m.insert("profile".into(), self.profile.name().into());
        m.insert(
            "protocol_file".into(),
            self.file
                .file_name()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
        );
        m.insert("protocol_hash".into(), self.hash.clone());
        for (k, p) in &self.twin {
            m.insert(format!("twin.{k}"), fmt_f(p.value));
        }
        m
    }
}

/// Formats a float for metadata (shortest round-trip form).
pub fn fmt_f(x: f64) -> String {
    format!("{x}")
}

/// Loads one protocol file for a profile, checking every key.
pub fn load_protocol(path: &Path, profile: Profile) -> Result<Protocol, ProtocolError> {
    let err = |key: &str, detail: String| ProtocolError {
        file: path.to_path_buf(),
        key: key.to_string(),
        detail,
    };
    let text = std::fs::read_to_string(path).map_err(|e| err("", e.to_string()))?;
    // the toml crate's own message names line and column and shows the line
    let f: ProtocolFile = toml::from_str(&text).map_err(|e| {
        let key = e
            .span()
            .and_then(|s| text.get(s))
            .map(|s| s.lines().next().unwrap_or("").trim().to_string())
            .unwrap_or_default();
        err(&key, e.to_string().trim_end().to_string())
    })?;
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    if f.experiment.id != stem {
        return Err(err(
            "experiment.id",
            format!("`{}` must equal the file stem `{stem}`", f.experiment.id),
        ));
    }
    for (k, p) in &f.twin {
        match (&p.source, &p.why) {
            (Some(_), None) | (None, Some(_)) => {}
            _ => {
                return Err(err(
                    &format!("twin.{k}"),
                    "give exactly one of `source` (thesis) or `why` (justification)".into(),
                ));
            }
        }
        if p.injected && p.source.is_none() {
            return Err(err(
                &format!("twin.{k}"),
                "an injected value needs the `source` where the thesis measured it".into(),
            ));
        }
        if p.headline.is_some() && !p.injected {
            return Err(err(
                &format!("twin.{k}"),
                "only an injected value names a headline".into(),
            ));
        }
    }
    if let Some(c) = &f.calibration {
        for fp in &c.parameters {
            if f.twin.get(&fp.name).is_some_and(|p| p.source.is_some()) {
                return Err(err(
                    &format!("calibration.parameters.{}", fp.name),
                    "the thesis gives this value (`source`); only unknowns are calibrated".into(),
                ));
            }
        }
    }
    for c in &f.logging.channels {
        if !c.starts_with(&format!("/{}/", f.experiment.rig)) {
            return Err(err(
                "logging.channels",
                format!("`{c}` must start with `/{}/`", f.experiment.rig),
            ));
        }
    }
    let mut design = f.design;
    if profile == Profile::Quick {
        for (k, v) in f.quick {
            if !design.contains_key(&k) {
                return Err(err(
                    &format!("quick.{k}"),
                    "overrides a key that [design] does not have".into(),
                ));
            }
            design.insert(k, v);
        }
    }
    let p = Protocol {
        file: path.to_path_buf(),
        profile,
        experiment: f.experiment,
        logging: f.logging,
        design,
        twin: f.twin,
        calibration: f.calibration,
        hash: format!("{:016x}", crate::rng::fnv1a(&content_of(&text))),
    };
    crate::validate(&p)?;
    if let Some(c) = &p.calibration {
        c.validate(&p)?;
    }
    Ok(p)
}

/// A protocol's content without comments or layout: its tables, keys sorted.
fn content_of(text: &str) -> String {
    text.parse::<toml::Table>()
        .ok()
        .and_then(|t| toml::to_string(&t).ok())
        .unwrap_or_else(|| text.to_string())
}

/// Loads every `*.toml` of a directory, sorted by file name.
pub fn load_all(dir: &Path, profile: Profile) -> Result<Vec<Protocol>, ProtocolError> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| ProtocolError {
            file: dir.to_path_buf(),
            key: String::new(),
            detail: e.to_string(),
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files.iter().map(|f| load_protocol(f, profile)).collect()
}
