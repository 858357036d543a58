// Graph contexts (format 6.0, payload mode bit 5): channels that predict from the base's graph
// take their index-gap and value contexts from the graph neighbours too (docs/format-packed.md
// "Format 6.0: graph contexts").
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "face_testdata.h"
#include "morphpack/codec.h"
#include "morphpack/formats/target_file.h"
#include "morphpack/prediction_graph.h"
#include "morphpack/runtime.h"

using namespace morphpack;

namespace {

using testing_data::Decoded;
using testing_data::expectSameChannels;
using testing_data::faceMesh;
using testing_data::readSet;
using testing_data::runtimeDecode;
using testing_data::testdata;

uint16_t majorOf(const std::vector<uint8_t>& file) { return uint16_t(file[4] | file[5] << 8); }

// The mode byte of every channel payload, in file order.
std::vector<uint8_t> payloadModes(const std::vector<uint8_t>& file, const ReadOptions& ro = {}) {
  TargetFileInfo info;
  readSet(file, &info, ro);
  std::vector<uint8_t> modes;
  for (const SectionInfo& s : info.sections)
    if (s.type == "CHAN") modes.push_back(file[s.offset]);
  return modes;
}

}  // namespace

TEST(GraphContexts, GoldenFileDecodesExactlyAndRepacksByteForByte) {
  // testdata/golden/face.quantize.v6.mtp is morph-pack face.quantize.v1.mtf --base
  // testdata/face/base.obj --force-v2 --no-shared-tables (scripts/regen-packed-goldens.sh); the
  // 2.0 golden is the same with --no-graph-contexts. (With shared tables the version 1 contexts
  // pay on this rig: shared_tables_test.cpp.)
  const Mesh mesh = faceMesh();
  const std::vector<uint8_t> v6 = testdata("golden/face.quantize.v6.mtp");
  const std::vector<uint8_t> v2 = testdata("golden/face.quantize.v2.mtp");
  ASSERT_FALSE(v6.empty());
  TargetFileInfo info;
  const TargetSet set = readSet(v6, &info);
  EXPECT_EQ(info.version_major, 6u);
  EXPECT_EQ(info.version_minor, 0u);
  ASSERT_GE(info.sections.size(), 3u);
  EXPECT_EQ(info.sections[2].type, "GRPH");
  // The same integers as the plain golden and the 2.0 file.
  const std::vector<uint8_t> plain = testdata("golden/face.quantize.v1.mtf");
  auto unpacked = writeTargetFile(set, WriteOptions{false});
  ASSERT_TRUE(unpacked.isOk());
  EXPECT_EQ(*unpacked, plain);
  expectSameChannels(set, readSet(v2));
  // Only payloads with a graph predictor have the bit: here 3 of the 4 that predict from the
  // graph (on the fourth, small, the larger set of tables does not pay). The file is smaller.
  const std::vector<uint8_t> modes = payloadModes(v6), modes2 = payloadModes(v2);
  ASSERT_EQ(modes.size(), modes2.size());
  size_t with_bit = 0, graph_predicted = 0;
  for (size_t c = 0; c < modes.size(); ++c) {
    const bool graph = (modes[c] & 0x0f) >= rt::kPredictNeighbours;
    const bool bit = (modes[c] & rt::kGraphContextBit) != 0;
    EXPECT_TRUE(!bit || graph) << "channel " << c;
    with_bit += bit;
    graph_predicted += graph;
  }
  EXPECT_EQ(graph_predicted, 4u);
  EXPECT_EQ(with_bit, 3u);
  EXPECT_LT(v6.size(), v2.size());
  // The writer gives the golden again, on any thread count.
  const TargetSet from_plain = readSet(plain);
  WriteOptions wo;
  wo.packed = true;
  wo.prediction_bases = {&mesh};
  wo.force_version2 = true;
  wo.shared_tables = false;
  wo.plain_payloads = false;
  wo.compact_framing = false;
  for (unsigned threads : {1u, 2u, 3u}) {
    wo.threads = threads;
    WriteReport report;
    wo.report = &report;
    auto repacked = writeTargetFile(from_plain, wo);
    ASSERT_TRUE(repacked.isOk()) << repacked.status().message();
    EXPECT_EQ(*repacked, v6) << "threads " << threads;
    EXPECT_EQ(report.version_major, 6u);
    EXPECT_EQ(report.reason, "format 6.0 (graph contexts): forced (--force-v2)");
  }
  // The runtime decodes the same deltas from both files.
  const Decoded a = runtimeDecode(v6), b = runtimeDecode(v2);
  EXPECT_EQ(a.indices, b.indices);
  EXPECT_EQ(a.deltas, b.deltas);
  rt::TargetFile f;
  std::string err;
  ASSERT_TRUE(f.open(v6.data(), v6.size(), &err)) << err;
  EXPECT_EQ(f.versionMajor(), 6u);
}

