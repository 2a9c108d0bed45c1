#!/usr/bin/env bash
# Regenerate tests/data/lammps_forces.txt: forces and torques of LAMMPS's own
# `pair gran/hertz/history` and `gran/hooke/history` on a few overlapping pairs, at the initial
# state (step 0: empty history) and after one velocity-Verlet step (step 1: the history holds
# one increment), for verification/tests/paper/lammps_forces.rs to compare against.
# Needs the `lmp` binary (Debian: apt-get install lammps) and python3.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
out="$here/../tests/data/lammps_forces.txt"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python3 "$here/pairs.py" > "$work/data.pairs"
{
  echo "# LAMMPS golden forces: $(lmp -h | sed -n 's/^Large-scale.*- \(.*\)$/\1/p' | head -1)"
  echo "# style Kn Kt gamma_n gamma_t xmu | step N | then per atom: id diameter density x y z vx vy vz wx wy wz fx fy fz tx ty tz"
} > "$out"
for style in "gran/hertz/history 100000 28571.428571428572 2000 1000 0.4 1" \
             "gran/hooke/history 100000 28571.428571428572 150 75 0.4 1" \
             "gran/hertz/history 100000 28571.428571428572 2000 20 0.5 1"; do
  cat > "$work/in.forces" <<IN
units lj
atom_style sphere
dimension 3
boundary p p p
comm_modify vel yes
read_data $work/data.pairs
pair_style $style
pair_coeff * *
neighbor 0.2 bin
timestep 1e-4
fix integrate all nve/sphere
dump forces all custom 1 $work/forces.dump id x y z vx vy vz omegax omegay omegaz fx fy fz tqx tqy tqz
dump_modify forces format float %.17g sort id
run 1
IN
  (cd "$work" && lmp -in in.forces -log none -screen none)
  echo "style ${style% 1}" >> "$out"
  python3 "$here/pairs.py" --merge "$work/forces.dump" >> "$out"
done
echo "wrote $out"
