// Unit tests of blendTargets/selectBase/suggestNames (lib/blend.h) and of the mesh writers and
// the glTF export (formats/mesh_write.h).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "morphpack/blend.h"
#include "morphpack/formats/mesh_write.h"

using namespace morphpack;

namespace {

/// A quad of 4 vertices with normals (0,0,1), 4-component tangents and a colour.
Mesh quad() {
  Mesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  m.face_sizes = {4};
  m.face_indices = {0, 1, 2, 3};
  VertexAttribute n;
  n.semantic = Semantic::kNormal;
  n.values = {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
  VertexAttribute t;
  t.semantic = Semantic::kTangent;
  t.components = 4;
  t.values = {1, 0, 0, -1, 1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1};
  VertexAttribute c;
  c.semantic = Semantic::kColor;
  c.components = 3;
  c.values = {0.9f, 0.5f, 0.1f, 0.9f, 0.5f, 0.1f, 0.9f, 0.5f, 0.1f, 0.9f, 0.5f, 0.1f};
  m.attributes = {n, t, c};
  return m;
}

Channel sparse(Semantic s, std::vector<uint32_t> idx, std::vector<float> values, uint32_t comps = 3) {
  Channel c;
  c.semantic = s;
  c.components = comps;
  c.storage = Storage::kSparseFloat;
  c.indices = std::move(idx);
  c.values = std::move(values);
  return c;
}

TargetSet twoTargets(const Mesh& base) {
  TargetSet set;
  set.bases.push_back(fingerprintMesh(base));
  Target a;
  a.name = "smile_L";
  a.channels.push_back(sparse(Semantic::kPosition, {1, 2}, {1, 0, 0, 0, 0, 1}));
  Target b;
  b.name = "smile_R";
  Channel dense;
  dense.semantic = Semantic::kPosition;
  dense.storage = Storage::kDenseFloat;
  dense.values = {0, 0, 0, 0, 0, 0, 0, 2, 0, 0, 0, -2};
  b.channels.push_back(dense);
  Target c;
  c.name = "jawOpen";
  Channel q;
  q.semantic = Semantic::kPosition;
  q.storage = Storage::kSparseQuantized;
  q.indices = {0};
  q.quantized = {4, -2, 1};
  q.step = 0.25f;
  c.channels.push_back(q);
  set.targets = {a, b, c};
  return set;
}

std::string blendError(const Mesh& base, const TargetSet& set,
                       const std::vector<std::pair<std::string, float>>& w, BlendMode mode) {
  BlendOptions o;
  o.mode = mode;
  Result<BlendResult> r = blendTargets(base, set, 0, w, o);
  EXPECT_FALSE(r.isOk());
  return r.isOk() ? "" : r.status().message();
}

std::string text(const std::vector<uint8_t>& bytes) { return std::string(bytes.begin(), bytes.end()); }

/// The JSON chunk of a GLB.
std::string glbJson(const std::vector<uint8_t>& glb) {
  uint32_t len;
  std::memcpy(&len, glb.data() + 12, 4);
  return std::string(glb.begin() + 20, glb.begin() + 20 + len);
}

}  // namespace

TEST(Blend, AdditiveSumsSparseDenseAndQuantizedDeltas) {
  Mesh base = quad();
  TargetSet set = twoTargets(base);
  Result<BlendResult> r = blendTargets(base, set, 0, {{"smile_L", 0.5f}, {"smile_R", 0.25f}, {"jawOpen", 2}}, {});
  ASSERT_TRUE(r.isOk()) << r.status().message();
  const std::vector<float>& p = r->mesh.positions;
  EXPECT_EQ(p, (std::vector<float>{2, -1, 0.5f, 1.5f, 0, 0, 1, 1.5f, 0.5f, 0, 1, -0.5f}));
  EXPECT_EQ(r->blended_targets, 3u);
  EXPECT_EQ(r->mesh.face_indices, base.face_indices);
  EXPECT_EQ(r->mesh.face_sizes, base.face_sizes);
}

TEST(Blend, ResultDoesNotDependOnWeightOrder) {
  Mesh base = quad();
  base.positions[3] = 0.1f;
  TargetSet set = twoTargets(base);
  set.targets[0].channels[0].values = {1e-7f, 3.3f, 0.1f, 0.7f, 1e8f, 0.3f};
  Result<BlendResult> x = blendTargets(base, set, 0, {{"smile_L", 0.3f}, {"smile_R", 0.7f}}, {});
  Result<BlendResult> y = blendTargets(base, set, 0, {{"smile_R", 0.7f}, {"smile_L", 0.3f}}, {});
  ASSERT_TRUE(x.isOk() && y.isOk());
  EXPECT_EQ(0, std::memcmp(x->mesh.positions.data(), y->mesh.positions.data(), x->mesh.positions.size() * 4));
}

TEST(Blend, AccumulatesInDoubleAndRoundsOnce) {
  // 1 + 3 * 2^-25 is not reachable by float32 steps of 2^-25 added one at a time from 1
  // (each rounds back to 1), but the double sum rounds to 1 + 2^-23.
  Mesh base = quad();
  base.positions[0] = 1.0f;
  TargetSet set;
  set.bases.push_back(fingerprintMesh(base));
  const float tiny = std::ldexp(1.0f, -25);
  for (const char* name : {"a", "b", "c"}) {
    Target t;
    t.name = name;
    t.channels.push_back(sparse(Semantic::kPosition, {0}, {tiny, 0, 0}));
    set.targets.push_back(t);
  }
  Result<BlendResult> r = blendTargets(base, set, 0, {{"a", 1}, {"b", 1}, {"c", 1}}, {});
  ASSERT_TRUE(r.isOk());
  EXPECT_EQ(r->mesh.positions[0], 1.0f + std::ldexp(1.0f, -23));
}

TEST(Blend, ZeroWeightsGiveTheBaseBitForBit) {
  Mesh base = quad();
  base.attributes[0].values[0] = 0.6f;  // a non-unit normal stays as it is when nothing moves it
  TargetSet set = twoTargets(base);
  set.targets[0].channels.push_back(sparse(Semantic::kNormal, {0}, {0, 0, -1}));
  Result<BlendResult> r = blendTargets(base, set, 0, {{"smile_L", 0}}, {});
  ASSERT_TRUE(r.isOk());
  EXPECT_EQ(r->mesh.positions, base.positions);
  EXPECT_EQ(r->mesh.attributes[0].values, base.attributes[0].values);
  EXPECT_EQ(r->blended_targets, 0u);
}

TEST(Blend, AverageNeedsWeightsSummingToOne) {
  Mesh base = quad();
  TargetSet set = twoTargets(base);
  BlendOptions avg;
  avg.mode = BlendMode::kAverage;
  Result<BlendResult> a = blendTargets(base, set, 0, {{"smile_L", 0.25f}, {"smile_R", 0.75f}}, avg);
  Result<BlendResult> b = blendTargets(base, set, 0, {{"smile_L", 0.25f}, {"smile_R", 0.75f}}, {});
  ASSERT_TRUE(a.isOk() && b.isOk());
  EXPECT_EQ(a->mesh.positions, b->mesh.positions);
  // 1/3 three times, as typed, is within the tolerance.
  EXPECT_TRUE(blendTargets(base, set, 0, {{"smile_L", 0.333333f}, {"smile_R", 0.333333f}, {"jawOpen", 0.333334f}}, avg)
                  .isOk());
  EXPECT_EQ(blendError(base, set, {{"smile_L", 0.5f}, {"smile_R", 0.4f}}, BlendMode::kAverage),
            "average: the weights must sum to 1, they sum to 0.9: 'smile_L'=0.5, 'smile_R'=0.4");
  BlendOptions o;
  o.mode = BlendMode::kAverage;
  EXPECT_EQ(blendTargets(base, set, 0, {{"smile_L", 0.5f}}, o).status().code(), ErrorCode::kUsage);
}

TEST(Blend, ConvexChecksRangeAndSum) {
  Mesh base = quad();
  TargetSet set = twoTargets(base);
  BlendOptions cx;
  cx.mode = BlendMode::kConvex;
  EXPECT_TRUE(blendTargets(base, set, 0, {{"smile_L", 0.5f}, {"smile_R", 0.5f}}, cx).isOk());
  EXPECT_TRUE(blendTargets(base, set, 0, {{"smile_L", 0}, {"smile_R", 1}}, cx).isOk());
  EXPECT_EQ(blendError(base, set, {{"smile_L", 1.5f}, {"smile_R", 0.1f}, {"jawOpen", -0.25f}}, BlendMode::kConvex),
            "convex: every weight must lie in [0, 1]: 'smile_L'=1.5, 'jawOpen'=-0.25");
  EXPECT_EQ(blendError(base, set, {{"smile_L", 0.7f}, {"smile_R", 0.6f}, {"jawOpen", 0}}, BlendMode::kConvex),
            "convex: the weights sum to 1.3, more than 1: 'smile_L'=0.7, 'smile_R'=0.6");
}

TEST(Blend, UnknownNamesSuggestCloseOnes) {
  Mesh base = quad();
  TargetSet set = twoTargets(base);
  EXPECT_EQ(blendError(base, set, {{"smle", 1}}, BlendMode::kAdditive),
            "no target 'smle' (did you mean 'smile_L', 'smile_R'?)");
  EXPECT_EQ(blendError(base, set, {{"JAWOPEN", 1}}, BlendMode::kAdditive),
            "no target 'JAWOPEN' (did you mean 'jawOpen'?)");
  EXPECT_EQ(blendError(base, set, {{"xyzzy", 1}}, BlendMode::kAdditive), "no target 'xyzzy'");
  EXPECT_EQ(blendError(base, set, {{"jawOpen", 1}, {"jawOpen", 2}}, BlendMode::kAdditive),
            "weight of 'jawOpen' given twice");
  EXPECT_EQ(blendError(base, set, {{"jawOpen", std::numeric_limits<float>::infinity()}}, BlendMode::kAdditive),
            "weight of 'jawOpen' is not finite (weights are float32: at most about 3.4e38)");
  // Targets of another base are not candidates.
  set.bases.push_back(set.bases[0]);
  set.targets[2].base = 1;
  EXPECT_EQ(blendError(base, set, {{"jawOpen", 1}}, BlendMode::kAdditive), "no target 'jawOpen'");
}

TEST(SuggestNames, ClosestFirstLimited) {
  std::vector<std::string> names = {"eyeBlink_L", "eyeBlink_R", "jawOpen", "jawLeft", "a", "b"};
  EXPECT_EQ(suggestNames("jawOpn", names), std::vector<std::string>{"jawOpen"});  // jawLeft is 4 edits away
  EXPECT_EQ(suggestNames("jawOpenLeft", names), (std::vector<std::string>{"jawOpen", "jawLeft"}));
  EXPECT_EQ(suggestNames("eyeblink_l", names), (std::vector<std::string>{"eyeBlink_L", "eyeBlink_R"}));
  EXPECT_EQ(suggestNames("c", names), std::vector<std::string>{});
  EXPECT_EQ(suggestNames("eyeBlink", names, 1), std::vector<std::string>{"eyeBlink_L"});
}

TEST(Blend, NormalsAreRenormalizedAndZeroLengthKeepsTheBase) {
  Mesh base = quad();
  TargetSet set;
  set.bases.push_back(fingerprintMesh(base));
  Target t;
  t.name = "turn";
  t.channels.push_back(sparse(Semantic::kNormal, {0, 1, 3}, {0, 0, -2, 1, 0, -1, 0, 0, -2}));
  set.targets.push_back(t);
  Result<BlendResult> r = blendTargets(base, set, 0, {{"turn", 0.5f}}, {});
  ASSERT_TRUE(r.isOk());
  const std::vector<float>& n = r->mesh.attributes[0].values;
  EXPECT_EQ(r->zero_normals, 2u);
  EXPECT_EQ(n[2], 1.0f);  // vertex 0: zero length, base kept
  EXPECT_EQ(n[3], static_cast<float>(0.5 / std::sqrt(0.5)));
  EXPECT_EQ(n[5], static_cast<float>(0.5 / std::sqrt(0.5)));
  EXPECT_EQ(n[8], 1.0f);  // vertex 2: not moved
  Result<BlendResult> full = blendTargets(base, set, 0, {{"turn", 1}}, {});
  ASSERT_TRUE(full.isOk());
  EXPECT_EQ(full->zero_normals, 0u);
  EXPECT_EQ(full->mesh.attributes[0].values[2], -1.0f);
  EXPECT_EQ(full->mesh.attributes[0].values[3], 1.0f);
}

TEST(Blend, TangentXyzRenormalizedWKeptColoursNotClamped) {
  Mesh base = quad();
  TargetSet set;
  set.bases.push_back(fingerprintMesh(base));
  Target t;
  t.name = "t";
  t.channels.push_back(sparse(Semantic::kTangent, {0}, {-1, 1, 0}));
  t.channels.push_back(sparse(Semantic::kColor, {0, 1}, {0.4f, -1, 0, 0, 0, 2}));
  set.targets.push_back(t);
  Result<BlendResult> r = blendTargets(base, set, 0, {{"t", 1}}, {});
  ASSERT_TRUE(r.isOk());
  const std::vector<float>& tan = r->mesh.attributes[1].values;
  EXPECT_EQ(tan[0], 0.0f);
  EXPECT_EQ(tan[1], 1.0f);
  EXPECT_EQ(tan[3], -1.0f);  // w of vertex 0
  const std::vector<float>& col = r->mesh.attributes[2].values;
  EXPECT_EQ(col[0], static_cast<float>(static_cast<double>(0.9f) + static_cast<double>(0.4f)));
  EXPECT_EQ(col[1], -0.5f);
  EXPECT_EQ(col[5], static_cast<float>(static_cast<double>(0.1f) + 2.0));
}

TEST(Blend, ChannelTheBaseLacksIsInvalidInput) {
  Mesh base = quad();
  base.attributes.clear();
  TargetSet set;
  set.bases.push_back(fingerprintMesh(base));
  Target t;
  t.name = "n";
  t.channels.push_back(sparse(Semantic::kNormal, {0}, {1, 0, 0}));
  set.targets.push_back(t);
  Result<BlendResult> r = blendTargets(base, set, 0, {{"n", 1}}, {});
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(r.status().message(), "target 'n' has a normal channel but the base mesh has no normal attribute");
  EXPECT_TRUE(blendTargets(base, set, 0, {{"n", 0}}, {}).isOk());
}

TEST(SelectBase, MatchesByGeometryAndExplainsMismatches) {
  Mesh base = quad();
  TargetSet set = twoTargets(base);
  ASSERT_TRUE(selectBase(base, set).isOk());
  EXPECT_EQ(*selectBase(base, set), 0u);
  Mesh moved = base;
  moved.positions[4] = 0.5f;
  EXPECT_EQ(selectBase(moved, set, -1, "'f.mtf'").status().message(),
            "not the base of 'f.mtf': same 4 vertices, other positions");
  Mesh faces = base;
  faces.face_sizes = {3, 3};
  faces.face_indices = {0, 1, 2, 0, 2, 3};
  EXPECT_EQ(selectBase(faces, set).status().message(),
            "not the base of the target file: same positions, other faces");
  Mesh fewer = base;
  fewer.positions.resize(9);
  fewer.face_indices = {0, 1, 2};
  fewer.face_sizes = {3};
  EXPECT_EQ(selectBase(fewer, set).status().message(),
            "not the base of the target file: the mesh has 3 vertices, the base has 4");
  EXPECT_EQ(selectBase(fewer, set).status().code(), ErrorCode::kInvalidInput);

  // Two bases: the matching one is chosen; two identical ones are ambiguous.
  set.bases.insert(set.bases.begin(), fingerprintMesh(fewer));
  EXPECT_EQ(*selectBase(base, set), 1u);
  EXPECT_EQ(*selectBase(fewer, set), 0u);
  EXPECT_EQ(selectBase(moved, set).status().message(),
            "not a base of the target file: the mesh matches none of its 2 bases");
  set.bases.push_back(set.bases[1]);
  EXPECT_EQ(selectBase(base, set).status().code(), ErrorCode::kUsage);
  EXPECT_EQ(selectBase(base, set).status().message(),
            "the mesh matches more than one base of the target file (1, 2)");
  EXPECT_EQ(*selectBase(base, set, 2), 2u);
  EXPECT_EQ(selectBase(base, set, 0).status().message(),
            "not base 0 of the target file: the mesh has 4 vertices, the base has 3");
  EXPECT_EQ(selectBase(base, set, 7).status().message(), "the target file has no base 7 (it has 3)");
}

TEST(WriteObj, ExactDeterministicText) {
  Mesh m = quad();
  m.positions[0] = 0.1f;
  m.attributes.resize(1);  // normals only
  Result<MeshWriteResult> r = writeObj(m);
  ASSERT_TRUE(r.isOk());
  EXPECT_EQ(text(r->bytes),
            "v 0.100000001 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
            "vn 0 0 1\nvn 0 0 1\nvn 0 0 1\nvn 0 0 1\nf 1//1 2//2 3//3 4//4\n");
  EXPECT_TRUE(r->dropped.empty());
  VertexAttribute uv;
  uv.semantic = Semantic::kTexCoord;
  uv.components = 2;
  uv.values = {0, 0, 1, 0, 1, 1, 0, 1};
  m.attributes.push_back(uv);
  m.attributes.push_back(quad().attributes[2]);
  r = writeObj(m);
  ASSERT_TRUE(r.isOk());
  EXPECT_NE(text(r->bytes).find("vt 1 1\n"), std::string::npos);
  EXPECT_NE(text(r->bytes).find("f 1/1/1 2/2/2 3/3/3 4/4/4\n"), std::string::npos);
  EXPECT_EQ(r->dropped, std::vector<std::string>{"color0"});
}

TEST(WritePly, AsciiAndBinaryLayouts) {
  Mesh m = quad();
  Result<MeshWriteResult> a = writePly(m, false);
  ASSERT_TRUE(a.isOk());
  std::string s = text(a->bytes);
  EXPECT_NE(s.find("property float nx\nproperty float ny\nproperty float nz\n"
                   "property float tx\nproperty float ty\nproperty float tz\nproperty float tw\n"
                   "property float red\nproperty float green\nproperty float blue\n"),
            std::string::npos);
  EXPECT_NE(s.find("end_header\n0 0 0 0 0 1 1 0 0 -1 0.899999976 0.5 0.100000001\n"), std::string::npos);
  EXPECT_NE(s.find("\n4 0 1 2 3\n"), std::string::npos);
  Result<MeshWriteResult> b = writePly(m, true);
  ASSERT_TRUE(b.isOk());
  std::string bs = text(b->bytes);
  size_t body = bs.find("end_header\n") + 11;
  EXPECT_EQ(b->bytes.size() - body, 4u * 13 * 4 + 1 + 4 * 4);
  float x;
  std::memcpy(&x, b->bytes.data() + body + 13 * 4, 4);  // vertex 1 x
  EXPECT_EQ(x, 1.0f);
}

TEST(WriteGltf, MeshIsAGlbWithFloatAttributes) {
  Mesh m = quad();
  m.attributes.erase(m.attributes.begin() + 2);
  Result<MeshWriteResult> r = writeGltfMesh(m, true);
  ASSERT_TRUE(r.isOk());
  ASSERT_GE(r->bytes.size(), 28u);
  EXPECT_EQ(0, std::memcmp(r->bytes.data(), "glTF", 4));
  uint32_t total;
  std::memcpy(&total, r->bytes.data() + 8, 4);
  EXPECT_EQ(total, r->bytes.size());
  std::string json = glbJson(r->bytes);
  EXPECT_NE(json.find("\"attributes\":{\"POSITION\":0,\"NORMAL\":1,\"TANGENT\":2},\"indices\":3,\"mode\":4"),
            std::string::npos);
  EXPECT_NE(json.find("\"count\":6,\"type\":\"SCALAR\""), std::string::npos);  // a quad = 2 triangles
  Mesh empty;
  EXPECT_EQ(writeGltfMesh(empty, true).status().code(), ErrorCode::kUnsupported);
}

TEST(WriteGltf, QuantizedDeltasBecomeIntegersOnlyWhenExact) {
  Mesh base = quad();
  TargetSet set;
  set.bases.push_back(fingerprintMesh(base));
  Target t;
  t.name = "q";
  Channel n;  // normal deltas with step 1/127: q = +-1 decode exactly as normalized BYTE
  n.semantic = Semantic::kNormal;
  n.storage = Storage::kSparseQuantized;
  n.indices = {1};
  n.quantized = {1, -1, 0};
  n.step = 1.0f / 127.0f;
  Channel p;  // position deltas with step 0.3: no integer type decodes to 0.3 * q
  p.semantic = Semantic::kPosition;
  p.storage = Storage::kSparseQuantized;
  p.indices = {0};
  p.quantized = {3, 0, 0};
  p.step = 0.3f;
  t.channels = {p, n};
  set.targets.push_back(t);
  GltfExportReport report;
  Result<MeshWriteResult> r = writeGltfWithTargets(base, set, 0, true, {}, &report);
  ASSERT_TRUE(r.isOk()) << r.status().message();
  std::string json = glbJson(r->bytes);
  EXPECT_EQ(report.integer_accessors, 1u);
  EXPECT_EQ(report.float_accessors, 1u);
  EXPECT_NE(json.find("\"extensionsRequired\":[\"KHR_mesh_quantization\"]"), std::string::npos);
  EXPECT_NE(json.find("\"componentType\":5120,\"normalized\":true,\"count\":4,\"type\":\"VEC3\",\"sparse\":{\"count\":1"),
            std::string::npos);
  EXPECT_NE(json.find("\"targets\":[{\"POSITION\":"), std::string::npos);
  // The POSITION delta is float32(3 * 0.3f), bit-exact, and min/max say so.
  EXPECT_NE(json.find("\"max\":[" + std::string([] {
                        char b[32];
                        std::snprintf(b, sizeof b, "%.9g", static_cast<double>(3.0f * 0.3f));
                        return std::string(b);
                      }()) + ",0,0]"),
            std::string::npos);
  // --no-quantize: no integers, no extension.
  GltfExportOptions fl;
  fl.quantize = false;
  r = writeGltfWithTargets(base, set, 0, true, fl, &report);
  ASSERT_TRUE(r.isOk());
  EXPECT_EQ(report.integer_accessors, 0u);
  EXPECT_EQ(glbJson(r->bytes).find("KHR_mesh_quantization"), std::string::npos);
}

TEST(WriteGltf, TargetsShareTheUnionOfAttributes) {
  Mesh base = quad();
  TargetSet set;
  set.bases.push_back(fingerprintMesh(base));
  Target a;
  a.name = "a";
  a.channels.push_back(sparse(Semantic::kPosition, {0}, {1, 0, 0}));
  Target b;
  b.name = "b\"q";
  b.channels.push_back(sparse(Semantic::kNormal, {0}, {0, 1, 0}));
  set.targets = {a, b};
  GltfExportReport report;
  Result<MeshWriteResult> r = writeGltfWithTargets(base, set, 0, false, {}, &report);
  ASSERT_TRUE(r.isOk());
  std::string json = text(r->bytes);
  // a has no normal delta and b no position delta: zero accessors (no bufferView).
  EXPECT_EQ(report.zero_accessors, 2u);
  EXPECT_NE(json.find("\"targets\":[{\"POSITION\":5,\"NORMAL\":6},{\"POSITION\":7,\"NORMAL\":8}]"), std::string::npos)
      << json;
  EXPECT_NE(json.find("{\"componentType\":5126,\"count\":4,\"type\":\"VEC3\",\"min\":[0,0,0],\"max\":[0,0,0]}"),
            std::string::npos);
  EXPECT_NE(json.find("\"targetNames\":[\"a\",\"b\\\"q\"]"), std::string::npos);
  EXPECT_NE(json.find("\"uri\":\"data:application/octet-stream;base64,"), std::string::npos);
  // Dense when sparse would not be smaller; the base must have the file's vertex count.
  GltfExportOptions dense;
  dense.sparse = false;
  ASSERT_TRUE(writeGltfWithTargets(base, set, 0, false, dense, &report).isOk());
  EXPECT_EQ(report.sparse_accessors, 0u);
  EXPECT_EQ(report.dense_accessors, 2u);
  Mesh other = base;
  other.positions.resize(9);
  EXPECT_EQ(writeGltfWithTargets(other, set, 0, false).status().code(), ErrorCode::kInvalidInput);
}

TEST(Weights, QuotedNamesHoldSpacesHashesAndQuotes) {
  Result<std::vector<std::pair<std::string, float>>> r =
      parseWeightsText("\"Key 1\" 0.5\n\"c#d\"\t1 # a comment\n\"say \\\"hi\\\" \\\\\" 2\n\"\" 3\nplain 4\n");
  ASSERT_TRUE(r.isOk()) << r.status().message();
  EXPECT_EQ(*r, (std::vector<std::pair<std::string, float>>{
                    {"Key 1", 0.5f}, {"c#d", 1.0f}, {"say \"hi\" \\", 2.0f}, {"", 3.0f}, {"plain", 4.0f}}));
  EXPECT_EQ(parseWeightsText("\"Key 1 0.5\n").status().message(), "line 1: a quoted name has no closing quote");
  EXPECT_EQ(parseWeightsText("\"Key\"1 0.5\n").status().message(), "line 1: expected a space after the quoted name");
  // Three words: the hint says how to write such a name.
  EXPECT_EQ(parseWeightsText("a 1\nKey 1 1\n").status().message(),
            "line 2: expected 'name weight' (a name that holds spaces or '#' goes in double quotes: \"Key 1\" 0.5)");
  EXPECT_EQ(parseWeightsText("\"a b\" 1\n\"a b\" 2\n").status().message(),
            "line 2: weight of 'a b' given twice (first on line 1)");
}

TEST(Weights, ParsesTextAndValues) {
  float w = 0;
  EXPECT_TRUE(parseWeightValue("-1e-3", &w));
  EXPECT_EQ(w, -1e-3f);
  EXPECT_FALSE(parseWeightValue("0.5x", &w));
  EXPECT_FALSE(parseWeightValue("", &w));
  Result<std::vector<std::pair<std::string, float>>> r =
      parseWeightsText("# header\nsmile 0.5  # half\r\n\n\tjaw\t1\nblink 2");
  ASSERT_TRUE(r.isOk()) << r.status().message();
  EXPECT_EQ(*r, (std::vector<std::pair<std::string, float>>{{"smile", 0.5f}, {"jaw", 1.0f}, {"blink", 2.0f}}));
  EXPECT_EQ(parseWeightsText("a 1\nb\n").status().message(), "line 2: expected 'name weight'");
  EXPECT_EQ(parseWeightsText("a 1\nb 1 2\n").status().code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(parseWeightsText("a 1\nb 2\na 3\n").status().message(), "line 3: weight of 'a' given twice (first on line 1)");
  EXPECT_EQ(parseWeightsText("a 1\na 3\n").status().code(), ErrorCode::kUsage);
  std::vector<std::pair<std::string, float>> list = {{"a", 1}};
  setWeight(list, "b", 2);
  setWeight(list, "a", 3);
  EXPECT_EQ(list, (std::vector<std::pair<std::string, float>>{{"a", 3.0f}, {"b", 2.0f}}));
}
