//! `profile`: the temperature profile across the crystal edge, per Γ level and pooled
//! over every analysed frame ([`crate::profile`]): the `profile` table and figure.

pub mod compute;
pub mod figure;
pub mod table;

use serde_json::json;

use super::{AnalysisOptions, Figure, Results, RunAnalysis, ran};
use crate::error::{Error, Result};
use crate::phase::AnalyzedFrame;
use crate::pipeline::{Analysis, FrameAccumulator, FramePlace, selection_note};
use crate::plot::drive_phase_note;
use crate::profile::{EdgeProfile, ProfileParams, ProfileTable};
use crate::ramp::LevelSummary;
use figure::plot_profiles;
use table::profile_table;

pub struct Profile;

impl Analysis<Results> for Profile {
    fn name(&self) -> &'static str {
        "profile"
    }

    fn about(&self) -> &'static str {
        "Temperature profile across the crystal edge"
    }

    fn validate(&self, options: &AnalysisOptions) -> Result<()> {
        EdgeProfile::new(options.profile).map(drop)
    }

    fn options_record(&self, options: &AnalysisOptions) -> Option<serde_json::Value> {
        let p = &options.profile;
        Some(json!({ "bin_width_sigma": p.bin_width, "min_sigma": p.min, "max_sigma": p.max }))
    }

    fn accumulator(
        &self,
        options: &AnalysisOptions,
    ) -> Result<Option<Box<dyn FrameAccumulator<Results>>>> {
        Ok(Some(Box::new(ProfilesAccumulator {
            params: options.profile,
            level: EdgeProfile::new(options.profile)?,
            pooled: EdgeProfile::new(options.profile)?,
            levels: Vec::new(),
        })))
    }

    fn table_docs(&self) -> Vec<crate::columns::TableDoc> {
        vec![table::PROFILE.doc()]
    }

    fn tables(
        &self,
        run: &RunAnalysis,
        _options: &AnalysisOptions,
    ) -> Result<Vec<(&'static str, polars::prelude::DataFrame)>> {
        let profiles = &ran(&run.results.profile, "profile")?.levels;
        Ok(vec![("profile", profile_table(profiles, &run.levels)?)])
    }

    fn figures(&self) -> &'static [Figure] {
        &[Figure {
            name: "profile",
            place: 30,
            left_out: |run, _| {
                let none = Vec::new();
                let profiles = run.results.profile.as_ref().map_or(&none, |p| &p.levels);
                figure::left_out(profiles)
            },
            draw: |run, options, units, path| {
                let profiles = &ran(&run.results.profile, "profile")?.levels;
                // The profile's frames are the tables' frames of the levels with an edge.
                let phases: Vec<f64> = run
                    .rows
                    .iter()
                    .filter(|r| profiles.iter().any(|p| p.0 == r.level))
                    .map(|r| r.drive_phase)
                    .collect();
                let note = format!(
                    "{} frames of the tables' selection ({}); {}",
                    phases.len(),
                    selection_note(options.selection),
                    drive_phase_note(&phases)
                );
                plot_profiles(profiles, &note, units, path)
            },
        }]
    }
}

/// The `profile` analysis's result ([`Results::profile`]).
#[derive(Debug, Clone, Default)]
pub struct Profiles {
    /// Edge profile per level that had a crystal edge: (level, Γ, profile).
    pub levels: Vec<(usize, f64, ProfileTable)>,
    /// Edge profile pooled over every analysed frame (`None` if none had an edge).
    pub pooled: Option<ProfileTable>,
}

/// The edge profile of the current level, the finished ones, and the pooled one.
struct ProfilesAccumulator {
    params: ProfileParams,
    level: EdgeProfile,
    pooled: EdgeProfile,
    /// (level, Γ, profile) of the levels that had a crystal edge.
    levels: Vec<(usize, f64, ProfileTable)>,
}

impl FrameAccumulator<Results> for ProfilesAccumulator {
    fn accumulate(&mut self, frame: &AnalyzedFrame, _place: &FramePlace) -> Result<()> {
        self.level.accumulate(frame);
        self.pooled.accumulate(frame);
        Ok(())
    }

    fn end_level(&mut self, level: &mut LevelSummary) -> Result<()> {
        let done = std::mem::replace(&mut self.level, EdgeProfile::new(self.params)?);
        match done.finish() {
            Ok(p) => self.levels.push((level.level, level.gamma, p)),
            // No frame of the level had a crystal edge.
            Err(Error::NoFrames { .. }) => {}
            Err(e) => return Err(e),
        }
        Ok(())
    }

    fn finish(self: Box<Self>, run: &mut RunAnalysis) -> Result<()> {
        run.results.profile = Some(Profiles {
            levels: self.levels,
            pooled: self.pooled.finish().ok(),
        });
        Ok(())
    }
}
