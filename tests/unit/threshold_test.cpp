// Unit tests of lib/src/threshold.cpp: what is dropped, what is kept, and the error bound.
#include "morphpack/threshold.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <limits>

namespace morphpack {
namespace {

// One base of `vertices` vertices whose bounding box is [0,0,0]..[3,4,0] (diagonal 5).
TargetSet baseOnly(uint32_t vertices) {
  TargetSet set;
  BaseFingerprint b;
  b.vertex_count = vertices;
  b.bbox_max[0] = 3;
  b.bbox_max[1] = 4;
  set.bases.push_back(b);
  return set;
}

Channel sparse(Semantic s, std::vector<uint32_t> idx, std::vector<float> vals, double bound = 0,
               uint32_t components = 3) {
  Channel c;
  c.semantic = s;
  c.components = components;
  c.storage = Storage::kSparseFloat;
  c.indices = std::move(idx);
  c.values = std::move(vals);
  c.error_bound = bound;
  return c;
}

TargetSet oneTarget(std::vector<Channel> channels, uint32_t vertices = 8) {
  TargetSet set = baseOnly(vertices);
  Target t;
  t.name = "smile";
  t.channels = std::move(channels);
  set.targets.push_back(t);
  EXPECT_TRUE(validateTargetSet(set).isOk()) << validateTargetSet(set).message();
  return set;
}

TEST(Threshold, DropsDeltasNoLongerThanEpsilonAndKeepsLongerOnes) {
  // Lengths: 0.5 (3-4-0 triangle / 10), exactly 0.25, 0.2500001, 0.
  TargetSet in = oneTarget({sparse(Semantic::kPosition, {0, 2, 5, 7},
                                   {0.3f, 0.4f, 0, 0, 0.25f, 0, 0, 0, 0.2500001f, 0, 0, 0})});
  ThresholdOptions o;
  o.position = 0.25;
  Result<TargetSet> out = thresholdDeltas(in, o);
  ASSERT_TRUE(out.isOk()) << out.status().message();
  ASSERT_TRUE(validateTargetSet(*out).isOk());
  const Channel& c = out->targets[0].channels[0];
  EXPECT_EQ(c.storage, Storage::kSparseFloat);
  EXPECT_EQ(c.indices, (std::vector<uint32_t>{0, 5}));
  EXPECT_EQ(c.values, (std::vector<float>{0.3f, 0.4f, 0, 0, 0, 0.2500001f}));
  // The longest dropped delta is exactly 0.25; the bound covers it and barely more.
  EXPECT_GE(c.error_bound, 0.25);
  EXPECT_LT(c.error_bound, 0.25 + 1e-15);
}

TEST(Threshold, ErrorBoundGrowsFromTheInputBound) {
  TargetSet in = oneTarget({sparse(Semantic::kPosition, {1, 3}, {0.001f, 0, 0, 1, 1, 1}, 0.01)});
  ThresholdOptions o;
  o.position = 0.01;
  Result<TargetSet> out = thresholdDeltas(in, o);
  ASSERT_TRUE(out.isOk());
  const Channel& c = out->targets[0].channels[0];
  EXPECT_EQ(c.indices, (std::vector<uint32_t>{3}));
  EXPECT_GE(c.error_bound, 0.01 + double(0.001f));
  EXPECT_LT(c.error_bound, 0.01 + double(0.001f) + 1e-15);
}

TEST(Threshold, NothingDroppedKeepsTheBoundExactly) {
  TargetSet in = oneTarget({sparse(Semantic::kPosition, {1}, {1, 0, 0}, 0.125)});
  ThresholdOptions o;
  o.position = 0.5;
  Result<TargetSet> out = thresholdDeltas(in, o);
  ASSERT_TRUE(out.isOk());
  EXPECT_EQ(out->targets[0].channels[0].error_bound, 0.125);
  EXPECT_EQ(out->targets[0].channels[0].indices.size(), 1u);
}

TEST(Threshold, ZeroDropsOnlyExactZeros) {
  TargetSet in = oneTarget({sparse(Semantic::kPosition, {0, 1, 2},
                                   {0, 0, 0, std::numeric_limits<float>::denorm_min(), 0, 0,
                                    -0.0f, 0, 0})});
  Result<TargetSet> out = thresholdDeltas(in, ThresholdOptions{});
  ASSERT_TRUE(out.isOk());
  const Channel& c = out->targets[0].channels[0];
  EXPECT_EQ(c.indices, (std::vector<uint32_t>{1}));
  EXPECT_EQ(c.error_bound, 0.0);
}

TEST(Threshold, RelativeUsesTheBaseDiagonal) {
  // Diagonal 5: --position 0.01 --relative means 0.05 model units.
  TargetSet in = oneTarget({sparse(Semantic::kPosition, {0, 1}, {0.049f, 0, 0, 0.051f, 0, 0})});
  ThresholdOptions o;
  o.position = 0.01;
  o.relative = true;
  Result<TargetSet> out = thresholdDeltas(in, o);
  ASSERT_TRUE(out.isOk());
  EXPECT_EQ(out->targets[0].channels[0].indices, (std::vector<uint32_t>{1}));
  o.relative = false;  // 0.01 model units keeps both
  out = thresholdDeltas(in, o);
  ASSERT_TRUE(out.isOk());
  EXPECT_EQ(out->targets[0].channels[0].indices, (std::vector<uint32_t>{0, 1}));
  o.position = 0.05;
  out = thresholdDeltas(in, o);
  EXPECT_EQ(out->targets[0].channels[0].indices, (std::vector<uint32_t>{1}));
  o.position = 0.06;
  out = thresholdDeltas(in, o);
  EXPECT_TRUE(out->targets[0].channels[0].indices.empty());
}

TEST(Threshold, RelativeOnAFlatBaseIsAnError) {
  TargetSet in = oneTarget({sparse(Semantic::kPosition, {0}, {1, 0, 0})});
  in.bases[0].bbox_max[0] = in.bases[0].bbox_max[1] = 0;
  ThresholdOptions o;
  o.position = 0.01;
  o.relative = true;
  Result<TargetSet> out = thresholdDeltas(in, o);
  ASSERT_FALSE(out.isOk());
  EXPECT_EQ(out.status().code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(out.status().message(),
            "threshold: target 'smile' channel position: --relative needs a base with a "
            "non-empty bounding box");
  o.position = 0;  // nothing to scale: drops exact zeros as without --relative
  EXPECT_TRUE(thresholdDeltas(in, o).isOk());
}

TEST(Threshold, EachSemanticHasItsOwnThreshold) {
  Channel normal = sparse(Semantic::kNormal, {0, 1}, {0.1f, 0, 0, 0.3f, 0, 0});
  Channel tangent = sparse(Semantic::kTangent, {0, 1}, {0.1f, 0, 0, 0.3f, 0, 0});
  Channel uv = sparse(Semantic::kTexCoord, {0, 1}, {0.1f, 0, 0.3f, 0}, 0, 2);
  Channel pos = sparse(Semantic::kPosition, {0, 1}, {0.1f, 0, 0, 0.3f, 0, 0});
  TargetSet in = oneTarget({pos, normal, tangent, uv});
  ThresholdOptions o;
  o.normal = 0.2;
  o.other = 0.5;
  Result<TargetSet> out = thresholdDeltas(in, o);
  ASSERT_TRUE(out.isOk());
  const auto& ch = out->targets[0].channels;
  ASSERT_EQ(ch.size(), 4u);
  EXPECT_EQ(ch[0].indices.size(), 2u);  // position: threshold 0
  EXPECT_EQ(ch[1].indices, (std::vector<uint32_t>{1}));
  EXPECT_EQ(ch[2].indices.size(), 2u);  // tangent: threshold 0
  EXPECT_TRUE(ch[3].indices.empty());   // texcoord: both below 0.5
  EXPECT_EQ(ch[3].storage, Storage::kSparseFloat);
  EXPECT_GE(ch[3].error_bound, double(0.3f));
}

TEST(Threshold, DenseChannelsBecomeSparse) {
  Channel dense;
  dense.semantic = Semantic::kPosition;
  dense.storage = Storage::kDenseFloat;
  dense.values.assign(4 * 3, 0.0f);
  dense.values[3 * 2 + 1] = 0.5f;
  TargetSet in = oneTarget({dense}, 4);
  Result<TargetSet> out = thresholdDeltas(in, ThresholdOptions{});
  ASSERT_TRUE(out.isOk());
  ASSERT_TRUE(validateTargetSet(*out).isOk());
  const Channel& c = out->targets[0].channels[0];
  EXPECT_EQ(c.storage, Storage::kSparseFloat);
  EXPECT_EQ(c.indices, (std::vector<uint32_t>{2}));
  EXPECT_EQ(c.values, (std::vector<float>{0, 0.5f, 0}));
}

TEST(Threshold, QuantizedChannelsStayQuantizedAndUseDequantizedLengths) {
  Channel q;
  q.semantic = Semantic::kPosition;
  q.storage = Storage::kSparseQuantized;
  q.step = 0.125f;
  q.indices = {1, 4, 6};
  q.quantized = {1, 0, 0, 0, -3, 4, 0, 2, 0};  // lengths 0.125, 0.625, 0.25
  q.error_bound = 0.0625;
  TargetSet in = oneTarget({q});
  ThresholdOptions o;
  o.position = 0.25;
  Result<TargetSet> out = thresholdDeltas(in, o);
  ASSERT_TRUE(out.isOk());
  ASSERT_TRUE(validateTargetSet(*out).isOk());
  const Channel& c = out->targets[0].channels[0];
  EXPECT_EQ(c.storage, Storage::kSparseQuantized);
  EXPECT_EQ(c.step, 0.125f);
  EXPECT_EQ(c.indices, (std::vector<uint32_t>{4}));
  EXPECT_EQ(c.quantized, (std::vector<int32_t>{0, -3, 4}));
  EXPECT_GE(c.error_bound, 0.0625 + 0.25);
  EXPECT_LT(c.error_bound, 0.0625 + 0.25 + 1e-15);
}

TEST(Threshold, KeepsNamesBasesAndChannelOrder) {
  TargetSet in = baseOnly(4);
  in.bases.push_back(in.bases[0]);
  for (uint32_t b = 0; b < 2; ++b) {
    Target t;
    t.name = b ? "b" : "a";
    t.base = b;
    t.channels = {sparse(Semantic::kPosition, {0}, {1, 0, 0}),
                  sparse(Semantic::kNormal, {3}, {0, 1, 0})};
    in.targets.push_back(t);
  }
  Result<TargetSet> out = thresholdDeltas(in, ThresholdOptions{});
  ASSERT_TRUE(out.isOk());
  ASSERT_EQ(out->targets.size(), 2u);
  EXPECT_EQ(out->targets[1].name, "b");
  EXPECT_EQ(out->targets[1].base, 1u);
  EXPECT_EQ(out->targets[1].channels[1].semantic, Semantic::kNormal);
  EXPECT_EQ(out->bases.size(), 2u);
}

TEST(Threshold, RejectsNegativeAndNonFiniteThresholds) {
  TargetSet in = oneTarget({sparse(Semantic::kPosition, {0}, {1, 0, 0})});
  ThresholdOptions o;
  o.position = -1;
  Result<TargetSet> out = thresholdDeltas(in, o);
  ASSERT_FALSE(out.isOk());
  EXPECT_EQ(out.status().code(), ErrorCode::kUsage);
  EXPECT_EQ(out.status().message(), "threshold: position must be finite and >= 0, got -1");
  o = ThresholdOptions{};
  o.other = std::numeric_limits<double>::quiet_NaN();
  out = thresholdDeltas(in, o);
  ASSERT_FALSE(out.isOk());
  EXPECT_EQ(out.status().message(), "threshold: other must be finite and >= 0, got nan");
  o = ThresholdOptions{};
  o.normal = std::numeric_limits<double>::infinity();
  EXPECT_EQ(thresholdDeltas(in, o).status().message(),
            "threshold: normal must be finite and >= 0, got inf");
}

// A set of `targets` targets over 200 vertices, each with a sparse-float position channel, a
// dense normal channel and a sparse-quantized texcoord channel of pseudo-random deltas, many
// of them short.
TargetSet manyTargets(uint32_t targets) {
  TargetSet set = baseOnly(200);
  uint64_t s = 12345;
  auto rnd = [&]() {  // splitmix64 -> [-1, 1)
    uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return double((z ^ (z >> 31)) >> 11) * (2.0 / 9007199254740992.0) - 1.0;
  };
  for (uint32_t t = 0; t < targets; ++t) {
    Target tg;
    tg.name = "t" + std::to_string(t);
    Channel p = sparse(Semantic::kPosition, {}, {}, 1e-7 * t);
    for (uint32_t v = 0; v < 200; ++v)
      if (rnd() > 0.2) {
        p.indices.push_back(v);
        double scale = rnd() > 0 ? 1e-5 : 1e-2;
        for (int k = 0; k < 3; ++k) p.values.push_back(float(scale * rnd()));
      }
    Channel n;
    n.semantic = Semantic::kNormal;
    n.storage = Storage::kDenseFloat;
    for (uint32_t v = 0; v < 200 * 3; ++v) n.values.push_back(float(rnd() * 0.02));
    Channel q = sparse(Semantic::kTexCoord, {}, {}, 0.001, 2);
    q.storage = Storage::kSparseQuantized;
    q.step = 0.001f;
    for (uint32_t v = 0; v < 200; v += 3) {
      q.indices.push_back(v);
      for (int k = 0; k < 2; ++k) q.quantized.push_back(int32_t(rnd() * 4));
    }
    tg.channels = {p, n, q};
    set.targets.push_back(tg);
  }
  EXPECT_TRUE(validateTargetSet(set).isOk()) << validateTargetSet(set).message();
  return set;
}

void expectSameChannels(const TargetSet& a, const TargetSet& b) {
  ASSERT_EQ(a.targets.size(), b.targets.size());
  for (size_t t = 0; t < a.targets.size(); ++t) {
    ASSERT_EQ(a.targets[t].channels.size(), b.targets[t].channels.size());
    EXPECT_EQ(a.targets[t].name, b.targets[t].name);
    for (size_t c = 0; c < a.targets[t].channels.size(); ++c) {
      const Channel& x = a.targets[t].channels[c];
      const Channel& y = b.targets[t].channels[c];
      EXPECT_EQ(x.storage, y.storage) << t << " " << c;
      EXPECT_EQ(x.indices, y.indices) << t << " " << c;
      EXPECT_EQ(x.values, y.values) << t << " " << c;
      EXPECT_EQ(x.quantized, y.quantized) << t << " " << c;
      EXPECT_EQ(x.step, y.step) << t << " " << c;
      EXPECT_EQ(x.error_bound, y.error_bound) << t << " " << c;
    }
  }
}

TEST(Threshold, InPlaceKeepsExactlyTheLongEntriesForAnyThreadCount) {
  const TargetSet in = manyTargets(37);
  ThresholdOptions o;
  o.position = 1e-4;
  o.normal = 0.01;
  o.other = 0.0015;
  // What must be kept, entry by entry, straight from the definition.
  size_t kept_total = 0, entries_total = 0;
  for (const Target& t : in.targets)
    for (const Channel& c : t.channels) {
      double eps = c.semantic == Semantic::kPosition ? o.position
                   : c.semantic == Semantic::kNormal ? o.normal
                                                     : o.other;
      for (size_t e = 0; e < c.entryCount(200); ++e) {
        double len2 = 0;
        for (uint32_t k = 0; k < c.components; ++k) len2 += double(c.delta(e, k)) * c.delta(e, k);
        kept_total += std::sqrt(len2) > eps;
        ++entries_total;
      }
    }
  ASSERT_GT(kept_total, entries_total / 10);
  ASSERT_LT(kept_total, entries_total * 9 / 10);

  o.threads = 1;
  Result<TargetSet> copy = thresholdDeltas(in, o);
  ASSERT_TRUE(copy.isOk());
  ASSERT_TRUE(validateTargetSet(*copy).isOk());
  size_t kept = 0;
  for (const Target& t : copy->targets)
    for (const Channel& c : t.channels) {
      kept += c.entryCount(200);
      EXPECT_NE(c.storage, Storage::kDenseFloat);
      EXPECT_EQ(c.indices.capacity(), c.indices.size());  // cut to size: no slack held
    }
  EXPECT_EQ(kept, kept_total);
  for (unsigned threads : {1u, 2u, 3u, 8u, 0u}) {
    SCOPED_TRACE(threads);
    TargetSet set = in;
    o.threads = threads;
    ASSERT_TRUE(thresholdDeltasInPlace(set, o).isOk());
    expectSameChannels(set, *copy);
  }
  // Each entry kept is the input entry of that vertex, unchanged.
  const Channel& a = in.targets[5].channels[0];
  const Channel& b = copy->targets[5].channels[0];
  for (size_t e = 0; e < b.indices.size(); ++e) {
    size_t i = std::lower_bound(a.indices.begin(), a.indices.end(), b.indices[e]) - a.indices.begin();
    ASSERT_LT(i, a.indices.size());
    for (int k = 0; k < 3; ++k) EXPECT_EQ(a.values[3 * i + k], b.values[3 * e + k]);
  }
}

TEST(Threshold, InPlaceFailureLeavesTheSetAsItWas) {
  TargetSet set = manyTargets(4);
  set.bases[0].bbox_max[0] = set.bases[0].bbox_max[1] = 0;
  const TargetSet before = set;
  ThresholdOptions o;
  o.position = 0.01;
  o.relative = true;
  o.threads = 2;
  Status s = thresholdDeltasInPlace(set, o);
  EXPECT_EQ(s.code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(s.message(),
            "threshold: target 't0' channel position: --relative needs a base with a "
            "non-empty bounding box");
  expectSameChannels(set, before);
  o = ThresholdOptions{};
  o.threads = 1025;
  s = thresholdDeltasInPlace(set, o);
  EXPECT_EQ(s.code(), ErrorCode::kUsage);
  EXPECT_EQ(s.message(), "threshold: threads must be at most 1024, got 1025");
  expectSameChannels(set, before);
}

}  // namespace
}  // namespace morphpack
