find_package(benchmark REQUIRED)
file(GLOB HELITRACK_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_benchmark.cpp)
if(HELITRACK_BENCH_SOURCES)
  add_executable(helitrack_bench ${HELITRACK_BENCH_SOURCES})
  target_link_libraries(helitrack_bench PRIVATE helitrack helitrack_io helitrack_study helitrack_analysis helitrack_identify
                        benchmark::benchmark benchmark::benchmark_main
                        helitrack_warnings)
  target_compile_definitions(helitrack_bench PRIVATE HELITRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(helitrack_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # tests/support/*.hpp
  if(TARGET dlib::dlib)
    target_link_libraries(helitrack_bench PRIVATE dlib::dlib)
  endif()
endif()
