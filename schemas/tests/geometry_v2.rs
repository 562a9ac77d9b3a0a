//! `vlayer.Geometry/v2`, the geometry record of a polydisperse run: it survives a file,
//! a reader with only the file decodes it from the layout text stored in the file, the
//! writer picks v1 or v2 from the record, and a run of equal spheres still writes v1.

use std::collections::HashMap;
use std::io::Cursor;

use schemas::geometry::{Boundary, ProtocolSummary, SCHEMA_GEOMETRY_V2};
use schemas::*;

const SCENE: &str = "# polydisperse test scene\n";
const N: usize = 5;
const DIAMETERS: [f64; N] = [1.0e-3, 1.2e-3, 0.8e-3, 1.1e-3, 0.9e-3];

fn run_metadata() -> RunMetadata {
    RunMetadata {
        format_version: FORMAT_VERSION,
        tool: "simulate".into(),
        tool_version: "0.1.0-test".into(),
        seed: 7,
        start_time: "2024-05-01T12:00:00Z".into(),
        units: "SI".into(),
        scene_json: "{}".into(),
        frame_precision: "f32".into(),
    }
}

/// A ramp in a circular cell of N spheres of mean diameter 1 mm.
fn geometry() -> Geometry {
    let mean = DIAMETERS.iter().sum::<f64>() / N as f64;
    Geometry::new(
        GeometryValues {
            time: 0.25,
            step: 250,
            count: N as u64,
            diameter: mean,
            mass: 1e-6,
            gap: 1.8e-3,
            packing_fraction: 0.5,
            gravity: 9.81,
            frequency: 50.0,
            drive_phase: 0.125,
            frame_phase: 0.5,
            frame_every_periods: 2,
            units: "SI".into(),
        },
        Boundary::Circular { diameter: 0.01 },
        ProtocolSummary::Ramp,
        vec![1.5, 1.75, 2.0],
    )
}

fn frame(time: f64) -> Message {
    Message::Frame32(ParticleFrame {
        time,
        step: (time * 1e4) as u64,
        drive_phase: 0.5,
        gamma: 1.5,
        plate_z: 0.0,
        ids: (0..N as u32).collect(),
        position: (0..3 * N).map(|i| i as f32 * 1e-4).collect(),
        velocity: vec![0.0; 3 * N],
        spin: Vec::new(),
    })
}

fn write(messages: &[Message]) -> Vec<u8> {
    let mut writer = ArchiveWriter::new(
        Cursor::new(Vec::new()),
        &WriterOptions::new(),
        &run_metadata(),
        SCENE,
    )
    .unwrap();
    for m in messages {
        writer.write_message(m).unwrap();
    }
    writer.finish().unwrap().into_inner()
}

fn temp_file(name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let path = std::env::temp_dir().join(format!(
        "schemas-geometry-v2-{}-{nanos}-{name}",
        std::process::id()
    ));
    std::fs::write(&path, bytes).unwrap();
    path
}

/// The `/geometry` schema record of a file (name, text) and its first message's data.
fn raw_geometry(bytes: &[u8]) -> (String, String, Vec<u8>) {
    let stream = mcap::MessageStream::new(bytes).unwrap();
    for raw in stream {
        let raw = raw.unwrap();
        if raw.channel.topic == CHANNEL_GEOMETRY {
            let schema = raw.channel.schema.as_ref().unwrap();
            return (
                schema.name.clone(),
                String::from_utf8(schema.data.to_vec()).unwrap(),
                raw.data.to_vec(),
            );
        }
    }
    panic!("the file has no /geometry message");
}

