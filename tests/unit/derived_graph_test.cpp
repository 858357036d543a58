// Derived prediction graphs (format 5.0): the file stores each graph's mirror map and the
// decoders derive the neighbours from the base mesh they are given (docs/format.md "GRPH",
// docs/format-packed.md "Format 5.0: derived graphs").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "face_testdata.h"
#include "morphpack/codec.h"
#include "morphpack/formats/file_io.h"
#include "morphpack/formats/mesh_io.h"
#include "morphpack/formats/target_file.h"
#include "morphpack/prediction_graph.h"
#include "morphpack/runtime.h"

using namespace morphpack;

namespace {

using testing_data::expectSameChannels;
using testing_data::faceMesh;
using testing_data::testdata;

uint16_t majorOf(const std::vector<uint8_t>& file) { return uint16_t(file[4] | file[5] << 8); }

// The bytes of every section of `type`, in file order.
std::vector<std::vector<uint8_t>> sectionsOf(const std::vector<uint8_t>& file, const std::string& type,
                                             const ReadOptions& ro) {
  TargetFileInfo info;
  Result<TargetSet> s = readTargetFile(file.data(), file.size(), &info, ro);
  EXPECT_TRUE(s.isOk()) << s.status().message();
  std::vector<std::vector<uint8_t>> out;
  for (const SectionInfo& sec : info.sections)
    if (sec.type == type) out.emplace_back(file.begin() + long(sec.offset), file.begin() + long(sec.offset + sec.size));
  return out;
}

struct Files {
  Mesh mesh;
  TargetSet set;
  std::vector<uint8_t> stored, derived;
};

// The quantized face rig written with its graph stored (2.0) and derived (5.0), both forced.
Files faceFiles() {
  Files f;
  f.mesh = faceMesh();
  const std::vector<uint8_t> golden = testdata("golden/face.quantize.v2.mtp");
  Result<TargetSet> s = readTargetFile(golden.data(), golden.size());
  EXPECT_TRUE(s.isOk()) << s.status().message();
  f.set = *s;
  WriteOptions wo;
  wo.packed = true;
  wo.prediction_bases = {&f.mesh};
  wo.force_version2 = true;
  wo.graph_contexts = false;  // formats 2.0 and 5.0 (6.0: graph_context_test.cpp)
  wo.shared_tables = false;   // (7.0: shared_tables_test.cpp)
  wo.plain_payloads = false;
  wo.compact_framing = false;
  Result<std::vector<uint8_t>> stored = writeTargetFile(f.set, wo);
  EXPECT_TRUE(stored.isOk());
  f.stored = *stored;
  wo.derive_graphs = true;
  WriteReport report;
  wo.report = &report;
  Result<std::vector<uint8_t>> derived = writeTargetFile(f.set, wo);
  EXPECT_TRUE(derived.isOk());
  f.derived = *derived;
  EXPECT_EQ(report.version_major, 5u);
  EXPECT_EQ(report.reason, "format 5.0 (derived prediction graph): forced (--force-v2)");
  return f;
}

}  // namespace

