//! The archive format of a vibrated-layer run: the one place that knows the file layout.
//!
//! Every message written to a run's MCAP file is defined here, with its channel name,
//! its schema record (a textual byte layout a reader in any language can follow) and
//! its codec: bincode 2 with fixed-width little-endian integers, so that a particle
//! frame can be decoded with `numpy.frombuffer` at computable offsets.
//!
//! The format version is part of every schema name (`vlayer.ParticleFrame32/v1`);
//! [`check_schema_name`] refuses versions this build does not know.

pub mod codec;
pub mod messages;

pub use codec::{CodecError, MESSAGE_ENCODING, SCHEMA_ENCODING, decode, encode};
pub use messages::*;

/// Version of the file layout written by this build. Bumped on any layout change.
pub const FORMAT_VERSION: u32 = 1;

/// Versions this build can read.
pub const KNOWN_VERSIONS: &[u32] = &[1];
