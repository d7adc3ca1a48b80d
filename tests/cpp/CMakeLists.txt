find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per engine stage: tests/cpp/<stage>/*_test.cc -> <stage>_test.
file(GLOB VOXMOCAP_TEST_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${VOXMOCAP_TEST_DIRS})
  if(IS_DIRECTORY ${dir})
    get_filename_component(stage ${dir} NAME)
    file(GLOB sources CONFIGURE_DEPENDS ${dir}/*_test.cc)
    if((stage STREQUAL "capture" OR stage STREQUAL "live") AND NOT VOXMOCAP_HAVE_OPENNI2)
      set(sources "")
    endif()
    if(sources)
      add_executable(${stage}_test ${sources})
      if(VOXMOCAP_SANITIZE)
        # At the sanitizer's -O1, as the engine: the instrumented test files compile in a
        # fraction of the time they take at -O3.
        target_compile_options(${stage}_test PRIVATE -O1)
      endif()
      target_link_libraries(${stage}_test PRIVATE voxmocap_core GTest::gtest_main)
      # A stage with a target of its own (one that links an extra library).
      if(TARGET voxmocap_${stage})
        target_link_libraries(${stage}_test PRIVATE voxmocap_${stage})
      endif()
      if(stage STREQUAL "capture" OR stage STREQUAL "live")
        target_link_libraries(${stage}_test PRIVATE nlohmann_json::nlohmann_json)
        # Real OpenNI2 loading the simulated Xtion driver built here (cpp/drivers/).
        voxmocap_use_build_openni2(${stage}_test)
      endif()
      target_include_directories(${stage}_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
      if(stage STREQUAL "segment")
        # The free-space margin is checked against OpenCV's own image-wide dilation.
        target_include_directories(${stage}_test PRIVATE ${OpenCV_INCLUDE_DIRS})
        target_link_libraries(${stage}_test PRIVATE ${OpenCV_LIBS})
      endif()
      if(stage STREQUAL "live" OR stage STREQUAL "capture")
        # Sensors at their pace, recorders and players on OpenNI2's threads: what arrives in
        # time is what is tested, so these run alone on the machine. Label openni2: the
        # sanitizer run gives them the leak settings of tools/lsan_openni2.supp.
        gtest_discover_tests(${stage}_test DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE LABELS openni2)
      else()
        gtest_discover_tests(${stage}_test DISCOVERY_TIMEOUT 60)
      endif()
    endif()
  endif()
endforeach()
