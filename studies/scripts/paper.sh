#!/usr/bin/env bash
# Regenerates the figures and numbers of docs/paper.md. Long (about 5 hours of one core
# for everything, two of them the fine ramps of (b)): not run in CI.
#
#   bash studies/scripts/paper.sh OUT [a|b|c|d|e|s ...]     (default: every section)
#
# OUT receives the archives, tables and full-size figures; with Pillow installed
# (`pip install pillow`) the figures docs/paper.md shows are written, reduced, to
# docs/figures/paper/. The model is data/scenes/paper.toml, the fitted model (the model
# study's row `amplitude+gap-1.80`: a 1.80 σ gap and the reference work's Γ axis scaled by
# 2, two fitted parameters). Sections (a) and (d) read that row's seed 1, which this script runs
# first if OUT/model-study does not hold it; (b) the ramps of paper.toml as it is (our
# ΔΓ = 0.05, the reference's 0.025: 121 levels, about an hour of one core each); (c) draws
# the melting line and γ_n^crit from data/results/ (studies/scripts/paper_results.py;
# the runs are made by studies/scripts/gamma_crit.py and data/sweeps/melting-line.toml;
# with --doc it rewrites the tables of docs/paper.md); (e) the Lindemann table of the
# same runs, and of the levels re-measured over 5 s by studies/scripts/lindemann_long.py
# (data/results/lindemann-long); (s) is
# the standard model (the reference scene unchanged) on a ramp to Γ = 10.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:?usage: paper.sh OUT [a|b|c|d|e|s ...]}
shift
sections=${*:-a b c d e s}
mkdir -p "$out"
cargo build --release -q -p simulate -p analyze -p studies
bin=target/release
figs=docs/figures/paper

step_run() { # the model's step (our Γ 3.7 → 7.0), seed 1
  local run="$out/model-study/amplitude-gap-1-80/seed-1/run.mcap"
  if [ ! -f "$run" ]; then
    "$bin/studies" model data/studies/model-study.toml --row amplitude+gap-1.80 -o "$out/model-study" >&2
  fi
  echo "$run"
}

