#!/usr/bin/env bash
# The run folder's contract (docs/run_folder.md) and the command line around it, end to end:
#   cli_run_folder.sh TSPH_ENGINE SOURCE_DIR
# output folders (reuse, --overwrite, the lock, refused scenes leave them as they were), scenes
# read once (stdin, FIFOs with and without a writer), signals (SIGTERM, SIGINT: checkpoint,
# summary "interrupted", 143/130, resumed to the same bits), resume (what it accepts, extending
# a run, the checkpoint cadence kept, the rate), damaged checkpoints (refused, never a crash),
# and energy.csv's bits on 1 and 2 threads. Prints one line per check and
# "N passed, M failed" last; exits 1 on any failure.
set -uo pipefail
engine=$1
src=$2
if [ ! -x "$engine" ] || [ ! -f "$src/cases/shock_bar.toml" ]; then
  echo "usage: $0 TSPH_ENGINE SOURCE_DIR" >&2
  exit 2
fi
tmp=$(mktemp -d) || exit 2
trap 'kill $(jobs -p) 2>/dev/null; rm -rf "$tmp"' EXIT
export OMP_PROC_BIND=false
edit() { /usr/bin/python3 "$src/tests/checkpoint_edit.py" "$@"; }
short=$src/cases/shock_bar.toml
long=$src/cases/vibrating_bar.toml
# A run of a few seconds (signals must land mid-run): the vibrating bar, moving, 4001 particles.
long_sets=(--set 'effects=["moving-particles"]' --set particles.count=[4001] --set time.dt_s=1.0e-4
           --set time.end_s=0.9 --set output.snapshot_every=2000 --set output.probe_every=10
           --set output.energy_every=10)

passed=0
failed=0
pass() { echo "PASS: $1"; passed=$((passed + 1)); }
fail() { echo "FAIL: $1"; failed=$((failed + 1)); }
# check LABEL CONDITION...: passes when the command succeeds.
check() {
  label=$1
  shift
  if "$@"; then pass "$label"; else fail "$label"; fi
}
has() { grep -qF -- "$2" "$1"; }
# same_outputs A B FILES...: the files are byte-equal in both folders.
same_outputs() {
  a=$1 b=$2
  shift 2
  for f in "$@"; do cmp -s "$a/$f" "$b/$f" || { echo "  $f differs"; return 1; }; done
}
last_snapshot() { ls "$1/snapshots" | sort | tail -n 1; }
listing() { (cd "$1" && find . -type f -exec sha256sum {} + | sort); }
# wait_for FILE PID: until FILE exists or PID ends.
wait_for() {
  for _ in $(seq 1 3000); do
    [ -f "$1" ] && return 0
    kill -0 "$2" 2>/dev/null || return 1
    sleep 0.01
  done
  return 1
}

# ---- Output folders -------------------------------------------------------------------------
"$engine" run "$short" --out "$tmp/a" >/dev/null 2>&1
before=$(listing "$tmp/a")
"$engine" run "$short" --out "$tmp/a" >"$tmp/log" 2>&1
rc=$?
check "a reused --out is refused (exit 2, names the folder and --overwrite)" \
  test "$rc" -eq 2 -a "$(has "$tmp/log" "holds another run's files" && has "$tmp/log" --overwrite && echo y)" = y
check "the refused run leaves the folder as it was" test "$before" = "$(listing "$tmp/a")"
touch "$tmp/a/stale.txt"
"$engine" run "$short" --out "$tmp/a" --overwrite >"$tmp/log" 2>&1
check "--overwrite clears the folder and runs" \
  test $? -eq 0 -a ! -e "$tmp/a/stale.txt" -a -f "$tmp/a/summary.json"
mkdir "$tmp/empty"
"$engine" run "$short" --out "$tmp/empty" >/dev/null 2>&1
check "an empty existing folder is accepted" test -f "$tmp/empty/summary.json"
before=$(listing "$tmp/a")
"$engine" run "$short" --out "$tmp/a" --overwrite --set material.density_kg_m3=-1 >"$tmp/log" 2>&1
rc=$?
check "a refused scene with --overwrite leaves the folder untouched (exit 2)" \
  test "$rc" -eq 2 -a "$before" = "$(listing "$tmp/a")"
"$engine" run "$short" --out "$tmp/new" --set time.end_s=1e-9 >"$tmp/log" 2>&1
check "a scene refused after parsing (end_s below one step) creates no folder" \
  test $? -eq 2 -a ! -e "$tmp/new"

