#!/usr/bin/env bash
# Throughput of the plugin's rgran/hertz/history against LAMMPS's own gran/hertz/history on the
# same run: the state `granular export-lammps` writes (DS1, steady shear at I = 0.1, constant
# volume), S steps, on 1 and 2 MPI ranks, in the LAMMPS that setup.sh built. Prints one table.
#
# The plugin runs twice, each pass one call of granular_lammps_compute (the native entry):
# booking the ledger (its default) and with `ledger no` (forces only, as the built-in style; the
# contacts in SIMD lanes). Each of the three runs REPEATS times (default 3), interleaved; the
# table gives medians.
#
# Usage: granular-core/capi/lammps/throughput.sh [N ...]   (default 4000; STEPS=2000, REPEATS=3)
set -euo pipefail
root="$(cd "$(dirname "$0")/../../.." && pwd)"
cd "$root"
env_file="${GRANULAR_LAMMPS_ENV:-target/lammps/env}"
[ -f "$env_file" ] || bash granular-core/capi/lammps/setup.sh
# shellcheck disable=SC1090
source "$env_file"
export LD_LIBRARY_PATH="$LAMMPS_LIBRARY_PATH"
steps=${STEPS:-2000}
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(4000)
cargo build --release --bin granular > /dev/null 2>&1
work=$(mktemp -d)
repeats=${REPEATS:-3}
printf '| N | ranks | gran/hertz/history | rgran/hertz/history (plugin, ledger) | plugin / built-in | rgran ... ledger no | plugin / built-in | mu_contact built-in / plugin / ledger no |\n'
printf '|---|---|---|---|---|---|---|---|\n'
for n in "${sizes[@]}"; do
    dir="$work/n$n"
    target/release/granular export-lammps --particles "$n" --steps "$steps" --out "$dir" > /dev/null
    sed -e "s|^pair_style gran/|plugin load $GRANULAR_LAMMPS_PLUGIN\npair_style rgran/|" \
        "$dir/in.lammps" > "$dir/in.plugin"
    sed -e 's|^\(pair_style rgran/.*\)$|\1 ledger no|' "$dir/in.plugin" > "$dir/in.noledger"
    for ranks in 1 2; do
        launch=("$LAMMPS_BIN")
        [ "$ranks" = 1 ] || launch=(mpirun --allow-run-as-root --oversubscribe -np "$ranks" "$LAMMPS_BIN")
        # The three styles interleaved, REPEATS rounds; medians of each.
        for r in $(seq "$repeats"); do
            for style in lammps plugin noledger; do
                (cd "$dir" && "${launch[@]}" -in "in.$style" -log none > "$style.$ranks.$r.txt")
            done
        done
        python3 - "$n" "$steps" "$ranks" "$dir" "$repeats" <<'PY'
import re, statistics, sys
n, steps, ranks, d, repeats = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3], sys.argv[4], int(sys.argv[5])
def read(name):
    rates, mu = [], None
    for r in range(1, repeats + 1):
        text = open(f"{d}/{name}.{ranks}.{r}.txt").read()
        loop = float(re.search(r"Loop time of ([0-9.eE+-]+)", text).group(1))
        mu = float(re.search(r"granular-compare mu_contact (\S+)", text).group(1))
        rates.append(n * steps / loop)
    return statistics.median(rates), mu
b, mb = read("lammps")
p, mp = read("plugin")
q, mq = read("noledger")
print(f"| {n} | {ranks} | {b:.3e} | {p:.3e} | {p/b:.2f} | {q:.3e} | {q/b:.2f} | {mb:.4f} / {mp:.4f} / {mq:.4f} |")
PY
    done
done
rm -rf "$work"
