#include <gtest/gtest.h>

#include <cmath>

#include "morphpack/formats/target_file.h"

using namespace morphpack;

namespace {
TargetSet smallSet() {
  TargetSet s;
  BaseFingerprint b;
  b.vertex_count = 4;
  b.position_hash = 1;
  b.topology_hash = 2;
  s.bases.push_back(b);
  Target t;
  t.name = "smile";
  Channel c;
  c.indices = {1, 3};
  c.values = {0.5f, 0, 0, -1, 2, 3};
  t.channels.push_back(c);
  s.targets.push_back(t);
  return s;
}
}  // namespace

TEST(TargetFile, RoundTripsPlainAndPacked) {
  for (bool packed : {false, true}) {
    TargetSet s = smallSet();
    auto bytes = writeTargetFile(s, WriteOptions{packed});
    ASSERT_TRUE(bytes.isOk()) << bytes.status().message();
    TargetFileInfo info;
    auto back = readTargetFile(bytes->data(), bytes->size(), &info);
    ASSERT_TRUE(back.isOk()) << back.status().message();
    EXPECT_EQ(info.packed(), packed);
    ASSERT_EQ(back->targets.size(), 1u);
    EXPECT_EQ(back->targets[0].channels[0].indices, s.targets[0].channels[0].indices);
    EXPECT_EQ(back->targets[0].channels[0].values, s.targets[0].channels[0].values);
  }
}

// A name read from a file may hold any bytes: the message shows it escaped, on one line.
TEST(TargetFile, ADuplicateNameIsShownEscaped) {
  TargetSet s = smallSet();
  s.targets[0].name = "jaw\nOpen";
  s.targets.push_back(s.targets[0]);
  Status st = validateTargetSet(s);
  EXPECT_EQ(st.code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(st.message(), "duplicate target name 'jaw\\x0aOpen'");
}

TEST(TargetFile, EveryTruncationIsRejected) {
  auto bytes = writeTargetFile(smallSet(), WriteOptions{});
  ASSERT_TRUE(bytes.isOk());
  for (size_t n = 0; n < bytes->size(); ++n) {
    auto r = readTargetFile(bytes->data(), n);
    EXPECT_FALSE(r.isOk()) << n;
    EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput) << n;
  }
}

TEST(TargetFile, Crc32MatchesTheCheckValue) {
  EXPECT_EQ(crc32("123456789", 9), 0xCBF43926u);
  EXPECT_EQ(crc32("", 0), 0u);
}

TEST(Fingerprint, Fnv1aMatchesPublishedValues) {
  EXPECT_EQ(fnv1a64("", 0), 0xcbf29ce484222325ull);
  EXPECT_EQ(fnv1a64("a", 1), 0xaf63dc4c8601ec8cull);
}

TEST(Fingerprint, ChangesWithPositionsAndTopology) {
  Mesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  m.face_sizes = {3};
  m.face_indices = {0, 1, 2};
  BaseFingerprint a = fingerprintMesh(m);
  EXPECT_EQ(a.vertex_count, 3u);
  EXPECT_DOUBLE_EQ(a.diagonal(), std::sqrt(2.0));
  Mesh moved = m;
  moved.positions[4] = 0.5f;
  EXPECT_NE(fingerprintMesh(moved).position_hash, a.position_hash);
  Mesh flipped = m;
  flipped.face_indices = {0, 2, 1};
  EXPECT_NE(fingerprintMesh(flipped).topology_hash, a.topology_hash);
  EXPECT_TRUE(fingerprintMesh(m).sameGeometry(a));
}
