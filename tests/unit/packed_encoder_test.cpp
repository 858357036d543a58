// PackedChannelEncoder (one target at a time) gives the payloads of encodePackedChannels, and
// the writer given those payloads and the prebuilt graph writes the same file.
#include <gtest/gtest.h>

#include <atomic>
#include <random>
#include <thread>

#include "morphpack/codec.h"
#include "morphpack/formats/target_file.h"
#include "morphpack/prediction_graph.h"

using namespace morphpack;

namespace {

// A strip of quads mirrored in x (x = -(w-1)/2 .. (w-1)/2), with a bulge in z.
Mesh strip(uint32_t w, uint32_t h) {
  Mesh m;
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x) {
      const float cx = float(x) - float(w - 1) / 2;
      m.positions.insert(m.positions.end(), {cx, float(y), 0.02f * cx * cx});
    }
  for (uint32_t y = 0; y + 1 < h; ++y)
    for (uint32_t x = 0; x + 1 < w; ++x) {
      m.face_sizes.push_back(4);
      for (uint32_t v : {y * w + x, y * w + x + 1, (y + 1) * w + x + 1, (y + 1) * w + x}) m.face_indices.push_back(v);
    }
  return m;
}

// Sparse-quantized targets over `mesh` (an _L/_R pair, a symmetric one, noise) and one dense
// float target, so that every predictor family is tried.
TargetSet rig(const Mesh& mesh, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int32_t> noise(-3, 3);
  TargetSet s;
  s.bases.push_back(fingerprintMesh(mesh));
  const uint32_t vc = mesh.vertexCount();
  auto sparse = [&](const std::string& name, float side, bool symmetric) {
    Target t;
    t.name = name;
    Channel c;
    c.storage = Storage::kSparseQuantized;
    c.step = 0.001f;
    for (uint32_t i = 0; i < vc; ++i) {
      const float x = mesh.positions[3 * i] * side, y = mesh.positions[3 * i + 1];
      const float d = symmetric ? y * y / 4 : (x - 5) * (x - 5) + (y - 6) * (y - 6);
      if (d > 30) continue;
      const int32_t a = int32_t(200 * (1 - d / 30));
      c.indices.push_back(i);
      c.quantized.insert(c.quantized.end(), {int32_t(side) * a + noise(rng), a / 2 + noise(rng), noise(rng)});
    }
    t.channels.push_back(c);
    s.targets.push_back(t);
  };
  sparse("blink_L", 1, false);
  sparse("blink_R", -1, false);
  sparse("jaw", 1, true);
  sparse("blink2_L", 1, false);
  Target dense;
  dense.name = "float";
  Channel c;
  c.storage = Storage::kDenseFloat;
  for (uint32_t i = 0; i < vc * 3; ++i) c.values.push_back(0.001f * float(noise(rng)));
  dense.channels.push_back(c);
  s.targets.push_back(dense);
  EXPECT_TRUE(validateTargetSet(s).isOk()) << validateTargetSet(s).message();
  return s;
}

EncodedChannels encodeInTurn(const TargetSet& full, const std::vector<const PredictionGraph*>& graphs,
                             unsigned threads, bool graph_contexts = false, bool shared_tables = false) {
  PackedChannelEncoder encoder(full.bases, graphs, threads, graph_contexts, shared_tables);
  TargetSet growing;  // targets arrive one by one, as in morph-build
  growing.targets.reserve(full.targets.size());
  // With threads, a helper encodes what is waiting while targets are added (morph-build's
  // readers between targets).
  std::atomic<bool> adding{true};
  std::thread helper([&] {
    while (adding.load() || encoder.encodeWaiting()) {
      if (threads > 1) encoder.encodeWaiting();
    }
  });
  for (size_t t = 0; t < full.targets.size(); ++t) {
    growing.targets.push_back(full.targets[t]);
    Status s = encoder.add(growing.targets.back());
    EXPECT_TRUE(s.isOk()) << s.message();
  }
  adding = false;
  helper.join();
  EXPECT_EQ(encoder.targetCount(), full.targets.size());
  auto encoded = encoder.finish();
  EXPECT_TRUE(encoded.isOk()) << encoded.status().message();
  return encoded.isOk() ? *encoded : EncodedChannels();
}

}  // namespace

