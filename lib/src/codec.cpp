// Placeholder packed encoding (raw little-endian, same as the plain layout); replaced by the
// entropy coder. Kept byte-compatible with docs/format.md's "packed" section while it exists.
#include "morphpack/codec.h"

#include <cstring>

namespace morphpack {

namespace {
void putU32(std::vector<uint8_t>& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
uint32_t getU32(const uint8_t* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}
}  // namespace

Result<std::vector<std::vector<uint8_t>>> encodePackedChannels(const TargetSet& set) {
  std::vector<std::vector<uint8_t>> out;
  for (const Target& t : set.targets)
    for (const Channel& c : t.channels) {
      std::vector<uint8_t> p;
      for (uint32_t i : c.indices) putU32(p, i);
      if (c.storage == Storage::kSparseQuantized) {
        for (int32_t q : c.quantized) putU32(p, static_cast<uint32_t>(q));
      } else {
        for (float f : c.values) {
          uint32_t b;
          std::memcpy(&b, &f, 4);
          putU32(p, b);
        }
      }
      out.push_back(std::move(p));
    }
  return out;
}

Status decodePackedChannels(TargetSet& set, const std::vector<ByteSpan>& payloads,
                            const std::vector<uint32_t>& entry_counts) {
  size_t k = 0;
  for (Target& t : set.targets)
    for (Channel& c : t.channels) {
      if (k >= payloads.size()) return invalidInput("fewer packed payloads than channels");
      const ByteSpan s = payloads[k];
      size_t n = entry_counts[k++];
      uint32_t vc = set.bases[t.base].vertex_count;
      bool dense = c.storage == Storage::kDenseFloat;
      size_t want = (dense ? 0 : n * 4) + n * c.components * 4;
      if (dense && n != vc) return invalidInput("dense channel entry count is not the vertex count");
      if (s.size != want)
        return invalidInput("target '" + t.name + "' channel " + c.label() +
                            ": packed payload has " + std::to_string(s.size) +
                            " bytes, expected " + std::to_string(want));
      const uint8_t* p = s.data;
      if (!dense) {
        c.indices.resize(n);
        for (size_t i = 0; i < n; ++i, p += 4) c.indices[i] = getU32(p);
      }
      if (c.storage == Storage::kSparseQuantized) {
        c.quantized.resize(n * c.components);
        for (auto& q : c.quantized) { q = static_cast<int32_t>(getU32(p)); p += 4; }
      } else {
        c.values.resize(n * c.components);
        for (auto& f : c.values) { uint32_t b = getU32(p); std::memcpy(&f, &b, 4); p += 4; }
      }
    }
  if (k != payloads.size()) return invalidInput("more packed payloads than channels");
  return Status::ok();
}

}  // namespace morphpack
