#!/usr/bin/env bash
# Runs every scene of cases/, cases/stability/ and tests/scenes/ with two engine binaries and
# compares their outputs file by file: the check that a restructuring changed no result.
#   bench/same_outputs.sh OLD_BINARY NEW_BINARY [OUT_DIR]
# Long scenes run shortened (END below). summary.json is compared without wall_s and
# particle_steps_per_s. Prints one line per differing file; exit status 1 if any differs.
set -uo pipefail
old=$1 new=$2 out=${3:-$(mktemp -d)}
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
declare -A END=([cases/stability/cantilever.toml]=0.5 [cases/stability/crack_half_10tc.toml]=4e-4
  [cases/stability/crack_model_f_10tc.toml]=4e-4 [cases/stability/spinning_disk.toml]=0.15
  [cases/stability/vibrating_bar_long.toml]=14.142135623730951
  [tests/scenes/cantilever_axis_pairs.toml]=0.5 [tests/scenes/cantilever_outward_corners.toml]=0.5)
export OMP_PROC_BIND=false
rm -rf "$out/old" "$out/new"  # a run refuses a folder that exists: stale outputs would be compared
mkdir -p "$out/old" "$out/new"
bad=0
cd "$root"
for s in cases/*.toml cases/stability/*.toml tests/scenes/*.toml; do
  n=$(echo "${s%.toml}" | tr '/' '_')
  set_end=()
  [ -n "${END[$s]:-}" ] && set_end=(--set "time.end_s=${END[$s]}")
  for b in old new; do
    bin=$old; [ $b = new ] && bin=$new
    timeout 600 "$bin" --threads 1 run "$s" --out "$out/$b/$n" "${set_end[@]}" >"$out/$b/$n.log" 2>&1 ||
      true  # a refused or failed run still leaves its outputs to compare
  done
  [ "$(cd "$out/old/$n" 2>/dev/null && find . -type f | sort)" = \
    "$(cd "$out/new/$n" 2>/dev/null && find . -type f | sort)" ] || { echo "files differ: $n"; bad=1; }
  for f in $(cd "$out/old/$n" 2>/dev/null && find . -type f | sort); do
    if [ "$(basename "$f")" = summary.json ]; then
      cmp -s <(grep -v '"wall_s"\|"particle_steps_per_s"' "$out/old/$n/$f") \
        <(grep -v '"wall_s"\|"particle_steps_per_s"' "$out/new/$n/$f") || { echo "differs: $n/$f"; bad=1; }
    else
      cmp -s "$out/old/$n/$f" "$out/new/$n/$f" || { echo "differs: $n/$f"; bad=1; }
    fi
  done
done
echo "same_outputs: $([ $bad = 0 ] && echo identical || echo DIFFERENT) ($out)"
exit $bad
