use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use mcap::McapError;
use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use rayon::prelude::*;

use crate::error::{IngestError, TrialName};
use crate::{
    RawChannel, RawData, RawTrial, SCHEMA_ENCODER, SCHEMA_SCALAR, TRIAL_METADATA, counts_to_rad,
    keys,
};

/// One channel in physical units.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// `/rig/sensor`.
    pub topic: String,
    /// Physical unit of `values` ("rad" for encoders).
    pub unit: String,
    /// Acquisition time of each sample, ns since trial start.
    pub time_ns: Vec<u64>,
    /// Samples in `unit`.
    pub values: Vec<f64>,
    /// Encoder resolution, for encoder channels.
    pub counts_per_rev: Option<u32>,
    /// Per-channel MCAP metadata (sensor, nominal rate, ...).
    pub metadata: BTreeMap<String, String>,
}

impl Channel {
    pub fn len(&self) -> usize {
        self.values.len()
    }
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
    /// Sample times in seconds.
    pub fn time_s(&self) -> Vec<f64> {
        self.time_ns.iter().map(|&t| t as f64 * 1e-9).collect()
    }
}

/// One trial in physical units plus its metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    pub file: PathBuf,
    pub trial_id: String,
    pub experiment: String,
    pub rig: String,
    /// `twin` or `import`.
    pub source: String,
    /// All keys of the trial metadata record (protocol parameters, seed...).
    pub metadata: BTreeMap<String, String>,
    /// Channels in file order.
    pub channels: Vec<Channel>,
}

impl Trial {
    pub(crate) fn name(&self) -> TrialName {
        TrialName(Some(self.trial_id.clone()))
    }

    /// The channel `topic`, or [`IngestError::MissingChannel`].
    pub fn channel(&self, topic: &str) -> Result<&Channel, IngestError> {
        self.channels
            .iter()
            .find(|c| c.topic == topic)
            .ok_or_else(|| IngestError::MissingChannel {
                file: self.file.clone(),
                trial: self.name(),
                channel: topic.to_string(),
            })
    }

    /// A metadata value, or [`IngestError::MissingMetadata`].
    pub fn param(&self, key: &str) -> Result<&str, IngestError> {
        self.metadata
            .get(key)
            .map(|s| s.as_str())
            .ok_or_else(|| IngestError::MissingMetadata {
                file: self.file.clone(),
                trial: self.name(),
                key: key.to_string(),
            })
    }

    /// A numeric metadata value.
    pub fn param_f64(&self, key: &str) -> Result<f64, IngestError> {
        let v = self.param(key)?;
        v.trim()
            .parse::<f64>()
            .map_err(|e| IngestError::InvalidMetadata {
                file: self.file.clone(),
                trial: self.name(),
                key: key.to_string(),
                value: v.to_string(),
                reason: e.to_string(),
            })
    }

    /// An integer metadata value.
    pub fn param_u64(&self, key: &str) -> Result<u64, IngestError> {
        let v = self.param(key)?;
        v.trim()
            .parse::<u64>()
            .map_err(|e| IngestError::InvalidMetadata {
                file: self.file.clone(),
                trial: self.name(),
                key: key.to_string(),
                value: v.to_string(),
                reason: e.to_string(),
            })
    }

    /// Total number of samples over all channels.
    pub fn n_samples(&self) -> usize {
        self.channels.iter().map(|c| c.len()).sum()
    }
}

fn stem(file: &Path) -> TrialName {
    TrialName(file.file_stem().map(|s| s.to_string_lossy().into_owned()))
}

fn map_file(file: &Path) -> Result<Bytes, IngestError> {
    let f = std::fs::File::open(file).map_err(|source| IngestError::Io {
        file: file.to_path_buf(),
        trial: stem(file),
        source,
    })?;
    let len = f
        .metadata()
        .map_err(|source| IngestError::Io {
            file: file.to_path_buf(),
            trial: stem(file),
            source,
        })?
        .len();
    if len == 0 {
        return Ok(Bytes::Empty);
    }
    // SAFETY: raw logs are written once (temp file + rename) and never
    // modified in place; a concurrent truncation would at worst fault.
    let m = unsafe { memmap2::Mmap::map(&f) }.map_err(|source| IngestError::Io {
        file: file.to_path_buf(),
        trial: stem(file),
        source,
    })?;
    Ok(Bytes::Map(m))
}

enum Bytes {
    Empty,
    Map(memmap2::Mmap),
}

