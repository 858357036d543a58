// morphpack: the block layout of packed channel payloads (format 3.0, docs/format-block.md):
// bit-packed blocks of 128 entries without entropy coding, for fast decoding and for blending
// straight from the packed bytes.
#pragma once

#include <cstdint>
#include <vector>

#include "morphpack/codec.h"
#include "morphpack/status.h"
#include "morphpack/target_set.h"

namespace morphpack {

/// How to encode a block payload.
struct BlockEncodeOptions {
  /// Let each block store a component as residuals from the previous entry (width byte flag)
  /// when that needs fewer bits than the values themselves; false stores the values only (a
  /// measured variant, docs/format-block.md). Decoders read both.
  bool allow_delta = true;
};

/// Encodes the payload of a sparse-quantized channel (indices strictly increasing, below
/// 2^26; `channel` valid for its base) in the block layout. Deterministic.
Result<std::vector<uint8_t>> encodeBlockChannel(const Channel& channel, const BlockEncodeOptions& options = {});

/// Decodes a block payload into `channel` (storage sparse-quantized, `components` set, arrays
/// empty) of `entries` entries for a base of `vertex_count` vertices: fills `indices` and
/// `quantized`. kInvalidInput with the reason when the payload is malformed; never reads
/// outside `payload` and allocates only entries * (components + 1) words.
Status decodeBlockChannel(ByteSpan payload, uint32_t entries, uint32_t vertex_count, Channel& channel);

}  // namespace morphpack
