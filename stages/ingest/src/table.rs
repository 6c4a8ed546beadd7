//! Trials as polars DataFrames in physical units: what ingest makes of each
//! raw log, and what every analysis reads.
//!
//! One Parquet file per trial. Channels that share their acquisition times
//! (one DAQ clock, as on every rig here) share one `time_s` column; a channel
//! on its own clock gets `time_s.<sensor>`, padded with nulls to the longest
//! channel. Each channel's column is named by its sensor (`wing_encoder`).
//! The file's key–value metadata carries the trial's metadata record and,
//! per channel, its topic, unit and resolution, so one file is one whole
//! trial.

use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};

use polars::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::TrialName;
use crate::{Channel, IngestError, Trial, keys};

/// Key of the trial's metadata record (JSON object of strings).
const TRIAL_KEY: &str = "springwing.trial";
/// Key of the channel descriptions (JSON list of [`ChannelInfo`]).
const CHANNELS_KEY: &str = "springwing.channels";
/// The shared time column.
pub const TIME: &str = "time_s";

/// What a reader needs to know about one column besides its numbers.
#[derive(Debug, Serialize, Deserialize)]
struct ChannelInfo {
    topic: String,
    column: String,
    time_column: String,
    unit: String,
    counts_per_rev: Option<u32>,
    metadata: BTreeMap<String, String>,
}

/// The trial as a DataFrame (seconds and the channels' physical units), and
/// the channel descriptions that go with it.
fn frame(trial: &Trial) -> Result<(DataFrame, Vec<ChannelInfo>), IngestError> {
    let fail = |detail: String| IngestError::Write {
        file: trial.file.clone(),
        trial: trial.name(),
        detail,
    };
    let shared = trial
        .channels
        .windows(2)
        .all(|w| w[0].time_ns == w[1].time_ns);
    let rows = trial.channels.iter().map(Channel::len).max().unwrap_or(0);
    let mut columns: Vec<Column> = Vec::new();
    let mut infos: Vec<ChannelInfo> = Vec::new();
    if shared && let Some(first) = trial.channels.first() {
        columns.push(Column::new(TIME.into(), first.time_s()));
    }
    for ch in &trial.channels {
        let sensor = ch.topic.rsplit('/').next().unwrap_or(&ch.topic).to_string();
        if sensor == TIME || infos.iter().any(|i| i.column == sensor) {
            return Err(fail(format!(
                "channel `{}` gives the column name `{sensor}` twice",
                ch.topic
            )));
        }
        let time_column = if shared {
            TIME.to_string()
        } else {
            let name = format!("{TIME}.{sensor}");
            columns.push(padded(&name, ch.time_s(), rows));
            name
        };
        columns.push(padded(&sensor, ch.values.clone(), rows));
        infos.push(ChannelInfo {
            topic: ch.topic.clone(),
            column: sensor,
            time_column,
            unit: ch.unit.clone(),
            counts_per_rev: ch.counts_per_rev,
            metadata: ch.metadata.clone(),
        });
    }
    let df = DataFrame::new_infer_height(columns).map_err(|e| fail(e.to_string()))?;
    Ok((df, infos))
}

/// A float column of `rows` rows, null where the channel has no sample.
fn padded(name: &str, values: Vec<f64>, rows: usize) -> Column {
    if values.len() == rows {
        return Column::new(name.into(), values);
    }
    let ca: Float64Chunked = values
        .into_iter()
        .map(Some)
        .chain(std::iter::repeat(None))
        .take(rows)
        .collect();
    ca.with_name(name.into()).into_column()
}

/// Writes one trial's table to `path` (the caller publishes it atomically,
/// as a stage's output is).
pub fn write_table(path: &Path, trial: &Trial) -> Result<(), IngestError> {
    let fail = |detail: String| IngestError::Write {
        file: path.to_path_buf(),
        trial: trial.name(),
        detail,
    };
    let (mut df, infos) = frame(trial)?;
    let json = |r: serde_json::Result<String>| r.map_err(|e| fail(e.to_string()));
    let metadata = vec![
        (
            TRIAL_KEY.to_string(),
            json(serde_json::to_string(&trial.metadata))?,
        ),
        (
            CHANNELS_KEY.to_string(),
            json(serde_json::to_string(&infos))?,
        ),
    ];
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| fail(e.to_string()))?;
    }
    let file = File::create(path).map_err(|e| fail(e.to_string()))?;
    ParquetWriter::new(file)
        .with_compression(ParquetCompression::Zstd(None))
        .with_key_value_metadata(Some(KeyValueMetadata::from_static(metadata)))
        .set_parallel(false)
        .finish(&mut df)
        .map_err(|e| fail(e.to_string()))?;
    Ok(())
}

