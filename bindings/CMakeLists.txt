find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

# module.cc plus one bind_<module>.cc per engine stage.
file(GLOB VOXMOCAP_BINDING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(NOT VOXMOCAP_HAVE_OPENNI2)
  list(FILTER VOXMOCAP_BINDING_SOURCES EXCLUDE REGEX "bind_(capture|live)\\.cc$")
endif()
pybind11_add_module(_core MODULE ${VOXMOCAP_BINDING_SOURCES})
target_link_libraries(_core PRIVATE voxmocap_core voxmocap_calibrate)
if(VOXMOCAP_HAVE_OPENNI2)
  target_link_libraries(_core PRIVATE voxmocap_capture voxmocap_live)
  target_compile_definitions(_core PRIVATE VOXMOCAP_WITH_CAPTURE)
  # Built here, the module loads OpenNI2 (and so the simulated Xtion driver) from the build
  # tree; installed, the system's (the install drops the build RPATH).
  voxmocap_use_build_openni2(_core)
endif()
target_compile_options(_core PRIVATE -Wall -Wextra)
install(TARGETS _core LIBRARY DESTINATION voxmocap)
