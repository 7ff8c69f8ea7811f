# A robot's own detector: links FurniGraph::core only (no Qt, no VTK).
cmake_minimum_required(VERSION 3.16)
project(furnigraph_consumer CXX)
find_package(FurniGraph 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE FurniGraph::core)
target_compile_features(consumer PRIVATE cxx_std_17)
