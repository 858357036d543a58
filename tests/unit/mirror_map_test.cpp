// The mirror map of buildPredictionGraph: each vertex's mirror is the vertex nearest to its
// reflection within the tolerance, ties to the lower index, however crowded the positions are
// (lib/src/prediction_graph.cpp searches crowded grid cells through a k-d tree).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "morphpack/prediction_graph.h"

using namespace morphpack;

namespace {

// A strip of quads symmetric under x -> -x (columns x = -2..2), rows y = 0..rows-1.
Mesh symmetricStrip(int rows) {
  Mesh m;
  for (int y = 0; y < rows; ++y)
    for (int x = -2; x <= 2; ++x) {
      m.positions.push_back(float(x));
      m.positions.push_back(float(y));
      m.positions.push_back(0.0f);
    }
  for (uint32_t y = 0; y + 1 < uint32_t(rows); ++y)
    for (uint32_t x = 0; x < 4; ++x) {
      const uint32_t a = y * 5 + x;
      for (uint32_t v : {a, a + 1, a + 6, a + 5}) m.face_indices.push_back(v);
      m.face_sizes.push_back(4);
    }
  return m;
}

void addVertex(Mesh& m, float x, float y, float z) {
  m.positions.push_back(x);
  m.positions.push_back(y);
  m.positions.push_back(z);
}

// The rule by brute force over every vertex: the minimum of (squared distance, index) over the
// vertices within `tol` of the reflection of i through x = 0, computed as the library does.
std::vector<uint32_t> bruteForceMirror(const Mesh& m, double tol) {
  const uint32_t vc = m.vertexCount();
  std::vector<uint32_t> out(vc, kNoMirror);
  for (uint32_t i = 0; i < vc; ++i) {
    const double q[3] = {2 * 0.0 - double(m.positions[3 * i]), m.positions[3 * i + 1], m.positions[3 * i + 2]};
    double best_d = tol * tol;
    for (uint32_t j = 0; j < vc; ++j) {
      double d = 0;
      for (int a = 0; a < 3; ++a) {
        const double t = double(m.positions[3 * j + a]) - q[a];
        d += t * t;
      }
      if (d < best_d || (d == best_d && out[i] == kNoMirror)) {
        out[i] = j;  // j ascends, so an equal distance later never replaces a lower index
        best_d = d;
      }
    }
  }
  return out;
}

double diagonal(const Mesh& m) {
  double lo[3], hi[3];
  for (int a = 0; a < 3; ++a) lo[a] = hi[a] = m.positions[a];
  for (uint32_t i = 0; i < m.vertexCount(); ++i)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], double(m.positions[3 * i + a]));
      hi[a] = std::max(hi[a], double(m.positions[3 * i + a]));
    }
  double d = 0;
  for (int a = 0; a < 3; ++a) d += (hi[a] - lo[a]) * (hi[a] - lo[a]);
  return std::sqrt(d);
}

TEST(MirrorMap, CrowdedNearlyCoincidentVerticesTakeTheNearestReflection) {
  // 1,500 vertices scattered within 1e-6 of a point of the mirror plane, every one of them
  // within the tolerance of all the others (one crowded grid cell: its k-d tree answers), plus
  // exact copies of some of them (the lowest index of a position wins) and 300 more spread over
  // the few cells around a point of the plane.
  Mesh m = symmetricStrip(40);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> tiny(-1e-6f, 1e-6f), wide(-4e-3f, 4e-3f);
  for (int i = 0; i < 1500; ++i) addVertex(m, tiny(rng), 20.0f + tiny(rng), 1.0f + tiny(rng));
  for (int i = 0; i < 50; ++i) {
    const uint32_t j = m.vertexCount() - 1500 + uint32_t(i) * 7;
    addVertex(m, m.positions[3 * j], m.positions[3 * j + 1], m.positions[3 * j + 2]);
  }
  for (int i = 0; i < 300; ++i) addVertex(m, wide(rng), 30.0f + wide(rng), wide(rng));
  PredictionGraphOptions o;
  Result<PredictionGraph> g = buildPredictionGraph(m, o);
  ASSERT_TRUE(g.isOk()) << g.status().message();
  const std::vector<uint32_t> expected = bruteForceMirror(m, o.mirror_tolerance * diagonal(m));
  size_t clustered = 0;
  for (uint32_t i = 0; i < m.vertexCount(); ++i) {
    ASSERT_EQ(g->mirror[i], expected[i]) << "vertex " << i;
    clustered += i >= 200 && expected[i] != kNoMirror;
  }
  // Not vacuous: the strip is matched column to column and the crowded vertices find mirrors.
  EXPECT_EQ(g->mirror[0], 4u);
  EXPECT_EQ(g->mirror[2], 2u);
  EXPECT_GT(clustered, 1500u);
}

TEST(MirrorMap, ExactTiesInACrowdedCellGoToTheLowerIndex) {
  // A lattice of 80 vertices (x = 1..4 h, y = 0.5 + 2 j h, h = 2^-20: exact floats) fills one
  // grid cell; 19 vertices at x = -h, y halfway between two lattice rows, reflect to points
  // exactly as far (h) from two lattice vertices. The lattice is added from the top row down,
  // so the lower index is the upper vertex of each tie, and the k-d tree of the cell splits
  // along y: the two are in different leaves, the second of which a search that pruned ties
  // would skip.
  Mesh m = symmetricStrip(3);
  const float h = std::ldexp(1.0f, -20);
  for (int j = 19; j >= 0; --j)
    for (int i = 1; i <= 4; ++i) addVertex(m, float(i) * h, 0.5f + float(2 * j) * h, 1.0f);
  for (int j = 0; j < 19; ++j) addVertex(m, -h, 0.5f + float(2 * j + 1) * h, 1.0f);
  PredictionGraphOptions o;
  Result<PredictionGraph> g = buildPredictionGraph(m, o);
  ASSERT_TRUE(g.isOk()) << g.status().message();
  const std::vector<uint32_t> expected = bruteForceMirror(m, o.mirror_tolerance * diagonal(m));
  for (uint32_t i = 0; i < m.vertexCount(); ++i) ASSERT_EQ(g->mirror[i], expected[i]) << "vertex " << i;
  // Vertex 15 + 80 + j reflects between rows j and j + 1; row r's x = h vertex is 15 + 4 (19 - r).
  for (uint32_t j = 0; j < 19; ++j) EXPECT_EQ(g->mirror[15 + 80 + j], 15 + 4 * (19 - (j + 1))) << j;
}

}  // namespace
