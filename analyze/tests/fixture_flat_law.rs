//! Old archives keep analysing: `analyze info` and `analyze run` on the archives of
//! `data/fixtures/flat-law/` (a circular cell with Hertz, the tangential spring and
//! rolling resistance, written by the engine of a0391eb, the last build whose contact
//! law was one flat struct, and its continuation).

use std::path::PathBuf;
use std::process::Command;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../data/fixtures/flat-law")
        .join(name)
}

#[test]
fn the_flat_law_archives_read_and_analyse() {
    let bin = env!("CARGO_BIN_EXE_analyze");
    for name in ["hertz-spring.mcap", "hertz-spring-continued.mcap"] {
        let info = Command::new(bin)
            .arg("info")
            .arg(fixture(name))
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&info.stdout);
        assert!(
            info.status.success(),
            "{name}: {text}{}",
            String::from_utf8_lossy(&info.stderr)
        );
        assert!(
            text.contains("N = 40") && text.contains("/contact_history"),
            "{text}"
        );

        let out = std::env::temp_dir().join(format!(
            "analyze-fixture-flat-law-{}-{name}",
            std::process::id()
        ));
        let run = Command::new(bin)
            .args(["--threads", "1", "run"])
            .arg(fixture(name))
            .arg("-o")
            .arg(&out)
            .args(["--only", "frames", "--format", "csv", "--all-frames"])
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        let frames = std::fs::read_to_string(out.join("frames.csv")).unwrap();
        assert!(frames.lines().count() > 2, "{name}: {frames}");
        let _ = std::fs::remove_dir_all(&out);
    }
}
