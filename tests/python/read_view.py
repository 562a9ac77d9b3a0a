"""Decode an `analyze export --format foxglove` viewer file with the Foxglove protobuf
schemas and check it against a CSV particle export of the same frames.

Usage: read_view.py VIEW.mcap PARTICLES.csv SIGMA COLOURS_JSON [PERIOD [SIZES_JSON]]

COLOURS_JSON maps a phase name to its [r, g, b, a]. SIGMA is σ in the CSV's length
unit (1 for an export in reduced units). PERIOD, for exports in reduced units, is the
drive period in s: the CSV's and the readings' times are then in periods, the log
times still in s (pass 1 for an export in SI). SIZES_JSON, for a polydisperse run,
lists each particle's sphere diameter in sigma by particle id; without it every sphere
must be 1 sigma. Needs `pip install mcap foxglove-schemas-protobuf protobuf`. Prints a JSON summary; exits non-zero (with the
reason) on the first mismatch.
"""

import csv
import json
import sys
from collections import defaultdict

from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap.reader import make_reader

ENTITIES = ["square", "hexagonal", "liquid", "plates", "walls"]


def fail(message):
    print(message, file=sys.stderr)
    sys.exit(1)


def main():
    view, particles, sigma, colours = sys.argv[1:5]
    sigma = float(sigma)
    period = float(sys.argv[5]) if len(sys.argv) > 5 else 1.0
    sizes = json.loads(sys.argv[6]) if len(sys.argv) > 6 else None
    colours = json.loads(colours)

    # The CSV export: per frame time, the particles of each phase.
    expected = defaultdict(lambda: defaultdict(list))
    with open(particles, newline="") as f:
        for row in csv.DictReader(f):
            point = tuple(float(row[c]) / sigma for c in ("x", "y", "z"))
            size = 1.0 if sizes is None else sizes[int(row["id"])]
            expected[float(row["time"])][row["phase"]].append(point + (size,))

    scenes, readings = [], []
    with open(view, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        for schema, channel, message in reader.iter_messages():
            if channel.topic == "/scene":
                if schema.name != "foxglove.SceneUpdate" or channel.message_encoding != "protobuf":
                    fail(f"/scene has schema {schema.name} in {channel.message_encoding}")
                update = SceneUpdate()
                update.ParseFromString(message.data)
                scenes.append((message.log_time, update))
            elif channel.topic == "/readings":
                if channel.message_encoding != "json":
                    fail(f"/readings is {channel.message_encoding}")
                readings.append((message.log_time, json.loads(message.data)))
            else:
                fail(f"unexpected topic {channel.topic}")

    times = sorted(expected)
    if len(scenes) != len(times) or len(readings) != len(times):
        fail(f"{len(scenes)} scenes and {len(readings)} readings for {len(times)} exported frames")
    counts = defaultdict(int)
    sizes_seen = defaultdict(set)
    for (log_time, update), (reading_time, reading), time in zip(scenes, readings, times):
        # Exact in s; within a nanosecond of rounding when the times are in periods.
        slack = 0 if period == 1.0 else 1
        if abs(log_time - round(time * period * 1e9)) > slack or reading_time != log_time:
            fail(f"log times {log_time}, {reading_time} for a frame at {time} s")
        if abs(reading["time"] - time) > 1e-12:
            fail(f"readings time {reading['time']} for {time}")
        ids = [e.id for e in update.entities]
        if ids != ENTITIES:
            fail(f"entities {ids}, expected {ENTITIES}")
        total = sum(len(v) for v in expected[time].values())
        for entity in update.entities[:3]:
            phase = entity.id
            want = sorted(expected[time].get(phase, []))
            got = sorted(
                (s.pose.position.x, s.pose.position.y, s.pose.position.z, s.size.x)
                for s in entity.spheres
            )
            if len(got) != len(want):
                fail(f"t = {time}: {len(got)} {phase} spheres, the export has {len(want)}")
            for g, w in zip(got, want):
                if max(abs(a - b) for a, b in zip(g[:3], w[:3])) > 1e-9 * max(1.0, max(map(abs, w[:3]))):
                    fail(f"t = {time}: {phase} sphere at {g[:3]}, the export has {w[:3]}")
                if abs(g[3] - w[3]) > 1e-12 * w[3]:
                    fail(f"t = {time}: {phase} sphere at {g[:3]} of size {g[3]} σ, the particle's is {w[3]} σ")
                sizes_seen[phase].add(round(g[3], 9))
            for s in entity.spheres:
                rgba = [s.color.r, s.color.g, s.color.b, s.color.a]
                if max(abs(a - b) for a, b in zip(rgba, colours[phase])) > 1e-12:
                    fail(f"t = {time}: {phase} sphere coloured {rgba}, expected {colours[phase]}")
                if s.size.x != s.size.y or s.size.x != s.size.z:
                    fail(f"t = {time}: sphere of size {s.size}, not round")
            fraction = reading[f"{phase}_fraction"]
            if abs(fraction * total - len(got)) > 1e-9:
                fail(f"t = {time}: {phase}_fraction {fraction} for {len(got)} of {total}")
            counts[phase] += len(got)
        plates = update.entities[3]
        if len(plates.cubes) + len(plates.cylinders) != 2:
            fail(f"t = {time}: {len(plates.cubes)} cubes and {len(plates.cylinders)} cylinders as plates")
        if len(update.entities[4].lines) != 3:
            fail(f"t = {time}: the walls have {len(update.entities[4].lines)} lines")
    print(json.dumps({"frames": len(scenes), "spheres": counts,
                      "sizes": {p: sorted(v) for p, v in sizes_seen.items()}}))


if __name__ == "__main__":
    main()
