// Unit tests of the rate choice aimed at a prediction graph (QuantizeOptions::graphs): the
// bound holds, kept entries take the neighbour-mean lattice point of predictor 4 when it lies
// within the bound, the file packs smaller than with the previous-entry aim, and the output is
// the same for any thread count.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "morphpack/codec.h"
#include "morphpack/prediction_graph.h"
#include "morphpack/quantize.h"

namespace morphpack {
namespace {

// A w x h grid of quads, bent (z = x^2 / 100), whose vertices are numbered in a scrambled order
// (a fixed pseudo-random permutation), so that the previous stored entry is a poor
// prediction and the mesh neighbours a good one. `jitter` moves every vertex a little (0: the
// grid is mirror-symmetric in x).
Mesh scrambledGrid(uint32_t w, uint32_t h, float jitter) {
  const uint32_t vc = w * h;
  Mesh m;
  m.positions.resize(size_t(vc) * 3);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-jitter, jitter);
  std::vector<uint32_t> perm(vc);
  for (uint32_t p = 0; p < vc; ++p) perm[p] = p;
  for (uint32_t p = vc; p > 1; --p) std::swap(perm[p - 1], perm[rng() % p]);  // Fisher-Yates
  auto id = [&](uint32_t x, uint32_t y) { return perm[y * w + x]; };
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x) {
      float* p = &m.positions[size_t(id(x, y)) * 3];
      p[0] = float(x) - float(w - 1) / 2 + u(rng);
      p[1] = float(y) + u(rng);
      p[2] = 0.01f * p[0] * p[0] + u(rng);
    }
  for (uint32_t y = 0; y + 1 < h; ++y)
    for (uint32_t x = 0; x + 1 < w; ++x) {
      m.face_sizes.push_back(4);
      for (uint32_t v : {id(x, y), id(x + 1, y), id(x + 1, y + 1), id(x, y + 1)}) m.face_indices.push_back(v);
    }
  return m;
}

// A float target over `mesh`: each vertex's delta is f(x, y) (3 components, model units);
// deltas no longer than 1e-6 are not stored.
template <typename F>
Target fieldTarget(const std::string& name, const Mesh& mesh, F f) {
  Target t;
  t.name = name;
  Channel c;
  c.semantic = Semantic::kPosition;
  c.components = 3;
  for (uint32_t i = 0; i < mesh.vertexCount(); ++i) {
    float d[3];
    f(mesh.positions[size_t(i) * 3], mesh.positions[size_t(i) * 3 + 1], d);
    if (std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) <= 1e-6f) continue;
    c.indices.push_back(i);
    c.values.insert(c.values.end(), d, d + 3);
  }
  t.channels.push_back(std::move(c));
  return t;
}

// A smooth bump around (cx, cy) of radius r, zero outside, plus a gentle slope.
void bump(float x, float y, float cx, float cy, float r, float* d) {
  float q = ((x - cx) * (x - cx) + (y - cy) * (y - cy)) / (r * r);
  float a = q < 1 ? (1 - q) * (1 - q) : 0;
  d[0] = 0.3f * a * (x - cx) / r;
  d[1] = 0.2f * a;
  d[2] = 0.5f * a * std::cos(0.2f * y);
}

// A rig over `mesh`: a left/right pair mirrored in x (x component negated) and a symmetric one.
TargetSet rig(const Mesh& mesh) {
  TargetSet s;
  s.bases.push_back(fingerprintMesh(mesh));
  s.targets.push_back(fieldTarget("puff_L", mesh, [](float x, float y, float* d) { bump(x, y, -9, 12, 25, d); }));
  s.targets.push_back(fieldTarget("puff_R", mesh, [](float x, float y, float* d) {
    bump(-x, y, -9, 12, 25, d);
    d[0] = -d[0];
  }));
  s.targets.push_back(fieldTarget("open", mesh, [](float x, float y, float* d) { bump(x, y, 0, 20, 30, d); }));
  EXPECT_TRUE(validateTargetSet(s).isOk()) << validateTargetSet(s).message();
  return s;
}

QuantizeOptions rateOptions(double e, const PredictionGraph* graph) {
  QuantizeOptions o;
  o.max_error = e;
  o.rounding = Rounding::kRate;
  if (graph) o.graphs = {graph};
  return o;
}

// The largest Euclidean distance between the reconstructed deltas of `q` and those of `in`.
double measuredError(const Channel& in, const Channel& q, uint32_t vc) {
  std::vector<float> a = denseDeltas(in, vc), b = denseDeltas(q, vc);
  double worst = 0;
  for (size_t v = 0; v < vc; ++v) {
    double e2 = 0;
    for (size_t k = 0; k < 3; ++k) {
      double d = double(a[v * 3 + k]) - double(b[v * 3 + k]);
      e2 += d * d;
    }
    worst = std::fmax(worst, std::sqrt(e2));
  }
  return worst;
}

