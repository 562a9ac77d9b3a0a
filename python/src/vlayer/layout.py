"""The message layouts this package reads, by schema name and version, and their decoder.

Every message of a vlayer archive is bincode 2 with fixed-width little-endian integers:
its fields back to back in declaration order, no padding; every array and every text
is preceded by a u64 holding its element (or byte) count. Each layout below lists the
fields of one schema version in that order; the one decoder, `Layout.decode`, walks
that list. The archive stores the same layout as plain text in each schema record
(its FIELDS table); the package's tests check every layout here against the texts of
real archives, offsets included.

A schema name is `vlayer.<Type>/v<version>`. A type listed here in a version not listed
is refused (`UnsupportedSchemaVersion`): its bytes cannot be read as we know them. A
type not listed at all is a channel added by a newer writer: the readers skip it with
an `UnknownChannelWarning`. These are the Rust reader's rules (schemas/src/read.rs).
"""

import struct
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

from .errors import UnsupportedSchemaVersion

#: MCAP schema encoding of every vlayer schema record: its data is the layout text.
SCHEMA_ENCODING = "text/vlayer-layout"
#: MCAP message encoding of every vlayer channel.
MESSAGE_ENCODING = "bincode2-fixint-le"
#: MCAP header profile of a vlayer archive.
PROFILE = "vlayer"

#: Scalar types: struct format, size in bytes and numpy dtype.
SCALARS = {"f64": ("<d", 8, "<f8"), "u64": ("<Q", 8, "<u8"), "u32": ("<I", 4, "<u4"),
           "u8": ("<B", 1, "u1")}
#: Element types of arrays: numpy dtype.
ELEMENTS = {"f64": "<f8", "f32": "<f4", "u32": "<u4", "u8": "u1"}

#: Protocol event codes of vlayer.ProtocolEvent/v1 (field `kind`).
EVENT_KINDS = {
    0: "run_started",
    1: "gamma_changed",
    2: "steady_state_reached",
    3: "steady_state_not_reached",
    4: "measurement_started",
    5: "measurement_ended",
    6: "run_finished",
    7: "run_interrupted",
    8: "resumed",
    9: "run_failed",
}
#: Side boundary codes of vlayer.Geometry/v1: code -> (name, number of sizes).
BOUNDARY_CODES = {0: ("periodic", 2), 1: ("circular", 1)}
#: Protocol codes of vlayer.Geometry/v1.
PROTOCOL_CODES = {0: "fixed", 1: "step", 2: "ramp"}
#: Amplitude conventions of vlayer.Geometry/v1 that this package knows.
AMPLITUDE_CONVENTIONS = {0: "plate z = A sin(omega t + phi), Gamma = A omega^2 / g"}


@dataclass(frozen=True)
class Layout:
    """One schema version: its channel and its fields in order.

    A field type is a scalar (`f64`, `u64`, `u32`, `u8`), an array `T[]` (a u64 count,
    then that many T), or `text` (a u64 byte count, then UTF-8).
    """

    name: str
    channel: str
    fields: Tuple[Tuple[str, str], ...]
    #: Array-length rules: (field, reference field, factor, may be empty): the array
    #: holds factor x len(reference) values (or none, when it may be empty).
    shape: Tuple[Tuple[str, str, int, bool], ...] = field(default=())

    @property
    def fixed_dtype(self) -> Optional[np.dtype]:
        """The numpy dtype of a layout of scalars only (every message the same size)."""
        if any(kind not in SCALARS for _, kind in self.fields):
            return None
        return np.dtype([(name, SCALARS[kind][2]) for name, kind in self.fields])

    def decode(self, data, offsets: Optional[Dict[str, int]] = None) -> dict:
        """The fields of one message, by name: scalars as Python numbers, arrays as
        read-only numpy arrays over `data`, texts as str. When `offsets` is a dict, the
        byte offset of each field (and of each array's count, as `<field>.count`) is
        stored in it. Raises ValueError when the bytes do not fit the layout."""
        data = memoryview(data).cast("B")
        values = {}
        at = 0
        for name, kind in self.fields:
            if kind in SCALARS:
                fmt, size, _ = SCALARS[kind]
                need(data, at, size, self.name, name)
                if offsets is not None:
                    offsets[name] = at
                (values[name],) = struct.unpack_from(fmt, data, at)
                at += size
                continue
            need(data, at, 8, self.name, name + " count")
            if offsets is not None:
                offsets[name + ".count"] = at
            (count,) = struct.unpack_from("<Q", data, at)
            at += 8
            element = np.dtype("u1" if kind == "text" else ELEMENTS[kind[:-2]])
            need(data, at, count * element.itemsize, self.name, f"{name} ({count} values)")
            if offsets is not None:
                offsets[name] = at
            if kind == "text":
                values[name] = bytes(data[at:at + count]).decode("utf-8")
            else:
                values[name] = np.frombuffer(data, dtype=element, count=count, offset=at)
            at += count * element.itemsize
        if at != len(data):
            raise ValueError(f"{len(data) - at} bytes left over after a {at}-byte {self.name}")
        for array, reference, factor, optional in self.shape:
            found, n = len(values[array]), len(values[reference])
            if found != factor * n and not (optional and found == 0):
                allowed = f"0 or {factor * n}" if optional else str(factor * n)
                raise ValueError(f"`{array}` holds {found} values, but {n} particles need {allowed}")
        return values


