#!/usr/bin/env bash
# The C++ tests under AddressSanitizer + UndefinedBehaviorSanitizer (GCC): any report fails
# the run. VOXMOCAP_TEST_REDUCED=1 gives the slowest tests sizes chosen for the sanitizer
# (tests/cpp/test_sizes.h), so that the stage takes minutes, not an hour.
#
#   bash tools/sanitize.sh
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${SANITIZE_BUILD:-build/asan}
start=$(date +%s)
cmake -S . -B "$BUILD" -G Ninja -DBUILD_TESTING=ON -DVOXMOCAP_BUILD_PYTHON=OFF -DCMAKE_BUILD_TYPE=Release \
  -DVOXMOCAP_SANITIZE=address,undefined
cmake --build "$BUILD"
built=$(date +%s)
export ASAN_OPTIONS=detect_leaks=1:detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export VOXMOCAP_TEST_REDUCED=1
ctest --test-dir "$BUILD" --output-on-failure -j2 --timeout 900
end=$(date +%s)
echo "sanitize: clean (build $((built - start)) s, tests $((end - built)) s)"
