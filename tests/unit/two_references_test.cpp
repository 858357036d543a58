// Two references (format 8.0, predictor 8): a channel predicts from the neighbour mean plus the
// scaled neighbour-mean residuals of two earlier channels at the same vertex
// (docs/format-packed.md "Format 8.0: two references").
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "face_testdata.h"
#include "morphpack/codec.h"
#include "morphpack/formats/target_file.h"
#include "morphpack/runtime.h"
#include "mutation_sweep.h"

using namespace morphpack;

namespace {

using testing_data::expectSameChannels;
using testing_data::readSet;
using testing_data::runtimeDecode;
using testing_data::testdata;

Mesh flagMesh() {
  const std::string path = std::string(MORPHPACK_TESTDATA) + "/flag/base.obj";
  Result<Mesh> m = readMesh(path, testdata("flag/base.obj"));
  EXPECT_TRUE(m.isOk()) << m.status().message();
  return m.isOk() ? *m : Mesh{};
}

// The predictor of each payload of `file` (mode bits 0-3), in file order.
std::vector<uint32_t> predictors(const std::vector<uint8_t>& file) {
  TargetFileInfo info;
  readSet(file, &info);
  std::vector<uint32_t> p;
  for (const SectionInfo& s : info.sections)
    if (s.type == "CHAN") p.push_back(file[s.offset] & 0x0f);
  return p;
}

// The defaults with `mesh` as the prediction base, but for the compact framing (the files of
// format 8.0; 10.0 frames the same payloads anew).
WriteOptions packWithBase(const Mesh& mesh) {
  WriteOptions wo;
  wo.packed = true;
  wo.prediction_bases = {&mesh};
  wo.compact_framing = false;
  return wo;
}

}  // namespace

TEST(TwoReferences, GoldenFileDecodesExactlyAndRepacksByteForByte) {
  // testdata/golden/flag.quantize.v8.mtp is morph-pack flag.quantize.v1.mtf --base
  // testdata/flag/base.obj (scripts/regen-packed-goldens.sh): 8 frames of a travelling wave.
  const Mesh mesh = flagMesh();
  const std::vector<uint8_t> v8 = testdata("golden/flag.quantize.v8.mtp");
  const std::vector<uint8_t> plain = testdata("golden/flag.quantize.v1.mtf");
  ASSERT_FALSE(v8.empty());
  TargetFileInfo info;
  const TargetSet set = readSet(v8, &info);
  EXPECT_EQ(info.version_major, 8u);
  EXPECT_EQ(info.version_minor, 0u);
  ASSERT_GE(info.sections.size(), 3u);
  EXPECT_EQ(info.sections[2].type, "GRPH");
  // Frames 3 to 8 predict from the two frames before them; frame 1 has no earlier frame and
  // frame 2 one.
  const std::vector<uint32_t> p = predictors(v8);
  ASSERT_EQ(p.size(), 8u);
  EXPECT_NE(p[0], uint32_t(rt::kPredictTwoResiduals));
  EXPECT_NE(p[1], uint32_t(rt::kPredictTwoResiduals));
  EXPECT_GE(std::count(p.begin(), p.end(), uint32_t(rt::kPredictTwoResiduals)), 4);
  // The very integers of the plain golden.
  auto unpacked = writeTargetFile(set, WriteOptions{false});
  ASSERT_TRUE(unpacked.isOk());
  EXPECT_EQ(*unpacked, plain);
  // The writer gives the golden again, on any thread count, and says why.
  const TargetSet from_plain = readSet(plain);
  for (unsigned threads : {1u, 2u, 5u}) {
    WriteOptions wo = packWithBase(mesh);
    wo.threads = threads;
    WriteReport report;
    wo.report = &report;
    auto again = writeTargetFile(from_plain, wo);
    ASSERT_TRUE(again.isOk()) << again.status().message();
    EXPECT_EQ(*again, v8) << threads << " threads";
    EXPECT_EQ(report.version_major, 8u);
    EXPECT_EQ(report.reason.rfind("format 8.0 (two-reference predictor, shared tables)", 0), 0u) << report.reason;
  }
  // The defaults frame the same payloads compactly: the 10.0 golden, smaller, the same integers.
  {
    WriteOptions defaults = packWithBase(mesh);
    defaults.compact_framing = true;
    WriteReport report;
    defaults.report = &report;
    auto v10 = writeTargetFile(from_plain, defaults);
    ASSERT_TRUE(v10.isOk()) << v10.status().message();
    EXPECT_EQ(*v10, testdata("golden/flag.quantize.v10.mtp"));
    EXPECT_LT(v10->size(), v8.size());
    TargetFileInfo info10;
    expectSameChannels(readSet(*v10, &info10), set);
    EXPECT_EQ(info10.version_major, 10u);
    EXPECT_EQ(report.reason.rfind("format 10.0 (format 8.0 (two-reference predictor, shared tables) in the compact framing)", 0), 0u)
        << report.reason;
  }
  // Without predictor 8: the 7.0 file of the same targets, more than 1/64 larger.
  WriteOptions wo = packWithBase(mesh);
  wo.two_references = false;
  auto v7 = writeTargetFile(from_plain, wo);
  ASSERT_TRUE(v7.isOk());
  TargetFileInfo info7;
  expectSameChannels(readSet(*v7, &info7), set);
  EXPECT_EQ(info7.version_major, 7u);
  EXPECT_GT(v7->size() - v7->size() / 64, v8.size());
  const std::vector<uint32_t> p7 = predictors(*v7);
  EXPECT_EQ(std::count(p7.begin(), p7.end(), uint32_t(rt::kPredictTwoResiduals)), 0);
  // Without shared tables: 8.0 with no TABS section, the same targets.
  wo = packWithBase(mesh);
  wo.shared_tables = false;
  auto no_tabs = writeTargetFile(from_plain, wo);
  ASSERT_TRUE(no_tabs.isOk());
  TargetFileInfo info8;
  expectSameChannels(readSet(*no_tabs, &info8), set);
  EXPECT_EQ(info8.version_major, 8u);
  EXPECT_EQ(info8.sections[3].type, "CHAN");
}

