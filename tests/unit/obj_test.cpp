#include <gtest/gtest.h>

#include <sys/stat.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <system_error>
#include <vector>

#include "morphpack/formats/file_io.h"
#include "morphpack/formats/obj.h"

using namespace morphpack;

namespace {
Result<Mesh> parse(const std::string& text) { return readObj(text.data(), text.size()); }

Mesh parseOk(const std::string& text) {
  Result<Mesh> r = parse(text);
  EXPECT_TRUE(r.isOk()) << r.status().message();
  return r.isOk() ? std::move(r).value() : Mesh{};
}

std::string parseError(const std::string& text) {
  Result<Mesh> r = parse(text);
  EXPECT_FALSE(r.isOk());
  if (r.isOk()) return "";
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput);
  return r.status().message();
}

uint32_t bits(float f) {
  uint32_t b;
  std::memcpy(&b, &f, 4);
  return b;
}

bool exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

const std::string kTri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
}  // namespace

TEST(ObjReader, FloatsAreCorrectlyRoundedFloat32) {
  Mesh m = parseOk("v 0.1 1e-7 3.4028235e38\nv 1.00000005960464477539062501 "
                   "1.000000059604644775390625 -0\nv +1.5 1e-45 1e-50\n");
  ASSERT_EQ(m.vertexCount(), 3u);
  EXPECT_EQ(bits(m.positions[0]), bits(0.1f));
  EXPECT_EQ(bits(m.positions[1]), bits(1e-7f));
  EXPECT_EQ(bits(m.positions[2]), bits(std::numeric_limits<float>::max()));
  // Just above the midpoint between 1 and the next float: rounds up (a strtod-then-cast reader
  // rounds twice and gets 1). Exactly the midpoint: ties to even, 1.
  EXPECT_EQ(bits(m.positions[3]), bits(std::nextafter(1.0f, 2.0f)));
  EXPECT_EQ(bits(m.positions[4]), bits(1.0f));
  EXPECT_EQ(bits(m.positions[5]), bits(-0.0f));
  EXPECT_EQ(m.positions[6], 1.5f);
  EXPECT_EQ(bits(m.positions[7]), bits(std::numeric_limits<float>::denorm_min()));
  EXPECT_EQ(bits(m.positions[8]), 0u);
}

// Every plain decimal the reader's fast path takes (up to 15 digits) must give the float
// std::from_chars gives: random decimals of 1..17 digits at every point position, exact ties
// between two floats (which round to even) and values just beside them.
TEST(ObjReader, PlainDecimalsMatchFromCharsBitForBit) {
  std::vector<std::string> numbers = {
      "16777216", "16777217", "16777218", "16777219", "16777217.000001", "16777216.999999",
      "8388608.5", "8388609.5", "8388608.499999", "0.000000", "-0.000000", "0", "-0",
      "1.00000005960464", "1.00000005960465", "33554435", "33554433", "3.4028234e38",
      "0.00000000000001", "0.000000000000011", "999999999999999", "-999999999999999.",
      "123456789012345", "1234567890123456", "12345678901234567", "0.1", "11.838700",
      "-2.482510", "0.0000001", "0.00000000000000001"};
  uint64_t s = 99;
  auto next = [&]() {
    uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  };
  for (int i = 0; i < 60000; ++i) {
    int digits = 1 + static_cast<int>(next() % 17);
    std::string d;
    for (int k = 0; k < digits; ++k) d.push_back(static_cast<char>('0' + next() % 10));
    int point = static_cast<int>(next() % (digits + 1));
    std::string t = (next() & 1) ? "-" : "";
    t += d.substr(0, point);
    if (point == 0) t += "0";
    if (point < digits) t += "." + d.substr(point);
    numbers.push_back(t);
  }
  // 2^k + 2^(k-24) for small k: ties whose decimal text is short enough for the fast path.
  for (int k = 24; k < 40; ++k) {
    double tie = std::ldexp(1.0, k) + std::ldexp(1.0, k - 24);
    char b[64];
    std::snprintf(b, sizeof b, "%.0f", tie);
    numbers.push_back(b);
    std::snprintf(b, sizeof b, "%.0f", tie + 1);
    numbers.push_back(b);
  }
  std::string text;
  for (size_t i = 0; i < numbers.size(); ++i) {
    text += "v " + numbers[i] + " " + numbers[(i + 1) % numbers.size()] + " 0\n";
  }
  text += "vt 0.5 0.25\nf 1/1 2/1 3/1\n";
  Mesh m = parseOk(text);
  ASSERT_EQ(m.vertexCount(), numbers.size());
  size_t checked = 0;
  for (size_t i = 0; i < numbers.size(); ++i) {
    const std::string& t = numbers[i];
    const char* b = t.data();
    float want = 0;
    std::from_chars_result r = std::from_chars(b, b + t.size(), want);
    if (r.ec != std::errc() || r.ptr != b + t.size()) {
      // Not a complete number for from_chars (e.g. "999999999999999."): nothing to compare.
      continue;
    }
    ASSERT_EQ(bits(m.positions[3 * i]), bits(want)) << "'" << t << "'";
    ++checked;
  }
  EXPECT_GT(checked, numbers.size() - 10);
}

