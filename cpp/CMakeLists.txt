include(GNUInstallDirs)
# One static library for the whole core; every area only adds sources under src/<area>/.
file(GLOB_RECURSE PSDTRACE_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(psdtrace_core STATIC ${PSDTRACE_CORE_SOURCES})
add_library(psdtrace::core ALIAS psdtrace_core)
if(PSDTRACE_SANITIZE)
  # The Ceres autodiff fits take half of the sanitized tree's compile time at -O1 and their tests
  # a few seconds at any level: -O0 there (the last -O wins).
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/fit.cpp
                              ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration/arm_fit.cpp PROPERTIES COMPILE_OPTIONS -O0)
endif()
set_target_properties(psdtrace_core PROPERTIES EXPORT_NAME core)
target_include_directories(psdtrace_core
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(psdtrace_core PUBLIC Eigen3::Eigen PRIVATE Ceres::ceres)
target_compile_options(psdtrace_core PRIVATE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic>)
target_compile_definitions(psdtrace_core PRIVATE PSDTRACE_VERSION_STRING="${PROJECT_VERSION}")
# The simulator's per-substep code (src/sim): hidden symbols, so calls between its functions are
# direct (no PLT through the Python extension) and may be inlined; no errno from libm (nothing
# reads it), so its loops over sqrt/nearbyint vectorise. Only this area: elsewhere a changed
# inlining would change bit-exact results other tests pin down.
file(GLOB PSDTRACE_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/sim/*.cpp)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(${PSDTRACE_SIM_SOURCES} PROPERTIES COMPILE_OPTIONS "-fvisibility=hidden;-fno-math-errno")
endif()
# Off by default, so that a wheel or library built on one machine runs on another; `make` turns
# it on for the machine it builds on. PUBLIC: everything that includes Eigen and links the core
# (tests, the extension, a CMake consumer) must use the same ISA, or Eigen's aligned allocation
# differs across the boundary (double free).
option(PSDTRACE_NATIVE "Compile the core with -march=native (this machine's vector units only)" OFF)
if(PSDTRACE_NATIVE AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(psdtrace_core PUBLIC -march=native)
endif()

# The C++ core for CMake users: `find_package(psdtrace)` then `target_link_libraries(app
# psdtrace::core)`, component `psdtrace_sdk`. Not part of the Python wheel: in a
# scikit-build-core tree the rules exist only once the tests are configured there too (`make
# ctest` builds them in the extension's Release tree; its CMakeConsumer test installs this
# component), and they are excluded from the wheel's install.
if(NOT SKBUILD OR PSDTRACE_BUILD_TESTS)
  set(_psdtrace_sdk COMPONENT psdtrace_sdk)
  if(SKBUILD)
    list(APPEND _psdtrace_sdk EXCLUDE_FROM_ALL)
  endif()
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  install(TARGETS psdtrace_core EXPORT psdtraceTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} ${_psdtrace_sdk}
    INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(DIRECTORY include/psdtrace DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} ${_psdtrace_sdk})
  install(EXPORT psdtraceTargets NAMESPACE psdtrace:: FILE psdtraceTargets.cmake
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/psdtrace ${_psdtrace_sdk})
  configure_package_config_file(${CMAKE_CURRENT_SOURCE_DIR}/psdtraceConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/psdtraceConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/psdtrace)
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/psdtraceConfigVersion.cmake
    VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/psdtraceConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/psdtraceConfigVersion.cmake
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/psdtrace ${_psdtrace_sdk})
endif()
