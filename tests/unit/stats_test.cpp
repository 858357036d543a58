// Unit tests of lib/src/stats.cpp: size accounting, error measurement, blends and gates.
#include "morphpack/stats.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "morphpack/formats/target_file.h"
#include "morphpack/quantize.h"

namespace morphpack {
namespace {

// A 4-vertex base: a unit square in z = 0 (two triangles), normals +z.
Mesh squareMesh() {
  Mesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  m.face_sizes = {3, 3};
  m.face_indices = {0, 1, 2, 0, 2, 3};
  VertexAttribute n;
  n.semantic = Semantic::kNormal;
  n.components = 3;
  n.values = {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
  m.attributes.push_back(n);
  return m;
}

Channel sparse(Semantic s, std::vector<uint32_t> idx, std::vector<float> vals, double bound = 0) {
  Channel c;
  c.semantic = s;
  c.storage = Storage::kSparseFloat;
  c.indices = std::move(idx);
  c.values = std::move(vals);
  c.error_bound = bound;
  return c;
}

TargetSet oneBase() {
  TargetSet set;
  set.bases.push_back(fingerprintMesh(squareMesh()));
  return set;
}

Target target(const std::string& name, std::vector<Channel> channels) {
  Target t;
  t.name = name;
  t.channels = std::move(channels);
  return t;
}

FileLayout layoutOf(const TargetFileInfo& info) {
  FileLayout l{info.file_size, info.packed(), {}, info.channel_sections};
  for (const SectionInfo& s : info.sections) l.sections.push_back({s.type, s.offset, s.size});
  return l;
}

struct Read {
  TargetSet set;
  FileLayout layout;
};
Read roundTrip(const TargetSet& set, bool packed) {
  WriteOptions wo;
  wo.packed = packed;
  auto bytes = writeTargetFile(set, wo);
  EXPECT_TRUE(bytes.isOk()) << bytes.status().message();
  TargetFileInfo info;
  auto back = readTargetFile(bytes->data(), bytes->size(), &info);
  EXPECT_TRUE(back.isOk()) << back.status().message();
  return {*back, layoutOf(info)};
}

uint64_t sumOfParts(const SizeReport& r) {
  return r.header_table_bytes + r.base_section_bytes + r.targets_section_bytes + r.payload_bytes +
         r.other_section_bytes + r.padding_bytes;
}

TEST(StatsSizes, PlainFileAddsUpAndSplitsIndices) {
  TargetSet set = oneBase();
  set.targets.push_back(target("smile", {sparse(Semantic::kPosition, {1, 3}, {0.5f, 0, 0, 0, 0.25f, 0})}));
  set.targets.push_back(target("blink", {sparse(Semantic::kPosition, {2}, {0, 0, 1})}));
  Read f = roundTrip(set, false);
  auto r = measureSizes(f.set, f.layout);
  ASSERT_TRUE(r.isOk()) << r.status().message();
  EXPECT_EQ(sumOfParts(*r), r->file_size);
  EXPECT_EQ(r->header_table_bytes, 32u + 24u * 4u);  // BASE, TGTS, 2 x CHAN
  ASSERT_EQ(r->targets.size(), 2u);
  const ChannelSize& c = r->targets[0].channels[0];
  EXPECT_EQ(c.entries, 2u);
  EXPECT_EQ(c.payload_bytes, 2u * 4 + 2u * 3 * 4);
  ASSERT_TRUE(c.index_bytes && c.value_bytes);
  EXPECT_EQ(*c.index_bytes, 8u);
  EXPECT_EQ(*c.value_bytes, 24u);
  EXPECT_EQ(c.dense_float_bytes, 4u * 3 * 4);
  EXPECT_EQ(c.sparse_float_bytes, 2u * 16);
  EXPECT_EQ(r->dense_float_bytes, 2u * 48);
  EXPECT_EQ(r->sparse_float_bytes, 3u * 16);
  // The second payload (12 + 4 = 16 bytes) after a 32-byte one: no gap; the BASE section is not
  // a multiple of 8 in general, so padding is whatever the layout says, and it is counted.
  uint64_t gaps = 0, prev = r->header_table_bytes;
  for (const LayoutSection& s : f.layout.sections) {
    gaps += s.offset - prev;
    prev = s.offset + s.size;
  }
  EXPECT_EQ(r->padding_bytes, gaps + (r->file_size - prev));
  EXPECT_EQ(r->section_roles[0], "base");
  EXPECT_EQ(r->section_roles[1], "targets");
  EXPECT_EQ(r->section_roles[2], "payload");
}

TEST(StatsSizes, PackedFileHasNoIndexSplit) {
  TargetSet set = oneBase();
  set.targets.push_back(target("smile", {sparse(Semantic::kPosition, {1, 3}, {0.5f, 0, 0, 0, 0.25f, 0})}));
  Read f = roundTrip(set, true);
  auto r = measureSizes(f.set, f.layout);
  ASSERT_TRUE(r.isOk()) << r.status().message();
  EXPECT_TRUE(r->packed);
  EXPECT_EQ(sumOfParts(*r), r->file_size);
  EXPECT_FALSE(r->targets[0].channels[0].index_bytes.has_value());
  EXPECT_FALSE(r->targets[0].channels[0].value_bytes.has_value());
}

TEST(StatsSizes, SparseBaselineUsesReferenceEntries) {
  TargetSet ref = oneBase();
  ref.targets.push_back(target("smile", {sparse(Semantic::kPosition, {0, 1, 3}, {1, 0, 0, 0.5f, 0, 0, 0, 0.25f, 0})}));
  TargetSet file = oneBase();
  file.targets.push_back(target("smile", {sparse(Semantic::kPosition, {0}, {1, 0, 0}, 0.5)}));
  Read f = roundTrip(file, false);
  SizeOptions so;
  so.reference = &ref;
  auto r = measureSizes(f.set, f.layout, so);
  ASSERT_TRUE(r.isOk());
  EXPECT_TRUE(r->sparse_from_reference);
  EXPECT_EQ(r->targets[0].channels[0].sparse_entries, 3u);
  EXPECT_EQ(r->sparse_float_bytes, 3u * 16);
  auto own = measureSizes(f.set, f.layout);
  EXPECT_EQ(own->sparse_float_bytes, 1u * 16);
}

TEST(StatsSizes, RejectsInconsistentLayout) {
  TargetSet set = oneBase();
  set.targets.push_back(target("smile", {sparse(Semantic::kPosition, {1}, {0.5f, 0, 0})}));
  Read f = roundTrip(set, false);
  FileLayout bad = f.layout;
  bad.sections[2].offset = 8;  // inside the table
  EXPECT_EQ(measureSizes(f.set, bad).status().code(), ErrorCode::kInvalidInput);
  bad = f.layout;
  bad.channel_sections.clear();
  EXPECT_EQ(measureSizes(f.set, bad).status().code(), ErrorCode::kInvalidInput);
}

TEST(StatsErrors, MeasuresUnionOfIndexSets) {
  TargetSet ref = oneBase();
  ref.targets.push_back(target("t", {sparse(Semantic::kPosition, {1, 2}, {1, 0, 0, 0, 3, 4})}));
  TargetSet file = oneBase();
  // v1: off by 0.5 in z; v2: missing (error 5); v3: only in the file (error 0.25).
  file.targets.push_back(target("t", {sparse(Semantic::kPosition, {1, 3}, {1, 0, 0.5f, 0, 0, 0.25f}, 1.0)}));
  ErrorOptions eo;
  eo.blends = false;
  auto r = measureErrors(file, ref, eo);
  ASSERT_TRUE(r.isOk()) << r.status().message();
  ASSERT_EQ(r->targets.size(), 1u);
  const ChannelError& c = r->targets[0].channels[0];
  EXPECT_DOUBLE_EQ(c.max_error, 5.0);
  EXPECT_EQ(c.worst_vertex, 2u);
  EXPECT_DOUBLE_EQ(c.mean_error, (0.5 + 5.0 + 0.25) / 4);
  EXPECT_DOUBLE_EQ(c.rms_error, std::sqrt((0.25 + 25.0 + 0.0625) / 4));
  ASSERT_TRUE(c.recorded_bound.has_value());
  EXPECT_TRUE(c.bound_exceeded);  // 5 > 1: the file lies about its bound
  EXPECT_FALSE(c.max_angle.has_value());
  EXPECT_FALSE(r->angles_measured);
  EXPECT_EQ(r->angles_note, "no base mesh given");
}

TEST(StatsErrors, QuantizedFileStaysWithinItsBound) {
  TargetSet ref = oneBase();
  ref.targets.push_back(target("t", {sparse(Semantic::kPosition, {0, 1, 2, 3},
                                            {0.123f, -0.456f, 0.789f, 1.5f, 0.01f, -0.02f, 0.3f, 0.3f, 0.3f,
                                             -0.7f, 0.2f, 0.05f})}));
  QuantizeOptions qo;
  qo.max_error = 0.01;
  auto q = quantizeDeltas(ref, qo);
  ASSERT_TRUE(q.isOk());
  auto r = measureErrors(*q, ref);
  ASSERT_TRUE(r.isOk());
  const ChannelError& c = r->targets[0].channels[0];
  EXPECT_GT(c.max_error, 0.0);
  EXPECT_LE(c.max_error, 0.01);
  EXPECT_LE(c.max_error, *c.recorded_bound);
  EXPECT_FALSE(c.bound_exceeded);
}

TEST(StatsErrors, RefusesMismatchedBaseAndMissingTarget) {
  TargetSet ref = oneBase();
  ref.targets.push_back(target("t", {sparse(Semantic::kPosition, {1}, {1, 0, 0})}));
  TargetSet file = oneBase();
  file.bases[0].position_hash ^= 1;
  file.targets.push_back(target("t", {sparse(Semantic::kPosition, {1}, {1, 0, 0})}));
  auto r = measureErrors(file, ref);
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput);
  EXPECT_NE(r.status().message().find("matches no base of the reference"), std::string::npos);

  TargetSet other = oneBase();
  other.targets.push_back(target("u", {sparse(Semantic::kPosition, {1}, {1, 0, 0})}));
  auto m = measureErrors(other, ref);
  EXPECT_EQ(m.status().code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(m.status().message(), "target 'u' is not in the reference");
}

TEST(StatsErrors, NormalAnglesNeedTheBaseMesh) {
  TargetSet ref = oneBase();
  ref.targets.push_back(target("t", {sparse(Semantic::kNormal, {0}, {0, 0, 0})}));
  TargetSet file = oneBase();
  // normalize((0,0,1) + (1,0,-1)) = (1,0,0): 90 degrees from the reference's (0,0,1).
  file.targets.push_back(target("t", {sparse(Semantic::kNormal, {0, 1}, {1, 0, -1, 0, 0, -1})}));
  Mesh mesh = squareMesh();
  ErrorOptions eo;
  eo.base_mesh = &mesh;
  auto r = measureErrors(file, ref, eo);
  ASSERT_TRUE(r.isOk()) << r.status().message();
  EXPECT_TRUE(r->angles_measured);
  const ChannelError& c = r->targets[0].channels[0];
  ASSERT_TRUE(c.max_angle.has_value());
  // v1 blends to a zero-length normal on the file side only: 180 degrees.
  EXPECT_NEAR(*c.max_angle, 180.0, 1e-9);
  EXPECT_EQ(c.worst_angle_vertex, 1u);
  EXPECT_NEAR(*c.mean_angle, (90.0 + 180.0) / 4, 1e-9);

  Mesh no_normals = squareMesh();
  no_normals.attributes.clear();
  eo.base_mesh = &no_normals;
  auto n = measureErrors(file, ref, eo);
  ASSERT_TRUE(n.isOk());
  EXPECT_FALSE(n->angles_measured);
  EXPECT_EQ(n->angles_note, "the base mesh has no normals");
  EXPECT_FALSE(n->targets[0].channels[0].max_angle.has_value());

  Mesh moved = squareMesh();
  moved.positions[0] = 0.5f;
  eo.base_mesh = &moved;
  EXPECT_EQ(measureErrors(file, ref, eo).status().code(), ErrorCode::kInvalidInput);
}

TEST(StatsBlends, AllAtOneSumsSignedErrors) {
  TargetSet ref = oneBase();
  ref.targets.push_back(target("a", {sparse(Semantic::kPosition, {1}, {1, 0, 0})}));
  ref.targets.push_back(target("b", {sparse(Semantic::kPosition, {1}, {0, 1, 0})}));
  TargetSet file = oneBase();
  file.targets.push_back(target("a", {sparse(Semantic::kPosition, {1}, {1.5f, 0, 0}, 0.5)}));
  file.targets.push_back(target("b", {sparse(Semantic::kPosition, {1}, {0, 1.25f, 0}, 0.25)}));
  ErrorOptions eo;
  eo.samples = 3;
  auto r = measureErrors(file, ref, eo);
  ASSERT_TRUE(r.isOk());
  ASSERT_EQ(r->blends.size(), 4u);
  const BlendSample& all = r->blends[0];
  EXPECT_EQ(all.name, "all");
  ASSERT_EQ(all.channels.size(), 1u);
  EXPECT_DOUBLE_EQ(all.channels[0].max_error, std::sqrt(0.25 + 0.0625));
  EXPECT_DOUBLE_EQ(*all.channels[0].bound, 0.75);
  EXPECT_DOUBLE_EQ(all.channels[0].weight_sum, 2.0);
  EXPECT_FALSE(all.channels[0].bound_exceeded);
  for (size_t i = 1; i < r->blends.size(); ++i) {
    const BlendSample& s = r->blends[i];
    EXPECT_EQ(s.name, "random " + std::to_string(i));
    double ea = 0, eb = 0;
    for (size_t k = 0; k < s.targets.size(); ++k) (s.targets[k] == 0 ? ea : eb) = s.weights[k];
    EXPECT_NEAR(s.channels[0].max_error, std::sqrt(0.25 * ea * ea + 0.0625 * eb * eb), 1e-12);
    EXPECT_LE(s.channels[0].max_error, *s.channels[0].bound);
  }
}

TEST(StatsBlends, SamplesAreDeterministicAndInRange) {
  auto a = drawBlendSamples(20, 50, 7);
  auto b = drawBlendSamples(20, 50, 7);
  auto c = drawBlendSamples(20, 50, 8);
  ASSERT_EQ(a.size(), 50u);
  bool differs = false;
  std::set<size_t> sizes;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].targets, b[i].targets);
    EXPECT_EQ(a[i].weights, b[i].weights);
    differs = differs || a[i].targets != c[i].targets || a[i].weights != c[i].weights;
    EXPECT_GE(a[i].targets.size(), 3u);
    EXPECT_LE(a[i].targets.size(), 8u);
    sizes.insert(a[i].targets.size());
    for (size_t k = 1; k < a[i].targets.size(); ++k) EXPECT_LT(a[i].targets[k - 1], a[i].targets[k]);
    for (double w : a[i].weights) {
      EXPECT_GE(w, 0.0);
      EXPECT_LE(w, 1.0);
    }
  }
  EXPECT_TRUE(differs);
  EXPECT_EQ(sizes.size(), 6u);  // 3..8 all drawn in 50 samples
  auto small = drawBlendSamples(2, 5, 1);
  for (const auto& s : small) EXPECT_EQ(s.targets.size(), 2u);
  EXPECT_TRUE(drawBlendSamples(0, 5, 1).empty());
}

