//! Archives written by `ArchiveWriter` read back through `ArchiveReader`: complete files,
//! files cut at any byte (a killed run), files with flipped bytes, foreign files and
//! files from a future format version.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::io::{Cursor, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

use proptest::prelude::*;
use schemas::write::ON_DEMAND;
use schemas::*;

/// A directory under the system temp dir, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new() -> Self {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let dir = std::env::temp_dir().join(format!(
            "schemas-archive-{}-{}-{nanos}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }

    fn file(&self, name: &str, bytes: &[u8]) -> PathBuf {
        let path = self.0.join(name);
        std::fs::write(&path, bytes).unwrap();
        path
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        // Best effort: a leftover temp dir is harmless.
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn run_metadata(precision: FramePrecision) -> RunMetadata {
    RunMetadata {
        format_version: FORMAT_VERSION,
        tool: "simulate".into(),
        tool_version: "0.1.0-test".into(),
        seed: 0xDEAD_BEEF_0123_4567,
        start_time: "2024-05-01T12:00:00Z".into(),
        units: "SI (m, s, kg)".into(),
        scene_json: r#"{"particles": 5, "gamma": [1.5, 2.5]}"#.into(),
        frame_precision: precision.as_str().into(),
    }
}

const SCENE: &str = "# test scene\n[particles]\ncount = 5\n";

/// A small run: frames, plate samples, events, diagnostics and a checkpoint, in time
/// order, with the frames in the given precision.
fn sample_messages(precision: FramePrecision) -> Vec<Message> {
    let n = 5;
    let mut messages = vec![Message::Event(ProtocolEvent {
        time: 0.0,
        step: 0,
        kind: EventKind::RunStarted.code(),
        stage: 0,
        gamma: 1.5,
        detail: "fresh start".into(),
    })];
    for k in 0..12u64 {
        let time = k as f64 * 0.01;
        for j in 0..2u64 {
            let t = time + j as f64 * 0.005;
            messages.push(Message::Plate(PlateSample {
                time: t,
                step: 100 * k + 50 * j,
                position: 1e-4 * (t * 300.0).sin(),
                velocity: 3e-2 * (t * 300.0).cos(),
                acceleration: -9.0 * (t * 300.0).sin(),
                gamma: 1.5,
            }));
        }
        let value = |i: usize| (k as f64) + i as f64 * 0.001 - 0.0025;
        let ids: Vec<u32> = (0..n as u32).collect();
        messages.push(match precision {
            FramePrecision::F32 => Message::Frame32(ParticleFrame {
                time,
                step: 100 * k,
                drive_phase: (time * 300.0) % std::f64::consts::TAU,
                gamma: 1.5,
                plate_z: 1e-4 * (time * 300.0).sin(),
                ids,
                position: (0..3 * n).map(|i| value(i) as f32).collect(),
                velocity: (0..3 * n).map(|i| -value(i) as f32).collect(),
                spin: (0..3 * n).map(|i| value(i + 7) as f32).collect(),
            }),
            FramePrecision::F64 => Message::Frame64(ParticleFrame {
                time,
                step: 100 * k,
                drive_phase: (time * 300.0) % std::f64::consts::TAU,
                gamma: 1.5,
                plate_z: 1e-4 * (time * 300.0).sin(),
                ids,
                position: (0..3 * n).map(value).collect(),
                velocity: (0..3 * n).map(|i| -value(i)).collect(),
                spin: Vec::new(),
            }),
        });
        if k % 4 == 3 {
            let d = decode::<Diagnostics>(&[0u8; 136]).unwrap();
            messages.push(Message::Diagnostics(Diagnostics {
                time,
                step: 100 * k,
                gamma: 1.5,
                kinetic_xy: k as f64,
                max_overlap: 0.01,
                ..d
            }));
        }
    }
    messages.push(Message::Event(ProtocolEvent {
        time: 0.06,
        step: 600,
        kind: EventKind::GammaChanged.code(),
        stage: 1,
        gamma: 2.5,
        detail: "Γ → 2.5".into(),
    }));
    messages.push(Message::Checkpoint(Checkpoint {
        time: 0.11,
        step: 1100,
        ids: (0..n as u32).collect(),
        position: (0..3 * n).map(|i| i as f64 * 0.5).collect(),
        velocity: vec![0.25; 3 * n],
        spin: vec![-1.0; 3 * n],
        force: vec![1e-3; 3 * n],
        torque: vec![2e-6; 3 * n],
        protocol_state: r#"{"stage":1,"frames":12}"#.into(),
    }));
    messages
}

/// Messages per chunk in [`flushed_archive`].
const PER_CHUNK: usize = 4;

/// Writes `messages` into memory, closing a chunk after every `per_chunk` messages.
fn write_archive(precision: FramePrecision, messages: &[Message], per_chunk: usize) -> Vec<u8> {
    let options = WriterOptions::new();
    let mut writer = ArchiveWriter::new(
        Cursor::new(Vec::new()),
        &options,
        &run_metadata(precision),
        SCENE,
    )
    .unwrap();
    for (i, message) in messages.iter().enumerate() {
        writer.write_message(message).unwrap();
        if (i + 1) % per_chunk == 0 {
            writer.flush().unwrap();
        }
    }
    writer.finish().unwrap().into_inner()
}

/// The sample f32 run, flushed every [`PER_CHUNK`] messages.
fn flushed_archive() -> &'static (Vec<Message>, Vec<u8>) {
    static ARCHIVE: OnceLock<(Vec<Message>, Vec<u8>)> = OnceLock::new();
    ARCHIVE.get_or_init(|| {
        let messages = sample_messages(FramePrecision::F32);
        let bytes = write_archive(FramePrecision::F32, &messages, PER_CHUNK);
        (messages, bytes)
    })
}

