//! The analyses of `analyze run`: one trait, [`Analysis`], implemented once per analysis
//! in a file of this folder, and one list, [`ANALYSES`]. Everything that names the
//! analyses derives from the list: the values (and their help) of `--only` and `--skip`,
//! the set of chosen ones ([`Analyses`]) and its `"analyses"` list in `analysis.json`,
//! the tables and figures `write_report` writes, the reasons of the figures it leaves
//! out, and the entries an analysis adds to `analysis.json`.
//!
//! Every analysed frame is analysed once ([`crate::analyze_frame`] →
//! [`AnalyzedFrame`], which keeps the frame's neighbour query, Voronoi cells, phases and
//! clusters), whatever analyses are chosen; an analysis is an accumulator over those
//! frames ([`FrameAccumulator`]) and never rebuilds cell lists. The pipeline also groups
//! the frames into Γ levels ([`crate::ramp`]) and keeps the per-frame rows, the level
//! summaries and the largest crystal for every run: they are the run's, not an
//! analysis's (its figure, `snapshot`, is drawn with the `frames` analysis).
//!
//! # Adding an analysis
//!
//! 1. Write it in its own file or folder here (see `profile/`: the analysis in
//!    `mod.rs`, its maths in `compute.rs`, its tables in `table.rs`), declared with
//!    `mod` below: a unit struct implementing [`Analysis`] with
//!    - its [`name`](Analysis::name) (lowercase: the value of `--only`/`--skip`, its
//!      name in `analysis.json`) and a one-line [`about`](Analysis::about) (the help of
//!      that value);
//!    - if it needs the frames, an [`accumulator`](Analysis::accumulator): a
//!      [`FrameAccumulator`] that sees each frame of the tables' selection
//!      ([`accumulate`](FrameAccumulator::accumulate)), hears where each Γ level ends
//!      ([`end_level`](FrameAccumulator::end_level), which may add to the level's
//!      summary) and, at the end, puts what it found into the [`RunAnalysis`]
//!      ([`finish`](FrameAccumulator::finish)). The first analyses have fields of
//!      their own there (`timeline`, `profiles`, the levels' `lindemann`), which other
//!      crates read; a new one stores its result in [`RunAnalysis::extra`] under its
//!      name, and its tables read it back with [`RunAnalysis::result`];
//!    - its [`tables`](Analysis::tables) (name and polars table, built in
//!      [`crate::table`]; each table and its columns, with their units, go into
//!      [`crate::columns::TABLES`], from which `docs/tables.md` is regenerated with
//!      `VLAYER_BLESS=1 cargo test -p analyze --test archive docs_tables_md`);
//!    - its [`figures`](Analysis::figures) (name, place among the figures, why it is
//!      left out if it is, how it is drawn, in [`crate::plot`]);
//!    - the top-level entries it adds to `analysis.json`
//!      ([`record_keys`](Analysis::record_keys), [`record`](Analysis::record)).
//! 2. Add one line, the unit struct, to [`ANALYSES`]. Its place there is the order of
//!    its tables and of its name in `analysis.json` among the others'.
//! 3. If it has options, add them to [`RunOptions`] and to `AnalysisArgs` in `main.rs`,
//!    check them in [`validate`](Analysis::validate) and record them in
//!    [`options_record`](Analysis::options_record) (`analysis.json`'s `"options"`).
//!
//! Nothing else changes: the CLI, the report and `analysis.json` follow the list.
//! `analyze/tests/analyses.rs` runs each analysis alone and checks that it writes
//! exactly its tables and figures, and that their columns are documented.

use std::any::Any;
use std::path::Path;

use polars::prelude::DataFrame;

use crate::error::Result;
use crate::phase::AnalyzedFrame;
use crate::pipeline::{RunAnalysis, RunOptions};
use crate::ramp::LevelSummary;
use crate::report::ReportOptions;

mod frames;
pub mod lindemann;
pub mod profile;
mod ramp;

/// Every analysis, in table order: the order of the tables `write_report` writes and
/// of the names in `analysis.json` (figures have their own [`Figure::place`]). Adding an analysis adds one line here
/// (module documentation).
pub const ANALYSES: &[&dyn Analysis] = &[
    &frames::Frames,
    &profile::Profile,
    &lindemann::Lindemann,
    &ramp::Ramp,
];

// [`Analyses`] holds one bit per analysis.
const _: () = assert!(ANALYSES.len() <= u32::BITS as usize);