TEST(StatsGates, BoundaryAndSources) {
  TargetSet ref = oneBase();
  ref.targets.push_back(target("jawOpen", {sparse(Semantic::kPosition, {1}, {1, 0, 0})}));
  TargetSet file = oneBase();
  file.targets.push_back(target("jawOpen", {sparse(Semantic::kPosition, {1}, {1.5f, 0, 0}, 0.75)}));
  ErrorOptions eo;
  eo.blends = false;
  auto r = measureErrors(file, ref, eo);
  ASSERT_TRUE(r.isOk());
  GateOptions g;
  g.max_error = 0.5;  // measured 0.5 exactly: passes
  EXPECT_TRUE(checkGates(file, &*r, g).empty());
  g.max_error = 0.4999;
  auto f = checkGates(file, &*r, g);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].message, "target 'jawOpen' position max error 0.5 exceeds 0.4999");
  // Without errors the recorded bound (0.75) is checked.
  g.max_error = 0.75;
  EXPECT_TRUE(checkGates(file, nullptr, g).empty());
  g.max_error = 0.7;
  f = checkGates(file, nullptr, g);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].message, "target 'jawOpen' position recorded error bound 0.75 exceeds 0.7");
  // Relative: the square's diagonal is sqrt(2).
  g.relative = true;
  g.max_error = 0.5 / std::sqrt(2.0) * 1.000001;
  EXPECT_TRUE(checkGates(file, &*r, g).empty());
  g.max_error = 0.5 / std::sqrt(2.0) * 0.999999;
  EXPECT_EQ(checkGates(file, &*r, g).size(), 1u);
}

