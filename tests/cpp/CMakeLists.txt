find_package(GTest REQUIRED)
include(GoogleTest)

function(voxmocap_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE voxmocap_core GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

voxmocap_test(core_test
  core/intrinsics_test.cc
  core/rig_test.cc
  core/depth_frame_test.cc
  core/body_tables_test.cc)
voxmocap_test(render_test render/analytic_scene_test.cc)
voxmocap_test(segment_test segment/segmentation_test.cc)
voxmocap_test(carve_test carve/carver_test.cc)
