# A small project that uses the installed C++ core the way a CMake user would.
cmake_minimum_required(VERSION 3.18)
project(psdtrace_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(psdtrace 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE psdtrace::core)
