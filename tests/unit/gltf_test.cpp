// glTF/GLB reading: the real corpus (counts from /work/shared/corpus/README.md), bit-exact round
// trips against accessor bytes read here by hand, and the small synthetic files in testdata/gltf.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <ostream>
#include <set>
#include <string>
#include <vector>

#include "../../formats/src/gltf_json.h"
#include "morphpack/formats/file_io.h"
#include "morphpack/formats/gltf.h"
#include "morphpack/formats/mesh_io.h"
#include "morphpack/formats/mesh_write.h"
#include "morphpack/formats/target_file.h"

using namespace morphpack;

namespace {

const std::string kCorpus = MORPHPACK_CORPUS;
const std::string kData = std::string(MORPHPACK_TESTDATA) + "/gltf";

bool exists(const std::string& path) { return std::ifstream(path).good(); }

std::vector<uint8_t> slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(f), {});
}

#define REQUIRE_FILE(path)                                                               \
  do {                                                                                   \
    if (!exists(path)) {                                                                 \
      GTEST_SKIP() << "SKIPPED: " << (path) << " is absent (corpus not present)";        \
    }                                                                                    \
  } while (0)

Result<TargetSet> targetsOf(const std::string& path, const MeshReadOptions& o = {}) {
  auto bytes = readInput(path);
  if (!bytes) return bytes.status();
  return readEmbeddedTargets(path, *bytes, "", o);
}

Result<Mesh> meshOf(const std::string& path, const MeshReadOptions& o = {}) {
  auto bytes = readInput(path);
  if (!bytes) return bytes.status();
  return readMesh(path, *bytes, "", o);
}

// What the corpus README lists for one morphed primitive.
struct PrimitiveExpect {
  uint32_t vertices;
  size_t targets;
  uint32_t nonzero_min, nonzero_median, nonzero_max;  // non-zero POSITION deltas per target
};

struct CorpusCase {
  const char* path;
  std::vector<PrimitiveExpect> prims;
  std::set<std::string> channels;  // labels present in the targets
  double max_delta;                // README "max |delta|" (4 significant digits)
  std::vector<std::string> names;  // of the last base's targets; empty = not checked
};

const CorpusCase kCases[] = {
    {"khronos-morph-samples/AnimatedMorphCube/glTF/AnimatedMorphCube.gltf",
     {{24, 2, 6, 12, 12}}, {"position", "normal", "tangent"}, 0.01989, {"target_0", "target_1"}},
    {"khronos-morph-samples/AnimatedMorphSphere/glTF/AnimatedMorphSphere.gltf",
     {{1876, 2, 1334, 1584, 1584}}, {"position", "normal", "tangent"}, 0.03133, {}},
    {"khronos-morph-samples/MorphPrimitivesTest/glTF/MorphPrimitivesTest.gltf",
     {{21, 1, 8, 8, 8}, {9, 1, 4, 4, 4}}, {"position"}, 0.2, {}},
    {"khronos-morph-samples/MorphStressTest/glTF/MorphStressTest.gltf",
     {{24, 8, 0, 0, 0}, {1504, 8, 94, 94, 94}}, {"position", "normal"}, 1.001,
     {"Key 1", "Key 2", "Key 3", "Key 4", "Key 5", "Key 6", "Key 7", "Key 8"}},
    {"khronos-morph-samples/SimpleMorph/glTF/SimpleMorph.gltf",
     {{3, 2, 1, 1, 1}}, {"position"}, 1.414, {}},
    {"tinygltf-sparse-morph/singleBlendshapeCube_sparse.glb",
     {{24, 1, 12, 12, 12}}, {"position"}, 0.015, {"blendShape1.pCube2"}},
    {"threejs-robotexpressive/RobotExpressive.glb",
     {{302, 3, 0, 0, 0}, {876, 3, 0, 0, 0}, {564, 3, 494, 564, 564}}, {"position"}, 0.004662,
     {"Angry", "Surprised", "Sad"}},
    {"threejs-flamingo/Flamingo.glb", {{337, 14, 0, 337, 337}}, {"position"}, 165.4, {}},
    {"threejs-horse/Horse.gltf", {{2952, 15, 0, 2952, 2952}}, {"position", "normal"}, 199.9, {}},
};

// |a - b| within half a unit of the 4th significant digit of b.
bool sameTo4Digits(double a, double b) {
  if (b == 0) return a == 0;
  double unit = std::pow(10.0, std::floor(std::log10(std::fabs(b))) - 3);
  return std::fabs(a - b) <= 0.5 * unit + 1e-12;
}

class Corpus : public ::testing::TestWithParam<CorpusCase> {};