TEST(DerivedGraph, SameChannelsAsTheStoredGraphWithOnlyTheMirrorMapInTheFile) {
  const Files f = faceFiles();
  EXPECT_EQ(f.stored, testdata("golden/face.quantize.v2.mtp"));
  // The golden of format 5.0 (scripts/regen-packed-goldens.sh: morph-pack --base --graph faces
  // --force-v2 of the quantized face).
  EXPECT_EQ(f.derived, testdata("golden/face.quantize.v5.mtp"));
  EXPECT_EQ(majorOf(f.stored), 2u);
  EXPECT_EQ(majorOf(f.derived), 5u);
  ReadOptions ro;
  ro.base_meshes = {&f.mesh};
  // The payloads are byte for byte those of the stored graph: the encoder predicts from the
  // same graph; only the GRPH record differs (a kind byte and the mirror symbols).
  EXPECT_EQ(sectionsOf(f.derived, "CHAN", ro), sectionsOf(f.stored, "CHAN", ro));
  const std::vector<std::vector<uint8_t>> g5 = sectionsOf(f.derived, "GRPH", ro);
  const std::vector<std::vector<uint8_t>> g2 = sectionsOf(f.stored, "GRPH", ro);
  ASSERT_EQ(g5.size(), 1u);
  ASSERT_EQ(g2.size(), 1u);
  EXPECT_LT(g5[0].size(), g2[0].size());
  ASSERT_GT(g5[0].size(), 12u);
  EXPECT_EQ(g5[0][12], rt::kGraphDerived);  // after graph_count, base and size
  Result<PredictionGraph> built = buildPredictionGraph(f.mesh);
  ASSERT_TRUE(built.isOk());
  const std::vector<uint8_t> mirror_record = encodePredictionGraph(*built, true);
  EXPECT_EQ(std::vector<uint8_t>(g5[0].begin() + 13, g5[0].end()), mirror_record);
  TargetFileInfo info;
  Result<TargetSet> read = readTargetFile(f.derived.data(), f.derived.size(), &info, ro);
  ASSERT_TRUE(read.isOk()) << read.status().message();
  EXPECT_EQ(info.version_major, 5u);
  expectSameChannels(*read, f.set);
  // Re-packing what was read gives the same file again.
  WriteOptions wo;
  wo.packed = true;
  wo.prediction_bases = {&f.mesh};
  wo.force_version2 = true;
  wo.derive_graphs = true;
  wo.graph_contexts = false;
  wo.shared_tables = false;
  wo.plain_payloads = false;
  wo.compact_framing = false;
  Result<std::vector<uint8_t>> again = writeTargetFile(*read, wo);
  ASSERT_TRUE(again.isOk());
  EXPECT_EQ(*again, f.derived);
}

TEST(DerivedGraph, ReadingWithoutTheBaseMeshOrWithAnotherIsAUsageErrorNamingTheBase) {
  const Files f = faceFiles();
  Result<TargetSet> none = readTargetFile(f.derived.data(), f.derived.size());
  ASSERT_FALSE(none.isOk());
  EXPECT_EQ(none.status().code(), ErrorCode::kUsage);
  EXPECT_EQ(none.status().message(),
            "base 0 ('', 770 vertices) has a prediction graph derived from its mesh's faces (format 5.0 and later): give that "
            "mesh (--base-mesh FILE)");
  Mesh moved = f.mesh;
  moved.positions[0] += 1.0f;
  ReadOptions ro;
  ro.base_meshes = {&moved};
  Result<TargetSet> other = readTargetFile(f.derived.data(), f.derived.size(), nullptr, ro);
  ASSERT_FALSE(other.isOk());
  EXPECT_EQ(other.status().code(), ErrorCode::kUsage);
  EXPECT_EQ(other.status().message(), none.status().message());
  // Meshes that match no base are ignored; the matching one is found among them.
  ro.base_meshes = {&moved, &f.mesh};
  EXPECT_TRUE(readTargetFile(f.derived.data(), f.derived.size(), nullptr, ro).isOk());
}

