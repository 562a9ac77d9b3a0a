#!/usr/bin/env bash
# Cost of recording at the default rates, and archive size per simulated second, for the
# reference scene (N = 2000). Engine alone (examples/steps, same scene, same initial
# condition) against `simulate run` writing the archive; both single-threaded, run
# alternately, medians of 3. Needs `cargo build --release -p simulate --examples`.
set -euo pipefail
cd "$(dirname "$0")/.."
work=$(mktemp -d)
seconds=${SECONDS_SIMULATED:-2}
steps=$(python3 -c "print(round($seconds/1e-5))")
sed "s/^duration = .*/duration = $seconds/" data/scenes/steel.toml > "$work/steel.toml"
sed 's/^\[protocol\]/[output]\nprecision = "f64"\n\n[protocol]/' "$work/steel.toml" > "$work/steel64.toml"
echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg); $seconds s simulated = $steps steps"
wall() { local t0=$(date +%s.%N); "$@" > /dev/null 2>&1; python3 -c "import time; print(f'{time.time()-$t0:.2f}')"; }
engine=(); record=()
for k in 1 2 3; do
  engine+=($(THREADS=1 wall ./target/release/examples/steps 2000 1 0 $steps))
  record+=($(wall ./target/release/simulate run "$work/steel.toml" -o "$work/run.mcap" --overwrite --quiet --threads 1))
done
median() { printf '%s\n' "$@" | sort -n | sed -n 2p; }
e=$(median "${engine[@]}"); r=$(median "${record[@]}")
echo "engine alone: ${engine[*]} s (median $e)"
echo "simulate run: ${record[*]} s (median $r)"
python3 -c "print(f'recording overhead: {($r/$e-1)*100:+.1f} % of the engine-only run')"
./target/release/simulate run "$work/steel64.toml" -o "$work/run64.mcap" --overwrite --quiet
for f in run run64; do
  python3 -c "import os; s=os.path.getsize('$work/$f.mcap'); print(f'$f.mcap: {s/1e6:.2f} MB = {s/1e6/$seconds:.2f} MB per simulated second')"
done
