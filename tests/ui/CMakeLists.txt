find_package(Qt5 5.15 REQUIRED COMPONENTS Test)
math(EXPR fg_ui_timeout "600 * ${FG_TIMEOUT_SCALE}")
math(EXPR fg_stall_limit "1000 * ${FG_TIMEOUT_SCALE}")
add_executable(furnigraph_ui_tests test_main_window.cpp)
set_target_properties(furnigraph_ui_tests PROPERTIES AUTOMOC ON)
target_link_libraries(furnigraph_ui_tests PRIVATE furnigraph_ui Qt5::Test)
target_compile_definitions(furnigraph_ui_tests PRIVATE
  FG_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
  FG_DEMO_CLOUD="${PROJECT_SOURCE_DIR}/resources/demo/chair_views/view_00.pcd"
  FG_DEMO_DIR="${PROJECT_SOURCE_DIR}/resources/demo/chair_views"
  FG_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
  FG_GUI_EXE="$<TARGET_FILE:furnigraph>")
add_test(NAME ui_main_window COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/with_display.sh $<TARGET_FILE:furnigraph_ui_tests>)
set_tests_properties(ui_main_window PROPERTIES LABELS ui TIMEOUT ${fg_ui_timeout}
                     ENVIRONMENT "QT_LOGGING_RULES=qt.qpa.*=false")

# The ui job runner: no window, no display needed.
add_executable(furnigraph_jobs_tests test_job_runner.cpp)
set_target_properties(furnigraph_jobs_tests PROPERTIES AUTOMOC ON)
target_link_libraries(furnigraph_jobs_tests PRIVATE furnigraph_ui Qt5::Test)
add_test(NAME ui_job_runner COMMAND $<TARGET_FILE:furnigraph_jobs_tests>)
set_tests_properties(ui_job_runner PROPERTIES LABELS ui TIMEOUT ${fg_ui_timeout})

# The workbench's project file: no window.
add_executable(furnigraph_project_tests test_project.cpp)
set_target_properties(furnigraph_project_tests PROPERTIES AUTOMOC ON)
target_link_libraries(furnigraph_project_tests PRIVATE furnigraph_ui Qt5::Test)
add_test(NAME ui_project_file COMMAND $<TARGET_FILE:furnigraph_project_tests>)
set_tests_properties(ui_project_file PROPERTIES LABELS ui TIMEOUT ${fg_ui_timeout})

add_executable(furnigraph_workbench_tests test_workbench.cpp)
set_target_properties(furnigraph_workbench_tests PROPERTIES AUTOMOC ON)
target_link_libraries(furnigraph_workbench_tests PRIVATE furnigraph_ui Qt5::Test)
target_compile_definitions(furnigraph_workbench_tests PRIVATE
  FG_DEMO_DIR="${PROJECT_SOURCE_DIR}/resources/demo/chair_views"
  FG_BASELINE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/baselines"
  FG_CLI_EXE="$<TARGET_FILE:furnigraph-cli>"
  FG_GUI_EXE="$<TARGET_FILE:furnigraph>"
  FG_STALL_LIMIT_MS=${fg_stall_limit})
add_dependencies(furnigraph_workbench_tests furnigraph-cli furnigraph)
add_test(NAME ui_workbench COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/with_display.sh $<TARGET_FILE:furnigraph_workbench_tests>)
# Alone: it reports how long the GUI thread is held while 2.4 M points load and the pipeline runs.
set_tests_properties(ui_workbench PROPERTIES LABELS ui TIMEOUT ${fg_ui_timeout} RUN_SERIAL TRUE
                     ENVIRONMENT "QT_LOGGING_RULES=qt.qpa.*=false")

add_executable(furnigraph_inspector_tests test_inspector.cpp)
set_target_properties(furnigraph_inspector_tests PROPERTIES AUTOMOC ON)
target_link_libraries(furnigraph_inspector_tests PRIVATE furnigraph_ui Qt5::Test)
target_compile_definitions(furnigraph_inspector_tests PRIVATE
  FG_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
  FG_BASELINE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/baselines"
  FG_CLI_EXE="$<TARGET_FILE:furnigraph-cli>"
  FG_GUI_EXE="$<TARGET_FILE:furnigraph>")
add_dependencies(furnigraph_inspector_tests furnigraph-cli furnigraph)
add_test(NAME ui_inspector COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/with_display.sh $<TARGET_FILE:furnigraph_inspector_tests>)
set_tests_properties(ui_inspector PROPERTIES LABELS ui TIMEOUT ${fg_ui_timeout}
                     ENVIRONMENT "QT_LOGGING_RULES=qt.qpa.*=false")
