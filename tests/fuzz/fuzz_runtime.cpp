// libFuzzer entry point: the header-only runtime reader, differentially against readTargetFile
// (targets.h, fuzzRuntime). fuzz_runtime_fixcrc recomputes sizes and checksums first.
#include "targets.h"

#ifndef MORPHPACK_FUZZ_FIX_CRC
#define MORPHPACK_FUZZ_FIX_CRC 0
#endif

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  morphpack::fuzzcheck::fuzzRuntime(data, size, MORPHPACK_FUZZ_FIX_CRC);
  return 0;
}
