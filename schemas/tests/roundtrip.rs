//! Every message type survives encode → decode unchanged, and decoding damaged bytes
//! fails cleanly instead of panicking or returning a wrong value.

use proptest::prelude::*;
use schemas::{
    Checkpoint, ContactHistory, Diagnostics, EventKind, Geometry, Message, ParticleFrame,
    PlateSample, ProtocolEvent, SchemaKind,
};

fn real64() -> impl Strategy<Value = f64> + Clone {
    prop_oneof![
        any::<f64>().prop_filter("NaN never equals itself", |v| !v.is_nan()),
        -1.0e3..1.0e3,
    ]
}

fn real32() -> impl Strategy<Value = f32> + Clone {
    any::<f32>().prop_filter("NaN never equals itself", |v| !v.is_nan())
}

/// Arrays of 3N values for N particles; spins (and torques) 0 or 3N.
fn arrays<T: std::fmt::Debug + Clone>(
    value: impl Strategy<Value = T> + Clone,
) -> impl Strategy<Value = (Vec<u32>, Vec<T>, Vec<T>, Vec<T>)> {
    (0usize..12, any::<bool>()).prop_flat_map(move |(n, spins)| {
        (
            proptest::collection::vec(any::<u32>(), n),
            proptest::collection::vec(value.clone(), 3 * n),
            proptest::collection::vec(value.clone(), 3 * n),
            proptest::collection::vec(value.clone(), if spins { 3 * n } else { 0 }),
        )
    })
}

fn frame<T: std::fmt::Debug + Clone>(
    value: impl Strategy<Value = T> + Clone,
) -> impl Strategy<Value = ParticleFrame<T>> {
    (
        real64(),
        any::<u64>(),
        real64(),
        real64(),
        real64(),
        arrays(value),
    )
        .prop_map(
            |(time, step, drive_phase, gamma, plate_z, (ids, position, velocity, spin))| {
                ParticleFrame {
                    time,
                    step,
                    drive_phase,
                    gamma,
                    plate_z,
                    ids,
                    position,
                    velocity,
                    spin,
                }
            },
        )
}

fn plate() -> impl Strategy<Value = PlateSample> {
    (
        real64(),
        any::<u64>(),
        real64(),
        real64(),
        real64(),
        real64(),
    )
        .prop_map(
            |(time, step, position, velocity, acceleration, gamma)| PlateSample {
                time,
                step,
                position,
                velocity,
                acceleration,
                gamma,
            },
        )
}

fn event() -> impl Strategy<Value = ProtocolEvent> {
    (
        real64(),
        any::<u64>(),
        any::<u8>(),
        any::<u32>(),
        real64(),
        ".{0,40}",
    )
        .prop_map(|(time, step, kind, stage, gamma, detail)| ProtocolEvent {
            time,
            step,
            kind,
            stage,
            gamma,
            detail,
        })
}

fn diagnostics() -> impl Strategy<Value = Diagnostics> {
    (
        real64(),
        any::<u64>(),
        proptest::collection::vec(real64(), 15),
    )
        .prop_map(|(time, step, v)| Diagnostics {
            time,
            step,
            gamma: v[0],
            kinetic_xy: v[1],
            kinetic_z: v[2],
            kinetic_rot: v[3],
            potential_gravity: v[4],
            potential_elastic: v[5],
            temperature_xy: v[6],
            temperature_z: v[7],
            contacts_per_particle: v[8],
            wall_contacts_per_particle: v[9],
            max_overlap: v[10],
            energy_injected: v[11],
            energy_dissipated: v[12],
            wall_seconds: v[13],
            particle_steps_per_second: v[14],
        })
}

fn checkpoint() -> impl Strategy<Value = Checkpoint> {
    (
        real64(),
        any::<u64>(),
        arrays(real64()),
        proptest::collection::vec(real64(), 0..40),
        "\\PC{0,60}",
    )
        .prop_map(
            |(time, step, (ids, position, velocity, spin), forces, protocol_state)| {
                let n = ids.len();
                let force = (0..3 * n)
                    .map(|i| forces.get(i).copied().unwrap_or(i as f64))
                    .collect();
                let torque = spin.iter().map(|s| -s).collect();
                Checkpoint {
                    time,
                    step,
                    ids,
                    position,
                    velocity,
                    spin,
                    force,
                    torque,
                    protocol_state,
                }
            },
        )
}

fn geometry() -> impl Strategy<Value = Geometry> {
    (
        (real64(), any::<u64>(), any::<u64>()),
        proptest::collection::vec(real64(), 9),
        (any::<u8>(), proptest::collection::vec(real64(), 0..3)),
        (any::<u8>(), any::<u32>(), any::<u8>()),
        proptest::collection::vec(real64(), 0..12),
        proptest::collection::vec(real64(), 0..3),
        "\\PC{0,20}",
        // Empty: a v1 record; else a v2 one, of that many particles.
        proptest::collection::vec(real64(), 0..5),
    )
        .prop_map(
            |(
                (time, step, count),
                v,
                (boundary, boundary_size),
                (amplitude_convention, frame_every_periods, protocol),
                levels,
                stage_durations,
                units,
                diameters,
            )| Geometry {
                time,
                step,
                count: if diameters.is_empty() {
                    count
                } else {
                    diameters.len() as u64
                },
                diameter: v[0],
                mass: v[1],
                gap: v[2],
                boundary,
                boundary_size,
                packing_fraction: v[3],
                gravity: v[4],
                frequency: v[5],
                drive_phase: v[6],
                amplitude_convention,
                frame_phase: v[7],
                frame_every_periods,
                protocol,
                levels,
                stage_durations,
                units,
                diameters,
            },
        )
}

