"""docs/paper.md (c) and (e) from the small results kept in the repository, without
running anything: the melting line (nucleation Γ, melting Γ and the Γ from which the
crystal is gone, against γ_n, per N), γ_n^crit against N at three thresholds, and the
remaining claims read on the same ramps (the crystal's density, the phase temperatures,
the largest crystal, and the Lindemann ratio below melting where the run kept its
Lindemann table).

    python3 studies/scripts/paper_results.py [RESULTS ...] [--figures DIR] [--doc docs/paper.md]

RESULTS are directories under data/results/ (default: gamma-crit, melting-line,
timestep, plates-check and standard-model there); every run directory below them
holding ramp.csv and scene.toml is read. Runs of the fitted model (data/scenes/paper.toml:
gap 1.80 σ) on the coarse ramp (our ΔΓ = 0.2) at 50 steps per contact are used; others
are listed and left out. With matplotlib installed, --figures writes
c-melting-line.png and c-gamma-crit.png there. --doc rewrites the tables of the page
between its markers `<!-- paper_results.py: melting-line -->` (and `gamma-crit`,
`lindemann`) and the next `<!-- end -->`.

Definitions (docs/paper.md (c)), per run, from the level means of ramp.csv:
- nucleation Γ: the first level with A_c/A_p ≥ θ (θ = 0.05);
- melting Γ: the first level after the last one with A_c/A_p ≥ θ (none if that is the
  last level);
- gone from: the level after the last one with A_c/A_p > 0.005;
- γ_n^crit at N and θ: the smallest γ_n run at which no seed's level reaches θ, above
  the largest γ_n at which one does; reported as the midpoint of that bracket ± half its
  width (the bisection of studies/scripts/gamma_crit.py, replayed at each θ on the points
  it ran).
- the phase temperatures: T_xy of the square and liquid particles at our Γ = 3.6;
- the crystal's density at a level: square particles per unit of square area,
  n_c = (square_fraction · N) / (square_area_fraction · A_p), given as ρ_c = n_c (√3/2) σ²
  (the ρ = N/N_max of a layer that dense) and as n_c σ²/2, the share of the close-packed
  square bilayer (2/σ² in projection).
"""
import argparse
import csv
import math
import os
import statistics
import sys
import tomllib
from collections import defaultdict

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
THETA = 0.05
THETAS = (0.03, 0.05, 0.07)
# The bisection's tolerance (studies/scripts/gamma_crit.py --tol): a search at N is done
# when its bracket at θ = THETA is at most 2 TOL wide. A search under way is shown as its
# bracket, never as a value.
TOL = 25.0
GONE = 0.005
# The phase temperatures are compared at one Γ, ours 3.6 (the reference work's 1.8 under the
# fitted scale, next to its coexistence state at 1.85), where most ramps hold both phases.
T_GAMMA = 3.6


def runs(dirs):
    for top in dirs:
        for base, _, files in sorted(os.walk(top)):
            if "ramp.csv" in files and "scene.toml" in files:
                yield base


def read_run(d):
    scene = tomllib.load(open(os.path.join(d, "scene.toml"), "rb"))
    rows = [r for r in csv.DictReader(open(os.path.join(d, "ramp.csv"))) if r["square_area_fraction"]]
    levels = [
        {
            "gamma": float(r["gamma"]),
            "area": float(r["square_area_fraction"]),
            "square": float(r["square_fraction"]),
            "largest": float(r["largest_cluster_area_fraction"]),
            "t_xy_square": float(r["t_xy_square"]) if r["t_xy_square"] else math.nan,
            "t_xy_liquid": float(r["t_xy_liquid"]) if r["t_xy_liquid"] else math.nan,
            "t_z_square": float(r["t_z_square"]) if r["t_z_square"] else math.nan,
            "t_z_liquid": float(r["t_z_liquid"]) if r["t_z_liquid"] else math.nan,
        }
        for r in rows
    ]
    lind = {}
    path = os.path.join(d, "lindemann.csv")
    if os.path.exists(path):
        for r in csv.DictReader(open(path)):
            lind[float(r["gamma"])] = r
    return {
        "dir": os.path.relpath(d, ROOT),
        "n": scene["particles"]["count"],
        "sigma": scene["particles"]["diameter"],
        "rho": scene["container"]["packing_fraction"],
        "gap": scene["container"]["gap_diameters"],
        "gamma_n": float(scene["contact"]["damping"]),
        "seed": scene["initial"]["seed"],
        "step": scene["protocol"]["gamma_step"],
        "spc": scene["integration"]["steps_per_contact"],
        # The plates' own damping, when the scene sets one (else they inherit the pairs').
        "plates": scene["contact"].get("plates", {}).get("damping"),
        "levels": levels,
        "lindemann": lind,
    }


