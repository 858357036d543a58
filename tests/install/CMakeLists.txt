# A consumer of an installed morphpack: find_package(morphpack) and the public headers only.
cmake_minimum_required(VERSION 3.25)
project(morphpack_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(morphpack 0.1 REQUIRED)

add_executable(count-targets main.cpp)
target_link_libraries(count-targets PRIVATE morphpack::formats morphpack::morphpack)

# The installed tools come as imported executables too.
add_custom_target(show-tool-version ALL
  COMMAND morphpack::morph-dump --version
  VERBATIM)
