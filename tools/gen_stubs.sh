#!/usr/bin/env bash
# Writes python/voxmocap/_core.pyi, the type stubs of the compiled engine, from the installed
# module (pybind11-stubgen reads its signatures and docstrings). Run after changing bindings/;
# tests/python/test_stubs.py fails while a public name of _core is missing from the stubs.
#
#   bash tools/gen_stubs.sh
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
"$PYTHON" -m pip install --quiet "pybind11-stubgen>=2.5"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$PYTHON" -m pybind11_stubgen voxmocap._core -o "$out" --enum-class-locations "GridLayout:voxmocap._core" --enum-class-locations "VectorIsa:voxmocap._core" >/dev/null
cp "$out/voxmocap/_core.pyi" python/voxmocap/_core.pyi
echo "stubs written: python/voxmocap/_core.pyi"
