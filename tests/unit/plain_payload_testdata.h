// Test helpers of the plain payload tests (plain_payload_test.cpp, format 9.0, and
// short_plain_test.cpp, format 11.0's short form): a sparse-quantized channel, a file's
// payloads, and the runtime decoding of one payload.
#pragma once

#include <cstdint>
#include <vector>

#include "face_testdata.h"
#include "morphpack/formats/target_file.h"
#include "morphpack/runtime.h"
#include "morphpack/target_set.h"

namespace morphpack {
namespace testing_data {

/// A sparse-quantized channel of `components` components (step 0.01, bound 0.005).
inline Channel quantizedChannel(std::vector<uint32_t> indices, std::vector<int32_t> q, uint32_t components = 3) {
  Channel c;
  c.storage = Storage::kSparseQuantized;
  c.components = components;
  c.indices = std::move(indices);
  c.quantized = std::move(q);
  c.step = 0.01f;
  c.error_bound = 0.005;
  return c;
}

/// A set of one base of `vertex_count` vertices and one target 't' holding `channels`.
inline TargetSet oneTargetSet(uint32_t vertex_count, std::vector<Channel> channels) {
  TargetSet set;
  BaseFingerprint b;
  b.vertex_count = vertex_count;
  b.bbox_max[0] = 1.0f;
  set.bases.push_back(b);
  Target t;
  t.name = "t";
  t.channels = std::move(channels);
  set.targets.push_back(std::move(t));
  return set;
}

/// The payloads of `file`, in file order (`info`, when given, receives its layout).
inline std::vector<std::vector<uint8_t>> payloadsOf(const std::vector<uint8_t>& file, TargetFileInfo* info = nullptr) {
  TargetFileInfo own;
  TargetFileInfo& i = info ? *info : own;
  readSet(file, &i);
  std::vector<std::vector<uint8_t>> p;
  for (const SectionInfo& s : i.sections)
    if (s.type == "CHAN") p.emplace_back(file.begin() + long(s.offset), file.begin() + long(s.offset + s.size));
  return p;
}

/// Decodes a one-channel payload of `components` components with the runtime decoder under the
/// payload rules of `version`; `idx` and `val` receive the indices and value words.
inline const char* decodeOne(const std::vector<uint8_t>& payload, uint32_t storage, uint32_t components,
                             uint32_t entries, uint32_t vertex_count, std::vector<uint32_t>* idx,
                             std::vector<uint32_t>* val, rt::PayloadVersion version = rt::kPayloadV9) {
  std::vector<uint32_t> tables(rt::kTableScratchWords);
  idx->assign(entries, 0);
  val->assign(size_t(entries) * components, 0);
  return rt::decodePayload(payload.data(), payload.size(), storage, components, entries, vertex_count, nullptr,
                           nullptr, 0, idx->data(), val->data(), tables.data(), nullptr, nullptr, version);
}

}  // namespace testing_data
}  // namespace morphpack
