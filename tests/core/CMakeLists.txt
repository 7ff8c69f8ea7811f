find_package(GTest REQUIRED)
find_package(PCL 1.13 REQUIRED COMPONENTS common io kdtree)  # io only as a test oracle (it links VTK); kdtree: FLANN for nn.h

add_executable(furnigraph_core_tests test_io.cpp test_level.cpp test_pcl_oracle.cpp test_sim.cpp test_corpus.cpp test_components.cpp test_graph.cpp test_segment.cpp test_register.cpp test_detect.cpp test_graph_edit.cpp test_nn.cpp test_select.cpp test_reliability.cpp test_verify.cpp test_extract_stages.cpp)
target_link_libraries(furnigraph_core_tests PRIVATE furnigraph_core furnigraph_sim GTest::gtest_main opencv_core pcl_common pcl_io FLANN::FLANN)
find_package(OpenCV 4 REQUIRED COMPONENTS core)  # core/src/extract/stages.h: the stages' cv::Mat and cv::Rect
target_include_directories(furnigraph_core_tests SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})
# Core's internal header-only helpers (core/src/nn.h, select.h) are tested directly.
target_include_directories(furnigraph_core_tests PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
target_compile_definitions(furnigraph_core_tests PRIVATE FG_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
  FG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
furnigraph_warnings(furnigraph_core_tests)
include(GoogleTest)
gtest_discover_tests(furnigraph_core_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS core)
