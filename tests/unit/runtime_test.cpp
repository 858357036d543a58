// The header-only runtime (morphpack/runtime.h): validation, listing, decoding and blending
// straight from packed (and plain) files, checked against the library's reader.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>

#include "morphpack/blend.h"
#include "morphpack/formats/target_file.h"
#include "morphpack/runtime.h"
#include "../fuzz/check.h"  // fixChecksums

#include "../runtime/example.cpp"

using namespace morphpack;

namespace {

// Two bases; correlated quantized position targets on base 0 (so the encoder uses reference
// predictors), a float target with a texcoord channel, and one target on base 1.
TargetSet rig() {
  std::mt19937 rng(21);
  TargetSet s;
  for (uint32_t vc : {500u, 40u}) {
    BaseFingerprint b;
    b.vertex_count = vc;
    b.position_hash = vc;
    b.topology_hash = 1;
    s.bases.push_back(b);
  }
  std::vector<uint32_t> idx;
  for (uint32_t i = 0; i < 500; ++i)
    if (rng() % 3) idx.push_back(i);
  for (int t = 0; t < 5; ++t) {
    Target tg;
    tg.name = "shape" + std::to_string(t);
    Channel c;
    c.storage = Storage::kSparseQuantized;
    c.step = 0.001f * float(t + 1);
    c.indices = idx;
    for (size_t e = 0; e < idx.size(); ++e)
      for (int k = 0; k < 3; ++k)
        c.quantized.push_back(int32_t(std::lround(300 * std::sin(0.02 * idx[e] + k) / (t + 1))) + int32_t(rng() % 3));
    tg.channels.push_back(c);
    s.targets.push_back(tg);
  }
  Target f;
  f.name = "float";
  Channel p;
  p.storage = Storage::kSparseFloat;
  for (uint32_t i = 10; i < 500; i += 7) {
    p.indices.push_back(i);
    for (int k = 0; k < 3; ++k) p.values.push_back(std::ldexp(float(rng() % 2000) - 1000.0f, -9));
  }
  f.channels.push_back(p);
  Channel uv;
  uv.semantic = Semantic::kTexCoord;
  uv.components = 2;
  uv.storage = Storage::kDenseFloat;
  for (uint32_t i = 0; i < 500 * 2; ++i) uv.values.push_back(float(i % 17) * 0.25f);
  f.channels.push_back(uv);
  s.targets.push_back(f);
  Target other;
  other.name = "other";
  other.base = 1;
  Channel o;
  o.storage = Storage::kSparseQuantized;
  o.step = 0.5f;
  o.indices = {0, 39};
  o.quantized = {1, 2, 3, -4, -5, -6};
  other.channels.push_back(o);
  s.targets.push_back(other);
  EXPECT_TRUE(validateTargetSet(s).isOk()) << validateTargetSet(s).message();
  return s;
}

std::vector<uint8_t> fileOf(const TargetSet& s, bool packed) {
  auto bytes = writeTargetFile(s, WriteOptions{packed});
  EXPECT_TRUE(bytes.isOk()) << bytes.status().message();
  return *bytes;
}

// `file` with one random byte of channel `c`'s payload (section 2 + c: BASE, TGTS, then one CHAN
// per channel) changed and the checksums repaired, so that only the payload is corrupt.
std::vector<uint8_t> corruptPayload(const std::vector<uint8_t>& file, size_t c, size_t off, size_t len,
                                    std::mt19937& rng) {
  std::vector<uint8_t> b = file;
  b[off + rng() % len] ^= uint8_t(1 + rng() % 255);
  uint32_t crc = crc32(b.data() + off, len);
  std::memcpy(&b[32 + 24 * (2 + c) + 4], &crc, 4);
  uint32_t sections;
  std::memcpy(&sections, &b[12], 4);
  uint32_t tcrc = crc32(b.data() + 32, 24 * size_t(sections), crc32(b.data(), 24));
  std::memcpy(&b[24], &tcrc, 4);
  return b;
}

}  // namespace

