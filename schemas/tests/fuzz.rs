//! Fuzzing the archive reader: random and mutated bytes (several flips, insertions,
//! deletions, splices of its own records, lengths overwritten with huge values, random
//! tails after the magic) must never make any reading method panic. Short in CI; scale
//! it with `VLAYER_FUZZ_CASES` (see docs/hardening.md for the long run).

use std::io::Cursor;
use std::path::PathBuf;
use std::sync::OnceLock;

use proptest::prelude::*;
use schemas::*;

mod fuzz_config;
use fuzz_config::config;

/// A small valid archive: every channel, small chunks, a finished summary.
fn seed_archive() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let meta = RunMetadata {
            format_version: FORMAT_VERSION,
            tool: "simulate".into(),
            tool_version: "fuzz".into(),
            seed: 7,
            start_time: "2026-12-18T00:00:00Z".into(),
            units: "SI".into(),
            scene_json: r#"{"count": 3}"#.into(),
            frame_precision: "f32".into(),
        };
        let mut w = ArchiveWriter::new(
            Cursor::new(Vec::new()),
            &WriterOptions::new(),
            &meta,
            "[particles]\ncount = 3\n",
        )
        .unwrap();
        let event = |kind: EventKind, step| ProtocolEvent {
            time: step as f64 * 1e-3,
            step,
            kind: kind.code(),
            stage: 0,
            gamma: 2.0,
            detail: kind.name().into(),
        };
        w.write_event(&event(EventKind::RunStarted, 0)).unwrap();
        for k in 0..6u64 {
            w.write_frame32(&ParticleFrame32 {
                time: k as f64 * 1e-3,
                step: k,
                drive_phase: 0.5,
                gamma: 2.0,
                plate_z: 0.0,
                ids: vec![0, 1, 2],
                position: vec![k as f32; 9],
                velocity: vec![0.5; 9],
                spin: Vec::new(),
            })
            .unwrap();
            w.write_plate(&PlateSample {
                time: k as f64 * 1e-3,
                step: k,
                position: 0.0,
                velocity: 0.0,
                acceleration: 1.0,
                gamma: 2.0,
            })
            .unwrap();
            if k % 2 == 1 {
                w.write_checkpoint(&Checkpoint {
                    time: k as f64 * 1e-3,
                    step: k,
                    ids: vec![2, 0, 1],
                    position: vec![1.0; 9],
                    velocity: vec![0.0; 9],
                    spin: Vec::new(),
                    force: vec![0.0; 9],
                    torque: Vec::new(),
                    protocol_state: "{}".into(),
                })
                .unwrap();
                w.flush().unwrap();
            }
        }
        w.write_event(&event(EventKind::RunFinished, 6)).unwrap();
        w.finish().unwrap().into_inner()
    })
}

