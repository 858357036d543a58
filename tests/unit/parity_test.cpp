// Format 4.0: the parity bit of packed payloads (docs/format-packed.md, "The parity bit"). Exact
// round trips under every predictor (near the ends of the int32 range too), the encoder's rule
// (16 entries, one parity per entry), the file version it implies, the readers' rejections and
// the golden testdata/golden/face.quantize.v4.mtp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "../fuzz/check.h"
#include "face_testdata.h"
#include "morphpack/codec.h"
#include "morphpack/formats/file_io.h"
#include "morphpack/formats/mesh_io.h"
#include "morphpack/formats/target_file.h"
#include "morphpack/prediction_graph.h"
#include "morphpack/runtime.h"

using namespace morphpack;

namespace {

using testing_data::faceMesh;
using testing_data::readSet;

// Packed, without format 9.0's plain payloads: the files of format 4.0 these tests are about.
WriteOptions packed4() {
  WriteOptions wo;
  wo.packed = true;
  wo.plain_payloads = false;
  wo.compact_framing = false;
  return wo;
}
using testing_data::testdata;

// The mode byte of every CHAN payload, in file order.
std::vector<uint8_t> modes(const std::vector<uint8_t>& file) {
  TargetFileInfo info;
  readSet(file, &info);
  std::vector<uint8_t> m;
  for (const SectionInfo& s : info.sections)
    if (s.type == "CHAN") m.push_back(file[s.offset]);
  return m;
}

uint16_t majorOf(const std::vector<uint8_t>& file) { return uint16_t(file[4] | file[5] << 8); }

// A sparse-quantized channel of `nc` components over `n` of `vc` vertices whose every entry
// has one parity (random per entry), with the ends of the int32 range among the values.
Channel parityChannel(std::mt19937& rng, uint32_t vc, uint32_t n, uint32_t nc, const std::string& name) {
  Channel c;
  c.storage = Storage::kSparseQuantized;
  c.components = nc;
  c.step = 0.001f;
  if (!name.empty()) {
    c.semantic = Semantic::kCustom;
    c.name = name;
  }
  std::vector<uint32_t> all(vc);
  for (uint32_t i = 0; i < vc; ++i) all[i] = i;
  std::shuffle(all.begin(), all.end(), rng);
  all.resize(n);
  std::sort(all.begin(), all.end());
  c.indices = all;
  const int32_t extremes[4] = {std::numeric_limits<int32_t>::min(), std::numeric_limits<int32_t>::max(),
                               std::numeric_limits<int32_t>::min() + 1, std::numeric_limits<int32_t>::max() - 1};
  for (uint32_t e = 0; e < n; ++e) {
    const uint32_t parity = rng() & 1;
    for (uint32_t k = 0; k < nc; ++k) {
      uint32_t v = e % 5 == 0 ? uint32_t(extremes[rng() % 4]) : e % 5 == 1 ? uint32_t(rng()) : uint32_t(int32_t(rng() % 2001) - 1000);
      v = (v & ~1u) | parity;
      c.quantized.push_back(int32_t(v));
    }
  }
  return c;
}

// The face golden's parity rig (v4) plus two targets of wild parity channels of 3, 2 and 4
// components, the second predicted from the first (reference distance 3).
TargetSet parityRig(std::mt19937& rng) {
  TargetSet s = readSet(testdata("golden/face.quantize.v4.mtp"));
  const uint32_t vc = s.bases[0].vertex_count;
  for (const char* name : {"wild_a", "wild_b"}) {
    Target t;
    t.name = name;
    t.channels.push_back(parityChannel(rng, vc, 120, 3, ""));
    t.channels.push_back(parityChannel(rng, vc, 90, 2, "_PAIR"));
    t.channels.push_back(parityChannel(rng, vc, 60, 4, "_QUAD"));
    s.targets.push_back(t);
  }
  EXPECT_TRUE(validateTargetSet(s).isOk()) << validateTargetSet(s).message();
  return s;
}

void expectSameChannels(const TargetSet& a, const TargetSet& b, const std::string& what) {
  ASSERT_EQ(a.targets.size(), b.targets.size()) << what;
  for (size_t t = 0; t < a.targets.size(); ++t) {
    ASSERT_EQ(a.targets[t].channels.size(), b.targets[t].channels.size()) << what;
    for (size_t c = 0; c < a.targets[t].channels.size(); ++c) {
      EXPECT_EQ(a.targets[t].channels[c].indices, b.targets[t].channels[c].indices) << what << " " << t << "/" << c;
      EXPECT_EQ(a.targets[t].channels[c].quantized, b.targets[t].channels[c].quantized) << what << " " << t << "/" << c;
    }
  }
}

// The runtime decodes every channel of `file` to exactly the integers of `set` (decodeChannel,
// then decodeTargets of the positions, whose accumulate must equal the packed accumulate).
void expectRuntimeDecodes(const std::vector<uint8_t>& file, const TargetSet& set, const std::string& what) {
  rt::TargetFile f;
  std::string error;
  ASSERT_TRUE(f.open(file.data(), file.size(), &error)) << what << ": " << error;
  EXPECT_EQ(f.versionMajor(), 4u) << what;
  std::vector<uint64_t> scratch((f.scratchBytes() + 7) / 8);
  size_t o = 0;
  for (const Target& t : set.targets)
    for (const Channel& c : t.channels) {
      const size_t n = c.indices.size();
      std::vector<uint32_t> idx(n);
      std::vector<float> d(n * c.components);
      ASSERT_TRUE(f.decodeChannel(o, idx.data(), d.data(), scratch.data(), scratch.size() * 8, &error))
          << what << " channel " << o << ": " << error;
      EXPECT_EQ(idx, c.indices) << what << " channel " << o;
      for (size_t e = 0; e < n * c.components; ++e)
        ASSERT_EQ(d[e], float(c.quantized[e]) * c.step) << what << " channel " << o << " word " << e;
      ++o;
    }
  rt::SparseTargets sparse;
  ASSERT_TRUE(f.decodeTargets(0, rt::kPosition, &sparse, scratch.data(), scratch.size() * 8, &error)) << error;
  std::vector<float> w(set.targets.size(), 0.25f);
  const size_t vc = set.bases[0].vertex_count;
  std::vector<float> a(vc * 3, 0.0f), b(vc * 3, 0.0f);
  ASSERT_TRUE(f.accumulate(0, rt::kPosition, w.data(), a.data(), scratch.data(), scratch.size() * 8, &error)) << error;
  sparse.accumulate(w.data(), b.data());
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * 4)) << what;
}

}  // namespace