TEST(PackedChannelEncoder, GivesThePayloadsOfEncodePackedChannels) {
  const Mesh mesh = strip(31, 20);
  const TargetSet s = rig(mesh, 5);
  auto graph = buildPredictionGraph(mesh);
  ASSERT_TRUE(graph.isOk()) << graph.status().message();
  for (bool with_graph : {false, true})
    for (bool contexts : {false, true}) {
      std::vector<const PredictionGraph*> graphs;
      if (with_graph) graphs = {&*graph};
      std::vector<uint64_t> without;
      auto whole = encodePackedChannels(s, 2, graphs, &without, contexts);
      ASSERT_TRUE(whole.isOk()) << whole.status().message();
      // Graph contexts only where a graph predictor is used.
      EXPECT_EQ(std::any_of(whole->begin(), whole->end(), [](const std::vector<uint8_t>& p) { return payloadUsesGraphContexts(p); }),
                with_graph && contexts);
      for (unsigned threads : {1u, 2u, 3u}) {
        EncodedChannels inTurn = encodeInTurn(s, graphs, threads, contexts);
        EXPECT_EQ(inTurn.payloads, *whole) << "graph " << with_graph << " contexts " << contexts << " threads " << threads;
        EXPECT_EQ(inTurn.bytes_without_graph, without) << "graph " << with_graph << " contexts " << contexts << " threads " << threads;
      }
    }
}

