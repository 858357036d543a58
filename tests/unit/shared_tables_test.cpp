// Shared tables (format 7.0, section 3 'TABS' and payload mode bit 6): after every channel is
// encoded, the encoder chooses frequency tables for the whole file, and payloads take some of
// their contexts' tables from them (docs/format-packed.md "Format 7.0: shared tables").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "../fuzz/check.h"
#include "face_testdata.h"
#include "morphpack/codec.h"
#include "morphpack/formats/target_file.h"
#include "morphpack/prediction_graph.h"
#include "morphpack/runtime.h"
#include "mutation_sweep.h"

using namespace morphpack;

namespace {

using testing_data::Decoded;
using testing_data::expectSameChannels;
using testing_data::faceMesh;
using testing_data::readSet;
using testing_data::runtimeDecode;
using testing_data::testdata;

// The runtime decodes the same indices and deltas from both files.
void expectSameDecoding(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  const Decoded da = runtimeDecode(a), db = runtimeDecode(b);
  EXPECT_EQ(da.indices, db.indices);
  EXPECT_EQ(da.deltas, db.deltas);
}

// The bytes of section `name` of `file`.
std::vector<uint8_t> sectionBytes(const std::vector<uint8_t>& file, const std::string& name) {
  TargetFileInfo info;
  readSet(file, &info);
  for (const SectionInfo& s : info.sections)
    if (s.type == name) return std::vector<uint8_t>(file.begin() + long(s.offset), file.begin() + long(s.offset + s.size));
  ADD_FAILURE() << "no section " << name;
  return {};
}

const char* parseGroups(const std::vector<uint8_t>& body) {
  std::vector<rt::TableGroup> groups;
  return rt::readTableGroups(body.data(), body.size(), groups);
}

// A rig of 24 quantized targets over the face base: smooth fields plus noise of up to 2 steps,
// two thirds of the vertices in each.
TargetSet faceRig(const Mesh& mesh) {
  const uint32_t vc = mesh.vertexCount();
  std::mt19937 rng(77);
  TargetSet s;
  s.bases.push_back(fingerprintMesh(mesh));
  for (int t = 0; t < 24; ++t) {
    Target tg;
    tg.name = "shape" + std::to_string(t);
    Channel c;
    c.storage = Storage::kSparseQuantized;
    c.step = 0.001f;
    c.error_bound = 0.0005;
    std::uniform_int_distribution<int> noise(-2, 2);
    for (uint32_t i = 0; i < vc; ++i) {
      if ((i * 7 + uint32_t(t)) % 3 == 0) continue;
      c.indices.push_back(i);
      for (int k = 0; k < 3; ++k)
        c.quantized.push_back(int32_t(40 * std::sin(0.3 * mesh.positions[3 * i + k] * (t + 1))) + noise(rng));
    }
    tg.channels.push_back(c);
    s.targets.push_back(tg);
  }
  return s;
}

// A grid of w x h quads with its vertices in a shuffled order: the previous entry says nothing
// of a vertex's neighbours, the graph contexts do.
Mesh shuffledGrid(uint32_t w, uint32_t h, uint32_t seed) {
  std::vector<uint32_t> order(w * h);
  for (uint32_t i = 0; i < order.size(); ++i) order[i] = i;
  std::mt19937 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  return testing_data::quadGrid(w, h, &order);
}

// Over shuffledGrid(60, 60, 5): 8 targets that move a blob of vertices each (noise growing
// with the move: the graph contexts pay), then 4 small targets of 40 scattered entries (too
// small for any graph predictor).
TargetSet blobRig(const Mesh& mesh) {
  const uint32_t vc = mesh.vertexCount();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  TargetSet s;
  s.bases.push_back(fingerprintMesh(mesh));
  auto quantized = [] {
    Channel c;
    c.storage = Storage::kSparseQuantized;
    c.step = 0.001f;
    c.error_bound = 0.0005;
    return c;
  };
  for (int t = 0; t < 8; ++t) {
    Target tg;
    tg.name = "blob" + std::to_string(t);
    Channel c = quantized();
    const double cx = 10.0 + 5.0 * t, cy = 30.0;
    for (uint32_t i = 0; i < vc; ++i) {
      const double dx = mesh.positions[3 * i] - cx, dy = mesh.positions[3 * i + 1] - cy;
      const double f = 300 * std::exp(-(dx * dx + dy * dy) / 200.0);
      if (f < 1) continue;
      c.indices.push_back(i);
      for (int k = 0; k < 3; ++k) c.quantized.push_back(int32_t(std::lround(f * (1 + 0.3 * k) + 0.1 * f * u(rng))));
    }
    tg.channels.push_back(c);
    s.targets.push_back(tg);
  }
  std::uniform_int_distribution<int> small(-3, 3);
  for (int t = 0; t < 4; ++t) {
    Target tg;
    tg.name = "tick" + std::to_string(t);
    Channel c = quantized();
    for (uint32_t i = uint32_t(t); i < vc && c.indices.size() < 40; i += 89) {
      c.indices.push_back(i);
      for (int k = 0; k < 3; ++k) c.quantized.push_back(small(rng));
    }
    tg.channels.push_back(c);
    s.targets.push_back(tg);
  }
  return s;
}

// The payload bytes plus the section body of an encoding with shared tables.
size_t sharedBytes(const std::vector<std::vector<uint8_t>>& payloads, const std::vector<uint8_t>& tabs) {
  size_t n = tabs.size();
  for (const std::vector<uint8_t>& p : payloads) n += p.size();
  return n;
}

}  // namespace