TEST(Parity, EveryPredictorRoundTripsExactlyIncludingTheEndsOfTheInt32Range) {
  std::mt19937 rng(4040);
  const Mesh mesh = faceMesh();
  const TargetSet s = parityRig(rng);
  Result<PredictionGraph> graph = buildPredictionGraph(mesh);
  ASSERT_TRUE(graph.isOk()) << graph.status().message();
  const std::vector<const PredictionGraph*> graphs = {&*graph};
  std::vector<uint64_t> without;
  Result<std::vector<std::vector<uint8_t>>> chosen = encodePackedChannels(s, 1, graphs, &without);
  ASSERT_TRUE(chosen.isOk()) << chosen.status().message();
  // Every channel is parity-coded but blink_L and blink_R (9 entries).
  for (size_t k = 0; k < chosen->size(); ++k)
    EXPECT_EQ(payloadUsesParity((*chosen)[k]), k != 3 && k != 4) << "channel " << k;
  // Channels under test and the distance of a reference of the same shape: smile_R (smile_L),
  // jawOpen (smile_R) and the three of wild_b (those of wild_a).
  const std::vector<std::pair<size_t, uint32_t>> tested = {{1, 1}, {2, 1}, {9, 3}, {10, 3}, {11, 3}};
  const int32_t scale[4] = {4096, -2048, 3001, 65536};
  size_t files = 0;
  for (const auto& [k, distance] : tested)
    for (uint32_t p = 0; p <= rt::kMaxPredictor; ++p)
      for (uint32_t d : {0u, distance}) {
        // d = 0 for the predictors without a reference distance, the reference's for 2, 3 and
        // 7, both for 5 (0: the channel's own mirror).
        if (rt::hasRefDistance(p) != (d != 0) && !(p == rt::kPredictMirrorResidual && d == 0)) continue;
        Result<std::vector<uint8_t>> forced = encodePackedChannelWith(s, graphs, k, p, d, scale);
        ASSERT_TRUE(forced.isOk()) << forced.status().message();
        ASSERT_EQ((*forced)[0], uint8_t(p | rt::kParityBit)) << "channel " << k << " predictor " << p;
        EncodedChannels enc;
        enc.payloads = *chosen;
        enc.bytes_without_graph = without;
        enc.payloads[k] = *forced;
        WriteOptions wo = packed4();
        wo.prediction_bases = {&mesh};
        wo.force_version2 = true;
        wo.encoded = &enc;
        Result<std::vector<uint8_t>> file = writeTargetFile(s, wo);
        ASSERT_TRUE(file.isOk()) << file.status().message();
        const std::string what = "channel " + std::to_string(k) + " predictor " + std::to_string(p) + " distance " +
                                 std::to_string(d);
        TargetFileInfo info;
        expectSameChannels(s, readSet(*file, &info), what);
        EXPECT_EQ(info.version_major, 4u) << what;
        EXPECT_EQ(info.sections[2].type, "GRPH") << what;
        expectRuntimeDecodes(*file, s, what);
        ++files;
      }
  EXPECT_EQ(files, tested.size() * 9);  // 0, 1, 2, 3, 4, 5 (self and reference), 6, 7
}

