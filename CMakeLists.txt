cmake_minimum_required(VERSION 3.20)
project(voxmocap LANGUAGES CXX)  # the version lives in pyproject.toml alone

option(VOXMOCAP_BUILD_PYTHON "Build the pybind11 module voxmocap._core" OFF)
option(BUILD_TESTING "Build the GoogleTest suite" ON)
# Sanitizers for every target, e.g. "address,undefined" (tools/sanitize.sh) or "thread"
# (tools/tsan.sh); empty: none. A failed check stops the program (no recovery).
set(VOXMOCAP_SANITIZE "" CACHE STRING "Sanitizers for every target: address,undefined / thread / empty")
# libFuzzer targets of the loaders (tests/fuzz; clang only; tools/fuzz.sh).
option(VOXMOCAP_FUZZ "Build the libFuzzer targets (clang)" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

if(VOXMOCAP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "VOXMOCAP_FUZZ needs clang (CXX=clang++)")
  endif()
  # The library is instrumented for coverage; the fuzz targets link libFuzzer's main.
  if(NOT VOXMOCAP_SANITIZE)
    set(VOXMOCAP_SANITIZE "address,undefined")
  endif()
  set(VOXMOCAP_SANITIZE "${VOXMOCAP_SANITIZE},fuzzer-no-link")
endif()
if(VOXMOCAP_SANITIZE)
  message(STATUS "Sanitizers: ${VOXMOCAP_SANITIZE}")
  add_compile_options(-fsanitize=${VOXMOCAP_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer -g1)
  add_link_options(-fsanitize=${VOXMOCAP_SANITIZE})
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(nlohmann_json 3 REQUIRED)
# Calibration's sample-consensus fits (sphere, floor plane); only its own target links PCL.
find_package(PCL 1.10 REQUIRED COMPONENTS common sample_consensus)

# OpenNI2 ships no CMake config on Debian: find its header and library directly.
# The capture library and the simulated sensor driver link it; the core does not need it.
find_package(Threads REQUIRED)
find_path(OPENNI2_INCLUDE_DIR OpenNI.h PATH_SUFFIXES openni2)
find_library(OPENNI2_LIBRARY NAMES OpenNI2)
set(VOXMOCAP_HAVE_OPENNI2 OFF)
if(OPENNI2_INCLUDE_DIR AND OPENNI2_LIBRARY)
  set(VOXMOCAP_HAVE_OPENNI2 ON)
  message(STATUS "OpenNI2: ${OPENNI2_LIBRARY}")
  include(cpp/drivers/openni2_folders.cmake)
else()
  message(STATUS "OpenNI2 not found: the capture library and the simulated sensor driver will not be built")
endif()

add_subdirectory(cpp)

if(VOXMOCAP_BUILD_PYTHON)
  add_subdirectory(bindings)
endif()

if(BUILD_TESTING)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()

if(VOXMOCAP_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