/// End offsets of the chunks of a complete archive, in file order.
fn chunk_ends(bytes: &[u8]) -> Vec<u64> {
    let summary = mcap::Summary::read(bytes).unwrap().unwrap();
    let mut ends: Vec<u64> = summary
        .chunk_indexes
        .iter()
        .map(|index| index.chunk_start_offset + index.chunk_length)
        .collect();
    ends.sort_unstable();
    ends
}

/// Reads every item of a pass: the messages, then the error that ended it, if any.
fn read_all(path: &Path) -> (Vec<Message>, Option<ReadError>) {
    let mut messages = Vec::new();
    let mut items = ArchiveReader::open(path).unwrap().messages().unwrap();
    for item in items.by_ref() {
        match item {
            Ok(message) => messages.push(message),
            Err(err) => {
                assert!(items.next().is_none(), "the pass goes on after {err}");
                return (messages, Some(err));
            }
        }
    }
    (messages, None)
}

#[test]
fn complete_archive_reads_back() {
    for precision in [FramePrecision::F32, FramePrecision::F64] {
        let dir = TempDir::new();
        let path = dir.0.join("run.mcap");
        let messages = sample_messages(precision);
        let options = WriterOptions::new().chunk_size(2048);
        let run = run_metadata(precision);
        let mut writer = ArchiveWriter::create(&path, &options, &run, SCENE).unwrap();
        for message in &messages {
            writer.write_message(message).unwrap();
        }
        writer.finish().unwrap();

        let (read, err) = read_all(&path);
        assert!(err.is_none(), "{err:?}");
        assert_eq!(read, messages);

        let reader = ArchiveReader::open(&path).unwrap();
        assert_eq!(reader.run_metadata().unwrap(), run);
        assert_eq!(reader.scene().unwrap().as_deref(), Some(SCENE));

        let summary = reader.summary().unwrap();
        assert!(summary.is_finished_cleanly());
        assert_eq!(summary.truncated_at, None);
        assert_eq!(summary.message_count, messages.len() as u64);
        let count = |kind: SchemaKind| messages.iter().filter(|m| m.kind() == kind).count() as u64;
        let frame_kind = match precision {
            FramePrecision::F32 => SchemaKind::ParticleFrame32,
            FramePrecision::F64 => SchemaKind::ParticleFrame64,
        };
        assert_eq!(summary.message_count(CHANNEL_PARTICLES), count(frame_kind));
        assert_eq!(summary.message_count(CHANNEL_PLATE), 24);
        assert_eq!(summary.message_count(CHANNEL_EVENTS), 2);
        assert_eq!(summary.message_count(CHANNEL_DIAGNOSTICS), 3);
        assert_eq!(summary.message_count(CHANNEL_CHECKPOINT), 1);
        assert_eq!(
            summary.channels[CHANNEL_PARTICLES].schema,
            frame_kind.name()
        );
        // Every channel is registered, but only one of the two frame precisions, and
        // the on-demand ones only when a message of theirs was written.
        let unwritten_on_demand = ON_DEMAND.iter().filter(|&&k| count(k) == 0).count();
        assert_eq!(
            summary.channels.len(),
            SchemaKind::COUNT - 1 - unwritten_on_demand
        );
        assert_eq!(summary.time_span_ns, Some((0, 115_000_000)));
        assert_eq!(
            summary.metadata_names,
            vec![METADATA_RUN.to_owned(), METADATA_ARCHIVE.to_owned()]
        );
        assert_eq!(summary.attachment_names, vec![ATTACHMENT_SCENE.to_owned()]);
    }
}