shrink() { # full-size PNG → reduced copy for the docs (needs Pillow; skipped without it)
  local from=$1 to=$2
  mkdir -p "$figs"
  python3 - "$from" "$to" <<'PY' || echo "Pillow missing: $to not written (pip install pillow)" >&2
import sys
from PIL import Image
im = Image.open(sys.argv[1]).convert("RGB")
im = im.resize((im.width * 2 // 3, im.height * 2 // 3), Image.LANCZOS).quantize(colors=128, method=Image.Quantize.FASTOCTREE)
im.save(sys.argv[2], optimize=True)
PY
}

ramp() { # γ_n → OUT/fine-g<γ_n>.mcap (paper.toml's ramp, our ΔΓ 0.05) and its analysis
          # in the directory of the same name (section b)
  local g=$1 name=fine step=()
  local run="$out/$name-g$g.mcap"
  if [ ! -f "$run" ]; then
    "$bin/simulate" run data/scenes/paper.toml "${step[@]}" \
      --set contact.damping="$g" -q -o "$run"
  fi
  # Analysed once per archive.
  if [ ! "$out/$name-g$g/analysis.json" -nt "$run" ]; then
    "$bin/analyze" run --overwrite "$run" -o "$out/$name-g$g" >&2
  fi
}

transitions() { # analysis.json γ_n → one line of the nucleation and melting Γ
  python3 -c 'import json,sys; a=json.load(open(sys.argv[1])); print("gamma_n", sys.argv[2], "nucleation", a["nucleation_gamma"], "melting", a["melting_gamma"])' "$1" "$2"
}

for s in $sections; do
  case $s in
    a) # snapshots: the last second at the reference's Γ = 1.85 (our 3.7), about 3 s after
       # the step to its 3.5 (our 7.0), the end; and the whole run against time
      run=$(step_run)
      for w in "before 9.0 10.0" "after3 12.9 13.1" "end 17.5 18.5"; do
        set -- $w
        "$bin/analyze" run --overwrite "$run" --all-frames --from "$2" --to "$3" --only frames \
          -o "$out/a-$1" >&2
        shrink "$out/a-$1/snapshot.png" "$figs/a-snapshot-$1.png"
      done
      "$bin/analyze" run --overwrite "$run" --only frames -o "$out/a-step" >&2
      shrink "$out/a-step/area_vs_time.png" "$figs/a-area-vs-time-step.png" ;;
    b) # A_c/A_p against Γ on the fine ramp, γ_n = 200 and 262.5 s⁻¹
      for g in 200 262.5; do
        ramp "$g"
        transitions "$out/fine-g$g/analysis.json" "$g"
        shrink "$out/fine-g$g/area_vs_gamma.png" "$figs/b-area-vs-gamma-g$g.png"
      done ;;
    c) # the melting line and γ_n^crit against N, from the small results kept under
       # data/results/ (nothing is run). Where OUT holds the archives behind them (the
       # sweeps of studies/scripts/gamma_crit.py OUT/gamma-crit, and OUT/melting-line and
       # OUT/timestep made by the commands of data/sweeps/melting-line.toml and
       # timestep.toml), they are analysed again first when newer than their results
       # (delete a run's analysis.json to force it, e.g. after an analyzer change); the
       # engine commit kept with each run stays.
      reanalyse() { # SWEEP_DIR DEST
        [ -d "$1/runs" ] || return 0
        local engine
        engine=$(cat "$(ls -d "$2"/*/ENGINE 2>/dev/null | head -n 1)" 2>/dev/null || true)
        ANALYZE="$bin/analyze" bash studies/scripts/results.sh "$1" "$2" "${engine:-unknown}" >&2
      }
      for d in "$out"/gamma-crit/N*/g*/dir; do
        [ -d "$d" ] || continue
        rel=${d#"$out"/gamma-crit/}
        reanalyse "$d" "data/results/gamma-crit/${rel%/dir}"
      done
      reanalyse "$out/melting-line" data/results/melting-line
      reanalyse "$out/timestep" data/results/timestep
      mkdir -p "$figs"
      python3 studies/scripts/paper_results.py --figures "$figs" --doc docs/paper.md ;;
    d) # the temperature profile across the crystal edge, the last second before the step
      run=$(step_run)
      "$bin/analyze" run --overwrite "$run" --all-frames --from 9.0 --to 10.0 --only profile -o "$out/d" >&2
      shrink "$out/d/profile.png" "$figs/d-profile.png" ;;
    e) # Lindemann ratios along the melting line, from the runs of (c) kept under
       # data/results/ with their Lindemann tables (run section c first to analyse
       # archives present in OUT again)
      python3 studies/scripts/paper_results.py --doc docs/paper.md | sed -n '/Lindemann ratio below/,$p' ;;
    s) # the standard model (the reference scene unchanged) beyond Γ = 4: Γ = 2 → 10
      high="$out/ramp-high.mcap"
      if [ ! -f "$high" ]; then
        "$bin/simulate" run data/scenes/paper.toml --set container.gap_diameters=1.75 \
          --set protocol.gamma=2.0 --set protocol.gamma_end=10.0 --set protocol.gamma_step=0.5 \
          --set protocol.settle_min=2.0 --set protocol.settle_max=4.0 --set protocol.measure=1.0 \
          -q -o "$high"
      fi
      "$bin/analyze" run --overwrite "$high" --only ramp,frames -o "$out/ramp-high" >&2
      shrink "$out/ramp-high/area_vs_gamma.png" "$figs/c-area-vs-gamma-high.png" ;;
    *) echo "unknown section $s (a, b, c, d, e or s)" >&2; exit 2 ;;
  esac
done
