//! `studies accuracy --quick` end to end: the command runs from the workspace root on the
//! example scenes, writes its report, and what it measured obeys what must hold whatever
//! the machine: the finest setting is its own reference, the contact error converges at
//! first order, a change of contact time at fixed restitution and steps per contact
//! leaves the isolated-collision errors unchanged, and the energy residual falls as dt
//! shrinks.

use std::collections::HashMap;
use std::path::PathBuf;
use std::process::Command;

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// Rows of a CSV file as maps from column name to text.
fn csv(path: &std::path::Path) -> Vec<HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(str::to_owned))
                .collect()
        })
        .collect()
}

fn num(row: &HashMap<String, String>, key: &str) -> f64 {
    row[key]
        .parse()
        .unwrap_or_else(|_| panic!("{key} = {:?} is not a number", row[key]))
}

#[test]
fn quick_accuracy_report_is_complete_and_consistent() {
    let out = std::env::temp_dir().join(format!("vlayer-accuracy-{}", std::process::id()));
    let status = Command::new(env!("CARGO_BIN_EXE_studies"))
        .current_dir(workspace())
        .args(["accuracy", "--quick", "-o"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    for f in [
        "report.md",
        "accuracy.csv",
        "convergence.csv",
        "cost.csv",
        "convergence.png",
        "cost_vs_n.png",
        "error_vs_cost_reference_steps_per_contact.png",
        "error_vs_cost_reference_contact_time.png",
        "error_vs_cost_gas_steps_per_contact.png",
        "error_vs_cost_gas_contact_time.png",
    ] {
        let p = out.join(f);
        assert!(
            std::fs::metadata(&p).is_ok_and(|m| m.len() > 0),
            "{} missing",
            p.display()
        );
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## f32 frames against f64 frames"));
    assert!(report.contains("## Cost against N"));

    // The contact converges at first order (docs/physics.md §6): fitted order within 0.8–1.3
    // and every refinement lowers the worst error.
    let conv = csv(&out.join("convergence.csv"));
    for partner in ["pair", "wall"] {
        let rows: Vec<_> = conv.iter().filter(|r| r["partner"] == partner).collect();
        assert!(rows.len() >= 3);
        for w in rows.windows(2) {
            assert!(
                num(w[1], "worst_relative_error") < num(w[0], "worst_relative_error"),
                "{partner}: no convergence at {}",
                w[1]["steps_per_contact"]
            );
        }
        let (a, b) = (rows[0], rows[rows.len() - 1]);
        let order = (num(a, "worst_relative_error") / num(b, "worst_relative_error")).ln()
            / (num(a, "dt_s") / num(b, "dt_s")).ln();
        assert!((0.8..1.3).contains(&order), "{partner}: order {order}");
    }

    let acc = csv(&out.join("accuracy.csv"));
    let select = |scene: &str, sweep: &str, obs: &str| -> Vec<&HashMap<String, String>> {
        acc.iter()
            .filter(|r| r["scene"] == scene && r["sweep"] == sweep && r["observable"] == obs)
            .collect()
    };
    // The finest setting is the reference of the steps sweep: zero error there.
    let t = select("reference", "steps_per_contact", "t_xy");
    assert_eq!(t.len(), 3);
    let finest = t
        .iter()
        .max_by(|a, b| num(a, "steps_per_contact").total_cmp(&num(b, "steps_per_contact")))
        .unwrap();
    assert_eq!(num(finest, "relative_error"), 0.0);
    // Contact time at fixed restitution and steps per contact: an isolated collision is
    // the same in units of t_c, so its error does not move (to round-off).
    for obs in ["restitution_pair", "restitution_wall"] {
        let rows = select("reference", "contact_time", obs);
        assert_eq!(rows.len(), 3);
        let w0 = num(rows[0], "worst_relative_error_vs_analytic");
        for r in &rows {
            let w = num(r, "worst_relative_error_vs_analytic");
            assert!((w - w0).abs() < 1e-6 * w0, "{obs}: {w} against {w0}");
        }
    }
    // The energy budget closes better as dt shrinks.
    let e = select("reference", "steps_per_contact", "energy_residual");
    for w in e.windows(2) {
        assert!(num(w[1], "value") < num(w[0], "value"));
    }
    std::fs::remove_dir_all(&out).ok();
}
