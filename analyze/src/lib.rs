//! Analysis of vibrated-layer runs: per-frame structure (neighbours, bond order,
//! phases, square-phase area) and accumulators over frames (edge profiles, Lindemann
//! ratios). The physics is specified in `docs/physics.md` §5.
//!
//! Data flow: a [`Frame`] (plain in-memory snapshot) → [`analyze_frame`] →
//! [`AnalyzedFrame`] (frame + [`FrameStructure`]) → accumulators
//! ([`EdgeProfile`], [`Lindemann`]) → `finish()` → owned results. The analyses of a run,
//! and how to add one, are [`analyses`].
//!
//! Every per-particle computation runs in parallel with rayon, each value computed by
//! one thread; sums across particles are taken afterwards in index order, so results do
//! not depend on the number of threads.

pub mod analyses;
pub mod box2d;
mod cells;
pub mod columns;
pub mod crystallite;
pub mod error;
pub mod extxyz;
pub mod frame;
pub mod neighbors;
pub mod order;
mod partial;
pub mod phase;
pub mod pipeline;
pub mod plot;
pub mod ramp;
pub mod read;
pub mod report;
pub mod sweep;
pub mod table;
pub mod temperature;
pub mod view;
pub mod voronoi;

pub use analyses::frames::step;
pub use analyses::frames::{TimePoint, gamma_changes};
pub use analyses::lindemann::compute as lindemann;
pub use analyses::profile::compute as profile;
pub use analyses::{Analyses, AnalysisOptions, RunAnalysis};
pub use box2d::PlaneBox;
pub use error::{Error, Result};
pub use frame::Frame;
pub use lindemann::{
    ConvergenceRow, CrystalLindemann, Lindemann, LindemannParams, LindemannResult,
    ParticleLindemann,
};
pub use neighbors::{Bond, NeighborList, NeighborQuery, NeighborRule};
pub use order::BondOrder;
pub use phase::{
    AnalyzedFrame, Cluster, FrameStructure, FrameSummary, Phase, PhaseParams, analyze_frame,
};
pub use pipeline::{FrameRow, FrameSelection, analyze_run};
pub use profile::{EdgeProfile, ProfileParams, ProfileTable};
pub use ramp::{LevelSummary, MeanSe};
pub use read::{ProtocolKind, RunFrames, RunGeometry, StampedFrame};
pub use temperature::GroupTemperature;
pub use voronoi::Voronoi;
