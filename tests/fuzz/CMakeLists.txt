# The fuzz targets (docs/RELIABILITY.md "Fuzzing"): a project of its own, built with clang (libFuzzer)
# by the main build (ExternalProject in tests/CMakeLists.txt) or by hand:
#   cmake -S tests/fuzz -B build/fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 && cmake --build build/fuzz
# The readers' sources (depth.cpp: libpng decodes the PNGs) are compiled here with coverage instrumentation, ASan and UBSan.
cmake_minimum_required(VERSION 3.25)
project(furnigraph_fuzz CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs)
find_package(PNG REQUIRED)
find_library(LZF_LIB NAMES lzf REQUIRED)
find_path(LZF_INCLUDE NAMES lzf.h PATH_SUFFIXES liblzf REQUIRED)

set(core ${CMAKE_CURRENT_SOURCE_DIR}/../../core)
# The version header is not needed by these sources; the readers and the model file only.
add_library(fg_readers STATIC ${core}/src/cloud.cpp ${core}/src/text.cpp ${core}/src/io.cpp ${core}/src/output.cpp ${core}/src/pcd.cpp ${core}/src/ply.cpp
                              ${core}/src/model.cpp ${core}/src/names.cpp ${core}/src/depth.cpp)
target_include_directories(fg_readers PUBLIC ${core}/include ${core}/src)
target_include_directories(fg_readers SYSTEM PRIVATE ${LZF_INCLUDE} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(fg_readers PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json ${LZF_LIB} PNG::PNG ${OpenCV_LIBS})
set(sanitize -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
target_compile_options(fg_readers PUBLIC ${sanitize} -fsanitize=fuzzer-no-link)
# Checksums a fuzzer cannot guess (PNG chunk CRCs) are not checked, so that it reaches the decoders.
target_compile_definitions(fg_readers PRIVATE FURNIGRAPH_FUZZING=1)
target_link_options(fg_readers PUBLIC ${sanitize})

foreach(t pcd ply model png)
  set(src fuzz_cloud.cpp)
  if(t STREQUAL model OR t STREQUAL png)
    set(src fuzz_${t}.cpp)
  endif()
  add_executable(fuzz_${t} ${src})
  target_link_libraries(fuzz_${t} PRIVATE fg_readers)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  if(t STREQUAL ply)
    target_compile_definitions(fuzz_${t} PRIVATE FG_FUZZ_PLY=1)
  endif()
endforeach()
