//! `ramp`: the per-Γ-level means ([`crate::ramp`], which every run collects): the `ramp`
//! table, A_c/A_p against Γ, and a ramp's nucleation and melting Γ, the Γ from which
//! the crystal is gone, and the disappearance of the square phase in `analysis.json`.

pub mod figure;
pub mod table;

use serde_json::json;

use super::{AnalysisOptions, Figure, Results, RunAnalysis};
use crate::error::Result;
use crate::pipeline::{Analysis, ReportOptions};
use crate::ramp::{GONE_AREA_FRACTION, crystal_gone_gamma, disappearance, transition_gammas};
use crate::read::ProtocolKind;
use figure::plot_levels;
use table::ramp_table;

pub struct Ramp;

impl Analysis<Results> for Ramp {
    fn name(&self) -> &'static str {
        "ramp"
    }

    fn about(&self) -> &'static str {
        "Per-Γ-level means, A_c/A_p against Γ, nucleation and melting Γ"
    }

    fn table_docs(&self) -> Vec<crate::columns::TableDoc> {
        vec![table::RAMP.doc()]
    }

    fn tables(
        &self,
        run: &RunAnalysis,
        options: &AnalysisOptions,
    ) -> Result<Vec<(&'static str, polars::prelude::DataFrame)>> {
        Ok(vec![("ramp", ramp_table(&run.levels, &options.phase)?)])
    }

    fn figures(&self) -> &'static [Figure] {
        &[Figure {
            name: "area_vs_gamma",
            place: 20,
            left_out: |run, _| area_vs_gamma_reason(run),
            draw: |run, _, _, path| plot_levels(&run.levels, path),
        }]
    }

    fn record_keys(&self) -> &'static [&'static str] {
        &[
            "nucleation_gamma",
            "melting_gamma",
            "crystal_gone_gamma",
            "ramp_reading",
        ]
    }

    /// Nucleation and melting Γ are readings of a ramp; a step has its own (`frames`).
    fn record(
        &self,
        run: &RunAnalysis,
        _options: &AnalysisOptions,
        report: &ReportOptions,
    ) -> Vec<(&'static str, serde_json::Value)> {
        if run.geometry.protocol != ProtocolKind::Ramp {
            return Vec::new();
        }
        let threshold = report.transition_threshold;
        let (nucleation, melting) = transition_gammas(&run.levels, threshold);
        let steady = run
            .rows
            .iter()
            .filter(|r| r.measuring)
            .map(|r| r.level)
            .collect::<std::collections::BTreeSet<_>>()
            .len();
        let gone = disappearance(&run.levels, threshold);
        let reading = json!({
            "levels": run.levels.len(),
            "levels_reaching_steady_state": steady,
            "crystal_gone_note": format!(
                "crystal_gone_gamma: the Γ of the level after the last one whose mean A_c/A_p is above {GONE_AREA_FRACTION} (null if none is, or the last level is)"
            ),
            "disappearance": gone.map(|d| json!({
                "gamma_max": d.gamma_max,
                "max_area_fraction": d.max_area_fraction,
                "gamma_gone": d.gamma_gone,
                "width": d.width,
                "levels": d.levels,
            })),
            "disappearance_note": if gone.is_some() {
                "from the level of largest mean A_c/A_p to the first later level below the threshold".to_owned()
            } else {
                "the square phase did not fall below the threshold after its maximum".to_owned()
            },
        });
        vec![
            ("nucleation_gamma", json!(nucleation)),
            ("melting_gamma", json!(melting)),
            (
                "crystal_gone_gamma",
                json!(crystal_gone_gamma(&run.levels, GONE_AREA_FRACTION)),
            ),
            ("ramp_reading", reading),
        ]
    }
}

/// Why `area_vs_gamma` has nothing to show, if it has not: a run that is not a ramp
/// (a step would get a straight line between its two Γ), or fewer than two levels.
fn area_vs_gamma_reason(run: &RunAnalysis) -> Option<String> {
    let protocol = run.geometry.protocol;
    if protocol != ProtocolKind::Ramp {
        return Some(format!(
            "the run's protocol is {}, not a ramp: A_c/A_p against Γ is a ramp's reading",
            protocol.name()
        ));
    }
    let gammas = run
        .levels
        .iter()
        .map(|l| l.gamma.to_bits())
        .collect::<std::collections::BTreeSet<_>>();
    (gammas.len() < 2).then(|| format!("{} Γ value(s): a curve needs two", gammas.len()))
}
