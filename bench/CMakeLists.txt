find_package(benchmark REQUIRED)
# The baselines (PCL's own plane segmentation) are linked here only, never into core.
find_package(PCL 1.13 REQUIRED COMPONENTS common features segmentation sample_consensus filters)
add_executable(furnigraph-bench bench_main.cpp bench_sim.cpp bench_extract.cpp bench_author.cpp bench_detect.cpp)
target_link_libraries(furnigraph-bench PRIVATE furnigraph_core furnigraph_sim benchmark::benchmark
  pcl_common pcl_features pcl_segmentation pcl_sample_consensus pcl_filters)
target_include_directories(furnigraph-bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(furnigraph-bench PRIVATE FG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
furnigraph_warnings(furnigraph-bench)
