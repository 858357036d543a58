// The block layout of packed channel payloads (docs/format-block.md). The decoder is the
// runtime's (runtime.h, rt::decodeBlockPayload), so the tools and engines read the same bytes
// the same way.
#include "morphpack/block_codec.h"

#include <cstring>
#include <string>

#include "morphpack/runtime.h"

namespace morphpack {

namespace {

/// Bits needed for v (0 for 0).
uint32_t bitWidth(uint32_t v) {
  uint32_t w = 0;
  while (w < 32 && (uint64_t(v) >> w) != 0) ++w;
  return w;
}

/// Appends the field of width w of a block of m entries (fieldBytes(m, w) bytes): entry
/// e = 4i + l goes to bits [i * w, i * w + w) of lane l; word j of lane l is the (4j + l)-th
/// little-endian 32-bit word of the field.
void putField(std::vector<uint8_t>& out, const uint32_t* v, uint32_t m, uint32_t w) {
  const size_t at = out.size();
  out.resize(at + rt::detail::fieldBytes(m, w), 0);
  if (w == 0) return;
  for (uint32_t e = 0; e < m; ++e) {
    const uint32_t l = e % rt::kBlockLanes, i = e / rt::kBlockLanes;
    const uint64_t bit = uint64_t(i) * w;
    const uint64_t x = uint64_t(v[e]) << (bit & 31);  // spans at most two words of the lane
    for (uint32_t h = 0; h < 2; ++h) {
      const uint32_t word = uint32_t(x >> (32 * h));
      if (!word) continue;
      uint8_t* q = out.data() + at + 16 * ((bit >> 5) + h) + 4 * l;
      for (int b = 0; b < 4; ++b) q[b] |= uint8_t(word >> (8 * b));
    }
  }
}

}  // namespace

Result<std::vector<uint8_t>> encodeBlockChannel(const Channel& c, const BlockEncodeOptions& options) {
  if (c.storage != Storage::kSparseQuantized)
    return invalidInput("block layout: channel " + c.label() + " is not sparse-quantized");
  const size_t n = c.indices.size();
  const uint32_t nc = c.components;
  if (nc < 1 || nc > 4 || c.quantized.size() != n * nc)
    return invalidInput("block layout: channel " + c.label() + " has inconsistent arrays");
  std::vector<uint8_t> out;
  int32_t prev[4] = {0, 0, 0, 0};
  uint32_t field[rt::kBlockEntries];
  uint32_t raw[rt::kBlockEntries], delta[rt::kBlockEntries];
  for (size_t b0 = 0; b0 < n; b0 += rt::kBlockEntries) {
    const uint32_t m = uint32_t(n - b0 < rt::kBlockEntries ? n - b0 : rt::kBlockEntries);
    const uint32_t first = c.indices[b0];
    for (uint32_t e = 0; e < m; ++e) {
      // (entry 0 against the previous block's last: the decoder requires that too)
      if (b0 + e > 0 && c.indices[b0 + e] <= c.indices[b0 + e - 1])
        return invalidInput("block layout: channel " + c.label() + " indices are not increasing");
      field[e] = c.indices[b0 + e] - first - e;
    }
    const uint32_t wi = bitWidth(field[m - 1]);  // offsets never decrease
    if (wi > rt::kBlockMaxIndexBits || first >= (1u << rt::kBlockMaxIndexBits))
      return invalidInput("block layout: channel " + c.label() + " has an index above 2^26");
    const size_t header_at = out.size();
    for (int i = 0; i < 4; ++i) out.push_back(uint8_t(first >> (8 * i)));
    out.push_back(uint8_t(wi));
    out.resize(out.size() + nc, 0);  // value widths, patched below
    putField(out, field, m, wi);
    for (uint32_t k = 0; k < nc; ++k) {
      uint32_t or_raw = 0, or_delta = 0;
      int32_t p = prev[k];
      for (uint32_t e = 0; e < m; ++e) {
        const int32_t q = c.quantized[(b0 + e) * nc + k];
        raw[e] = rt::zigzag(uint32_t(q));
        delta[e] = rt::zigzag(uint32_t(q) - uint32_t(p));
        p = q;
        or_raw |= raw[e];
        or_delta |= delta[e];
      }
      prev[k] = p;
      const uint32_t w_raw = bitWidth(or_raw), w_delta = bitWidth(or_delta);
      const bool use_delta = options.allow_delta && w_delta < w_raw;  // a tie keeps the values
      const uint32_t w = use_delta ? w_delta : w_raw;
      out[header_at + 5 + k] = uint8_t(w | (use_delta ? rt::kBlockDeltaFlag : 0));
      putField(out, use_delta ? delta : raw, m, w);
    }
  }
  return out;
}

Status decodeBlockChannel(ByteSpan payload, uint32_t entries, uint32_t vertex_count, Channel& c) {
  if (uint64_t(entries) * c.components > uint64_t(payload.size) * kMaxValuesPerPackedByte)
    return invalidInput("block payload of " + std::to_string(payload.size) + " bytes cannot hold " +
                        std::to_string(entries) + " entries");
  c.indices.resize(entries);
  c.quantized.resize(size_t(entries) * c.components);
  static_assert(sizeof(int32_t) == sizeof(uint32_t), "32-bit words");
  if (const char* err = rt::decodeBlockPayload(payload.data, payload.size, c.components, entries, vertex_count,
                                               c.indices.data(), reinterpret_cast<uint32_t*>(c.quantized.data()))) {
    c.indices.clear();
    c.quantized.clear();
    return invalidInput(err);
  }
  return Status::ok();
}

}  // namespace morphpack
