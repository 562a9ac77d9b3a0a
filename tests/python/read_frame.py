#!/usr/bin/env python3
"""Reads a vlayer archive with nothing but the `mcap` package, numpy and the file itself.

Usage: read_frame.py FILE

Opens FILE with the pure-Python `mcap` reader (CRCs checked), reads the `run` metadata
record and the scene attachment, and decodes the first message of /particles, /plate
and /diagnostics. The particle frame is decoded twice: once by hand from the offsets
in the FIELDS table of its schema text, and once by the numpy recipe stored in that
text; the two must agree. Prints one JSON object on stdout, with every decoded float
also as its IEEE 754 bit pattern (`*_bits`) for exact comparison; exits non-zero with a
message on stderr when anything does not match the documentation.

Needs: pip install mcap numpy
"""

import json
import struct
import sys

import numpy as np
from mcap.reader import make_reader


def recipe(schema_text, function_name):
    """Runs the Python code between BEGIN PYTHON / END PYTHON of a schema text."""
    start = schema_text.index("BEGIN PYTHON\n") + len("BEGIN PYTHON\n")
    end = schema_text.index("END PYTHON", start)
    namespace = {}
    exec(schema_text[start:end], namespace)
    return namespace[function_name]


def frame_by_offsets(data, real, s):
    """Decodes a particle frame from the FIELDS table: offsets 0..40, then N, ids, ..."""
    time, step, drive_phase, gamma, plate_z = struct.unpack_from("<dQddd", data, 0)
    (n,) = struct.unpack_from("<Q", data, 40)
    ids = np.frombuffer(data, dtype="<u4", count=n, offset=48)
    (count,) = struct.unpack_from("<Q", data, 48 + 4 * n)
    if count != 3 * n:
        raise ValueError(f"position count {count} != 3N = {3 * n}")
    position = np.frombuffer(data, dtype=real, count=3 * n, offset=56 + 4 * n)
    (count,) = struct.unpack_from("<Q", data, 56 + 4 * n + 3 * n * s)
    if count != 3 * n:
        raise ValueError(f"velocity count {count} != 3N = {3 * n}")
    velocity = np.frombuffer(data, dtype=real, count=3 * n, offset=64 + 4 * n + 3 * n * s)
    (m,) = struct.unpack_from("<Q", data, 64 + 4 * n + 6 * n * s)
    if m not in (0, 3 * n):
        raise ValueError(f"spin count {m} is neither 0 nor 3N = {3 * n}")
    spin = np.frombuffer(data, dtype=real, count=m, offset=72 + 4 * n + 6 * n * s)
    if len(data) != 72 + 4 * n + 6 * n * s + m * s:
        raise ValueError(f"message is {len(data)} bytes, the table says {72 + 4 * n + 6 * n * s + m * s}")
    return {
        "time": time, "step": step, "drive_phase": drive_phase, "gamma": gamma,
        "plate_z": plate_z, "ids": ids, "position": position.reshape(-1, 3),
        "velocity": velocity.reshape(-1, 3), "spin": spin.reshape(-1, 3),
    }


def same_frame(a, b):
    scalars = ("time", "step", "drive_phase", "gamma", "plate_z")
    arrays = ("ids", "position", "velocity", "spin")
    return all(a[k] == b[k] for k in scalars) and all(
        a[k].dtype == b[k].dtype and np.array_equal(a[k], b[k]) for k in arrays
    )


def to_json(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.void):
        return {name: value[name].item() for name in value.dtype.names}
    if isinstance(value, np.generic):
        return value.item()
    return value


def bits(value):
    """IEEE 754 bit patterns of floats (exact in JSON, unlike decimal text); other values as is."""
    if isinstance(value, np.ndarray) and value.dtype.kind == "f":
        return value.reshape(-1).view(f"<u{value.dtype.itemsize}").tolist()
    if isinstance(value, np.void):
        return {name: bits(value[name]) for name in value.dtype.names}
    if isinstance(value, (float, np.floating)):
        return struct.unpack("<Q", struct.pack("<d", float(value)))[0]
    return to_json(value)


def main(path):
    out = {}
    with open(path, "rb") as stream:
        reader = make_reader(stream, validate_crcs=True)
        out["profile"] = reader.get_header().profile
        metadata = {record.name: dict(record.metadata) for record in reader.iter_metadata()}
        out["run"] = metadata["run"]
        out["archive_format_version"] = metadata["archive"]["format_version"]
        out["scene"] = {a.name: a.data.decode("utf-8") for a in reader.iter_attachments()}["scene.toml"]

        firsts = {}
        for schema, channel, message in reader.iter_messages():
            if channel.topic not in firsts:
                firsts[channel.topic] = (schema, channel, message)

    schema, channel, message = firsts["/particles"]
    text = schema.data.decode("utf-8")
    if schema.name == "vlayer.ParticleFrame32/v1":
        real, s = "<f4", 4
    elif schema.name == "vlayer.ParticleFrame64/v1":
        real, s = "<f8", 8
    else:
        raise ValueError(f"unknown particle schema {schema.name}")
    data = bytes(message.data)
    by_table = frame_by_offsets(data, real, s)
    by_recipe = recipe(text, "decode_particle_frame")(data, real)
    if not same_frame(by_table, by_recipe):
        raise ValueError("the numpy recipe and the FIELDS table disagree")
    out["particles"] = {
        "schema": schema.name,
        "schema_encoding": schema.encoding,
        "message_encoding": channel.message_encoding,
        "log_time": message.log_time,
        "publish_time": message.publish_time,
        "sequence": message.sequence,
        "frame": {key: to_json(value) for key, value in by_table.items()},
        "frame_bits": {key: bits(value) for key, value in by_table.items()},
    }

    schema, _, message = firsts["/plate"]
    plate = recipe(schema.data.decode("utf-8"), "decode_plate_sample")(bytes(message.data))
    out["plate"] = to_json(plate)
    out["plate_bits"] = bits(plate)

    schema, _, message = firsts["/diagnostics"]
    diagnostics = recipe(schema.data.decode("utf-8"), "decode_diagnostics")(bytes(message.data))
    out["diagnostics"] = to_json(diagnostics)
    out["diagnostics_bits"] = bits(diagnostics)

    json.dump(out, sys.stdout)
    print()


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    try:
        main(sys.argv[1])
    except Exception as error:  # report any failure as one line, for the Rust test
        sys.exit(f"read_frame.py: {sys.argv[1]}: {type(error).__name__}: {error}")
