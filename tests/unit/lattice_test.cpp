// Unit tests of the coupled (body-centred cubic) lattice of lib/src/quantize.cpp
// (QuantizeOptions::lattice = Lattice::kBcc): every stored entry of a channel of 3 or more
// components has integers of one parity, the measured error stays within the bound under
// every rounding (with and without a prediction graph), the step is finer than the cubic one
// by the ratio of the covering radii, and channels of 1 or 2 components, --bits and --step keep
// the cubic lattice.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "morphpack/codec.h"
#include "morphpack/mesh.h"
#include "morphpack/prediction_graph.h"
#include "measured_error.h"
#include "morphpack/quantize.h"

namespace morphpack {
namespace {

TargetSet setOf(std::vector<Target> targets, uint32_t vertices) {
  TargetSet set;
  BaseFingerprint b;
  b.vertex_count = vertices;
  b.bbox_max[0] = 3;
  b.bbox_max[1] = 4;
  set.bases.push_back(b);
  set.targets = std::move(targets);
  EXPECT_TRUE(validateTargetSet(set).isOk()) << validateTargetSet(set).message();
  return set;
}

// Every vertex of `vertices`, deltas ~ N(0, sigma) in each of `components` components.
Channel randomChannel(uint32_t vertices, float sigma, unsigned seed, Semantic semantic, uint32_t components) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> nd(0, sigma);
  Channel c;
  c.semantic = semantic;
  if (semantic == Semantic::kCustom) c.name = "w";
  c.components = components;
  for (uint32_t v = 0; v < vertices; ++v) {
    c.indices.push_back(v);
    for (uint32_t k = 0; k < components; ++k) c.values.push_back(nd(rng));
  }
  return c;
}

Target targetOf(const std::string& name, std::vector<Channel> channels) {
  Target t;
  t.name = name;
  t.channels = std::move(channels);
  return t;
}

// Whether the integers of every stored entry of `q` share one parity.
bool oneParityPerEntry(const Channel& q) {
  for (size_t e = 0; e < q.indices.size(); ++e)
    for (uint32_t k = 1; k < q.components; ++k)
      if (((q.quantized[e * q.components + k] ^ q.quantized[e * q.components]) & 1) != 0) return false;
  return true;
}

QuantizeOptions bccOptions(double e, Rounding rounding) {
  QuantizeOptions o;
  o.max_error = e;
  o.rounding = rounding;
  o.lattice = Lattice::kBcc;
  return o;
}

TEST(Lattice, BccEntriesShareOneParityAndStayWithinTheBound) {
  const uint32_t vc = 4000;
  for (Rounding rounding : {Rounding::kNearest, Rounding::kRate})
    for (double e : {1e-2, 1e-3, 1e-5})
      for (unsigned seed = 1; seed <= 3; ++seed) {
        SCOPED_TRACE("rate " + std::to_string(rounding == Rounding::kRate) + " e " + std::to_string(e) +
                     " seed " + std::to_string(seed));
        // Deltas of a few E: most entries have a choice of lattice points within the ball.
        Channel in = randomChannel(vc, float(e * 3), seed, Semantic::kPosition, 3);
        Result<TargetSet> out = quantizeDeltas(setOf({targetOf("smile", {in})}, vc), bccOptions(e, rounding));
        ASSERT_TRUE(out.isOk()) << out.status().message();
        ASSERT_TRUE(validateTargetSet(*out).isOk()) << validateTargetSet(*out).message();
        const Channel& q = out->targets[0].channels[0];
        ASSERT_GT(q.indices.size(), vc / 4);
        EXPECT_TRUE(oneParityPerEntry(q));
        const double err = measuredError(in, q, vc);
        EXPECT_LE(err, e);
        EXPECT_GE(q.error_bound, err);
        EXPECT_LE(q.error_bound, e * (1 + 1e-9));
        // Both parities occur (the odd coset is used, not only the even sublattice).
        size_t odd = 0;
        for (size_t i = 0; i < q.indices.size(); ++i) odd += q.quantized[i * 3] & 1;
        EXPECT_GT(odd, q.indices.size() / 8);
        EXPECT_LT(odd, q.indices.size() - q.indices.size() / 8);
      }
}

TEST(Lattice, BccStepIsFinerByTheCoveringRadii) {
  // Deltas spread over many lattice cells: the measured step of each lattice sits near its
  // guaranteed one, 2E/sqrt(3) for the cubic lattice and 2E/sqrt(5) for the coupled one.
  const uint32_t vc = 20000;
  const double e = 1e-3;
  Channel in = randomChannel(vc, 0.05f, 7, Semantic::kPosition, 3);
  QuantizeOptions cubic;
  cubic.max_error = e;
  Result<TargetSet> c = quantizeDeltas(setOf({targetOf("smile", {in})}, vc), cubic);
  Result<TargetSet> b = quantizeDeltas(setOf({targetOf("smile", {in})}, vc), bccOptions(e, Rounding::kNearest));
  ASSERT_TRUE(c.isOk() && b.isOk());
  const double sc = c->targets[0].channels[0].step, sb = b->targets[0].channels[0].step;
  EXPECT_GE(sc, 2 * e / std::sqrt(3.0) * (1 - 1e-6));
  EXPECT_GE(sb, 2 * e / std::sqrt(5.0) * (1 - 1e-6));
  EXPECT_LT(sb, sc);
  EXPECT_LT(sb, 2 * e / std::sqrt(5.0) * 1.05) << "the coupled step search found an implausibly large step";
  EXPECT_LE(measuredError(in, b->targets[0].channels[0], vc), e);
  EXPECT_LE(measuredError(in, c->targets[0].channels[0], vc), e);
}

TEST(Lattice, FourComponentsCoupleAndOneOrTwoStayCubic) {
  const uint32_t vc = 3000;
  const double e = 1e-3;
  for (uint32_t components = 1; components <= 4; ++components) {
    SCOPED_TRACE("components " + std::to_string(components));
    Channel in = randomChannel(vc, float(e * 4), 11 + components, Semantic::kCustom, components);
    QuantizeOptions o = bccOptions(1, Rounding::kRate);  // no positions in this set
    o.other_max_error = e;
    Result<TargetSet> out = quantizeDeltas(setOf({targetOf("smile", {in})}, vc), o);
    ASSERT_TRUE(out.isOk()) << out.status().message();
    const Channel& q = out->targets[0].channels[0];
    EXPECT_LE(measuredError(in, q, vc), e);
    QuantizeOptions oc = o;
    oc.lattice = Lattice::kCubic;
    Result<TargetSet> cubic = quantizeDeltas(setOf({targetOf("smile", {in})}, vc), oc);
    ASSERT_TRUE(cubic.isOk());
    if (components >= 3) {
      EXPECT_TRUE(oneParityPerEntry(q));
      EXPECT_LT(q.step, cubic->targets[0].channels[0].step);
    } else {
      // The same integers as the cubic lattice: coupling 1 or 2 components gains nothing.
      EXPECT_EQ(q.step, cubic->targets[0].channels[0].step);
      EXPECT_EQ(q.quantized, cubic->targets[0].channels[0].quantized);
      EXPECT_EQ(q.indices, cubic->targets[0].channels[0].indices);
    }
  }
}

TEST(Lattice, BitsAndStepKeepTheCubicLattice) {
  const uint32_t vc = 2000;
  Channel in = randomChannel(vc, 0.01f, 3, Semantic::kPosition, 3);
  for (int mode = 0; mode < 2; ++mode) {
    QuantizeOptions o;
    o.lattice = Lattice::kBcc;
    if (mode == 0) o.bits = 12;
    else o.step = 1e-4;
    QuantizeOptions oc = o;
    oc.lattice = Lattice::kCubic;
    Result<TargetSet> b = quantizeDeltas(setOf({targetOf("smile", {in})}, vc), o);
    Result<TargetSet> c = quantizeDeltas(setOf({targetOf("smile", {in})}, vc), oc);
    ASSERT_TRUE(b.isOk() && c.isOk());
    EXPECT_EQ(b->targets[0].channels[0].quantized, c->targets[0].channels[0].quantized) << "mode " << mode;
    EXPECT_FALSE(oneParityPerEntry(b->targets[0].channels[0])) << "mode " << mode;
  }
}

// A w x h grid in the plane z = 0, x from -(w-1)/2 to (w-1)/2: mirror-symmetric through x = 0.
Mesh grid(uint32_t w, uint32_t h) {
  Mesh m;
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x) {
      m.positions.push_back(float(x) - float(w - 1) / 2);
      m.positions.push_back(float(y));
      m.positions.push_back(0);
    }
  for (uint32_t y = 0; y + 1 < h; ++y)
    for (uint32_t x = 0; x + 1 < w; ++x) {
      const uint32_t a = y * w + x;
      m.face_sizes.push_back(4);
      for (uint32_t v : {a, a + 1, a + w + 1, a + w}) m.face_indices.push_back(v);
    }
  return m;
}

