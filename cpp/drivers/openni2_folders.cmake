# OpenNI2's driver folders, for the simulated sensor driver (cpp/drivers/CMakeLists.txt says why).
#   VOXMOCAP_OPENNI2_DRIVER_DIR  where the system OpenNI2 loads drivers from (install target)
#   VOXMOCAP_BUILD_OPENNI2_DIR   the build tree's OpenNI2 folder, for tests
#   voxmocap_use_build_openni2(target)   makes `target` load OpenNI2 from the build tree
get_filename_component(_openni2_real ${OPENNI2_LIBRARY} REALPATH)
get_filename_component(_openni2_libdir ${_openni2_real} DIRECTORY)
get_filename_component(_openni2_soname ${_openni2_real} NAME)

# The repository as OpenNI2 resolves it: relative to the library's folder unless absolute.
set(_openni2_repository "OpenNI2/Drivers")
foreach(_ini /etc/openni2/OpenNI.ini ${_openni2_libdir}/OpenNI.ini)
  if(EXISTS ${_ini})
    file(STRINGS ${_ini} _lines REGEX "^[ \t]*Repository[ \t]*=")
    if(_lines)
      list(GET _lines 0 _line)
      string(REGEX REPLACE "^[ \t]*Repository[ \t]*=[ \t]*\"?([^\"]*)\"?[ \t\r]*$" "\\1" _openni2_repository "${_line}")
    endif()
    break()
  endif()
endforeach()
if(IS_ABSOLUTE "${_openni2_repository}")
  set(_openni2_drivers "${_openni2_repository}")
else()
  set(_openni2_drivers "${_openni2_libdir}/${_openni2_repository}")
endif()
set(VOXMOCAP_OPENNI2_DRIVER_DIR "${_openni2_drivers}" CACHE PATH
  "Folder the system OpenNI2 loads drivers from (the simulated Xtion driver is installed there)")
message(STATUS "OpenNI2 driver folder: ${VOXMOCAP_OPENNI2_DRIVER_DIR}")

set(VOXMOCAP_BUILD_OPENNI2_DIR ${CMAKE_BINARY_DIR}/openni2)
file(MAKE_DIRECTORY ${VOXMOCAP_BUILD_OPENNI2_DIR}/OpenNI2/Drivers)
file(CREATE_LINK ${_openni2_real} ${VOXMOCAP_BUILD_OPENNI2_DIR}/${_openni2_soname} SYMBOLIC)
# The system's own drivers (the .oni file player among them) are linked in beside ours;
# an installed copy of ours is left out, or its devices would be listed twice.
file(GLOB _system_drivers ${VOXMOCAP_OPENNI2_DRIVER_DIR}/lib*.so ${VOXMOCAP_OPENNI2_DRIVER_DIR}/lib*.so.0)
foreach(_driver ${_system_drivers})
  get_filename_component(_name ${_driver} NAME)
  if(NOT _name MATCHES "^libVoxmocapSimXtion\\.so")
    file(CREATE_LINK ${_driver} ${VOXMOCAP_BUILD_OPENNI2_DIR}/OpenNI2/Drivers/${_name} SYMBOLIC)
  endif()
endforeach()

function(voxmocap_use_build_openni2 target)
  set_property(TARGET ${target} PROPERTY BUILD_RPATH ${VOXMOCAP_BUILD_OPENNI2_DIR})
  add_dependencies(${target} voxmocap_simxtion)
endfunction()
