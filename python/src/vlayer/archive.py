"""One archive file: its metadata, its scene, and its messages in file order.

Records are streamed through the `mcap` package's linear reader with chunk CRCs checked,
so memory is bounded by a chunk, not by the file. Each channel is dispatched on its
schema name and version (`layout.layout_of`): known layouts are decoded, a known type in
an unknown version is refused, and a channel of an unknown type is skipped with an
`UnknownChannelWarning`. A file that ends inside a record (its writer was killed) yields
the messages of its complete chunks and then an `ArchiveWarning`.
"""

import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Iterable, Iterator, Optional

from mcap.exceptions import EndOfFile
from mcap.records import (Attachment, Channel, DataEnd, Header, Message as McapMessage,
                          Metadata, Schema)
from mcap.stream_reader import StreamReader

from .errors import ArchiveError, ArchiveWarning, UnknownChannelWarning
from .frame import Geometry
from .layout import MESSAGE_ENCODING, PROFILE, SCHEMA_ENCODING, Layout, layout_of

#: The 8 bytes every MCAP file starts with.
MCAP_MAGIC = b"\x89MCAP0\r\n"
#: Name of the metadata record that describes the run.
METADATA_RUN = "run"
#: Name of the attachment holding the scene file as given.
ATTACHMENT_SCENE = "scene.toml"


@dataclass(frozen=True)
class Message:
    """One message of a known channel, not yet decoded."""

    topic: str
    schema: str
    layout: Layout
    #: Simulated time in integer nanoseconds (MCAP log time).
    log_time: int
    #: Index of the message within its channel, from 0.
    sequence: int
    data: bytes
    path: Path

    def decode(self) -> dict:
        """The message's fields by name (see `Layout.decode`)."""
        try:
            return self.layout.decode(self.data)
        except (ValueError, UnicodeDecodeError) as error:
            raise ArchiveError(
                f"{self.path}: cannot decode message {self.sequence} of channel `{self.topic}` "
                f"({self.schema}, log time {self.log_time} ns): {error}") from None