def need(data, at: int, size: int, schema: str, what: str) -> None:
    if at + size > len(data):
        raise ValueError(f"{schema} message ends at byte {len(data)}, inside `{what}` "
                         f"(bytes {at}..{at + size})")


def _frame(real: str) -> Tuple[Tuple[str, str], ...]:
    return (("time", "f64"), ("step", "u64"), ("drive_phase", "f64"), ("gamma", "f64"),
            ("plate_z", "f64"), ("ids", "u32[]"), ("position", real + "[]"),
            ("velocity", real + "[]"), ("spin", real + "[]"))


_FRAME_SHAPE = (("position", "ids", 3, False), ("velocity", "ids", 3, False),
                ("spin", "ids", 3, True))

_DIAGNOSTICS = ("gamma", "kinetic_xy", "kinetic_z", "kinetic_rot", "potential_gravity",
                "potential_elastic", "temperature_xy", "temperature_z",
                "contacts_per_particle", "wall_contacts_per_particle", "max_overlap",
                "energy_injected", "energy_dissipated", "wall_seconds",
                "particle_steps_per_second")

#: Every layout this package reads, keyed by (type, version): the type is the schema
#: name before the slash (`vlayer.PlateSample`), the version the number after `/v`.
LAYOUTS: Dict[Tuple[str, int], Layout] = {
    (layout.name.rsplit("/", 1)[0], int(layout.name.rsplit("/v", 1)[1])): layout
    for layout in (
        Layout("vlayer.ParticleFrame32/v1", "/particles", _frame("f32"), _FRAME_SHAPE),
        Layout("vlayer.ParticleFrame64/v1", "/particles", _frame("f64"), _FRAME_SHAPE),
        Layout("vlayer.PlateSample/v1", "/plate",
               (("time", "f64"), ("step", "u64"), ("position", "f64"), ("velocity", "f64"),
                ("acceleration", "f64"), ("gamma", "f64"))),
        Layout("vlayer.ProtocolEvent/v1", "/events",
               (("time", "f64"), ("step", "u64"), ("kind", "u8"), ("stage", "u32"),
                ("gamma", "f64"), ("detail", "text"))),
        Layout("vlayer.Diagnostics/v1", "/diagnostics",
               (("time", "f64"), ("step", "u64")) + tuple((n, "f64") for n in _DIAGNOSTICS)),
        Layout("vlayer.Checkpoint/v1", "/checkpoint",
               (("time", "f64"), ("step", "u64"), ("ids", "u32[]"), ("position", "f64[]"),
                ("velocity", "f64[]"), ("spin", "f64[]"), ("force", "f64[]"),
                ("torque", "f64[]"), ("protocol_state", "text")),
               _FRAME_SHAPE[:2] + (("force", "ids", 3, False), ("spin", "ids", 3, True),
                                   ("torque", "spin", 1, False))),
        Layout("vlayer.Geometry/v1", "/geometry",
               (("time", "f64"), ("step", "u64"), ("count", "u64"), ("diameter", "f64"),
                ("mass", "f64"), ("gap", "f64"), ("boundary", "u8"),
                ("boundary_size", "f64[]"), ("packing_fraction", "f64"),
                ("gravity", "f64"), ("frequency", "f64"), ("drive_phase", "f64"),
                ("amplitude_convention", "u8"), ("frame_phase", "f64"),
                ("frame_every_periods", "u32"), ("protocol", "u8"), ("levels", "f64[]"),
                ("stage_durations", "f64[]"), ("units", "text"))),
        Layout("vlayer.ContactHistory/v1", "/contact_history",
               (("time", "f64"), ("step", "u64"), ("pair_ids", "u32[]"),
                ("pair_history", "f64[]"), ("wall_ids", "u32[]"), ("walls", "u8[]"),
                ("wall_history", "f64[]"))),
    )
}

#: The known types, with the versions this package reads.
KNOWN_VERSIONS: Dict[str, List[int]] = {}
for _type, _version in LAYOUTS:
    KNOWN_VERSIONS.setdefault(_type, []).append(_version)


def layout_of(schema_name: str, where: str = "") -> Optional[Layout]:
    """The layout of a schema name; `None` for a type this package does not know (a
    newer writer's channel, to be skipped). Raises UnsupportedSchemaVersion for a known
    type in a version it does not read. `where` names the file and channel in the
    message."""
    base, slash, version = schema_name.rpartition("/")
    if not slash or not version.startswith("v"):
        return None
    if base not in KNOWN_VERSIONS:
        return None
    try:
        number = int(version[1:])
    except ValueError:
        number = None
    layout = LAYOUTS.get((base, number))
    if layout is None:
        known = ", ".join(f"v{v}" for v in KNOWN_VERSIONS[base])
        raise UnsupportedSchemaVersion(
            f"{where}schema `{schema_name}` is version {version} of {base}, but this vlayer "
            f"Python package reads only {known}; install the package of the vlayer build that "
            f"wrote the file (pip install ./python from its checkout)",
            schema_name,
        )
    return layout
