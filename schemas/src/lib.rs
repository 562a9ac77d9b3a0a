//! The archive format of a vibrated-layer run: the one place that knows the file layout.
//!
//! Every message written to a run's MCAP file is defined here, with its channel name,
//! its schema record (a textual byte layout a reader in any language can follow, see
//! [`schema_text`]) and its codec: bincode 2 with fixed-width little-endian integers,
//! so that a particle frame can be decoded with `numpy.frombuffer` at computable
//! offsets.
//!
//! [`ArchiveWriter`] writes a run's file: metadata and scene first, then messages in
//! bounded zstd chunks, then (on [`ArchiveWriter::finish`]) the summary. [`ArchiveReader`]
//! streams it back as typed [`Message`]s, refusing schemas it does not know and
//! reading a truncated file up to its last complete chunk.
//!
//! The format version is part of every schema name (`vlayer.ParticleFrame32/v1`);
//! [`check_schema_name`] refuses versions this build does not know.

pub mod any_message;
pub mod channels;
pub mod codec;
pub mod fingerprint;
pub mod geometry;
pub mod layout;
pub mod messages;
pub mod metadata;
pub mod read;
pub mod state;
pub mod sweep_dir;
pub mod write;

pub use any_message::{Message, ShapeError};
pub use channels::ChannelMessage;
pub use codec::{CodecError, MESSAGE_ENCODING, SCHEMA_ENCODING, decode, encode};
pub use fingerprint::{FingerprintError, SceneChange, SceneFingerprint};
pub use geometry::{CHANNEL_GEOMETRY, Geometry, GeometryError, GeometryValues, SCHEMA_GEOMETRY};
pub use layout::{SchemaKind, SchemaNameError, check_schema_name, known_versions, schema_text};
pub use messages::*;
pub use metadata::{
    ARCHIVE_README, FramePrecision, METADATA_ARCHIVE, MetadataError, PROFILE, RUN_KEYS,
    SCENE_MEDIA_TYPE,
};
pub use read::{ArchiveReader, ArchiveSummary, ChannelSummary, Messages, ReadError, ReadOptions};
pub use state::RunState;
pub use write::{ArchiveWriter, ChunkCompression, WriteError, WriterOptions};

/// Version of the file layout written by this build. Bumped on any layout change.
pub const FORMAT_VERSION: u32 = 1;

/// Versions this build can read.
pub const KNOWN_VERSIONS: &[u32] = &[1];
