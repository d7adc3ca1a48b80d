# The engine: one static, position-independent library; one folder a stage under voxmocap/.
# Sources are collected per folder so that a new stage is a new folder, not a CMake edit.
# capture/ links OpenNI2 and is its own library, so the core needs no sensor SDK.
file(GLOB VOXMOCAP_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/voxmocap/*/*.cc)
# Stages that link a library of their own get their own target below.
list(FILTER VOXMOCAP_CORE_SOURCES EXCLUDE REGEX "/voxmocap/(calibrate|capture|live)/")
add_library(voxmocap_core STATIC ${VOXMOCAP_CORE_SOURCES})
target_include_directories(voxmocap_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(voxmocap_core
  PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX
  PRIVATE ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
target_include_directories(voxmocap_core PRIVATE ${OpenCV_INCLUDE_DIRS})
# Sanitizer builds at -O1 (their usual level): faster to compile, exact stack traces.
if(VOXMOCAP_SANITIZE)
  set(VOXMOCAP_OPT -O1)
else()
  set(VOXMOCAP_OPT -O3)
endif()
target_compile_options(voxmocap_core PRIVATE -Wall -Wextra ${VOXMOCAP_OPT})

# Calibration (ball tracks, floor plane): PCL stays private to this target, so that nothing
# else compiles against its headers.
file(GLOB VOXMOCAP_CALIBRATE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/voxmocap/calibrate/*.cc)
add_library(voxmocap_calibrate STATIC ${VOXMOCAP_CALIBRATE_SOURCES})
target_link_libraries(voxmocap_calibrate PUBLIC voxmocap_core PRIVATE ${PCL_LIBRARIES})
target_include_directories(voxmocap_calibrate SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(voxmocap_calibrate PRIVATE ${PCL_DEFINITIONS})
target_compile_options(voxmocap_calibrate PRIVATE -Wall -Wextra ${VOXMOCAP_OPT})

if(VOXMOCAP_HAVE_OPENNI2)
  # The sensor layer: OpenNI2 devices, .oni recordings and dataset folders as one source
  # of synchronised frame sets; reused by the bindings and the live capture executable.
  file(GLOB VOXMOCAP_CAPTURE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/voxmocap/capture/*.cc)
  add_library(voxmocap_capture STATIC ${VOXMOCAP_CAPTURE_SOURCES})
  target_link_libraries(voxmocap_capture
    PUBLIC voxmocap_core ${OPENNI2_LIBRARY} Threads::Threads
    PRIVATE nlohmann_json::nlohmann_json)
  target_include_directories(voxmocap_capture PUBLIC ${OPENNI2_INCLUDE_DIR})
  target_compile_options(voxmocap_capture PRIVATE -Wall -Wextra -O2)

  # Live capture: the loop from frame sets to skeleton lines (file, UDP), shared by the
  # voxmocap-capture executable and the Python binding.
  file(GLOB VOXMOCAP_LIVE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/voxmocap/live/*.cc)
  add_library(voxmocap_live STATIC ${VOXMOCAP_LIVE_SOURCES})
  target_link_libraries(voxmocap_live PUBLIC voxmocap_capture PRIVATE nlohmann_json::nlohmann_json)
  target_compile_options(voxmocap_live PRIVATE -Wall -Wextra ${VOXMOCAP_OPT})

  add_subdirectory(drivers)

  add_executable(voxmocap_capture_app apps/voxmocap_capture.cc)
  set_target_properties(voxmocap_capture_app PROPERTIES OUTPUT_NAME voxmocap-capture
    RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  target_link_libraries(voxmocap_capture_app PRIVATE voxmocap_live)
  target_compile_options(voxmocap_capture_app PRIVATE -Wall -Wextra)
  voxmocap_use_build_openni2(voxmocap_capture_app)
  # pip (scikit-build-core) puts it among the package's scripts, on PATH beside `voxmocap`.
  if(DEFINED SKBUILD_SCRIPTS_DIR)
    install(TARGETS voxmocap_capture_app RUNTIME DESTINATION ${SKBUILD_SCRIPTS_DIR})
    # --rerun and --save hand the command to this interpreter's `voxmocap capture`.
    if(Python_EXECUTABLE)
      target_compile_definitions(voxmocap_capture_app PRIVATE VOXMOCAP_PYTHON_EXECUTABLE="${Python_EXECUTABLE}")
    endif()
  endif()
endif()
