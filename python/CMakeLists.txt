# SPDX-License-Identifier: MIT
# The Python package: build/python/kinetrack holds the extension module and
# the package's Python files, so PYTHONPATH=build/python imports it.
set(KINETRACK_PYTHON_PACKAGE_DIR "${PROJECT_BINARY_DIR}/python/kinetrack")
pybind11_add_module(kinetrack_python MODULE kinetrack_module.cpp)
set_target_properties(kinetrack_python PROPERTIES
  OUTPUT_NAME _kinetrack
  LIBRARY_OUTPUT_DIRECTORY "${KINETRACK_PYTHON_PACKAGE_DIR}")
target_link_libraries(kinetrack_python PRIVATE kinetrack::kinetrack opencv_imgproc)
target_compile_options(kinetrack_python PRIVATE ${KINETRACK_WARNING_FLAGS})

file(GLOB KINETRACK_PYTHON_FILES CONFIGURE_DEPENDS
     "${CMAKE_CURRENT_SOURCE_DIR}/kinetrack/*.py" "${CMAKE_CURRENT_SOURCE_DIR}/kinetrack/*.pyi"
     "${CMAKE_CURRENT_SOURCE_DIR}/kinetrack/py.typed")
set(KINETRACK_PYTHON_COPIES "")
foreach(file ${KINETRACK_PYTHON_FILES})
  get_filename_component(name "${file}" NAME)
  add_custom_command(OUTPUT "${KINETRACK_PYTHON_PACKAGE_DIR}/${name}"
    COMMAND ${CMAKE_COMMAND} -E copy_if_different "${file}" "${KINETRACK_PYTHON_PACKAGE_DIR}/${name}"
    DEPENDS "${file}")
  list(APPEND KINETRACK_PYTHON_COPIES "${KINETRACK_PYTHON_PACKAGE_DIR}/${name}")
endforeach()
add_custom_target(kinetrack_python_files ALL DEPENDS ${KINETRACK_PYTHON_COPIES})
add_dependencies(kinetrack_python kinetrack_python_files)

install(TARGETS kinetrack_python LIBRARY DESTINATION "${KINETRACK_PYTHON_INSTALL_DIR}/kinetrack")
install(FILES ${KINETRACK_PYTHON_FILES} DESTINATION "${KINETRACK_PYTHON_INSTALL_DIR}/kinetrack")