TEST_P(Corpus, TargetsMatchTheReadme) {
  const CorpusCase& c = GetParam();
  const std::string path = kCorpus + "/" + c.path;
  REQUIRE_FILE(path);
  auto set = targetsOf(path);
  ASSERT_TRUE(set.isOk()) << set.status().message();
  ASSERT_EQ(set->bases.size(), c.prims.size());
  ASSERT_TRUE(validateTargetSet(*set).isOk());
  double max_len = 0, max_abs = 0;
  std::set<std::string> labels;
  for (size_t b = 0; b < c.prims.size(); ++b) {
    const PrimitiveExpect& e = c.prims[b];
    EXPECT_EQ(set->bases[b].vertex_count, e.vertices) << "base " << b;
    std::vector<uint32_t> nonzero;
    std::vector<std::string> names;
    for (const Target& t : set->targets) {
      if (t.base != b) continue;
      names.push_back(t.name);
      for (const Channel& ch : t.channels) labels.insert(ch.label());
      const Channel* pos = t.findChannel(Semantic::kPosition);
      ASSERT_NE(pos, nullptr) << t.name;
      nonzero.push_back(static_cast<uint32_t>(pos->indices.size()));
      for (size_t i = 0; i < pos->indices.size(); ++i) {
        double s = 0;
        for (int k = 0; k < 3; ++k) {
          double d = pos->values[i * 3 + k];
          s += d * d;
          max_abs = std::max(max_abs, std::fabs(d));
        }
        max_len = std::max(max_len, std::sqrt(s));
      }
    }
    ASSERT_EQ(nonzero.size(), e.targets) << "base " << b;
    std::sort(nonzero.begin(), nonzero.end());
    EXPECT_EQ(nonzero.front(), e.nonzero_min) << "base " << b;
    EXPECT_EQ(nonzero[nonzero.size() / 2], e.nonzero_median) << "base " << b;
    EXPECT_EQ(nonzero.back(), e.nonzero_max) << "base " << b;
    if (b + 1 == c.prims.size() && !c.names.empty()) {
      EXPECT_EQ(names, c.names);
    }
  }
  EXPECT_EQ(labels, c.channels);
  EXPECT_TRUE(sameTo4Digits(max_len, c.max_delta) || sameTo4Digits(max_abs, c.max_delta))
      << "max |delta| " << max_len << " (max component " << max_abs << "), README says " << c.max_delta;
}

// gtest prints the parameter beside each test name (--gtest_list_tests, failures): its path.
void PrintTo(const CorpusCase& c, std::ostream* os) { *os << c.path; }

// "AnimatedMorphCube_gltf" for ".../AnimatedMorphCube.gltf": the file name, every character
// gtest does not allow in a test name replaced by '_' (the names are unique in kCases).
std::string corpusCaseName(const ::testing::TestParamInfo<CorpusCase>& info) {
  std::string path = info.param.path;
  std::string name = path.substr(path.find_last_of('/') + 1);
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return name;
}

INSTANTIATE_TEST_SUITE_P(Gltf, Corpus, ::testing::ValuesIn(kCases), corpusCaseName);

// ---- hand-read accessors ------------------------------------------------------------------

using gltf_json::Value;

Value parseJsonFile(const std::string& path) {
  std::vector<uint8_t> b = slurp(path);
  auto v = gltf_json::parseJson(reinterpret_cast<const char*>(b.data()), b.size());
  EXPECT_TRUE(v.isOk());
  return v.isOk() ? *v : Value();
}

size_t num(const Value& o, const char* key, size_t fallback = 0) {
  const Value* v = o.find(key);
  return v ? static_cast<size_t>(v->number) : fallback;
}

// The float VEC3 values of accessor `a`, read straight from the bytes of `bin`.
std::vector<float> handReadVec3(const Value& doc, size_t a, const std::vector<uint8_t>& bin) {
  const Value& acc = doc.find("accessors")->array[a];
  EXPECT_EQ(num(acc, "componentType"), 5126u);
  const Value& bv = doc.find("bufferViews")->array[num(acc, "bufferView")];
  size_t stride = num(bv, "byteStride", 12);
  size_t base = num(bv, "byteOffset") + num(acc, "byteOffset");
  std::vector<float> out(num(acc, "count") * 3);
  for (size_t i = 0; i < num(acc, "count"); ++i) std::memcpy(&out[i * 3], &bin[base + i * stride], 12);
  return out;
}

void expectBitEqual(float a, float b, const std::string& what) {
  uint32_t x, y;
  std::memcpy(&x, &a, 4);
  std::memcpy(&y, &b, 4);
  EXPECT_EQ(x, y) << what << ": " << a << " vs " << b;
}

