#!/bin/sh
# The command line against hostile input:
#   cli_bad_scenes.sh TSPH_ENGINE SOURCE_TESTS_DIR
# 1. The bad-scene corpus tests/scenes/bad/*.toml (rejected by the parser) and
#    tests/scenes/bad/layout/*.toml (rejected where boundary groups meet the particle layout).
# 2. Generated input that does not belong in a text file: binary garbage, NUL bytes, invalid
#    UTF-8, multi-megabyte strings and keys, terminal escape codes, /dev/zero, a directory.
# 3. Bad --set overrides on a good case.
# Each must make `tsph-engine run ...` exit with status 2 within 60 s (no crash, no hang), print
# the `# expect:` substring and name the file (or "--set") on stderr, keep stderr under 4 kB
# with no raw control bytes (a message quotes at most 80 bytes of user text), and leave no
# output directory behind (a run that fails validation writes nothing). The good cases must pass
# `check`. Prints a one-line summary; exits 1 on any failure.
engine=$1
tests=$2
if [ ! -x "$engine" ] || [ ! -d "$tests/scenes/bad" ]; then
  echo "usage: $0 TSPH_ENGINE SOURCE_TESTS_DIR" >&2
  exit 2
fi
tmp=$(mktemp -d) || exit 2
trap 'rm -rf "$tmp"' EXIT INT TERM
export OMP_PROC_BIND=false  # quiets Kokkos' OpenMP warning, which is not ours to bound
good=$tests/../cases/shock_bar.toml

passed=0
failed=0
fail() {
  echo "FAIL: $1" >&2
  failed=$((failed + 1))
}

# expect_rejected LABEL NAMED EXPECT ARGS...: runs `engine run ARGS --out DIR`; NAMED must
# appear on stderr (the file, or "--set"), and EXPECT too.
expect_rejected() {
  label=$1 named=$2 expect=$3
  shift 3
  out="$tmp/x"
  rm -rf "$out"
  timeout 60 "$engine" run "$@" --out "$out" >"$tmp/stdout" 2>"$tmp/stderr"
  rc=$?
  ok=1
  if [ "$rc" -ne 2 ]; then
    fail "$label: exit status $rc, expected 2 (124: hang, 134/139: crash)"
    ok=0
  fi
  if ! grep -qF -- "$named" "$tmp/stderr"; then
    fail "$label: stderr does not name $named: $(head -c 300 "$tmp/stderr")"
    ok=0
  fi
  if ! grep -qF -- "$expect" "$tmp/stderr"; then
    fail "$label: stderr lacks '$expect': $(head -c 300 "$tmp/stderr")"
    ok=0
  fi
  bytes=$(wc -c <"$tmp/stderr")
  if [ "$bytes" -gt 4096 ]; then
    fail "$label: $bytes bytes on stderr (a message must stay short)"
    ok=0
  fi
  if LC_ALL=C tr -d '\n\t' <"$tmp/stderr" | LC_ALL=C grep -q '[[:cntrl:]]'; then
    fail "$label: raw control bytes on stderr"
    ok=0
  fi
  if [ -e "$out" ]; then
    fail "$label: the failed run created $out"
    ok=0
  fi
  # `check` validates what `run` validates before its first step: the same refusal.
  timeout 60 "$engine" check "$@" >"$tmp/stdout" 2>"$tmp/stderr"
  rc=$?
  if [ "$rc" -ne 2 ] || ! grep -qF -- "$expect" "$tmp/stderr"; then
    fail "$label: check: exit status $rc, expected 2 with '$expect': $(head -c 300 "$tmp/stderr")"
    ok=0
  fi
  [ "$ok" -eq 1 ] && passed=$((passed + 1))
}

