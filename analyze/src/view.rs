//! The viewer export: an MCAP file that Foxglove and its open-source fork Lichtblick
//! open natively (`analyze export RUN.mcap --format foxglove -o RUN.view.mcap`),
//! written with the `foxglove` crate. It is an export, not a run archive: the rule that
//! only `schemas` knows the archive's layout is untouched.
//!
//! Per analysed frame, at log time = simulated time:
//! - `/scene` (`foxglove.SceneUpdate`, protobuf), in frame `layer`, lengths in σ with
//!   the origin at the plate's centre for a circular plate and at the box corner for a
//!   periodic box:
//!   - one entity per phase, `square`, `hexagonal`, `liquid`, holding a sphere of
//!     diameter 1 (σ) per particle of that phase, coloured [`PHASE_COLOURS`]; in a
//!     polydisperse run ([`ViewWriter::with_diameters`]) each sphere has its own
//!     diameter d_i/σ, σ the number-mean diameter;
//!   - `plates`: the two plates at their height of the moment (bottom surface at
//!     plate_z, top at plate_z + h), translucent, as boxes for a periodic box and
//!     cylinders for a circular plate;
//!   - `walls`: the periodic box's edges, or the circular cell wall, as lines at both
//!     plate heights joined by vertical lines.
//! - `/readings` (JSON, with a JSON schema), for the Plot panel: time (s), Γ, A_c/A_p,
//!   the phase fractions, and T_xy, T_z (J) of all, square and liquid particles (null
//!   for an empty group); in reduced units ([`Units::Reduced`]) the time is in drive
//!   periods and the temperatures in m g σ, as the schema's descriptions say (the log
//!   time stays the simulated time).

use std::io::BufWriter;
use std::path::Path;
use std::sync::Arc;

use foxglove::schemas::{
    Color, CubePrimitive, CylinderPrimitive, KeyValuePair, LinePrimitive, Point3, Pose, Quaternion,
    SceneEntity, SceneUpdate, SpherePrimitive, Timestamp, Vector3,
    line_primitive::Type as LineType,
};
use foxglove::{Channel, Context, McapWriterHandle, PartialMetadata, RawChannel, Schema};
use serde_json::json;

use crate::box2d::PlaneBox;
use crate::columns::Units;
use crate::error::{Error, Result};
use crate::partial::{Opener, Partial, PartialWriter, create_partial};
use crate::phase::{AnalyzedFrame, Phase};

/// Sphere colour (r, g, b, a in [0, 1]) of each phase: square blue, hexagonal green,
/// liquid grey (the colours of the square and hexagonal curves in the figures).
pub const PHASE_COLOURS: [(Phase, [f64; 4]); 3] = [
    (
        Phase::Square,
        [30.0 / 255.0, 60.0 / 255.0, 200.0 / 255.0, 1.0],
    ),
    (
        Phase::Hexagonal,
        [20.0 / 255.0, 140.0 / 255.0, 60.0 / 255.0, 1.0],
    ),
    (Phase::Liquid, [0.63, 0.63, 0.63, 1.0]),
];

/// Colour of the plates (translucent) and of the walls.
const PLATE_COLOUR: [f64; 4] = [0.55, 0.6, 0.7, 0.25];
const WALL_COLOUR: [f64; 4] = [0.2, 0.2, 0.2, 1.0];
/// Thickness of the drawn plates, σ (the model's plates are surfaces).
const PLATE_THICKNESS: f64 = 0.1;
/// Segments of a drawn circle.
const CIRCLE_SEGMENTS: usize = 96;

const READINGS_SCHEMA: &str = r#"{"type":"object","properties":{
"time":{"type":"number","description":"simulated time, s"},
"gamma":{"type":"number","description":"commanded Γ"},
"square_area_fraction":{"type":"number","description":"A_c/A_p"},
"square_fraction":{"type":"number"},"hexagonal_fraction":{"type":"number"},"liquid_fraction":{"type":"number"},
"t_xy_all":{"type":["number","null"],"description":"J"},"t_z_all":{"type":["number","null"],"description":"J"},
"t_xy_square":{"type":["number","null"],"description":"J"},"t_z_square":{"type":["number","null"],"description":"J"},
"t_xy_liquid":{"type":["number","null"],"description":"J"},"t_z_liquid":{"type":["number","null"],"description":"J"}}}"#;

/// The readings' JSON schema, with the units of `units` in its descriptions.
fn readings_schema(units: &Units) -> String {
    READINGS_SCHEMA
        .replace(
            "simulated time, s",
            &format!("simulated time, {}", units.unit("s")),
        )
        .replace(
            r#""description":"J""#,
            &format!(r#""description":"{}""#, units.unit("J")),
        )
}

/// Streams analysed frames into a viewer file. It is written to its partial file
/// (`partial.rs`) and renamed into place by [`ViewWriter::finish`]: a failed
/// write, or a writer dropped unfinished (the input was damaged), leaves no file.
pub struct ViewWriter {
    // Kept so the channels stay registered until the file is closed.
    _context: Arc<Context>,
    handle: McapWriterHandle<BufWriter<PartialWriter>>,
    scene: Channel<SceneUpdate>,
    readings: Arc<RawChannel>,
    units: Units,
    frames: u64,
    /// The partial file `handle` writes (dropped after it, which closes the file).
    output: Partial,
    /// Per-particle diameters by id (a polydisperse run), m; `None`: every sphere σ.
    diameters: Option<Vec<f64>>,
}

fn viewer_error(path: &Path) -> impl Fn(foxglove::FoxgloveError) -> Error + '_ {
    move |e| Error::Viewer {
        path: path.to_owned(),
        reason: e.to_string(),
    }
}