/// A file name in this test run's scratch directory.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vlayer-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// One way of damaging a file.
#[derive(Debug, Clone)]
enum Mutation {
    Flip {
        at: usize,
        mask: u8,
    },
    /// Overwrite 8 bytes with a little-endian u64 (a length field, often).
    Word {
        at: usize,
        value: u64,
    },
    Insert {
        at: usize,
        bytes: Vec<u8>,
    },
    Delete {
        at: usize,
        len: usize,
    },
    /// Copy a range of the file over another place (a record where another belongs).
    Splice {
        from: usize,
        to: usize,
        len: usize,
    },
    Truncate {
        at: usize,
    },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let at = any::<usize>();
    let huge = prop_oneof![
        Just(u64::MAX),
        Just(u64::MAX - 8),
        Just(1u64 << 32),
        Just(1u64 << 40),
        0u64..4096,
        any::<u64>()
    ];
    prop_oneof![
        4 => (at, 1u8..=255).prop_map(|(at, mask)| Mutation::Flip { at, mask }),
        2 => (at, huge).prop_map(|(at, value)| Mutation::Word { at, value }),
        1 => (at, prop::collection::vec(any::<u8>(), 1..64))
            .prop_map(|(at, bytes)| Mutation::Insert { at, bytes }),
        1 => (at, 1usize..256).prop_map(|(at, len)| Mutation::Delete { at, len }),
        1 => (at, at, 1usize..512)
            .prop_map(|(from, to, len)| Mutation::Splice { from, to, len }),
        1 => at.prop_map(|at| Mutation::Truncate { at }),
    ]
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    let n = bytes.len().max(1);
    match *m {
        Mutation::Flip { at, mask } => {
            if let Some(b) = bytes.get_mut(at % n) {
                *b ^= mask;
            }
        }
        Mutation::Word { at, value } => {
            let at = at % n;
            for (i, b) in value.to_le_bytes().iter().enumerate() {
                if let Some(slot) = bytes.get_mut(at + i) {
                    *slot = *b;
                }
            }
        }
        Mutation::Insert { at, bytes: ref new } => {
            let at = at % (bytes.len() + 1);
            bytes.splice(at..at, new.iter().copied());
        }
        Mutation::Delete { at, len } => {
            let at = at % n;
            let end = (at + len).min(bytes.len());
            bytes.drain(at.min(end)..end);
        }
        Mutation::Splice { from, to, len } => {
            let (from, to) = (from % n, to % n);
            let len = len.min(bytes.len().saturating_sub(from.max(to)));
            let piece = bytes[from..from + len].to_vec();
            bytes[to..to + len].copy_from_slice(&piece);
        }
        Mutation::Truncate { at } => bytes.truncate(at % n),
    }
}

/// Every reading method over the file; errors are fine, panics are not.
fn read_everything(bytes: &[u8]) {
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let k = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = scratch(&format!("case-{k}.mcap"));
    std::fs::write(&path, bytes).unwrap();
    if let Ok(reader) = ArchiveReader::open(&path) {
        if let Ok(messages) = reader.messages() {
            // The stream ends after its first error.
            for m in messages.flatten() {
                let _ = m.into_frame64();
            }
        }
        let _ = reader.run_metadata();
        let _ = reader.scene();
        let _ = reader.summary();
        let _ = reader.final_state();
    }
    let _ = std::fs::remove_file(&path);
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_archives_never_panic_the_reader(
        mutations in prop::collection::vec(mutation(), 1..6),
    ) {
        let mut bytes = seed_archive().to_vec();
        for m in &mutations {
            apply(&mut bytes, m);
        }
        read_everything(&bytes);
    }

    #[test]
    fn random_bytes_after_the_magic_never_panic_the_reader(
        tail in prop::collection::vec(any::<u8>(), 0..4096),
    ) {
        let mut bytes = mcap::MAGIC.to_vec();
        bytes.extend(tail);
        read_everything(&bytes);
    }
}

#[test]
fn the_seed_archive_reads_back_finished() {
    // The fuzzing starts from a file that really exercises every reader path.
    let path = scratch("seed.mcap");
    std::fs::write(&path, seed_archive()).unwrap();
    let reader = ArchiveReader::open(&path).unwrap();
    let n = reader
        .messages()
        .unwrap()
        .collect::<Result<Vec<_>, _>>()
        .unwrap()
        .len();
    assert_eq!(n, 2 + 6 + 6 + 3);
    assert_eq!(reader.final_state().unwrap(), RunState::Finished);
    assert!(reader.summary().unwrap().is_finished_cleanly());
}

/// Flips a byte in the middle of the summary section of a finished archive.
fn damage_summary(bytes: &mut [u8]) {
    let footer = bytes.len() - 8 - 29;
    let start = u64::from_le_bytes(bytes[footer + 9..footer + 17].try_into().unwrap()) as usize;
    bytes[(start + footer) / 2] ^= 0x5A;
}

