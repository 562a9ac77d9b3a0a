//! [`ArchiveReader`]: streams the messages, metadata and summary out of an archive.
//!
//! Every pass reads the file from the start through `mcap`'s sans-io
//! [`LinearReader`], pulling at most [`READ_BLOCK`] bytes at a time, so memory is
//! bounded by the largest chunk, not by the length of the file. Each chunk's CRC is
//! checked before any of its messages is handed out, so a damaged chunk yields no
//! garbage. A file whose writer was killed ends in the middle of a record: the reader
//! yields every message of the complete chunks and then exactly one
//! [`ReadError::Truncated`]. No input makes the reader panic: the sans-io parser is
//! additionally fenced with `catch_unwind`, because it subtracts lengths taken from
//! the file.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufReader, ErrorKind, Read, Seek};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use mcap::McapError;
use mcap::records::{Record, op};
use mcap::sans_io::{
    LinearReadEvent, LinearReader, LinearReaderOptions, SummaryReadEvent, SummaryReader,
    SummaryReaderOptions,
};

use crate::any_message::{Message, ShapeError};
use crate::codec::{CodecError, MESSAGE_ENCODING, SCHEMA_ENCODING};
use crate::layout::{SchemaKind, SchemaNameError};
use crate::messages::{ATTACHMENT_SCENE, METADATA_RUN, RunMetadata};
use crate::metadata::{MetadataError, PROFILE};
use crate::state::RunState;

/// Largest read handed to the parser at once; a corrupt length field therefore makes
/// the reader buffer what the file really holds, not what the field claims.
pub const READ_BLOCK: usize = 1 << 20;

/// Options of an [`ArchiveReader`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReadOptions {
    max_record_bytes: usize,
}

impl ReadOptions {
    /// Default bound on one record or uncompressed chunk: 256 MiB, room for a
    /// checkpoint of 1.8 million particles. A damaged chunk header can make the reader
    /// allocate this much before its CRC check fails. [`crate::ArchiveWriter`] refuses
    /// messages that would make a chunk exceed it.
    pub const DEFAULT_MAX_RECORD_BYTES: usize = 256 << 20;

    pub fn new() -> Self {
        ReadOptions {
            max_record_bytes: Self::DEFAULT_MAX_RECORD_BYTES,
        }
    }

    /// Refuses (as corrupt) any record or uncompressed chunk longer than `bytes`. This
    /// bounds the memory a damaged length field can make the reader allocate.
    pub fn max_record_bytes(mut self, bytes: usize) -> Self {
        self.max_record_bytes = bytes;
        self
    }

    pub fn get_max_record_bytes(&self) -> usize {
        self.max_record_bytes
    }
}

impl Default for ReadOptions {
    fn default() -> Self {
        Self::new()
    }
}

/// Why reading an archive failed. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("cannot open archive {}: {source}", path.display())]
    Open {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot read archive {} at byte {offset}: {source}", path.display())]
    Io {
        path: PathBuf,
        offset: u64,
        source: std::io::Error,
    },
    #[error(
        "{} is not a vlayer archive: it does not start with the MCAP magic bytes \
         89 4D 43 41 50 30 0D 0A (it starts with {found})",
        path.display()
    )]
    NotMcap { path: PathBuf, found: String },
    #[error(
        "{} is an MCAP file but not a vlayer archive: its header profile is `{found}`, \
         not `{PROFILE}`",
        path.display()
    )]
    ForeignProfile { path: PathBuf, found: String },
    /// The file ends in a record that was never finished: cut short, or holding the
    /// open chunk of a writer that was killed. Every complete record ends before byte
    /// `offset` (the bytes read when this was found).
    #[error(
        "{} is truncated: it ends in an unfinished record (found after reading {offset} \
         bytes; was its writer killed?); the {complete_messages} messages of its complete \
         chunks were read",
        path.display()
    )]
    Truncated {
        path: PathBuf,
        offset: u64,
        complete_messages: u64,
    },
    /// (`error` is not a `source`: its parser's text carries a coloured backtrace, so
    /// the message quotes it in brief instead, see [`brief`].)
    #[error("{} is corrupt (found after reading {offset} bytes): {}", path.display(), brief(error))]
    Corrupt {
        path: PathBuf,
        offset: u64,
        error: McapError,
    },
    /// Damage after the data end record: every message (data section, CRC-checked)
    /// was read; only the summary section (an index of it) is bad.
    #[error(
        "{}: its summary section is damaged (found after reading {offset} bytes: {}); \
         every message before it was read intact",
        path.display(),
        brief(error)
    )]
    SummaryDamaged {
        path: PathBuf,
        offset: u64,
        error: McapError,
    },
    #[error("{}: {source}", path.display())]
    Schema {
        path: PathBuf,
        source: SchemaNameError,
    },
    #[error("{}: {what} `{name}` has encoding `{found}`, expected `{expected}`", path.display())]
    Encoding {
        path: PathBuf,
        what: &'static str,
        name: String,
        expected: &'static str,
        found: String,
    },
    #[error("{}: channel `{channel}` has no schema", path.display())]
    ChannelWithoutSchema { path: PathBuf, channel: String },
    #[error(
        "{}: channel `{channel}` carries {schema} messages, which belong on `{}`",
        path.display(),
        schema.channel()
    )]
    WrongChannel {
        path: PathBuf,
        channel: String,
        schema: SchemaKind,
    },
    #[error(
        "{}: cannot decode message {sequence} of channel `{channel}` ({schema}, \
         log time {log_time} ns): {source}",
        path.display()
    )]
    Decode {
        path: PathBuf,
        channel: String,
        schema: SchemaKind,
        sequence: u32,
        log_time: u64,
        source: CodecError,
    },
    #[error(
        "{}: message {sequence} of channel `{channel}` ({schema}) is malformed: {source}",
        path.display()
    )]
    Shape {
        path: PathBuf,
        channel: String,
        schema: SchemaKind,
        sequence: u32,
        source: ShapeError,
    },
    /// A particle frame or checkpoint whose particle count is not the one the file's
    /// `/geometry` record gives: the record does not describe the layer of the frames.
    #[error(
        "{}: its geometry record (message {geometry_sequence} of channel `/geometry`) has \
         count = {count}, but message {sequence} of channel `{channel}` (step {step}) holds \
         {found} particles; the record and the frames must describe the same layer",
        path.display()
    )]
    CountMismatch {
        path: PathBuf,
        geometry_sequence: u32,
        count: u64,
        channel: String,
        sequence: u32,
        step: u64,
        found: usize,
    },
    /// A file without a `/geometry` record (format 1) in which a particle frame or
    /// checkpoint holds another number of particles than the first one did: a run's
    /// layer keeps its particles.
    #[error(
        "{}: message {sequence} of channel `{channel}` (step {step}) holds {found} \
         particles, but the file's first particle message (message {first_sequence} of \
         channel `{first_channel}`, step {first_step}) held {first}; a run keeps its \
         particles, and the file has no `/geometry` record to say which count is right",
        path.display()
    )]
    CountChange {
        path: PathBuf,
        first_channel: String,
        first_sequence: u32,
        first_step: u64,
        first: usize,
        channel: String,
        sequence: u32,
        step: u64,
        found: usize,
    },
    #[error("{} has no `{METADATA_RUN}` metadata record", path.display())]
    MissingMetadata { path: PathBuf },
    #[error("{}: {source}", path.display())]
    Metadata {
        path: PathBuf,
        source: MetadataError,
    },
    #[error("{}: the `{ATTACHMENT_SCENE}` attachment is not UTF-8 text", path.display())]
    SceneNotText { path: PathBuf },
    /// A scan that stops as if the file were cut short, in a file that ends with the
    /// end magic of a finished archive: a damaged length field, not a killed writer.
    #[error(
        "{} is damaged: it reads as cut short after {offset} bytes, yet it ends with the \
         end magic of a finished archive, so a record length before that byte is wrong",
        path.display()
    )]
    CutInsideFinished { path: PathBuf, offset: u64 },
}

