// Format 3.0, the block layout (docs/format-block.md): round trips through the library writer
// and reader and through the runtime (decodeChannel, decodeTargets, accumulate straight from the
// packed bytes), the golden file, malformed payloads and mutations with repaired checksums.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "../fuzz/check.h"
#include "../fuzz/sample_sets.h"
#include "../fuzz/targets.h"
#include "mutation_sweep.h"
#include "morphpack/block_codec.h"
#include "morphpack/formats/target_file.h"
#include "morphpack/runtime.h"

using namespace morphpack;

namespace {

std::vector<uint8_t> readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

WriteOptions blockOptions() {
  WriteOptions o;
  o.packed = true;
  o.layout = PackedLayout::kBlock;
  return o;
}

/// A rig of `targets` quantized position targets over `vertices` vertices: random sparse
/// index sets (runs and jumps), smooth values (so that residuals pay in some blocks), a few
/// extreme integers (32-bit widths) and partial last blocks.
TargetSet syntheticRig(uint32_t vertices, uint32_t targets, uint32_t seed) {
  std::mt19937 rng(seed);
  TargetSet s;
  BaseFingerprint b;
  b.vertex_count = vertices;
  s.bases.push_back(b);
  for (uint32_t t = 0; t < targets; ++t) {
    Target tg;
    tg.name = "t" + std::to_string(t);
    Channel c;
    c.semantic = Semantic::kPosition;
    c.storage = Storage::kSparseQuantized;
    c.components = 3;
    c.step = 0.001f * float(t + 1);
    int32_t v[3] = {0, 0, 0};
    for (uint32_t i = rng() % 5; i < vertices; i += 1 + (rng() % 4 == 0 ? rng() % (t % 3 == 0 ? 2000 : 9) : 0)) {
      c.indices.push_back(i);
      for (int k = 0; k < 3; ++k) {
        v[k] += int32_t(rng() % 9) - 4;
        int32_t q = v[k];
        if (rng() % 997 == 0) q = rng() % 2 ? std::numeric_limits<int32_t>::min() : std::numeric_limits<int32_t>::max();
        c.quantized.push_back(q);
      }
    }
    tg.channels.push_back(std::move(c));
    s.targets.push_back(std::move(tg));
  }
  return s;
}

/// Decodes `file` with the runtime every way and checks it against the library's `set`.
void expectRuntimeAgrees(const std::vector<uint8_t>& file, const TargetSet& set) {
  rt::TargetFile f;
  std::string error;
  ASSERT_TRUE(f.open(file.data(), file.size(), &error)) << error;
  EXPECT_EQ(f.versionMajor(), 3u);
  std::vector<uint64_t> scratch((f.scratchBytes() + 7) / 8, 0x5a5a5a5a5a5a5a5aull);
  for (size_t t = 0; t < set.targets.size(); ++t)
    for (size_t ci = 0; ci < set.targets[t].channels.size(); ++ci) {
      const Channel& c = set.targets[t].channels[ci];
      const uint32_t vc = set.bases[set.targets[t].base].vertex_count;
      const size_t ord = f.target(t).first_channel + ci;
      std::vector<uint32_t> idx(c.entryCount(vc));
      std::vector<float> d(idx.size() * c.components);
      ASSERT_TRUE(f.decodeChannel(ord, idx.data(), d.data(), scratch.data(), scratch.size() * 8, &error)) << error;
      for (size_t e = 0; e < idx.size(); ++e) {
        ASSERT_EQ(idx[e], c.vertexOf(e)) << t << " " << e;
        for (uint32_t k = 0; k < c.components; ++k) {
          const float want = c.delta(e, k);
          ASSERT_EQ(0, std::memcmp(&want, &d[e * c.components + k], 4)) << t << " " << e << " " << k;
        }
      }
    }
  for (uint32_t base = 0; base < set.bases.size(); ++base) {
    const uint32_t vc = set.bases[base].vertex_count;
    rt::SparseTargets st;
    ASSERT_TRUE(f.decodeTargets(base, rt::kPosition, &st, scratch.data(), scratch.size() * 8, &error)) << error;
    std::vector<float> weights(set.targets.size());
    for (size_t t = 0; t < weights.size(); ++t) weights[t] = t % 3 == 1 ? 0.0f : 0.25f * float(t + 1);
    std::vector<float> a(size_t(vc) * 3, 0.0f), b(size_t(vc) * 3, 0.0f);
    ASSERT_TRUE(f.accumulate(base, rt::kPosition, weights.data(), a.data(), scratch.data(), scratch.size() * 8, &error))
        << error;
    st.accumulate(weights.data(), b.data());
    // (a base of 0 vertices has empty buffers, whose data() may be null: nothing to compare)
    if (!a.empty()) {
      EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * 4)) << "base " << base;
    }
  }
}

}  // namespace