TEST(Parity, SixteenEntriesOfOneParityEachSwitchTheBitOnAndNothingElseDoes) {
  std::mt19937 rng(16);
  TargetSet base_set;
  BaseFingerprint b;
  b.vertex_count = 500;
  base_set.bases.push_back(b);
  auto fileOf = [&](const Channel& c) {
    TargetSet s = base_set;
    Target t;
    t.name = "t";
    t.channels.push_back(c);
    s.targets.push_back(t);
    EXPECT_TRUE(validateTargetSet(s).isOk()) << validateTargetSet(s).message();
    Result<std::vector<uint8_t>> f = writeTargetFile(s, packed4());
    EXPECT_TRUE(f.isOk()) << f.status().message();
    if (f.isOk()) expectSameChannels(s, readSet(*f), "entries " + std::to_string(c.indices.size()));
    return f.isOk() ? *f : std::vector<uint8_t>{};
  };
  for (uint32_t nc : {2u, 3u, 4u}) {
    const std::string name = nc == 3 ? "" : "_C";
    Channel c15 = parityChannel(rng, 500, kParityMinEntries - 1, nc, name);
    std::vector<uint8_t> f15 = fileOf(c15);
    EXPECT_EQ(modes(f15)[0] & rt::kParityBit, 0) << nc;
    EXPECT_EQ(majorOf(f15), 1u) << nc;
    Channel c16 = parityChannel(rng, 500, kParityMinEntries, nc, name);
    std::vector<uint8_t> f16 = fileOf(c16);
    EXPECT_EQ(modes(f16)[0] & rt::kParityBit, rt::kParityBit) << nc;
    EXPECT_EQ(majorOf(f16), 4u) << nc;
    EXPECT_EQ(f16[6] | f16[7] << 8, 0) << "minor version";
    // One entry of mixed parity among 200: never.
    Channel mixed = parityChannel(rng, 500, 200, nc, name);
    mixed.quantized[137 * nc + nc - 1] ^= 1;
    std::vector<uint8_t> fm = fileOf(mixed);
    EXPECT_EQ(modes(fm)[0] & rt::kParityBit, 0) << nc;
    EXPECT_EQ(majorOf(fm), 1u) << nc;
  }
  // One component, and float storage: never.
  Channel one = parityChannel(rng, 500, 200, 2, "_C");
  one.components = 1;
  one.quantized.resize(200);
  for (int32_t& q : one.quantized) q &= ~1;
  std::vector<uint8_t> f1 = fileOf(one);  // all even, one component
  EXPECT_EQ(modes(f1)[0] & rt::kParityBit, 0);
  EXPECT_EQ(majorOf(f1), 1u);
  Channel fl;
  fl.storage = Storage::kSparseFloat;
  fl.indices = parityChannel(rng, 500, 100, 3, "").indices;
  fl.values.assign(300, 2.0f);  // every float word of one parity
  std::vector<uint8_t> ff = fileOf(fl);
  EXPECT_EQ(modes(ff)[0] & rt::kParityBit, 0);
  EXPECT_EQ(majorOf(ff), 1u);
}