TEST(SharedTables, GoldenFileDecodesExactlyAndRepacksByteForByte) {
  // testdata/golden/face.diff.v7.mtp is morph-pack face.diff.v1.mtf --base testdata/face/base.obj
  // (scripts/regen-packed-goldens.sh): its 6 float channels share tables, and the file is
  // smaller than the 1.0 golden, which --no-shared-tables gives.
  const Mesh mesh = faceMesh();
  const std::vector<uint8_t> v7 = testdata("golden/face.diff.v7.mtp");
  const std::vector<uint8_t> v1 = testdata("golden/face.diff.v1.mtp");
  const std::vector<uint8_t> plain = testdata("golden/face.diff.v1.mtf");
  ASSERT_FALSE(v7.empty());
  TargetFileInfo info;
  const TargetSet set = readSet(v7, &info);
  EXPECT_EQ(info.version_major, 7u);
  EXPECT_EQ(info.version_minor, 0u);
  ASSERT_GE(info.sections.size(), 5u);
  EXPECT_EQ(info.sections[2].type, "GRPH");
  EXPECT_EQ(info.sections[3].type, "TABS");
  EXPECT_EQ(info.sections[4].type, "CHAN");
  EXPECT_LT(v7.size(), v1.size());
  // The very floats of the plain golden.
  auto unpacked = writeTargetFile(set, WriteOptions{false});
  ASSERT_TRUE(unpacked.isOk());
  EXPECT_EQ(*unpacked, plain);
  // Every payload takes tables from the file; none of them predicts from the graph (float
  // channels), so the one group is of the version 1 layout of 3 components.
  size_t with_bit = 0, payloads = 0;
  for (const SectionInfo& s : info.sections)
    if (s.type == "CHAN") {
      ++payloads;
      with_bit += (v7[s.offset] & rt::kSharedTableBit) != 0;
      EXPECT_LT(v7[s.offset] & 0x0f, rt::kPredictNeighbours);
    }
  EXPECT_EQ(payloads, 6u);
  EXPECT_EQ(with_bit, 6u);
  std::vector<rt::TableGroup> groups;
  const std::vector<uint8_t> tabs = sectionBytes(v7, "TABS");
  ASSERT_EQ(rt::readTableGroups(tabs.data(), tabs.size(), groups), nullptr);
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_FALSE(groups[0].graph_contexts);
  EXPECT_EQ(groups[0].components, 3u);
  EXPECT_EQ(groups[0].count, rt::kGapContexts + 3 * rt::kValueClasses);
  // The writer gives the golden again, on any thread count, and says why (without format 9.0,
  // whose file without graphs shares tables too and is smaller: below).
  const TargetSet from_plain = readSet(plain);
  WriteOptions wo;
  wo.packed = true;
  wo.prediction_bases = {&mesh};
  wo.plain_payloads = false;
  wo.compact_framing = false;
  for (unsigned threads : {1u, 2u, 3u}) {
    wo.threads = threads;
    WriteReport report;
    wo.report = &report;
    auto repacked = writeTargetFile(from_plain, wo);
    ASSERT_TRUE(repacked.isOk()) << repacked.status().message();
    EXPECT_EQ(*repacked, v7) << "threads " << threads;
    EXPECT_EQ(report.version_major, 7u);
    EXPECT_EQ(report.reason, "format 7.0 (shared tables): the file with the graph (" + std::to_string(v7.size()) +
                                 " bytes, graph included) is smaller than the file without (" +
                                 std::to_string(v1.size()) + " bytes)");
  }
  // Without shared tables the 2.0 file is larger than 1.0: the writer keeps the 1.0 golden.
  wo.report = nullptr;
  wo.shared_tables = false;
  wo.plain_payloads = false;
  wo.compact_framing = false;
  auto without = writeTargetFile(from_plain, wo);
  ASSERT_TRUE(without.isOk());
  EXPECT_EQ(*without, v1);
  expectSameDecoding(v7, v1);
  rt::TargetFile f;
  std::string err;
  ASSERT_TRUE(f.open(v7.data(), v7.size(), &err)) << err;
  EXPECT_EQ(f.versionMajor(), 7u);
  // By default (format 9.0, but for the compact framing) the file without graphs shares tables
  // as well: 9.0 with TABS at section 2 and no GRPH, smaller than the 7.0 golden, which it
  // decodes as.
  wo = WriteOptions{};
  wo.packed = true;
  wo.prediction_bases = {&mesh};
  wo.compact_framing = false;
  WriteReport report;
  wo.report = &report;
  auto v9 = writeTargetFile(from_plain, wo);
  ASSERT_TRUE(v9.isOk()) << v9.status().message();
  EXPECT_LT(v9->size(), v7.size());
  EXPECT_EQ(report.version_major, 9u);
  EXPECT_EQ(report.reason, "format 9.0 without a prediction graph: the file with the graph (" +
                               std::to_string(v7.size()) + " bytes, graph included) is not smaller than the file without (" +
                               std::to_string(v9->size()) + " bytes)");
  TargetFileInfo info9;
  expectSameChannels(readSet(*v9, &info9), from_plain);
  EXPECT_EQ(info9.version_major, 9u);
  ASSERT_GE(info9.sections.size(), 3u);
  EXPECT_EQ(info9.sections[2].type, "TABS");
  for (const SectionInfo& sec : info9.sections) EXPECT_NE(sec.type, "GRPH");
  expectSameDecoding(*v9, v7);
  // It is the file morph-pack writes without --base (the 9.0 golden), and without shared
  // tables the file without graphs is the 1.0 golden (no channel of it is smaller plain).
  WriteOptions no_base;
  no_base.packed = true;
  no_base.compact_framing = false;
  auto alone = writeTargetFile(from_plain, no_base);
  ASSERT_TRUE(alone.isOk());
  EXPECT_EQ(*alone, *v9);
  EXPECT_EQ(*v9, testdata("golden/face.diff.v9.mtp"));
  no_base.shared_tables = false;
  auto unshared = writeTargetFile(from_plain, no_base);
  ASSERT_TRUE(unshared.isOk());
  EXPECT_EQ(*unshared, v1);
  // The defaults frame the same payloads compactly: the 10.0 golden, smaller, the same values.
  auto v10 = writeTargetFile(from_plain, WriteOptions{true});
  ASSERT_TRUE(v10.isOk()) << v10.status().message();
  EXPECT_EQ(*v10, testdata("golden/face.diff.v10.mtp"));
  EXPECT_LT(v10->size(), v9->size());
  expectSameDecoding(*v10, *v9);
  ASSERT_TRUE(f.open(v10->data(), v10->size(), &err)) << err;
  EXPECT_EQ(f.versionMajor(), 10u);
}

