// Format 10.0's compact framing (docs/format-packed.md "Format 10.0: compact framing"): the
// entropy-coded payloads without raw_size, with rANS states that start from 0, and one flag
// where a payload takes every table from TABS. compactPayloads rewrites 9.0 payloads that way;
// the runtime decodes them to the same integers and floats.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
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

using testing_data::expectSameChannels;
using testing_data::faceMesh;
using testing_data::quadGrid;
using testing_data::readSet;
using testing_data::runtimeDecode;

// Over a grid: 10 frames of a wave (each close to the one before: references and predictor 8
// pay), 6 small targets of a few dozen entries (shared tables), a target without entries, one
// with a dense float channel and one with sparse floats and texture coordinates.
TargetSet rig(const Mesh& mesh) {
  const uint32_t vc = mesh.vertexCount();
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> noise(-1, 1);
  TargetSet s;
  s.bases.push_back(fingerprintMesh(mesh));
  auto quantized = [](uint32_t components) {
    Channel c;
    c.storage = Storage::kSparseQuantized;
    c.components = components;
    c.step = 0.01f;
    c.error_bound = 0.005;
    return c;
  };
  for (int f = 0; f < 10; ++f) {
    Target t;
    t.name = "frame" + std::to_string(f);
    Channel c = quantized(3);
    for (uint32_t i = 0; i < vc; ++i) {
      const double x = mesh.positions[3 * i], y = mesh.positions[3 * i + 1];
      const int32_t z = int32_t(std::lround(60 * std::sin(0.2 * x + 0.3 * f) * std::cos(0.15 * y)));
      if (z == 0) continue;
      c.indices.push_back(i);
      for (int32_t v : {z / 4 + noise(rng), -z / 3, z}) c.quantized.push_back(v);
    }
    t.channels.push_back(c);
    s.targets.push_back(t);
  }
  for (int k = 0; k < 6; ++k) {
    Target t;
    t.name = "small" + std::to_string(k);
    Channel c = quantized(3);
    for (uint32_t i = uint32_t(k) * 7; i < vc && c.indices.size() < 40; i += 13) {
      c.indices.push_back(i);
      for (int j = 0; j < 3; ++j) c.quantized.push_back(noise(rng) * (j + 1));
    }
    t.channels.push_back(c);
    s.targets.push_back(t);
  }
  {
    Target t;
    t.name = "empty";
    t.channels.push_back(quantized(3));
    s.targets.push_back(t);
  }
  {
    Target t;
    t.name = "floats";
    Channel d;
    d.storage = Storage::kDenseFloat;
    d.semantic = Semantic::kNormal;
    d.components = 3;
    for (uint32_t i = 0; i < vc * 3; ++i) d.values.push_back(0.001f * float(int(i % 17) - 8));
    t.channels.push_back(d);
    Channel uv;
    uv.storage = Storage::kSparseFloat;
    uv.semantic = Semantic::kTexCoord;
    uv.components = 2;
    for (uint32_t i = 0; i < vc; i += 5) {
      uv.indices.push_back(i);
      uv.values.push_back(0.25f * float(i % 3));
      uv.values.push_back(-0.5f);
    }
    t.channels.push_back(uv);
    s.targets.push_back(t);
  }
  return s;
}

// `set` with its channels' entries cleared, to be decoded into.
TargetSet emptied(const TargetSet& set) {
  TargetSet out = set;
  for (Target& t : out.targets)
    for (Channel& c : t.channels) {
      c.indices.clear();
      c.values.clear();
      c.quantized.clear();
    }
  return out;
}

struct Config {
  bool graph, contexts, shared, two;
};

