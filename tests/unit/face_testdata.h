// Test helpers: files of testdata/ and the face rig's base mesh (testdata/face/base.obj).
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "morphpack/formats/file_io.h"
#include "morphpack/formats/mesh_io.h"
#include "morphpack/mesh.h"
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

}  // namespace testing_data
}  // namespace morphpack
