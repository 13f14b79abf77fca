#!/usr/bin/env bash
# Installs what bccvdb needs from Debian's archive (only what is missing), then configures and
# builds into build/. Idempotent and quick when everything is already there.
#   BCCVDB_BUILD_DIR   build folder (default: build)
#   BCCVDB_CMAKE_ARGS  extra CMake arguments (e.g. -DBCCVDB_WERROR=ON)
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(cmake ninja-build g++ pkg-config
    libopenvdb-dev libboost-iostreams-dev libtbb-dev libblosc-dev
    libgtest-dev libbenchmark-dev
    libembree-dev libpng-dev libfreetype-dev fonts-dejavu-core
    # vdb_bcc_mpi (many processes, issue 14) and its tests under mpirun.
    libopenmpi-dev openmpi-bin
    libopenvdb-tools python3-openvdb python3-numpy python3-matplotlib
    # The Python module (python/) for Debian's python3, and its tests: pytest, and scikit-image's
    # marching_cubes as a reference (with SciPy about 120 MB, the largest of these).
    python3-dev pybind11-dev python3-pybind11 python3-pytest python3-skimage)
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
missing=()
for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "setup: installing ${missing[*]}" >&2
    $sudo apt-get update -q
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# The MRI head of the paper's experiment, from Debian's libvolpack1-dev (VolPack's example
# brainsmall.den), into data/ (../shared/data/README.md describes the file). Checked by its
# VolPack header (format 1, 128x128x84) and the md5 of the samples; never fatal: without it the
# default job runs on the volumes it generates and says what it could not find.
obtain_brainsmall() {
    local target="data/brainsmall_128x128x84_uint8.raw" md5="0221943a5cede64115d85002e2922344"
    if [ -f "$target" ] && [ "$(md5sum < "$target" | cut -d' ' -f1)" = "$md5" ]; then return 0; fi
    local tmp
    tmp=$(mktemp -d) || return 1
    # shellcheck disable=SC2064
    trap "rm -rf '$tmp'" RETURN
    # apt-get download needs the package lists: update them once if the first try fails.
    if ! (cd "$tmp" && apt-get download -q libvolpack1-dev >/dev/null 2>&1) &&
        ! { $sudo apt-get update -q >/dev/null 2>&1 &&
            (cd "$tmp" && apt-get download -q libvolpack1-dev >/dev/null 2>&1); }; then
        echo "setup: could not download libvolpack1-dev; the default job runs without the MRI head" >&2
        return 1
    fi
    dpkg-deb -x "$tmp"/libvolpack1-dev_*.deb "$tmp/x"
    local den="$tmp/x/usr/share/doc/libvolpack1-dev/examples/brainsmall.den"
    # VolPack .den header: version (int16) at byte 0, map_len (3 x int16) at byte 50; 62 bytes.
    local header
    header=$(od -An -tu2 --endian=little -j0 -N2 "$den" | tr -s ' '; od -An -tu2 --endian=little -j50 -N6 "$den" | tr -s ' ')
    if [ "$(echo $header)" != "1 128 128 84" ]; then
        echo "setup: brainsmall.den has an unexpected header ($header); not used" >&2
        return 1
    fi
    tail -c +63 "$den" > "$tmp/brainsmall.raw"
    if [ "$(md5sum < "$tmp/brainsmall.raw" | cut -d' ' -f1)" != "$md5" ]; then
        echo "setup: brainsmall.den's samples do not have the expected md5; not used" >&2
        return 1
    fi
    mkdir -p data
    mv "$tmp/brainsmall.raw" "$target"
    echo "setup: obtained $target from Debian's libvolpack1-dev" >&2
}
obtain_brainsmall || true

build="${BCCVDB_BUILD_DIR:-build}"
# shellcheck disable=SC2086
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release ${BCCVDB_CMAKE_ARGS:-} >/dev/null
cmake --build "$build" -j "$(nproc)"
