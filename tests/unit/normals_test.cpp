#include <gtest/gtest.h>

#include <cmath>

#include "morphpack/normals.h"

using namespace morphpack;

TEST(RecomputeNormals, AreaWeightedOverQuadsAndTriangles) {
  // A unit quad in z=0 and a small triangle folded up along x=1: vertex 1 and 2 are shared.
  Mesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 1, 0, 0.1f};
  m.face_sizes = {4, 3};
  m.face_indices = {0, 1, 2, 3, 1, 4, 2};
  EXPECT_EQ(recomputeNormals(m), 0u);
  const VertexAttribute* n = m.findAttribute(Semantic::kNormal);
  ASSERT_NE(n, nullptr);
  EXPECT_FLOAT_EQ(n->values[0], 0.0f);
  EXPECT_FLOAT_EQ(n->values[2], 1.0f);
  // Vertex 4 only touches the triangle (normal -x): exactly (-1, 0, 0).
  EXPECT_FLOAT_EQ(n->values[12], -1.0f);
  EXPECT_FLOAT_EQ(n->values[13], 0.0f);
  // Vertex 1: quad (area 1, +z) plus triangle (area 0.05, -x), weighted by area, normalized.
  double len = std::sqrt(1.0 + 0.05 * 0.05);
  EXPECT_NEAR(n->values[3], -0.05 / len, 1e-6);
  EXPECT_NEAR(n->values[4], 0.0, 1e-7);
  EXPECT_NEAR(n->values[5], 1.0 / len, 1e-6);
}

TEST(RecomputeNormals, ZeroAreaFacesGiveZeroNormalsAndAreCounted) {
  Mesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 2, 0, 0, 5, 5, 5};
  m.face_sizes = {3};
  m.face_indices = {0, 1, 2};  // collinear: zero area; vertex 3 is in no face
  EXPECT_EQ(recomputeNormals(m), 4u);
  const VertexAttribute* n = m.findAttribute(Semantic::kNormal);
  ASSERT_NE(n, nullptr);
  for (float v : n->values) EXPECT_EQ(v, 0.0f);
}