TEST(Runtime, ListsAndDecodesEveryChannelExactly) {
  TargetSet s = rig();
  for (bool packed : {true, false}) {
    std::vector<uint8_t> file = fileOf(s, packed);
    rt::TargetFile f;
    std::string error;
    ASSERT_TRUE(f.open(file.data(), file.size(), &error)) << error;
    EXPECT_EQ(f.packed(), packed);
    ASSERT_EQ(f.baseCount(), 2u);
    EXPECT_EQ(f.base(0).vertex_count, 500u);
    ASSERT_EQ(f.targetCount(), s.targets.size());
    std::vector<uint64_t> scratch((f.scratchBytes() + 7) / 8);
    size_t ordinal = 0;
    int refs = 0;
    for (size_t t = 0; t < s.targets.size(); ++t) {
      EXPECT_EQ(f.target(t).name, s.targets[t].name);
      EXPECT_EQ(f.target(t).base, s.targets[t].base);
      for (const Channel& c : s.targets[t].channels) {
        const rt::ChannelInfo& ci = f.channel(ordinal);
        refs += ci.ref >= 0;
        uint32_t vc = s.bases[s.targets[t].base].vertex_count;
        size_t n = c.entryCount(vc);
        ASSERT_EQ(ci.entries, n);
        std::vector<uint32_t> idx(n);
        std::vector<float> d(n * c.components);
        ASSERT_TRUE(f.decodeChannel(ordinal, idx.data(), d.data(), scratch.data(), scratch.size() * 8, &error)) << error;
        for (size_t e = 0; e < n; ++e) {
          ASSERT_EQ(idx[e], c.vertexOf(e));
          for (uint32_t k = 0; k < c.components; ++k) {
            float want = c.delta(e, k);
            ASSERT_EQ(0, std::memcmp(&want, &d[e * c.components + k], 4)) << t << " " << e << " " << k;
          }
        }
        ++ordinal;
      }
    }
    if (packed) {
      EXPECT_GT(refs, 0) << "the rig's correlated targets should use reference predictors";
    }
    EXPECT_EQ(f.findChannel(5, rt::kTexCoord), 6);
    EXPECT_EQ(f.findChannel(5, rt::kNormal), -1);
  }
}

TEST(Runtime, AccumulatesWeightedDeltasFromPackedData) {
  TargetSet s = rig();
  std::vector<uint8_t> file = fileOf(s, true);
  rt::TargetFile f;
  std::string error;
  ASSERT_TRUE(f.open(file.data(), file.size(), &error)) << error;
  std::vector<uint64_t> scratch((f.scratchBytes() + 7) / 8);
  std::mt19937 rng(4);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<float> w(s.targets.size());
    for (float& x : w) x = (rng() % 3 == 0) ? 0.0f : float(rng() % 1000) / 500.0f - 1.0f;
    std::vector<float> out(500 * 3, 0.0f), want(500 * 3, 0.0f);
    ASSERT_TRUE(f.accumulate(0, rt::kPosition, w.data(), out.data(), scratch.data(), scratch.size() * 8, &error)) << error;
    for (size_t t = 0; t < s.targets.size(); ++t) {
      if (s.targets[t].base != 0 || w[t] == 0.0f) continue;
      const Channel& c = s.targets[t].channels[0];
      for (size_t e = 0; e < c.entryCount(500); ++e)
        for (uint32_t k = 0; k < 3; ++k) {
          float v = c.storage == Storage::kSparseQuantized ? float(c.quantized[e * 3 + k]) * (w[t] * c.step)
                                                           : w[t] * c.values[e * 3 + k];
          want[c.vertexOf(e) * 3 + k] += v;
        }
    }
    ASSERT_EQ(out, want) << "trial " << trial;
  }
  // Base 1 has one target; too little scratch is refused.
  std::vector<float> w(s.targets.size(), 1.0f), out(40 * 3, 0.0f);
  ASSERT_TRUE(f.accumulate(1, rt::kPosition, w.data(), out.data(), scratch.data(), scratch.size() * 8, &error));
  EXPECT_EQ(out[39 * 3 + 2], -3.0f);
  EXPECT_FALSE(f.accumulate(0, rt::kPosition, w.data(), out.data(), scratch.data(), f.scratchBytes() - 4, &error));
  EXPECT_EQ(error, "scratch is too small");
}