TEST(Parity, ReadersRejectTheBitOutsideFormat4AndWhereItDoesNotApply) {
  // A 1.0 and a 2.0 payload with bit 4 set: reserved bits of their version.
  for (const char* name : {"golden/face.quantize.v1.mtp", "golden/face.quantize.v2.mtp"}) {
    std::vector<uint8_t> f = testdata(name);
    TargetFileInfo info;
    readSet(f, &info);
    f[info.sections[info.channel_sections[0][0]].offset] |= rt::kParityBit;
    fuzzcheck::fixChecksums(f);
    Result<TargetSet> r = readTargetFile(f.data(), f.size());
    ASSERT_FALSE(r.isOk()) << name;
    EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput);
    EXPECT_EQ(r.status().message(), "target 'smile_L' channel position: packed payload header has reserved bits set");
    rt::TargetFile rf;
    std::string error;
    EXPECT_FALSE(rf.open(f.data(), f.size(), &error));
    EXPECT_EQ(error, "target 'smile_L' channel 0: packed payload header has reserved bits set");
  }
  // A 4.0 file: a position channel with parity, then a one-component and a float channel.
  std::mt19937 rng(5);
  TargetSet s;
  BaseFingerprint b;
  b.vertex_count = 300;
  s.bases.push_back(b);
  Target t;
  t.name = "t";
  t.channels.push_back(parityChannel(rng, 300, 40, 3, ""));
  Channel one = parityChannel(rng, 300, 40, 2, "_ONE");
  one.components = 1;
  one.quantized.resize(40);
  t.channels.push_back(one);
  Channel fl;
  fl.storage = Storage::kSparseFloat;
  fl.semantic = Semantic::kNormal;
  fl.indices = one.indices;
  fl.values.assign(120, 0.5f);
  t.channels.push_back(fl);
  s.targets.push_back(t);
  Result<std::vector<uint8_t>> file = writeTargetFile(s, packed4());
  ASSERT_TRUE(file.isOk()) << file.status().message();
  ASSERT_EQ(majorOf(*file), 4u);
  TargetFileInfo info;
  expectSameChannels(s, readSet(*file, &info), "4.0");
  struct Case {
    size_t channel;
    uint8_t bits;
    const char* library;
    const char* runtime;
  };
  for (const Case& c : {Case{1, rt::kParityBit, "target 't' channel custom:_ONE: parity bit on a channel of one component",
                             "target 't' channel 1: parity bit on a channel of one component"},
                        Case{2, rt::kParityBit, "target 't' channel normal: parity bit on a float channel",
                             "target 't' channel 2: parity bit on a float channel"},
                        Case{0, 0x20, "target 't' channel position: packed payload header has reserved bits set",
                             "target 't' channel 0: packed payload header has reserved bits set"}}) {
    std::vector<uint8_t> f = *file;
    f[info.sections[info.channel_sections[0][c.channel]].offset] |= c.bits;
    fuzzcheck::fixChecksums(f);
    Result<TargetSet> r = readTargetFile(f.data(), f.size());
    ASSERT_FALSE(r.isOk()) << c.library;
    EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput);
    EXPECT_EQ(r.status().message(), c.library);
    rt::TargetFile rf;
    std::string error;
    EXPECT_FALSE(rf.open(f.data(), f.size(), &error));
    EXPECT_EQ(error, c.runtime);
  }
  // The low-level header reader: the bit only in version 4's rules.
  const uint8_t payload[3] = {uint8_t(rt::kPredictPrevious | rt::kParityBit), 0, 0};
  rt::PayloadHeader h;
  EXPECT_STREQ(rt::readPayloadHeader(payload, 3, rt::kSparseQuantized, 3, &h, rt::kPayloadV2),
               "packed payload header has reserved bits set");
  EXPECT_EQ(rt::readPayloadHeader(payload, 3, rt::kSparseQuantized, 3, &h, rt::kPayloadV4), nullptr);
  EXPECT_TRUE(h.parity);
  EXPECT_EQ(h.predictor, uint32_t(rt::kPredictPrevious));
  EXPECT_STREQ(rt::readPayloadHeader(payload, 3, rt::kDenseFloat, 3, &h, rt::kPayloadV4), "parity bit on a float channel");
}

