"""A run's geometry and one particle frame, with the frame's view as a freud 2D system.

The geometry comes from a file's `/geometry` record (its first message); a file written
before that channel existed (the format-v1 fixture) has it only in the resolved scene of
its `run` metadata (`scene_json`), which is read instead, as `analyze` does. All values
are SI: metres, seconds, kilograms, radians.
"""

import json
import math
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from .layout import AMPLITUDE_CONVENTIONS, BOUNDARY_CODES, PROTOCOL_CODES


@dataclass(frozen=True)
class Geometry:
    """The spheres, the gap, the side boundary, the drive and the protocol of a run.

    Fields that a file without a `/geometry` record does not say are None.
    """

    #: Sphere diameter sigma, m.
    diameter: float
    #: Sphere mass, kg.
    mass: float
    #: Plate-to-plate gap h, m.
    gap: float
    #: "periodic" (the box [0, lx) x [0, ly)) or "circular" (a cell centred on the origin).
    boundary: str
    #: (lx, ly) of a periodic box or (diameter,) of a circular cell, m.
    boundary_size: Tuple[float, ...]
    #: "fixed", "step" or "ramp"; None when the file does not say.
    protocol: Optional[str]
    #: Number of spheres N.
    count: Optional[int]
    #: rho = N / N_max.
    packing_fraction: Optional[float]
    #: Gravity g, m/s^2.
    gravity: Optional[float]
    #: Drive frequency nu, Hz.
    frequency: Optional[float]
    #: Drive phase phi at t = 0, rad.
    drive_phase: Optional[float]
    #: Drive phase at which frames are taken, rad.
    frame_phase: Optional[float]
    #: Drive periods between frames.
    frame_every_periods: Optional[int]
    #: The protocol's Gamma levels as the scene wrote them (a ramp's from the record only).
    levels: Optional[Tuple[float, ...]]
    #: Scheduled duration of each level, s (fixed and step protocols).
    stage_durations: Optional[Tuple[float, ...]]
    #: Unit system of the messages.
    units: Optional[str]
    #: Where the values come from: "/geometry" or "scene_json".
    source: str

    @classmethod
    def from_record(cls, values: dict, where: str) -> "Geometry":
        """The geometry of a decoded vlayer.Geometry/v1 message, checked as the Rust
        reader checks it; `where` names the file in errors."""
        def bad(field, value, allowed):
            raise ValueError(f"{where}/geometry: `{field}` = {value} is not allowed ({allowed})")

        code = values["boundary"]
        if code not in BOUNDARY_CODES:
            bad("boundary", code, ", ".join(f"{c} {n}" for c, (n, _) in BOUNDARY_CODES.items()))
        name, sizes = BOUNDARY_CODES[code]
        size = tuple(float(v) for v in values["boundary_size"])
        if len(size) != sizes:
            bad("boundary_size", list(size), f"{sizes} values for a {name} boundary")
        if values["protocol"] not in PROTOCOL_CODES:
            bad("protocol", values["protocol"], ", ".join(f"{c} {n}" for c, n in PROTOCOL_CODES.items()))
        if values["amplitude_convention"] not in AMPLITUDE_CONVENTIONS:
            bad("amplitude_convention", values["amplitude_convention"],
                ", ".join(str(c) for c in AMPLITUDE_CONVENTIONS))
        for key in ("diameter", "mass", "gap"):
            if not (math.isfinite(values[key]) and values[key] > 0):
                bad(key, values[key], "a positive finite number")
        for v in size:
            if not (math.isfinite(v) and v > 0):
                bad("boundary_size", list(size), "positive finite numbers")
        return cls(
            diameter=values["diameter"], mass=values["mass"], gap=values["gap"],
            boundary=name, boundary_size=size, protocol=PROTOCOL_CODES[values["protocol"]],
            count=values["count"], packing_fraction=values["packing_fraction"],
            gravity=values["gravity"], frequency=values["frequency"],
            drive_phase=values["drive_phase"], frame_phase=values["frame_phase"],
            frame_every_periods=values["frame_every_periods"],
            levels=tuple(float(v) for v in values["levels"]),
            stage_durations=tuple(float(v) for v in values["stage_durations"]),
            units=values["units"], source="/geometry",
        )

    @classmethod
    def from_scene_json(cls, text: str, units: Optional[str], where: str) -> "Geometry":
        """The geometry of a resolved scene (the `run` metadata's `scene_json`), for files
        without a `/geometry` record; the error names the missing or bad key."""
        try:
            scene = json.loads(text)
        except ValueError as error:
            raise ValueError(f"{where}: `scene_json` of the `run` metadata is not JSON ({error})")

        def number(table, key, name=None):
            value = table.get(key) if isinstance(table, dict) else None
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                raise ValueError(f"{where}: `scene_json` has no numeric `{name or key}`")
            return float(value)

        boundary = scene.get("boundary")
        if isinstance(boundary, dict) and "Periodic" in boundary:
            p = boundary["Periodic"]
            name, size = "periodic", (number(p, "lx", "boundary.Periodic.lx"),
                                      number(p, "ly", "boundary.Periodic.ly"))
        elif isinstance(boundary, dict) and "Circular" in boundary:
            name = "circular"
            size = (number(boundary["Circular"], "diameter", "boundary.Circular.diameter"),)
        else:
            raise ValueError(f"{where}: `scene_json` has a `boundary` that is neither "
                             f"`Periodic` nor `Circular`: {boundary!r}")
        values = {key: number(scene, key) for key in ("diameter", "mass", "gap")}
        for key, value in list(values.items()) + [("boundary", v) for v in size]:
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{where}: `scene_json` has `{key}` = {value}, not a positive number")
        protocol, levels, durations = None, None, None
        spec = scene.get("protocol")
        if isinstance(spec, dict) and isinstance(spec.get("Fixed"), dict):
            p = spec["Fixed"]
            protocol, levels, durations = "fixed", (p.get("gamma"),), (p.get("duration"),)
        elif isinstance(spec, dict) and isinstance(spec.get("Step"), dict):
            p = spec["Step"]
            protocol = "step"
            levels = (p.get("gamma"), p.get("gamma_after"))
            durations = (p.get("duration"), p.get("duration_after"))
        elif isinstance(spec, dict) and "Ramp" in spec:
            protocol, durations = "ramp", ()
        output = scene.get("output") if isinstance(scene.get("output"), dict) else {}

        def optional(table, key, kind=float):
            value = table.get(key)
            return kind(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else None

        return cls(
            boundary=name, boundary_size=size, protocol=protocol,
            count=optional(scene, "count", int),
            packing_fraction=optional(scene, "packing_fraction"),
            gravity=optional(scene, "gravity"), frequency=optional(scene, "frequency"),
            drive_phase=optional(scene, "phase"),
            frame_phase=optional(output, "frame_phase"),
            frame_every_periods=optional(output, "frame_every_periods", int),
            levels=levels, stage_durations=durations, units=units, source="scene_json",
            **values,
        )

    def same_run(self, other: "Geometry") -> bool:
        """Whether two files describe the same run's geometry (the values `analyze`
        compares: sigma, m, h, the boundary, the protocol, N, rho, nu, g)."""
        keys = ("diameter", "mass", "gap", "boundary", "boundary_size", "count",
                "packing_fraction", "frequency", "gravity")
        return (all(getattr(self, k) == getattr(other, k) for k in keys)
                and self._protocol_key() == other._protocol_key())

    def _protocol_key(self):
        # A step's Gamma levels and step time identify it; a fixed run or a ramp only by
        # its kind (an extended run continues at its last Gamma for longer).
        if self.protocol == "step":
            return ("step", self.levels, (self.stage_durations or (None,))[0])
        return (self.protocol,)

    @property
    def plate_area(self) -> float:
        """A_p, the plate area, m^2."""
        if self.boundary == "periodic":
            return self.boundary_size[0] * self.boundary_size[1]
        return math.pi * self.boundary_size[0] ** 2 / 4

    def length_unit(self, unit: str) -> float:
        """The length of `unit` in metres: "m" 1, "sigma" the sphere diameter."""
        if unit == "m":
            return 1.0
        if unit == "sigma":
            return self.diameter
        raise ValueError(f"length unit {unit!r} is not one of the allowed: 'm', 'sigma'")

    def freud_box(self, unit: str = "m"):
        """The side boundary as a freud 2D box (Lz = 0), lengths in `unit` ("m" or
        "sigma"). A periodic box [0, lx) x [0, ly) becomes freud's [-lx/2, lx/2) x
        [-ly/2, ly/2) (see `Frame.freud`). A circular cell of diameter D, centred on the
        origin, becomes a periodic square of side 2D: freud queries neighbours only in
        periodic boxes, and there every periodic image is at least D away from every
        sphere, so no query of a range below D meets one (quantities computed from the
        box area are not the cell's: use plate_area)."""
        import freud

        scale = self.length_unit(unit)
        if self.boundary == "periodic":
            return freud.box.Box(Lx=self.boundary_size[0] / scale,
                                 Ly=self.boundary_size[1] / scale, is2D=True)
        side = 2 * self.boundary_size[0] / scale
        return freud.box.Box(Lx=side, Ly=side, is2D=True)


@dataclass
class Frame:
    """One particle frame of a run, SI units, arrays in the order of `ids`.

    `positions`, `velocities` and `spins` are (N, 3) arrays in the archive's precision
    (float32 or float64; read-only views of the message). `spins` is None for a run
    without particle rotation. z is measured from the bottom plate's rest position.
    """

    #: Simulated time, s.
    time: float
    #: Integration step.
    step: int
    #: Drive phase omega t + phi in [0, 2 pi), rad: where the plates are in their stroke.
    drive_phase: float
    #: Commanded Gamma at the frame.
    gamma: float
    #: Bottom-plate position, m.
    plate_z: float
    #: Stable particle ids, 0..N (uint32).
    ids: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    spins: Optional[np.ndarray]
    #: Protocol stage (Gamma level index) of the last stage-setting event before the
    #: frame; None before any.
    stage: Optional[int]
    #: Whether the frame lies in a measurement window.
    measuring: bool
    #: Index of the file of the run the frame came from (0 for the first).
    file: int
    geometry: Geometry

    @property
    def heights(self) -> np.ndarray:
        """Height of each sphere's centre above the bottom plate at this instant,
        z - plate_z, m (sigma/2 for a sphere resting on it, h - sigma/2 under the top)."""
        return self.positions[:, 2].astype(np.float64) - self.plate_z

    def freud(self, unit: str = "m"):
        """(box, points): the frame as a freud 2D system, z = 0, lengths in `unit`: "m"
        (the archive's metres) or "sigma" (sphere diameters; see `Geometry.freud_box`).
        For a periodic box the points are shifted by (-lx/2, -ly/2) into freud's
        centred box and wrapped; a circular cell is centred on the origin already.
        `points` is float32 (freud's precision), (N, 3), in the order of `ids`; the
        heights are in `heights` (metres).

        Use "sigma" for freud's Voronoi: its tessellation (voro++) has tolerances in
        absolute lengths, and with the sub-millimetre lengths of metres it misses or
        invents tiny facets (docs/python.md gives the numbers).
        """
        scale = self.geometry.length_unit(unit)
        box = self.geometry.freud_box(unit)
        plane = self.positions[:, :2].astype(np.float64)
        if self.geometry.boundary == "periodic":
            plane = plane - np.array(self.geometry.boundary_size) / 2
        points = np.zeros((len(self.ids), 3), dtype=np.float32)
        points[:, :2] = plane / scale
        if self.geometry.boundary == "periodic":
            points = box.wrap(points)
        return box, points

    def table(self):
        """The frame as a pandas table, one row per particle: time, step, id, x, y, z
        (m), vx, vy, vz (m/s), wx, wy, wz (rad/s, when the run has spins), height (m,
        see `heights`), stage, measuring."""
        import pandas as pd

        columns = {"time": self.time, "step": self.step, "id": self.ids.astype(np.int64)}
        for name, values in (("", self.positions), ("v", self.velocities), ("w", self.spins)):
            if values is not None:
                for axis in range(3):
                    columns[name + "xyz"[axis]] = values[:, axis]
        columns.update(height=self.heights, stage=self.stage, measuring=self.measuring)
        return pd.DataFrame(columns)
