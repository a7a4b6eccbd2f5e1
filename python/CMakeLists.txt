# The Python module `helitrack` (docs/python.md): the compiled extension `helitrack._helitrack` (pybind11) and the
# pure-Python package around it. Built against Debian's interpreter /usr/bin/python3 unless Python3_EXECUTABLE says
# otherwise: the first python3 on PATH may be another interpreter (pyenv, conda) without Debian's NumPy.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Interpreter the Python module is built for")
endif()
find_package(Python3 3.8 COMPONENTS Interpreter Development.Module NumPy)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "helitrack: Python module not built (needs pybind11-dev, python3-dev and python3-numpy)")
  return()
endif()
message(STATUS "helitrack: Python module for ${Python3_EXECUTABLE} (Python ${Python3_VERSION}, "
               "pybind11 ${pybind11_VERSION})")

# The package is assembled in the build tree (PYTHONPATH=${HELITRACK_PYTHON_BUILD_DIR} imports it) and installed
# into the interpreter's site-packages.
set(HELITRACK_PYTHON_BUILD_DIR ${PROJECT_BINARY_DIR}/python CACHE INTERNAL "")
set(HELITRACK_PYTHON_INSTALL_DIR "${Python3_SITEARCH}" CACHE PATH
    "Where `cmake --install --component python` puts the package helitrack (default: the interpreter's \
site-packages; a relative path is relative to the install prefix)")

file(GLOB HELITRACK_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# NO_EXTRAS: no link-time optimisation (the static libraries are not LTO objects) and no stripping.
pybind11_add_module(helitrack_python MODULE NO_EXTRAS ${HELITRACK_PYTHON_SOURCES})
set_target_properties(helitrack_python PROPERTIES
  OUTPUT_NAME _helitrack
  LIBRARY_OUTPUT_DIRECTORY ${HELITRACK_PYTHON_BUILD_DIR}/helitrack)
target_compile_definitions(helitrack_python PRIVATE HELITRACK_VERSION="${PROJECT_VERSION}")
target_link_libraries(helitrack_python PRIVATE helitrack helitrack_io helitrack_study helitrack_tune helitrack_identify helitrack_warnings)

file(GLOB HELITRACK_PYTHON_PACKAGE CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/helitrack/*.py)
set(HELITRACK_PYTHON_PACKAGE_COPIES "")
foreach(source ${HELITRACK_PYTHON_PACKAGE})
  get_filename_component(name ${source} NAME)
  set(copy ${HELITRACK_PYTHON_BUILD_DIR}/helitrack/${name})
  add_custom_command(OUTPUT ${copy} COMMAND ${CMAKE_COMMAND} -E copy_if_different ${source} ${copy}
                     DEPENDS ${source} COMMENT "helitrack Python package: ${name}" VERBATIM)
  list(APPEND HELITRACK_PYTHON_PACKAGE_COPIES ${copy})
endforeach()
add_custom_target(helitrack_python_package ALL DEPENDS ${HELITRACK_PYTHON_PACKAGE_COPIES})
add_dependencies(helitrack_python helitrack_python_package)

# Its own component, left out of a plain `cmake --install`: the site-packages folder is an absolute path that
# --prefix does not move, and an install into a scratch prefix (tests/consumer) must not write into the system
# interpreter. `cmake --install build --component python` installs it (docs/python.md).
install(TARGETS helitrack_python LIBRARY DESTINATION ${HELITRACK_PYTHON_INSTALL_DIR}/helitrack
        COMPONENT python EXCLUDE_FROM_ALL)
install(FILES ${HELITRACK_PYTHON_PACKAGE} DESTINATION ${HELITRACK_PYTHON_INSTALL_DIR}/helitrack
        COMPONENT python EXCLUDE_FROM_ALL)

if(HELITRACK_BUILD_TESTS)
  # A kernel "python3" that is this interpreter, first on the notebook's kernel search path, so that the executed
  # notebook imports the module just built whatever kernels the user has installed.
  set(HELITRACK_JUPYTER_DIR ${HELITRACK_PYTHON_BUILD_DIR}/jupyter)
  file(WRITE ${HELITRACK_JUPYTER_DIR}/kernels/python3/kernel.json
       "{\"argv\": [\"${Python3_EXECUTABLE}\", \"-m\", \"ipykernel_launcher\", \"-f\", \"{connection_file}\"],\n"
       " \"display_name\": \"Python 3 (helitrack build)\", \"language\": \"python\"}\n")
  set(HELITRACK_PYTHON_TEST_ENV
      PYTHONPATH=${HELITRACK_PYTHON_BUILD_DIR}
      PYTHONDONTWRITEBYTECODE=1
      MPLBACKEND=Agg
      HELITRACK_SOURCE_DIR=${PROJECT_SOURCE_DIR}
      HELITRACK_CLI=$<TARGET_FILE:helitrack_cli>
      JUPYTER_PATH=${HELITRACK_JUPYTER_DIR}
      HELITRACK_PYTEST_MIN_TESTS=65
      PYDEVD_DISABLE_FILE_VALIDATION=1)
  # pytest exits 5 when it collects no test: ctest counts any non-zero exit as a failure, so an empty or broken
  # collection never passes silently (and conftest.py fails the session below the expected count).
  add_test(NAME python_pytest
           COMMAND ${CMAKE_COMMAND} -E env ${HELITRACK_PYTHON_TEST_ENV}
                   ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  file(GLOB HELITRACK_PYTHON_NOTEBOOKS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/python/*.ipynb)
  foreach(notebook ${HELITRACK_PYTHON_NOTEBOOKS})
    get_filename_component(name ${notebook} NAME_WE)
    add_test(NAME python_notebook_${name}
             COMMAND ${CMAKE_COMMAND} -E env ${HELITRACK_PYTHON_TEST_ENV}
                     ${Python3_EXECUTABLE} -m nbconvert --to notebook --execute
                     --ExecutePreprocessor.kernel_name=python3 --ExecutePreprocessor.timeout=300
                     --output-dir ${HELITRACK_PYTHON_BUILD_DIR}/notebooks ${notebook}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/examples/python)
  endforeach()
  # The examples on short flights (the gust comes at 15 s): they run, and write their figures into the build tree.
  set(HELITRACK_EXAMPLE_ARGS_quickstart --duration 20)
  set(HELITRACK_EXAMPLE_ARGS_parameter_sweep --duration 20 --sample-times 0.05 0.1 0.2)
  foreach(example quickstart parameter_sweep)
    add_test(NAME python_example_${example}
             COMMAND ${CMAKE_COMMAND} -E env ${HELITRACK_PYTHON_TEST_ENV}
                     ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/${example}.py
                     --out ${HELITRACK_PYTHON_BUILD_DIR}/examples ${HELITRACK_EXAMPLE_ARGS_${example}}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  endforeach()
endif()
