cmake_minimum_required(VERSION 3.25)
project(helitrack VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "MPC + backstepping trajectory tracking for small unmanned helicopters")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(HELITRACK_WERROR "Treat compiler warnings as errors" OFF)
option(HELITRACK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HELITRACK_BUILD_TESTS "Build the test suite" ON)
option(HELITRACK_BUILD_BENCH "Build the benchmarks" ON)
option(HELITRACK_FUZZ "Build the libFuzzer target of the settings loaders (needs clang; tests/fuzz/run_fuzz.sh)" OFF)
option(HELITRACK_WITH_MPI "Build the MPI study runner (helitrack robustness --mpi) when MPI is found" ON)
# The Python module `helitrack` (python/, docs/python.md): built where pybind11 and Python 3 with NumPy are found.
# Off in the sanitizer build: an instrumented extension cannot be loaded into an uninstrumented interpreter.
if(HELITRACK_SANITIZE)
  option(HELITRACK_PYTHON "Build the Python module (pybind11)" OFF)
else()
  option(HELITRACK_PYTHON "Build the Python module (pybind11)" ON)
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

add_library(helitrack_warnings INTERFACE)
# -Wrestrict stays a warning, not an error, with GCC: GCC 12 reports false overlaps inside std::string's operator+ on
# a temporary at -O3 (GCC PR 105329), depending on what it inlines.
target_compile_options(helitrack_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${HELITRACK_WERROR}>:-Werror>
                       $<$<AND:$<BOOL:${HELITRACK_WERROR}>,$<CXX_COMPILER_ID:GNU>>:-Wno-error=restrict>)
