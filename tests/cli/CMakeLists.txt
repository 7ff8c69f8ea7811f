find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME cli_end_to_end
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.py $<TARGET_FILE:furnigraph-cli>
                 ${PROJECT_SOURCE_DIR}/tests/data)
set_tests_properties(cli_end_to_end PROPERTIES LABELS cli TIMEOUT 900)