TEST(ObjReader, IgnoresWAndVertexColours) {
  Mesh m = parseOk("v 1 2 3 0.5\nv 4 5 6 0.1 0.2 0.3\nv 7 8 9 1 0.1 0.2 0.3\n");
  EXPECT_EQ(m.positions, (std::vector<float>{1, 2, 3, 4, 5, 6, 7, 8, 9}));
}

TEST(ObjReader, NeedsNoTerminatingNul) {
  std::string text = "v 1 2 35";
  Result<Mesh> r = readObj(text.data(), text.size() - 1);
  ASSERT_TRUE(r.isOk()) << r.status().message();
  EXPECT_EQ(r->positions, (std::vector<float>{1, 2, 3}));
}

TEST(ObjReader, LastFaceLineNeedsNoTerminatingNul) {
  // The digits of the last corner end at the buffer's end, with more digits in memory after it.
  std::string text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 34";
  Result<Mesh> r = readObj(text.data(), text.size() - 1);
  ASSERT_TRUE(r.isOk()) << r.status().message();
  EXPECT_EQ(r->face_indices, (std::vector<uint32_t>{0, 1, 2}));
  std::string crlf = "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1/1 2/1 3/19\r";
  EXPECT_EQ(parseError(crlf.substr(0, crlf.size() - 2) + "\r"), "line 4: texture coordinate index 1 out of range (file has 0 texture coordinates)");
}

// readObjLike gives exactly readObj's result, whether it takes the lockstep path or not.
void expectLikeEqualsReadObj(const std::string& like, const std::string& text) {
  Result<Mesh> like_mesh = parse(like);
  ASSERT_TRUE(like_mesh.isOk()) << like_mesh.status().message();
  Result<Mesh> want = parse(text);
  Result<Mesh> got = readObjLike(text.data(), text.size(), like.data(), like.size(), *like_mesh);
  ASSERT_EQ(got.isOk(), want.isOk()) << text;
  if (!want.isOk()) {
    EXPECT_EQ(got.status().code(), want.status().code());
    EXPECT_EQ(got.status().message(), want.status().message());
    return;
  }
  EXPECT_EQ(got->positions, want->positions);
  EXPECT_EQ(got->face_sizes, want->face_sizes);
  EXPECT_EQ(got->face_indices, want->face_indices);
  ASSERT_EQ(got->attributes.size(), want->attributes.size());
  for (size_t a = 0; a < want->attributes.size(); ++a) {
    EXPECT_EQ(got->attributes[a].semantic, want->attributes[a].semantic);
    EXPECT_EQ(got->attributes[a].values, want->attributes[a].values);
  }
}