/// One analysis of a run (module documentation: how to add one).
pub trait Analysis: Sync {
    /// Its name: the value of `--only`/`--skip`, and its name in `analysis.json`.
    fn name(&self) -> &'static str;
    /// What it computes, in one line (the help of its `--only`/`--skip` value).
    fn about(&self) -> &'static str;
    /// Checks its options. Every analysis's options are checked, chosen or not, before
    /// any frame is read.
    fn validate(&self, _options: &RunOptions) -> Result<()> {
        Ok(())
    }
    /// Its options as recorded in `analysis.json` (`"options"`, under its name); `None`
    /// when it has none. Recorded whether it was chosen or not.
    fn options_record(&self, _options: &RunOptions) -> Option<serde_json::Value> {
        None
    }
    /// A fresh accumulator over the run's frames; `None` for an analysis that reads
    /// only what every run collects (the rows and level summaries of [`RunAnalysis`]).
    fn accumulator(&self, _options: &RunOptions) -> Result<Option<Box<dyn FrameAccumulator>>> {
        Ok(None)
    }
    /// Its tables, named (the file stem) and in order.
    fn tables(
        &self,
        run: &RunAnalysis,
        options: &RunOptions,
    ) -> Result<Vec<(&'static str, DataFrame)>>;
    /// Its figures, in order.
    fn figures(&self) -> &'static [Figure] {
        &[]
    }
    /// The top-level keys it adds to `analysis.json`. Each is written for every run,
    /// `null` unless the analysis was chosen and [`Analysis::record`] gave it a value.
    fn record_keys(&self) -> &'static [&'static str] {
        &[]
    }
    /// Values of some of its [`Analysis::record_keys`] for this run.
    fn record(
        &self,
        _run: &RunAnalysis,
        _options: &RunOptions,
        _report: &ReportOptions,
    ) -> Vec<(&'static str, serde_json::Value)> {
        Vec::new()
    }
}

/// A figure of an analysis, written as PNG and SVG under its name.
pub struct Figure {
    /// The file stem, and its name in `analysis.json`'s `figures_not_drawn`.
    pub name: &'static str,
    /// Where the figure comes among the chosen analyses' figures: they are drawn, and
    /// the reasons of those left out are listed, in increasing `place`, equal places in
    /// list order. The first figures keep the order they had before the list (and the
    /// order of `figures_not_drawn` with them): `area_vs_time` 10, `area_vs_gamma` 20,
    /// `profile` 30.
    pub place: u8,
    /// Why the run has nothing to show in it, if it has not: the figure is then not
    /// drawn, and the reason is printed and recorded.
    pub left_out: fn(&RunAnalysis, &RunOptions) -> Option<String>,
    /// Draws it to `path` (format by the extension).
    pub draw: fn(&RunAnalysis, &RunOptions, &Path) -> Result<()>,
}

/// Where an analysed frame lies in the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FramePlace {
    /// The protocol stage.
    pub stage: Option<u32>,
    /// Whether the frame lies in a measurement window.
    pub measuring: bool,
}

/// The state of one analysis over one run. The pipeline calls, in run order,
/// [`FrameAccumulator::timeline`] for the frames of the time plot (if it
/// [wants them](FrameAccumulator::wants_timeline)), [`FrameAccumulator::accumulate`]
/// for the frames of the tables' selection, [`FrameAccumulator::end_level`] after the
/// last frame of each Γ level, and [`FrameAccumulator::finish`] once at the end.
pub trait FrameAccumulator {
    /// Whether it wants the frames of the time plot ([`crate::RunAnalysis::timeline`]:
    /// every frame of the time window, transients included). Frames that only the time
    /// plot needs are analysed only if some accumulator wants them.
    fn wants_timeline(&self) -> bool {
        false
    }
    /// A frame of the time plot.
    fn timeline(&mut self, _frame: &AnalyzedFrame, _place: &FramePlace) {}
    /// A frame of the tables' selection, of the current level.
    fn accumulate(&mut self, frame: &AnalyzedFrame, place: &FramePlace) -> Result<()>;
    /// The current level ended; `level` is its summary, to which the analysis may add.
    fn end_level(&mut self, _level: &mut LevelSummary) -> Result<()> {
        Ok(())
    }
    /// Puts the results into the run's analysis (its levels are final).
    fn finish(self: Box<Self>, run: &mut RunAnalysis) -> Result<()>;
}

/// Results of analyses without a field of their own in [`RunAnalysis`], by analysis
/// name ([`RunAnalysis::extra`]).
pub type ExtraResults =
    std::collections::BTreeMap<&'static str, std::sync::Arc<dyn Any + Send + Sync>>;

