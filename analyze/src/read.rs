//! Frames from one or more run archives, in order: the bridge between the archive
//! format (`schemas`) and the in-memory [`Frame`].
//!
//! The geometry a frame needs (σ, m, gap, side boundary, with N, ρ, ν and the protocol)
//! comes from each file's `/geometry` record ([`schemas::Geometry`], its first
//! message). Files written before that record existed (the format-v1 fixture) hold it
//! only in the resolved scene of their `run` metadata (`scene_json`, keys `diameter`,
//! `mass`, `gap`, `boundary` = `{"Periodic": {"lx", "ly"}}` or `{"Circular":
//! {"diameter"}}`, SI units), which is read instead.
//!
//! A polydisperse run's record (`vlayer.Geometry/v2`) also gives every particle's
//! diameter ([`RunGeometry::diameters`]); the exports draw each sphere at its own size,
//! while the analyses still take every sphere to be of the number-mean diameter σ, and
//! the reader says so in a warning ([`polydisperse_warning`]).
//!
//! Several files are read as one run in the order given (a run and its resumed
//! continuations); they must share the geometry, per-particle diameters included. A frame whose time is not later than
//! the last one yielded is skipped and counted: a resumed run repeats, bit for bit, the
//! frames its killed predecessor wrote after its last checkpoint.
//!
//! Protocol events set the stamp of the frames that follow: `GammaChanged`,
//! `RunStarted` and `Resumed` set the stage, `MeasurementStarted` and
//! `MeasurementEnded` open and close a measurement window. The window state carries
//! over from one file to the next.
//!
//! A truncated file (a killed writer's open chunk) ends that file with a warning after
//! its complete chunks; any other read error is yielded once, after which the iterator
//! is fused.

use std::path::{Path, PathBuf};

use schemas::geometry::{Boundary, ProtocolSummary};
use schemas::{
    ArchiveReader, ArchiveSummary, EventKind, GeometryError, Message, Messages, ProtocolEvent,
    ReadError, RunMetadata, RunState, SceneFingerprint,
};
use serde_json::Value;

use crate::box2d::PlaneBox;
use crate::error::{Error, Result};
use crate::frame::Frame;

/// The per-run constants a frame needs.
#[derive(Debug, Clone, PartialEq)]
pub struct RunGeometry {
    /// Sphere diameter σ, m; for a polydisperse run the number mean of `diameters`.
    pub sigma: f64,
    /// Sphere mass, kg.
    pub mass: f64,
    /// Plate gap h, m.
    pub gap: f64,
    pub region: PlaneBox,
    /// The run's Γ protocol, as far as the readings of a run depend on it.
    pub protocol: ProtocolKind,
    /// N, when the file says.
    pub count: Option<u64>,
    /// ρ = N/N_max, when the file says.
    pub packing_fraction: Option<f64>,
    /// Drive frequency ν, Hz, when the file says.
    pub frequency: Option<f64>,
    /// Gravitational acceleration g, m/s², when the file says.
    pub gravity: Option<f64>,
    /// Per-particle diameters by particle id (element i is particle i's), m, for a
    /// polydisperse run (a `vlayer.Geometry/v2` record); `None` for equal spheres.
    pub diameters: Option<Vec<f64>>,
}

/// The kind of Γ protocol of a run (from the resolved scene's `protocol`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ProtocolKind {
    /// One Γ throughout.
    Fixed,
    /// Γ = `gamma` until `step_time` (s), then `gamma_after`.
    Step {
        gamma: f64,
        gamma_after: f64,
        step_time: f64,
    },
    /// A staircase of Γ levels.
    Ramp,
    /// A protocol this version does not know (the readings that depend on it are left
    /// out).
    Unknown,
}

impl ProtocolKind {
    fn of_scene(scene: &Value) -> Self {
        let Some(p) = scene.get("protocol") else {
            return Self::Unknown;
        };
        let f = |v: &Value, k: &str| v.get(k).and_then(Value::as_f64);
        if p.get("Fixed").is_some() {
            Self::Fixed
        } else if p.get("Ramp").is_some() {
            Self::Ramp
        } else if let Some(s) = p.get("Step")
            && let (Some(gamma), Some(gamma_after), Some(step_time)) =
                (f(s, "gamma"), f(s, "gamma_after"), f(s, "duration"))
        {
            Self::Step {
                gamma,
                gamma_after,
                step_time,
            }
        } else {
            Self::Unknown
        }
    }

