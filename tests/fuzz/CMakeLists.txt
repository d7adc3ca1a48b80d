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

file(GLOB VOXMOCAP_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cc)
foreach(source ${VOXMOCAP_FUZZ_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE voxmocap_loaders)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