impl ViewWriter {
    /// Starts the viewer file `path` (its partial file), with readings in `units`.
    pub fn new(path: &Path, units: Units) -> Result<Self> {
        Self::through(path, units, create_partial)
    }

    /// [`Self::new`], opening the partial file with `open`.
    pub(crate) fn through(path: &Path, units: Units, open: Opener) -> Result<Self> {
        let (output, file) = Partial::open(path, open)?;
        // A context of its own: channels of the process-wide one would be shared with
        // any other writer.
        let context = Context::new();
        let handle = context
            .mcap_writer()
            .create(BufWriter::new(file))
            .map_err(|e| output.error(viewer_error(path)(e)))?;
        let scene = context.channel_builder("/scene").build::<SceneUpdate>();
        let schema = readings_schema(&units);
        let readings = context
            .channel_builder("/readings")
            .message_encoding("json")
            .schema(Schema::new(
                "vlayer.Readings",
                "jsonschema",
                schema.into_bytes(),
            ))
            .build_raw()
            .map_err(viewer_error(path))?;
        Ok(Self {
            _context: context,
            handle,
            scene,
            readings,
            units,
            frames: 0,
            output,
            diameters: None,
        })
    }

    /// The same writer, drawing each sphere at its own diameter (`diameters[id]`, m, a
    /// polydisperse run's) instead of σ; `None` keeps σ.
    pub fn with_diameters(self, diameters: Option<Vec<f64>>) -> Self {
        Self { diameters, ..self }
    }

