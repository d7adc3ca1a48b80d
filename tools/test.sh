#!/usr/bin/env bash
# Runs every test: the C++ suite under ctest, then pytest (slow tests included) against
# the package rebuilt from this checkout.
#
#   bash tools/test.sh            (after bash tools/setup.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}

cmake -S . -B build/ctest -G Ninja -DBUILD_TESTING=ON -DVOXMOCAP_BUILD_PYTHON=OFF -DCMAKE_BUILD_TYPE=Release
cmake --build build/ctest
ctest --test-dir build/ctest --output-on-failure -j2

# Reinstall the package from this checkout (incremental), so pytest tests these sources.
"$PYTHON" -m pip install --quiet --no-build-isolation --no-deps .
"$PYTHON" -m pytest -m "slow or not slow" "$@"