#[test]
fn file_level_records_precede_the_first_chunk() {
    let (_, bytes) = flushed_archive();
    let summary = mcap::Summary::read(bytes).unwrap().unwrap();
    let first_chunk = summary
        .chunk_indexes
        .iter()
        .map(|index| index.chunk_start_offset)
        .min()
        .unwrap();
    assert!(
        summary
            .metadata_indexes
            .iter()
            .all(|i| i.offset < first_chunk)
    );
    assert!(
        summary
            .attachment_indexes
            .iter()
            .all(|i| i.offset < first_chunk)
    );
    // Every chunk is zstd-compressed and holds messages.
    assert!(
        summary
            .chunk_indexes
            .iter()
            .all(|i| i.compression == "zstd")
    );
    let messages: u64 = summary.stats.unwrap().message_count;
    assert_eq!(
        chunk_ends(bytes).len() as u64,
        messages.div_ceil(PER_CHUNK as u64)
    );
}

#[test]
fn records_carry_the_documented_envelope() {
    let (messages, bytes) = flushed_archive();
    let header = mcap::read::LinearReader::new(bytes)
        .unwrap()
        .find_map(|record| match record.unwrap() {
            mcap::records::Record::Header(header) => Some(header),
            _ => None,
        })
        .unwrap();
    assert_eq!(header.profile, PROFILE);
    let mut next_sequence: BTreeMap<String, u32> = BTreeMap::new();
    let stream =
        mcap::MessageStream::new_with_options(bytes, mcap::read::Options::ValidateChunkCrcs.into())
            .unwrap();
    for (raw, message) in stream.zip(messages) {
        let raw = raw.unwrap();
        let nanos = (message.time() * 1e9).round() as u64;
        assert_eq!((raw.log_time, raw.publish_time), (nanos, nanos));
        let schema = raw.channel.schema.as_ref().unwrap();
        assert_eq!(schema.name, message.kind().name());
        assert_eq!(schema.encoding, SCHEMA_ENCODING);
        assert_eq!(schema.data.as_ref(), message.kind().text().as_bytes());
        assert_eq!(raw.channel.topic, message.kind().channel());
        assert_eq!(raw.channel.message_encoding, MESSAGE_ENCODING);
        let sequence = next_sequence.entry(raw.channel.topic.clone()).or_default();
        assert_eq!(raw.sequence, *sequence, "{}", raw.channel.topic);
        *sequence += 1;
        assert_eq!(raw.data.as_ref(), message.encode().unwrap());
    }
}

/// A sink shared with the test, so the bytes can be looked at while the writer still
/// holds it, as after a SIGKILL.
#[derive(Clone, Default)]
struct SharedSink(Rc<RefCell<Cursor<Vec<u8>>>>);

impl Write for SharedSink {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.borrow_mut().write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Seek for SharedSink {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.0.borrow_mut().seek(pos)
    }
}