def transitions(levels, theta=THETA):
    present = [k for k, l in enumerate(levels) if l["area"] >= theta]
    nucleation = levels[present[0]]["gamma"] if present else None
    melting = None
    if present and present[-1] + 1 < len(levels):
        melting = levels[present[-1] + 1]["gamma"]
    above = [k for k, l in enumerate(levels) if l["area"] > GONE]
    gone = levels[above[-1] + 1]["gamma"] if above and above[-1] + 1 < len(levels) else None
    return nucleation, melting, gone


def density(run, level):
    """(ρ_c, share of the close-packed square bilayer) at a level, or None without crystal."""
    if level["area"] <= 0:
        return None
    a_p = run["n"] * (math.sqrt(3) / 2) * run["sigma"] ** 2 / run["rho"]
    n_c = level["square"] * run["n"] / (level["area"] * a_p)
    return n_c * (math.sqrt(3) / 2) * run["sigma"] ** 2, n_c * run["sigma"] ** 2 / 2


def searched(crit, n):
    """Whether the γ_n^crit search at N is done: its bracket at θ = THETA is at most 2 TOL wide."""
    return (n, THETA) in crit and crit[(n, THETA)][1] <= TOL


def fmt(x, p=2):
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{p}f}"


def levels_below(run, melting):
    """The Lindemann rows of the (up to) 4 levels just below melting that have an
    every-particle ratio; empty without a Lindemann table or a melting Γ."""
    if not run["lindemann"] or melting is None:
        return []
    return [r for g, r in sorted(run["lindemann"].items()) if g < melting - 1e-9 and r.get("lindemann_classic_all")][-4:]


def lindemann_below(run, melting):
    """Mean every-particle classic L (over a and over √2 a) on the 4 levels below melting."""
    below = levels_below(run, melting)
    if not below:
        return None
    l = statistics.mean(float(r["lindemann_classic_all"]) for r in below)
    return l, l / math.sqrt(2), len(below)


HEADER = (
    "| N | γ_n (s⁻¹) | seed | nucleation Γ | largest A_c/A_p (at Γ) | melting Γ | gone from | "
    "ρ_c at the largest (share of close-packed) | T_xy square, liquid at our Γ = 3.6 (10⁻⁸ J) | "
    "largest crystal / A_p | L_all over a, √2 a (4 levels below melting) | run |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|---|"
)


BLOCKS = defaultdict(list)


def emit(block, line):
    """Prints a table line and keeps it for the page's block of that name (--doc)."""
    print(line)
    BLOCKS[block].append(line)