TEST(ObjReader, LikeGivesReadObjsResult) {
  const std::string base =
      "# base\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvn 0 0 1\nvn 0 1 0\n"
      "f 1/1/1 2/1/1 3/1/2\nf -3//2 -2//1 -1//1\n";
  // Only the v lines differ (also in spelling, comments and extra components): lockstep path.
  expectLikeEqualsReadObj(base, "# base\nv 0 0 0.5\nv 1.25 0 0 # moved\nv 0 1 0 1\nv 1 1e-3 0\nvt 0 0\n"
                                "vn 0 0 1\nvn 0 1 0\nf 1/1/1 2/1/1 3/1/2\nf -3//2 -2//1 -1//1\n");
  // A v line with an error: readObj's message and line.
  expectLikeEqualsReadObj(base, "# base\nv 0 0 0\nv 1 0 0\nv 0 1 x\nv 1 1 0\nvt 0 0\nvn 0 0 1\n"
                                "vn 0 1 0\nf 1/1/1 2/1/1 3/1/2\nf -3//2 -2//1 -1//1\n");
  expectLikeEqualsReadObj(base, "# base\nv 0 0 0\nv 1 0 0\nv 0 1 inf\nv 1 1 0\nvt 0 0\nvn 0 0 1\n"
                                "vn 0 1 0\nf 1/1/1 2/1/1 3/1/2\nf -3//2 -2//1 -1//1\n");
  // Other faces, another normal, a line more or less, a v line where the base has none, a
  // continued line, CRLF, no last line break: readObj decides.
  expectLikeEqualsReadObj(base, "# base\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvn 0 0 1\n"
                                "vn 0 1 0\nf 1/1/1 2/1/1 4/1/2\nf -3//2 -2//1 -1//1\n");
  expectLikeEqualsReadObj(base, "# base\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvn 0 0 -1\n"
                                "vn 0 1 0\nf 1/1/1 2/1/1 3/1/2\nf -3//2 -2//1 -1//1\n");
  expectLikeEqualsReadObj(base, "# base\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvn 0 0 1\n"
                                "vn 0 1 0\nf 1/1/1 2/1/1 3/1/2\n");
  expectLikeEqualsReadObj(base, base + "v 2 2 2\n");
  expectLikeEqualsReadObj(base, "v 9 9 9\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvn 0 0 1\n"
                                "vn 0 1 0\nf 1/1/1 2/1/1 3/1/2\nf -3//2 -2//1 -1//1\n");
  expectLikeEqualsReadObj(base, "# base\nv 0 0 \\\n0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvn 0 0 1\n"
                                "vn 0 1 0\nf 1/1/1 2/1/1 3/1/2\nf -3//2 -2//1 -1//1\n");
  expectLikeEqualsReadObj(base, "# base\r\nv 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nv 1 1 0\r\nvt 0 0\r\n"
                                "vn 0 0 1\r\nvn 0 1 0\r\nf 1/1/1 2/1/1 3/1/2\r\nf -3//2 -2//1 -1//1\r\n");
  expectLikeEqualsReadObj(base, base.substr(0, base.size() - 1));
  expectLikeEqualsReadObj(base, "v 1 2 3\n");
}

TEST(ObjReader, FaceCornerForms) {
  Mesh m = parseOk(kTri + "v 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\n"
                          "f 1 2 3\nf 1/1 2/2 4/3\nf 1//1 2//1 3//1\nf 2/1/1 4/2/1 3/3/1\n");
  EXPECT_EQ(m.face_sizes, (std::vector<uint32_t>{3, 3, 3, 3}));
  EXPECT_EQ(m.face_indices, (std::vector<uint32_t>{0, 1, 2, 0, 1, 3, 0, 1, 2, 1, 3, 2}));
}

TEST(ObjReader, RelativeIndicesCountBackFromTheFaceLine) {
  Mesh m = parseOk("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 1 1 0\nf -3 -1 -2\n");
  EXPECT_EQ(m.face_indices, (std::vector<uint32_t>{0, 1, 2, 1, 3, 2}));
}

