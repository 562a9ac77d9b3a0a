//! The run's geometry and constants: one [`Geometry`] message on channel `/geometry`,
//! the first message of every file (a continuation writes it again at its first step).
//!
//! It is a channel rather than a `run` metadata record because metadata values are
//! untyped strings with no schema record: as a message it has a versioned schema name,
//! a layout text stored in the file and checked against the encoder, exact binary
//! floats, and the forward-compatibility rules of every channel (older builds skip it
//! with a warning; a reader refuses a version it does not know).
//!
//! On the wire the choices are `u8` codes and the sizes plain arrays, as in every other
//! message; [`Geometry::boundary`] and [`Geometry::protocol`] give them back as checked
//! Rust values, and [`Geometry::new`] builds a message from those values.
//!
//! Two versions share the channel: `vlayer.Geometry/v1`, the record of a run of equal
//! spheres, and `vlayer.Geometry/v2` ([`SCHEMA_GEOMETRY_V2`]), the same fields followed
//! by the per-particle diameters of a polydisperse run. One [`Geometry`] type carries
//! both: [`Geometry::with_diameters`] makes a v2 record, [`Geometry::diameters`] tells
//! them apart, and the writer and reader pick the version from the record. A v2 file is
//! refused by the builds that know only v1 (a known type in an unknown version), rather
//! than skipped, which would read the run as one of equal spheres.

use serde::{Deserialize, Serialize};

/// Channel of the run's geometry and constants.
pub const CHANNEL_GEOMETRY: &str = "/geometry";
/// Schema name of [`Geometry`] without per-particle diameters (equal spheres).
pub const SCHEMA_GEOMETRY: &str = "vlayer.Geometry/v1";
/// Schema name of [`Geometry`] with per-particle diameters (a polydisperse run).
pub const SCHEMA_GEOMETRY_V2: &str = "vlayer.Geometry/v2";

/// Largest relative difference allowed between a v2 record's `diameter` and the number
/// mean of its `diameters` (room for the summation order of whoever computed the mean).
pub const MEAN_DIAMETER_TOLERANCE: f64 = 1e-9;

/// Geometry and constants of a run (SI units), as written on `/geometry`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Geometry {
    /// Simulated time of the file's first step, s.
    pub time: f64,
    /// The file's first integration step (0 for a fresh run).
    pub step: u64,
    /// Number of spheres N.
    pub count: u64,
    /// Sphere diameter σ, m; in a polydisperse run (v2) the number mean of `diameters`.
    pub diameter: f64,
    /// Sphere mass m, kg.
    pub mass: f64,
    /// Plate-to-plate gap h, m.
    pub gap: f64,
    /// Side boundary code ([`BOUNDARY_CODES`]).
    pub boundary: u8,
    /// Its sizes, m: `[lx, ly]` for a periodic box, `[diameter]` for a circular cell.
    pub boundary_size: Vec<f64>,
    /// ρ = N/N_max, N_max = A_p/((√3/2)σ²) with A_p the plate area.
    pub packing_fraction: f64,
    /// Gravity g, m/s².
    pub gravity: f64,
    /// Drive frequency ν, Hz.
    pub frequency: f64,
    /// Drive phase φ at t = 0, rad.
    pub drive_phase: f64,
    /// How Γ gives the plate's amplitude ([`AMPLITUDE_CONVENTIONS`]).
    pub amplitude_convention: u8,
    /// Drive phase at which particle frames are taken, rad in [0, 2π).
    pub frame_phase: f64,
    /// Drive periods between particle frames.
    pub frame_every_periods: u32,
    /// Protocol code ([`PROTOCOL_CODES`]).
    pub protocol: u8,
    /// The protocol's Γ levels as the scene wrote them, in order.
    pub levels: Vec<f64>,
    /// Scheduled duration of each level, s, for fixed and step protocols; empty for a
    /// ramp, whose levels end when the steady-state rule and the measurement say so.
    pub stage_durations: Vec<f64>,
    /// Unit system of every message.
    pub units: String,
    /// Per-particle diameters by particle id, m (element i is particle i's), for a
    /// polydisperse run; empty for a run of equal spheres. Not a v1 field: a record
    /// with diameters is written as `vlayer.Geometry/v2`, their count and values
    /// following `units` (see [`Geometry::with_diameters`]).
    #[serde(skip)]
    pub diameters: Vec<f64>,
}

