//! [`Message`]: one decoded message of any archive type, tagged by its schema.

use crate::codec::{CodecError, decode, encode};
use crate::layout::SchemaKind;
use crate::messages::{
    Checkpoint, Diagnostics, EventKind, ParticleFrame, ParticleFrame32, ParticleFrame64,
    PlateSample, ProtocolEvent,
};

/// One message read from (or to be written to) an archive.
#[derive(Debug, Clone, PartialEq)]
pub enum Message {
    Frame32(ParticleFrame32),
    Frame64(ParticleFrame64),
    Plate(PlateSample),
    Event(ProtocolEvent),
    Diagnostics(Diagnostics),
    Checkpoint(Checkpoint),
}

impl Message {
    /// The schema of this message.
    pub fn kind(&self) -> SchemaKind {
        match self {
            Message::Frame32(_) => SchemaKind::ParticleFrame32,
            Message::Frame64(_) => SchemaKind::ParticleFrame64,
            Message::Plate(_) => SchemaKind::PlateSample,
            Message::Event(_) => SchemaKind::ProtocolEvent,
            Message::Diagnostics(_) => SchemaKind::Diagnostics,
            Message::Checkpoint(_) => SchemaKind::Checkpoint,
        }
    }

    /// Simulated time of the message, s.
    pub fn time(&self) -> f64 {
        match self {
            Message::Frame32(m) => m.time,
            Message::Frame64(m) => m.time,
            Message::Plate(m) => m.time,
            Message::Event(m) => m.time,
            Message::Diagnostics(m) => m.time,
            Message::Checkpoint(m) => m.time,
        }
    }

    /// Integration step of the message.
    pub fn step(&self) -> u64 {
        match self {
            Message::Frame32(m) => m.step,
            Message::Frame64(m) => m.step,
            Message::Plate(m) => m.step,
            Message::Event(m) => m.step,
            Message::Diagnostics(m) => m.step,
            Message::Checkpoint(m) => m.step,
        }
    }

    /// Decodes the data of a message whose schema is `kind`.
    pub fn decode(kind: SchemaKind, bytes: &[u8]) -> Result<Self, CodecError> {
        Ok(match kind {
            SchemaKind::ParticleFrame32 => Message::Frame32(decode(bytes)?),
            SchemaKind::ParticleFrame64 => Message::Frame64(decode(bytes)?),
            SchemaKind::PlateSample => Message::Plate(decode(bytes)?),
            SchemaKind::ProtocolEvent => Message::Event(decode(bytes)?),
            SchemaKind::Diagnostics => Message::Diagnostics(decode(bytes)?),
            SchemaKind::Checkpoint => Message::Checkpoint(decode(bytes)?),
        })
    }

    /// Encodes the message as it is stored in the archive.
    pub fn encode(&self) -> Result<Vec<u8>, CodecError> {
        match self {
            Message::Frame32(m) => encode(m),
            Message::Frame64(m) => encode(m),
            Message::Plate(m) => encode(m),
            Message::Event(m) => encode(m),
            Message::Diagnostics(m) => encode(m),
            Message::Checkpoint(m) => encode(m),
        }
    }

    /// The particle frame in double precision, whatever precision it was stored in
    /// (f32 → f64 is exact); `None` for other messages.
    pub fn into_frame64(self) -> Option<ParticleFrame64> {
        match self {
            Message::Frame32(frame) => Some(frame.to_f64()),
            Message::Frame64(frame) => Some(frame),
            _ => None,
        }
    }
}

impl ParticleFrame<f32> {
    /// The same frame in double precision (exact).
    pub fn to_f64(&self) -> ParticleFrame64 {
        let widen = |values: &[f32]| values.iter().map(|&v| f64::from(v)).collect();
        ParticleFrame {
            time: self.time,
            step: self.step,
            drive_phase: self.drive_phase,
            gamma: self.gamma,
            plate_z: self.plate_z,
            ids: self.ids.clone(),
            position: widen(&self.position),
            velocity: widen(&self.velocity),
            spin: widen(&self.spin),
        }
    }
}

impl<T> ParticleFrame<T> {
    /// Number of particles (length of `ids`).
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether the frame holds no particle.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }
}

impl ProtocolEvent {
    /// The event's kind, or `None` for a code this format version does not define.
    pub fn event_kind(&self) -> Option<EventKind> {
        EventKind::from_code(self.kind)
    }
}

/// An array of a frame or checkpoint whose length does not match the particle count.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "`{field}` holds {found} values, but {particles} particles need {}",
    if *optional { format!("0 or {expected}") } else { expected.to_string() }
)]
pub struct ShapeError {
    pub field: &'static str,
    pub found: usize,
    pub expected: usize,
    pub particles: usize,
    /// Whether an empty array is also allowed (spins and torques of a run without rotation).
    pub optional: bool,
}

fn check_len(
    field: &'static str,
    found: usize,
    expected: usize,
    particles: usize,
    optional: bool,
) -> Result<(), ShapeError> {
    if found == expected || (optional && found == 0) {
        Ok(())
    } else {
        Err(ShapeError {
            field,
            found,
            expected,
            particles,
            optional,
        })
    }
}

impl<T> ParticleFrame<T> {
    /// Checks the documented array lengths: 3N positions and velocities, 0 or 3N spins.
    pub fn check_shape(&self) -> Result<(), ShapeError> {
        let n = self.ids.len();
        check_len("position", self.position.len(), 3 * n, n, false)?;
        check_len("velocity", self.velocity.len(), 3 * n, n, false)?;
        check_len("spin", self.spin.len(), 3 * n, n, true)
    }
}

impl Checkpoint {
    /// Checks the documented array lengths: 3N positions, velocities and forces, 0 or 3N
    /// spins, and as many torques as spins.
    pub fn check_shape(&self) -> Result<(), ShapeError> {
        let n = self.ids.len();
        check_len("position", self.position.len(), 3 * n, n, false)?;
        check_len("velocity", self.velocity.len(), 3 * n, n, false)?;
        check_len("force", self.force.len(), 3 * n, n, false)?;
        check_len("spin", self.spin.len(), 3 * n, n, true)?;
        check_len("torque", self.torque.len(), self.spin.len(), n, false)
    }
}

impl Message {
    /// Checks the array lengths of frames and checkpoints; other messages have none.
    pub fn check_shape(&self) -> Result<(), ShapeError> {
        match self {
            Message::Frame32(frame) => frame.check_shape(),
            Message::Frame64(frame) => frame.check_shape(),
            Message::Checkpoint(checkpoint) => checkpoint.check_shape(),
            Message::Plate(_) | Message::Event(_) | Message::Diagnostics(_) => Ok(()),
        }
    }
}