TEST(TwoReferences, RuntimeDecodesTheGoldenAsTheLibraryDoes) {
  const std::vector<uint8_t> v8 = testdata("golden/flag.quantize.v8.mtp");
  const TargetSet set = readSet(v8);
  rt::TargetFile f;
  std::string err;
  ASSERT_TRUE(f.open(v8.data(), v8.size(), &err)) << err;
  EXPECT_EQ(f.versionMajor(), 8u);
  // Channel by channel (random access: each decodes the channels it reads, and theirs, first).
  const testing_data::Decoded d = runtimeDecode(v8);
  ASSERT_EQ(d.indices.size(), set.targets.size());
  for (size_t t = 0; t < set.targets.size(); ++t) {
    const Channel& c = set.targets[t].channels[0];
    EXPECT_EQ(d.indices[t], c.indices) << t;
    std::vector<float> deltas(c.quantized.size());
    for (size_t k = 0; k < deltas.size(); ++k) deltas[k] = float(c.quantized[k]) * c.step;
    EXPECT_EQ(d.deltas[t], deltas) << t;
  }
  std::vector<uint64_t> scratch((f.scratchBytes() + 7) / 8);
  // The last frame alone, in a fresh scratch: its references' references are decoded too.
  {
    const rt::ChannelInfo& ci = f.channel(7);
    std::vector<uint32_t> idx(ci.entries);
    std::vector<float> v(size_t(ci.entries) * ci.components);
    std::fill(scratch.begin(), scratch.end(), 0x5a5a5a5a5a5a5a5aull);
    ASSERT_TRUE(f.decodeChannel(7, idx.data(), v.data(), scratch.data(), scratch.size() * 8, &err)) << err;
    EXPECT_EQ(idx, d.indices[7]);
    EXPECT_EQ(v, d.deltas[7]);
  }
  // Every frame at once, and a blend of two frames whose references are not blended.
  rt::SparseTargets all;
  ASSERT_TRUE(f.decodeTargets(0, rt::kPosition, &all, scratch.data(), scratch.size() * 8, &err)) << err;
  ASSERT_EQ(all.channels.size(), 8u);
  for (size_t t = 0; t < 8; ++t) {
    const rt::SparseTargets::Channel& sc = all.channels[t];
    EXPECT_EQ(std::vector<uint32_t>(all.indices.begin() + sc.first, all.indices.begin() + sc.first + sc.entries),
              d.indices[t])
        << t;
  }
  const uint32_t vc = f.base(0).vertex_count;
  std::vector<float> weights(8, 0.0f);
  weights[4] = 0.5f;
  weights[7] = 1.0f;
  std::vector<float> blended(size_t(vc) * 3, 0.0f), expected(size_t(vc) * 3, 0.0f);
  ASSERT_TRUE(f.accumulate(0, rt::kPosition, weights.data(), blended.data(), scratch.data(), scratch.size() * 8, &err))
      << err;
  all.accumulate(weights.data(), expected.data());
  EXPECT_EQ(blended, expected);
}