/// The side boundary codes of [`Geometry::boundary`]: (code, name, sizes).
pub const BOUNDARY_CODES: [(u8, &str, &str); 2] =
    [(0, "periodic", "lx ly"), (1, "circular", "diameter")];

/// The protocol codes of [`Geometry::protocol`]: (code, name).
pub const PROTOCOL_CODES: [(u8, &str); 3] = [(0, "fixed"), (1, "step"), (2, "ramp")];

/// The amplitude conventions of [`Geometry::amplitude_convention`]: (code, meaning).
pub const AMPLITUDE_CONVENTIONS: [(u8, &str); 1] = [(
    0,
    "plate z = A sin(omega t + phi), Gamma = A omega^2 / g (A is half the peak-to-peak travel)",
)];

/// The side boundary of a run: the one type for it, which the scene resolves to
/// (`simulate::scene::Boundary` is this type) and the geometry record carries. Its serde
/// form (`{"Periodic":{"lx":…,"ly":…}}`, `{"Circular":{"diameter":…}}`) is the one every
/// archive's `scene_json` holds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Boundary {
    /// Periodic box [0, lx) × [0, ly), m.
    Periodic { lx: f64, ly: f64 },
    /// Circular side wall of this diameter, centred on the origin, m.
    Circular { diameter: f64 },
}

/// What the `/geometry` record says of a run's Γ protocol: its kind and times (a ramp's
/// levels are [`Geometry::levels`]). The scene's protocol, with its steady-state rule, is
/// the simulator's own type; this is the archive's summary of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ProtocolSummary {
    /// One Γ for `duration` s.
    Fixed { gamma: f64, duration: f64 },
    /// Γ = `gamma` for `duration` s, then `gamma_after` for `duration_after` s.
    Step {
        gamma: f64,
        duration: f64,
        gamma_after: f64,
        duration_after: f64,
    },
    /// A staircase of Γ levels ([`Geometry::levels`]).
    Ramp,
}

/// A geometry message whose values do not make a run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    #[error("`{field}` = {value} is not defined by {SCHEMA_GEOMETRY} (allowed: {allowed})")]
    UnknownCode {
        field: &'static str,
        value: u8,
        allowed: String,
    },
    #[error("`{field}` holds {found} values, but {what} needs {expected}")]
    Length {
        field: &'static str,
        found: usize,
        expected: usize,
        what: &'static str,
    },
    #[error("`{field}` = {value} is not a positive finite number")]
    NotPositive { field: &'static str, value: f64 },
    #[error(
        "`diameters` holds {found} values, but {SCHEMA_GEOMETRY_V2} needs one per particle: \
         count = {count}"
    )]
    DiameterCount { found: usize, count: u64 },
    #[error(
        "`diameters[{id}]` (particle {id}) = {value} is not a positive finite number of metres"
    )]
    BadDiameter { id: usize, value: f64 },
    #[error(
        "`diameter` = {diameter} m is not the number mean of `diameters` ({mean} m), which \
         {SCHEMA_GEOMETRY_V2} requires (relative tolerance {MEAN_DIAMETER_TOLERANCE:e})"
    )]
    MeanDiameter { diameter: f64, mean: f64 },
}

