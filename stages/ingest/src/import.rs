//! Import of a lab's own logs (text/CSV, Aurora `.ddf`, MATLAB `.mat`) into
//! the raw MCAP layout.
//!
//! A mapping TOML says which column is time (and its unit) and which
//! columns become which channels:
//!
//! ```toml
//! experiment = "ch1_sweep"
//! rig = "roboflapper"
//! header = true                # first non-comment line holds column names
//! delimiter = ","              # optional; default: comma, tab or whitespace
//! [time]
//! column = "time"              # a header name or a 1-based column number
//! unit = "s"                   # s | ms | us | ns
//! [[channel]]
//! column = "wing counts"
//! topic = "/roboflapper/wing_encoder"
//! kind = "encoder"             # integer counts, stored exactly
//! counts_per_rev = 4096
//! [[channel]]
//! column = 4
//! topic = "/roboflapper/motor_torque"
//! kind = "scalar"              # value * scale + offset, in `unit`
//! unit = "N m"
//! scale = 0.001
//! [metadata]                   # constant metadata for every file
//! k_s = "0.416"
//! [files."run_017.csv"]        # per-file metadata (protocol parameters)
//! phi0_deg = "40"
//! ```
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::IngestError;
use crate::write::{WriteConfig, write_log};
use crate::{RawChannel, RawData, RawTrial, keys};

/// A column given by header name or 1-based number.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum ColumnRef {
    Index(usize),
    Name(String),
}

impl std::fmt::Display for ColumnRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ColumnRef::Index(i) => write!(f, "#{i}"),
            ColumnRef::Name(n) => write!(f, "{n}"),
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeColumn {
    pub column: ColumnRef,
    /// s, ms, us or ns.
    pub unit: String,
}

#[derive(Debug, Clone, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ColumnKind {
    Encoder,
    Scalar,
}

/// One column → channel rule.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColumnMap {
    pub column: ColumnRef,
    pub topic: String,
    pub kind: ColumnKind,
    /// Encoder resolution (encoder columns).
    pub counts_per_rev: Option<u32>,
    /// Physical unit (scalar columns).
    pub unit: Option<String>,
    /// Scalar columns: physical = value * scale + offset.
    #[serde(default = "one")]
    pub scale: f64,
    #[serde(default)]
    pub offset: f64,
    /// Encoder columns: multiply the read value by this before rounding to a
    /// count (e.g. -1 when the lab's encoder counts the other way).
    #[serde(default = "one")]
    pub count_scale: f64,
}

fn one() -> f64 {
    1.0
}

/// The whole mapping file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImportMapping {
    pub experiment: String,
    pub rig: String,
    #[serde(default)]
    pub header: bool,
    pub delimiter: Option<String>,
    /// The time column of text logs, or time variable of `.mat` logs (an
    /// Aurora `.ddf` file has its own clock).
    pub time: Option<TimeColumn>,
    #[serde(rename = "channel")]
    pub channels: Vec<ColumnMap>,
    #[serde(default)]
    pub metadata: BTreeMap<String, String>,
    #[serde(default)]
    pub files: BTreeMap<String, BTreeMap<String, String>>,
}

/// Loads and checks a mapping TOML.
pub fn load_mapping(path: &Path) -> Result<ImportMapping, IngestError> {
    let text = std::fs::read_to_string(path).map_err(|source| IngestError::Io {
        file: path.to_path_buf(),
        trial: crate::error::TrialName(None),
        source,
    })?;
    parse_mapping(&text, path)
}

