# The engine: one static, position-independent library; one folder a stage under voxmocap/.
# Sources are collected per folder so that a new stage is a new folder, not a CMake edit.
file(GLOB VOXMOCAP_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/voxmocap/*/*.cc)
add_library(voxmocap_core STATIC ${VOXMOCAP_CORE_SOURCES})
target_include_directories(voxmocap_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(voxmocap_core
  PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX
  PRIVATE ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
target_include_directories(voxmocap_core PRIVATE ${OpenCV_INCLUDE_DIRS})
# Sanitizer builds at -O1 (their usual level): faster to compile, exact stack traces.
if(VOXMOCAP_SANITIZE)
  target_compile_options(voxmocap_core PRIVATE -Wall -Wextra -O1)
else()
  target_compile_options(voxmocap_core PRIVATE -Wall -Wextra -O3)
endif()