// Bytes of the packed payloads (with the graph predictors) plus the graph record.
size_t packedBytes(const TargetSet& s, const PredictionGraph& g) {
  auto payloads = encodePackedChannels(s, 1, {&g});
  EXPECT_TRUE(payloads.isOk()) << payloads.status().message();
  size_t n = encodePredictionGraph(g).size();
  for (const auto& p : *payloads) n += p.size();
  return n;
}

TEST(QuantizeGraph, BoundHoldsAndPacksSmallerThanThePreviousEntryAim) {
  const Mesh mesh = scrambledGrid(41, 41, 0);
  auto g = buildPredictionGraph(mesh);
  ASSERT_TRUE(g.isOk()) << g.status().message();
  size_t mirrored = 0;
  for (uint32_t m : g->mirror) mirrored += m != kNoMirror;
  ASSERT_EQ(mirrored, mesh.vertexCount());  // the twin and mirror aims are in play
  for (uint32_t i = 0; i < mesh.vertexCount(); ++i)
    ASSERT_EQ(mesh.positions[size_t(g->mirror[i]) * 3], -mesh.positions[size_t(i) * 3]);  // through x = 0
  const TargetSet in = rig(mesh);
  const uint32_t vc = mesh.vertexCount();
  for (double e : {1e-3, 1e-4}) {
    SCOPED_TRACE("e " + std::to_string(e));
    QuantizeReport report;
    QuantizeOptions o = rateOptions(e, &*g);
    o.report = &report;
    Result<TargetSet> aimed = quantizeDeltas(in, o);
    ASSERT_TRUE(aimed.isOk()) << aimed.status().message();
    ASSERT_TRUE(validateTargetSet(*aimed).isOk()) << validateTargetSet(*aimed).message();
    Result<TargetSet> previous = quantizeDeltas(in, rateOptions(e, nullptr));
    ASSERT_TRUE(previous.isOk());
    for (size_t t = 0; t < in.targets.size(); ++t) {
      const Channel& c = aimed->targets[t].channels[0];
      EXPECT_LE(measuredError(in.targets[t].channels[0], c, vc), e) << in.targets[t].name;
      EXPECT_LE(c.error_bound, e * (1 + 1e-6));
      // Same steps as without the graph: the aim changes the integers, not the lattice.
      EXPECT_EQ(c.step, previous->targets[t].channels[0].step);
    }
    EXPECT_TRUE(report.graph_aimed);
    const size_t a = packedBytes(*aimed, *g), p = packedBytes(*previous, *g);
    EXPECT_EQ(report.graph_aimed_bytes, a);
    EXPECT_LT(double(a), 0.99 * double(p)) << "aimed " << a << " previous " << p;
  }
}

// NM_k(D, i) of docs/format-packed.md, written out: the lower-index neighbours' sum s and
// count n, W(n) = floor((65536 + floor(n / 2)) / n), floor((s * W(n) + 32768) / 65536).
int64_t neighbourMeanOf(const PredictionGraph& g, const std::vector<int32_t>& dense, uint32_t i, uint32_t k) {
  const int64_t n = g.first[i + 1] - g.first[i];
  if (n == 0) return 0;
  int64_t s = 0;
  for (uint32_t q = g.first[i]; q < g.first[i + 1]; ++q) s += dense[size_t(g.neighbours[q]) * 3 + k];
  const int64_t w = (65536 + n / 2) / n;
  const int64_t p = s * w + 32768;
  return p >= 0 ? p / 65536 : -((-p + 65535) / 65536);
}

