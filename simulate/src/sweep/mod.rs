//! Parameter sweeps: a sweep file expands into one directory per run, which a backend
//! (local child processes, or a Slurm job array) runs idempotently, and whose state
//! `simulate sweep status` reads back.
//!
//! Layout of a sweep directory `DIR`:
//!
//! ```text
//! DIR/sweep.toml              copy of the sweep file it was expanded from
//! DIR/manifest.csv            id, then every swept key (one row per run)
//! DIR/runs/<id>/scene.toml    the run's resolved scene (overrides applied)
//! DIR/runs/<id>/run.mcap      its archive; a resumed run continues into run-1.mcap,
//!                             run-2.mcap, …: the chain, read in that order
//! DIR/runs/<id>/log.txt       what the local backend's run printed
//! DIR/sweep.sbatch            the Slurm backend's job-array script
//! DIR/logs/                   Slurm's per-task output
//! ```

pub mod cost;
pub mod local;
pub mod slurm;
pub mod spec;
pub mod status;
pub mod task;

pub use spec::{RunSpec, Sweep, SweepError};

use std::path::{Path, PathBuf};

/// The file name of the manifest in a sweep directory.
pub const MANIFEST: &str = "manifest.csv";

/// A sweep directory.
#[derive(Debug, Clone)]
pub struct SweepDir {
    pub root: PathBuf,
}

impl SweepDir {
    pub fn new(root: impl Into<PathBuf>) -> Self {
        SweepDir { root: root.into() }
    }

    pub fn manifest(&self) -> PathBuf {
        self.root.join(MANIFEST)
    }

    pub fn run_dir(&self, id: &str) -> PathBuf {
        self.root.join("runs").join(id)
    }

    pub fn scene(&self, id: &str) -> PathBuf {
        self.run_dir(id).join("scene.toml")
    }

    /// The `k`-th archive of run `id`'s chain: `run.mcap`, then `run-k.mcap`.
    pub fn archive(&self, id: &str, k: usize) -> PathBuf {
        let name = if k == 0 {
            "run.mcap".to_string()
        } else {
            format!("run-{k}.mcap")
        };
        self.run_dir(id).join(name)
    }

    /// The archives of run `id` that exist, in chain order.
    pub fn chain(&self, id: &str) -> Vec<PathBuf> {
        (0..)
            .map(|k| self.archive(id, k))
            .take_while(|p| p.exists())
            .collect()
    }

    /// The run ids of the manifest, in order.
    pub fn ids(&self) -> Result<Vec<String>, SweepError> {
        Ok(self
            .read_manifest()?
            .1
            .into_iter()
            .map(|r| r[0].clone())
            .collect())
    }

    /// The manifest's header and rows (each row starts with the run id).
    pub fn read_manifest(&self) -> Result<(Vec<String>, Vec<Vec<String>>), SweepError> {
        let path = self.manifest();
        let text = std::fs::read_to_string(&path).map_err(|source| SweepError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let mut lines = text.lines().map(csv_fields);
        let header = lines.next().unwrap_or_default();
        if header.first().map(String::as_str) != Some("id") {
            return Err(SweepError::Directory {
                path: path.display().to_string(),
                message: "is not a sweep manifest (its first column must be `id`)".into(),
            });
        }
        Ok((header, lines.filter(|r| !r.is_empty()).collect()))
    }
}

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

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Splits one CSV line (fields quoted as [`csv_field`] writes them).
fn csv_fields(line: &str) -> Vec<String> {
    let mut fields = Vec::new();
    let mut field = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => fields.push(std::mem::take(&mut field)),
            (c, _) => field.push(c),
        }
    }
    if !line.is_empty() {
        fields.push(field);
    }
    fields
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_fields_round_trip() {
        for row in [
            vec!["id", "a.b", "x"],
            vec!["0001", "with, comma", "\"quoted\""],
        ] {
            let line = row
                .iter()
                .map(|f| csv_field(f))
                .collect::<Vec<_>>()
                .join(",");
            assert_eq!(csv_fields(&line), row);
        }
    }
}