#[test]
fn a_v2_geometry_round_trips_through_a_file() {
    let g = geometry().with_diameters(DIAMETERS.to_vec());
    assert_eq!(g.check(), Ok(()));
    assert_eq!(g.diameters(), Some(&DIAMETERS[..]));
    assert_eq!(g.kind(), SchemaKind::GeometryV2);
    let messages = vec![Message::Geometry(g.clone()), frame(0.3), frame(0.4)];
    let bytes = write(&messages);
    let path = temp_file("round-trip.mcap", &bytes);
    let reader = ArchiveReader::open(&path).unwrap();
    let read: Vec<Message> = reader.messages().unwrap().map(Result::unwrap).collect();
    assert_eq!(read, messages);
    let back = reader.geometry().unwrap().expect("the file has its record");
    assert_eq!(back, g);
    assert_eq!(back.diameters(), Some(&DIAMETERS[..]));
    let summary = reader.summary().unwrap();
    std::fs::remove_file(&path).ok();
    // One /geometry channel, of the v2 schema.
    assert_eq!(
        summary.channels[CHANNEL_GEOMETRY].schema,
        SCHEMA_GEOMETRY_V2
    );
    assert_eq!(summary.message_count(CHANNEL_GEOMETRY), 1);
    let (name, text, data) = raw_geometry(&bytes);
    assert_eq!(name, SCHEMA_GEOMETRY_V2);
    assert_eq!(text, SchemaKind::GeometryV2.text());
    // v1's bytes, then the count and the diameters.
    let v1 = geometry().encode().unwrap();
    assert_eq!(data[..v1.len()], v1[..]);
    assert_eq!(data[v1.len()..v1.len() + 8], (N as u64).to_le_bytes());
    assert_eq!(data.len(), v1.len() + 8 + 8 * N);
}

#[test]
fn a_record_without_diameters_is_still_written_as_v1() {
    let g = geometry();
    assert_eq!(g.diameters(), None);
    assert_eq!(g.clone().with_diameters(Vec::new()), g);
    let bytes = write(&[Message::Geometry(g.clone()), frame(0.3)]);
    let (name, text, data) = raw_geometry(&bytes);
    assert_eq!(name, SCHEMA_GEOMETRY);
    assert_eq!(text, SchemaKind::Geometry.text());
    assert_eq!(data, encode(&g).unwrap());
    // The v2 schema is not even registered: an older build reads the file.
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert!(
        summary
            .schemas
            .values()
            .all(|s| s.name != SCHEMA_GEOMETRY_V2)
    );
}

/// A tiny evaluator of the offset expressions of a layout text: sums of terms such as
/// `57`, `8B`, `P`, `3Ns` over named values.
fn evaluate(expression: &str, names: &HashMap<String, usize>) -> usize {
    expression
        .split('+')
        .map(|term| {
            let term = term.trim();
            let digits: String = term.chars().take_while(char::is_ascii_digit).collect();
            let factor = if digits.is_empty() {
                1
            } else {
                digits.parse().unwrap()
            };
            let rest = &term[digits.len()..];
            let product: usize = if rest.is_empty() {
                1
            } else {
                names
                    .get(rest)
                    .copied()
                    .unwrap_or_else(|| panic!("`{rest}` of `{expression}` is not defined yet"))
            };
            factor * product
        })
        .sum()
}

