cmake_minimum_required(VERSION 3.20)
project(voxmocap VERSION 0.1.0 LANGUAGES CXX)

option(VOXMOCAP_BUILD_PYTHON "Build the pybind11 module voxmocap._core" OFF)
option(BUILD_TESTING "Build the GoogleTest suite" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(nlohmann_json 3 REQUIRED)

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