impl ReadError {
    /// Whether the error says the file's bytes are damaged, or are not a vlayer archive
    /// at all: everything but a failure to open or read it (I/O) and a file that ends
    /// early as a killed writer leaves it ([`ReadError::Truncated`]).
    pub fn is_damage(&self) -> bool {
        !matches!(
            self,
            ReadError::Open { .. } | ReadError::Io { .. } | ReadError::Truncated { .. }
        )
    }
}

/// An MCAP error on one line: the record parser's message carries a decorated, coloured
/// backtrace of its own (terminal escapes, frames, source paths), which is dropped.
pub fn brief(error: &McapError) -> String {
    let mut text = error.to_string();
    let mut cause = std::error::Error::source(error);
    while let Some(c) = cause {
        text.push_str(": ");
        text.push_str(&c.to_string());
        cause = c.source();
    }
    let mut plain = String::with_capacity(text.len());
    let mut chars = text.chars();
    while let Some(c) = chars.next() {
        if c == '\u{1b}' {
            // An escape sequence: ESC [ parameters, up to its final letter.
            for c in chars.by_ref() {
                if c.is_ascii_alphabetic() {
                    break;
                }
            }
        } else {
            plain.push(c);
        }
    }
    let words: Vec<&str> = plain
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.contains('━') && !l.starts_with("at "))
        .map(|l| {
            // "0: Error: …" frames of the backtrace.
            l.split_once(": ")
                .filter(|(n, _)| n.chars().all(|c| c.is_ascii_digit()))
                .map_or(l, |(_, rest)| rest)
        })
        .collect();
    words.join(" ")
}

/// An archive on disk. Each method makes its own pass over the file.
#[derive(Debug, Clone)]
pub struct ArchiveReader {
    path: PathBuf,
    len: u64,
    options: ReadOptions,
}

impl ArchiveReader {
    /// Opens an archive, refusing files that do not start with the MCAP magic. A file
    /// shorter than the magic whose bytes begin it is accepted: reading it reports
    /// [`ReadError::Truncated`].
    pub fn open(path: impl AsRef<Path>) -> Result<Self, ReadError> {
        Self::open_with_options(path, ReadOptions::default())
    }