/// Which analyses a run computes (and which tables and figures it writes): a subset of
/// [`ANALYSES`].
///
/// Every analysed frame is always analysed (phases, A_c/A_p, temperatures): the
/// analyses are accumulators over those frames, and one not chosen is not accumulated.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct Analyses(u32);

impl Analyses {
    /// All analyses (the default).
    pub const ALL: Self = Self(u32::MAX >> (u32::BITS as usize - ANALYSES.len()));
    /// No analysis; enable some with [`Analyses::with`].
    pub const NONE: Self = Self(0);

    fn bit(name: &str) -> Option<u32> {
        ANALYSES
            .iter()
            .position(|a| a.name() == name)
            .map(|k| 1 << k)
    }

    /// These analyses with `name` switched to `on`; `None` for an unknown name.
    pub fn with(self, name: &str, on: bool) -> Option<Self> {
        let bit = Self::bit(name)?;
        Some(Self(if on { self.0 | bit } else { self.0 & !bit }))
    }

    /// Whether the analysis `name` is chosen (`false` for unknown names).
    pub fn has(&self, name: &str) -> bool {
        Self::bit(name).is_some_and(|bit| self.0 & bit != 0)
    }

    /// The chosen analyses, in table order.
    pub fn iter(self) -> impl Iterator<Item = &'static dyn Analysis> {
        ANALYSES
            .iter()
            .enumerate()
            .filter(move |(k, _)| self.0 & (1 << k) != 0)
            .map(|(_, a)| *a)
    }

    /// The chosen analyses' names, in table order.
    pub fn names(&self) -> Vec<&'static str> {
        self.iter().map(|a| a.name()).collect()
    }

    /// The chosen analyses' figures, in the order they are drawn ([`Figure::place`]).
    pub fn figures(self) -> Vec<&'static Figure> {
        let mut figures: Vec<_> = self.iter().flat_map(|a| a.figures()).collect();
        figures.sort_by_key(|f| f.place);
        figures
    }
}

impl Default for Analyses {
    fn default() -> Self {
        Self::ALL
    }
}

/// `Analyses { frames: true, profile: false, … }`, every analysis of the list (a sweep's
/// cache key holds it).
impl std::fmt::Debug for Analyses {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut s = f.debug_struct("Analyses");
        for a in ANALYSES {
            s.field(a.name(), &self.has(a.name()));
        }
        s.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;

    #[test]
    fn names_tables_and_figures_are_unique() {
        let names: BTreeSet<_> = ANALYSES.iter().map(|a| a.name()).collect();
        assert_eq!(names.len(), ANALYSES.len());
        assert!(
            names
                .iter()
                .all(|n| n.chars().all(|c| c.is_ascii_lowercase() || c == '_'))
        );
        let figures: Vec<_> = ANALYSES
            .iter()
            .flat_map(|a| a.figures().iter().map(|f| f.name))
            .chain(["snapshot"])
            .collect();
        assert_eq!(figures.iter().collect::<BTreeSet<_>>().len(), figures.len());
        let keys: Vec<_> = ANALYSES.iter().flat_map(|a| a.record_keys()).collect();
        assert_eq!(keys.iter().collect::<BTreeSet<_>>().len(), keys.len());
    }

    #[test]
    fn a_set_of_analyses_by_name() {
        let all: Vec<_> = ANALYSES.iter().map(|a| a.name()).collect();
        assert_eq!(Analyses::ALL.names(), all);
        assert!(Analyses::NONE.names().is_empty());
        assert_eq!(Analyses::default(), Analyses::ALL);
        let some = Analyses::NONE.with("ramp", true).unwrap();
        assert!(some.has("ramp") && !some.has("frames") && !some.has("nosuch"));
        assert_eq!(some.with("ramp", false), Some(Analyses::NONE));
        assert!(Analyses::ALL.with("nosuch", true).is_none());
        let skipped = Analyses::ALL.with("profile", false).unwrap();
        assert_eq!(skipped.names(), ["frames", "lindemann", "ramp"]);
        let figures: Vec<_> = Analyses::ALL.figures().iter().map(|f| f.name).collect();
        assert_eq!(figures, ["area_vs_time", "area_vs_gamma", "profile"]);
    }

    #[test]
    fn the_debug_text_is_the_one_sweep_caches_were_keyed_with() {
        let some = Analyses::ALL.with("lindemann", false).unwrap();
        assert_eq!(
            format!("{some:?}"),
            "Analyses { frames: true, profile: true, lindemann: false, ramp: true }"
        );
    }
}
