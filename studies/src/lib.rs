//! Studies that drive the engine in memory and measure it with the analyzer, rather
//! than reading archives: `accuracy` (speed against error; docs/accuracy.md) and
//! `model` (the model-ingredient study; docs/model-study.md); and `lammps`, which hands
//! one of our runs to LAMMPS and brings its trajectory back as an archive. They need
//! both `simulate` and `analyze`, which is why they live in a crate of their own: the
//! analyzer then reads archives and depends on no engine.

pub mod accuracy;
pub mod lammps;
pub mod model;