/// Decodes a message with nothing but the FIELDS table of its layout text: each row's
/// offset is evaluated from the counts read so far (and the named offsets the text
/// defines as `Write X = …`), checked against where the previous field ended, and its
/// value read there. Returns the fields (scalars as one value, arrays and texts as
/// their elements, each as f64 bits or an integer widened to u64) and checks that the
/// message ends at the table's end row.
fn decode_from_text(text: &str, data: &[u8]) -> HashMap<String, Vec<u64>> {
    let intro = text.split("\nFIELDS\n").nth(1).expect("a FIELDS table");
    let (legend, table) = intro.split_once("\n  offset").unwrap();
    let legend = legend.split_whitespace().collect::<Vec<_>>().join(" ");
    // Named offsets: "Write P = 57 + 8B for …" and "Q = P + 70 + … for …".
    let mut named: Vec<(String, String)> = Vec::new();
    for part in legend.split(" = ").collect::<Vec<_>>().windows(2) {
        let name = part[0].rsplit(' ').next().unwrap().to_owned();
        let expression = part[1].split(" for ").next().unwrap().to_owned();
        if name.len() == 1 && name.chars().all(|c| c.is_ascii_uppercase()) {
            named.push((name, expression));
        }
    }
    let table = table.split("\n\n").next().unwrap();
    let size = |t: &str| match t {
        "f64" | "u64" => 8,
        "u32" => 4,
        "u8" => 1,
        other => panic!("type {other}"),
    };
    let read = |t: &str, at: usize| -> u64 {
        let b = &data[at..at + size(t)];
        match t {
            "f64" | "u64" => u64::from_le_bytes(b.try_into().unwrap()),
            "u32" => u64::from(u32::from_le_bytes(b.try_into().unwrap())),
            _ => u64::from(b[0]),
        }
    };
    let (mut names, mut fields, mut at) = (HashMap::new(), HashMap::new(), 0usize);
    for line in table.lines().skip(1) {
        let tokens: Vec<&str> = line.split_whitespace().collect();
        let Some(type_at) = tokens
            .iter()
            .position(|t| ["f64", "u64", "u32", "u8", "(end"].contains(t))
        else {
            continue; // a continuation line of the meaning column
        };
        if type_at == 0 {
            continue;
        }
        // A named offset is defined once what it depends on has been read.
        for (name, expression) in &named {
            if !names.contains_key(name)
                && expression
                    .split('+')
                    .map(|t| t.trim().trim_start_matches(|c: char| c.is_ascii_digit()))
                    .all(|n| n.is_empty() || names.contains_key(n))
            {
                let value = evaluate(expression, &names);
                names.insert(name.clone(), value);
            }
        }
        let offset = evaluate(&tokens[..type_at].join(" "), &names);
        assert_eq!(offset, at, "{line}");
        if tokens[type_at] == "(end" {
            assert_eq!(at, data.len(), "the message ends at the end row");
            return fields;
        }
        let t = tokens[type_at];
        if tokens.get(type_at + 1) == Some(&"x") {
            let count = names[tokens[type_at + 2]];
            let name = tokens[type_at + 3];
            let values = (0..count).map(|i| read(t, at + i * size(t))).collect();
            fields.insert(name.to_owned(), values);
            at += count * size(t);
        } else {
            let name = tokens[type_at + 1];
            let value = read(t, at);
            if t == "u64" && name.chars().all(|c| c.is_ascii_alphanumeric()) && {
                let c = name.trim_start_matches(|c: char| c.is_ascii_digit());
                c.len() == 1 && c.chars().all(|c| c.is_ascii_uppercase())
            } {
                names.insert(name.to_owned(), value as usize);
            }
            fields.insert(name.to_owned(), vec![value]);
            at += size(t);
        }
    }
    panic!("the FIELDS table has no end row");
}

#[test]
fn the_v2_record_decodes_from_the_layout_text_in_its_file() {
    let g = geometry().with_diameters(DIAMETERS.to_vec());
    let bytes = write(&[Message::Geometry(g.clone()), frame(0.3)]);
    let (_, text, data) = raw_geometry(&bytes);
    let fields = decode_from_text(&text, &data);
    let f64s =
        |name: &str| -> Vec<f64> { fields[name].iter().map(|&b| f64::from_bits(b)).collect() };
    assert_eq!(f64s("diameters"), DIAMETERS);
    assert_eq!(fields["count"], [N as u64]);
    assert_eq!(f64s("diameter"), [g.diameter]);
    assert_eq!(f64s("levels"), [1.5, 1.75, 2.0]);
    assert_eq!(f64s("boundary_size"), [0.01]);
    assert_eq!(fields["protocol"], [2]);
    assert_eq!(fields["frame_every_periods"], [2]);
    assert_eq!(fields["units"], b"SI".map(u64::from));
    assert_eq!(f64s("frame_phase"), [0.5]);
    // The same reading of a v1 file's text gives v1's fields and no diameters.
    let bytes = write(&[Message::Geometry(geometry()), frame(0.3)]);
    let (_, text, data) = raw_geometry(&bytes);
    let v1 = decode_from_text(&text, &data);
    assert!(!v1.contains_key("diameters"));
    let mut without: Vec<&String> = fields.keys().filter(|k| *k != "diameters").collect();
    let mut v1_keys: Vec<&String> = v1.keys().collect();
    without.sort();
    v1_keys.sort();
    // v2 has v1's fields and v1's counts, plus the count N of the diameters.
    assert_eq!(
        without
            .into_iter()
            .filter(|k| *k != "N")
            .collect::<Vec<_>>(),
        v1_keys
    );
}