TEST(GltfRoundTrip, FloatTargetsAreBitExact) {
  const std::string dir = kCorpus + "/khronos-morph-samples/AnimatedMorphCube/glTF/";
  REQUIRE_FILE(dir + "AnimatedMorphCube.gltf");
  Value doc = parseJsonFile(dir + "AnimatedMorphCube.gltf");
  std::vector<uint8_t> bin = slurp(dir + "AnimatedMorphCube.bin");
  auto set = targetsOf(dir + "AnimatedMorphCube.gltf");
  ASSERT_TRUE(set.isOk()) << set.status().message();
  const Value& prim = doc.find("meshes")->array[0].find("primitives")->array[0];
  const auto& targets = prim.find("targets")->array;
  ASSERT_EQ(set->targets.size(), targets.size());
  size_t checked = 0;
  for (size_t t = 0; t < targets.size(); ++t) {
    for (const auto& kv : targets[t].object) {
      Semantic s = kv.first == "POSITION" ? Semantic::kPosition
                   : kv.first == "NORMAL" ? Semantic::kNormal : Semantic::kTangent;
      const Channel* ch = set->targets[t].findChannel(s);
      ASSERT_NE(ch, nullptr) << kv.first;
      std::vector<float> want = handReadVec3(doc, static_cast<size_t>(kv.second.number), bin);
      std::vector<float> got = denseDeltas(*ch, set->bases[0].vertex_count);
      ASSERT_EQ(got.size(), want.size());
      for (size_t i = 0; i < want.size(); ++i) {
        if (want[i] == 0 && got[i] == 0) continue;  // a dropped all-zero vertex reads back +0
        expectBitEqual(got[i], want[i], kv.first + " " + std::to_string(i));
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 0u);
}

// Every float target accessor (no sparse, no compression) of the corpus files with a .bin or a GLB
// BIN chunk: the extracted channel equals the bytes read here, bit for bit.
TEST(GltfRoundTrip, EveryFloatTargetOfTheCorpusIsBitExact) {
  struct Source {
    const char* gltf;
    const char* bin;  // nullptr = GLB
  };
  const Source sources[] = {
      {"khronos-morph-samples/AnimatedMorphSphere/glTF/AnimatedMorphSphere.gltf",
       "khronos-morph-samples/AnimatedMorphSphere/glTF/AnimatedMorphSphere.bin"},
      {"khronos-morph-samples/MorphStressTest/glTF/MorphStressTest.gltf",
       "khronos-morph-samples/MorphStressTest/glTF/MorphStressTest.bin"},
      {"khronos-morph-samples/MorphPrimitivesTest/glTF/MorphPrimitivesTest.gltf",
       "khronos-morph-samples/MorphPrimitivesTest/glTF/MorphPrimitivesTest.bin"},
      {"threejs-robotexpressive/RobotExpressive.glb", nullptr},
      {"threejs-flamingo/Flamingo.glb", nullptr},
  };
  for (const Source& src : sources) {
    SCOPED_TRACE(src.gltf);
    const std::string path = kCorpus + "/" + src.gltf;
    REQUIRE_FILE(path);
    Value doc;
    std::vector<uint8_t> bin;
    if (src.bin) {
      doc = parseJsonFile(path);
      bin = slurp(kCorpus + "/" + src.bin);
    } else {
      std::vector<uint8_t> glb = slurp(path);
      uint32_t json_len;
      std::memcpy(&json_len, &glb[12], 4);
      auto parsed = gltf_json::parseJson(reinterpret_cast<const char*>(&glb[20]), json_len);
      ASSERT_TRUE(parsed.isOk());
      doc = *parsed;
      bin.assign(glb.begin() + 28 + json_len, glb.end());
    }
    auto set = targetsOf(path);
    ASSERT_TRUE(set.isOk()) << set.status().message();
    size_t base = 0, target = 0, compared = 0;
    const auto& meshes = doc.find("meshes")->array;
    for (const Value& mesh : meshes) {
      for (const Value& prim : mesh.find("primitives")->array) {
        const Value* targets = prim.find("targets");
        if (!targets || targets->array.empty()) continue;
        uint32_t vc = set->bases[base].vertex_count;
        for (const Value& t : targets->array) {
          const Target& got_target = set->targets[target];
          EXPECT_EQ(got_target.base, base);
          EXPECT_EQ(got_target.channels.size(), t.object.size());
          for (const auto& kv : t.object) {
            Semantic s = kv.first == "POSITION" ? Semantic::kPosition
                         : kv.first == "NORMAL" ? Semantic::kNormal : Semantic::kTangent;
            const Channel* ch = got_target.findChannel(s);
            ASSERT_NE(ch, nullptr) << kv.first;
            std::vector<float> want = handReadVec3(doc, static_cast<size_t>(kv.second.number), bin);
            std::vector<float> got = denseDeltas(*ch, vc);
            ASSERT_EQ(got.size(), want.size());
            for (size_t i = 0; i < want.size(); ++i) {
              if (want[i] == 0 && got[i] == 0) continue;
              expectBitEqual(got[i], want[i], kv.first + " " + std::to_string(i));
              ++compared;
            }
          }
          ++target;
        }
        ++base;
      }
    }
    EXPECT_EQ(base, set->bases.size());
    EXPECT_EQ(target, set->targets.size());
    EXPECT_GT(compared, 0u);
  }
}

TEST(GltfRoundTrip, SparseWithoutBufferViewIsExact) {
  const std::string path = kCorpus + "/tinygltf-sparse-morph/singleBlendshapeCube_sparse.glb";
  REQUIRE_FILE(path);
  std::vector<uint8_t> glb = slurp(path);
  uint32_t json_len;
  std::memcpy(&json_len, &glb[12], 4);
  auto doc = gltf_json::parseJson(reinterpret_cast<const char*>(&glb[20]), json_len);
  ASSERT_TRUE(doc.isOk());
  std::vector<uint8_t> bin(glb.begin() + 28 + json_len, glb.end());
  const Value& prim = doc->find("meshes")->array[0].find("primitives")->array[0];
  size_t a = static_cast<size_t>(prim.find("targets")->array[0].find("POSITION")->number);
  const Value& acc = doc->find("accessors")->array[a];
  ASSERT_EQ(acc.find("bufferView"), nullptr);
  const Value& sparse = *acc.find("sparse");
  size_t n = num(sparse, "count");
  const Value& iv = doc->find("bufferViews")->array[num(*sparse.find("indices"), "bufferView")];
  const Value& vv = doc->find("bufferViews")->array[num(*sparse.find("values"), "bufferView")];
  size_t ict = num(*sparse.find("indices"), "componentType");
  size_t isz = ict == 5121 ? 1 : ict == 5123 ? 2 : 4;
  auto set = targetsOf(path);
  ASSERT_TRUE(set.isOk()) << set.status().message();
  const Channel* ch = set->targets[0].findChannel(Semantic::kPosition);
  ASSERT_NE(ch, nullptr);
  ASSERT_EQ(ch->indices.size(), n);  // every stored sparse value is non-zero here
  for (size_t i = 0; i < n; ++i) {
    uint32_t idx = 0;
    std::memcpy(&idx, &bin[num(iv, "byteOffset") + num(*sparse.find("indices"), "byteOffset") + i * isz], isz);
    EXPECT_EQ(ch->indices[i], idx);
    for (int k = 0; k < 3; ++k) {
      float f;
      std::memcpy(&f, &bin[num(vv, "byteOffset") + num(*sparse.find("values"), "byteOffset") + (i * 3 + k) * 4], 4);
      expectBitEqual(ch->values[i * 3 + k], f, "sparse value " + std::to_string(i));
    }
  }
}

// facecap: every bufferView is meshopt-compressed. The decoded integer deltas must lie within the
// accessor min/max the file declares and reach them (gltfpack writes exact bounds).
TEST(GltfMeshopt, FacecapDecodesToTheDeclaredBounds) {
  const std::string path = kCorpus + "/threejs-facecap/facecap.glb";
  REQUIRE_FILE(path);
  std::vector<uint8_t> glb = slurp(path);
  uint32_t json_len;
  std::memcpy(&json_len, &glb[12], 4);
  auto doc = gltf_json::parseJson(reinterpret_cast<const char*>(&glb[20]), json_len);
  ASSERT_TRUE(doc.isOk());
  auto set = targetsOf(path);
  ASSERT_TRUE(set.isOk()) << set.status().message();
  ASSERT_EQ(set->bases.size(), 1u);
  EXPECT_EQ(set->bases[0].vertex_count, 2694u);
  EXPECT_EQ(set->bases[0].mesh_index, 2u);
  EXPECT_EQ(set->bases[0].name, "mesh2/0");
  ASSERT_EQ(set->targets.size(), 52u);
  EXPECT_EQ(set->targets[0].name, "browInnerUp");
  EXPECT_EQ(set->targets[51].name, "tongueOut");
  const Value& prim = doc->find("meshes")->array[2].find("primitives")->array[0];
  const auto& targets = prim.find("targets")->array;
  size_t moving = 0;
  for (size_t t = 0; t < 52; ++t) {
    const Target& tg = set->targets[t];
    const Channel* pos = tg.findChannel(Semantic::kPosition);
    const Channel* nrm = tg.findChannel(Semantic::kNormal);
    ASSERT_NE(pos, nullptr);
    ASSERT_NE(nrm, nullptr);
    if (!pos->indices.empty()) ++moving;
    const Value& acc = doc->find("accessors")->array[num(targets[t], "POSITION")];
    std::vector<float> dense = denseDeltas(*pos, 2694);
    for (int k = 0; k < 3; ++k) {
      float lo = 1e30f, hi = -1e30f;
      for (size_t v = 0; v < 2694; ++v) {
        float d = dense[v * 3 + k];
        EXPECT_EQ(d, std::floor(d)) << "non-normalized integers";
        lo = std::min(lo, d);
        hi = std::max(hi, d);
      }
      EXPECT_EQ(lo, acc.find("min")->array[k].number) << tg.name << " component " << k;
      EXPECT_EQ(hi, acc.find("max")->array[k].number) << tg.name << " component " << k;
    }
    for (float n : nrm->values) EXPECT_LE(std::fabs(n), 1.0f);  // i8 normalized
  }
  EXPECT_EQ(moving, 51u);  // 'tongueOut' (the int8 one) moves no vertex
  // The base: u16 positions, also within their declared bounds.
  auto mesh = meshOf(path);
  ASSERT_TRUE(mesh.isOk()) << mesh.status().message();
  ASSERT_EQ(mesh->vertexCount(), 2694u);
  EXPECT_EQ(mesh->faceCount(), 15096u / 3);
  const Value& bacc = doc->find("accessors")->array[num(*prim.find("attributes"), "POSITION")];
  for (int k = 0; k < 3; ++k) {
    float lo = 1e30f, hi = -1e30f;
    for (uint32_t v = 0; v < 2694; ++v) {
      lo = std::min(lo, mesh->positions[v * 3 + k]);
      hi = std::max(hi, mesh->positions[v * 3 + k]);
    }
    EXPECT_EQ(lo, bacc.find("min")->array[k].number);
    EXPECT_EQ(hi, bacc.find("max")->array[k].number);
  }
  EXPECT_NE(mesh->findAttribute(Semantic::kNormal), nullptr);
  EXPECT_NE(mesh->findAttribute(Semantic::kTexCoord, 0), nullptr);
}

TEST(GltfMesh, PicksTheMorphedPrimitiveAndItsAttributes) {
  const std::string path = kCorpus + "/threejs-robotexpressive/RobotExpressive.glb";
  REQUIRE_FILE(path);
  auto mesh = meshOf(path);
  ASSERT_TRUE(mesh.isOk()) << mesh.status().message();
  EXPECT_EQ(mesh->vertexCount(), 302u);  // mesh 2 "Head", primitive 0
  EXPECT_NE(mesh->findAttribute(Semantic::kNormal), nullptr);
  MeshReadOptions o;
  o.mesh_index = 2;
  o.primitive_index = 2;
  auto third = meshOf(path, o);
  ASSERT_TRUE(third.isOk()) << third.status().message();
  EXPECT_EQ(third->vertexCount(), 564u);
  auto set = targetsOf(path, o);
  ASSERT_TRUE(set.isOk()) << set.status().message();
  ASSERT_EQ(set->bases.size(), 1u);
  EXPECT_EQ(set->bases[0].name, "Head/2");
  EXPECT_EQ(set->bases[0].primitive_index, 2u);
  // The base fingerprint is the one of the mesh readMesh returns.
  BaseFingerprint fp = fingerprintMesh(*third);
  EXPECT_TRUE(fp.sameGeometry(set->bases[0]));
}

TEST(GltfMesh, SimpleMorphIsNonIndexed) {
  const std::string path = kCorpus + "/khronos-morph-samples/SimpleMorph/glTF/SimpleMorph.gltf";
  REQUIRE_FILE(path);
  auto mesh = meshOf(path);
  ASSERT_TRUE(mesh.isOk()) << mesh.status().message();
  EXPECT_EQ(mesh->face_indices, (std::vector<uint32_t>{0, 1, 2}));
}

TEST(GltfMesh, BaseAttributesOfTheSyntheticFiles) {
  auto mesh = meshOf(kData + "/custom.gltf");
  ASSERT_TRUE(mesh.isOk()) << mesh.status().message();
  // COLOR_0, TANGENT, TEXCOORD_0, TEXCOORD_1, _PRESSURE (no JOINTS/WEIGHTS)
  ASSERT_EQ(mesh->attributes.size(), 5u);
  const VertexAttribute* colour = mesh->findAttribute(Semantic::kColor, 0);
  const VertexAttribute* tangent = mesh->findAttribute(Semantic::kTangent);
  const VertexAttribute* uv0 = mesh->findAttribute(Semantic::kTexCoord, 0);
  const VertexAttribute* uv1 = mesh->findAttribute(Semantic::kTexCoord, 1);
  const VertexAttribute* pressure = mesh->findAttribute(Semantic::kCustom, 0, "_PRESSURE");
  ASSERT_TRUE(colour && tangent && uv0 && uv1 && pressure);
  EXPECT_EQ(uv0->values, (std::vector<float>{0, 1, 1, 1, 1, 0, 0, 0}));
  EXPECT_EQ(colour->components, 4u);
  EXPECT_EQ(tangent->components, 3u);  // xyz of the VEC4 tangent
  EXPECT_EQ(tangent->values, (std::vector<float>{1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0}));
  EXPECT_EQ(uv1->values, (std::vector<float>{0, 0, 1, 0, 1, 1, 0, 1}));
  EXPECT_EQ(pressure->components, 1u);

  auto q = meshOf(kData + "/quantized.gltf");
  ASSERT_TRUE(q.isOk()) << q.status().message();
  EXPECT_EQ(q->positions, (std::vector<float>{0, 0, 0, 100, 0, 0, 100, 100, 0, 0, 100, 0}));
  EXPECT_EQ(q->face_indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3}));
  const VertexAttribute* n = q->findAttribute(Semantic::kNormal);
  ASSERT_NE(n, nullptr);
  EXPECT_EQ(n->values, (std::vector<float>{0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1}));  // int8 127 / 127
  const VertexAttribute* uv = q->findAttribute(Semantic::kTexCoord, 0);
  ASSERT_NE(uv, nullptr);
  EXPECT_EQ(uv->values, (std::vector<float>{0, 0, 1, 0, 1, 1, 0, 1}));  // uint16 65535 / 65535
}

