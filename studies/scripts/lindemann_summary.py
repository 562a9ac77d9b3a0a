"""Lindemann ratios along the melting line (docs/paper.md, section (e)).

For each ramp analysis directory given (`analyze run` output with lindemann.csv and
analysis.json), prints the mean classic Lindemann ratio L and relative ratio γ_L over the
four measured levels just below the melting Γ (the first level after the last one where
A_c/A_p ≥ 0.05), and over the levels at our Γ = 3.0–5.0, the middle of the window.

    python3 studies/scripts/lindemann_summary.py OUT/ramp-g100 OUT/ramp-g200 ...
"""
import csv
import json
import statistics
import sys


def mean(rows, key):
    return statistics.mean(float(r[key]) for r in rows) if rows else float("nan")


print("ramp, melting Γ, L (4 levels below melting), γ_L (same), levels, L (Γ 3.0–5.0), γ_L (same)")
for d in sys.argv[1:]:
    melting = json.load(open(f"{d}/analysis.json"))["melting_gamma"]
    rows = [r for r in csv.DictReader(open(f"{d}/lindemann.csv")) if r["lindemann_classic"]]
    top = melting if melting is not None else float("inf")
    below = [r for r in rows if float(r["gamma"]) < top - 1e-9][-4:]
    middle = [r for r in rows if 3.0 - 1e-9 <= float(r["gamma"]) <= 5.0 + 1e-9]
    print(
        f"{d}, {melting}, {mean(below, 'lindemann_classic'):.3f}, {mean(below, 'lindemann_relative'):.3f}, "
        f"{'/'.join(r['gamma'] for r in below)}, {mean(middle, 'lindemann_classic'):.3f}, {mean(middle, 'lindemann_relative'):.3f}"
    )