TEST(BlockLayout, SampleSetsRoundTripInBothReaders) {
  for (const auto& [name, set] : samples::sampleSets()) {
    TargetFileInfo info;
    auto bytes = writeTargetFile(set, blockOptions());
    ASSERT_TRUE(bytes.isOk()) << name << ": " << bytes.status().message();
    auto back = readTargetFile(bytes->data(), bytes->size(), &info);
    ASSERT_TRUE(back.isOk()) << name << ": " << back.status().message();
    EXPECT_EQ(info.version_major, 3) << name;
    EXPECT_TRUE(info.packed()) << name;
    EXPECT_EQ(fuzzcheck::targetSetDifference(set, *back), "") << name;
    expectRuntimeAgrees(*bytes, *back);
#ifdef MORPHPACK_HAVE_RUNTIME
    fuzzcheck::fuzzRuntime(bytes->data(), bytes->size(), false);
#endif
  }
}

TEST(BlockLayout, LargeRigRoundTripsAndUsesBothValueModes) {
  const TargetSet set = syntheticRig(5000, 9, 7);
  WriteReport report;
  WriteOptions o = blockOptions();
  o.report = &report;
  auto bytes = writeTargetFile(set, o);
  ASSERT_TRUE(bytes.isOk()) << bytes.status().message();
  EXPECT_EQ(report.version_major, 3);
  auto back = readTargetFile(bytes->data(), bytes->size());
  ASSERT_TRUE(back.isOk()) << back.status().message();
  EXPECT_EQ(fuzzcheck::targetSetDifference(set, *back), "");
  expectRuntimeAgrees(*bytes, *back);
  // The encoder chose residuals somewhere, values elsewhere, and 32-bit widths for the extremes.
  size_t delta = 0, plain = 0, wide = 0;
  for (const Target& t : set.targets) {
    auto p = encodeBlockChannel(t.channels[0]);
    ASSERT_TRUE(p.isOk());
    size_t pos = 0;
    for (size_t done = 0; done < t.channels[0].indices.size(); done += rt::kBlockEntries) {
      const uint32_t m = uint32_t(std::min<size_t>(rt::kBlockEntries, t.channels[0].indices.size() - done));
      ASSERT_GT(m, 0u);
      const uint8_t* h = p->data() + pos;
      size_t bytes_of_block = 8 + rt::detail::fieldBytes(m, h[4]);
      for (int k = 0; k < 3; ++k) {
        (h[5 + k] & rt::kBlockDeltaFlag ? delta : plain)++;
        if ((h[5 + k] & rt::kBlockWidthMask) == 32) ++wide;
        bytes_of_block += rt::detail::fieldBytes(m, h[5 + k] & rt::kBlockWidthMask);
      }
      pos += bytes_of_block;
    }
    EXPECT_EQ(pos, p->size());
    // Values only: larger or equal, decodes the same.
    auto v = encodeBlockChannel(t.channels[0], BlockEncodeOptions{false});
    ASSERT_TRUE(v.isOk());
    EXPECT_GE(v->size(), p->size());
    Channel c;
    c.storage = Storage::kSparseQuantized;
    c.components = 3;
    ASSERT_TRUE(decodeBlockChannel({v->data(), v->size()}, uint32_t(t.channels[0].indices.size()), 5000, c).isOk());
    EXPECT_EQ(c.indices, t.channels[0].indices);
    EXPECT_EQ(c.quantized, t.channels[0].quantized);
  }
  EXPECT_GT(delta, 0u);
  EXPECT_GT(plain, 0u);
  EXPECT_GT(wide, 0u);
}

TEST(BlockLayout, WriterRefusesWhatTheLayoutCannotHold) {
  const TargetSet set = samples::sampleSets()[1].second;
  WriteOptions plain = blockOptions();
  plain.packed = false;
  auto r = writeTargetFile(set, plain);
  ASSERT_FALSE(r.isOk());
  EXPECT_EQ(r.status().code(), ErrorCode::kUsage);
  EXPECT_EQ(r.status().message(), "the block layout needs the packed layout");
  Mesh m;
  WriteOptions graph = blockOptions();
  graph.prediction_bases.push_back(&m);
  r = writeTargetFile(set, graph);
  ASSERT_FALSE(r.isOk());
  EXPECT_EQ(r.status().code(), ErrorCode::kUsage);
  EXPECT_EQ(r.status().message(), "the block layout stores no prediction graph (prediction bases given)");
}

