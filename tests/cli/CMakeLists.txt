# Debian's python3 (it has python3-jsonschema from scripts/packages.txt), else any python3.
find_program(FG_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT FG_PYTHON)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  set(FG_PYTHON ${Python3_EXECUTABLE})
endif()
add_test(NAME cli_end_to_end
         COMMAND ${FG_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.py $<TARGET_FILE:furnigraph-cli>
                 ${PROJECT_SOURCE_DIR}/tests/data)
math(EXPR fg_cli_timeout "900 * ${FG_TIMEOUT_SCALE}")
set_tests_properties(cli_end_to_end PROPERTIES LABELS cli TIMEOUT ${fg_cli_timeout})
# The bad-input corpus through every command, failed writes, unreadable files, the point limit.
add_test(NAME cli_bad_corpus
         COMMAND ${FG_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_bad_corpus.py $<TARGET_FILE:furnigraph-cli>
                 ${PROJECT_SOURCE_DIR}/tests/data ${PROJECT_SOURCE_DIR}/models)
set_tests_properties(cli_bad_corpus PROPERTIES LABELS "cli;reliability" TIMEOUT ${fg_cli_timeout})
# The shipped models are what scripts/make-models makes with the current code (timings aside).
add_test(NAME models_reproducible
         COMMAND ${FG_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_models_reproducible.py $<TARGET_FILE:furnigraph-cli>
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(models_reproducible PROPERTIES LABELS cli TIMEOUT ${fg_cli_timeout})
# What attacking the tools found: non-UTF-8 text, signals, races, odd outputs, bounds (docs/RELIABILITY.md).
add_test(NAME cli_reliability
         COMMAND ${FG_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_reliability.py $<TARGET_FILE:furnigraph-cli>
                 ${PROJECT_SOURCE_DIR}/tests/data ${PROJECT_SOURCE_DIR}/models)
set_tests_properties(cli_reliability PROPERTIES LABELS "cli;reliability" TIMEOUT ${fg_cli_timeout})
