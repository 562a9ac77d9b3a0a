//! Progress of a long run: a live bar on a terminal, occasional plain lines otherwise,
//! nothing with `--quiet`.

use crate::protocol::{Phase, ProtocolState};
use crate::scene::Scene;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Wall time between plain progress lines when stderr is not a terminal.
const PLAIN_EVERY: Duration = Duration::from_secs(10);

pub struct Progress {
    bar: Option<ProgressBar>,
    plain: bool,
    last_line: Instant,
    started: Instant,
    total: f64,
}

fn stage(p: &ProtocolState) -> String {
    let what = match p.phase {
        Phase::Running => "running",
        Phase::After => "after step",
        Phase::Settling => "settling",
        Phase::Measuring => "measuring",
        Phase::Done => "done",
    };
    format!("level {} {what}", p.stage)
}

impl Progress {
    pub fn new(scene: &Scene, quiet: bool) -> Self {
        let total = scene.protocol.max_duration();
        let terminal = std::io::stderr().is_terminal();
        let bar = (!quiet && terminal).then(|| {
            let b = ProgressBar::new(1000);
            b.set_style(
                ProgressStyle::with_template("{bar:30} {percent:>3}% {msg} [ETA {eta}]")
                    .expect("template is valid"),
            );
            b
        });
        Progress {
            bar,
            plain: !quiet && !terminal,
            last_line: Instant::now(),
            started: Instant::now(),
            total,
        }
    }

    pub fn update(&mut self, time: f64, gamma: f64, protocol: &ProtocolState, speed: f64) {
        let msg = format!(
            "t = {time:.3} s of ≤ {:.3} s  Γ = {gamma:.4}  {}  {:.3e} particle-steps/s",
            self.total,
            stage(protocol),
            speed
        );
        if let Some(b) = &self.bar {
            b.set_position(((time / self.total).clamp(0.0, 1.0) * 1000.0) as u64);
            b.set_message(msg);
        } else if self.plain && self.last_line.elapsed() >= PLAIN_EVERY {
            self.last_line = Instant::now();
            let done = (time / self.total).clamp(1e-9, 1.0);
            let eta = self.started.elapsed().as_secs_f64() * (1.0 - done) / done;
            eprintln!("progress: {msg}  ETA ≤ {eta:.0} s");
        }
    }

    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