    pub fn open_with_options(
        path: impl AsRef<Path>,
        options: ReadOptions,
    ) -> Result<Self, ReadError> {
        let path = path.as_ref().to_owned();
        let mut file = File::open(&path).map_err(|source| ReadError::Open {
            path: path.clone(),
            source,
        })?;
        let len = file
            .metadata()
            .map_err(|source| ReadError::Open {
                path: path.clone(),
                source,
            })?
            .len();
        let mut start = Vec::with_capacity(mcap::MAGIC.len());
        (&mut file)
            .take(mcap::MAGIC.len() as u64)
            .read_to_end(&mut start)
            .map_err(|source| ReadError::Io {
                path: path.clone(),
                offset: 0,
                source,
            })?;
        if !mcap::MAGIC.starts_with(&start) {
            let found = start
                .iter()
                .map(|b| format!("{b:02X}"))
                .collect::<Vec<_>>()
                .join(" ");
            return Err(ReadError::NotMcap { path, found });
        }
        Ok(ArchiveReader { path, len, options })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Length of the file when it was opened, bytes.
    pub fn file_len(&self) -> u64 {
        self.len
    }

    /// Streams every message in file order. Channels of a message type this build does
    /// not know are skipped (see [`Messages::skipped_channels`]); a known type in a
    /// version this build does not know, and any foreign encoding or profile, are
    /// refused as the first item. After the first error the iterator ends.
    pub fn messages(&self) -> Result<Messages, ReadError> {
        Ok(Messages {
            scanner: Scanner::open(&self.path, &self.options, true)?,
            links: Links::default(),
        })
    }

    /// Streams only the protocol events, as [`Self::messages`] does but without
    /// decoding any other message (chunks are still decompressed and CRC-checked).
    pub fn events(&self) -> Result<Messages, ReadError> {
        Ok(Messages {
            scanner: Scanner::open(&self.path, &self.options, true)?,
            links: Links {
                only: Some(SchemaKind::ProtocolEvent),
                ..Links::default()
            },
        })
    }

    /// The run's geometry and constants: the file's first message, when it is on
    /// `/geometry`. `None` for a file written before that channel existed (its `run`
    /// metadata's `scene_json` holds them) or one cut before its first complete chunk.
    ///
    /// The file is read up to its first particle frame, which must hold the record's
    /// particle count ([`ReadError::CountMismatch`]); a file that ends, or is damaged,
    /// before one still gives its record (reading its messages reports the damage).
    pub fn geometry(&self) -> Result<Option<crate::Geometry>, ReadError> {
        let mut messages = self.messages()?;
        let geometry = match messages.next() {
            Some(Ok(Message::Geometry(g))) => g,
            Some(Ok(_)) | Some(Err(ReadError::Truncated { .. })) | None => return Ok(None),
            Some(Err(e)) => return Err(e),
        };
        for m in messages {
            match m {
                Ok(Message::Frame32(_) | Message::Frame64(_)) => break,
                Ok(_) => {}
                Err(e @ ReadError::CountMismatch { .. }) => return Err(e),
                Err(_) => break,
            }
        }
        Ok(Some(geometry))
    }

    /// How the run written to this file ended, from its events (see [`RunState`]); a
    /// truncated file is [`RunState::Incomplete`]. Any other read error is returned.
    pub fn final_state(&self) -> Result<RunState, ReadError> {
        let mut last = None;
        let mut truncated = false;
        for m in self.events()? {
            match m {
                Ok(Message::Event(e)) => last = Some(e),
                Ok(_) => {}
                Err(ReadError::Truncated { .. }) => truncated = true,
                Err(ReadError::SummaryDamaged { .. }) => {}
                Err(e) => return Err(e),
            }
        }
        Ok(RunState::from_events(last.as_ref(), truncated))
    }

    /// How the run written to this file ended, checking every byte on the way: as
    /// [`Self::final_state`], but a damaged summary section is an error too
    /// ([`ReadError::SummaryDamaged`]), and so is a file that reads as cut short although
    /// it ends with a finished archive's end magic ([`ReadError::CutInsideFinished`]),
    /// or that ends with `run_finished` without a summary whose CRC holds. The pass
    /// checks the CRC of every chunk, of the data section and of the summary section,
    /// and decodes the protocol events only (not the frames), so its cost is reading and
    /// decompressing the file once. `Ok` means no damage was found: the file is a
    /// finished, interrupted, failed or (killed writer) incomplete archive as it was
    /// written.
    pub fn verified_state(&self) -> Result<RunState, ReadError> {
        let mut last = None;
        let mut truncated = None;
        for m in self.events()? {
            match m {
                Ok(Message::Event(e)) => last = Some(e),
                Ok(_) => {}
                Err(ReadError::Truncated { offset, .. }) => truncated = Some(offset),
                Err(e) => return Err(e),
            }
        }
        // A killed writer's file does not end in the end magic; a damaged length field
        // (in the data or in the summary section) makes a whole file read as cut short.
        if let Some(offset) = truncated
            && self.ends_with_magic()
        {
            return Err(ReadError::CutInsideFinished {
                path: self.path.clone(),
                offset,
            });
        }
        let state = RunState::from_events(last.as_ref(), truncated.is_some());
        // The linear pass checks the summary CRC as it reads it; checked directly once
        // more (a few reads at the end of the file), with the end magic.
        if state == RunState::Finished
            && !(self.ends_with_magic() && self.summary_crc_checked() != Some(false))
        {
            return Err(ReadError::SummaryDamaged {
                path: self.path.clone(),
                offset: self.len,
                error: McapError::BadFooter,
            });
        }
        Ok(state)
    }

    /// Whether the file's last bytes are the MCAP magic, as a finished archive's are.
    fn ends_with_magic(&self) -> bool {
        let tail = || -> std::io::Result<bool> {
            let magic = mcap::MAGIC.len() as u64;
            if self.len < 2 * magic {
                return Ok(false);
            }
            let mut file = File::open(&self.path)?;
            file.seek(std::io::SeekFrom::Start(self.len - magic))?;
            let mut end = vec![0u8; magic as usize];
            file.read_exact(&mut end)?;
            Ok(end == mcap::MAGIC)
        };
        tail().unwrap_or(false)
    }

    /// The `run` metadata record. Read from the start of the file, where the writer
    /// puts it, without decompressing any chunk.
    pub fn run_metadata(&self) -> Result<RunMetadata, ReadError> {
        let mut scanner = Scanner::open(&self.path, &self.options, false)?;
        let found = scanner.next_with(|path, offset, opcode, data| {
            if opcode != op::METADATA {
                return Ok(None);
            }
            match parse(opcode, data).map_err(|source| corrupt(path, offset, source))? {
                Record::Metadata(metadata) if metadata.name == METADATA_RUN => {
                    Ok(Some(metadata.metadata))
                }
                _ => Ok(None),
            }
        });
        match found {
            Some(Ok(record)) => {
                RunMetadata::from_record(&record).map_err(|source| ReadError::Metadata {
                    path: self.path.clone(),
                    source,
                })
            }
            Some(Err(err)) => Err(err),
            None => Err(ReadError::MissingMetadata {
                path: self.path.clone(),
            }),
        }
    }

    /// The scene file attached to the archive, or `None` if it has none.
    pub fn scene(&self) -> Result<Option<String>, ReadError> {
        let mut scanner = Scanner::open(&self.path, &self.options, false)?;
        let found = scanner.next_with(|path, offset, opcode, data| {
            if opcode != op::ATTACHMENT {
                return Ok(None);
            }
            match parse(opcode, data).map_err(|source| corrupt(path, offset, source))? {
                Record::Attachment { header, data, .. } if header.name == ATTACHMENT_SCENE => {
                    Ok(Some(data.into_owned()))
                }
                _ => Ok(None),
            }
        });
        match found {
            Some(Ok(bytes)) => {
                String::from_utf8(bytes)
                    .map(Some)
                    .map_err(|_| ReadError::SceneNotText {
                        path: self.path.clone(),
                    })
            }
            Some(Err(err)) => Err(err),
            None => Ok(None),
        }
    }

    /// What the file holds. A cleanly finished file is summarized from its summary
    /// section (a few reads at its end); any other file by a linear scan of all of it.
    ///
    /// A summary section whose CRC fails is not trusted: the file is then summarized
    /// from its messages too, and [`ArchiveSummary::damaged_summary`] says so.
    pub fn summary(&self) -> Result<ArchiveSummary, ReadError> {
        match self.summary_section() {
            Some(summary) if self.summary_crc_ok() => Ok(summary),
            _ => self.scan_summary(),
        }
    }

    /// Whether the summary section matches the CRC its footer holds (true when the
    /// footer holds none, 0). MCAP: the CRC covers the summary section and the footer up
    /// to its summary_crc field.
    fn summary_crc_ok(&self) -> bool {
        self.summary_crc_checked().unwrap_or(true)
    }

    /// The summary CRC check: `Some(true)` if it holds, `Some(false)` if it fails or
    /// the footer is unreadable, `None` if the footer holds no CRC (0).
    fn summary_crc_checked(&self) -> Option<bool> {
        let check = || -> std::io::Result<Option<bool>> {
            // Footer record: opcode, u64 length, summary_start, summary_offset_start,
            // summary_crc; then the 8-byte magic.
            const FOOTER: u64 = 1 + 8 + 8 + 8 + 4;
            let end = mcap::MAGIC.len() as u64 + FOOTER;
            if self.len < end {
                return Ok(Some(false));
            }
            let mut file = File::open(&self.path)?;
            let footer_at = self.len - end;
            file.seek(std::io::SeekFrom::Start(footer_at))?;
            let mut footer = [0u8; FOOTER as usize];
            file.read_exact(&mut footer)?;
            let summary_start = u64::from_le_bytes(footer[9..17].try_into().expect("8 bytes"));
            let crc = u32::from_le_bytes(footer[25..29].try_into().expect("4 bytes"));
            if crc == 0 {
                return Ok(None);
            }
            if summary_start == 0 || summary_start > footer_at {
                return Ok(Some(false));
            }
            let covered = footer_at + 25 - summary_start;
            if covered > self.options.max_record_bytes as u64 {
                return Ok(Some(false));
            }
            file.seek(std::io::SeekFrom::Start(summary_start))?;
            let mut bytes = vec![0u8; covered as usize];
            file.read_exact(&mut bytes)?;
            Ok(Some(crc32fast::hash(&bytes) == crc))
        };
        check().unwrap_or(Some(false))
    }

    /// The summary from the file's summary section, if it has a complete one.
    fn summary_section(&self) -> Option<ArchiveSummary> {
        let mut file = File::open(&self.path).ok()?;
        let mut reader = SummaryReader::new_with_options(
            SummaryReaderOptions::default()
                .with_file_size(self.len)
                .with_record_length_limit(self.options.max_record_bytes),
        );
        loop {
            let event = catch_unwind(AssertUnwindSafe(|| reader.next_event())).ok()?;
            match event {
                None => break,
                Some(Err(_)) => return None,
                Some(Ok(SummaryReadEvent::ReadRequest(n))) => {
                    let n = n.min(READ_BLOCK);
                    let read = read_retrying(&mut file, reader.insert(n)).ok()?;
                    reader.notify_read(read);
                }
                Some(Ok(SummaryReadEvent::SeekRequest(to))) => {
                    let position = file.seek(to).ok()?;
                    reader.notify_seeked(position);
                }
            }
        }
        let summary = reader.finish()?;
        let stats = summary.stats.as_ref()?;
        let channels = summary
            .channels
            .values()
            .map(|channel| {
                let schema = channel
                    .schema
                    .as_ref()
                    .map(|schema| schema.name.clone())
                    .unwrap_or_default();
                let message_count = stats
                    .channel_message_counts
                    .get(&channel.id)
                    .copied()
                    .unwrap_or(0);
                (
                    channel.topic.clone(),
                    ChannelSummary {
                        schema,
                        message_count,
                    },
                )
            })
            .collect();
        Some(ArchiveSummary {
            finished_cleanly: true,
            damaged_summary: false,
            truncated_at: None,
            channels,
            message_count: stats.message_count,
            time_span_ns: (stats.message_count > 0)
                .then_some((stats.message_start_time, stats.message_end_time)),
            metadata_names: summary
                .metadata_indexes
                .iter()
                .map(|index| index.name.clone())
                .collect(),
            attachment_names: summary
                .attachment_indexes
                .iter()
                .map(|index| index.name.clone())
                .collect(),
        })
    }

    /// The summary from reading every record of the file.
    fn scan_summary(&self) -> Result<ArchiveSummary, ReadError> {
        let mut scanner = Scanner::open(&self.path, &self.options, true)?;
        let mut tally = Tally::default();
        let end = scanner.next_with(|path, offset, opcode, data| {
            tally
                .visit(opcode, data)
                .map_err(|source| corrupt(path, offset, source))
        });
        let (truncated_at, damaged) = match end {
            None => (None, false),
            Some(Err(ReadError::Truncated { offset, .. })) => (Some(offset), false),
            Some(Err(ReadError::SummaryDamaged { .. })) => (None, true),
            Some(Err(err)) => return Err(err),
            Some(Ok(never)) => match never {},
        };
        let mut summary = tally.into_summary(truncated_at);
        summary.damaged_summary = damaged;
        Ok(summary)
    }
}

/// What an archive holds, from its summary section or from a scan.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ArchiveSummary {
    /// Whether the writer finished the file (summary, footer and end magic present).
    pub finished_cleanly: bool,
    /// The summary section is damaged (its CRC fails, or it does not parse); this
    /// summary was made from the messages, which are intact.
    pub damaged_summary: bool,
    /// For a truncated file: the `offset` of its [`ReadError::Truncated`]; every
    /// complete record ends before this byte.
    pub truncated_at: Option<u64>,
    /// Per channel topic: its schema name and message count (of the complete chunks).
    pub channels: BTreeMap<String, ChannelSummary>,
    pub message_count: u64,
    /// First and last message log time, ns (simulated time).
    pub time_span_ns: Option<(u64, u64)>,
    pub metadata_names: Vec<String>,
    pub attachment_names: Vec<String>,
}