    /// Lower-case name, as in `analysis.json`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Fixed => "fixed",
            Self::Step { .. } => "step",
            Self::Ramp => "ramp",
            Self::Unknown => "unknown",
        }
    }
}

impl RunGeometry {
    /// The geometry of a `/geometry` record, checked; the error says which field is bad.
    pub fn from_record(g: &schemas::Geometry) -> std::result::Result<Self, String> {
        g.check().map_err(|e| e.to_string())?;
        let bad = |e: GeometryError| e.to_string();
        let region = match g.boundary().map_err(bad)? {
            Boundary::Periodic { lx, ly } => PlaneBox::periodic(lx, ly),
            Boundary::Circular { diameter } => PlaneBox::disk(diameter),
        }
        .map_err(|e| format!("boundary_size: {e}"))?;
        let protocol = match g.protocol().map_err(bad)? {
            ProtocolSummary::Fixed { .. } => ProtocolKind::Fixed,
            ProtocolSummary::Step {
                gamma,
                duration,
                gamma_after,
                ..
            } => ProtocolKind::Step {
                gamma,
                gamma_after,
                step_time: duration,
            },
            ProtocolSummary::Ramp => ProtocolKind::Ramp,
        };
        Ok(Self {
            sigma: g.diameter,
            mass: g.mass,
            gap: g.gap,
            region,
            protocol,
            count: Some(g.count),
            packing_fraction: Some(g.packing_fraction),
            frequency: Some(g.frequency),
            gravity: Some(g.gravity),
            diameters: g.diameters().map(<[f64]>::to_vec),
        })
    }

    /// The diameter of particle `id`, m: its own in a polydisperse run, else σ. `None`
    /// for an id the geometry has no diameter for.
    pub fn diameter_of(&self, id: u32) -> Option<f64> {
        match &self.diameters {
            Some(d) => d.get(id as usize).copied(),
            None => Some(self.sigma),
        }
    }

