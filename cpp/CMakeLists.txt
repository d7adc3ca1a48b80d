# The engine: one static, position-independent library, one folder a stage.
add_library(voxmocap_core STATIC
  voxmocap/core/body_model_tables.cc
  voxmocap/core/intrinsics.cc
  voxmocap/core/rig.cc
  voxmocap/core/depth_frame.cc
  voxmocap/core/json_util.cc
  voxmocap/render/analytic_scene.cc
  voxmocap/segment/background_model.cc
  voxmocap/segment/foreground.cc
  voxmocap/segment/person_matching.cc
  voxmocap/carve/voxel_grid.cc
  voxmocap/carve/carver.cc
  voxmocap/carve/reference_carver.cc
)
target_include_directories(voxmocap_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(voxmocap_core
  PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX
  PRIVATE ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
target_include_directories(voxmocap_core PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_options(voxmocap_core PRIVATE -Wall -Wextra -O3)