fn allowed(codes: impl IntoIterator<Item = (u8, &'static str)>) -> String {
    codes
        .into_iter()
        .map(|(code, name)| format!("{code} {name}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn length(
    field: &'static str,
    values: &[f64],
    expected: usize,
    what: &'static str,
) -> Result<(), GeometryError> {
    if values.len() == expected {
        Ok(())
    } else {
        Err(GeometryError::Length {
            field,
            found: values.len(),
            expected,
            what,
        })
    }
}

fn positive(field: &'static str, value: f64) -> Result<f64, GeometryError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(GeometryError::NotPositive { field, value })
    }
}

/// What [`Geometry::new`] takes besides the boundary and the protocol.
#[derive(Debug, Clone, PartialEq)]
pub struct GeometryValues {
    pub time: f64,
    pub step: u64,
    pub count: u64,
    pub diameter: f64,
    pub mass: f64,
    pub gap: f64,
    pub packing_fraction: f64,
    pub gravity: f64,
    pub frequency: f64,
    pub drive_phase: f64,
    pub frame_phase: f64,
    pub frame_every_periods: u32,
    pub units: String,
}

impl Geometry {
    /// A message of these values; `levels` are the protocol's Γ levels (a ramp's every
    /// level, the others' one or two), with the amplitude convention of this build.
    pub fn new(
        values: GeometryValues,
        boundary: Boundary,
        protocol: ProtocolSummary,
        levels: Vec<f64>,
    ) -> Self {
        let (boundary, boundary_size) = match boundary {
            Boundary::Periodic { lx, ly } => (0, vec![lx, ly]),
            Boundary::Circular { diameter } => (1, vec![diameter]),
        };
        let (protocol, stage_durations) = match protocol {
            ProtocolSummary::Fixed { duration, .. } => (0, vec![duration]),
            ProtocolSummary::Step {
                duration,
                duration_after,
                ..
            } => (1, vec![duration, duration_after]),
            ProtocolSummary::Ramp => (2, Vec::new()),
        };
        let GeometryValues {
            time,
            step,
            count,
            diameter,
            mass,
            gap,
            packing_fraction,
            gravity,
            frequency,
            drive_phase,
            frame_phase,
            frame_every_periods,
            units,
        } = values;
        Geometry {
            time,
            step,
            count,
            diameter,
            mass,
            gap,
            boundary,
            boundary_size,
            packing_fraction,
            gravity,
            frequency,
            drive_phase,
            amplitude_convention: 0,
            frame_phase,
            frame_every_periods,
            protocol,
            levels,
            stage_durations,
            units,
            diameters: Vec::new(),
        }
    }

    /// The same record carrying per-particle diameters (by id, m): written as v2. Empty = v1.
    pub fn with_diameters(self, diameters: Vec<f64>) -> Geometry {
        Geometry { diameters, ..self }
    }

    /// The per-particle diameters of a v2 record; None for v1 (monodisperse).
    pub fn diameters(&self) -> Option<&[f64]> {
        (!self.diameters.is_empty()).then_some(self.diameters.as_slice())
    }

    /// The schema this record is written with: v2 when it carries diameters, else v1.
    pub fn kind(&self) -> crate::SchemaKind {
        if self.diameters.is_empty() {
            crate::SchemaKind::Geometry
        } else {
            crate::SchemaKind::GeometryV2
        }
    }

    /// The record's bytes in the layout of its version ([`Geometry::kind`]): v1's
    /// fields, and for v2 the diameters after them.
    pub fn encode(&self) -> Result<Vec<u8>, crate::CodecError> {
        // `diameters` is not a serde field: `self` encodes as exactly v1's fields.
        if self.diameters.is_empty() {
            crate::encode(self)
        } else {
            crate::encode(&(self, &self.diameters))
        }
    }

    /// Decodes a record of schema `kind` (v1 or v2; any other kind is refused).
    pub fn decode(kind: crate::SchemaKind, bytes: &[u8]) -> Result<Geometry, crate::CodecError> {
        match kind {
            crate::SchemaKind::Geometry => crate::decode(bytes),
            crate::SchemaKind::GeometryV2 => {
                let (g, diameters): (Geometry, Vec<f64>) = crate::decode(bytes)?;
                if diameters.is_empty() {
                    // It would read back as, and re-encode to, a v1 record.
                    return Err(crate::CodecError::Invalid {
                        schema: SCHEMA_GEOMETRY_V2,
                        reason: "it holds no diameters; a record of equal spheres is v1",
                    });
                }
                Ok(g.with_diameters(diameters))
            }
            other => Err(crate::CodecError::Invalid {
                schema: other.name(),
                reason: "it is not a geometry schema",
            }),
        }
    }

    /// The side boundary, with its sizes checked.
    pub fn boundary(&self) -> Result<Boundary, GeometryError> {
        let s = &self.boundary_size;
        match self.boundary {
            0 => {
                length("boundary_size", s, 2, "a periodic box (lx, ly)")?;
                Ok(Boundary::Periodic {
                    lx: positive("boundary_size", s[0])?,
                    ly: positive("boundary_size", s[1])?,
                })
            }
            1 => {
                length("boundary_size", s, 1, "a circular cell (diameter)")?;
                Ok(Boundary::Circular {
                    diameter: positive("boundary_size", s[0])?,
                })
            }
            value => Err(GeometryError::UnknownCode {
                field: "boundary",
                value,
                allowed: allowed(BOUNDARY_CODES.map(|(code, name, _)| (code, name))),
            }),
        }
    }

    /// The protocol, with its levels and durations checked against its kind.
    pub fn protocol(&self) -> Result<ProtocolSummary, GeometryError> {
        let (l, d) = (&self.levels, &self.stage_durations);
        match self.protocol {
            0 => {
                length("levels", l, 1, "a fixed protocol")?;
                length("stage_durations", d, 1, "a fixed protocol")?;
                Ok(ProtocolSummary::Fixed {
                    gamma: l[0],
                    duration: d[0],
                })
            }
            1 => {
                length("levels", l, 2, "a step protocol")?;
                length("stage_durations", d, 2, "a step protocol")?;
                Ok(ProtocolSummary::Step {
                    gamma: l[0],
                    duration: d[0],
                    gamma_after: l[1],
                    duration_after: d[1],
                })
            }
            2 => {
                length("stage_durations", d, 0, "a ramp")?;
                Ok(ProtocolSummary::Ramp)
            }
            value => Err(GeometryError::UnknownCode {
                field: "protocol",
                value,
                allowed: allowed(PROTOCOL_CODES),
            }),
        }
    }

    /// Checks the amplitude convention code, that σ, m, h are positive numbers, the
    /// boundary and protocol, and for a v2 record its diameters: one per particle, each
    /// positive and finite, with σ their number mean.
    pub fn check(&self) -> Result<(), GeometryError> {
        if !AMPLITUDE_CONVENTIONS
            .iter()
            .any(|(code, _)| *code == self.amplitude_convention)
        {
            return Err(GeometryError::UnknownCode {
                field: "amplitude_convention",
                value: self.amplitude_convention,
                allowed: allowed(AMPLITUDE_CONVENTIONS.map(|(code, _)| (code, "see the schema"))),
            });
        }
        positive("diameter", self.diameter)?;
        positive("mass", self.mass)?;
        positive("gap", self.gap)?;
        self.boundary()?;
        self.protocol()?;
        self.check_diameters()
    }

    fn check_diameters(&self) -> Result<(), GeometryError> {
        let Some(d) = self.diameters() else {
            return Ok(());
        };
        if d.len() as u64 != self.count {
            return Err(GeometryError::DiameterCount {
                found: d.len(),
                count: self.count,
            });
        }
        if let Some((id, &value)) = d
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && **v > 0.0))
        {
            return Err(GeometryError::BadDiameter { id, value });
        }
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        if (self.diameter - mean).abs() > MEAN_DIAMETER_TOLERANCE * mean {
            return Err(GeometryError::MeanDiameter {
                diameter: self.diameter,
                mean,
            });
        }
        Ok(())
    }
}