TEST(GltfMesh, OptionsSelectAndReportErrors) {
  auto bytes = readInput(kData + "/multi.glb");
  ASSERT_TRUE(bytes.isOk());
  MeshReadOptions o;
  o.mesh_index = 1;
  auto tri = readMesh("multi.glb", *bytes, "", o);
  ASSERT_TRUE(tri.isOk()) << tri.status().message();
  EXPECT_EQ(tri->vertexCount(), 3u);
  o.mesh_index = 7;
  auto bad = readMesh("multi.glb", *bytes, "", o);
  ASSERT_FALSE(bad.isOk());
  EXPECT_EQ(bad.status().code(), ErrorCode::kUsage);
  EXPECT_EQ(bad.status().message(), "mesh index 7 out of range (the file has 2 meshes)");
  // The same bytes under another name still read as GLB (by magic).
  EXPECT_TRUE(readMesh("multi.gltf", *bytes).isOk());
  // Warnings are collected when asked for.
  auto custom = readInput(kData + "/custom.gltf");
  ASSERT_TRUE(custom.isOk());
  std::vector<std::string> warnings;
  MeshReadOptions w;
  w.warnings = &warnings;
  auto set = readEmbeddedTargets(kData + "/custom.gltf", *custom, "", w);
  ASSERT_TRUE(set.isOk()) << set.status().message();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "mesh 0 primitive 0: target 1 'smile' repeats a name; renamed to 'smile_2'");
  // Formats without targets refuse.
  EXPECT_EQ(readEmbeddedTargets("a.obj", {}).status().code(), ErrorCode::kUnsupported);
}

