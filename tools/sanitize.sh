#!/usr/bin/env bash
# The C++ tests under AddressSanitizer + UndefinedBehaviorSanitizer (GCC): any report fails
# the run. VOXMOCAP_TEST_REDUCED=1 gives the slowest tests sizes chosen for the sanitizer
# (tests/cpp/test_sizes.h), so that the stage takes minutes, not an hour, and
# VOXMOCAP_TEST_TIME_SCALE stretches the real-time tests' pacing to the instrumented build's
# speed. Leaks of OpenNI2's own drivers are suppressed (tools/lsan_openni2.supp), nothing else.
#
#   bash tools/sanitize.sh
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${SANITIZE_BUILD:-build/asan}
start=$(date +%s)
cmake -S . -B "$BUILD" -G Ninja -DBUILD_TESTING=ON -DVOXMOCAP_BUILD_PYTHON=OFF -DCMAKE_BUILD_TYPE=Release \
  -DVOXMOCAP_SANITIZE=address,undefined
cmake --build "$BUILD" --parallel 2
built=$(date +%s)
ASAN=detect_leaks=1:detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export VOXMOCAP_TEST_REDUCED=1
# The real-time tests (sensors at their pace, the live loop) run 4 times slower in wall-clock
# time, with every timeout 4 times longer: the instrumented pipeline is several times slower
# than the optimised one (tests/cpp/test_sizes.h).
export VOXMOCAP_TEST_TIME_SCALE=4
ASAN_OPTIONS=$ASAN ctest --test-dir "$BUILD" --output-on-failure -j2 --timeout 900 -LE openni2
# The OpenNI2 tests with full malloc stacks, so that the leaks of OpenNI2's own drivers can be
# told from ours and suppressed (tools/lsan_openni2.supp says which and why); only these,
# because full stacks make every allocation several times dearer.
ASAN_OPTIONS=$ASAN:fast_unwind_on_malloc=0 LSAN_OPTIONS=suppressions=$PWD/tools/lsan_openni2.supp \
  ctest --test-dir "$BUILD" --output-on-failure --timeout 900 -L openni2
end=$(date +%s)
echo "sanitize: clean (build $((built - start)) s, tests $((end - built)) s)"
