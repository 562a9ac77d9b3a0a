//! Per-particle frames as extended XYZ (the format of ASE and OVITO), written one frame
//! at a time.
//!
//! Each frame is a block: the particle count, a comment line of `key=value` pairs, then
//! one line per particle with the columns of [`PROPERTIES`]:
//!
//! ```text
//! 2
//! Lattice="Lx 0 0 0 Ly 0 0 0 Lz" Origin="x0 y0 z0" Properties=id:I:1:pos:R:3:… Time=0.5 Step=100 Gamma=1.85 pbc="T T F" units=m
//! 0 0.001 0.002 0.0005 0.01 0.0 -0.02 0.9 0.3 0.1 -1 square 3
//! …
//! ```
//!
//! Lengths are those of the archive (metres, `units=m`), velocities m/s, `Time` in
//! simulated seconds. `Lz` is the gap h and `Origin` the plate's corner at the bottom
//! plate's height. A periodic box is `[0, Lx) × [0, Ly)`, periodic in x and y
//! (`pbc="T T F"`); a circular plate (centred on the origin) gets its bounding square
//! and `pbc="F F F"`. `layer` is −1 (bottom), 0 (mid-gap band) or 1 (top); `cluster` is
//! −1 for a particle in no square cluster. Reals are written with the shortest decimal
//! that reads back to the same `f64`, so they equal the Parquet export's values.

use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::box2d::PlaneBox;
use crate::error::{Error, Result, create_file};
use crate::phase::AnalyzedFrame;

/// The `Properties` value: the per-particle columns, in order.
pub const PROPERTIES: &str = "id:I:1:pos:R:3:velo:R:3:psi4_abs:R:1:psi4_arg:R:1:psi6_abs:R:1:layer:I:1:phase:S:1:cluster:I:1";

/// Columns per particle line (`pos` and `velo` count three each).
pub const COLUMNS: usize = 13;

/// An extended-XYZ file written frame by frame; the file is created with the first
/// frame, so a writer that saw no frame leaves no file.
pub struct ExtxyzWriter {
    path: PathBuf,
    out: Option<BufWriter<File>>,
    frames: u64,
    line: String,
}

impl ExtxyzWriter {
    /// Prepares to write `path`.
    pub fn new(path: &Path) -> Self {
        Self {
            path: path.to_owned(),
            out: None,
            frames: 0,
            line: String::new(),
        }
    }

    /// Appends one frame block.
    pub fn write(&mut self, a: &AnalyzedFrame) -> Result<()> {
        if self.out.is_none() {
            let file = create_file(&self.path)?;
            self.out = Some(BufWriter::new(file));
        }
        let (f, s) = (&a.frame, &a.structure);
        let line = &mut self.line;
        line.clear();
        let (lattice, origin, pbc) = match f.region {
            PlaneBox::Periodic { lx, ly } => ([lx, ly], [0.0, 0.0], "T T F"),
            PlaneBox::Disk { diameter } => (
                [diameter, diameter],
                [-0.5 * diameter, -0.5 * diameter],
                "F F F",
            ),
        };
        // Writing into a String cannot fail.
        let _ = writeln!(line, "{}", f.len());
        let _ = writeln!(
            line,
            "Lattice=\"{:?} 0.0 0.0 0.0 {:?} 0.0 0.0 0.0 {:?}\" Origin=\"{:?} {:?} {:?}\" \
             Properties={PROPERTIES} Time={:?} Step={} Gamma={:?} pbc=\"{pbc}\" units=m",
            lattice[0], lattice[1], f.gap, origin[0], origin[1], f.plate_z, f.time, f.step, f.gamma,
        );
        let out = self.out.as_mut().expect("created above");
        let err = |source| Error::Io {
            path: self.path.clone(),
            source,
        };
        out.write_all(line.as_bytes()).map_err(err)?;
        for k in 0..f.len() {
            line.clear();
            let (p, v) = (f.positions[k], f.velocities[k]);
            let _ = writeln!(
                line,
                "{} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {} {} {}",
                f.ids[k],
                p[0],
                p[1],
                p[2],
                v[0],
                v[1],
                v[2],
                s.psi4[k].norm(),
                s.psi4[k].arg(),
                s.psi6[k].norm(),
                s.layer[k],
                s.phase[k].name(),
                s.cluster[k].map_or(-1, i64::from),
            );
            out.write_all(line.as_bytes()).map_err(err)?;
        }
        self.frames += 1;
        Ok(())
    }

    /// Flushes and closes the file; returns the frames written.
    pub fn finish(self) -> Result<u64> {
        if let Some(mut out) = self.out {
            out.flush().map_err(|source| Error::Io {
                path: self.path.clone(),
                source,
            })?;
        }
        Ok(self.frames)
    }
}
