//! The archive is readable from Python with only the `mcap` package, numpy and the
//! file's own documentation: `tests/python/read_frame.py` decodes the first particle
//! frame from the offsets in its schema text and with the numpy recipe stored there,
//! and must report exactly what was written.
//!
//! Without python3, `mcap` or numpy the test prints a note and passes, except when the
//! `CI` environment variable is set: there it fails, naming what to install.

use std::path::{Path, PathBuf};
use std::process::Command;

use schemas::{
    ArchiveWriter, Diagnostics, FORMAT_VERSION, FramePrecision, Message, ParticleFrame,
    PlateSample, RunMetadata, WriterOptions, decode,
};
use serde_json::Value;

const SCENE: &str = "# interop scene\n[layer]\nparticles = 4\ngamma = 2.0\n";

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("python/read_frame.py")
}

/// Whether `python3` can import `mcap` and numpy; otherwise skip (or fail under CI).
fn python_ready() -> bool {
    tests::python_ready(
        "mcap, numpy",
        "the Python interop test",
        "install them with `pip install mcap numpy`",
    )
}

fn run_metadata(precision: FramePrecision) -> RunMetadata {
    RunMetadata {
        format_version: FORMAT_VERSION,
        tool: "simulate".into(),
        tool_version: "0.1.0".into(),
        seed: 18_446_744_073_709_551_557,
        start_time: "2024-06-30T23:59:59Z".into(),
        units: "SI".into(),
        scene_json: r#"{"particles":4,"sigma":0.001}"#.into(),
        frame_precision: precision.as_str().into(),
    }
}

/// Values that survive no accidental rounding: not representable in fewer bits.
fn value(i: usize) -> f64 {
    (i as f64 + 1.0) * std::f64::consts::PI * 1e-3 - 0.005
}

fn first_frame(precision: FramePrecision) -> Message {
    let n = 4;
    let ids = vec![3, 0, 2, 1];
    let time = 0.012_345_678_9;
    match precision {
        FramePrecision::F32 => Message::Frame32(ParticleFrame {
            time,
            step: 12_345,
            drive_phase: 1.234_567_890_123,
            gamma: 2.0,
            plate_z: -3.5e-5,
            ids,
            position: (0..3 * n).map(|i| value(i) as f32).collect(),
            velocity: (0..3 * n).map(|i| -value(i + 20) as f32).collect(),
            spin: (0..3 * n).map(|i| value(i + 40) as f32 * 100.0).collect(),
        }),
        FramePrecision::F64 => Message::Frame64(ParticleFrame {
            time,
            step: 12_345,
            drive_phase: 1.234_567_890_123,
            gamma: 2.0,
            plate_z: -3.5e-5,
            ids,
            position: (0..3 * n).map(value).collect(),
            velocity: (0..3 * n).map(|i| -value(i + 20)).collect(),
            spin: Vec::new(),
        }),
    }
}

fn plate() -> PlateSample {
    PlateSample {
        time: 0.0125,
        step: 12_500,
        position: 1.25e-4,
        velocity: -0.031_415,
        acceleration: 19.62,
        gamma: 2.0,
    }
}

fn diagnostics() -> Diagnostics {
    Diagnostics {
        time: 0.02,
        step: 20_000,
        gamma: 2.0,
        kinetic_xy: 1.5e-9,
        potential_elastic: 3.25e-12,
        max_overlap: 0.0125,
        particle_steps_per_second: 4.5e6,
        ..decode(&[0u8; 136]).unwrap()
    }
}

fn temp_path(name: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    std::env::temp_dir().join(format!(
        "format-python-{}-{nanos}-{name}",
        std::process::id()
    ))
}

/// Writes a small archive: the frame under test first, a second frame, a plate sample
/// and diagnostics.
fn write_archive(path: &Path, precision: FramePrecision) -> Message {
    let frame = first_frame(precision);
    let options = WriterOptions::new().chunk_size(512);
    let run = run_metadata(precision);
    let mut writer = ArchiveWriter::create(path, &options, &run, SCENE).unwrap();
    writer.write_message(&frame).unwrap();
    writer.write_plate(&plate()).unwrap();
    let mut later = frame.clone();
    match &mut later {
        Message::Frame32(f) => f.time += 0.01,
        Message::Frame64(f) => f.time += 0.01,
        _ => unreachable!(),
    }
    writer.write_message(&later).unwrap();
    writer.write_diagnostics(&diagnostics()).unwrap();
    writer.finish().unwrap();
    frame
}

fn run_script(path: &Path) -> Value {
    let output = Command::new("python3")
        .arg(script())
        .arg(path)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "read_frame.py failed ({}):\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).unwrap_or_else(|err| {
        panic!(
            "read_frame.py printed no JSON ({err}):\n{}",
            String::from_utf8_lossy(&output.stdout)
        )
    })
}

fn u64s(value: &Value) -> Vec<u64> {
    value
        .as_array()
        .unwrap_or_else(|| panic!("not an array: {value}"))
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect()
}

/// Bit patterns of floats, which serialize exactly where decimal JSON text may not.
trait Bits: Copy {
    fn bits(self) -> u64;
}

impl Bits for f32 {
    fn bits(self) -> u64 {
        u64::from(self.to_bits())
    }
}

impl Bits for f64 {
    fn bits(self) -> u64 {
        self.to_bits()
    }
}