TEST(DerivedGraph, RuntimeNeedsTheBaseMeshChecksItAndThenDecodesAsTheStoredFile) {
  const Files f = faceFiles();
  rt::TargetFile stored, derived;
  std::string error;
  ASSERT_TRUE(stored.open(f.stored.data(), f.stored.size(), &error)) << error;
  ASSERT_TRUE(derived.open(f.derived.data(), f.derived.size(), &error)) << error;
  EXPECT_EQ(derived.versionMajor(), 5u);
  EXPECT_FALSE(stored.needsBaseMesh(0));
  EXPECT_TRUE(derived.needsBaseMesh(0));
  std::vector<uint64_t> scratch((derived.scratchBytes() + 7) / 8);
  rt::SparseTargets a, b;
  EXPECT_FALSE(derived.decodeTargets(0, rt::kPosition, &b, scratch.data(), scratch.size() * 8, &error));
  EXPECT_NE(error.find("derived from the base mesh's faces (format 5.0 and later): give the mesh first (setBaseMesh)"),
            std::string::npos)
      << error;
  const Mesh& m = f.mesh;
  Mesh moved = m;
  moved.positions[4] = -moved.positions[4] + 1.0f;
  error.clear();
  EXPECT_FALSE(derived.setBaseMesh(0, moved.positions.data(), moved.vertexCount(), moved.face_sizes.data(),
                                   moved.face_sizes.size(), moved.face_indices.data(), moved.face_indices.size(), &error));
  EXPECT_EQ(error, "the mesh given for base 0 is not the base the file was packed from (vertex count, position or "
                   "topology hash differ)");
  EXPECT_FALSE(derived.setBaseMesh(0, m.positions.data(), m.vertexCount(), m.face_sizes.data(), m.face_sizes.size(),
                                   m.face_indices.data(), m.face_indices.size() - 1, &error));
  EXPECT_TRUE(derived.needsBaseMesh(0));
  EXPECT_FALSE(derived.setBaseMesh(1, m.positions.data(), m.vertexCount(), m.face_sizes.data(), m.face_sizes.size(),
                                   m.face_indices.data(), m.face_indices.size(), &error));
  EXPECT_EQ(error, "base 1 is not in the file");
  ASSERT_TRUE(derived.setBaseMesh(0, m.positions.data(), m.vertexCount(), m.face_sizes.data(), m.face_sizes.size(),
                                  m.face_indices.data(), m.face_indices.size(), &error))
      << error;
  EXPECT_FALSE(derived.needsBaseMesh(0));
  // Given again: nothing to do.
  EXPECT_TRUE(derived.setBaseMesh(0, nullptr, 0, nullptr, 0, nullptr, 0, &error));
  ASSERT_TRUE(stored.decodeTargets(0, rt::kPosition, &a, scratch.data(), scratch.size() * 8, &error)) << error;
  ASSERT_TRUE(derived.decodeTargets(0, rt::kPosition, &b, scratch.data(), scratch.size() * 8, &error)) << error;
  EXPECT_EQ(a.indices, b.indices);
  EXPECT_EQ(a.values, b.values);
  std::vector<float> w(f.set.targets.size(), 0.5f), x(size_t(m.vertexCount()) * 3, 0.0f), y = x;
  ASSERT_TRUE(stored.accumulate(0, rt::kPosition, w.data(), x.data(), scratch.data(), scratch.size() * 8, &error));
  ASSERT_TRUE(derived.accumulate(0, rt::kPosition, w.data(), y.data(), scratch.data(), scratch.size() * 8, &error));
  EXPECT_EQ(0, std::memcmp(x.data(), y.data(), x.size() * 4));
}

TEST(DerivedGraph, NeighbourRuleOnPolygonsAndCoincidentCorners) {
  // Two quads 0-1-2-3 and 1-4-5-2 sharing the edge 1-2; vertex 6 sits exactly where 4 is (a
  // seam, with -0 against +0) and belongs to a triangle 6-7-5.
  const float pos[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 2, 0, 0, 2, 1, 0, 2, -0.0f, 0, 3, 0, 0};
  const uint32_t sizes[] = {4, 4, 3};
  const uint32_t idx[] = {0, 1, 2, 3, 1, 4, 5, 2, 6, 7, 5};
  std::vector<uint32_t> first, nb;
  ASSERT_EQ(rt::buildNeighbours(pos, 8, sizes, 3, idx, 11, &first, &nb), nullptr);
  // 6 takes its coincident lower vertex 4 alone; 4 (the first of its position) takes the first
  // vertices of the positions its corners (4 and 6) share edges with: 1, 5 (and 7 is above it);
  // 7 takes the first vertices of the positions it shares edges with below it: 4 (for 6) and 5.
  const std::vector<std::vector<uint32_t>> want = {{}, {0}, {1}, {2, 0}, {1}, {4, 2}, {4}, {5, 4}};
  ASSERT_EQ(first.size(), 9u);
  for (uint32_t v = 0; v < 8; ++v)
    EXPECT_EQ(std::vector<uint32_t>(nb.begin() + first[v], nb.begin() + first[v + 1]), want[v]) << "vertex " << v;
  EXPECT_STREQ(rt::buildNeighbours(pos, 7, sizes, 3, idx, 11, &first, &nb), "prediction graph: face index out of range");
  EXPECT_STREQ(rt::buildNeighbours(pos, 8, sizes, 3, idx, 10, &first, &nb), "prediction graph: face list is truncated");
  // Triangles when there are no face sizes: 0-1-2, 0-2-3.
  const uint32_t tri[] = {0, 1, 2, 0, 2, 3};
  ASSERT_EQ(rt::buildNeighbours(pos, 4, nullptr, 2, tri, 6, &first, &nb), nullptr);
  EXPECT_EQ(nb, (std::vector<uint32_t>{0, 1, 0, 2, 0}));
  EXPECT_EQ(first, (std::vector<uint32_t>{0, 0, 1, 3, 5}));
  // The library's graph uses the same rule.
  Mesh mesh;
  mesh.positions.assign(pos, pos + 24);
  mesh.face_sizes.assign(sizes, sizes + 3);
  mesh.face_indices.assign(idx, idx + 11);
  PredictionGraph g;
  ASSERT_TRUE(buildGraphNeighbours(mesh, g).isOk());
  ASSERT_EQ(rt::buildNeighbours(pos, 8, sizes, 3, idx, 11, &first, &nb), nullptr);
  EXPECT_EQ(g.first, first);
  EXPECT_EQ(g.neighbours, nb);
  // The fingerprint hashes are the runtime's.
  const BaseFingerprint fp = fingerprintMesh(mesh);
  EXPECT_EQ(fp.position_hash, rt::positionHash(pos, 8));
  EXPECT_EQ(fp.topology_hash, rt::topologyHash(sizes, 3, idx));
}