TEST(Lattice, BccWithTheGraphAimStaysWithinTheBound) {
  const Mesh mesh = grid(31, 31);
  Result<PredictionGraph> g = buildPredictionGraph(mesh);
  ASSERT_TRUE(g.isOk()) << g.status().message();
  const uint32_t vc = mesh.vertexCount();
  // A smooth left bump and its mirrored right twin, and a centred one.
  auto field = [&](const std::string& name, float cx) {
    Channel c;
    c.semantic = Semantic::kPosition;
    c.components = 3;
    for (uint32_t v = 0; v < vc; ++v) {
      const float x = mesh.positions[v * 3], y = mesh.positions[v * 3 + 1];
      const float r2 = (x - cx) * (x - cx) + (y - 15) * (y - 15);
      c.indices.push_back(v);
      c.values.push_back(0.002f * (x - cx) * std::exp(-r2 / 60));
      c.values.push_back(0.003f * std::exp(-r2 / 80));
      c.values.push_back(0.01f * std::exp(-r2 / 50));
    }
    return targetOf(name, {c});
  };
  const TargetSet in = setOf({field("smile_L", -7), field("smile_R", 7), field("open", 0)}, vc);
  for (double e : {1e-3, 1e-4}) {
    SCOPED_TRACE("e " + std::to_string(e));
    QuantizeOptions o = bccOptions(e, Rounding::kRate);
    o.graphs = {&*g};
    QuantizeReport report;
    o.report = &report;
    Result<TargetSet> out = quantizeDeltas(in, o);
    ASSERT_TRUE(out.isOk()) << out.status().message();
    for (size_t t = 0; t < in.targets.size(); ++t) {
      const Channel& q = out->targets[t].channels[0];
      EXPECT_TRUE(oneParityPerEntry(q)) << in.targets[t].name;
      EXPECT_LE(measuredError(in.targets[t].channels[0], q, vc), e) << in.targets[t].name;
    }
    // The same result for any thread count.
    o.threads = 3;
    Result<TargetSet> again = quantizeDeltas(in, o);
    ASSERT_TRUE(again.isOk());
    for (size_t t = 0; t < in.targets.size(); ++t)
      EXPECT_EQ(again->targets[t].channels[0].quantized, out->targets[t].channels[0].quantized);
  }
}

