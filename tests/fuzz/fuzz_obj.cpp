// libFuzzer entry point: readObj (targets.h, fuzzObj).
#include "targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  morphpack::fuzzcheck::fuzzObj(data, size);
  return 0;
}