TEST(GltfMesh, ManyPrimitivesInOneParseAreEachWhatOneReadGives) {
  // readGltfMeshes (the --base / --base-mesh reads of every base primitive of a file) parses the
  // file once; each element is readGltfMesh's result for that mesh and primitive, errors included.
  auto bytes = readInput(kData + "/multi.glb");
  ASSERT_TRUE(bytes.isOk());
  const std::vector<std::pair<uint32_t, uint32_t>> which = {{1, 0}, {0, 0}, {7, 0}, {0, 9}, {1, 0}};
  std::vector<Result<Mesh>> many = readGltfMeshes("multi.glb", *bytes, which);
  ASSERT_EQ(many.size(), which.size());
  size_t ok = 0;
  for (size_t i = 0; i < which.size(); ++i) {
    SCOPED_TRACE(i);
    MeshReadOptions o;
    o.mesh_index = int(which[i].first);
    o.primitive_index = int(which[i].second);
    Result<Mesh> one = readGltfMesh("multi.glb", *bytes, o);
    ASSERT_EQ(many[i].isOk(), one.isOk());
    if (!one.isOk()) {
      EXPECT_EQ(many[i].status().code(), one.status().code());
      EXPECT_EQ(many[i].status().message(), one.status().message());
      continue;
    }
    ++ok;
    EXPECT_EQ(many[i]->positions, one->positions);
    EXPECT_EQ(many[i]->face_sizes, one->face_sizes);
    EXPECT_EQ(many[i]->face_indices, one->face_indices);
    EXPECT_EQ(many[i]->attributes.size(), one->attributes.size());
  }
  EXPECT_EQ(ok, 3u);
  EXPECT_EQ(many[2].status().message(), "mesh index 7 out of range (the file has 2 meshes)");
  EXPECT_NE(many[0]->vertexCount(), many[1]->vertexCount());  // two different primitives
  // A file that does not parse: every element carries that error.
  auto bad = readInput(kData + "/bad-json.gltf");
  ASSERT_TRUE(bad.isOk());
  std::vector<Result<Mesh>> none = readGltfMeshes(kData + "/bad-json.gltf", *bad, {{0, 0}, {1, 0}});
  Result<Mesh> one = readGltfMesh(kData + "/bad-json.gltf", *bad);
  ASSERT_FALSE(one.isOk());
  ASSERT_EQ(none.size(), 2u);
  for (const Result<Mesh>& r : none) EXPECT_EQ(r.status().message(), one.status().message());
  EXPECT_TRUE(readGltfMeshes("multi.glb", *bytes, {}).empty());
}

