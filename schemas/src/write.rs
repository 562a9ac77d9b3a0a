//! [`ArchiveWriter`]: writes a run's archive through `mcap::Writer`.
//!
//! The file-level records (the `run` and `archive` metadata and the scene attachment)
//! are written by the constructor, before any message: writing them closes the open
//! chunk, so writing them later would leave small chunks behind. Every stream gets
//! its channel and schema record up front, except the [`ON_DEMAND`] ones, which get
//! theirs with their first message (a run that never writes one has no such channel,
//! and an older reader has nothing to skip). The geometry is one of them because its
//! schema depends on the record (v1, or v2 with per-particle diameters): its first
//! record registers the one version the file uses. Written as the file's first
//! message, as a run writes it, it gets the schema and channel ids and the record
//! order it had when it was registered up front. Messages go into zstd chunks of bounded
//! size; [`ArchiveWriter::flush`] closes the open chunk, so that a writer killed
//! afterwards loses only what it wrote since. [`ArchiveWriter::finish`] writes the
//! summary and footer and must be called: dropping the writer does not report errors.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, McapError};

use crate::codec::{CodecError, MESSAGE_ENCODING, SCHEMA_ENCODING, encode};
use crate::layout::SchemaKind;
use crate::messages::{
    ATTACHMENT_SCENE, Checkpoint, ContactHistory, Diagnostics, METADATA_RUN, ParticleFrame32,
    ParticleFrame64, PlateSample, ProtocolEvent, RunMetadata,
};
use crate::metadata::{
    FramePrecision, METADATA_ARCHIVE, MetadataError, PROFILE, SCENE_MEDIA_TYPE, archive_record,
};
use crate::{ChannelMessage, FORMAT_VERSION, ShapeError};

/// Compression of the message chunks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChunkCompression {
    /// zstd (the default).
    Zstd,
    /// No compression (for debugging the raw bytes of a file).
    None,
}

/// Options of an [`ArchiveWriter`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WriterOptions {
    chunk_size: u64,
    compression: ChunkCompression,
    compression_level: u32,
    compression_threads: u32,
}

impl WriterOptions {
    /// Default chunk size: 1 MiB of uncompressed messages.
    pub const DEFAULT_CHUNK_SIZE: u64 = 1 << 20;

    /// Defaults: 1 MiB chunks, zstd at its default level, compression on the calling
    /// thread (no worker threads that would compete with the physics for cores).
    pub fn new() -> Self {
        WriterOptions {
            chunk_size: Self::DEFAULT_CHUNK_SIZE,
            compression: ChunkCompression::Zstd,
            compression_level: 0,
            compression_threads: 0,
        }
    }

    /// A chunk is closed once it holds more than `bytes` bytes of uncompressed messages
    /// (a message larger than that gets a chunk of its own). Smaller chunks lose less
    /// to a crash and compress slightly worse.
    pub fn chunk_size(mut self, bytes: u64) -> Self {
        self.chunk_size = bytes;
        self
    }

    pub fn compression(mut self, compression: ChunkCompression) -> Self {
        self.compression = compression;
        self
    }

    /// zstd level; 0 selects zstd's default (3).
    pub fn compression_level(mut self, level: u32) -> Self {
        self.compression_level = level;
        self
    }

    /// zstd worker threads; 0 (the default) compresses on the writing thread.
    pub fn compression_threads(mut self, threads: u32) -> Self {
        self.compression_threads = threads;
        self
    }

    pub fn get_chunk_size(&self) -> u64 {
        self.chunk_size
    }

    pub fn get_compression(&self) -> ChunkCompression {
        self.compression
    }

    pub fn get_compression_level(&self) -> u32 {
        self.compression_level
    }

    pub fn get_compression_threads(&self) -> u32 {
        self.compression_threads
    }

    fn to_mcap(&self) -> mcap::WriteOptions {
        let compression = match self.compression {
            ChunkCompression::Zstd => Some(mcap::Compression::Zstd),
            ChunkCompression::None => None,
        };
        mcap::WriteOptions::new()
            .profile(PROFILE)
            .library(format!(
                "vlayer-schemas/{}; {}",
                env!("CARGO_PKG_VERSION"),
                mcap::LIBRARY_IDENTIFIER
            ))
            .chunk_size(Some(self.chunk_size))
            .compression(compression)
            .compression_level(self.compression_level)
            .compression_threads(self.compression_threads)
    }
}

