"""A run stored in one archive or in a resumed chain of them, read as `analyze` reads it.

Files are given in the order they were written (the original, then each continuation;
`chain_files` finds `run.mcap`, `run-1.mcap`, ... as a sweep names them). Opening checks
that they are one run, with the rules of `analyze` (analyze/src/read.rs):

- every file has the same geometry and the same seed;
- every file after the first begins with a `resumed` event at the step of one of the
  previous file's checkpoints (or at step 0: a run started again from its scene);
  one whose first event is `run_started`, or anything else, continues no file.

Frames are streamed in order. A frame whose time is not later than the last one yielded
is skipped and counted (`repeated_frames`): a continuation repeats, bit for bit, what a
killed predecessor wrote after its last checkpoint. Protocol events stamp the frames
that follow them: `run_started`, `gamma_changed` and `resumed` set the stage,
`measurement_started` and `measurement_ended` open and close a measurement window; the
window carries over from one file to the next.

The tables (events, levels, windows, plate, diagnostics, checkpoints) drop, from each
file that a later one continues, the messages after the step it was resumed from: the
continuation wrote them again.
"""

import math
import os
import warnings
from pathlib import Path
from typing import Iterator, List, Optional, Sequence, Union

import numpy as np
import pandas as pd

from .archive import Archive
from .errors import ArchiveWarning, NotOneRun
from .frame import Frame, Geometry
from .layout import EVENT_KINDS

PathLike = Union[str, "os.PathLike[str]"]

_STAGE_SETTING = {"run_started", "gamma_changed", "resumed"}
_ORDER = ("give a run's files in the order they were written: the original first, then "
          "each continuation")


def chain_files(first: PathLike) -> List[Path]:
    """`first` and the continuations named after it that exist, in order: for
    `out/run.mcap` the files `out/run.mcap`, `out/run-1.mcap`, `out/run-2.mcap`, ...
    up to the first missing one (how `simulate sweep` names a resumed run's files)."""
    first = Path(first)
    files = [first]
    k = 1
    while True:
        nxt = first.with_name(f"{first.stem}-{k}{first.suffix}")
        if not nxt.exists():
            return files
        files.append(nxt)
        k += 1


def open_run(paths: Union[PathLike, Sequence[PathLike]]) -> "Run":
    """The run stored in one archive, or in several given in the order they were
    written; raises NotOneRun when they are not one run's chain."""
    return Run(paths)


def event_name(code: int) -> str:
    return EVENT_KINDS.get(code, f"code {code}")


def run_state(last_event: Optional[str], truncated: bool) -> str:
    """How a file's run ended: finished, interrupted, failed or incomplete (no final
    event: the writer was killed, or the file is truncated)."""
    if truncated:
        return "incomplete"
    return {"run_finished": "finished", "run_interrupted": "interrupted",
            "run_failed": "failed"}.get(last_event, "incomplete")


