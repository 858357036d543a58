// Plain payloads (format 9.0, mode bit 7): a channel of a few entries stored without tables or
// rANS states, every gap and residual an Elias gamma code (docs/format-packed.md "Format 9.0:
// plain payloads").
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "face_testdata.h"
#include "morphpack/codec.h"
#include "morphpack/formats/target_file.h"
#include "morphpack/runtime.h"
#include "mutation_sweep.h"
#include "plain_payload_testdata.h"

using namespace morphpack;

namespace {

using testing_data::decodeOne;
using testing_data::expectSameChannels;
using testing_data::faceMesh;
using testing_data::oneTargetSet;
using testing_data::payloadsOf;
using testing_data::quantizedChannel;
using testing_data::readSet;
using testing_data::runtimeDecode;
using testing_data::testdata;

// The writer's defaults but the compact framing: the files of format 9.0 (10.0 frames the same
// payloads anew: compact_framing_test.cpp).
WriteOptions packPlain() {
  WriteOptions wo;
  wo.packed = true;
  EXPECT_TRUE(wo.plain_payloads);  // the default
  wo.compact_framing = false;
  return wo;
}

}  // namespace

TEST(PlainPayloads, OneEntryIsFiveBytesAsTheSpecSpellsThem) {
  // Entry at vertex 2, (-45, 45, 0): predictor 0 (predictor 1 costs the same for one entry, and
  // the tie goes to 0). Gamma codes, least significant bit first: gap 2 -> 3 = 011; zigzag(-45)
  // = 89 -> 90 = 000000 1 010110 (the 6 low bits of 90, 26, low bit first); zigzag(45) = 90 ->
  // 91 = 000000 1 110110; 0 -> 1 = 1. 30 bits: 0x06 0x6a 0xc0 0x2d, after the mode byte.
  const Channel c = quantizedChannel({2}, {-45, 45, 0});
  const std::vector<uint8_t> p = encodePlainPayload(c, 3);
  EXPECT_EQ(p, (std::vector<uint8_t>{0x80, 0x06, 0x6a, 0xc0, 0x2d}));
  EXPECT_TRUE(payloadUsesPlainCoding(p));
  EXPECT_FALSE(payloadUsesParity(p));
  std::vector<uint32_t> idx, val;
  ASSERT_EQ(decodeOne(p, rt::kSparseQuantized, 3, 1, 3, &idx, &val), nullptr);
  EXPECT_EQ(idx, std::vector<uint32_t>{2});
  EXPECT_EQ(val, (std::vector<uint32_t>{uint32_t(-45), 45, 0}));
  // The entropy-coded payload of the same channel takes 30 bytes.
  auto coded = encodePackedChannels(oneTargetSet(3, {c}));
  ASSERT_TRUE(coded.isOk());
  EXPECT_EQ((*coded)[0].size(), 30u);
  // No entries: the mode byte alone, against 3 bytes entropy-coded; it decodes to no entries.
  const Channel empty = quantizedChannel({}, {});
  const std::vector<uint8_t> e = encodePlainPayload(empty, 3);
  EXPECT_EQ(e, std::vector<uint8_t>{0x80});
  ASSERT_EQ(decodeOne(e, rt::kSparseQuantized, 3, 0, 3, &idx, &val), nullptr);
  EXPECT_TRUE(idx.empty());
  EXPECT_TRUE(val.empty());
  auto coded_empty = encodePackedChannels(oneTargetSet(3, {empty}));
  ASSERT_TRUE(coded_empty.isOk());
  EXPECT_EQ((*coded_empty)[0].size(), 3u);
  WriteOptions wo;
  wo.packed = true;
  auto file = writeTargetFile(oneTargetSet(3, {empty}), wo);
  ASSERT_TRUE(file.isOk()) << file.status().message();
  EXPECT_EQ(payloadsOf(*file), std::vector<std::vector<uint8_t>>{e});
}

