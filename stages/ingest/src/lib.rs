//! Raw-log format of springwing.
//!
//! One MCAP file per trial. Channels are named by rig and sensor
//! (`/roboflapper/wing_encoder`); every message is a protobuf batch of
//! consecutive samples (`springwing.raw.v1.EncoderSamples` or
//! `springwing.raw.v1.ScalarSamples`) whose schema is embedded as a
//! FileDescriptorSet. Chunks are zstd-compressed with CRCs; the file ends with
//! a summary section. A metadata record named [`TRIAL_METADATA`] carries the
//! trial's protocol parameters (and, for twin logs, the twin seed).
//!
//! * [`write_log`] writes a [`RawTrial`] (raw counts / readings);
//! * [`read_raw`] reads it back exactly; [`read_log`] returns a [`Trial`] in
//!   physical units (rad, N m, N, m, V, s);
//! * [`import_logs`] converts a lab's own logs (Aurora `.ddf`, MATLAB `.mat`, text/CSV) into the same layout;
//! * [`write_table`] / [`read_table`] store a [`Trial`] as a polars
//!   DataFrame in Parquet, the form every analysis reads.
//!
//! Every error names the file, the trial (when known) and the field.

pub mod proto {
    //! prost structs generated from `proto/springwing_raw.proto`.
    include!(concat!(env!("OUT_DIR"), "/springwing.raw.v1.rs"));
}

pub mod ddf;
mod error;
mod import;
pub mod mat;
mod read;
pub mod schema;
mod table;
mod wire;
mod write;

pub use error::IngestError;
pub use import::{
    ColumnKind, ColumnMap, ColumnRef, ImportMapping, TimeColumn, csv_to_trial, ddf_to_trial,
    import_logs, load_mapping, mat_to_trial, parse_mapping,
};
pub use read::{
    Channel, Exclusion, Trial, ingest_dir, list_logs, read_log, read_log_bytes, read_log_expect,
    read_logs, read_raw, read_raw_bytes,
};
pub use table::{read_table, read_table_expect, table_path, write_table};
pub use write::{WriteConfig, write_log, write_log_to_vec};

use std::collections::BTreeMap;

/// The FileDescriptorSet (protobuf-encoded, imports included) embedded in
/// every file as the schema data of both message types.
pub const DESCRIPTOR_SET: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/springwing_raw.fds"));
/// Schema name of encoder batches.
pub const SCHEMA_ENCODER: &str = "springwing.raw.v1.EncoderSamples";
/// Schema name of scalar batches.
pub const SCHEMA_SCALAR: &str = "springwing.raw.v1.ScalarSamples";
/// Name of the MCAP metadata record holding the trial's parameters.
pub const TRIAL_METADATA: &str = "springwing.trial";
/// MCAP profile written in the header.
pub const PROFILE: &str = "springwing";

/// Metadata keys every trial must carry.
pub mod keys {
    /// Experiment id, e.g. `ch1_sweep` (the protocol file's stem).
    pub const EXPERIMENT: &str = "experiment";
    /// Trial id, unique within the experiment, e.g. `K2_I3_a040_f1.70`.
    pub const TRIAL_ID: &str = "trial_id";
    /// Rig name, the first path element of every channel (`roboflapper`).
    pub const RIG: &str = "rig";
    /// `twin` (virtual lab) or `import` (converted from a lab's own logs).
    pub const SOURCE: &str = "source";
    /// Comma-separated list of the channels the protocol says are logged.
    pub const CHANNELS: &str = "channels";
    /// Twin master seed (decimal u64); required when `source = twin`.
    pub const TWIN_SEED: &str = "twin_seed";
    /// Keys required in every file.
    pub const REQUIRED: [&str; 5] = [EXPERIMENT, TRIAL_ID, RIG, SOURCE, CHANNELS];
}

/// Raw samples of one channel as logged.
#[derive(Debug, Clone, PartialEq)]
pub enum RawData {
    /// Quadrature encoder: accumulated counts and the resolution.
    Encoder {
        counts_per_rev: u32,
        counts: Vec<i32>,
    },
    /// Scalar reading already in `unit`.
    Scalar { unit: String, values: Vec<f32> },
}

impl RawData {
    pub fn len(&self) -> usize {
        match self {
            RawData::Encoder { counts, .. } => counts.len(),
            RawData::Scalar { values, .. } => values.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Physical unit of the converted values.
    pub fn unit(&self) -> &str {
        match self {
            RawData::Encoder { .. } => "rad",
            RawData::Scalar { unit, .. } => unit,
        }
    }
}

/// One channel of a trial, raw.
#[derive(Debug, Clone, PartialEq)]
pub struct RawChannel {
    /// `/rig/sensor`.
    pub topic: String,
    /// Per-channel MCAP metadata (sensor description, nominal rate...).
    pub metadata: BTreeMap<String, String>,
    /// Acquisition time of each sample, ns since trial start.
    pub time_ns: Vec<u64>,
    pub data: RawData,
}

/// A trial as written to / read from one file, raw.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RawTrial {
    /// Contents of the [`TRIAL_METADATA`] record (protocol parameters).
    pub metadata: BTreeMap<String, String>,
    pub channels: Vec<RawChannel>,
}

impl RawTrial {
    /// Sets the `channels` metadata key from the channels present.
    pub fn declare_channels(&mut self) {
        let list: Vec<&str> = self.channels.iter().map(|c| c.topic.as_str()).collect();
        self.metadata
            .insert(keys::CHANNELS.to_string(), list.join(","));
    }
}

/// Converts encoder counts to radians.
#[inline]
pub fn counts_to_rad(counts: i32, counts_per_rev: u32) -> f64 {
    counts as f64 * (std::f64::consts::TAU / counts_per_rev as f64)
}
