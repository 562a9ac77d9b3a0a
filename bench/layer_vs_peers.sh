#!/usr/bin/env bash
# The two peer decks on the layer itself: runs bench/lammps/in.vibrated_layer and
# bench/liggghts/in.vibrated_layer with the same N, Γ and laws, and prints each one's
# time averages over the diagnostics run of the in-plane and vertical granular
# temperatures T_xy and T_z and of the pair contacts per particle Z, with their standard
# errors (from 10 blocks), and LIGGGHTS / LAMMPS. The two start from the same lattice but
# not the same velocities (LIGGGHTS draws its own), so only the steady states compare.
# Not part of CI.
# Needs Debian's `lammps` and `liggghts` packages.
# Both decks at their Γ = 2.
# Usage: bench/layer_vs_peers.sh [NX NY [NEQUIL [NDIAG]]]
#        (default 50 40, 20 000 steps = 0.2 s of equilibration, 50 000 steps sampled every 50)
set -euo pipefail
cd "$(dirname "$0")/.."
nx=${1:-50}
ny=${2:-40}
nequil=${3:-20000}
ndiag=${4:-50000}
command -v liggghts > /dev/null || { echo "needs LIGGGHTS: apt-get install -y liggghts" >&2; exit 1; }
command -v lmp > /dev/null || { echo "needs LAMMPS: apt-get install -y lammps" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/lammps" "$work/liggghts"
cp bench/lammps/in.vibrated_layer "$work/lammps/"
cp bench/liggghts/in.vibrated_layer bench/liggghts/plate.stl "$work/liggghts/"
args=(-in in.vibrated_layer -var nx "$nx" -var ny "$ny" -var tc 5.0e-4
  -var nequil "$nequil" -var nrun 0 -var ndiag "$ndiag" -var ndevery 50 -log none)
echo "N = $((nx * ny)), Γ = 2, $nequil steps of equilibration, $ndiag sampled every 50"
(cd "$work/lammps" && lmp "${args[@]}" -var model hooke > out.txt 2>&1) || { tail "$work/lammps/out.txt" >&2; exit 1; }
(cd "$work/liggghts" && liggghts "${args[@]}" > out.txt 2>&1) || { tail "$work/liggghts/out.txt" >&2; exit 1; }
python3 - "$work/lammps/out.txt" "$work/liggghts/out.txt" <<'PY'
import statistics, sys
def samples(path):
    # The diagnostics run: the last thermo table (after TIMED_RUN_END) with Txy, Tz, Zc.
    lines = open(path).read().split("TIMED_RUN_END", 1)[1].splitlines()
    head = next(i for i, l in enumerate(lines) if l.split()[:1] == ["Step"])
    cols = [c.removeprefix("v_").removeprefix("c_") for c in lines[head].split()]  # LAMMPS: v_Txy, LIGGGHTS: Txy
    rows = []
    for l in lines[head + 1:]:
        f = l.split()
        if len(f) != len(cols) or not f[0].isdigit():
            break
        rows.append(dict(zip(cols, map(float, f))))
    return rows[1:]  # the first row is the last state of the previous run
def stats(rows, key):
    v = [r[key] for r in rows]
    k = len(v) // 10
    blocks = [statistics.fmean(v[i * k:(i + 1) * k]) for i in range(10)]
    return statistics.fmean(v), statistics.stdev(blocks) / 10 ** 0.5
lmp, lig = samples(sys.argv[1]), samples(sys.argv[2])
print(f"samples: LAMMPS {len(lmp)}, LIGGGHTS {len(lig)}")
print(f"{'':6s} {'LAMMPS':>22s} {'LIGGGHTS':>22s} {'LIGGGHTS/LAMMPS':>16s}")
for key, name in (("Txy", "T_xy J"), ("Tz", "T_z J"), ("Zc", "Z")):
    (a, ea), (b, eb) = stats(lmp, key), stats(lig, key)
    err = b / a * ((ea / a) ** 2 + (eb / b) ** 2) ** 0.5
    print(f"{name:6s} {a:12.5g} ± {ea:8.2g} {b:12.5g} ± {eb:8.2g} {b / a:9.4f} ± {err:.4f}")
PY