/// One channel of an [`ArchiveSummary`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelSummary {
    pub schema: String,
    pub message_count: u64,
}

impl ArchiveSummary {
    pub fn is_finished_cleanly(&self) -> bool {
        self.finished_cleanly
    }

    /// Messages on `channel` (0 for a channel the file does not have).
    pub fn message_count(&self, channel: &str) -> u64 {
        self.channels
            .get(channel)
            .map_or(0, |channel| channel.message_count)
    }

    /// First and last message time, s.
    pub fn time_span(&self) -> Option<(f64, f64)> {
        self.time_span_ns
            .map(|(start, end)| (start as f64 * 1e-9, end as f64 * 1e-9))
    }
}

/// The messages of an archive, in file order (see [`ArchiveReader::messages`]).
pub struct Messages {
    scanner: Scanner,
    links: Links,
}

impl Messages {
    /// Bytes of the file read so far.
    pub fn bytes_read(&self) -> u64 {
        self.scanner.fed
    }

    /// The channels seen so far whose schema this build does not know, as (topic, schema
    /// name): their messages are skipped. A reader should say so (a newer build wrote the
    /// file, and what it added is not read here).
    pub fn skipped_channels(&self) -> Vec<(String, String)> {
        self.links.skipped.values().cloned().collect()
    }
}