TEST(SharedTables, GraphContextChannelsShareTablesOfTheirOwnLayout) {
  // blobRig: the channels with graph contexts share the tables of their layout's group, the
  // small ones those of the version 1 layout, the same integers come back, and the payloads
  // are smaller than each with its own tables.
  const Mesh mesh = shuffledGrid(60, 60, 5);
  Result<PredictionGraph> graph = buildPredictionGraph(mesh);
  ASSERT_TRUE(graph.isOk());
  const TargetSet s = blobRig(mesh);
  ASSERT_TRUE(validateTargetSet(s).isOk()) << validateTargetSet(s).message();
  const std::vector<const PredictionGraph*> graphs = {&*graph};
  std::vector<uint8_t> tabs;
  auto own = encodePackedChannels(s, 2, graphs, nullptr, true);
  auto shared = encodePackedChannels(s, 2, graphs, nullptr, true, &tabs);
  ASSERT_TRUE(own.isOk() && shared.isOk());
  ASSERT_FALSE(tabs.empty());
  size_t own_bytes = 0, shared_bytes = tabs.size(), with_bit = 0, contexts = 0;
  for (size_t k = 0; k < own->size(); ++k) {
    own_bytes += (*own)[k].size();
    shared_bytes += (*shared)[k].size();
    with_bit += payloadUsesSharedTables((*shared)[k]);
    contexts += payloadUsesGraphContexts((*shared)[k]);
    // A payload without the bit is byte for byte the payload without shared tables.
    if (!payloadUsesSharedTables((*shared)[k])) {
      EXPECT_EQ((*shared)[k], (*own)[k]) << k;
    }
    EXPECT_FALSE(payloadUsesSharedTables((*own)[k]));
  }
  EXPECT_EQ(with_bit, 12u);
  EXPECT_EQ(contexts, 8u);  // the ticks keep the version 1 contexts: a group of each layout
  EXPECT_LT(shared_bytes, own_bytes);
  std::vector<rt::TableGroup> groups;
  ASSERT_EQ(rt::readTableGroups(tabs.data(), tabs.size(), groups), nullptr);
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_FALSE(groups[0].graph_contexts);
  EXPECT_TRUE(groups[1].graph_contexts);
  EXPECT_EQ(groups[1].components, 3u);
  EXPECT_EQ(groups[1].count, rt::kGraphGapContexts + 3 * rt::kGraphValueClasses);
  // The same bytes on one thread, and the file decodes to the same integers, by both readers.
  std::vector<uint8_t> tabs1;
  auto one = encodePackedChannels(s, 1, graphs, nullptr, true, &tabs1);
  ASSERT_TRUE(one.isOk());
  EXPECT_EQ(*one, *shared);
  EXPECT_EQ(tabs1, tabs);
  // The payloads before sharing, which the same call gives on request, are those without
  // shared tables, with the graph and without it (the writer's file without graphs), on any
  // thread count; the shared ones are unchanged by the request.
  for (unsigned threads : {1u, 3u}) {
    for (bool with_graph : {true, false}) {
      const std::vector<const PredictionGraph*> g = with_graph ? graphs : std::vector<const PredictionGraph*>{};
      std::vector<std::vector<uint8_t>> before;
      std::vector<uint8_t> t;
      auto after = encodePackedChannels(s, threads, g, nullptr, with_graph, &t, false, &before);
      auto alone = encodePackedChannels(s, threads, g, nullptr, with_graph);
      ASSERT_TRUE(after.isOk() && alone.isOk());
      EXPECT_EQ(before, *alone) << threads << " " << with_graph;
      EXPECT_FALSE(t.empty());
      EXPECT_NE(*after, before);
      if (with_graph) {
        EXPECT_EQ(*after, *shared);
        EXPECT_EQ(t, tabs);
      }
    }
  }
  WriteOptions wo;
  wo.packed = true;
  wo.prediction_bases = {&mesh};
  wo.force_version2 = true;
  wo.compact_framing = false;  // 7.0 (10.0 frames the same payloads: compact_framing_test.cpp)
  auto file = writeTargetFile(s, wo);
  ASSERT_TRUE(file.isOk()) << file.status().message();
  EXPECT_EQ((*file)[4], 7);
  expectSameChannels(s, readSet(*file));
  wo.shared_tables = false;
  wo.plain_payloads = false;
  wo.compact_framing = false;
  auto file6 = writeTargetFile(s, wo);
  ASSERT_TRUE(file6.isOk());
  EXPECT_EQ((*file6)[4], 6);
  EXPECT_LT(file->size(), file6->size());
  expectSameDecoding(*file, *file6);
}