TEST(StatsGates, BlendLimitScalesWithWeightSum) {
  // Two targets whose errors point the same way at vertex 1: each is 0.5 off, "all" is 1.0 off.
  TargetSet ref = oneBase();
  ref.targets.push_back(target("a", {sparse(Semantic::kPosition, {1}, {1, 0, 0})}));
  ref.targets.push_back(target("b", {sparse(Semantic::kPosition, {1}, {0, 1, 0})}));
  TargetSet file = oneBase();
  file.targets.push_back(target("a", {sparse(Semantic::kPosition, {1}, {1, 0, 0.5f}, 0.5)}));
  file.targets.push_back(target("b", {sparse(Semantic::kPosition, {1}, {0, 1, 0.5f}, 0.25)}));
  ErrorOptions eo;
  eo.samples = 0;
  auto r = measureErrors(file, ref, eo);
  ASSERT_TRUE(r.isOk());
  ASSERT_EQ(r->blends.size(), 1u);
  const BlendChannelError& all = r->blends[0].channels[0];
  EXPECT_DOUBLE_EQ(all.max_error, 1.0);
  EXPECT_DOUBLE_EQ(*all.bound, 0.75);
  EXPECT_TRUE(all.bound_exceeded);  // b's recorded bound 0.25 is a lie (measured 0.5)
  GateOptions g;
  g.max_error = 0.5;  // per target 0.5 passes; "all" may be 0.5 x 2 = 1.0: passes
  EXPECT_TRUE(checkGates(file, &*r, g).empty());
  g.max_error = 0.4999;
  auto f = checkGates(file, &*r, g);
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f[2].message, "blend 'all' position max error 1 exceeds 0.9998 (0.4999 x weight sum 2)");
  GateOptions b;
  b.blend_max_error = 0.9;
  f = checkGates(file, &*r, b);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].message, "blend 'all' position max error 1 exceeds 0.9");
  GateOptions c;
  c.check_bounds = true;
  f = checkGates(file, &*r, c);
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f[0].message, "target 'b' position max error 0.5 exceeds its recorded bound 0.25");
  EXPECT_EQ(f[1].message, "blend 'all' position max error 1 exceeds its worst-case bound 0.75");
}

