find_package(benchmark REQUIRED)
add_executable(furnigraph-bench bench_main.cpp bench_sim.cpp)
target_link_libraries(furnigraph-bench PRIVATE furnigraph_core benchmark::benchmark)
furnigraph_warnings(furnigraph-bench)
