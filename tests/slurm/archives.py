#!/usr/bin/env python3
"""Archive checks for tests/slurm/run.sh, with the `mcap` package (pip install mcap).

  archives.py checkpoints FILE
      prints how many checkpoints the readable part of FILE holds (a file being
      written, or cut short, is read up to its last complete chunk).
  archives.py same REFERENCE -- CHAIN...
      exits 0 when the chain of archives (a run and its resumed continuations) carries
      the same particle, plate and diagnostics messages as REFERENCE, an uninterrupted
      run of the same scene. Messages a resumed run repeats (those its predecessor wrote
      after its last checkpoint) count once. Events, checkpoints and the wall-clock
      fields of diagnostics (its last two f64: wall_seconds, particle_steps_per_second)
      are left aside.
"""
import sys

from mcap.stream_reader import StreamReader
from mcap.records import Channel, Message

PHYSICS = ("/particles", "/plate", "/diagnostics")
WALL_CLOCK_BYTES = 16


def messages(path):
    """(channel, log_time, data) of every readable message of one file."""
    channels = {}
    out = []
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f, skip_magic=False).records:
                if isinstance(record, Channel):
                    channels[record.id] = record.topic
                elif isinstance(record, Message):
                    out.append((channels.get(record.channel_id), record.log_time, bytes(record.data)))
        except Exception as e:  # a truncated tail: keep what was complete
            print(f"note: {path}: read stopped: {e}", file=sys.stderr)
    return out


def physics(paths):
    seen = set()
    out = []
    for path in paths:
        for topic, t, data in messages(path):
            if topic not in PHYSICS:
                continue
            if topic == "/diagnostics":
                data = data[:-WALL_CLOCK_BYTES]
            key = (topic, t, data)
            if key not in seen:
                seen.add(key)
                out.append(key)
    return sorted(out)


def main(argv):
    if argv[:1] == ["checkpoints"] and len(argv) == 2:
        print(sum(1 for topic, _, _ in messages(argv[1]) if topic == "/checkpoint"))
        return 0
    if argv[:1] == ["same"] and "--" in argv:
        i = argv.index("--")
        reference, chain = argv[1:i], argv[i + 1 :]
        a, b = physics(reference), physics(chain)
        counts = {t: sum(1 for m in a if m[0] == t) for t in PHYSICS}
        if not all(counts.values()):
            print(f"the reference lacks a stream: {counts}", file=sys.stderr)
            return 1
        if a != b:
            only_a = len(set(a) - set(b))
            only_b = len(set(b) - set(a))
            print(
                f"the chain differs from the reference: {only_a} messages only in the reference, "
                f"{only_b} only in the chain ({len(a)} vs {len(b)})",
                file=sys.stderr,
            )
            return 1
        print(f"same messages: {counts}")
        return 0
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