    /// Extracts the geometry from a resolved scene (JSON), the fallback for files without
    /// a `/geometry` record; the error says what is missing.
    pub fn from_scene_json(json: &str) -> std::result::Result<Self, String> {
        let scene: Value =
            serde_json::from_str(json).map_err(|e| format!("is not valid JSON ({e})"))?;
        let number = |v: &Value, key: &str| -> std::result::Result<f64, String> {
            v.get(key)
                .and_then(Value::as_f64)
                .ok_or_else(|| format!("has no numeric `{key}`"))
        };
        let boundary = scene.get("boundary").ok_or("has no `boundary`")?;
        let region = if let Some(p) = boundary.get("Periodic") {
            PlaneBox::periodic(number(p, "lx")?, number(p, "ly")?)
        } else if let Some(c) = boundary.get("Circular") {
            PlaneBox::disk(number(c, "diameter")?)
        } else {
            return Err(format!(
                "has a `boundary` that is neither `Periodic` nor `Circular`: {boundary}"
            ));
        }
        .map_err(|e| format!("has an unusable boundary: {e}"))?;
        let geometry = Self {
            sigma: number(&scene, "diameter")?,
            mass: number(&scene, "mass")?,
            gap: number(&scene, "gap")?,
            region,
            protocol: ProtocolKind::of_scene(&scene),
            count: scene.get("count").and_then(Value::as_u64),
            packing_fraction: scene.get("packing_fraction").and_then(Value::as_f64),
            frequency: scene.get("frequency").and_then(Value::as_f64),
            gravity: scene.get("gravity").and_then(Value::as_f64),
            diameters: None,
        };
        for (key, v) in [
            ("diameter", geometry.sigma),
            ("mass", geometry.mass),
            ("gap", geometry.gap),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("has `{key}` = {v}, not a positive number"));
            }
        }
        Ok(geometry)
    }

    /// The fields on which `scene`, the geometry of a resolved scene, disagrees with
    /// this one (a field the scene lacks is not compared), each with both values.
    pub fn disagreements(&self, scene: &Self) -> Vec<String> {
        let differ = |a: f64, b: f64| (a - b).abs() > 1e-9 * a.abs().max(b.abs());
        let mut found = Vec::new();
        for (name, a, b) in [
            ("diameter", self.sigma, scene.sigma),
            ("mass", self.mass, scene.mass),
            ("gap", self.gap, scene.gap),
        ] {
            if differ(a, b) {
                found.push(format!("{name} (record {a}, scene {b})"));
            }
        }
        let region_differs = match (self.region, scene.region) {
            (PlaneBox::Periodic { lx, ly }, PlaneBox::Periodic { lx: sx, ly: sy }) => {
                differ(lx, sx) || differ(ly, sy)
            }
            (PlaneBox::Disk { diameter }, PlaneBox::Disk { diameter: d }) => differ(diameter, d),
            _ => true,
        };
        if region_differs {
            found.push(format!(
                "boundary (record {:?}, scene {:?})",
                self.region, scene.region
            ));
        }
        if let (Some(a), Some(b)) = (self.count, scene.count)
            && a != b
        {
            found.push(format!("count (record {a}, scene {b})"));
        }
        for (name, a, b) in [
            (
                "packing_fraction",
                self.packing_fraction,
                scene.packing_fraction,
            ),
            ("frequency", self.frequency, scene.frequency),
            ("gravity", self.gravity, scene.gravity),
        ] {
            if let (Some(a), Some(b)) = (a, b)
                && differ(a, b)
            {
                found.push(format!("{name} (record {a}, scene {b})"));
            }
        }
        found
    }

    /// The geometry of an archive: its `/geometry` record, or for a file without one the
    /// resolved scene of its `run` metadata; where it came from; and, when the file has
    /// both and they disagree, a warning naming the fields (the record is used).
    pub(crate) fn of_archive(
        path: &Path,
        reader: &ArchiveReader,
        metadata: &RunMetadata,
    ) -> Result<(Self, GeometrySource, Option<String>)> {
        match reader.geometry()? {
            Some(g) => {
                let geometry = Self::from_record(&g).map_err(|reason| Error::Geometry {
                    path: path.to_owned(),
                    reason,
                })?;
                // A scene_json without a usable geometry says nothing to disagree with.
                let warning = Self::from_scene_json(&metadata.scene_json)
                    .ok()
                    .map(|scene| geometry.disagreements(&scene))
                    .filter(|d| !d.is_empty())
                    .map(|d| {
                        format!(
                            "{}: its geometry record (/geometry) and its resolved scene (scene_json) disagree on {}; the geometry record is used",
                            path.display(),
                            d.join(", ")
                        )
                    });
                Ok((geometry, GeometrySource::Record, warning))
            }
            None => Self::from_scene_json(&metadata.scene_json)
                .map(|g| (g, GeometrySource::SceneJson, None))
                .map_err(|reason| Error::Scene {
                    path: path.to_owned(),
                    reason,
                }),
        }
    }
}

/// Where an archive's geometry came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeometrySource {
    /// The file's `/geometry` record.
    Record,
    /// The resolved scene of its `run` metadata (a file written before `/geometry`).
    SceneJson,
}

impl GeometrySource {
    /// As in `analysis.json` and `analyze info`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Record => "geometry record",
            Self::SceneJson => "scene_json fallback",
        }
    }
}

/// Why the per-particle diameters of two files of one run differ, or `None` when they
/// agree (bit for bit: a continuation repeats its predecessor's record).
fn diameters_differ(first: &RunGeometry, next: &RunGeometry) -> Option<String> {
    match (&first.diameters, &next.diameters) {
        (None, None) => None,
        (Some(_), None) => Some(
            "it has no per-particle diameters (a vlayer.Geometry/v1 record: equal spheres), the first file has them (v2): it is another run".into(),
        ),
        (None, Some(_)) => Some(
            "it has per-particle diameters (a vlayer.Geometry/v2 record), the first file has none (v1: equal spheres): it is another run".into(),
        ),
        (Some(a), Some(b)) if a.len() != b.len() => Some(format!(
            "it has {} per-particle diameters, the first file {}: it is another run",
            b.len(),
            a.len()
        )),
        (Some(a), Some(b)) => a
            .iter()
            .zip(b)
            .enumerate()
            .find(|(_, (x, y))| x.to_bits() != y.to_bits())
            .map(|(id, (x, y))| {
                format!(
                    "the diameter of particle {id} is {y} m, in the first file {x} m: the per-particle diameters differ, it is another run"
                )
            }),
    }
}

