//! Command line of `simulate`: parses arguments and calls the library.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "simulate", version, about = "Soft-sphere MD of a vibrated, confined layer of spheres")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a scene and print its resolved constants and the run's cost.
    Check { scene: PathBuf },
    /// Print the scene-file reference (docs/scene.md).
    SceneDoc,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Check { scene } => simulate::scene::Scene::from_file(&scene).map(|(s, _)| {
            print!("{}", simulate::check::report(&s, &scene.display().to_string()));
        }),
        Command::SceneDoc => {
            print!("{}", simulate::scene::reference_markdown());
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
