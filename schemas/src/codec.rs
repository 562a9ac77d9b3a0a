//! Encoding and decoding of messages: bincode 2, fixed-width little-endian integers.

use serde::{Serialize, de::DeserializeOwned};

/// MCAP message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "bincode2-fixint-le";
/// MCAP schema encoding: the schema data is a plain-text layout description.
pub const SCHEMA_ENCODING: &str = "text/vlayer-layout";

/// Largest message accepted on decode (a guard against corrupt length prefixes).
pub const MAX_MESSAGE_BYTES: usize = 1 << 31;

#[derive(Debug, thiserror::Error)]
pub enum CodecError {
    #[error("cannot encode message: {0}")]
    Encode(#[from] bincode::error::EncodeError),
    #[error("cannot decode message: {0}")]
    Decode(#[from] bincode::error::DecodeError),
    #[error("not a valid {schema} message: {reason}")]
    Invalid {
        schema: &'static str,
        reason: &'static str,
    },
    #[error("message has {extra} trailing bytes after a {consumed}-byte {what}")]
    Trailing {
        what: &'static str,
        consumed: usize,
        extra: usize,
    },
}

fn config() -> impl bincode::config::Config {
    bincode::config::standard()
        .with_fixed_int_encoding()
        .with_little_endian()
        .with_limit::<MAX_MESSAGE_BYTES>()
}

/// Encodes a message.
pub fn encode<T: Serialize>(message: &T) -> Result<Vec<u8>, CodecError> {
    Ok(bincode::serde::encode_to_vec(message, config())?)
}

/// Decodes a message, refusing trailing bytes.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, CodecError> {
    let (value, consumed) = bincode::serde::decode_from_slice(bytes, config())?;
    if consumed != bytes.len() {
        return Err(CodecError::Trailing {
            what: std::any::type_name::<T>(),
            consumed,
            extra: bytes.len() - consumed,
        });
    }
    Ok(value)
}
