//! The `[contact]` table's rows of the key table (`docs/scene.md`), assembled from the
//! parts' own rows (each part file's `KEYS`, returned by its `docs()`) and the rows of
//! the table itself: the part choices, whose allowed values come from the registry,
//! the clamp, the calibration speed and the walls' keys.

use super::{Damping, Elastic, Rolling, Tangential};
use crate::defaults::{DEFAULTS as D, DocDefault, DocDefault::*, KeyDoc, key};
use std::borrow::Cow;

/// The walls' keys (each defaults to the pair's).
const WALL_KEYS: &[KeyDoc] = &[
    key!(
        "contact.plates.stiffness",
        "N/m",
        Text("pair k_n"),
        "> 0, giving a contact of 1e-9 to 1 s",
        "plate contact spring"
    ),
    key!(
        "contact.plates.contact_time",
        "s",
        Text("—"),
        "1e-9 to 1",
        "duration of a plate contact (m_eff = m); sets the plate k_n"
    ),
    key!(
        "contact.plates.damping",
        "1/s",
        Text("pair γ_n"),
        "≥ 0, not overdamped",
        "plate normal damping"
    ),
    key!(
        "contact.plates.restitution",
        "",
        Text("—"),
        "0 < e ≤ 1",
        "restitution of a plate collision (m_eff = m); sets the plate γ_n"
    ),
    key!(
        "contact.plates.friction",
        "",
        Text("pair μ"),
        "≥ 0",
        "plate Coulomb coefficient"
    ),
    key!(
        "contact.plates.tangential_damping",
        "1/s",
        Text("pair γ_t"),
        "≥ 0",
        "plate tangential viscous coefficient"
    ),
    key!(
        "contact.plates.tangential_stiffness",
        "",
        Text("pair ratio"),
        "0 < ratio ≤ 1",
        "plate tangential spring k_t over dF_n/dδ"
    ),
    key!(
        "contact.side_wall.stiffness",
        "N/m",
        Text("pair k_n"),
        "> 0, giving a contact of 1e-9 to 1 s",
        "side-wall contact spring (circular cell)"
    ),
    key!(
        "contact.side_wall.contact_time",
        "s",
        Text("—"),
        "1e-9 to 1",
        "duration of a side-wall contact (m_eff = m)"
    ),
    key!(
        "contact.side_wall.damping",
        "1/s",
        Text("pair γ_n"),
        "≥ 0, not overdamped",
        "side-wall normal damping"
    ),
    key!(
        "contact.side_wall.restitution",
        "",
        Text("—"),
        "0 < e ≤ 1",
        "restitution of a side-wall collision"
    ),
    key!(
        "contact.side_wall.friction",
        "",
        Text("pair μ"),
        "≥ 0",
        "side-wall Coulomb coefficient"
    ),
    key!(
        "contact.side_wall.tangential_damping",
        "1/s",
        Text("pair γ_t"),
        "≥ 0",
        "side-wall tangential viscous coefficient"
    ),
    key!(
        "contact.side_wall.tangential_stiffness",
        "",
        Text("pair ratio"),
        "0 < ratio ≤ 1",
        "side-wall tangential spring k_t over dF_n/dδ"
    ),
];

/// `names` quoted and joined by ", ".
fn quoted<'a>(names: impl IntoIterator<Item = &'a str>) -> String {
    names
        .into_iter()
        .map(|n| format!("\"{n}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A part choice's row, with the registry's names as its allowed values.
fn choice(
    key: &'static str,
    default: DocDefault,
    names: &[&'static str],
    meaning: &'static str,
) -> KeyDoc {
    KeyDoc {
        key,
        unit: "",
        default,
        allowed: Cow::Owned(quoted(names.iter().copied())),
        meaning: Cow::Borrowed(meaning),
    }
}

/// A part kind's rows: its choice, then each registered part's own rows.
fn kind(
    keys: &mut Vec<KeyDoc>,
    choice: KeyDoc,
    parts: impl IntoIterator<Item = &'static [KeyDoc]>,
) {
    keys.push(choice);
    for rows in parts {
        keys.extend_from_slice(rows);
    }
}

/// The contact rows, in the reference's order.
pub fn docs() -> Vec<KeyDoc> {
    let mut keys = Elastic::Linear.docs().to_vec();
    kind(
        &mut keys,
        choice(
            "contact.tangential",
            Choice(D.tangential),
            Tangential::NAMES,
            "tangential force: none; F_t = −min(γ_t m_eff |v_t|, μ|F_n|) v̂_t; or the Cundall–Strack spring F_t = −k_t ξ − γ_t m_eff v_t with per-contact history ξ, capped at μ|F_n|",
        ),
        Tangential::ALL.iter().map(|p| p.docs()),
    );
    keys.push(key!(
        "contact.no_attraction",
        "",
        Flag(D.no_attraction),
        "true, false",
        "clamp the normal force at zero so a contact never pulls"
    ));
    keys.push(choice(
        "contact.normal",
        Choice(D.normal),
        Elastic::NAMES,
        "normal elastic force: linear F = k_n δ, or Hertz F = k_h δ^{3/2} with k_h = (4/3) E* √R_eff",
    ));
    // Each elastic part's dampings (its partners), and each damping's summary.
    let partners = |e: Elastic| {
        quoted(
            Damping::ALL
                .iter()
                .filter(|d| d.partners().contains(&e))
                .map(|d| d.name()),
        )
    };
    let allowed = Elastic::ALL
        .iter()
        .map(|&e| format!("{} ({})", partners(e), e.name()))
        .collect::<Vec<_>>()
        .join("; ");
    let summaries = Damping::ALL
        .iter()
        .map(|d| d.summary())
        .collect::<Vec<_>>()
        .join("; ");
    keys.push(KeyDoc {
        key: "contact.damping_model",
        unit: "",
        default: Text("\"viscous\" (linear), \"tsuji\" (hertz)"),
        allowed: Cow::Owned(allowed),
        meaning: Cow::Owned(format!("normal damping: {summaries}")),
    });
    keys.extend_from_slice(Elastic::Hertz.docs());
    for d in Damping::ALL {
        keys.extend_from_slice(d.docs());
    }
    keys.push(key!(
        "contact.calibration_speed",
        "m/s",
        Number(D.calibration_speed),
        "1e-6 to 1e3",
        "hertz: impact speed at which contact_time and restitution (pair and walls) are met"
    ));
    kind(
        &mut keys,
        choice(
            "contact.rolling",
            Choice(D.rolling),
            Rolling::NAMES,
            "rolling resistance against ω_roll = (ω_i − ω_j) − ((ω_i − ω_j)·n) n: constant torque −μ_r R_eff |F_n| ω̂_roll, or viscous −γ_r m_eff R_eff² ω_roll (walls: R_eff = R, m_eff = m); needs a tangential force",
        ),
        Rolling::ALL.iter().map(|p| p.docs()),
    );
    keys.extend_from_slice(WALL_KEYS);
    keys
}
