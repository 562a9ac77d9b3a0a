#!/usr/bin/env bash
# Unequal spheres, ours against LAMMPS `gran/hooke/history` (and `wall/gran
# hooke/history`), with the same linear law, dt and set-up: a head-on collision of two
# spheres of diameters D1 σ and D2 σ (masses at the scene's material density, in their
# centre-of-mass frame at a relative normal speed of 0.1 m/s) and the D1 sphere hitting
# a static plane, the first touch half a step after a step. Both codes keep k_n and
# γ_n the same for every pair, F_n = k_n δ − m_eff γ_n v_n with m_eff = m₁m₂/(m₁+m₂), so
# the unequal pair's restitution and contact time differ from the equal pair's.
# Prints both codes' e and t_c and their relative differences (target: within 0.5 %).
# Not part of CI. Needs Debian's `lammps` and `cargo build -p simulate --example collision`.
# Usage: bench/unequal_pair_vs_lammps.sh [SCENE [D1 D2]]
#        (default data/scenes/paper.toml 0.8 1.25; linear laws only)
set -euo pipefail
cd "$(dirname "$0")/.."
scene=${1:-data/scenes/paper.toml}
d1=${2:-0.8}
d2=${3:-1.25}
bin=target/debug/examples/collision
[ -x target/release/examples/collision ] && bin=target/release/examples/collision
[ -x "$bin" ] || { echo "build first: cargo build -p simulate --example collision" >&2; exit 1; }
command -v lmp > /dev/null || { echo "needs LAMMPS: apt-get install -y lammps" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

ours=$("$bin" "$scene" "$d1" "$d2")
equal=$("$bin" "$scene")
echo "scene: $scene, diameters $d1 σ and $d2 σ; engine commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
echo "lammps: $(cd "$work" && echo "" | lmp -log none 2>&1 | head -1)"
read -r sigma rho <<< "$(python3 - "$scene" <<'PY'
import sys, tomllib
p = tomllib.load(open(sys.argv[1], "rb")).get("particles", {})
print(p.get("diameter", 1.5875e-3), p.get("density", 7900.0))
PY
)"
echo
printf '%-6s %12s %12s %9s   %14s %14s %9s   %s\n' partner e_ours e_lammps Δe t_c_ours t_c_lammps Δt_c "(equal pair: e, t_c)"
paste <(echo "$ours" | tail -n +2) <(echo "$equal" | tail -n +2 | cut -f2,3) |
while IFS=$'\t' read -r partner e tc gap u dt kn gn elastic damping k c meff e_eq tc_eq; do
  [ "$elastic" = linear ] || { echo "linear laws only (this scene's is $elastic)" >&2; exit 1; }
  steps=$(python3 -c "import math;print(math.ceil(6 * $tc / $dt) + 2)")
  # No friction or tangential damping: head-on, no tangential motion.
  style="hooke/history $kn 0.0 $gn 0.0 0.0 0"
  read -r a b <<< "$(python3 -c "print($d1 * $sigma, $d2 * $sigma)")"
  if [ "$partner" = pair ]; then
    read -r x1 x2 v1 v2 <<< "$(python3 - "$a" "$b" "$gap" "$u" <<'PY'
import sys
a, b, gap, u = map(float, sys.argv[1:])
m1, m2 = a**3, b**3
reach = (a + b) / 2 + gap
print(-reach / 2, reach / 2, u * m2 / (m1 + m2), -u * m1 / (m1 + m2))
PY
)"
    atoms=$(printf 'create_atoms 1 single %s 0 0 units box\ncreate_atoms 1 single %s 0 0 units box\nset atom 1 diameter %s density %s\nset atom 2 diameter %s density %s\n' "$x1" "$x2" "$a" "$rho" "$b" "$rho")
    wall=''
    level=$(python3 -c "print(($a + $b) / 2)")
    show='$(step) $(x[2]-x[1]:%.15e) $(vx[2]-vx[1]:%.15e)'
    vel=$(printf 'group left id 1\ngroup right id 2\nvelocity left set %s 0 0 units box\nvelocity right set %s 0 0 units box\n' "$v1" "$v2")
  else
    atoms=$(printf 'create_atoms 1 single 0 0 %s units box\nset atom 1 diameter %s density %s\n' "$(python3 -c "print($a / 2 + $gap)")" "$a" "$rho")
    wall="fix plane all wall/gran $style zplane 0.0 NULL"
    level=$a
    show='$(step) $(z[1]+'"$a"'/2:%.15e) $(vz[1]:%.15e)'
    vel="velocity all set 0 0 -$u units box"
  fi
  cat > "$work/in.collision" <<LMP
units           si
atom_style      sphere
atom_modify     map array
boundary        f f f
comm_modify     vel yes
newton          off
region          box block -0.02 0.02 -0.02 0.02 -0.02 0.02
create_box      1 box
$atoms
pair_style      gran/$style
pair_coeff      * *
neighbor        $(python3 -c "print(0.2 * $sigma)") bin
$wall
fix             integ all nve/sphere
timestep        $dt
$vel
fix             out all print 1 "$show" file trace.txt screen no
thermo          0
run             $steps
LMP
  (cd "$work" && lmp -in in.collision -log none > lammps.out 2>&1) || { cat "$work/lammps.out" >&2; exit 1; }
  python3 - "$work/trace.txt" "$dt" "$level" "$u" "$partner" "$e" "$tc" "$e_eq" "$tc_eq" <<'PY'
import sys
path, dt, level, u, partner, e_ours, tc_ours, e_eq, tc_eq = sys.argv[1:]
dt, level, u, e_ours, tc_ours, e_eq, tc_eq = map(float, (dt, level, u, e_ours, tc_ours, e_eq, tc_eq))
rows = [l.split() for l in open(path) if l.strip() and not l.startswith("#")]
t = [int(r[0]) * dt for r in rows]
d = [float(r[1]) for r in rows]
v = [float(r[2]) for r in rows]
def crossing(k0):
    for k in range(max(k0, 1), len(d)):
        a, b = d[k - 1] - level, d[k] - level
        if a == 0 or (a > 0) != (b > 0):
            f = a / (a - b)
            return t[k - 1] + f * (t[k] - t[k - 1]), k
    raise SystemExit("no contact in the LAMMPS trace")
t_in, k = crossing(1)
t_out, _ = crossing(k + 1)
e = v[-1] / u
tc = t_out - t_in
print(f"{partner:<6} {e_ours:12.6f} {e:12.6f} {100 * (e_ours / e - 1):+8.3f}%   {tc_ours:14.6e} {tc:14.6e} {100 * (tc_ours / tc - 1):+8.3f}%   ({e_eq:.6f}, {tc_eq:.6e})")
PY
done