TEST(PlainPayloads, PredictorOneWhereEntriesRepeat) {
  // 12 equal entries: zero residuals after the first under predictor 1.
  std::vector<uint32_t> idx;
  std::vector<int32_t> q;
  for (uint32_t i = 0; i < 12; ++i) {
    idx.push_back(2 * i);
    q.insert(q.end(), {43, 0, -7});
  }
  const Channel c = quantizedChannel(idx, q);
  const std::vector<uint8_t> p = encodePlainPayload(c, 24);
  ASSERT_FALSE(p.empty());
  EXPECT_EQ(p[0], rt::kPlainBit | rt::kPredictPrevious);
  std::vector<uint32_t> di, dv;
  ASSERT_EQ(decodeOne(p, rt::kSparseQuantized, 3, 12, 24, &di, &dv), nullptr);
  EXPECT_EQ(di, idx);
  EXPECT_EQ(std::vector<int32_t>(dv.begin(), dv.end()), q);
}

TEST(PlainPayloads, EveryStorageAndTheEndsOfTheRangesRoundTrip) {
  const int32_t lo = std::numeric_limits<int32_t>::min(), hi = std::numeric_limits<int32_t>::max();
  Channel qc = quantizedChannel({0, 1, 4}, {lo, hi, -1, hi, lo, 0, 0, 1, lo});
  qc.step = 1e-6f;
  qc.error_bound = 1e-6;
  Channel sf;
  sf.semantic = Semantic::kNormal;
  sf.storage = Storage::kSparseFloat;
  sf.indices = {3};
  sf.values = {-0.0f, std::numeric_limits<float>::denorm_min(), -3.4e38f};
  Channel df;
  df.semantic = Semantic::kTangent;
  df.storage = Storage::kDenseFloat;
  df.values = {0.5f, -0.5f, 0.0f, 1e-30f, 2.0f, -2.0f, 0.0f, 0.0f, 0.0f, 7.0f, -0.0f, 0.25f, 1.0f, 1.0f, 1.0f};
  const TargetSet set = oneTargetSet(5, {qc, sf, df});
  ASSERT_TRUE(validateTargetSet(set).isOk()) << validateTargetSet(set).message();
  WriteReport report;
  WriteOptions wo = packPlain();
  wo.report = &report;
  auto file = writeTargetFile(set, wo);
  ASSERT_TRUE(file.isOk()) << file.status().message();
  EXPECT_EQ(report.version_major, 9u);
  EXPECT_EQ(report.reason, "format 9.0: 3 channels smaller as plain payloads (no tables, no entropy-coded stream)");
  for (const std::vector<uint8_t>& p : payloadsOf(*file)) EXPECT_TRUE(payloadUsesPlainCoding(p));
  TargetFileInfo info;
  const TargetSet back = readSet(*file, &info);
  EXPECT_EQ(info.version_major, 9u);
  ASSERT_EQ(info.sections.size(), 5u);  // BASE, TGTS and the CHANs: no GRPH, no TABS
  EXPECT_EQ(info.sections[2].type, "CHAN");
  // Bit for bit: the float storages' words are their float32 bit patterns.
  auto a = writeTargetFile(set, {});
  auto b = writeTargetFile(back, {});
  ASSERT_TRUE(a.isOk() && b.isOk());
  EXPECT_EQ(*a, *b);
  // The runtime gives the same deltas.
  const testing_data::Decoded d = runtimeDecode(*file);
  ASSERT_EQ(d.deltas.size(), 3u);
  EXPECT_EQ(d.indices[0], qc.indices);
  EXPECT_EQ(std::memcmp(d.deltas[1].data(), sf.values.data(), 12), 0);
  EXPECT_EQ(std::memcmp(d.deltas[2].data(), df.values.data(), 60), 0);
  for (size_t k = 0; k < qc.quantized.size(); ++k) EXPECT_EQ(d.deltas[0][k], float(qc.quantized[k]) * qc.step) << k;
  // Off: the same set packs as it did before format 9.0.
  WriteOptions plain_off;
  plain_off.packed = true;
  plain_off.plain_payloads = false;
  plain_off.compact_framing = false;
  auto old = writeTargetFile(set, plain_off);
  ASSERT_TRUE(old.isOk());
  EXPECT_EQ(readSet(*old, &info).targets.size(), 1u);
  EXPECT_EQ(info.version_major, 1u);
}

