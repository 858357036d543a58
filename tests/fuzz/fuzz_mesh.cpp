// libFuzzer entry point: readMesh and readEmbeddedTargets for the format MORPHPACK_FUZZ_FORMAT
// ("gltf", "glb", "ply", "drc"; one executable each; targets.h, fuzzMesh).
#include "targets.h"

#ifndef MORPHPACK_FUZZ_FORMAT
#error define MORPHPACK_FUZZ_FORMAT
#endif

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  morphpack::fuzzcheck::fuzzMesh(MORPHPACK_FUZZ_FORMAT, data, size);
  return 0;
}