TEST(PackedChannelEncoder, TheWriterGivenItsPayloadsWritesTheSameFile) {
  const Mesh mesh = strip(31, 20);
  const TargetSet s = rig(mesh, 9);
  auto graph = buildPredictionGraph(mesh);
  ASSERT_TRUE(graph.isOk());
  for (bool force : {false, true})
    for (bool contexts : {false, true})
      for (bool shared : {false, true})
        for (bool compact : {false, true}) {
          WriteOptions wo;
          wo.packed = true;
          wo.prediction_bases = {&mesh};
          wo.force_version2 = force;
          wo.graph_contexts = contexts;
          wo.shared_tables = shared;
          wo.compact_framing = compact;
          auto plain = writeTargetFile(s, wo);
          ASSERT_TRUE(plain.isOk()) << plain.status().message();
          EncodedChannels encoded = encodeInTurn(s, {&*graph}, 2, contexts, shared);
          wo.prediction_graphs = {&*graph};
          wo.encoded = &encoded;
          auto given = writeTargetFile(s, wo);
          ASSERT_TRUE(given.isOk()) << given.status().message();
          EXPECT_EQ(*given, *plain) << "force " << force << " contexts " << contexts << " shared " << shared
                                    << " compact " << compact;
          EXPECT_EQ(encoded.shared_tables.empty(), !shared) << "the rig's 9 targets share tables";
          if (force) {
            EXPECT_EQ(given->at(4), compact ? 10 : shared ? 7 : contexts ? 6 : 2) << "the major version";
          }
          // Payloads with shared tables need write options that allow them.
          if (shared) {
            wo.shared_tables = false;
            auto refused = writeTargetFile(s, wo);
            ASSERT_FALSE(refused.isOk());
            EXPECT_EQ(refused.status().code(), ErrorCode::kUsage);
            EXPECT_EQ(refused.status().message(), "pack: the encoded payloads use shared tables, the write options do not allow them");
            wo.shared_tables = true;
          }
          // Payloads with graph contexts need write options that allow them. (With shared
          // tables this rig's channels take the version 1 contexts.)
          const bool any_contexts = std::any_of(encoded.payloads.begin(), encoded.payloads.end(),
                                                [](const std::vector<uint8_t>& p) { return payloadUsesGraphContexts(p); });
          EXPECT_EQ(any_contexts, contexts && !shared) << "force " << force << " shared " << shared;
          if (any_contexts) {
            wo.graph_contexts = false;
            auto refused = writeTargetFile(s, wo);
            ASSERT_FALSE(refused.isOk());
            EXPECT_EQ(refused.status().code(), ErrorCode::kUsage);
            EXPECT_EQ(refused.status().message(), "pack: the encoded payloads use graph contexts, the write options do not allow them");
          }
        }
  // Format 1.0 payloads without prediction bases.
  auto v1 = writeTargetFile(s, WriteOptions{true});
  ASSERT_TRUE(v1.isOk());
  EncodedChannels encoded = encodeInTurn(s, {}, 1);
  WriteOptions wo;
  wo.packed = true;
  wo.encoded = &encoded;
  auto given = writeTargetFile(s, wo);
  ASSERT_TRUE(given.isOk());
  EXPECT_EQ(*given, *v1);
  // Without prediction bases, an encoder with shared tables gives the writer both files to
  // compare (format 9.0: TABS without GRPH, and the channels with their own tables): the same
  // file, on any thread count, without a second encoding.
  for (unsigned threads : {1u, 3u}) {
    EncodedChannels tables = encodeInTurn(s, {}, threads, false, true);
    EXPECT_TRUE(tables.tables_without_graph);
    ASSERT_FALSE(tables.shared_tables.empty()) << "the rig's channels share tables without a graph";
    EXPECT_EQ(tables.unshared, encoded.payloads);
    EXPECT_NE(tables.payloads, tables.unshared);
    wo.encoded = &tables;
    auto from_tables = writeTargetFile(s, wo);
    ASSERT_TRUE(from_tables.isOk()) << from_tables.status().message();
    EXPECT_EQ(*from_tables, *v1) << "threads " << threads;
    // Formats 1.0 to 8.0 have no TABS without GRPH.
    WriteOptions old = wo;
    old.plain_payloads = false;
    old.compact_framing = false;
    auto refused = writeTargetFile(s, old);
    ASSERT_FALSE(refused.isOk());
    EXPECT_EQ(refused.status().code(), ErrorCode::kUsage);
    EXPECT_EQ(refused.status().message(),
              "pack: the encoded payloads share tables without a graph, the write options do not allow them");
  }
  {
    TargetFileInfo info;
    ASSERT_TRUE(readTargetFile(v1->data(), v1->size(), &info).isOk());
    EXPECT_EQ(info.version_major, 10u);  // 9.0's TABS without GRPH, in the compact framing
    ASSERT_GE(info.sections.size(), 3u);
    EXPECT_EQ(info.sections[2].type, "TABS");
  }
  // With a graph the encoder's tables are those of the file with the graph.
  EncodedChannels with_graph = encodeInTurn(s, {&*graph}, 2, false, true);
  EXPECT_FALSE(with_graph.tables_without_graph);
  EXPECT_TRUE(with_graph.unshared.empty());
  wo.encoded = &encoded;
  // Payloads of another set are refused before anything is written.
  encoded.payloads.pop_back();
  auto short_by_one = writeTargetFile(s, wo);
  ASSERT_FALSE(short_by_one.isOk());
  EXPECT_EQ(short_by_one.status().code(), ErrorCode::kInternal);
  EXPECT_EQ(short_by_one.status().message(), "pack: 4 payloads encoded for 5 channels");
}

TEST(PackedChannelEncoder, RefusesBadTargetsAndGraphs) {
  const Mesh mesh = strip(9, 6);
  const TargetSet s = rig(mesh, 1);
  // A target with an index beyond its base is refused as validateTargetSet refuses it.
  TargetSet bad = s;
  bad.targets[1].channels[0].indices.back() = mesh.vertexCount();
  PackedChannelEncoder encoder(s.bases, {}, 2);
  ASSERT_TRUE(encoder.add(s.targets[0]).isOk());
  EXPECT_EQ(encoder.add(bad.targets[1]).code(), ErrorCode::kInvalidInput);
  auto done = encoder.finish();
  ASSERT_TRUE(done.isOk());
  EXPECT_EQ(done->payloads.size(), 1u);
  // A graph of another vertex count: every add() and finish() fail, naming it.
  auto other = buildPredictionGraph(strip(5, 5));
  ASSERT_TRUE(other.isOk());
  PackedChannelEncoder wrong(s.bases, {&*other}, 2);
  Status st = wrong.add(s.targets[0]);
  EXPECT_EQ(st.code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(st.message(), "pack: the prediction graph of base 0 has 25 vertices, the base 54");
  EXPECT_FALSE(wrong.finish().isOk());
}
