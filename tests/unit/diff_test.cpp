#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "morphpack/diff.h"

using namespace morphpack;

namespace {
Mesh quad() {
  Mesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0.1f, 0.2f, 0.3f};
  m.face_sizes = {4, 3};
  m.face_indices = {0, 1, 2, 3, 0, 2, 4};
  return m;
}

VertexAttribute normals(uint32_t vc) {
  VertexAttribute a;
  a.semantic = Semantic::kNormal;
  a.values.assign(vc * 3, 0.0f);
  for (uint32_t v = 0; v < vc; ++v) a.values[3 * v + 2] = 1.0f;
  return a;
}

std::string diffError(const Mesh& b, const Mesh& t, const DiffOptions& o = {}) {
  Result<Target> r = diffMeshes(b, t, "t", o);
  EXPECT_FALSE(r.isOk());
  if (r.isOk()) return "";
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput);
  return r.status().message();
}
}  // namespace

TEST(Diff, IdenticalMeshesGiveAnEmptyPositionChannel) {
  Result<Target> r = diffMeshes(quad(), quad(), "same", DiffOptions{});
  ASSERT_TRUE(r.isOk()) << r.status().message();
  EXPECT_EQ(r->name, "same");
  ASSERT_EQ(r->channels.size(), 1u);
  const Channel& c = r->channels[0];
  EXPECT_EQ(c.semantic, Semantic::kPosition);
  EXPECT_EQ(c.storage, Storage::kSparseFloat);
  EXPECT_EQ(c.components, 3u);
  EXPECT_TRUE(c.indices.empty());
  EXPECT_TRUE(c.values.empty());
  EXPECT_EQ(c.error_bound, 0.0);
}

TEST(Diff, StoresExactFloat32DeltasOnlyWhereSomethingChanged) {
  Mesh t = quad();
  t.positions[4 * 3 + 1] = 0.7f;     // vertex 4 y: 0.2 -> 0.7
  t.positions[1 * 3 + 0] = 1.0f;     // unchanged value written again
  t.positions[0] = -0.0f;            // -0 vs +0: equal, no entry
  t.positions[2 * 3 + 2] = 1e-30f;   // a tiny change still counts
  Result<Target> r = diffMeshes(quad(), t, "x", DiffOptions{});
  ASSERT_TRUE(r.isOk()) << r.status().message();
  const Channel& c = r->channels[0];
  EXPECT_EQ(c.indices, (std::vector<uint32_t>{2, 4}));
  ASSERT_EQ(c.values.size(), 6u);
  EXPECT_EQ(c.values[2], 1e-30f);
  EXPECT_EQ(c.values[4], 0.7f - 0.2f);
  EXPECT_EQ(c.values[3], 0.0f);
  TargetSet set;
  set.bases.push_back(fingerprintMesh(quad()));
  set.targets.push_back(*r);
  EXPECT_TRUE(validateTargetSet(set).isOk()) << validateTargetSet(set).message();
}

TEST(Diff, TopologyMismatchesNameTheFirstDifference) {
  Mesh t = quad();
  t.positions.resize(12);
  EXPECT_EQ(diffError(quad(), t), "has 4 vertices, the base has 5");
  t = quad();
  t.face_sizes = {4};
  t.face_indices.resize(4);
  EXPECT_EQ(diffError(quad(), t), "has 1 faces, the base has 2");
  t = quad();
  t.face_indices[6] = 3;
  EXPECT_EQ(diffError(quad(), t), "face 1 differs: the base has 3 vertices (0 2 4), the target has (0 2 3)");
  t = quad();
  t.face_sizes = {3, 4};
  t.face_indices = {0, 1, 2, 3, 0, 2, 4};
  DiffOptions named;
  named.base_name = "base.obj";
  EXPECT_EQ(diffError(quad(), t, named),
            "face 0 differs: the base 'base.obj' has 4 vertices (0 1 2 3), the target has 3 "
            "vertices (0 1 2)");
}

TEST(Diff, AttributesInOneMeshOnlyAreErrors) {
  Mesh b = quad(), t = quad();
  b.attributes.push_back(normals(5));
  EXPECT_EQ(diffError(b, t), "has no normal attribute, the base has one");
  EXPECT_EQ(diffError(t, b), "has a normal attribute, the base has none");
  VertexAttribute uv;
  uv.semantic = Semantic::kTexCoord;
  uv.set = 1;
  uv.components = 2;
  uv.values.assign(10, 0.5f);
  t = quad();
  t.attributes.push_back(uv);
  EXPECT_EQ(diffError(quad(), t), "has a texcoord1 attribute, the base has none");
  // Not asked for: ignored.
  DiffOptions positions_only;
  positions_only.attributes = false;
  EXPECT_TRUE(diffMeshes(b, t, "t", positions_only).isOk());
  // Other component counts.
  Mesh c = quad();
  c.attributes.push_back(normals(5));
  c.attributes[0].components = 4;
  c.attributes[0].values.assign(20, 0.0f);
  EXPECT_EQ(diffError(b, c), "its normal attribute has 4 components, the base's has 3");
}