TEST(QuantizeGraph, KeptEntriesTakeTheNeighbourMeanWhenItIsWithinTheBound) {
  // A target far from symmetric, first in the set and without a twin (so no earlier target to
  // aim at): its residuals against the mirror are large, so its aim is the neighbour mean of
  // predictor 4. The rig follows it so that the graph pays.
  const Mesh mesh = scrambledGrid(41, 41, 0);
  auto g = buildPredictionGraph(mesh);
  ASSERT_TRUE(g.isOk());
  TargetSet in = rig(mesh);
  in.targets.insert(in.targets.begin(),
                    fieldTarget("sneer", mesh, [](float x, float y, float* d) { bump(x, y, 12, 8, 22, d); }));
  const double e = 1e-3;
  QuantizeReport report;
  QuantizeOptions o = rateOptions(e, &*g);
  o.report = &report;
  Result<TargetSet> out = quantizeDeltas(in, o);
  ASSERT_TRUE(out.isOk()) << out.status().message();
  ASSERT_TRUE(report.graph_aimed) << report.graph_aimed_bytes << " " << report.previous_bytes;
  const Channel& src = in.targets[0].channels[0];
  const Channel& q = out->targets[0].channels[0];
  const uint32_t vc = mesh.vertexCount();
  std::vector<int32_t> dense(size_t(vc) * 3, 0);  // vertices not stored count as 0
  for (size_t e2 = 0; e2 < q.indices.size(); ++e2)
    for (uint32_t k = 0; k < 3; ++k) dense[size_t(q.indices[e2]) * 3 + k] = q.quantized[e2 * 3 + k];
  std::vector<float> x = denseDeltas(src, vc);
  size_t within = 0, hit = 0, not_nearest = 0;
  for (size_t e2 = 0; e2 < q.indices.size(); ++e2) {
    const uint32_t i = q.indices[e2];
    int64_t nm[3];
    double err2 = 0;
    bool nearest = true;
    for (uint32_t k = 0; k < 3; ++k) {
      nm[k] = neighbourMeanOf(*g, dense, i, k);
      double d = double(float(nm[k]) * q.step) - double(x[size_t(i) * 3 + k]);
      err2 += d * d;
      nearest = nearest && nm[k] == int64_t(std::nearbyint(double(x[size_t(i) * 3 + k]) / double(q.step)));
    }
    if (!(err2 < e * e * (1 - 1e-6))) continue;
    ++within;
    bool same = true;
    for (uint32_t k = 0; k < 3; ++k) same = same && q.quantized[e2 * 3 + k] == nm[k];
    hit += same;
    not_nearest += same && !nearest;
  }
  EXPECT_EQ(hit, within);
  // Not vacuous: many entries, and some where the neighbour mean is not the nearest point.
  EXPECT_GT(within, 20u) << q.indices.size();
  EXPECT_GT(not_nearest, 5u) << within;
  EXPECT_LE(measuredError(src, q, vc), e);
}

TEST(QuantizeGraph, SameOutputForAnyThreadCount) {
  const Mesh mesh = scrambledGrid(31, 31, 0);
  auto g = buildPredictionGraph(mesh);
  ASSERT_TRUE(g.isOk());
  const TargetSet in = rig(mesh);
  QuantizeOptions o = rateOptions(1e-3, &*g);
  o.threads = 1;
  Result<TargetSet> a = quantizeDeltas(in, o);
  o.threads = 3;
  Result<TargetSet> b = quantizeDeltas(in, o);
  ASSERT_TRUE(a.isOk() && b.isOk());
  for (size_t t = 0; t < in.targets.size(); ++t) {
    EXPECT_EQ(a->targets[t].channels[0].indices, b->targets[t].channels[0].indices);
    EXPECT_EQ(a->targets[t].channels[0].quantized, b->targets[t].channels[0].quantized);
  }
}

TEST(QuantizeGraph, NearestRoundingIgnoresTheGraph) {
  const Mesh mesh = scrambledGrid(21, 21, 0);
  auto g = buildPredictionGraph(mesh);
  ASSERT_TRUE(g.isOk());
  const TargetSet in = rig(mesh);
  QuantizeOptions with = rateOptions(1e-3, &*g), without = rateOptions(1e-3, nullptr);
  with.rounding = without.rounding = Rounding::kNearest;
  QuantizeReport report;
  with.report = &report;
  Result<TargetSet> a = quantizeDeltas(in, with), b = quantizeDeltas(in, without);
  ASSERT_TRUE(a.isOk() && b.isOk());
  EXPECT_EQ(report.graph_aimed_bytes, 0u);
  for (size_t t = 0; t < in.targets.size(); ++t)
    EXPECT_EQ(a->targets[t].channels[0].quantized, b->targets[t].channels[0].quantized);
}

TEST(QuantizeGraph, AGraphOfAnotherSizeIsAUsageError) {
  const Mesh mesh = scrambledGrid(21, 21, 0);
  auto g = buildPredictionGraph(scrambledGrid(20, 21, 0));
  ASSERT_TRUE(g.isOk());
  Result<TargetSet> out = quantizeDeltas(rig(mesh), rateOptions(1e-3, &*g));
  EXPECT_EQ(out.status().code(), ErrorCode::kUsage);
  EXPECT_EQ(out.status().message(), "quantize: the prediction graph of base 0 has 420 vertices, the base 441");
}

}  // namespace
}  // namespace morphpack
