#!/usr/bin/env bash
# Engine throughput against LAMMPS and LIGGGHTS on the reference scene, side by side in
# one sitting. Needs a release build (cargo build --release -p simulate --examples),
# Debian's `lammps` package (apt-get install -y lammps) and, for the LIGGGHTS
# configurations, `liggghts` (apt-get install -y liggghts openmpi-bin). Prints ns per
# particle-step (and particle-steps per second).
#
# Shared machines are noisy, so the runs are alternated: each round runs every
# configuration once (LAMMPS and LIGGGHTS on 1 and 2 ranks, the engine on 1 and 2 threads
# with and without friction), and the summary gives, per configuration, the median over
# rounds and, per round, the ratios peer / engine whose medians are the figures to quote.
# All codes equilibrate 10 000 steps (0.1 s) before the timed steps; a peer's figure is
# the "Loop time" of its timed run over N × steps.
# Usage: bench/engine_vs_lammps.sh [ROUNDS] [N…]  (default 5 rounds, N = 2000 6000 20000)
# Environment: CONFIGS="lammps1 liggghts1 friction1 …" runs a subset (default: all; the
# LIGGGHTS ones only if `liggghts` is installed); STEPS_BIN=path is the engine's `steps`
# example (default target/release/examples/steps).
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-5}
shift || true
sizes=${*:-2000 6000 20000}
steps_bin=${STEPS_BIN:-target/release/examples/steps}
[ -x "$steps_bin" ] || { echo "build first: cargo build --release -p simulate --examples (or set STEPS_BIN)" >&2; exit 1; }
all_configs="lammps1 lammps2 friction1 friction2 frictionless1 frictionless2"
command -v liggghts > /dev/null && all_configs="lammps1 lammps2 liggghts1 liggghts2 friction1 friction2 frictionless1 frictionless2"
configs=${CONFIGS:-$all_configs}
for c in $configs; do
  case $c in
    lammps1 | lammps2 | liggghts1 | liggghts2 | friction1 | friction2 | frictionless1 | frictionless2) ;;
    *) echo "CONFIGS: unknown configuration '$c' (allowed: lammps1 lammps2 liggghts1 liggghts2 friction1 friction2 frictionless1 frictionless2)" >&2; exit 1 ;;
  esac
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/lammps" "$work/liggghts"
cp bench/lammps/in.vibrated_layer "$work/lammps/"
cp bench/liggghts/in.vibrated_layer bench/liggghts/plate.stl "$work/liggghts/"
echo "machine: $(nproc) cores, $(grep 'model name' /proc/cpuinfo | head -1 | cut -d: -f2), load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "lammps: $(cd "$work/lammps" && lmp -in in.vibrated_layer -var nx 2 -var ny 2 -var nequil 0 -var nrun 0 -var ndiag 0 -log none 2>&1 | head -1)"
case " $configs " in *" liggghts"*) echo "liggghts: $(liggghts -log none -h 2>&1 | head -1)" ;; esac
echo "engine: commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown), $steps_bin"
echo "configurations: $configs"

peer_ns() { # code(lmp|liggghts) nx ny nrun ranks
  local n=$(( $2 * $3 )) out dir=$work/lammps
  [ "$1" = liggghts ] && dir=$work/liggghts
  local args=(-in in.vibrated_layer -var nx "$2" -var ny "$3" -var tc 5.0e-4 -var nequil 10000 -var nrun "$4" -var ndiag 0 -log none)
  [ "$1" = lmp ] && args+=(-var model hooke)
  if [ "$5" = 1 ]; then
    out=$(cd "$dir" && "$1" "${args[@]}")
  else
    out=$(cd "$dir" && OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun -np "$5" "$1" "${args[@]}")
  fi
  local loop # the timed run's "Loop time" (LIGGGHTS's deck has an extra run 0 before equilibration)
  loop=$(echo "$out" | awk '/TIMED_RUN_BEGIN/ {t = 1} t && /Loop time/ {print $4; exit}')
  [ -n "$loop" ] || { echo "$1 N = $n: no Loop time of the timed run in its output" >&2; exit 1; }
  python3 -c "print(f'{$loop*1e9/($n*$4):.2f}')"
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
    for cfg in $configs; do
      case $cfg in
        lammps1) v=$(peer_ns lmp "$nx" "$ny" "$steps" 1) ;;
        lammps2) v=$(peer_ns lmp "$nx" "$ny" "$steps" 2) ;;
        liggghts1) v=$(peer_ns liggghts "$nx" "$ny" "$steps" 1) ;;
        liggghts2) v=$(peer_ns liggghts "$nx" "$ny" "$steps" 2) ;;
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
order = ["lammps1", "lammps2", "liggghts1", "liggghts2", "friction1", "friction2", "frictionless1", "frictionless2"]
configs = [c for c in order if any(k[1] == c for k in by)]
print("\nmedian ns per particle-step over rounds, its particle-steps per second, and all rounds")
for n in sorted({k[0] for k in by}):
    print(f"N = {n}")
    for c in configs:
        v = by[(n, c)]
        med = statistics.median(v.values())
        print(f"  {c:14s} {med:8.2f} ns  {1e3 / med:6.2f} M/s  ({', '.join(f'{x:.1f}' for x in v.values())})")
    def ratio(label, a, b):  # median of the per-round ratios a / b, if both ran
        if (n, a) in by and (n, b) in by:
            r = statistics.median(by[(n, a)][k] / by[(n, b)][k] for k in by[(n, a)])
            print(f"  {label}: {r:.2f}")
    print("  medians of per-round ratios:")
    ratio("LAMMPS 1 rank / engine 1 thread (friction)", "lammps1", "friction1")
    ratio("LIGGGHTS 1 rank / engine 1 thread (friction)", "liggghts1", "friction1")
    ratio("LIGGGHTS 2 ranks / engine 2 threads (friction)", "liggghts2", "friction2")
    ratio("LIGGGHTS 1 rank / LAMMPS 1 rank", "liggghts1", "lammps1")
    ratio("engine 2-thread speed-up (friction)", "friction1", "friction2")
    ratio("engine 2-thread speed-up (frictionless)", "frictionless1", "frictionless2")
    ratio("LAMMPS 2-rank speed-up", "lammps1", "lammps2")
    ratio("LIGGGHTS 2-rank speed-up", "liggghts1", "liggghts2")
EOF