TEST(Diff, DiffsAttributesAfterThePositionInTheBasesOrder) {
  Mesh b = quad();
  b.attributes.push_back(normals(5));
  VertexAttribute col;
  col.semantic = Semantic::kColor;
  col.components = 4;
  col.values.assign(20, 1.0f);
  b.attributes.push_back(col);
  Mesh t = b;
  std::swap(t.attributes[0], t.attributes[1]);  // order in the target does not matter
  t.attributes[0].values[3 * 4 + 3] = 0.25f;   // colour of vertex 3, alpha
  t.attributes[1].values[3 * 1 + 0] = 0.5f;    // normal of vertex 1, x
  Result<Target> r = diffMeshes(b, t, "x", DiffOptions{});
  ASSERT_TRUE(r.isOk()) << r.status().message();
  ASSERT_EQ(r->channels.size(), 3u);
  EXPECT_EQ(r->channels[0].label(), "position");
  EXPECT_TRUE(r->channels[0].indices.empty());
  EXPECT_EQ(r->channels[1].label(), "normal");
  EXPECT_EQ(r->channels[1].indices, (std::vector<uint32_t>{1}));
  EXPECT_EQ(r->channels[1].values, (std::vector<float>{0.5f, 0, 0}));
  EXPECT_EQ(r->channels[2].label(), "color0");
  EXPECT_EQ(r->channels[2].components, 4u);
  EXPECT_EQ(r->channels[2].indices, (std::vector<uint32_t>{3}));
  EXPECT_EQ(r->channels[2].values, (std::vector<float>{0, 0, 0, -0.75f}));

  DiffOptions only_normals;
  ASSERT_TRUE(parseDiffChannels("normal", only_normals).isOk());
  r = diffMeshes(b, t, "x", only_normals);
  ASSERT_TRUE(r.isOk()) << r.status().message();
  ASSERT_EQ(r->channels.size(), 1u);
  EXPECT_EQ(r->channels[0].label(), "normal");
}

TEST(Diff, NonFiniteValuesAndOverflowNameTheVertex) {
  Mesh t = quad();
  t.positions[3 * 3 + 1] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(diffError(quad(), t), "vertex 3 has a non-finite position");
  Mesh b = quad();
  b.positions[2] = std::numeric_limits<float>::infinity();
  EXPECT_EQ(diffError(b, quad()), "vertex 0 of the base has a non-finite position");
  b = quad();
  t = quad();
  b.positions[3] = -3e38f;
  t.positions[3] = 3e38f;
  EXPECT_EQ(diffError(b, t), "vertex 1 position delta overflows float32");
  b = quad();
  b.attributes.push_back(normals(5));
  t = b;
  t.attributes[0].values[14] = std::numeric_limits<float>::infinity();
  EXPECT_EQ(diffError(b, t), "vertex 4 has a non-finite normal");
}

TEST(Diff, ChannelLists) {
  DiffOptions o;
  ASSERT_TRUE(parseDiffChannels("position, normal,texcoord0", o).isOk());
  EXPECT_TRUE(o.positions);
  EXPECT_TRUE(o.attributes);
  EXPECT_EQ(o.attribute_labels, (std::vector<std::string>{"normal", "texcoord0"}));
  ASSERT_TRUE(parseDiffChannels("position", o).isOk());
  EXPECT_TRUE(o.positions);
  EXPECT_FALSE(o.attributes);
  ASSERT_TRUE(parseDiffChannels("custom:_PRESSURE,color1", o).isOk());
  EXPECT_FALSE(o.positions);
  EXPECT_EQ(o.attribute_labels, (std::vector<std::string>{"custom:_PRESSURE", "color1"}));
  ASSERT_TRUE(parseDiffChannels("all", o).isOk());
  EXPECT_TRUE(o.positions && o.attributes && o.attribute_labels.empty());

  auto err = [](const std::string& list) {
    DiffOptions d;
    Status s = parseDiffChannels(list, d);
    EXPECT_EQ(s.code(), ErrorCode::kUsage) << list;
    return s.message();
  };
  EXPECT_EQ(err("position,colour"),
            "unknown channel 'colour' (expected all, position, normal, tangent, texcoordN, colorN "
            "or custom:NAME)");
  EXPECT_EQ(err("texcoord").substr(0, 27), "unknown channel 'texcoord' ");
  EXPECT_EQ(err("normal,normal"), "channel 'normal' is listed twice");
  EXPECT_EQ(err("position,"), "empty item in channel list 'position,'");
  EXPECT_EQ(err("all,normal"), "'all' cannot be combined with other channels");
}

TEST(Diff, ListedChannelsMustExistInTheBase) {
  DiffOptions o;
  ASSERT_TRUE(parseDiffChannels("position,normal", o).isOk());
  Status s = checkDiffChannels(quad(), o);
  EXPECT_EQ(s.code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(s.message(), "has no normal attribute (asked for by the channel list)");
  EXPECT_EQ(diffError(quad(), quad(), o),
            "the base has no normal attribute (asked for by the channel list)");
  Mesh b = quad();
  b.attributes.push_back(normals(5));
  EXPECT_TRUE(checkDiffChannels(b, o).isOk());
}

TEST(Diff, PositionsCanBeLeftOut) {
  Mesh b = quad();
  b.attributes.push_back(normals(5));
  Mesh t = b;
  t.positions[0] = 9;
  DiffOptions o;
  o.positions = false;
  Result<Target> r = diffMeshes(b, t, "n", o);
  ASSERT_TRUE(r.isOk());
  ASSERT_EQ(r->channels.size(), 1u);
  EXPECT_EQ(r->channels[0].semantic, Semantic::kNormal);
  EXPECT_TRUE(r->channels[0].indices.empty());
}
