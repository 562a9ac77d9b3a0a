//! Per-particle frames as extended XYZ (the format of ASE and OVITO), written one frame
//! at a time.
//!
//! Each frame is a block: the particle count, a comment line of `key=value` pairs, then
//! one line per particle with the columns of [`PROPERTIES`], the same per-particle
//! values as the Parquet export ([`crate::table::particles_table`]) plus OVITO's
//! `Radius` and an integer particle `type`:
//!
//! ```text
//! 2
//! Lattice="Lx 0 0 0 Ly 0 0 0 Lz" Origin="x0 y0 z0" Properties=id:I:1:pos:R:3:… Time=0.5 Step=100 Gamma=1.85 pbc="T T F" units=m
//! 0 0.001 0.002 0.0005 0.01 0.0 -0.02 0.0005 1 square 0.9 0.3 …
//! …
//! ```
//!
//! Lengths are those of the archive (metres, `units=m`, velocities m/s, cell areas m²)
//! or, with [`LengthUnit::Sigma`], in sphere diameters (`units=sigma`: positions, the
//! radius, `Lattice` and `Origin` in σ, velocities σ/s, cell areas σ²). `Time` is in
//! simulated seconds. In reduced units ([`Units::Reduced`], `units=reduced`) lengths
//! are in σ as with `sigma`, velocities in σ per drive period and `Time` in drive
//! periods. `Lz` is the gap h and `Origin` the plate's corner at the bottom
//! plate's height. A periodic box is `[0, Lx) × [0, Ly)`, periodic in x and y
//! (`pbc="T T F"`); a circular plate (centred on the origin) gets its bounding square
//! and `pbc="F F F"`. `Radius` is σ/2, or for a polydisperse run each particle's own
//! d_i/2 ([`ExtxyzWriter::with_diameters`]; lengths in σ are still in units of the
//! number-mean σ). `type` is the phase as an integer, 1 square, 2
//! hexagonal, 3 liquid ([`phase_type`]), for OVITO's colour-by-type. `layer` is −1
//! (bottom), 0 (mid-gap band) or 1 (top); `cluster` is −1 for a particle in no square
//! cluster; `edge_distance_sigma` (σ in either unit) is NaN in a frame without a
//! crystal boundary. Reals are written with the shortest decimal that reads back to the
//! same `f64`, so in metres they equal the Parquet export's values.

use std::fmt::Write as _;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::box2d::PlaneBox;
use crate::columns::Units;
use crate::error::Result;
use crate::partial::{Opener, Partial, PartialWriter, create_partial};
use crate::phase::{AnalyzedFrame, Phase};

/// The `Properties` value: the per-particle columns, in order.
pub const PROPERTIES: &str = "id:I:1:pos:R:3:velo:R:3:Radius:R:1:type:I:1:phase:S:1:psi4_abs:R:1:psi4_arg:R:1:psi6_abs:R:1:psi6_arg:R:1:psi4_coherence:R:1:psi6_coherence:R:1:layer:I:1:other_layer_fraction:R:1:same_layer_fraction:R:1:cell_area:R:1:cluster:I:1:edge_distance_sigma:R:1";

/// Columns per particle line (`pos` and `velo` count three each).
pub const COLUMNS: usize = 22;

/// Length unit of an extended-XYZ file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LengthUnit {
    /// The archive's metres (default).
    #[default]
    Metre,
    /// Sphere diameters σ.
    Sigma,
}

impl LengthUnit {
    /// The `units` value of the header.
    pub fn name(self) -> &'static str {
        match self {
            Self::Metre => "m",
            Self::Sigma => "sigma",
        }
    }
}

/// The radius of each particle of `f`, in the frame's order: half its own diameter
/// (`diameters[id]`) in a polydisperse run, else σ/2. An id without a diameter is an
/// error of `what`.
pub(crate) fn radii(
    f: &crate::Frame,
    diameters: Option<&[f64]>,
    what: &'static str,
) -> Result<Vec<f64>> {
    let Some(d) = diameters else {
        return Ok(vec![0.5 * f.sigma; f.len()]);
    };
    f.ids
        .iter()
        .map(|&id| {
            d.get(id as usize).map(|d| 0.5 * d).ok_or_else(|| {
                crate::error::Error::Inconsistent {
                    accumulator: what,
                    reason: format!(
                        "particle id {id} at t = {} s has no diameter: the run's geometry record gives {} (ids 0 … {})",
                        f.time,
                        d.len(),
                        d.len().saturating_sub(1)
                    ),
                }
            })
        })
        .collect()
}

/// The integer particle type of a phase: 1 square, 2 hexagonal, 3 liquid.
pub fn phase_type(p: Phase) -> u8 {
    match p {
        Phase::Square => 1,
        Phase::Hexagonal => 2,
        Phase::Liquid => 3,
    }
}

/// An extended-XYZ file written frame by frame; the file is created with the first
/// frame, so a writer that saw no frame leaves no file. It is written to its partial
/// file (`partial.rs`) and renamed into place by [`ExtxyzWriter::finish`]: a
/// failed write, or a writer dropped unfinished, leaves no file.
pub struct ExtxyzWriter {
    path: PathBuf,
    unit: LengthUnit,
    units: Units,
    out: Option<BufWriter<PartialWriter>>,
    frames: u64,
    line: String,
    open: Opener,
    /// The partial file `out` writes (dropped after it).
    output: Option<Partial>,
    /// Per-particle diameters by id (a polydisperse run), m; `None`: every sphere σ.
    diameters: Option<Vec<f64>>,
}

