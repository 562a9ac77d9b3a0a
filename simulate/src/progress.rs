//! Progress of a long run: a live bar on a terminal, a plain line about once a minute
//! otherwise (a Slurm log, a sweep's `log.txt`), nothing with `--quiet`.
//!
//! The plain line's interval is [`PLAIN_EVERY`] unless the environment variable
//! [`INTERVAL_VAR`] gives another number of seconds (for tests and impatient users).

use crate::protocol::{Phase, ProtocolState};
use crate::scene::Scene;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Wall time between plain progress lines when stderr is not a terminal.
pub const PLAIN_EVERY: Duration = Duration::from_secs(60);

/// Environment variable that sets the wall seconds between plain progress lines.
pub const INTERVAL_VAR: &str = "VLAYER_PROGRESS_SECONDS";

/// The interval between plain progress lines: [`INTERVAL_VAR`] if it is set (a finite
/// number of seconds, at least 0; 0 prints one at every drive-period end), else
/// [`PLAIN_EVERY`]. The error names the variable, its value and what is allowed.
pub fn plain_interval() -> Result<Duration, String> {
    match std::env::var_os(INTERVAL_VAR) {
        None => Ok(PLAIN_EVERY),
        Some(raw) => {
            let text = raw.to_string_lossy();
            match text.trim().parse::<f64>() {
                Ok(s) if s.is_finite() && (0.0..=1e9).contains(&s) => {
                    Ok(Duration::from_secs_f64(s))
                }
                _ => Err(format!(
                    "{INTERVAL_VAR}={text:?} is not an interval: a number of wall seconds between \
                     progress lines, from 0 to 1e9 (unset: {} s)",
                    PLAIN_EVERY.as_secs()
                )),
            }
        }
    }
}

pub struct Progress {
    bar: Option<ProgressBar>,
    /// The plain line's interval, when there is no bar and no `--quiet`.
    plain: Option<Duration>,
    last_line: Instant,
    started: Instant,
    /// Simulated time at the first update (a resumed run starts late).
    first_time: Option<f64>,
    total: f64,
    levels: u64,
}

fn stage(p: &ProtocolState, levels: u64) -> String {
    let what = match p.phase {
        Phase::Running => "running",
        Phase::After => "after step",
        Phase::Settling => "settling",
        Phase::Measuring => "measuring",
        Phase::Done => "done",
    };
    format!("level {} of {levels} {what}", u64::from(p.stage) + 1)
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
            // A bad value is refused by the command line before the run starts.
            plain: (!quiet && !terminal).then(|| plain_interval().unwrap_or(PLAIN_EVERY)),
            last_line: Instant::now(),
            started: Instant::now(),
            first_time: None,
            total,
            levels: scene.protocol.level_count(),
        }
    }

    pub fn update(&mut self, time: f64, gamma: f64, protocol: &ProtocolState, speed: f64) {
        let first = *self.first_time.get_or_insert(time);
        let msg = format!(
            "t = {time:.3} s of ≤ {:.3} s  Γ = {gamma:.4}  {}  {:.3e} particle-steps/s",
            self.total,
            stage(protocol, self.levels),
            speed
        );
        if let Some(b) = &self.bar {
            b.set_position(((time / self.total).clamp(0.0, 1.0) * 1000.0) as u64);
            b.set_message(msg);
        } else if let Some(every) = self.plain
            && self.last_line.elapsed() >= every
        {
            self.last_line = Instant::now();
            let eta = eta_seconds(
                self.started.elapsed().as_secs_f64(),
                time - first,
                self.total - time,
            );
            let eta = eta.map_or("unknown".into(), |s| format!("≤ {}", clock(s)));
            eprintln!("progress: {msg}  ETA {eta}");
        }
    }

    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// Wall seconds left at the pace of this process so far: `wall` seconds for `simulated`
/// seconds, `left` simulated seconds to go (at most; a ramp may end its levels early).
fn eta_seconds(wall: f64, simulated: f64, left: f64) -> Option<f64> {
    (simulated > 0.0 && wall > 0.0).then(|| wall / simulated * left.max(0.0))
}

/// A duration as `1h02m03s`, `2m03s` or `3s`.
fn clock(seconds: f64) -> String {
    let s = seconds.round() as u64;
    let (h, m, s) = (s / 3600, s / 60 % 60, s % 60);
    if h > 0 {
        format!("{h}h{m:02}m{s:02}s")
    } else if m > 0 {
        format!("{m}m{s:02}s")
    } else {
        format!("{s}s")
    }
}

#[cfg(test)]
mod tests {
    use super::{clock, eta_seconds};

    #[test]
    fn eta_is_the_pace_so_far_times_what_is_left() {
        assert_eq!(eta_seconds(10.0, 0.5, 2.0), Some(40.0));
        assert_eq!(eta_seconds(10.0, 0.0, 2.0), None);
        assert_eq!(eta_seconds(10.0, 0.5, -1.0), Some(0.0));
        assert_eq!(clock(3.4), "3s");
        assert_eq!(clock(123.0), "2m03s");
        assert_eq!(clock(3723.0), "1h02m03s");
    }
}