// Bytes of the packed payloads of `set` (format 1.0 or, with parity channels, 4.0; no graph).
size_t payloadBytes(const TargetSet& set) {
  Result<std::vector<std::vector<uint8_t>>> p = encodePackedChannels(set, 1);
  EXPECT_TRUE(p.isOk()) << p.status().message();
  size_t n = 0;
  if (p.isOk())
    for (const auto& b : *p) n += b.size();
  return n;
}

TEST(Lattice, AutoKeepsPerChannelTheLatticeThatPacksSmaller) {
  // Noise far larger than the bound (every residual many steps: the coupled lattice's finer
  // covering pays) and a smooth field (small residuals along the vertex order: the cubic
  // lattice's coarser step pays); auto must take exactly the integers of the lattice whose
  // payload is smaller.
  const uint32_t vc = 3000;
  for (Rounding rounding : {Rounding::kNearest, Rounding::kRate})
    for (bool noise : {true, false}) {
      SCOPED_TRACE("rate " + std::to_string(rounding == Rounding::kRate) + " noise " + std::to_string(noise));
      Channel in = randomChannel(vc, 0.05f, 5, Semantic::kPosition, 3);
      if (!noise)
        for (uint32_t v = 0; v < vc; ++v) {
          const float t = float(v) / vc;
          in.values[v * 3] = 0.2f * std::sin(9 * t);
          in.values[v * 3 + 1] = 0.2f * std::cos(7 * t);
          in.values[v * 3 + 2] = 0.1f * std::sin(5 * t + 1);
        }
      const TargetSet set = setOf({targetOf("smile", {in})}, vc);
      QuantizeOptions o = bccOptions(1e-3, rounding);
      Result<TargetSet> bcc = quantizeDeltas(set, o);
      o.lattice = Lattice::kCubic;
      Result<TargetSet> cubic = quantizeDeltas(set, o);
      o.lattice = Lattice::kAuto;
      Result<TargetSet> autod = quantizeDeltas(set, o);
      ASSERT_TRUE(bcc.isOk() && cubic.isOk() && autod.isOk());
      const size_t b = payloadBytes(*bcc), c = payloadBytes(*cubic);
      ASSERT_NE(b, c);
      const Channel& chosen = autod->targets[0].channels[0];
      const Channel& smaller = (b < c ? *bcc : *cubic).targets[0].channels[0];
      EXPECT_EQ(chosen.step, smaller.step) << "bcc " << b << " B, cubic " << c << " B";
      EXPECT_EQ(chosen.quantized, smaller.quantized);
      EXPECT_EQ(chosen.indices, smaller.indices);
      EXPECT_LE(measuredError(in, chosen, vc), 1e-3);
      if (noise) {
        EXPECT_LT(b, c) << "many steps: the coupled lattice should pack smaller";
      } else {
        EXPECT_GT(b, c) << "small residuals: the cubic lattice should pack smaller";
      }
    }
}

}  // namespace
}  // namespace morphpack