TEST(Runtime, DecodesTargetsOnceIntoTheSparseFormAndBlendsFromIt) {
  TargetSet s = rig();
  for (bool packed : {true, false}) {
    std::vector<uint8_t> file = fileOf(s, packed);
    rt::TargetFile f;
    std::string error;
    ASSERT_TRUE(f.open(file.data(), file.size(), &error)) << error;
    std::vector<uint64_t> scratch((f.scratchBytes() + 7) / 8);
    rt::SparseTargets st;
    ASSERT_TRUE(f.decodeTargets(0, rt::kPosition, &st, scratch.data(), scratch.size() * 8, &error)) << error;
    EXPECT_EQ(st.components, 3u);
    EXPECT_EQ(st.vertex_count, 500u);
    ASSERT_EQ(st.channels.size(), 6u);  // shape0..4 and the float target; not 'other' (base 1)
    size_t entries = 0;
    for (size_t i = 0; i < st.channels.size(); ++i) {
      const rt::SparseTargets::Channel& sc = st.channels[i];
      ASSERT_EQ(sc.target, i);
      const Channel& c = s.targets[i].channels[0];
      ASSERT_EQ(sc.storage, uint8_t(c.storage));
      ASSERT_EQ(sc.first, entries);
      ASSERT_EQ(sc.entries, c.entryCount(500));
      entries += sc.entries;
      // Exactly the stored words, and the floats decodeChannel gives.
      std::vector<uint32_t> idx(sc.entries);
      std::vector<float> d(sc.entries * 3);
      ASSERT_TRUE(f.decodeChannel(size_t(f.findChannel(i, rt::kPosition)), idx.data(), d.data(), scratch.data(),
                                  scratch.size() * 8, &error)) << error;
      for (uint32_t e = 0; e < sc.entries; ++e) {
        ASSERT_EQ(st.indices[sc.first + e], c.vertexOf(e));
        ASSERT_EQ(st.indices[sc.first + e], idx[e]);
        for (uint32_t k = 0; k < 3; ++k) {
          uint32_t word = st.values[(size_t(sc.first) + e) * 3 + k];
          float delta;
          if (c.storage == Storage::kSparseQuantized) {
            ASSERT_EQ(int32_t(word), c.quantized[e * 3 + k]);
            delta = float(int32_t(word)) * sc.step;
          } else {
            std::memcpy(&delta, &word, 4);
          }
          ASSERT_EQ(0, std::memcmp(&delta, &d[e * 3 + k], 4)) << i << " " << e << " " << k;
        }
      }
    }
    EXPECT_EQ(st.indices.size(), entries);
    EXPECT_EQ(st.bytes(), entries * 16 + 6 * sizeof(rt::SparseTargets::Channel));

    // Blending from it gives accumulate's floats bit for bit, and the library's blend (in
    // double) within float rounding.
    std::mt19937 rng(8);
    Mesh base;
    base.positions.assign(500 * 3, 0.0f);
    for (int trial = 0; trial < 10; ++trial) {
      std::vector<float> w(s.targets.size());
      for (float& x : w) x = (rng() % 3 == 0) ? 0.0f : float(rng() % 1000) / 500.0f - 1.0f;
      w[5] = 0.0f;  // the float target also has texture coordinates, which `base` lacks
      std::vector<float> out(500 * 3, 0.0f), want(500 * 3, 0.0f);
      st.accumulate(w.data(), out.data());
      ASSERT_TRUE(f.accumulate(0, rt::kPosition, w.data(), want.data(), scratch.data(), scratch.size() * 8, &error));
      ASSERT_EQ(out, want) << "trial " << trial;
      std::vector<std::pair<std::string, float>> named;
      for (size_t t = 0; t < 5; ++t) named.emplace_back(s.targets[t].name, w[t]);
      Result<BlendResult> lib = blendTargets(base, s, 0, named, BlendOptions{});
      ASSERT_TRUE(lib.isOk()) << lib.status().message();
      for (size_t i = 0; i < out.size(); ++i)
        ASSERT_NEAR(out[i], lib->mesh.positions[i], 1e-6f + 1e-6f * std::fabs(out[i])) << i;
    }
    // Decoding again reuses the memory.
    const uint32_t* before = st.values.data();
    ASSERT_TRUE(f.decodeTargets(0, rt::kPosition, &st, scratch.data(), scratch.size() * 8, &error));
    EXPECT_EQ(st.values.data(), before);
    ASSERT_TRUE(f.decodeTargets(1, rt::kPosition, &st, scratch.data(), scratch.size() * 8, &error));
    ASSERT_EQ(st.channels.size(), 1u);
    EXPECT_EQ(st.channels[0].target, 6u);
    EXPECT_EQ(st.vertex_count, 40u);
    std::vector<float> w(s.targets.size(), 1.0f), out(40 * 3, 0.0f);
    st.accumulate(w.data(), out.data());
    EXPECT_EQ(out[39 * 3 + 2], -3.0f);
  }
  std::vector<uint8_t> file = fileOf(s, true);
  rt::TargetFile f;
  std::string error;
  ASSERT_TRUE(f.open(file.data(), file.size(), &error));
  std::vector<uint64_t> scratch((f.scratchBytes() + 7) / 8);
  rt::SparseTargets st;
  EXPECT_FALSE(f.decodeTargets(2, rt::kPosition, &st, scratch.data(), scratch.size() * 8, &error));
  EXPECT_EQ(error, "no such base");
  EXPECT_FALSE(f.decodeTargets(0, rt::kPosition, &st, scratch.data(), f.scratchBytes() - 4, &error));
  EXPECT_EQ(error, "scratch is too small");
  // Texture coordinates: only the float target has them (2 components, dense).
  ASSERT_TRUE(f.decodeTargets(0, rt::kTexCoord, &st, scratch.data(), scratch.size() * 8, &error)) << error;
  ASSERT_EQ(st.channels.size(), 1u);
  EXPECT_EQ(st.components, 2u);
  EXPECT_EQ(st.indices.size(), 500u);
  EXPECT_EQ(st.indices[499], 499u);
  float uv;
  std::memcpy(&uv, &st.values[2 * 18], 4);
  EXPECT_EQ(uv, float(36 % 17) * 0.25f);
}

