#!/usr/bin/env bash
# Throughput of the plugin's rgran/hertz/history against LAMMPS's own gran/hertz/history on the
# same run: the state `granular export-lammps` writes (DS1, steady shear at I = 0.1, constant
# volume), S steps, on 1 and 2 MPI ranks, in the LAMMPS that setup.sh built. Prints one table.
#
# Usage: granular-core/capi/lammps/throughput.sh [N ...]   (default 4000; STEPS=2000)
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
printf '| N | ranks | gran/hertz/history | rgran/hertz/history (plugin) | plugin / built-in | mu_contact built-in / plugin |\n'
printf '|---|---|---|---|---|---|\n'
for n in "${sizes[@]}"; do
    dir="$work/n$n"
    target/release/granular export-lammps --particles "$n" --steps "$steps" --out "$dir" > /dev/null
    sed -e "s|^pair_style gran/|plugin load $GRANULAR_LAMMPS_PLUGIN\npair_style rgran/|" \
        "$dir/in.lammps" > "$dir/in.plugin"
    for ranks in 1 2; do
        launch=("$LAMMPS_BIN")
        [ "$ranks" = 1 ] || launch=(mpirun --allow-run-as-root --oversubscribe -np "$ranks" "$LAMMPS_BIN")
        (cd "$dir" && "${launch[@]}" -in in.lammps -log none > "builtin.$ranks.txt")
        (cd "$dir" && "${launch[@]}" -in in.plugin -log none > "plugin.$ranks.txt")
        python3 - "$n" "$steps" "$ranks" "$dir" <<'PY'
import re, sys
n, steps, ranks, d = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3], sys.argv[4]
def read(name):
    text = open(f"{d}/{name}.{ranks}.txt").read()
    loop = float(re.search(r"Loop time of ([0-9.eE+-]+)", text).group(1))
    mu = float(re.search(r"granular-compare mu_contact (\S+)", text).group(1))
    return n * steps / loop, mu
b, mb = read("builtin")
p, mp = read("plugin")
print(f"| {n} | {ranks} | {b:.3e} | {p:.3e} | {p/b:.2f} | {mb:.4f} / {mp:.4f} |")
PY
    done
done
rm -rf "$work"
