# The gate without morph-stats: morph-dump FILE, check the target count and that every recorded
# error bound is <= MAX_ERROR, write the dump to OUT. cmake -DDUMP= -DFILE= -DOUT= -DTARGETS=
# -DMAX_ERROR= -P dump-gate.cmake. It trusts the recorded bounds instead of measuring errors.
execute_process(COMMAND ${DUMP} ${FILE} OUTPUT_VARIABLE text RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "gate: morph-dump ${FILE} failed (${rc})")
endif()
string(REGEX MATCH "total: [^\n]* targets=([0-9]+)" _ "${text}")
if(NOT CMAKE_MATCH_1 EQUAL TARGETS)
  message(FATAL_ERROR "gate: ${FILE} has ${CMAKE_MATCH_1} targets, expected ${TARGETS}")
endif()
string(REGEX MATCHALL "error-bound=[^ \n]+" bounds "${text}")
foreach(b ${bounds})
  string(REPLACE "error-bound=" "" v "${b}")
  # if(GREATER) compares the strings as real numbers (C doubles).
  if(v GREATER MAX_ERROR)
    message(FATAL_ERROR "gate: ${FILE}: a recorded bound ${v} is above ${MAX_ERROR}")
  endif()
endforeach()
file(WRITE ${OUT} "${text}")
