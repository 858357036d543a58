// Small target sets covering every storage, semantic and layout feature of the target file,
// built in code: seeds for fuzz_target_file (make_fuzz_seeds) and inputs of the corruption sweep
// (tests/unit/corruption_test.cpp). Header-only.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "morphpack/mesh.h"
#include "morphpack/target_set.h"

namespace morphpack {
namespace samples {

inline BaseFingerprint base(const std::string& name, uint32_t vertices, uint32_t mesh = 0,
                            uint32_t primitive = 0) {
  BaseFingerprint b;
  b.name = name;
  b.mesh_index = mesh;
  b.primitive_index = primitive;
  b.vertex_count = vertices;
  b.position_hash = 0x1234567890abcdefull ^ vertices;
  b.topology_hash = 0xfedcba0987654321ull + mesh;
  for (int k = 0; k < 3; ++k) {
    b.bbox_min[k] = -1.0f - float(k);
    b.bbox_max[k] = 2.0f + float(k);
  }
  return b;
}

inline Channel sparse(Semantic semantic, uint32_t components, std::vector<uint32_t> indices,
                      uint32_t set = 0, const std::string& name = {}) {
  Channel c;
  c.semantic = semantic;
  c.set = set;
  c.name = name;
  c.components = components;
  c.storage = Storage::kSparseFloat;
  c.indices = std::move(indices);
  for (size_t i = 0; i < c.indices.size() * components; ++i)
    c.values.push_back(0.125f * float(int(i % 17) - 8) + 0.001f * float(i));
  return c;
}

inline Channel dense(Semantic semantic, uint32_t components, uint32_t vertices) {
  Channel c;
  c.semantic = semantic;
  c.components = components;
  c.storage = Storage::kDenseFloat;
  for (size_t i = 0; i < size_t(vertices) * components; ++i)
    c.values.push_back(i % 5 == 0 ? 0.0f : 0.01f * float(int(i % 23) - 11));
  c.error_bound = 1e-6;
  return c;
}

inline Channel quantized(Semantic semantic, uint32_t components, std::vector<uint32_t> indices,
                         float step) {
  Channel c;
  c.semantic = semantic;
  c.components = components;
  c.storage = Storage::kSparseQuantized;
  c.indices = std::move(indices);
  c.step = step;
  for (size_t i = 0; i < c.indices.size() * components; ++i)
    c.quantized.push_back(int32_t(i * 7 % 31) - 15);
  c.error_bound = step * 0.8660254;
  return c;
}

inline Target target(const std::string& name, uint32_t base, std::vector<Channel> channels) {
  Target t;
  t.name = name;
  t.base = base;
  t.channels = std::move(channels);
  return t;
}

/// Named sample sets, each valid (validateTargetSet) and small (at most a few kilobytes).
inline std::vector<std::pair<std::string, TargetSet>> sampleSets() {
  std::vector<std::pair<std::string, TargetSet>> out;
  {
    TargetSet s;
    s.bases.push_back(base("", 4));
    s.targets.push_back(target("smile", 0, {sparse(Semantic::kPosition, 3, {1, 3})}));
    out.emplace_back("sparse", std::move(s));
  }
  {
    TargetSet s;
    s.bases.push_back(base("face", 40));
    s.targets.push_back(target("blink", 0, {dense(Semantic::kPosition, 3, 40),
                                            sparse(Semantic::kNormal, 3, {0, 5, 39})}));
    s.targets.push_back(target("frown", 0, {quantized(Semantic::kPosition, 3, {2, 3, 4, 30}, 0.001f)}));
    out.emplace_back("mixed", std::move(s));
  }
  {
    TargetSet s;
    s.bases.push_back(base("body/0", 16, 0, 0));
    s.bases.push_back(base("body/1", 9, 0, 1));
    s.targets.push_back(target("breathe", 0, {sparse(Semantic::kPosition, 3, {0, 15}),
                                              sparse(Semantic::kTexCoord, 2, {7}, 1),
                                              sparse(Semantic::kColor, 4, {1, 2}, 0),
                                              sparse(Semantic::kTangent, 3, {3})}));
    s.targets.push_back(target("breathe", 1, {sparse(Semantic::kCustom, 1, {8}, 0, "_PRESSURE"),
                                              quantized(Semantic::kColor, 3, {0, 1, 2}, 0.25f)}));
    s.targets.push_back(target("empty", 1, {}));
    out.emplace_back("multibase", std::move(s));
  }
  {
    TargetSet s;
    s.bases.push_back(base("", 0));
    out.emplace_back("notargets", std::move(s));
  }
  {
    TargetSet s;
    s.bases.push_back(base("", 3));
    s.targets.push_back(target("none", 0, {sparse(Semantic::kPosition, 3, {})}));
    out.emplace_back("zeroentries", std::move(s));
  }
  return out;
}

}  // namespace samples
}  // namespace morphpack
