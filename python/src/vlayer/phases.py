"""Phase labels from `analyze export`'s particle table, joined to frames by time and id.

The archive holds no phase: `analyze` labels each particle square, hexagonal or liquid
when it analyses a frame, and `analyze export RUN -o particles.parquet` writes one row
per (frame, particle) with the label and the order parameters behind it (columns in
docs/tables.md, table `particles`). Rows are matched to frames by the frame's time in
integer nanoseconds, round(time * 1e9) (the archive's own message times), and by
particle id. The export must be in SI units (the default): with `--units reduced` its
times are in drive periods and match no frame.
"""

from pathlib import Path
from typing import Sequence, Union

import numpy as np
import pandas as pd

from .errors import PhaseJoinError
from .frame import Frame


def _nanoseconds(seconds) -> np.ndarray:
    return np.rint(np.asarray(seconds, dtype=np.float64) * 1e9).astype(np.int64)


class Phases:
    """The per-particle columns (by default `phase`) of an `analyze export` table
    (.parquet, or .csv), indexed by frame time and particle id."""

    def __init__(self, path, columns: Sequence[str] = ("phase",)):
        self.path = Path(path)
        self.columns = list(columns)
        wanted = ["time", "id"] + [c for c in self.columns if c not in ("time", "id")]
        try:
            if self.path.suffix == ".parquet":
                import pyarrow.parquet as pq

                metadata = pq.read_metadata(self.path).metadata or {}
                system = metadata.get(b"unit_system", b"si").decode()
                if system != "si":
                    raise PhaseJoinError(
                        f"{self.path}: its unit_system is `{system}`: its times are not seconds "
                        "and match no frame; export with SI units (the default, no --units reduced)")
                available = pq.read_schema(self.path).names
                self._check(available, wanted)
                table = pd.read_parquet(self.path, columns=wanted)
            elif self.path.suffix == ".csv":
                table = pd.read_csv(self.path)
                self._check(list(table.columns), wanted)
                table = table[wanted]
            else:
                raise PhaseJoinError(f"{self.path}: not an `analyze export` table (allowed: a "
                                     ".parquet or .csv file)")
        except OSError as error:
            raise PhaseJoinError(f"cannot read {self.path}: {error}") from None
        table = table.assign(time_ns=_nanoseconds(table["time"]), id=table["id"].astype(np.int64))
        #: The table read: time, id, the columns asked for, and time_ns.
        self.table = table
        self._by_time = {t: rows.set_index("id") for t, rows in table.groupby("time_ns")}

    def _check(self, available, wanted) -> None:
        missing = [c for c in wanted if c not in available]
        if missing:
            raise PhaseJoinError(f"{self.path} has no column {', '.join(f'`{c}`' for c in missing)} "
                                 f"(it has {', '.join(available)}); is it an `analyze export` table?")

    @property
    def times(self) -> np.ndarray:
        """The frame times the table holds, s."""
        return np.unique(self.table["time"].to_numpy())

    def __contains__(self, frame: Frame) -> bool:
        return int(_nanoseconds(frame.time)) in self._by_time

    def of(self, frame: Frame, column: str = "phase") -> np.ndarray:
        """`column` of every particle of `frame`, in the order of `frame.ids`. Raises
        PhaseJoinError when the table lacks the frame (exports hold only the measurement
        windows' frames unless `analyze export --all-frames`) or one of its particles."""
        rows = self._by_time.get(int(_nanoseconds(frame.time)))
        if rows is None:
            times = self.times
            span = f"{times[0]} s ... {times[-1]} s" if len(times) else "none"
            raise PhaseJoinError(
                f"{self.path} holds no frame at t = {frame.time} s (its {len(times)} frames: "
                f"{span}); export the frames you read (analyze export --all-frames for all)")
        ids = frame.ids.astype(np.int64)
        missing = np.setdiff1d(ids, rows.index.to_numpy())
        if len(missing):
            raise PhaseJoinError(f"{self.path}: the frame at t = {frame.time} s lacks particle ids "
                                 f"{missing[:10].tolist()}")
        return rows[column].reindex(ids).to_numpy()


def join_phases(table: pd.DataFrame, phases: Union[Phases, str, Path],
                columns: Sequence[str] = ("phase",)) -> pd.DataFrame:
    """`table` (columns `time` in s and `id`, e.g. from `Frame.table()`) with the export's
    `columns` added, matched by frame time and id; rows the export lacks get NaN."""
    if not isinstance(phases, Phases):
        phases = Phases(phases, columns)
    for c in ("time", "id"):
        if c not in table.columns:
            raise PhaseJoinError(f"the table to join has no `{c}` column (it has "
                                 f"{', '.join(map(str, table.columns))})")
    right = phases.table.drop(columns=["time"])[["time_ns", "id"] + [c for c in columns if c not in ("time", "id")]]
    left = table.assign(time_ns=_nanoseconds(table["time"]), id=table["id"].astype(np.int64))
    return left.merge(right, on=["time_ns", "id"], how="left", validate="many_to_one").drop(columns=["time_ns"])
