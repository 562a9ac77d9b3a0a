//! Variants of a scene file for the accuracy sweeps: another number of steps per
//! contact, another contact time at fixed restitutions, another number of particles.
//! Variants are made on the TOML text and resolved by `simulate`'s own validation, so a
//! variant is exactly the scene a user would get by editing the file.

use anyhow::{Context, Result, bail};
use simulate::scene::Scene;
use toml::{Table, Value};

/// A change to a scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Change {
    /// `integration.steps_per_contact` (replaces `integration.dt`).
    pub steps_per_contact: Option<f64>,
    /// Pair contact time t_c, s. Every contact law keeps its restitution: all contact
    /// times scale by c = t_c/t_c(scene), stiffnesses by 1/c², normal and tangential
    /// damping rates by 1/c (e = exp(−γ_n t_c/2) and γ_t/γ_n are unchanged).
    pub contact_time: Option<f64>,
    /// `particles.count`, at the same packing fraction (a box or cell given by its size
    /// is scaled by √(N/N₀)).
    pub count: Option<usize>,
}

fn table<'a>(t: &'a mut Table, key: &str) -> &'a mut Table {
    t.entry(key)
        .or_insert_with(|| Value::Table(Table::new()))
        .as_table_mut()
        .expect("checked to be a table by the scene's own validation")
}

fn scale(t: &mut Table, key: &str, factor: f64) -> Result<bool> {
    match t.get_mut(key) {
        None => Ok(false),
        Some(v) => {
            let x = v
                .as_float()
                .or_else(|| v.as_integer().map(|i| i as f64))
                .with_context(|| format!("`{key}` is not a number"))?;
            *v = Value::Float(x * factor);
            Ok(true)
        }
    }
}

/// The scene text `text` (which resolves to `base`) with `change` applied, and the
/// resolved variant; `label` names it in errors.
pub fn apply(text: &str, base: &Scene, change: &Change, label: &str) -> Result<(String, Scene)> {
    let mut root: Table = text
        .parse()
        .with_context(|| format!("{label}: not valid TOML"))?;
    if let Some(spc) = change.steps_per_contact {
        let integration = table(&mut root, "integration");
        integration.remove("dt");
        integration.insert("steps_per_contact".into(), Value::Float(spc));
    }
    if let Some(tc) = change.contact_time {
        let c = tc / base.pair.contact_time;
        let contact = table(&mut root, "contact");
        if !scale(contact, "stiffness", 1.0 / (c * c))? {
            contact.remove("contact_time");
            contact.insert("contact_time".into(), Value::Float(tc));
        }
        if !contact.contains_key("restitution") && !scale(contact, "damping", 1.0 / c)? {
            contact.insert(
                "damping".into(),
                Value::Float(base.pair.equivalent_damping() / c),
            );
        }
        scale(contact, "tangential_damping", 1.0 / c)?;
        for wall in ["plates", "side_wall"] {
            if let Some(Value::Table(w)) = contact.get_mut(wall) {
                scale(w, "stiffness", 1.0 / (c * c))?;
                scale(w, "contact_time", c)?;
                scale(w, "damping", 1.0 / c)?;
                scale(w, "tangential_damping", 1.0 / c)?;
            }
        }
    }
    if let Some(n) = change.count {
        let grow = (n as f64 / base.count as f64).sqrt();
        table(&mut root, "particles").insert("count".into(), Value::Integer(n as i64));
        let container = table(&mut root, "container");
        for key in ["box_x", "box_y", "cell_diameter"] {
            scale(container, key, grow)?;
        }
    }
    let out = toml::to_string(&root).context("variant scene serializes")?;
    let scene = Scene::from_toml(&out, label).map_err(|e| anyhow::anyhow!("{e}"))?;
    if change.contact_time.is_some() {
        let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1e-300);
        for (name, v, b) in [
            ("pair", scene.pair.restitution, base.pair.restitution),
            ("plate", scene.plates.restitution, base.plates.restitution),
        ] {
            if !same(v, b) {
                bail!(
                    "{label}: the {name} restitution moved from {b} to {v} (a bug of the variant)"
                );
            }
        }
    }
    Ok((out, scene))
}

#[cfg(test)]
mod tests {
    use super::*;

    const STEEL: &str = include_str!("../../../data/scenes/steel.toml");

    fn base() -> Scene {
        Scene::from_toml(STEEL, "steel").unwrap()
    }

    #[test]
    fn contact_time_keeps_restitutions_and_scales_stiffness() {
        let b = base();
        let change = Change {
            steps_per_contact: None,
            contact_time: Some(1e-4),
            count: None,
        };
        let (_, s) = apply(STEEL, &b, &change, "steel").unwrap();
        let c: f64 = 1e-4 / b.pair.contact_time;
        assert!((s.pair.contact_time - 1e-4).abs() < 1e-15);
        assert!(
            (s.pair.secant_stiffness() * c * c / b.pair.secant_stiffness() - 1.0).abs() < 1e-12
        );
        assert!(
            (s.pair.equivalent_damping() * c / b.pair.equivalent_damping() - 1.0).abs() < 1e-12
        );
        assert!(
            (s.pair.tangential_damping() * c / b.pair.tangential_damping() - 1.0).abs() < 1e-12
        );
        assert!((s.plates.restitution - b.plates.restitution).abs() < 1e-12);
        assert!(
            (s.dt / b.dt - c).abs() < 1e-12,
            "dt follows t_c at fixed steps"
        );
    }

    #[test]
    fn steps_and_count_change_only_what_they_say() {
        let b = base();
        let change = Change {
            steps_per_contact: Some(100.0),
            contact_time: None,
            count: Some(8000),
        };
        let (_, s) = apply(STEEL, &b, &change, "steel").unwrap();
        assert_eq!(s.count, 8000);
        assert!((s.dt - b.dt / 2.0).abs() < 1e-18);
        assert!((s.packing_fraction - b.packing_fraction).abs() < 1e-12);
        assert_eq!(s.pair, b.pair);
    }
}