#[test]
fn bad_diameters_are_refused_by_check_naming_the_particle() {
    let mean = geometry().diameter;
    let cases: [(Vec<f64>, &str); 4] = [
        (DIAMETERS[..4].to_vec(), "`diameters` holds 4 values"),
        (
            {
                let mut d = DIAMETERS.to_vec();
                d[3] = f64::NAN;
                d
            },
            "`diameters[3]` (particle 3) = NaN",
        ),
        (
            {
                let mut d = DIAMETERS.to_vec();
                d[1] = 0.0;
                d
            },
            "`diameters[1]` (particle 1) = 0",
        ),
        (
            DIAMETERS.iter().map(|d| d * 1.01).collect(),
            "is not the number mean of `diameters`",
        ),
    ];
    for (diameters, expected) in cases {
        let g = geometry().with_diameters(diameters);
        let err = g.check().unwrap_err().to_string();
        assert!(err.contains(expected), "{err}");
    }
    // The mean is checked to a relative 1e-9, not bit for bit.
    let mut g = geometry().with_diameters(DIAMETERS.to_vec());
    g.diameter = mean * (1.0 + 1e-12);
    assert_eq!(g.check(), Ok(()));
}

#[test]
fn the_writer_refuses_a_v2_record_of_another_count_and_mixed_versions() {
    let mut writer = ArchiveWriter::new(
        Cursor::new(Vec::new()),
        &WriterOptions::new(),
        &run_metadata(),
        SCENE,
    )
    .unwrap();
    let short = geometry().with_diameters(DIAMETERS[..3].to_vec());
    let err = writer.write_geometry(&short).unwrap_err().to_string();
    assert!(
        err.contains("vlayer.Geometry/v2") && err.contains("`diameters` holds 3 values"),
        "{err}"
    );
    writer.write_geometry(&geometry()).unwrap();
    let err = writer
        .write_geometry(&geometry().with_diameters(DIAMETERS.to_vec()))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("vlayer.Geometry/v2 record cannot follow the file's vlayer.Geometry/v1"),
        "{err}"
    );
}

#[test]
fn a_v2_record_with_no_diameters_does_not_decode() {
    // Encoded by hand: v1's bytes and an empty array.
    let mut bytes = geometry().encode().unwrap();
    bytes.extend(0u64.to_le_bytes());
    let err = Message::decode(SchemaKind::GeometryV2, &bytes)
        .unwrap_err()
        .to_string();
    assert!(err.contains("holds no diameters"), "{err}");
    // And a reader refuses a v2 record whose diameters are not one per particle.
    let mut bytes = geometry().encode().unwrap();
    bytes.extend(2u64.to_le_bytes());
    bytes.extend(1e-3f64.to_le_bytes());
    bytes.extend(1e-3f64.to_le_bytes());
    let m = Message::decode(SchemaKind::GeometryV2, &bytes).unwrap();
    let err = m.check_shape().unwrap_err().to_string();
    assert!(err.contains("`diameters` holds 2 values"), "{err}");
}