impl Iterator for Messages {
    type Item = Result<Message, ReadError>;

    fn next(&mut self) -> Option<Self::Item> {
        let links = &mut self.links;
        self.scanner
            .next_with(|path, offset, opcode, data| links.visit(path, offset, opcode, data))
    }
}

fn corrupt(path: &Path, offset: u64, source: McapError) -> ReadError {
    ReadError::Corrupt {
        path: path.to_owned(),
        offset,
        error: source,
    }
}

/// `mcap::parse_record`, refusing the malformed attachment records that would make it
/// slice out of bounds, and fenced against any other panic.
fn parse(opcode: u8, data: &[u8]) -> Result<Record<'_>, McapError> {
    if opcode == op::ATTACHMENT && !attachment_fits(data) {
        return Err(McapError::BadAttachmentLength {
            header: data.len() as u64,
            available: data.len() as u64,
        });
    }
    catch_unwind(|| mcap::parse_record(opcode, data)).unwrap_or_else(|_| {
        Err(McapError::DecompressionError(format!(
            "the MCAP parser failed on a record with opcode {opcode:#04x}"
        )))
    })
}

/// Whether an attachment record body is long enough for its header and trailing CRC:
/// log_time u64, create_time u64, name (u32 length + bytes), media_type (u32 length +
/// bytes), data length u64, data, crc u32.
fn attachment_fits(body: &[u8]) -> bool {
    let u32_at = |offset: usize| -> Option<usize> {
        let bytes = body.get(offset..offset.checked_add(4)?)?;
        usize::try_from(u32::from_le_bytes(bytes.try_into().ok()?)).ok()
    };
    let fits = || -> Option<bool> {
        let name_len = u32_at(16)?;
        let media_at = 20usize.checked_add(name_len)?;
        let media_len = u32_at(media_at)?;
        let header_len = media_at
            .checked_add(4)?
            .checked_add(media_len)?
            .checked_add(8)?;
        Some(body.len() >= header_len.checked_add(4)?)
    };
    fits().unwrap_or(false)
}

fn read_retrying(source: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    loop {
        match source.read(buf) {
            Err(err) if err.kind() == ErrorKind::Interrupted => continue,
            other => return other,
        }
    }
}

