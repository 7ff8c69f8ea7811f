# furnigraph_ui: Qt 5 widgets and VTK views over core.
find_package(Qt5 5.15 REQUIRED COMPONENTS Widgets Concurrent Charts)
find_package(VTK 9.1 REQUIRED COMPONENTS GUISupportQt RenderingOpenGL2 RenderingCore CommonCore CommonDataModel
             InteractionStyle RenderingFreeType)

add_library(furnigraph_ui STATIC
  cloud_view.cpp cloud_view.h
  display.cpp display.h
  graph_editor.cpp graph_editor.h
  inspector.cpp inspector.h
  inspector_models.cpp inspector_models.h
  item_models.cpp item_models.h
  job_runner.cpp job_runner.h
  main_window.cpp main_window.h
  message_log.cpp message_log.h
  pipeline_panel.cpp pipeline_panel.h
  plots.cpp plots.h
  project.cpp project.h
  session.cpp session.h
  widgets.h
  screenshot.cpp screenshot.h)
set_target_properties(furnigraph_ui PROPERTIES AUTOMOC ON)
target_include_directories(furnigraph_ui PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(furnigraph_ui PUBLIC furnigraph_core Qt5::Widgets Qt5::Concurrent Qt5::Charts
  VTK::GUISupportQt VTK::RenderingOpenGL2 VTK::RenderingCore VTK::CommonCore VTK::CommonDataModel
  VTK::InteractionStyle VTK::RenderingFreeType)
target_compile_definitions(furnigraph_ui PUBLIC QT_NO_CAST_FROM_ASCII QT_NO_FOREACH QT_NO_URL_CAST_FROM_STRING)
vtk_module_autoinit(TARGETS furnigraph_ui MODULES VTK::RenderingOpenGL2 VTK::InteractionStyle VTK::RenderingFreeType
                    VTK::GUISupportQt)
furnigraph_warnings(furnigraph_ui)