TEST(CompactFraming, DecodesToTheSameEntriesUnderEveryEncoderSetting) {
  const Mesh mesh = quadGrid(30, 20);
  Result<PredictionGraph> graph = buildPredictionGraph(mesh);
  ASSERT_TRUE(graph.isOk());
  const TargetSet s = rig(mesh);
  ASSERT_TRUE(validateTargetSet(s).isOk()) << validateTargetSet(s).message();
  for (const Config cfg : {Config{false, false, false, false}, Config{false, false, true, false},
                           Config{true, false, false, false}, Config{true, true, false, false},
                           Config{true, true, true, false}, Config{true, true, true, true}}) {
    SCOPED_TRACE(std::to_string(cfg.graph) + std::to_string(cfg.contexts) + std::to_string(cfg.shared) +
                 std::to_string(cfg.two));
    const std::vector<const PredictionGraph*> graphs = cfg.graph ? std::vector<const PredictionGraph*>{&*graph}
                                                                 : std::vector<const PredictionGraph*>{};
    std::vector<uint8_t> tabs;
    auto encoded = encodePackedChannels(s, 2, graphs, nullptr, cfg.contexts, cfg.shared ? &tabs : nullptr, cfg.two);
    ASSERT_TRUE(encoded.isOk()) << encoded.status().message();
    std::vector<std::vector<uint8_t>> payloads = *encoded;
    usePlainPayloadsWhereSmaller(s, payloads);
    const std::vector<std::vector<uint8_t>> before = payloads;
    const std::vector<uint8_t> tabs9 = tabs;
    auto rewritten = compactPayloads(s, graphs, tabs, payloads, 2);
    ASSERT_TRUE(rewritten.isOk()) << rewritten.status().message();
    size_t entropy = 0, saved = 0;
    for (size_t k = 0; k < payloads.size(); ++k) {
      if (payloadUsesPlainCoding(before[k])) {
        EXPECT_EQ(payloads[k], before[k]) << k;  // plain payloads stay as they were
        continue;
      }
      ++entropy;
      EXPECT_LE(payloads[k].size(), before[k].size()) << k;  // raw_size's byte, less a flag bit at worst
      EXPECT_EQ(payloads[k][0], before[k][0]) << k;         // the same mode byte
      saved += before[k].size() - payloads[k].size();
    }
    EXPECT_EQ(*rewritten, entropy);
    // With shared tables some payload takes them all under the one flag (the first raw bit).
    if (!tabs.empty()) {
      size_t one_flag = 0;
      for (size_t k = 0, t = 0; t < s.targets.size(); ++t)
        for (const Channel& c : s.targets[t].channels) {
          rt::PayloadHeader h;
          ASSERT_EQ(rt::readPayloadHeader(payloads[k].data(), payloads[k].size(), uint8_t(c.storage), c.components, &h,
                                          rt::kPayloadV10),
                    nullptr);
          one_flag += h.shared_tables && h.raw_size > 0 && (h.raw[0] & 1);
          ++k;
        }
      EXPECT_GT(one_flag, 0u);
    }
    EXPECT_GE(saved, 3 * entropy);  // 46 bits of rANS states and raw_size, less the states' rounding
    std::vector<ByteSpan> spans;
    std::vector<uint32_t> counts;
    for (size_t k = 0, t = 0; t < s.targets.size(); ++t)
      for (const Channel& c : s.targets[t].channels) {
        spans.push_back({payloads[k].data(), payloads[k].size()});
        counts.push_back(uint32_t(c.entryCount(s.bases[0].vertex_count)));
        ++k;
      }
    TargetSet back = emptied(s);
    Status st = decodePackedChannels(back, spans, counts, graphs, PackedVersion::k10,
                                     tabs.empty() ? ByteSpan{} : ByteSpan{tabs.data(), tabs.size()});
    ASSERT_TRUE(st.isOk()) << st.message();
    expectSameChannels(s, back);
    // The 9.0 rules do not read them: no raw_size (or, at worst, not these states).
    TargetSet old = emptied(s);
    EXPECT_FALSE(decodePackedChannels(old, spans, counts, graphs, PackedVersion::k9,
                                      tabs9.empty() ? ByteSpan{} : ByteSpan{tabs9.data(), tabs9.size()})
                     .isOk());
    // TABS shrinks in 10.0's coding and holds the same tables.
    if (!tabs.empty()) {
      EXPECT_LT(tabs.size(), tabs9.size());
      std::vector<rt::TableGroup> g9, g10;
      ASSERT_EQ(rt::readTableGroups(tabs9.data(), tabs9.size(), g9), nullptr);
      ASSERT_EQ(rt::readTableGroups(tabs.data(), tabs.size(), g10, true), nullptr);
      ASSERT_EQ(g9.size(), g10.size());
      for (size_t g = 0; g < g9.size(); ++g) {
        EXPECT_EQ(g9[g].graph_contexts, g10[g].graph_contexts);
        EXPECT_EQ(g9[g].components, g10[g].components);
        ASSERT_EQ(g9[g].freqs.size(), g10[g].freqs.size());
        for (size_t t = 0; t < g9[g].freqs.size(); ++t) {
          EXPECT_EQ(g9[g].freqs[t].nsym, g10[g].freqs[t].nsym);
          EXPECT_EQ(g9[g].freqs[t].pb, g10[g].freqs[t].pb);
          for (uint32_t k = 0; k < g9[g].freqs[t].nsym; ++k) EXPECT_EQ(g9[g].freqs[t].freq[k], g10[g].freqs[t].freq[k]);
        }
      }
    }
  }
}