/// The warning of a polydisperse run (`path` its first file): the analyses are not yet
/// size-aware. `None` for a run of equal spheres.
pub fn polydisperse_warning(path: &Path, g: &RunGeometry) -> Option<String> {
    let d = g.diameters.as_ref()?;
    let (lo, hi) = d
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
    Some(format!(
        "{}: a polydisperse run ({} spheres with diameters from {lo:e} m to {hi:e} m): the phase (ψ4, ψ6, Voronoi), density and Lindemann analyses treat every sphere as of the number-mean diameter σ = {:e} m; only the exports (extxyz Radius, viewer spheres) use each particle's own diameter",
        path.display(),
        d.len(),
        g.sigma
    ))
}

/// What one archive holds, for `analyze info`.
#[derive(Debug, Clone)]
pub struct ArchiveInfo {
    pub path: PathBuf,
    pub metadata: RunMetadata,
    pub geometry: RunGeometry,
    /// Where the geometry came from, and the warning when the file's record and scene
    /// disagree.
    pub geometry_source: GeometrySource,
    pub geometry_warning: Option<String>,
    pub summary: ArchiveSummary,
    /// How the run written to the file ended, from its events.
    pub state: RunState,
    /// The attached scene file, verbatim.
    pub scene_toml: Option<String>,
}

impl std::fmt::Display for ArchiveInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let m = &self.metadata;
        let g = &self.geometry;
        let s = &self.summary;
        writeln!(f, "{}", self.path.display())?;
        writeln!(
            f,
            "  written by      {} {} (format v{}), seed {}, started {}",
            m.tool, m.tool_version, m.format_version, m.seed, m.start_time
        )?;
        writeln!(
            f,
            "  units           {}; frames in {}",
            m.units, m.frame_precision
        )?;
        let region = match g.region {
            PlaneBox::Periodic { lx, ly } => {
                format!("periodic {:.3} σ × {:.3} σ", lx / g.sigma, ly / g.sigma)
            }
            PlaneBox::Disk { diameter } => {
                format!("circular plate, diameter {:.3} σ", diameter / g.sigma)
            }
        };
        writeln!(
            f,
            "  geometry        σ = {:e} m, m = {:e} kg, gap = {:.4} σ, {region}",
            g.sigma,
            g.mass,
            g.gap / g.sigma
        )?;
        if let Some(d) = &g.diameters {
            let (lo, hi) = d
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                    (lo.min(x), hi.max(x))
                });
            writeln!(
                f,
                "  diameters       per particle (polydisperse, vlayer.Geometry/v2): {lo:e} m … {hi:e} m, number mean σ"
            )?;
        }
        writeln!(f, "  geometry from   {}", self.geometry_source.name())?;
        if let Some(w) = &self.geometry_warning {
            writeln!(f, "  warning         {w}")?;
        }
        if let (Some(n), Some(rho)) = (g.count, g.packing_fraction) {
            writeln!(f, "  layer           N = {n}, ρ = N/N_max = {rho:.4}")?;
        }
        if let Some(nu) = g.frequency {
            writeln!(f, "  drive           ν = {nu} Hz")?;
        }
        writeln!(
            f,
            "  state           {} ({})",
            self.state,
            self.state.meaning()
        )?;
        match (s.finished_cleanly, s.truncated_at) {
            (true, _) if s.damaged_summary => writeln!(
                f,
                "  file            complete, but its summary section is damaged (CRC mismatch): summarized from the messages, which are intact"
            )?,
            (true, _) => writeln!(f, "  file            complete (summary section present)")?,
            (false, Some(at)) => writeln!(
                f,
                "  file            truncated at byte {at} (complete chunks readable)"
            )?,
            (false, None) => writeln!(f, "  file            no summary section")?,
        }
        if let Some((t0, t1)) = s.time_span() {
            writeln!(f, "  time span       {t0:.6} s … {t1:.6} s")?;
        }
        writeln!(f, "  messages        {}", s.message_count)?;
        for (topic, c) in &s.channels {
            writeln!(f, "    {topic:<14} {:>10}  {}", c.message_count, c.schema)?;
        }
        writeln!(f, "  metadata        {}", s.metadata_names.join(", "))?;
        write!(f, "  attachments     {}", s.attachment_names.join(", "))
    }
}