#[test]
fn a_killed_writer_loses_only_the_open_chunk() {
    let messages = sample_messages(FramePrecision::F32);
    let sink = SharedSink::default();
    let options = WriterOptions::new();
    let run = run_metadata(FramePrecision::F32);
    let mut writer = ArchiveWriter::new(sink.clone(), &options, &run, SCENE).unwrap();
    let flushed = 10;
    for message in &messages[..flushed] {
        writer.write_message(message).unwrap();
    }
    writer.flush().unwrap();
    for message in &messages[flushed..flushed + 5] {
        writer.write_message(message).unwrap();
    }
    // The process dies here: the file holds what reached the sink.
    let snapshot = sink.0.borrow().get_ref().clone();
    std::mem::forget(writer);

    let dir = TempDir::new();
    let path = dir.file("killed.mcap", &snapshot);
    let (read, err) = read_all(&path);
    assert_eq!(read, messages[..flushed]);
    let stopped_at = match err {
        Some(ReadError::Truncated {
            complete_messages,
            offset,
            ..
        }) => {
            assert_eq!(complete_messages, flushed as u64);
            assert!(offset <= snapshot.len() as u64);
            offset
        }
        other => panic!("expected Truncated, got {other:?}"),
    };
    let reader = ArchiveReader::open(&path).unwrap();
    assert_eq!(reader.run_metadata().unwrap(), run);
    let summary = reader.summary().unwrap();
    assert!(!summary.is_finished_cleanly());
    assert_eq!(summary.truncated_at, Some(stopped_at));
    assert_eq!(summary.message_count, flushed as u64);
}

/// Checks a file cut after `cut` bytes: exactly the messages of the complete chunks,
/// then exactly one `Truncated`; the other passes do not panic either.
fn check_cut(cut: usize) {
    let (messages, bytes) = flushed_archive();
    let complete_chunks = chunk_ends(bytes)
        .iter()
        .filter(|&&end| end <= cut as u64)
        .count();
    let expected = (complete_chunks * PER_CHUNK).min(messages.len());
    let dir = TempDir::new();
    let path = dir.file("cut.mcap", &bytes[..cut]);
    let (read, err) = read_all(&path);
    assert_eq!(read.len(), expected, "cut at {cut} of {}", bytes.len());
    assert_eq!(read, messages[..expected]);
    match &err {
        Some(ReadError::Truncated {
            offset,
            complete_messages,
            path: named,
        }) => {
            assert_eq!(*offset, cut as u64);
            assert_eq!(*complete_messages, expected as u64);
            assert_eq!(named, &path);
            let text = err.as_ref().unwrap().to_string();
            assert!(
                text.contains("cut.mcap") && text.contains("truncated"),
                "{text}"
            );
        }
        other => panic!("cut at {cut}: expected Truncated, got {other:?}"),
    }
    let reader = ArchiveReader::open(&path).unwrap();
    let summary = reader.summary().unwrap();
    assert!(!summary.is_finished_cleanly());
    assert_eq!(summary.truncated_at, Some(cut as u64));
    assert_eq!(summary.message_count, expected as u64);
    match reader.run_metadata() {
        Ok(run) => assert_eq!(run, run_metadata(FramePrecision::F32)),
        Err(ReadError::Truncated { .. }) => {}
        Err(other) => panic!("cut at {cut}: metadata: {other}"),
    }
    match reader.scene() {
        Ok(scene) => assert_eq!(scene.as_deref(), Some(SCENE)),
        Err(ReadError::Truncated { .. }) => {}
        Err(other) => panic!("cut at {cut}: scene: {other}"),
    }
}

#[test]
fn cuts_at_chunk_boundaries_and_record_edges() {
    let (_, bytes) = flushed_archive();
    let mut cuts = vec![0, 1, 7, 8, 9, 20, bytes.len() - 1, bytes.len() - 8];
    for end in chunk_ends(bytes) {
        let end = end as usize;
        cuts.extend([end - 1, end, end + 1]);
    }
    for cut in cuts {
        check_cut(cut);
    }
}