TEST(GraphContexts, DerivedGraphsTakeThemTooWithTheSamePayloadsAsTheStoredGraph) {
  const Mesh mesh = faceMesh();
  const TargetSet set = readSet(testdata("golden/face.quantize.v1.mtf"));
  WriteOptions wo;
  wo.packed = true;
  wo.prediction_bases = {&mesh};
  wo.force_version2 = true;
  wo.shared_tables = false;
  wo.plain_payloads = false;
  wo.compact_framing = false;
  wo.derive_graphs = true;
  WriteReport report;
  wo.report = &report;
  auto derived = writeTargetFile(set, wo);
  ASSERT_TRUE(derived.isOk()) << derived.status().message();
  EXPECT_EQ(majorOf(*derived), 6u);
  EXPECT_EQ(report.reason, "format 6.0 (graph contexts, derived prediction graph): forced (--force-v2)");
  ReadOptions ro;
  ro.base_meshes = {&mesh};
  TargetFileInfo info, info6;
  expectSameChannels(readSet(*derived, &info, ro), set);
  const std::vector<uint8_t> v6 = testdata("golden/face.quantize.v6.mtp");
  readSet(v6, &info6);
  // The payloads are those of the stored graph's file; the GRPH record is the 5.0 one.
  ASSERT_EQ(info.sections.size(), info6.sections.size());
  for (size_t s = 3; s < info.sections.size(); ++s)
    EXPECT_TRUE(std::equal(derived->begin() + long(info.sections[s].offset),
                           derived->begin() + long(info.sections[s].offset + info.sections[s].size),
                           v6.begin() + long(info6.sections[s].offset),
                           v6.begin() + long(info6.sections[s].offset + info6.sections[s].size)))
        << "section " << s;
  const std::vector<uint8_t> v5 = testdata("golden/face.quantize.v5.mtp");
  TargetFileInfo info5;
  readSet(v5, &info5, ro);
  EXPECT_TRUE(std::equal(derived->begin() + long(info.sections[2].offset),
                         derived->begin() + long(info.sections[2].offset + info.sections[2].size),
                         v5.begin() + long(info5.sections[2].offset),
                         v5.begin() + long(info5.sections[2].offset + info5.sections[2].size)));
  const Decoded a = runtimeDecode(*derived, &mesh), b = runtimeDecode(v5, &mesh);
  EXPECT_EQ(a.indices, b.indices);
  EXPECT_EQ(a.deltas, b.deltas);
}

TEST(GraphContexts, ReadersRejectTheBitBeforeFormat6AndWithoutAGraphPredictor) {
  // The 6.0 golden relabelled 5.0: its payloads' bit 5 is reserved there.
  std::vector<uint8_t> v6 = testdata("golden/face.quantize.v6.mtp");
  std::vector<uint8_t> as5 = v6;
  as5[4] = 5;
  // The table checksum covers the version: patch it as the writer computes it.
  auto fixCrc = [](std::vector<uint8_t>& file) {
    uint32_t sections = uint32_t(file[12] | file[13] << 8 | file[14] << 16 | uint32_t(file[15]) << 24);
    for (int i = 0; i < 4; ++i) file[24 + i] = 0;
    uint32_t c = crc32(file.data(), 24);
    c = crc32(file.data() + 32, size_t(sections) * 24, c);
    for (int i = 0; i < 4; ++i) file[24 + i] = uint8_t(c >> (8 * i));
  };
  fixCrc(as5);
  auto r = readTargetFile(as5.data(), as5.size());
  ASSERT_FALSE(r.isOk());
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput);
  EXPECT_NE(r.status().message().find("packed payload header has reserved bits set"), std::string::npos)
      << r.status().message();
  // The header parser: bit 5 is reserved before 6.0, and needs a graph predictor in 6.0.
  std::vector<uint8_t> p4 = {uint8_t(rt::kPredictNeighbours | rt::kGraphContextBit), 0, 0};
  rt::PayloadHeader h;
  EXPECT_EQ(rt::readPayloadHeader(p4.data(), p4.size(), rt::kSparseQuantized, 3, &h, rt::kPayloadV6), nullptr);
  EXPECT_TRUE(h.graph_contexts);
  EXPECT_EQ(h.predictor, rt::kPredictNeighbours);
  for (rt::PayloadVersion v : {rt::kPayloadV1, rt::kPayloadV2, rt::kPayloadV4})
    EXPECT_STREQ(rt::readPayloadHeader(p4.data(), p4.size(), rt::kSparseQuantized, 3, &h, v),
                 "packed payload header has reserved bits set");
  std::vector<uint8_t> p1 = {uint8_t(rt::kPredictPrevious | rt::kGraphContextBit), 0, 0};
  EXPECT_STREQ(rt::readPayloadHeader(p1.data(), p1.size(), rt::kSparseQuantized, 3, &h, rt::kPayloadV6),
               "graph-context bit on a payload without a graph predictor");
  std::vector<uint8_t> p7 = {uint8_t(0x40 | rt::kPredictNeighbours), 0, 0};
  EXPECT_STREQ(rt::readPayloadHeader(p7.data(), p7.size(), rt::kSparseQuantized, 3, &h, rt::kPayloadV6),
               "packed payload header has reserved bits set");
}

