#!/usr/bin/env bash
# Isolated collisions of the engine, LIGGGHTS and LAMMPS side by side, with the same law,
# dt and initial set-up: a head-on pair collision and a sphere hitting a static plane, at
# a relative normal speed of 0.1 m/s, the first touch half a step after a step (the set-up
# of the `collision` example). For the linear law with capped viscous friction of the
# reference scene (contact.tangential = "coulomb_viscous"):
#   LIGGGHTS  `pair_style gran model hooke/stiffness tangential no_history` (and the same
#             in `fix wall/gran … primitive`), k_n, k_t, γ_n, γ_t, μ as `fix
#             property/global … peratomtypepair` values; with absolute_damping off, γ_n
#             and γ_t are multiplied by the effective mass, as we do;
#   LAMMPS    `pair_style gran/hooke` (and `fix wall/gran hooke`), the same coefficients.
# Prints each code's restitution e and contact time t_c, the differences of LIGGGHTS and
# LAMMPS from the engine, and fails (exit 1) if any differs by more than 0.5 %. Other
# laws (Hertz, a tangential spring) are refused: the LIGGGHTS side only knows this one.
# Not part of CI.
#
# Needs Debian's `liggghts` and `lammps` packages (apt-get install -y liggghts lammps)
# and the `collision` example (cargo build -p simulate --example collision, or the
# release build of bench/engine_vs_lammps.sh); COLLISION=path overrides the binary.
# Usage: bench/contact_vs_liggghts.sh [SCENE]   (default data/scenes/steel.toml)
set -euo pipefail
cd "$(dirname "$0")/.."
scene=${1:-data/scenes/steel.toml}
bin=${COLLISION:-}
if [ -z "$bin" ]; then
  bin=target/debug/examples/collision
  [ -x target/release/examples/collision ] && bin=target/release/examples/collision
fi
[ -x "$bin" ] || { echo "build first: cargo build -p simulate --example collision (or set COLLISION=path)" >&2; exit 1; }
command -v liggghts > /dev/null || { echo "needs LIGGGHTS: apt-get install -y liggghts" >&2; exit 1; }
command -v lmp > /dev/null || { echo "needs LAMMPS: apt-get install -y lammps" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

ours=$("$bin" "$scene")
echo "scene: $scene; engine commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
echo "liggghts: $(liggghts -log none -h 2>&1 | head -1)"
echo "lammps: $(cd "$work" && echo "" | lmp -log none 2>&1 | head -1)"
read -r sigma mass tangential mu gt <<< "$(python3 - "$scene" <<'PY'
import math, sys, tomllib
s = tomllib.load(open(sys.argv[1], "rb"))
p, c = s.get("particles", {}), s.get("contact", {})
d = p.get("diameter", 1.5875e-3)
rho = p.get("density", 7900.0)
print(d, rho * math.pi * d**3 / 6, c.get("tangential", "coulomb_viscous"),
      c.get("friction", 0.5), c.get("tangential_damping", c.get("damping", 200.0) / 2))
PY
)"
[ "$tangential" = coulomb_viscous ] || {
  echo "$scene: contact.tangential = \"$tangential\"; this comparison supports only \"coulomb_viscous\" (LIGGGHTS tangential no_history)" >&2
  exit 1
}
rho=$(python3 -c "import math;print($mass / (math.pi * $sigma**3 / 6))")

# trace.txt of a run (step, distance of the centres or height of the lowest point, normal
# relative velocity) -> "e t_c": the two crossings of the touching distance, interpolated.
measure() { # trace dt sigma u
  python3 - "$@" <<'PY'
import sys
path, dt, sigma, u = sys.argv[1], *map(float, sys.argv[2:])
rows = [l.split() for l in open(path) if l.strip() and not l.startswith("#")]
t = [int(float(r[0])) * dt for r in rows]
d = [float(r[1]) for r in rows]
v = [float(r[2]) for r in rows]
def crossing(k0):
    for k in range(max(k0, 1), len(d)):
        a, b = d[k - 1] - sigma, d[k] - sigma
        if a == 0 or (a > 0) != (b > 0):
            return t[k - 1] + a / (a - b) * (t[k] - t[k - 1]), k
    raise SystemExit(f"{path}: no complete contact in the trace")
t_in, k = crossing(1)
t_out, _ = crossing(k + 1)
print(f"{v[-1] / u:.9f} {t_out - t_in:.9e}")
PY
}

printf '%-6s %12s %12s %12s %9s %9s   %14s %14s %14s %9s %9s\n' partner e_engine e_liggghts e_lammps Δe_lig Δe_lmp \
  t_c_engine t_c_liggghts t_c_lammps Δt_lig Δt_lmp