TEST(Runtime, RejectsCorruptedFilesAndPayloadsSafely) {
  std::vector<uint8_t> file = fileOf(rig(), true);
  rt::TargetFile f;
  std::string error;
  for (size_t n = 0; n < file.size(); n += 5) {
    std::vector<uint8_t> cut(file.begin(), file.begin() + long(n));
    EXPECT_FALSE(f.open(cut.data(), cut.size(), &error)) << n;
  }
  std::vector<uint8_t> bad = file;
  bad[bad.size() - 3] ^= 0x40;
  EXPECT_FALSE(f.open(bad.data(), bad.size(), &error));
  EXPECT_NE(error.find("checksum mismatch"), std::string::npos) << error;

  // Corrupt payload bytes and repair the section checksum: decoding must fail cleanly or stay
  // within the declared shape, never read or write out of bounds.
  ASSERT_TRUE(f.open(file.data(), file.size(), &error));
  const uint8_t* chan = f.channel(2).payload;
  size_t off = size_t(chan - file.data());
  size_t len = f.channel(2).payload_size;
  std::mt19937 rng(6);
  int rejected = 0;
  for (int i = 0; i < 300; ++i) {
    std::vector<uint8_t> b = corruptPayload(file, 2, off, len, rng);
    rt::TargetFile g;
    if (!g.open(b.data(), b.size(), &error)) { ++rejected; continue; }
    std::vector<uint64_t> scratch((g.scratchBytes() + 7) / 8);
    std::vector<uint32_t> idx(g.channel(2).entries);
    std::vector<float> d(size_t(g.channel(2).entries) * 3);
    if (!g.decodeChannel(2, idx.data(), d.data(), scratch.data(), scratch.size() * 8, &error)) { ++rejected; continue; }
    for (uint32_t v : idx) ASSERT_LT(v, 500u);
  }
  EXPECT_GT(rejected, 150);
}

// Every kind of payload (quantized with and without a reference, sparse float, dense
// 2-component float, another base), corrupted with its checksums repaired: decodeChannel,
// accumulate and decodeTargets fail cleanly or stay within the declared shape (run under
// -DMORPHPACK_SANITIZE=ON to check the memory accesses too).
TEST(Runtime, EveryPayloadKindSurvivesCorruption) {
  std::vector<uint8_t> file = fileOf(rig(), true);
  rt::TargetFile f;
  std::string error;
  ASSERT_TRUE(f.open(file.data(), file.size(), &error)) << error;
  std::mt19937 rng(10);
  for (size_t c = 0; c < f.channelCount(); ++c) {
    const size_t off = size_t(f.channel(c).payload - file.data());
    const size_t len = f.channel(c).payload_size;
    const uint32_t base = f.target(f.channel(c).target).base;
    int rejected = 0;
    for (int i = 0; i < 150; ++i) {
      std::vector<uint8_t> b = corruptPayload(file, c, off, len, rng);
      rt::TargetFile g;
      if (!g.open(b.data(), b.size(), &error)) { ++rejected; continue; }
      const rt::ChannelInfo& ci = g.channel(c);
      const uint32_t vc = g.base(base).vertex_count;
      std::vector<uint64_t> scratch((g.scratchBytes() + 7) / 8);
      std::vector<uint32_t> idx(ci.entries);
      std::vector<float> d(size_t(ci.entries) * ci.components);
      bool ok = g.decodeChannel(c, idx.data(), d.data(), scratch.data(), scratch.size() * 8, &error);
      if (ok && ci.storage != rt::kDenseFloat) {
        for (uint32_t v : idx) ASSERT_LT(v, vc) << c;
      }
      rt::SparseTargets st;
      bool ok2 = g.decodeTargets(base, ci.semantic, &st, scratch.data(), scratch.size() * 8, &error);
      EXPECT_EQ(ok, ok2) << "channel " << c << " try " << i << ": " << error;
      if (ok2) {
        for (uint32_t v : st.indices) ASSERT_LT(v, vc) << c;
      }
      std::vector<float> w(g.targetCount(), 1.0f), out(size_t(vc) * ci.components, 0.0f);
      EXPECT_EQ(ok, g.accumulate(base, ci.semantic, w.data(), out.data(), scratch.data(), scratch.size() * 8, &error));
      rejected += !ok;
    }
    // Flipped extra bits of float values decode to other valid floats, so float payloads are
    // rejected less often; every kind must still catch some.
    EXPECT_GT(rejected, 5) << "channel " << c;
  }
}