/// Parses a mapping from text; `path` is used in errors only.
pub fn parse_mapping(text: &str, path: &Path) -> Result<ImportMapping, IngestError> {
    let m: ImportMapping = toml::from_str(text).map_err(|e| IngestError::Mapping {
        file: path.to_path_buf(),
        key: e
            .span()
            .map(|s| text[s].lines().next().unwrap_or("").to_string())
            .unwrap_or_default(),
        detail: e.message().to_string(),
    })?;
    let bad = |key: &str, detail: String| IngestError::Mapping {
        file: path.to_path_buf(),
        key: key.to_string(),
        detail,
    };
    if let Some(t) = &m.time
        && time_scale(&t.unit).is_none()
    {
        return Err(bad(
            "time.unit",
            format!("`{}` is not one of s, ms, us, ns", t.unit),
        ));
    }
    if m.channels.is_empty() {
        return Err(bad("channel", "no channels mapped".into()));
    }
    for (i, c) in m.channels.iter().enumerate() {
        let key = format!("channel[{i}]");
        if !c.topic.starts_with(&format!("/{}/", m.rig)) {
            return Err(bad(
                &format!("{key}.topic"),
                format!("`{}` must start with `/{}/`", c.topic, m.rig),
            ));
        }
        match c.kind {
            ColumnKind::Encoder if c.counts_per_rev.unwrap_or(0) == 0 => {
                return Err(bad(
                    &format!("{key}.counts_per_rev"),
                    "required (> 0) for encoder columns".into(),
                ));
            }
            ColumnKind::Scalar if c.unit.is_none() => {
                return Err(bad(
                    &format!("{key}.unit"),
                    "required for scalar columns".into(),
                ));
            }
            _ => {}
        }
    }
    Ok(m)
}

fn time_scale(unit: &str) -> Option<f64> {
    Some(match unit {
        "s" => 1e9,
        "ms" => 1e6,
        "us" => 1e3,
        "ns" => 1.0,
        _ => return None,
    })
}

/// The fields of one line: CSV rules (quoted fields may hold the
/// delimiter, `""` is a quote) for a comma, tab or given delimiter, else
/// whitespace-separated (MATLAB's text export).
fn split(line: &str, delim: Option<&str>) -> Result<Vec<String>, String> {
    let d = match delim {
        Some(d) if d.len() == 1 => d.as_bytes()[0],
        Some(d) => return Err(format!("delimiter `{d}` is not one character")),
        None if line.contains(',') => b',',
        None if line.contains('\t') => b'\t',
        None => return Ok(line.split_whitespace().map(String::from).collect()),
    };
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .delimiter(d)
        .flexible(true)
        .from_reader(line.as_bytes());
    match reader.records().next() {
        Some(Ok(r)) => Ok(r.iter().map(|f| f.trim().to_string()).collect()),
        Some(Err(e)) => Err(e.to_string()),
        None => Ok(Vec::new()),
    }
}

/// A mapped channel with no samples yet.
fn empty_channel(c: &ColumnMap) -> RawData {
    match c.kind {
        ColumnKind::Encoder => RawData::Encoder {
            counts_per_rev: c.counts_per_rev.unwrap_or(1),
            counts: Vec::new(),
        },
        ColumnKind::Scalar => RawData::Scalar {
            unit: c.unit.clone().unwrap_or_default(),
            values: Vec::new(),
        },
    }
}

/// One read value into its channel: an encoder count (× `count_scale`, an
/// integer) or a scalar (× `scale` + `offset`, in the mapping's unit).
fn push_value(c: &ColumnMap, d: &mut RawData, v: f64) -> Result<(), String> {
    match d {
        RawData::Encoder { counts, .. } => {
            let x = v * c.count_scale;
            if !x.is_finite() || (x - x.round()).abs() > 1e-6 || x.abs() > i32::MAX as f64 {
                return Err(format!("`{v}` is not an integer encoder count"));
            }
            counts.push(x.round() as i32);
        }
        RawData::Scalar { values, .. } => values.push((v * c.scale + c.offset) as f32),
    }
    Ok(())
}

