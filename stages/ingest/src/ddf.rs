//! Aurora Scientific DMC `.ddf` recordings, the files a 305C dual-mode muscle
//! lever's Dynamic Muscle Control software writes (the instrument of the
//! thesis's *M. sexta* experiments, App D.1.2): a text header with the
//! sample rate, a calibration table per channel (units, scale in units per
//! volt, offset in volts), comments, the protocol array of timed commands,
//! then `Test Data in Volts:` as a tab-separated table. Physical value =
//! (volts − offset) × scale (workloopR adds the offset; every file here has
//! offset 0, where the two agree).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::IngestError;

/// One analogue channel and its calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct DdfChannel {
    /// `AI0` … `AI7`, `AO0`, `AO1`.
    pub name: String,
    /// `mm`, `mN` or `TTL`; empty for an unused channel.
    pub units: String,
    /// Units per volt.
    pub scale: f64,
    /// Volts.
    pub offset: f64,
}

/// One timed command of the protocol array, e.g. `0.0 Stimulus-Twitch
/// Stimulator .1,.2`.
#[derive(Debug, Clone, PartialEq)]
pub struct ProtocolStep {
    /// Seconds after the previous command.
    pub wait_s: f64,
    pub action: String,
    pub port: String,
    /// The command's parameters as written (comma-separated numbers).
    pub parameters: String,
}

/// What a recording is, from the first stimulus command of its protocol.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Experiment {
    Twitch,
    Tetanus,
    WorkLoop,
}

impl Experiment {
    pub fn name(self) -> &'static str {
        match self {
            Experiment::Twitch => "twitch",
            Experiment::Tetanus => "tetanus",
            Experiment::WorkLoop => "workloop",
        }
    }
}

/// A `.ddf` recording as written, in volts, with its calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    pub file: PathBuf,
    /// e.g. `DMCv5.3 Data File`.
    pub format: String,
    pub sample_hz: f64,
    /// The header lines before the calibration table (`Reference Area` …).
    pub header: BTreeMap<String, String>,
    pub channels: Vec<DdfChannel>,
    pub comments: String,
    pub protocol: Vec<ProtocolStep>,
    pub experiment: Experiment,
    /// Columns of the data table in volts (`AI0` …, `AO1`), and `Stim`.
    pub volts: BTreeMap<String, Vec<f64>>,
}

/// Units the analyses know how to read: length, force, the stimulus.
const KNOWN_UNITS: [&str; 4] = ["", "mm", "mN", "TTL"];

impl Recording {
    /// Sample times (s): sample i (from 0) at (i + 1)/f, as workloopR counts.
    pub fn time_s(&self) -> Vec<f64> {
        let n = self.volts.get("Stim").map_or(0, Vec::len);
        (1..=n).map(|i| i as f64 / self.sample_hz).collect()
    }

    /// A channel in physical units: (volts − offset) × scale.
    pub fn physical(&self, name: &str) -> Option<Vec<f64>> {
        let c = self.channels.iter().find(|c| c.name == name)?;
        let v = self.volts.get(name)?;
        Some(v.iter().map(|x| (x - c.offset) * c.scale).collect())
    }

    /// The first channel recorded in `units` (`mm` for length, `mN` for force).
    pub fn channel_in(&self, units: &str) -> Option<&DdfChannel> {
        self.channels
            .iter()
            .find(|c| c.units == units && c.name.starts_with("AI"))
    }

    /// Length (mm) and force (mN) in physical units, and the stimulus.
    pub fn length_force_stim(&self) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>), IngestError> {
        let get = |units: &str, what: &str| {
            self.channel_in(units)
                .and_then(|c| self.physical(&c.name))
                .ok_or_else(|| IngestError::Ddf {
                    file: self.file.clone(),
                    line: 0,
                    field: "Units".into(),
                    detail: format!("no input channel records {what} in {units}"),
                })
        };
        let stim = self.volts.get("Stim").cloned().unwrap_or_default();
        Ok((get("mm", "length")?, get("mN", "force")?, stim))
    }
}

/// Reads a `.ddf` file (see the module docs).
pub fn read_ddf(path: &Path) -> Result<Recording, IngestError> {
    let text = std::fs::read_to_string(path).map_err(|e| IngestError::Io {
        file: path.to_path_buf(),
        trial: crate::error::TrialName(None),
        source: e,
    })?;
    parse_ddf(&text, path)
}