impl Bytes {
    fn as_slice(&self) -> &[u8] {
        match self {
            Bytes::Empty => &[],
            Bytes::Map(m) => m,
        }
    }
}

/// Reads a file's raw samples exactly as written.
pub fn read_raw(file: &Path) -> Result<RawTrial, IngestError> {
    let b = map_file(file)?;
    read_raw_bytes(b.as_slice(), file)
}

/// Reads a trial in physical units, checking the required metadata keys and
/// that every channel the file declares is present.
pub fn read_log(file: &Path) -> Result<Trial, IngestError> {
    let b = map_file(file)?;
    read_log_bytes(b.as_slice(), file)
}

/// Like [`read_log`], additionally requiring the given channels.
pub fn read_log_expect(file: &Path, required: &[&str]) -> Result<Trial, IngestError> {
    let t = read_log(file)?;
    for r in required {
        t.channel(r)?;
    }
    Ok(t)
}

/// Every `.mcap` file under `dir` (recursively), sorted; e.g. `data/raw`
/// gives `data/raw/<experiment>/<trial_id>.mcap` for all experiments.
pub fn list_logs(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d)? {
            let e = e?;
            let p = e.path();
            // a linked folder is not followed (a link to a parent would loop);
            // a linked file is read, and a dangling one becomes an exclusion
            if e.file_type()?.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "mcap") {
                out.push(p);
            }
        }
    }
    out.sort();
    Ok(out)
}

/// A file left out of ingest, for the exclusions table.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Exclusion {
    pub file: PathBuf,
    /// Trial id when known (else the file stem, when the file names it).
    pub trial: Option<String>,
    /// [`IngestError::kind`].
    pub kind: String,
    /// Channel / metadata key / column, when the error is about one.
    pub field: Option<String>,
    /// The full error message.
    pub message: String,
}

impl From<&IngestError> for Exclusion {
    fn from(e: &IngestError) -> Self {
        Exclusion {
            file: e.file().to_path_buf(),
            trial: e.trial().map(str::to_string),
            kind: e.kind().to_string(),
            field: e.field().map(str::to_string),
            message: e.to_string(),
        }
    }
}

/// Reads every log under `dir` in parallel; good trials (file order) and
/// exclusions. Never stops at a bad file.
pub fn ingest_dir(dir: &Path) -> Result<(Vec<Trial>, Vec<Exclusion>), IngestError> {
    let files = list_logs(dir).map_err(|source| IngestError::Io {
        file: dir.to_path_buf(),
        trial: TrialName(None),
        source,
    })?;
    let mut good = Vec::new();
    let mut bad = Vec::new();
    for r in read_logs(&files) {
        match r {
            Ok(t) => good.push(t),
            Err(e) => bad.push(Exclusion::from(&e)),
        }
    }
    Ok((good, bad))
}

/// Reads many files in parallel (rayon); one result per path, in order.
pub fn read_logs(files: &[PathBuf]) -> Vec<Result<Trial, IngestError>> {
    files.par_iter().map(|f| read_log(f)).collect()
}

/// [`read_log`] on bytes in memory; `file` is used in errors only.
pub fn read_log_bytes(bytes: &[u8], file: &Path) -> Result<Trial, IngestError> {
    let raw = read_raw_bytes(bytes, file)?;
    let name = TrialName(raw.metadata.get(keys::TRIAL_ID).cloned());
    let missing = |key: &str| IngestError::MissingMetadata {
        file: file.to_path_buf(),
        trial: name.clone(),
        key: key.to_string(),
    };
    for k in keys::REQUIRED {
        if !raw.metadata.contains_key(k) {
            return Err(missing(k));
        }
    }
    let source = raw.metadata[keys::SOURCE].clone();
    if source == "twin" {
        let v = raw
            .metadata
            .get(keys::TWIN_SEED)
            .ok_or_else(|| missing(keys::TWIN_SEED))?;
        if v.parse::<u64>().is_err() {
            return Err(IngestError::InvalidMetadata {
                file: file.to_path_buf(),
                trial: name.clone(),
                key: keys::TWIN_SEED.into(),
                value: v.clone(),
                reason: "not a decimal u64".into(),
            });
        }
    }
    for want in raw.metadata[keys::CHANNELS]
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
    {
        if !raw.channels.iter().any(|c| c.topic == want) {
            return Err(IngestError::MissingChannel {
                file: file.to_path_buf(),
                trial: name.clone(),
                channel: want.to_string(),
            });
        }
    }
    let channels = raw
        .channels
        .into_iter()
        .map(|c| {
            let (unit, values, cpr) = match c.data {
                RawData::Encoder {
                    counts_per_rev,
                    counts,
                } => (
                    "rad".to_string(),
                    counts
                        .iter()
                        .map(|&n| counts_to_rad(n, counts_per_rev))
                        .collect(),
                    Some(counts_per_rev),
                ),
                RawData::Scalar { unit, values } => {
                    (unit, values.iter().map(|&v| v as f64).collect(), None)
                }
            };
            Channel {
                topic: c.topic,
                unit,
                time_ns: c.time_ns,
                values,
                counts_per_rev: cpr,
                metadata: c.metadata,
            }
        })
        .collect();
    let m = raw.metadata;
    Ok(Trial {
        file: file.to_path_buf(),
        trial_id: m[keys::TRIAL_ID].clone(),
        experiment: m[keys::EXPERIMENT].clone(),
        rig: m[keys::RIG].clone(),
        source,
        metadata: m,
        channels,
    })
}

