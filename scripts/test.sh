#!/usr/bin/env bash
# Builds spinvar and runs the whole test suite: Release, then the tests again under ASan+UBSan,
# then the parallel tests under ThreadSanitizer.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
# Ninja for a new build folder (it compiles a target's sources while the libraries it links are
# still being linked); an existing folder keeps the generator it was made with.
gen() { [ -f "$1/CMakeCache.txt" ] || echo "-G Ninja"; }
jobs=$(nproc)
cmake -S . -B build $(gen build) -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$jobs"
# The fuzzer's full 100000 inputs run under the sanitizers below; a fifth of them here.
SPINVAR_FUZZ_INPUTS="${SPINVAR_FUZZ_INPUTS:-20000}" ctest --test-dir build --output-on-failure -j"$jobs"
if [ "${SPINVAR_SKIP_SANITIZE:-0}" != "1" ]; then
  cmake -S . -B build-asan $(gen build-asan) -DCMAKE_BUILD_TYPE=Debug -DSPINVAR_SANITIZE=ON \
    -DSPINVAR_BUILD_BENCHMARKS=OFF >/dev/null
  cmake --build build-asan -j"$jobs"
  ASAN_OPTIONS=detect_leaks=1 ctest --test-dir build-asan --output-on-failure -j"$jobs"
  # The [parallel] cases, and a deliberate race that must be reported (tests/CMakeLists.txt).
  cmake -S . -B build-tsan $(gen build-tsan) -DCMAKE_BUILD_TYPE=Debug -DSPINVAR_TSAN=ON \
    -DSPINVAR_BUILD_BENCHMARKS=OFF >/dev/null
  cmake --build build-tsan -j"$jobs" --target spinvar_tests
  ctest --test-dir build-tsan --output-on-failure -j"$jobs"
fi
