# The Python module pbvo: the extension _pbvo (pybind11) beside the package's pure-Python part,
# laid out in the build tree as an importable package (PYTHONPATH=build/python) and installed
# into the prefix's site-packages.
set(PBVO_PYTHON_PACKAGE_DIR "${CMAKE_CURRENT_BINARY_DIR}/pbvo")
# NO_EXTRAS: no link-time optimisation (a minute of serial linking; the work runs in libpbvo).
pybind11_add_module(pbvo_python MODULE NO_EXTRAS
  src/arrays.cpp
  src/extract.cpp
  src/module.cpp
  src/point_field.cpp
  src/points.cpp
  src/render.cpp
  src/scene_builder.cpp
  src/scenes.cpp
  src/video.cpp
  src/volumes.cpp)
target_link_libraries(pbvo_python PRIVATE pbvo::pbvo pbvo_warnings TBB::tbb)
set_target_properties(pbvo_python PROPERTIES
  OUTPUT_NAME _pbvo
  LIBRARY_OUTPUT_DIRECTORY "${PBVO_PYTHON_PACKAGE_DIR}")
# The package's Python files next to the extension, copied again whenever they change.
file(GLOB PBVO_PYTHON_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/pbvo/*.py")
foreach(f IN LISTS PBVO_PYTHON_SOURCES)
  get_filename_component(name "${f}" NAME)
  configure_file("${f}" "${PBVO_PYTHON_PACKAGE_DIR}/${name}" COPYONLY)
endforeach()

# Debian's interpreter looks in PREFIX/lib/python3.X/dist-packages for a /usr/local-style prefix.
set(PBVO_PYTHON_INSTALL_DIR
    "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages/pbvo"
    CACHE STRING "Where cmake --install puts the pbvo package, relative to the prefix")
file(RELATIVE_PATH PBVO_PYTHON_TO_LIB "/${PBVO_PYTHON_INSTALL_DIR}" "/${CMAKE_INSTALL_LIBDIR}")
set_target_properties(pbvo_python PROPERTIES INSTALL_RPATH "$ORIGIN/${PBVO_PYTHON_TO_LIB}")
install(TARGETS pbvo_python LIBRARY DESTINATION "${PBVO_PYTHON_INSTALL_DIR}")
install(FILES ${PBVO_PYTHON_SOURCES} DESTINATION "${PBVO_PYTHON_INSTALL_DIR}")

if(PBVO_BUILD_TESTS)
  # pytest after the C++ suite (scripts/test runs ctest): the module from the build tree, the
  # tools beside it for the comparisons against them.
  add_test(NAME python.pytest
           COMMAND "${Python_EXECUTABLE}" -m pytest -q -p no:cacheprovider
                   "${CMAKE_CURRENT_SOURCE_DIR}/tests")
  set_tests_properties(python.pytest PROPERTIES LABELS python
    ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};PBVO_BUILD_DIR=${PROJECT_BINARY_DIR};PBVO_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    TIMEOUT 900)
endif()