/// Reads one trial's table back into a [`Trial`] (times rounded to the ns
/// they were logged at; values exactly as ingest computed them). Errors name
/// the file, the trial and the field or column.
pub fn read_table(path: &Path) -> Result<Trial, IngestError> {
    let stem = TrialName(path.file_stem().map(|s| s.to_string_lossy().into_owned()));
    let corrupt = |trial: &TrialName, detail: String| IngestError::Corrupt {
        file: path.to_path_buf(),
        trial: trial.clone(),
        detail,
    };
    let file = File::open(path).map_err(|source| IngestError::Io {
        file: path.to_path_buf(),
        trial: stem.clone(),
        source,
    })?;
    // Sequential: analyses read many tables from rayon workers, and polars'
    // own pool, entered from there, lets each waiting worker steal the next
    // read until the stack overflows.
    let mut reader = ParquetReader::new(file).read_parallel(ParallelStrategy::None);
    let kv: BTreeMap<String, String> = reader
        .get_metadata()
        .map_err(|e| corrupt(&stem, format!("not a trial table: {e}")))?
        .key_value_metadata()
        .iter()
        .flatten()
        .filter_map(|kv| kv.value.clone().map(|v| (kv.key.clone(), v)))
        .collect();
    let field = |key: &str| {
        kv.get(key).ok_or_else(|| IngestError::MissingMetadata {
            file: path.to_path_buf(),
            trial: stem.clone(),
            key: key.to_string(),
        })
    };
    let metadata: BTreeMap<String, String> = serde_json::from_str(field(TRIAL_KEY)?)
        .map_err(|e| corrupt(&stem, format!("field {TRIAL_KEY}: {e}")))?;
    let infos: Vec<ChannelInfo> = serde_json::from_str(field(CHANNELS_KEY)?)
        .map_err(|e| corrupt(&stem, format!("field {CHANNELS_KEY}: {e}")))?;
    let key = |k: &str| metadata.get(k).cloned().unwrap_or_default();
    let trial_id = key(keys::TRIAL_ID);
    let name = TrialName(Some(trial_id.clone()));
    let df = reader.finish().map_err(|e| corrupt(&name, e.to_string()))?;
    let column = |info: &ChannelInfo, name_of: &str| -> Result<Vec<f64>, IngestError> {
        let ca = df
            .column(name_of)
            .and_then(|c| c.f64().cloned())
            .map_err(|e| IngestError::Decode {
                file: path.to_path_buf(),
                trial: name.clone(),
                channel: info.topic.clone(),
                detail: format!("column `{name_of}`: {e}"),
            })?;
        // a channel ends at its first null (the padding)
        Ok(ca.iter().map_while(|v| v).collect())
    };
    let mut channels = Vec::with_capacity(infos.len());
    for info in infos {
        let values = column(&info, &info.column)?;
        let time_ns: Vec<u64> = column(&info, &info.time_column)?
            .into_iter()
            .take(values.len())
            .map(|t| (t * 1e9).round() as u64)
            .collect();
        if time_ns.len() != values.len() {
            return Err(corrupt(
                &name,
                format!(
                    "column `{}` has {} samples but `{}` has {}",
                    info.column,
                    values.len(),
                    info.time_column,
                    time_ns.len()
                ),
            ));
        }
        channels.push(Channel {
            topic: info.topic,
            unit: info.unit,
            time_ns,
            values,
            counts_per_rev: info.counts_per_rev,
            metadata: info.metadata,
        });
    }
    Ok(Trial {
        file: path.to_path_buf(),
        experiment: key(keys::EXPERIMENT),
        rig: key(keys::RIG),
        source: key(keys::SOURCE),
        trial_id,
        metadata,
        channels,
    })
}

/// Like [`read_table`], additionally requiring the given channels.
pub fn read_table_expect(path: &Path, required: &[&str]) -> Result<Trial, IngestError> {
    let trial = read_table(path)?;
    for topic in required {
        trial.channel(topic)?;
    }
    Ok(trial)
}

