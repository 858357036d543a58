// morphpack: the packed (entropy-coded) channel encoding used by packed target files.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "morphpack/status.h"
#include "morphpack/target_set.h"

namespace morphpack {

/// A read-only byte range.
struct ByteSpan {
  const uint8_t* data = nullptr;
  size_t size = 0;
};

/// A packed payload never decodes to more than this many values (entries * components) per
/// payload byte; the encoder pads short payloads so that readers can bound allocations by the
/// file size before decoding. See docs/format.md.
constexpr size_t kMaxValuesPerPackedByte = 64;

/// Encodes the deltas of every channel of `set`, in target order then channel order, into one
/// payload per channel. Channels may be predicted from channels that come before them.
/// `set` must be valid (validateTargetSet). Returns one byte vector per channel.
/// `threads`: channels encoded at once (0 = one per hardware thread, at most 1024); the bytes
/// are the same for any count.
Result<std::vector<std::vector<uint8_t>>> encodePackedChannels(const TargetSet& set, unsigned threads = 1);

/// Decodes packed payloads into `set`, whose channel descriptors (semantic, storage, components,
/// step, error bound) and base fingerprints are already filled and whose channels have
/// `indices`/`values`/`quantized` empty. `entry_counts` gives each channel's stored entry
/// count, in the same order as `payloads`. Fails with kInvalidInput on any inconsistency.
Status decodePackedChannels(TargetSet& set, const std::vector<ByteSpan>& payloads,
                            const std::vector<uint32_t>& entry_counts);

}  // namespace morphpack
