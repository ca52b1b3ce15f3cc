#!/bin/sh
# ctest install.find_package: installs the build into a fresh prefix, builds
# tests/install_consumer against it with find_package(tsph) and runs it.
#   run.sh BUILD_DIR SOURCE_DIR WORK_DIR
set -eu
build=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
cmake --install "$build" --prefix "$work/prefix" >"$work/install.log"
test -x "$work/prefix/bin/tsph-engine"
test -f "$work/prefix/include/tsph/backend.hpp"
cmake -S "$src/tests/install_consumer" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$work/prefix" >"$work/configure.log"
cmake --build "$work/build" >"$work/build.log"
out=$("$work/build/consumer" --kokkos-threads=1)
echo "$out"
echo "$out" | grep -qx "steps 20"
"$work/prefix/bin/tsph-engine" check "$src/cases/shock_bar.toml"
# The Python module, where this build has one, imports from its install folder.
for m in "$work"/prefix/lib*/python3*/site-packages/tsph*.so; do
  [ -e "$m" ] || continue
  PYTHONPATH=$(dirname "$m") /usr/bin/python3 -c 'import tsph; print("python module", tsph.__version__)'
done
