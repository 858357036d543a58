// PLY and Draco .drc reading through Draco: Draco's own test files (counts, point sets, bounding
// boxes compared with the OBJ they were encoded from) and the small files in testdata/ply-drc.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "morphpack/formats/file_io.h"
#include "morphpack/formats/mesh_io.h"
#include "morphpack/formats/ply_drc.h"

using namespace morphpack;

namespace {

const std::string kDraco = std::string(MORPHPACK_CORPUS) + "/draco-testdata/";
const std::string kData = std::string(MORPHPACK_TESTDATA) + "/ply-drc/";

#define REQUIRE_FILE(path)                                                         \
  do {                                                                             \
    if (!std::ifstream(path).good()) {                                             \
      GTEST_SKIP() << "SKIPPED: " << (path) << " is absent (corpus not present)";  \
    }                                                                              \
  } while (0)

Result<Mesh> meshOf(const std::string& path) {
  auto bytes = readInput(path);
  if (!bytes) return bytes.status();
  return readMesh(path, *bytes);
}

using Point = std::array<float, 3>;

// Distinct positions of the vertices that faces use.
std::set<Point> usedPositions(const Mesh& m) {
  std::set<Point> s;
  for (uint32_t v : m.face_indices) s.insert({m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]});
  return s;
}

double distance(const Point& a, const Point& b) {
  double s = 0;
  for (int k = 0; k < 3; ++k) s += (double(a[k]) - b[k]) * (double(a[k]) - b[k]);
  return std::sqrt(s);
}

// Every point of `a` has a point of `b` within `tolerance`, and vice versa.
void expectSamePointSets(const std::set<Point>& a, const std::set<Point>& b, double tolerance) {
  for (const auto* pair : {&a, &b}) {
    const std::set<Point>& from = *pair;
    const std::set<Point>& to = pair == &a ? b : a;
    for (const Point& p : from) {
      double best = 1e30;
      for (const Point& q : to) best = std::min(best, distance(p, q));
      EXPECT_LE(best, tolerance) << p[0] << " " << p[1] << " " << p[2];
    }
  }
}

TEST(DracoCorpus, EncodedTestNmMatchesItsObj) {
  REQUIRE_FILE(kDraco + "test_nm.obj");
  auto obj = meshOf(kDraco + "test_nm.obj");
  ASSERT_TRUE(obj.isOk()) << obj.status().message();
  std::set<Point> want = usedPositions(*obj);
  for (const char* name : {"test_nm.obj.edgebreaker.cl10.2.2.drc", "test_nm.obj.sequential.cl3.2.2.drc",
                           "test_nm.obj.edgebreaker.1.1.0.drc"}) {
    SCOPED_TRACE(name);
    auto drc = meshOf(kDraco + name);
    ASSERT_TRUE(drc.isOk()) << drc.status().message();
    EXPECT_EQ(drc->faceCount(), obj->faceCount());
    for (uint32_t s : drc->face_sizes) EXPECT_EQ(s, 3u);
    // Draco splits points where attribute values differ and drops unused vertices, so compare
    // the distinct positions the faces use, within the quantization error.
    std::set<Point> got = usedPositions(*drc);
    EXPECT_EQ(got.size(), want.size());
    expectSamePointSets(got, want, 2.0 * 2 / (1 << 10));  // bbox side 2, at least 10 bits
    ASSERT_NE(drc->findAttribute(Semantic::kNormal), nullptr);
  }
}

TEST(DracoCorpus, CubePlyAndDrcAgree) {
  REQUIRE_FILE(kDraco + "cube_att.ply");
  auto ply = meshOf(kDraco + "cube_att.ply");
  auto drc = meshOf(kDraco + "cube_att.drc");
  auto eb = meshOf(kDraco + "cube_att.obj.edgebreaker.cl10.2.2.drc");
  ASSERT_TRUE(ply.isOk()) << ply.status().message();
  ASSERT_TRUE(drc.isOk()) << drc.status().message();
  ASSERT_TRUE(eb.isOk()) << eb.status().message();
  for (const Mesh* m : {&*ply, &*drc, &*eb}) {
    EXPECT_EQ(m->vertexCount(), 24u);
    EXPECT_EQ(m->faceCount(), 12u);
    ASSERT_NE(m->findAttribute(Semantic::kNormal), nullptr);
  }
  // The unit cube's corners survive quantization exactly.
  EXPECT_EQ(usedPositions(*ply), usedPositions(*drc));
  EXPECT_EQ(usedPositions(*drc), usedPositions(*eb));
  EXPECT_EQ(usedPositions(*ply).size(), 8u);
  EXPECT_NE(drc->findAttribute(Semantic::kTexCoord, 0), nullptr);
}