TEST(SharedTables, VersionOneContextsReplaceGraphContextsWhereSharingSavesMore) {
  // faceRig: with their own tables some channels take the graph contexts, but the version 1
  // contexts share better (fewer, and alike across the payloads): with shared tables every
  // payload ends in the version 1 layout, in one group.
  const Mesh mesh = faceMesh();
  Result<PredictionGraph> graph = buildPredictionGraph(mesh);
  ASSERT_TRUE(graph.isOk());
  const TargetSet s = faceRig(mesh);
  ASSERT_TRUE(validateTargetSet(s).isOk()) << validateTargetSet(s).message();
  const std::vector<const PredictionGraph*> graphs = {&*graph};
  auto own = encodePackedChannels(s, 2, graphs, nullptr, true);
  std::vector<uint8_t> tabs, flat_tabs;
  auto shared = encodePackedChannels(s, 2, graphs, nullptr, true, &tabs);
  auto flat = encodePackedChannels(s, 2, graphs, nullptr, false, &flat_tabs);
  ASSERT_TRUE(own.isOk() && shared.isOk() && flat.isOk());
  size_t own_contexts = 0, contexts = 0, with_bit = 0;
  for (size_t k = 0; k < own->size(); ++k) {
    own_contexts += payloadUsesGraphContexts((*own)[k]);
    contexts += payloadUsesGraphContexts((*shared)[k]);
    with_bit += payloadUsesSharedTables((*shared)[k]);
  }
  EXPECT_GE(own_contexts, 5u);
  EXPECT_EQ(contexts, 0u);
  EXPECT_EQ(with_bit, 24u);
  std::vector<rt::TableGroup> groups;
  ASSERT_EQ(rt::readTableGroups(tabs.data(), tabs.size(), groups), nullptr);
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_FALSE(groups[0].graph_contexts);
  // Those channels are encoded again as without graph contexts: the very payloads and tables
  // of --no-graph-contexts (28,567 bytes; 28,852 with the graph contexts kept).
  EXPECT_EQ(*shared, *flat);
  EXPECT_EQ(tabs, flat_tabs);
  EXPECT_LT(sharedBytes(*shared, tabs), sharedBytes(*own, {}));
  // morph-build's encoder chooses the same, on any thread count.
  for (unsigned threads : {1u, 2u}) {
    PackedChannelEncoder encoder(s.bases, graphs, threads, true, true);
    for (const Target& t : s.targets) ASSERT_TRUE(encoder.add(t).isOk());
    auto encoded = encoder.finish();
    ASSERT_TRUE(encoded.isOk()) << encoded.status().message();
    EXPECT_EQ(encoded->payloads, *shared) << threads;
    EXPECT_EQ(encoded->shared_tables, tabs) << threads;
  }
  // The file decodes to the same integers, by both readers, and is smaller than 6.0's.
  WriteOptions wo;
  wo.packed = true;
  wo.prediction_bases = {&mesh};
  wo.force_version2 = true;
  wo.compact_framing = false;  // 7.0 (10.0 frames the same payloads: compact_framing_test.cpp)
  auto file = writeTargetFile(s, wo);
  ASSERT_TRUE(file.isOk()) << file.status().message();
  EXPECT_EQ((*file)[4], 7);
  expectSameChannels(s, readSet(*file));
  wo.shared_tables = false;
  wo.plain_payloads = false;
  wo.compact_framing = false;
  auto file6 = writeTargetFile(s, wo);
  ASSERT_TRUE(file6.isOk());
  EXPECT_LT(file->size(), file6->size());
  expectSameDecoding(*file, *file6);
}