# 1. The corpus.
for scene in "$tests"/scenes/bad/*.toml "$tests"/scenes/bad/layout/*.toml; do
  expect=$(sed -n '1s/^# expect: //p' "$scene")
  if [ -z "$expect" ]; then
    fail "$scene: first line is not '# expect: <substring>'"
    continue
  fi
  expect_rejected "$scene" "$scene" "$expect" "$scene"
done

# 2. Generated input. bytes N...: the bytes with these decimal values.
bytes() {
  for b in "$@"; do printf "\\$(printf '%03o' "$b")"; done
}
g=$tmp/gen
mkdir -p "$g"
{ echo "# every byte value"; bytes $(seq 0 255); } >"$g/garbage.toml"
expect_rejected garbage "$g/garbage.toml" "TOML syntax error" "$g/garbage.toml"

{ printf 'title = "bad'; bytes 0; printf ' bar"\n'; sed -n '/^\[material\]/,$p' "$good"; } >"$g/nul.toml"
expect_rejected nul "$g/nul.toml" "TOML syntax error" "$g/nul.toml"

{ printf 'title = "'; bytes 255 254 192 128; printf '"\n'; sed -n '/^\[material\]/,$p' "$good"; } \
  >"$g/utf8.toml"
expect_rejected invalid-utf8 "$g/utf8.toml" "TOML syntax error" "$g/utf8.toml"

# A 4 MB string where a model name belongs, and a 1 MB key: the message quotes 80 bytes.
{
  sed -n '1,/^\[material\]/p' "$good"
  printf 'model = "'; head -c 4000000 /dev/zero | tr '\0' 'b'; echo '"'
  sed -n '/^\[material\]/,$p' "$good" | sed '1d; /^model = /d'
} >"$g/long_string.toml"
expect_rejected long-string "$g/long_string.toml" "(4000000 bytes)" "$g/long_string.toml"
{ head -c 1000000 /dev/zero | tr '\0' 'k'; echo " = 1"; sed -n '/^\[material\]/,$p' "$good"; } \
  >"$g/long_key.toml"
expect_rejected long-key "$g/long_key.toml" "(1000000 bytes)': unknown key" "$g/long_key.toml"

# Terminal escape codes in a string: quoted as \x1b, never written raw.
sed 's/^model = .*/model = "\\u001b[2J\\u001b[31mbar"/' "$good" >"$g/escapes.toml"
expect_rejected escapes "$g/escapes.toml" '"\x1b[2J\x1b[31mbar"' "$g/escapes.toml"

# 1e5 dotted key parts (overflowed toml++'s stack: SIGSEGV) and a 1e5-deep array.
{ printf 'a'; head -c 100000 /dev/zero | tr '\0' '.' | sed 's/\./.a/g'; echo " = 1"; } >"$g/deep_key.toml"
expect_rejected deep-key "$g/deep_key.toml" "dotted parts" "$g/deep_key.toml"
{ printf 'a = '; head -c 100000 /dev/zero | tr '\0' '['; head -c 100000 /dev/zero | tr '\0' ']'; echo; } \
  >"$g/deep_array.toml"
expect_rejected deep-array "$g/deep_array.toml" "nested value depth" "$g/deep_array.toml"

# A zero-width space inside a key: the message shows it as \u{200b}, not as an invisible byte.
sed 's/^model = /"mod\xe2\x80\x8bel" = /' "$good" >"$g/zero_width.toml"
expect_rejected zero-width "$g/zero_width.toml" "'material.mod\u{200b}el': unknown key" "$g/zero_width.toml"

expect_rejected dev-zero /dev/zero "longer than the 16 MiB" /dev/zero
mkdir -p "$g/dir.toml"
expect_rejected directory "$g/dir.toml" "cannot read the scene file" "$g/dir.toml"
expect_rejected missing "$g/missing.toml" "cannot open the scene file" "$g/missing.toml"

# 3. Bad overrides.
expect_rejected set-count-float --set "'particles.count[0]': must be an integer" "$good" \
  --set 'particles.count=[1e12]'
expect_rejected set-nan --set "must be a finite number, got nan" "$good" --set 'time.end_s=nan'
expect_rejected set-steps "$good" "time steps" "$good" --set 'time.courant=1e-300'
expect_rejected set-deep-key --set "dotted parts" "$good" --set 'a.b.c.d.e.f.g.h.i.j.k.l.m.n.o.p.q=1'
expect_rejected set-two-values --set "expected a single TOML value" "$good" --set 'title="x"
y=1'
expect_rejected set-unknown --set "unknown key" "$good" --set 'kernel.support=2'

# The bad traction-normal plate with the right normal is a good scene: the check is not a
# blanket refusal of axis normals.
sed '0,/^traction_normal = \[1, 0\]$/s//traction_normal = [0, -1]/' \
  "$tests/scenes/bad/layout/traction_normal_wrong_axis.toml" >"$g/plate_right_normal.toml"
for scene in "$tests"/../cases/*.toml "$tests"/../cases/stability/*.toml "$tests"/scenes/*.toml \
  "$g/plate_right_normal.toml"; do
  if "$engine" check "$scene" >"$tmp/stdout" 2>"$tmp/stderr"; then
    passed=$((passed + 1))
  else
    fail "$scene: 'check' failed: $(head -c 300 "$tmp/stderr")"
  fi
done

echo "cli_bad_scenes: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