class Archive:
    """A vlayer archive on disk. Opening it reads its header, metadata and attachments
    (the start of the file); each call of `messages` makes its own pass."""

    def __init__(self, path):
        self.path = Path(path)
        #: Metadata records by name, each a dict of strings.
        self.metadata: Dict[str, Dict[str, str]] = {}
        #: The scene file as given to `simulate`, or None.
        self.scene_toml: Optional[str] = None
        #: Whether a pass found the file truncated (its writer was killed).
        self.truncated = False
        self._warned = set()
        try:
            with open(self.path, "rb") as stream:
                start = stream.read(len(MCAP_MAGIC))
        except OSError as error:
            raise ArchiveError(f"cannot open archive {self.path}: {error.strerror}") from None
        if not MCAP_MAGIC.startswith(start) or not start:
            raise ArchiveError(
                f"{self.path} is not a vlayer archive: it does not start with the MCAP magic "
                f"bytes 89 4D 43 41 50 30 0D 0A (it starts with {start.hex(' ').upper() or 'nothing'})")
        for record in self._records():
            if isinstance(record, Metadata):
                self.metadata[record.name] = dict(record.metadata)
            elif isinstance(record, Attachment) and record.name == ATTACHMENT_SCENE:
                try:
                    self.scene_toml = bytes(record.data).decode("utf-8")
                except UnicodeDecodeError:
                    raise ArchiveError(f"{self.path}: the `{ATTACHMENT_SCENE}` attachment is "
                                       "not UTF-8 text") from None
            elif isinstance(record, (Schema, Channel, McapMessage, DataEnd)):
                # The writer puts metadata and attachments before the first chunk.
                break
        if METADATA_RUN not in self.metadata:
            raise ArchiveError(f"{self.path} has no `{METADATA_RUN}` metadata record")
        self._geometry: Optional[Geometry] = None

    def __repr__(self) -> str:
        return f"Archive({str(self.path)!r})"

    @property
    def run(self) -> Dict[str, str]:
        """The `run` metadata record: format_version, tool, tool_version, seed,
        start_time, units, scene_json, frame_precision."""
        return self.metadata[METADATA_RUN]

    @property
    def geometry(self) -> Geometry:
        """The run's geometry: the file's `/geometry` record (its first message), or for
        a file without one the `run` metadata's `scene_json`."""
        if self._geometry is None:
            record = None
            for message in self.messages():
                if message.topic == "/geometry":
                    record = message.decode()
                break
            try:
                if record is not None:
                    self._geometry = Geometry.from_record(record, str(self.path))
                else:
                    self._geometry = Geometry.from_scene_json(
                        self.run.get("scene_json", ""), self.run.get("units"), str(self.path))
            except ValueError as error:
                raise ArchiveError(str(error)) from None
        return self._geometry

    def messages(self, topics: Optional[Iterable[str]] = None) -> Iterator[Message]:
        """Every message of a known channel (or of `topics` only), in file order."""
        wanted = None if topics is None else set(topics)
        schemas: Dict[int, Optional[Layout]] = {}
        names: Dict[int, str] = {}
        channels: Dict[int, Optional[Layout]] = {}
        topic_of: Dict[int, str] = {}
        past_data_end = False
        for record in self._records():
            if past_data_end:
                continue
            if isinstance(record, DataEnd):
                past_data_end = True
            elif isinstance(record, Schema):
                if record.id == 0:
                    raise ArchiveError(f"{self.path} is corrupt: a schema record has id 0")
                layout = layout_of(record.name, f"{self.path}: ")
                if layout is not None and record.encoding != SCHEMA_ENCODING:
                    raise ArchiveError(f"{self.path}: schema `{record.name}` has encoding "
                                       f"`{record.encoding}`, expected `{SCHEMA_ENCODING}`")
                schemas[record.id] = layout
                names[record.id] = record.name
            elif isinstance(record, Channel):
                self._channel(record, schemas, names, channels, topic_of)
            elif isinstance(record, McapMessage):
                if record.channel_id not in channels:
                    raise ArchiveError(f"{self.path} is corrupt: message {record.sequence} is on "
                                       f"channel id {record.channel_id}, which no channel record defines")
                layout = channels[record.channel_id]
                topic = topic_of[record.channel_id]
                if layout is None or (wanted is not None and topic not in wanted):
                    continue
                yield Message(topic, layout.name, layout, record.log_time, record.sequence,
                              record.data, self.path)

    def _channel(self, record, schemas, names, channels, topic_of) -> None:
        if record.schema_id == 0:
            raise ArchiveError(f"{self.path}: channel `{record.topic}` has no schema")
        if record.schema_id not in schemas:
            raise ArchiveError(f"{self.path} is corrupt: channel `{record.topic}` names schema "
                               f"id {record.schema_id}, which no schema record defines")
        layout = schemas[record.schema_id]
        topic_of[record.id] = record.topic
        channels[record.id] = layout
        if layout is None:
            self._warn(f"{self.path}: channel {record.topic} (schema `{names[record.schema_id]}`) "
                       "is of a message type this package does not know, and was skipped; a "
                       "newer vlayer wrote it", UnknownChannelWarning)
            return
        if record.message_encoding != MESSAGE_ENCODING:
            raise ArchiveError(f"{self.path}: channel `{record.topic}` has encoding "
                               f"`{record.message_encoding}`, expected `{MESSAGE_ENCODING}`")
        if record.topic != layout.channel:
            raise ArchiveError(f"{self.path}: channel `{record.topic}` carries {layout.name} "
                               f"messages, which belong on `{layout.channel}`")

    def _warn(self, message: str, category: type) -> None:
        """Warns once per archive, whichever pass meets it first."""
        if message not in self._warned:
            self._warned.add(message)
            warnings.warn(message, category, stacklevel=2)

    def _records(self) -> Iterator[object]:
        """The file's records in order, chunks opened and CRC-checked; ends with an
        ArchiveWarning at a truncation."""
        try:
            stream = open(self.path, "rb")
        except OSError as error:
            raise ArchiveError(f"cannot open archive {self.path}: {error.strerror}") from None
        past_data_end = False
        messages = 0
        with stream:
            reader = StreamReader(stream, validate_crcs=True)
            try:
                for record in reader.records:
                    if isinstance(record, Header) and record.profile != PROFILE:
                        raise ArchiveError(
                            f"{self.path} is an MCAP file but not a vlayer archive: its header "
                            f"profile is `{record.profile}`, not `{PROFILE}`")
                    past_data_end |= isinstance(record, DataEnd)
                    messages += isinstance(record, McapMessage)
                    yield record
            except EndOfFile:
                self.truncated = True
                self._warn(f"{self.path} is truncated: it ends in an unfinished record (was its "
                           f"writer killed?); the {messages} messages of its complete chunks were "
                           "read", ArchiveWarning)
            except ArchiveError:
                raise
            except Exception as error:  # anything the record parser meets is damage
                if past_data_end:
                    self._warn(f"{self.path}: its summary section is damaged ({error}); every "
                               "message before it was read intact", ArchiveWarning)
                else:
                    raise ArchiveError(f"{self.path} is corrupt: {error}") from None