/// Converts one CSV file into a [`RawTrial`] (trial id = file stem).
pub fn csv_to_trial(mapping: &ImportMapping, file: &Path) -> Result<RawTrial, IngestError> {
    let text = std::fs::read_to_string(file).map_err(|source| IngestError::Io {
        file: file.to_path_buf(),
        trial: crate::error::TrialName(None),
        source,
    })?;
    let csv_err = |line: usize, column: &str, detail: String| IngestError::Csv {
        file: file.to_path_buf(),
        line,
        column: column.to_string(),
        detail,
    };
    let delim = mapping.delimiter.as_deref();
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l))
        .filter(|(_, l)| {
            let t = l.trim();
            !t.is_empty() && !t.starts_with('%') && !t.starts_with('#')
        });
    let names: Vec<String> = if mapping.header {
        match lines.next() {
            Some((n, l)) => split(l, delim).map_err(|e| csv_err(n, "", e))?,
            None => return Err(csv_err(0, "", "no header line".into())),
        }
    } else {
        Vec::new()
    };
    let resolve = |c: &ColumnRef| -> Result<usize, IngestError> {
        match c {
            ColumnRef::Index(0) => Err(csv_err(0, "0", "column numbers start at 1".into())),
            ColumnRef::Index(i) => Ok(i - 1),
            ColumnRef::Name(n) => names
                .iter()
                .position(|h| h == n)
                .ok_or_else(|| csv_err(1, n, "no such column in the header".into())),
        }
    };
    let Some(time) = &mapping.time else {
        return Err(IngestError::Mapping {
            file: file.to_path_buf(),
            key: "time".into(),
            detail: "a text log needs a [time] column in the mapping".into(),
        });
    };
    let tcol = resolve(&time.column)?;
    let tscale = time_scale(&time.unit).unwrap_or(1e9);
    let cols: Vec<usize> = mapping
        .channels
        .iter()
        .map(|c| resolve(&c.column))
        .collect::<Result<_, _>>()?;
    let mut time_ns = Vec::new();
    let mut data: Vec<RawData> = mapping.channels.iter().map(empty_channel).collect();
    let mut t0: Option<f64> = None;
    for (lineno, line) in lines {
        let f = split(line, delim).map_err(|e| csv_err(lineno, "", e))?;
        let get = |ix: usize, name: &ColumnRef| -> Result<f64, IngestError> {
            let s = f.get(ix).ok_or_else(|| {
                csv_err(
                    lineno,
                    &name.to_string(),
                    format!("only {} fields", f.len()),
                )
            })?;
            s.parse::<f64>()
                .map_err(|e| csv_err(lineno, &name.to_string(), format!("`{s}`: {e}")))
        };
        let t = get(tcol, &time.column)?;
        if !t.is_finite() {
            return Err(csv_err(
                lineno,
                &time.column.to_string(),
                "time is not finite".into(),
            ));
        }
        // Trial clock starts at the first sample.
        let t0v = *t0.get_or_insert(t);
        let tn = ((t - t0v) * tscale).round();
        if tn < 0.0 {
            return Err(csv_err(
                lineno,
                &time.column.to_string(),
                "time goes backwards past the first sample".into(),
            ));
        }
        time_ns.push(tn as u64);
        for ((c, &ix), d) in mapping.channels.iter().zip(&cols).zip(data.iter_mut()) {
            let v = get(ix, &c.column)?;
            push_value(c, d, v).map_err(|e| csv_err(lineno, &c.column.to_string(), e))?;
        }
    }
    if time_ns.is_empty() {
        return Err(csv_err(0, "", "no data rows".into()));
    }
    Ok(trial(mapping, file, BTreeMap::new(), &time_ns, data))
}

/// The trial of one imported file: the mapping's and the file's metadata
/// (trial id = file stem), one channel per mapped column on one clock.
fn trial(
    mapping: &ImportMapping,
    file: &Path,
    from_file: BTreeMap<String, String>,
    time_ns: &[u64],
    data: Vec<RawData>,
) -> RawTrial {
    let trial_id = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "trial".into());
    let mut metadata = from_file;
    metadata.extend(mapping.metadata.clone());
    if let Some(fname) = file.file_name().map(|s| s.to_string_lossy().into_owned())
        && let Some(extra) = mapping.files.get(&fname)
    {
        metadata.extend(extra.clone());
    }
    metadata.insert(keys::EXPERIMENT.into(), mapping.experiment.clone());
    metadata.insert(keys::RIG.into(), mapping.rig.clone());
    metadata.insert(keys::TRIAL_ID.into(), trial_id);
    metadata.insert(keys::SOURCE.into(), "import".into());
    metadata.insert(
        "import_file".into(),
        file.file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
    );
    let channels = mapping
        .channels
        .iter()
        .zip(data)
        .map(|(c, d)| RawChannel {
            topic: c.topic.clone(),
            metadata: BTreeMap::from([("imported_from".to_string(), c.column.to_string())]),
            time_ns: time_ns.to_vec(),
            data: d,
        })
        .collect();
    let mut t = RawTrial { metadata, channels };
    t.declare_channels();
    t
}