/// One step of a sans-io reader, turning a panic of the parser into an error.
fn step(reader: &mut LinearReader) -> Option<Result<LinearReadEvent<'_>, McapError>> {
    // Moving the reference in makes the closure `FnOnce`, so the event it returns may
    // keep borrowing the reader.
    let next = move || {
        let reader = reader;
        reader.next_event()
    };
    catch_unwind(AssertUnwindSafe(next)).unwrap_or_else(|_| {
        Some(Err(McapError::DecompressionError(
            "the MCAP parser failed on malformed input".to_owned(),
        )))
    })
}

/// Drives the sans-io readers over a file, handing each record to a visitor.
///
/// Two levels: the outer reader hands over whole top-level records, chunks included;
/// each chunk is then opened by an inner reader that decompresses it completely and
/// checks its CRC before yielding its first record. Seeing chunks whole is what lets
/// the unfinished chunk of a killed writer (whose length field still holds the
/// writer's placeholder, all ones) be told apart from a damaged one.
struct Scanner {
    path: PathBuf,
    source: BufReader<File>,
    outer: LinearReader,
    /// The chunk being read, when chunks are opened.
    inner: Option<LinearReader>,
    open_chunks: bool,
    max_record_bytes: usize,
    /// Bytes handed to the outer reader so far.
    fed: u64,
    /// Message records handed to the visitor (all from chunks whose CRC was checked).
    messages_seen: u64,
    /// The data end record has been read: what follows is the summary section.
    past_data_end: bool,
    done: bool,
}

impl Scanner {
    /// `open_chunks`: read the records inside chunks; without it, passes see only the
    /// file-level records (metadata, attachments) and never decompress anything.
    fn open(path: &Path, options: &ReadOptions, open_chunks: bool) -> Result<Self, ReadError> {
        let file = File::open(path).map_err(|source| ReadError::Open {
            path: path.to_owned(),
            source,
        })?;
        let outer = LinearReader::new_with_options(
            LinearReaderOptions::default()
                .with_emit_chunks(true)
                .with_validate_data_section_crc(true)
                .with_validate_summary_section_crc(true)
                .with_check_finishes_after_end_magic(true)
                .with_record_length_limit(options.max_record_bytes),
        );
        Ok(Scanner {
            path: path.to_owned(),
            source: BufReader::with_capacity(256 * 1024, file),
            outer,
            inner: None,
            open_chunks,
            max_record_bytes: options.max_record_bytes,
            fed: 0,
            messages_seen: 0,
            past_data_end: false,
            done: false,
        })
    }

    /// Runs until `visit` returns an item (`Some(Ok)`), the file ends cleanly (`None`)
    /// or an error is found (`Some(Err)`, after which the scanner yields nothing).
    /// `visit` gets the path, the bytes read so far, and the record's opcode and body.
    fn next_with<T>(
        &mut self,
        mut visit: impl FnMut(&Path, u64, u8, &[u8]) -> Result<Option<T>, ReadError>,
    ) -> Option<Result<T, ReadError>> {
        if self.done {
            return None;
        }
        let result = self.drive(&mut visit);
        if !matches!(result, Some(Ok(_))) {
            self.done = true;
        }
        result
    }

    fn drive<T>(
        &mut self,
        visit: &mut impl FnMut(&Path, u64, u8, &[u8]) -> Result<Option<T>, ReadError>,
    ) -> Option<Result<T, ReadError>> {
        loop {
            if let Some(inner) = &mut self.inner {
                match step(inner) {
                    None => self.inner = None,
                    // The chunk record is complete, so anything wrong inside is damage.
                    Some(Err(err)) => return Some(Err(corrupt(&self.path, self.fed, err))),
                    // Everything of the chunk was handed over: signal its end.
                    Some(Ok(LinearReadEvent::ReadRequest(_))) => {
                        inner.insert(0);
                        inner.notify_read(0);
                    }
                    // Only schemas, channels and messages belong in a chunk.
                    Some(Ok(LinearReadEvent::Record { opcode, data }))
                        if matches!(opcode, op::SCHEMA | op::CHANNEL | op::MESSAGE) =>
                    {
                        if opcode == op::MESSAGE {
                            self.messages_seen += 1;
                        }
                        match visit(&self.path, self.fed, opcode, data) {
                            Ok(Some(item)) => return Some(Ok(item)),
                            Ok(None) => {}
                            Err(err) => return Some(Err(err)),
                        }
                    }
                    Some(Ok(LinearReadEvent::Record { .. })) => {}
                }
                continue;
            }
            let event = match step(&mut self.outer) {
                None => return None,
                Some(Ok(event)) => event,
                Some(Err(err)) => return Some(Err(self.classify(err))),
            };
            match event {
                LinearReadEvent::ReadRequest(need) => {
                    let want = need.clamp(1, READ_BLOCK);
                    match read_retrying(&mut self.source, self.outer.insert(want)) {
                        Ok(read) => {
                            self.outer.notify_read(read);
                            self.fed += read as u64;
                        }
                        Err(source) => {
                            return Some(Err(ReadError::Io {
                                path: self.path.clone(),
                                offset: self.fed,
                                source,
                            }));
                        }
                    }
                }
                LinearReadEvent::Record {
                    opcode: op::CHUNK,
                    data,
                } => {
                    if self.open_chunks {
                        let mut inner = LinearReader::new_with_options(
                            LinearReaderOptions::default()
                                .with_skip_start_magic(true)
                                .with_skip_end_magic(true)
                                .with_validate_chunk_crcs(true)
                                .with_prevalidate_chunk_crcs(true)
                                .with_record_length_limit(self.max_record_bytes),
                        );
                        let record_len = 9 + data.len();
                        let buf = inner.insert(record_len);
                        buf[0] = op::CHUNK;
                        buf[1..9].copy_from_slice(&(data.len() as u64).to_le_bytes());
                        buf[9..record_len].copy_from_slice(data);
                        inner.notify_read(record_len);
                        self.inner = Some(inner);
                    }
                }
                LinearReadEvent::Record { opcode, data } => {
                    self.past_data_end |= opcode == op::DATA_END;
                    if opcode == op::HEADER {
                        match parse(opcode, data) {
                            Ok(Record::Header(header)) if header.profile == PROFILE => {}
                            Ok(Record::Header(header)) => {
                                return Some(Err(ReadError::ForeignProfile {
                                    path: self.path.clone(),
                                    found: header.profile,
                                }));
                            }
                            Ok(_) => {}
                            Err(err) => return Some(Err(corrupt(&self.path, self.fed, err))),
                        }
                    }
                    if opcode == op::MESSAGE {
                        self.messages_seen += 1;
                    }
                    match visit(&self.path, self.fed, opcode, data) {
                        Ok(Some(item)) => return Some(Ok(item)),
                        Ok(None) => {}
                        Err(err) => return Some(Err(err)),
                    }
                }
            }
        }
    }