TEST(StatsErrors, ReferenceOnlyChannelsAndTargets) {
  TargetSet ref = oneBase();
  Channel n = sparse(Semantic::kNormal, {0}, {0, 0.6f, 0.8f});
  ref.targets.push_back(target("a", {sparse(Semantic::kPosition, {1}, {1, 0, 0}), n}));
  ref.targets.push_back(target("extra", {sparse(Semantic::kPosition, {1}, {1, 0, 0})}));
  TargetSet file = oneBase();
  file.targets.push_back(target("a", {sparse(Semantic::kPosition, {1}, {1, 0, 0})}));
  auto r = measureErrors(file, ref);
  ASSERT_TRUE(r.isOk());
  ASSERT_EQ(r->targets[0].channels.size(), 2u);
  const ChannelError& c = r->targets[0].channels[1];
  EXPECT_EQ(c.label, "normal");
  EXPECT_FALSE(c.in_file);
  EXPECT_TRUE(c.in_reference);
  EXPECT_FALSE(c.recorded_bound.has_value());
  EXPECT_DOUBLE_EQ(c.max_error, std::sqrt(double(0.6f) * 0.6f + double(0.8f) * 0.8f));
  EXPECT_EQ(r->reference_only, std::vector<std::string>{"extra"});
  // The blend of a channel the file lacks has no bound.
  for (const BlendSample& s : r->blends)
    for (const BlendChannelError& b : s.channels) {
      if (b.label == "normal") {
        EXPECT_FALSE(b.bound.has_value());
      }
    }
}

}  // namespace
}  // namespace morphpack