// ---- channel selection, files read, KHR_draco_mesh_compression --------------------------------

TEST(GltfTargets, ChannelListKeepsOnlyTheListedChannels) {
  MeshReadOptions o;
  o.target_channels = {"texcoord1", "position"};
  auto set = targetsOf(kData + "/custom.gltf", o);
  ASSERT_TRUE(set.isOk()) << set.status().message();
  ASSERT_EQ(set->targets.size(), 3u);
  for (const Target& t : set->targets) {
    ASSERT_EQ(t.channels.size(), 2u) << t.name;
    EXPECT_EQ(t.channels[0].label(), "position");
    EXPECT_EQ(t.channels[1].label(), "texcoord1");
  }
  // The kept channels are exactly those read without a list.
  auto all = targetsOf(kData + "/custom.gltf");
  ASSERT_TRUE(all.isOk()) << all.status().message();
  const Channel* uv = all->targets[2].findChannel(Semantic::kTexCoord, 1);
  ASSERT_NE(uv, nullptr);
  EXPECT_EQ(set->targets[2].channels[1].indices, uv->indices);
  EXPECT_EQ(set->targets[2].channels[1].values, uv->values);

  o.target_channels = {"position", "normal"};
  auto missing = targetsOf(kData + "/custom.gltf", o);
  ASSERT_FALSE(missing.isOk());
  EXPECT_EQ(missing.status().code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(missing.status().message(), "no morph target has a normal channel (asked for by the channel list)");
}

TEST(GltfFiles, ExternalBuffersAreReported) {
  std::vector<std::string> files;
  MeshReadOptions o;
  o.files_read = &files;
  auto set = targetsOf(kData + "/external.gltf", o);
  ASSERT_TRUE(set.isOk()) << set.status().message();
  EXPECT_EQ(files, std::vector<std::string>{kData + "/external.bin"});
  files.clear();
  ASSERT_TRUE(meshOf(kData + "/external.gltf", o).isOk());
  EXPECT_EQ(files, std::vector<std::string>{kData + "/external.bin"});
  // A missing buffer is still reported (a build must rerun once it appears).
  files.clear();
  EXPECT_EQ(meshOf(kData + "/bad-missing-buffer.gltf", o).status().code(), ErrorCode::kIo);
  EXPECT_EQ(files, std::vector<std::string>{kData + "/missing.bin"});
  // Embedded buffers open no file.
  files.clear();
  ASSERT_TRUE(meshOf(kData + "/multi.glb", o).isOk());
  EXPECT_TRUE(files.empty());
}

TEST(GltfDraco, TargetsAndBaseEqualTheUncompressedPrimitive) {
  auto draco = targetsOf(kData + "/draco.glb");
  auto plain = targetsOf(kData + "/draco-uncompressed.glb");
  ASSERT_TRUE(draco.isOk()) << draco.status().message();
  ASSERT_TRUE(plain.isOk()) << plain.status().message();
  auto a = writeTargetFile(*draco, {});
  auto b = writeTargetFile(*plain, {});
  ASSERT_TRUE(a.isOk() && b.isOk());
  EXPECT_EQ(*a, *b);
  ASSERT_EQ(draco->targets.size(), 2u);
  EXPECT_EQ(draco->targets[0].name, "raise");

  auto dm = meshOf(kData + "/draco.glb");
  auto pm = meshOf(kData + "/draco-uncompressed.glb");
  ASSERT_TRUE(dm.isOk()) << dm.status().message();
  ASSERT_TRUE(pm.isOk()) << pm.status().message();
  EXPECT_EQ(dm->positions, pm->positions);
  EXPECT_EQ(dm->face_indices, pm->face_indices);
  ASSERT_EQ(dm->attributes.size(), pm->attributes.size());
  for (size_t i = 0; i < dm->attributes.size(); ++i) {
    const VertexAttribute& x = dm->attributes[i];
    const VertexAttribute& y = pm->attributes[i];
    const std::string label = channelLabel(x.semantic, x.set, x.name);
    EXPECT_EQ(label, channelLabel(y.semantic, y.set, y.name));
    EXPECT_EQ(x.values, y.values) << label;
  }
}

TEST(GltfDraco, DecodedGridIsTheSourceGridWithinTheQuantizationStep) {
  // scripts/make-gltf-testdata.py: a 4x4 grid x = 0.5 i, y = 0.5 j, z = 0.125 at the four inner
  // vertices, positions quantized to 14 bits over the 1.5-unit range (step 1.5 / 16383).
  auto mesh = meshOf(kData + "/draco.glb");
  ASSERT_TRUE(mesh.isOk()) << mesh.status().message();
  ASSERT_EQ(mesh->vertexCount(), 16u);
  EXPECT_EQ(mesh->face_indices.size(), 54u);
  const double step = 1.5 / 16383;
  std::set<int> seen;
  for (uint32_t v = 0; v < 16; ++v) {
    const float* p = &mesh->positions[3 * v];
    int i = static_cast<int>(std::lround(p[0] / 0.5)), j = static_cast<int>(std::lround(p[1] / 0.5));
    ASSERT_TRUE(i >= 0 && i < 4 && j >= 0 && j < 4) << "vertex " << v;
    double z = (i == 1 || i == 2) && (j == 1 || j == 2) ? 0.125 : 0.0;
    EXPECT_LE(std::fabs(p[0] - 0.5 * i), step) << "vertex " << v;
    EXPECT_LE(std::fabs(p[1] - 0.5 * j), step) << "vertex " << v;
    EXPECT_LE(std::fabs(p[2] - z), step) << "vertex " << v;
    seen.insert(j * 4 + i);
  }
  EXPECT_EQ(seen.size(), 16u);  // every source vertex once
}

TEST(GltfJson, WriteJsonReadsBackTheSameDocument) {
  const std::string text =
      "{\"a\":[1,-2.5,1e300,0.1,9007199254740993,true,false,null],\"s\":\"q\\\"\\\\\\n\\u0001\xc3\xa9\","
      "\"o\":{},\"e\":[],\"a\":2}";
  auto v = gltf_json::parseJson(text.data(), text.size());
  ASSERT_TRUE(v.isOk()) << v.status().message();
  std::string written = gltf_json::writeJson(*v);
  auto again = gltf_json::parseJson(written.data(), written.size());
  ASSERT_TRUE(again.isOk()) << again.status().message() << " in " << written;
  EXPECT_EQ(gltf_json::writeJson(*again), written);
  ASSERT_EQ(again->object.size(), 5u);  // a repeated member stays repeated, in order
  const Value& a = again->object[0].second;
  ASSERT_EQ(a.array.size(), 8u);
  EXPECT_EQ(a.array[1].number, -2.5);
  EXPECT_EQ(a.array[2].number, 1e300);
  EXPECT_EQ(a.array[3].number, 0.1);  // 17 digits: the same double
  EXPECT_EQ(again->find("s")->string, std::string("q\"\\\n\x01\xc3\xa9"));
  EXPECT_EQ(written.substr(0, 5), "{\"a\":");
}

}  // namespace

