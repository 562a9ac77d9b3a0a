#!/usr/bin/env python3
"""The peer of `analyze run` for BENCHMARKS.md: freud's ψ₄ and ψ₆ on the frames of a vlayer archive.

Usage: freud_order.py FILE [--threads N] [--repeats R] [--frames-csv FRAMES.csv [--rule voronoi|nearest]]

Reads FILE with the pure-Python `mcap` reader, decodes every /particles frame with numpy
from the schema's FIELDS layout (the recipe of tests/python/read_frame.py), builds a 2D
periodic freud.box.Box from the `run` metadata record (`scene_json` → boundary
Periodic {lx, ly}), and computes freud.order.Hexatic(k=4) and Hexatic(k=6) with two
neighbour rules:

  voronoi   freud.locality.Voronoi once per frame (its nlist weights are the facet
            lengths), then Hexatic(k, weighted=True) on that nlist: the same rule as
            analyze's default `voronoi-weighted` (Mickel et al. 2013, ψ'_k);
  nearest   Hexatic(k) with neighbors={"num_neighbors": k}: k = 4 for ψ₄, 6 for ψ₆
            (analyze's `nearest:4` / `nearest:6`).

All frames are decoded into memory first; only the order-parameter computations
(Voronoi + two Hexatic, or two k-NN Hexatic) are timed, per frame, with
time.perf_counter; the mean time of each part (Voronoi, each Hexatic) is reported too. Each repeat runs over all frames; the report gives, per rule, the
median over repeats of frames / (sum of per-frame compute times) and the median
per-frame time of the median repeat.

With --frames-csv (the `frames.csv` of `analyze run --format csv --all-frames`), the
per-frame mean |ψ₄| and |ψ₆| of the chosen rule are compared with analyze's
`mean_psi4` / `mean_psi6` columns, matched by frame time.

Positions are taken in units of σ (ψ_k and the facet-length weights are scale-free) and
shifted from the simulator's [0, L) into freud's [-L/2, L/2), z set to 0 (freud's
Hexatic is 2D only).

Prints one JSON object on stdout. Needs: pip install freud-analysis mcap numpy
"""

import argparse
import csv
import json
import statistics
import struct
import sys
import time

import freud
import numpy as np
from mcap.reader import make_reader


def decode_positions(data, real, s):
    """Time, step and (N, 3) positions of a particle frame (FIELDS offsets of the schema)."""
    t, step = struct.unpack_from("<dQ", data, 0)
    (n,) = struct.unpack_from("<Q", data, 40)
    (count,) = struct.unpack_from("<Q", data, 48 + 4 * n)
    if count != 3 * n:
        raise ValueError(f"position count {count} != 3N = {3 * n}")
    position = np.frombuffer(data, dtype=real, count=3 * n, offset=56 + 4 * n)
    return t, step, position.reshape(n, 3)


def read_archive(path):
    """Box sides, σ and the frames [(time, step, positions)] of an archive."""
    frames = []
    with open(path, "rb") as stream:
        reader = make_reader(stream, validate_crcs=True)
        metadata = {r.name: dict(r.metadata) for r in reader.iter_metadata()}
        scene = json.loads(metadata["run"]["scene_json"])
        boundary = scene["boundary"]
        if "Periodic" not in boundary:
            raise ValueError(f"only periodic boxes are supported, not {boundary}")
        lx, ly = boundary["Periodic"]["lx"], boundary["Periodic"]["ly"]
        sigma = scene["diameter"]
        for schema, _channel, message in reader.iter_messages(topics=["/particles"]):
            if schema.name == "vlayer.ParticleFrame32/v1":
                real, s = "<f4", 4
            elif schema.name == "vlayer.ParticleFrame64/v1":
                real, s = "<f8", 8
            else:
                raise ValueError(f"unknown particle schema {schema.name}")
            frames.append(decode_positions(bytes(message.data), real, s))
    return lx, ly, sigma, frames


def freud_points(positions, lx, ly, sigma, box):
    """Projected positions in σ, shifted to [-L/2, L/2), z = 0, float32 for freud."""
    p = np.zeros((len(positions), 3), dtype=np.float32)
    p[:, 0] = positions[:, 0] / sigma - 0.5 * lx / sigma
    p[:, 1] = positions[:, 1] / sigma - 0.5 * ly / sigma
    return box.wrap(p)


def order_voronoi(box, points, voro, hex4, hex6):
    t0 = time.perf_counter()
    voro.compute((box, points))
    t1 = time.perf_counter()
    hex4.compute((box, points), neighbors=voro.nlist)
    t2 = time.perf_counter()
    hex6.compute((box, points), neighbors=voro.nlist)
    t3 = time.perf_counter()
    parts = {"voronoi": t1 - t0, "hexatic4": t2 - t1, "hexatic6": t3 - t2}
    return hex4.particle_order, hex6.particle_order, parts


