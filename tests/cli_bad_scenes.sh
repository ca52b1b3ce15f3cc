#!/bin/sh
# The command line against the bad-scene corpus (tests/scenes/bad/*.toml):
#   cli_bad_scenes.sh TSPH_ENGINE SOURCE_TESTS_DIR
# Every bad scene must make `tsph-engine run FILE --out DIR` exit with status 2, name the file
# and the `# expect:` substring of its first line on stderr, and leave no output directory
# behind (a run that fails validation writes nothing). The two good cases must pass `check`.
# Prints a one-line summary; exits 1 on any failure.
engine=$1
tests=$2
if [ ! -x "$engine" ] || [ ! -d "$tests/scenes/bad" ]; then
  echo "usage: $0 TSPH_ENGINE SOURCE_TESTS_DIR" >&2
  exit 2
fi
tmp=$(mktemp -d) || exit 2
trap 'rm -rf "$tmp"' EXIT INT TERM

passed=0
failed=0
fail() {
  echo "FAIL: $1" >&2
  failed=$((failed + 1))
}

for scene in "$tests"/scenes/bad/*.toml; do
  expect=$(sed -n '1s/^# expect: //p' "$scene")
  if [ -z "$expect" ]; then
    fail "$scene: first line is not '# expect: <substring>'"
    continue
  fi
  out="$tmp/x"
  rm -rf "$out"
  "$engine" run "$scene" --out "$out" >"$tmp/stdout" 2>"$tmp/stderr"
  rc=$?
  ok=1
  if [ "$rc" -ne 2 ]; then
    fail "$scene: exit status $rc, expected 2"
    ok=0
  fi
  if ! grep -qF -- "$scene" "$tmp/stderr"; then
    fail "$scene: stderr does not name the file: $(head -c 300 "$tmp/stderr")"
    ok=0
  fi
  if ! grep -qF -- "$expect" "$tmp/stderr"; then
    fail "$scene: stderr lacks '$expect': $(head -c 300 "$tmp/stderr")"
    ok=0
  fi
  if [ -e "$out" ]; then
    fail "$scene: the failed run created $out"
    ok=0
  fi
  [ "$ok" -eq 1 ] && passed=$((passed + 1))
done

for scene in "$tests"/../cases/shock_bar.toml "$tests"/../cases/vibrating_bar.toml; do
  if "$engine" check "$scene" >"$tmp/stdout" 2>"$tmp/stderr"; then
    passed=$((passed + 1))
  else
    fail "$scene: 'check' failed: $(head -c 300 "$tmp/stderr")"
  fi
done

echo "cli_bad_scenes: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
