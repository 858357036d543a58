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

/// Expects `a` and `b` to hold the same targets with the same channels, index for index and
/// integer for integer (the quantized channels of packed files).
inline void expectSameChannels(const TargetSet& a, const TargetSet& b) {
  ASSERT_EQ(a.targets.size(), b.targets.size());
  for (size_t t = 0; t < a.targets.size(); ++t) {
    ASSERT_EQ(a.targets[t].channels.size(), b.targets[t].channels.size());
    for (size_t c = 0; c < a.targets[t].channels.size(); ++c) {
      EXPECT_EQ(a.targets[t].channels[c].indices, b.targets[t].channels[c].indices) << t << "/" << c;
      EXPECT_EQ(a.targets[t].channels[c].quantized, b.targets[t].channels[c].quantized) << t << "/" << c;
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
