cmake_minimum_required(VERSION 3.18)
project(psdtrace VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# SKBUILD is "2" under scikit-build-core: test it directly, never through option().
if(SKBUILD)
  set(_psdtrace_python_default ON)
  set(_psdtrace_tests_default OFF)
else()
  set(_psdtrace_python_default OFF)
  set(_psdtrace_tests_default ON)
endif()
option(PSDTRACE_BUILD_PYTHON "Build the psdtrace._core extension" ${_psdtrace_python_default})
option(PSDTRACE_BUILD_TESTS "Build the GoogleTest suite" ${_psdtrace_tests_default})
if(SKBUILD)
  # A tree first configured by plain CMake (PSDTRACE_BUILD_PYTHON cached OFF) and then built by
  # scikit-build-core (`make` builds the extension and the C++ tests in one tree) must still
  # build the extension: a cached OFF would give a wheel without it.
  set(PSDTRACE_BUILD_PYTHON ON CACHE BOOL "Build the psdtrace._core extension" FORCE)
endif()

# The C++ tests again under AddressSanitizer + UndefinedBehaviorSanitizer (`make check-sanitizers`,
# part of `make test`): the core and tests/cpp only. The device library's tests build their own
# sanitized variants in the ordinary tree (tests/device), and the CMake consumer is not rerun.
option(PSDTRACE_SANITIZE "Build the core and its C++ tests with ASan + UBSan (any report fails)" OFF)
set(PSDTRACE_SANITIZE_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
if(PSDTRACE_SANITIZE)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    message(FATAL_ERROR "PSDTRACE_SANITIZE needs GCC or Clang")
  endif()
  if(PSDTRACE_BUILD_PYTHON)
    message(FATAL_ERROR "PSDTRACE_SANITIZE builds the C++ tests only (PSDTRACE_BUILD_PYTHON=OFF)")
  endif()
  add_compile_options(${PSDTRACE_SANITIZE_FLAGS})
  add_link_options(${PSDTRACE_SANITIZE_FLAGS})
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)

add_subdirectory(cpp)
if(NOT PSDTRACE_SANITIZE)
  add_subdirectory(cpp/device)
endif()

if(PSDTRACE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests/cpp)
  if(NOT PSDTRACE_SANITIZE)
    add_subdirectory(tests/device)
  endif()
endif()

if(PSDTRACE_BUILD_PYTHON)
  find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 2.12 CONFIG REQUIRED)
  file(GLOB PSDTRACE_BINDING_SOURCES CONFIGURE_DEPENDS python/bindings/*.cpp)
  pybind11_add_module(_core MODULE ${PSDTRACE_BINDING_SOURCES})
  target_link_libraries(_core PRIVATE psdtrace::core psdtrace_device_sim)
  target_compile_definitions(_core PRIVATE PSDTRACE_VERSION="${PROJECT_VERSION}")
  install(TARGETS _core LIBRARY DESTINATION psdtrace)
  # The device library: its sources for firmware authors and `psdtrace bench device` (compiled
  # at -Os there), and a host build with cycle-count helpers (ctypes).
  install(TARGETS psdtrace_device_host LIBRARY DESTINATION psdtrace/device)
  install(FILES cpp/device/psdtrace_device.h cpp/device/psdtrace_device.c cpp/device/host/psdtrace_device_host.c
          DESTINATION psdtrace/device)
  # The example configs travel with the package (psdtrace demo runs them).
  install(DIRECTORY examples/ DESTINATION psdtrace/examples FILES_MATCHING PATTERN "*.toml")
endif()