    /// Writes one frame's scene and readings.
    pub fn write(&mut self, a: &AnalyzedFrame) -> Result<()> {
        let (f, s) = (&a.frame, &a.structure);
        let radii = crate::extxyz::radii(f, self.diameters.as_deref(), "viewer export")?;
        if !(f.time.is_finite() && f.time >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "frame time (viewer export)",
                value: f.time,
                allowed: "finite and ≥ 0 s (the viewer's clock starts at 0)",
            });
        }
        let log_time = (f.time * 1e9).round() as u64;
        let timestamp = Timestamp::new(
            (log_time / 1_000_000_000) as u32,
            (log_time % 1_000_000_000) as u32,
        );
        let entity = |id: &str, metadata: Vec<(&str, String)>| SceneEntity {
            timestamp: Some(timestamp),
            frame_id: "layer".into(),
            id: id.into(),
            metadata: metadata
                .into_iter()
                .map(|(key, value)| KeyValuePair {
                    key: key.into(),
                    value,
                })
                .collect(),
            ..SceneEntity::default()
        };
        let unit = f.sigma;
        let mut entities = Vec::with_capacity(5);
        for (phase, rgba) in PHASE_COLOURS {
            let mut e = entity(phase.name(), Vec::new());
            e.spheres = (0..f.len())
                .filter(|&i| s.phase[i] == phase)
                .map(|i| {
                    let p = f.positions[i];
                    let d = 2.0 * radii[i] / unit;
                    SpherePrimitive {
                        pose: Some(pose([p[0] / unit, p[1] / unit, p[2] / unit])),
                        size: Some(Vector3 { x: d, y: d, z: d }),
                        color: Some(colour(rgba)),
                    }
                })
                .collect();
            e.metadata.push(KeyValuePair {
                key: "count".into(),
                value: e.spheres.len().to_string(),
            });
            entities.push(e);
        }
        let (bottom, top) = (f.plate_z / unit, (f.plate_z + f.gap) / unit);
        let mut plates = entity(
            "plates",
            vec![
                ("bottom_surface_sigma", bottom.to_string()),
                ("top_surface_sigma", top.to_string()),
            ],
        );
        let mut walls = entity("walls", Vec::new());
        let half = 0.5 * PLATE_THICKNESS;
        match f.region {
            PlaneBox::Periodic { lx, ly } => {
                let (lx, ly) = (lx / unit, ly / unit);
                plates.cubes = [bottom - half, top + half]
                    .map(|z| CubePrimitive {
                        pose: Some(pose([0.5 * lx, 0.5 * ly, z])),
                        size: Some(Vector3 {
                            x: lx,
                            y: ly,
                            z: PLATE_THICKNESS,
                        }),
                        color: Some(colour(PLATE_COLOUR)),
                    })
                    .to_vec();
                let corners = [[0.0, 0.0], [lx, 0.0], [lx, ly], [0.0, ly]];
                walls.lines = outline(&corners, bottom, top);
            }
            PlaneBox::Disk { diameter } => {
                let d = diameter / unit;
                plates.cylinders = [bottom - half, top + half]
                    .map(|z| CylinderPrimitive {
                        pose: Some(pose([0.0, 0.0, z])),
                        size: Some(Vector3 {
                            x: d,
                            y: d,
                            z: PLATE_THICKNESS,
                        }),
                        bottom_scale: 1.0,
                        top_scale: 1.0,
                        color: Some(colour(PLATE_COLOUR)),
                    })
                    .to_vec();
                let circle: Vec<[f64; 2]> = (0..CIRCLE_SEGMENTS)
                    .map(|k| {
                        let (sn, cs) =
                            (std::f64::consts::TAU * k as f64 / CIRCLE_SEGMENTS as f64).sin_cos();
                        [0.5 * d * cs, 0.5 * d * sn]
                    })
                    .collect();
                walls.lines = outline(&circle, bottom, top);
            }
        }
        entities.push(plates);
        entities.push(walls);
        let meta = PartialMetadata {
            log_time: Some(log_time),
        };
        self.scene.log_with_meta(
            &SceneUpdate {
                deletions: Vec::new(),
                entities,
            },
            meta,
        );
        let sm = &s.summary;
        let t = |g: Option<crate::GroupTemperature>, z: bool| {
            g.map(|t| if z { t.t_z } else { t.t_xy })
                .map(|t| self.units.value("t_xy_all", t))
        };
        let readings = json!({
            "time": self.units.value("time", f.time),
            "gamma": f.gamma,
            "square_area_fraction": sm.square_area_fraction,
            "square_fraction": sm.square_fraction,
            "hexagonal_fraction": sm.hexagonal_fraction,
            "liquid_fraction": sm.liquid_fraction,
            "t_xy_all": t(sm.temperature_all, false),
            "t_z_all": t(sm.temperature_all, true),
            "t_xy_square": t(sm.temperature_square, false),
            "t_z_square": t(sm.temperature_square, true),
            "t_xy_liquid": t(sm.temperature_liquid, false),
            "t_z_liquid": t(sm.temperature_liquid, true),
        });
        self.readings
            .log_with_meta(readings.to_string().as_bytes(), meta);
        self.frames += 1;
        Ok(())
    }

    /// Flushes and closes the file, and renames it into place; returns the frames
    /// written.
    pub fn finish(self) -> Result<u64> {
        let Self {
            handle,
            output,
            frames,
            ..
        } = self;
        let writer = handle
            .close()
            .map_err(|e| output.error(viewer_error(output.path())(e)))?;
        let mut file = writer
            .into_inner()
            .map_err(|e| output.io_error(e.into_error()))?;
        file.sync().map_err(|e| output.io_error(e))?;
        drop(file);
        output.commit()?;
        Ok(frames)
    }
}

fn pose(p: [f64; 3]) -> Pose {
    Pose {
        position: Some(Vector3 {
            x: p[0],
            y: p[1],
            z: p[2],
        }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    }
}

fn colour(c: [f64; 4]) -> Color {
    Color {
        r: c[0],
        g: c[1],
        b: c[2],
        a: c[3],
    }
}

/// A closed outline at both plate heights, and vertical lines joining them at every
/// corner (or every 12th point of a circle).
fn outline(points: &[[f64; 2]], bottom: f64, top: f64) -> Vec<LinePrimitive> {
    let line = |kind: LineType, pts: Vec<Point3>| LinePrimitive {
        r#type: kind as i32,
        pose: Some(pose([0.0; 3])),
        thickness: 1.5,
        scale_invariant: true,
        points: pts,
        color: Some(colour(WALL_COLOUR)),
        ..LinePrimitive::default()
    };
    let at = |p: &[f64; 2], z: f64| Point3 {
        x: p[0],
        y: p[1],
        z,
    };
    let step = if points.len() > 4 { 12 } else { 1 };
    let mut lines: Vec<LinePrimitive> = [bottom, top]
        .iter()
        .map(|&z| {
            line(
                LineType::LineLoop,
                points.iter().map(|p| at(p, z)).collect(),
            )
        })
        .collect();
    lines.push(line(
        LineType::LineList,
        points
            .iter()
            .step_by(step)
            .flat_map(|p| [at(p, bottom), at(p, top)])
            .collect(),
    ));
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_readings_schema_states_the_chosen_units() {
        assert_eq!(readings_schema(&Units::Si), READINGS_SCHEMA);
        let reduced = Units::Reduced(crate::columns::Scales {
            sigma: 1e-3,
            mass: 1e-5,
            gravity: 9.81,
            period: 0.02,
        });
        let text = readings_schema(&reduced);
        assert!(text.contains("simulated time, period"), "{text}");
        assert_eq!(text.matches(r#""description":"m g σ""#).count(), 6);
        assert!(!text.contains(r#""J""#));
        serde_json::from_str::<serde_json::Value>(&text).unwrap();
    }
}
