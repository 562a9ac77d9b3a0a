"""The time step on the transitions (docs/accuracy.md): the table of the coarse ramps of
data/sweeps/timestep.toml, kept in RESULTS by studies/scripts/results.sh.

Per γ_n and steps per contact, over the seeds (mean ± sample sd, and each seed's value):
- nucleation Γ: the first level with A_c/A_p ≥ 0.05;
- melting Γ: the first level after the last one with A_c/A_p ≥ 0.05;
- gone Γ: the first level from which A_c/A_p ≤ 0.005 at every later level (none: "–");
- plateau A_c/A_p: the mean level A_c/A_p over our Γ 3.0–5.0 (the middle of the window).
Then the verdict of each setting against 50 steps per contact: the transitions agree when
their means differ by at most one ramp level (0.2 in our Γ), the plateau when its means
differ by at most the seed spread (the larger sd of the two).

    python3 studies/scripts/timestep_table.py RESULTS
"""
import csv
import os
import statistics
import sys

THRESHOLD, GONE, LEVEL = 0.05, 0.005, 0.2


def readings(ramp):
    levels = [(float(r["gamma"]), float(r["square_area_fraction"] or "nan")) for r in ramp]
    above = [k for k, (_, a) in enumerate(levels) if a >= THRESHOLD]
    nucleation = levels[above[0]][0] if above else None
    melting = levels[above[-1] + 1][0] if above and above[-1] + 1 < len(levels) else None
    gone = None
    for k in range(len(levels)):
        if all(a <= GONE for _, a in levels[k:]) and any(a > GONE for _, a in levels[:k]):
            gone = levels[k][0]
            break
    middle = [a for g, a in levels if 3.0 - 1e-9 <= g <= 5.0 + 1e-9]
    plateau = statistics.mean(middle) if middle else None
    return {"nucleation": nucleation, "melting": melting, "gone": gone, "plateau": plateau}


def cell(values, digits):
    v = [x for x in values if x is not None]
    if not v:
        return "–", None, None
    m = statistics.mean(v)
    sd = statistics.stdev(v) if len(v) > 1 else 0.0
    each = "/".join("–" if x is None else f"{x:.{digits}f}" for x in values)
    missing = "" if len(v) == len(values) else f" ({len(values) - len(v)} none)"
    return f"{m:.{digits}f} ± {sd:.{digits}f} ({each}){missing}", m, sd


def main():
    results = sys.argv[1]
    groups = {}
    with open(os.path.join(results, "manifest.csv")) as f:
        for row in csv.DictReader(f):
            path = os.path.join(results, row["id"], "ramp.csv")
            if not os.path.exists(path):
                continue
            key = (float(row["contact.damping"]), int(float(row["integration.steps_per_contact"])))
            with open(path) as r:
                groups.setdefault(key, []).append((int(row["initial.seed"]), readings(list(csv.DictReader(r)))))
    names = [("nucleation", 2), ("melting", 2), ("gone", 2), ("plateau", 3)]
    print("| γ_n (s⁻¹) | steps per contact | seeds | nucleation Γ | melting Γ | gone Γ | plateau A_c/A_p (Γ 3–5) | against 50 |")
    print("|---|---|---|---|---|---|---|---|")
    for (g, spc) in sorted(groups):
        runs = sorted(groups[(g, spc)])
        cells, stats = [], {}
        for name, digits in names:
            text, m, sd = cell([r[name] for _, r in runs], digits)
            cells.append(text)
            stats[name] = (m, sd)
        verdict = ""
        ref = groups.get((g, 50))
        if spc != 50 and ref:
            ref_stats = {n: cell([r[n] for _, r in sorted(ref)], d)[1:] for n, d in names}
            parts = []
            for name, _ in names:
                (m, sd), (m50, sd50) = stats[name], ref_stats[name]
                if m is None or m50 is None:
                    parts.append(f"{name}: –")
                    continue
                bound = LEVEL + 1e-9 if name != "plateau" else max(sd, sd50)
                parts.append(f"{name} {m - m50:+.3g} {'ok' if abs(m - m50) <= bound else 'DIFFERS'}")
            verdict = "; ".join(parts)
        print(f"| {g:g} | {spc} | {', '.join(str(s) for s, _ in runs)} | " + " | ".join(cells) + f" | {verdict} |")


if __name__ == "__main__":
    main()
