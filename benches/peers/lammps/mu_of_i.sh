#!/usr/bin/env bash
# DS1's mu(I) on LAMMPS against granular's own 10,000-grain sweep (issue 43, item 4): for each
# point of verification/results/paper/sweep.csv named here, a scene of N DS1 grains held at that
# point's solid fraction (Lees-Edwards at constant volume: the export cannot hold sigma_yy, see
# docs/embedding.md) and sheared at its rate; `granular export-lammps SCENE` prepares it, LAMMPS
# runs it on RANKS ranks with granular's pair style, `granular analyze` measures it. Prints one
# table: LAMMPS's I, P, mu_eq7 (total stress over sigma_yy), mu_eq5, the energy balance's
# residual and Z beside granular's at the same point (its sweep under sigma_yy = 1), granular's
# mu_eq7 interpolated to LAMMPS's measured I (linear in log I), and LAMMPS's mu_eq7 less that in
# standard errors of the difference.
#
# Usage: benches/peers/lammps/mu_of_i.sh [I ...]   (default 0.05 0.1 0.3 0.5 1.0; N=10000,
# RANKS=2, STRAIN=2, BLOCKS=10). Needs granular-core/capi/lammps/setup.sh's LAMMPS and plugin.
set -euo pipefail
cd "$(dirname "$0")/../../.."
points=("$@")
[ ${#points[@]} -gt 0 ] || points=(0.05 0.1 0.3 0.5 1.0)
n=${N:-10000}
ranks=${RANKS:-2}
strain=${STRAIN:-2}
blocks=${BLOCKS:-10}
[ -f target/lammps/env ] || bash granular-core/capi/lammps/setup.sh > /dev/null
# shellcheck disable=SC1091
source target/lammps/env
cargo build --release --bin granular > /dev/null 2>&1
bin=$PWD/target/release/granular
work=${WORK:-$(mktemp -d)}
sweep=verification/results/paper/sweep.csv
# The DS1 row of the committed sweep at each I: its solid fraction is the one held.
column() { head -1 "$sweep" | tr ',' '\n' | grep -nx "$1" | cut -d: -f1; }
ci=$(column inertial_number); cphi=$(column solid_fraction)
printf '| I | phi (held) | LAMMPS I | P | mu_eq7 | mu_eq5 | residual | Z | granular mu_eq7 | mu_eq5 | residual | Z | granular mu_eq7 at LAMMPS I | difference / error | wall s |\n'
printf '|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n'
for i in "${points[@]}"; do
    row=$(awk -F, -v i="$i" -v ci="$ci" '$1 == "ds1" { d = $ci - i; if (d < 0) d = -d; if (d < 0.01 * i) print }' "$sweep" | head -1)
    [ -n "$row" ] || { echo "no DS1 point at I = $i in $sweep" >&2; exit 1; }
    field() { echo "$row" | cut -d, -f"$1"; }
    phi=$(field "$cphi")
    dir="$work/i$i"
    rm -rf "$dir"
    mkdir -p "$dir"
    cat > "$dir.toml" <<SCENE
preset = "ds1"
boundary = "lees-edwards-constant-volume"
particles = $n
inertial = $i
strain = $strain
blocks = $blocks

[cell]
pressure = 1.0
solid_fraction = $phi
SCENE
    "$bin" export-lammps "$dir.toml" --out "$dir" > /dev/null
    start=$(date +%s)
    (cd "$dir" && mpirun --allow-run-as-root --oversubscribe -np "$ranks" "$LAMMPS_BIN" -in in.lammps \
        -var plugin "$GRANULAR_LAMMPS_PLUGIN" -log log.lammps -screen none)
    seconds=$(( $(date +%s) - start ))
    "$bin" analyze "$dir" --json > "$dir/analyzed.json"
    python3 - "$dir/analyzed.json" "$sweep" "$i" "$phi" "$seconds" <<'PY'
import csv, json, math, sys
s = json.load(open(sys.argv[1]))
rows = sorted((r for r in csv.DictReader(open(sys.argv[2])) if r["preset"] == "ds1"),
              key=lambda r: float(r["inertial_number"]))
i, phi, seconds = sys.argv[3:]
# granular's mu_eq7 at LAMMPS's measured I: linear in log I between the sweep's two points
# around it (and their errors likewise).
x = math.log(s["inertial_number"])
at = lambda r: math.log(float(r["inertial_number"]))
k = max(1, min(len(rows) - 1, next((k for k, r in enumerate(rows) if at(r) > x), len(rows) - 1)))
a, b = rows[k - 1], rows[k]
w = (x - at(a)) / (at(b) - at(a))
mix = lambda key: (1 - w) * float(a[key]) + w * float(b[key])
mu, mue = mix("mu_eq7_total"), mix("mu_eq7_total_err")
near = min(rows, key=lambda r: abs(float(r["inertial_number"]) - float(i)))
d = (s["mu_eq7_total"] - mu) / math.hypot(s["mu_eq7_total_err"], mue)
print(f"| {i} | {float(phi):.4f} | {s['inertial_number']:.4f} +- {s['inertial_number_err']:.4f} "
      f"| {s['pressure']:.3f} | {s['mu_eq7_total']:.4f} +- {s['mu_eq7_total_err']:.4f} "
      f"| {s['mu_eq5']:.4f} +- {s['mu_eq5_err']:.4f} | {s['energy_residual_fraction']:.4f} "
      f"| {s['coordination']:.3f} | {float(near['mu_eq7_total']):.4f} +- {float(near['mu_eq7_total_err']):.4f} "
      f"| {float(near['mu_eq5']):.4f} | {float(near['energy_residual_fraction']):.4f} "
      f"| {float(near['coordination']):.3f} | {mu:.4f} +- {mue:.4f} | {d:+.2f} | {seconds} |")
PY
done
