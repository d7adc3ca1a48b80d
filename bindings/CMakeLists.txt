find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

pybind11_add_module(_core MODULE
  module.cc
  bind_core.cc
  bind_render.cc
  bind_segment.cc
  bind_carve.cc
)
target_link_libraries(_core PRIVATE voxmocap_core)
target_compile_options(_core PRIVATE -Wall -Wextra)
install(TARGETS _core LIBRARY DESTINATION voxmocap)
