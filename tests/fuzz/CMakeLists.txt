# libFuzzer targets (configure with -DMORPHPACK_FUZZ=ON, clang, and -DMORPHPACK_SANITIZE=ON for
# AddressSanitizer + UndefinedBehaviorSanitizer). scripts/fuzz.sh configures, builds and runs them.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MORPHPACK_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++), not ${CMAKE_CXX_COMPILER_ID}")
endif()
if(NOT MORPHPACK_SANITIZE)
  message(WARNING "MORPHPACK_FUZZ without MORPHPACK_SANITIZE: the fuzzers will only catch crashes")
endif()

# Coverage instrumentation for the code under test (the readers and the codec).
target_compile_options(morphpack PRIVATE -fsanitize=fuzzer-no-link)
target_compile_options(morphpack_formats PRIVATE -fsanitize=fuzzer-no-link)

set(MORPHPACK_FUZZ_TARGETS "")
function(morphpack_fuzz_target name source)
  add_executable(${name} ${source})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE morphpack_formats)
  # The base mesh of the format 5.0 seeds (targets.h, derivedGraphMesh).
  target_compile_definitions(${name} PRIVATE MORPHPACK_TESTDATA="${PROJECT_SOURCE_DIR}/testdata")
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  set(MORPHPACK_FUZZ_TARGETS ${MORPHPACK_FUZZ_TARGETS} ${name} PARENT_SCOPE)
endfunction()

morphpack_fuzz_target(fuzz_target_file fuzz_target_file.cpp)
# The same with every checksum recomputed before reading (check.h, fixChecksums).
morphpack_fuzz_target(fuzz_target_file_fixcrc fuzz_target_file.cpp)
target_compile_definitions(fuzz_target_file_fixcrc PRIVATE MORPHPACK_FUZZ_FIX_CRC=1)
morphpack_fuzz_target(fuzz_obj fuzz_obj.cpp)
foreach(format gltf glb ply drc)
  morphpack_fuzz_target(fuzz_${format} fuzz_mesh.cpp)
  target_compile_definitions(fuzz_${format} PRIVATE MORPHPACK_FUZZ_FORMAT="${format}")
endforeach()
if(EXISTS ${PROJECT_SOURCE_DIR}/lib/include/morphpack/runtime.h AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_runtime.cpp)
  morphpack_fuzz_target(fuzz_runtime fuzz_runtime.cpp)
  morphpack_fuzz_target(fuzz_runtime_fixcrc fuzz_runtime.cpp)
  target_compile_definitions(fuzz_runtime_fixcrc PRIVATE MORPHPACK_FUZZ_FIX_CRC=1)
endif()

add_executable(make_fuzz_seeds make_fuzz_seeds.cpp)
target_link_libraries(make_fuzz_seeds PRIVATE morphpack_formats)
set_target_properties(make_fuzz_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)

add_custom_target(fuzz DEPENDS ${MORPHPACK_FUZZ_TARGETS} make_fuzz_seeds)