/// Parses the text of a `.ddf` file; `path` names it in errors.
pub fn parse_ddf(text: &str, path: &Path) -> Result<Recording, IngestError> {
    let t = DdfText {
        lines: text.lines().collect(),
        path,
    };
    let format = t
        .lines
        .first()
        .copied()
        .unwrap_or_default()
        .trim()
        .to_string();
    if !(format.starts_with("DMC") && format.ends_with("Data File")) {
        return Err(t.err(1, "format", format!("{format:?} is not a DMC data file")));
    }
    let calibration = t.section("Calibration Data", 1)?;
    let (header, sample_hz) = t.header(calibration)?;
    let comments_at = t.section("Test Comments", calibration)?;
    let channels = t.calibration_table(calibration, comments_at)?;
    let protocol_at = t.section("Protocol Array", comments_at)?;
    let comments = t.lines[comments_at + 1..protocol_at]
        .join("\n")
        .trim()
        .to_string();
    let data_at = t.section("Test Data in Volts", protocol_at)?;
    let (protocol, experiment) = t.protocol(protocol_at, data_at)?;
    let volts = t.data_table(data_at)?;
    Ok(Recording {
        file: path.to_path_buf(),
        format,
        sample_hz,
        header,
        channels,
        comments,
        protocol,
        experiment,
        volts,
    })
}

/// The lines of a `.ddf` file, and its sections read one at a time; every
/// error names the file, the line (from 1) and the field.
struct DdfText<'a> {
    lines: Vec<&'a str>,
    path: &'a Path,
}