TEST(ObjReader, ForwardReferencesAreResolvedAtTheEnd) {
  Mesh m = parseOk("f 1 2 3\n" + kTri);
  EXPECT_EQ(m.face_indices, (std::vector<uint32_t>{0, 1, 2}));
}

TEST(ObjReader, NGonsQuadsAndTriangles) {
  Mesh m = parseOk("v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 2 0\nv -1 1 0\n"
                   "f 1 2 3 4 5 6\nf 1 2 3 4\nf 1 2 3\nf 1 2 3 4 5\n");
  EXPECT_EQ(m.face_sizes, (std::vector<uint32_t>{6, 4, 3, 5}));
  EXPECT_EQ(m.face_indices.size(), 18u);
}

TEST(ObjReader, CrlfTabsCommentsContinuationsAndIgnoredStatements) {
  Mesh a = parseOk("mtllib x.mtl\no obj\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\ng g\nusemtl m\n"
                   "s 1\nf 1 2 4 3\nl 1 2\np 1\n");
  Mesh b = parseOk("mtllib x.mtl\r\no obj\r\n\r\n  \t\r\nv\t0 0 0 # origin\r\nv 1 \\\r\n 0 0\r\n"
                   "# comment\r\n\tv 0 1 0\r\nv 1 1 0\r\ng g\r\nusemtl m\r\ns off\r\n"
                   "f 1 2 \\\n4 \\\r\n3\r\nl 1 2\r\np 1");
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.face_sizes, b.face_sizes);
  EXPECT_EQ(a.face_indices, b.face_indices);
  EXPECT_TRUE(b.attributes.empty());
}

TEST(ObjReader, ErrorsNameTheLineOfTheContinuedStatement) {
  EXPECT_EQ(parseError("v 1 \\\n2 \\\n3\nv 1 2 x\n"), "line 4: bad number 'x'");
}

TEST(ObjReader, NormalsComeFromTheFirstCornerThatGivesOne) {
  Mesh m = parseOk(kTri + "v 5 5 5\nvn 1 0 0\nvn 0 1 0\nvn 0 0 1\n"
                          "f 1 2 3\nf 1//3 2//1 3//2\nf 3//3 2//3 1//1\n");
  ASSERT_EQ(m.attributes.size(), 1u);
  const VertexAttribute& n = m.attributes[0];
  EXPECT_EQ(n.semantic, Semantic::kNormal);
  EXPECT_EQ(n.components, 3u);
  // Vertex 4 is in no face: (0, 0, 0). The first face has no normals, so face 2 decides.
  EXPECT_EQ(n.values, (std::vector<float>{0, 0, 1, 1, 0, 0, 0, 1, 0, 0, 0, 0}));
}

TEST(ObjReader, NormalsOnlyWhenAFaceReferencesThem) {
  Mesh m = parseOk(kTri + "vn 0 0 1\nf 1 2 3\n");
  EXPECT_TRUE(m.attributes.empty());
}