TEST(PlainPayloads, GoldenFilesDecodeExactlyAndRepackByteForByte) {
  // testdata/golden/face.{quantize,threshold,diff}.v9.mtp are morph-pack of the plain goldens
  // beside them (scripts/regen-packed-goldens.sh): 9.0 files without GRPH. The quantized
  // rig's small channels are plain payloads; the float channels of the thresholded and float
  // rigs share tables (TABS at section 2, without a graph).
  for (const std::string name : {"quantize", "threshold", "diff"}) {
    const std::vector<uint8_t> v9 = testdata("golden/face." + name + ".v9.mtp");
    const std::vector<uint8_t> plain = testdata("golden/face." + name + ".v1.mtf");
    const std::vector<uint8_t> v1 = testdata("golden/face." + name + ".v1.mtp");
    ASSERT_FALSE(v9.empty());
    TargetFileInfo info;
    const TargetSet set = readSet(v9, &info);
    EXPECT_EQ(info.version_major, 9u) << name;
    EXPECT_EQ(info.sections[2].type, name == "quantize" ? "CHAN" : "TABS") << name;
    for (const SectionInfo& sec : info.sections) EXPECT_NE(sec.type, "GRPH") << name;
    auto unpacked = writeTargetFile(set, WriteOptions{false});
    ASSERT_TRUE(unpacked.isOk());
    EXPECT_EQ(*unpacked, plain) << name;
    size_t n_plain = 0, n_shared = 0;
    for (const std::vector<uint8_t>& p : payloadsOf(v9)) {
      n_plain += payloadUsesPlainCoding(p);
      n_shared += payloadUsesSharedTables(p);
    }
    EXPECT_EQ(n_plain, name == "quantize" ? 5u : 0u) << name;
    EXPECT_EQ(n_shared, name == "quantize" ? 0u : 6u) << name;
    const TargetSet from_plain = readSet(plain);
    for (unsigned threads : {1u, 3u}) {
      WriteOptions wo = packPlain();
      wo.threads = threads;
      auto again = writeTargetFile(from_plain, wo);
      ASSERT_TRUE(again.isOk()) << again.status().message();
      EXPECT_EQ(*again, v9) << name << " " << threads << " threads";
    }
    // Smaller than the 1.0 golden of the same integers, which the writer gives without them.
    EXPECT_LT(v9.size(), v1.size()) << name;
    WriteOptions wo;
    wo.packed = true;
    wo.plain_payloads = false;
    wo.compact_framing = false;
    auto old = writeTargetFile(from_plain, wo);
    ASSERT_TRUE(old.isOk());
    EXPECT_EQ(*old, v1) << name;
    // The runtime decodes it as the 1.0 file.
    const testing_data::Decoded d9 = runtimeDecode(v9), d1 = runtimeDecode(v1);
    EXPECT_EQ(d9.indices, d1.indices) << name;
    EXPECT_EQ(d9.deltas, d1.deltas) << name;
  }
}