/// Converts one Aurora DMC `.ddf` recording into a [`RawTrial`]: each mapped
/// column is a channel of the file (`AI0`, `AI1`, …, `Stim`) in the physical
/// units its calibration gives, checked against the mapping's `unit` (a
/// different unit needs the `scale` and `offset` that convert to it),
/// on the file's own sample clock; the header, the test comments, the
/// protocol and the experiment type it implies are kept as `ddf.*` metadata.
pub fn ddf_to_trial(mapping: &ImportMapping, file: &Path) -> Result<RawTrial, IngestError> {
    let rec = crate::ddf::read_ddf(file)?;
    let bad = |column: &str, detail: String| IngestError::Mapping {
        file: file.to_path_buf(),
        key: format!("channel `{column}`"),
        detail,
    };
    let mut data = Vec::new();
    for c in &mapping.channels {
        let name = c.column.to_string();
        if c.kind != ColumnKind::Scalar {
            return Err(bad(&name, "a .ddf channel is a scalar reading".into()));
        }
        let (values, units) = if name == "Stim" {
            (rec.volts.get("Stim").cloned(), "TTL".to_string())
        } else {
            let units = rec
                .channels
                .iter()
                .find(|ch| ch.name == name)
                .map(|ch| ch.units.clone());
            (rec.physical(&name), units.unwrap_or_default())
        };
        let Some(values) = values else {
            let known: Vec<&str> = rec.channels.iter().map(|ch| ch.name.as_str()).collect();
            return Err(bad(
                &name,
                format!(
                    "no such channel in the file (it has {}, Stim)",
                    known.join(", ")
                ),
            ));
        };
        let unit = c.unit.clone().unwrap_or_else(|| units.clone());
        if unit != units && c.scale == 1.0 && c.offset == 0.0 {
            return Err(bad(
                &name,
                format!(
                    "the file records it in {units}, the mapping says {unit}: give the scale (and offset) between them"
                ),
            ));
        }
        data.push(RawData::Scalar {
            unit,
            values: values
                .iter()
                .map(|v| (v * c.scale + c.offset) as f32)
                .collect(),
        });
    }
    let n = rec.time_s().len();
    let time_ns: Vec<u64> = (0..n)
        .map(|i| (i as f64 * 1e9 / rec.sample_hz).round() as u64)
        .collect();
    let mut meta: BTreeMap<String, String> = rec
        .header
        .iter()
        .map(|(k, v)| (format!("ddf.{k}"), v.clone()))
        .collect();
    meta.insert("ddf.format".into(), rec.format.clone());
    meta.insert("ddf.sample_hz".into(), rec.sample_hz.to_string());
    meta.insert("ddf.experiment".into(), rec.experiment.name().into());
    meta.insert("ddf.comments".into(), rec.comments.clone());
    let protocol: Vec<String> = rec
        .protocol
        .iter()
        .map(|p| format!("{}\t{}\t{}\t{}", p.wait_s, p.action, p.port, p.parameters))
        .collect();
    meta.insert("ddf.protocol".into(), protocol.join("\n"));
    for ch in &rec.channels {
        meta.insert(format!("ddf.{}.units", ch.name), ch.units.clone());
        meta.insert(format!("ddf.{}.scale", ch.name), ch.scale.to_string());
        meta.insert(format!("ddf.{}.offset", ch.name), ch.offset.to_string());
    }
    Ok(trial(mapping, file, meta, &time_ns, data))
}

