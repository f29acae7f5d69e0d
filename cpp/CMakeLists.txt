# One static library for the whole core; every area only adds sources under src/<area>/.
file(GLOB_RECURSE PSDTRACE_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(psdtrace_core STATIC ${PSDTRACE_CORE_SOURCES})
add_library(psdtrace::core ALIAS psdtrace_core)
target_include_directories(psdtrace_core
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(psdtrace_core PUBLIC Eigen3::Eigen PRIVATE Ceres::ceres)
target_compile_options(psdtrace_core PRIVATE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic>
  # The core is linked statically into the extension: its own calls need no interposition
  # (GCC otherwise calls even small member functions through the PLT, without inlining).
  $<$<CXX_COMPILER_ID:GNU>:-fno-semantic-interposition>)
target_compile_definitions(psdtrace_core PRIVATE PSDTRACE_VERSION_STRING="${PROJECT_VERSION}")
# Built where it runs (make, pip install from source): use the machine's vector units.
# PUBLIC: everything that includes Eigen and links the core (tests, the extension) must use the
# same ISA, or Eigen's aligned allocation differs across the boundary (double free).
option(PSDTRACE_NATIVE "Compile the core with -march=native" ON)
if(PSDTRACE_NATIVE AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(psdtrace_core PUBLIC -march=native)
endif()