if(HELITRACK_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(HELITRACK_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HELITRACK_FUZZ needs clang with libFuzzer: -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  # Coverage for libFuzzer and address checks in every library; undefined-behaviour checks in the loaders (io) and
  # the fuzz target, where the fuzzed bytes are parsed (below). UBSan doubles the compile time of the Eigen-heavy
  # core, whose undefined behaviour the sanitizer build of the unit suite checks (make test-sanitize).
  add_compile_options(-fsanitize=fuzzer-no-link,address -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# Only Debian's packages: nothing is downloaded at configure or build time.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
if(HELITRACK_BUILD_TESTS OR HELITRACK_BUILD_BENCH)
  find_package(dlib REQUIRED)  # test oracle (box QP) and benchmark peer (dlib::mpc)
endif()

# One static library of a layer: its sources (globs), the alias helitrack::NAME, the public include folder and
# position-independent code (every layer can be linked into the Python module).
function(helitrack_layer name)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${ARGN})
  add_library(${name} STATIC ${sources})
  add_library(helitrack::${name} ALIAS ${name})
  target_include_directories(${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# Core library: math <- model <- control, estimation <- sim. Depends on Eigen only, so it can go onto a flight computer.
helitrack_layer(helitrack src/math/*.cpp src/model/*.cpp src/control/*.cpp src/estimation/*.cpp src/sim/*.cpp)
target_link_libraries(helitrack PUBLIC Eigen3::Eigen PRIVATE $<BUILD_INTERFACE:helitrack_warnings>)
target_compile_features(helitrack PUBLIC cxx_std_20)

# I/O layer: YAML vehicle and scenario files, results files. The algorithms never touch files.
helitrack_layer(helitrack_io src/io/*.cpp)
target_link_libraries(helitrack_io PUBLIC helitrack yaml-cpp nlohmann_json::nlohmann_json
                      PRIVATE fmt::fmt $<BUILD_INTERFACE:helitrack_warnings>)
target_compile_definitions(helitrack_io PRIVATE HELITRACK_VERSION="${PROJECT_VERSION}")  # in result markers
if(HELITRACK_FUZZ)
  target_compile_options(helitrack_io PRIVATE -fsanitize=undefined)
endif()

# Studies: flights flown on a pool of threads and summarised (compare, robustness, suite). On top of io.
helitrack_layer(helitrack_study src/study/*.cpp)
target_link_libraries(helitrack_study PUBLIC helitrack_io Threads::Threads
                      PRIVATE fmt::fmt $<BUILD_INTERFACE:helitrack_warnings>)
target_compile_definitions(helitrack_study PRIVATE HELITRACK_VERSION="${PROJECT_VERSION}")

# Analysis: frequency responses, loop breaks and stability margins, measured on the closed loop (docs/margins.md).
# FFTW (Debian's libfftw3-dev, found with pkg-config: Debian ships no CMake file for it) for the spectra.
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED fftw3)
helitrack_layer(helitrack_analysis src/analysis/*.cpp)
# By the library's plain name (libfftw3, a system library), so that the installed package needs no pkg-config.
target_include_directories(helitrack_analysis PRIVATE ${FFTW3_INCLUDE_DIRS})
target_link_libraries(helitrack_analysis PUBLIC helitrack_io PRIVATE ${FFTW3_LIBRARIES} fmt::fmt
                      $<BUILD_INTERFACE:helitrack_warnings>)

# Identification: the vehicle's parameters from its flight logs (docs/identification.md). Ceres Solver (Debian's
# libceres-dev) fits them; only this layer includes its headers.
find_package(Ceres REQUIRED)
helitrack_layer(helitrack_identify src/identify/*.cpp)
target_link_libraries(helitrack_identify PUBLIC helitrack_analysis PRIVATE Ceres::ceres fmt::fmt yaml-cpp
                      $<BUILD_INTERFACE:helitrack_warnings>)

# Tuning: controller settings found by optimisation over studies (NLopt: CRS2-LM then BOBYQA; docs/tuning.md).
find_package(NLopt REQUIRED)
helitrack_layer(helitrack_tune src/tune/*.cpp)
target_link_libraries(helitrack_tune PUBLIC helitrack_study helitrack_analysis NLopt::nlopt
                      PRIVATE fmt::fmt yaml-cpp $<BUILD_INTERFACE:helitrack_warnings>)

# MPI study runner (optional): rank 0 hands out flights, gathers and writes (docs/scale.md).
if(HELITRACK_WITH_MPI)
  set(MPI_CXX_SKIP_MPICXX ON)  # the C API only: no deprecated C++ bindings
  find_package(MPI COMPONENTS CXX)
endif()
if(MPI_CXX_FOUND)
  add_library(helitrack_mpi STATIC src/mpi/mpi_runner.cpp)
  target_include_directories(helitrack_mpi PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
  target_link_libraries(helitrack_mpi PUBLIC helitrack_study MPI::MPI_CXX PRIVATE helitrack_warnings)
  message(STATUS "helitrack: MPI found (${MPI_CXX_LIBRARIES}): helitrack robustness --mpi")
else()
  message(STATUS "helitrack: MPI not found or HELITRACK_WITH_MPI=OFF: no --mpi")
endif()

# Command-line program.
file(GLOB HELITRACK_APP_SOURCES CONFIGURE_DEPENDS apps/*.cpp)
add_executable(helitrack_cli ${HELITRACK_APP_SOURCES})
set_target_properties(helitrack_cli PROPERTIES OUTPUT_NAME helitrack)
target_compile_definitions(helitrack_cli PRIVATE HELITRACK_VERSION="${PROJECT_VERSION}")
target_link_libraries(helitrack_cli PRIVATE helitrack_identify helitrack_analysis helitrack_tune helitrack_study helitrack_io CLI11::CLI11 fmt::fmt
                      helitrack_warnings)
# The report's page and libraries, embedded (cmake/report_assets.cmake, docs/report.md).
include(cmake/report_assets.cmake)
helitrack_embed_report_assets(helitrack_cli)
if(TARGET helitrack_mpi)
  target_link_libraries(helitrack_cli PRIVATE helitrack_mpi)
  target_compile_definitions(helitrack_cli PRIVATE HELITRACK_HAVE_MPI=1)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS helitrack helitrack_io helitrack_study helitrack_analysis helitrack_tune EXPORT helitrackTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS helitrack_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/helitrack DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/helitrack/config)
install(EXPORT helitrackTargets NAMESPACE helitrack:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/helitrack)
configure_package_config_file(cmake/helitrackConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/helitrackConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/helitrack)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/helitrackConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/helitrackConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/helitrackConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/helitrack)

if(HELITRACK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HELITRACK_PYTHON)
  add_subdirectory(python)
endif()
if(HELITRACK_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(HELITRACK_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