proptest! {
    #[test]
    fn any_cut_yields_the_complete_chunks_then_one_truncated(cut in any::<prop::sample::Index>()) {
        let (_, bytes) = flushed_archive();
        check_cut(cut.index(bytes.len()));
    }

    /// A flipped byte never panics, never invents or alters a message, and is always
    /// reported. (A flip in the framing between chunks can make a chunk unreadable
    /// without the parser noticing at once; the data-section CRC then fails at the end
    /// of the pass, so the messages read are a subsequence of the true ones.)
    #[test]
    fn flipped_bytes_are_reported_and_never_alter_a_message(
        at in any::<prop::sample::Index>(),
        mask in 1u8..=255,
    ) {
        let (messages, bytes) = flushed_archive();
        let mut damaged = bytes.clone();
        let at = at.index(damaged.len());
        damaged[at] ^= mask;
        let dir = TempDir::new();
        let path = dir.file("flipped.mcap", &damaged);
        let Ok(reader) = ArchiveReader::open(&path) else {
            prop_assert!(at < 8, "only a damaged magic is refused at open (byte {})", at);
            return Ok(());
        };
        let (read, err) = read_all(&path);
        prop_assert!(err.is_some(), "flip at byte {} went unnoticed", at);
        let mut rest = messages.iter();
        for message in &read {
            prop_assert!(
                rest.any(|m| m == message),
                "flip at byte {} yields a message not in the file: {:?}", at, message
            );
        }
        let _ = reader.run_metadata();
        let _ = reader.scene();
        let _ = reader.summary();
    }
}

#[test]
fn foreign_files_are_refused_by_name() {
    let dir = TempDir::new();
    let path = dir.file("notes.mcap", b"these are not the bytes you are looking for");
    let err = ArchiveReader::open(&path).unwrap_err();
    assert!(matches!(err, ReadError::NotMcap { .. }), "{err:?}");
    let text = err.to_string();
    assert!(
        text.contains("notes.mcap") && text.contains("74 68 65 73"),
        "{text}"
    );

    let missing = dir.0.join("missing.mcap");
    let err = ArchiveReader::open(&missing).unwrap_err();
    assert!(matches!(err, ReadError::Open { .. }));
    assert!(err.to_string().contains("missing.mcap"));
}

/// Writes an MCAP file by hand: one schema and channel, one message.
fn handmade(profile: &str, schema: &str, schema_encoding: &str, message_encoding: &str) -> Vec<u8> {
    let mut writer = mcap::WriteOptions::new()
        .profile(profile)
        .create(Cursor::new(Vec::new()))
        .unwrap();
    let schema_id = writer
        .add_schema(schema, schema_encoding, b"layout")
        .unwrap();
    let channel = writer
        .add_channel(schema_id, CHANNEL_PLATE, message_encoding, &BTreeMap::new())
        .unwrap();
    let sample = PlateSample {
        time: 1.0,
        step: 10,
        position: 0.0,
        velocity: 0.0,
        acceleration: 0.0,
        gamma: 1.0,
    };
    writer
        .write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: channel,
                sequence: 0,
                log_time: 1_000_000_000,
                publish_time: 1_000_000_000,
            },
            &encode(&sample).unwrap(),
        )
        .unwrap();
    writer.finish().unwrap();
    writer.into_inner().into_inner()
}

fn first_item(bytes: &[u8]) -> Result<Message, ReadError> {
    let dir = TempDir::new();
    let path = dir.file("handmade.mcap", bytes);
    let reader = ArchiveReader::open(&path).unwrap();
    let mut items = reader.messages().unwrap();
    let first = items.next().expect("one item");
    if first.is_err() {
        assert!(items.next().is_none());
    }
    first
}

#[test]
fn handmade_file_with_our_conventions_is_read() {
    let bytes = handmade(PROFILE, SCHEMA_PLATE, SCHEMA_ENCODING, MESSAGE_ENCODING);
    assert!(matches!(first_item(&bytes), Ok(Message::Plate(p)) if p.step == 10));
}

#[test]
fn unknown_schema_version_is_refused_listing_known_versions() {
    let bytes = handmade(
        PROFILE,
        "vlayer.PlateSample/v2",
        SCHEMA_ENCODING,
        MESSAGE_ENCODING,
    );
    let err = first_item(&bytes).unwrap_err();
    assert!(
        matches!(&err, ReadError::Schema { source: SchemaNameError::UnsupportedVersion { found, .. }, .. } if found == "v2"),
        "{err:?}"
    );
    let text = err.to_string();
    assert!(
        text.contains("vlayer.PlateSample/v2") && text.contains("reads only v1"),
        "{text}"
    );
}