impl DdfText<'_> {
    fn err(&self, line: usize, field: &str, detail: String) -> IngestError {
        IngestError::Ddf {
            file: self.path.to_path_buf(),
            line,
            field: field.to_string(),
            detail,
        }
    }

    fn missing(&self, what: &str) -> IngestError {
        self.err(self.lines.len(), what, format!("no `{what}` section"))
    }

    /// The index of the first line at or after `from` that starts with `prefix`.
    fn find(&self, prefix: &str, from: usize) -> Option<usize> {
        (from..self.lines.len()).find(|&i| self.lines[i].trim_start().starts_with(prefix))
    }

    /// [`Self::find`], a missing section an error.
    fn section(&self, prefix: &str, from: usize) -> Result<usize, IngestError> {
        self.find(prefix, from).ok_or_else(|| self.missing(prefix))
    }

    fn number(&self, line: usize, field: &str, v: Option<&&str>) -> Result<f64, IngestError> {
        let v = v.copied().unwrap_or("");
        v.parse()
            .map_err(|_| self.err(line, field, format!("{v:?} is not a number")))
    }

    /// The `key: value` lines before the calibration table, and the sample rate.
    fn header(&self, calibration: usize) -> Result<(BTreeMap<String, String>, f64), IngestError> {
        let mut header = BTreeMap::new();
        for l in &self.lines[1..calibration] {
            if let Some((k, v)) = l.split_once(':') {
                header.insert(k.trim().to_string(), v.trim().to_string());
            }
        }
        let sample_hz: f64 = header
            .get("Sample Frequency (Hz)")
            .and_then(|v| v.parse().ok())
            .filter(|f: &f64| *f > 0.0)
            .ok_or_else(|| {
                self.err(
                    2,
                    "Sample Frequency (Hz)",
                    "missing or not a positive number".into(),
                )
            })?;
        Ok((header, sample_hz))
    }

    /// The calibration table: one row per property, one column per channel.
    fn calibration_table(
        &self,
        calibration: usize,
        comments_at: usize,
    ) -> Result<Vec<DdfChannel>, IngestError> {
        let rows: BTreeMap<&str, (usize, Vec<&str>)> = (calibration + 1..comments_at)
            .filter_map(|i| {
                let mut cells = self.lines[i].split('\t');
                let name = cells.next()?.trim();
                (!name.is_empty()).then(|| (name, (i + 1, cells.map(str::trim).collect())))
            })
            .collect();
        let row = |name: &str| rows.get(name).ok_or_else(|| self.missing(name));
        let (_, names) = row("Channel")?;
        let (units_line, units) = row("Units")?;
        let (scale_line, scales) = row("Scale (units/V)")?;
        let (offset_line, offsets) = row("Offset (volts)")?;
        let mut channels = Vec::new();
        for (i, name) in names.iter().enumerate() {
            let unit = units.get(i).copied().unwrap_or("").to_string();
            if !KNOWN_UNITS.contains(&unit.as_str()) {
                return Err(self.err(
                    *units_line,
                    "Units",
                    format!(
                        "channel {name} is in {unit:?}; the analyses read mm, mN and TTL (and nothing is converted)"
                    ),
                ));
            }
            channels.push(DdfChannel {
                name: name.to_string(),
                units: unit,
                scale: self.number(*scale_line, "Scale (units/V)", scales.get(i))?,
                offset: self.number(*offset_line, "Offset (volts)", offsets.get(i))?,
            });
        }
        Ok(channels)
    }

    /// The protocol array's timed commands, and the experiment its first
    /// stimulus command names (as workloopR decides).
    fn protocol(
        &self,
        protocol_at: usize,
        data_at: usize,
    ) -> Result<(Vec<ProtocolStep>, Experiment), IngestError> {
        let mut protocol = Vec::new();
        for (i, l) in self
            .lines
            .iter()
            .enumerate()
            .take(data_at)
            .skip(protocol_at + 1)
        {
            if l.trim().is_empty() {
                continue;
            }
            let cells: Vec<&str> = l.split('\t').map(str::trim).collect();
            protocol.push(ProtocolStep {
                wait_s: self.number(i + 1, "Protocol Array", cells.first())?,
                action: cells.get(1).copied().unwrap_or("").to_string(),
                port: cells.get(2).copied().unwrap_or("").to_string(),
                parameters: cells.get(3).copied().unwrap_or("").to_string(),
            });
        }
        let stimulus = protocol.iter().find(|s| s.action.contains("Stim"));
        let experiment = match stimulus.map(|s| s.action.as_str()) {
            Some("Stimulus-Twitch") => Experiment::Twitch,
            Some("Stimulus-Tetanus") => Experiment::Tetanus,
            Some("Stimulus-Train") => Experiment::WorkLoop,
            other => {
                return Err(self.err(
                    protocol_at + 1,
                    "Protocol Array",
                    format!(
                        "the first stimulus command is {other:?}; a twitch, tetanus or work loop starts with \
                         Stimulus-Twitch, Stimulus-Tetanus or Stimulus-Train"
                    ),
                ));
            }
        };
        Ok((protocol, experiment))
    }

    /// The `Test Data in Volts` table by column (a `Stim` column required).
    fn data_table(&self, data_at: usize) -> Result<BTreeMap<String, Vec<f64>>, IngestError> {
        let lines = &self.lines;
        let head_at = (data_at + 1..lines.len())
            .find(|&i| !lines[i].trim().is_empty())
            .ok_or_else(|| self.err(data_at + 1, "Test Data in Volts", "no data table".into()))?;
        let columns: Vec<String> = lines[head_at]
            .split('\t')
            .map(|c| c.trim().to_string())
            .collect();
        let mut volts: BTreeMap<String, Vec<f64>> =
            columns.iter().map(|c| (c.clone(), Vec::new())).collect();
        for (i, l) in lines.iter().enumerate().skip(head_at + 1) {
            if l.trim().is_empty() {
                continue;
            }
            let cells: Vec<&str> = l.split('\t').collect();
            if cells.len() != columns.len() {
                return Err(self.err(
                    i + 1,
                    "Test Data in Volts",
                    format!("{} values for {} columns", cells.len(), columns.len()),
                ));
            }
            for (c, v) in columns.iter().zip(&cells) {
                let x: f64 = v
                    .trim()
                    .parse()
                    .map_err(|_| self.err(i + 1, c, format!("{:?} is not a number", v.trim())))?;
                volts.get_mut(c).expect("a column").push(x);
            }
        }
        if !volts.contains_key("Stim") {
            return Err(self.err(
                head_at + 1,
                "Stim",
                "the data table has no Stim column".into(),
            ));
        }
        Ok(volts)
    }
}