TEST(PlainPayloads, WithAPredictionGraphTheFileKeepsItsGraph) {
  // The face rig with its stored graph and no shared tables, forced to keep the graph: the
  // channels that the graph predictors do not make smaller than their plain payloads take those,
  // in a 9.0 file whose section 2 is GRPH.
  const Mesh mesh = faceMesh();
  const TargetSet set = readSet(testdata("golden/face.quantize.v1.mtf"));
  WriteOptions wo = packPlain();
  wo.prediction_bases = {&mesh};
  wo.shared_tables = false;
  wo.force_version2 = true;
  WriteReport report;
  wo.report = &report;
  auto file = writeTargetFile(set, wo);
  ASSERT_TRUE(file.isOk()) << file.status().message();
  TargetFileInfo info;
  expectSameChannels(readSet(*file, &info), set);
  EXPECT_EQ(info.version_major, 9u);
  EXPECT_EQ(info.sections[2].type, "GRPH");
  EXPECT_EQ(report.version_major, 9u);
  EXPECT_EQ(report.reason.rfind("format 9.0 (", 0), 0u) << report.reason;
  size_t n_plain = 0, n_graph = 0;
  for (const std::vector<uint8_t>& p : payloadsOf(*file)) {
    n_plain += payloadUsesPlainCoding(p);
    n_graph += !payloadUsesPlainCoding(p) && rt::usesGraph(p[0] & 0x0f);
  }
  EXPECT_GE(n_plain, 1u);
  EXPECT_GE(n_graph, 1u);
  const testing_data::Decoded d = runtimeDecode(*file);
  const testing_data::Decoded d1 = runtimeDecode(testdata("golden/face.quantize.v1.mtp"));
  EXPECT_EQ(d.indices, d1.indices);
  EXPECT_EQ(d.deltas, d1.deltas);
}

TEST(PlainPayloads, EarlierFilesRelabelledNineAreTheSameFiles) {
  // docs/format.md "Versioning": a 1.0 file, a 4.0 file without GRPH, and 5.0 to 8.0 files
  // (GRPH records with kind bytes, TABS optional) read as 9.0 files of the same targets.
  for (const std::string name : {"face.quantize.v1.mtp", "face.quantize.v4.mtp", "face.quantize.v6.mtp",
                                 "face.diff.v7.mtp", "flag.quantize.v8.mtp"}) {
    const std::vector<uint8_t> file = testdata("golden/" + name);
    std::vector<uint8_t> as9 = file;
    as9[4] = 9;
    as9[5] = 0;
    fuzzcheck::fixChecksums(as9);
    TargetFileInfo info;
    const TargetSet a = readSet(file), b = readSet(as9, &info);
    EXPECT_EQ(info.version_major, 9u) << name;
    auto wa = writeTargetFile(a, {});
    auto wb = writeTargetFile(b, {});
    ASSERT_TRUE(wa.isOk() && wb.isOk()) << name;
    EXPECT_EQ(*wa, *wb) << name;
    const testing_data::Decoded da = runtimeDecode(file), db = runtimeDecode(as9);
    EXPECT_EQ(da.deltas, db.deltas) << name;
  }
}

TEST(PlainPayloads, PayloadHeaderRules) {
  // Plain, predictor 0: the raw bit stream is the rest of the payload (no stream sizes).
  const std::vector<uint8_t> p = {0x80, 0x06, 0x6a, 0xc0, 0x2d};
  rt::PayloadHeader h;
  ASSERT_EQ(rt::readPayloadHeader(p.data(), p.size(), rt::kSparseQuantized, 3, &h, rt::kPayloadV9), nullptr);
  EXPECT_TRUE(h.plain);
  EXPECT_EQ(h.predictor, 0u);
  EXPECT_EQ(h.rans_size, 0u);
  EXPECT_EQ(h.raw, p.data() + 1);
  EXPECT_EQ(h.raw_size, 4u);
  // Before format 9.0 bit 7 is reserved.
  for (rt::PayloadVersion v : {rt::kPayloadV1, rt::kPayloadV2, rt::kPayloadV4, rt::kPayloadV6, rt::kPayloadV7,
                               rt::kPayloadV8})
    EXPECT_STREQ(rt::readPayloadHeader(p.data(), p.size(), rt::kSparseQuantized, 3, &h, v),
                 "packed payload header has reserved bits set")
        << int(v);
  // Only with predictors 0 and 1, and none of the other bits.
  std::vector<uint8_t> bad = {0x82, 1, 0, 0, 0, 0, 0, 0};
  EXPECT_STREQ(rt::readPayloadHeader(bad.data(), bad.size(), rt::kSparseQuantized, 3, &h, rt::kPayloadV9),
               "plain-coding bit on a payload with a predictor other than 0 or 1");
  for (uint8_t bit : {rt::kParityBit, rt::kSharedTableBit}) {
    bad = p;
    bad[0] |= bit;
    EXPECT_STREQ(rt::readPayloadHeader(bad.data(), bad.size(), rt::kSparseQuantized, 3, &h, rt::kPayloadV9),
                 "plain-coding bit with the parity, graph-context or shared-table bit")
        << int(bit);
  }
  // An empty channel's plain payload is the mode byte alone.
  std::vector<uint32_t> idx, val;
  EXPECT_EQ(decodeOne({0x80}, rt::kSparseQuantized, 3, 0, 3, &idx, &val), nullptr);
  EXPECT_STREQ(decodeOne({0x80, 0x00}, rt::kSparseQuantized, 3, 0, 3, &idx, &val),
               "packed payload of an empty channel has streams");
}

