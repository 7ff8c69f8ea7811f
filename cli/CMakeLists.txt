# furnigraph_cli: the furnigraph-cli commands (CLI11 + nlohmann-json over core).
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
add_library(furnigraph_cli STATIC cli.cpp common.cpp cmd_info.cpp cmd_level.cpp cmd_simulate.cpp cmd_extract.cpp cmd_model.cpp cmd_author.cpp cmd_detect.cpp)
target_include_directories(furnigraph_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(furnigraph_cli PUBLIC furnigraph_core PRIVATE furnigraph_sim CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(furnigraph_cli PRIVATE FURNIGRAPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
furnigraph_warnings(furnigraph_cli)