impl Default for WriterOptions {
    fn default() -> Self {
        Self::new()
    }
}

/// Why writing an archive failed.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    #[error("cannot create archive file {}: {source}", path.display())]
    Create {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("MCAP write failed while {action}: {source}")]
    Mcap { action: String, source: McapError },
    #[error("cannot encode a {schema} message: {source}")]
    Encode {
        schema: SchemaKind,
        source: CodecError,
    },
    #[error("cannot write a {schema} message: {source}")]
    Shape {
        schema: SchemaKind,
        source: ShapeError,
    },
    #[error(
        "a {schema} message has time {time} s, which is not a finite time in \
         [0, 584 years) that a u64 count of nanoseconds can hold"
    )]
    BadTime { schema: SchemaKind, time: f64 },
    #[error(
        "a {schema} message of {bytes} bytes is too large: with {chunk_size}-byte chunks a \
         message may take at most {limit} bytes, so that no chunk exceeds what readers \
         accept (ReadOptions::DEFAULT_MAX_RECORD_BYTES)"
    )]
    MessageTooLarge {
        schema: SchemaKind,
        bytes: usize,
        chunk_size: u64,
        limit: u64,
    },
    #[error(
        "a {schema} record cannot follow the file's {written} record: the /geometry channel \
         of a file has one schema"
    )]
    GeometryVersion {
        schema: SchemaKind,
        written: SchemaKind,
    },
    #[error("the run metadata declares format version {found}, but this build writes {expected}")]
    FormatVersion { expected: u32, found: u32 },
    #[error("invalid run metadata: {0}")]
    Metadata(#[from] MetadataError),
    #[error(
        "the run metadata declares {declared} particle frames, but a {written} frame was written"
    )]
    PrecisionMismatch {
        declared: FramePrecision,
        written: FramePrecision,
    },
}

/// Streams registered with their first message rather than up front: those that only
/// some runs write.
pub const ON_DEMAND: [SchemaKind; 3] = [
    SchemaKind::Geometry,
    SchemaKind::GeometryV2,
    SchemaKind::ContactHistory,
];

/// Channel id and next sequence number of one stream.
#[derive(Debug, Clone, Copy)]
struct Stream {
    channel_id: u16,
    next_sequence: u32,
}

/// Writes the archive of one run. See the module documentation for the record order.
pub struct ArchiveWriter<W: Write + Seek> {
    mcap: mcap::Writer<W>,
    precision: FramePrecision,
    chunk_size: u64,
    /// Indexed by the position of the kind in [`SchemaKind::ALL`]; `None` for the
    /// particle-frame schema of the precision this run does not use, and for an
    /// [`ON_DEMAND`] stream before its first message.
    streams: [Option<Stream>; SchemaKind::COUNT],
    unused_frame_kind: SchemaKind,
}

impl ArchiveWriter<BufWriter<File>> {
    /// Creates (or truncates) the file at `path` and starts an archive in it.
    pub fn create(
        path: impl AsRef<Path>,
        options: &WriterOptions,
        run: &RunMetadata,
        scene_toml: &str,
    ) -> Result<Self, WriteError> {
        let path = path.as_ref();
        let file = File::create(path).map_err(|source| WriteError::Create {
            path: path.to_owned(),
            source,
        })?;
        Self::new(BufWriter::new(file), options, run, scene_toml)
    }
}

fn mcap_err(action: impl Into<String>) -> impl FnOnce(McapError) -> WriteError {
    move |source| WriteError::Mcap {
        action: action.into(),
        source,
    }
}

/// Adds the schema and channel records of `kind`.
fn register<W: Write + Seek>(
    mcap: &mut mcap::Writer<W>,
    kind: SchemaKind,
) -> Result<Stream, WriteError> {
    let action = || format!("registering channel {} ({kind})", kind.channel());
    let schema_id = mcap
        .add_schema(kind.name(), SCHEMA_ENCODING, kind.text().as_bytes())
        .map_err(mcap_err(action()))?;
    let channel_id = mcap
        .add_channel(
            schema_id,
            kind.channel(),
            MESSAGE_ENCODING,
            &BTreeMap::new(),
        )
        .map_err(mcap_err(action()))?;
    Ok(Stream {
        channel_id,
        next_sequence: 0,
    })
}

/// Room in a chunk for the schema and channel records and the record headers.
const CHUNK_OVERHEAD: u64 = 256 << 10;