TEST(SharedTables, ReadersRejectTheBitBeforeFormat7AndFilesWithoutTheirSection) {
  // The header parser: bit 6 is reserved before 7.0.
  std::vector<uint8_t> p = {uint8_t(rt::kPredictPrevious | rt::kSharedTableBit), 0, 0};
  rt::PayloadHeader h;
  EXPECT_EQ(rt::readPayloadHeader(p.data(), p.size(), rt::kSparseQuantized, 3, &h, rt::kPayloadV7), nullptr);
  EXPECT_TRUE(h.shared_tables);
  EXPECT_EQ(h.predictor, rt::kPredictPrevious);
  for (rt::PayloadVersion v : {rt::kPayloadV1, rt::kPayloadV2, rt::kPayloadV4, rt::kPayloadV6})
    EXPECT_STREQ(rt::readPayloadHeader(p.data(), p.size(), rt::kSparseQuantized, 3, &h, v),
                 "packed payload header has reserved bits set");
  std::vector<uint8_t> p8 = {uint8_t(0x80 | rt::kPredictPrevious), 0, 0};
  EXPECT_STREQ(rt::readPayloadHeader(p8.data(), p8.size(), rt::kSparseQuantized, 3, &h, rt::kPayloadV7),
               "packed payload header has reserved bits set");
  // The 7.0 golden relabelled 6.0: its section 3 is unknown there.
  std::vector<uint8_t> as6 = testdata("golden/face.diff.v7.mtp");
  as6[4] = 6;
  fuzzcheck::fixChecksums(as6);
  auto r = readTargetFile(as6.data(), as6.size());
  ASSERT_FALSE(r.isOk());
  EXPECT_EQ(r.status().code(), ErrorCode::kUnsupported);
  EXPECT_EQ(r.status().message(), "unknown required section 'TABS'");
  // A 6.0 file relabelled 7.0 lacks the section.
  std::vector<uint8_t> as7 = testdata("golden/face.quantize.v6.mtp");
  as7[4] = 7;
  fuzzcheck::fixChecksums(as7);
  r = readTargetFile(as7.data(), as7.size());
  ASSERT_FALSE(r.isOk());
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(r.status().message(), "a format 7.0 file must have section 3 'TABS'");
  rt::TargetFile f;
  std::string err;
  EXPECT_FALSE(f.open(as7.data(), as7.size(), &err));
  EXPECT_EQ(err, "a format 7.0 file must have section 3 'TABS'");
  // The 2.0 golden relabelled 7.0 (its section 3 is a payload) likewise, and payloads with the
  // bit need a group of their layout: the diff golden's TABS has one of 3 components.
  const std::vector<uint8_t> tabs = sectionBytes(testdata("golden/face.diff.v7.mtp"), "TABS");
  std::vector<rt::TableGroup> groups;
  ASSERT_EQ(rt::readTableGroups(tabs.data(), tabs.size(), groups), nullptr);
  std::vector<uint8_t> payload = {uint8_t(rt::kPredictPrevious | rt::kSharedTableBit), 0, 0};
  std::vector<uint32_t> tables(rt::kTableScratchWords), idx(1), words(2);
  EXPECT_STREQ(rt::decodePayload(payload.data(), payload.size(), rt::kSparseQuantized, 2, 1, 10, nullptr, nullptr, 0,
                                 idx.data(), words.data(), tables.data(), nullptr, nullptr, rt::kPayloadV7,
                                 groups.data(), groups.size()),
               "shared-table bit on a payload whose layout has no tables in the file");
}

