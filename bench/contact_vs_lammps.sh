#!/usr/bin/env bash
# Isolated collisions, ours against LAMMPS's GRANULAR package, with the same laws, dt and
# initial set-up: a head-on pair collision and a sphere hitting a static plane, at a
# relative normal speed of 0.1 m/s, the first touch half a step after a step. LAMMPS
# runs, for the scene's law:
#   linear + viscous      `gran/hooke/history` (and `wall/gran hooke/history`): a Hookean
#                         force with velocity damping on m_eff, the Cundall–Strack spring;
#   Hertz + viscoelastic  `gran/hertz/history` (and `wall/gran hertz/history`):
#                         √(δR_eff)(k_n δ − m_eff γ_n v_n), which is our k_h δ^{3/2} − c √δ v_n
#                         with k_n = k_h/√R_eff and γ_n = c/(m_eff √R_eff);
#   Hertz + Tsuji         `granular` (and `wall/gran granular`) `hertz … damping tsuji`:
#                         −α √(m_eff k_n a) v_n with a = √(δR_eff), our c = α √(m_eff k_h);
#                         LAMMPS takes e and turns it into α with Tsuji's fitted polynomial,
#                         so the script hands it the e whose polynomial gives our α.
# Prints both codes' restitution e and contact time t_c and their relative differences
# (the target: within 0.5 %). Not part of CI.
#
# Needs Debian's `lammps` package (apt-get install -y lammps) and the `collision`
# example (cargo build -p simulate --example collision; a release build is not needed).
# Usage: bench/contact_vs_lammps.sh [SCENE]   (default data/scenes/tangential-spring.toml;
#        data/scenes/soft-hertz.toml is Hertz + Tsuji, and
#        data/scenes/soft-hertz-viscoelastic.toml Hertz + viscoelastic)
set -euo pipefail
cd "$(dirname "$0")/.."
scene=${1:-data/scenes/tangential-spring.toml}
bin=target/debug/examples/collision
[ -x target/release/examples/collision ] && bin=target/release/examples/collision
[ -x "$bin" ] || { echo "build first: cargo build -p simulate --example collision" >&2; exit 1; }
command -v lmp > /dev/null || { echo "needs LAMMPS: apt-get install -y lammps" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

ours=$("$bin" "$scene")
echo "scene: $scene; engine commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
echo "lammps: $(cd "$work" && echo "" | lmp -log none 2>&1 | head -1)"
# Particle constants and the tangential law from the scene file (its defaults if absent).
read -r sigma mass <<< "$(python3 - "$scene" <<'PY'
import sys, tomllib
s = tomllib.load(open(sys.argv[1], "rb"))
p = s.get("particles", {})
import math
d = p.get("diameter", 1.5875e-3); rho = p.get("density", 7900.0)
print(d, rho * math.pi * d**3 / 6)
PY
)"
mu=$(python3 -c "import tomllib;print(tomllib.load(open('$scene','rb')).get('contact',{}).get('friction',0.5))")
ratio=$(python3 -c "import tomllib;print(tomllib.load(open('$scene','rb')).get('contact',{}).get('tangential_stiffness',2/7))")
gt=$(python3 -c "import tomllib;c=tomllib.load(open('$scene','rb')).get('contact',{});print(c.get('tangential_damping',c.get('damping',200.0)/2))")

