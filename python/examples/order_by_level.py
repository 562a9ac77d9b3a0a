#!/usr/bin/env python3
"""A new order parameter with freud, per Gamma level over the measurement windows,
joined to the ramp table of `analyze run` (docs/python.md walks through it).

    python3 python/examples/order_by_level.py RUN.mcap [CONTINUATION.mcap ...] \
        --ramp ANALYSIS/ramp.parquet [-o OUT.csv]

Prints one row per Gamma level: analyze's own columns (level, stage, gamma, frames,
square_fraction, square_area_fraction) and the two measures computed here, with their
standard errors over the window's frames.

Needs: pip install ./python freud-analysis pyarrow
"""

import argparse

import freud
import numpy as np
import pandas as pd

import vlayer


def square_order(frame):
    """Two measures of square bilayer order in one frame, over the bonds to each
    sphere's 4 nearest neighbours in the plane: the global bond order |<psi_4>| (1 for
    one square lattice, ~0 for a liquid or randomly oriented grains), and the layer
    alternation <-s_i s_j> with s = +1 above mid-gap and -1 below (1 when every
    neighbour sits in the other layer, as in the square bilayer; ~0 when layers mix)."""
    box, points = frame.freud()
    bonds = freud.locality.AABBQuery(box, points).query(
        points, {"num_neighbors": 4, "exclude_ii": True}).toNeighborList()
    psi4 = freud.order.Hexatic(k=4)
    psi4.compute((box, points), neighbors=bonds)
    side = np.where(frame.heights > frame.geometry.gap / 2, 1.0, -1.0)
    alternation = np.mean(-side[bonds.query_point_indices] * side[bonds.point_indices])
    return abs(np.mean(psi4.particle_order)), alternation


def order_by_level(archives, ramp_table):
    """The ramp table of `analyze run` with the measures of `square_order` averaged
    over each level's measurement window (frames_measured frames)."""
    run = vlayer.open_run(archives)
    rows = []
    for frame in run.frames(measuring=True):
        psi4, alternation = square_order(frame)
        rows.append(dict(stage=frame.stage, psi4_global=psi4, layer_alternation=alternation))
    per_level = pd.DataFrame(rows).groupby("stage").agg(
        frames_measured=("psi4_global", "size"),
        psi4_global=("psi4_global", "mean"),
        psi4_global_se=("psi4_global", "sem"),
        layer_alternation=("layer_alternation", "mean"),
        layer_alternation_se=("layer_alternation", "sem"),
    ).reset_index()
    ramp = pd.read_parquet(ramp_table)
    columns = ["level", "stage", "gamma", "frames", "square_fraction", "square_area_fraction"]
    return ramp[columns].merge(per_level, on="stage", how="left")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("archives", nargs="+", help="the run's files, in the order written")
    parser.add_argument("--ramp", required=True, help="ramp.parquet of `analyze run`")
    parser.add_argument("-o", "--out", help="also write the table as CSV here")
    args = parser.parse_args()
    table = order_by_level(args.archives, args.ramp)
    with pd.option_context("display.width", 200, "display.max_columns", None):
        print(table.to_string(index=False))
    if args.out:
        table.to_csv(args.out, index=False)


if __name__ == "__main__":
    main()
