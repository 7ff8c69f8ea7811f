# Sanitized (Debug, ASan + UBSan) builds run 5-10x slower: their tests get longer timeouts.
if(FURNIGRAPH_SANITIZE)
  set(FG_TIMEOUT_SCALE 4)
else()
  set(FG_TIMEOUT_SCALE 1)
endif()
add_subdirectory(core)
add_subdirectory(cli)
if(FURNIGRAPH_BUILD_UI)
  add_subdirectory(ui)
endif()
add_subdirectory(consumer)

# The repository reads as reference: no numbered work-period references in any tracked text.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME repository_no_worklog_refs
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/repo/check_worklog_refs.py ${PROJECT_SOURCE_DIR})
set_tests_properties(repository_no_worklog_refs PROPERTIES LABELS repo TIMEOUT 60)
# Every parameter's flag is its field's name, or the pair is listed (docs/ARCHITECTURE.md "Parameters").
add_test(NAME repository_param_names
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/repo/check_param_names.py ${PROJECT_SOURCE_DIR})
set_tests_properties(repository_param_names PROPERTIES LABELS repo TIMEOUT 60)
# No function over 120 lines beyond those listed in scripts/long-functions.txt (which only shrinks).
add_test(NAME repository_function_lengths
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/function-lengths --check
                 ${PROJECT_SOURCE_DIR}/scripts/long-functions.txt)
set_tests_properties(repository_function_lengths PROPERTIES LABELS repo TIMEOUT 60)
# Every C++ file formatted as .clang-format says (clang-format 14: another version formats
# differently, so the test fails rather than judge with one).
find_program(FG_CLANG_FORMAT NAMES clang-format-14)
if(FG_CLANG_FORMAT)
  add_test(NAME repository_clang_format
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/repo/check_format.py ${FG_CLANG_FORMAT}
                   ${PROJECT_SOURCE_DIR})
else()
  add_test(NAME repository_clang_format COMMAND ${CMAKE_COMMAND} -E echo
           "clang-format-14 not found: scripts/setup installs it (scripts/packages.txt)")
  set_tests_properties(repository_clang_format PROPERTIES WILL_FAIL TRUE)
endif()
set_tests_properties(repository_clang_format PROPERTIES LABELS repo TIMEOUT 120)

# Fuzz targets (docs/RELIABILITY.md "Fuzzing"): their own project, built with clang (libFuzzer, ASan,
# UBSan) as part of this build; each runs for about a minute over its committed corpus in the tests.
if(FURNIGRAPH_FUZZ)
  find_program(FG_CLANGXX NAMES clang++-14 clang++)
  if(NOT FG_CLANGXX)
    message(FATAL_ERROR "FURNIGRAPH_FUZZ needs clang++ (Debian: clang-14 libclang-rt-14-dev), or -DFURNIGRAPH_FUZZ=OFF")
  endif()
  include(ExternalProject)
  ExternalProject_Add(fuzzers
    SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/fuzz
    BINARY_DIR ${PROJECT_BINARY_DIR}/fuzz
    CMAKE_ARGS -DCMAKE_CXX_COMPILER=${FG_CLANGXX} -DCMAKE_BUILD_TYPE=RelWithDebInfo
               -DCMAKE_CXX_COMPILER_LAUNCHER=${CCACHE_PROGRAM}
    BUILD_ALWAYS ON
    INSTALL_COMMAND ""
    USES_TERMINAL_BUILD ON)
  set(FG_FUZZ_SECONDS 60 CACHE STRING "How long each fuzz smoke test runs [s]")
  foreach(t pcd ply model png)
    add_test(NAME fuzz_${t}_smoke
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run.sh ${PROJECT_BINARY_DIR}/fuzz/fuzz_${t} ${FG_FUZZ_SECONDS}
                     ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${t} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/dict/${t}.dict)
    set_tests_properties(fuzz_${t}_smoke PROPERTIES LABELS "fuzz;reliability" TIMEOUT 600)
  endforeach()
endif()
