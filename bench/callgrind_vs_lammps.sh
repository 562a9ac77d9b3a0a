#!/usr/bin/env bash
# Instructions per particle-step of the engine and of LAMMPS on the reference scene, under
# callgrind: a figure that does not move with the machine's load (issue 18 asks for it
# beside the wall-time ratios of bench/engine_vs_lammps.sh).
#
# Each code runs twice with the same equilibration and two lengths of its timed run; the
# difference of the two instruction totals over the difference of particle-steps is the
# cost of a step after equilibration, start-up and equilibration cancelled. Both codes run
# one thread (LAMMPS one rank), friction on; the engine also frictionless and with the
# tangential spring. STEPS_BIN overrides the engine's binary (another target dir).
# Needs valgrind, Debian's `lammps` and a release build
# (cargo build --release -p simulate --examples).
# Usage: bench/callgrind_vs_lammps.sh [N] [EQUIL] [SHORT] [LONG]   (default 2000 5000 500 1500)
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-2000}
equil=${2:-5000}
short=${3:-500}
long=${4:-1500}
steps_bin=${STEPS_BIN:-target/release/examples/steps}
[ -x "$steps_bin" ] || { echo "build first: cargo build --release -p simulate --examples" >&2; exit 1; }
command -v valgrind > /dev/null || { echo "valgrind missing (apt-get install -y valgrind)" >&2; exit 1; }
case $n in
  2000) nx=50 ny=40 ;;
  6000) nx=80 ny=75 ;;
  20000) nx=160 ny=125 ;;
  *) echo "no LAMMPS lattice for N = $n (2000, 6000, 20000)" >&2; exit 1 ;;
esac
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp bench/lammps/in.vibrated_layer "$work/"
echo "machine: $(nproc) cores, $(grep 'model name' /proc/cpuinfo | head -1 | cut -d: -f2)"
echo "engine: commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown); N = $n, $equil equilibration steps, timed $short and $long steps"

total() { # callgrind output file -> total instructions
  grep '^summary:' "$1" | awk '{print $2}'
}
lammps() { # nrun -> instructions
  (cd "$work" && valgrind --tool=callgrind --callgrind-out-file="$work/lmp.$1" \
    lmp -in in.vibrated_layer -var nx "$nx" -var ny "$ny" -var tc 5.0e-4 \
    -var nequil "$equil" -var nrun "$1" -var ndiag 0 -var model hooke -log none \
    > /dev/null 2>&1)
  total "$work/lmp.$1"
}
engine() { # friction steps -> instructions
  THREADS=1 valgrind --tool=callgrind --callgrind-out-file="$work/engine.$1.$2" \
    "$steps_bin" "$n" "$1" "$equil" "$2" > /dev/null 2>&1
  total "$work/engine.$1.$2"
}
per() { # instructions_short instructions_long -> per particle-step
  python3 -c "print(f'{($2 - $1) / ($n * ($long - $short)):.2f}')"
}
l1=$(lammps "$short"); l2=$(lammps "$long")
e1=$(engine 1 "$short"); e2=$(engine 1 "$long")
f1=$(engine 0 "$short"); f2=$(engine 0 "$long")
s1=$(engine 2 "$short"); s2=$(engine 2 "$long")
lp=$(per "$l1" "$l2"); ep=$(per "$e1" "$e2"); fp=$(per "$f1" "$f2"); sp=$(per "$s1" "$s2")
echo "instructions per particle-step: LAMMPS gran/hooke $lp, engine friction $ep, engine frictionless $fp, engine spring $sp"
python3 -c "print(f'LAMMPS / engine (friction): {$lp / $ep:.2f}')"
