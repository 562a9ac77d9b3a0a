"""Read vlayer run archives: frames as numpy arrays and freud 2D systems, tables as pandas.

    import vlayer
    run = vlayer.open_run(vlayer.chain_files("out/run.mcap"))
    for frame in run.frames(measuring=True):
        box, points = frame.freud()          # 2D box, z = 0
        frame.heights                        # z above the bottom plate, m
    run.levels(); run.windows(); run.events(); run.diagnostics(); run.plate()

Phase labels come from `analyze export`'s Parquet: `vlayer.Phases(path).of(frame)`.
The guide is docs/python.md of the vlayer repository.
"""

from .archive import Archive, Message
from .errors import (ArchiveError, ArchiveWarning, NotOneRun, PhaseJoinError,
                     UnknownChannelWarning, UnsupportedSchemaVersion)
from .frame import Frame, Geometry
from .layout import EVENT_KINDS, LAYOUTS, Layout, layout_of
from .phases import Phases, join_phases
from .run import Run, chain_files, open_run

__version__ = "0.1.0"

__all__ = [
    "Archive", "ArchiveError", "ArchiveWarning", "EVENT_KINDS", "Frame", "Geometry",
    "LAYOUTS", "Layout", "Message", "NotOneRun", "PhaseJoinError", "Phases", "Run",
    "UnknownChannelWarning", "UnsupportedSchemaVersion", "chain_files", "join_phases",
    "layout_of", "open_run",
]
