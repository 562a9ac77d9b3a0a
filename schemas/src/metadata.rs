//! The file-level records of an archive: the `run` metadata record (a [`RunMetadata`] as
//! string key–value pairs), the `archive` record that explains the file to a reader who
//! has nothing else, and the precision of particle frames.

use std::collections::BTreeMap;

use crate::layout::known_versions;
use crate::messages::RunMetadata;
use crate::{FORMAT_VERSION, KNOWN_VERSIONS};

/// MCAP header profile of every archive; readers refuse MCAP files with another profile.
pub const PROFILE: &str = "vlayer";

/// Metadata record that describes the archive itself (see [`ARCHIVE_README`]).
pub const METADATA_ARCHIVE: &str = "archive";

/// Media type of the scene attachment.
pub const SCENE_MEDIA_TYPE: &str = "application/toml";

/// Keys of the `run` metadata record, in the order of [`RunMetadata`]'s fields.
pub const RUN_KEYS: [&str; 8] = [
    "format_version",
    "tool",
    "tool_version",
    "seed",
    "start_time",
    "units",
    "scene_json",
    "frame_precision",
];

/// The `readme` key of the `archive` metadata record: what a file holds and where.
pub const ARCHIVE_README: &str = "\
This file is the archive of one simulated run of a vertically vibrated granular layer
(vlayer). It is an MCAP file (a documented container format of length-prefixed
records; see its specification) with header profile `vlayer`.

METADATA RECORDS (string key -> string value)
  run       the description of the run:
              format_version   archive format version (decimal); schema names end in /v<it>
              tool             name of the program that wrote the file
              tool_version     its version
              seed             random seed of the run (decimal u64)
              start_time       wall-clock start of the run, RFC 3339
              units            unit system of every message
              scene_json       the resolved scene, every derived constant included, as JSON
                               (what a resume needs; readers take the geometry from
                               /geometry, or from here in files that lack it)
              frame_precision  `f32` or `f64`: which particle-frame schema /particles uses
  archive   this text (key `readme`) and the format version (key `format_version`)

ATTACHMENT
  scene.toml   the scene file the run was started from, verbatim (media type
               application/toml)

CHANNELS (each with a schema record whose data is a plain-text description of the
exact byte layout of its messages, with units; schema encoding `text/vlayer-layout`,
message encoding `bincode2-fixint-le`)
  /particles    vlayer.ParticleFrame32/v1 or vlayer.ParticleFrame64/v1: per-frame
                positions, velocities and spins, with stable particle ids
  /plate        vlayer.PlateSample/v1: plate position, velocity, acceleration, Gamma
  /events       vlayer.ProtocolEvent/v1: protocol events (Gamma steps, steady state, ...)
  /diagnostics  vlayer.Diagnostics/v1: energies, temperatures, contacts, overlap per period
  /checkpoint   vlayer.Checkpoint/v1: full f64 state for resuming the run
  /geometry     vlayer.Geometry/v1: the run's geometry and constants (sigma, m, gap,
                side boundary, N, rho, g, drive, Gamma levels, the frames' drive
                phase); one message, the first of the file. A polydisperse run writes
                vlayer.Geometry/v2 instead: the same fields, then every particle's
                diameter by id
  /contact_history  vlayer.ContactHistory/v1: per-contact history at each checkpoint
                (only when the contact law keeps one: the tangential spring)

