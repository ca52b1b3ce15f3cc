#!/bin/sh
# Fuzzes the checkpoint reader (tests/fuzz/fuzz_checkpoint.cpp) with libFuzzer:
#   tests/fuzz/run_checkpoint.sh [SECONDS [libFuzzer options...]]
# SECONDS defaults to 600; the fuzz.checkpoint ctest runs it for TSPH_FUZZ_SECONDS (30).
# FUZZ_CHECKPOINT=path uses that binary (the ctest passes its own); otherwise it is built in
# build/fuzz. Seeds: real checkpoints of a 1D and a 2D case, written by TSPH_ENGINE (default
# build/openmp/engine/tsph-engine), each as a whole file (first byte 0) and as a payload the
# target wraps in a valid header and checksum (first byte 1). Findings go to FUZZ_WORK
# (default build/fuzz/work_checkpoint) as crash-*; replay with `FUZZ_CHECKPOINT_BINARY FILE`.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
seconds=${1:-600}
[ $# -gt 0 ] && shift
work=${FUZZ_WORK:-$root/build/fuzz/work_checkpoint}
engine=${TSPH_ENGINE:-$root/build/openmp/engine/tsph-engine}
. "$here/fuzz_binary.sh"
bin=$(fuzz_binary fuzz_checkpoint "${FUZZ_CHECKPOINT:-}") || exit 2

mkdir -p "$work/corpus" "$work/seeds"
n=0
for run in cases/shock_bar.toml:2e-3 tests/scenes/cantilever_micro.toml:2e-5; do
  n=$((n + 1))
  scene=${run%%:*}
  out=$work/run_$n
  rm -rf "$out"
  "$engine" run "$root/$scene" --out "$out" --checkpoint-every 20 --set "time.end_s=${run##*:}" \
    --set 'output.progress=false' >/dev/null 2>&1 || true
  [ -f "$out/checkpoint.bin" ] || continue
  { printf '\000'; cat "$out/checkpoint.bin"; } >"$work/seeds/file_$n"
  # The payload: bytes 20 .. size-4 (after magic, version and length; before the CRC).
  size=$(wc -c <"$out/checkpoint.bin")
  { printf '\001'; tail -c +21 "$out/checkpoint.bin" | head -c $((size - 24)); } >"$work/seeds/payload_$n"
done

echo "fuzz_checkpoint: $seconds s, corpus $work/corpus" >&2
exec "$bin" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
  -print_final_stats=1 -artifact_prefix="$work/" "$@" "$work/corpus" "$work/seeds"
