//! The one list of the archive's message types. Everything that enumerates them — the
//! [`SchemaKind`] enum and its names, channels and layout texts, the [`Message`] enum
//! with its decoding, encoding, time and step (re-exported, with its helpers, by
//! `any_message.rs`), and the writer's per-channel streams (`write.rs`) — is generated
//! from the `channels!` invocation below.
//!
//! **Adding a channel**: define the message struct (plain fields, `time` and `step`
//! among them) with its schema-name and channel constants in `messages.rs`, write its
//! layout text in `layout.rs` (a test checks it against the encoder), implement
//! [`ChannelMessage`] for it (its array-length check, if it has arrays), add one row
//! here, and give it a layout in the Python package (`python/src/vlayer/layout.py`; its
//! tests check that layout against this text). Readers of older builds skip the new
//! channel with a warning.
//!
//! **A new version of a message type** that keeps its Rust type and its [`Message`]
//! variant (as `vlayer.Geometry/v2` does): a `later` kind on the type's row. The type
//! then says which kind each value is written as and decodes each kind itself
//! ([`ChannelMessage::schema_kind`], [`ChannelMessage::encode_message`],
//! [`ChannelMessage::decode_kind`]). Readers of older builds refuse the new version.

use crate::codec::{CodecError, decode, encode};
use crate::geometry::{CHANNEL_GEOMETRY, Geometry, SCHEMA_GEOMETRY, SCHEMA_GEOMETRY_V2};
use crate::layout::{
    TEXT_CHECKPOINT, TEXT_CONTACT_HISTORY, TEXT_DIAGNOSTICS, TEXT_EVENT, TEXT_GEOMETRY,
    TEXT_GEOMETRY_V2, TEXT_PARTICLES_F32, TEXT_PARTICLES_F64, TEXT_PLATE,
};
use crate::messages::*;

/// What every archive message type provides beyond its fields.
pub trait ChannelMessage {
    /// Checks the documented lengths of the message's arrays; a message without arrays
    /// has nothing to check.
    fn check_shape(&self) -> Result<(), crate::ShapeError> {
        Ok(())
    }

    /// The kind this value is written as: its row's kind, unless the type has several
    /// versions and this value needs a `later` one.
    fn schema_kind(&self, row: SchemaKind) -> SchemaKind {
        row
    }

    /// The value's bytes in the layout of [`Self::schema_kind`].
    fn encode_message(&self) -> Result<Vec<u8>, CodecError>
    where
        Self: serde::Serialize + Sized,
    {
        encode(self)
    }

    /// Decodes the bytes of a message of schema `kind` (one of the type's kinds).
    fn decode_kind(kind: SchemaKind, bytes: &[u8]) -> Result<Self, CodecError>
    where
        Self: serde::de::DeserializeOwned + Sized,
    {
        let _ = kind;
        decode(bytes)
    }
}

macro_rules! channels {
    ($(
        $(#[$doc:meta])*
        $kind:ident => $variant:ident($ty:ty), schema $schema:expr, channel $channel:expr, text $text:expr
        $(, later $(#[$ldoc:meta])* $lkind:ident schema $lschema:expr, text $ltext:expr)*;
    )*) => {
        /// One message type of the archive in one version, identified by its versioned
        /// schema name.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum SchemaKind {
            $($(#[$doc])* $kind, $($(#[$ldoc])* $lkind,)*)*
        }

        impl SchemaKind {
            /// How many message types there are.
            pub const COUNT: usize = [$(stringify!($kind), $(stringify!($lkind),)*)*].len();

            /// Every message type, in declaration order (the order of [`Self::index`]).
            pub const ALL: [SchemaKind; Self::COUNT] =
                [$(SchemaKind::$kind, $(SchemaKind::$lkind,)*)*];

            /// The position of the kind in [`Self::ALL`].
            pub fn index(self) -> usize {
                self as usize
            }

            /// The versioned schema name, e.g. `vlayer.PlateSample/v1`.
            pub fn name(self) -> &'static str {
                match self {
                    $(SchemaKind::$kind => $schema, $(SchemaKind::$lkind => $lschema,)*)*
                }
            }

            /// The channel (MCAP topic) this message type is written on.
            pub fn channel(self) -> &'static str {
                match self {
                    $(SchemaKind::$kind $(| SchemaKind::$lkind)* => $channel,)*
                }
            }

            /// The layout description stored in the schema record.
            pub fn text(self) -> &'static str {
                match self {
                    $(SchemaKind::$kind => $text, $(SchemaKind::$lkind => $ltext,)*)*
                }
            }
        }

        /// One message read from (or to be written to) an archive.
        #[derive(Debug, Clone, PartialEq)]
        pub enum Message {
            $($variant($ty),)*
        }

        impl Message {
            /// The schema of this message (for a type with several versions, the one
            /// the value is written as).
            pub fn kind(&self) -> SchemaKind {
                match self {
                    $(Message::$variant(m) => ChannelMessage::schema_kind(m, SchemaKind::$kind),)*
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
                    $(SchemaKind::$kind $(| SchemaKind::$lkind)* =>
                        Message::$variant(<$ty as ChannelMessage>::decode_kind(kind, bytes)?),)*
                })
            }

            /// Encodes the message as it is stored in the archive.
            pub fn encode(&self) -> Result<Vec<u8>, CodecError> {
                match self {
                    $(Message::$variant(m) => ChannelMessage::encode_message(m),)*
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
        schema SCHEMA_GEOMETRY, channel CHANNEL_GEOMETRY, text TEXT_GEOMETRY,
        later GeometryV2 schema SCHEMA_GEOMETRY_V2, text TEXT_GEOMETRY_V2;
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