/// Where a trial's table goes, relative to the tables directory, for a log
/// at `log` relative to the logs directory.
pub fn table_path(log: &Path) -> PathBuf {
    log.with_extension("parquet")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel(topic: &str, unit: &str, time_ns: Vec<u64>, values: Vec<f64>) -> Channel {
        Channel {
            topic: topic.into(),
            unit: unit.into(),
            time_ns,
            values,
            counts_per_rev: Some(4096),
            metadata: BTreeMap::from([("sensor".into(), "encoder".into())]),
        }
    }

    fn trial(channels: Vec<Channel>) -> Trial {
        let metadata = BTreeMap::from([
            ("experiment".to_string(), "ch1_sweep".to_string()),
            ("trial_id".into(), "K2_I3_a040_f1.70".into()),
            ("rig".into(), "roboflapper".into()),
            ("source".into(), "twin".into()),
            ("motor_amplitude_deg".into(), "40".into()),
        ]);
        Trial {
            file: "x.parquet".into(),
            trial_id: "K2_I3_a040_f1.70".into(),
            experiment: "ch1_sweep".into(),
            rig: "roboflapper".into(),
            source: "twin".into(),
            metadata,
            channels,
        }
    }

    #[test]
    fn a_trial_survives_the_table_exactly() {
        // ns times with DAQ jitter over 30 s, angles of 4096-count encoders
        let times: Vec<u64> = (0..30_000u64)
            .map(|i| i * 1_000_000 + (i * 7919) % 15_000)
            .collect();
        let wing: Vec<f64> = (0..30_000)
            .map(|i| ((i * 37) % 4096) as f64 * std::f64::consts::TAU / 4096.0)
            .collect();
        let motor: Vec<f64> = wing.iter().map(|w| -w / 3.0).collect();
        let t = trial(vec![
            channel("/roboflapper/motor_encoder", "rad", times.clone(), motor),
            channel("/roboflapper/wing_encoder", "rad", times, wing),
        ]);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ch1_sweep/K2_I3_a040_f1.70.parquet");
        write_table(&path, &t).unwrap();
        let back = read_table(&path).unwrap();
        assert_eq!(back.channels, t.channels);
        assert_eq!(back.metadata, t.metadata);
        assert_eq!(back.trial_id, t.trial_id);
        assert_eq!(back.param_f64("motor_amplitude_deg").unwrap(), 40.0);
        // the table itself is what a scientist opens: time and one column per sensor
        let df = ParquetReader::new(File::open(&path).unwrap())
            .finish()
            .unwrap();
        let names: Vec<String> = df
            .get_column_names()
            .iter()
            .map(|n| n.to_string())
            .collect();
        assert_eq!(names, ["time_s", "motor_encoder", "wing_encoder"]);
    }

    #[test]
    fn many_tables_read_from_rayon_workers() {
        use rayon::prelude::*;
        let times: Vec<u64> = (0..30_000u64).map(|i| i * 1_000_000).collect();
        let values: Vec<f64> = (0..30_000).map(|i| (i % 4096) as f64 * 1e-3).collect();
        let t = trial(vec![
            channel(
                "/roboflapper/motor_encoder",
                "rad",
                times.clone(),
                values.clone(),
            ),
            channel("/roboflapper/wing_encoder", "rad", times, values),
        ]);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.parquet");
        write_table(&path, &t).unwrap();
        let n: usize = (0..3000)
            .into_par_iter()
            .map(|_| read_table(&path).unwrap().n_samples())
            .sum();
        assert_eq!(n, 3000 * 60_000);
    }

    #[test]
    fn channels_on_their_own_clocks_keep_their_own_times() {
        let t = trial(vec![
            channel(
                "/bee/drive_voltage",
                "V",
                vec![0, 10, 20, 30],
                vec![1.0, 2.0, 3.0, 4.0],
            ),
            channel("/bee/displacement_sensor", "m", vec![5, 25], vec![0.1, 0.2]),
        ]);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.parquet");
        write_table(&path, &t).unwrap();
        assert_eq!(read_table(&path).unwrap().channels, t.channels);
        let err = read_table_expect(&path, &["/bee/force"])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("/bee/force") && err.contains("K2_I3_a040_f1.70"),
            "{err}"
        );
    }

    #[test]
    fn a_table_without_trial_metadata_is_named_in_the_error() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("plain.parquet");
        let mut df = df!("x" => [1.0]).unwrap();
        ParquetWriter::new(File::create(&path).unwrap())
            .finish(&mut df)
            .unwrap();
        let err = read_table(&path).unwrap_err().to_string();
        assert!(
            err.contains("plain.parquet") && err.contains(TRIAL_KEY),
            "{err}"
        );
        std::fs::write(&path, b"PAR1 truncated").unwrap();
        let err = read_table(&path).unwrap_err().to_string();
        assert!(err.contains("plain.parquet"), "{err}");
    }
}
