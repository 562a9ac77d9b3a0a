//! `frames`: the per-frame table, A_c/A_p against time (the frames of the time plot,
//! transients included), and a step's response in `analysis.json`.

pub mod figure;
pub mod step;
pub mod table;

use serde_json::json;

use super::{AnalysisOptions, Figure, Results, RunAnalysis, ran};
use crate::error::Result;
use crate::phase::{AnalyzedFrame, FrameSummary};
use crate::pipeline::{Analysis, FrameAccumulator, FramePlace, ReportOptions};
use crate::read::ProtocolKind;
use figure::plot_timeline;
use step::step_response;
use table::frames_table;

pub struct Frames;

impl Analysis<Results> for Frames {
    fn name(&self) -> &'static str {
        "frames"
    }

    fn about(&self) -> &'static str {
        "Per-frame table and A_c/A_p against time"
    }

    fn accumulator(
        &self,
        options: &AnalysisOptions,
    ) -> Result<Option<Box<dyn FrameAccumulator<Results>>>> {
        Ok(Some(Box::new(TimelineAccumulator {
            wanted: options.timeline,
            points: Vec::new(),
        })))
    }

    fn table_docs(&self) -> Vec<crate::columns::TableDoc> {
        vec![table::FRAMES.doc()]
    }

    fn tables(
        &self,
        run: &RunAnalysis,
        options: &AnalysisOptions,
    ) -> Result<Vec<(&'static str, polars::prelude::DataFrame)>> {
        Ok(vec![("frames", frames_table(&run.rows, &options.phase)?)])
    }

    fn figures(&self) -> &'static [Figure] {
        &[Figure {
            name: "area_vs_time",
            place: 10,
            left_out: |run, _| {
                let points = run.results.frames.as_ref().map(|t| &t.points);
                points.is_none_or(|p| p.is_empty()).then(|| {
                    "the run was analysed without its timeline (AnalysisOptions::timeline off)"
                        .to_owned()
                })
            },
            draw: |run, _, units, path| {
                plot_timeline(&ran(&run.results.frames, "frames")?.points, units, path)
            },
        }]
    }

    fn record_keys(&self) -> &'static [&'static str] {
        &["step_response"]
    }

    fn record(
        &self,
        run: &RunAnalysis,
        _options: &AnalysisOptions,
        _report: &ReportOptions,
    ) -> Vec<(&'static str, serde_json::Value)> {
        let ProtocolKind::Step {
            gamma,
            gamma_after,
            step_time,
        } = run.geometry.protocol
        else {
            return Vec::new();
        };
        let r = step_response(&run.rows, gamma, gamma_after, step_time);
        let last = r.after.last().map(|a| a.0);
        let not_yet = |t: Option<f64>| match (t, last) {
            (Some(_), _) => serde_json::Value::Null,
            (None, Some(l)) => json!(format!(
                "not reached by the last analysed frame, {l} s after the step"
            )),
            (None, None) => {
                json!("no analysed frame after the step (use --all-frames for the transient)")
            }
        };
        vec![(
            "step_response",
            json!({
                "gamma": r.gamma,
                "gamma_after": r.gamma_after,
                "step_time": crate::columns::recorded_time(r.step_time),
                "reference_area_fraction": r.reference,
                "time_to_half": r.time_to_half,
                "time_to_half_note": not_yet(r.time_to_half),
                "time_to_zero": r.time_to_zero,
                "time_to_zero_note": not_yet(r.time_to_zero),
                "area_fraction_after": r.after.iter().map(|a| json!({"t_after_step": a.0, "square_area_fraction": a.1})).collect::<Vec<_>>(),
            }),
        )]
    }
}

/// The readings of one frame on the time plot ([`Timeline`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimePoint {
    pub time: f64,
    pub gamma: f64,
    /// Drive phase of the frame, rad in [0, 2π).
    pub drive_phase: f64,
    pub stage: Option<u32>,
    /// Whether the frame lies in a measurement window.
    pub measuring: bool,
    pub summary: FrameSummary,
}

/// The times at which Γ (or the protocol stage) changes along a timeline, with the new
/// Γ: the first point of every stretch after the first.
pub fn gamma_changes(timeline: &[TimePoint]) -> Vec<(f64, f64)> {
    timeline
        .windows(2)
        .filter(|w| w[0].gamma != w[1].gamma || w[0].stage != w[1].stage)
        .map(|w| (w[1].time, w[1].gamma))
        .collect()
}

/// The `frames` analysis's result ([`Results::frames`]): the time plot's data. The
/// per-frame rows of its table are the run's own ([`RunAnalysis::rows`]).
#[derive(Debug, Clone, Default)]
pub struct Timeline {
    /// The readings of every frame in the `from`..`to` window (each `every`-th of them),
    /// measured or not, transients included. The tables use the rows, the frames of the
    /// selection. Empty unless [`AnalysisOptions::timeline`].
    pub points: Vec<TimePoint>,
}

/// Collects the [`Timeline`].
struct TimelineAccumulator {
    /// [`AnalysisOptions::timeline`].
    wanted: bool,
    points: Vec<TimePoint>,
}

impl FrameAccumulator<Results> for TimelineAccumulator {
    fn wants_timeline(&self) -> bool {
        self.wanted
    }

    fn timeline(&mut self, frame: &AnalyzedFrame, place: &FramePlace) {
        self.points.push(TimePoint {
            time: frame.frame.time,
            gamma: frame.frame.gamma,
            drive_phase: frame.frame.drive_phase,
            stage: place.stage,
            measuring: place.measuring,
            summary: frame.structure.summary,
        });
    }

    /// The tables' frames are the run's rows, which the pipeline keeps.
    fn accumulate(&mut self, _frame: &AnalyzedFrame, _place: &FramePlace) -> Result<()> {
        Ok(())
    }

    fn finish(self: Box<Self>, run: &mut RunAnalysis) -> Result<()> {
        run.results.frames = Some(Timeline {
            points: self.points,
        });
        Ok(())
    }
}
