// Review of the packed encoder, block layout and morph-build overlap work: each test here
// reproduces a defect found by reading the code (see the comment above each test).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "../fuzz/check.h"
#include "face_testdata.h"
#include "morphpack/block_codec.h"
#include "morphpack/formats/target_file.h"
#include "morphpack/prediction_graph.h"
#include "morphpack/runtime.h"

using namespace morphpack;

namespace {

/// A position channel of quantized entries at `indices` (values 1, 2, 3, ...).
Channel quantizedChannel(const std::vector<uint32_t>& indices) {
  Channel c;
  c.semantic = Semantic::kPosition;
  c.storage = Storage::kSparseQuantized;
  c.components = 3;
  c.step = 0.001f;
  c.indices = indices;
  for (size_t e = 0; e < indices.size(); ++e)
    for (int k = 0; k < 3; ++k) c.quantized.push_back(int32_t(e + 1) * (k + 1));
  return c;
}

}  // namespace

// encodeBlockChannel checked that indices increase only inside each 128-entry block: a
// channel whose second block starts at or below the first block's last index was encoded
// without error into a payload that both decoders reject ("block first index is not above the
// previous block's last ..."), so a bad channel became an unreadable file instead of an error.
TEST(Review, BlockEncoderRefusesIndicesThatDoNotIncreaseAcrossBlocks) {
  for (uint32_t second_first : {200u, 254u, 10u}) {  // below, equal to and far below entry 127's 254
    std::vector<uint32_t> indices;
    for (uint32_t e = 0; e < 128; ++e) indices.push_back(2 * e);  // block 0 ends at 254
    for (uint32_t e = 0; e < 5; ++e) indices.push_back(second_first + e);
    const Channel c = quantizedChannel(indices);
    auto enc = encodeBlockChannel(c);
    ASSERT_FALSE(enc.isOk()) << "second block starting at " << second_first << " was encoded";
    EXPECT_EQ(enc.status().code(), ErrorCode::kInvalidInput);
    EXPECT_EQ(enc.status().message(), "block layout: channel " + c.label() + " indices are not increasing");
  }
  // Increasing across the boundary stays fine and round-trips.
  std::vector<uint32_t> indices;
  for (uint32_t e = 0; e < 133; ++e) indices.push_back(2 * e);
  const Channel c = quantizedChannel(indices);
  auto enc = encodeBlockChannel(c);
  ASSERT_TRUE(enc.isOk()) << enc.status().message();
  Channel d;
  d.storage = Storage::kSparseQuantized;
  d.components = 3;
  ASSERT_TRUE(decodeBlockChannel({enc->data(), enc->size()}, 133, 300, d).isOk());
  EXPECT_EQ(d.indices, c.indices);
  EXPECT_EQ(d.quantized, c.quantized);
}

// buildPredictionGraph's mirror search scanned, for every vertex, every vertex in the grid
// cells around its mirror point: a base whose vertices coincide in large numbers (unused
// vertices parked at the origin) took quadratic time: 80,000 coincident vertices 18.6 s,
// 1,000,000 about 50 minutes (release build; morph-build and morph-pack --base build the graph).
// The grid now holds one vertex per position (the lowest index, which wins every tie anyway):
// the same graphs (every mesh of testdata and the corpus compared), in about a second here.
// Before the fix this test does not finish.
TEST(Review, PredictionGraphOfAMillionCoincidentVerticesIsNotQuadratic) {
  const uint32_t n = 1000000;
  Mesh m;
  m.positions.assign(size_t(n) * 3, 0.0f);
  for (float p : {-1.0f, 1.0f, 0.0f, 1.0f, 1.0f, 0.0f, 0.0f, 2.0f, 0.0f}) m.positions.push_back(p);
  m.face_sizes = {3};
  m.face_indices = {n, n + 1, n + 2};
  auto g = buildPredictionGraph(m);
  ASSERT_TRUE(g.isOk()) << g.status().message();
  ASSERT_TRUE(validatePredictionGraph(*g).isOk());
  // The plane x = 0 (the first axis that mirrors every sampled vertex): the cluster maps to
  // its lowest vertex, the triangle's two side corners to each other, its apex to itself.
  ASSERT_EQ(g->mirror.size(), size_t(n) + 3);
  for (uint32_t i = 0; i < n; ++i) ASSERT_EQ(g->mirror[i], 0u) << i;
  EXPECT_EQ(g->mirror[n], n + 1);
  EXPECT_EQ(g->mirror[n + 1], n);
  EXPECT_EQ(g->mirror[n + 2], n + 2);
  // Coincident vertices take the coincident ones below them, nearest first.
  EXPECT_EQ(g->first[1] - g->first[0], 0u);
  ASSERT_EQ(g->first[n] - g->first[n - 1], kMaxGraphNeighbours);
  EXPECT_EQ(g->neighbours[g->first[n - 1]], n - 2);
}

