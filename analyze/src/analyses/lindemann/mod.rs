//! `lindemann`: Lindemann ratios per measurement window (Γ level, [`crate::lindemann`]):
//! the `lindemann`, `lindemann_convergence` and `lindemann_particles` tables.

pub mod compute;
pub mod table;

use serde_json::json;

use super::{AnalysisOptions, Results, RunAnalysis, ran};
use crate::error::{Error, Result};
use crate::lindemann::{LindemannParams, LindemannResult};
use crate::phase::AnalyzedFrame;
use crate::pipeline::{Analysis, FrameAccumulator, FramePlace};
use crate::ramp::LevelSummary;
use table::{lindemann_convergence_table, lindemann_particles_table, lindemann_table};

pub struct Lindemann;

impl Analysis<Results> for Lindemann {
    fn name(&self) -> &'static str {
        "lindemann"
    }

    fn about(&self) -> &'static str {
        "Lindemann ratios per measurement window"
    }

    fn validate(&self, options: &AnalysisOptions) -> Result<()> {
        options.lindemann.validate()
    }

    fn options_record(&self, options: &AnalysisOptions) -> Option<serde_json::Value> {
        let l = &options.lindemann;
        Some(json!({
            "phase": "square",
            "min_share": l.min_share,
            "bond_cutoff_lattice_spacings": l.bond_cutoff,
            "min_crystallite": l.min_crystallite,
            "min_particles": l.min_particles,
            "min_frames": l.min_frames,
        }))
    }

    fn accumulator(
        &self,
        options: &AnalysisOptions,
    ) -> Result<Option<Box<dyn FrameAccumulator<Results>>>> {
        Ok(Some(Box::new(Windows {
            params: options.lindemann,
            current: Ok(crate::Lindemann::new(options.lindemann)?),
            levels: Vec::new(),
        })))
    }

    fn table_docs(&self) -> Vec<crate::columns::TableDoc> {
        vec![
            table::LINDEMANN.doc(),
            table::LINDEMANN_CONVERGENCE.doc(),
            table::LINDEMANN_PARTICLES.doc(),
        ]
    }

    fn tables(
        &self,
        run: &RunAnalysis,
        _options: &AnalysisOptions,
    ) -> Result<Vec<(&'static str, polars::prelude::DataFrame)>> {
        let ratios = ran(&run.results.lindemann, "lindemann")?;
        if ratios.levels.len() != run.levels.len() {
            return Err(Error::Inconsistent {
                accumulator: "lindemann",
                reason: format!(
                    "{} levels of ratios for the run's {} levels",
                    ratios.levels.len(),
                    run.levels.len()
                ),
            });
        }
        let (levels, ratios) = (&run.levels, &ratios.levels);
        Ok(vec![
            ("lindemann", lindemann_table(levels, ratios)?),
            (
                "lindemann_convergence",
                lindemann_convergence_table(levels, ratios)?,
            ),
            (
                "lindemann_particles",
                lindemann_particles_table(levels, ratios)?,
            ),
        ])
    }
}

/// A level's Lindemann ratios, or why it has none.
pub type LevelRatio = std::result::Result<LindemannResult, String>;

/// The `lindemann` analysis's result ([`Results::lindemann`]).
#[derive(Debug, Clone, Default)]
pub struct LevelRatios {
    /// The ratios over each level's frames, or why it has none: one entry per level of
    /// the run ([`RunAnalysis::levels`]), in the same order.
    pub levels: Vec<LevelRatio>,
}

/// The Lindemann accumulator of the current level (window), or why it has no ratio, and
/// the ratios of the levels before it.
struct Windows {
    params: LindemannParams,
    current: std::result::Result<crate::Lindemann, String>,
    levels: Vec<LevelRatio>,
}

impl FrameAccumulator<Results> for Windows {
    fn accumulate(&mut self, frame: &AnalyzedFrame, _place: &FramePlace) -> Result<()> {
        if let Ok(l) = &mut self.current
            && let Err(e) = l.accumulate(frame)
        {
            self.current = Err(e.to_string());
        }
        Ok(())
    }

    /// Keeps the level's Lindemann ratios, or the reason it has none.
    fn end_level(&mut self, _level: &mut LevelSummary) -> Result<()> {
        let done = std::mem::replace(&mut self.current, Ok(crate::Lindemann::new(self.params)?));
        self.levels
            .push(done.and_then(|l| l.finish().map_err(|e| e.to_string())));
        Ok(())
    }

    /// Warns of every level with a square phase but no ratio.
    fn finish(self: Box<Self>, run: &mut RunAnalysis) -> Result<()> {
        let levels = run.levels.iter().zip(&self.levels);
        let missing = levels.filter_map(|(l, ratio)| match ratio {
            Err(reason) if l.square_fraction.mean > 0.0 => Some(format!(
                "level {} (Γ = {}): no Lindemann ratio: {reason}",
                l.level, l.gamma
            )),
            _ => None,
        });
        let missing: Vec<String> = missing.collect();
        run.warnings.extend(missing);
        run.results.lindemann = Some(LevelRatios {
            levels: self.levels,
        });
        Ok(())
    }
}
