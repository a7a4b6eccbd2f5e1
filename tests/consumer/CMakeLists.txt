# An outside project that uses the installed helitrack package.
cmake_minimum_required(VERSION 3.25)
project(helitrack_consumer LANGUAGES CXX)
find_package(helitrack 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE helitrack::helitrack)
