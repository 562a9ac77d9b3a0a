//! A damping part added as the module doc says, to show that a new part is this file
//! and one row of `registry.rs` (`Example`, compiled for tests only): a constant
//! dashpot on a Hertz spring, F = −c v_n (LAMMPS's `damping velocity`). Scaled
//! (`hertz.rs`), d = c t₀/m_eff and p = 0, so its restitution falls with the impact
//! speed. Its law is its force coefficient c ([`DampingCoefficient`], kept in the
//! archive layout's `hertz_damping`). Nothing else in the crate names it, yet the scene
//! offers it, resolves and calibrates it, an archive reads it back, the engine runs it
//! and `simulate check` describes it.

use crate::contact::damping::{DampingCoefficient, DampingPart, HertzDamping};
use crate::contact::hertz::scales;
use crate::contact::raw::RawContact;
use crate::contact::{ContactGeometry, ContactLaw, Elastic, FlatLaw};
use crate::defaults::KeyDoc;

pub struct Example;
impl DampingPart for Example {
    const NAME: &'static str = "constant_dashpot";
    type Law = DampingCoefficient;
    #[inline(always)]
    fn force(c: f64, _: &ContactGeometry, v_n: f64) -> f64 {
        -c * v_n
    }
    fn partners() -> &'static [Elastic] {
        &[Elastic::Hertz]
    }
    fn title() -> &'static str {
        "Hertz with a constant dashpot, F_n = k_h δ^{3/2} − c v_n"
    }
    /// Viscous in form: its coefficient follows the effective mass.
    fn size_scale(s_m: f64, _: f64) -> f64 {
        s_m
    }
    fn coefficient(l: &DampingCoefficient, _: f64) -> f64 {
        l.c
    }
    fn of_coefficient(c: f64, _: f64) -> DampingCoefficient {
        DampingCoefficient { c }
    }
    fn hertz() -> Option<HertzDamping> {
        Some(HertzDamping {
            exponent: 0.0,
            scaled: |c, m, k_h, v| c * scales(m, k_h, v).1 / m,
            coefficient: |d, m, k_h, v| d * m / scales(m, k_h, v).1,
            constant: None,
        })
    }
    fn describe(l: &DampingCoefficient, _: &ContactLaw) -> (&'static str, f64) {
        ("c", l.c)
    }
    fn of_flat(f: &FlatLaw) -> DampingCoefficient {
        DampingCoefficient::of_flat(f)
    }
    fn flat(l: &DampingCoefficient, f: FlatLaw) -> FlatLaw {
        l.flat(f)
    }
    fn keys(_: &RawContact) -> Vec<(&'static str, Option<f64>)> {
        Vec::new()
    }
    fn docs() -> &'static [KeyDoc] {
        &[]
    }
    fn summary() -> &'static str {
        "constant dashpot −c v_n (hertz; e falls with speed)"
    }
}

#[cfg(test)]
mod tests {
    use crate::contact::Damping;
    use crate::scene::Scene;

    const SCENE: &str = "[particles]\ncount = 60\n[container]\npacking_fraction = 0.5\n\
                         [protocol]\ngamma = 2.0\nduration = 0.05\n[contact]\n\
                         normal = \"hertz\"\ndamping_model = \"constant_dashpot\"\n\
                         restitution = 0.8\n";

    #[test]
    fn a_new_damping_part_is_one_file_and_one_row() {
        // The row registered it under its name, with Hertz as its partner.
        assert!(Damping::NAMES.contains(&"constant_dashpot"));
        let s = Scene::from_toml(SCENE, "example").unwrap();
        assert_eq!(s.pair.damping.part(), Damping::Example);
        // Calibrated: the pair and the walls meet e = 0.8 at the calibration speed, and
        // the restitution falls with the speed (p = 0).
        for l in [&s.pair, &s.plates] {
            let (e, _) = l.impact(l.calibration_speed).unwrap();
            assert!((e - 0.8).abs() < 1e-6, "{e}");
            let (slow, _) = l.impact(l.calibration_speed / 10.0).unwrap();
            let (fast, _) = l.impact(l.calibration_speed * 10.0).unwrap();
            assert!(slow < e && e < fast, "{slow} {e} {fast}");
        }
        // An archive's layout (`FlatLaw`) reads it back as itself: its coefficient is
        // kept in the layout's `hertz_damping`, and `damping_model` names it.
        let json = serde_json::to_string(&s).unwrap();
        assert!(json.contains("\"damping_model\":\"Example\""), "{json}");
        let back: Scene = serde_json::from_str(&json).unwrap();
        assert!(back == s);
        // Refused with the linear spring, with the allowed list it comes from.
        let linear = SCENE.replace("normal = \"hertz\"", "normal = \"linear\"");
        let err = Scene::from_toml(&linear, "example")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("not available with contact.normal = \"linear\""),
            "{err}"
        );
        assert!(
            Scene::from_toml(&SCENE.replace("constant_dashpot", "viscous"), "example")
                .unwrap_err()
                .to_string()
                .contains("\"tsuji\", \"viscoelastic\", \"constant_dashpot\""),
        );
        // The key table (docs/scene.md) offers it with its partner and summarises it.
        let row = crate::scene::KEYS
            .iter()
            .find(|k| k.key == "contact.damping_model")
            .unwrap();
        assert!(
            row.allowed
                .ends_with("\"tsuji\", \"viscoelastic\", \"constant_dashpot\" (hertz)"),
            "{row:?}"
        );
        assert!(
            row.meaning
                .ends_with("; constant dashpot −c v_n (hertz; e falls with speed)")
        );
        // `simulate check` describes it.
        let report = crate::check::report(&s, "example.toml", Some(1)).unwrap();
        assert!(report.contains("Hertz with a constant dashpot"), "{report}");
        assert!(report.contains("   c = "), "{report}");
        assert!(report.contains("parts dispatched per contact"), "{report}");
        // And the engine runs it: a dissipative contact, so the layer loses energy
        // between kicks of the plates.
        let state = crate::init::initial_state(&s).unwrap();
        let start = crate::engine::Start::Fresh {
            state: &state,
            step: 0,
        };
        let mut e = crate::engine::build(&s, start, 2.0).unwrap();
        e.advance(2000).unwrap();
    }
}
