#!/usr/bin/env bash
# DS1's mu(I) on LAMMPS against granular's own 10,000-grain sweep (issue 43, item 4): for each
# point of verification/results/paper/sweep.csv named here, a scene of N DS1 grains held at that
# point's solid fraction (Lees-Edwards at constant volume: the export cannot hold sigma_yy, see
# docs/embedding.md) and sheared at its rate; `granular export-lammps SCENE` prepares it, LAMMPS
# runs it on RANKS ranks with granular's pair style, `granular analyze` measures it. Prints one
# table: LAMMPS's I, P, mu_eq7 (total stress over sigma_yy), mu_eq5, Z beside granular's at the
# same point (its sweep under sigma_yy = 1), and the difference in standard errors.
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
# The DS1 row of the committed sweep nearest each I: I, phi, and the values compared.
column() { head -1 "$sweep" | tr ',' '\n' | grep -nx "$1" | cut -d: -f1; }
ci=$(column inertial_number); cphi=$(column solid_fraction); cmu=$(column mu_eq7_total)
cmue=$(column mu_eq7_total_err); c5=$(column mu_eq5); c5e=$(column mu_eq5_err); cz=$(column coordination)
printf '| I | phi (held) | LAMMPS I | P | mu_eq7 | mu_eq5 | Z | granular mu_eq7 | mu_eq5 | Z | mu_eq7 difference / error | wall s |\n'
printf '|---|---|---|---|---|---|---|---|---|---|---|---|\n'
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
    python3 - "$dir/analyzed.json" "$i" "$phi" "$(field "$cmu")" "$(field "$cmue")" "$(field "$c5")" "$(field "$c5e")" "$(field "$cz")" "$seconds" <<'PY'
import json, math, sys
s = json.load(open(sys.argv[1]))
i, phi, mu, mue, m5, m5e, z, seconds = sys.argv[2:]
mu, mue = float(mu), float(mue)
d = (s["mu_eq7_total"] - mu) / math.hypot(s["mu_eq7_total_err"], mue)
print(f"| {i} | {float(phi):.4f} | {s['inertial_number']:.4f} +- {s['inertial_number_err']:.4f} "
      f"| {s['pressure']:.3f} | {s['mu_eq7_total']:.4f} +- {s['mu_eq7_total_err']:.4f} "
      f"| {s['mu_eq5']:.4f} +- {s['mu_eq5_err']:.4f} | {s['coordination']:.3f} "
      f"| {mu:.4f} +- {mue:.4f} | {float(m5):.4f} +- {float(m5e):.4f} | {float(z):.3f} | {d:+.2f} | {seconds} |")
PY
done
