#!/usr/bin/env bash
# ThreadSanitizer over the threaded kernels (forest training and inference, carving, mean
# shift, the pipeline). Built with clang and LLVM's OpenMP (Debian: clang, libomp-dev): with
# GCC's libgomp, TSan cannot see the runtime's synchronisation and reports every
# main-thread/worker pair. ignore_noninstrumented_modules hides the runtime's own internals.
#
#   bash tools/tsan.sh [gtest filter]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${TSAN_BUILD:-build/tsan}
FILTER=${1:-'VoxelPredict*:ForestTrain*:Forest*:Predict*:Carve*:MeanShift*:LimbRepair*:SkeletonPipeline*:Pipeline*:PixelPredict*:ThreadLimits*'}
CC=clang CXX=clang++ cmake -S . -B "$BUILD" -G Ninja -DBUILD_TESTING=ON -DVOXMOCAP_BUILD_PYTHON=OFF \
  -DCMAKE_BUILD_TYPE=Release -DVOXMOCAP_SANITIZE=thread
cmake --build "$BUILD"
export TSAN_OPTIONS="ignore_noninstrumented_modules=1:halt_on_error=1:second_deadlock_stack=1"
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-4}  # more threads than cores: more interleavings
export VOXMOCAP_TEST_REDUCED=1
status=0
for exe in forest carve joints pipeline; do
  echo "tsan: ${exe}_test --gtest_filter=$FILTER"
  "$BUILD/tests/cpp/${exe}_test" --gtest_filter="$FILTER" --gtest_brief=1 || status=1
done
[ $status -eq 0 ] && echo "tsan: clean" || echo "tsan: FAILED"
exit $status
