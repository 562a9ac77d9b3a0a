"""Forward compatibility, as the Rust reader does it: a known message type in an unknown
version is refused with a clear message; a channel of an unknown type (a newer writer's)
is skipped with a warning, and everything else reads as before. The files are copies of
a ramp written by `simulate`, rewritten record by record with the `mcap` writer."""

import struct
import warnings

import numpy as np
import pytest
from mcap.records import Attachment, Channel, DataEnd, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import Writer

import vlayer


def rewrite(source, target, rename=None, extra_channel=None):
    """Copies archive `source` to `target`, renaming schemas by `rename` {old: new} and
    adding `extra_channel` = (topic, schema name, [message data]) after the first channel,
    its messages at the times of the first messages."""
    rename = rename or {}
    with open(source, "rb") as stream, open(target, "wb") as out:
        writer = Writer(out)
        schemas, channels, extra = {}, {}, None
        for record in StreamReader(stream, validate_crcs=True).records:
            if isinstance(record, DataEnd):
                break
            if isinstance(record, Header):
                writer.start(profile=record.profile, library="vlayer python tests")
            elif isinstance(record, Metadata):
                writer.add_metadata(record.name, dict(record.metadata))
            elif isinstance(record, Attachment):
                writer.add_attachment(record.log_time, record.create_time, record.name,
                                      record.media_type, record.data)
            elif isinstance(record, Schema):
                schemas[record.id] = writer.register_schema(
                    rename.get(record.name, record.name), record.encoding, record.data)
            elif isinstance(record, Channel):
                channels[record.id] = writer.register_channel(
                    record.topic, record.message_encoding, schemas[record.schema_id],
                    dict(record.metadata))
                if extra_channel and extra is None:
                    topic, name, datas = extra_channel
                    schema = writer.register_schema(name, "text/vlayer-layout",
                                                    f"{name} -- from a newer vlayer".encode())
                    extra = (writer.register_channel(topic, "bincode2-fixint-le", schema), list(datas))
            elif isinstance(record, Message):
                writer.add_message(channels[record.channel_id], record.log_time, record.data,
                                   record.publish_time, record.sequence)
                if extra and extra[1]:
                    writer.add_message(extra[0], record.log_time, extra[1].pop(0), record.log_time,
                                       len(extra_channel[2]) - len(extra[1]) - 1)
        writer.finish()


def test_the_copy_reads_as_the_original(written, tmp_path):
    copy = tmp_path / "copy.mcap"
    rewrite(written.ramp, copy)
    a = list(vlayer.open_run(written.ramp).frames())
    b = list(vlayer.open_run(copy).frames())
    assert len(a) == len(b) == 19
    assert all(np.array_equal(x.positions, y.positions) for x, y in zip(a, b))


@pytest.mark.parametrize("old, new", [("vlayer.PlateSample/v1", "vlayer.PlateSample/v2"),
                                      ("vlayer.ParticleFrame32/v1", "vlayer.ParticleFrame32/v7")])
def test_an_unknown_version_of_a_known_schema_is_refused(written, tmp_path, old, new):
    newer = tmp_path / "newer.mcap"
    rewrite(written.ramp, newer, rename={old: new})
    version = new.rsplit("/", 1)[1]
    message = (rf"newer.mcap: schema `{new}` is version {version} of {old.split('/')[0]}, but "
               r"this vlayer Python package reads only v1")
    with pytest.raises(vlayer.UnsupportedSchemaVersion, match=message) as refused:
        vlayer.open_run(newer)
    assert refused.value.schema == new
    # Whatever is read: the archive's own pass refuses it too.
    with pytest.raises(vlayer.UnsupportedSchemaVersion):
        list(vlayer.Archive(newer).messages(["/particles"]))


def test_an_unknown_channel_is_skipped_with_a_warning(written, tmp_path):
    newer = tmp_path / "newer.mcap"
    velocities = [struct.pack("<dQ", 0.01 * k, k) for k in range(5)]
    rewrite(written.ramp, newer, extra_channel=("/velocities", "vlayer.Velocities/v1", velocities))
    with open(newer, "rb") as stream:
        topics = [r.topic for r in StreamReader(stream).records if isinstance(r, Channel)]
    assert "/velocities" in topics
    with pytest.warns(vlayer.UnknownChannelWarning,
                      match=r"newer.mcap: channel /velocities \(schema `vlayer.Velocities/v1`\) is "
                            r"of a message type this package does not know, and was skipped"):
        run = vlayer.open_run(newer)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", vlayer.UnknownChannelWarning)
        frames = list(run.frames())
        original = vlayer.open_run(written.ramp)
        assert len(frames) == 19
        assert all(np.array_equal(x.positions, y.positions)
                   for x, y in zip(frames, original.frames()))
        assert run.events().equals(original.events())
        assert run.diagnostics().drop(columns="file").equals(original.diagnostics().drop(columns="file"))
        assert {m.topic for m in vlayer.Archive(newer).messages()} == \
            {"/geometry", "/particles", "/plate", "/events", "/diagnostics", "/checkpoint"}


def test_a_channel_on_the_wrong_topic_is_refused(written, tmp_path):
    odd = tmp_path / "odd.mcap"
    rewrite(written.ramp, odd, extra_channel=("/elsewhere", "vlayer.PlateSample/v1", [bytes(48)]))
    with pytest.raises(vlayer.ArchiveError, match="channel `/elsewhere` carries vlayer.PlateSample/v1 "
                                                  "messages, which belong on `/plate`"):
        vlayer.open_run(odd)
