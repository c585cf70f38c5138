# The Python bindings (docs/python.md): pybind11 and Debian's python3.
# The package is assembled in the build tree as python/coverpath/, so that
#   PYTHONPATH=build/python python3 -c "import coverpath"
# works, and installed into a site-packages-style folder beside the library.

# Debian's interpreter, where python3-numpy and python3-pybind11 live, unless
# the user names another (a pyenv or venv shim first in PATH has neither).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 REQUIRED CONFIG)

set(COVERPATH_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/coverpath)
pybind11_add_module(coverpath_python MODULE src/module.cpp src/stages.cpp)
coverpath_target_defaults(coverpath_python)
target_link_libraries(coverpath_python PRIVATE coverpath::coverpath coverpath_cgal_geodesic)
set_target_properties(coverpath_python PROPERTIES
  OUTPUT_NAME _coverpath
  LIBRARY_OUTPUT_DIRECTORY ${COVERPATH_PYTHON_DIR}
  # The library beside it in the build tree, and in lib/ after install.
  BUILD_RPATH "$<TARGET_FILE_DIR:coverpath>"
  INSTALL_RPATH "$ORIGIN/../../..")

set(COVERPATH_PYTHON_FILES coverpath/__init__.py coverpath/__init__.pyi coverpath/py.typed)
foreach(file IN LISTS COVERPATH_PYTHON_FILES)
  configure_file(${file} ${PROJECT_BINARY_DIR}/python/${file} COPYONLY)
endforeach()

# site-packages style: PREFIX/lib/python3/dist-packages/coverpath (Debian's layout).
set(COVERPATH_PYTHON_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/coverpath)
install(TARGETS coverpath_python LIBRARY DESTINATION ${COVERPATH_PYTHON_INSTALL_DIR})
install(FILES ${COVERPATH_PYTHON_FILES} DESTINATION ${COVERPATH_PYTHON_INSTALL_DIR})

if(COVERPATH_BUILD_TESTS)
  add_test(NAME python_tests
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_tests PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;COVERPATH_CLI=$<TARGET_FILE:coverpath_cli>;COVERPATH_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    TIMEOUT 600)
endif()