# Two runs into one folder at once: the second is refused while the first holds the lock.
"$engine" --threads 1 run "$long" --out "$tmp/lock" "${long_sets[@]}" >"$tmp/lock1.log" 2>&1 &
pid=$!
wait_for "$tmp/lock/snapshots.pvd" $pid  # written at step 0
"$engine" run "$short" --out "$tmp/lock" --overwrite >"$tmp/lock2.log" 2>&1
rc=$?
wait $pid
rc1=$?
check "a second run into a locked folder is refused (exit 2, 'in use'), the first completes" \
  test "$rc" -eq 2 -a "$rc1" -eq 0 -a "$(has "$tmp/lock2.log" "in use by another tsph run" && echo y)" = y
check "the first run's outputs are its own" has "$tmp/lock/summary.json" "vibrating"

# ---- The command line -----------------------------------------------------------------------
"$engine" --threads 0 run "$short" --out "$tmp/t0" >"$tmp/log" 2>&1
check "--threads 0 is refused (exit 2, names --threads)" \
  test $? -eq 2 -a "$(has "$tmp/log" --threads && echo y)" = y -a ! -e "$tmp/t0"
"$engine" run "$short" --out "$tmp/ce" --checkpoint-every -5 >"$tmp/log" 2>&1
check "--checkpoint-every -5 is refused (exit 2)" test $? -eq 2 -a ! -e "$tmp/ce"
"$engine" run --resume "$tmp/a" --out "$tmp/elsewhere" >"$tmp/log" 2>&1
check "--out with --resume is refused (exit 2)" test $? -eq 2 -a ! -e "$tmp/elsewhere"

# ---- Memory: a run that cannot fit is refused at once; an allocation that fails is named ------
plate=$src/tests/scenes/bad/layout/traction_normal_wrong_axis.toml
fix=(--set 'boundary=[]' --set allow_open_edges=true)  # the plate without its (bad) edges
"$engine" run "$plate" "${fix[@]}" --out "$tmp/huge" --set 'particles.count=[7000, 7000]' >"$tmp/log" 2>&1
check "4.9e7 particles on this machine are refused before allocating (exit 2, the bytes asked for)" \
  test $? -eq 2 -a "$(has "$tmp/log" "'particles.count': asks for 4.9e+07 real particles, which need about" && echo y)" = y -a ! -e "$tmp/huge"
if ldd "$engine" | grep -q libasan; then
  echo "SKIP: out of memory under ulimit -v (AddressSanitizer reserves more address space)"
