#!/usr/bin/env bash
# Resume with a weighted virtual set (virtual.cocircular = "both": Mesh::weight, checkpointed as
# virtual.weight):   checkpoint_weighted.sh TSPH_ENGINE CASES_DIR
# Runs the crack half model with both lattice diagonals and --checkpoint-every, then resumes a
# copy of its output from the last checkpoint (mid-run) and requires the resumed run's outputs
# (sif.csv, energy.csv, the .pvd index and the last snapshot) to equal the first run's byte for
# byte. Without the weights restored the virtual volumes would double on resume and every field
# after it would differ.
set -uo pipefail
engine=$1
scene=$2/stability/crack_half_10tc.toml
tmp=$(mktemp -d) || exit 2
trap 'rm -rf "$tmp"' EXIT INT TERM
sets=(--set 'virtual.cocircular="both"' --set output.snapshot_every=200)
"$engine" --threads 2 run "$scene" --out "$tmp/a" --checkpoint-every 150 "${sets[@]}" \
  >"$tmp/a.log" 2>&1 || { echo "FAIL: the first run failed"; cat "$tmp/a.log"; exit 1; }
grep -q "32000 virtual" "$tmp/a.log" ||
  { echo "FAIL: not the both-diagonals virtual set"; cat "$tmp/a.log"; exit 1; }
cp -r "$tmp/a" "$tmp/b"
rm "$tmp/b/summary.json"
"$engine" --threads 2 run --resume "$tmp/b" >"$tmp/b.log" 2>&1 ||
  { echo "FAIL: the resumed run failed"; cat "$tmp/b.log"; exit 1; }
grep -q "resumed at step 300 " "$tmp/b.log" ||
  { echo "FAIL: did not resume at step 300"; cat "$tmp/b.log"; exit 1; }
status=0
last=$(ls "$tmp/a/snapshots" | sort | tail -n 1)
for f in sif.csv energy.csv snapshots.pvd "snapshots/$last"; do
  cmp -s "$tmp/a/$f" "$tmp/b/$f" || { echo "FAIL: $f differs after the resume"; status=1; }
done
[ $status = 0 ] && echo "PASS: resumed at step 300, outputs equal bit for bit ($last)"
exit $status
