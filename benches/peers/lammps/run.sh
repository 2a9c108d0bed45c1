#!/usr/bin/env bash
# granular against LAMMPS on the same sheared DS1 system (benches issue): for each N, granular
# prepares a packing, shears it to steady state at I = 0.1, and both codes time the same S steps
# at constant volume from that state (`granular bench` and `lmp -in in.lammps` from
# `granular export-lammps`), on one core and on two (granular: 2 threads; LAMMPS, whose Debian
# build has no OpenMP package: mpirun -np 2). Each code's runs are repeated REPEATS times,
# interleaved (granular 1, 2, 1, 2 ... threads from the same state; LAMMPS 1 proc, 2 procs, ...),
# and the table gives medians: a shared VM's speed drifts between runs, so a single pair of runs
# can misstate a ratio by 20%. The speed-up columns are the median of the per-pair speed-ups.
# Prints one table.
#
# Usage: benches/peers/lammps/run.sh [N ...]   (default 1000 4000 10000; STEPS=2000, REPEATS=3)
# LMP and MPIRUN name another LAMMPS and its launcher, e.g. the current release from PyPI
# (`python3 -m venv V && V/bin/pip install lammps mpich`): LMP=V/bin/lmp MPIRUN=V/bin/mpirun.
set -euo pipefail
cd "$(dirname "$0")/../../.."
lmp=${LMP:-lmp}
mpirun=${MPIRUN:-mpirun --allow-run-as-root}
if ! command -v "$lmp" > /dev/null; then
    echo "installing LAMMPS from the distribution's packages" >&2
    apt-get install -y lammps > /dev/null
fi
steps=${STEPS:-2000}
repeats=${REPEATS:-3}
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(1000 4000 10000)
cargo build --release --bin granular > /dev/null 2>&1
bin=target/release/granular
work=$(mktemp -d)
printf '| N | granular 1 thread | LAMMPS 1 proc | ratio | granular 2 threads | LAMMPS 2 procs | ratio | 1 -> 2 speed-up granular / LAMMPS | mu_contact granular / LAMMPS | P_contact | Z |\n'
printf '|---|---|---|---|---|---|---|---|---|---|---|\n'
for n in "${sizes[@]}"; do
    dir="$work/n$n"
    # One preparation per size: export-lammps writes the steady state, bench reads it.
    "$bin" export-lammps --particles "$n" --steps "$steps" --out "$dir" --state "$dir/state.json" > /dev/null
    threads=$(for _ in $(seq "$repeats"); do printf '1,2,'; done)
    "$bin" bench --particles "$n" --steps "$steps" --threads "${threads%,}" --json --state "$dir/state.json" > "$dir/granular.jsonl"
    for r in $(seq "$repeats"); do
        (cd "$dir" && "$lmp" -in in.lammps -log none > "one$r.txt")
        (cd "$dir" && $mpirun -np 2 "$lmp" -in in.lammps -log none > "two$r.txt")
    done
    python3 - "$n" "$steps" "$repeats" "$dir" <<'PY'
import json, re, statistics, sys
n, steps, repeats, d = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
runs = [json.loads(line) for line in open(f"{d}/granular.jsonl")]
g1 = [r for r in runs if r["threads"] == 1]
g2 = [r for r in runs if r["threads"] == 2]
def lammps(name):
    text = open(f"{d}/{name}").read()
    loop = float(re.search(r"Loop time of ([0-9.eE+-]+)", text).group(1))
    m = re.search(r"granular-compare mu_contact (\S+) pressure_contact (\S+) coordination (\S+)", text)
    return n * steps / loop, [float(x) for x in m.groups()]
l1 = [lammps(f"one{r}.txt")[0] for r in range(1, repeats + 1)]
l2 = [lammps(f"two{r}.txt")[0] for r in range(1, repeats + 1)]
_, (mu, p, z) = lammps("one1.txt")
a = statistics.median(r["particle_steps_per_second"] for r in g1)
b = statistics.median(r["particle_steps_per_second"] for r in g2)
la, lb = statistics.median(l1), statistics.median(l2)
speed_up = statistics.median(y["particle_steps_per_second"] / x["particle_steps_per_second"] for x, y in zip(g1, g2))
lammps_speed_up = statistics.median(y / x for x, y in zip(l1, l2))
g = g1[0]
print(f"| {n} | {a:.3e} | {la:.3e} | {a/la:.2f} | {b:.3e} | {lb:.3e} | {b/lb:.2f} | {speed_up:.2f} / {lammps_speed_up:.2f} | "
      f"{g['mu_contact']:.4f} / {mu:.4f} | {g['pressure_contact']:.4f} / {p:.4f} | {g['coordination']:.3f} / {z:.3f} |")
PY
done
rm -rf "$work"
