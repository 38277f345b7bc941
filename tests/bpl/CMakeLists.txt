# --- BPL codec (pure)
undertow_add_gtest(bpl_codec_test SOURCES codec_test.cpp
  LIBS undertow::bpl
  LABELS unit TIMEOUT 60)

# --- transports: serial over a pty pair, UDP on loopback
undertow_add_gtest(bpl_transport_test SOURCES transport_test.cpp
  LIBS undertow::bpl
  LABELS unit TIMEOUT 60)

# --- BPL backend against the emulator process (loopback UDP, pty)
undertow_add_gtest(bpl_backend_test SOURCES backend_test.cpp
  LIBS undertow::bpl_backend undertow::mujoco_backend undertow::config
  LABELS integration TIMEOUT 120)
add_dependencies(bpl_backend_test bpl-emulator)
target_compile_definitions(bpl_backend_test PRIVATE BPL_EMULATOR_PATH="$<TARGET_FILE:bpl-emulator>")

# --- hostile and broken input on the BPL path (scripted arm, emulator process)
undertow_add_gtest(bpl_hostile_test SOURCES hostile_test.cpp
  LIBS undertow::bpl_backend undertow::gateway_core undertow::config
  LABELS integration TIMEOUT 120)
add_dependencies(bpl_hostile_test bpl-emulator)
target_compile_definitions(bpl_hostile_test PRIVATE
  BPL_EMULATOR_PATH="$<TARGET_FILE:bpl-emulator>" UNDERTOW_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")

# --- registration by linking the object library only
undertow_add_gtest(bpl_autoregister_test SOURCES autoregister_test.cpp
  LIBS undertow::bpl_autoregister undertow::gateway_core
  LABELS unit TIMEOUT 30)

# --- the whole campaign through BPL (emulator on 127.0.0.1:6789) vs the direct MuJoCo backend
undertow_add_gtest(bpl_campaign_test SOURCES campaign_bpl_test.cpp
  LIBS undertow::bpl_backend undertow::in_process_executor undertow::mujoco_autoregister undertow::config
  LABELS integration slow TIMEOUT 600)
add_dependencies(bpl_campaign_test bpl-emulator)
target_compile_definitions(bpl_campaign_test PRIVATE BPL_EMULATOR_PATH="$<TARGET_FILE:bpl-emulator>")

# --- libFuzzer target for the decoder (clang only). Built when the compiler is
# clang, or with -DUNDERTOW_BPL_FUZZ=ON (then clang++ builds it beside the main
# compiler: the codec has no dependencies). ctest only replays the committed
# corpus (tests/bpl/corpus, -runs=0); fuzz by hand for a bounded time:
#   build/tests/bpl/bpl_decoder_fuzzer -max_total_time=60 fuzz_work tests/bpl/corpus
option(UNDERTOW_BPL_FUZZ "Build the BPL decoder libFuzzer target with clang++ and run it from ctest" OFF)
set(_bpl_fuzz_sources ${PROJECT_SOURCE_DIR}/common/bpl/src/codec.cpp ${CMAKE_CURRENT_SOURCE_DIR}/decoder_fuzz.cpp)
set(_bpl_fuzz_flags -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
set(_bpl_fuzz_exe "")
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_executable(bpl_decoder_fuzz ${_bpl_fuzz_sources})
  target_include_directories(bpl_decoder_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/common/bpl/include)
  target_compile_options(bpl_decoder_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(bpl_decoder_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
  set(_bpl_fuzz_exe $<TARGET_FILE:bpl_decoder_fuzz>)
elseif(UNDERTOW_BPL_FUZZ)
  find_program(UNDERTOW_CLANGXX NAMES clang++ clang++-14 REQUIRED)
  set(_bpl_fuzz_exe ${CMAKE_CURRENT_BINARY_DIR}/bpl_decoder_fuzzer)
  add_custom_command(OUTPUT ${_bpl_fuzz_exe}
    COMMAND ${UNDERTOW_CLANGXX} ${_bpl_fuzz_flags} -I${PROJECT_SOURCE_DIR}/common/bpl/include
            ${_bpl_fuzz_sources} -o ${_bpl_fuzz_exe}
    DEPENDS ${_bpl_fuzz_sources} ${PROJECT_SOURCE_DIR}/common/bpl/include/undertow/bpl/codec.hpp
    COMMENT "clang++ libFuzzer: bpl_decoder_fuzz")
  add_custom_target(bpl_decoder_fuzz ALL DEPENDS ${_bpl_fuzz_exe})
endif()
if(_bpl_fuzz_exe)
  add_test(NAME bpl_decoder_fuzz
    COMMAND sh -c "exec \"$0\" -runs=0 -rss_limit_mb=1024 \"$1\""
            ${_bpl_fuzz_exe} ${CMAKE_CURRENT_SOURCE_DIR}/corpus
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(bpl_decoder_fuzz PROPERTIES TIMEOUT 60 LABELS fuzz)
endif()
