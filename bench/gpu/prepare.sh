#!/usr/bin/env bash
# Run HERE (the development machine, which has network), before a GPU session:
#   bash bench/gpu/prepare.sh
# The GPU machine has no network and none of our Debian dependencies, so everything its build
# needs travels with the working tree in .gpu/ (git-ignored through .git/info/exclude, about
# 30 MB): Debian 12's .deb files of the header libraries and their runtime libraries (unpacked
# there with dpkg -x into a private sysroot, never into /), and the Kokkos 3.4.1 source that
# cmake/setup-deps.sh extracted from Debian's trilinos source package. The device call then names
# `.gpu` in carry:  run(command="bash bench/gpu/run.sh", carry=[".gpu"], timeout_s=600)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cache=${TSPH_CACHE:-$HOME/.cache/tsph}
dst=$root/.gpu
bash "$root/cmake/setup-deps.sh"
rm -rf "$dst" && mkdir -p "$dst/debs"
grep -qx '/.gpu/' "$root/.git/info/exclude" 2>/dev/null || echo '/.gpu/' >>"$root/.git/info/exclude"
(cd "$dst/debs" && apt-get download -q \
  libeigen3-dev libcgal-dev libboost1.74-dev libgmp-dev libgmp10 libgmpxx4ldbl libmpfr-dev \
  libmpfr6 libgtest-dev libbenchmark-dev libbenchmark1debian libtomlplusplus-dev \
  libtomlplusplus3 libcli11-dev nlohmann-json3-dev libmuparser-dev libmuparser2v5)
cp -a "$cache/src/kokkos-3.4.1" "$dst/kokkos-src"
du -sh "$dst"
