//! The schema records: which message types exist, and the plain-text byte layout of each.
//!
//! The text returned by [`SchemaKind::text`] is stored as the data of the message's MCAP
//! schema record. It is the archive's own documentation, written for a reader who has
//! only the file, no code and no network: every byte offset of every message follows
//! from it. Tests check each statement of offsets against the real encoder, and the
//! Python interop test runs the numpy recipe it contains.

use crate::{FORMAT_VERSION, KNOWN_VERSIONS};

pub use crate::channels::SchemaKind;

impl SchemaKind {
    /// Looks a schema name up, refusing unknown message types and unknown versions.
    pub fn from_name(name: &str) -> Result<Self, SchemaNameError> {
        if let Some(kind) = Self::ALL.into_iter().find(|kind| kind.name() == name) {
            return Ok(kind);
        }
        let Some((base, version)) = name.rsplit_once('/') else {
            return Err(SchemaNameError::Unversioned {
                name: name.to_owned(),
            });
        };
        let versions: Vec<&str> = Self::ALL
            .into_iter()
            .filter_map(|kind| kind.name().rsplit_once('/'))
            .filter(|(b, _)| *b == base)
            .map(|(_, v)| v)
            .collect();
        if !versions.is_empty() {
            Err(SchemaNameError::UnsupportedVersion {
                name: name.to_owned(),
                found: version.to_owned(),
                known: versions.join(", "),
            })
        } else {
            Err(SchemaNameError::Unknown {
                name: name.to_owned(),
                known: Self::ALL.iter().map(|kind| kind.name()).collect(),
            })
        }
    }
}

impl std::fmt::Display for SchemaKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Checks that a schema name is one this build can decode (see [`SchemaKind::from_name`]).
pub fn check_schema_name(name: &str) -> Result<SchemaKind, SchemaNameError> {
    SchemaKind::from_name(name)
}

/// The layout text of a schema, or `None` for a name this build does not know.
pub fn schema_text(schema_name: &str) -> Option<&'static str> {
    SchemaKind::from_name(schema_name)
        .ok()
        .map(SchemaKind::text)
}

/// The versions this build reads, written as in schema names: `v1`, `v1, v2`, ….
pub fn known_versions() -> String {
    KNOWN_VERSIONS
        .iter()
        .map(|v| format!("v{v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Why a schema name was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SchemaNameError {
    #[error(
        "schema `{name}` is version {found} of its format, but this build of vlayer reads only \
         {known} of it (written by format version {FORMAT_VERSION}); use a newer vlayer to \
         read it"
    )]
    UnsupportedVersion {
        name: String,
        found: String,
        /// The versions of that message type this build reads: `v1`, `v1, v2`, ….
        known: String,
    },
    #[error("unknown schema `{name}`; this build of vlayer knows {}", known.join(", "))]
    Unknown {
        name: String,
        known: Vec<&'static str>,
    },
    #[error("schema name `{name}` has no `/v<version>` suffix, so it is not a vlayer schema")]
    Unversioned { name: String },
}

/// Rules shared by every message; expands to a string literal so that `concat!` can use it.
macro_rules! encoding_rules {
    () => {
        "ENCODING
Message encoding `bincode2-fixint-le`. A message is its fields in the order listed
below, packed back to back: no padding, no alignment, no field names or tags.
  f64     IEEE 754 binary64, 8 bytes, little-endian
  f32     IEEE 754 binary32, 4 bytes, little-endian
  u64     unsigned integer, 8 bytes, little-endian
  u32     unsigned integer, 4 bytes, little-endian
  u8      unsigned integer, 1 byte
  T x n   n values of type T back to back. Every array, and every text, is preceded
          by a u64 holding its element count (for a text: its byte count, the text
          being UTF-8 with no terminator); the tables list that count as a row.
The last field ends exactly at the end of the message; nothing follows it. Byte offsets
below count from the first byte of the message data. (This is what the Rust crate
bincode 2.0 writes through serde with config::standard().with_fixed_int_encoding()
.with_little_endian(); the description above is complete without it.)

TIME
Every message's MCAP log_time and publish_time are its simulated time in integer
nanoseconds, round(time * 1e9), where `time` is the message's first field. The MCAP
sequence number counts the messages of each channel from 0.

UNITS
SI throughout: metre, second, kilogram, joule, newton, radian. Angles in radians,
angular velocities in rad/s. Gamma is the dimensionless drive strength
A omega^2 / g (plate amplitude A, angular frequency omega, gravity g). The `run`
metadata record of the file repeats the unit system in its `units` key.
"
    };
}

