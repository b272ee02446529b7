# Included into every CMake project of the overlay build (build_overlay.sh): the PyPI
# ROS wheels export <pkg>::<pkg>__rosidl_generator_py targets that name the include
# directories of the machine they were built on (/opt/python/cp311-cp311/...), which
# CMake refuses at generate time; drop those that do not exist here.
function(_pypi_ros_drop_foreign_includes)
  get_directory_property(_targets DIRECTORY "${CMAKE_SOURCE_DIR}" IMPORTED_TARGETS)
  foreach(_t IN LISTS _targets)
    get_target_property(_inc ${_t} INTERFACE_INCLUDE_DIRECTORIES)
    if(_inc)
      set(_keep "")
      foreach(_d IN LISTS _inc)
        if(NOT _d MATCHES "^/opt/python/" OR EXISTS "${_d}")
          list(APPEND _keep "${_d}")
        endif()
      endforeach()
      set_target_properties(${_t} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_keep}")
    endif()
  endforeach()
endfunction()
cmake_language(DEFER DIRECTORY "${CMAKE_SOURCE_DIR}" CALL _pypi_ros_drop_foreign_includes)
