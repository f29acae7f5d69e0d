include(GoogleTest)
file(GLOB PSDTRACE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(psdtrace_tests ${PSDTRACE_TEST_SOURCES})
target_link_libraries(psdtrace_tests PRIVATE psdtrace::core GTest::gtest_main)
target_compile_definitions(psdtrace_tests PRIVATE
  PSDTRACE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../data")
gtest_discover_tests(psdtrace_tests DISCOVERY_TIMEOUT 60)

# The installed core works for a CMake user (find_package(psdtrace), psdtrace::core).
if(PSDTRACE_NATIVE)
  set(_consumer_flags "-march=native")
endif()
add_test(NAME CMakeConsumer.FindPackage
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR}
    -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/../cmake_consumer -DGENERATOR=${CMAKE_GENERATOR}
    -DMAKE_PROGRAM=${CMAKE_MAKE_PROGRAM} "-DCXX_FLAGS=${_consumer_flags}"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/../cmake_consumer/run.cmake)
set_tests_properties(CMakeConsumer.FindPackage PROPERTIES TIMEOUT 300)
