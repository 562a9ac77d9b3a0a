"""The Lindemann ratio below melting over long windows (docs/paper.md, section (e)).

For each γ_n: the coarse ramp of the fitted model (data/scenes/paper.toml, our Γ = 2 → 8 in
steps of 0.2, 1 s of measurement per level) at N and SEED, as a one-run sweep (so an
interrupted ramp resumes), analysed for its ramp and Lindemann tables; then the (up to)
LEVELS levels just below its melting Γ that have a Lindemann ratio (the levels section (e)
averages) are each measured again for MEASURE seconds by `simulate resume --remeasure`,
which replays the ramp from its last checkpoint before that level's window and measures
the level longer, and analysed. Small results go to RESULTS/N<N>/g<γ_n>/s<SEED>/: `ramp/`
(the ramp's ramp.csv, lindemann.csv, analysis.json, scene.toml, ENGINE) and
`level-<Γ>/` (the re-measured level's lindemann.csv, ramp.csv and analysis.json). What is
kept is not run again, so an interrupted study resumes by re-running the same command.

    python3 studies/scripts/lindemann_long.py N OUT RESULTS ENGINE --gamma-n 0.1 200 ...
        [--seed 1] [--measure 5] [--levels 4] [--bin target/release]

OUT holds the sweeps and archives; ENGINE is the commit the binaries were built from.
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import paper_results as pr  # noqa: E402

ROOT = pr.ROOT


def ramp(args, g):
    """Runs (or finds) the ramp at γ_n = g; returns (its archive or None, its kept dir)."""
    work = os.path.join(args.out, f"N{args.n}", f"g{g:g}", f"s{args.seed}")
    keep = os.path.join(args.results, f"N{args.n}", f"g{g:g}", f"s{args.seed}")
    os.makedirs(work, exist_ok=True)
    archive = os.path.join(work, "dir", "runs", "0000", "run.mcap")
    if os.path.exists(os.path.join(keep, "ramp", "lindemann.csv")):
        return (archive if os.path.exists(archive) else None), keep
    sweep = os.path.join(work, "sweep.toml")
    with open(sweep, "w") as f:
        f.write(
            f"# The coarse ramp of the fitted model at N = {args.n}, γ_n = {g:g} s⁻¹, seed {args.seed}"
            " (studies/scripts/lindemann_long.py).\n"
            f'scene = "{os.path.join(ROOT, "data/scenes/paper.toml")}"\n'
            f"seeds = [{args.seed}]\n\n[set]\n"
            f'"particles.count" = {args.n}\n"contact.damping" = {float(g)!r}\n'
            '"protocol.gamma_step" = 0.2\n'
        )
    runs = os.path.join(work, "dir")
    subprocess.run(
        [os.path.join(args.bin, "simulate"), "sweep", sweep, "-o", runs, "--backend", "local",
         "-j", "1", "--threads", "1"],
        check=True, stdout=subprocess.DEVNULL,
    )
    env = dict(os.environ, ANALYZE=os.path.join(args.bin, "analyze"))
    tmp = tempfile.mkdtemp()
    subprocess.run(
        ["bash", os.path.join(ROOT, "studies/scripts/results.sh"), runs, tmp, args.engine,
         "--only", "ramp,lindemann"],
        check=True, env=env, stdout=subprocess.DEVNULL,
    )
    os.makedirs(keep, exist_ok=True)
    shutil.rmtree(os.path.join(keep, "ramp"), ignore_errors=True)
    shutil.copytree(os.path.join(tmp, "0000"), os.path.join(keep, "ramp"))
    shutil.rmtree(tmp)
    return archive, keep


def remeasure(args, archive, keep, gamma):
    """Measures the ramp's level at Γ = gamma again for args.measure s (unless kept)."""
    dest = os.path.join(keep, f"level-{gamma:g}")
    if os.path.exists(os.path.join(dest, "lindemann.csv")):
        return dest
    if archive is None:
        sys.exit(f"{dest} is not kept and the ramp's archive is gone: delete {keep}/ramp to run it again")
    out = os.path.join(os.path.dirname(archive), f"level-{gamma:g}.mcap")
    subprocess.run(
        [os.path.join(args.bin, "simulate"), "resume", archive, "-o", out, "--remeasure", f"{gamma:g}",
         "--measure", f"{args.measure:g}", "--threads", "1", "--quiet", "--overwrite"],
        check=True,
    )
    tmp = tempfile.mkdtemp()
    subprocess.run(
        [os.path.join(args.bin, "analyze"), "run", out, "-o", os.path.join(tmp, "a"), "--format", "csv",
         "--no-plots", "--only", "ramp,lindemann"],
        check=True, stdout=subprocess.DEVNULL,
    )
    os.makedirs(dest, exist_ok=True)
    for f in ("lindemann.csv", "ramp.csv", "analysis.json"):
        shutil.copy(os.path.join(tmp, "a", f), os.path.join(dest, f))
    with open(os.path.join(dest, "ENGINE"), "w") as f:
        f.write(args.engine + "\n")
    with open(os.path.join(dest, "COMMAND"), "w") as f:
        f.write(f"simulate resume RAMP -o LEVEL --remeasure {gamma:g} --measure {args.measure:g} --threads 1\n")
    shutil.rmtree(tmp)
    return dest


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("n", type=int)
    p.add_argument("out")
    p.add_argument("results")
    p.add_argument("engine")
    p.add_argument("--gamma-n", type=float, nargs="+", required=True)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--measure", type=float, default=5.0)
    p.add_argument("--levels", type=int, default=4)
    p.add_argument("--bin", default=os.path.join(ROOT, "target/release"))
    args = p.parse_args()
    for g in args.gamma_n:
        archive, keep = ramp(args, g)
        run = pr.read_run(os.path.join(keep, "ramp"))
        _, melting, _ = pr.transitions(run["levels"])
        below = pr.levels_below(run, melting)[-args.levels:]
        if not below:
            print(f"γ_n = {g:g}: no melting Γ or no Lindemann ratio below it; nothing to re-measure", flush=True)
            continue
        for r in below:
            remeasure(args, archive, keep, float(r["gamma"]))
        print(f"γ_n = {g:g}: melting Γ {melting}, re-measured "
              f"{'/'.join(r['gamma'] for r in below)} for {args.measure:g} s", flush=True)


if __name__ == "__main__":
    main()
