#!/usr/bin/env bash
# The fitted model's step verdict counted in a second integrator: LAMMPS (Debian's
# package `lammps`, one rank) runs our seeds' runs from the same t = 0 state, with the
# same schedule (docs/model-study.md, "The step verdict in two codes"). Not run in CI.
#
#   bash studies/scripts/lammps_step.sh OUT [SEED ...]      (default seeds 1-6)
#
# OUT must hold (or receives) the model study's runs of the row (ROW, default
# amplitude+gap-1.80) in OUT/model-study; each seed's LAMMPS run goes to
# OUT/lammps/<row>/seed-<seed>/ (the deck, LAMMPS's log and the imported archive
# run.mcap; the text dump is deleted once imported), and the force check of each seed
# (LAMMPS's forces on our last checkpoint's state against ours) to .../forces/.
# Prints the verdicts of both codes (`studies measure`), and writes them to
# OUT/lammps/<row>/{ours,lammps}.csv.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:?usage: lammps_step.sh OUT [SEED ...]}
shift
seeds=${*:-1 2 3 4 5 6}
row=${ROW:-amplitude+gap-1.80}
slug=$(echo "$row" | tr -c 'a-zA-Z0-9\n' '-' | tr 'A-Z' 'a-z')
bin=${BIN:-target/release}
[ -n "${BIN:-}" ] || cargo build --release -q -p studies
command -v lmp >/dev/null || { echo "needs LAMMPS: apt-get install -y lammps" >&2; exit 1; }
step_time=$(sed -n 's/^"protocol.duration" = //p' data/studies/model-study.toml | head -1)
ours=() theirs=()
for s in $seeds; do
  archive="$out/model-study/$slug/seed-$s/run.mcap"
  if [ ! -f "$archive" ]; then
    echo "$archive missing: run \`studies model --row $row -o $out/model-study\` first" >&2
    exit 1
  fi
  dir="$out/lammps/$slug/seed-$s"
  if [ ! -f "$dir/run.mcap" ]; then
    "$bin/studies" lammps deck "$archive" -o "$dir" >/dev/null
    lmp -in studies/lammps/in.from_state -var deck studies/lammps -var dir "$dir" \
      -log "$dir/log.lammps" -screen none
    "$bin/studies" lammps import "$archive" "$dir/dump.lammpstrj" --log "$dir/log.lammps" \
      -o "$dir/run.mcap.partial"
    mv "$dir/run.mcap.partial" "$dir/run.mcap"
    rm -f "$dir/dump.lammpstrj"
  fi
  if [ ! -f "$dir/forces.txt" ]; then
    "$bin/studies" lammps force-deck "$archive" -o "$dir/forces" >/dev/null
    lmp -in studies/lammps/in.from_state -var deck studies/lammps -var dir "$dir/forces" \
      -log "$dir/forces/log.lammps" -screen none
    "$bin/studies" lammps forces "$archive" "$dir/forces/forces.dump" > "$dir/forces.txt"
  fi
  echo "seed $s: $(cat "$dir/forces.txt")"
  ours+=("$archive")
  theirs+=("$dir/run.mcap")
done
echo "ours:"
"$bin/studies" measure --step-time "$step_time" "${ours[@]}" | tee "$out/lammps/$slug/ours.csv"
echo "LAMMPS:"
"$bin/studies" measure --step-time "$step_time" "${theirs[@]}" | tee "$out/lammps/$slug/lammps.csv"