// One channel of `entries` entries (3 components, sparse) over a base of `vc` vertices.
TargetSet oneChannel(uint32_t vc, uint32_t entries) {
  TargetSet s;
  BaseFingerprint b;
  b.vertex_count = vc;
  b.position_hash = 1;
  b.topology_hash = 2;
  s.bases.push_back(b);
  Target t;
  t.name = "t";
  Channel c;
  c.storage = Storage::kSparseQuantized;
  c.step = 0.01f;
  c.error_bound = 0.005;
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> v(-40, 40);
  for (uint32_t i = 0; i < entries; ++i) {
    c.indices.push_back(i * 2);
    for (int k = 0; k < 3; ++k) c.quantized.push_back(v(rng));
  }
  t.channels.push_back(c);
  s.targets.push_back(t);
  return s;
}

TEST(CompactFraming, OneStateBelow4096SymbolsTwoFromThere) {
  // Entries 0..N-1, all zero: every symbol is token 0 of an unused context and costs nothing.
  // 1023 entries of 3 components and a gap are 4092 symbols: one state, which starts from 0 and
  // stays there, the 4 bytes 00 00 00 00. 1024 entries are 4096 symbols: two states, each at
  // 2^23 (00 00 80 00).
  for (uint32_t entries : {1023u, 1024u}) {
    TargetSet s = oneChannel(4000, entries);
    Channel& c = s.targets[0].channels[0];
    for (uint32_t i = 0; i < entries; ++i) c.indices[i] = i;
    std::fill(c.quantized.begin(), c.quantized.end(), 0);
    ASSERT_TRUE(validateTargetSet(s).isOk());
    auto encoded = encodePackedChannels(s, 1);
    ASSERT_TRUE(encoded.isOk());
    std::vector<std::vector<uint8_t>> payloads = *encoded;
    std::vector<uint8_t> no_tabs;
    ASSERT_TRUE(compactPayloads(s, {}, no_tabs, payloads).isOk());
    rt::PayloadHeader h;
    ASSERT_EQ(rt::readPayloadHeader(payloads[0].data(), payloads[0].size(), rt::kSparseQuantized, 3, &h,
                                    rt::kPayloadV10),
              nullptr);
    const std::vector<uint8_t> rans(h.rans, h.rans + h.rans_size);
    if (entries * 4 < rt::kOneStateSymbols) {
      EXPECT_EQ(rans, (std::vector<uint8_t>{0, 0, 0, 0})) << entries;
    } else {
      EXPECT_EQ(rans, (std::vector<uint8_t>{0, 0, 0x80, 0, 0, 0, 0x80, 0})) << entries;
    }
    TargetSet back = emptied(s);
    ByteSpan span{payloads[0].data(), payloads[0].size()};
    ASSERT_TRUE(decodePackedChannels(back, {span}, {entries}, {}, PackedVersion::k10).isOk()) << entries;
    expectSameChannels(s, back);
  }
}

