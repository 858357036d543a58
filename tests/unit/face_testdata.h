// Test helpers: files of testdata/ and the face rig's base mesh (testdata/face/base.obj).
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "morphpack/formats/file_io.h"
#include "morphpack/formats/mesh_io.h"
#include "morphpack/formats/target_file.h"
#include "morphpack/mesh.h"
#include "morphpack/runtime.h"
#include "morphpack/target_set.h"

namespace morphpack {
namespace testing_data {

/// The bytes of testdata/`relative` (a test failure, and empty, when it cannot be read).
inline std::vector<uint8_t> testdata(const std::string& relative) {
  Result<std::vector<uint8_t>> b = readInput(std::string(MORPHPACK_TESTDATA) + "/" + relative);
  EXPECT_TRUE(b.isOk()) << relative << ": " << b.status().message();
  return b.isOk() ? *b : std::vector<uint8_t>{};
}

/// testdata/face/base.obj, the base of the face rig and its goldens.
inline Mesh faceMesh() {
  const std::string path = std::string(MORPHPACK_TESTDATA) + "/face/base.obj";
  Result<Mesh> m = readMesh(path, testdata("face/base.obj"));
  EXPECT_TRUE(m.isOk()) << m.status().message();
  return m.isOk() ? *m : Mesh{};
}

/// A w x h grid of quads in the plane z = 0, vertex (x, y) at (x, y, 0). `order`, when given
/// (w * h entries, a permutation), stores grid vertex y * w + x at index order[y * w + x];
/// otherwise the vertices are in row order.
inline Mesh quadGrid(uint32_t w, uint32_t h, const std::vector<uint32_t>* order = nullptr) {
  auto at = [&](uint32_t g) { return order ? (*order)[g] : g; };
  Mesh m;
  m.positions.resize(size_t(w) * h * 3);
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x) {
      const uint32_t v = at(y * w + x);
      m.positions[3 * size_t(v)] = float(x);
      m.positions[3 * size_t(v) + 1] = float(y);
      m.positions[3 * size_t(v) + 2] = 0;
    }
  for (uint32_t y = 0; y + 1 < h; ++y)
    for (uint32_t x = 0; x + 1 < w; ++x) {
      m.face_sizes.push_back(4);
      for (uint32_t g : {y * w + x, y * w + x + 1, (y + 1) * w + x + 1, (y + 1) * w + x}) m.face_indices.push_back(at(g));
    }
  return m;
}

/// Expects `a` and `b` to hold the same targets with the same channels, index for index,
/// integer for integer (the quantized channels of packed files) and float for float.
inline void expectSameChannels(const TargetSet& a, const TargetSet& b) {
  ASSERT_EQ(a.targets.size(), b.targets.size());
  for (size_t t = 0; t < a.targets.size(); ++t) {
    ASSERT_EQ(a.targets[t].channels.size(), b.targets[t].channels.size());
    for (size_t c = 0; c < a.targets[t].channels.size(); ++c) {
      const Channel& x = a.targets[t].channels[c];
      const Channel& y = b.targets[t].channels[c];
      EXPECT_EQ(x.indices, y.indices) << t << "/" << c;
      EXPECT_EQ(x.quantized, y.quantized) << t << "/" << c;
      ASSERT_EQ(x.values.size(), y.values.size()) << t << "/" << c;
      for (size_t i = 0; i < x.values.size(); ++i) EXPECT_EQ(x.values[i], y.values[i]) << t << "/" << c << " [" << i << "]";
    }
  }
}

/// The target set of a target file's bytes (a test failure, and an empty set, when it does not
/// read).
inline TargetSet readSet(const std::vector<uint8_t>& file, TargetFileInfo* info = nullptr, const ReadOptions& ro = {}) {
  Result<TargetSet> s = readTargetFile(file.data(), file.size(), info, ro);
  EXPECT_TRUE(s.isOk()) << s.status().message();
  return s.isOk() ? *s : TargetSet{};
}

/// Every channel of `file` as the runtime decodes it: indices and float deltas, in file order.
struct Decoded {
  std::vector<std::vector<uint32_t>> indices;
  std::vector<std::vector<float>> deltas;
};
inline Decoded runtimeDecode(const std::vector<uint8_t>& file, const Mesh* mesh = nullptr) {
  Decoded d;
  rt::TargetFile f;
  std::string err;
  EXPECT_TRUE(f.open(file.data(), file.size(), &err)) << err;
  if (mesh && f.needsBaseMesh(0)) {
    EXPECT_TRUE(f.setBaseMesh(0, mesh->positions.data(), mesh->vertexCount(), mesh->face_sizes.data(),
                              mesh->face_sizes.size(), mesh->face_indices.data(), mesh->face_indices.size(), &err))
        << err;
  }
  std::vector<uint64_t> scratch((f.scratchBytes() + 7) / 8);
  for (size_t c = 0; c < f.channelCount(); ++c) {
    const rt::ChannelInfo& ci = f.channel(c);
    std::vector<uint32_t> idx(ci.entries);
    std::vector<float> v(size_t(ci.entries) * ci.components);
    EXPECT_TRUE(f.decodeChannel(c, idx.data(), v.data(), scratch.data(), scratch.size() * 8, &err)) << c << ": " << err;
    d.indices.push_back(idx);
    d.deltas.push_back(v);
  }
  return d;
}

}  // namespace testing_data
}  // namespace morphpack