/// A file with our plate channel and a channel of a message type this build does not
/// know (as a newer writer might add), each with one message.
fn with_unknown_channel(unknown_schema: &str) -> Vec<u8> {
    let mut writer = mcap::WriteOptions::new()
        .profile(PROFILE)
        .create(Cursor::new(Vec::new()))
        .unwrap();
    let unknown = writer
        .add_schema(unknown_schema, "application/x-future", b"layout")
        .unwrap();
    let future = writer
        .add_channel(unknown, "/future", "future-encoding", &BTreeMap::new())
        .unwrap();
    let plate_schema = writer
        .add_schema(SCHEMA_PLATE, SCHEMA_ENCODING, b"layout")
        .unwrap();
    let plate = writer
        .add_channel(
            plate_schema,
            CHANNEL_PLATE,
            MESSAGE_ENCODING,
            &BTreeMap::new(),
        )
        .unwrap();
    let header = |channel_id, t: u64| mcap::records::MessageHeader {
        channel_id,
        sequence: 0,
        log_time: t,
        publish_time: t,
    };
    writer
        .write_to_known_channel(&header(future, 500_000_000), b"not ours to read")
        .unwrap();
    let sample = PlateSample {
        time: 1.0,
        step: 10,
        position: 0.0,
        velocity: 0.0,
        acceleration: 0.0,
        gamma: 1.0,
    };
    writer
        .write_to_known_channel(&header(plate, 1_000_000_000), &encode(&sample).unwrap())
        .unwrap();
    writer.finish().unwrap();
    writer.into_inner().into_inner()
}

#[test]
fn channels_of_unknown_message_types_are_skipped_and_reported() {
    for schema in ["vlayer.Spaceship/v1", "vendor.Extra"] {
        let dir = TempDir::new();
        let path = dir.file("newer.mcap", &with_unknown_channel(schema));
        let reader = ArchiveReader::open(&path).unwrap();
        let mut messages = reader.messages().unwrap();
        let read: Vec<Message> = messages.by_ref().map(|m| m.unwrap()).collect();
        assert!(
            matches!(read.as_slice(), [Message::Plate(p)] if p.step == 10),
            "{read:?}"
        );
        assert_eq!(
            messages.skipped_channels(),
            vec![("/future".to_owned(), schema.to_owned())]
        );
    }
}

#[test]
fn foreign_mcap_files_are_refused() {
    let bytes = handmade("ros2", SCHEMA_PLATE, SCHEMA_ENCODING, MESSAGE_ENCODING);
    let err = first_item(&bytes).unwrap_err();
    assert!(
        matches!(&err, ReadError::ForeignProfile { found, .. } if found == "ros2"),
        "{err:?}"
    );
    assert!(err.to_string().contains("handmade.mcap"), "{err}");

    let bytes = handmade(PROFILE, SCHEMA_PLATE, "ros2msg", MESSAGE_ENCODING);
    let err = first_item(&bytes).unwrap_err();
    assert!(
        matches!(&err, ReadError::Encoding { what: "schema", .. }),
        "{err:?}"
    );

    let bytes = handmade(PROFILE, SCHEMA_PLATE, SCHEMA_ENCODING, "cdr");
    let err = first_item(&bytes).unwrap_err();
    assert!(
        matches!(&err, ReadError::Encoding { what: "channel", found, .. } if found == "cdr"),
        "{err:?}"
    );

    let bytes = handmade(
        PROFILE,
        SCHEMA_DIAGNOSTICS,
        SCHEMA_ENCODING,
        MESSAGE_ENCODING,
    );
    let err = first_item(&bytes).unwrap_err();
    assert!(matches!(&err, ReadError::WrongChannel { .. }), "{err:?}");
}

