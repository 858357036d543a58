#include <gtest/gtest.h>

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

TEST(TargetFile, EveryTruncationIsRejected) {
  auto bytes = writeTargetFile(smallSet(), WriteOptions{});
  ASSERT_TRUE(bytes.isOk());
  for (size_t n = 0; n < bytes->size(); ++n) {
    auto r = readTargetFile(bytes->data(), n);
    EXPECT_FALSE(r.isOk()) << n;
    EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput) << n;
  }
}
