use std::fmt;
use std::path::PathBuf;

/// Trial id as known when an error happened (the file stem before the
/// metadata record has been read).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TrialName(pub Option<String>);

impl fmt::Display for TrialName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.0 {
            Some(t) => write!(f, "trial {t}"),
            None => write!(f, "trial ?"),
        }
    }
}

/// Everything that can go wrong reading, writing or importing a raw log.
/// Each variant names the file, the trial (when known) and the field.
#[derive(Debug, thiserror::Error)]
pub enum IngestError {
    #[error("{}: {trial}: I/O error: {source}", file.display())]
    Io {
        file: PathBuf,
        trial: TrialName,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: {trial}: file truncated ({detail})", file.display())]
    Truncated {
        file: PathBuf,
        trial: TrialName,
        detail: String,
    },
    #[error("{}: {trial}: corrupted chunk ({detail})", file.display())]
    CorruptChunk {
        file: PathBuf,
        trial: TrialName,
        detail: String,
    },
    #[error("{}: {trial}: corrupted file ({detail})", file.display())]
    Corrupt {
        file: PathBuf,
        trial: TrialName,
        detail: String,
    },
    #[error("{}: {trial}: missing channel `{channel}`", file.display())]
    MissingChannel {
        file: PathBuf,
        trial: TrialName,
        channel: String,
    },
    #[error("{}: {trial}: missing metadata key `{key}`", file.display())]
    MissingMetadata {
        file: PathBuf,
        trial: TrialName,
        key: String,
    },
    #[error("{}: {trial}: metadata key `{key}` = `{value}`: {reason}", file.display())]
    InvalidMetadata {
        file: PathBuf,
        trial: TrialName,
        key: String,
        value: String,
        reason: String,
    },
    #[error("{}: {trial}: channel `{channel}` has unknown schema `{schema}` (encoding `{encoding}`)", file.display())]
    UnknownSchema {
        file: PathBuf,
        trial: TrialName,
        channel: String,
        schema: String,
        encoding: String,
    },
    #[error("{}: {trial}: channel `{channel}`: cannot decode message: {detail}", file.display())]
    Decode {
        file: PathBuf,
        trial: TrialName,
        channel: String,
        detail: String,
    },
    #[error("{}: {trial}: cannot write: {detail}", file.display())]
    Write {
        file: PathBuf,
        trial: TrialName,
        detail: String,
    },
    #[error("{}: mapping key `{key}`: {detail}", file.display())]
    Mapping {
        file: PathBuf,
        key: String,
        detail: String,
    },
    #[error("{}: line {line}: column `{column}`: {detail}", file.display())]
    Csv {
        file: PathBuf,
        line: usize,
        column: String,
        detail: String,
    },
    /// An Aurora DMC `.ddf` recording that cannot be read as what it says.
    #[error("{}: line {line}: {field}: {detail}", file.display())]
    Ddf {
        file: PathBuf,
        line: usize,
        field: String,
        detail: String,
    },
    /// A MATLAB `.mat` log that cannot be read as what it says, or whose
    /// mapped variable cannot be a channel.
    #[error("{}: {field}: {detail}", file.display())]
    Mat {
        file: PathBuf,
        field: String,
        detail: String,
    },
}

impl IngestError {
    /// The file the error is about.
    pub fn file(&self) -> &std::path::Path {
        match self {
            IngestError::Io { file, .. }
            | IngestError::Truncated { file, .. }
            | IngestError::CorruptChunk { file, .. }
            | IngestError::Corrupt { file, .. }
            | IngestError::MissingChannel { file, .. }
            | IngestError::MissingMetadata { file, .. }
            | IngestError::InvalidMetadata { file, .. }
            | IngestError::UnknownSchema { file, .. }
            | IngestError::Decode { file, .. }
            | IngestError::Write { file, .. }
            | IngestError::Mapping { file, .. }
            | IngestError::Csv { file, .. }
            | IngestError::Ddf { file, .. }
            | IngestError::Mat { file, .. } => file,
        }
    }

    /// The trial id, when known.
    pub fn trial(&self) -> Option<&str> {
        match self {
            IngestError::Io { trial, .. }
            | IngestError::Truncated { trial, .. }
            | IngestError::CorruptChunk { trial, .. }
            | IngestError::Corrupt { trial, .. }
            | IngestError::MissingChannel { trial, .. }
            | IngestError::MissingMetadata { trial, .. }
            | IngestError::InvalidMetadata { trial, .. }
            | IngestError::UnknownSchema { trial, .. }
            | IngestError::Decode { trial, .. }
            | IngestError::Write { trial, .. } => trial.0.as_deref(),
            IngestError::Mapping { .. }
            | IngestError::Csv { .. }
            | IngestError::Ddf { .. }
            | IngestError::Mat { .. } => None,
        }
    }

    /// Short machine-readable kind, for the exclusions table.
    pub fn kind(&self) -> &'static str {
        match self {
            IngestError::Io { .. } => "io",
            IngestError::Truncated { .. } => "truncated",
            IngestError::CorruptChunk { .. } => "corrupt_chunk",
            IngestError::Corrupt { .. } => "corrupt",
            IngestError::MissingChannel { .. } => "missing_channel",
            IngestError::MissingMetadata { .. } => "missing_metadata",
            IngestError::InvalidMetadata { .. } => "invalid_metadata",
            IngestError::UnknownSchema { .. } => "unknown_schema",
            IngestError::Decode { .. } => "decode",
            IngestError::Write { .. } => "write",
            IngestError::Mapping { .. } => "mapping",
            IngestError::Csv { .. } => "csv",
            IngestError::Ddf { .. } => "ddf",
            IngestError::Mat { .. } => "mat",
        }
    }

    /// The field (channel, metadata key, column) the error is about, if any.
    pub fn field(&self) -> Option<&str> {
        match self {
            IngestError::MissingChannel { channel, .. }
            | IngestError::UnknownSchema { channel, .. }
            | IngestError::Decode { channel, .. } => Some(channel),
            IngestError::MissingMetadata { key, .. }
            | IngestError::InvalidMetadata { key, .. }
            | IngestError::Mapping { key, .. } => Some(key),
            IngestError::Csv { column, .. } => Some(column),
            IngestError::Ddf { field, .. } | IngestError::Mat { field, .. } => Some(field),
            _ => None,
        }
    }
}