/// Converts one MATLAB `.mat` log (level 5, see [`crate::mat`]) into a
/// [`RawTrial`]: the mapping's `[time]` and each `[[channel]]` name a
/// variable (`column = "force"`, a vector, or `"data(:,2)"`, a matrix's
/// column), converted as CSV columns are (`unit`, `scale`, `offset`;
/// encoder counts exactly). The file's header text and its variables
/// (`whos`-style) are kept as `mat.*` metadata.
pub fn mat_to_trial(mapping: &ImportMapping, file: &Path) -> Result<RawTrial, IngestError> {
    let log = crate::mat::read_mat(file)?;
    let bad = |column: &ColumnRef, detail: String| IngestError::Mat {
        file: file.to_path_buf(),
        field: format!("variable `{column}`"),
        detail,
    };
    let column = |c: &ColumnRef| -> Result<Vec<f64>, IngestError> {
        match c {
            ColumnRef::Name(n) => log.column(n).map_err(|e| bad(c, e)),
            ColumnRef::Index(_) => Err(IngestError::Mapping {
                file: file.to_path_buf(),
                key: format!("column {c}"),
                detail: "a .mat file's variables are named, not numbered".into(),
            }),
        }
    };
    let Some(time) = &mapping.time else {
        return Err(IngestError::Mapping {
            file: file.to_path_buf(),
            key: "time".into(),
            detail: "a .mat log needs a [time] variable in the mapping".into(),
        });
    };
    let t = column(&time.column)?;
    let Some(&t0) = t.first() else {
        return Err(bad(&time.column, "the time variable is empty".into()));
    };
    let tscale = time_scale(&time.unit).unwrap_or(1e9);
    let mut time_ns = Vec::with_capacity(t.len());
    for (i, &ti) in t.iter().enumerate() {
        // the trial clock starts at the first sample
        let tn = ((ti - t0) * tscale).round();
        if !tn.is_finite() || tn < 0.0 {
            return Err(bad(
                &time.column,
                format!(
                    "sample {}: time {ti} is not finite or before the first sample",
                    i + 1
                ),
            ));
        }
        time_ns.push(tn as u64);
    }
    let mut data = Vec::new();
    for c in &mapping.channels {
        let values = column(&c.column)?;
        if values.len() != t.len() {
            return Err(bad(
                &c.column,
                format!(
                    "{} samples, the time variable has {}",
                    values.len(),
                    t.len()
                ),
            ));
        }
        let mut d = empty_channel(c);
        for (i, v) in values.into_iter().enumerate() {
            push_value(c, &mut d, v)
                .map_err(|e| bad(&c.column, format!("sample {}: {e}", i + 1)))?;
        }
        data.push(d);
    }
    let mut meta = BTreeMap::from([
        ("mat.header".to_string(), log.header.clone()),
        ("mat.format".to_string(), "MATLAB level 5".to_string()),
    ]);
    let vars: Vec<String> = log
        .variables
        .iter()
        .map(|v| format!("{} {}", v.name, v.describe()))
        .collect();
    meta.insert("mat.variables".into(), vars.join(", "));
    Ok(trial(mapping, file, meta, &time_ns, data))
}

/// Converts each file (an Aurora `.ddf` recording, a MATLAB `.mat` log, or a text/CSV log) into
/// `out_dir/<experiment>/<stem>.mcap`; returns the files written. Every file
/// is read and checked before any is written, so a bad file writes nothing;
/// two files with one stem are an error.
pub fn import_logs(
    mapping: &ImportMapping,
    files: &[PathBuf],
    out_dir: &Path,
) -> Result<Vec<PathBuf>, IngestError> {
    let plain = |s: &str| {
        !s.is_empty()
            && s.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    };
    if !plain(&mapping.experiment) {
        return Err(IngestError::Mapping {
            file: PathBuf::from("(mapping)"),
            key: "experiment".into(),
            detail: format!(
                "`{}` is not a plain experiment name (letters, digits, `_`, `-`)",
                mapping.experiment
            ),
        });
    }
    let mut trials: BTreeMap<String, (PathBuf, RawTrial)> = BTreeMap::new();
    for f in files {
        let ext = f
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        let t = match ext.as_deref() {
            Some("ddf") => ddf_to_trial(mapping, f)?,
            Some("mat") => mat_to_trial(mapping, f)?,
            _ => csv_to_trial(mapping, f)?,
        };
        let id = t.metadata[keys::TRIAL_ID].clone();
        if let Some((first, _)) = trials.get(&id) {
            return Err(IngestError::Csv {
                file: f.clone(),
                line: 0,
                column: String::new(),
                detail: format!(
                    "trial `{id}` is also {}: two inputs would write one log",
                    first.display()
                ),
            });
        }
        trials.insert(id, (f.clone(), t));
    }
    let mut written = Vec::new();
    for (id, (_, t)) in trials {
        let out = out_dir.join(&mapping.experiment).join(format!("{id}.mcap"));
        write_log(&out, &t, &WriteConfig::default())?;
        written.push(out);
    }
    Ok(written)
}