fn classify(e: McapError, file: &Path, trial: &TrialName) -> IngestError {
    let detail = e.to_string();
    let file = file.to_path_buf();
    let trial = trial.clone();
    match e {
        McapError::UnexpectedEof | McapError::BadFooter => IngestError::Truncated {
            file,
            trial,
            detail,
        },
        McapError::BadChunkCrc { .. }
        | McapError::DecompressionError(_)
        | McapError::UnexpectedEoc
        | McapError::BadChunkLength { .. }
        | McapError::ChunkTooLarge(_)
        | McapError::Io(_) => IngestError::CorruptChunk {
            file,
            trial,
            detail,
        },
        _ => IngestError::Corrupt {
            file,
            trial,
            detail,
        },
    }
}

/// Largest decompressed chunk accepted (writers use 1 MiB chunks).
const CHUNK_LIMIT: usize = 256 << 20;

enum Kind {
    Encoder,
    Scalar,
}

/// [`read_raw`] on bytes in memory; `file` is used in errors only.
pub fn read_raw_bytes(bytes: &[u8], file: &Path) -> Result<RawTrial, IngestError> {
    let mut log = Log::new(file);
    if bytes.is_empty() {
        return Err(log.truncated("empty file"));
    }
    if bytes.len() < mcap::MAGIC.len() {
        return Err(log.truncated("shorter than the MCAP magic"));
    }
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_prevalidate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_check_finishes_after_end_magic(true)
            .with_record_length_limit(CHUNK_LIMIT.max(bytes.len())),
    );
    let mut rest = bytes;
    while let Some(ev) = reader.next_event() {
        let ev = ev.map_err(|e| classify(e, file, &log.name))?;
        match ev {
            LinearReadEvent::ReadRequest(need) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
            }
            LinearReadEvent::Record { data, opcode } => {
                let rec =
                    mcap::parse_record(opcode, data).map_err(|e| classify(e, file, &log.name))?;
                log.record(rec)?;
            }
        }
    }
    log.finish()
}

/// A log as its records are read: the trial's metadata, the schemas and
/// channels declared so far and their messages decoded; errors name the
/// file and (once its metadata is read) the trial.
struct Log<'a> {
    file: &'a Path,
    name: TrialName,
    metadata: Option<BTreeMap<String, String>>,
    schemas: HashMap<u16, (String, String)>,
    /// channel id -> (index into channels, kind)
    chan_ix: HashMap<u16, (usize, Kind)>,
    channels: Vec<RawChannel>,
    seen_footer: bool,
}

impl<'a> Log<'a> {
    fn new(file: &'a Path) -> Self {
        Log {
            file,
            name: stem(file),
            metadata: None,
            schemas: HashMap::new(),
            chan_ix: HashMap::new(),
            channels: Vec::new(),
            seen_footer: false,
        }
    }

    fn truncated(&self, detail: &str) -> IngestError {
        IngestError::Truncated {
            file: self.file.to_path_buf(),
            trial: self.name.clone(),
            detail: detail.into(),
        }
    }

