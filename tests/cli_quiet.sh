#!/bin/sh
# A run's stderr in a log (not a terminal) with OMP_PROC_BIND unset: no Kokkos OpenMP warning,
# no carriage return, every line the engine's own ("tsph: ..."), no progress line for a run
# shorter than the progress interval.
#   cli_quiet.sh TSPH_ENGINE CASES_DIR
engine=$1
cases=$2
tmp=$(mktemp -d) || exit 2
trap 'rm -rf "$tmp"' EXIT INT TERM
env -u OMP_PROC_BIND "$engine" run "$cases/shock_bar.toml" --out "$tmp/run" >"$tmp/out" 2>"$tmp/err"
rc=$?
fail=0
[ "$rc" -eq 0 ] || { echo "FAIL: exit status $rc: $(head -c 300 "$tmp/err")"; fail=1; }
if grep -q "OMP_PROC_BIND" "$tmp/err"; then echo "FAIL: the OpenMP warning: $(head -c 300 "$tmp/err")"; fail=1; fi
if LC_ALL=C grep -q "$(printf '\r')" "$tmp/err"; then echo "FAIL: a carriage return in a log"; fail=1; fi
if grep -qv '^tsph: ' "$tmp/err"; then
  echo "FAIL: a line that is not the engine's: $(grep -v '^tsph: ' "$tmp/err" | head -c 300)"
  fail=1
fi
if grep -q '^tsph: step ' "$tmp/err"; then echo "FAIL: a progress line in a short run"; fail=1; fi
[ "$fail" -eq 0 ] && echo "cli_quiet: ok ($(wc -l <"$tmp/err") lines, all the engine's)"
exit "$fail"