/// Reads an archive's metadata, geometry, summary and final state (no frame is
/// decoded; the events are streamed).
pub fn inspect(path: impl AsRef<Path>) -> Result<ArchiveInfo> {
    let path = path.as_ref();
    let reader = ArchiveReader::open(path)?;
    let metadata = reader.run_metadata()?;
    let (geometry, geometry_source, geometry_warning) =
        RunGeometry::of_archive(path, &reader, &metadata)?;
    Ok(ArchiveInfo {
        path: path.to_owned(),
        geometry_source,
        geometry_warning,
        summary: reader.summary()?,
        state: reader.final_state()?,
        scene_toml: reader.scene()?,
        metadata,
        geometry,
    })
}

/// A frame with where it sits in the run's protocol.
#[derive(Debug, Clone, PartialEq)]
pub struct StampedFrame {
    pub frame: Frame,
    /// Protocol stage of the last stage-setting event, if any came before the frame.
    pub stage: Option<u32>,
    /// Whether the frame lies in a measurement window.
    pub measuring: bool,
    /// Index of the file (in the order given) the frame came from.
    pub file: usize,
}

/// Streams the frames of one run stored in one or more files.
pub struct RunFrames {
    paths: Vec<PathBuf>,
    geometry: RunGeometry,
    /// Where each file's geometry came from.
    sources: Vec<GeometrySource>,
    next_file: usize,
    current: Option<Messages>,
    stage: Option<u32>,
    measuring: bool,
    last_time: Option<f64>,
    fused: bool,
    repeated_frames: u64,
    warnings: Vec<String>,
    /// The last event of the file being read, and whether it was truncated: the last
    /// file's tell how the run ended.
    last_event: Option<ProtocolEvent>,
    truncated: bool,
    /// The end of the last file has been seen (and its state warned about).
    ended: bool,
    /// Steps of the checkpoints of the previous file and of the current one: a file after
    /// the first must resume from one of its predecessor's.
    previous_checkpoints: Vec<u64>,
    checkpoints: Vec<u64>,
    /// No event of the current file has been seen yet.
    first_event: bool,
}

/// The fingerprint of the resolved scene of archive `path`, with its `/geometry`
/// record's Γ levels when it has one.
fn fingerprint(
    path: &Path,
    reader: &ArchiveReader,
    meta: &RunMetadata,
) -> Result<SceneFingerprint> {
    let levels = reader.geometry()?.map(|g| g.levels);
    SceneFingerprint::of_scene_json(&meta.scene_json, levels.as_deref()).map_err(|e| Error::Scene {
        path: path.to_owned(),
        reason: format!("is not a JSON object ({})", e.reason),
    })
}

