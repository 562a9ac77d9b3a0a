#!/usr/bin/env bash
# Engine throughput against LAMMPS on the reference scene, side by side in one sitting.
# Needs a release build (cargo build --release -p simulate --examples) and Debian's
# `lammps` package (apt-get install -y lammps). Prints ns per particle-step (and
# particle-steps per second).
#
# Shared machines are noisy, so the runs are alternated: each round runs every
# configuration once (LAMMPS on 1 and 2 ranks, the engine on 1 and 2 threads with and
# without friction), and the summary gives, per configuration, the median over rounds
# and, per round, the ratio LAMMPS / engine whose median is the figure to quote.
# Both codes equilibrate 10 000 steps (0.1 s) before the timed steps.
# Usage: bench/engine_vs_lammps.sh [ROUNDS] [N…]  (default 5 rounds, N = 2000 6000 20000)
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-5}
shift || true
sizes=${*:-2000 6000 20000}
deck=bench/lammps/in.vibrated_layer
steps_bin=target/release/examples/steps
[ -x "$steps_bin" ] || { echo "build first: cargo build --release -p simulate --examples" >&2; exit 1; }
work=$(mktemp -d)
cp "$deck" "$work/in.vibrated_layer"
echo "machine: $(nproc) cores, $(grep 'model name' /proc/cpuinfo | head -1 | cut -d: -f2), load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "lammps: $(cd "$work" && lmp -in in.vibrated_layer -var nx 2 -var ny 2 -var nequil 0 -var nrun 0 -var ndiag 0 -log none 2>&1 | head -1)"
echo "engine: commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"

lmp_ns() { # nx ny nrun ranks
  local n=$(( $1 * $2 )) out
  local args=(-in in.vibrated_layer -var nx "$1" -var ny "$2" -var tc 5.0e-4 -var nequil 10000 -var nrun "$3" -var model hooke -log none)
  if [ "$4" = 1 ]; then
    out=$(cd "$work" && lmp "${args[@]}")
  else
    out=$(cd "$work" && OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun -np "$4" lmp "${args[@]}")
  fi
  local loop
  loop=$(echo "$out" | grep "Loop time" | sed -n 2p | awk '{print $4}')
  python3 -c "print(f'{$loop*1e9/($n*$3):.2f}')"
}
engine_ns() { # N friction steps threads
  THREADS=$4 "$steps_bin" "$1" "$2" 10000 "$3" | awk '{print $5}'
}

grid() { # N -> "nx ny" of the deck's lattice (nx even, nx*ny = N)
  case $1 in
    2000) echo "50 40" ;;
    6000) echo "80 75" ;;
    20000) echo "160 125" ;;
    *) echo "no LAMMPS lattice for N = $1 (2000, 6000, 20000)" >&2; exit 1 ;;
  esac
}

results=$work/results.tsv
echo -e "N\tround\tconfig\tns" > "$results"
for n in $sizes; do
  read -r nx ny <<< "$(grid "$n")"
  steps=$(( 40000000 / n ))
  for r in $(seq 1 "$rounds"); do
    for cfg in lammps1 lammps2 friction1 friction2 frictionless1 frictionless2; do
      case $cfg in
        lammps1) v=$(lmp_ns "$nx" "$ny" "$steps" 1) ;;
        lammps2) v=$(lmp_ns "$nx" "$ny" "$steps" 2) ;;
        friction1) v=$(engine_ns "$n" 1 "$steps" 1) ;;
        friction2) v=$(engine_ns "$n" 1 "$steps" 2) ;;
        frictionless1) v=$(engine_ns "$n" 0 "$steps" 1) ;;
        frictionless2) v=$(engine_ns "$n" 0 "$steps" 2) ;;
      esac
      echo -e "$n\t$r\t$cfg\t$v" | tee -a "$results"
    done
  done
done
python3 - "$results" <<'EOF'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1]), delimiter="\t"))
by = {}
for r in rows:
    by.setdefault((int(r["N"]), r["config"]), {})[int(r["round"])] = float(r["ns"])
configs = ["lammps1", "lammps2", "friction1", "friction2", "frictionless1", "frictionless2"]
print("\nmedian ns per particle-step over rounds, its particle-steps per second, and all rounds")
for n in sorted({k[0] for k in by}):
    print(f"N = {n}")
    for c in configs:
        v = by[(n, c)]
        med = statistics.median(v.values())
        print(f"  {c:14s} {med:8.2f} ns  {1e3 / med:6.2f} M/s  ({', '.join(f'{x:.1f}' for x in v.values())})")
    def ratio(a, b):
        return statistics.median(by[(n, a)][k] / by[(n, b)][k] for k in by[(n, a)])
    print(f"  LAMMPS 1 rank / engine 1 thread (friction), median of per-round ratios: {ratio('lammps1', 'friction1'):.2f}")
    print(f"  engine 2-thread speed-up (friction), median of per-round ratios: {ratio('friction1', 'friction2'):.2f}")
    print(f"  engine 2-thread speed-up (frictionless): {ratio('frictionless1', 'frictionless2'):.2f}")
    print(f"  LAMMPS 2-rank speed-up: {ratio('lammps1', 'lammps2'):.2f}")
EOF