/// Largest message that keeps every chunk within the readers' default record limit: a
/// chunk is closed once it exceeds `chunk_size`, so it holds at most `chunk_size`
/// bytes plus one message plus overhead.
fn message_limit(chunk_size: u64) -> u64 {
    (crate::ReadOptions::DEFAULT_MAX_RECORD_BYTES as u64)
        .saturating_sub(chunk_size)
        .saturating_sub(CHUNK_OVERHEAD)
}

/// Converts a simulated time to the MCAP log time, integer nanoseconds.
fn log_time(schema: SchemaKind, time: f64) -> Result<u64, WriteError> {
    let nanos = (time * 1e9).round();
    // 2^64 is exactly representable; every f64 below it converts without saturation.
    if (0.0..18_446_744_073_709_551_616.0).contains(&nanos) {
        Ok(nanos as u64)
    } else {
        Err(WriteError::BadTime { schema, time })
    }
}

impl<W: Write + Seek> ArchiveWriter<W> {
    /// Starts an archive: writes the MCAP header (profile `vlayer`), the `run` and
    /// `archive` metadata records, the scene attachment and the channel of every stream.
    pub fn new(
        sink: W,
        options: &WriterOptions,
        run: &RunMetadata,
        scene_toml: &str,
    ) -> Result<Self, WriteError> {
        if run.format_version != FORMAT_VERSION {
            return Err(WriteError::FormatVersion {
                expected: FORMAT_VERSION,
                found: run.format_version,
            });
        }
        let precision = run.precision()?;
        let mut mcap = options
            .to_mcap()
            .create(sink)
            .map_err(mcap_err("writing the file header"))?;
        mcap.write_metadata(&Metadata {
            name: METADATA_RUN.to_owned(),
            metadata: run.to_record(),
        })
        .map_err(mcap_err("writing the run metadata"))?;
        mcap.write_metadata(&Metadata {
            name: METADATA_ARCHIVE.to_owned(),
            metadata: archive_record(),
        })
        .map_err(mcap_err("writing the archive metadata"))?;
        mcap.attach(&Attachment {
            log_time: 0,
            create_time: 0,
            name: ATTACHMENT_SCENE.to_owned(),
            media_type: SCENE_MEDIA_TYPE.to_owned(),
            data: scene_toml.as_bytes().into(),
        })
        .map_err(mcap_err("attaching the scene file"))?;

        let unused_frame_kind = match precision {
            FramePrecision::F32 => SchemaKind::ParticleFrame64,
            FramePrecision::F64 => SchemaKind::ParticleFrame32,
        };
        let mut streams = [None; SchemaKind::COUNT];
        for (slot, kind) in streams.iter_mut().zip(SchemaKind::ALL) {
            if kind == unused_frame_kind || ON_DEMAND.contains(&kind) {
                continue;
            }
            *slot = Some(register(&mut mcap, kind)?);
        }
        Ok(ArchiveWriter {
            mcap,
            precision,
            chunk_size: options.chunk_size,
            streams,
            unused_frame_kind,
        })
    }

    /// The precision of the particle frames this archive accepts.
    pub fn precision(&self) -> FramePrecision {
        self.precision
    }

    fn write_encoded(
        &mut self,
        kind: SchemaKind,
        time: f64,
        data: Result<Vec<u8>, CodecError>,
    ) -> Result<(), WriteError> {
        let data = data.map_err(|source| WriteError::Encode {
            schema: kind,
            source,
        })?;
        let limit = message_limit(self.chunk_size);
        if data.len() as u64 > limit {
            return Err(WriteError::MessageTooLarge {
                schema: kind,
                bytes: data.len(),
                chunk_size: self.chunk_size,
                limit,
            });
        }
        let log_time = log_time(kind, time)?;
        if self.streams[kind.index()].is_none() && kind != self.unused_frame_kind {
            self.streams[kind.index()] = Some(register(&mut self.mcap, kind)?);
        }
        let stream = self.streams[kind.index()]
            .as_mut()
            .expect("every kind but the unused frame precision is registered by now");
        let header = MessageHeader {
            channel_id: stream.channel_id,
            sequence: stream.next_sequence,
            log_time,
            publish_time: log_time,
        };
        self.mcap
            .write_to_known_channel(&header, &data)
            .map_err(mcap_err(format!("writing a {} message", kind.channel())))?;
        stream.next_sequence = stream.next_sequence.wrapping_add(1);
        Ok(())
    }

