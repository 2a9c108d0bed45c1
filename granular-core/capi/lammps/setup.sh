#!/usr/bin/env bash
# Builds the LAMMPS that the granular plugin is built and tested against, from the package
# registries alone: Debian's source package of lammps (stable 29 Sep 2021 update 2, the same
# version as the binary package), configured with CMake for GRANULAR, PLUGIN, OPENMP and MPI
# (Debian's openmpi), then the plugin itself against that tree.
#
#   granular-core/capi/lammps/setup.sh [WORK]      (WORK defaults to target/lammps)
#
# Leaves WORK/build/lmp (LAMMPS with PLUGIN), WORK/rgranplugin.so (our pair styles) and
# WORK/env (read by the tests: LAMMPS_BIN, LAMMPS_LIBRARY_PATH, GRANULAR_LAMMPS_PLUGIN). About
# 80 MB of source. Run as root (apt-get), or with the packages present.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
work="$(realpath -m "${1:-$root/target/lammps}")"
mkdir -p "$work"
jobs="${JOBS:-$(nproc)}"

need=()
for pkg in cmake g++ make openmpi-bin libopenmpi-dev dpkg-dev; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed' || need+=("$pkg")
done
if ((${#need[@]})); then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null
fi

# The machine's own mirror and suite, as deb-src, in a private sources file.
src="$work/src"
if ! ls -d "$src"/lammps-*/src > /dev/null 2>&1; then
    apt_dir="$work/apt"
    mkdir -p "$apt_dir/lists/partial" "$src"
    mirror="$(grep -hoE '^URIs: *[^ ]+' /etc/apt/sources.list.d/*.sources 2>/dev/null | head -1 | awk '{print $2}')"
    suite="$(grep -hoE '^Suites: *[^ ]+' /etc/apt/sources.list.d/*.sources 2>/dev/null | head -1 | awk '{print $2}')"
    if [ -z "$mirror" ]; then
        read -r _ mirror suite _ < <(grep -E '^deb ' /etc/apt/sources.list | head -1)
    fi
    echo "deb-src $mirror $suite main" > "$apt_dir/sources.list"
    opts=(-o "Dir::Etc::SourceList=$apt_dir/sources.list" -o "Dir::Etc::SourceParts=/dev/null"
          -o "Dir::State::Lists=$apt_dir/lists")
    apt-get "${opts[@]}" update -qq
    (cd "$src" && apt-get "${opts[@]}" source -qq lammps)
fi
tree="$(ls -d "$src"/lammps-*/ | head -1)"
tree="${tree%/}"

build="$work/build"
if [ ! -x "$build/lmp" ]; then
    cmake -S "$tree/cmake" -B "$build" -DCMAKE_BUILD_TYPE=Release \
        -DBUILD_MPI=on -DBUILD_OMP=on -DBUILD_SHARED_LIBS=on -DLAMMPS_EXCEPTIONS=on \
        -DPKG_GRANULAR=on -DPKG_PLUGIN=on -DPKG_OPENMP=on \
        -DWITH_JPEG=off -DWITH_PNG=off -DWITH_GZIP=off -DWITH_FFMPEG=off \
        > "$work/cmake.log"
    cmake --build "$build" -j "$jobs" > "$work/build.log"
fi

# Our pair styles, against the tree's headers, resolving LAMMPS's symbols from liblammps.so.
cargo build --release -p granular-capi --manifest-path "$root/Cargo.toml"
mpicxx -O2 -std=c++11 -fPIC -shared -DLAMMPS_SMALLBIG \
    -I "$tree/src" -I "$tree/src/GRANULAR" -I "$root/granular-core/capi/include" \
    "$here/pair_rgran.cpp" "$here/rgranplugin.cpp" \
    "$root/target/release/libgranular_capi.a" -lpthread -ldl -lm \
    -o "$work/rgranplugin.so"

cat > "$work/env" <<ENV
LAMMPS_BIN=$build/lmp
LAMMPS_LIBRARY_PATH=$build
GRANULAR_LAMMPS_PLUGIN=$work/rgranplugin.so
ENV
echo "LAMMPS: $build/lmp; plugin: $work/rgranplugin.so; environment: $work/env"