TEST(SharedTables, TheSectionIsCheckedStrictly) {
  const std::vector<uint8_t> good = sectionBytes(testdata("golden/face.diff.v7.mtp"), "TABS");
  ASSERT_EQ(parseGroups(good), nullptr);
  auto with = [&](size_t at, uint8_t v) {
    std::vector<uint8_t> b = good;
    b[at] = v;
    return b;
  };
  EXPECT_STREQ(parseGroups({}), "'TABS' section is truncated");
  EXPECT_STREQ(parseGroups(with(0, 0)), "'TABS' section: group count is not in 1..8");
  EXPECT_STREQ(parseGroups(with(0, 9)), "'TABS' section: group count is not in 1..8");
  EXPECT_STREQ(parseGroups(with(0, 2)), "'TABS' section is truncated");
  EXPECT_STREQ(parseGroups(with(4, 2)), "'TABS' section: a group has unknown flags");
  EXPECT_STREQ(parseGroups(with(5, 0)), "'TABS' section: a group's component count is not in 1..4");
  EXPECT_STREQ(parseGroups(with(5, 5)), "'TABS' section: a group's component count is not in 1..4");
  EXPECT_STREQ(parseGroups(with(6, 1)), "'TABS' section: a group's reserved bytes are not zero");
  EXPECT_STREQ(parseGroups(with(11, 1)), "'TABS' section is truncated");  // byte count 2^24 + n
  std::vector<uint8_t> longer = good;
  longer.push_back(0);
  EXPECT_STREQ(parseGroups(longer), "'TABS' section has trailing bytes");
  // The group's byte count one larger: its bit stream then ends before its last byte.
  std::vector<uint8_t> padded = good;
  padded[8] = uint8_t(padded[8] + 1);
  padded.push_back(0);
  EXPECT_STREQ(parseGroups(padded), "'TABS' section: a group's bit stream does not end with its last table");
  // One layout, twice.
  std::vector<uint8_t> twice = good;
  twice[0] = 2;
  twice.insert(twice.end(), good.begin() + 4, good.end());
  EXPECT_STREQ(parseGroups(twice), "'TABS' section: two groups of one layout");
  // Every first context table count above 8 (the 4 bits at the start of the group's stream).
  std::vector<uint8_t> many = good;
  many[12] = uint8_t((many[12] & 0xf0) | 9);
  EXPECT_STREQ(parseGroups(many), "'TABS' section: a context has more than 8 tables");
}

TEST(SharedTables, MutatedSectionsAndPayloadsWithRepairedChecksums) {
  // Damage in TABS and in the payload heads (mode byte, flags and indices of the tables), with
  // every checksum repaired: each reader rejects it cleanly or decodes another valid set.
  const std::vector<uint8_t> v7 = testdata("golden/face.diff.v7.mtp");
  TargetFileInfo info;
  readSet(v7, &info);
  ASSERT_GE(info.sections.size(), 5u);
  const SectionInfo tabs = info.sections[3];
  std::vector<std::pair<size_t, size_t>> heads;
  for (const SectionInfo& s : info.sections)
    if (s.type == "CHAN") heads.emplace_back(s.offset, s.offset + std::min<size_t>(24, s.size));
  MutationCounts n = sweepRepairedMutations(
      v7, 3000,
      [&](int i) {
        if (i % 2 == 0) return std::make_pair(size_t(tabs.offset), size_t(tabs.offset + tabs.size));
        return heads[size_t(i / 2) % heads.size()];
      },
      "face.diff.v7.mtp");
  EXPECT_GT(n.rejected, 1500u);
}
