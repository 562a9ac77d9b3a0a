//! The analyses of `analyze run` and their one list, [`ANALYSES`]. The trait they
//! implement, [`Analysis`], and the run they read are the pipeline's
//! ([`crate::pipeline`], which imports no analysis); this list lives above both.
//! Everything that names the analyses derives from the list: the values (and their
//! help) of `--only` and `--skip`, the set of chosen ones ([`Analyses`]: `ALL` and
//! `NONE` are defined here, over this list, as is the default [`AnalysisOptions`]) and its
//! `"analyses"` list in `analysis.json`, the tables and figures `write_report` writes,
//! the reasons of the figures it leaves out, and the entries an analysis adds to
//! `analysis.json`.
//!
//! Every analysed frame is analysed once ([`crate::analyze_frame`] →
//! [`crate::AnalyzedFrame`], which keeps the frame's neighbour query, Voronoi cells,
//! phases and clusters), whatever analyses are chosen; an analysis is an accumulator
//! over those frames ([`FrameAccumulator`]) and never rebuilds cell lists. The pipeline
//! also groups the frames into Γ levels ([`crate::ramp`]) and keeps the per-frame rows,
//! the level summaries and the largest crystal for every run: they are the run's, not
//! an analysis's (its figure, `snapshot`, is drawn with the `frames` analysis).
//!
//! # Adding an analysis
//!
//! 1. Make its folder here (see `profile/`): `mod.rs` holds a unit struct implementing
//!    [`Analysis`], `compute.rs` its maths, `table.rs` its tables, `figure.rs` its
//!    figures. The unit struct has
//!    - its [`name`](Analysis::name) (lowercase: the value of `--only`/`--skip`, its
//!      name in `analysis.json`) and a one-line [`about`](Analysis::about) (the help of
//!      that value);
//!    - if it needs the frames, an [`accumulator`](Analysis::accumulator): a
//!      [`FrameAccumulator`] that sees each frame of the tables' selection
//!      ([`accumulate`](FrameAccumulator::accumulate)), hears where each Γ level ends
//!      ([`end_level`](FrameAccumulator::end_level), which may add to the level's
//!      summary) and, at the end, puts its result into its own field of [`Results`]
//!      ([`finish`](FrameAccumulator::finish): `run.results.<name> = Some(…)`), a type
//!      its folder defines;
//!    - its tables: in its `table.rs`, one [`TableDef`](crate::columns::TableDef) per
//!      table, each column defined once with its name, unit, meaning and getter from
//!      the table's row type (a [`Col`](crate::columns::Col); the level columns are
//!      shared, [`LevelRow`](crate::table::LevelRow)); [`tables`](Analysis::tables)
//!      builds them ([`TableDef::build`](crate::columns::TableDef::build)) and
//!      [`table_docs`](Analysis::table_docs) gives their documentation, from which
//!      [`crate::columns::TABLES`], the Parquet unit metadata and `docs/tables.md` derive
//!      (regenerate it with
//!      `VLAYER_BLESS=1 cargo test -p analyze --test archive docs_tables_md`);
//!    - its [`figures`](Analysis::figures) (name, place among the figures, why it is
//!      left out if it is, how it is drawn: in its `figure.rs`, a type implementing
//!      `crate::plot::Figure` drawn with `crate::plot::render`);
//!    - the top-level entries it adds to `analysis.json`
//!      ([`record_keys`](Analysis::record_keys), [`record`](Analysis::record)).
//! 2. Declare the folder below (`pub mod`), add one line, the unit struct, to
//!    [`ANALYSES`] (its place there is the order of its tables and of its name in
//!    `analysis.json` among the others'), and, if it keeps a result, its field to
//!    [`Results`].
//! 3. If it has options, add them to [`AnalysisOptions`] (`crate::pipeline`), to its
//!    default here and to `AnalysisArgs` in `main.rs`, check them in
//!    [`validate`](Analysis::validate) and record them in
//!    [`options_record`](Analysis::options_record) (`analysis.json`'s `"options"`).
//!
//! The CLI, the report and `analysis.json` follow the list.
//! `analyze/tests/analyses.rs` runs each analysis alone and checks that it writes
//! exactly its tables and figures, and that their columns are documented.

use crate::error::{Error, Result};
use crate::pipeline::{self, FrameSelection};
pub use crate::pipeline::{Analysis, FrameAccumulator, FramePlace, ReportOptions};

pub mod frames;
pub mod lindemann;
pub mod profile;
pub mod ramp;

/// Every analysis, in table order: the order of the tables `write_report` writes and
/// of the names in `analysis.json` (figures have their own [`Figure::place`]). Adding
/// an analysis adds one line here, and its field to [`Results`] if it keeps a result
/// (module documentation).
pub const ANALYSES: &[&dyn Analysis<Results>] = &[
    &frames::Frames,
    &profile::Profile,
    &lindemann::Lindemann,
    &ramp::Ramp,
];

// [`Analyses`] holds one bit per analysis.
const _: () = assert!(ANALYSES.len() <= u32::BITS as usize);

/// The results of the analyses of [`ANALYSES`]: one typed field per analysis that keeps
/// a result of its own, `None` unless it ran, filled by its accumulator's
/// [`finish`](FrameAccumulator::finish) (`ramp` reads the level summaries every run
/// collects, and has none). The pipeline is generic over this type
/// ([`crate::pipeline`], "Typed results"), so it names no analysis.
#[derive(Debug, Clone, Default)]
pub struct Results {
    /// The `frames` analysis's time plot readings.
    pub frames: Option<frames::Timeline>,
    /// The `profile` analysis's edge profiles.
    pub profile: Option<profile::Profiles>,
    /// The `lindemann` analysis's ratios, one entry per level.
    pub lindemann: Option<lindemann::LevelRatios>,
}

/// The result of the analysis `name` that `field` holds, or an error if it did not run
/// (its tables were asked for without it).
pub(crate) fn ran<'a, T>(field: &'a Option<T>, name: &'static str) -> Result<&'a T> {
    field.as_ref().ok_or_else(|| Error::Inconsistent {
        accumulator: name,
        reason: "the analysis did not run, so it has no result".to_owned(),
    })
}

/// The pipeline's types over the results of [`ANALYSES`].
pub type RunAnalysis = pipeline::RunAnalysis<Results>;
/// Options of a run analysis over [`ANALYSES`].
pub type AnalysisOptions = pipeline::AnalysisOptions<Results>;
/// A choice among [`ANALYSES`].
pub type Analyses = pipeline::Analyses<Results>;
/// A figure of an analysis of [`ANALYSES`].
pub type Figure = pipeline::Figure<Results>;

impl Analyses {
    /// All analyses of [`ANALYSES`] (the default).
    pub const ALL: Self = Self::all_of(ANALYSES);
    /// No analysis of [`ANALYSES`]; enable some with [`Analyses::with`].
    pub const NONE: Self = Self::none_of(ANALYSES);
}

impl Default for Analyses {
    fn default() -> Self {
        Self::ALL
    }
}

/// Every option at its documented default, with every analysis of [`ANALYSES`].
impl Default for AnalysisOptions {
    fn default() -> Self {
        Self {
            phase: Default::default(),
            profile: Default::default(),
            lindemann: Default::default(),
            selection: FrameSelection::Measured,
            every: 1,
            from: f64::NEG_INFINITY,
            to: f64::INFINITY,
            analyses: Analyses::ALL,
            timeline: true,
        }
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
