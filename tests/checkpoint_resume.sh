#!/usr/bin/env bash
# Checkpoint and resume, end to end (issue: a run never loses its work):
#   checkpoint_resume.sh TSPH_ENGINE CASES_DIR [SEED]
# 1. runs a scene uninterrupted (reference);
# 2. runs it again with --checkpoint-every, kills it with SIGKILL at a random moment after its
#    first checkpoint is complete (the random delay comes from SEED, printed, so a failure can be
#    replayed), and resumes it with --resume DIR;
# 3. requires every output of the resumed run (probes.csv, energy.csv, the final VTK snapshot, the
#    .pvd index) to equal the uninterrupted run's byte for byte, and the resumed run to have
#    really resumed (its log says "resumed at step k" with 0 < k < the total).
# The scene: the vibrating bar of cases/ with moving particles (positions, volumes and the state
# all evolve) at 4001 particles, long enough (a few seconds) that the kill lands mid-run.
set -uo pipefail
engine=$1
cases=$2
seed=${3:-$RANDOM}
if [ ! -x "$engine" ] || [ ! -f "$cases/vibrating_bar.toml" ]; then
  echo "usage: $0 TSPH_ENGINE CASES_DIR [SEED]" >&2
  exit 2
fi
tmp=$(mktemp -d) || exit 2
trap 'rm -rf "$tmp"' EXIT INT TERM
sets=(--set 'effects=["moving-particles"]' --set particles.count=[4001] --set time.dt_s=1.0e-4
      --set time.end_s=0.9 --set output.snapshot_every=2000 --set output.probe_every=10
      --set output.energy_every=10)
scene=$cases/vibrating_bar.toml
every=500

"$engine" --threads 2 run "$scene" --out "$tmp/ref" "${sets[@]}" >"$tmp/ref.log" 2>&1 ||
  { echo "FAIL: the reference run failed"; cat "$tmp/ref.log"; exit 1; }

# Kill at a random moment after the first checkpoint: tries until a kill lands mid-run (a run
# that finished before the kill proves nothing), with the delay shrinking each time.
RANDOM=$seed
echo "seed $seed"
killed=0
for attempt in 1 2 3 4 5; do
  rm -rf "$tmp/cut"
  "$engine" --threads 2 run "$scene" --out "$tmp/cut" --checkpoint-every $every "${sets[@]}" \
    >"$tmp/cut.log" 2>&1 &
  pid=$!
  for _ in $(seq 1 3000); do
    [ -f "$tmp/cut/checkpoint.bin" ] && break
    kill -0 $pid 2>/dev/null || break
    sleep 0.01
  done
  delay=$(awk -v r=$RANDOM -v a=$attempt 'BEGIN { printf "%.3f", (r / 32768.0) * 1.5 / a }')
  sleep "$delay"
  if kill -9 $pid 2>/dev/null; then
    wait $pid 2>/dev/null
    if [ ! -f "$tmp/cut/summary.json" ] && [ -f "$tmp/cut/checkpoint.bin" ]; then
      killed=1
      echo "killed after ${delay} s past the first checkpoint (attempt $attempt)"
      break
    fi
  else
    wait $pid 2>/dev/null
  fi
done
[ $killed = 1 ] || { echo "FAIL: could not kill the run mid-way in 5 attempts"; exit 1; }

"$engine" --threads 2 run --resume "$tmp/cut" >"$tmp/resume.log" 2>&1 ||
  { echo "FAIL: the resumed run failed"; cat "$tmp/resume.log"; exit 1; }
step=$(sed -n 's/.*resumed at step \([0-9]*\).*/\1/p' "$tmp/resume.log")
total=$(sed -n 's/.*"steps": *\([0-9]*\).*/\1/p' "$tmp/ref/summary.json")
if [ -z "$step" ] || [ "$step" -le 0 ] || [ "$step" -ge "$total" ]; then
  echo "FAIL: the resume did not start mid-run (step '$step' of $total)"
  cat "$tmp/resume.log"
  exit 1
fi
echo "resumed at step $step of $total"

status=0
last=$(ls "$tmp/ref/snapshots" | sort | tail -n 1)
for f in probes.csv energy.csv snapshots.pvd "snapshots/$last"; do
  if ! cmp -s "$tmp/ref/$f" "$tmp/cut/$f"; then
    echo "FAIL: $f differs between the uninterrupted and the resumed run"
    status=1
  fi
done
[ $status = 0 ] && echo "PASS: resumed run equals the uninterrupted run bit for bit ($last)"
exit $status
