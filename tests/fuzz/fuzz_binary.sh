# Sourced by run.sh and run_checkpoint.sh: fuzz_binary TARGET GIVEN prints the fuzz binary to
# use: GIVEN when set (the ctest passes its own), else TARGET built in build/fuzz (clang++ with
# libFuzzer: Debian's clang and libclang-rt-dev, cmake/setup-deps.sh). $root is the source tree.
fuzz_binary() {
  if [ -n "$2" ]; then
    bin=$2
  else
    if [ ! -f "$root/build/fuzz/build.ninja" ]; then
      cmake -S "$root" -B "$root/build/fuzz" -G Ninja -DCMAKE_BUILD_TYPE=Release \
        -DTSPH_BUILD_BENCH=OFF >/dev/null
    fi
    cmake --build "$root/build/fuzz" --target "$1" >&2
    bin=$root/build/fuzz/tests/fuzz/$1
  fi
  [ -x "$bin" ] || { echo "$1: no fuzz binary at $bin" >&2; exit 2; }
  echo "$bin"
}
