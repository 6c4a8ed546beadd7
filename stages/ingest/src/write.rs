use std::collections::BTreeMap;
use std::io::{Cursor, Seek, Write};
use std::path::Path;

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions};
use prost::Message as _;

use crate::error::{IngestError, TrialName};
use crate::proto::{EncoderSamples, ScalarSamples};
use crate::{
    DESCRIPTOR_SET, PROFILE, RawData, RawTrial, SCHEMA_ENCODER, SCHEMA_SCALAR, TRIAL_METADATA, keys,
};

/// Writer settings.
#[derive(Debug, Clone)]
pub struct WriteConfig {
    /// Samples per protobuf message (per channel).
    pub batch: usize,
    /// zstd level (0 = zstd default, 3).
    pub zstd_level: u32,
    /// Target uncompressed chunk size in bytes.
    pub chunk_size: u64,
}

impl Default for WriteConfig {
    fn default() -> Self {
        WriteConfig {
            batch: 1000,
            zstd_level: 0,
            chunk_size: 1 << 20,
        }
    }
}

fn trial_name(t: &RawTrial) -> TrialName {
    TrialName(t.metadata.get(keys::TRIAL_ID).cloned())
}

/// Writes one trial to `path` (atomically: a temporary file renamed into
/// place). Returns the file size in bytes.
pub fn write_log(path: &Path, trial: &RawTrial, cfg: &WriteConfig) -> Result<u64, IngestError> {
    let werr = |detail: String| IngestError::Write {
        file: path.to_path_buf(),
        trial: trial_name(trial),
        detail,
    };
    let ioerr = |source| IngestError::Io {
        file: path.to_path_buf(),
        trial: trial_name(trial),
        source,
    };
    if let Some(dir) = path.parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir).map_err(ioerr)?;
    }
    let bytes = encode(trial, cfg).map_err(werr)?;
    let tmp = path.with_extension("mcap.tmp");
    std::fs::write(&tmp, &bytes).map_err(ioerr)?;
    std::fs::rename(&tmp, path).map_err(ioerr)?;
    Ok(bytes.len() as u64)
}

/// Encodes one trial into an in-memory MCAP file.
pub fn write_log_to_vec(trial: &RawTrial, cfg: &WriteConfig) -> Result<Vec<u8>, IngestError> {
    encode(trial, cfg).map_err(|detail| IngestError::Write {
        file: "<memory>".into(),
        trial: trial_name(trial),
        detail,
    })
}

fn encode(trial: &RawTrial, cfg: &WriteConfig) -> Result<Vec<u8>, String> {
    let mut cur = Cursor::new(Vec::with_capacity(1 << 16));
    write_to(&mut cur, trial, cfg)?;
    Ok(cur.into_inner())
}

fn write_to<W: Write + Seek>(w: W, trial: &RawTrial, cfg: &WriteConfig) -> Result<(), String> {
    let e = |x: mcap::McapError| x.to_string();
    for k in keys::REQUIRED {
        if !trial.metadata.contains_key(k) {
            return Err(format!("metadata key `{k}` missing"));
        }
    }
    let batch = cfg.batch.max(1);
    let mut out = WriteOptions::new()
        .compression(Some(Compression::Zstd))
        .compression_level(cfg.zstd_level)
        .compression_threads(0)
        .chunk_size(Some(cfg.chunk_size))
        .profile(PROFILE)
        .library(concat!("springwing-ingest/", env!("CARGO_PKG_VERSION")))
        .create(w)
        .map_err(e)?;
    // Metadata first, so a truncated file still names its trial.
    out.write_metadata(&Metadata {
        name: TRIAL_METADATA.to_string(),
        metadata: trial.metadata.clone(),
    })
    .map_err(e)?;
    let enc_schema = out
        .add_schema(SCHEMA_ENCODER, "protobuf", DESCRIPTOR_SET)
        .map_err(e)?;
    let sca_schema = out
        .add_schema(SCHEMA_SCALAR, "protobuf", DESCRIPTOR_SET)
        .map_err(e)?;
    let mut ids = Vec::with_capacity(trial.channels.len());
    for ch in &trial.channels {
        if ch.time_ns.len() != ch.data.len() {
            return Err(format!(
                "channel `{}`: {} times but {} samples",
                ch.topic,
                ch.time_ns.len(),
                ch.data.len()
            ));
        }
        let mut md: BTreeMap<String, String> = ch.metadata.clone();
        md.insert("unit".into(), ch.data.unit().to_string());
        let schema = match ch.data {
            RawData::Encoder { .. } => enc_schema,
            RawData::Scalar { .. } => sca_schema,
        };
        ids.push(
            out.add_channel(schema, &ch.topic, "protobuf", &md)
                .map_err(e)?,
        );
    }
    // Interleave batches across channels in log-time order.
    let nbatches = trial
        .channels
        .iter()
        .map(|c| c.time_ns.len().div_ceil(batch))
        .max()
        .unwrap_or(0);
    let mut seq = vec![0u32; trial.channels.len()];
    let mut buf = Vec::new();
    for b in 0..nbatches {
        for (ci, ch) in trial.channels.iter().enumerate() {
            let lo = b * batch;
            if lo >= ch.time_ns.len() {
                continue;
            }
            let hi = (lo + batch).min(ch.time_ns.len());
            buf.clear();
            let times = ch.time_ns[lo..hi].to_vec();
            match &ch.data {
                RawData::Encoder {
                    counts_per_rev,
                    counts,
                } => EncoderSamples {
                    time_ns: times,
                    counts: counts[lo..hi].to_vec(),
                    counts_per_rev: *counts_per_rev,
                }
                .encode(&mut buf),
                RawData::Scalar { unit, values } => ScalarSamples {
                    time_ns: times,
                    value: values[lo..hi].to_vec(),
                    unit: unit.clone(),
                }
                .encode(&mut buf),
            }
            .map_err(|x| x.to_string())?;
            let t = ch.time_ns[lo];
            out.write_to_known_channel(
                &MessageHeader {
                    channel_id: ids[ci],
                    sequence: seq[ci],
                    log_time: t,
                    publish_time: t,
                },
                &buf,
            )
            .map_err(e)?;
            seq[ci] += 1;
        }
    }
    out.finish().map_err(e)?;
    Ok(())
}