class Run:
    """One run: its files, geometry, frames and tables. See `open_run`."""

    def __init__(self, paths: Union[PathLike, Sequence[PathLike]]):
        if isinstance(paths, (str, os.PathLike)):
            paths = [paths]
        self.paths: List[Path] = [Path(p) for p in paths]
        if not self.paths:
            raise ValueError("no archive was given")
        self.archives = [Archive(p) for p in self.paths]
        first = self.archives[0]
        #: The run's geometry (that of its first file; every file must agree).
        self.geometry: Geometry = first.geometry
        for archive in self.archives[1:]:
            if not archive.geometry.same_run(self.geometry):
                raise NotOneRun(f"{archive.path} is not a continuation of {first.path}: its "
                                f"geometry {archive.geometry} differs from {self.geometry}")
            seed, first_seed = archive.run.get("seed"), first.run.get("seed")
            if seed != first_seed:
                raise NotOneRun(f"{archive.path} is not a continuation of {first.path}: its seed "
                                f"{seed} differs from {first_seed}: it is another run")
        self._file_events: List[List[dict]] = []
        #: Per file, the step its continuation resumed from (None for the last file, or
        #: when the next file has no event).
        self._resumed_at: List[Optional[int]] = [None] * len(self.archives)
        previous_checkpoints: List[int] = []
        for k, archive in enumerate(self.archives):
            events, checkpoints = [], []
            for message in archive.messages(["/events", "/checkpoint"]):
                values = message.decode()
                if message.topic == "/checkpoint":
                    checkpoints.append(values["step"])
                else:
                    values["file"] = k
                    values["event"] = event_name(values["kind"])
                    events.append(values)
            if k > 0 and events:
                self._continues(k, events[0], previous_checkpoints)
                self._resumed_at[k - 1] = events[0]["step"]
            self._file_events.append(events)
            previous_checkpoints = checkpoints
        #: Frames skipped by the last complete pass of `frames` as repeats.
        self.repeated_frames = 0
        if self.state != "finished":
            warnings.warn(f"the run in {self.paths[-1]} is {self.state}: its last level is "
                          "incomplete; resume it to complete it", ArchiveWarning, stacklevel=3)

    def __repr__(self) -> str:
        return f"Run({[str(p) for p in self.paths]!r})"

    def _continues(self, k: int, event: dict, checkpoints: List[int]) -> None:
        before, this = self.paths[k - 1], self.paths[k]
        name, step = event["event"], event["step"]
        if name == "resumed" and (step == 0 or step in checkpoints):
            return
        if name == "resumed":
            have = (f"steps {checkpoints[0]} ... {checkpoints[-1]}" if checkpoints else "none")
            reason = (f"it resumes from a checkpoint at step {step}, and the file before it has "
                      f"none there (its checkpoints: {have}): it continues another file")
        elif name == "run_started":
            reason = ("it starts a run of its own (its first event is run_started), so it "
                      "continues no file")
        else:
            reason = f"its first event is {name}, not resumed: it is not a continuation"
        raise NotOneRun(f"{this} does not continue {before}: {reason}; {_ORDER}")

    @property
    def seed(self) -> int:
        return int(self.archives[0].run["seed"])

    @property
    def state(self) -> str:
        """How the run ended, from its last file: finished, interrupted, failed or
        incomplete."""
        events = self._file_events[-1]
        return run_state(events[-1]["event"] if events else None, self.archives[-1].truncated)

    def _kept(self, k: int, steps: np.ndarray) -> np.ndarray:
        """Which messages of file k, by step, the chain keeps (see the module doc)."""
        limit = self._resumed_at[k]
        return np.ones(len(steps), dtype=bool) if limit is None else steps <= limit

    # Frames.

    def frames(self, measuring: bool = False, start: float = -math.inf,
               end: float = math.inf) -> Iterator[Frame]:
        """The particle frames in time order, each stamped with its stage and whether it
        lies in a measurement window; only those in windows when `measuring`, only those
        with start <= time <= end."""
        stage, in_window, last_time = None, False, None
        repeated = 0
        for k, archive in enumerate(self.archives):
            for message in archive.messages(["/events", "/particles"]):
                values = message.decode()
                if message.topic == "/events":
                    name = event_name(values["kind"])
                    if name in _STAGE_SETTING:
                        stage = values["stage"]
                    elif name == "measurement_started":
                        stage, in_window = values["stage"], True
                    elif name == "measurement_ended":
                        in_window = False
                    continue
                time = values["time"]
                if last_time is not None and time <= last_time:
                    repeated += 1
                    continue
                last_time = time
                if (measuring and not in_window) or not (start <= time <= end):
                    continue
                spin = values["spin"]
                yield Frame(
                    time=time, step=values["step"], drive_phase=values["drive_phase"],
                    gamma=values["gamma"], plate_z=values["plate_z"], ids=values["ids"],
                    positions=values["position"].reshape(-1, 3),
                    velocities=values["velocity"].reshape(-1, 3),
                    spins=spin.reshape(-1, 3) if len(spin) else None,
                    stage=stage, measuring=in_window, file=k, geometry=self.geometry)
        self.repeated_frames = repeated

    # Tables.

    def events(self) -> pd.DataFrame:
        """Protocol events: file, time (s), step, kind (code), event (its name), stage,
        gamma (commanded Gamma after the event), detail."""
        rows = []
        for k, events in enumerate(self._file_events):
            steps = np.array([e["step"] for e in events], dtype=np.uint64)
            rows += [e for e, keep in zip(events, self._kept(k, steps)) if keep]
        columns = ["file", "time", "step", "kind", "event", "stage", "gamma", "detail"]
        return pd.DataFrame([{c: e[c] for c in columns} for e in rows], columns=columns)

    def levels(self) -> pd.DataFrame:
        """One row per Gamma level (protocol stage), from the events: stage, gamma,
        time_start (when the level began), time_end (when the next began or the run
        ended; NaN while it runs), steady (whether a steady state was reached; None
        before the level says), measure_start and measure_end (its measurement window;
        NaN where there is none)."""
        levels, order, window = {}, [], None
        for e in self.events().to_dict("records"):
            name = e["event"]
            if name in ("run_started", "gamma_changed"):
                if order:
                    levels[order[-1]]["time_end"] = e["time"]
                levels[e["stage"]] = dict(stage=e["stage"], gamma=e["gamma"], time_start=e["time"],
                                          time_end=math.nan, steady=None,
                                          measure_start=math.nan, measure_end=math.nan)
                order.append(e["stage"])
            elif name == "measurement_started" and e["stage"] in levels:
                window = e["stage"]
                levels[window]["measure_start"] = e["time"]
            elif name == "measurement_ended" and window is not None:
                # The window's own level: the event may already carry the next stage.
                levels[window]["measure_end"] = e["time"]
                window = None
            elif name in ("steady_state_reached", "steady_state_not_reached") and e["stage"] in levels:
                levels[e["stage"]]["steady"] = name == "steady_state_reached"
            elif name == "run_finished" and order:
                levels[order[-1]]["time_end"] = e["time"]
        columns = ["stage", "gamma", "time_start", "time_end", "steady", "measure_start",
                   "measure_end"]
        return pd.DataFrame([levels[s] for s in order], columns=columns)

    def windows(self) -> pd.DataFrame:
        """Measurement windows: stage, gamma, time_start, time_end (NaN for a window still
        open when the run's files end)."""
        rows = []
        for e in self.events().to_dict("records"):
            if e["event"] == "measurement_started":
                rows.append(dict(stage=e["stage"], gamma=e["gamma"], time_start=e["time"],
                                 time_end=math.nan))
            elif e["event"] == "measurement_ended" and rows and math.isnan(rows[-1]["time_end"]):
                rows[-1]["time_end"] = e["time"]
        return pd.DataFrame(rows, columns=["stage", "gamma", "time_start", "time_end"])

    def _fixed_table(self, topic: str) -> pd.DataFrame:
        parts = []
        for k, archive in enumerate(self.archives):
            chunks, layout = [], None
            for message in archive.messages([topic]):
                layout = message.layout
                chunks.append(message.data)
            if layout is None:
                continue
            dtype = layout.fixed_dtype
            for i, data in enumerate(chunks):
                if len(data) != dtype.itemsize:
                    raise ValueError(f"{archive.path}: message {i} of `{topic}` holds {len(data)} "
                                     f"bytes; {layout.name} messages are {dtype.itemsize}")
            table = pd.DataFrame(np.frombuffer(b"".join(chunks), dtype=dtype))
            table = table[self._kept(k, table["step"].to_numpy())]
            table.insert(0, "file", k)
            parts.append(table)
        if not parts:
            return pd.DataFrame()
        return pd.concat(parts, ignore_index=True)

    def plate(self) -> pd.DataFrame:
        """Plate samples: file, time (s), step, position (bottom plate, m), velocity
        (m/s), acceleration (m/s^2), gamma."""
        return self._fixed_table("/plate")

    def diagnostics(self) -> pd.DataFrame:
        """Diagnostics, one row per drive period: file, time, step and the fields of
        vlayer.Diagnostics (energies and temperatures in J, max_overlap in sigma)."""
        return self._fixed_table("/diagnostics")

    def checkpoints(self) -> pd.DataFrame:
        """Checkpoints: file, time, step (where a run can be resumed from)."""
        rows = []
        for k, archive in enumerate(self.archives):
            for message in archive.messages(["/checkpoint"]):
                values = message.decode()
                if self._kept(k, np.array([values["step"]]))[0]:
                    rows.append(dict(file=k, time=values["time"], step=values["step"]))
        return pd.DataFrame(rows, columns=["file", "time", "step"])

    def geometry_table(self) -> pd.DataFrame:
        """The geometry of each file, one row per file: file, path, source (`/geometry`
        or `scene_json`), and the fields of `Geometry`."""
        rows = []
        for k, archive in enumerate(self.archives):
            g = archive.geometry
            row = dict(file=k, path=str(archive.path))
            row.update({name: getattr(g, name) for name in Geometry.__dataclass_fields__})
            rows.append(row)
        return pd.DataFrame(rows)