TEST(DerivedGraph, ReadersRejectBadKindBytes) {
  const Files f = faceFiles();
  ReadOptions ro;
  ro.base_meshes = {&f.mesh};
  TargetFileInfo info;
  ASSERT_TRUE(readTargetFile(f.derived.data(), f.derived.size(), &info, ro).isOk());
  const SectionInfo grph = info.sections[2];
  ASSERT_EQ(grph.type, "GRPH");
  std::vector<uint8_t> bad = f.derived;
  bad[grph.offset + 12] = 2;
  // Fix the section checksum (entry 2 of the table: type, crc, ...) and the table checksum.
  const size_t entry = 32 + 24 * 2;
  const uint32_t crc = crc32(bad.data() + grph.offset, grph.size);
  for (int i = 0; i < 4; ++i) bad[entry + 4 + i] = uint8_t(crc >> (8 * i));
  uint32_t tcrc = crc32(bad.data(), 24);
  tcrc = crc32(bad.data() + 32, 24 * info.sections.size(), tcrc);
  for (int i = 0; i < 4; ++i) bad[24 + i] = uint8_t(tcrc >> (8 * i));
  Result<TargetSet> r = readTargetFile(bad.data(), bad.size(), nullptr, ro);
  ASSERT_FALSE(r.isOk());
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(r.status().message(), "'GRPH' section: base 0: unknown graph record kind 2");
  rt::TargetFile tf;
  std::string error;
  EXPECT_FALSE(tf.open(bad.data(), bad.size(), &error));
  EXPECT_EQ(error, "'GRPH' section: unknown graph record kind");
}

namespace {

// A 24 x 24 grid over x, y in [-1, 1] (mirror-symmetric in x) whose vertices are numbered in a
// shuffled order, so that its mirror map costs about as much as the vertices' count; and
// smooth targets that are not symmetric, so that the mirror predicts nothing.
void scrambledGrid(Mesh& mesh, TargetSet& set) {
  const uint32_t side = 24, vc = side * side;
  std::vector<uint32_t> id(vc);
  for (uint32_t i = 0; i < vc; ++i) id[i] = i;
  std::mt19937 rng(77);
  std::shuffle(id.begin(), id.end(), rng);
  mesh.positions.assign(size_t(vc) * 3, 0.0f);
  for (uint32_t r = 0; r < side; ++r)
    for (uint32_t c = 0; c < side; ++c) {
      const uint32_t v = id[r * side + c];
      mesh.positions[3 * v] = -1.0f + 2.0f * float(c) / float(side - 1);
      mesh.positions[3 * v + 1] = -1.0f + 2.0f * float(r) / float(side - 1);
    }
  for (uint32_t r = 0; r + 1 < side; ++r)
    for (uint32_t c = 0; c + 1 < side; ++c) {
      mesh.face_sizes.push_back(4);
      for (uint32_t k : {r * side + c, r * side + c + 1, (r + 1) * side + c + 1, (r + 1) * side + c})
        mesh.face_indices.push_back(id[k]);
    }
  set.bases.push_back(fingerprintMesh(mesh));
  for (int t = 0; t < 4; ++t) {
    Target target;
    target.name = "wave" + std::to_string(t);
    Channel ch;
    ch.storage = Storage::kSparseQuantized;
    ch.components = 3;
    ch.step = 0.001f;
    ch.error_bound = 0.0005;
    for (uint32_t v = 0; v < vc; ++v) {
      ch.indices.push_back(v);
      const float x = mesh.positions[3 * v], y = mesh.positions[3 * v + 1];
      for (int k = 0; k < 3; ++k)
        ch.quantized.push_back(int32_t(std::lround(400.0 * std::sin(1.3 * x + 0.7 * y * (k + 1) + t + 0.4 * x * y))));
    }
    target.channels.push_back(ch);
    set.targets.push_back(target);
  }
}

}  // namespace

