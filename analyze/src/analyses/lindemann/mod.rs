//! `lindemann`: Lindemann ratios per measurement window (Γ level, [`crate::lindemann`]):
//! the `lindemann`, `lindemann_convergence` and `lindemann_particles` tables.

pub mod compute;
pub mod table;

use serde_json::json;

use crate::error::Result;
use crate::lindemann::LindemannParams;
use crate::phase::AnalyzedFrame;
use crate::pipeline::{Analysis, AnalysisOptions, FrameAccumulator, FramePlace, RunAnalysis};
use crate::ramp::LevelSummary;
use table::{lindemann_convergence_table, lindemann_particles_table, lindemann_table};

pub struct Lindemann;

impl Analysis for Lindemann {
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

    fn accumulator(&self, options: &AnalysisOptions) -> Result<Option<Box<dyn FrameAccumulator>>> {
        Ok(Some(Box::new(Windows {
            params: options.lindemann,
            current: Ok(crate::Lindemann::new(options.lindemann)?),
        })))
    }

    fn tables(
        &self,
        run: &RunAnalysis,
        _options: &AnalysisOptions,
    ) -> Result<Vec<(&'static str, polars::prelude::DataFrame)>> {
        let levels = &run.levels;
        Ok(vec![
            ("lindemann", lindemann_table(levels)?),
            (
                "lindemann_convergence",
                lindemann_convergence_table(levels)?,
            ),
            ("lindemann_particles", lindemann_particles_table(levels)?),
        ])
    }
}

/// The Lindemann accumulator of the current level (window), or why it has no ratio.
struct Windows {
    params: LindemannParams,
    current: std::result::Result<crate::Lindemann, String>,
}

impl FrameAccumulator for Windows {
    fn accumulate(&mut self, frame: &AnalyzedFrame, _place: &FramePlace) -> Result<()> {
        if let Ok(l) = &mut self.current
            && let Err(e) = l.accumulate(frame)
        {
            self.current = Err(e.to_string());
        }
        Ok(())
    }

    /// Sets the level's Lindemann ratios, or the reason it has none.
    fn end_level(&mut self, level: &mut LevelSummary) -> Result<()> {
        let done = std::mem::replace(&mut self.current, Ok(crate::Lindemann::new(self.params)?));
        level.lindemann = done.and_then(|l| l.finish().map_err(|e| e.to_string()));
        Ok(())
    }

    /// Warns of every level with a square phase but no ratio.
    fn finish(self: Box<Self>, run: &mut RunAnalysis) -> Result<()> {
        let missing = run.levels.iter().filter_map(|l| match &l.lindemann {
            Err(reason) if l.square_fraction.mean > 0.0 => Some(format!(
                "level {} (Γ = {}): no Lindemann ratio: {reason}",
                l.level, l.gamma
            )),
            _ => None,
        });
        let missing: Vec<String> = missing.collect();
        run.warnings.extend(missing);
        Ok(())
    }
}
