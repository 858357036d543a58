// Unit tests of threshold -> quantize composed, as the tools run them: the error against the
// original deltas stays within max(threshold, max error) and within the recorded bound.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "morphpack/quantize.h"
#include "morphpack/threshold.h"

namespace morphpack {
namespace {

// `targets` targets over one base of `vertices` vertices: about a third of the vertices move
// (deltas ~ N(0, 0.05)), and a quarter carry noise below 1e-5.
TargetSet randomRig(uint32_t vertices, int targets, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> big(0, 0.05f);
  std::uniform_real_distribution<float> noise(-5e-6f, 5e-6f);
  TargetSet set;
  BaseFingerprint b;
  b.vertex_count = vertices;
  b.bbox_max[0] = b.bbox_max[1] = b.bbox_max[2] = 1;
  set.bases.push_back(b);
  for (int t = 0; t < targets; ++t) {
    Target target;
    target.name = "t" + std::to_string(t);
    Channel c;
    for (uint32_t v = 0; v < vertices; ++v) {
      unsigned r = rng() % 12;
      if (r >= 7) continue;
      c.indices.push_back(v);
      for (int k = 0; k < 3; ++k) c.values.push_back(r < 4 ? big(rng) : noise(rng));
    }
    target.channels.push_back(c);
    set.targets.push_back(target);
  }
  return set;
}

double maxError(const Channel& ref, const Channel& out, uint32_t vertices) {
  std::vector<float> a = denseDeltas(ref, vertices), b = denseDeltas(out, vertices);
  double worst = 0;
  for (uint32_t v = 0; v < vertices; ++v) {
    double e2 = 0;
    for (int k = 0; k < 3; ++k) {
      double d = double(a[v * 3 + k]) - double(b[v * 3 + k]);
      e2 += d * d;
    }
    worst = std::fmax(worst, std::sqrt(e2));
  }
  return worst;
}

TEST(Pipeline, ThresholdThenQuantizeStaysWithinTheLargerTolerance) {
  const uint32_t vc = 4000;
  for (unsigned seed = 1; seed <= 3; ++seed) {
    TargetSet diff = randomRig(vc, 4, seed);
    ASSERT_TRUE(validateTargetSet(diff).isOk());
    for (auto [t, e] : {std::pair<double, double>{1e-4, 1e-3}, {1e-3, 1e-4}, {1e-2, 1e-2}}) {
      ThresholdOptions to;
      to.position = t;
      Result<TargetSet> th = thresholdDeltas(diff, to);
      ASSERT_TRUE(th.isOk());
      QuantizeOptions qo;
      qo.max_error = e;
      Result<TargetSet> q = quantizeDeltas(*th, qo);
      ASSERT_TRUE(q.isOk()) << q.status().message();
      ASSERT_TRUE(validateTargetSet(*q).isOk());
      for (size_t i = 0; i < diff.targets.size(); ++i) {
        const Channel& ref = diff.targets[i].channels[0];
        const Channel& out = q->targets[i].channels[0];
        double err = maxError(ref, out, vc);
        // Dropped and quantized entries are different entries, so the tolerances do not add.
        EXPECT_LE(err, std::fmax(t, e)) << "seed " << seed << " T " << t << " E " << e;
        // The recorded bound is sound (and may be as large as T + E).
        EXPECT_LE(err, out.error_bound);
        EXPECT_LE(out.error_bound, t + e + 1e-12);
      }
    }
  }
}

TEST(Pipeline, QuantizingTwiceOrThresholdingTwiceChangesNothing) {
  const uint32_t vc = 2000;
  TargetSet diff = randomRig(vc, 2, 9);
  ThresholdOptions to;
  to.position = 1e-4;
  Result<TargetSet> t1 = thresholdDeltas(diff, to);
  Result<TargetSet> t2 = thresholdDeltas(*t1, to);
  ASSERT_TRUE(t1.isOk() && t2.isOk());
  for (size_t i = 0; i < diff.targets.size(); ++i) {
    EXPECT_EQ(t1->targets[i].channels[0].indices, t2->targets[i].channels[0].indices);
    EXPECT_EQ(t1->targets[i].channels[0].error_bound, t2->targets[i].channels[0].error_bound);
  }
  QuantizeOptions qo;
  qo.max_error = 1e-3;
  Result<TargetSet> q1 = quantizeDeltas(*t1, qo);
  Result<TargetSet> q2 = quantizeDeltas(*q1, qo);
  ASSERT_TRUE(q1.isOk() && q2.isOk());
  for (size_t i = 0; i < diff.targets.size(); ++i) {
    EXPECT_EQ(q1->targets[i].channels[0].quantized, q2->targets[i].channels[0].quantized);
    EXPECT_EQ(q1->targets[i].channels[0].error_bound, q2->targets[i].channels[0].error_bound);
  }
}

}  // namespace
}  // namespace morphpack
