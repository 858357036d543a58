// libFuzzer entry point: readTargetFile, plain and packed (targets.h, fuzzTargetFile). Built twice:
// fuzz_target_file reads the input as it is, fuzz_target_file_fixcrc (MORPHPACK_FUZZ_FIX_CRC)
// first recomputes its sizes and checksums so that mutations reach the section parsers.
#include "targets.h"

#ifndef MORPHPACK_FUZZ_FIX_CRC
#define MORPHPACK_FUZZ_FIX_CRC 0
#endif

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  morphpack::fuzzcheck::fuzzTargetFile(data, size, MORPHPACK_FUZZ_FIX_CRC);
  return 0;
}