fn contact_history() -> impl Strategy<Value = ContactHistory> {
    (
        real64(),
        any::<u64>(),
        proptest::collection::vec((any::<u32>(), any::<u32>(), real64()), 0..20),
        proptest::collection::vec((any::<u32>(), 0u8..3, real64()), 0..20),
    )
        .prop_map(|(time, step, pairs, walls)| ContactHistory {
            time,
            step,
            pair_ids: pairs.iter().flat_map(|p| [p.0, p.1]).collect(),
            pair_history: pairs.iter().flat_map(|p| [p.2, -p.2, 0.5]).collect(),
            wall_ids: walls.iter().map(|w| w.0).collect(),
            walls: walls.iter().map(|w| w.1).collect(),
            wall_history: walls.iter().flat_map(|w| [w.2, 0.0, -w.2]).collect(),
        })
}

fn message() -> impl Strategy<Value = Message> {
    prop_oneof![
        frame(real32()).prop_map(Message::Frame32),
        frame(real64()).prop_map(Message::Frame64),
        plate().prop_map(Message::Plate),
        event().prop_map(Message::Event),
        diagnostics().prop_map(Message::Diagnostics),
        checkpoint().prop_map(Message::Checkpoint),
        geometry().prop_map(Message::Geometry),
        contact_history().prop_map(Message::ContactHistory),
    ]
}

proptest! {
    #[test]
    fn every_message_round_trips(message in message()) {
        prop_assert_eq!(message.check_shape(), Ok(()));
        let bytes = message.encode().unwrap();
        let decoded = Message::decode(message.kind(), &bytes).unwrap();
        prop_assert_eq!(&decoded, &message);
        // Floats compare by value above; the bytes must match too (signed zeros).
        prop_assert_eq!(decoded.encode().unwrap(), bytes);
    }

    #[test]
    fn every_strict_prefix_fails_to_decode(message in message(), cut in any::<prop::sample::Index>()) {
        let bytes = message.encode().unwrap();
        let cut = cut.index(bytes.len());
        prop_assert!(Message::decode(message.kind(), &bytes[..cut]).is_err());
    }

    #[test]
    fn trailing_bytes_are_refused(message in message(), extra in proptest::collection::vec(any::<u8>(), 1..9)) {
        let mut bytes = message.encode().unwrap();
        bytes.extend(extra);
        prop_assert!(Message::decode(message.kind(), &bytes).is_err());
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        for kind in SchemaKind::ALL {
            if let Ok(message) = Message::decode(kind, &bytes) {
                // Whatever decodes re-encodes to the same bytes: nothing was skipped.
                prop_assert_eq!(message.encode().unwrap(), bytes.clone());
            }
        }
    }
}

#[test]
fn f32_frames_widen_exactly() {
    let frame = ParticleFrame {
        time: 0.5,
        step: 5,
        drive_phase: 1.0,
        gamma: 2.0,
        plate_z: 0.0,
        ids: vec![1, 0],
        position: vec![0.1f32, 0.2, 0.3, 1e-30, -4.5, 7.0],
        velocity: vec![0.0f32; 6],
        spin: vec![],
    };
    let wide = Message::Frame32(frame.clone()).into_frame64().unwrap();
    assert_eq!(wide.ids, frame.ids);
    for (w, n) in wide.position.iter().zip(&frame.position) {
        assert_eq!(*w as f32, *n);
        assert_eq!(*w, f64::from(*n));
    }
    assert!(wide.spin.is_empty());
}

#[test]
fn shape_errors_name_the_field() {
    let mut frame = ParticleFrame {
        time: 0.0,
        step: 0,
        drive_phase: 0.0,
        gamma: 0.0,
        plate_z: 0.0,
        ids: vec![0, 1],
        position: vec![0.0f64; 6],
        velocity: vec![0.0; 6],
        spin: vec![0.0; 3],
    };
    let err = frame.check_shape().unwrap_err();
    assert_eq!((err.field, err.found, err.expected), ("spin", 3, 6));
    assert!(err.to_string().contains("0 or 6"), "{err}");
    frame.spin.clear();
    frame.velocity.pop();
    assert_eq!(frame.check_shape().unwrap_err().field, "velocity");
}

#[test]
fn event_kinds_decode_from_their_codes() {
    for kind in EventKind::ALL {
        let event = ProtocolEvent {
            time: 0.0,
            step: 0,
            kind: kind.code(),
            stage: 0,
            gamma: 0.0,
            detail: String::new(),
        };
        assert_eq!(event.event_kind(), Some(kind));
    }
    assert_eq!(EventKind::from_code(EventKind::ALL.len() as u8), None);
}
