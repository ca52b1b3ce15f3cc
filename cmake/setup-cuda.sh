#!/usr/bin/env bash
# Builds Kokkos 3.4.1 with the CUDA backend (plus Serial), idempotently, for the `cuda` preset:
#   ${TSPH_CACHE:-$HOME/.cache/tsph}/kokkos-3.4.1-cuda
# It reuses the Kokkos source that cmake/setup-deps.sh extracted from Debian's trilinos source
# package, copies it to a separate tree ($CACHE/src/kokkos-3.4.1-cuda13), applies our patches
# (cmake/kokkos-*.patch, explained in cmake/README.md) there and builds with that tree's
# bin/nvcc_wrapper as the C++ compiler. Needs CUDA's nvcc (PATH, $CUDA_HOME/bin or
# /usr/local/cuda/bin), not a GPU: nothing built here is run.
# A second run changes nothing and returns in well under two seconds; the marker file records the
# patches' checksums and the options, so a changed patch or option rebuilds.
# The build log is kept in $CACHE/src/kokkos-3.4.1-cuda-build.log (its tail is printed on failure).
set -euo pipefail

KOKKOS_VERSION=3.4.1
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
CACHE=${TSPH_CACHE:-$HOME/.cache/tsph}
PREFIX=$CACHE/kokkos-$KOKKOS_VERSION-cuda
work=$CACHE/src
src=$work/kokkos-$KOKKOS_VERSION
patched=$work/kokkos-$KOKKOS_VERSION-cuda13
bld=$work/kokkos-build-cuda
buildlog=$work/kokkos-$KOKKOS_VERSION-cuda-build.log
OPTIONS=(-DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_STANDARD=17 -DCMAKE_CXX_EXTENSIONS=OFF
         -DKokkos_ENABLE_CUDA=ON -DKokkos_ENABLE_SERIAL=ON -DKokkos_ARCH_AMPERE80=ON
         -DKokkos_ENABLE_CUDA_LAMBDA=ON -DKokkos_ENABLE_CUDA_CONSTEXPR=ON
         -DKokkos_ENABLE_TESTS=OFF -DKokkos_ENABLE_EXAMPLES=OFF -DBUILD_SHARED_LIBS=OFF)
# CUDA_LAMBDA: KOKKOS_LAMBDA device lambdas (nvcc --extended-lambda). CUDA_CONSTEXPR: Kokkos adds
# --expt-relaxed-constexpr to everything that uses it, so device code may call constexpr host
# functions (tsph::voigt_index, ComponentField<Dim>::index, ...).

log() { printf 'tsph setup-cuda: %s\n' "$*" >&2; }

patches=("$here"/kokkos-*.patch)
stamp="kokkos $KOKKOS_VERSION; options ${OPTIONS[*]}; patches $(cat "${patches[@]}" | sha256sum | cut -d' ' -f1)"
if [ -f "$PREFIX/.complete" ] && [ "$(cat "$PREFIX/.complete")" = "$stamp" ]; then exit 0; fi

# --- nvcc ------------------------------------------------------------------------------------
if ! command -v nvcc >/dev/null 2>&1; then
  for d in ${CUDA_HOME:+"$CUDA_HOME/bin"} /usr/local/cuda/bin; do
    if [ -x "$d/nvcc" ]; then export PATH="$d:$PATH"; break; fi
  done
fi
command -v nvcc >/dev/null 2>&1 ||
  { log "error: no nvcc (looked in PATH, \$CUDA_HOME/bin, /usr/local/cuda/bin)"; exit 1; }

# --- the Kokkos source (cmake/setup-deps.sh downloads and extracts it) ------------------------
if [ ! -f "$src/CMakeLists.txt" ]; then
  log "no Kokkos source in $src: running cmake/setup-deps.sh"
  bash "$here/setup-deps.sh"
fi
if [ ! -f "$src/CMakeLists.txt" ] && ls "$work"/trilinos_*.orig.tar.* >/dev/null 2>&1; then
  # setup-deps.sh only extracts when it builds its own Kokkos; extract the same way here.
  tarball=$(ls "$work"/trilinos_*.orig.tar.* | head -n 1)
  log "extracting packages/kokkos from $(basename "$tarball")"
  rm -rf "$src" "$work/extract-cuda" && mkdir -p "$work/extract-cuda"
  tar -xf "$tarball" -C "$work/extract-cuda" --wildcards '*/packages/kokkos/*'
  mv "$work"/extract-cuda/*/packages/kokkos "$src"
  rm -rf "$work/extract-cuda"
fi
[ -f "$src/CMakeLists.txt" ] ||
  { log "error: no Kokkos source in $src (remove $CACHE/kokkos-$KOKKOS_VERSION-serial-openmp and rerun cmake/setup-deps.sh)"; exit 1; }
grep -q 'set(Kokkos_VERSION_MINOR 4)' "$src/CMakeLists.txt" ||
  { log "error: $src is not Kokkos 3.4"; exit 1; }

# --- patched copy -----------------------------------------------------------------------------
log "copying $src to $patched and applying ${patches[*]##*/}"
rm -rf "$patched"
cp -a "$src" "$patched"
for p in "${patches[@]}"; do
  patch -d "$patched" -p1 --forward --batch --quiet < "$p" ||
    { log "error: $p does not apply to $src"; exit 1; }
done

# --- build and install --------------------------------------------------------------------------
log "building Kokkos $KOKKOS_VERSION (Cuda sm_80 + Serial) into $PREFIX (log: $buildlog)"
rm -rf "$bld" "$PREFIX"
if ! {
  cmake -S "$patched" -B "$bld" -G Ninja -DCMAKE_CXX_COMPILER="$patched/bin/nvcc_wrapper" \
    -DCMAKE_INSTALL_PREFIX="$PREFIX" "${OPTIONS[@]}" &&
  cmake --build "$bld" -j "${TSPH_JOBS:-$(nproc)}" &&
  cmake --install "$bld"
} >"$buildlog" 2>&1; then
  tail -n 60 "$buildlog" >&2
  log "error: the Kokkos CUDA build failed; full log in $buildlog"
  exit 1
fi
rm -rf "$bld"
printf '%s\n' "$stamp" >"$PREFIX/.complete"
log "Kokkos (Cuda) installed in $PREFIX"
