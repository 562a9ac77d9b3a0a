"""What can go wrong reading vlayer archives: the errors and the warning category.

Every message names the file, and where it applies the channel, the field, the value
found and what is allowed.
"""


class ArchiveError(Exception):
    """A file that cannot be read as a vlayer archive (not MCAP, another profile, a
    damaged chunk, a message that does not fit its layout, a foreign encoding)."""


class UnsupportedSchemaVersion(ArchiveError):
    """A known message type in a version this package does not read."""

    def __init__(self, message: str, schema: str):
        super().__init__(message)
        self.schema = schema


class NotOneRun(ArchiveError):
    """Files given as one run that are not one run's chain: another run, another
    geometry, or a file that does not continue the file before it."""


class PhaseJoinError(ValueError):
    """An `analyze export` table that cannot be joined to the frames."""


class UnknownChannelWarning(UserWarning):
    """A channel whose message type this package does not know (written by a newer
    vlayer) was skipped."""


class ArchiveWarning(UserWarning):
    """A file read only in part: truncated (its writer was killed), or with a damaged
    summary section after its messages; or a run that did not finish."""
