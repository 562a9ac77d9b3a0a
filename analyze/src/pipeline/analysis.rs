//! The host's side of an analysis: the [`Analysis`] trait every analysis implements,
//! the [`FrameAccumulator`] it runs over a run's frames, its [`Figure`]s, and
//! [`Analyses`], a choice among a list of analyses. The list itself
//! ([`crate::analyses::ANALYSES`]) lives above the pipeline and the analyses: this
//! module imports no analysis.
//!
//! Every type here is generic over `R`, the results of the list's analyses (the
//! crate's is [`crate::analyses::Results`], one typed field per analysis): an
//! accumulator puts its analysis's result into [`RunAnalysis::results`], and the
//! analysis's tables and figures read it back from there, typed.

use std::path::Path;

use polars::prelude::DataFrame;

use super::{AnalysisOptions, RunAnalysis};
use crate::columns::{TableDoc, Units};
use crate::error::Result;
use crate::phase::AnalyzedFrame;
use crate::ramp::LevelSummary;
use crate::table::TableFormat;

/// One analysis of a run (module documentation: how to add one).
pub trait Analysis<R>: Sync {
    /// Its name: the value of `--only`/`--skip`, and its name in `analysis.json`.
    fn name(&self) -> &'static str;
    /// What it computes, in one line (the help of its `--only`/`--skip` value).
    fn about(&self) -> &'static str;
    /// Checks its options. Every analysis's options are checked, chosen or not, before
    /// any frame is read.
    fn validate(&self, _options: &AnalysisOptions<R>) -> Result<()> {
        Ok(())
    }
    /// Its options as recorded in `analysis.json` (`"options"`, under its name); `None`
    /// when it has none. Recorded whether it was chosen or not.
    fn options_record(&self, _options: &AnalysisOptions<R>) -> Option<serde_json::Value> {
        None
    }
    /// A fresh accumulator over the run's frames, which puts the analysis's result into
    /// [`RunAnalysis::results`]; `None` for an analysis that reads only what every run
    /// collects (the rows and level summaries of [`RunAnalysis`]).
    fn accumulator(
        &self,
        _options: &AnalysisOptions<R>,
    ) -> Result<Option<Box<dyn FrameAccumulator<R>>>> {
        Ok(None)
    }
    /// The documentation of its tables, in the order of [`Analysis::tables`]: each
    /// table's [`TableDef::doc`](crate::columns::TableDef::doc), the definition its
    /// table is built from (`docs/tables.md`, the Parquet unit metadata).
    fn table_docs(&self) -> Vec<TableDoc>;
    /// Its tables, named (the file stem) and in order.
    fn tables(
        &self,
        run: &RunAnalysis<R>,
        options: &AnalysisOptions<R>,
    ) -> Result<Vec<(&'static str, DataFrame)>>;
    /// Its figures, in order.
    fn figures(&self) -> &'static [Figure<R>] {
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
        _run: &RunAnalysis<R>,
        _options: &AnalysisOptions<R>,
        _report: &ReportOptions,
    ) -> Vec<(&'static str, serde_json::Value)> {
        Vec::new()
    }
}

/// A figure of an analysis, written as PNG and SVG under its name.
pub struct Figure<R: 'static> {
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
    pub left_out: fn(&RunAnalysis<R>, &AnalysisOptions<R>) -> Option<String>,
    /// Draws it to `path` (format by the extension), its axes in `units` (the tables'
    /// `--units`).
    pub draw: fn(&RunAnalysis<R>, &AnalysisOptions<R>, &crate::columns::Units, &Path) -> Result<()>,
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
pub trait FrameAccumulator<R> {
    /// Whether it wants the frames of the time plot (every frame of the time window,
    /// transients included). Frames that only the time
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
    /// Puts the analysis's result into the run's [`RunAnalysis::results`] (its levels
    /// are final).
    fn finish(self: Box<Self>, run: &mut RunAnalysis<R>) -> Result<()>;
}

/// Which analyses a run computes (and which tables and figures it writes): a subset of
/// a list of analyses (the crate's is [`crate::analyses::ANALYSES`], whose
/// `Analyses::ALL` and `Analyses::NONE` are defined with it).
///
/// Every analysed frame is always analysed (phases, A_c/A_p, temperatures): the
/// analyses are accumulators over those frames, and one not chosen is not accumulated.
pub struct Analyses<R: 'static> {
    /// Every analysis of the list, chosen or not, in table order.
    list: &'static [&'static dyn Analysis<R>],
    /// One bit per analysis of `list`.
    chosen: u32,
}