TEST(PlainPayloads, MalformedCodesAreRejected) {
  std::vector<uint32_t> idx, val;
  const std::vector<uint8_t> good = {0x80, 0x06, 0x6a, 0xc0, 0x2d};
  // A byte more (zero: padding is not allowed, the stream runs to the end) or less.
  std::vector<uint8_t> p = {0x80, 0x06, 0x6a, 0xc0, 0x2d, 0x00};
  EXPECT_STREQ(decodeOne(p, rt::kSparseQuantized, 3, 1, 3, &idx, &val),
               "raw bit stream length does not match its contents");
  p = {0x80, 0x06, 0x6a, 0xc0};
  EXPECT_STREQ(decodeOne(p, rt::kSparseQuantized, 3, 1, 3, &idx, &val), "plain payload has a malformed value code");
  // A set bit after the last code.
  p = good;
  p[4] |= 0x40;
  EXPECT_STREQ(decodeOne(p, rt::kSparseQuantized, 3, 1, 3, &idx, &val), "raw bit stream padding is not zero");
  // An index past the vertex count.
  EXPECT_STREQ(decodeOne(good, rt::kSparseQuantized, 3, 1, 2, &idx, &val), "index gap runs past the vertex count");
  // 33 leading zeros, and a code of 2^32 + 1 (32 zeros, a one, then low bits 0...01): no
  // value of 32 bits.
  p = {0x80, 0x00, 0x00, 0x00, 0x00, 0x02};
  EXPECT_STREQ(decodeOne(p, rt::kSparseQuantized, 1, 1, 3, &idx, &val), "plain payload has a malformed value code");
  p = {0x80, 0x00, 0x00, 0x00, 0x00, 0x03, 0x00, 0x00, 0x00, 0x00};
  EXPECT_STREQ(decodeOne(p, rt::kSparseQuantized, 1, 1, 3, &idx, &val), "plain payload has a malformed value code");
  // The largest value, 2^32 - 1 (code 2^32: 32 zeros, a one, 32 zero bits), is a gap of 2^32 - 1.
  p[5] = 0x01;
  EXPECT_STREQ(decodeOne(p, rt::kSparseQuantized, 1, 1, 3, &idx, &val), "index gap runs past the vertex count");
}

TEST(PlainPayloads, MutatedPayloadsWithRepairedChecksums) {
  // The 9.0 golden's plain payloads, and the 11.0 golden's in the short form (short_plain_test.cpp).
  for (const std::string name : {"face.quantize.v9.mtp", "face.quantize.v11.mtp"}) {
    const std::vector<uint8_t> file = testdata("golden/" + name);
    TargetFileInfo info;
    readSet(file, &info);
    std::vector<std::pair<size_t, size_t>> ranges;
    for (const SectionInfo& s : info.sections)
      if (s.type == "CHAN") ranges.emplace_back(s.offset, s.offset + s.size);
    MutationCounts n =
        sweepRepairedMutations(file, 2000, [&](int i) { return ranges[size_t(i) % ranges.size()]; }, name);
    EXPECT_GT(n.rejected, 1000u) << name;
  }
}