    fn check_precision(&self, written: FramePrecision) -> Result<(), WriteError> {
        if self.precision == written {
            Ok(())
        } else {
            Err(WriteError::PrecisionMismatch {
                declared: self.precision,
                written,
            })
        }
    }

    /// Writes a single-precision particle frame (the run must declare `f32` frames).
    pub fn write_frame32(&mut self, frame: &ParticleFrame32) -> Result<(), WriteError> {
        let kind = SchemaKind::ParticleFrame32;
        self.check_precision(FramePrecision::F32)?;
        frame.check_shape().map_err(|source| WriteError::Shape {
            schema: kind,
            source,
        })?;
        self.write_encoded(kind, frame.time, encode(frame))
    }

    /// Writes a double-precision particle frame (the run must declare `f64` frames).
    pub fn write_frame64(&mut self, frame: &ParticleFrame64) -> Result<(), WriteError> {
        let kind = SchemaKind::ParticleFrame64;
        self.check_precision(FramePrecision::F64)?;
        frame.check_shape().map_err(|source| WriteError::Shape {
            schema: kind,
            source,
        })?;
        self.write_encoded(kind, frame.time, encode(frame))
    }

    pub fn write_plate(&mut self, sample: &PlateSample) -> Result<(), WriteError> {
        self.write_encoded(SchemaKind::PlateSample, sample.time, encode(sample))
    }

    pub fn write_event(&mut self, event: &ProtocolEvent) -> Result<(), WriteError> {
        self.write_encoded(SchemaKind::ProtocolEvent, event.time, encode(event))
    }

    pub fn write_diagnostics(&mut self, diagnostics: &Diagnostics) -> Result<(), WriteError> {
        self.write_encoded(
            SchemaKind::Diagnostics,
            diagnostics.time,
            encode(diagnostics),
        )
    }

    pub fn write_contact_history(&mut self, history: &ContactHistory) -> Result<(), WriteError> {
        self.write_encoded(SchemaKind::ContactHistory, history.time, encode(history))
    }

    pub fn write_checkpoint(&mut self, checkpoint: &Checkpoint) -> Result<(), WriteError> {
        let kind = SchemaKind::Checkpoint;
        checkpoint
            .check_shape()
            .map_err(|source| WriteError::Shape {
                schema: kind,
                source,
            })?;
        self.write_encoded(kind, checkpoint.time, encode(checkpoint))
    }

    /// Writes the run's geometry; the writer of a run makes it the file's first message.
    /// A record with per-particle diameters is written as `vlayer.Geometry/v2`, one
    /// without as v1; a file holds records of one version only.
    pub fn write_geometry(&mut self, geometry: &crate::Geometry) -> Result<(), WriteError> {
        let kind = geometry.kind();
        let other = match kind {
            SchemaKind::Geometry => SchemaKind::GeometryV2,
            _ => SchemaKind::Geometry,
        };
        if self.streams[other.index()].is_some() {
            return Err(WriteError::GeometryVersion {
                schema: kind,
                written: other,
            });
        }
        geometry.check_shape().map_err(|source| WriteError::Shape {
            schema: kind,
            source,
        })?;
        self.write_encoded(kind, geometry.time, geometry.encode())
    }

    /// Writes any message (dispatching to the typed methods).
    pub fn write_message(&mut self, message: &crate::Message) -> Result<(), WriteError> {
        use crate::Message;
        match message {
            Message::Frame32(m) => self.write_frame32(m),
            Message::Frame64(m) => self.write_frame64(m),
            Message::Plate(m) => self.write_plate(m),
            Message::Event(m) => self.write_event(m),
            Message::Diagnostics(m) => self.write_diagnostics(m),
            Message::Checkpoint(m) => self.write_checkpoint(m),
            Message::Geometry(m) => self.write_geometry(m),
            Message::ContactHistory(m) => self.write_contact_history(m),
        }
    }

    /// Closes the open chunk and flushes the sink: everything written so far survives a
    /// crash of the process from here on.
    pub fn flush(&mut self) -> Result<(), WriteError> {
        self.mcap.flush().map_err(mcap_err("flushing"))
    }

    /// Closes the last chunk, writes the summary, footer and end magic, flushes, and
    /// returns the sink (call `sync_all` on a file to be sure it reached the disk).
    pub fn finish(mut self) -> Result<W, WriteError> {
        self.mcap
            .finish()
            .map_err(mcap_err("finishing the archive"))?;
        Ok(self.mcap.into_inner())
    }
}