TEST(Parity, FileVersionIs4ExactlyWhenAPayloadUsesTheBitAndGraphsAreOptional) {
  const Mesh mesh = faceMesh();
  const std::vector<uint8_t> golden = testdata("golden/face.quantize.v4.mtp");
  TargetFileInfo info;
  const TargetSet s = readSet(golden, &info);
  EXPECT_EQ(info.version_major, 4u);
  EXPECT_EQ(info.version_minor, 0u);
  for (const SectionInfo& sec : info.sections) EXPECT_NE(sec.type, "GRPH");
  // With the base: the graph does not pay on this small rig, so the writer gives the file
  // without it (the golden) and says why; forced, 4.0 with the graph in section 2 (without
  // graph contexts, which would make it 6.0).
  WriteOptions wo;
  wo.packed = true;
  wo.prediction_bases = {&mesh};
  wo.graph_contexts = false;
  wo.shared_tables = false;
  wo.plain_payloads = false;
  wo.compact_framing = false;
  WriteReport report;
  wo.report = &report;
  Result<std::vector<uint8_t>> chosen = writeTargetFile(s, wo);
  ASSERT_TRUE(chosen.isOk()) << chosen.status().message();
  EXPECT_EQ(*chosen, golden);
  EXPECT_EQ(report.version_major, 4u);
  wo.force_version2 = true;
  WriteReport forced_report;
  wo.report = &forced_report;
  Result<std::vector<uint8_t>> with_graph = writeTargetFile(s, wo);
  ASSERT_TRUE(with_graph.isOk());
  EXPECT_EQ(report.reason, "format 4.0 without a prediction graph: the file with the graph (" +
                               std::to_string(with_graph->size()) + " bytes, graph included) is not smaller than "
                               "the file without (" + std::to_string(golden.size()) + " bytes)");
  EXPECT_EQ(forced_report.version_major, 4u);
  EXPECT_EQ(forced_report.reason, "format 4.0 with the prediction graph: forced (--force-v2)");
  TargetFileInfo ginfo;
  expectSameChannels(s, readSet(*with_graph, &ginfo), "4.0 with graph");
  EXPECT_EQ(ginfo.version_major, 4u);
  EXPECT_EQ(ginfo.sections[2].type, "GRPH");
  expectRuntimeDecodes(*with_graph, s, "4.0 with graph");
  // A 1.0 and a 2.0 file relabelled 4.0 read as the same targets: 4.0 is 2.0 plus the bit,
  // with GRPH optional.
  for (const char* name : {"golden/face.quantize.v1.mtp", "golden/face.quantize.v2.mtp"}) {
    std::vector<uint8_t> f = testdata(name);
    const TargetSet original = readSet(f);
    f[4] = 4;
    fuzzcheck::fixChecksums(f);
    expectSameChannels(original, readSet(f), name);
  }
  // A plain file cannot be 4.0.
  std::vector<uint8_t> plain = testdata("golden/face.quantize.v1.mtf");
  plain[4] = 4;
  fuzzcheck::fixChecksums(plain);
  Result<TargetSet> r = readTargetFile(plain.data(), plain.size());
  ASSERT_FALSE(r.isOk());
  EXPECT_EQ(r.status().message(), "a format 4.0 file must be packed");
  rt::TargetFile rf;
  std::string error;
  EXPECT_FALSE(rf.open(plain.data(), plain.size(), &error));
  EXPECT_EQ(error, "a format 4.0 file must be packed");
  // Nor 9.0, and the message names the file's version.
  plain[4] = 9;
  fuzzcheck::fixChecksums(plain);
  r = readTargetFile(plain.data(), plain.size());
  ASSERT_FALSE(r.isOk());
  EXPECT_EQ(r.status().message(), "a format 9.0 file must be packed");
  EXPECT_FALSE(rf.open(plain.data(), plain.size(), &error));
  EXPECT_EQ(error, "a format 9.0 file must be packed");
}