    /// Errors of the outer reader: a file that ends early, or that ends with the
    /// unfinished chunk of a killed writer, is truncated; anything else is damage.
    fn classify(&self, err: McapError) -> ReadError {
        match err {
            McapError::UnexpectedEof
            | McapError::RecordTooLarge {
                opcode: op::CHUNK,
                len: u64::MAX,
            } => ReadError::Truncated {
                path: self.path.clone(),
                offset: self.fed,
                complete_messages: self.messages_seen,
            },
            McapError::Io(source) => ReadError::Io {
                path: self.path.clone(),
                offset: self.fed,
                source,
            },
            other if self.past_data_end => ReadError::SummaryDamaged {
                path: self.path.clone(),
                offset: self.fed,
                error: other,
            },
            other => corrupt(&self.path, self.fed, other),
        }
    }
}

/// The schemas and channels seen so far by a strict message pass.
#[derive(Default)]
struct Links {
    schemas: HashMap<u16, SchemaKind>,
    channels: HashMap<u16, (String, SchemaKind)>,
    /// Schemas of message types this build does not know (a newer writer's channels):
    /// id → name. Their channels are skipped, not refused.
    unknown_schemas: HashMap<u16, String>,
    /// Channels skipped because of an unknown schema: id → (topic, schema name).
    skipped: BTreeMap<u16, (String, String)>,
    /// The summary section repeats schemas and channels; nothing new comes after the
    /// data end record.
    past_data_end: bool,
    /// Decode only messages of this kind (skip the others undecoded).
    only: Option<SchemaKind>,
    /// The particle count of the last `/geometry` record, and its sequence number: every
    /// frame and checkpoint after it must hold that many particles.
    count: Option<(u64, u32)>,
    /// Without a `/geometry` record (format 1): the first particle message's count,
    /// channel, sequence number and step, which every later one must match.
    first_count: Option<(usize, String, u32, u64)>,
}

