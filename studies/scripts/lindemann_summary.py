"""Lindemann ratios along the melting line (docs/paper.md, section (e)).

For each ramp analysis directory given (`analyze run` output with lindemann.csv and
analysis.json), prints the mean classic Lindemann ratio L and relative ratio γ_L over the
four measured levels just below the melting Γ (the first level after the last one where
A_c/A_p ≥ 0.05), and over the levels at our Γ = 3.0–5.0, the middle of the window. Each
for two populations (docs/physics.md §5): every particle of the crystal of the window's
mean positions (the `_all` columns) and the particles square in at least half the frames. Analyses made before the `_all` columns existed give
nan for them.

    python3 studies/scripts/lindemann_summary.py OUT/ramp-g100 OUT/ramp-g200 ...
"""
import csv
import json
import statistics
import sys


def mean(rows, key):
    values = [float(r[key]) for r in rows if r.get(key)]
    return statistics.mean(values) if values else float("nan")


def ratios(rows, suffix):
    return f"{mean(rows, 'lindemann_classic' + suffix):.3f}, {mean(rows, 'lindemann_relative' + suffix):.3f}"


print(
    "ramp, melting Γ, levels below melting, "
    "L_all, γ_L,all (4 levels below melting), L, γ_L (same), "
    "L_all, γ_L,all (Γ 3.0–5.0), L, γ_L (same)"
)
for d in sys.argv[1:]:
    melting = json.load(open(f"{d}/analysis.json"))["melting_gamma"]
    rows = [r for r in csv.DictReader(open(f"{d}/lindemann.csv")) if r["lindemann_classic"] or r.get("lindemann_classic_all")]
    top = melting if melting is not None else float("inf")
    below = [r for r in rows if float(r["gamma"]) < top - 1e-9][-4:]
    middle = [r for r in rows if 3.0 - 1e-9 <= float(r["gamma"]) <= 5.0 + 1e-9]
    print(
        f"{d}, {melting}, {'/'.join(r['gamma'] for r in below)}, "
        f"{ratios(below, '_all')}, {ratios(below, '')}, {ratios(middle, '_all')}, {ratios(middle, '')}"
    )