TEST(GraphContexts, CorruptPayloadsFailCleanlyAndLeaveTheScratchZero) {
  // rt::decodePayload keeps the caller's graph scratch zero (the dense arrays and the tokens of
  // graph contexts) whether a payload decodes or not, so a bad channel cannot disturb the next.
  const Mesh mesh = faceMesh();
  Result<PredictionGraph> g = buildPredictionGraph(mesh);
  ASSERT_TRUE(g.isOk());
  rt::GraphView view;
  view.vertex_count = g->vertex_count;
  view.first = g->first.data();
  view.neighbours = g->neighbours.data();
  view.mirror = g->mirror.data();
  const std::vector<uint8_t> v6 = testdata("golden/face.quantize.v6.mtp");
  TargetFileInfo info;
  const TargetSet set = readSet(v6, &info);
  const uint32_t vc = set.bases[0].vertex_count;
  std::vector<int32_t> scratch(size_t(vc) * rt::kGraphScratchWordsPerVertex, 0);
  std::vector<uint32_t> tables(rt::kTableScratchWords);
  std::mt19937 rng(6);
  size_t tried = 0, rejected = 0;
  size_t ordinal = 0;
  for (const Target& t : set.targets)
    for (const Channel& c : t.channels) {
      const SectionInfo& sec = info.sections[info.channel_sections[&t - set.targets.data()][&c - t.channels.data()]];
      std::vector<uint8_t> payload(v6.begin() + long(sec.offset), v6.begin() + long(sec.offset + sec.size));
      ++ordinal;
      rt::PayloadHeader h;
      ASSERT_EQ(rt::readPayloadHeader(payload.data(), payload.size(), rt::kSparseQuantized, c.components, &h,
                                      rt::kPayloadV6),
                nullptr);
      if (!h.graph_contexts || rt::usesReferenceChannel(h.predictor, h.ref_distance)) continue;
      const uint32_t n = uint32_t(c.indices.size());
      std::vector<uint32_t> idx(n), words(size_t(n) * c.components);
      for (int m = 0; m < 60; ++m) {
        std::vector<uint8_t> bad = payload;
        bad[1 + rng() % (bad.size() - 1)] ^= uint8_t(1 + rng() % 255);
        const char* e = rt::decodePayload(bad.data(), bad.size(), rt::kSparseQuantized, c.components, n, vc, nullptr,
                                          nullptr, 0, idx.data(), words.data(), tables.data(), &view, scratch.data(),
                                          rt::kPayloadV6);
        ++tried;
        rejected += e != nullptr;
        ASSERT_TRUE(std::all_of(scratch.begin(), scratch.end(), [](int32_t w) { return w == 0; }))
            << "channel " << ordinal << " mutation " << m;
      }
      // Then the payload itself decodes exactly, and the scratch is zero again.
      const char* e = rt::decodePayload(payload.data(), payload.size(), rt::kSparseQuantized, c.components, n, vc,
                                        nullptr, nullptr, 0, idx.data(), words.data(), tables.data(), &view,
                                        scratch.data(), rt::kPayloadV6);
      ASSERT_EQ(e, nullptr) << e;
      EXPECT_EQ(idx, c.indices);
      for (size_t i = 0; i < words.size(); ++i) ASSERT_EQ(int32_t(words[i]), c.quantized[i]) << i;
      ASSERT_TRUE(std::all_of(scratch.begin(), scratch.end(), [](int32_t w) { return w == 0; }));
    }
  EXPECT_GE(tried, 120u);
  EXPECT_GT(rejected, tried / 2);
}

TEST(GraphContexts, WithoutThemTheWriterGivesTheFilesOfFormats2To5) {
  const Mesh mesh = faceMesh();
  const TargetSet set = readSet(testdata("golden/face.quantize.v1.mtf"));
  WriteOptions wo;
  wo.packed = true;
  wo.prediction_bases = {&mesh};
  wo.force_version2 = true;
  wo.graph_contexts = false;
  wo.shared_tables = false;
  wo.plain_payloads = false;
  wo.compact_framing = false;
  auto v2 = writeTargetFile(set, wo);
  ASSERT_TRUE(v2.isOk());
  EXPECT_EQ(*v2, testdata("golden/face.quantize.v2.mtp"));
  wo.derive_graphs = true;
  auto v5 = writeTargetFile(set, wo);
  ASSERT_TRUE(v5.isOk());
  EXPECT_EQ(*v5, testdata("golden/face.quantize.v5.mtp"));
  // Without prediction bases nothing uses a graph: the 1.0 golden either way.
  WriteOptions plain;
  plain.packed = true;
  plain.plain_payloads = false;
  plain.compact_framing = false;
  auto v1 = writeTargetFile(set, plain);
  ASSERT_TRUE(v1.isOk());
  EXPECT_EQ(*v1, testdata("golden/face.quantize.v1.mtp"));
}