// Target names are read as any bytes; error messages quote them with control bytes escaped
// (quotedName), so a file whose target name holds a line break still gives a one-line error.
// Found by fuzz_target_file_fixcrc on a 3.0 file; 1.0 and 2.0 took the same path.
TEST(Review, ReaderErrorsStayOneLineForNamesWithLineBreaks) {
  TargetSet set;
  BaseFingerprint b;
  b.vertex_count = 300;
  set.bases.push_back(b);
  Target t;
  t.name = "jaw\nOpen";
  std::vector<uint32_t> indices;
  for (uint32_t e = 0; e < 140; ++e) indices.push_back(2 * e);
  t.channels.push_back(quantizedChannel(indices));
  set.targets.push_back(t);
  WriteOptions o;
  o.packed = true;
  o.layout = PackedLayout::kBlock;
  auto bytes = writeTargetFile(set, o);
  ASSERT_TRUE(bytes.isOk()) << bytes.status().message();
  TargetFileInfo info;
  ASSERT_TRUE(readTargetFile(bytes->data(), bytes->size(), &info).isOk());
  std::vector<uint8_t> bad = *bytes;
  bad[size_t(info.sections[2].offset) + 5] = 0x40;  // block 0's first value width: a reserved bit
  fuzzcheck::fixChecksums(bad);
  auto r = readTargetFile(bad.data(), bad.size());
  ASSERT_FALSE(r.isOk());
  EXPECT_EQ(fuzzcheck::cleanErrorProblem(r.status()), "");
  EXPECT_NE(r.status().message().find("target 'jaw\\x0aOpen' channel position"), std::string::npos)
      << r.status().message();
}