// ---- per-vertex fields and file stems for the heatmaps (morph-stats --heatmap) ----
namespace morphpack {
namespace {

TEST(StatsHeatmapFields, DeltaLengthsAndErrorsPerVertex) {
  TargetSet file = oneBase(), ref = oneBase();
  // Vertex 1: file (3, 4, 0) vs reference (3, 4, 0.5): error 0.5; vertex 2 only in the
  // reference: error |(0, 0, 2)| = 2; vertex 3 only in the file: error |(0, 0, 1)| = 1.
  file.targets.push_back(target("t", {sparse(Semantic::kPosition, {1, 3}, {3, 4, 0, 0, 0, 1})}));
  ref.targets.push_back(target("t", {sparse(Semantic::kPosition, {1, 2}, {3, 4, 0.5f, 0, 0, 2})}));
  EXPECT_EQ(positionDeltaLengths(file, 0), (std::vector<double>{0, 5, 0, 1}));
  Result<std::vector<double>> e = positionErrors(file, 0, ref);
  ASSERT_TRUE(e) << e.status().message();
  EXPECT_EQ(*e, (std::vector<double>{0, 0.5, 2, 1}));
  // Its maximum is what measureErrors reports.
  Result<ErrorReport> r = measureErrors(file, ref);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->targets[0].channels[0].max_error, 2.0);
  // Without a position channel on either side: all zero, same length.
  TargetSet nf = oneBase(), nr = oneBase();
  nf.targets.push_back(target("n", {sparse(Semantic::kNormal, {0}, {0, 1, 0})}));
  nr.targets.push_back(target("n", {}));
  EXPECT_EQ(positionDeltaLengths(nf, 0), std::vector<double>(4, 0.0));
  EXPECT_EQ(*positionErrors(nf, 0, nr), std::vector<double>(4, 0.0));
  // A target the reference lacks.
  nr.targets[0].name = "other";
  Result<std::vector<double>> missing = positionErrors(nf, 0, nr);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.status().code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(missing.status().message(), "target 'n' is not in the reference");
}

TEST(StatsHeatmapFields, UniqueFileStemsAreSafeAndDistinct) {
  std::vector<std::string> names = {"jawOpen", "../../etc/passwd", "a/b", "A/B", "", ".", "smile L", "a_b",
                                    "a\\b", std::string(70, 'x'), "jawopen"};
  std::vector<std::string> want = {"jawOpen", "______etc_passwd", "a_b", "A_B-2", "target", "_", "smile_L",
                                   "a_b-3", "a_b-4", std::string(64, 'x'), "jawopen-2"};
  EXPECT_EQ(uniqueFileStems(names), want);
  for (const std::string& s : uniqueFileStems(names)) {
    EXPECT_EQ(s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_"),
              std::string::npos) << s;
  }
  EXPECT_TRUE(uniqueFileStems({}).empty());
}

}  // namespace
}  // namespace morphpack
