// libFuzzer entry point: the header-only runtime reader, differentially against readTargetFile
// (targets.h, fuzzRuntime), then the runtime's limits and failure contracts (below).
// fuzz_runtime_fixcrc recomputes sizes and checksums first.
#include "targets.h"

#ifndef MORPHPACK_FUZZ_FIX_CRC
#define MORPHPACK_FUZZ_FIX_CRC 0
#endif

namespace {

using namespace morphpack;
using fuzzcheck::fail;

// The scratch stays within the documented multiple of the file size; misaligned scratch is
// refused; a failed decodeTargets leaves its SparseTargets empty (one SparseTargets is reused for
// every base and semantic, as docs/runtime.md encourages), and blending from it afterwards stays
// within its own vertex_count and components (AddressSanitizer checks the accesses).
void checkRuntimeContracts(const uint8_t* data, size_t size, bool fix_crc) {
  std::vector<uint8_t> fixed;
  if (fix_crc) {
    fixed.assign(data, data + size);
    fuzzcheck::fixChecksums(fixed);
    data = fixed.data();
  }
  rt::TargetFile file;
  std::string error;
  if (!file.open(data, size, &error)) return;
  if (file.scratchBytes() > rt::kTableScratchWords * 4 + rt::kMaxScratchBytesPerFileByte * size)
    fail("runtime scratch " + std::to_string(file.scratchBytes()) + " exceeds the bound for " +
         std::to_string(size) + " bytes");
  if (file.scratchBytes() > (size_t(256) << 20)) return;
  if (const Mesh* m = fuzzcheck::derivedGraphMesh())
    for (uint32_t b = 0; b < file.baseCount(); ++b)
      if (file.needsBaseMesh(b))
        file.setBaseMesh(b, m->positions.data(), m->vertexCount(), m->face_sizes.data(), m->face_sizes.size(),
                         m->face_indices.data(), m->face_indices.size(), &error);
  std::vector<uint64_t> scratch((file.scratchBytes() + 7) / 8 + 1);
  std::vector<float> weights(file.targetCount(), 1.0f);
  if (file.baseCount() > 0 && file.base(0).vertex_count <= (size_t(1) << 22)) {
    std::vector<float> out(size_t(file.base(0).vertex_count) * 4, 0.0f);
    void* misaligned = reinterpret_cast<uint8_t*>(scratch.data()) + 4;
    if (file.accumulate(0, rt::kPosition, weights.data(), out.data(), misaligned, file.scratchBytes(), &error) ||
        error != "scratch is not 8-byte aligned")
      fail("runtime accumulate took misaligned scratch");
  }
  rt::SparseTargets sparse;
  for (uint32_t b = 0; b < file.baseCount(); ++b) {
    if (file.base(b).vertex_count > (size_t(1) << 22)) continue;  // keep the output buffer small
    for (uint8_t s = 0; s <= rt::kCustom; ++s) {
      error.clear();
      const bool ok = file.decodeTargets(b, s, &sparse, scratch.data(), scratch.size() * 8, &error);
      if (!ok && (error.empty() || !sparse.channels.empty() || !sparse.indices.empty() || !sparse.values.empty() ||
                  sparse.components || sparse.vertex_count))
        fail("a failed decodeTargets left a half-decoded SparseTargets: " + error);
      if (ok && sparse.vertex_count != file.base(b).vertex_count) fail("decodeTargets gave another vertex count");
      for (uint32_t v : sparse.indices)
        if (v >= sparse.vertex_count) fail("decodeTargets gave an index past the vertex count");
      std::vector<float> out(size_t(sparse.vertex_count) * sparse.components, 0.0f);
      sparse.accumulate(weights.data(), out.data());
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  morphpack::fuzzcheck::fuzzRuntime(data, size, MORPHPACK_FUZZ_FIX_CRC);
  checkRuntimeContracts(data, size, MORPHPACK_FUZZ_FIX_CRC);
  return 0;
}