// One payload of 140 entries (a full block of 128 and a partial one), then hand-made damage:
// each is rejected with its reason by the library and by the runtime.
TEST(BlockLayout, MalformedPayloadsAreRejectedWithTheirReason) {
  Channel c;
  c.storage = Storage::kSparseQuantized;
  c.components = 3;
  for (uint32_t i = 0; i < 140; ++i) {
    c.indices.push_back(10 + 2 * i);
    for (int k = 0; k < 3; ++k) c.quantized.push_back(int32_t(i * (k + 1)) - 30);
  }
  auto enc = encodeBlockChannel(c);
  ASSERT_TRUE(enc.isOk());
  const std::vector<uint8_t> good = *enc;
  auto decode = [](const std::vector<uint8_t>& p, uint32_t n, uint32_t vc) {
    Channel d;
    d.storage = Storage::kSparseQuantized;
    d.components = 3;
    Status s = decodeBlockChannel({p.data(), p.size()}, n, vc, d);
    std::vector<uint32_t> idx(n);
    std::vector<uint32_t> val(size_t(n) * 3);
    const char* rt_err = rt::decodeBlockPayload(p.data(), p.size(), 3, n, vc, idx.data(), val.data());
    EXPECT_EQ(s.isOk(), rt_err == nullptr);
    if (!s.isOk()) {
      EXPECT_EQ(s.code(), ErrorCode::kInvalidInput);
      EXPECT_EQ(s.message(), rt_err);
    } else {
      EXPECT_EQ(d.indices, idx);
    }
    return s.isOk() ? std::string() : s.message();
  };
  EXPECT_EQ(decode(good, 140, 400), "");
  // Block 0 header: first index at 0..3, index width at 4, value widths at 5..7.
  std::vector<uint8_t> p = good;
  p.pop_back();
  EXPECT_EQ(decode(p, 140, 400), "block payload is truncated (block fields)");
  p = good;
  p.push_back(0);
  EXPECT_EQ(decode(p, 140, 400), "block payload has bytes after its last block");
  p = good;
  p[4] = 27;
  EXPECT_EQ(decode(p, 140, 400), "block index width is above 26 bits");
  p = good;
  p[5] = 33;
  EXPECT_EQ(decode(p, 140, 400), "block value width byte is not a width of 0..32 bits with the delta flag");
  p = good;
  p[6] |= 0x40;
  EXPECT_EQ(decode(p, 140, 400), "block value width byte is not a width of 0..32 bits with the delta flag");
  EXPECT_EQ(decode(good, 140, 200), "block index is not below the vertex count");
  EXPECT_EQ(decode(good, 140, 10), "block first index is not above the previous block's last and below the vertex count");
  // Offsets of block 0 (idx = 10 + 2e, so o(e) = e, width 7; entry 0 is bits 0..6 of lane 0's
  // first word, at byte 8): make the first entry's offset larger than the second's.
  ASSERT_EQ(good[4], 7);
  ASSERT_EQ(good[8], 0);
  p = good;
  p[8] = 5;  // o(0) = 5 > o(1) = 1
  EXPECT_EQ(decode(p, 140, 400), "block index offsets decrease");
  // Block 1 starts at or below block 0's last index.
  p = good;
  size_t at = 8 + 7 * 16;
  for (int k = 0; k < 3; ++k) at += (good[5 + k] & rt::kBlockWidthMask) * 16;
  const uint32_t first1 = uint32_t(good[at]) | uint32_t(good[at + 1]) << 8;
  EXPECT_EQ(first1, 10u + 2 * 128);
  p[at] = uint8_t((10 + 2 * 127) & 0xff);  // block 0 ends at 264
  EXPECT_EQ(decode(p, 140, 400), "block first index is not above the previous block's last and below the vertex count");
  p = good;
  p.resize(at + 3);
  EXPECT_EQ(decode(p, 140, 400), "block payload is truncated (block header)");
  // The container's expansion rule still holds for block payloads.
  Channel d;
  d.storage = Storage::kSparseQuantized;
  d.components = 3;
  Status s = decodeBlockChannel({good.data(), 2}, 140, 400, d);
  EXPECT_EQ(s.code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(s.message(), "block payload of 2 bytes cannot hold 140 entries");
}

// The golden 3.0 file: the writer reproduces it byte for byte from its plain source, and both
// readers decode it to exactly the plain golden's targets.
TEST(BlockLayout, GoldenFileDecodesExactly) {
  const std::string dir = std::string(MORPHPACK_TESTDATA) + "/golden/";
  const std::vector<uint8_t> golden = readBytes(dir + "face.quantize.v3.mtp");
  const std::vector<uint8_t> plain = readBytes(dir + "face.quantize.v1.mtf");
  ASSERT_FALSE(golden.empty());
  ASSERT_FALSE(plain.empty());
  auto source = readTargetFile(plain.data(), plain.size());
  ASSERT_TRUE(source.isOk()) << source.status().message();
  auto written = writeTargetFile(*source, blockOptions());
  ASSERT_TRUE(written.isOk()) << written.status().message();
  EXPECT_TRUE(*written == golden) << "the block writer no longer writes testdata/golden/face.quantize.v3.mtp";
  TargetFileInfo info;
  auto decoded = readTargetFile(golden.data(), golden.size(), &info);
  ASSERT_TRUE(decoded.isOk()) << decoded.status().message();
  EXPECT_EQ(info.version_major, 3);
  EXPECT_EQ(info.sections.size(), 2 + source->targets.size());
  EXPECT_EQ(fuzzcheck::targetSetDifference(*source, *decoded), "");
  expectRuntimeAgrees(golden, *decoded);
}

// Mutations inside the payloads with every checksum repaired, so that the block decoder, not
// the CRCs, must catch them: a clean kInvalidInput or a valid set, and the runtime agrees.
TEST(BlockLayout, MutatedPayloadsWithRepairedChecksums) {
  const TargetSet set = syntheticRig(3000, 4, 11);
  auto bytes = writeTargetFile(set, blockOptions());
  ASSERT_TRUE(bytes.isOk());
  TargetFileInfo info;
  ASSERT_TRUE(readTargetFile(bytes->data(), bytes->size(), &info).isOk());
  const size_t from = size_t(info.sections[2].offset);
  const MutationCounts n = sweepRepairedMutations(
      *bytes, 1500, [&](int) { return std::make_pair(from, bytes->size()); }, "block layout");
  std::printf("[ sweep    ] block layout payload mutations with repaired checksums: %zu rejected, %zu decoded "
              "to another valid set\n", n.rejected, n.accepted);
  EXPECT_GT(n.rejected, 100u);
}

// Only rANS payloads take the table area of the scratch (rt::kTableScratchWords words): a 3.0
// file and a plain file ask for none, a packed 1.0 file for all of it, and each decodes within
// exactly what it asks for.
TEST(BlockLayout, ScratchHasATableAreaOnlyForEntropyCodedPayloads) {
  const std::string dir = std::string(MORPHPACK_TESTDATA) + "/golden/";
  const size_t table_bytes = rt::kTableScratchWords * 4;
  for (const char* name : {"face.quantize.v3.mtp", "face.quantize.v1.mtf", "face.quantize.v1.mtp"}) {
    const std::vector<uint8_t> bytes = readBytes(dir + name);
    ASSERT_FALSE(bytes.empty()) << name;
    rt::TargetFile f;
    std::string error;
    ASSERT_TRUE(f.open(bytes.data(), bytes.size(), &error)) << name << ": " << error;
    const bool entropy = std::string(name) == "face.quantize.v1.mtp";
    if (entropy) {
      EXPECT_GT(f.scratchBytes(), table_bytes) << name;
    } else {
      EXPECT_LT(f.scratchBytes(), table_bytes / 8) << name;
    }
    std::vector<uint64_t> scratch((f.scratchBytes() + 7) / 8);
    const uint32_t vc = f.base(0).vertex_count;
    std::vector<float> weights(f.targetCount(), 0.5f), out(size_t(vc) * 3, 0.0f);
    EXPECT_TRUE(f.accumulate(0, rt::kPosition, weights.data(), out.data(), scratch.data(), f.scratchBytes(), &error))
        << name << ": " << error;
    EXPECT_FALSE(f.accumulate(0, rt::kPosition, weights.data(), out.data(), scratch.data(), f.scratchBytes() - 4, &error))
        << name;
  }
}
