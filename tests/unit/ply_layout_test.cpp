// readPly walks a PLY file's header and data itself before Draco reads it (formats/src/ply_layout.cpp).
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "morphpack/formats/ply_drc.h"

using namespace morphpack;

namespace {

std::vector<uint8_t> bytesOf(const std::string& s) { return std::vector<uint8_t>(s.begin(), s.end()); }

// A binary little-endian triangle: 3 vertices (float x y z), one face (uchar count, int indices).
std::string binaryTriangle(const std::string& eol, uint8_t count = 3) {
  std::string s = "ply" + eol + "format binary_little_endian 1.0" + eol + "comment made by a test" + eol +
                  "element vertex 3" + eol + "property float x" + eol + "property float y" + eol +
                  "property float z" + eol + "element face 1" + eol +
                  "property list uchar int vertex_indices" + eol + "end_header" + eol;
  const float xyz[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  s.append(reinterpret_cast<const char*>(xyz), sizeof xyz);
  s.push_back(char(count));
  const int32_t idx[3] = {0, 1, 2};
  s.append(reinterpret_cast<const char*>(idx), sizeof idx);
  return s;
}

TEST(PlyLayout, EveryLineEndReadsTheSame) {
  for (const char* eol : {"\n", "\r\n", "\r"}) {
    auto m = readPly(bytesOf(binaryTriangle(eol)));
    ASSERT_TRUE(m.isOk()) << m.status().message();
    EXPECT_EQ(m->vertexCount(), 3u);
    EXPECT_EQ(m->faceCount(), 1u);
  }
}

TEST(PlyLayout, ListRunningPastTheDataIsRefused) {
  auto m = readPly(bytesOf(binaryTriangle("\n", 200)));
  ASSERT_FALSE(m.isOk());
  EXPECT_EQ(m.status().code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(m.status().message(), "ply: the data ends inside element 'face' entry 0");
  std::string cut = binaryTriangle("\n");
  cut.resize(cut.size() - 1);
  m = readPly(bytesOf(cut));
  ASSERT_FALSE(m.isOk());
  EXPECT_EQ(m.status().message(), "ply: the data ends inside element 'face' entry 0");
}

TEST(PlyLayout, CountsLargerThanTheFileAreRefusedBeforeReading) {
  std::string s = binaryTriangle("\n");
  s.replace(s.find("element vertex 3"), 16, "element vertex 999999999999");
  auto m = readPly(bytesOf(s));
  ASSERT_FALSE(m.isOk());
  EXPECT_EQ(m.status().message(), "ply: element 'vertex' claims 999999999999 entries, more than the 49 bytes of data hold");
}

TEST(PlyLayout, HeaderErrorsNameTheLine) {
  struct Case { std::string text, message; };
  const Case cases[] = {
      {"solid x\n", "ply: not a PLY file (the first line is not 'ply')"},
      {"ply\nformat ascii 2.0\nend_header\n", "ply: header line 2: unsupported version '2.0'"},
      {"ply\nformat ascii 1.0\nproperty float x\nend_header\n", "ply: header line 3: a property before any element"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\nend_header\n", "ply: header line 4: unknown type 'half'"},
      {"ply\nformat ascii 1.0\nelement vertex -1\nend_header\n", "ply: header line 3: expected 'element <name> <count>'"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty list float int v\nend_header\n",
       "ply: header line 4: bad list count type 'float'"},
      {"ply\nformat ascii 1.0\nelement vertex 1\n", "ply: the header has no end_header line"},
      // Draco splits words at a vertical tab too (it read "element ve -1 ..." here and threw).
      {"ply\nformat ascii 1.0\nelement ve\v-1\vrtex 1\nproperty float x\nend_header\n0\n",
       "ply: header line 3: control character in the header"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\x7f\nend_header\n0\n",
       "ply: header line 4: control character in the header"},
  };
  for (const Case& c : cases) {
    auto m = readPly(bytesOf(c.text));
    ASSERT_FALSE(m.isOk()) << c.text;
    EXPECT_EQ(m.status().code(), ErrorCode::kInvalidInput);
    EXPECT_EQ(m.status().message(), c.message);
  }
}

TEST(PlyLayout, AsciiTokensAreChecked) {
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                           "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  auto ok = readPly(bytesOf(head + "1 0 0\n0 1 0\n0 0 1e0\n3 0 1 2\n"));
  ASSERT_TRUE(ok.isOk()) << ok.status().message();
  EXPECT_EQ(ok->faceCount(), 1u);
  auto word = readPly(bytesOf(head + "1 0 0\n0 x 0\n0 0 1\n3 0 1 2\n"));
  ASSERT_FALSE(word.isOk());
  EXPECT_EQ(word.status().message(), "ply: 'x' is not a number, in element 'vertex' entry 1");
  auto frac = readPly(bytesOf(head + "1 0 0\n0 1 0\n0 0 1\n3 0 1.5 2\n"));
  ASSERT_FALSE(frac.isOk());
  EXPECT_EQ(frac.status().message(), "ply: '1.5' is not an integer, in element 'face' entry 0");
  auto shortList = readPly(bytesOf(head + "1 0 0\n0 1 0\n0 0 1\n3 0 1\n"));
  ASSERT_FALSE(shortList.isOk());
  EXPECT_EQ(shortList.status().message(), "ply: the data ends inside element 'face' entry 0");
}

}  // namespace
