#!/usr/bin/env bash
# Resume a crack run whose solver holds state derived from the mesh:
#   checkpoint_weighted.sh TSPH_ENGINE CASES_DIR [weighted | tip_faces | stress_increment |
#                                                 high_order]
# weighted (default): a weighted virtual set (virtual.cocircular = "both": Mesh::weight,
#   checkpointed as virtual.weight); without the weights restored the virtual volumes would
#   double on resume and every field after it would differ.
# tip_faces: [tip_faces], whose cells behind the tip are planned again from the restored mesh
#   and the initial positions.
# stress_increment: [tip_faces] and the tip filter on the stress's change over each step
#   (tip_filter.stress_increment), which keeps the stress at each step's start.
# high_order: the same filter of order 16 over R = 8Δx (tip_filter.order), whose halo of D's
#   powers is planned again on resume.
# Runs the crack half model with --checkpoint-every, then resumes a copy of its output from the
# last checkpoint (mid-run) and requires the resumed run's outputs (sif.csv, energy.csv, the .pvd
# index and the last snapshot) to equal the first run's byte for byte.
set -uo pipefail
engine=$1
scene=$2/stability/crack_half_10tc.toml
mode=${3:-weighted}
tmp=$(mktemp -d) || exit 2
trap 'rm -rf "$tmp"' EXIT INT TERM
case $mode in
  weighted) sets=(--set 'virtual.cocircular="both"' --set output.snapshot_every=200) ;;
  tip_faces) sets=(--set 'tip_faces.ahead=[1.0, 0.0]' --set output.snapshot_every=200) ;;
  stress_increment) sets=(--set 'tip_faces.ahead=[1.0, 0.0]' --set tip_filter.radius_spacings=3
    --set 'tip_filter.fields="both"' --set tip_filter.stress_increment=true
    --set output.snapshot_every=200) ;;
  high_order) sets=(--set 'tip_faces.ahead=[1.0, 0.0]' --set tip_filter.radius_spacings=8
    --set 'tip_filter.fields="both"' --set tip_filter.stress_increment=true
    --set tip_filter.order=16 --set output.snapshot_every=200) ;;
  *) echo "usage: $0 TSPH_ENGINE CASES_DIR [weighted | tip_faces | stress_increment | high_order]"
    exit 2 ;;
esac
"$engine" --threads 2 run "$scene" --out "$tmp/a" --checkpoint-every 150 "${sets[@]}" \
  >"$tmp/a.log" 2>&1 || { echo "FAIL: the first run failed"; cat "$tmp/a.log"; exit 1; }
if [ "$mode" = weighted ]; then
  grep -q "32000 virtual" "$tmp/a.log" ||
    { echo "FAIL: not the both-diagonals virtual set"; cat "$tmp/a.log"; exit 1; }
else  # the treatment was on: the mode at 10 t_c is 0.056 with tip faces, 0.041 with the
  # stress-increment filter as well, 0.030 with it at order 16, 0.118 untreated
  limit=0.08
  [ "$mode" = stress_increment ] && limit=0.05
  [ "$mode" = high_order ] && limit=0.035
  alt=$(sed -n 's/.*"tip_alt_stress_final": \([0-9.e+-]*\).*/\1/p' "$tmp/a/summary.json")
  awk -v a="$alt" -v l="$limit" 'BEGIN { exit !(a != "" && a < l) }' ||
    { echo "FAIL: $mode not in effect (tip_alt_stress_final '$alt', expected < $limit)"; exit 1; }
fi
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