WHAT A READER NEEDS
  To analyse the run: /geometry and /particles. Files written before /geometry
  existed hold the geometry in the `run` metadata's scene_json instead (keys
  diameter, mass, gap, count, packing_fraction, frequency, boundary =
  {\"Periodic\": {\"lx\", \"ly\"}} or {\"Circular\": {\"diameter\"}}, protocol =
  {\"Fixed\" | \"Step\" | \"Ramp\": {...}}, SI units). /events marks the measurement windows: a
  window opens with a measurement_started event and closes with measurement_ended (or
  the run's end); each event carries the protocol stage (Gamma level) it belongs to,
  and gamma_changed / run_started / resumed events start a stage. /plate and
  /diagnostics are for reference; /checkpoint is needed only to resume the run. The
  run's final state is its last event: run_finished, run_interrupted, run_failed, or
  none at all when the writer was killed.
  A reader skips, and says it skipped, channels whose schema names a message type it
  does not know (a newer writer may add channels); it refuses a known message type in
  a schema version it does not know.

Every message's log_time is its simulated time in nanoseconds. Messages are stored in
chunks (zstd-compressed unless the writer was told otherwise) that are closed
regularly, so a file whose writer was killed still holds every message of its complete
chunks; such a file lacks the summary section and footer at its end, and must be read
from the start (streaming).
";

/// Precision of the particle frames of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FramePrecision {
    F32,
    F64,
}

impl FramePrecision {
    /// The value of the `frame_precision` metadata key.
    pub fn as_str(self) -> &'static str {
        match self {
            FramePrecision::F32 => "f32",
            FramePrecision::F64 => "f64",
        }
    }

    /// Parses a `frame_precision` value.
    pub fn parse(value: &str) -> Result<Self, MetadataError> {
        match value {
            "f32" => Ok(FramePrecision::F32),
            "f64" => Ok(FramePrecision::F64),
            other => Err(MetadataError::BadPrecision {
                found: other.to_owned(),
            }),
        }
    }
}

impl std::fmt::Display for FramePrecision {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Why a `run` metadata record could not be turned into a [`RunMetadata`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MetadataError {
    #[error("the `run` metadata record has no `{key}` key")]
    MissingKey { key: &'static str },
    #[error("the `{key}` value `{value}` of the `run` metadata record is not a decimal integer")]
    BadNumber { key: &'static str, value: String },
    #[error(
        "the run was written in archive format version {found}, but this build of vlayer \
         reads only {known}"
    )]
    UnsupportedVersion { found: u32, known: String },
    #[error("frame precision `{found}` is neither `f32` nor `f64`")]
    BadPrecision { found: String },
}

impl RunMetadata {
    /// The string key–value pairs of the `run` metadata record (keys: [`RUN_KEYS`]).
    pub fn to_record(&self) -> BTreeMap<String, String> {
        let values = [
            self.format_version.to_string(),
            self.tool.clone(),
            self.tool_version.clone(),
            self.seed.to_string(),
            self.start_time.clone(),
            self.units.clone(),
            self.scene_json.clone(),
            self.frame_precision.clone(),
        ];
        RUN_KEYS
            .iter()
            .map(|key| key.to_string())
            .zip(values)
            .collect()
    }

    /// Reads a `run` metadata record, refusing format versions this build does not know.
    /// Keys other than [`RUN_KEYS`] are ignored.
    pub fn from_record(record: &BTreeMap<String, String>) -> Result<Self, MetadataError> {
        let get = |key: &'static str| {
            record
                .get(key)
                .cloned()
                .ok_or(MetadataError::MissingKey { key })
        };
        let number = |key: &'static str| -> Result<u64, MetadataError> {
            let value = get(key)?;
            value
                .parse()
                .map_err(|_| MetadataError::BadNumber { key, value })
        };
        let format_version = number("format_version")?;
        let format_version =
            u32::try_from(format_version).map_err(|_| MetadataError::BadNumber {
                key: "format_version",
                value: format_version.to_string(),
            })?;
        if !KNOWN_VERSIONS.contains(&format_version) {
            return Err(MetadataError::UnsupportedVersion {
                found: format_version,
                known: known_versions(),
            });
        }
        let metadata = RunMetadata {
            format_version,
            tool: get("tool")?,
            tool_version: get("tool_version")?,
            seed: number("seed")?,
            start_time: get("start_time")?,
            units: get("units")?,
            scene_json: get("scene_json")?,
            frame_precision: get("frame_precision")?,
        };
        metadata.precision()?;
        Ok(metadata)
    }

    /// The precision of this run's particle frames.
    pub fn precision(&self) -> Result<FramePrecision, MetadataError> {
        FramePrecision::parse(&self.frame_precision)
    }
}

/// The key–value pairs of the `archive` metadata record.
pub fn archive_record() -> BTreeMap<String, String> {
    BTreeMap::from([
        ("readme".to_owned(), ARCHIVE_README.to_owned()),
        ("format_version".to_owned(), FORMAT_VERSION.to_string()),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::SchemaKind;

    fn sample() -> RunMetadata {
        RunMetadata {
            format_version: FORMAT_VERSION,
            tool: "simulate".into(),
            tool_version: "0.1.0".into(),
            seed: u64::MAX,
            start_time: "2024-05-01T12:00:00Z".into(),
            units: "SI".into(),
            scene_json: "{\"n\": 3}".into(),
            frame_precision: "f32".into(),
        }
    }

    #[test]
    fn record_round_trips() {
        let metadata = sample();
        let record = metadata.to_record();
        assert_eq!(record.len(), RUN_KEYS.len());
        assert_eq!(record["seed"], u64::MAX.to_string());
        assert_eq!(RunMetadata::from_record(&record), Ok(metadata));
    }

    #[test]
    fn missing_key_and_bad_values_are_named() {
        let mut record = sample().to_record();
        record.remove("units");
        assert_eq!(
            RunMetadata::from_record(&record),
            Err(MetadataError::MissingKey { key: "units" })
        );
        let mut record = sample().to_record();
        record.insert("seed".into(), "-1".into());
        assert!(matches!(
            RunMetadata::from_record(&record),
            Err(MetadataError::BadNumber { key: "seed", .. })
        ));
        let mut record = sample().to_record();
        record.insert("frame_precision".into(), "f16".into());
        assert!(matches!(
            RunMetadata::from_record(&record),
            Err(MetadataError::BadPrecision { .. })
        ));
    }

    #[test]
    fn unknown_format_version_is_refused() {
        let mut record = sample().to_record();
        record.insert("format_version".into(), "99".into());
        let err = RunMetadata::from_record(&record).unwrap_err();
        assert!(matches!(
            err,
            MetadataError::UnsupportedVersion { found: 99, .. }
        ));
        assert!(err.to_string().contains("v1"), "{err}");
    }

    #[test]
    fn readme_names_every_schema_and_run_key() {
        for kind in SchemaKind::ALL {
            assert!(ARCHIVE_README.contains(kind.name()), "{kind}");
            assert!(ARCHIVE_README.contains(kind.channel()), "{kind}");
        }
        for key in RUN_KEYS {
            assert!(ARCHIVE_README.contains(key), "{key}");
        }
        assert!(ARCHIVE_README.contains(crate::SCHEMA_ENCODING));
        assert!(ARCHIVE_README.contains(crate::MESSAGE_ENCODING));
    }
}
