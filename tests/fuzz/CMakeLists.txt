# libFuzzer targets (label fuzz), each fuzzed for a bounded time by ctest
# (run_fuzzer.sh: 10 s, UNDERTOW_FUZZ_SECONDS overrides) from its committed
# corpus (tests/fuzz/corpus/<target>, tests/bpl/corpus for the decoder):
#   bpl_decoder_fuzz  the BPL stream and datagram decoder (tests/bpl/decoder_fuzz.cpp)
#   config_fuzz       the configuration loader: config::Node, the gateway's and the BPL backend's sections
#   idl_fuzz          the IDL sample validators (dds::check) and the conversions of accepted samples
# Built with Debian's clang++ (package clang, libFuzzer from libclang-rt-14-dev,
# both in scripts/deps) through clang_fuzz.sh as compiler and linker launcher:
# the code under test is compiled again by clang with coverage, the libraries
# it calls are linked as built. Off (with a message) if clang++ cannot link a
# libFuzzer program, and in the sanitizer build (UNDERTOW_SANITIZE); -DUNDERTOW_FUZZ=OFF
# turns them off.
option(UNDERTOW_FUZZ "Build the libFuzzer targets with clang++ and fuzz them from ctest (label fuzz)" ON)
if(NOT UNDERTOW_FUZZ OR UNDERTOW_SANITIZE)
  # The sanitizer build's libraries carry GCC's ASan runtime, the fuzzers clang's.
  return()
endif()
find_program(UNDERTOW_CLANGXX NAMES clang++ clang++-14)
set(_fuzz_ok FALSE)
if(UNDERTOW_CLANGXX)
  set(_probe ${CMAKE_CURRENT_BINARY_DIR}/libfuzzer_probe.cpp)
  file(WRITE ${_probe} "#include <cstddef>\n#include <cstdint>\nextern \"C\" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }\n")
  execute_process(COMMAND ${UNDERTOW_CLANGXX} -fsanitize=fuzzer,address,undefined ${_probe} -o ${CMAKE_CURRENT_BINARY_DIR}/libfuzzer_probe
                  RESULT_VARIABLE _probe_rc OUTPUT_QUIET ERROR_QUIET)
  if(_probe_rc EQUAL 0)
    set(_fuzz_ok TRUE)
  endif()
endif()
if(NOT _fuzz_ok)
  message(STATUS "undertow: no clang++ with libFuzzer (Debian: clang libclang-rt-14-dev, see scripts/deps): fuzz targets off")
  return()
endif()

set(_launcher sh ${CMAKE_CURRENT_SOURCE_DIR}/clang_fuzz.sh ${UNDERTOW_CLANGXX})

# undertow_add_fuzzer(<name> SOURCES ... [LIBS ...] [INCLUDES ...] CORPUS <dir>)
function(undertow_add_fuzzer name)
  cmake_parse_arguments(ARG "" "CORPUS" "SOURCES;LIBS;INCLUDES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_compile_features(${name} PRIVATE cxx_std_17)
  target_include_directories(${name} PRIVATE ${ARG_INCLUDES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  set_target_properties(${name} PROPERTIES CXX_COMPILER_LAUNCHER "${_launcher};compile"
                                           CXX_LINKER_LAUNCHER "${_launcher};link")
  add_test(NAME ${name}
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:${name}> 10 ${ARG_CORPUS}
            ${CMAKE_CURRENT_BINARY_DIR}/${name}_work)
  set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT 120)
endfunction()

undertow_add_fuzzer(bpl_decoder_fuzz
  SOURCES ${PROJECT_SOURCE_DIR}/tests/bpl/decoder_fuzz.cpp ${PROJECT_SOURCE_DIR}/common/bpl/src/codec.cpp
  INCLUDES ${PROJECT_SOURCE_DIR}/common/bpl/include
  CORPUS ${PROJECT_SOURCE_DIR}/tests/bpl/corpus)

undertow_add_fuzzer(config_fuzz
  SOURCES config_fuzz.cpp ${PROJECT_SOURCE_DIR}/common/config/src/node.cpp
          ${PROJECT_SOURCE_DIR}/common/config/src/environment.cpp
  INCLUDES ${PROJECT_SOURCE_DIR}/common/config/include
  LIBS undertow::bpl_backend yaml-cpp
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/config_fuzz)

if(TARGET undertow::idl AND TARGET undertow::planner AND TARGET undertow::gateway_core)
  undertow_add_fuzzer(idl_fuzz
    SOURCES idl_fuzz.cpp ${PROJECT_SOURCE_DIR}/services/common/src/conversions.cpp
            ${PROJECT_SOURCE_DIR}/services/common/src/conversions_gateway.cpp
    INCLUDES ${PROJECT_SOURCE_DIR}/services/common/include
    LIBS undertow::idl undertow::math undertow::planner undertow::gateway_core
    CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/idl_fuzz)
endif()
