// Test helpers: files of testdata/ and the face rig's base mesh (testdata/face/base.obj).
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "morphpack/formats/file_io.h"
#include "morphpack/formats/mesh_io.h"
#include "morphpack/mesh.h"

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

}  // namespace testing_data
}  // namespace morphpack
