# Only main()s live here.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
add_executable(furnigraph-cli furnigraph-cli.cpp)
target_link_libraries(furnigraph-cli PRIVATE furnigraph_cli)
furnigraph_warnings(furnigraph-cli)
install(TARGETS furnigraph-cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(FURNIGRAPH_BUILD_UI)
  add_executable(furnigraph furnigraph.cpp)
  target_link_libraries(furnigraph PRIVATE furnigraph_ui)
  furnigraph_warnings(furnigraph)
  install(TARGETS furnigraph RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