// Strings in a target file are at most 4096 bytes of UTF-8 (format.md, Conventions). A longer
// name made a writer emit a file that no reader could read back; a name that was not UTF-8 went
// into the file and then into JSON (morph-stats --json, morph-gltf) that was not UTF-8 either.
// Writers now refuse both, and readers reject a name that is not UTF-8.
TEST(Review, NamesAreAtMost4096BytesOfUtf8) {
  EXPECT_TRUE(rt::detail::validUtf8(std::string("jaw\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80")));
  for (const char* bad : {"\xff", "a\xc3", "\xc0\xaf", "\xe0\x80\xaf", "\xed\xa0\x80", "\xf4\x90\x80\x80", "\x80"})
    EXPECT_FALSE(rt::detail::validUtf8(std::string(bad))) << bad;
  EXPECT_EQ(printableText("ok\xc3\xa9 \xff!"), "ok\xc3\xa9 \\xff!");

  TargetSet set;
  BaseFingerprint b;
  b.vertex_count = 4;
  set.bases.push_back(b);
  Target t;
  t.name = std::string(4096, 'x');
  t.channels.push_back(quantizedChannel({0, 1}));
  set.targets.push_back(t);
  EXPECT_TRUE(validateTargetSet(set).isOk());
  auto ok = writeTargetFile(set, WriteOptions{});
  ASSERT_TRUE(ok.isOk()) << ok.status().message();
  ASSERT_TRUE(readTargetFile(ok->data(), ok->size()).isOk());

  set.targets[0].name = std::string(4097, 'x');
  auto too_long = writeTargetFile(set, WriteOptions{});
  ASSERT_FALSE(too_long.isOk());
  EXPECT_EQ(too_long.status().code(), ErrorCode::kInvalidInput);
  EXPECT_NE(too_long.status().message().find("is 4097 bytes long; a target file holds names of at most 4096"),
            std::string::npos)
      << too_long.status().message();

  set.targets[0].name = "bad\xff";
  auto not_utf8 = writeTargetFile(set, WriteOptions{});
  ASSERT_FALSE(not_utf8.isOk());
  EXPECT_EQ(not_utf8.status().message(), "target name 'bad\\xff' is not UTF-8");

  // A file whose target name is not UTF-8 (a valid name's byte changed, checksums fixed).
  set.targets[0].name = "bad!";
  auto bytes = writeTargetFile(set, WriteOptions{});
  ASSERT_TRUE(bytes.isOk());
  std::vector<uint8_t> f = *bytes;
  const std::string needle = "bad!";
  auto at = std::search(f.begin(), f.end(), needle.begin(), needle.end());
  ASSERT_NE(at, f.end());
  at[3] = 0xff;
  fuzzcheck::fixChecksums(f);
  auto r = readTargetFile(f.data(), f.size());
  ASSERT_FALSE(r.isOk());
  EXPECT_EQ(r.status().message(), "'TGTS' section: a target name is not UTF-8");
  rt::TargetFile rf;
  std::string error;
  EXPECT_FALSE(rf.open(f.data(), f.size(), &error));
  EXPECT_EQ(error, "'TGTS' section: a target name is not UTF-8");
}

// No checksum covers the padding between payloads or the bytes after the last one, so readers
// reject any that is not zero (format.md, "Section table"). The library reader checked the
// padding only, and rt::TargetFile neither.
TEST(Review, ReadersRejectNonZeroBytesOutsideTheSections) {
  const std::vector<uint8_t> golden = testing_data::testdata("golden/face.quantize.v9.mtp");
  auto check = [](const std::vector<uint8_t>& f, const std::string& lib_error, const std::string& rt_error) {
    Result<TargetSet> r = readTargetFile(f.data(), f.size());
    rt::TargetFile rf;
    std::string error;
    const bool opened = rf.open(f.data(), f.size(), &error);
    if (lib_error.empty()) {
      EXPECT_TRUE(r.isOk()) << r.status().message();
      EXPECT_TRUE(opened) << error;
      return;
    }
    ASSERT_FALSE(r.isOk());
    EXPECT_EQ(r.status().message(), lib_error);
    EXPECT_FALSE(opened);
    EXPECT_EQ(error, rt_error);
  };
  // 8 bytes appended, file_size (offset 16) raised to match.
  for (uint8_t last : {uint8_t(0), uint8_t(1)}) {
    std::vector<uint8_t> f = golden;
    f.resize(f.size() + 8, 0);
    f.back() = last;
    for (int k = 0; k < 8; ++k) f[16 + size_t(k)] = uint8_t(uint64_t(f.size()) >> (8 * k));
    fuzzcheck::fixChecksums(f);
    if (last == 0)
      check(f, "", "");
    else
      check(f, "bytes after the last section are not zero", "bytes after the last section are not zero");
  }
  // A padding byte between two payloads.
  TargetFileInfo info;
  ASSERT_TRUE(readTargetFile(golden.data(), golden.size(), &info).isOk());
  for (size_t i = 1; i < info.sections.size(); ++i) {
    const uint64_t end = info.sections[i - 1].offset + info.sections[i - 1].size;
    if (end == info.sections[i].offset) continue;
    std::vector<uint8_t> f = golden;
    f[size_t(end)] = 0x20;
    const std::string n = std::to_string(i);
    check(f, "padding before section " + n + " ('" + info.sections[i].type + "') is not zero",
          "padding before section " + n + " is not zero");
    return;
  }
  FAIL() << "the golden file has no padding between its payloads";
}
