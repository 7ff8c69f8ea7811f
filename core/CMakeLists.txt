# furnigraph_core: the detector core. PCL (VTK-free components only), Eigen, OpenCV.
# It must never link Qt or VTK: a robot's own detector links FurniGraph::core alone.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# Only PCL components whose libraries do not link VTK (Debian's pcl_io does; see io.cpp).
find_package(PCL 1.13 REQUIRED COMPONENTS common filters features sample_consensus segmentation search kdtree registration)
# PCL's header-only "2d" component has VTK as an optional dependency, and "features" depends on
# it: pcl_features' interface then lists 38 VTK targets although libpcl_features.so links none.
# Core must not link VTK or Qt, so take them out of the PCL targets it uses.
foreach(pcl_target pcl_common pcl_filters pcl_features pcl_sample_consensus pcl_segmentation pcl_search pcl_kdtree
                   pcl_registration
                   pcl_2d pcl_octree pcl_ml)
  if(NOT TARGET ${pcl_target})
    continue()
  endif()
  get_target_property(pcl_libs ${pcl_target} INTERFACE_LINK_LIBRARIES)
  if(pcl_libs)
    list(FILTER pcl_libs EXCLUDE REGEX "(^VTK[:][:]|libvtk|^Qt5[:][:]|libQt5)")
    set_target_properties(${pcl_target} PROPERTIES INTERFACE_LINK_LIBRARIES "${pcl_libs}")
  endif()
endforeach()
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(liblzf REQUIRED)
find_package(PNG REQUIRED)  # depth and colour PNGs: decoded with libpng's errors caught, nothing on stderr
find_package(embree 3 REQUIRED)
find_package(assimp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MINIZIP REQUIRED IMPORTED_TARGET minizip)

configure_file(include/furnigraph/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/furnigraph/version.h @ONLY)

add_library(furnigraph_core SHARED
  src/cloud.cpp
  src/params.cpp
  src/text.cpp
  src/io.cpp
  src/output.cpp
  src/pcd.cpp
  src/ply.cpp
  src/depth.cpp
  src/level.cpp
  src/components.cpp
  src/extract/common.cpp
  src/extract/peaks.cpp
  src/extract/horizontal.cpp
  src/extract/local_tiles.cpp
  src/extract/vertical.cpp
  src/extract/features.cpp
  src/graph.cpp
  src/names.cpp
  src/graph_edit.cpp
  src/model.cpp
  src/author_model.cpp
  src/segment.cpp
  src/register.cpp
  src/author.cpp
  src/similarity.cpp
  src/detect.cpp
  src/verify.cpp
  src/detect_report.cpp
  src/evaluate.cpp
)
add_library(FurniGraph::core ALIAS furnigraph_core)
# GCC 12 reports false -Warray-bounds / -Wuse-after-free inside Eigen (umeyama, LM) as PCL's ICP
# templates are instantiated in register.cpp.
set_source_files_properties(src/register.cpp PROPERTIES COMPILE_OPTIONS "-Wno-array-bounds;-Wno-use-after-free")
# The extraction runs at camera rate: -O3 (loop vectorisation) is 2 % faster there than -O2
# (docs/PERFORMANCE.md). Debug builds keep their own level.
set_source_files_properties(src/components.cpp src/extract/common.cpp src/extract/peaks.cpp src/extract/horizontal.cpp
                            src/extract/local_tiles.cpp src/extract/vertical.cpp src/extract/features.cpp PROPERTIES COMPILE_OPTIONS "$<$<NOT:$<CONFIG:Debug>>:-O3>")
set_target_properties(furnigraph_core PROPERTIES OUTPUT_NAME furnigraph_core EXPORT_NAME core
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_include_directories(furnigraph_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Public headers use Eigen only; PCL and OpenCV stay inside the .cpp files.
target_link_libraries(furnigraph_core
  PUBLIC Eigen3::Eigen
  PRIVATE pcl_common pcl_filters pcl_features pcl_sample_consensus pcl_segmentation pcl_search pcl_kdtree pcl_registration
          ${OpenCV_LIBS} PNG::PNG liblzf::liblzf nlohmann_json::nlohmann_json)
# Never ${PCL_LIBRARIES}: PCL's config appends every VTK target to it.
target_include_directories(furnigraph_core SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})
target_include_directories(furnigraph_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)  # "extract/stages.h", "nn.h"
target_link_options(furnigraph_core PRIVATE -Wl,--as-needed)
furnigraph_warnings(furnigraph_core)

# furnigraph_sim: the simulator (meshes, furniture, the RGB-D sensor, scenes, the corpus;
# docs/SIMULATOR.md) over core. Its own library so that Embree, assimp and minizip are no
# dependencies of the core a robot links.
add_library(furnigraph_sim SHARED
  src/sim/mesh.cpp
  src/sim/furniture.cpp
  src/sim/sensor.cpp
  src/sim/generate.cpp
  src/sim/corpus.cpp
)
add_library(FurniGraph::sim ALIAS furnigraph_sim)
set_target_properties(furnigraph_sim PROPERTIES OUTPUT_NAME furnigraph_sim EXPORT_NAME sim
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_link_libraries(furnigraph_sim PUBLIC furnigraph_core
                      PRIVATE embree assimp::assimp PkgConfig::MINIZIP nlohmann_json::nlohmann_json)
target_link_options(furnigraph_sim PRIVATE -Wl,--as-needed)
furnigraph_warnings(furnigraph_sim)

# Installation: library, headers and an exported CMake package (find_package(FurniGraph)).
include(CMakePackageConfigHelpers)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS furnigraph_core furnigraph_sim EXPORT FurniGraphTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/furnigraph DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/furnigraph/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/furnigraph)
install(EXPORT FurniGraphTargets NAMESPACE FurniGraph:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/FurniGraph)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/FurniGraphConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/FurniGraphConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/FurniGraph)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/FurniGraphConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/FurniGraphConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/FurniGraphConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/FurniGraph)