TEST(Parity, GoldenDecodesToTheLatticeRigAndRepacksByteForByte) {
  // testdata/golden/face.quantize.v4.mtp is morph-pack of face.quantize.v1.mtf moved onto the
  // parity lattice by scripts/make-parity-input.py (scripts/regen-packed-goldens.sh).
  const std::vector<uint8_t> golden = testdata("golden/face.quantize.v4.mtp");
  const TargetSet s = readSet(golden);
  const TargetSet cubic = readSet(testdata("golden/face.quantize.v1.mtf"));
  ASSERT_EQ(s.targets.size(), 6u);
  const std::vector<uint8_t> m = modes(golden);
  ASSERT_EQ(m.size(), 6u);
  for (size_t t = 0; t < 6; ++t) {
    const Channel& c = s.targets[t].channels[0];
    const Channel& q = cubic.targets[t].channels[0];
    EXPECT_EQ(c.indices, q.indices);
    EXPECT_EQ(c.step, q.step);
    EXPECT_GT(c.error_bound, q.error_bound) << t;
    size_t moved = 0;
    for (size_t e = 0; e < c.indices.size(); ++e) {
      for (uint32_t k = 0; k < 3; ++k) {
        EXPECT_EQ(c.quantized[e * 3 + k] & 1, c.quantized[e * 3] & 1) << t << " entry " << e;
        EXPECT_LE(std::abs(c.quantized[e * 3 + k] - q.quantized[e * 3 + k]), 1);
      }
      moved += !std::equal(&c.quantized[e * 3], &c.quantized[e * 3] + 3, &q.quantized[e * 3]);
    }
    EXPECT_GT(moved, 0u) << t;
    // The parity bit exactly on the channels of 16 or more entries (blink_L/R have 9).
    EXPECT_EQ((m[t] & rt::kParityBit) != 0, c.indices.size() >= kParityMinEntries) << t;
  }
  for (unsigned threads : {1u, 2u, 3u}) {
    WriteOptions wo = packed4();
    wo.threads = threads;
    Result<std::vector<uint8_t>> again = writeTargetFile(s, wo);
    ASSERT_TRUE(again.isOk());
    EXPECT_EQ(*again, golden) << "threads " << threads;
  }
  // The target-at-a-time encoder gives the same payloads.
  PackedChannelEncoder encoder(s.bases, {}, 2);
  for (const Target& t : s.targets) ASSERT_TRUE(encoder.add(t).isOk());
  Result<EncodedChannels> enc = encoder.finish();
  ASSERT_TRUE(enc.isOk());
  WriteOptions wo = packed4();
  wo.encoded = &*enc;
  Result<std::vector<uint8_t>> from_encoder = writeTargetFile(s, wo);
  ASSERT_TRUE(from_encoder.isOk());
  EXPECT_EQ(*from_encoder, golden);
  expectRuntimeDecodes(golden, s, "golden");
}

TEST(Parity, TheEncoderCostsTheHalvedResiduals) {
  // With a graph, the encoder estimates each channel's best payload without the graph
  // predictors from its token costs (the writer's 1.0-or-2.0 rule, and now 4.0 with or without
  // graphs, reads it). Those costs must be of the halved residuals the parity bit codes: the
  // full residuals cost about one more bit per component after the first (measured: the
  // estimates of smile_R, jawOpen and browUp 14, 31 and 12 bytes larger, above the payloads).
  // The estimate leaves out the 8 bytes of rANS states.
  const Mesh mesh = faceMesh();
  const TargetSet s = readSet(testdata("golden/face.quantize.v4.mtp"));
  Result<PredictionGraph> graph = buildPredictionGraph(mesh);
  ASSERT_TRUE(graph.isOk());
  std::vector<uint64_t> estimate;
  Result<std::vector<std::vector<uint8_t>>> with_graph = encodePackedChannels(s, 1, {&*graph}, &estimate);
  Result<std::vector<std::vector<uint8_t>>> plain = encodePackedChannels(s, 1);
  ASSERT_TRUE(with_graph.isOk() && plain.isOk());
  size_t estimated = 0;
  for (size_t k = 0; k < plain->size(); ++k) {
    ASSERT_EQ(payloadUsesParity((*plain)[k]), payloadUsesParity((*with_graph)[k])) << k;
    if (!rt::usesGraph((*with_graph)[k][0] & 0x0f)) {
      EXPECT_EQ(estimate[k], (*with_graph)[k].size()) << k;  // no graph predictor: the payload itself
      continue;
    }
    ++estimated;
    EXPECT_TRUE(payloadUsesParity((*plain)[k])) << k;
    EXPECT_LE(estimate[k], (*plain)[k].size()) << k;
    EXPECT_GE(estimate[k] + 12, (*plain)[k].size()) << k;
  }
  EXPECT_GE(estimated, 3u);  // smile_R, jawOpen and browUp choose graph predictors
}