fail=0
while IFS=$'\t' read -r partner e tc gap u dt kn gn elastic damping _k _c _meff; do
  [ "$elastic" = linear ] && [ "$damping" = viscous ] || {
    echo "$scene: the $partner law is $elastic + $damping; this comparison supports only linear + viscous" >&2
    exit 1
  }
  kt=$(python3 -c "print(2 / 7 * $kn)") # required by both codes, unused by this tangential law
  steps=$(python3 -c "import math;print(math.ceil(6 * $tc / $dt) + 2)")
  skin=$(python3 -c "print(0.2 * $sigma)")
  if [ "$partner" = pair ]; then
    x1=$(python3 -c "print(-($sigma + $gap) / 2)")
    x2=$(python3 -c "print(($sigma + $gap) / 2)")
    atoms="create_atoms 1 single $x1 0 0 units box
create_atoms 1 single $x2 0 0 units box"
    vel="group left id 1
group right id 2
velocity left set $(python3 -c "print($u / 2)") 0 0 units box
velocity right set $(python3 -c "print(-$u / 2)") 0 0 units box"
    show='$(step) $(x[2]-x[1]) $(vx[2]-vx[1])'
    lig_wall='' lmp_wall=''
  else
    atoms="create_atoms 1 single 0 0 $(python3 -c "print($sigma / 2 + $gap)") units box"
    vel="velocity all set 0 0 -$u units box"
    show='$(step) $(z[1]+'"$sigma"'/2) $(vz[1])'
    lig_wall="fix plane all wall/gran model hooke/stiffness tangential no_history primitive type 1 zplane 0.0"
    lmp_wall="fix plane all wall/gran hooke $kn $kt $gn $gt $mu 1 zplane 0.0 NULL"
  fi
  common="units si
atom_modify map array
boundary f f f
newton off
region box block -0.02 0.02 -0.02 0.02 -0.02 0.02 units box
create_box 1 box
$atoms
set type 1 diameter $sigma
set type 1 density $rho"
  tail="neighbor $skin bin
fix integ all nve/sphere
timestep $dt
$vel
fix out all print 1 \"$show\" file trace.txt screen no
thermo 0
run $steps"
  mkdir -p "$work/liggghts" "$work/lammps"
  cat > "$work/liggghts/in.collision" <<LIG
atom_style granular
communicate single vel yes
$common
fix p_kn all property/global kn peratomtypepair 1 $kn
fix p_kt all property/global kt peratomtypepair 1 $kt
fix p_gn all property/global gamman peratomtypepair 1 $gn
fix p_gt all property/global gammat peratomtypepair 1 $gt
fix p_mu all property/global coefficientFriction peratomtypepair 1 $mu
pair_style gran model hooke/stiffness tangential no_history
pair_coeff * *
$lig_wall
$tail
LIG
  cat > "$work/lammps/in.collision" <<LMP
atom_style sphere
comm_modify vel yes
$common
pair_style gran/hooke $kn $kt $gn $gt $mu 1
pair_coeff * *
$lmp_wall
$tail
LMP
  (cd "$work/liggghts" && liggghts -in in.collision -log none > out.txt 2>&1) || { cat "$work/liggghts/out.txt" >&2; exit 1; }
  (cd "$work/lammps" && lmp -in in.collision -log none > out.txt 2>&1) || { cat "$work/lammps/out.txt" >&2; exit 1; }
  read -r e_lig tc_lig <<< "$(measure "$work/liggghts/trace.txt" "$dt" "$sigma" "$u")"
  read -r e_lmp tc_lmp <<< "$(measure "$work/lammps/trace.txt" "$dt" "$sigma" "$u")"
  line=$(python3 - "$partner" "$e" "$e_lig" "$e_lmp" "$tc" "$tc_lig" "$tc_lmp" <<'PY'
import sys
p = sys.argv[1]
e, el, em, t, tl, tm = map(float, sys.argv[2:])
d = lambda a, b: 100 * (a / b - 1)
worst = max(abs(d(el, e)), abs(d(em, e)), abs(d(tl, t)), abs(d(tm, t)))
print(f"{p:<6} {e:12.9f} {el:12.9f} {em:12.9f} {d(el, e):+8.4f}% {d(em, e):+8.4f}%   "
      f"{t:14.9e} {tl:14.9e} {tm:14.9e} {d(tl, t):+8.4f}% {d(tm, t):+8.4f}% {'ok' if worst <= 0.5 else 'DIFFERS'}")
PY
)
  echo "$line"
  case $line in *DIFFERS) fail=1 ;; esac
done < <(echo "$ours" | tail -n +2)
[ "$fail" = 0 ] || { echo "a code differs from the engine by more than 0.5 %" >&2; exit 1; }
echo "all within 0.5 %"
