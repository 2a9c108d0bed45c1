#!/usr/bin/env bash
# granular against LAMMPS on the same sheared DS1 system (benches issue): for each N, granular
# prepares a packing, shears it to steady state at I = 0.1, and both codes time the same S steps
# at constant volume from that state (`granular bench` and `lmp -in in.lammps` from
# `granular export-lammps`), on one core and on two (granular: 2 threads; LAMMPS, whose Debian
# build has no OpenMP package: mpirun -np 2). Prints one table.
#
# Usage: benches/peers/lammps/run.sh [N ...]   (default 1000 4000 10000; STEPS=2000)
set -euo pipefail
cd "$(dirname "$0")/../../.."
if ! command -v lmp > /dev/null; then
    echo "installing LAMMPS from the distribution's packages" >&2
    apt-get install -y lammps > /dev/null
fi
steps=${STEPS:-2000}
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(1000 4000 10000)
cargo build --release --bin granular > /dev/null 2>&1
bin=target/release/granular
work=$(mktemp -d)
printf '| N | granular 1 thread | LAMMPS 1 proc | ratio | granular 2 threads | LAMMPS 2 procs | ratio | mu_contact granular / LAMMPS | P_contact | Z |\n'
printf '|---|---|---|---|---|---|---|---|---|---|\n'
for n in "${sizes[@]}"; do
    dir="$work/n$n"
    # One preparation per size: export-lammps writes the steady state, bench reads it.
    "$bin" export-lammps --particles "$n" --steps "$steps" --out "$dir" --state "$dir/state.json" > /dev/null
    both=$("$bin" bench --particles "$n" --steps "$steps" --threads 1,2 --json --state "$dir/state.json")
    g1=$(echo "$both" | sed -n 1p)
    g2=$(echo "$both" | sed -n 2p)
    (cd "$dir" && lmp -in in.lammps -log none > one.txt)
    (cd "$dir" && mpirun --allow-run-as-root -np 2 lmp -in in.lammps -log none > two.txt)
    python3 - "$n" "$steps" "$g1" "$g2" "$dir" <<'PY'
import json, re, sys
n, steps, g1, g2, d = int(sys.argv[1]), int(sys.argv[2]), json.loads(sys.argv[3]), json.loads(sys.argv[4]), sys.argv[5]
def lammps(name):
    text = open(f"{d}/{name}").read()
    loop = float(re.search(r"Loop time of ([0-9.eE+-]+)", text).group(1))
    m = re.search(r"granular-compare mu_contact (\S+) pressure_contact (\S+) coordination (\S+)", text)
    return n * steps / loop, [float(x) for x in m.groups()]
l1, (mu, p, z) = lammps("one.txt")
l2, _ = lammps("two.txt")
a, b = g1["particle_steps_per_second"], g2["particle_steps_per_second"]
print(f"| {n} | {a:.3e} | {l1:.3e} | {a/l1:.2f} | {b:.3e} | {l2:.3e} | {b/l2:.2f} | "
      f"{g1['mu_contact']:.4f} / {mu:.4f} | {g1['pressure_contact']:.4f} / {p:.4f} | {g1['coordination']:.3f} / {z:.3f} |")
PY
done
rm -rf "$work"
