#!/bin/sh
# Fuzzes the scene parser and validator (tests/fuzz/fuzz_scene.cpp) with libFuzzer:
#   tests/fuzz/run.sh [SECONDS [libFuzzer options...]]
# SECONDS defaults to 600; the fuzz.scene ctest runs it for TSPH_FUZZ_SECONDS (30).
# FUZZ_SCENE=path uses that binary (the ctest passes its own); otherwise the binary is built in
# build/fuzz (clang++ with libFuzzer: Debian's clang and libclang-rt-dev, cmake/setup-deps.sh).
# Seeds: cases/**/*.toml, the bad-scene corpus, and good cases followed by a NUL byte and --set
# overrides (the target's input format). New inputs accumulate in FUZZ_WORK (default
# build/fuzz/work), so a later run continues where this one stopped. A crash, a sanitizer
# report, an input taking over 10 s or 2 GB fails the run and is written to
# FUZZ_WORK/crash-* (timeout-*, oom-*); replay one with `FUZZ_SCENE_BINARY FILE`.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
seconds=${1:-600}
[ $# -gt 0 ] && shift
work=${FUZZ_WORK:-$root/build/fuzz/work}
. "$here/fuzz_binary.sh"
bin=$(fuzz_binary fuzz_scene "${FUZZ_SCENE:-}") || exit 2

mkdir -p "$work/corpus" "$work/seeds"
cp "$root"/tests/scenes/bad/*.toml "$root"/tests/scenes/bad/layout/*.toml "$work/seeds/"
find "$root/cases" -name '*.toml' -exec cp {} "$work/seeds/" \;
n=0
for set in 'time.courant=0.5' 'particles.count=[401]
kernel.support_ratio=2.4' 'precision="float"
effects=["moving-particles"]' 'kernel.fi="paper"
time.dt_s=1e-5' 'output.probe_every=0
boundary=1'; do
  n=$((n + 1))
  { cat "$root/cases/shock_bar.toml"; printf '\000%s' "$set"; } >"$work/seeds/set_$n"
done

echo "fuzz_scene: $seconds s, corpus $work/corpus" >&2
exec "$bin" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=16384 \
  -print_final_stats=1 -dict="$here/scene.dict" -artifact_prefix="$work/" "$@" \
  "$work/corpus" "$work/seeds"
