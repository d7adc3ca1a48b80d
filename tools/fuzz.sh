#!/usr/bin/env bash
# Coverage-guided fuzzing of the C++ loaders (libFuzzer, clang, ASan + UBSan): the model
# file, rig.json, the PNG depth/label loader, the .oni check and repair of recordings and
# their recording.json,
# each for SECONDS a target (default 600),
# from seed corpora written from the engine's own output (tools/fuzz_seeds.py, which needs
# voxmocap._core: tools/setup.sh). The corpora grow under $FUZZ_BUILD/corpus between runs; a
# crash, a hang (> 10 s), a leak or an allocation over the limits is saved under
# $FUZZ_BUILD/artifacts and fails the run. Prints the inputs tried per target. The Python
# loaders are fuzzed by tests/python/test_fuzz_loaders.py (hypothesis; part of the pytest
# suite), VOXMOCAP_FUZZ_EXAMPLES=N for longer runs.
#
#   bash tools/fuzz.sh [seconds a target] [target ...]     (targets: model rig png oni recording)
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_A_TARGET=${1:-600}
shift || true
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(model rig png oni recording)
BUILD=${FUZZ_BUILD:-build/fuzz}

CC=clang CXX=clang++ cmake -S . -B "$BUILD" -G Ninja -DBUILD_TESTING=OFF -DVOXMOCAP_BUILD_PYTHON=OFF \
  -DCMAKE_BUILD_TYPE=Release -DVOXMOCAP_FUZZ=ON >/dev/null
cmake --build "$BUILD" --target "${TARGETS[@]/#/fuzz_}"
seeds="$BUILD/seeds"
"${PYTHON:-python3}" tools/fuzz_seeds.py "$seeds"

export ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
mkdir -p "$BUILD/artifacts" "$BUILD/logs"
status=0
for target in "${TARGETS[@]}"; do
  corpus="$BUILD/corpus/$target"
  mkdir -p "$corpus"
  max_len=16384
  [ "$target" = png ] && max_len=65536
  [ "$target" = oni ] && max_len=65536
  log="$BUILD/logs/$target.log"
  set +e
  TMPDIR="$BUILD" "$BUILD/tests/fuzz/fuzz_$target" -max_total_time="$SECONDS_A_TARGET" -print_final_stats=1 \
    -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=1024 -max_len=$max_len \
    -artifact_prefix="$BUILD/artifacts/$target-" "$corpus" "$seeds/$target" >"$log" 2>&1
  rc=$?
  set -e
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  echo "fuzz: $target: ${runs:-?} inputs in ${SECONDS_A_TARGET} s, corpus $(ls "$corpus" | wc -l) files, exit $rc"
  if [ $rc -ne 0 ]; then
    status=1
    tail -40 "$log"
  fi
done
rm -rf "$BUILD"/voxmocap-fuzz-png-*.png "$BUILD"/voxmocap-fuzz-oni-*.oni "$BUILD"/voxmocap-fuzz-recording-*
exit $status
