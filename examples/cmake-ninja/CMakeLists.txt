# Build a face rig's morph targets with morphpack from CMake (best with -G Ninja): one diff,
# threshold and quantize step per target shape, one pack of all targets, one stats gate.
# Every step is an add_custom_command with a DEPFILE written by the tool's --depfile, so Ninja
# records exactly what each step read (`ninja -t deps`). See docs/integration.md.
#
#   cmake -S examples/cmake-ninja -B rig -G Ninja -DCMAKE_PREFIX_PATH=/opt/morphpack
#   cmake -S examples/cmake-ninja -B rig -G Ninja -DMORPHPACK_BIN_DIR=$PWD/build/bin
#   ninja -C rig            # rig/face.mtp and the gate's report rig/face.stats.txt
cmake_minimum_required(VERSION 3.25)
project(face_rig NONE)

set(RIG_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../../testdata/face CACHE PATH
    "Folder with the base OBJ and one OBJ per target shape")
set(RIG_BASE_NAME base CACHE STRING "The base mesh's file stem in RIG_SOURCE_DIR")
set(RIG_POSITION_EPS 1e-4 CACHE STRING "Default morph-threshold --position (model units)")
set(RIG_MAX_ERROR 1e-3 CACHE STRING "Default morph-quantize --max-error (model units)")
set(RIG_GATE_MAX_ERROR 2e-3 CACHE STRING "morph-stats --max-error: the build fails above it")
# Per-target settings: RIG_MAX_ERROR_<target>, RIG_POSITION_EPS_<target>.
set(RIG_MAX_ERROR_jawOpen 1.5e-3 CACHE STRING "")
set(RIG_MAX_ERROR_blink_L 5e-4 CACHE STRING "")
set(RIG_MAX_ERROR_blink_R 5e-4 CACHE STRING "")

# The tools: from a build tree (MORPHPACK_BIN_DIR) or an installed package, whose config
# defines them as imported executables (find_package(morphpack COMPONENTS tools) needs no
# compiler, unlike the libraries).
set(MORPHPACK_BIN_DIR "" CACHE PATH "Folder with the morph-* tools (default: find_package(morphpack))")
set(tools diff threshold quantize pack stats dump)
if(MORPHPACK_BIN_DIR)
  foreach(t ${tools})
    set(MORPH_${t} ${MORPHPACK_BIN_DIR}/morph-${t})
    set(MORPH_${t}_file ${MORPHPACK_BIN_DIR}/morph-${t})
  endforeach()
else()
  find_package(morphpack 0.1 REQUIRED COMPONENTS tools)
  foreach(t ${tools})
    if(TARGET morphpack::morph-${t})
      set(MORPH_${t} morphpack::morph-${t})
      set(MORPH_${t}_file $<TARGET_FILE:morphpack::morph-${t}>)
    endif()
  endforeach()
endif()
if(MORPH_stats AND (TARGET "${MORPH_stats}" OR EXISTS "${MORPH_stats}"))
  set(gate stats)
else()
  set(gate dump)  # until morph-stats is there: check the recorded bounds in morph-dump's text
  message(STATUS "morph-stats not found: the gate checks the recorded error bounds only")
endif()

