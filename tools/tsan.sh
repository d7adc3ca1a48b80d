#!/usr/bin/env bash
# ThreadSanitizer over the threaded code: the kernels (forest training and inference,
# carving, mean shift, the pipeline) and, where OpenNI2 was found, the live loop (capture,
# pipeline and writer threads with their bounded queues) and the recorders. Built with clang
# and LLVM's OpenMP (Debian: clang, libomp-dev): with GCC's libgomp, TSan cannot see the
# runtime's synchronisation and reports every main-thread/worker pair.
# ignore_noninstrumented_modules hides the runtime's internals; tools/tsan_openni2.supp
# hides OpenNI2's own library (which it says why).
#
#   bash tools/tsan.sh [gtest filter for the kernels]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${TSAN_BUILD:-build/tsan}
FILTER=${1:-'VoxelPredict*:ForestTrain*:Forest*:Predict*:Carve*:MeanShift*:LimbRepair*:SkeletonPipeline*:Pipeline*:PixelPredict*:ThreadLimits*'}
LIVE_FILTER='LiveCapture.*:JsonlFile.*:UdpPeer.*'
CAPTURE_FILTER='OniWriter.WritersOnSeveralThreadsAtOnceWriteExactFiles:Synchroniser.*:Capture.ADeviceLostAtFrameKLeavesTheOthersWhole:Capture.AStallPastTheTimeoutMarksTheSensorLostAndTheOthersGoOn'
start=$(date +%s)
# Also while building: the test discovery runs each test executable.
export TSAN_OPTIONS="ignore_noninstrumented_modules=1:halt_on_error=1:second_deadlock_stack=1:suppressions=$PWD/tools/tsan_openni2.supp"
CC=clang CXX=clang++ cmake -S . -B "$BUILD" -G Ninja -DBUILD_TESTING=ON -DVOXMOCAP_BUILD_PYTHON=OFF \
  -DCMAKE_BUILD_TYPE=Release -DVOXMOCAP_SANITIZE=thread
targets=(forest_test carve_test joints_test pipeline_test)
if ninja -C "$BUILD" -t targets all | grep -q '^live_test:'; then
  targets+=(live_test capture_test)
fi
cmake --build "$BUILD" --parallel 2 --target "${targets[@]}"
built=$(date +%s)
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-4}  # more threads than cores: more interleavings
export VOXMOCAP_TEST_REDUCED=1
# The real-time tests' pacing and timeouts stretched to the instrumented build's speed.
export VOXMOCAP_TEST_TIME_SCALE=${VOXMOCAP_TEST_TIME_SCALE:-6}
status=0
run() {
  echo "tsan: $1 --gtest_filter=$2"
  "$BUILD/tests/cpp/$1" --gtest_filter="$2" --gtest_brief=1 || status=1
}
for exe in forest carve joints pipeline; do run "${exe}_test" "$FILTER"; done
if [ -x "$BUILD/tests/cpp/live_test" ]; then
  run live_test "$LIVE_FILTER"
  run capture_test "$CAPTURE_FILTER"
fi
end=$(date +%s)
echo "tsan: build $((built - start)) s, tests $((end - built)) s"
[ $status -eq 0 ] && echo "tsan: clean" || echo "tsan: FAILED"
exit $status