TEST(CompactFraming, ZeroBytesMayFollowTheRawStreamNothingElse) {
  const TargetSet s = oneChannel(400, 150);
  auto encoded = encodePackedChannels(s, 1);
  ASSERT_TRUE(encoded.isOk());
  std::vector<std::vector<uint8_t>> payloads = *encoded;
  std::vector<uint8_t> no_tabs;
  ASSERT_TRUE(compactPayloads(s, {}, no_tabs, payloads).isOk());
  auto decode = [&](const std::vector<uint8_t>& p) {
    TargetSet back = emptied(s);
    return decodePackedChannels(back, {ByteSpan{p.data(), p.size()}}, {150}, {}, PackedVersion::k10);
  };
  ASSERT_TRUE(decode(payloads[0]).isOk());
  std::vector<uint8_t> padded = payloads[0];
  padded.insert(padded.end(), 5, 0);
  EXPECT_TRUE(decode(padded).isOk());
  padded.back() = 1;
  Status st = decode(padded);
  EXPECT_EQ(st.code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(st.message(), "target 't' channel position: packed payload padding is not zero");
  // Cut short, the raw stream is read past its end (or the states do not end at 2^23).
  std::vector<uint8_t> cut(payloads[0].begin(), payloads[0].end() - 1);
  EXPECT_EQ(decode(cut).code(), ErrorCode::kInvalidInput);
  // An empty channel: the mode byte, rans_size 0, and zero bytes if any.
  TargetSet empty = oneChannel(400, 0);
  auto e = encodePackedChannels(empty, 1);
  ASSERT_TRUE(e.isOk());
  std::vector<std::vector<uint8_t>> ep = *e;
  ASSERT_TRUE(compactPayloads(empty, {}, no_tabs, ep).isOk());
  EXPECT_EQ(ep[0], (std::vector<uint8_t>{0, 0}));
  TargetSet back = emptied(empty);
  EXPECT_TRUE(decodePackedChannels(back, {ByteSpan{ep[0].data(), 2}}, {0}, {}, PackedVersion::k10).isOk());
  const std::vector<uint8_t> streams = {0, 1, 0};
  Status bad = decodePackedChannels(back, {ByteSpan{streams.data(), 3}}, {0}, {}, PackedVersion::k10);
  EXPECT_EQ(bad.message(), "target 't' channel position: packed payload of an empty channel has streams");
}

TEST(CompactFraming, ScalesTakeTheShiftThatShortensTheHeader) {
  // Target 1 repeats target 0: predictor 2 (or 3) with scales 1.0 (4096, two varint bytes
  // each). Shifted by 7 they are 32, one byte each, and predict exactly as well: the reference
  // field reads 1 * 8 + 7, and the three scales 0x40 (zigzag of 32).
  TargetSet s = oneChannel(900, 300);
  for (int32_t& v : s.targets[0].channels[0].quantized) v = v % 4;
  Target copy = s.targets[0];
  copy.name = "copy";
  s.targets.push_back(copy);
  ASSERT_TRUE(validateTargetSet(s).isOk());
  auto encoded = encodePackedChannels(s, 1);
  ASSERT_TRUE(encoded.isOk());
  std::vector<std::vector<uint8_t>> payloads = *encoded;
  const uint32_t predictor = payloads[1][0] & 0x0f;
  ASSERT_TRUE(predictor == rt::kPredictReference || predictor == rt::kPredictReferenceGradient) << predictor;
  const std::vector<uint8_t> before = payloads[1];
  ASSERT_EQ(std::vector<uint8_t>(before.begin() + 1, before.begin() + 8),
            (std::vector<uint8_t>{1, 0x80, 0x40, 0x80, 0x40, 0x80, 0x40}));  // 9.0: ref 1, 8192 x 3
  std::vector<uint8_t> no_tabs;
  ASSERT_TRUE(compactPayloads(s, {}, no_tabs, payloads).isOk());
  EXPECT_EQ(std::vector<uint8_t>(payloads[1].begin() + 1, payloads[1].begin() + 5),
            (std::vector<uint8_t>{8 + 7, 0x40, 0x40, 0x40}));
  rt::PayloadHeader h;
  ASSERT_EQ(rt::readPayloadHeader(payloads[1].data(), payloads[1].size(), rt::kSparseQuantized, 3, &h, rt::kPayloadV10),
            nullptr);
  EXPECT_EQ(h.ref_distance, 1u);
  EXPECT_EQ(h.scale[0], 4096);
  EXPECT_EQ(h.scale[2], 4096);
  TargetSet back = emptied(s);
  std::vector<ByteSpan> spans = {{payloads[0].data(), payloads[0].size()}, {payloads[1].data(), payloads[1].size()}};
  ASSERT_TRUE(decodePackedChannels(back, spans, {300, 300}, {}, PackedVersion::k10).isOk());
  expectSameChannels(s, back);
  // A scale beyond 16.0 once shifted is out of range: 2^13 * 2^7 / 4096 = 32.
  std::vector<uint8_t> big = {payloads[1][0], 8 + 7, 0x80, 0x80, 0x01, 0x40, 0x40, 0, 0};
  EXPECT_STREQ(rt::readPayloadHeader(big.data(), big.size(), rt::kSparseQuantized, 3, &h, rt::kPayloadV10),
               "packed payload reference scale is out of range");
  // Reference distance 0 (the field 0 * 8 + 7) is malformed for predictors 2 and 3.
  std::vector<uint8_t> zero = {payloads[1][0], 7, 0x40, 0x40, 0x40, 0, 0};
  EXPECT_STREQ(rt::readPayloadHeader(zero.data(), zero.size(), rt::kSparseQuantized, 3, &h, rt::kPayloadV10),
               "packed payload has a malformed reference distance");
}

TEST(CompactFraming, TheWriterKeepsTheOlderFramingWhereItIsSmaller) {
  // One sparse-float channel of 218 random floats: its tables hold symbol counts and implied
  // symbols above 16, which 10.0's table coding writes in more bits than 9.0's, so the compact
  // payload is larger, and the writer keeps the file of the older framing, byte for byte.
  TargetSet s = oneChannel(900, 218);
  Channel& c = s.targets[0].channels[0];
  c.storage = Storage::kSparseFloat;
  c.step = 0;
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-0.01f, 0.01f);
  c.values.clear();
  for (size_t i = 0; i < c.quantized.size(); ++i) c.values.push_back(u(rng));
  c.quantized.clear();
  ASSERT_TRUE(validateTargetSet(s).isOk()) << validateTargetSet(s).message();
  auto encoded = encodePackedChannels(s, 1);
  ASSERT_TRUE(encoded.isOk());
  std::vector<std::vector<uint8_t>> payloads = *encoded;
  std::vector<uint8_t> no_tabs;
  ASSERT_TRUE(compactPayloads(s, {}, no_tabs, payloads).isOk());
  EXPECT_GT(payloads[0].size(), (*encoded)[0].size());
  WriteOptions older;
  older.packed = true;
  older.compact_framing = false;
  auto v9 = writeTargetFile(s, older);
  auto v10 = writeTargetFile(s, WriteOptions{true});
  ASSERT_TRUE(v9.isOk() && v10.isOk());
  EXPECT_EQ(*v10, *v9);
  EXPECT_LT((*v10)[4], 10);
}

}  // namespace