impl RunFrames {
    /// Opens every file and checks they describe one run (same geometry).
    pub fn open(paths: &[PathBuf]) -> Result<Self> {
        let Some(first) = paths.first() else {
            return Err(Error::NoFrames {
                accumulator: "reader",
                reason: "no input file was given",
            });
        };
        let first_reader = ArchiveReader::open(first)?;
        let first_meta = first_reader.run_metadata()?;
        let (geometry, source, warning) =
            RunGeometry::of_archive(first, &first_reader, &first_meta)?;
        let mut sources = vec![source];
        let mut warnings: Vec<String> = warning.into_iter().collect();
        let mut before = (first, fingerprint(first, &first_reader, &first_meta)?);
        for p in &paths[1..] {
            let reader = ArchiveReader::open(p)?;
            let meta = reader.run_metadata()?;
            let (g, source, warning) = RunGeometry::of_archive(p, &reader, &meta)?;
            sources.push(source);
            warnings.extend(warning);
            if let Some(reason) = diameters_differ(&geometry, &g) {
                return Err(Error::NotOneRun {
                    first: first.clone(),
                    second: p.clone(),
                    reason,
                });
            }
            if g != geometry {
                return Err(Error::NotOneRun {
                    first: first.clone(),
                    second: p.clone(),
                    reason: format!("geometry {g:?} differs from {geometry:?}"),
                });
            }
            if meta.seed != first_meta.seed {
                return Err(Error::NotOneRun {
                    first: first.clone(),
                    second: p.clone(),
                    reason: format!(
                        "its seed {} differs from {}: it is another run",
                        meta.seed, first_meta.seed
                    ),
                });
            }
            // The same seed and geometry, and still another scene (damping, friction,
            // protocol, …): each file carries the resolved scene of the one before it.
            let scene = fingerprint(p, &reader, &meta)?;
            if let Err(change) = scene.continues(&before.1) {
                return Err(Error::NotOneRun {
                    first: before.0.clone(),
                    second: p.clone(),
                    reason: change.to_string(),
                });
            }
            before = (p, scene);
        }
        warnings.extend(polydisperse_warning(first, &geometry));
        Ok(Self {
            paths: paths.to_vec(),
            geometry,
            sources,
            next_file: 0,
            current: None,
            stage: None,
            measuring: false,
            last_time: None,
            fused: false,
            repeated_frames: 0,
            warnings,
            last_event: None,
            truncated: false,
            ended: false,
            previous_checkpoints: Vec::new(),
            checkpoints: Vec::new(),
            first_event: true,
        })
    }

    pub fn geometry(&self) -> RunGeometry {
        self.geometry.clone()
    }

    /// Where the geometry came from: one source's name when every file's is the same,
    /// else each file's ("a.mcap: geometry record; b.mcap: scene_json fallback").
    pub fn geometry_source(&self) -> String {
        if self.sources.iter().all(|&s| s == self.sources[0]) {
            return self.sources[0].name().to_owned();
        }
        self.paths
            .iter()
            .zip(&self.sources)
            .map(|(p, s)| format!("{}: {}", p.display(), s.name()))
            .collect::<Vec<_>>()
            .join("; ")
    }

    /// Truncated files met so far, as messages for the user.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Frames skipped because their time was not later than the previous frame's.
    pub fn repeated_frames(&self) -> u64 {
        self.repeated_frames
    }

    fn to_frame(&self, m: schemas::ParticleFrame64) -> Frame {
        let triples = |v: &[f64]| v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        Frame {
            time: m.time,
            step: m.step,
            gamma: m.gamma,
            drive_phase: m.drive_phase,
            region: self.geometry.region,
            plate_z: m.plate_z,
            gap: self.geometry.gap,
            sigma: self.geometry.sigma,
            mass: self.geometry.mass,
            positions: triples(&m.position),
            velocities: triples(&m.velocity),
            ids: m.ids,
        }
    }
}

impl RunFrames {
    /// Done with the current file: say which of its channels were skipped because a
    /// newer build wrote message types this one does not know.
    fn close_file(&mut self) {
        let Some(done) = self.current.take() else {
            return;
        };
        for (topic, schema) in done.skipped_channels() {
            self.warnings.push(format!(
                "{}: channel {topic} (schema `{schema}`) is of a message type this build does not know, and was skipped; a newer vlayer wrote it",
                self.paths[self.next_file - 1].display()
            ));
        }
    }