TEST(TwoReferences, PayloadHeaderRules) {
  // mode 8, ref_distance 1, scales (3 components), ref_distance2, scales, empty streams.
  const std::vector<uint8_t> p8 = {8, 1, 2, 4, 6, 2, 1, 3, 5, 0, 0};
  rt::PayloadHeader h;
  ASSERT_EQ(rt::readPayloadHeader(p8.data(), p8.size(), rt::kSparseQuantized, 3, &h, rt::kPayloadV8), nullptr);
  EXPECT_EQ(h.predictor, uint32_t(rt::kPredictTwoResiduals));
  EXPECT_EQ(h.ref_distance, 1u);
  EXPECT_EQ(h.ref_distance2, 2u);
  EXPECT_EQ(h.scale[0], 1);
  EXPECT_EQ(h.scale[1], 2);
  EXPECT_EQ(h.scale[2], 3);
  EXPECT_EQ(h.scale2[0], -1);
  EXPECT_EQ(h.scale2[1], -2);
  EXPECT_EQ(h.scale2[2], -3);
  // Before format 8.0 there is no predictor 8.
  for (rt::PayloadVersion v : {rt::kPayloadV2, rt::kPayloadV4, rt::kPayloadV6, rt::kPayloadV7})
    EXPECT_STREQ(rt::readPayloadHeader(p8.data(), p8.size(), rt::kSparseQuantized, 3, &h, v),
                 "packed payload has an unknown predictor");
  // Nor predictor 9 in 8.0.
  std::vector<uint8_t> bad = p8;
  bad[0] = 9;
  EXPECT_STREQ(rt::readPayloadHeader(bad.data(), bad.size(), rt::kSparseQuantized, 3, &h, rt::kPayloadV8),
               "packed payload has an unknown predictor");
  // The second reference is another earlier channel.
  for (uint8_t d2 : {0, 1}) {
    bad = p8;
    bad[5] = d2;
    EXPECT_STREQ(rt::readPayloadHeader(bad.data(), bad.size(), rt::kSparseQuantized, 3, &h, rt::kPayloadV8),
                 "packed payload has a malformed second reference distance")
        << int(d2);
  }
  bad = p8;
  bad[6] = 0xff;
  bad[7] = 0xff;
  bad[8] = 0x7f;  // zigzag 2^21 - 1: a scale out of range
  EXPECT_STREQ(rt::readPayloadHeader(bad.data(), bad.size(), rt::kSparseQuantized, 3, &h, rt::kPayloadV8),
               "packed payload reference scale is out of range");
  // Truncated in the second reference's fields.
  for (size_t n = 5; n < 9; ++n)
    EXPECT_NE(rt::readPayloadHeader(p8.data(), n, rt::kSparseQuantized, 3, &h, rt::kPayloadV8), nullptr) << n;
  // Graph predictors only on quantized channels.
  EXPECT_STREQ(rt::readPayloadHeader(p8.data(), p8.size(), rt::kSparseFloat, 3, &h, rt::kPayloadV8),
               "reference predictor on a float channel");
}

TEST(TwoReferences, ReadersRejectWhatTheFormatForbids) {
  const std::vector<uint8_t> v8 = testdata("golden/flag.quantize.v8.mtp");
  // Relabelled 7.0, its predictor 8 payloads are unknown to that version's rules.
  std::vector<uint8_t> as7 = v8;
  as7[4] = 7;
  fuzzcheck::fixChecksums(as7);
  Result<TargetSet> r = readTargetFile(as7.data(), as7.size());
  ASSERT_FALSE(r.isOk());
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput);
  EXPECT_NE(r.status().message().find("packed payload has an unknown predictor"), std::string::npos)
      << r.status().message();
  rt::TargetFile f;
  std::string err;
  EXPECT_FALSE(f.open(as7.data(), as7.size(), &err));
  EXPECT_NE(err.find("packed payload has an unknown predictor"), std::string::npos) << err;
  // A second reference past the first channel.
  TargetFileInfo info;
  readSet(v8, &info);
  std::vector<uint8_t> far = v8;
  for (const SectionInfo& s : info.sections)
    if (s.type == "CHAN" && (far[s.offset] & 0x0f) == rt::kPredictTwoResiduals) {
      // mode, ref_distance (1 byte), 3 scales, then ref_distance2: made 100.
      size_t q = s.offset + 2;
      for (int k = 0; k < 3; ++k)
        while (far[q++] & 0x80) {
        }
      far[q] = 100;
      break;
    }
  fuzzcheck::fixChecksums(far);
  r = readTargetFile(far.data(), far.size());
  ASSERT_FALSE(r.isOk());
  EXPECT_NE(r.status().message().find("second reference channel is missing"), std::string::npos)
      << r.status().message();
  EXPECT_FALSE(f.open(far.data(), far.size(), &err));
  EXPECT_NE(err.find("second reference channel is missing"), std::string::npos) << err;
}

TEST(TwoReferences, MutatedPayloadsWithRepairedChecksums) {
  // Damage in the payload heads (mode byte, both references and their scales) and bodies, with
  // every checksum repaired: each reader rejects it cleanly or decodes another valid set.
  const std::vector<uint8_t> v8 = testdata("golden/flag.quantize.v8.mtp");
  TargetFileInfo info;
  readSet(v8, &info);
  std::vector<std::pair<size_t, size_t>> ranges;
  for (const SectionInfo& s : info.sections)
    if (s.type == "CHAN") {
      ranges.emplace_back(s.offset, s.offset + std::min<size_t>(16, s.size));
      ranges.emplace_back(s.offset, s.offset + s.size);
    }
  MutationCounts n = sweepRepairedMutations(
      v8, 2000, [&](int i) { return ranges[size_t(i) % ranges.size()]; }, "flag.quantize.v8.mtp");
  EXPECT_GT(n.rejected, 1000u);
}