/// Text common to both particle-frame schemas; `$real` and `$size` name the float type.
macro_rules! particle_frame_text {
    ($name:literal, $real:literal, $size:literal, $numpy:literal) => {
        concat!(
            $name,
            " -- particle states of one frame, ",
            $real,
            " values
Channel /particles: one message per recorded frame. The `frame_precision` key of the
`run` metadata record says whether this file's frames are f32 or f64.

",
            encoding_rules!(),
            "
FIELDS
N is the number of particles, M the number of spin values (3N, or 0 when the run has
no particle rotation), s = ",
            $size,
            " (the size of one ",
            $real,
            ").
  offset                 type          field        meaning
  0                      f64           time         simulated time, s (step * dt)
  8                      u64           step         integration step
  16                     f64           drive_phase  drive phase omega t + phi reduced to [0, 2 pi), rad
  24                     f64           gamma        commanded Gamma at this frame
  32                     f64           plate_z      bottom-plate position, m
  40                     u64           N            count of ids
  48                     u32 x N       ids          stable particle ids, 0..N, one per particle
  48 + 4N                u64           3N           count of position values
  56 + 4N                ",
            $real,
            " x 3N      position     m, lab frame, z measured from the rest position of
                                                    the bottom plate
  56 + 4N + 3Ns          u64           3N           count of velocity values
  64 + 4N + 3Ns          ",
            $real,
            " x 3N      velocity     m/s
  64 + 4N + 6Ns          u64           M            count of spin values (3N or 0)
  72 + 4N + 6Ns          ",
            $real,
            " x M       spin         angular velocity, rad/s
  72 + 4N + 6Ns + Ms     (end of message)
Each of position, velocity and spin is interleaved per particle,
x0 y0 z0 x1 y1 z1 ..., in the order of `ids`: particle ids[i] has its x, y, z at
array elements 3i, 3i+1, 3i+2. Particle order may differ between frames; use `ids`
to follow a particle. The offsets are not aligned to the element size; read them
as unaligned little-endian values (numpy does this by itself).

NUMPY RECIPE
Decodes one message; `data` is the MCAP message data as bytes. Each array is read
through its stored count, so the recipe also checks the layout.
BEGIN PYTHON
import struct
import numpy as np

def decode_particle_frame(data, real=\"",
            $numpy,
            "\"):
    # real: \"<f4\" for vlayer.ParticleFrame32, \"<f8\" for vlayer.ParticleFrame64
    time, step, drive_phase, gamma, plate_z = struct.unpack_from(\"<dQddd\", data, 0)
    offset = 40
    arrays = []
    for dtype in (\"<u4\", real, real, real):
        (count,) = struct.unpack_from(\"<Q\", data, offset)
        offset += 8
        arrays.append(np.frombuffer(data, dtype=dtype, count=count, offset=offset))
        offset += count * np.dtype(dtype).itemsize
    if offset != len(data):
        raise ValueError(\"not a particle frame: %d bytes left over\" % (len(data) - offset))
    ids, position, velocity, spin = arrays
    return {
        \"time\": time, \"step\": step, \"drive_phase\": drive_phase,
        \"gamma\": gamma, \"plate_z\": plate_z, \"ids\": ids,
        \"position\": position.reshape(-1, 3),
        \"velocity\": velocity.reshape(-1, 3),
        \"spin\": spin.reshape(-1, 3),
    }
END PYTHON
"
        )
    };
}

pub(crate) const TEXT_PARTICLES_F32: &str =
    particle_frame_text!("vlayer.ParticleFrame32/v1", "f32", "4", "<f4");
pub(crate) const TEXT_PARTICLES_F64: &str =
    particle_frame_text!("vlayer.ParticleFrame64/v1", "f64", "8", "<f8");

pub(crate) const TEXT_PLATE: &str = concat!(
    "vlayer.PlateSample/v1 -- state of the vibrating plates at one instant
Channel /plate: sampled several times per drive period, finely enough to resolve the
sine. Both plates move together; the top plate sits at position + gap, the gap being
a constant of the scene (see the `scene_json` key of the `run` metadata record).

",
    encoding_rules!(),
    "
FIELDS (fixed size: every message is 48 bytes)
  offset  type  field         meaning
  0       f64   time          simulated time, s
  8       u64   step          integration step
  16      f64   position      bottom-plate displacement A sin(omega t + phi), m
  24      f64   velocity      bottom-plate velocity, m/s
  32      f64   acceleration  bottom-plate acceleration, m/s^2
  40      f64   gamma         commanded Gamma
  48      (end of message)

NUMPY RECIPE
BEGIN PYTHON
import numpy as np
PLATE_DTYPE = np.dtype([(\"time\", \"<f8\"), (\"step\", \"<u8\"), (\"position\", \"<f8\"),
                        (\"velocity\", \"<f8\"), (\"acceleration\", \"<f8\"), (\"gamma\", \"<f8\")])
def decode_plate_sample(data):
    return np.frombuffer(data, dtype=PLATE_DTYPE, count=1)[0]
END PYTHON
"
);

pub(crate) const TEXT_EVENT: &str = concat!(
    "vlayer.ProtocolEvent/v1 -- one event of the run protocol
Channel /events: written when something happens to the run as a whole (start, a
change of the commanded Gamma, steady state, measurement windows, end).

",
    encoding_rules!(),
    "
FIELDS
L is the byte length of the detail text.
  offset  type        field   meaning
  0       f64         time    simulated time of the event, s
  8       u64         step    integration step
  16      u8          kind    event code, see the table below
  17      u32         stage   index of the protocol stage (Gamma level), from 0
  21      f64         gamma   commanded Gamma after the event
  29      u64         L       byte length of detail
  37      u8 x L      detail  human-readable explanation, UTF-8
  37 + L  (end of message)

EVENT CODES (field `kind`)
  code  name                      meaning
  0     run_started               a new run began (first event of a fresh run)
  1     gamma_changed             the commanded Gamma was set to `gamma`; a new stage begins
  2     steady_state_reached      the current stage reached a statistically steady state
  3     steady_state_not_reached  the stage ended without reaching a steady state
  4     measurement_started       the measurement window of the stage begins here
  5     measurement_ended         the measurement window of the stage ends here
  6     run_finished              the protocol completed normally
  7     run_interrupted           the run was stopped before the protocol completed
  8     resumed                   the run continued from a checkpoint at `step`
  9     run_failed                the run stopped on an error (`detail` says which)
A code outside this table is not defined by version v1.
"
);

pub(crate) const TEXT_DIAGNOSTICS: &str = concat!(
    "vlayer.Diagnostics/v1 -- run diagnostics over one drive period
Channel /diagnostics: one message at the end of every drive period. Energies and
temperatures are in joules. The last two fields measure the computer, not the
physics, and differ between otherwise identical runs.

",
    encoding_rules!(),
    "
FIELDS (fixed size: every message is 136 bytes, all f64 except `step`)
  offset  type  field                       meaning
  0       f64   time                        end of the period, s
  8       u64   step                        integration step at the end of the period
  16      f64   gamma                       commanded Gamma
  24      f64   kinetic_xy                  sum of m (vx^2 + vy^2)/2 at the end of the period, J
  32      f64   kinetic_z                   sum of m vz^2/2 at the end of the period, J
  40      f64   kinetic_rot                 sum of I |w|^2/2 at the end of the period, J
  48      f64   potential_gravity           sum of m g z (z from the bottom plate's rest
                                            position) at the end of the period, J
  56      f64   potential_elastic           sum of k delta^2/2 over particle-particle and
                                            particle-wall contacts (delta the overlap) at the
                                            end of the period, J
  64      f64   temperature_xy              T_xy = m <|v_xy - mean v_xy|^2>/2 at the end of the
                                            period, J
  72      f64   temperature_z               T_z = m <(v_z - mean v_z)^2> at the end of the period,
                                            mean v_z the layer's centre-of-mass vertical
                                            velocity, J
  80      f64   contacts_per_particle       particle-particle contacts per particle (each contact
                                            counted once), end of the period
  88      f64   wall_contacts_per_particle  particle-wall contacts per particle, end of the period
  96      f64   max_overlap                 largest overlap during the period, in units of the
                                            particle diameter sigma
  104     f64   energy_injected             work done by the plates and side wall on the particles
                                            during the period, J
  112     f64   energy_dissipated           energy dissipated by contact damping and friction
                                            during the period, J
  120     f64   wall_seconds                wall-clock seconds spent on the period
  128     f64   particle_steps_per_second   particle-steps per wall-clock second over the period
  136     (end of message)

NUMPY RECIPE
BEGIN PYTHON
import numpy as np
DIAGNOSTICS_DTYPE = np.dtype([(\"time\", \"<f8\"), (\"step\", \"<u8\")] + [(name, \"<f8\") for name in (
    \"gamma\", \"kinetic_xy\", \"kinetic_z\", \"kinetic_rot\", \"potential_gravity\",
    \"potential_elastic\", \"temperature_xy\", \"temperature_z\",
    \"contacts_per_particle\", \"wall_contacts_per_particle\", \"max_overlap\", \"energy_injected\",
    \"energy_dissipated\", \"wall_seconds\", \"particle_steps_per_second\")])
def decode_diagnostics(data):
    return np.frombuffer(data, dtype=DIAGNOSTICS_DTYPE, count=1)[0]
END PYTHON
"
);

pub(crate) const TEXT_CHECKPOINT: &str = concat!(
    "vlayer.Checkpoint/v1 -- the complete state needed to resume a run bit for bit
Channel /checkpoint: written every so often and at the end of a run. All particle
values are f64 so that a resumed run continues exactly as the original would have.

",
    encoding_rules!(),
    "
FIELDS
N is the number of particles, M the number of spin values and R the number of torque
values (each 3N, or 0 when the run has no particle rotation), L the byte length of
protocol_state. Write P = 24 + 4N for the end of `ids`.
  offset                    type       field           meaning
  0                         f64        time            simulated time, s
  8                         u64        step            integration step at which the state holds
  16                        u64        N               count of ids
  24                        u32 x N    ids             stable particle ids
  P                         u64        3N              count of position values
  P + 8                     f64 x 3N   position        m, as integrated (see below)
  P + 8 + 24N               u64        3N              count of velocity values
  P + 16 + 24N              f64 x 3N   velocity        m/s, at `step`
  P + 16 + 48N              u64        M               count of spin values
  P + 24 + 48N              f64 x M    spin            angular velocity, rad/s, at `step`
  P + 24 + 48N + 8M         u64        3N              count of force values
  P + 32 + 48N + 8M         f64 x 3N   force           force on each particle at `step`, N
  P + 32 + 72N + 8M         u64        R               count of torque values
  P + 40 + 72N + 8M         f64 x R    torque          torque on each particle at `step`, N m
  P + 40 + 72N + 8M + 8R    u64        L               byte length of protocol_state
  P + 48 + 72N + 8M + 8R    u8 x L     protocol_state  JSON text: the protocol's position and the
                                                       recorder's counters
  P + 48 + 72N + 8M + 8R + L  (end of message)
Arrays are interleaved per particle (x0 y0 z0 x1 y1 z1 ...) in the order of `ids`,
which is the engine's memory order (particles sorted by cell), not increasing id: use
`ids` to map slot k to its particle. Periodic positions are wrapped into the box every
1024 steps only, so between wraps they may lie a little outside it (wrap with
x mod L_x, y mod L_y to place them). Resuming from this state, in this order,
reproduces the uninterrupted run bit for bit.
"
);

pub(crate) const TEXT_GEOMETRY: &str = concat!(
    "vlayer.Geometry/v1 -- the run's geometry and constants
Channel /geometry: one message, the first message of the file (a resumed run's file
repeats it at its first step). It holds what a reader needs to analyse the particle
frames without the scene: the spheres, the gap, the side boundary, the drive and the
protocol's Gamma levels. Files written before this channel existed lack it; their
`run` metadata record's `scene_json` holds the same values.

",
    encoding_rules!(),
    "
FIELDS
B is the number of boundary sizes (2 for a periodic box, 1 for a circular cell), G the
number of Gamma levels, D the number of stage durations (G for the fixed and step
protocols, 0 for a ramp) and L the byte length of units. Write P = 57 + 8B for the
end of `boundary_size`.
  offset               type      field                 meaning
  0                    f64       time                  simulated time of the file's first step, s
  8                    u64       step                  the file's first integration step (0 for a
                                                       fresh run)
  16                   u64       count                 number of spheres N
  24                   f64       diameter              sphere diameter sigma, m
  32                   f64       mass                  sphere mass m, kg
  40                   f64       gap                   plate-to-plate gap h, m
  48                   u8        boundary              side boundary code, see below
  49                   u64       B                     count of boundary sizes
  57                   f64 x B   boundary_size         m: lx ly (periodic box [0, lx) x [0, ly)) or
                                                       the diameter of a circular cell centred on
                                                       the origin
  P                    f64       packing_fraction      rho = N / N_max, N_max = A_p / ((sqrt(3)/2)
                                                       sigma^2), A_p the plate area
  P + 8                f64       gravity               g, m/s^2
  P + 16               f64       frequency             drive frequency nu, Hz (omega = 2 pi nu)
  P + 24               f64       drive_phase           drive phase phi at t = 0, rad
  P + 32               u8        amplitude_convention  how Gamma gives the plate motion, see below
  P + 33               f64       frame_phase           drive phase (omega t + phi mod 2 pi) at which
                                                       particle frames are taken, rad
  P + 41               u32       frame_every_periods   drive periods between particle frames
  P + 45               u8        protocol              protocol code, see below
  P + 46               u64       G                     count of Gamma levels
  P + 54               f64 x G   levels                the protocol's Gamma levels as the scene
                                                       wrote them, in order
  P + 54 + 8G          u64       D                     count of stage durations
  P + 62 + 8G          f64 x D   stage_durations       scheduled duration of each level, s
  P + 62 + 8G + 8D     u64       L                     byte length of units
  P + 70 + 8G + 8D     u8 x L    units                 unit system of every message, UTF-8
  P + 70 + 8G + 8D + L  (end of message)

BOUNDARY CODES (field `boundary`)
  0  periodic  boundary_size = lx ly
  1  circular  boundary_size = diameter

PROTOCOL CODES (field `protocol`)
  0  fixed  one level for stage_durations[0] s
  1  step   levels[0] for stage_durations[0] s, then levels[1] for stage_durations[1] s
  2  ramp   a staircase of levels; each ends when the steady-state rule and the
            measurement say so (the /events channel marks them), so D = 0

AMPLITUDE CONVENTIONS (field `amplitude_convention`)
  0  plate z = A sin(omega t + phi), Gamma = A omega^2 / g (A is half the peak-to-peak
     travel)
A code outside these tables is not defined by version v1.
"
);

pub(crate) const TEXT_GEOMETRY_V2: &str = concat!(
    "vlayer.Geometry/v2 -- the geometry and constants of a run of unequal spheres
Channel /geometry: one message, the first message of the file (a resumed run's file
repeats it at its first step), written instead of vlayer.Geometry/v1 by a polydisperse
run. Its fields are those of vlayer.Geometry/v1, in the same order and with the same
meaning, followed by the diameter of every particle. `diameter` is the number mean of
`diameters` (to a relative 1e-9). A run of equal spheres writes vlayer.Geometry/v1.

",
    encoding_rules!(),
    "
FIELDS
B is the number of boundary sizes (2 for a periodic box, 1 for a circular cell), G the
number of Gamma levels, D the number of stage durations (G for the fixed and step
protocols, 0 for a ramp), L the byte length of units and N the number of spheres
(`count`). Write P = 57 + 8B for the end of `boundary_size` and Q = P + 70 + 8G + 8D + L
for the end of `units`.
  offset               type      field                 meaning
  0                    f64       time                  simulated time of the file's first step, s
  8                    u64       step                  the file's first integration step (0 for a
                                                       fresh run)
  16                   u64       count                 number of spheres N
  24                   f64       diameter              number-mean sphere diameter sigma, m
  32                   f64       mass                  sphere mass m, kg, as in v1 (the resolved
                                                       scene says how the particles' masses
                                                       follow from their diameters)
  40                   f64       gap                   plate-to-plate gap h, m
  48                   u8        boundary              side boundary code, see below
  49                   u64       B                     count of boundary sizes
  57                   f64 x B   boundary_size         m: lx ly (periodic box [0, lx) x [0, ly)) or
                                                       the diameter of a circular cell centred on
                                                       the origin
  P                    f64       packing_fraction      rho = N / N_max, N_max = A_p / ((sqrt(3)/2)
                                                       sigma^2), A_p the plate area
  P + 8                f64       gravity               g, m/s^2
  P + 16               f64       frequency             drive frequency nu, Hz (omega = 2 pi nu)
  P + 24               f64       drive_phase           drive phase phi at t = 0, rad
  P + 32               u8        amplitude_convention  how Gamma gives the plate motion, see below
  P + 33               f64       frame_phase           drive phase (omega t + phi mod 2 pi) at which
                                                       particle frames are taken, rad
  P + 41               u32       frame_every_periods   drive periods between particle frames
  P + 45               u8        protocol              protocol code, see below
  P + 46               u64       G                     count of Gamma levels
  P + 54               f64 x G   levels                the protocol's Gamma levels as the scene
                                                       wrote them, in order
  P + 54 + 8G          u64       D                     count of stage durations
  P + 62 + 8G          f64 x D   stage_durations       scheduled duration of each level, s
  P + 62 + 8G + 8D     u64       L                     byte length of units
  P + 70 + 8G + 8D     u8 x L    units                 unit system of every message, UTF-8
  Q                    u64       N                     count of diameters (equal to count)
  Q + 8                f64 x N   diameters             diameter of each sphere by particle id,
                                                       m: element i is particle i's; each
                                                       positive and finite
  Q + 8 + 8N           (end of message)

BOUNDARY CODES (field `boundary`)
  0  periodic  boundary_size = lx ly
  1  circular  boundary_size = diameter

PROTOCOL CODES (field `protocol`)
  0  fixed  one level for stage_durations[0] s
  1  step   levels[0] for stage_durations[0] s, then levels[1] for stage_durations[1] s
  2  ramp   a staircase of levels; each ends when the steady-state rule and the
            measurement say so (the /events channel marks them), so D = 0

AMPLITUDE CONVENTIONS (field `amplitude_convention`)
  0  plate z = A sin(omega t + phi), Gamma = A omega^2 / g (A is half the peak-to-peak
     travel)
A code outside these tables is not defined by version v2.
"
);

pub(crate) const TEXT_CONTACT_HISTORY: &str = concat!(
    "vlayer.ContactHistory/v1 -- per-contact history at a checkpoint, for resuming
Channel /contact_history: written only by runs whose contact law keeps history (the
tangential spring, contact.tangential = \"spring\"), one message just before each
checkpoint, with the checkpoint's step. A contact without an entry has no history
(a zero displacement, the state of a fresh contact).

",
    encoding_rules!(),
    "
FIELDS
P is the number of pairs with a history, W the number of particle-wall contacts with
one. Write A = 24 + 8P and B = A + 8 + 24P.
  offset            type       field         meaning
  0                 f64        time          simulated time, s
  8                 u64        step          step of the checkpoint this belongs to
  16                u64        2P            count of pair ids
  24                u32 x 2P   pair_ids      ids of each pair, lower id first
  A                 u64        3P            count of pair values
  A + 8             f64 x 3P   pair_history  tangential displacement xi of each pair, m,
                                             as the lower id's end holds it (x y z); the
                                             other end holds -xi
  B                 u64        W             count of wall ids
  B + 8             u32 x W    wall_ids      particle id of each wall contact
  B + 8 + 4W        u64        W             count of wall codes
  B + 16 + 4W       u8 x W     walls         0 bottom plate, 1 top plate, 2 side wall
  B + 16 + 5W       u64        3W            count of wall values
  B + 24 + 5W       f64 x 3W   wall_history  tangential displacement xi of each, m
  B + 24 + 29W      (end of message)
Pairs are sorted by (lower id, higher id), wall contacts by (id, wall). The force of
a spring is -k_t xi - c_t v_t, capped at mu |F_n| (see the scene's contact law in the
`run` metadata).
"
);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::encode;
    use crate::messages::*;

    #[test]
    fn every_kind_round_trips_through_its_name() {
        for kind in SchemaKind::ALL {
            assert_eq!(SchemaKind::from_name(kind.name()), Ok(kind));
            assert_eq!(schema_text(kind.name()), Some(kind.text()));
            assert!(kind.text().starts_with(kind.name()), "{kind}");
            // Every type has version v1, the format version's, and its later versions
            // follow it in order (v2 right after v1, …).
            let (base, version) = kind.name().rsplit_once("/v").unwrap();
            let version: u32 = version.parse().unwrap();
            if version == FORMAT_VERSION {
                continue;
            }
            let previous = SchemaKind::ALL[kind.index() - 1];
            assert_eq!(
                previous.name(),
                format!("{base}/v{}", version - 1),
                "{kind} follows its previous version"
            );
            assert_eq!(previous.channel(), kind.channel(), "{kind}");
        }
    }

    #[test]
    fn an_unknown_geometry_version_lists_the_two_known_ones() {
        let err = SchemaKind::from_name("vlayer.Geometry/v3").unwrap_err();
        assert!(matches!(
            &err,
            SchemaNameError::UnsupportedVersion { found, known, .. } if found == "v3" && known == "v1, v2"
        ));
        assert!(err.to_string().contains("reads only v1, v2 of it"), "{err}");
        assert_eq!(
            SchemaKind::from_name(crate::geometry::SCHEMA_GEOMETRY_V2),
            Ok(SchemaKind::GeometryV2)
        );
    }

    #[test]
    fn unknown_version_is_refused_with_the_known_versions() {
        let err = SchemaKind::from_name("vlayer.ParticleFrame32/v2").unwrap_err();
        assert!(matches!(
            &err,
            SchemaNameError::UnsupportedVersion { found, .. } if found == "v2"
        ));
        let message = err.to_string();
        assert!(
            message.contains("v2") && message.contains("v1"),
            "{message}"
        );
        assert_eq!(schema_text("vlayer.ParticleFrame32/v2"), None);
    }

    #[test]
    fn unknown_and_unversioned_names_are_refused() {
        let err = SchemaKind::from_name("vlayer.Velocities/v1").unwrap_err();
        assert!(matches!(err, SchemaNameError::Unknown { .. }));
        assert!(err.to_string().contains(SCHEMA_PLATE), "{err}");
        let err = SchemaKind::from_name("vlayer.PlateSample").unwrap_err();
        assert!(matches!(err, SchemaNameError::Unversioned { .. }));
    }

    #[test]
    fn event_code_table_lists_every_kind() {
        let table: Vec<(u8, &str)> = TEXT_EVENT
            .split("EVENT CODES")
            .nth(1)
            .expect("event text has a code table")
            .lines()
            .filter_map(|line| {
                let mut words = line.split_whitespace();
                let code = words.next()?.parse().ok()?;
                Some((code, words.next()?))
            })
            .collect();
        let expected: Vec<(u8, &str)> = EventKind::ALL
            .iter()
            .map(|kind| (kind.code(), kind.name()))
            .collect();
        assert_eq!(table, expected);
    }

    /// Top-level keys of a value's JSON form, in serialization (declaration) order.
    fn json_keys<T: serde::Serialize>(value: &T) -> Vec<String> {
        let json = serde_json::to_string(value).unwrap();
        let (mut keys, mut depth, mut in_string, mut escaped) = (Vec::new(), 0, false, false);
        let (mut current, mut last_string) = (String::new(), None);
        for c in json.chars() {
            if in_string {
                match c {
                    _ if escaped => {
                        escaped = false;
                        current.push(c);
                    }
                    '\\' => escaped = true,
                    '"' => {
                        in_string = false;
                        last_string = Some(std::mem::take(&mut current));
                    }
                    _ => current.push(c),
                }
                continue;
            }
            match c {
                '"' => in_string = true,
                '{' | '[' => depth += 1,
                '}' | ']' => depth -= 1,
                ':' if depth == 1 => keys.extend(last_string.take()),
                _ => {}
            }
        }
        keys
    }

    /// Field names of a schema text's FIELDS table, leaving out the count rows.
    fn documented_fields(text: &str) -> Vec<String> {
        let table = text
            .split("\nFIELDS")
            .nth(1)
            .expect("text has a FIELDS table");
        let table = table.split("\n\n").next().unwrap();
        table
            .lines()
            .filter_map(|line| {
                let tokens: Vec<&str> = line.split_whitespace().collect();
                let first = *tokens.first()?;
                // Offsets start with a number or a named offset (P, Q, A, B).
                if !["P", "Q", "A", "B"].contains(&first)
                    && !first.chars().all(|c| c.is_ascii_digit())
                {
                    return None;
                }
                let at = tokens
                    .iter()
                    .position(|t| matches!(*t, "f64" | "f32" | "u64" | "u32" | "u8"))?;
                let name_at = if tokens.get(at + 1) == Some(&"x") {
                    at + 3
                } else {
                    at + 1
                };
                let name = *tokens.get(name_at)?;
                (![
                    "N", "3N", "M", "L", "R", "B", "G", "D", "2P", "3P", "W", "3W",
                ]
                .contains(&name))
                .then(|| name.to_owned())
            })
            .collect()
    }

    #[test]
    fn documented_fields_are_the_struct_fields_in_order() {
        let frame32 = frame(2, true, |i| i as f32);
        let frame64 = frame(2, false, |i| i as f64);
        let plate = PlateSample {
            time: 0.0,
            step: 0,
            position: 0.0,
            velocity: 0.0,
            acceleration: 0.0,
            gamma: 0.0,
        };
        let event = ProtocolEvent {
            time: 0.0,
            step: 0,
            kind: 0,
            stage: 0,
            gamma: 0.0,
            detail: "started \"now\"".into(),
        };
        let diagnostics: Diagnostics = crate::decode(&[0u8; 136]).unwrap();
        let checkpoint = Checkpoint {
            time: 0.0,
            step: 0,
            ids: vec![0],
            position: vec![0.0; 3],
            velocity: vec![0.0; 3],
            spin: vec![],
            force: vec![0.0; 3],
            torque: vec![],
            protocol_state: "{\"a\":1}".into(),
        };
        let cases = [
            (SchemaKind::ParticleFrame32, json_keys(&frame32)),
            (SchemaKind::ParticleFrame64, json_keys(&frame64)),
            (SchemaKind::PlateSample, json_keys(&plate)),
            (SchemaKind::ProtocolEvent, json_keys(&event)),
            (SchemaKind::Diagnostics, json_keys(&diagnostics)),
            (SchemaKind::Checkpoint, json_keys(&checkpoint)),
            (SchemaKind::Geometry, json_keys(&geometry())),
            (SchemaKind::GeometryV2, {
                // `diameters` is not a serde field: the v2 codec appends it.
                let mut keys = json_keys(&geometry());
                keys.push("diameters".to_owned());
                keys
            }),
            (
                SchemaKind::ContactHistory,
                json_keys(&contact_history(2, 1)),
            ),
        ];
        for (kind, keys) in cases {
            assert!(keys.len() >= 6, "{kind}: {keys:?}");
            assert_eq!(documented_fields(kind.text()), keys, "{kind}");
        }
    }

    fn u64_at(bytes: &[u8], offset: usize) -> u64 {
        u64::from_le_bytes(bytes[offset..offset + 8].try_into().unwrap())
    }

    fn f64_at(bytes: &[u8], offset: usize) -> f64 {
        f64::from_le_bytes(bytes[offset..offset + 8].try_into().unwrap())
    }

    /// Checks the offset formulas of the particle-frame table against the encoder.
    fn check_frame_offsets<T>(frame: &ParticleFrame<T>, s: usize, read: impl Fn(&[u8]) -> T)
    where
        T: serde::Serialize + PartialEq + std::fmt::Debug + Copy,
    {
        let bytes = encode(frame).unwrap();
        let n = frame.ids.len();
        let m = frame.spin.len();
        assert_eq!(f64_at(&bytes, 0), frame.time);
        assert_eq!(u64_at(&bytes, 8), frame.step);
        assert_eq!(f64_at(&bytes, 16), frame.drive_phase);
        assert_eq!(f64_at(&bytes, 24), frame.gamma);
        assert_eq!(f64_at(&bytes, 32), frame.plate_z);
        assert_eq!(u64_at(&bytes, 40), n as u64);
        let last_id = u32::from_le_bytes(bytes[44 + 4 * n..48 + 4 * n].try_into().unwrap());
        assert_eq!(last_id, frame.ids[n - 1]);
        assert_eq!(u64_at(&bytes, 48 + 4 * n), 3 * n as u64);
        assert_eq!(read(&bytes[56 + 4 * n..]), frame.position[0]);
        assert_eq!(u64_at(&bytes, 56 + 4 * n + 3 * n * s), 3 * n as u64);
        assert_eq!(read(&bytes[64 + 4 * n + 3 * n * s..]), frame.velocity[0]);
        assert_eq!(u64_at(&bytes, 64 + 4 * n + 6 * n * s), m as u64);
        if m > 0 {
            assert_eq!(read(&bytes[72 + 4 * n + 6 * n * s..]), frame.spin[0]);
        }
        assert_eq!(bytes.len(), 72 + 4 * n + 6 * n * s + m * s);
    }

    fn frame<T: Copy>(n: usize, spins: bool, value: impl Fn(usize) -> T) -> ParticleFrame<T> {
        ParticleFrame {
            time: 1.25,
            step: 12_500,
            drive_phase: 0.5,
            gamma: 2.5,
            plate_z: -1e-4,
            ids: (0..n as u32).rev().collect(),
            position: (0..3 * n).map(&value).collect(),
            velocity: (0..3 * n).map(|i| value(i + 1000)).collect(),
            spin: if spins {
                (0..3 * n).map(|i| value(i + 2000)).collect()
            } else {
                Vec::new()
            },
        }
    }

    #[test]
    fn particle_frame_offsets_match_the_text() {
        let f32_at = |b: &[u8]| f32::from_le_bytes(b[..4].try_into().unwrap());
        for n in [1, 2, 7] {
            for spins in [false, true] {
                check_frame_offsets(&frame(n, spins, |i| i as f32 + 0.5), 4, f32_at);
                check_frame_offsets(&frame(n, spins, |i| i as f64 + 0.25), 8, |b| f64_at(b, 0));
            }
        }
        assert!(TEXT_PARTICLES_F32.contains("s = 4") && TEXT_PARTICLES_F64.contains("s = 8"));
        assert!(TEXT_PARTICLES_F32.contains("real=\"<f4\""));
        assert!(TEXT_PARTICLES_F64.contains("real=\"<f8\""));
    }

    #[test]
    fn fixed_size_messages_have_the_documented_length_and_offsets() {
        let plate = PlateSample {
            time: 1.0,
            step: 2,
            position: 3.0,
            velocity: 4.0,
            acceleration: 5.0,
            gamma: 6.0,
        };
        let bytes = encode(&plate).unwrap();
        assert_eq!(bytes.len(), 48);
        assert!(TEXT_PLATE.contains("every message is 48 bytes"));
        assert_eq!(u64_at(&bytes, 8), 2);
        assert_eq!(
            [16, 24, 32, 40].map(|o| f64_at(&bytes, o)),
            [3.0, 4.0, 5.0, 6.0]
        );

        let values: Vec<f64> = (0..15).map(|i| i as f64 + 0.5).collect();
        let diagnostics = Diagnostics {
            time: 9.0,
            step: 7,
            gamma: values[0],
            kinetic_xy: values[1],
            kinetic_z: values[2],
            kinetic_rot: values[3],
            potential_gravity: values[4],
            potential_elastic: values[5],
            temperature_xy: values[6],
            temperature_z: values[7],
            contacts_per_particle: values[8],
            wall_contacts_per_particle: values[9],
            max_overlap: values[10],
            energy_injected: values[11],
            energy_dissipated: values[12],
            wall_seconds: values[13],
            particle_steps_per_second: values[14],
        };
        let bytes = encode(&diagnostics).unwrap();
        assert_eq!(bytes.len(), 136);
        assert!(TEXT_DIAGNOSTICS.contains("every message is 136 bytes"));
        assert_eq!(u64_at(&bytes, 8), 7);
        // The table lists the f64 fields from offset 16 in declaration order.
        for (i, value) in values.iter().enumerate() {
            assert_eq!(f64_at(&bytes, 16 + 8 * i), *value, "field {i}");
        }
    }

    #[test]
    fn event_offsets_match_the_text() {
        let event = ProtocolEvent {
            time: 3.5,
            step: 35,
            kind: EventKind::GammaChanged.code(),
            stage: 4,
            gamma: 1.75,
            detail: "Γ → 1.75".to_owned(),
        };
        let bytes = encode(&event).unwrap();
        assert_eq!(bytes[16], 1);
        assert_eq!(u32::from_le_bytes(bytes[17..21].try_into().unwrap()), 4);
        assert_eq!(f64_at(&bytes, 21), 1.75);
        let len = event.detail.len();
        assert_eq!(u64_at(&bytes, 29), len as u64);
        assert_eq!(&bytes[37..], event.detail.as_bytes());
        assert_eq!(bytes.len(), 37 + len);
    }

    fn geometry_of(boundary: crate::geometry::Boundary) -> crate::Geometry {
        crate::Geometry::new(
            crate::GeometryValues {
                time: 1.5,
                step: 150,
                count: 48,
                diameter: 1e-3,
                mass: 2e-6,
                gap: 1.75e-3,
                packing_fraction: 0.8,
                gravity: 9.81,
                frequency: 60.0,
                drive_phase: 0.25,
                frame_phase: 0.5,
                frame_every_periods: 3,
                units: "SI".into(),
            },
            boundary,
            crate::geometry::ProtocolSummary::Step {
                gamma: 2.0,
                duration: 4.0,
                gamma_after: 3.5,
                duration_after: 5.0,
            },
            vec![2.0, 3.5],
        )
    }

    fn geometry() -> crate::Geometry {
        geometry_of(crate::geometry::Boundary::Periodic { lx: 0.02, ly: 0.03 })
    }

    #[test]
    fn geometry_offsets_match_the_text() {
        for (boundary, size) in [
            (
                crate::geometry::Boundary::Periodic { lx: 0.02, ly: 0.03 },
                2,
            ),
            (crate::geometry::Boundary::Circular { diameter: 0.04 }, 1),
        ] {
            let g = geometry_of(boundary);
            let bytes = encode(&g).unwrap();
            assert_eq!(f64_at(&bytes, 0), 1.5);
            assert_eq!([8, 16].map(|o| u64_at(&bytes, o)), [150, 48]);
            assert_eq!(
                [24, 32, 40].map(|o| f64_at(&bytes, o)),
                [1e-3, 2e-6, 1.75e-3]
            );
            assert_eq!(bytes[48], g.boundary);
            assert_eq!(u64_at(&bytes, 49), size as u64);
            assert_eq!(f64_at(&bytes, 57), g.boundary_size[0]);
            let p = 57 + 8 * size;
            assert_eq!(
                [0, 8, 16, 24].map(|o| f64_at(&bytes, p + o)),
                [0.8, 9.81, 60.0, 0.25]
            );
            assert_eq!(bytes[p + 32], 0);
            assert_eq!(f64_at(&bytes, p + 33), 0.5);
            assert_eq!(
                u32::from_le_bytes(bytes[p + 41..p + 45].try_into().unwrap()),
                3
            );
            assert_eq!(bytes[p + 45], 1);
            assert_eq!(u64_at(&bytes, p + 46), 2);
            assert_eq!([p + 54, p + 62].map(|o| f64_at(&bytes, o)), [2.0, 3.5]);
            assert_eq!(u64_at(&bytes, p + 70), 2);
            assert_eq!([p + 78, p + 86].map(|o| f64_at(&bytes, o)), [4.0, 5.0]);
            assert_eq!(u64_at(&bytes, p + 94), 2);
            assert_eq!(&bytes[p + 102..], b"SI");
            assert!(TEXT_GEOMETRY.contains("P + 54 + 8G          u64       D"));
            assert!(TEXT_GEOMETRY.contains("P + 70 + 8G + 8D     u8 x L    units"));
            assert!(TEXT_GEOMETRY.contains("Write P = 57 + 8B"));
        }
    }

    #[test]
    fn geometry_v2_offsets_match_the_text() {
        for n in [1usize, 3, 48] {
            let g = geometry();
            let diameters: Vec<f64> = (0..n).map(|i| 1e-3 + i as f64 * 1e-5).collect();
            let v1 = encode(&g).unwrap();
            let mut g2 = g.with_diameters(diameters.clone());
            g2.count = n as u64;
            let bytes = g2.encode().unwrap();
            // Q: the end of `units`, where v1's message ends (count aside, v1's bytes).
            let q = v1.len();
            assert_eq!(bytes[..8], v1[..8]);
            assert_eq!(u64_at(&bytes, 16), n as u64);
            assert_eq!(bytes[24..q], v1[24..q]);
            assert_eq!(u64_at(&bytes, q), n as u64);
            for (i, d) in diameters.iter().enumerate() {
                assert_eq!(f64_at(&bytes, q + 8 + 8 * i), *d);
            }
            assert_eq!(bytes.len(), q + 8 + 8 * n);
            // The v1 table's rows, then the diameters.
            let v1_rows = TEXT_GEOMETRY.split("  offset").nth(1).unwrap();
            let v1_rows = v1_rows.split("(end of message)").next().unwrap();
            let units_row = "  P + 70 + 8G + 8D     u8 x L    units                 unit system of every message, UTF-8\n";
            assert!(v1_rows.ends_with(&format!("{units_row}  P + 70 + 8G + 8D + L  ")));
            assert!(TEXT_GEOMETRY_V2.contains(units_row));
            assert!(TEXT_GEOMETRY_V2.contains("Q = P + 70 + 8G + 8D + L"));
            assert!(TEXT_GEOMETRY_V2.contains("  Q                    u64       N "));
            assert!(TEXT_GEOMETRY_V2.contains("  Q + 8                f64 x N   diameters "));
            assert!(TEXT_GEOMETRY_V2.contains("  Q + 8 + 8N           (end of message)"));
        }
    }

    #[test]
    fn geometry_code_tables_list_every_code() {
        use crate::geometry::{AMPLITUDE_CONVENTIONS, BOUNDARY_CODES, PROTOCOL_CODES};
        for text in [TEXT_GEOMETRY, TEXT_GEOMETRY_V2] {
            for (code, name, sizes) in BOUNDARY_CODES {
                let row = format!("  {code}  {name}  boundary_size = {sizes}");
                assert!(text.contains(&row), "{row}");
            }
            for (code, name) in PROTOCOL_CODES {
                assert!(text.contains(&format!("  {code}  {name}  ")), "{name}");
            }
            let conventions = text.split("AMPLITUDE CONVENTIONS").nth(1).unwrap();
            let flat = conventions.split_whitespace().collect::<Vec<_>>().join(" ");
            for (code, meaning) in AMPLITUDE_CONVENTIONS {
                assert!(flat.contains(&format!("{code} {meaning}")), "{meaning}");
            }
        }
    }

    fn contact_history(p: usize, w: usize) -> ContactHistory {
        ContactHistory {
            time: 1.5,
            step: 150,
            pair_ids: (0..2 * p as u32).collect(),
            pair_history: (0..3 * p).map(|i| i as f64 + 0.5).collect(),
            wall_ids: (0..w as u32).map(|i| 10 + i).collect(),
            walls: (0..w).map(|i| (i % 3) as u8).collect(),
            wall_history: (0..3 * w).map(|i| i as f64 + 100.5).collect(),
        }
    }

    #[test]
    fn contact_history_offsets_match_the_text() {
        for (p, w) in [(0, 0), (1, 2), (4, 3)] {
            let h = contact_history(p, w);
            let bytes = encode(&h).unwrap();
            let a = 24 + 8 * p;
            let b = a + 8 + 24 * p;
            assert_eq!(f64_at(&bytes, 0), 1.5);
            assert_eq!(u64_at(&bytes, 8), 150);
            assert_eq!(u64_at(&bytes, 16), 2 * p as u64);
            assert_eq!(u64_at(&bytes, a), 3 * p as u64);
            if p > 0 {
                assert_eq!(f64_at(&bytes, a + 8), 0.5);
            }
            assert_eq!(u64_at(&bytes, b), w as u64);
            assert_eq!(u64_at(&bytes, b + 8 + 4 * w), w as u64);
            assert_eq!(u64_at(&bytes, b + 16 + 5 * w), 3 * w as u64);
            if w > 0 {
                assert_eq!(bytes[b + 16 + 4 * w + 1], 1);
                assert_eq!(f64_at(&bytes, b + 24 + 5 * w), 100.5);
            }
            assert_eq!(bytes.len(), b + 24 + 29 * w);
        }
    }

    #[test]
    fn checkpoint_offsets_match_the_text() {
        for (n, spins) in [(1, false), (3, true), (5, false)] {
            let series = |start: usize, len: usize| -> Vec<f64> {
                (start..start + len).map(|i| i as f64 + 0.125).collect()
            };
            let rot = if spins { 3 * n } else { 0 };
            let checkpoint = Checkpoint {
                time: 8.0,
                step: 800,
                ids: (0..n as u32).collect(),
                position: series(0, 3 * n),
                velocity: series(100, 3 * n),
                spin: series(200, rot),
                force: series(300, 3 * n),
                torque: series(400, rot),
                protocol_state: "{\"stage\":2}".to_owned(),
            };
            let bytes = encode(&checkpoint).unwrap();
            let (m, r) = (rot, rot);
            let p = 24 + 4 * n;
            assert_eq!(u64_at(&bytes, 16), n as u64);
            assert_eq!(u64_at(&bytes, p), 3 * n as u64);
            assert_eq!(f64_at(&bytes, p + 8), 0.125);
            assert_eq!(u64_at(&bytes, p + 8 + 24 * n), 3 * n as u64);
            assert_eq!(f64_at(&bytes, p + 16 + 24 * n), 100.125);
            assert_eq!(u64_at(&bytes, p + 16 + 48 * n), m as u64);
            assert_eq!(u64_at(&bytes, p + 24 + 48 * n + 8 * m), 3 * n as u64);
            assert_eq!(f64_at(&bytes, p + 32 + 48 * n + 8 * m), 300.125);
            assert_eq!(u64_at(&bytes, p + 32 + 72 * n + 8 * m), r as u64);
            let len = checkpoint.protocol_state.len();
            assert_eq!(u64_at(&bytes, p + 40 + 72 * n + 8 * m + 8 * r), len as u64);
            assert_eq!(
                &bytes[p + 48 + 72 * n + 8 * m + 8 * r..],
                checkpoint.protocol_state.as_bytes()
            );
        }
    }
}