    /// Whether a file whose first event is `event` continues the previous file: it must
    /// begin with a `resumed` event at one of the previous file's checkpoints (or at step
    /// 0, a run started again from its scene and seed).
    fn continues(&self, event: &ProtocolEvent) -> std::result::Result<(), String> {
        let order = "give a run's files in the order they were written: the original first, then each continuation";
        match event.event_kind() {
            Some(EventKind::Resumed)
                if event.step == 0 || self.previous_checkpoints.contains(&event.step) =>
            {
                Ok(())
            }
            Some(EventKind::Resumed) => Err(format!(
                "it resumes from a checkpoint at step {}, and the file before it has none there (its checkpoints: {}): it continues another file; {order}",
                event.step,
                match self.previous_checkpoints.as_slice() {
                    [] => "none".to_string(),
                    steps => format!("steps {} … {}", steps[0], steps[steps.len() - 1]),
                }
            )),
            Some(EventKind::RunStarted) => Err(format!(
                "it starts a run of its own (its first event is run_started), so it continues no file; {order}"
            )),
            _ => Err(format!(
                "its first event is {}, not resumed: it is not a continuation; {order}",
                event
                    .event_kind()
                    .map_or_else(|| format!("code {}", event.kind), |k| k.name().to_string())
            )),
        }
    }

    /// Warns when the last file's run did not finish: its last level then holds fewer
    /// frames than the protocol asked for.
    fn warn_if_unfinished(&mut self) {
        let state = RunState::from_events(self.last_event.as_ref(), self.truncated);
        if state == RunState::Finished {
            return;
        }
        let last = self.paths.last().expect("at least one file");
        let level = match self.stage {
            Some(stage) => format!("level {stage}"),
            None => "level".into(),
        };
        self.warnings.push(format!(
            "the run in {} is {state} ({}): its last {level} is incomplete; resume it to complete it",
            last.display(),
            state.meaning()
        ));
    }
}