    fn record(&mut self, rec: Record) -> Result<(), IngestError> {
        match rec {
            Record::Metadata(m) if m.name == TRIAL_METADATA && self.metadata.is_none() => {
                if let Some(t) = m.metadata.get(keys::TRIAL_ID) {
                    self.name = TrialName(Some(t.clone()));
                }
                self.metadata = Some(m.metadata);
            }
            Record::Schema { header, .. } => {
                self.schemas
                    .insert(header.id, (header.name, header.encoding));
            }
            Record::Channel(c) => self.channel(c)?,
            Record::Message { header, data } => {
                let Some((ix, kind)) = self.chan_ix.get(&header.channel_id) else {
                    return Err(IngestError::Corrupt {
                        file: self.file.to_path_buf(),
                        trial: self.name.clone(),
                        detail: format!("message on undeclared channel id {}", header.channel_id),
                    });
                };
                let ch = &mut self.channels[*ix];
                decode_into(ch, kind, &data).map_err(|detail| IngestError::Decode {
                    file: self.file.to_path_buf(),
                    trial: self.name.clone(),
                    channel: ch.topic.clone(),
                    detail,
                })?;
            }
            Record::Footer(_) => self.seen_footer = true,
            _ => {}
        }
        Ok(())
    }

    /// A channel declaration: its schema must be one of springwing's two.
    fn channel(&mut self, c: mcap::records::Channel) -> Result<(), IngestError> {
        if self.chan_ix.contains_key(&c.id) {
            return Ok(()); // repeated in the summary section
        }
        let unknown = |schema: String, encoding: String| IngestError::UnknownSchema {
            file: self.file.to_path_buf(),
            trial: self.name.clone(),
            channel: c.topic.clone(),
            schema,
            encoding,
        };
        let Some((sname, senc)) = self.schemas.get(&c.schema_id) else {
            return Err(unknown(
                format!("<id {}>", c.schema_id),
                c.message_encoding.clone(),
            ));
        };
        if senc != "protobuf" || c.message_encoding != "protobuf" {
            return Err(unknown(sname.clone(), c.message_encoding.clone()));
        }
        let (kind, data) = match sname.as_str() {
            SCHEMA_ENCODER => (
                Kind::Encoder,
                RawData::Encoder {
                    counts_per_rev: 0,
                    counts: Vec::new(),
                },
            ),
            SCHEMA_SCALAR => (
                Kind::Scalar,
                RawData::Scalar {
                    unit: c.metadata.get("unit").cloned().unwrap_or_default(),
                    values: Vec::new(),
                },
            ),
            _ => return Err(unknown(sname.clone(), senc.clone())),
        };
        let mut md = c.metadata;
        md.remove("unit");
        self.chan_ix.insert(c.id, (self.channels.len(), kind));
        self.channels.push(RawChannel {
            topic: c.topic,
            metadata: md,
            time_ns: Vec::new(),
            data,
        });
        Ok(())
    }

    /// The trial, once every record is read: a footer and the trial's
    /// metadata are required.
    fn finish(self) -> Result<RawTrial, IngestError> {
        if !self.seen_footer {
            return Err(self.truncated("no footer record"));
        }
        let Some(metadata) = self.metadata else {
            return Err(IngestError::MissingMetadata {
                file: self.file.to_path_buf(),
                trial: self.name,
                key: TRIAL_METADATA.into(),
            });
        };
        Ok(RawTrial {
            metadata,
            channels: self.channels,
        })
    }
}

fn decode_into(ch: &mut RawChannel, kind: &Kind, data: &[u8]) -> Result<(), String> {
    match (kind, &mut ch.data) {
        (
            Kind::Encoder,
            RawData::Encoder {
                counts_per_rev,
                counts,
            },
        ) => {
            let (nt, nc, cpr) = crate::wire::decode_encoder(data, &mut ch.time_ns, counts)?;
            if nt != nc {
                return Err(format!("{nt} times but {nc} counts"));
            }
            if cpr == 0 {
                return Err("counts_per_rev is 0".into());
            }
            if *counts_per_rev != 0 && *counts_per_rev != cpr {
                return Err(format!(
                    "counts_per_rev changed from {counts_per_rev} to {cpr}"
                ));
            }
            *counts_per_rev = cpr;
        }
        (Kind::Scalar, RawData::Scalar { unit, values }) => {
            let (nt, nv, u) = crate::wire::decode_scalar(data, &mut ch.time_ns, values)?;
            if nt != nv {
                return Err(format!("{nt} times but {nv} values"));
            }
            if u != *unit {
                return Err(format!("unit `{u}` differs from the channel's `{unit}`"));
            }
        }
        _ => return Err("schema/kind mismatch".into()),
    }
    Ok(())
}