impl ExtxyzWriter {
    /// Prepares to write `path` with lengths in `unit`, or in reduced units (which
    /// override `unit`).
    pub fn new(path: &Path, unit: LengthUnit, units: Units) -> Self {
        Self {
            path: path.to_owned(),
            unit,
            units,
            out: None,
            frames: 0,
            line: String::new(),
            open: create_partial,
            output: None,
            diameters: None,
        }
    }

    /// The same writer, giving each particle the radius d_i/2 of its own diameter
    /// (`diameters[id]`, m, a polydisperse run's) instead of σ/2; `None` keeps σ/2.
    pub fn with_diameters(self, diameters: Option<Vec<f64>>) -> Self {
        Self { diameters, ..self }
    }

    /// The same writer, opening its partial file with `open`.
    pub(crate) fn through(self, open: Opener) -> Self {
        Self { open, ..self }
    }

    /// Appends one frame block.
    pub fn write(&mut self, a: &AnalyzedFrame) -> Result<()> {
        let radii = radii(&a.frame, self.diameters.as_deref(), "extxyz export")?;
        if self.out.is_none() {
            let (output, file) = Partial::open(&self.path, self.open)?;
            self.output = Some(output);
            self.out = Some(BufWriter::new(file));
        }
        let (f, s) = (&a.frame, &a.structure);
        // Multipliers of lengths, velocities and the time, and the header's `units`.
        let (scale, vscale, tscale, units) = match (self.units, self.unit) {
            (Units::Reduced(r), _) => {
                (1.0 / f.sigma, r.period / f.sigma, 1.0 / r.period, "reduced")
            }
            (Units::Si, LengthUnit::Metre) => (1.0, 1.0, 1.0, self.unit.name()),
            (Units::Si, LengthUnit::Sigma) => (1.0 / f.sigma, 1.0 / f.sigma, 1.0, self.unit.name()),
        };
        let line = &mut self.line;
        line.clear();
        let (lattice, origin, pbc) = match f.region {
            PlaneBox::Periodic { lx, ly } => ([lx * scale, ly * scale], [0.0, 0.0], "T T F"),
            PlaneBox::Disk { diameter } => {
                let d = diameter * scale;
                ([d, d], [-0.5 * d, -0.5 * d], "F F F")
            }
        };
        // Writing into a String cannot fail.
        let _ = writeln!(line, "{}", f.len());
        let _ = writeln!(
            line,
            "Lattice=\"{:?} 0.0 0.0 0.0 {:?} 0.0 0.0 0.0 {:?}\" Origin=\"{:?} {:?} {:?}\" \
             Properties={PROPERTIES} Time={:?} Step={} Gamma={:?} pbc=\"{pbc}\" units={}",
            lattice[0],
            lattice[1],
            f.gap * scale,
            origin[0],
            origin[1],
            f.plate_z * scale,
            crate::columns::recorded_time(f.time * tscale),
            f.step,
            f.gamma,
            units,
        );
        let out = self.out.as_mut().expect("created above");
        let output = self.output.as_ref().expect("opened with out");
        let err = |source| output.io_error(source);
        out.write_all(line.as_bytes()).map_err(err)?;
        for k in 0..f.len() {
            line.clear();
            let (p, v) = (f.positions[k], f.velocities[k]);
            let edge = s
                .edge_distance
                .as_ref()
                .map_or(f64::NAN, |d| d[k] / f.sigma);
            let _ = writeln!(
                line,
                "{} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {} {} {:?} {:?} {:?} {:?} {:?} {:?} {} {:?} {:?} {:?} {} {:?}",
                f.ids[k],
                p[0] * scale,
                p[1] * scale,
                p[2] * scale,
                v[0] * vscale,
                v[1] * vscale,
                v[2] * vscale,
                radii[k] * scale,
                phase_type(s.phase[k]),
                s.phase[k].name(),
                s.psi4[k].norm(),
                s.psi4[k].arg(),
                s.psi6[k].norm(),
                s.psi6[k].arg(),
                s.psi4_coherence[k],
                s.psi6_coherence[k],
                s.layer[k],
                s.other_layer_fraction[k],
                s.same_layer_fraction[k],
                s.cell_area[k] * scale * scale,
                s.cluster[k].map_or(-1, i64::from),
                edge,
            );
            out.write_all(line.as_bytes()).map_err(err)?;
        }
        self.frames += 1;
        Ok(())
    }

    /// Flushes and closes the file, and renames it into place; returns the frames
    /// written.
    pub fn finish(mut self) -> Result<u64> {
        let (Some(out), Some(output)) = (self.out.take(), self.output.take()) else {
            return Ok(self.frames);
        };
        let file = out
            .into_inner()
            .map_err(|e| output.io_error(e.into_error()))?;
        drop(file);
        output.commit()?;
        Ok(self.frames)
    }
}
