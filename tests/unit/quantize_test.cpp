// Unit tests of lib/src/quantize.cpp: the error bound holds for every entry, the step search
// finds a large step, --bits budgets, option checks, the rate choice aimed at a prediction graph.
#include "morphpack/quantize.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "morphpack/codec.h"
#include "morphpack/formats/file_io.h"
#include "morphpack/formats/target_file.h"
#include "morphpack/prediction_graph.h"
#include "measured_error.h"

namespace morphpack {
namespace {

// One base of `vertices` vertices whose bounding box is [0,0,0]..[3,4,0] (diagonal 5).
TargetSet oneTarget(std::vector<Channel> channels, uint32_t vertices) {
  TargetSet set;
  BaseFingerprint b;
  b.vertex_count = vertices;
  b.bbox_max[0] = 3;
  b.bbox_max[1] = 4;
  set.bases.push_back(b);
  Target t;
  t.name = "smile";
  t.channels = std::move(channels);
  set.targets.push_back(t);
  EXPECT_TRUE(validateTargetSet(set).isOk()) << validateTargetSet(set).message();
  return set;
}

// A sparse channel with every `stride`-th of `vertices` vertices, deltas ~ N(0, sigma).
Channel randomChannel(uint32_t vertices, uint32_t stride, float sigma, unsigned seed,
                      Semantic semantic = Semantic::kPosition, uint32_t components = 3) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> nd(0, sigma);
  Channel c;
  c.semantic = semantic;
  c.components = components;
  for (uint32_t v = 0; v < vertices; v += stride) {
    c.indices.push_back(v);
    for (uint32_t k = 0; k < components; ++k) c.values.push_back(nd(rng));
  }
  return c;
}

QuantizeOptions maxError(double e) {
  QuantizeOptions o;
  o.max_error = e;
  return o;
}

TEST(Quantize, EveryReconstructedDeltaLiesWithinMaxError) {
  const uint32_t vc = 5000;
  for (double e : {1e-2, 1e-3, 1e-4, 1e-5}) {
    for (unsigned seed = 1; seed <= 3; ++seed) {
      Channel in = randomChannel(vc, 2, 0.02f, seed);
      in.error_bound = 1e-6;
      Result<TargetSet> out = quantizeDeltas(oneTarget({in}, vc), maxError(e));
      ASSERT_TRUE(out.isOk()) << out.status().message();
      ASSERT_TRUE(validateTargetSet(*out).isOk()) << validateTargetSet(*out).message();
      const Channel& q = out->targets[0].channels[0];
      EXPECT_EQ(q.storage, Storage::kSparseQuantized);
      double err = measuredError(in, q, vc);
      EXPECT_LE(err, e) << "max error " << e << " seed " << seed;
      // The recorded bound is the input bound plus the measured error, never less.
      EXPECT_GE(q.error_bound, 1e-6 + err);
      EXPECT_LE(q.error_bound, 1e-6 + e + 1e-15);
      EXPECT_LE(q.error_bound - 1e-6 - err, 1e-15);
    }
  }
}

QuantizeOptions rateMaxError(double e) {
  QuantizeOptions o = maxError(e);
  o.rounding = Rounding::kRate;
  return o;
}

double lengthOf(const Channel& c, size_t e) {
  double m2 = 0;
  for (uint32_t k = 0; k < c.components; ++k) m2 += double(c.values[e * c.components + k]) * double(c.values[e * c.components + k]);
  return std::sqrt(m2);
}

// Checks the rate choice of `in` at `e`: every reconstructed delta within e (dropped ones
// included), every dropped entry no longer than e, every kept one longer, the recorded bound
// the input bound plus the measured error. Returns the quantized channel.
Channel checkRate(const Channel& in, uint32_t vc, double e) {
  Result<TargetSet> out = quantizeDeltas(oneTarget({in}, vc), rateMaxError(e));
  EXPECT_TRUE(out.isOk()) << out.status().message();
  if (!out.isOk()) return {};
  EXPECT_TRUE(validateTargetSet(*out).isOk()) << validateTargetSet(*out).message();
  const Channel& q = out->targets[0].channels[0];
  double err = measuredError(in, q, vc);
  EXPECT_LE(err, e) << "max error " << e;
  EXPECT_GE(q.error_bound, in.error_bound + err);
  EXPECT_LE(q.error_bound - in.error_bound - err, 1e-15);
  size_t kept = 0;
  for (size_t i = 0; i < in.indices.size(); ++i) {
    bool stored = kept < q.indices.size() && q.indices[kept] == in.indices[i];
    if (stored) {
      ++kept;
      EXPECT_GT(lengthOf(in, i), e * (1 - 1e-9)) << "kept entry " << i;
    } else {
      EXPECT_LE(lengthOf(in, i), e) << "dropped entry " << i;
    }
  }
  EXPECT_EQ(kept, q.indices.size()) << "stored an entry the input does not have";
  return q;
}

TEST(Quantize, RateRoundingStaysWithinTheBoundOnRandomInputs) {
  // Deltas of the order of E, so that many entries are dropped and most have a choice of
  // lattice points; every component count, several bounds and seeds.
  const uint32_t vc = 3000;
  for (uint32_t components = 1; components <= 4; ++components)
    for (double e : {1e-1, 1e-3, 1e-5})
      for (unsigned seed = 1; seed <= 3; ++seed) {
        SCOPED_TRACE("components " + std::to_string(components) + " e " + std::to_string(e) +
                     " seed " + std::to_string(seed));
        Channel in = randomChannel(vc, 1, float(e * 3), seed * 17 + components, Semantic::kCustom,
                                   components);
        in.name = "w";
        in.error_bound = 2e-7;
        QuantizeOptions o = rateMaxError(1);  // positions: none in this set
        o.other_max_error = e;                 // custom channels take their own bound
        Result<TargetSet> out = quantizeDeltas(oneTarget({in}, vc), o);
        ASSERT_TRUE(out.isOk()) << out.status().message();
        const Channel& q = out->targets[0].channels[0];
        EXPECT_LE(measuredError(in, q, vc), e);
        if (components == 3) {
          in.semantic = Semantic::kPosition;
          in.name.clear();
          Channel p = checkRate(in, vc, e);
          EXPECT_LT(p.indices.size(), in.indices.size());  // some entries were dropped
        }
      }
}

TEST(Quantize, RateRoundingStaysWithinTheBoundOnTheFaceRig) {
  // testdata/golden/face.diff.v1.mtf (morph-diff of testdata/face, noise included) at bounds
  // from coarse to below the float32 resolution of the smallest deltas.
  std::string path = std::string(MORPHPACK_TESTDATA) + "/golden/face.diff.v1.mtf";
  Result<std::vector<uint8_t>> bytes = readInput(path);
  ASSERT_TRUE(bytes.isOk()) << bytes.status().message();
  Result<TargetSet> set = readTargetFile(bytes->data(), bytes->size());
  ASSERT_TRUE(set.isOk()) << set.status().message();
  const uint32_t vc = set->bases[0].vertex_count;
  for (const Target& t : set->targets)
    for (double e : {5e-2, 1e-3, 1e-4, 1e-6}) {
      SCOPED_TRACE(t.name + " e " + std::to_string(e));
      checkRate(t.channels[0], vc, e);
    }
}

TEST(Quantize, RateRoundingPacksSmallerThanNearest) {
  // A smooth field along the vertex order (what the previous-entry predictor sees in real
  // rigs): picking the lattice point closest to the previous entry shrinks the residuals.
  const uint32_t vc = 20000;
  Channel in;
  std::mt19937 rng(5);
  std::normal_distribution<float> nd(0, 1e-3f);
  float walk[3] = {0.05f, -0.03f, 0.02f};
  for (uint32_t v = 0; v < vc; ++v) {
    in.indices.push_back(v);
    for (float& w : walk) {
      w += nd(rng);
      in.values.push_back(w);
    }
  }
  auto packedSize = [&](const QuantizeOptions& o) {
    Result<TargetSet> q = quantizeDeltas(oneTarget({in}, vc), o);
    EXPECT_TRUE(q.isOk());
    EXPECT_LE(measuredError(in, q->targets[0].channels[0], vc), o.max_error);
    auto payloads = encodePackedChannels(*q);
    EXPECT_TRUE(payloads.isOk());
    return (*payloads)[0].size();
  };
  size_t nearest = packedSize(maxError(1e-3));
  size_t rate = packedSize(rateMaxError(1e-3));
  EXPECT_LT(double(rate), 0.95 * double(nearest)) << "rate " << rate << " nearest " << nearest;
}

TEST(Quantize, StepIsAtLeastTheGuaranteedStep) {
  // 2 * E / sqrt(3) bounds every rounding error; the search must not settle below it (by more
  // than float32 rounding) and cannot exceed 2 * E.
  const uint32_t vc = 20000;
  Channel in = randomChannel(vc, 1, 0.01f, 7);
  const double e = 1e-3;
  Result<TargetSet> out = quantizeDeltas(oneTarget({in}, vc), maxError(e));
  ASSERT_TRUE(out.isOk());
  double step = out->targets[0].channels[0].step;
  EXPECT_GE(step, 2 * e / std::sqrt(3.0) * 0.999);
  EXPECT_LE(step, 2 * e);
}

TEST(Quantize, FewEntriesGetALargerStep) {
  // One entry (0.3, 0, 0): any step with |0.3 - round(0.3/s)*s| <= E works; the search goes
  // beyond 2E/sqrt(3) because the error of a single entry is far from the worst case.
  Channel in;
  in.indices = {0};
  in.values = {0.3f, 0, 0};
  Result<TargetSet> out = quantizeDeltas(oneTarget({in}, 1), maxError(0.01));
  ASSERT_TRUE(out.isOk());
  const Channel& q = out->targets[0].channels[0];
  EXPECT_GT(q.step, 2 * 0.01 / std::sqrt(3.0) * 1.05);
  EXPECT_LE(measuredError(in, q, 1), 0.01);
}

TEST(Quantize, RelativeScalesByTheBaseDiagonal) {
  const uint32_t vc = 1000;
  Channel in = randomChannel(vc, 1, 0.05f, 3);
  QuantizeOptions o = maxError(1e-4);
  o.relative = true;  // diagonal 5: 5e-4 model units
  Result<TargetSet> out = quantizeDeltas(oneTarget({in}, vc), o);
  ASSERT_TRUE(out.isOk());
  const Channel& q = out->targets[0].channels[0];
  EXPECT_LE(measuredError(in, q, vc), 5e-4);
  EXPECT_GT(q.step, 2 * 5e-4 / std::sqrt(3.0) * 0.999);
}

TEST(Quantize, RelativeOnAFlatBaseIsAnError) {
  Channel in;
  in.indices = {0};
  in.values = {1, 0, 0};
  TargetSet set = oneTarget({in}, 1);
  set.bases[0].bbox_max[0] = 0;
  set.bases[0].bbox_max[1] = 0;
  QuantizeOptions o = maxError(1e-3);
  o.relative = true;
  Result<TargetSet> out = quantizeDeltas(set, o);
  ASSERT_FALSE(out.isOk());
  EXPECT_EQ(out.status().code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(out.status().message(),
            "quantize: target 'smile' channel position: --relative needs a base with a "
            "non-empty bounding box");
}

TEST(Quantize, EntriesThatRoundToZeroAreDroppedButCounted) {
  Channel in;
  in.indices = {0, 1, 2};
  in.values = {1, 0, 0, 0.0004f, 0, 0, 0, 0, 2};
  Result<TargetSet> out = quantizeDeltas(oneTarget({in}, 3), maxError(1e-3));
  ASSERT_TRUE(out.isOk());
  const Channel& q = out->targets[0].channels[0];
  EXPECT_EQ(q.indices, (std::vector<uint32_t>{0, 2}));
  EXPECT_GE(q.error_bound, double(0.0004f) - 1e-12);  // the dropped entry's error counts
  EXPECT_LE(measuredError(in, q, 3), 1e-3);
}

TEST(Quantize, DenseChannelsBecomeSparseQuantized) {
  Channel in;
  in.storage = Storage::kDenseFloat;
  in.values = {0, 0, 0, 0.5f, 0.25f, 0, 0, 0, 0};
  Result<TargetSet> out = quantizeDeltas(oneTarget({in}, 3), maxError(1e-3));
  ASSERT_TRUE(out.isOk());
  ASSERT_TRUE(validateTargetSet(*out).isOk());
  const Channel& q = out->targets[0].channels[0];
  EXPECT_EQ(q.storage, Storage::kSparseQuantized);
  EXPECT_EQ(q.indices, (std::vector<uint32_t>{1}));
  EXPECT_LE(measuredError(in, q, 3), 1e-3);
}

TEST(Quantize, BitsBoundTheIntegers) {
  const uint32_t vc = 3000;
  Channel in = randomChannel(vc, 1, 0.1f, 11);
  for (int bits : {2, 3, 8, 12, 16, 24}) {
    QuantizeOptions o;
    o.bits = bits;
    Result<TargetSet> out = quantizeDeltas(oneTarget({in}, vc), o);
    ASSERT_TRUE(out.isOk()) << out.status().message();
    const Channel& q = out->targets[0].channels[0];
    int32_t limit = (1 << (bits - 1)) - 1;
    int32_t biggest = 0;
    for (int32_t v : q.quantized) biggest = std::max(biggest, std::abs(v));
    EXPECT_EQ(biggest, limit) << bits << " bits";  // the largest component uses the budget
    // Per component the error is at most step / 2 plus the float32 rounding of the product
    // (half an ulp of the largest delta), so the entry error is at most sqrt(3) times that;
    // it is recorded.
    double biggest_delta = 0;
    for (float v : in.values) biggest_delta = std::fmax(biggest_delta, std::fabs(v));
    double per_component = q.step / 2.0 + std::ldexp(biggest_delta, -24);
    double err = measuredError(in, q, vc);
    EXPECT_LE(err, per_component * std::sqrt(3.0)) << bits << " bits";
    EXPECT_GE(q.error_bound, err);
  }
}

TEST(Quantize, AllZeroChannelWithBits) {
  Channel in;
  in.indices = {0};
  in.values = {0, 0, 0};
  QuantizeOptions o;
  o.bits = 8;
  Result<TargetSet> out = quantizeDeltas(oneTarget({in}, 1), o);
  ASSERT_TRUE(out.isOk());
  EXPECT_TRUE(out->targets[0].channels[0].indices.empty());
  EXPECT_EQ(out->targets[0].channels[0].error_bound, 0.0);
  EXPECT_TRUE(validateTargetSet(*out).isOk());
}

TEST(Quantize, OtherChannelsStayFloatUnlessAskedFor) {
  const uint32_t vc = 100;
  Channel pos = randomChannel(vc, 1, 0.01f, 1);
  Channel nrm = randomChannel(vc, 1, 0.1f, 2, Semantic::kNormal);
  Channel uv = randomChannel(vc, 1, 0.1f, 3, Semantic::kTexCoord, 2);
  TargetSet in = oneTarget({pos, nrm, uv}, vc);
  Result<TargetSet> out = quantizeDeltas(in, maxError(1e-3));
  ASSERT_TRUE(out.isOk());
  EXPECT_EQ(out->targets[0].channels[0].storage, Storage::kSparseQuantized);
  EXPECT_EQ(out->targets[0].channels[1].storage, Storage::kSparseFloat);
  EXPECT_EQ(out->targets[0].channels[1].values, nrm.values);
  EXPECT_EQ(out->targets[0].channels[2].storage, Storage::kSparseFloat);

  QuantizeOptions o = maxError(1e-3);
  o.normal_max_error = 1e-2;
  o.other_max_error = 1e-3;
  out = quantizeDeltas(in, o);
  ASSERT_TRUE(out.isOk());
  const auto& ch = out->targets[0].channels;
  EXPECT_EQ(ch[1].storage, Storage::kSparseQuantized);
  EXPECT_LE(measuredError(nrm, ch[1], vc), 1e-2);
  EXPECT_EQ(ch[2].storage, Storage::kSparseQuantized);
  EXPECT_EQ(ch[2].components, 2u);
  EXPECT_LE(measuredError(uv, ch[2], vc), 1e-3);
  EXPECT_GT(ch[2].step, 2 * 1e-3 / std::sqrt(2.0) * 0.999);  // 2 components: 2E/sqrt(2)
}

// A channel whose deltas are all multiples of `grid` (integers in -range..range), stored at
// every vertex.
Channel gridChannel(uint32_t vertices, double grid, int range, unsigned seed,
                    Semantic semantic = Semantic::kPosition, uint32_t components = 3) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> q(-range, range);
  Channel c;
  c.semantic = semantic;
  c.components = components;
  for (uint32_t v = 0; v < vertices; ++v) {
    c.indices.push_back(v);
    for (uint32_t k = 0; k < components; ++k) c.values.push_back(static_cast<float>(q(rng) * grid));
  }
  return c;
}

TEST(Quantize, DeltasOnACoarserGridKeepThatGridExactly) {
  const uint32_t vc = 200;
  // Positions on 0.1 (the bound's step is about 0.0012), a texcoord channel on 1/255 under
  // --other-max-error 1e-3 (bound's step 0.0014).
  Channel pos = gridChannel(vc, 0.1, 30, 1);
  Channel uv = gridChannel(vc, 1.0 / 255, 255, 2, Semantic::kTexCoord, 2);
  TargetSet in = oneTarget({pos, uv}, vc);
  QuantizeOptions o = maxError(1e-3);
  o.other_max_error = 1e-3;
  for (Rounding r : {Rounding::kNearest, Rounding::kRate}) {
    o.rounding = r;
    Result<TargetSet> out = quantizeDeltas(in, o);
    ASSERT_TRUE(out.isOk()) << out.status().message();
    const auto& ch = out->targets[0].channels;
    EXPECT_NEAR(ch[0].step, 0.1, 1e-8);
    EXPECT_NEAR(ch[1].step, 1.0 / 255, 1e-9);  // float32 of it, give or take an ulp
    EXPECT_LE(measuredError(pos, ch[0], vc), 1e-6);
    EXPECT_LE(measuredError(uv, ch[1], vc), 1e-7);
    EXPECT_LE(ch[0].error_bound, 1e-6);
    for (size_t i = 0; i < ch[0].quantized.size(); ++i)
      EXPECT_FLOAT_EQ(static_cast<float>(ch[0].quantized[i]) * ch[0].step,
                      pos.values[size_t(ch[0].indices[i / 3]) * 3 + i % 3]);
  }
  // Without the data grid: the bound's steps, errors up to the bound.
  o.rounding = Rounding::kNearest;
  o.data_grid = false;
  Result<TargetSet> off = quantizeDeltas(in, o);
  ASSERT_TRUE(off.isOk());
  EXPECT_LT(off->targets[0].channels[0].step, 0.01);
  EXPECT_LT(off->targets[0].channels[1].step, 0.003);
  EXPECT_LE(measuredError(pos, off->targets[0].channels[0], vc), 1e-3);
}

TEST(Quantize, DeltasOffTheGridOrABoundCoarserThanItKeepTheBoundsStep) {
  const uint32_t vc = 200;
  Channel pos = gridChannel(vc, 0.1, 30, 3);
  // One component off its multiple by 1e-4: far above float32 noise, so no grid.
  Channel off = pos;
  off.values[7] += 1e-4f;
  Result<TargetSet> out = quantizeDeltas(oneTarget({off}, vc), maxError(1e-3));
  ASSERT_TRUE(out.isOk());
  EXPECT_LT(out->targets[0].channels[0].step, 0.01);
  EXPECT_LE(measuredError(off, out->targets[0].channels[0], vc), 1e-3);
  // A bound whose step (at least 2E / sqrt(3) = 0.115) is coarser than the grid.
  out = quantizeDeltas(oneTarget({pos}, vc), maxError(0.1));
  ASSERT_TRUE(out.isOk());
  EXPECT_GT(out->targets[0].channels[0].step, 0.115);
  EXPECT_LE(measuredError(pos, out->targets[0].channels[0], vc), 0.1);
  // Float32 noise stays on the grid: each value written as the float32 difference of two
  // positions near 3 units (base box up to 4).
  Channel noisy = pos;
  for (float& x : noisy.values) x = (2.9f + x) - 2.9f;
  out = quantizeDeltas(oneTarget({noisy}, vc), maxError(1e-3));
  ASSERT_TRUE(out.isOk());
  EXPECT_NEAR(out->targets[0].channels[0].step, 0.1, 1e-8);
  EXPECT_LE(measuredError(noisy, out->targets[0].channels[0], vc), 1e-6);
}

TEST(Quantize, EveryGridTakenWhereTheEstimateWouldLeaveItOut) {
  const uint32_t vc = 200;
  // Deltas on 0.1 under a bound of 0.09: the grid holds them exactly (0.1 > 0.09), but the
  // bound's steps are coarser (at least 2E / sqrt(3) = 0.104) and their estimate smaller, so the
  // channel weighed on its own leaves the grid out; data_grid_everywhere takes it.
  Channel pos = gridChannel(vc, 0.1, 30, 4);
  TargetSet in = oneTarget({pos}, vc);
  for (Rounding r : {Rounding::kNearest, Rounding::kRate}) {
    QuantizeOptions o = maxError(0.09);
    o.rounding = r;
    Result<TargetSet> weighed = quantizeDeltas(in, o);
    ASSERT_TRUE(weighed.isOk()) << weighed.status().message();
    EXPECT_GT(weighed->targets[0].channels[0].step, 0.103);
    o.data_grid_everywhere = true;
    Result<TargetSet> every = quantizeDeltas(in, o);
    ASSERT_TRUE(every.isOk()) << every.status().message();
    const Channel& q = every->targets[0].channels[0];
    EXPECT_EQ(q.step, 0.1f);
    EXPECT_LE(measuredError(pos, q, vc), 1e-6);
    EXPECT_LE(q.error_bound, 1e-6);
    // Without the data grid, the flag changes nothing.
    o.data_grid = false;
    Result<TargetSet> off = quantizeDeltas(in, o);
    ASSERT_TRUE(off.isOk());
    EXPECT_EQ(off->targets[0].channels[0].step, weighed->targets[0].channels[0].step);
  }
}

TEST(Quantize, AlreadyQuantizedChannelsAreLeftAlone) {
  Channel q;
  q.storage = Storage::kSparseQuantized;
  q.indices = {0};
  q.quantized = {3, 0, -1};
  q.step = 0.5f;
  q.error_bound = 0.25;
  Result<TargetSet> out = quantizeDeltas(oneTarget({q}, 1), maxError(1e-6));
  ASSERT_TRUE(out.isOk());
  const Channel& c = out->targets[0].channels[0];
  EXPECT_EQ(c.quantized, q.quantized);
  EXPECT_EQ(c.step, 0.5f);
  EXPECT_EQ(c.error_bound, 0.25);
}

TEST(Quantize, DeterministicAcrossRuns) {
  const uint32_t vc = 2000;
  TargetSet in = oneTarget({randomChannel(vc, 3, 0.03f, 5)}, vc);
  Result<TargetSet> a = quantizeDeltas(in, maxError(3e-4));
  Result<TargetSet> b = quantizeDeltas(in, maxError(3e-4));
  ASSERT_TRUE(a.isOk() && b.isOk());
  EXPECT_EQ(a->targets[0].channels[0].step, b->targets[0].channels[0].step);
  EXPECT_EQ(a->targets[0].channels[0].quantized, b->targets[0].channels[0].quantized);
  EXPECT_EQ(a->targets[0].channels[0].error_bound, b->targets[0].channels[0].error_bound);
}

TEST(Quantize, LargeDeltasAtTinyErrorsFailCleanly) {
  Channel in;
  in.indices = {0};
  in.values = {1e6f, 0.123457f, 0};  // on no grid that holds it within the bound
  Result<TargetSet> out = quantizeDeltas(oneTarget({in}, 1), maxError(1e-6));
  ASSERT_FALSE(out.isOk());
  EXPECT_EQ(out.status().code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(out.status().message(),
            "quantize: target 'smile' channel position cannot be held within max error 1e-06 "
            "(deltas too large for float32 steps and the integer range)");
}

TEST(Quantize, LargeDeltasOnTheirGridAreHeldExactlyAtTinyErrors) {
  // No step of the bound holds 1e6 within 1e-6 on 31-bit integers, but its own grid does.
  Channel in;
  in.indices = {0};
  in.values = {1e6f, 0, -2e6f};
  for (Rounding r : {Rounding::kNearest, Rounding::kRate}) {
    QuantizeOptions o = maxError(1e-6);
    o.rounding = r;
    Result<TargetSet> out = quantizeDeltas(oneTarget({in}, 1), o);
    ASSERT_TRUE(out.isOk()) << out.status().message();
    const Channel& q = out->targets[0].channels[0];
    EXPECT_EQ(q.step, 1e6f);
    EXPECT_EQ(q.quantized, (std::vector<int32_t>{1, 0, -2}));
    EXPECT_EQ(q.error_bound, 0.0);
    o.data_grid = false;
    EXPECT_EQ(quantizeDeltas(oneTarget({in}, 1), o).status().code(), ErrorCode::kInvalidInput);
  }
}

// --step: exactly that grid, nearest rounding; deltas on the grid come back exactly, with
// recorded bound = input bound; others record the error they got.
TEST(Quantize, ExactStep) {
  Channel in;
  in.indices = {0, 1, 2};
  in.values = {3, -7, 127, 0.25f, 0, 0, 2, 2, 2.5f};
  in.error_bound = 0.125;
  TargetSet set = oneTarget({in}, 3);
  QuantizeOptions o;
  o.step = 1;
  auto out = quantizeDeltas(set, o);
  ASSERT_TRUE(out.isOk()) << out.status().message();
  const Channel& c = out->targets[0].channels[0];
  EXPECT_EQ(c.storage, Storage::kSparseQuantized);
  EXPECT_EQ(c.step, 1.0f);
  EXPECT_EQ(c.indices, (std::vector<uint32_t>{0, 2}));  // (0.25, 0, 0) rounds to zero: dropped
  EXPECT_EQ(c.quantized, (std::vector<int32_t>{3, -7, 127, 2, 2, 2}));
  EXPECT_GE(c.error_bound, 0.125 + 0.5);  // the 2.5 entry rounds to 2 (ties to even), 0.25 dropped
  EXPECT_LE(c.error_bound, 0.125 + 0.5 + 1e-6);
  in.values = {3, -7, 127, 1, 0, 0, 2, 2, 2};
  set = oneTarget({in}, 3);
  out = quantizeDeltas(set, o);
  ASSERT_TRUE(out.isOk());
  EXPECT_EQ(out->targets[0].channels[0].error_bound, 0.125);  // on the grid: nothing added
}

TEST(Quantize, RejectsBadOptions) {
  Channel in;
  in.indices = {0};
  in.values = {1, 0, 0};
  TargetSet set = oneTarget({in}, 1);
  auto message = [&](const QuantizeOptions& o) { return quantizeDeltas(set, o).status().message(); };
  QuantizeOptions o;
  EXPECT_EQ(message(o), "quantize: give exactly one of --max-error, --bits and --step");
  o.max_error = 1e-3;
  o.bits = 8;
  EXPECT_EQ(message(o), "quantize: give exactly one of --max-error, --bits and --step");
  o = QuantizeOptions{};
  o.max_error = 1e-3;
  o.step = 1;
  EXPECT_EQ(message(o), "quantize: give exactly one of --max-error, --bits and --step");
  o = QuantizeOptions{};
  o.step = 1e-50;
  EXPECT_EQ(message(o), "quantize: --step must be a finite float32 > 0, got 1e-50");
  o.step = 1;
  o.normal_step = -1;
  EXPECT_EQ(message(o), "quantize: --normal-step must be a finite float32 > 0, got -1");
  o.normal_step = 0.5;
  o.normal_max_error = 0.1;
  EXPECT_EQ(message(o), "quantize: give at most one of --normal-step and --normal-max-error");
  o = QuantizeOptions{};
  o.max_error = -1;
  EXPECT_EQ(message(o), "quantize: --max-error must be finite and > 0, got -1");
  o.max_error = std::numeric_limits<double>::infinity();
  EXPECT_EQ(message(o), "quantize: --max-error must be finite and > 0, got inf");
  o = QuantizeOptions{};
  o.bits = 25;
  EXPECT_EQ(message(o), "quantize: --bits must be in 2..24, got 25");
  o.bits = 1;
  EXPECT_EQ(message(o), "quantize: --bits must be in 2..24, got 1");
  o.bits = 8;
  o.relative = true;
  EXPECT_EQ(message(o), "quantize: --relative applies to --max-error only");
  o = maxError(1e-3);
  o.normal_max_error = -1;
  EXPECT_EQ(message(o), "quantize: channel bounds must be >= 0, got -1");
  EXPECT_EQ(quantizeDeltas(set, o).status().code(), ErrorCode::kUsage);
}

// ---------------------------------------------------------------------------------------------
// The rate choice aimed at a prediction graph (QuantizeOptions::graphs): the bound holds, kept
// entries take the neighbour-mean lattice point of predictor 4 when it lies within the bound,
// the file packs smaller than with the previous-entry aim, and the output is the same for any
// thread count.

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

// Bytes of the packed payloads (with the graph predictors, and as quantizeDeltas packs by
// default with graph contexts, shared tables and two references) plus the graph record (only the mirror map
// when `derived`) and the shared tables.
size_t packedBytesWith(const TargetSet& s, const PredictionGraph& g, bool derived) {
  std::vector<uint8_t> tables;
  auto payloads = encodePackedChannels(s, 1, {&g}, nullptr, true, &tables, true);
  EXPECT_TRUE(payloads.isOk()) << payloads.status().message();
  // GRPH: the record count, the base and size of the record, its kind byte (formats 5.0 to
  // 8.0: derived, graph contexts, shared tables or two references), the record; TABS; each
  // section plus 24 bytes of section table entry and 8 of alignment, as the writer counts them.
  bool kinds = derived || !tables.empty();
  for (const auto& p : *payloads) kinds = kinds || payloadUsesGraphContexts(p) || payloadUsesTwoReferences(p);
  size_t n = 4 + 8 + (kinds ? 1 : 0) + encodePredictionGraph(g, derived).size() + 32;
  if (!tables.empty()) n += tables.size() + 32;
  for (const auto& p : *payloads) n += p.size();
  return n;
}

// packedBytesWith, and where the mirror map (its derived record) takes more than 1/32 of that,
// the smaller of it and the same without the mirror map (the writer's rule).
size_t packedBytes(const TargetSet& s, const PredictionGraph& g, bool derived = false) {
  const size_t with = packedBytesWith(s, g, derived);
  if (encodePredictionGraph(g, true).size() * 32 <= with) return with;
  PredictionGraph plain = g;
  plain.mirror.assign(g.vertex_count, kNoMirror);
  return std::min(with, packedBytesWith(s, plain, derived));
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
    // Either the graph pays by far against the 1.0 estimate of the same integers, or the
    // previous-entry set packed as 1.0 was measured and is no smaller.
    if (report.previous_bytes == 0)
      EXPECT_LE(report.graph_aimed_bytes * 8, report.aimed_without_graph_bytes * 7);
    else
      EXPECT_LE(report.graph_aimed_bytes, report.previous_bytes);
    const size_t a = packedBytes(*aimed, *g), p = packedBytes(*previous, *g);
    EXPECT_EQ(report.graph_aimed_bytes, a);
    EXPECT_LT(double(a), 0.99 * double(p)) << "aimed " << a << " previous " << p;
    // Told that the graph will be derived from the faces (morph-pack --graph faces), the
    // comparison counts only the mirror map: the same integers here, and their bytes as packed
    // that way.
    QuantizeReport derived_report;
    QuantizeOptions d = rateOptions(e, &*g);
    d.derived_graphs = true;
    d.report = &derived_report;
    Result<TargetSet> derived = quantizeDeltas(in, d);
    ASSERT_TRUE(derived.isOk()) << derived.status().message();
    EXPECT_TRUE(derived_report.graph_aimed);
    EXPECT_EQ(derived_report.graph_aimed_bytes, packedBytes(*derived, *g, true));
    EXPECT_LT(derived_report.graph_aimed_bytes, report.graph_aimed_bytes);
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

TEST(QuantizeGraph, AutoLatticeKeepsTheSmallerOfItsChoiceAndTheCubicSet) {
  // With graphs, Lattice::kAuto also quantizes the whole set on the cubic lattice and keeps
  // whichever packs smaller (a tie keeps the per-channel choice); the report gives both sizes,
  // each what packing that set gives. On this rig the per-channel choice wins at every bound (at
  // 1e-2 aimed at the previous entry); tests/lit/morph-quantize/lattice-corpus.test shows the
  // cubic set kept (Flamingo).
  const Mesh mesh = scrambledGrid(41, 41, 0);
  auto g = buildPredictionGraph(mesh);
  ASSERT_TRUE(g.isOk()) << g.status().message();
  const TargetSet in = rig(mesh);
  const uint32_t vc = mesh.vertexCount();
  for (double e : {1e-2, 1e-3, 1e-4}) {
    SCOPED_TRACE("e " + std::to_string(e));
    QuantizeOptions o = rateOptions(e, &*g);
    o.lattice = Lattice::kAuto;
    QuantizeReport report;
    o.report = &report;
    Result<TargetSet> chosen = quantizeDeltas(in, o);
    ASSERT_TRUE(chosen.isOk()) << chosen.status().message();
    QuantizeOptions c = rateOptions(e, &*g);
    QuantizeReport cubic_report;
    c.report = &cubic_report;
    Result<TargetSet> cubic = quantizeDeltas(in, c);
    ASSERT_TRUE(cubic.isOk());
    ASSERT_GT(report.auto_bytes, 0u);
    EXPECT_FALSE(report.all_cubic);
    EXPECT_FALSE(cubic_report.all_cubic);  // set by Lattice::kAuto only
    EXPECT_EQ(report.cubic_bytes, cubic_report.graph_aimed ? cubic_report.graph_aimed_bytes : cubic_report.previous_bytes);
    EXPECT_EQ(cubic_report.auto_bytes, 0u);  // not asked for
    EXPECT_EQ(report.cubic_kept, report.cubic_bytes < report.auto_bytes);
    if (report.graph_aimed) {
      EXPECT_EQ(packedBytes(*chosen, *g), std::min(report.auto_bytes, report.cubic_bytes));
    }
    if (report.cubic_kept) {
      for (size_t t = 0; t < in.targets.size(); ++t)
        EXPECT_EQ(chosen->targets[t].channels[0].quantized, cubic->targets[t].channels[0].quantized) << t;
    }
    for (size_t t = 0; t < in.targets.size(); ++t)
      EXPECT_LE(measuredError(in.targets[t].channels[0], chosen->targets[t].channels[0], vc), e) << in.targets[t].name;
  }
}

TEST(QuantizeGraph, AutoStepRuleKeepsTheSmallerOfTheLargestAndTheGuaranteedSteps) {
  // With graphs, StepRule::kAuto quantizes the set at each channel's largest step and at the
  // guaranteed steps, and keeps whichever packs smaller (a tie keeps the largest); the report
  // gives both sizes, each what packing that set gives. The guaranteed set has one step for
  // every channel of the bound: 2E/sqrt(3) (as float32, shrunk only if float32 needs it).
  // tests/lit/morph-pack/ict-graph-faces.test shows the guaranteed steps kept (ICT-FaceKit).
  const Mesh mesh = scrambledGrid(41, 41, 0);
  auto g = buildPredictionGraph(mesh);
  ASSERT_TRUE(g.isOk()) << g.status().message();
  // The rig, then frames of one wave: targets that each predict well from the one before.
  TargetSet in = rig(mesh);
  for (int f = 0; f < 6; ++f)
    in.targets.push_back(fieldTarget("wave" + std::to_string(f), mesh, [f](float x, float y, float* d) {
      bump(x, y, 0, 20, 30, d);
      const float a = std::cos(0.5f * float(f)) + 0.1f * std::sin(0.31f * x);
      for (int k = 0; k < 3; ++k) d[k] *= a;
    }));
  const uint32_t vc = mesh.vertexCount();
  int kept_guaranteed = 0, kept_largest = 0;
  for (double e : {3e-2, 1e-2, 1e-3, 1e-4}) {
    SCOPED_TRACE("e " + std::to_string(e));
    auto quantizeWith = [&](StepRule rule, QuantizeReport* report) {
      QuantizeOptions o = rateOptions(e, &*g);
      o.step_rule = rule;
      o.report = report;
      Result<TargetSet> out = quantizeDeltas(in, o);
      EXPECT_TRUE(out.isOk()) << out.status().message();
      return out.isOk() ? std::move(out).value() : TargetSet();
    };
    QuantizeReport report, largest_report, guaranteed_report;
    const TargetSet chosen = quantizeWith(StepRule::kAuto, &report);
    const TargetSet largest = quantizeWith(StepRule::kLargest, &largest_report);
    const TargetSet guaranteed = quantizeWith(StepRule::kGuaranteed, &guaranteed_report);
    ASSERT_EQ(chosen.targets.size(), in.targets.size());
    ASSERT_EQ(largest.targets.size(), in.targets.size());
    ASSERT_EQ(guaranteed.targets.size(), in.targets.size());
    auto keptBytes = [](const QuantizeReport& r) { return r.graph_aimed ? r.graph_aimed_bytes : r.previous_bytes; };
    ASSERT_FALSE(report.same_steps);
    EXPECT_EQ(report.largest_bytes, keptBytes(largest_report));
    EXPECT_EQ(report.guaranteed_bytes, keptBytes(guaranteed_report));
    EXPECT_EQ(largest_report.largest_bytes, 0u);  // not asked for
    EXPECT_EQ(guaranteed_report.guaranteed_bytes, 0u);
    EXPECT_EQ(report.guaranteed_kept, report.guaranteed_bytes < report.largest_bytes);
    EXPECT_EQ(keptBytes(report), std::min(report.largest_bytes, report.guaranteed_bytes));
    const TargetSet& expected = report.guaranteed_kept ? guaranteed : largest;
    (report.guaranteed_kept ? kept_guaranteed : kept_largest)++;
    const float step0 = float(2 * e / std::sqrt(3.0));
    for (size_t t = 0; t < in.targets.size(); ++t) {
      const Channel& c = chosen.targets[t].channels[0];
      EXPECT_EQ(c.quantized, expected.targets[t].channels[0].quantized) << t;
      EXPECT_EQ(c.step, expected.targets[t].channels[0].step) << t;
      EXPECT_LE(measuredError(in.targets[t].channels[0], c, vc), e) << in.targets[t].name;
      const Channel& gc = guaranteed.targets[t].channels[0];
      EXPECT_LE(gc.step, step0) << t;
      EXPECT_GE(gc.step, step0 * 0.999f) << t;
      EXPECT_EQ(gc.step, guaranteed.targets[0].channels[0].step) << t;
      EXPECT_GE(largest.targets[t].channels[0].step, gc.step) << t;
      EXPECT_LE(measuredError(in.targets[t].channels[0], gc, vc), e) << in.targets[t].name;
    }
  }
  // On this rig each rule wins somewhere (the guaranteed steps at 3e-2 to 1e-3, by 6 to 22
  // bytes of about 8.7 to 20.6 KB), so both branches of the choice are checked.
  EXPECT_GT(kept_largest, 0);
  EXPECT_GT(kept_guaranteed, 0);
  // Where no step was searched (an exact step), the second set would be the first: not made.
  QuantizeOptions o = rateOptions(0, &*g);
  o.max_error = 0;
  o.step = 1e-3;
  QuantizeReport report;
  o.report = &report;
  Result<TargetSet> exact = quantizeDeltas(in, o);
  ASSERT_TRUE(exact.isOk()) << exact.status().message();
  EXPECT_TRUE(report.same_steps);
  EXPECT_EQ(report.largest_bytes, 0u);
  EXPECT_EQ(report.guaranteed_bytes, 0u);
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
