//! The final state of a run's archive, derived from its protocol events: what batch
//! schedulers, `analyze info` and sweep status reports go by.

use crate::messages::{EventKind, ProtocolEvent};

/// How the run written to one archive ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RunState {
    /// The protocol completed: the last event is `run_finished`.
    Finished,
    /// Stopped before the protocol completed (a signal or `--stop-after`): the last
    /// event is `run_interrupted`. Resumable.
    Interrupted,
    /// Stopped on an error (unstable integration, a write or internal failure): the last
    /// event is `run_failed`.
    Failed,
    /// No final event: the writer was killed or crashed, or the file is truncated.
    /// Resumable from its last checkpoint (or from the start).
    Incomplete,
}

impl RunState {
    /// The state of an archive whose events, in file order, are `events`; `truncated`
    /// says the file ends in an unfinished record (then it is incomplete whatever its
    /// readable events say).
    pub fn from_events<'a>(
        events: impl IntoIterator<Item = &'a ProtocolEvent>,
        truncated: bool,
    ) -> Self {
        let last = events.into_iter().last().and_then(|e| e.event_kind());
        match last {
            _ if truncated => RunState::Incomplete,
            Some(EventKind::RunFinished) => RunState::Finished,
            Some(EventKind::RunInterrupted) => RunState::Interrupted,
            Some(EventKind::RunFailed) => RunState::Failed,
            _ => RunState::Incomplete,
        }
    }

    /// Its name, as `analyze info` prints it.
    pub fn name(self) -> &'static str {
        match self {
            RunState::Finished => "finished",
            RunState::Interrupted => "interrupted",
            RunState::Failed => "failed",
            RunState::Incomplete => "incomplete",
        }
    }

    /// What it means for the data, in a few words.
    pub fn meaning(self) -> &'static str {
        match self {
            RunState::Finished => "the protocol completed",
            RunState::Interrupted => {
                "stopped before the protocol completed (signal or --stop-after); resumable"
            }
            RunState::Failed => "stopped on an error; see its run_failed event",
            RunState::Incomplete => "no final event: its writer was killed or crashed; resumable",
        }
    }
}

impl std::fmt::Display for RunState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn event(kind: EventKind) -> ProtocolEvent {
        ProtocolEvent {
            time: 0.0,
            step: 0,
            kind: kind.code(),
            stage: 0,
            gamma: 1.0,
            detail: String::new(),
        }
    }

    #[test]
    fn the_last_event_decides_and_truncation_overrides() {
        let run = |kinds: &[EventKind], truncated| {
            let events: Vec<_> = kinds.iter().map(|&k| event(k)).collect();
            RunState::from_events(&events, truncated)
        };
        use EventKind::*;
        assert_eq!(run(&[RunStarted, RunFinished], false), RunState::Finished);
        assert_eq!(
            run(&[RunStarted, RunInterrupted], false),
            RunState::Interrupted
        );
        assert_eq!(
            run(&[Resumed, GammaChanged, RunFailed], false),
            RunState::Failed
        );
        assert_eq!(
            run(&[RunStarted, GammaChanged], false),
            RunState::Incomplete
        );
        assert_eq!(run(&[], false), RunState::Incomplete);
        assert_eq!(run(&[RunStarted, RunFinished], true), RunState::Incomplete);
        // A final event followed by more means the file went on: not final after all.
        assert_eq!(run(&[RunFinished, Resumed], false), RunState::Incomplete);
    }
}
