# The device side of the wire protocol (C99, for firmware): docs/firmware.md.
# psdtrace_device: the library as a firmware would build it (default sizes, warnings as errors).
# psdtrace_device_sim_c: the same sources with the reference device's sizes (a TX ring as large
#   as the emulator's output queue), for psdtrace-device-sim (linked into the extension).
# psdtrace_device_host: a shared host build plus helpers (ctypes tests, psdtrace bench device).
set(PSDTRACE_DEVICE_C_WARNINGS -Wall -Wextra -Werror -pedantic)

function(psdtrace_device_c_target name type)
  add_library(${name} ${type} ${ARGN})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_FUNCTION_LIST_DIR})
  set_target_properties(${name} PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF
                                           POSITION_INDEPENDENT_CODE ON)
  target_compile_options(${name} PRIVATE ${PSDTRACE_DEVICE_C_WARNINGS})
endfunction()

psdtrace_device_c_target(psdtrace_device STATIC ${CMAKE_CURRENT_SOURCE_DIR}/psdtrace_device.c)

psdtrace_device_c_target(psdtrace_device_sim_c STATIC ${CMAKE_CURRENT_SOURCE_DIR}/psdtrace_device.c)
target_compile_definitions(psdtrace_device_sim_c PUBLIC PSDTRACE_DEVICE_TX_RING=262144
                                                        PSDTRACE_DEVICE_RX_RING=65536)

psdtrace_device_c_target(psdtrace_device_host SHARED ${CMAKE_CURRENT_SOURCE_DIR}/psdtrace_device.c
                         ${CMAKE_CURRENT_SOURCE_DIR}/host/psdtrace_device_host.c)
set_target_properties(psdtrace_device_host PROPERTIES C_EXTENSIONS ON)  # rdtsc intrinsics

# The reference device's loop: the C library around the C++ plant.
add_library(psdtrace_device_sim STATIC ${CMAKE_CURRENT_SOURCE_DIR}/sim/device_sim.cpp)
target_include_directories(psdtrace_device_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/sim)
target_link_libraries(psdtrace_device_sim PUBLIC psdtrace::core psdtrace_device_sim_c)
target_compile_options(psdtrace_device_sim PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic>)
