#!/usr/bin/env bash
# Engine throughput against LAMMPS on the reference scene, side by side in one sitting.
# Needs a release build (cargo build --release -p simulate --examples) and Debian's
# `lammps` package (apt-get install -y lammps). Prints ns per particle-step.
set -euo pipefail
cd "$(dirname "$0")/.."
deck=$(dirname "$0")/../../shared/anchors/lammps/in.vibrated_layer
[ -f "$deck" ] || deck=../shared/anchors/lammps/in.vibrated_layer
work=$(mktemp -d)
cp "$deck" "$work/in.vibrated_layer"
echo "machine: $(nproc) cores, $(grep 'model name' /proc/cpuinfo | head -1 | cut -d: -f2), load $(cut -d' ' -f1-3 /proc/loadavg)"
lmp_ns() { # nx ny nrun ranks model
  local n=$(( $1 * $2 )) out
  if [ "$4" = 1 ]; then
    out=$(cd "$work" && lmp -in in.vibrated_layer -var nx $1 -var ny $2 -var tc 5.0e-4 -var nequil 10000 -var nrun $3 -var model $5 -log none)
  else
    out=$(cd "$work" && OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun -np $4 lmp -in in.vibrated_layer -var nx $1 -var ny $2 -var tc 5.0e-4 -var nequil 10000 -var nrun $3 -var model $5 -log none)
  fi
  local loop=$(echo "$out" | grep "Loop time" | sed -n 2p | awk '{print $4}')
  python3 -c "print(f'{$loop*1e9/($n*$3):.2f}')"
}
echo "== LAMMPS (hooke = history-free friction), ns per atom-step of the timed run, 3 repeats"
for cfg in "50 40 20000" "80 75 8000" "160 125 2500"; do
  set -- $cfg
  for ranks in 1 2; do
    r=$(for k in 1 2 3; do lmp_ns $1 $2 $3 $ranks hooke; done | tr '\n' ' ')
    echo "lammps N=$(( $1 * $2 )) ranks=$ranks: $r"
  done
done
echo "== this engine (same scene, friction on and off), median of 3"
./target/release/examples/throughput 2000 6000 20000