TEST(GltfMesh, KeepsTheNodesThatPlaceTheMeshAndItsName) {
  // nodes.gltf: Rig (translation, rotation) > Head (matrix) > unnamed (scale, mesh 0); a second
  // instance of mesh 0 comes later; mesh 1 is instanced by a skinned node.
  auto face = meshOf(kData + "/nodes.gltf");
  ASSERT_TRUE(face.isOk()) << face.status().message();
  ASSERT_TRUE(face->name.has_value());
  EXPECT_EQ(*face->name, "Face");
  ASSERT_EQ(face->nodes.size(), 3u);
  EXPECT_EQ(face->nodes[0].name, "Rig");
  EXPECT_EQ(face->nodes[0].translation, (std::vector<double>{0, 1, 0}));
  EXPECT_EQ(face->nodes[0].rotation, (std::vector<double>{0, 0, 0.70710678, 0.70710678}));
  EXPECT_TRUE(face->nodes[0].matrix.empty() && face->nodes[0].scale.empty());
  EXPECT_EQ(face->nodes[1].name, "Head");
  EXPECT_EQ(face->nodes[1].matrix, (std::vector<double>{2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 0, 0, 0.5, 1}));
  EXPECT_EQ(face->nodes[2].name, "");
  EXPECT_EQ(face->nodes[2].scale, (std::vector<double>{0.5, 0.5, 0.5}));
  EXPECT_TRUE(hasNodeTransform(*face));
  EXPECT_EQ(face->target_weights, (std::vector<std::pair<std::string, double>>{{"puff", 0.25}}));
  // The positions stay in mesh space.
  EXPECT_EQ(face->positions, (std::vector<float>{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}));

  MeshReadOptions o;
  o.mesh_index = 1;
  auto skinned = meshOf(kData + "/nodes.gltf", o);
  ASSERT_TRUE(skinned.isOk()) << skinned.status().message();
  EXPECT_EQ(skinned->name.value_or("unset"), "Skinned");
  EXPECT_TRUE(skinned->nodes.empty());  // glTF ignores a skinned node's transform
  EXPECT_FALSE(hasNodeTransform(*skinned));

  // A mesh without a name and without nodes (custom.gltf's node has only the mesh).
  auto plain = meshOf(kData + "/custom.gltf");
  ASSERT_TRUE(plain.isOk());
  EXPECT_EQ(plain->name.value_or("unset"), "custom");
  ASSERT_EQ(plain->nodes.size(), 1u);
  EXPECT_FALSE(hasNodeTransform(*plain));
}