def row(r, note="", block="melting-line"):
    """Prints one run's row of the melting-line table; returns its transitions and peak."""
    lv = r["levels"]
    nuc, melt, gone = transitions(lv)
    top = max(lv, key=lambda l: l["area"])
    dens = density(r, top)
    lind = lindemann_below(r, melt)
    at = [l for l in lv if abs(l["gamma"] - T_GAMMA) < 1e-9]
    temps = f"{fmt(at[0]['t_xy_square'] * 1e8)}, {fmt(at[0]['t_xy_liquid'] * 1e8)}" if at else "–"
    emit(
        block,
        f"| {r['n']} | {r['gamma_n']:g}{note} | {r['seed']} | {fmt(nuc, 1)} | {top['area']:.3f} ({top['gamma']:.1f}) | "
        f"{fmt(melt, 1)} | {fmt(gone, 1)} | "
        + (f"{dens[0]:.2f} ({dens[1]:.2f})" if dens else "–")
        + f" | {temps} | {max(l['largest'] for l in lv):.3f} | "
        + (f"{lind[0]:.3f}, {lind[1]:.3f} ({lind[2]})" if lind else "–")
        + f" | {r['dir']} |"
    )
    return nuc, melt, gone, top["area"]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("results", nargs="*")
    p.add_argument("--figures")
    p.add_argument("--doc")
    args = p.parse_args()
    dirs = args.results or [
        os.path.join(ROOT, "data/results", d)
        for d in ("gamma-crit", "melting-line", "timestep", "plates-check", "standard-model")
    ]
    used, left, seen = [], [], {}
    for d in runs(dirs):
        r = read_run(d)
        # The γ_n^crit search reuses earlier runs of the same scene (copied there, as its
        # resumable search needs them): one run per (N, γ_n, seed, ramp, time step, gap).
        # The copy with a Lindemann table wins.
        key = (r["n"], r["gamma_n"], r["seed"], r["step"], r["spc"], r["gap"], r["plates"])
        if key in seen and (seen[key]["lindemann"] or not r["lindemann"]):
            continue
        seen[key] = r
    for r in seen.values():
        if abs(r["gap"] - 1.80) < 1e-9 and abs(r["step"] - 0.2) < 1e-9 and r["spc"] == 50 and r["plates"] is None:
            used.append(r)
        else:
            left.append(r)
    if not used:
        sys.exit(f"no fitted-model coarse ramp at 50 steps per contact under {', '.join(dirs)}")

    print("## The melting line (fitted model, coarse ramp, θ = 0.05; Γ is ours)\n")
    for h in HEADER.splitlines():
        emit("melting-line", h)
    line = defaultdict(list)
    for r in sorted(used, key=lambda r: (r["n"], r["gamma_n"], r["seed"])):
        nuc, melt, gone, top = row(r)
        line[(r["n"], r["gamma_n"])].append((nuc, melt, gone, top))
    plates = [r for r in left if r["plates"] is not None]
    if plates:
        print("\n## The plates held apart from the pairs (same columns; the first row inherits)\n")
        for h in HEADER.splitlines():
            emit("plates", h)
        for r in plates:
            base = [u for u in used if (u["n"], u["gamma_n"], u["seed"]) == (r["n"], r["gamma_n"], r["seed"])]
            for u in base:
                row(u, block="plates")
            row(r, f" (plates {r['plates']:g} s⁻¹)", "plates")
    standard = [r for r in left if abs(r["gap"] - 1.75) < 1e-9 and r["plates"] is None]
    if standard:
        print("\n## The standard model (1.75 σ, Γ as stated), same definitions\n")
        emit("standard-model", "| N | γ_n (s⁻¹) | seed | ramp (ΔΓ) | nucleation Γ | largest A_c/A_p (at Γ) | melting Γ | gone from | run |")
        emit("standard-model", "|---|---|---|---|---|---|---|---|---|")
        for r in sorted(standard, key=lambda r: (r["n"], r["gamma_n"], r["seed"])):
            lv = r["levels"]
            nuc, melt, gone = transitions(lv)
            top = max(lv, key=lambda l: l["area"])
            emit(
                "standard-model",
                f"| {r['n']} | {r['gamma_n']:g} | {r['seed']} | {lv[0]['gamma']:g}–{lv[-1]['gamma']:g} ({r['step']:g}) | "
                f"{fmt(nuc, 1)} | {top['area']:.3f} ({top['gamma']:.1f}) | {fmt(melt, 1)} | {fmt(gone, 1)} | {r['dir']} |",
            )
    if left:
        print(f"\nLeft out of the fitted model's tables (another model, ramp step, time step or plates): {len(left)} runs.")

    print("\n## γ_n^crit against N (fitted model, coarse ramp)\n")
    emit("gamma-crit", "| N | points run (γ_n: largest A_c/A_p per seed) | " + " | ".join(f"γ_n^crit, θ = {t}" for t in THETAS) + " |")
    emit("gamma-crit", "|---|---|" + "---|" * len(THETAS))
    crit = {}
    by_n = defaultdict(lambda: defaultdict(list))
    for r in used:
        by_n[r["n"]][r["gamma_n"]].append(max(l["area"] for l in r["levels"]))
    for n in sorted(by_n):
        pts = by_n[n]
        cells = []
        for t in THETAS:
            yes = [g for g in pts if any(a >= t for a in pts[g])]
            no = [g for g in pts if all(a < t for a in pts[g]) and yes and g > max(yes)]
            if yes and no:
                lo, hi = max(yes), min(no)
                cells.append(f"{(lo + hi) / 2:g} ± {(hi - lo) / 2:g} ({lo:g}–{hi:g})")
                crit[(n, t)] = ((lo + hi) / 2, (hi - lo) / 2)
            elif yes:
                cells.append(f"> {max(yes):g}")
            else:
                cells.append(f"< {min(pts):g}")
        shown = ", ".join(f"{g:g}: " + "/".join(f"{a:.3f}" for a in pts[g]) for g in sorted(pts))
        if not searched(crit, n):
            shown += " (search under way: the bracket so far)"
        emit("gamma-crit", f"| {n} | {shown} | " + " | ".join(cells) + " |")

    print("\n## The Lindemann ratio below melting (runs with a Lindemann table)\n")
    emit("lindemann", "| N | γ_n (s⁻¹) | seed | melting Γ | levels (Γ) | L_all over a | L_all over √2 a | L (population) over a | γ_L,all | population share |")
    emit("lindemann", "|---|---|---|---|---|---|---|---|---|---|")
    for r in sorted(used, key=lambda r: (r["n"], r["gamma_n"], r["seed"])):
        melt = transitions(r["levels"])[1]
        below = levels_below(r, melt)
        if not below:
            continue
        m = lambda k: statistics.mean(float(x[k]) for x in below if x.get(k))
        gammas = "/".join(f"{float(x['gamma']):.1f}" for x in below)
        emit(
            "lindemann",
            f"| {r['n']} | {r['gamma_n']:g} | {r['seed']} | {melt:.1f} | "
            f"{gammas} | {m('lindemann_classic_all'):.3f} | "
            f"{m('lindemann_classic_all') / math.sqrt(2):.3f} | {m('lindemann_classic'):.3f} | "
            f"{m('lindemann_relative_all'):.3f} | {m('population_share'):.2f} |",
        )

    long_dir = os.path.join(ROOT, "data/results/lindemann-long")
    if os.path.isdir(long_dir):
        print("\n## The Lindemann ratio below melting over long windows (levels re-measured)\n")
        emit("lindemann-long", "| N | γ_n (s⁻¹) | seed | melting Γ | level Γ | window (s): 1 s ramp, long | L_all over a: 1 s, long | L (population) over a: 1 s, long | population share: 1 s, long | run |")
        emit("lindemann-long", "|---|---|---|---|---|---|---|---|---|---|")
        means = []
        for ramp_dir in sorted(d for d in runs([long_dir]) if os.path.basename(d) == "ramp"):
            r = read_run(ramp_dir)
            melt = transitions(r["levels"])[1]
            top = os.path.dirname(ramp_dir)
            rows = []
            for name in sorted(os.listdir(top)):
                if not name.startswith("level-"):
                    continue
                g = float(name[len("level-"):])
                longs = [x for x in csv.DictReader(open(os.path.join(top, name, "lindemann.csv")))
                         if abs(float(x["gamma"]) - g) < 1e-9]
                short = r["lindemann"].get(g)
                if not longs or short is None:
                    continue
                rows.append((g, short, longs[0]))
            for g, short, lg in sorted(rows, key=lambda x: x[0]):
                w = lambda x: float(x["time_end"]) - float(x["time_start"])
                v = lambda x, k: fmt(float(x[k]), 3) if x.get(k) else "–"
                emit(
                    "lindemann-long",
                    f"| {r['n']} | {r['gamma_n']:g} | {r['seed']} | {fmt(melt, 1)} | {g:.1f} | {w(short):.2f}, {w(lg):.2f} | "
                    f"{v(short, 'lindemann_classic_all')}, {v(lg, 'lindemann_classic_all')} | "
                    f"{v(short, 'lindemann_classic')}, {v(lg, 'lindemann_classic')} | "
                    f"{v(short, 'population_share')}, {v(lg, 'population_share')} | {os.path.relpath(top, ROOT)} |",
                )
            pairs = [(float(a[k]), float(b[k])) for _, a, b in rows for k in ("lindemann_classic",) if a.get(k) and b.get(k)]
            alls = [(float(a[k]), float(b[k])) for _, a, b in rows for k in ("lindemann_classic_all",) if a.get(k) and b.get(k)]
            if pairs:
                means.append((r["n"], r["gamma_n"], r["seed"], melt, f"{len(rows)} ({len(alls)} with a long L_all)",
                              statistics.mean(x for x, _ in alls) if alls else math.nan,
                              statistics.mean(y for _, y in alls) if alls else math.nan,
                              statistics.mean(x for x, _ in pairs), statistics.mean(y for _, y in pairs)))
        emit("lindemann-long-means", "| N | γ_n (s⁻¹) | seed | melting Γ | levels | L_all over a: 1 s, long (over √2 a: long) | L (population) over a: 1 s, long (over √2 a: long) |")
        emit("lindemann-long-means", "|---|---|---|---|---|---|---|")
        for n, g, seed, melt, k, a1, a5, p1, p5 in sorted(means):
            emit(
                "lindemann-long-means",
                f"| {n} | {g:g} | {seed} | {fmt(melt, 1)} | {k} | {a1:.3f}, {a5:.3f} ({a5 / math.sqrt(2):.3f}) | "
                f"{p1:.3f}, {p5:.3f} ({p5 / math.sqrt(2):.3f}) |",
            )

    if args.doc:
        text = open(args.doc).read()
        for name, lines in BLOCKS.items():
            start = f"<!-- paper_results.py: {name} -->"
            if start not in text:
                continue
            a = text.index(start) + len(start)
            b = text.index("<!-- end -->", a)
            text = text[:a] + "\n" + "\n".join(lines) + "\n" + text[b:]
        open(args.doc, "w").write(text)
        print(f"\ntables written into {args.doc}", file=sys.stderr)

    if args.figures:
        try:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            print("\nmatplotlib missing: no figures (pip install matplotlib)", file=sys.stderr)
            return
        os.makedirs(args.figures, exist_ok=True)
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        colors = {}
        sizes = sorted({k[0] for k in line})
        for j, n in enumerate(sizes):
            c = colors.setdefault(n, f"C{len(colors)}")
            dx = 5.0 * (j - (len(sizes) - 1) / 2)  # side by side at a shared γ_n
            pts = sorted(((g, v) for (m, g), vs in line.items() if m == n for v in vs), key=lambda p: p[0])
            for key, marker, label in ((0, "o", "nucleation"), (1, "s", "melting"), (2, "^", "gone")):
                xs = [g + dx for g, v in pts if v[key] is not None]
                ys = [v[key] for g, v in pts if v[key] is not None]
                ax.plot(xs, ys, marker, color=c, mfc="none" if key == 2 else c, label=f"N = {n}, {label}")
            for (m, t), (mid, half) in crit.items():
                if m == n and t == THETA and searched(crit, n):
                    ax.axvspan(mid - half, mid + half, color=c, alpha=0.12, lw=0)
        ax.set_xlabel("γ_n (s⁻¹); shaded: γ_n^crit ± its bracket (θ = 0.05)")
        ax.set_ylabel("Γ (ours; the reference work's is half)")
        ax.set_title("Fitted model, coarse ramp (ΔΓ = 0.2), θ = 0.05")
        ax.legend(fontsize=7, ncol=2)
        fig.tight_layout()
        fig.savefig(os.path.join(args.figures, "c-melting-line.png"), dpi=110)
        fig, ax = plt.subplots(figsize=(5.0, 3.6))
        for t, marker in zip(THETAS, ("v", "o", "^")):
            ns = sorted(n for (n, tt) in crit if tt == t and searched(crit, n))
            ax.errorbar(ns, [crit[(n, t)][0] for n in ns], yerr=[crit[(n, t)][1] for n in ns],
                        fmt=marker + "-", capsize=3, label=f"θ = {t}")
        # Searches under way: their bracket at θ = THETA, as a bar with no value on it.
        open_ns = sorted({n for (n, _) in crit if not searched(crit, n)})
        for k, n in enumerate(open_ns):
            mid, half = crit[(n, THETA)]
            ax.vlines(n, mid - half, mid + half, colors="grey", linestyles="dashed",
                      label="search under way: bracket (θ = 0.05)" if k == 0 else None)
            ax.plot([n, n], [mid - half, mid + half], "_", color="grey", ms=10)
        ax.set_xlabel("N")
        ax.set_ylabel("γ_n^crit (s⁻¹)")
        ax.set_title("γ_n^crit against N (fitted model, coarse ramp)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(args.figures, "c-gamma-crit.png"), dpi=110)
        print(f"\nfigures in {args.figures}", file=sys.stderr)


if __name__ == "__main__":
    main()
