#!/usr/bin/env bash
# Installs everything tsph needs on Debian 12, idempotently:
#   1. Debian packages (libraries, plotting);
#   2. Kokkos 3.4.1 with the Serial and OpenMP backends, built from Debian's own Trilinos source
#      package (Debian's binary libtrilinos-kokkos-dev is Serial-only).
# A second run on a set-up machine changes nothing and returns in well under two seconds.
# Kokkos is installed into a cache prefix outside the build tree, keyed by version and options:
#   ${TSPH_CACHE:-$HOME/.cache/tsph}/kokkos-3.4.1-serial-openmp
set -euo pipefail

KOKKOS_VERSION=3.4.1
TRILINOS_SRC_VERSION=13.2.0-4
CACHE=${TSPH_CACHE:-$HOME/.cache/tsph}
PREFIX=$CACHE/kokkos-$KOKKOS_VERSION-serial-openmp
PKGS=(build-essential cmake ninja-build pkg-config libeigen3-dev libcgal-dev libgmp-dev libmpfr-dev
      libgtest-dev libgmock-dev libbenchmark-dev libtomlplusplus-dev libcli11-dev nlohmann-json3-dev
      zlib1g-dev libmuparser-dev python3-matplotlib python3-numpy python3-vtk9 dpkg-dev
      clang libclang-rt-dev  # clang + libFuzzer runtime: tests/fuzz (the fuzz.scene ctest)
      python3-dev pybind11-dev)  # the Python module (python/)
# Position-independent code: the static Kokkos is linked into the Python module, a shared object.
# The marker .complete records these options, so an install built with others (before PIC: an
# empty marker) is rebuilt.
OPTIONS=(-DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_STANDARD=17 -DKokkos_ENABLE_SERIAL=ON
         -DKokkos_ENABLE_OPENMP=ON -DKokkos_ENABLE_TESTS=OFF -DKokkos_ENABLE_EXAMPLES=OFF
         -DBUILD_SHARED_LIBS=OFF -DCMAKE_POSITION_INDEPENDENT_CODE=ON)
stamp="kokkos $KOKKOS_VERSION; options ${OPTIONS[*]}"

log() { printf 'tsph setup: %s\n' "$*" >&2; }
as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
apt_updated=0
if [ ${#missing[@]} -gt 0 ]; then
  log "installing Debian packages: ${missing[*]}"
  as_root apt-get update -qq
  apt_updated=1
  DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

if [ -f "$PREFIX/.complete" ] && [ "$(cat "$PREFIX/.complete")" = "$stamp" ]; then exit 0; fi

# --- Kokkos from Debian's trilinos source package -------------------------------------------
work=$CACHE/src
mkdir -p "$work"
if ! ls "$work"/trilinos_*.orig.tar.* >/dev/null 2>&1; then
  # Derive a deb-src entry from the machine's own Debian source (no host name is written here).
  if [ -f /etc/apt/sources.list.d/debian.sources ]; then
    if ! grep -q '^Types:.*deb-src' /etc/apt/sources.list.d/*.sources 2>/dev/null; then
      sed 's/^Types: deb$/Types: deb-src/' /etc/apt/sources.list.d/debian.sources |
        as_root tee /etc/apt/sources.list.d/tsph-debian-src.sources >/dev/null
      apt_updated=0
    fi
  elif [ -f /etc/apt/sources.list ]; then
    if ! grep -q '^deb-src' /etc/apt/sources.list /etc/apt/sources.list.d/*.list 2>/dev/null; then
      sed -n 's/^deb \(.*\)$/deb-src \1/p' /etc/apt/sources.list |
        as_root tee /etc/apt/sources.list.d/tsph-debian-src.list >/dev/null
      apt_updated=0
    fi
  fi
  [ "$apt_updated" -eq 1 ] || as_root apt-get update -qq
  log "downloading Debian's trilinos=$TRILINOS_SRC_VERSION source package"
  (cd "$work" && apt-get source --download-only -qq "trilinos=$TRILINOS_SRC_VERSION")
fi
tarball=$(ls "$work"/trilinos_*.orig.tar.* | head -n 1)
src=$work/kokkos-$KOKKOS_VERSION
if [ ! -f "$src/CMakeLists.txt" ]; then
  log "extracting packages/kokkos from $(basename "$tarball")"
  rm -rf "$src" "$work/extract" && mkdir -p "$work/extract"
  tar -xf "$tarball" -C "$work/extract" --wildcards '*/packages/kokkos/*'
  mv "$work"/extract/*/packages/kokkos "$src"
  rm -rf "$work/extract"
fi
grep -q 'set(Kokkos_VERSION_MINOR 4)' "$src/CMakeLists.txt" ||
  { log "error: $src is not Kokkos 3.4"; exit 1; }

log "building Kokkos $KOKKOS_VERSION (Serial + OpenMP) into $PREFIX"
bld=$work/kokkos-build-serial-openmp
rm -rf "$bld"
cmake -S "$src" -B "$bld" -G Ninja -DCMAKE_INSTALL_PREFIX="$PREFIX" "${OPTIONS[@]}" >/dev/null
cmake --build "$bld" >/dev/null
rm -rf "$PREFIX"  # no file of an install with other options stays behind
cmake --install "$bld" >/dev/null
rm -rf "$bld"
printf '%s\n' "$stamp" >"$PREFIX/.complete"
log "Kokkos installed in $PREFIX"