TEST(GltfMesh, TheWrittenNodesReadBackTheSame) {
  auto face = meshOf(kData + "/nodes.gltf");
  ASSERT_TRUE(face.isOk()) << face.status().message();
  Result<MeshWriteResult> written = writeGltfMesh(*face, true);
  ASSERT_TRUE(written.isOk()) << written.status().message();
  EXPECT_TRUE(written->dropped.empty());
  auto back = readMesh("face.glb", written->bytes, "", {});
  ASSERT_TRUE(back.isOk()) << back.status().message();
  EXPECT_EQ(back->name, face->name);
  ASSERT_EQ(back->nodes.size(), face->nodes.size());
  for (size_t i = 0; i < face->nodes.size(); ++i) {
    EXPECT_EQ(back->nodes[i].name, face->nodes[i].name) << i;
    EXPECT_EQ(back->nodes[i].matrix, face->nodes[i].matrix) << i;
    EXPECT_EQ(back->nodes[i].translation, face->nodes[i].translation) << i;
    EXPECT_EQ(back->nodes[i].rotation, face->nodes[i].rotation) << i;
    EXPECT_EQ(back->nodes[i].scale, face->nodes[i].scale) << i;
  }
  // OBJ and PLY cannot hold them and say so.
  Result<MeshWriteResult> obj = writeObj(*face);
  ASSERT_TRUE(obj.isOk());
  EXPECT_EQ(obj->dropped, (std::vector<std::string>{"node transforms"}));
  Result<MeshWriteResult> ply = writePly(*face, false);
  ASSERT_TRUE(ply.isOk());
  EXPECT_EQ(ply->dropped, (std::vector<std::string>{"node transforms"}));
}