set(base ${RIG_SOURCE_DIR}/${RIG_BASE_NAME}.obj)
file(GLOB shapes CONFIGURE_DEPENDS ${RIG_SOURCE_DIR}/*.obj)
list(REMOVE_ITEM shapes ${base})
list(SORT shapes)

set(quantized "")
set(diffs "")
foreach(shape ${shapes})
  get_filename_component(t ${shape} NAME_WE)
  set(eps ${RIG_POSITION_EPS})
  set(max_error ${RIG_MAX_ERROR})
  if(DEFINED RIG_POSITION_EPS_${t})
    set(eps ${RIG_POSITION_EPS_${t}})
  endif()
  if(DEFINED RIG_MAX_ERROR_${t})
    set(max_error ${RIG_MAX_ERROR_${t}})
  endif()
  # 1. Diff against the base (exact float deltas).
  add_custom_command(OUTPUT ${t}.diff.mtf
    COMMAND ${MORPH_diff} ${base} ${shape} --name ${t} -o ${t}.diff.mtf --depfile ${t}.diff.mtf.d
    DEPENDS ${base} ${shape} ${MORPH_diff_file} DEPFILE ${t}.diff.mtf.d
    COMMENT "diff ${t}" VERBATIM)
  # 2. Drop deltas too small to matter.
  add_custom_command(OUTPUT ${t}.thr.mtf
    COMMAND ${MORPH_threshold} ${t}.diff.mtf --position ${eps} -o ${t}.thr.mtf --depfile ${t}.thr.mtf.d
    DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/${t}.diff.mtf ${MORPH_threshold_file} DEPFILE ${t}.thr.mtf.d
    COMMENT "threshold ${t}" VERBATIM)
  # 3. Quantize within this target's bound.
  add_custom_command(OUTPUT ${t}.q.mtf
    COMMAND ${MORPH_quantize} ${t}.thr.mtf --max-error ${max_error} -o ${t}.q.mtf --depfile ${t}.q.mtf.d
    DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/${t}.thr.mtf ${MORPH_quantize_file} DEPFILE ${t}.q.mtf.d
    COMMENT "quantize ${t}" VERBATIM)
  list(APPEND quantized ${t}.q.mtf)
  list(APPEND diffs ${t}.diff.mtf)
endforeach()
list(TRANSFORM quantized PREPEND ${CMAKE_CURRENT_BINARY_DIR}/ OUTPUT_VARIABLE quantized_paths)
list(TRANSFORM diffs PREPEND ${CMAKE_CURRENT_BINARY_DIR}/ OUTPUT_VARIABLE diff_paths)

# 4. One pack, inputs through a response file (rewritten only when the list changes).
list(JOIN quantized "\n" lines)
file(CONFIGURE OUTPUT face.rsp CONTENT "${lines}\n" @ONLY)
add_custom_command(OUTPUT face.mtp
  COMMAND ${MORPH_pack} @face.rsp -o face.mtp --depfile face.mtp.d
  DEPENDS ${quantized_paths} ${CMAKE_CURRENT_BINARY_DIR}/face.rsp ${MORPH_pack_file} DEPFILE face.mtp.d
  COMMENT "pack face" VERBATIM)

# 5. The gate: fail the build when a reconstructed delta is further than RIG_GATE_MAX_ERROR
#    from the exact diff (morph-stats exits 6), measured against the diffs packed losslessly.
if(gate STREQUAL stats)
  list(JOIN diffs "\n" lines)
  file(CONFIGURE OUTPUT reference.rsp CONTENT "${lines}\n" @ONLY)
  add_custom_command(OUTPUT reference.mtp
    COMMAND ${MORPH_pack} @reference.rsp -o reference.mtp --depfile reference.mtp.d
    DEPENDS ${diff_paths} ${CMAKE_CURRENT_BINARY_DIR}/reference.rsp ${MORPH_pack_file} DEPFILE reference.mtp.d
    COMMENT "pack reference" VERBATIM)
  add_custom_command(OUTPUT face.stats.txt
    COMMAND ${MORPH_stats} face.mtp --reference reference.mtp --max-error ${RIG_GATE_MAX_ERROR}
            --check-bounds -o face.stats.txt --depfile face.stats.txt.d
    DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/face.mtp ${CMAKE_CURRENT_BINARY_DIR}/reference.mtp ${MORPH_stats_file}
    DEPFILE face.stats.txt.d
    COMMENT "gate face" VERBATIM)
else()
  list(LENGTH shapes count)
  add_custom_command(OUTPUT face.stats.txt
    COMMAND ${CMAKE_COMMAND} -DDUMP=${MORPH_dump} -DFILE=face.mtp -DOUT=face.stats.txt
            -DTARGETS=${count} -DMAX_ERROR=${RIG_GATE_MAX_ERROR}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/dump-gate.cmake
    DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/face.mtp ${CMAKE_CURRENT_SOURCE_DIR}/dump-gate.cmake ${MORPH_dump_file}
    COMMENT "gate face" VERBATIM)
endif()
add_custom_target(rig ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/face.stats.txt)
