# The OpenNI2 driver of the simulated Xtion (simxtion/). OpenNI2 loads every lib*.so of
# its driver folder, which it finds beside its own library: <dir of libOpenNI2.so.0>/
# OpenNI2/Drivers, or the [Drivers] Repository= of OpenNI.ini (Debian reads
# /etc/openni2/OpenNI.ini, upstream the OpenNI.ini beside the library). There is no
# environment variable for it.
#
# So the build tree holds its own OpenNI2 folder: build/openni2/libOpenNI2.so.0 (a link to
# the system library) and build/openni2/OpenNI2/Drivers/ with this driver and links to the
# system's file player. Programs built here that run OpenNI2 put build/openni2 first in
# their build RPATH (voxmocap_use_build_openni2), so OpenNI2, which takes its folder from
# the path it was loaded by, loads the freshly built driver; installed programs use the
# system library and the system driver folder, where tools/setup.sh installs the driver
# (cmake --install <build> --component openni2_driver).
# Only the few engine files it needs (the dataset folder, PNG, rig, JSON and file readers) are
# compiled in, so the driver builds in seconds (tools/setup.sh) and brings no OpenMP into
# the OpenNI2 programs that load it; they are kept private (hidden visibility), so a
# process that also loads the Python module never mixes the two copies.
set(_engine ${PROJECT_SOURCE_DIR}/cpp/voxmocap)
add_library(voxmocap_simxtion MODULE simxtion/simxtion_driver.cc simxtion/simxtion_config.cc
  ${_engine}/io/dataset_folder.cc ${_engine}/io/png_io.cc ${_engine}/core/rig.cc
  ${_engine}/core/intrinsics.cc ${_engine}/core/json_util.cc ${_engine}/core/file_util.cc)
# Debian's OpenNI2 loads the drivers matching lib*.so.0, upstream's lib*.so: the driver is
# libVoxmocapSimXtion.so.0 with a link libVoxmocapSimXtion.so, so each finds it once.
set_target_properties(voxmocap_simxtion PROPERTIES
  OUTPUT_NAME VoxmocapSimXtion
  PREFIX lib
  SUFFIX .so.0
  LIBRARY_OUTPUT_DIRECTORY ${VOXMOCAP_BUILD_OPENNI2_DIR}/OpenNI2/Drivers
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(voxmocap_simxtion PRIVATE ${OPENNI2_INCLUDE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/simxtion
  ${PROJECT_SOURCE_DIR}/cpp ${OpenCV_INCLUDE_DIRS})
# --no-undefined: a missing engine file fails the link, not OpenNI2's load. Not under clang's
# ThreadSanitizer, whose runtime only executables link: the driver takes it from the test.
if(VOXMOCAP_SANITIZE MATCHES "thread")
  set(_simxtion_no_undefined "")
else()
  set(_simxtion_no_undefined -Wl,--no-undefined)
endif()
target_link_libraries(voxmocap_simxtion PRIVATE Eigen3::Eigen ${OpenCV_LIBS} nlohmann_json::nlohmann_json
  Threads::Threads -Wl,-Bsymbolic ${_simxtion_no_undefined})
target_compile_options(voxmocap_simxtion PRIVATE -Wall -Wextra -O2)
add_custom_command(TARGET voxmocap_simxtion POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E create_symlink libVoxmocapSimXtion.so.0
          ${VOXMOCAP_BUILD_OPENNI2_DIR}/OpenNI2/Drivers/libVoxmocapSimXtion.so)
install(TARGETS voxmocap_simxtion LIBRARY DESTINATION ${VOXMOCAP_OPENNI2_DRIVER_DIR}
  COMPONENT openni2_driver EXCLUDE_FROM_ALL)
install(CODE "file(CREATE_LINK libVoxmocapSimXtion.so.0 \"\$ENV{DESTDIR}${VOXMOCAP_OPENNI2_DRIVER_DIR}/libVoxmocapSimXtion.so\" SYMBOLIC)"
  COMPONENT openni2_driver EXCLUDE_FROM_ALL)