TEST(ObjReader, ErrorsCarryLineNumbers) {
  EXPECT_EQ(parseError("v 1 2 3\nv 4 5 6\nv 1 abc 3\n"), "line 3: bad number 'abc'");
  EXPECT_EQ(parseError("v 1 2 3.5.5\n"), "line 1: bad number '3.5.5'");
  EXPECT_EQ(parseError("v 1 2\n"), "line 1: vertex needs 3 coordinates, got 2");
  EXPECT_EQ(parseError(kTri + "f 1 2 40\n"),
            "line 4: face index 40 out of range (file has 3 vertices)");
  EXPECT_EQ(parseError(kTri + "f -1 -2 -4\nv 0 0 1\n"),
            "line 4: face index -4 out of range (3 vertices precede it)");
  EXPECT_EQ(parseError(kTri + "f 0 1 2\n"), "line 4: face index 0 is invalid (OBJ indices start at 1)");
  EXPECT_EQ(parseError(kTri + "f 1 2\n"), "line 4: face has 2 vertices, at least 3 are needed");
  EXPECT_EQ(parseError(kTri + "f 1 2 3/x\n"), "line 4: bad face corner '3/x'");
  EXPECT_EQ(parseError(kTri + "f 1 2 3/1/1/1\n"), "line 4: bad face corner '3/1/1/1'");
  EXPECT_EQ(parseError(kTri + "f 1 2 3/\n"), "line 4: bad face corner '3/'");
  EXPECT_EQ(parseError(kTri + "vt 0 0\nf 1/1 2/1 3/2\n"),
            "line 5: texture coordinate index 2 out of range (file has 1 texture coordinates)");
  EXPECT_EQ(parseError(kTri + "vn 0 0 1\nf 1//1 2//1 3//2\n"),
            "line 5: normal index 2 out of range (file has 1 normals)");
  EXPECT_EQ(parseError("# nothing\ng x\n"), "has no vertices");
  EXPECT_EQ(parseError(""), "has no vertices");
}

TEST(ObjReader, NonFiniteValuesAreErrors) {
  EXPECT_EQ(parseError("v 0 0 0\nv 1 0 0\n\n\n\n\nv nan 0 0\n"),
            "line 7: vertex 3 has a non-finite coordinate");
  EXPECT_EQ(parseError("v 0 0 inf\n"), "line 1: vertex 1 has a non-finite coordinate");
  EXPECT_EQ(parseError("v 0 1e39 0\n"), "line 1: vertex 1 has a non-finite coordinate");
  EXPECT_EQ(parseError("v 0 0 0\nvn 0 -inf 0\n"), "line 2: normal 1 has a non-finite component");
}

TEST(ObjReader, TestdataFaceBase) {
  Result<std::vector<uint8_t>> bytes = readInput(std::string(MORPHPACK_TESTDATA) + "/face/base.obj");
  ASSERT_TRUE(bytes.isOk()) << bytes.status().message();
  Result<Mesh> m = readObj(reinterpret_cast<const char*>(bytes->data()), bytes->size());
  ASSERT_TRUE(m.isOk()) << m.status().message();
  EXPECT_EQ(m->vertexCount(), 770u);
  EXPECT_EQ(m->faceCount(), 800u);
  // Mirror symmetry: ring vertex j and ring vertex 32 - j have opposite x, equal y and z.
  for (uint32_t r = 0; r < 24; ++r)
    for (uint32_t j = 1; j < 16; ++j) {
      uint32_t a = 1 + r * 32 + j, b = 1 + r * 32 + (32 - j);
      EXPECT_EQ(m->positions[3 * a], -m->positions[3 * b]);
      EXPECT_EQ(m->positions[3 * a + 1], m->positions[3 * b + 1]);
      EXPECT_EQ(m->positions[3 * a + 2], m->positions[3 * b + 2]);
    }
}

TEST(ObjReader, CorpusIctNeutralMesh) {
  std::string path = std::string(MORPHPACK_CORPUS) + "/ict-facekit/raw/generic_neutral_mesh.obj";
  if (!exists(path)) GTEST_SKIP() << "SKIPPING: corpus file " << path << " is absent";
  Result<std::vector<uint8_t>> bytes = readInput(path);
  ASSERT_TRUE(bytes.isOk()) << bytes.status().message();
  Result<Mesh> m = readObj(reinterpret_cast<const char*>(bytes->data()), bytes->size());
  ASSERT_TRUE(m.isOk()) << m.status().message();
  EXPECT_EQ(m->vertexCount(), 26719u);
  EXPECT_EQ(m->faceCount(), 26384u);
  size_t quads = 0, tris = 0;
  for (uint32_t s : m->face_sizes) (s == 4 ? quads : tris) += 1;
  EXPECT_EQ(quads, 25836u);
  EXPECT_EQ(tris, 548u);
  EXPECT_TRUE(m->attributes.empty());  // the ICT files have no vn
}
