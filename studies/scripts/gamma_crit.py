"""γ_n^crit at one N by bisection (docs/paper.md, section (c)).

γ_n^crit is the smallest pair damping γ_n at which no level of the coarse ramp (the fitted
model, data/scenes/paper.toml, our Γ = 2 → 8 in steps of 0.2) reaches the threshold
A_c/A_p = 0.05 in any seed. From the bracket [LO, HI] (a crystal at LO, none at HI; both
are run and checked), the midpoint is run and replaces the end it agrees with, until the
bracket is at most 2 TOL wide: γ_n^crit = its midpoint ± TOL. Every point is run with all
SEEDS. Each point is a sweep of its own (`simulate sweep`, local backend, JOBS runs at a
time, one thread each), so an interrupted search resumes where it stopped: re-run the
same command (with any JOBS). Its
small results go to RESULTS/N<N>/g<γ_n>/ (studies/scripts/results.sh), from which the
search is replayed without running anything.

    python3 studies/scripts/gamma_crit.py N OUT RESULTS ENGINE [--seeds 1 2]
        [--bracket 200 500] [--tol 25] [--steps-per-contact K] [--bin target/release] [--jobs 1]

OUT holds the sweeps and archives; ENGINE is the commit the binaries were built from.
Prints one line per point and the result, and writes RESULTS/N<N>/search.json.
"""
import argparse
import csv
import json
import os
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
THRESHOLD = 0.05


def point(args, g):
    """Runs (or finds) the point γ_n = g for every seed; returns the largest level mean
    A_c/A_p of each seed."""
    name = f"g{g:g}"
    work = os.path.join(args.out, f"N{args.n}", name)
    keep = os.path.join(args.results, f"N{args.n}", name)
    os.makedirs(work, exist_ok=True)
    sweep = os.path.join(work, "sweep.toml")
    spc = "" if args.steps_per_contact is None else f'"integration.steps_per_contact" = {args.steps_per_contact}\n'
    text = (
        f"# γ_n^crit search at N = {args.n}: the coarse ramp of the fitted model at γ_n = {g:g} s⁻¹.\n"
        f'scene = "{os.path.join(ROOT, "data/scenes/paper.toml")}"\n'
        f"seeds = [{', '.join(str(s) for s in args.seeds)}]\n\n[set]\n"
        f'"particles.count" = {args.n}\n"contact.damping" = {float(g)!r}\n'
        f'"protocol.gamma_step" = 0.2\n{spc}'
    )
    with open(sweep, "w") as f:
        f.write(text)
    runs = os.path.join(work, "dir")
    done = all(
        os.path.exists(os.path.join(keep, f"{i:04d}", "ramp.csv")) for i in range(len(args.seeds))
    )
    if not done:
        subprocess.run(
            [os.path.join(args.bin, "simulate"), "sweep", sweep, "-o", runs, "--backend", "local",
             "-j", str(args.jobs), "--threads", "1"],
            check=True, stdout=subprocess.DEVNULL,
        )
        env = dict(os.environ, ANALYZE=os.path.join(args.bin, "analyze"))
        subprocess.run(
            ["bash", os.path.join(ROOT, "studies/scripts/results.sh"), runs, keep, args.engine,
             "--only", "ramp"],
            check=True, env=env, stdout=subprocess.DEVNULL,
        )
    tops = []
    for i in range(len(args.seeds)):
        with open(os.path.join(keep, f"{i:04d}", "ramp.csv")) as f:
            areas = [float(r["square_area_fraction"]) for r in csv.DictReader(f) if r["square_area_fraction"]]
        tops.append(max(areas, default=0.0))
    return tops


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("n", type=int)
    p.add_argument("out")
    p.add_argument("results")
    p.add_argument("engine")
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    p.add_argument("--bracket", type=float, nargs=2, default=[200.0, 500.0])
    p.add_argument("--tol", type=float, default=25.0)
    p.add_argument("--steps-per-contact", type=int, default=None)
    p.add_argument("--bin", default=os.path.join(ROOT, "target/release"))
    p.add_argument("--jobs", type=int, default=1, help="runs of a point at once (one thread each)")
    args = p.parse_args()
    lo, hi = args.bracket
    log = []

    def crystal(g):
        tops = point(args, g)
        has = any(t >= THRESHOLD for t in tops)
        log.append({"gamma_n": g, "largest_area_fraction": tops, "crystal": has})
        print(f"N = {args.n}, γ_n = {g:g}: largest level A_c/A_p {', '.join(f'{t:.3f}' for t in tops)}"
              f" → {'crystal' if has else 'no crystal'}", flush=True)
        return has

    # The high end first: at large N it is the end more likely to fail, and a failed
    # bracket should cost as little as possible.
    if crystal(hi):
        sys.exit(f"a crystal at the bracket's high end γ_n = {hi:g}: widen the bracket")
    if not crystal(lo):
        sys.exit(f"no crystal at the bracket's low end γ_n = {lo:g}: widen the bracket")
    while hi - lo > 2 * args.tol:
        mid = 0.5 * (lo + hi)
        if crystal(mid):
            lo = mid
        else:
            hi = mid
    result = {"N": args.n, "threshold": THRESHOLD, "seeds": args.seeds, "bracket": [lo, hi],
              "gamma_n_crit": 0.5 * (lo + hi), "tolerance": 0.5 * (hi - lo), "points": log}
    with open(os.path.join(args.results, f"N{args.n}", "search.json"), "w") as f:
        json.dump(result, f, indent=1)
    print(f"N = {args.n}: γ_n^crit = {0.5 * (lo + hi):g} ± {0.5 * (hi - lo):g} s⁻¹ (bracket {lo:g}–{hi:g})")


if __name__ == "__main__":
    main()
