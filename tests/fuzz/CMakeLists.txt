# The libFuzzer target of the settings loaders (HELITRACK_FUZZ=ON, a clang build; tests/fuzz/run_fuzz.sh).
add_executable(helitrack_fuzz_config fuzz_config.cpp)
target_link_libraries(helitrack_fuzz_config PRIVATE helitrack_io helitrack_warnings)
target_compile_definitions(helitrack_fuzz_config PRIVATE HELITRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(helitrack_fuzz_config PRIVATE -fsanitize=undefined)
target_link_options(helitrack_fuzz_config PRIVATE -fsanitize=fuzzer)
