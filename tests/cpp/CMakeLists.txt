include(GoogleTest)
file(GLOB PSDTRACE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(psdtrace_tests ${PSDTRACE_TEST_SOURCES})
target_link_libraries(psdtrace_tests PRIVATE psdtrace::core GTest::gtest_main)
target_compile_definitions(psdtrace_tests PRIVATE
  PSDTRACE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../data")
gtest_discover_tests(psdtrace_tests DISCOVERY_TIMEOUT 60)
