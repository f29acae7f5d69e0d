include(GoogleTest)
file(GLOB PSDTRACE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(psdtrace_tests ${PSDTRACE_TEST_SOURCES})
# Ceres and the core's private headers (src/<area>/detail/): the gradient checks of the
# hand-written Jacobians and the closed-form models.
target_include_directories(psdtrace_tests PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src)
target_link_libraries(psdtrace_tests PRIVATE psdtrace::core Ceres::ceres GTest::gtest_main)
target_compile_definitions(psdtrace_tests PRIVATE
  PSDTRACE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../data")
gtest_discover_tests(psdtrace_tests DISCOVERY_TIMEOUT 60)

# Allocation counting replaces the global operator new: its own binary.
add_executable(psdtrace_alloc_tests ${CMAKE_CURRENT_SOURCE_DIR}/alloc_online_estimator.cpp)
target_link_libraries(psdtrace_alloc_tests PRIVATE psdtrace::core GTest::gtest_main)
gtest_discover_tests(psdtrace_alloc_tests DISCOVERY_TIMEOUT 60)

# The installed core works for a CMake user (find_package(psdtrace), psdtrace::core).
if(PSDTRACE_SANITIZE)
  return()  # the sanitizer tree reruns the tests above only
endif()
if(PSDTRACE_NATIVE)
  set(_consumer_flags "-march=native")
endif()
add_test(NAME CMakeConsumer.FindPackage
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR}
    -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/../cmake_consumer -DGENERATOR=${CMAKE_GENERATOR}
    -DMAKE_PROGRAM=${CMAKE_MAKE_PROGRAM} "-DCXX_FLAGS=${_consumer_flags}"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/../cmake_consumer/run.cmake)
set_tests_properties(CMakeConsumer.FindPackage PROPERTIES TIMEOUT 300)