impl Iterator for RunFrames {
    type Item = Result<StampedFrame>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if self.fused {
                return None;
            }
            let Some(messages) = self.current.as_mut() else {
                if self.next_file == self.paths.len() {
                    if !self.ended {
                        self.ended = true;
                        self.warn_if_unfinished();
                    }
                    return None;
                }
                let path = &self.paths[self.next_file];
                self.next_file += 1;
                self.last_event = None;
                self.truncated = false;
                self.previous_checkpoints = std::mem::take(&mut self.checkpoints);
                self.first_event = true;
                match ArchiveReader::open(path).and_then(|r| r.messages()) {
                    Ok(m) => self.current = Some(m),
                    Err(e) => {
                        self.fused = true;
                        return Some(Err(e.into()));
                    }
                }
                continue;
            };
            match messages.next() {
                None => self.close_file(),
                Some(Err(ReadError::Truncated {
                    path,
                    complete_messages,
                    ..
                })) => {
                    self.warnings.push(format!(
                        "{} is truncated (its writer was killed?); its {complete_messages} messages in complete chunks were used",
                        path.display()
                    ));
                    self.truncated = true;
                    self.close_file();
                }
                Some(Err(e @ ReadError::SummaryDamaged { .. })) => {
                    self.warnings.push(e.to_string());
                    self.close_file();
                }
                Some(Err(e)) => {
                    self.fused = true;
                    return Some(Err(e.into()));
                }
                Some(Ok(Message::Event(event))) => {
                    if std::mem::take(&mut self.first_event)
                        && self.next_file > 1
                        && let Err(reason) = self.continues(&event)
                    {
                        self.fused = true;
                        return Some(Err(Error::NotOneRun {
                            first: self.paths[self.next_file - 2].clone(),
                            second: self.paths[self.next_file - 1].clone(),
                            reason,
                        }));
                    }
                    match event.event_kind() {
                        Some(
                            EventKind::GammaChanged | EventKind::RunStarted | EventKind::Resumed,
                        ) => {
                            self.stage = Some(event.stage);
                        }
                        Some(EventKind::MeasurementStarted) => {
                            self.stage = Some(event.stage);
                            self.measuring = true;
                        }
                        Some(EventKind::MeasurementEnded) => self.measuring = false,
                        _ => {}
                    }
                    self.last_event = Some(event);
                }
                Some(Ok(Message::Checkpoint(c))) => self.checkpoints.push(c.step),
                Some(Ok(message @ (Message::Frame32(_) | Message::Frame64(_)))) => {
                    let m = message.into_frame64().expect("a particle frame");
                    if self.last_time.is_some_and(|t| m.time <= t) {
                        self.repeated_frames += 1;
                        continue;
                    }
                    // (A frame of another count than the file's /geometry record is
                    // refused by the reader, ReadError::CountMismatch.)
                    self.last_time = Some(m.time);
                    let frame = self.to_frame(m);
                    return Some(Ok(StampedFrame {
                        frame,
                        stage: self.stage,
                        measuring: self.measuring,
                        file: self.next_file - 1,
                    }));
                }
                Some(Ok(_)) => {}
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geometry_is_read_from_the_record() {
        use schemas::geometry::{Boundary, ProtocolSummary};
        let values = schemas::GeometryValues {
            time: 0.0,
            step: 0,
            count: 48,
            diameter: 0.0015875,
            mass: 1.6e-5,
            gap: 0.00277,
            packing_fraction: 0.8,
            gravity: 9.81,
            frequency: 60.0,
            drive_phase: 0.0,
            frame_phase: 0.0,
            frame_every_periods: 1,
            units: "SI".into(),
        };
        let step = ProtocolSummary::Step {
            gamma: 2.0,
            duration: 3.0,
            gamma_after: 3.5,
            duration_after: 1.0,
        };
        let periodic = Boundary::Periodic { lx: 0.05, ly: 0.04 };
        let record = schemas::Geometry::new(values.clone(), periodic, step, vec![2.0, 3.5]);
        let g = RunGeometry::from_record(&record).unwrap();
        assert_eq!(g.region, PlaneBox::Periodic { lx: 0.05, ly: 0.04 });
        assert_eq!((g.sigma, g.mass, g.gap), (0.0015875, 1.6e-5, 0.00277));
        assert_eq!(
            g.protocol,
            ProtocolKind::Step {
                gamma: 2.0,
                gamma_after: 3.5,
                step_time: 3.0
            }
        );
        assert_eq!(
            (g.count, g.packing_fraction, g.frequency),
            (Some(48), Some(0.8), Some(60.0))
        );
        let disk = Boundary::Circular { diameter: 0.1 };
        let ramp = schemas::Geometry::new(values, disk, ProtocolSummary::Ramp, vec![1.8, 1.9]);
        let g = RunGeometry::from_record(&ramp).unwrap();
        assert_eq!(g.region, PlaneBox::Disk { diameter: 0.1 });
        assert_eq!(g.protocol, ProtocolKind::Ramp);
        let mut bad = ramp;
        bad.gap = -1.0;
        let err = RunGeometry::from_record(&bad).unwrap_err();
        assert!(err.contains("`gap` = -1"), "{err}");
    }

    #[test]
    fn geometry_is_read_from_the_resolved_scene() {
        let periodic = r#"{"diameter": 0.0015875, "mass": 1.6e-5, "gap": 0.00277, "boundary": {"Periodic": {"lx": 0.05, "ly": 0.04}}}"#;
        let g = RunGeometry::from_scene_json(periodic).unwrap();
        assert_eq!(g.region, PlaneBox::Periodic { lx: 0.05, ly: 0.04 });
        assert_eq!((g.sigma, g.mass, g.gap), (0.0015875, 1.6e-5, 0.00277));
        let disk = r#"{"diameter": 1.0, "mass": 1.0, "gap": 1.75, "boundary": {"Circular": {"diameter": 112.0}}}"#;
        assert_eq!(
            RunGeometry::from_scene_json(disk).unwrap().region,
            PlaneBox::Disk { diameter: 112.0 }
        );
        let missing =
            r#"{"diameter": 1.0, "gap": 1.75, "boundary": {"Circular": {"diameter": 112.0}}}"#;
        assert_eq!(
            RunGeometry::from_scene_json(missing).unwrap_err(),
            "has no numeric `mass`"
        );
        let odd = r#"{"diameter": 1.0, "mass": 1.0, "gap": 1.75, "boundary": {"Hexagonal": {}}}"#;
        assert!(
            RunGeometry::from_scene_json(odd)
                .unwrap_err()
                .contains("neither")
        );
        let negative = r#"{"diameter": -1.0, "mass": 1.0, "gap": 1.75, "boundary": {"Circular": {"diameter": 5.0}}}"#;
        assert!(
            RunGeometry::from_scene_json(negative)
                .unwrap_err()
                .contains("`diameter`")
        );
    }
}