impl<R> Clone for Analyses<R> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<R> Copy for Analyses<R> {}

impl<R> Analyses<R> {
    /// Every analysis of `list` (at most 32).
    pub const fn all_of(list: &'static [&'static dyn Analysis<R>]) -> Self {
        assert!(list.len() <= u32::BITS as usize);
        let chosen = if list.is_empty() {
            0
        } else {
            u32::MAX >> (u32::BITS - list.len() as u32)
        };
        Self { list, chosen }
    }

    /// No analysis of `list`; enable some with [`Analyses::with`].
    pub const fn none_of(list: &'static [&'static dyn Analysis<R>]) -> Self {
        assert!(list.len() <= u32::BITS as usize);
        Self { list, chosen: 0 }
    }

    /// Every analysis of the list, chosen or not, in table order.
    pub fn list(&self) -> &'static [&'static dyn Analysis<R>] {
        self.list
    }

    fn bit(&self, name: &str) -> Option<u32> {
        self.list
            .iter()
            .position(|a| a.name() == name)
            .map(|k| 1 << k)
    }

    /// These analyses with `name` switched to `on`; `None` for an unknown name.
    pub fn with(self, name: &str, on: bool) -> Option<Self> {
        let bit = self.bit(name)?;
        let chosen = if on {
            self.chosen | bit
        } else {
            self.chosen & !bit
        };
        Some(Self { chosen, ..self })
    }

    /// Whether the analysis `name` is chosen (`false` for unknown names).
    pub fn has(&self, name: &str) -> bool {
        self.bit(name).is_some_and(|bit| self.chosen & bit != 0)
    }

    /// The chosen analyses, in table order.
    pub fn iter(self) -> impl Iterator<Item = &'static dyn Analysis<R>> {
        self.list
            .iter()
            .enumerate()
            .filter(move |(k, _)| self.chosen & (1 << k) != 0)
            .map(|(_, a)| *a)
    }

    /// The chosen analyses' names, in table order.
    pub fn names(&self) -> Vec<&'static str> {
        self.iter().map(|a| a.name()).collect()
    }

    /// The chosen analyses' figures, in the order they are drawn ([`Figure::place`]).
    pub fn figures(self) -> Vec<&'static Figure<R>> {
        let mut figures: Vec<_> = self.iter().flat_map(|a| a.figures()).collect();
        figures.sort_by_key(|f| f.place);
        figures
    }
}

/// The same choice among lists of the same analyses (by name, in order; a `const`
/// list has no one address to compare).
impl<R> PartialEq for Analyses<R> {
    fn eq(&self, other: &Self) -> bool {
        self.chosen == other.chosen
            && self.list.len() == other.list.len()
            && self
                .list
                .iter()
                .zip(other.list)
                .all(|(a, b)| a.name() == b.name())
    }
}

impl<R> Eq for Analyses<R> {}

/// `Analyses { frames: true, profile: false, … }`, every analysis of the list (a sweep's
/// cache key holds it).
impl<R> std::fmt::Debug for Analyses<R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut s = f.debug_struct("Analyses");
        for a in self.list {
            s.field(a.name(), &self.has(a.name()));
        }
        s.finish()
    }
}

/// Both table formats, the default of [`ReportOptions::formats`].
pub const BOTH_FORMATS: &[TableFormat] = &[TableFormat::Parquet, TableFormat::Csv];

/// How [`crate::report::write_report`] writes its tables, and what it writes besides
/// them; an analysis's [`record`](Analysis::record) reads it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReportOptions {
    /// Each table is written once per format, same columns. Default both.
    pub formats: &'static [TableFormat],
    /// Whether to draw the figures (each as PNG and SVG).
    pub plots: bool,
    /// A_c/A_p above which a level counts as crystalline for the transition points.
    pub transition_threshold: f64,
    /// Units of the tables ([`crate::columns`]). Default SI.
    pub units: Units,
}

impl Default for ReportOptions {
    fn default() -> Self {
        Self {
            formats: BOTH_FORMATS,
            plots: true,
            transition_threshold: 0.05,
            units: Units::Si,
        }
    }
}