else
  (ulimit -v 1500000; exec "$engine" --threads 1 run "$plate" "${fix[@]}" --out "$tmp/oom" \
    --set 'particles.count=[3001, 301]') >"$tmp/log" 2>&1
  rc=$?
  check "an allocation that fails (ulimit -v 1.5 GB) is a clear message, exit 1" \
    test "$rc" -eq 1 -a "$(has "$tmp/log" "out of memory (" && has "$tmp/log" "asks for 903301 real particles" && echo y)" = y
fi

# ---- Scenes read once: FIFOs and stdin ------------------------------------------------------
mkfifo "$tmp/fifo"
(sleep 0.5; cat "$short" >"$tmp/fifo") &
timeout 60 "$engine" run "$tmp/fifo" --out "$tmp/fifo_out" >"$tmp/log" 2>&1
check "a scene from a FIFO with a writer runs" test $? -eq 0 -a -f "$tmp/fifo_out/summary.json"
rm "$tmp/fifo"
mkfifo "$tmp/fifo"
timeout 60 "$engine" run "$tmp/fifo" --out "$tmp/fifo_none" >"$tmp/log" 2>&1
check "a FIFO that no writer opens is refused after the wait (exit 2, no hang)" \
  test $? -eq 2 -a "$(has "$tmp/log" "no writer opened" && echo y)" = y -a ! -e "$tmp/fifo_none"

# ---- Signals and stdin: the run stops after its step, checkpoints, resumes to the same bits --
"$engine" --threads 2 run "$long" --out "$tmp/ref" "${long_sets[@]}" >/dev/null 2>&1
for sig in TERM INT; do
  want=$([ $sig = TERM ] && echo 143 || echo 130)
  dir=$tmp/sig_$sig
  # The scene arrives on stdin: the checkpoint must hold its text, not the empty read-back.
  "$engine" --threads 2 run /dev/stdin --out "$dir" --checkpoint-every 1000 "${long_sets[@]}" \
    <"$long" >"$tmp/sig.log" 2>&1 &
  pid=$!
  wait_for "$dir/checkpoint.bin" $pid
  sleep 0.3
  kill -$sig $pid
  wait $pid
  rc=$?
  check "SIG$sig: exit $want, status \"interrupted\" in summary.json, said on stderr" \
    test "$rc" -eq "$want" -a "$(has "$dir/summary.json" '"interrupted"' && has "$tmp/sig.log" "SIG$sig" && echo y)" = y
  "$engine" --threads 1 run --resume "$dir" >"$tmp/resume.log" 2>&1
  check "SIG$sig: the folder resumes (scene from stdin) and equals the uninterrupted run" \
    same_outputs "$tmp/ref" "$dir" probes.csv energy.csv snapshots.pvd "snapshots/$(last_snapshot "$tmp/ref")"
done

# ---- Resume: what it accepts ----------------------------------------------------------------
"$engine" run "$long" --out "$tmp/r" --checkpoint-every 1000 "${long_sets[@]}" \
  --set time.end_s=0.45 >/dev/null 2>&1
before=$(listing "$tmp/r")
"$engine" run --resume "$tmp/r" --set time.courant=0.5 >"$tmp/log" 2>&1
check "a resume with another --set is refused (exit 2, names time.end_s), folder unchanged" \
  test $? -eq 2 -a "$(has "$tmp/log" "only time.end_s" && echo y)" = y -a "$before" = "$(listing "$tmp/r")"
"$engine" run --resume "$tmp/r" --set time.end_s=0.1 >"$tmp/log" 2>&1
check "a resume that ends before the checkpoint is refused (exit 2)" \
  test $? -eq 2 -a "$before" = "$(listing "$tmp/r")"
"$engine" run --resume "$tmp/r" --set time.end_s=0.9 >"$tmp/log" 2>&1
check "--set time.end_s on --resume extends the run, byte for byte the longer run" \
  same_outputs "$tmp/ref" "$tmp/r" probes.csv energy.csv snapshots.pvd "snapshots/$(last_snapshot "$tmp/ref")"
check "the extended run leaves no snapshot of the shorter run's end" \
  test "$(ls "$tmp/r/snapshots")" = "$(ls "$tmp/ref/snapshots")"
steps=$(sed -n 's/.*resumed at step \([0-9]*\).*/\1/p' "$tmp/log")
rate=$(sed -n 's/.*"particle_steps_per_s": *\([0-9.e+]*\).*/\1/p' "$tmp/r/summary.json")
wall=$(sed -n 's/.*"wall_s": *\([0-9.e+-]*\).*/\1/p' "$tmp/r/summary.json")
check "the rate counts this process's steps (4001 × (9000 − $steps) / wall)" \
  awk -v r="$rate" -v w="$wall" -v s="$steps" 'BEGIN { e = 4001 * (9000 - s) / w; exit !(r > 0.99 * e && r < 1.01 * e) }'
# The extension (from step 4000 to 9000) was resumed without --checkpoint-every: it kept the
# cadence of 1000 steps, so its last checkpoint is at step 8000.
"$engine" run --resume "$tmp/r" >"$tmp/log" 2>&1
check "a resume keeps the checkpoint cadence it was started with (the next resumes at step 8000)" \
  has "$tmp/log" "resumed at step 8000 "
# An edited scene file: the resume warns and continues the stored scene.
cp "$short" "$tmp/scene.toml"
"$engine" run "$tmp/scene.toml" --out "$tmp/edited" --checkpoint-every 100 >/dev/null 2>&1
rm "$tmp/edited/summary.json"
echo "# edited" >>"$tmp/scene.toml"
"$engine" run --resume "$tmp/edited" >"$tmp/log" 2>&1
check "a resume after the scene file changed warns and continues the stored scene" \
  test $? -eq 0 -a "$(has "$tmp/log" "has changed since the run started" && echo y)" = y

# ---- Damaged checkpoints: refused with what failed, never a crash ---------------------------
"$engine" run "$short" --out "$tmp/ck" --checkpoint-every 100 >/dev/null 2>&1
cp "$tmp/ck/checkpoint.bin" "$tmp/good.bin"
damaged() {  # damaged LABEL EXPECT: resume must exit 2 and print EXPECT
  timeout 60 "$engine" run --resume "$tmp/ck" >"$tmp/log" 2>&1
  rc=$?
  if [ $rc -eq 2 ] && has "$tmp/log" "$2"; then pass "damaged checkpoint: $1"; else
    fail "damaged checkpoint: $1 (exit $rc: $(head -c 300 "$tmp/log"))"; fi
  cp "$tmp/good.bin" "$tmp/ck/checkpoint.bin"
}
size=$(stat -c %s "$tmp/good.bin")
for at in 30 $((size / 2)) $((size - 10)); do
  printf '\x5a' | dd of="$tmp/ck/checkpoint.bin" bs=1 seek=$at conv=notrunc status=none
  damaged "a byte changed at $at of $size" "CRC-32"
done
head -c $((size - 100)) "$tmp/good.bin" >"$tmp/ck/checkpoint.bin"
damaged "truncated" "truncated or appended"
printf '\x01' | dd of="$tmp/ck/checkpoint.bin" bs=1 seek=8 conv=notrunc status=none
damaged "another format version" "format version 1"
edit "$tmp/ck/checkpoint.bin" int virtual.cells 7 100000
damaged "a cell index out of range" "names real particle 100000"
edit "$tmp/ck/checkpoint.bin" int solver.step 0 -3
damaged "a negative step" "solver.step is negative"
edit "$tmp/ck/checkpoint.bin" int solver.step 0 150
damaged "a step that does not match the time" "is not step 150"
edit "$tmp/ck/checkpoint.bin" real real.position_x 5 nan
damaged "a position that is not finite" "real.position_x[5] is not finite"
edit "$tmp/ck/checkpoint.bin" real series.energy 3 1.0
"$engine" run --resume "$tmp/ck" >"$tmp/log" 2>&1
check "a consistent edit behind a valid checksum resumes (the checks are not a blanket refusal)" test $? -eq 0
cp "$tmp/good.bin" "$tmp/ck/checkpoint.bin"
touch "$tmp/ck/checkpoint.bin.tmp.12345"
"$engine" run --resume "$tmp/ck" >"$tmp/log" 2>&1
check "a killed write's temporary file is removed on the next start" \
  test $? -eq 0 -a ! -e "$tmp/ck/checkpoint.bin.tmp.12345"

# ---- Global sums in a fixed order: energy.csv is the same bits on 1 and 2 threads -----------
plate=(--set time.end_s=0.05 --set output.energy_every=1 --set particles.count=[81,9])
"$engine" --threads 1 run "$src/cases/stability/cantilever.toml" --out "$tmp/e1" "${plate[@]}" >/dev/null 2>&1
"$engine" --threads 2 run "$src/cases/stability/cantilever.toml" --out "$tmp/e2" "${plate[@]}" >/dev/null 2>&1
check "energy.csv is the same bits on 1 and 2 threads (729 particles, moving)" \
  same_outputs "$tmp/e1" "$tmp/e2" energy.csv probes.csv

# ---- The energy guard's stop, raised from the command line ------------------------------------
# The plane wave at ν = 0.45 gains energy it is not given: stopped by default (exit 3), and run to
# the end with a warning when --energy-gain-stop is raised (a study following the mode).
nu=(--set material.poisson_ratio=0.45)
"$engine" run "$src/cases/stability/plane_wave.toml" --out "$tmp/g1" "${nu[@]}" >/dev/null 2>&1
check "a run that creates energy is stopped (exit 3, 'runaway energy')" \
  test $? -eq 3 -a -n "$(grep -l 'runaway energy' "$tmp/g1/summary.json")"
"$engine" run --energy-gain-stop 9 "$src/cases/stability/plane_wave.toml" --out "$tmp/g2" "${nu[@]}" \
  >/dev/null 2>&1
check "--energy-gain-stop 9 lets it finish, warned ('energy gain at step')" \
  test $? -eq 0 -a -n "$(grep -l 'energy gain at step' "$tmp/g2/summary.json")"
"$engine" run --energy-gain-stop 0 "$src/cases/stability/plane_wave.toml" --out "$tmp/g3" \
  >"$tmp/log" 2>&1
check "--energy-gain-stop 0 is refused (exit 2), no folder" test $? -ne 0 -a ! -e "$tmp/g3"

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