// 8-bit colours end up in [0, 1], each exactly c / 255 for an integer c.
void expectByteColours(const VertexAttribute& colour) {
  for (float c : colour.values) {
    EXPECT_GE(c, 0.0f);
    EXPECT_LE(c, 1.0f);
    float scaled = std::round(c * 255.0f);
    EXPECT_EQ(c, scaled / 255.0f);
  }
}

TEST(DracoCorpus, BinaryPlyFiles) {
  REQUIRE_FILE(kDraco + "Box.ply");
  auto box = meshOf(kDraco + "Box.ply");
  ASSERT_TRUE(box.isOk()) << box.status().message();
  EXPECT_EQ(box->vertexCount(), 24u);
  EXPECT_EQ(box->faceCount(), 12u);  // 8 PLY faces, quads among them, triangulated by Draco
  const VertexAttribute* colour = box->findAttribute(Semantic::kColor, 0);
  ASSERT_NE(colour, nullptr);
  EXPECT_EQ(colour->components, 3u);
  expectByteColours(*colour);

  auto pc = meshOf(kDraco + "test_pos_color.ply");
  ASSERT_TRUE(pc.isOk()) << pc.status().message();
  EXPECT_EQ(pc->vertexCount(), 114u);
  EXPECT_GT(pc->faceCount(), 0u);
  colour = pc->findAttribute(Semantic::kColor, 0);
  ASSERT_NE(colour, nullptr);
  expectByteColours(*colour);
  std::set<float> distinct(colour->values.begin(), colour->values.end());
  EXPECT_GT(distinct.size(), 2u);
}

TEST(DracoCorpus, LargerBitstreams) {
  REQUIRE_FILE(kDraco + "bunny_gltf.drc");
  for (const char* name : {"bunny_gltf.drc", "car.drc"}) {
    SCOPED_TRACE(name);
    auto m = meshOf(kDraco + name);
    ASSERT_TRUE(m.isOk()) << m.status().message();
    EXPECT_GT(m->faceCount(), 1000u);
    for (uint32_t v : m->face_indices) ASSERT_LT(v, m->vertexCount());
    for (float f : m->positions) ASSERT_TRUE(std::isfinite(f));
  }
}

TEST(PlyDrc, SmallQuads) {
  auto base = meshOf(kData + "quad-base.ply");
  auto smile = meshOf(kData + "quad-smile.ply");
  ASSERT_TRUE(base.isOk()) << base.status().message();
  ASSERT_TRUE(smile.isOk()) << smile.status().message();
  EXPECT_EQ(base->positions, (std::vector<float>{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}));
  EXPECT_EQ(base->face_indices, smile->face_indices);
  EXPECT_EQ(smile->positions[7], 1.25f);
  const VertexAttribute* c = base->findAttribute(Semantic::kColor, 0);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->values, (std::vector<float>{1, 0, 0, 0, 1, 0, 1, 1, 1, 0, 0, 0.2f}));
}

TEST(PlyDrc, BadInputIsInvalid) {
  for (const char* name : {"bad-nan.ply", "bad-header.ply", "bad-garbage.drc"}) {
    auto m = meshOf(kData + name);
    ASSERT_FALSE(m.isOk()) << name;
    EXPECT_EQ(m.status().code(), ErrorCode::kInvalidInput) << name << ": " << m.status().message();
  }
  // Fuzzer finds: face lists running past the data used to crash draco::PlyDecoder and
  // draco::PlyReader; readPly walks the layout itself first.
  const std::string kFuzz = std::string(MORPHPACK_TESTDATA) + "/fuzz-regressions/fuzz_ply/";
  auto segv = meshOf(kFuzz + "draco-ply-decoder-segv.ply");
  ASSERT_FALSE(segv.isOk());
  EXPECT_EQ(segv.status().message(), "ply: the data ends inside element 'face' entry 29");
  auto overread = meshOf(kFuzz + "draco-ply-reader-list-overread.ply");
  ASSERT_FALSE(overread.isOk());
  EXPECT_EQ(overread.status().code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(overread.status().message().rfind("ply: header line 26: unexpected 'p", 0), 0u)
      << overread.status().message();
  // A fuzzer find: a 353-byte .drc whose edgebreaker header claims 791 million faces made Draco
  // reserve more than 2 GB before reading any of them.
  auto huge = meshOf(std::string(MORPHPACK_TESTDATA) + "/fuzz-regressions/fuzz_drc/draco-edgebreaker-huge-reserve.drc");
  ASSERT_FALSE(huge.isOk());
  EXPECT_EQ(huge.status().code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(huge.status().message(),
            "draco: the connectivity header claims 791621423 faces and 791621423 vertices, more than a "
            "353-byte file can hold");
  EXPECT_FALSE(readDrc({}).isOk());
  EXPECT_FALSE(readPly({}).isOk());
}

}  // namespace
