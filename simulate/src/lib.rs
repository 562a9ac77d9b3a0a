//! `simulate`: soft-sphere molecular dynamics of a vibrated layer of spheres confined
//! between two plates (see `docs/physics.md`): scene → engine → protocol → archive.

pub mod boundary;
pub mod check;
/// The command-line pieces shared with the other binaries (crate `vlayer-cli`).
pub use vlayer_cli as cli;
pub mod collision;
pub mod contact;
pub mod defaults;
pub mod engine;
pub mod history;
pub mod init;
pub mod lock;
pub mod neighbors;
pub mod overrides;
pub mod problems;
pub mod progress;
pub mod protocol;
pub mod run;
pub mod scene;
pub mod sweep;
