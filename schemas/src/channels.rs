//! The one list of the archive's message types. Everything that enumerates them — the
//! [`SchemaKind`] enum and its names, channels and layout texts, the [`Message`] enum
//! with its decoding, encoding, time and step (re-exported, with its helpers, by
//! `any_message.rs`), and the writer's per-channel streams (`write.rs`) — is generated
//! from the [`channels!`] invocation below.
//!
//! **Adding a channel**: define the message struct (plain fields, `time` and `step`
//! among them) with its schema-name and channel constants in `messages.rs`, write its
//! layout text in `layout.rs` (a test checks it against the encoder), implement
//! [`ChannelMessage`] for it (its array-length check, if it has arrays), add one row
//! here, and give it a layout in the Python package (`python/src/vlayer/layout.py`; its
//! tests check that layout against this text). Readers of older builds skip the new
//! channel with a warning.

use crate::codec::{CodecError, decode, encode};
use crate::geometry::{CHANNEL_GEOMETRY, Geometry, SCHEMA_GEOMETRY};
use crate::layout::{
    TEXT_CHECKPOINT, TEXT_CONTACT_HISTORY, TEXT_DIAGNOSTICS, TEXT_EVENT, TEXT_GEOMETRY,
    TEXT_PARTICLES_F32, TEXT_PARTICLES_F64, TEXT_PLATE,
};
use crate::messages::*;

/// What every archive message type provides beyond its fields.
pub trait ChannelMessage {
    /// Checks the documented lengths of the message's arrays; a message without arrays
    /// has nothing to check.
    fn check_shape(&self) -> Result<(), crate::ShapeError> {
        Ok(())
    }
}

macro_rules! channels {
    ($(
        $(#[$doc:meta])*
        $kind:ident => $variant:ident($ty:ty), schema $schema:expr, channel $channel:expr, text $text:expr;
    )*) => {
        /// One message type of the archive, identified by its versioned schema name.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum SchemaKind {
            $($(#[$doc])* $kind,)*
        }

        impl SchemaKind {
            /// How many message types there are.
            pub const COUNT: usize = [$(stringify!($kind)),*].len();

            /// Every message type, in declaration order (the order of [`Self::index`]).
            pub const ALL: [SchemaKind; Self::COUNT] = [$(SchemaKind::$kind),*];

            /// The position of the kind in [`Self::ALL`].
            pub fn index(self) -> usize {
                self as usize
            }

            /// The versioned schema name, e.g. `vlayer.PlateSample/v1`.
            pub fn name(self) -> &'static str {
                match self {
                    $(SchemaKind::$kind => $schema,)*
                }
            }

            /// The channel (MCAP topic) this message type is written on.
            pub fn channel(self) -> &'static str {
                match self {
                    $(SchemaKind::$kind => $channel,)*
                }
            }

            /// The layout description stored in the schema record.
            pub fn text(self) -> &'static str {
                match self {
                    $(SchemaKind::$kind => $text,)*
                }
            }
        }

        /// One message read from (or to be written to) an archive.
        #[derive(Debug, Clone, PartialEq)]
        pub enum Message {
            $($variant($ty),)*
        }

        impl Message {
            /// The schema of this message.
            pub fn kind(&self) -> SchemaKind {
                match self {
                    $(Message::$variant(_) => SchemaKind::$kind,)*
                }
            }

            /// Simulated time of the message, s.
            pub fn time(&self) -> f64 {
                match self {
                    $(Message::$variant(m) => m.time,)*
                }
            }

            /// Integration step of the message.
            pub fn step(&self) -> u64 {
                match self {
                    $(Message::$variant(m) => m.step,)*
                }
            }

            /// Decodes the data of a message whose schema is `kind`.
            pub fn decode(kind: SchemaKind, bytes: &[u8]) -> Result<Self, CodecError> {
                Ok(match kind {
                    $(SchemaKind::$kind => Message::$variant(decode(bytes)?),)*
                })
            }

            /// Encodes the message as it is stored in the archive.
            pub fn encode(&self) -> Result<Vec<u8>, CodecError> {
                match self {
                    $(Message::$variant(m) => encode(m),)*
                }
            }

            /// Checks the array lengths of the message (see [`ChannelMessage`]).
            pub fn check_shape(&self) -> Result<(), crate::ShapeError> {
                match self {
                    $(Message::$variant(m) => m.check_shape(),)*
                }
            }
        }
    };
}

channels! {
    ParticleFrame32 => Frame32(ParticleFrame32),
        schema SCHEMA_PARTICLES_F32, channel CHANNEL_PARTICLES, text TEXT_PARTICLES_F32;
    ParticleFrame64 => Frame64(ParticleFrame64),
        schema SCHEMA_PARTICLES_F64, channel CHANNEL_PARTICLES, text TEXT_PARTICLES_F64;
    PlateSample => Plate(PlateSample),
        schema SCHEMA_PLATE, channel CHANNEL_PLATE, text TEXT_PLATE;
    ProtocolEvent => Event(ProtocolEvent),
        schema SCHEMA_EVENT, channel CHANNEL_EVENTS, text TEXT_EVENT;
    Diagnostics => Diagnostics(Diagnostics),
        schema SCHEMA_DIAGNOSTICS, channel CHANNEL_DIAGNOSTICS, text TEXT_DIAGNOSTICS;
    Checkpoint => Checkpoint(Checkpoint),
        schema SCHEMA_CHECKPOINT, channel CHANNEL_CHECKPOINT, text TEXT_CHECKPOINT;
    Geometry => Geometry(Geometry),
        schema SCHEMA_GEOMETRY, channel CHANNEL_GEOMETRY, text TEXT_GEOMETRY;
    ContactHistory => ContactHistory(ContactHistory),
        schema SCHEMA_CONTACT_HISTORY, channel CHANNEL_CONTACT_HISTORY, text TEXT_CONTACT_HISTORY;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_list_is_consistent() {
        assert_eq!(SchemaKind::ALL.len(), SchemaKind::COUNT);
        for (i, kind) in SchemaKind::ALL.into_iter().enumerate() {
            assert_eq!(kind.index(), i);
            assert!(kind.name().starts_with("vlayer.") && kind.name().contains("/v"));
            assert!(kind.channel().starts_with('/'));
            assert!(!kind.text().is_empty());
        }
        let mut names: Vec<_> = SchemaKind::ALL.iter().map(|k| k.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), SchemaKind::COUNT, "schema names are unique");
    }
}
