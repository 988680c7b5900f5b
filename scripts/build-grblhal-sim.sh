#!/usr/bin/env bash
# Build grblHAL's PC simulator with six axes, once, into build/grblhal-sim/grblHAL_sim.
# The firmware is a test peer (a real 6-axis controller), not part of the product:
# its sources are ../shared/external/grblhal (see SOURCE.md there). They are copied to
# build/grblhal-src, simulator-atomic.patch is applied (lost '?' polls otherwise), and
# cmake/gcc build the simulator. A binary already built is reused. Needs cmake and a C
# compiler (Debian: cmake build-essential, which scripts/ensure-debian-packages.sh installs).
# Prints the simulator's path on success.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
src=${GRBLHAL_SOURCE:-$here/../shared/external/grblhal}
build=$here/build
binary=$build/grblhal-sim/grblHAL_sim
if [ -x "$binary" ]; then echo "$binary"; exit 0; fi
[ -f "$src/SOURCE.md" ] || { echo "grblHAL sources not found at $src" >&2; exit 1; }
command -v cmake >/dev/null && command -v cc >/dev/null || {
  echo "cmake and a C compiler are needed (Debian: apt-get install cmake build-essential)" >&2; exit 1; }
rm -rf "$build/grblhal-src" "$build/grblhal-sim.tmp"
mkdir -p "$build"
cp -r "$src" "$build/grblhal-src"
chmod -R u+w "$build/grblhal-src"  # the shared sources are read-only
(cd "$build/grblhal-src" && patch -p0 -s < simulator-atomic.patch)
# The simulator's CMakeLists configures src/build_info.h.in (the -v/--version text),
# which the shared copy lacks: supply it when missing.
if [ ! -f "$build/grblhal-src/src/build_info.h.in" ]; then
  cat > "$build/grblhal-src/src/build_info.h.in" <<'INFO'
#define SIM_BUILD_TYPE "@SIM_BUILD_TYPE@"
#define SIM_C_FLAGS "@SIM_C_FLAGS@"
#define SIM_COMPILER "@CMAKE_C_COMPILER_ID@ @CMAKE_C_COMPILER_VERSION@"
#define SIM_TARGET "@CMAKE_SYSTEM_NAME@ @CMAKE_SYSTEM_PROCESSOR@"
INFO
fi
mkdir -p "$build/grblhal-sim.tmp"
(cd "$build/grblhal-sim.tmp" &&
 cmake "$build/grblhal-src" -DCMAKE_C_FLAGS="-DN_AXIS=6" >build.log 2>&1 &&
 make -j2 grblHAL_sim >>build.log 2>&1) || {
  echo "grblHAL simulator build failed; log: $build/grblhal-sim.tmp/build.log" >&2; exit 1; }
# The finished build replaces any earlier one in one rename: an interrupted build
# never leaves a binary that looks complete.
rm -rf "$build/grblhal-sim"
mv "$build/grblhal-sim.tmp" "$build/grblhal-sim"
echo "$binary"
