# libFuzzer targets of the C++ loaders (VOXMOCAP_FUZZ=ON, clang): fuzz_<loader>. tools/fuzz.sh
# builds and runs them, from seed corpora that tools/fuzz_seeds.py writes. They link only the
# sources the loaders need (core, io, the forest's model and inference), so that a fuzz build
# compiles a fraction of the engine.
set(root ${PROJECT_SOURCE_DIR}/cpp/voxmocap)
file(GLOB VOXMOCAP_LOADER_SOURCES CONFIGURE_DEPENDS ${root}/core/*.cc ${root}/io/*.cc)
foreach(f forest model_io predict reference_predict pixel_predict pixel_feature voxel_feature)
  list(APPEND VOXMOCAP_LOADER_SOURCES ${root}/forest/${f}.cc)
endforeach()
add_library(voxmocap_loaders STATIC ${VOXMOCAP_LOADER_SOURCES})
target_include_directories(voxmocap_loaders PUBLIC ${PROJECT_SOURCE_DIR}/cpp)
target_link_libraries(voxmocap_loaders
  PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX
  PRIVATE ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
target_include_directories(voxmocap_loaders PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_options(voxmocap_loaders PRIVATE -O2)

# The recording checks (.oni, recording.json) live in the sensor layer, which needs OpenNI2.
if(VOXMOCAP_HAVE_OPENNI2)
  file(GLOB VOXMOCAP_CAPTURE_LOADER_SOURCES CONFIGURE_DEPENDS ${root}/capture/*.cc)
  add_library(voxmocap_capture_loaders STATIC ${VOXMOCAP_CAPTURE_LOADER_SOURCES})
  target_link_libraries(voxmocap_capture_loaders PUBLIC voxmocap_loaders ${OPENNI2_LIBRARY} Threads::Threads
                        PRIVATE nlohmann_json::nlohmann_json)
  target_include_directories(voxmocap_capture_loaders PUBLIC ${OPENNI2_INCLUDE_DIR})
  target_compile_options(voxmocap_capture_loaders PRIVATE -O2)
endif()

file(GLOB VOXMOCAP_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cc)
foreach(source ${VOXMOCAP_FUZZ_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  if((name STREQUAL "fuzz_oni" OR name STREQUAL "fuzz_recording") AND NOT VOXMOCAP_HAVE_OPENNI2)
    continue()
  endif()
  add_executable(${name} ${source})
  if(name STREQUAL "fuzz_oni" OR name STREQUAL "fuzz_recording")
    target_link_libraries(${name} PRIVATE voxmocap_capture_loaders)
  else()
    target_link_libraries(${name} PRIVATE voxmocap_loaders)
  endif()
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
