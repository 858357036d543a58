cmake_minimum_required(VERSION 3.25)
project(morphpack VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(MORPHPACK_WERROR "Treat warnings as errors" OFF)
option(MORPHPACK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MORPHPACK_BUILD_TESTS "Build the tests" ON)
option(MORPHPACK_BUILD_BENCH "Build the benchmarks (needs libbenchmark-dev)" OFF)
option(MORPHPACK_FUZZ "Build the libFuzzer targets in tests/fuzz (needs clang)" OFF)

# Deterministic floating point: no fused multiply-add contraction.
add_compile_options(-ffp-contract=off -Wall -Wextra -Wno-unused-parameter)
if(MORPHPACK_WERROR)
  add_compile_options(-Werror)
endif()
if(MORPHPACK_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(draco REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(glm REQUIRED)
find_package(CLI11 REQUIRED)
find_package(meshoptimizer REQUIRED)
find_package(Threads REQUIRED)

# lib/: data model, transforms, statistics. No I/O, no printing.
file(GLOB MORPHPACK_LIB_SOURCES CONFIGURE_DEPENDS lib/src/*.cpp)
add_library(morphpack STATIC ${MORPHPACK_LIB_SOURCES})
target_include_directories(morphpack PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/lib/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(morphpack PUBLIC Threads::Threads)
if(MORPHPACK_SANITIZE)
  # A sanitized static library needs the sanitizer runtimes wherever it is linked, also in
  # programs built against the installed package.
  target_link_options(morphpack INTERFACE -fsanitize=address,undefined)
endif()

# formats/: one reader/writer per file format; the only code that sees tinygltf and Draco.
file(GLOB MORPHPACK_FORMAT_SOURCES CONFIGURE_DEPENDS formats/src/*.cpp)
add_library(morphpack_formats STATIC ${MORPHPACK_FORMAT_SOURCES})
target_include_directories(morphpack_formats PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/formats/include> $<INSTALL_INTERFACE:include>)
# TinyGLTF must come before draco: Debian's libdraco.so exports its own, incompatible copy of the
# tinygltf classes, and the first library on the link line wins symbol resolution.
target_link_libraries(morphpack_formats PUBLIC morphpack PRIVATE TinyGLTF::TinyGLTF draco::draco meshoptimizer::meshoptimizer)

# tools/: one thin executable per tool over the libraries.
add_library(morphpack_tool STATIC tools/common/tool.cpp tools/common/diff_inputs.cpp
  tools/common/base_meshes.cpp tools/common/quantize_notes.cpp)
target_include_directories(morphpack_tool PUBLIC tools/common)
target_link_libraries(morphpack_tool PUBLIC morphpack_formats CLI11::CLI11)
target_compile_definitions(morphpack_tool PRIVATE MORPHPACK_VERSION="${PROJECT_VERSION}")

file(GLOB MORPHPACK_TOOL_DIRS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/morph-*)
set(MORPHPACK_TOOLS "")
foreach(dir ${MORPHPACK_TOOL_DIRS})
  get_filename_component(tool ${dir} NAME)
  file(GLOB tool_sources CONFIGURE_DEPENDS ${dir}/*.cpp)
  add_executable(${tool} ${tool_sources})
  target_link_libraries(${tool} PRIVATE morphpack_tool)
  set_target_properties(${tool} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  list(APPEND MORPHPACK_TOOLS ${tool})
endforeach()
install(TARGETS ${MORPHPACK_TOOLS} RUNTIME DESTINATION bin)

if(MORPHPACK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MORPHPACK_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(MORPHPACK_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# Install and packaging: libraries, headers, CMake package, pkg-config file, man pages.
include(cmake/install.cmake)