fn check_frame<T: Bits>(values: &Value, bits: &Value, frame: &ParticleFrame<T>) {
    assert_eq!(bits["time"].as_u64(), Some(frame.time.to_bits()));
    assert_eq!(bits["step"].as_u64(), Some(frame.step));
    assert_eq!(
        bits["drive_phase"].as_u64(),
        Some(frame.drive_phase.to_bits())
    );
    assert_eq!(bits["gamma"].as_u64(), Some(frame.gamma.to_bits()));
    assert_eq!(bits["plate_z"].as_u64(), Some(frame.plate_z.to_bits()));
    let ids: Vec<u64> = frame.ids.iter().map(|&i| u64::from(i)).collect();
    assert_eq!(u64s(&bits["ids"]), ids);
    let of = |values: &[T]| values.iter().map(|&v| v.bits()).collect::<Vec<u64>>();
    assert_eq!(u64s(&bits["position"]), of(&frame.position));
    assert_eq!(u64s(&bits["velocity"]), of(&frame.velocity));
    assert_eq!(u64s(&bits["spin"]), of(&frame.spin));
    // The recipe shapes each array as one row of x, y, z per particle, in id order.
    let rows = values["position"].as_array().unwrap();
    assert_eq!(rows.len(), frame.ids.len());
    assert!(rows.iter().all(|row| row.as_array().unwrap().len() == 3));
    let spin_rows = values["spin"].as_array().unwrap().len();
    assert_eq!(spin_rows, frame.spin.len() / 3);
}

#[test]
fn python_reads_the_archive_from_its_documentation() {
    if !python_ready() {
        return;
    }
    for precision in [FramePrecision::F32, FramePrecision::F64] {
        let path = temp_path(&format!("{precision}.mcap"));
        let frame = write_archive(&path, precision);
        let out = run_script(&path);
        std::fs::remove_file(&path).ok();

        assert_eq!(out["profile"], "vlayer");
        let run = run_metadata(precision);
        let expected_run: serde_json::Map<String, Value> = run
            .to_record()
            .into_iter()
            .map(|(k, v)| (k, Value::String(v)))
            .collect();
        assert_eq!(out["run"], Value::Object(expected_run));
        assert_eq!(out["archive_format_version"], FORMAT_VERSION.to_string());
        assert_eq!(out["scene"], SCENE);

        let particles = &out["particles"];
        assert_eq!(particles["schema"], frame.kind().name());
        assert_eq!(particles["schema_encoding"], schemas::SCHEMA_ENCODING);
        assert_eq!(particles["message_encoding"], schemas::MESSAGE_ENCODING);
        let nanos = (frame.time() * 1e9).round() as u64;
        assert_eq!(particles["log_time"].as_u64(), Some(nanos));
        assert_eq!(particles["publish_time"].as_u64(), Some(nanos));
        assert_eq!(particles["sequence"].as_u64(), Some(0));
        let (values, bits) = (&particles["frame"], &particles["frame_bits"]);
        match &frame {
            Message::Frame32(f) => check_frame(values, bits, f),
            Message::Frame64(f) => check_frame(values, bits, f),
            _ => unreachable!(),
        }

        let p = plate();
        let json = &out["plate_bits"];
        assert_eq!(json["step"].as_u64(), Some(p.step));
        for (key, value) in [
            ("time", p.time),
            ("position", p.position),
            ("velocity", p.velocity),
            ("acceleration", p.acceleration),
            ("gamma", p.gamma),
        ] {
            assert_eq!(json[key].as_u64(), Some(value.to_bits()), "plate {key}");
        }

        let d = diagnostics();
        let json = &out["diagnostics_bits"];
        assert_eq!(json["step"].as_u64(), Some(d.step));
        for (key, value) in [
            ("kinetic_xy", d.kinetic_xy),
            ("potential_elastic", d.potential_elastic),
            ("max_overlap", d.max_overlap),
            ("particle_steps_per_second", d.particle_steps_per_second),
            ("temperature_z", 0.0),
        ] {
            assert_eq!(
                json[key].as_u64(),
                Some(value.to_bits()),
                "diagnostics {key}"
            );
        }
    }
}

/// The same reading, on a file written by `simulate` itself: the first frame Python
/// decodes from the layout text is the first frame `simulate` wrote.
#[test]
fn python_reads_a_simulate_run() {
    if !python_ready() {
        return;
    }
    let scene = temp_path("quick.toml");
    std::fs::copy(tests::workspace().join("data/scenes/quick.toml"), &scene).unwrap();
    let path = temp_path("quick.mcap");
    let options = simulate::run::RunOptions {
        quiet: true,
        overwrite: true,
        stop_after: Some(0.05),
        ..Default::default()
    };
    simulate::run::run(&scene, &path, &options).unwrap();
    let first = schemas::ArchiveReader::open(&path)
        .unwrap()
        .messages()
        .unwrap()
        .map(Result::unwrap)
        .find(|m| matches!(m, Message::Frame32(_)))
        .expect("the run wrote a frame");
    let out = run_script(&path);
    std::fs::remove_file(&path).ok();
    assert_eq!(out["scene"], std::fs::read_to_string(&scene).unwrap());
    let particles = &out["particles"];
    match &first {
        Message::Frame32(f) => {
            assert_eq!(f.ids.len(), 200);
            check_frame(&particles["frame"], &particles["frame_bits"], f);
        }
        _ => unreachable!(),
    }
}