#[test]
fn a_damaged_summary_is_reported_and_every_message_still_reads() {
    let path = scratch("damaged-summary.mcap");
    let mut bytes = seed_archive().to_vec();
    damage_summary(&mut bytes);
    std::fs::write(&path, &bytes).unwrap();
    let reader = ArchiveReader::open(&path).unwrap();
    let summary = reader.summary().unwrap();
    assert!(summary.damaged_summary && summary.finished_cleanly);
    assert_eq!(summary.message_count, 2 + 6 + 6 + 3, "{summary:?}");
    let mut read = 0;
    let mut end = None;
    for m in reader.messages().unwrap() {
        match m {
            Ok(_) => read += 1,
            Err(e) => end = Some(e),
        }
    }
    assert_eq!(read, 2 + 6 + 6 + 3);
    let end = end.expect("the damage is reported");
    assert!(
        matches!(end, ReadError::SummaryDamaged { .. }) && end.to_string().contains("intact"),
        "{end}"
    );
    assert_eq!(reader.final_state().unwrap(), RunState::Finished);
    // Checked strictly, the damage is found.
    let err = reader.verified_state().unwrap_err();
    assert!(
        matches!(err, ReadError::SummaryDamaged { .. }) && err.is_damage(),
        "{err}"
    );
}

/// Where to flip bytes of a finished archive, and how: both ends of every bit of the
/// framing (the magic at both ends, every top-level record's opcode and length, in the
/// data and in the summary section, and the footer), and one byte in 61 of the rest.
fn flip_positions(bytes: &[u8]) -> Vec<(usize, u8)> {
    let mut framing = std::collections::BTreeSet::new();
    framing.extend(0..8);
    framing.extend(bytes.len() - 8 - 29..bytes.len());
    let mut at = 8;
    while at + 9 <= bytes.len() - 8 {
        framing.extend(at..at + 9);
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        at += 9 + len;
    }
    assert_eq!(at, bytes.len() - 8, "the records end at the end magic");
    let mut out = Vec::new();
    for k in 0..bytes.len() {
        if framing.contains(&k) {
            out.extend([(k, 0x01), (k, 0x80)]);
        } else if k % 61 == 0 {
            out.push((k, 1 << (k % 8)));
        }
    }
    out
}

/// `verified_state` (what `simulate sweep status` and `analyze sweep` go by) finds every
/// flipped byte of a finished archive tried (see [`flip_positions`]), wherever it is
/// (header, chunks, message indexes, data end, summary, footer, end magic): as damage,
/// never as a finished run and never as a killed writer's file (which would be resumed
/// as if intact). A cut, on the other hand, is what a killed writer leaves: incomplete,
/// not damaged.
#[test]
fn verified_state_finds_flipped_bytes_in_the_framing_and_the_data() {
    let path = scratch("flipped-everywhere.mcap");
    let seed = seed_archive();
    std::fs::write(&path, seed).unwrap();
    let reader = ArchiveReader::open(&path).unwrap();
    assert_eq!(reader.verified_state().unwrap(), RunState::Finished);
    for (at, mask) in flip_positions(seed) {
        let mut bytes = seed.to_vec();
        bytes[at] ^= mask;
        std::fs::write(&path, &bytes).unwrap();
        match ArchiveReader::open(&path).and_then(|r| r.verified_state()) {
            Err(e) if e.is_damage() => {}
            other => panic!("byte {at} of {} ^ {mask:#04x}: {other:?}", seed.len()),
        }
    }
    for cut in (0..seed.len()).step_by(97).chain([seed.len() - 1]) {
        std::fs::write(&path, &seed[..cut]).unwrap();
        match ArchiveReader::open(&path).and_then(|r| r.verified_state()) {
            Ok(RunState::Incomplete) => {}
            other => panic!("cut at {cut} of {}: {other:?}", seed.len()),
        }
    }
}

#[test]
fn broken_utf8_in_the_metadata_is_a_one_line_error() {
    let path = scratch("broken-utf8.mcap");
    let mut bytes = seed_archive().to_vec();
    let at = bytes.windows(4).position(|w| w == b"fuzz").unwrap();
    bytes[at + 1] = 0xFF;
    std::fs::write(&path, &bytes).unwrap();
    let err = ArchiveReader::open(&path)
        .unwrap()
        .run_metadata()
        .unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("broken-utf8.mcap") && text.contains("utf-8"),
        "{text}"
    );
    assert!(!text.contains('\n') && !text.contains('\u{1b}'), "{text:?}");
    assert!(
        std::error::Error::source(&err).is_none(),
        "no backtrace-laden cause"
    );
}
