# Helpers shared by every target of the project.
#
# undertow_project_options(<target>): warnings as errors on project code and,
# with UNDERTOW_SANITIZE=ON, ASan + UBSan. Generated code (fastddsgen) does not
# call this for its -Werror part; see idl/CMakeLists.txt.

add_library(undertow_warnings INTERFACE)
target_compile_options(undertow_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Werror)

add_library(undertow_sanitizers INTERFACE)
if(UNDERTOW_SANITIZE)
  # GCC 12 reports false -Wmaybe-uninitialized inside libstdc++ (std::regex,
  # std::function) when instrumented at -O2; keep it a warning-free build.
  target_compile_options(undertow_sanitizers INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
    -Wno-maybe-uninitialized)
  target_link_options(undertow_sanitizers INTERFACE -fsanitize=address,undefined)
endif()

function(undertow_project_options target)
  target_link_libraries(${target} PRIVATE undertow_warnings)
  # Sanitizer flags must reach consumers too, so that every object agrees.
  get_target_property(_type ${target} TYPE)
  if(_type STREQUAL "INTERFACE_LIBRARY")
    target_link_libraries(${target} INTERFACE undertow_sanitizers)
  else()
    target_link_libraries(${target} PUBLIC undertow_sanitizers)
  endif()
endfunction()

# undertow_add_gtest(<name> SOURCES ... LIBS ... [LABELS ...] [TIMEOUT s])
# One GoogleTest executable registered as one ctest test (keeps ctest fast to
# enumerate on 2 cores; gtest filters still work when run by hand).
function(undertow_add_gtest name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  undertow_project_options(${name})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} undertow_test_support GTest::gtest GTest::gtest_main GTest::gmock)
  add_test(NAME ${name} COMMAND ${name} --gtest_color=no)
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${ARG_LABELS}")
endfunction()