impl Links {
    fn visit(
        &mut self,
        path: &Path,
        offset: u64,
        opcode: u8,
        data: &[u8],
    ) -> Result<Option<Message>, ReadError> {
        if self.past_data_end || !matches!(opcode, op::SCHEMA | op::CHANNEL | op::MESSAGE) {
            self.past_data_end |= opcode == op::DATA_END;
            return Ok(None);
        }
        let record = parse(opcode, data).map_err(|source| corrupt(path, offset, source))?;
        match record {
            Record::Schema { header, .. } => {
                if header.id == 0 {
                    return Err(corrupt(path, offset, McapError::InvalidSchemaId));
                }
                let kind = match SchemaKind::from_name(&header.name) {
                    Ok(kind) => kind,
                    // A message type this build does not know, from a newer writer: its
                    // channels are skipped (and reported), so that adding a channel
                    // does not lock older builds out of newer files. A known type in an
                    // unknown version is refused: its data cannot be read as we know it.
                    Err(SchemaNameError::Unknown { .. } | SchemaNameError::Unversioned { .. }) => {
                        self.unknown_schemas.insert(header.id, header.name);
                        return Ok(None);
                    }
                    Err(source) => {
                        return Err(ReadError::Schema {
                            path: path.to_owned(),
                            source,
                        });
                    }
                };
                if header.encoding != SCHEMA_ENCODING {
                    return Err(ReadError::Encoding {
                        path: path.to_owned(),
                        what: "schema",
                        name: header.name,
                        expected: SCHEMA_ENCODING,
                        found: header.encoding,
                    });
                }
                if self
                    .schemas
                    .insert(header.id, kind)
                    .is_some_and(|k| k != kind)
                {
                    let err = McapError::ConflictingSchemas(header.name);
                    return Err(corrupt(path, offset, err));
                }
                Ok(None)
            }
            Record::Channel(channel) => {
                if channel.schema_id == 0 {
                    return Err(ReadError::ChannelWithoutSchema {
                        path: path.to_owned(),
                        channel: channel.topic,
                    });
                }
                if let Some(schema) = self.unknown_schemas.get(&channel.schema_id) {
                    self.skipped
                        .insert(channel.id, (channel.topic, schema.clone()));
                    return Ok(None);
                }
                let Some(&kind) = self.schemas.get(&channel.schema_id) else {
                    let err = McapError::UnknownSchema(channel.topic, channel.schema_id);
                    return Err(corrupt(path, offset, err));
                };
                if channel.message_encoding != MESSAGE_ENCODING {
                    return Err(ReadError::Encoding {
                        path: path.to_owned(),
                        what: "channel",
                        name: channel.topic,
                        expected: MESSAGE_ENCODING,
                        found: channel.message_encoding,
                    });
                }
                if channel.topic != kind.channel() {
                    return Err(ReadError::WrongChannel {
                        path: path.to_owned(),
                        channel: channel.topic,
                        schema: kind,
                    });
                }
                let entry = (channel.topic, kind);
                if let Some(previous) = self.channels.insert(channel.id, entry.clone())
                    && previous != entry
                {
                    let err = McapError::ConflictingChannels(entry.0);
                    return Err(corrupt(path, offset, err));
                }
                Ok(None)
            }
            Record::Message { header, data } => {
                if self.skipped.contains_key(&header.channel_id) {
                    return Ok(None);
                }
                let Some((topic, kind)) = self.channels.get(&header.channel_id) else {
                    let err = McapError::UnknownChannel(header.sequence, header.channel_id);
                    return Err(corrupt(path, offset, err));
                };
                if self.only.is_some_and(|only| only != *kind) {
                    return Ok(None);
                }
                let message =
                    Message::decode(*kind, &data).map_err(|source| ReadError::Decode {
                        path: path.to_owned(),
                        channel: topic.clone(),
                        schema: *kind,
                        sequence: header.sequence,
                        log_time: header.log_time,
                        source,
                    })?;
                message.check_shape().map_err(|source| ReadError::Shape {
                    path: path.to_owned(),
                    channel: topic.clone(),
                    schema: *kind,
                    sequence: header.sequence,
                    source,
                })?;
                let particles = match &message {
                    Message::Geometry(g) => {
                        self.count = Some((g.count, header.sequence));
                        None
                    }
                    Message::Frame32(f) => Some((f.ids.len(), f.step)),
                    Message::Frame64(f) => Some((f.ids.len(), f.step)),
                    Message::Checkpoint(c) => Some((c.ids.len(), c.step)),
                    _ => None,
                };
                if let (Some((found, step)), Some((count, geometry_sequence))) =
                    (particles, self.count)
                    && found as u64 != count
                {
                    return Err(ReadError::CountMismatch {
                        path: path.to_owned(),
                        geometry_sequence,
                        count,
                        channel: topic.clone(),
                        sequence: header.sequence,
                        step,
                        found,
                    });
                }
                if let (Some((found, step)), None) = (particles, self.count) {
                    match &self.first_count {
                        None => {
                            self.first_count = Some((found, topic.clone(), header.sequence, step))
                        }
                        Some((first, first_channel, first_sequence, first_step))
                            if *first != found =>
                        {
                            return Err(ReadError::CountChange {
                                path: path.to_owned(),
                                first_channel: first_channel.clone(),
                                first_sequence: *first_sequence,
                                first_step: *first_step,
                                first: *first,
                                channel: topic.clone(),
                                sequence: header.sequence,
                                step,
                                found,
                            });
                        }
                        Some(_) => {}
                    }
                }
                Ok(Some(message))
            }
            _ => Ok(None),
        }
    }
}

/// Counts of a summary scan; lenient about schemas, which it only reports.
#[derive(Default)]
struct Tally {
    schemas: HashMap<u16, String>,
    /// Channel id → (topic, schema name).
    channels: HashMap<u16, (String, String)>,
    counts: HashMap<u16, u64>,
    span: Option<(u64, u64)>,
    metadata_names: Vec<String>,
    attachment_names: Vec<String>,
    past_data_end: bool,
}

/// An item type that cannot exist: the summary scan yields nothing, it only counts.
enum Never {}

impl Tally {
    fn visit(&mut self, opcode: u8, data: &[u8]) -> Result<Option<Never>, McapError> {
        if self.past_data_end {
            return Ok(None);
        }
        match opcode {
            op::DATA_END => self.past_data_end = true,
            op::SCHEMA | op::CHANNEL | op::MESSAGE | op::METADATA | op::ATTACHMENT => {
                match parse(opcode, data)? {
                    Record::Schema { header, .. } => {
                        self.schemas.insert(header.id, header.name);
                    }
                    Record::Channel(channel) => {
                        let schema = self
                            .schemas
                            .get(&channel.schema_id)
                            .cloned()
                            .unwrap_or_default();
                        self.channels.insert(channel.id, (channel.topic, schema));
                    }
                    Record::Message { header, .. } => {
                        *self.counts.entry(header.channel_id).or_default() += 1;
                        let t = header.log_time;
                        self.span = Some(match self.span {
                            None => (t, t),
                            Some((start, end)) => (start.min(t), end.max(t)),
                        });
                    }
                    Record::Metadata(metadata) => self.metadata_names.push(metadata.name),
                    Record::Attachment { header, .. } => self.attachment_names.push(header.name),
                    _ => {}
                }
            }
            _ => {}
        }
        Ok(None)
    }

    fn into_summary(self, truncated_at: Option<u64>) -> ArchiveSummary {
        let mut channels: BTreeMap<String, ChannelSummary> = BTreeMap::new();
        for (id, (topic, schema)) in &self.channels {
            channels.insert(
                topic.clone(),
                ChannelSummary {
                    schema: schema.clone(),
                    message_count: self.counts.get(id).copied().unwrap_or(0),
                },
            );
        }
        ArchiveSummary {
            finished_cleanly: truncated_at.is_none(),
            damaged_summary: false,
            truncated_at,
            channels,
            message_count: self.counts.values().sum(),
            time_span_ns: self.span,
            metadata_names: self.metadata_names,
            attachment_names: self.attachment_names,
        }
    }
}