echo
printf '%-6s %12s %12s %9s   %14s %14s %9s\n' partner e_ours e_lammps Δe t_c_ours t_c_lammps Δt_c
echo "$ours" | tail -n +2 | while IFS=$'\t' read -r partner e tc gap u dt kn gn elastic damping k c meff; do
  coeffs=""
  kt=$(python3 -c "print($ratio * $kn)")
  # The pair style (and the wall's) for this law, with LAMMPS's parameters.
  if [ "$elastic" = linear ]; then
    wall_style="hooke/history $kn $kt $gn $gt $mu 1"
    style="gran/$wall_style"
  else
    reff=$(python3 -c "print($sigma / (4 if '$partner' == 'pair' else 2))")
    kl=$(python3 -c "import math;print($k / math.sqrt($reff))")
    ktl=$(python3 -c "print($ratio * $kl)")
    if [ "$damping" = viscoelastic ]; then
      gl=$(python3 -c "import math;print($c / ($meff * math.sqrt($reff)))")
      wall_style="hertz/history $kl $ktl $gl $(python3 -c "print($gl / 2)") $mu 1"
      style="gran/$wall_style"
    elif [ "$damping" = tsuji ]; then
      e_in=$(python3 - "$c" "$meff" "$k" <<'PY'
import math, sys
c, m, k = map(float, sys.argv[1:])
alpha = c / math.sqrt(m * k)
poly = lambda e: 1.2728 - 4.2783*e + 11.087*e**2 - 22.348*e**3 + 27.467*e**4 - 18.022*e**5 + 4.8218*e**6
lo, hi = 0.0, 1.0  # the polynomial falls from 1.27 at e = 0 to 3e-4 at e = 1
for _ in range(100):
    mid = (lo + hi) / 2
    lo, hi = (mid, hi) if poly(mid) > alpha else (lo, mid)
print(f"{(lo + hi) / 2:.15f}")
PY
)
      coeffs="hertz $kl $e_in damping tsuji tangential linear_history $ktl 0.5 $mu"
      style="granular"
      wall_style="granular $coeffs"
    else
      echo "no LAMMPS counterpart for Hertz with $damping damping" >&2; exit 1
    fi
    kn=$kl
  fi
  rho=$(python3 -c "import math;print($mass / (math.pi * $sigma**3 / 6))")
  steps=$(python3 -c "import math;print(math.ceil(6 * $tc / $dt) + 2)")
  if [ "$partner" = pair ]; then
    atoms=$(printf 'create_atoms 1 single %s 0 0 units box\ncreate_atoms 1 single %s 0 0 units box\n' \
      "$(python3 -c "print(-($sigma + $gap) / 2)")" "$(python3 -c "print(($sigma + $gap) / 2)")")
    wall=''
    show='$(step) $(x[2]-x[1]:%.15e) $(vx[2]-vx[1]:%.15e)'
  else
    atoms=$(printf 'create_atoms 1 single 0 0 %s units box\n' "$(python3 -c "print($sigma / 2 + $gap)")")
    wall="fix plane all wall/gran $wall_style zplane 0.0 NULL"
    show='$(step) $(z[1]+'"$sigma"'/2:%.15e) $(vz[1]:%.15e)'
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
set             type 1 diameter $sigma density $rho
pair_style      $style
pair_coeff      * * ${coeffs:-}
neighbor        $(python3 -c "print(0.2 * $sigma)") bin
$wall
fix             integ all nve/sphere
timestep        $dt
LMP
  if [ "$partner" = pair ]; then
    cat >> "$work/in.collision" <<LMP
velocity        all set 0 0 0 units box
group           left id 1
group           right id 2
velocity        left set $(python3 -c "print($u / 2)") 0 0 units box
velocity        right set $(python3 -c "print(-$u / 2)") 0 0 units box
LMP
  else
    echo "velocity        all set 0 0 -$u units box" >> "$work/in.collision"
  fi
  cat >> "$work/in.collision" <<LMP
fix             out all print 1 "$show" file trace.txt screen no
thermo          0
run             $steps
LMP
  (cd "$work" && lmp -in in.collision -log none > lammps.out 2>&1) || { cat "$work/lammps.out" >&2; exit 1; }
  python3 - "$work/trace.txt" "$dt" "$sigma" "$u" "$partner" "$e" "$tc" <<'PY'
import sys
path, dt, sigma, u, partner, e_ours, tc_ours = sys.argv[1:]
dt, sigma, u, e_ours, tc_ours = map(float, (dt, sigma, u, e_ours, tc_ours))
rows = [l.split() for l in open(path) if l.strip() and not l.startswith("#")]
t = [int(r[0]) * dt for r in rows]
d = [float(r[1]) for r in rows]
v = [float(r[2]) for r in rows]
def crossing(k0):
    for k in range(max(k0, 1), len(d)):
        a, b = d[k - 1] - sigma, d[k] - sigma
        if a == 0 or (a > 0) != (b > 0):
            f = a / (a - b)
            return t[k - 1] + f * (t[k] - t[k - 1]), k
    raise SystemExit("no contact in the LAMMPS trace")
t_in, k = crossing(1)
t_out, _ = crossing(k + 1)
e = v[-1] / u
tc = t_out - t_in
print(f"{partner:<6} {e_ours:12.6f} {e:12.6f} {100 * (e_ours / e - 1):+8.3f}%   {tc_ours:14.6e} {tc:14.6e} {100 * (tc_ours / tc - 1):+8.3f}%")
PY
done