#[test]
fn future_run_metadata_is_refused() {
    let mut writer = mcap::WriteOptions::new()
        .profile(PROFILE)
        .create(Cursor::new(Vec::new()))
        .unwrap();
    let mut record = run_metadata(FramePrecision::F32).to_record();
    record.insert("format_version".into(), "2".into());
    writer
        .write_metadata(&mcap::records::Metadata {
            name: METADATA_RUN.into(),
            metadata: record,
        })
        .unwrap();
    writer.finish().unwrap();
    let bytes = writer.into_inner().into_inner();
    let dir = TempDir::new();
    let path = dir.file("future.mcap", &bytes);
    let err = ArchiveReader::open(&path)
        .unwrap()
        .run_metadata()
        .unwrap_err();
    assert!(
        matches!(
            &err,
            ReadError::Metadata {
                source: MetadataError::UnsupportedVersion { found: 2, .. },
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("v1"), "{err}");

    let bytes = handmade(PROFILE, SCHEMA_PLATE, SCHEMA_ENCODING, MESSAGE_ENCODING);
    let path = dir.file("bare.mcap", &bytes);
    let reader = ArchiveReader::open(&path).unwrap();
    assert!(matches!(
        reader.run_metadata(),
        Err(ReadError::MissingMetadata { .. })
    ));
    assert_eq!(reader.scene().unwrap(), None);
}

#[test]
fn writer_refuses_inconsistent_input() {
    let options = WriterOptions::new();
    let sink = || Cursor::new(Vec::new());
    let mut run = run_metadata(FramePrecision::F32);
    run.format_version = 2;
    assert!(matches!(
        ArchiveWriter::new(sink(), &options, &run, SCENE),
        Err(WriteError::FormatVersion {
            expected: 1,
            found: 2
        })
    ));
    run = run_metadata(FramePrecision::F32);
    run.frame_precision = "half".into();
    assert!(matches!(
        ArchiveWriter::new(sink(), &options, &run, SCENE),
        Err(WriteError::Metadata(MetadataError::BadPrecision { .. }))
    ));

    let run = run_metadata(FramePrecision::F32);
    let mut writer = ArchiveWriter::new(sink(), &options, &run, SCENE).unwrap();
    let Message::Frame64(frame64) = sample_messages(FramePrecision::F64)
        .into_iter()
        .find(|m| m.kind() == SchemaKind::ParticleFrame64)
        .unwrap()
    else {
        unreachable!()
    };
    assert!(matches!(
        writer.write_frame64(&frame64),
        Err(WriteError::PrecisionMismatch {
            declared: FramePrecision::F32,
            written: FramePrecision::F64
        })
    ));
    let Some(Message::Frame32(mut frame)) = sample_messages(FramePrecision::F32)
        .into_iter()
        .find(|m| m.kind() == SchemaKind::ParticleFrame32)
    else {
        unreachable!()
    };
    frame.velocity.pop();
    let err = writer.write_frame32(&frame).unwrap_err();
    assert!(matches!(&err, WriteError::Shape { .. }), "{err:?}");
    assert!(err.to_string().contains("velocity"), "{err}");

    for time in [-1.0, f64::NAN, f64::INFINITY, 1e12] {
        let sample = PlateSample {
            time,
            step: 0,
            position: 0.0,
            velocity: 0.0,
            acceleration: 0.0,
            gamma: 0.0,
        };
        assert!(
            matches!(writer.write_plate(&sample), Err(WriteError::BadTime { .. })),
            "time {time}"
        );
    }
    // The refused messages left nothing behind: the archive still finishes cleanly.
    let bytes = writer.finish().unwrap().into_inner();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert_eq!(summary.stats.unwrap().message_count, 0);
}

#[test]
fn writer_options_defaults_are_documented() {
    let options = WriterOptions::default();
    assert_eq!(options.get_chunk_size(), 1 << 20);
    assert_eq!(options.get_compression(), ChunkCompression::Zstd);
    assert_eq!(options.get_compression_level(), 0);
    assert_eq!(options.get_compression_threads(), 0);
    assert_eq!(
        ReadOptions::default().get_max_record_bytes(),
        ReadOptions::DEFAULT_MAX_RECORD_BYTES
    );
}

#[test]
fn uncompressed_archives_read_back() {
    let messages = sample_messages(FramePrecision::F64);
    let options = WriterOptions::new().compression(ChunkCompression::None);
    let mut writer = ArchiveWriter::new(
        Cursor::new(Vec::new()),
        &options,
        &run_metadata(FramePrecision::F64),
        SCENE,
    )
    .unwrap();
    for message in &messages {
        writer.write_message(message).unwrap();
    }
    let bytes = writer.finish().unwrap().into_inner();
    let dir = TempDir::new();
    let path = dir.file("plain.mcap", &bytes);
    let (read, err) = read_all(&path);
    assert!(err.is_none(), "{err:?}");
    assert_eq!(read, messages);
}

#[test]
fn messages_that_would_overflow_a_readable_chunk_are_refused() {
    // With chunks as large as the readers' record limit, no message fits beside one.
    let options = WriterOptions::new().chunk_size(ReadOptions::DEFAULT_MAX_RECORD_BYTES as u64);
    let run = run_metadata(FramePrecision::F32);
    let mut writer = ArchiveWriter::new(Cursor::new(Vec::new()), &options, &run, SCENE).unwrap();
    let sample = PlateSample {
        time: 0.0,
        step: 0,
        position: 0.0,
        velocity: 0.0,
        acceleration: 0.0,
        gamma: 1.0,
    };
    let err = writer.write_plate(&sample).unwrap_err();
    assert!(
        matches!(
            err,
            WriteError::MessageTooLarge {
                bytes: 48,
                limit: 0,
                ..
            }
        ),
        "{err:?}"
    );
    writer.finish().unwrap();
}

#[test]
fn readers_can_move_to_another_thread() {
    fn assert_send<T: Send>() {}
    assert_send::<ArchiveReader>();
    assert_send::<Messages>();
    assert_send::<ReadError>();
    assert_send::<WriteError>();
}

/// Issue 37: a `/geometry` record whose particle count is not the frames' is refused
/// by every pass that reads a frame, and by [`ArchiveReader::geometry`], naming the file,
/// the record and both counts; a file cut before its first frame still gives its record.
#[test]
fn a_geometry_record_of_another_count_than_the_frames_is_refused() {
    let dir = TempDir::new();
    let geometry = |count: u64| {
        let values = GeometryValues {
            time: 0.0,
            step: 0,
            count,
            diameter: 1e-3,
            mass: 1e-6,
            gap: 1.8e-3,
            packing_fraction: 0.5,
            gravity: 9.81,
            frequency: 50.0,
            drive_phase: 0.0,
            frame_phase: 0.0,
            frame_every_periods: 1,
            units: "SI".into(),
        };
        let boundary = geometry::Boundary::Periodic { lx: 0.01, ly: 0.01 };
        let protocol = geometry::ProtocolSummary::Fixed {
            gamma: 1.5,
            duration: 1.0,
        };
        Message::Geometry(Geometry::new(values, boundary, protocol, vec![1.5]))
    };
    let frames_hold = 5;
    for count in [frames_hold, 200, 1 << 40] {
        let mut messages = vec![geometry(count)];
        messages.extend(sample_messages(FramePrecision::F32));
        let bytes = write_archive(FramePrecision::F32, &messages, 1);
        let path = dir.file("counted.mcap", &bytes);
        let reader = ArchiveReader::open(&path).unwrap();
        let (read, err) = read_all(&path);
        if count == frames_hold {
            assert_eq!(
                (read.len(), err.map(|e| e.to_string())),
                (messages.len(), None)
            );
            assert!(reader.geometry().unwrap().is_some());
            continue;
        }
        let names_both = |text: &str| {
            text.contains("counted.mcap")
                && text.contains("channel `/geometry`")
                && text.contains(&format!("count = {count}"))
                && text.contains(&format!("holds {frames_hold} particles"))
        };
        let err = err.expect("refused").to_string();
        assert!(names_both(&err), "{err}");
        // Refused at the first frame: the geometry, the event and two plate samples
        // before it were read.
        assert_eq!(read.len(), 4, "{err}");
        let err = reader.geometry().unwrap_err().to_string();
        assert!(names_both(&err), "{err}");
        // Cut before the first frame (after the chunks of the geometry and the event):
        // nothing disagrees yet.
        let cut = chunk_ends(&bytes)[1] as usize + 5;
        let cut_path = dir.file("cut.mcap", &bytes[..cut]);
        let g = ArchiveReader::open(&cut_path).unwrap().geometry().unwrap();
        assert_eq!(g.map(|g| g.count), Some(count));
        let (read, err) = read_all(&cut_path);
        assert!(matches!(err, Some(ReadError::Truncated { .. })), "{err:?}");
        assert_eq!(read.len(), 2);
    }
}
