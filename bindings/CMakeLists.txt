find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

# module.cc plus one bind_<module>.cc per engine stage.
file(GLOB VOXMOCAP_BINDING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
pybind11_add_module(_core MODULE ${VOXMOCAP_BINDING_SOURCES})
target_link_libraries(_core PRIVATE voxmocap_core voxmocap_calibrate)
target_compile_options(_core PRIVATE -Wall -Wextra)
install(TARGETS _core LIBRARY DESTINATION voxmocap)
