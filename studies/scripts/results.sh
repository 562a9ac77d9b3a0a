#!/usr/bin/env bash
# Keeps the small results of a sweep's finished runs in the repository (archives are
# never committed): for each run whose chain of archives ends `finished`, DEST/<id>/ gets
# the ramp and Lindemann tables (CSV), analysis.json, the run's resolved scene and the
# engine commit that ran it; DEST/manifest.csv is the sweep's (id → swept values).
# A run already kept is analysed again only when its archive is newer than its
# analysis.json (so a changed analyzer is applied by deleting DEST/<id>/analysis.json).
#
#   bash studies/scripts/results.sh SWEEP_DIR DEST ENGINE_COMMIT [ANALYZE_ARGS ...]
#
# ENGINE_COMMIT is the commit the `simulate` that ran the sweep was built from. ANALYZE
# (default target/release/analyze) is the analyzer; ANALYZE_ARGS go to `analyze run`.
set -euo pipefail
sweep=${1:?usage: results.sh SWEEP_DIR DEST ENGINE_COMMIT [ANALYZE_ARGS ...]}
dest=${2:?usage: results.sh SWEEP_DIR DEST ENGINE_COMMIT [ANALYZE_ARGS ...]}
engine=${3:?usage: results.sh SWEEP_DIR DEST ENGINE_COMMIT [ANALYZE_ARGS ...]}
shift 3
analyze=${ANALYZE:-target/release/analyze}
mkdir -p "$dest"
cp "$sweep/manifest.csv" "$dest/manifest.csv"
kept=0
for run in "$sweep"/runs/*/; do
  id=$(basename "$run")
  # The chain: run.mcap, then run-1.mcap, run-2.mcap, … in order.
  chain=("$run/run.mcap")
  k=1
  while [ -f "$run/run-$k.mcap" ]; do chain+=("$run/run-$k.mcap"); k=$((k + 1)); done
  [ -f "${chain[0]}" ] || continue
  last=${chain[-1]}
  [ -f "$last.lock" ] && continue
  "$analyze" info "$last" 2>/dev/null | grep -Eq '^ +state +finished' || continue
  out="$dest/$id"
  if [ -f "$out/analysis.json" ] && [ "$out/analysis.json" -nt "$last" ]; then
    continue
  fi
  tmp=$(mktemp -d)
  # Every analysis but the per-frame table unless ANALYZE_ARGS choose (--only/--skip).
  what=(--skip frames)
  case " $* " in *" --only "*|*" --skip "*) what=() ;; esac
  "$analyze" run "${chain[@]}" -o "$tmp/a" --format csv --no-plots "${what[@]}" "$@" >/dev/null
  mkdir -p "$out"
  for f in ramp.csv lindemann.csv lindemann_convergence.csv profile.csv analysis.json; do
    [ -f "$tmp/a/$f" ] && cp "$tmp/a/$f" "$out/$f"
  done
  cp "$run/scene.toml" "$out/scene.toml"
  echo "$engine" > "$out/ENGINE"
  rm -rf "$tmp"
  kept=$((kept + 1))
done
echo "$kept runs kept in $dest"
