#!/usr/bin/env bash
# Installs everything voxmocap needs on a Debian machine, idempotently:
# the system libraries and compilers from Debian (clang, its sanitizer and libFuzzer runtime
# and LLVM's OpenMP for tools/fuzz.sh and tools/tsan.sh), then the Python package (compiling the
# C++ engine) with its studio, test, export and viewer extras.
#
#   bash tools/setup.sh
set -euo pipefail
cd "$(dirname "$0")/.."

APT_PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libopencv-dev libopenni2-dev libpcl-dev
  libgtest-dev libgmock-dev pybind11-dev nlohmann-json3-dev
  clang libclang-rt-14-dev libomp-dev
)

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for pkg in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing from Debian: ${missing[*]}"
  $SUDO apt-get update
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
else
  echo "setup: Debian packages already installed"
fi

PYTHON=${PYTHON:-python3}
# The build backend is installed here and the package built without isolation, so that
# rebuilds are incremental (build/<wheel tag>) and need no download.
"$PYTHON" -m pip install --quiet "scikit-build-core>=0.10" "pybind11>=2.12" ninja
# torch is pinned: 2.13.0 is the CPU wheel on this machine's disk; any other version
# downloads several GB of CUDA.
"$PYTHON" -m pip install --quiet --no-build-isolation "torch==2.13.0" ".[studio,test,bench,export,viewer]"

# The simulated Xtion driver (cpp/drivers/) goes where the system OpenNI2 loads drivers
# (beside libOpenNI2, or OpenNI.ini's [Drivers] Repository=; CMake works it out), so every
# OpenNI2 program, the installed package included, sees its devices. It presents none
# unless VOXMOCAP_SIMXTION_CONFIG names a configuration. Only the driver is built here.
cmake -S . -B build/openni2-driver -G Ninja -DBUILD_TESTING=OFF -DVOXMOCAP_BUILD_PYTHON=OFF \
  -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build/openni2-driver --target voxmocap_simxtion
$SUDO cmake --install build/openni2-driver --component openni2_driver
echo "setup: done ($("$PYTHON" -c 'import voxmocap, voxmocap._core; print("voxmocap", voxmocap.__version__)'))"