TEST(DerivedGraph, WriterDropsTheMirrorMapWhereItCostsMoreThanItSaves) {
  Mesh mesh;
  TargetSet set;
  scrambledGrid(mesh, set);
  ASSERT_TRUE(validateTargetSet(set).isOk()) << validateTargetSet(set).message();
  Result<PredictionGraph> graph = buildPredictionGraph(mesh);
  ASSERT_TRUE(graph.isOk());
  const size_t mirrored = size_t(std::count_if(graph->mirror.begin(), graph->mirror.end(),
                                               [](uint32_t m) { return m != kNoMirror; }));
  EXPECT_EQ(mirrored, 576u);
  for (bool derive : {false, true}) {
    WriteOptions wo;
    wo.packed = true;
    wo.prediction_bases = {&mesh};
    wo.derive_graphs = derive;
    wo.graph_contexts = false;  // formats 2.0 and 5.0
    wo.shared_tables = false;
    wo.plain_payloads = false;
    wo.compact_framing = false;
    wo.two_references = false;
    WriteReport report;
    wo.report = &report;
    Result<std::vector<uint8_t>> chosen = writeTargetFile(set, wo);
    ASSERT_TRUE(chosen.isOk()) << chosen.status().message();
    // The file with the mirror map, as the writer would give it without the choice: the graph
    // passed in by the caller counts as built, and the choice is not made when forced.
    wo.force_version2 = true;
    wo.report = nullptr;
    Result<std::vector<uint8_t>> with_mirror = writeTargetFile(set, wo);
    ASSERT_TRUE(with_mirror.isOk());
    EXPECT_LT(chosen->size(), with_mirror->size()) << "derive " << derive;
    ReadOptions ro;
    ro.base_meshes = {&mesh};
    TargetFileInfo info;
    Result<TargetSet> back = readTargetFile(chosen->data(), chosen->size(), &info, ro);
    ASSERT_TRUE(back.isOk()) << back.status().message();
    expectSameChannels(*back, set);
    EXPECT_EQ(info.version_major, derive ? 5u : 2u);
    ASSERT_EQ(info.sections[2].type, "GRPH");
    const size_t rec = info.sections[2].offset + 12 + (derive ? 1 : 0);
    Result<PredictionGraph> stored =
        decodePredictionGraph({chosen->data() + rec, size_t(info.sections[2].size) - 12 - (derive ? 1 : 0)}, 576, derive);
    ASSERT_TRUE(stored.isOk()) << stored.status().message();
    EXPECT_TRUE(std::all_of(stored->mirror.begin(), stored->mirror.end(), [](uint32_t m) { return m == kNoMirror; }));
    // "With it": the file the writer would have chosen with the mirror map, the graph file or,
    // when that is not smaller, the one without graphs.
    WriteOptions plain_options;
    plain_options.packed = true;
    plain_options.shared_tables = false;  // as the file without graphs of `wo`
    plain_options.plain_payloads = false;
    plain_options.compact_framing = false;
    Result<std::vector<uint8_t>> plain = writeTargetFile(set, plain_options);
    ASSERT_TRUE(plain.isOk());
    const size_t with_it = std::min(with_mirror->size(), plain->size());
    const std::string tail = "; without the mirror map (" + std::to_string(with_it) + " bytes with it)";
    ASSERT_GE(report.reason.size(), tail.size());
    EXPECT_EQ(report.reason.substr(report.reason.size() - tail.size()), tail) << report.reason;
    EXPECT_EQ(report.version_major, derive ? 5u : 2u);
  }
}
