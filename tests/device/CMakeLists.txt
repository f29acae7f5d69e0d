# Tests of the C device library (cpp/device): plain C99 executables registered with ctest, each
# built with -Wall -Wextra -Werror -pedantic -std=c99 and again under ASan + UBSan; the golden
# vectors also with the bitwise CRC and a 64-byte receive buffer; the differential fuzz against
# the host's Python FrameDecoder through ctypes.
set(DEVICE_DIR ${PROJECT_SOURCE_DIR}/cpp/device)
find_package(Python3 COMPONENTS Interpreter REQUIRED)
if(NOT PSDTRACE_TEST_PYTHON)
  set(PSDTRACE_TEST_PYTHON ${Python3_EXECUTABLE})  # needs numpy and cobs for the fuzz test
endif()

set(GOLDEN_JSON ${PROJECT_SOURCE_DIR}/tests/data/protocol_golden.json)
set(GOLDEN_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/golden_vectors.h)
add_custom_command(
  OUTPUT ${GOLDEN_HEADER}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/generated
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/gen_golden.py ${GOLDEN_JSON} ${GOLDEN_HEADER}
  DEPENDS ${GOLDEN_JSON} ${CMAKE_CURRENT_SOURCE_DIR}/gen_golden.py
  COMMENT "golden protocol vectors -> C")
add_custom_target(device_golden_header DEPENDS ${GOLDEN_HEADER})

set(SANITIZE ${PSDTRACE_SANITIZE_FLAGS})  # the top-level CMakeLists.txt

# device_test(NAME SOURCES... [DEFINES d...] [SANITIZE] [ARGS a...])
function(device_test name)
  cmake_parse_arguments(T "SANITIZE" "" "SOURCES;DEFINES;ARGS" ${ARGN})
  add_executable(${name} ${T_SOURCES} ${DEVICE_DIR}/psdtrace_device.c)
  set_target_properties(${name} PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  target_include_directories(${name} PRIVATE ${DEVICE_DIR} ${DEVICE_DIR}/example ${CMAKE_CURRENT_BINARY_DIR}/generated)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Werror -pedantic)
  target_compile_definitions(${name} PRIVATE ${T_DEFINES})
  add_dependencies(${name} device_golden_header)
  if(T_SANITIZE)
    target_compile_options(${name} PRIVATE ${SANITIZE} -O1 -g)
    target_link_options(${name} PRIVATE ${SANITIZE})
  endif()
  add_test(NAME ${name} COMMAND ${name} ${T_ARGS})
  set_tests_properties(${name} PROPERTIES LABELS device)
endfunction()

foreach(variant plain asan)
  if(variant STREQUAL "asan")
    set(flag SANITIZE)
  else()
    set(flag "")
  endif()
  device_test(device_golden_${variant} ${flag} SOURCES test_device_golden.c)
  device_test(device_session_${variant} ${flag} SOURCES test_device_session.c)
  device_test(device_example_${variant} ${flag}
              SOURCES ${DEVICE_DIR}/example/firmware.c ${DEVICE_DIR}/example/board_host.c)
endforeach()
device_test(device_golden_bitwise_crc SOURCES test_device_golden.c DEFINES PSDTRACE_DEVICE_CRC_TABLE=0)
device_test(device_golden_small_buffers SANITIZE SOURCES test_device_golden.c
            DEFINES PSDTRACE_DEVICE_RX_PAYLOAD_MAX=64 PSDTRACE_DEVICE_MAX_JOINTS=3 PSDTRACE_DEVICE_MAX_FORCE_CHANNELS=2)
device_test(device_session_small_buffers SANITIZE SOURCES test_device_session.c
            DEFINES PSDTRACE_DEVICE_RX_PAYLOAD_MAX=64 PSDTRACE_DEVICE_MAX_JOINTS=3 PSDTRACE_DEVICE_RX_RING=128
                    PSDTRACE_DEVICE_TX_RING=512)
device_test(device_fuzz_plain SOURCES test_device_fuzz.c ARGS 1000000 1)
device_test(device_fuzz_asan SANITIZE SOURCES test_device_fuzz.c ARGS 300000 2)

# the receiver against the host's FrameDecoder: same frames accepted, same counters (not in a
# sanitizer build: an ASan-built shared library cannot be loaded into an uninstrumented Python)
if(NOT CMAKE_C_FLAGS MATCHES "-fsanitize")
  add_test(NAME device_fuzz_against_host
           COMMAND ${PSDTRACE_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_against_host.py
                   --library $<TARGET_FILE:psdtrace_device_host>
                   --protocol ${PROJECT_SOURCE_DIR}/python/psdtrace/hardware/protocol.py
                   --frames 1000000 --seed 1)
  set_tests_properties(device_fuzz_against_host PROPERTIES LABELS device TIMEOUT 600)
endif()
