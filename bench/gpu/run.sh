#!/usr/bin/env bash
# Run ON THE GPU MACHINE (no network), after bench/gpu/prepare.sh here; one call does it all:
#   device run: command "bash bench/gpu/run.sh", carry [".gpu"], timeout_s 600
# 1. unpacks .gpu/debs into a private sysroot (/tmp/tsph-sysroot; dpkg -x, nothing in /);
# 2. builds Kokkos 3.4.1 CUDA (cmake/setup-cuda.sh with our patches; sm_80 + PTX, which the
#    driver JIT-compiles for Hopper) from .gpu/kokkos-src;
# 3. builds unit_solver and bench_step against it (TSPH_BACKEND=Cuda);
# 4. runs the reference-vs-parallel tests on CUDA (tests/test_solver.cpp: every field within 1e-12
#    of the serial reference on Kokkos::Cuda, beside Serial/OpenMP);
# 5. runs the 2D step benchmark at N = 10^6 and 10^7 real particles (double and float, fixed
#    particles, full step and the two Taylor steps) and prints a short table last.
# Everything it prints is also written under $OUT (the device tool brings those files back).
set -uo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
out=${OUT:-$root/out/gpu}
mkdir -p "$out"
exec > >(tee "$out/run.log") 2>&1
cd "$root"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader || true
sys=/tmp/tsph-sysroot
mkdir -p "$sys"
for d in .gpu/debs/*.deb; do dpkg -x "$d" "$sys"; done
export TSPH_CACHE=/tmp/tsph-cache
mkdir -p "$TSPH_CACHE/src"
rm -rf "$TSPH_CACHE/src/kokkos-3.4.1" && cp -a .gpu/kokkos-src "$TSPH_CACHE/src/kokkos-3.4.1"
export TSPH_JOBS=$(nproc)
SECONDS=0
bash cmake/setup-cuda.sh || { echo "Kokkos CUDA build failed"; exit 1; }
echo "kokkos: ${SECONDS} s"
export LD_LIBRARY_PATH=$sys/usr/lib/x86_64-linux-gnu${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}
cmake -S . -B build/gpu -G Ninja -DCMAKE_BUILD_TYPE=Release -DTSPH_BACKEND=Cuda \
  -DCMAKE_PREFIX_PATH="$sys/usr;$sys/usr/lib/x86_64-linux-gnu/cmake" -DBOOST_ROOT="$sys/usr" \
  -DBoost_NO_SYSTEM_PATHS=ON >"$out/configure.log" 2>&1 || { tail -40 "$out/configure.log"; exit 1; }
cmake --build build/gpu -j "$(nproc)" --target unit_solver bench_step >"$out/build.log" 2>&1 ||
  { tail -60 "$out/build.log"; exit 1; }
echo "build: ${SECONDS} s"
./build/gpu/tests/unit_solver --gtest_brief=1 2>&1 | tail -20
TSPH_BENCH_LARGE=1 ./build/gpu/bench/bench_step \
  --benchmark_filter='Step2D/(double|float)/fixed/(full_step|step1|step2)/N:(1000000|10000000)/' \
  --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
  --benchmark_out="$out/bench_step.json" --benchmark_out_format=json >/dev/null 2>"$out/bench.err" ||
  { tail -30 "$out/bench.err"; exit 1; }
python3 - "$out/bench_step.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
print(d["context"].get("host_name", ""), "|", "bench_step on the GPU, medians of 3")
print(f"{'benchmark':60s} {'p-steps/s':>12s} {'GB/s':>8s} {'GFLOP/s':>8s}")
for b in d["benchmarks"]:
    if b.get("aggregate_name") != "median":
        continue
    print(f"{b['run_name']:60s} {b['particle_steps_per_s']:12.3e} {b['GB_per_s']:8.1f} "
          f"{b['GFLOP_per_s']:8.1f}")
PY
