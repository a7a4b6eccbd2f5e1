find_package(GTest REQUIRED)
include(GoogleTest)

# Unit and property tests: every tests/unit/*_test.cpp goes into one binary.
file(GLOB HELITRACK_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cpp)
add_executable(helitrack_tests ${HELITRACK_UNIT_TESTS} ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_util.cpp)
target_link_libraries(helitrack_tests PRIVATE helitrack helitrack_io helitrack_study helitrack_tune helitrack_analysis helitrack_identify GTest::gtest GTest::gtest_main helitrack_warnings)
# Shared test support (tests/support/*.hpp, header-only), also used by bench/.
target_include_directories(helitrack_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(helitrack_tests PRIVATE
  HELITRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  HELITRACK_CLI="$<TARGET_FILE:helitrack_cli>")
# The paths of the tree and of the program go into test_util.cpp alone (test::SourceDir, test::CliPath): the other
# objects do not depend on where the tree is, so ccache shares them between checkouts and copies.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/unit/test_util.cpp PROPERTIES COMPILE_DEFINITIONS
  "HELITRACK_SOURCE_DIR_PATH=\"${PROJECT_SOURCE_DIR}\";HELITRACK_CLI_PATH=\"$<TARGET_FILE:helitrack_cli>\"")
add_dependencies(helitrack_tests helitrack_cli)
if(TARGET dlib::dlib)
  target_link_libraries(helitrack_tests PRIVATE dlib::dlib)
endif()
gtest_discover_tests(helitrack_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)

# Allocation-counting tests replace the global operator new, so they live in a binary of their own.
file(GLOB HELITRACK_ALLOC_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/alloc/*.cpp)
if(HELITRACK_ALLOC_TESTS)
  add_executable(helitrack_alloc_tests ${HELITRACK_ALLOC_TESTS})
  target_link_libraries(helitrack_alloc_tests PRIVATE helitrack GTest::gtest GTest::gtest_main helitrack_warnings)
  gtest_discover_tests(helitrack_alloc_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)
endif()

# An outside project finds the installed package with find_package(helitrack) and links helitrack::helitrack.
# In the sanitizer build the installed library is instrumented, so the consumer is built with the same compiler and
# flags (the sanitizer runtimes of Clang and GCC do not mix).
set(HELITRACK_CONSUMER_FLAGS "")
if(HELITRACK_SANITIZE)
  set(HELITRACK_CONSUMER_FLAGS "-fsanitize=address,undefined -fno-omit-frame-pointer")
endif()
add_test(NAME install_and_consume
         COMMAND ${CMAKE_COMMAND}
                 -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DCONSUMER_CXX=${CMAKE_CXX_COMPILER}
                 "-DCONSUMER_FLAGS=${HELITRACK_CONSUMER_FLAGS}"
                 -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -DWORK_DIR=${PROJECT_BINARY_DIR}/consumer_check
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)

# The figure tools of tools/ on small result folders the program writes (Debian's python3-matplotlib, which is
# installed for the system interpreter).
find_program(HELITRACK_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
# Not in the sanitizer build: the Python tools are the same there, and the CLI paths they drive are the sanitized
# CLI tests' (it keeps CI's sanitizer phase shorter).
if(HELITRACK_SYSTEM_PYTHON AND NOT HELITRACK_SANITIZE)
  add_test(NAME python_plot_tools
           COMMAND ${HELITRACK_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_plot_tools.py
                   $<TARGET_FILE:helitrack_cli>)
endif()

# The MPI study runner: 1 process, 1 rank and 2 ranks give the same files (only when MPI is found).
if(TARGET helitrack_mpi)
  add_test(NAME mpi_study_identity
           COMMAND ${CMAKE_COMMAND}
                   -DCLI=$<TARGET_FILE:helitrack_cli>
                   -DMPIEXEC=${MPIEXEC_EXECUTABLE}
                   -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                   -DWORK_DIR=${PROJECT_BINARY_DIR}/mpi_check
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/mpi/mpi_identity.cmake)
  if(HELITRACK_SANITIZE)
    # Open MPI's own start-up allocations are reported by LeakSanitizer; the study's memory errors are still caught.
    set_tests_properties(mpi_study_identity PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
  endif()
endif()

# The figure scripts (tools/*.py) against small results, with the system interpreter that has matplotlib and pytest.
find_program(HELITRACK_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(HELITRACK_SYSTEM_PYTHON AND NOT HELITRACK_SANITIZE)
  add_test(NAME plot_suite_py COMMAND ${HELITRACK_SYSTEM_PYTHON} -m pytest -q ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_plot_suite.py
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endif()

# The run report in a real browser (docs/report.md): Debian's chromium, headless, driven by puppeteer-core from
# web/node_modules (scripts/install-deps.sh installs both). A missing node, chromium or node_modules fails the test;
# nothing is skipped. Not in the sanitizer build (like the Python tools): the report writer's C++ runs there in the
# sanitized CLI tests (report_test.cpp).
if(NOT HELITRACK_SANITIZE)
  find_program(HELITRACK_NODE NAMES node nodejs)
  add_test(NAME report_browser
           COMMAND ${HELITRACK_NODE} ${PROJECT_SOURCE_DIR}/web/test/report_browser_test.mjs
                   --cli $<TARGET_FILE:helitrack_cli> --source ${PROJECT_SOURCE_DIR}
                   --work ${PROJECT_BINARY_DIR}/report_check)
  set_tests_properties(report_browser PROPERTIES TIMEOUT 300)
  # `export --format mcap` read back by @mcap/core (web/node_modules, the same lock file).
  add_test(NAME mcap_export
           COMMAND ${HELITRACK_NODE} ${PROJECT_SOURCE_DIR}/web/test/mcap_export_test.mjs
                   --cli $<TARGET_FILE:helitrack_cli> --source ${PROJECT_SOURCE_DIR}
                   --work ${PROJECT_BINARY_DIR}/mcap_check)
  set_tests_properties(mcap_export PROPERTIES TIMEOUT 120)
endif()