/// A v2 record's diameters must be one per particle (the reader checks it on every
/// record, as it checks the frames' arrays); their values are [`Geometry::check`]'s.
impl crate::ChannelMessage for Geometry {
    fn schema_kind(&self, _row: crate::SchemaKind) -> crate::SchemaKind {
        self.kind()
    }

    fn encode_message(&self) -> Result<Vec<u8>, crate::CodecError> {
        self.encode()
    }

    fn decode_kind(kind: crate::SchemaKind, bytes: &[u8]) -> Result<Self, crate::CodecError> {
        Geometry::decode(kind, bytes)
    }

    fn check_shape(&self) -> Result<(), crate::ShapeError> {
        let (found, count) = (self.diameters.len(), self.count);
        if found == 0 || found as u64 == count {
            Ok(())
        } else {
            Err(crate::ShapeError {
                field: "diameters",
                found,
                expected: usize::try_from(count).unwrap_or(usize::MAX),
                particles: usize::try_from(count).unwrap_or(usize::MAX),
                optional: true,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn sample(
        boundary: Boundary,
        protocol: ProtocolSummary,
        levels: Vec<f64>,
    ) -> Geometry {
        Geometry::new(
            GeometryValues {
                time: 0.0,
                step: 0,
                count: 48,
                diameter: 1.5875e-3,
                mass: 1.65e-5,
                gap: 1.75 * 1.5875e-3,
                packing_fraction: 0.8,
                gravity: 9.81,
                frequency: 60.0,
                drive_phase: 0.0,
                frame_phase: 0.0,
                frame_every_periods: 1,
                units: "SI".into(),
            },
            boundary,
            protocol,
            levels,
        )
    }

    #[test]
    fn boundary_and_protocol_round_trip_through_the_codes() {
        let boundaries = [
            Boundary::Periodic { lx: 0.05, ly: 0.04 },
            Boundary::Circular { diameter: 0.1 },
        ];
        let protocols = [
            (
                ProtocolSummary::Fixed {
                    gamma: 2.0,
                    duration: 3.0,
                },
                vec![2.0],
            ),
            (
                ProtocolSummary::Step {
                    gamma: 2.0,
                    duration: 3.0,
                    gamma_after: 3.5,
                    duration_after: 1.0,
                },
                vec![2.0, 3.5],
            ),
            (ProtocolSummary::Ramp, vec![1.8, 1.85, 1.9]),
        ];
        for b in boundaries {
            for (p, levels) in &protocols {
                let g = sample(b, *p, levels.clone());
                assert_eq!(g.boundary(), Ok(b));
                assert_eq!(g.protocol(), Ok(*p));
                assert_eq!(g.check(), Ok(()));
            }
        }
    }

    #[test]
    fn bad_values_are_named() {
        let ramp = || {
            sample(
                Boundary::Circular { diameter: 0.1 },
                ProtocolSummary::Ramp,
                vec![1.0],
            )
        };
        let mut g = ramp();
        g.boundary = 7;
        let err = g.check().unwrap_err().to_string();
        assert!(
            err.contains("`boundary` = 7") && err.contains("1 circular"),
            "{err}"
        );
        let mut g = ramp();
        g.boundary_size = vec![0.1, 0.2];
        let err = g.boundary().unwrap_err().to_string();
        assert!(
            err.contains("holds 2 values") && err.contains("needs 1"),
            "{err}"
        );
        let mut g = ramp();
        g.protocol = 0;
        assert!(matches!(
            g.protocol(),
            Err(GeometryError::Length {
                field: "stage_durations",
                ..
            })
        ));
        let mut g = ramp();
        g.mass = f64::NAN;
        assert!(g.check().unwrap_err().to_string().contains("`mass`"));
        let mut g = ramp();
        g.amplitude_convention = 1;
        assert!(
            g.check()
                .unwrap_err()
                .to_string()
                .contains("amplitude_convention")
        );
    }
}