def order_nearest(box, points, _voro, hex4, hex6):
    t0 = time.perf_counter()
    hex4.compute((box, points), neighbors={"num_neighbors": 4})
    t1 = time.perf_counter()
    hex6.compute((box, points), neighbors={"num_neighbors": 6})
    t2 = time.perf_counter()
    parts = {"hexatic4_knn4": t1 - t0, "hexatic6_knn6": t2 - t1}
    return hex4.particle_order, hex6.particle_order, parts


RULES = {
    "voronoi": (order_voronoi, True),
    "nearest": (order_nearest, False),
}


def run_rule(rule, box, all_points, repeats):
    compute, weighted = RULES[rule]
    voro = freud.locality.Voronoi()
    hex4 = freud.order.Hexatic(k=4, weighted=weighted)
    hex6 = freud.order.Hexatic(k=6, weighted=weighted)
    compute(box, all_points[0], voro, hex4, hex6)  # warm-up, not timed
    per_repeat = []
    means = []
    part_totals = {}
    for r in range(repeats):
        times = []
        for points in all_points:
            t0 = time.perf_counter()
            psi4, psi6, parts = compute(box, points, voro, hex4, hex6)
            times.append(time.perf_counter() - t0)
            for name, seconds in parts.items():
                part_totals[name] = part_totals.get(name, 0.0) + seconds
            if r == 0:
                means.append((float(np.abs(psi4).mean()), float(np.abs(psi6).mean())))
        per_repeat.append(times)
    fps = [len(t) / sum(t) for t in per_repeat]
    order = sorted(range(repeats), key=lambda i: fps[i])
    median_repeat = per_repeat[order[repeats // 2]]
    return {
        "frames": len(all_points),
        "repeats": repeats,
        "frames_per_s_each_repeat": fps,
        "frames_per_s_median": statistics.median(fps),
        "ms_per_frame_median": 1e3 * statistics.median(median_repeat),
        "ms_per_frame_mean_by_part": {
            name: 1e3 * total / (repeats * len(all_points)) for name, total in part_totals.items()
        },
    }, means


def compare(frames, means, csv_path):
    """Per-frame |ψ| differences against analyze's frames table, matched by time."""
    with open(csv_path, newline="") as f:
        rows = list(csv.DictReader(f))
    ours = {round(float(r["time"]), 9): (float(r["mean_psi4"]), float(r["mean_psi6"])) for r in rows}
    d4, d6, matched = [], [], 0
    for (t, _step, _p), (m4, m6) in zip(frames, means):
        key = round(t, 9)
        if key in ours:
            matched += 1
            d4.append(m4 - ours[key][0])
            d6.append(m6 - ours[key][1])
    if not matched:
        raise ValueError(f"no frame time of the archive is in {csv_path}")
    return {
        "frames_matched": matched,
        "analyze_rows": len(rows),
        "max_abs_diff_mean_psi4": max(abs(x) for x in d4),
        "max_abs_diff_mean_psi6": max(abs(x) for x in d6),
        "mean_diff_mean_psi4": statistics.fmean(d4),
        "mean_diff_mean_psi6": statistics.fmean(d6),
        "freud_mean_psi4_over_frames": statistics.fmean(m for m, _ in means),
        "freud_mean_psi6_over_frames": statistics.fmean(m for _, m in means),
        "analyze_mean_psi4_over_frames": statistics.fmean(v[0] for v in ours.values()),
        "analyze_mean_psi6_over_frames": statistics.fmean(v[1] for v in ours.values()),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file")
    parser.add_argument("--threads", type=int, default=0, help="freud threads (0: freud's default, all cores)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--rules", default="voronoi,nearest")
    parser.add_argument("--frames-csv", help="analyze's frames.csv to compare mean |ψ₄|, |ψ₆| with")
    parser.add_argument("--rule", default="voronoi", choices=sorted(RULES), help="rule compared with --frames-csv")
    args = parser.parse_args()
    if args.threads > 0:
        freud.parallel.set_num_threads(args.threads)

    t0 = time.perf_counter()
    lx, ly, sigma, frames = read_archive(args.file)
    box = freud.box.Box(Lx=lx / sigma, Ly=ly / sigma, is2D=True)
    all_points = [freud_points(p, lx, ly, sigma, box) for _t, _s, p in frames]
    decode_s = time.perf_counter() - t0

    out = {
        "file": args.file,
        "freud_version": freud.__version__,
        "threads": args.threads or "default",
        "particles": int(len(all_points[0])),
        "frames": len(frames),
        "read_and_decode_s": decode_s,
        "box_sigma": [lx / sigma, ly / sigma],
        "rules": {},
    }
    for rule in args.rules.split(","):
        result, means = run_rule(rule, box, all_points, args.repeats)
        if args.frames_csv and rule == args.rule:
            result["agreement_with_analyze"] = compare(frames, means, args.frames_csv)
        out["rules"][rule] = result
    json.dump(out, sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()