TEST(Runtime, DocumentedExampleRunsAndMatchesTheDocs) {
  TargetSet s = rig();
  std::vector<uint8_t> file = fileOf(s, true);
  std::vector<float> w(s.targets.size(), 0.0f);
  w[1] = 1.0f;
  testing::internal::CaptureStdout();
  std::vector<float> out = blendPositions(file, w);
  std::string printed = testing::internal::GetCapturedStdout();
  EXPECT_NE(printed.find("target 6 'other' base 1\n"), std::string::npos) << printed;
  ASSERT_EQ(out.size(), 500u * 3);
  const Channel& c = s.targets[1].channels[0];
  EXPECT_EQ(out[c.indices[0] * 3], float(c.quantized[0]) * c.step);

  // docs/runtime.md shows this very program.
  std::ifstream doc(std::string(MORPHPACK_TESTDATA) + "/../docs/runtime.md");
  std::ifstream src(std::string(MORPHPACK_TESTDATA) + "/../tests/runtime/example.cpp");
  std::stringstream d, e;
  d << doc.rdbuf();
  e << src.rdbuf();
  ASSERT_FALSE(e.str().empty());
  EXPECT_NE(d.str().find(e.str()), std::string::npos) << "docs/runtime.md must quote tests/runtime/example.cpp verbatim";
}

// Format 2.0 (prediction graphs): the runtime decodes the v2 goldens exactly as the library
// does, per channel, all at once and blended, with scratch that starts out as garbage.
TEST(Runtime, DecodesFormat2FilesExactly) {
  for (const char* name : {"quantize", "diff"}) {
    std::string path = std::string(MORPHPACK_TESTDATA) + "/golden/face." + name + ".v2.mtp";
    std::ifstream in(path, std::ios::binary);
    std::vector<uint8_t> file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_FALSE(file.empty()) << path;
    auto set = readTargetFile(file.data(), file.size());
    ASSERT_TRUE(set.isOk()) << set.status().message();
    rt::TargetFile f;
    std::string error;
    ASSERT_TRUE(f.open(file.data(), file.size(), &error)) << error;
    EXPECT_EQ(f.versionMajor(), 2u);
    std::vector<uint64_t> scratch((f.scratchBytes() + 7) / 8, 0x5a5a5a5a5a5a5a5aull);
    const uint32_t vc = set->bases[0].vertex_count;
    for (size_t t = 0; t < set->targets.size(); ++t) {
      const Channel& c = set->targets[t].channels[0];
      int32_t ord = f.findChannel(t, rt::kPosition);
      ASSERT_GE(ord, 0);
      std::vector<uint32_t> idx(c.entryCount(vc));
      std::vector<float> d(idx.size() * 3);
      ASSERT_TRUE(f.decodeChannel(size_t(ord), idx.data(), d.data(), scratch.data(), scratch.size() * 8, &error)) << error;
      for (size_t e = 0; e < idx.size(); ++e) {
        ASSERT_EQ(idx[e], c.vertexOf(e)) << name << " " << t;
        for (uint32_t k = 0; k < 3; ++k) {
          float want = c.delta(e, k);
          ASSERT_EQ(0, std::memcmp(&want, &d[e * 3 + k], 4)) << name << " " << t << " " << e;
        }
      }
    }
    rt::SparseTargets st;
    ASSERT_TRUE(f.decodeTargets(0, rt::kPosition, &st, scratch.data(), scratch.size() * 8, &error)) << error;
    ASSERT_EQ(st.channels.size(), set->targets.size());
    std::vector<float> weights(set->targets.size());
    for (size_t t = 0; t < weights.size(); ++t) weights[t] = 0.25f * float(t + 1);
    weights[1] = 0;  // skipped, except as a reference
    std::vector<float> a(size_t(vc) * 3, 0.0f), b(size_t(vc) * 3, 0.0f);
    ASSERT_TRUE(f.accumulate(0, rt::kPosition, weights.data(), a.data(), scratch.data(), scratch.size() * 8, &error)) << error;
    st.accumulate(weights.data(), b.data());
    EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * 4)) << name;
  }
}

