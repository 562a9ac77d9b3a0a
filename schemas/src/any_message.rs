//! [`Message`]: one decoded message of any archive type, tagged by its schema.

use crate::channels::ChannelMessage;
use crate::messages::{
    Checkpoint, ContactHistory, Diagnostics, EventKind, ParticleFrame, ParticleFrame64,
    PlateSample, ProtocolEvent,
};

pub use crate::channels::Message;

impl Message {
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

impl<T> ChannelMessage for ParticleFrame<T> {
    fn check_shape(&self) -> Result<(), ShapeError> {
        ParticleFrame::check_shape(self)
    }
}
impl ChannelMessage for Checkpoint {
    fn check_shape(&self) -> Result<(), ShapeError> {
        Checkpoint::check_shape(self)
    }
}
impl ChannelMessage for PlateSample {}
impl ChannelMessage for ProtocolEvent {}
impl ChannelMessage for Diagnostics {}
/// Its arrays count contacts, not particles; a resumed run checks them against the
/// scene (ids in range, matching lengths, finite values).
impl ChannelMessage for ContactHistory {}
