//! Parameter sweeps: a sweep file expands into one directory per run, which a backend
//! (local child processes, or a Slurm job array) runs idempotently, and whose state
//! `simulate sweep status` reads back.
//!
//! The layout of a sweep directory (where each run's scene and chain of archives are,
//! and the manifest) is `schemas::sweep_dir`, documented there: `analyze sweep` reads
//! it without depending on the engine.

pub mod cost;
pub mod local;
pub mod slurm;
pub mod spec;
pub mod status;
pub mod task;

pub use schemas::sweep_dir::{MANIFEST, SweepDir};
pub use spec::{RunSpec, Sweep, SweepError};

use schemas::sweep_dir::csv_field;
use std::path::Path;

/// The manifest of a sweep's runs: `id`, then every swept key; strings as they are,
/// numbers as written in the sweep file.
pub fn manifest_csv(sweep: &Sweep, runs: &[RunSpec]) -> String {
    let mut out = String::from("id");
    for k in sweep.keys() {
        out.push(',');
        out.push_str(&csv_field(&k));
    }
    out.push('\n');
    for r in runs {
        out.push_str(&r.id);
        for (_, v) in &r.values {
            out.push(',');
            let text = match v.as_str() {
                Some(s) => s.to_string(),
                None => v.to_string().trim().to_string(),
            };
            out.push_str(&csv_field(&text));
        }
        out.push('\n');
    }
    out
}

/// Writes the expanded sweep into `dir`. A directory that already holds this very
/// sweep (same manifest and scenes) is left as it is, so that re-invoking a sweep is
/// safe; one that holds another sweep is refused before anything is written.
pub fn write(dir: &SweepDir, sweep: &Sweep, runs: &[RunSpec]) -> Result<(), SweepError> {
    let manifest = manifest_csv(sweep, runs);
    let io = |path: &Path| {
        let path = path.display().to_string();
        move |source| SweepError::Io { path, source }
    };
    let other = |path: &Path, what: &str| SweepError::Directory {
        path: dir.root.display().to_string(),
        message: format!(
            "holds another sweep ({} differs{what}); choose another output directory",
            path.display()
        ),
    };
    if let Ok(old) = std::fs::read_to_string(dir.manifest()) {
        if old != manifest {
            return Err(other(&dir.manifest(), " from this sweep's runs"));
        }
        for r in runs {
            let path = dir.scene(&r.id);
            if std::fs::read_to_string(&path).ok().as_deref() != Some(r.text.as_str()) {
                return Err(other(&path, ""));
            }
        }
        return Ok(());
    }
    crate::cli::make_dir(&dir.root).map_err(io(&dir.root))?;
    for r in runs {
        let run_dir = dir.run_dir(&r.id);
        crate::cli::make_dir(&run_dir).map_err(io(&run_dir))?;
        let path = dir.scene(&r.id);
        std::fs::write(&path, &r.text).map_err(io(&path))?;
    }
    let copy = dir.root.join("sweep.toml");
    std::fs::write(&copy, &sweep.text).map_err(io(&copy))?;
    // The manifest last: its presence says the expansion is complete.
    let path = dir.manifest();
    std::fs::write(&path, manifest).map_err(io(&path))
}
