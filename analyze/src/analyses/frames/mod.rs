//! `frames`: the per-frame table, A_c/A_p against time (the frames of the time plot,
//! transients included), and a step's response in `analysis.json`.

pub mod figure;
pub mod step;
pub mod table;

use serde_json::json;

use crate::error::Result;
use crate::phase::AnalyzedFrame;
use crate::pipeline::{
    Analysis, AnalysisOptions, Figure, FrameAccumulator, FramePlace, ReportOptions, RunAnalysis,
    TimePoint,
};
use crate::read::ProtocolKind;
use figure::plot_timeline;
use step::step_response;
use table::frames_table;

pub struct Frames;

impl Analysis for Frames {
    fn name(&self) -> &'static str {
        "frames"
    }

    fn about(&self) -> &'static str {
        "Per-frame table and A_c/A_p against time"
    }

    fn accumulator(&self, options: &AnalysisOptions) -> Result<Option<Box<dyn FrameAccumulator>>> {
        Ok(Some(Box::new(Timeline {
            wanted: options.timeline,
            points: Vec::new(),
        })))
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
                run.timeline.is_empty().then(|| {
                    "the run was analysed without its timeline (AnalysisOptions::timeline off)"
                        .to_owned()
                })
            },
            draw: |run, _, path| plot_timeline(&run.timeline, path),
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
                "step_time": r.step_time,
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

/// The readings of the time plot's frames ([`RunAnalysis::timeline`]); the per-frame
/// rows are the run's own.
struct Timeline {
    /// [`AnalysisOptions::timeline`].
    wanted: bool,
    points: Vec<TimePoint>,
}

impl FrameAccumulator for Timeline {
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
        run.timeline = self.points;
        Ok(())
    }
}
