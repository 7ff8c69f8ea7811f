cmake_minimum_required(VERSION 3.25)
# C is enabled because Debian's VTK config needs it (MPI::MPI_C).
project(furnigraph VERSION 0.1.0 DESCRIPTION "Graph models of household furniture from RGB-D point clouds"
        LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(FURNIGRAPH_BUILD_UI "Build the Qt/VTK GUI (furnigraph) and its tests" ON)
option(FURNIGRAPH_BUILD_TESTS "Build the tests" ON)
option(FURNIGRAPH_BUILD_BENCH "Build furnigraph-bench" ON)
option(FURNIGRAPH_WERROR "Treat warnings as errors" OFF)
option(FURNIGRAPH_SANITIZE "Build with address + undefined behaviour sanitizers" OFF)
option(FURNIGRAPH_FUZZ "Build the libFuzzer targets with clang and run short fuzz runs in the tests" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Executables land in build/bin, libraries in build/lib.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

include(GNUInstallDirs)
include(cmake/Warnings.cmake)

if(FURNIGRAPH_SANITIZE)
  # -O1: the Debug build's -O0 Eigen made the GUI tests' levelling of a 2.3M-point cloud exceed
  # QtTest's 5-minute limit; -O1 keeps the asserts (no NDEBUG) and the sanitizers' reports exact.
  add_compile_options(-O1 -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # Eigen stops trusting glibc's 16-byte malloc alignment under ASan (Memory.h) and switches to its
  # hand-made aligned malloc, while Debian's PCL (not instrumented) frees Eigen vectors with plain
  # free(): the two must agree, or PCL's RANSAC frees what it did not allocate.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(core)
add_subdirectory(cli)
if(FURNIGRAPH_BUILD_UI)
  add_subdirectory(ui)
endif()
add_subdirectory(app)
if(FURNIGRAPH_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(FURNIGRAPH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

install(DIRECTORY resources/meshes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/furnigraph/meshes)
install(DIRECTORY resources/corpus/ DESTINATION ${CMAKE_INSTALL_DATADIR}/furnigraph/corpus)
install(DIRECTORY models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/furnigraph/models)
# Regenerates the shipped models (docs/DETECTION.md): cmake --build build --target models
add_custom_target(models COMMAND ${CMAKE_COMMAND} -E env FURNIGRAPH_CLI=$<TARGET_FILE:furnigraph-cli>
                  ${PROJECT_SOURCE_DIR}/scripts/make-models
                  ${PROJECT_SOURCE_DIR}/models DEPENDS furnigraph-cli WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                  COMMENT "Authoring the shipped models (scripts/make-models)" VERBATIM USES_TERMINAL)

# Shipped furniture models (issue: detector core) are installed with the tool.
install(DIRECTORY models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/furnigraph/models
        FILES_MATCHING PATTERN "*.fgm.json" PATTERN "*.pcd")
