add_test(NAME install_and_find_package
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${PROJECT_BINARY_DIR}/consumer-test
                 -DCLOUD=${PROJECT_SOURCE_DIR}/tests/data/real/region_growing_rgb_tutorial.pcd
                 -DSANITIZE=${FURNIGRAPH_SANITIZE}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set_tests_properties(install_and_find_package PROPERTIES LABELS install TIMEOUT 600)