// A copy of an open file owns its prediction graphs: it decodes the same once the original is
// gone (it used to keep pointers into the original's graphs: use after free).
TEST(Runtime, ACopyDecodesWithoutTheOriginal) {
  std::string path = std::string(MORPHPACK_TESTDATA) + "/golden/face.quantize.v2.mtp";
  std::ifstream in(path, std::ios::binary);
  std::vector<uint8_t> file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_FALSE(file.empty()) << path;
  std::string error;
  rt::TargetFile fresh;
  ASSERT_TRUE(fresh.open(file.data(), file.size(), &error)) << error;
  auto original = std::make_unique<rt::TargetFile>();
  ASSERT_TRUE(original->open(file.data(), file.size(), &error)) << error;
  rt::TargetFile copied(*original);
  rt::TargetFile assigned;
  assigned = *original;
  original.reset();
  std::vector<uint64_t> scratch((fresh.scratchBytes() + 7) / 8);
  ASSERT_GT(fresh.channelCount(), 1u);
  for (const rt::TargetFile* f : {&copied, &assigned}) {
    ASSERT_EQ(f->channelCount(), fresh.channelCount());
    for (size_t c = 0; c < fresh.channelCount(); ++c) {
      const rt::ChannelInfo& info = fresh.channel(c);
      std::vector<uint32_t> want_i(info.entries), got_i(info.entries);
      std::vector<float> want_d(size_t(info.entries) * info.components), got_d(want_d.size());
      ASSERT_TRUE(fresh.decodeChannel(c, want_i.data(), want_d.data(), scratch.data(), scratch.size() * 8, &error))
          << error;
      ASSERT_TRUE(f->decodeChannel(c, got_i.data(), got_d.data(), scratch.data(), scratch.size() * 8, &error))
          << error;
      EXPECT_EQ(got_i, want_i) << c;
      EXPECT_EQ(0, std::memcmp(got_d.data(), want_d.data(), want_d.size() * 4)) << c;
    }
  }
}

// A failed open leaves the object empty, as a new one, whatever it held before and however
// far the reading got: here the last channel names the payload section of the first, which is
// found only after every target and channel was listed.
TEST(Runtime, AFailedOpenLeavesNothingHalfRead) {
  TargetSet s = rig();
  std::vector<uint8_t> good = fileOf(s, false);
  std::vector<uint8_t> bad = good;
  uint64_t tgts_off, tgts_len;
  std::memcpy(&tgts_off, &bad[32 + 24 + 8], 8);  // section 1, TGTS: its offset and size
  std::memcpy(&tgts_len, &bad[32 + 24 + 16], 8);
  const uint32_t first_payload = 2;  // BASE, TGTS, then the payloads
  std::memcpy(&bad[tgts_off + tgts_len - 4], &first_payload, 4);
  fuzzcheck::fixChecksums(bad);
  rt::TargetFile f;
  std::string error;
  ASSERT_TRUE(f.open(good.data(), good.size(), &error)) << error;
  ASSERT_GT(f.channelCount(), 0u);
  EXPECT_FALSE(f.open(bad.data(), bad.size(), &error));
  EXPECT_NE(error.find("payload section is missing or shared"), std::string::npos) << error;
  EXPECT_EQ(f.baseCount(), 0u);
  EXPECT_EQ(f.targetCount(), 0u);
  EXPECT_EQ(f.channelCount(), 0u);
  EXPECT_EQ(f.scratchBytes(), 0u);
  EXPECT_EQ(f.versionMajor(), 1u);
}
