// The packed channel encoding: exact round trips, edge cases, and clean rejection of every
// truncated or corrupted payload.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "morphpack/codec.h"
#include "morphpack/formats/target_file.h"
#include "morphpack/runtime.h"

using namespace morphpack;

namespace {

BaseFingerprint base(uint32_t vertices) {
  BaseFingerprint b;
  b.vertex_count = vertices;
  b.position_hash = 7;
  b.topology_hash = 9;
  return b;
}

// A channel with `n` sparse entries over `vc` vertices, smooth values with noise.
Channel randomChannel(std::mt19937& rng, Storage storage, uint32_t vc, uint32_t n, uint32_t comps,
                      int32_t amplitude) {
  Channel c;
  c.storage = storage;
  c.components = comps;
  if (comps != 3) {
    c.semantic = Semantic::kCustom;
    c.name = "_CUSTOM";
  }
  if (storage == Storage::kSparseQuantized) c.step = 0.001f;
  std::vector<uint32_t> all(vc);
  for (uint32_t i = 0; i < vc; ++i) all[i] = i;
  if (storage != Storage::kDenseFloat) {
    std::shuffle(all.begin(), all.end(), rng);
    all.resize(n);
    std::sort(all.begin(), all.end());
    c.indices = all;
  } else {
    n = vc;
  }
  std::uniform_int_distribution<int32_t> noise(-amplitude, amplitude);
  std::normal_distribution<float> fl(0.0f, 0.5f);
  for (uint32_t e = 0; e < n; ++e)
    for (uint32_t k = 0; k < comps; ++k) {
      if (storage == Storage::kSparseQuantized)
        c.quantized.push_back(int32_t(std::lround(amplitude * std::sin(0.01 * e + k))) + noise(rng) / 4);
      else
        c.values.push_back(fl(rng));
    }
  return c;
}

TargetSet oneChannelSet(const Channel& c, uint32_t vc) {
  TargetSet s;
  s.bases.push_back(base(vc));
  Target t;
  t.name = "t";
  t.channels.push_back(c);
  s.targets.push_back(t);
  return s;
}

// Encodes, then decodes into a shell with the descriptors only; returns the decoded set.
TargetSet roundTrip(const TargetSet& in) {
  auto enc = encodePackedChannels(in);
  EXPECT_TRUE(enc.isOk()) << enc.status().message();
  TargetSet shell = in;
  std::vector<ByteSpan> spans;
  std::vector<uint32_t> counts;
  size_t k = 0;
  for (Target& t : shell.targets)
    for (Channel& c : t.channels) {
      counts.push_back(uint32_t(c.entryCount(in.bases[t.base].vertex_count)));
      c.indices.clear();
      c.values.clear();
      c.quantized.clear();
      const auto& p = (*enc)[k++];
      EXPECT_LE(uint64_t(counts.back()) * c.components, p.size() * kMaxValuesPerPackedByte);
      spans.push_back({p.data(), p.size()});
    }
  Status st = decodePackedChannels(shell, spans, counts);
  EXPECT_TRUE(st.isOk()) << st.message();
  return shell;
}

void expectSameBits(const TargetSet& a, const TargetSet& b) {
  ASSERT_EQ(a.targets.size(), b.targets.size());
  for (size_t t = 0; t < a.targets.size(); ++t)
    for (size_t c = 0; c < a.targets[t].channels.size(); ++c) {
      const Channel& x = a.targets[t].channels[c];
      const Channel& y = b.targets[t].channels[c];
      EXPECT_EQ(x.indices, y.indices) << t << "/" << c;
      EXPECT_EQ(x.quantized, y.quantized) << t << "/" << c;
      ASSERT_EQ(x.values.size(), y.values.size());
      if (!x.values.empty()) {
        EXPECT_EQ(0, std::memcmp(x.values.data(), y.values.data(), x.values.size() * 4)) << t << "/" << c;
      }
    }
}

}  // namespace

TEST(Codec, RoundTripsRandomChannelsOfEveryStorage) {
  std::mt19937 rng(1234);
  for (int trial = 0; trial < 40; ++trial) {
    uint32_t vc = 1 + rng() % 3000;
    TargetSet s;
    s.bases.push_back(base(vc));
    for (int ti = 0; ti < 4; ++ti) {
      Target t;
      t.name = "t" + std::to_string(ti);
      Storage st = Storage(rng() % 3);
      uint32_t n = vc == 0 ? 0 : rng() % (vc + 1);
      uint32_t comps = 1 + rng() % 4;
      int32_t amp = int32_t(1u << (rng() % 20));
      Channel c = randomChannel(rng, st, vc, n, comps, amp);
      t.channels.push_back(c);
      s.targets.push_back(t);
    }
    ASSERT_TRUE(validateTargetSet(s).isOk()) << validateTargetSet(s).message();
    expectSameBits(s, roundTrip(s));
  }
}

TEST(Codec, CrossTargetPredictionRoundTrips) {
  // Correlated quantized targets: the encoder picks reference predictors for them.
  std::mt19937 rng(99);
  uint32_t vc = 5000;
  TargetSet s;
  s.bases.push_back(base(vc));
  Channel a = randomChannel(rng, Storage::kSparseQuantized, vc, 3000, 3, 2000);
  for (int ti = 0; ti < 6; ++ti) {
    Target t;
    t.name = "t" + std::to_string(ti);
    Channel c = a;
    for (size_t i = 0; i < c.quantized.size(); ++i) c.quantized[i] = c.quantized[i] * (ti + 1) / 3 + int32_t(rng() % 5) - 2;
    t.channels.push_back(c);
    s.targets.push_back(t);
  }
  auto enc = encodePackedChannels(s);
  ASSERT_TRUE(enc.isOk());
  int refs = 0;
  for (const auto& p : *enc) refs += (p[0] & 3) >= rt::kPredictReference;
  EXPECT_GE(refs, 4) << "correlated targets should be predicted from earlier ones";
  expectSameBits(s, roundTrip(s));
}

TEST(Codec, EdgeCases) {
  uint32_t vc = 100;
  // 0 entries, 1 entry at the first and at the last vertex.
  for (Storage st : {Storage::kSparseFloat, Storage::kSparseQuantized}) {
    Channel c;
    c.storage = st;
    if (st == Storage::kSparseQuantized) c.step = 0.5f;
    expectSameBits(oneChannelSet(c, vc), roundTrip(oneChannelSet(c, vc)));
    for (uint32_t at : {0u, vc - 1}) {
      Channel d = c;
      d.indices = {at};
      if (st == Storage::kSparseQuantized) d.quantized = {1, -1, 0};
      else d.values = {1.5f, -0.0f, 0.0f};
      expectSameBits(oneChannelSet(d, vc), roundTrip(oneChannelSet(d, vc)));
    }
  }
  // Dense all-zero (the encoder must pad its tiny payload), dense of an empty base.
  {
    const uint32_t big = 20000;
    Channel c;
    c.storage = Storage::kDenseFloat;
    c.values.assign(size_t(big) * 3, 0.0f);
    TargetSet s = oneChannelSet(c, big);
    auto enc = encodePackedChannels(s);
    ASSERT_TRUE(enc.isOk());
    EXPECT_EQ((*enc)[0].size(), (big * 3 + 63) / 64);
    expectSameBits(s, roundTrip(s));
    Channel e;
    e.storage = Storage::kDenseFloat;
    expectSameBits(oneChannelSet(e, 0), roundTrip(oneChannelSet(e, 0)));
  }
  // Huge quantized values, alternating signs, and the int32 extremes.
  {
    Channel c;
    c.storage = Storage::kSparseQuantized;
    c.step = 1e-6f;
    c.components = 2;
    c.semantic = Semantic::kTexCoord;
    for (uint32_t i = 0; i < 50; ++i) {
      c.indices.push_back(i * 2);
      int32_t big = (i % 2 ? -1 : 1) * int32_t(1 << 30);
      c.quantized.push_back(big);
      c.quantized.push_back(i % 3 ? std::numeric_limits<int32_t>::min() : std::numeric_limits<int32_t>::max());
    }
    expectSameBits(oneChannelSet(c, vc), roundTrip(oneChannelSet(c, vc)));
  }
  // Floats: negative zero, denormals, the largest finite values, bit-exact.
  {
    Channel c;
    c.storage = Storage::kSparseFloat;
    c.components = 1;
    c.semantic = Semantic::kCustom;
    c.name = "_W";
    const float specials[] = {-0.0f, 0.0f, std::numeric_limits<float>::denorm_min(),
                              -std::numeric_limits<float>::denorm_min(), std::numeric_limits<float>::max(),
                              std::numeric_limits<float>::lowest(), 1e-30f, -1e30f, 1.0f};
    for (uint32_t i = 0; i < 9; ++i) {
      c.indices.push_back(i * 11);
      c.values.push_back(specials[i]);
    }
    TargetSet s = oneChannelSet(c, vc);
    TargetSet back = roundTrip(s);
    expectSameBits(s, back);
    EXPECT_TRUE(std::signbit(back.targets[0].channels[0].values[0]));
  }
}

TEST(Codec, SameInputGivesSameBytes) {
  std::mt19937 rng(5);
  TargetSet s = oneChannelSet(randomChannel(rng, Storage::kSparseQuantized, 2000, 700, 3, 300), 2000);
  auto a = encodePackedChannels(s);
  auto b = encodePackedChannels(s);
  ASSERT_TRUE(a.isOk() && b.isOk());
  EXPECT_EQ(*a, *b);
}

namespace {
// A small file with every storage and a reference predictor.
std::vector<uint8_t> packedFile() {
  std::mt19937 rng(77);
  uint32_t vc = 300;
  TargetSet s;
  s.bases.push_back(base(vc));
  Channel q = randomChannel(rng, Storage::kSparseQuantized, vc, 120, 3, 500);
  for (int ti = 0; ti < 3; ++ti) {
    Target t;
    t.name = "q" + std::to_string(ti);
    Channel c = q;
    for (auto& v : c.quantized) v = v * (ti + 2) / 2;
    t.channels.push_back(c);
    s.targets.push_back(t);
  }
  Target f;
  f.name = "f";
  f.channels.push_back(randomChannel(rng, Storage::kSparseFloat, vc, 40, 3, 1));
  Channel d = randomChannel(rng, Storage::kDenseFloat, vc, vc, 2, 1);
  d.semantic = Semantic::kTexCoord;
  d.name.clear();
  f.channels.push_back(d);
  s.targets.push_back(f);
  auto bytes = writeTargetFile(s, WriteOptions{true});
  EXPECT_TRUE(bytes.isOk()) << bytes.status().message();
  return *bytes;
}
}  // namespace

TEST(Codec, EveryTruncatedPayloadIsRejected) {
  std::mt19937 rng(3);
  for (Storage st : {Storage::kSparseQuantized, Storage::kSparseFloat, Storage::kDenseFloat}) {
    uint32_t vc = 400;
    Channel c = randomChannel(rng, st, vc, 150, 3, 900);
    auto enc = encodePackedChannels(oneChannelSet(c, vc));
    ASSERT_TRUE(enc.isOk());
    const std::vector<uint8_t>& p = (*enc)[0];
    uint32_t n = uint32_t(c.entryCount(vc));
    std::vector<uint32_t> idx(n), val(size_t(n) * 3), tables(rt::kTableScratchWords);
    ASSERT_EQ(nullptr, rt::decodePayload(p.data(), p.size(), uint32_t(st), 3, n, vc, nullptr, nullptr, 0,
                                         idx.data(), val.data(), tables.data()));
    for (size_t len = 0; len < p.size(); ++len) {
      std::vector<uint8_t> cut(p.begin(), p.begin() + long(len));  // own allocation: ASan sees overreads
      const char* err = rt::decodePayload(cut.data(), cut.size(), uint32_t(st), 3, n, vc, nullptr, nullptr,
                                          0, idx.data(), val.data(), tables.data());
      EXPECT_NE(err, nullptr) << storageName(st) << " truncated to " << len;
    }
  }
}

TEST(Codec, CorruptedPayloadsAreRejectedOrDecodeSafely) {
  // Without the section checksums, any byte flip must either be detected or decode to values
  // within the declared shape; with them (readTargetFile), every flip is rejected.
  std::mt19937 rng(11);
  uint32_t vc = 400;
  Channel c = randomChannel(rng, Storage::kSparseQuantized, vc, 200, 3, 700);
  auto enc = encodePackedChannels(oneChannelSet(c, vc));
  ASSERT_TRUE(enc.isOk());
  const std::vector<uint8_t> p = (*enc)[0];
  std::vector<uint32_t> idx(200), val(600), tables(rt::kTableScratchWords);
  size_t detected = 0, total = 0;
  for (size_t pos = 0; pos < p.size(); ++pos)
    for (int bit = 0; bit < 8; ++bit) {
      std::vector<uint8_t> bad = p;
      bad[pos] ^= uint8_t(1 << bit);
      const char* err = rt::decodePayload(bad.data(), bad.size(), 2, 3, 200, vc, nullptr, nullptr, 0,
                                          idx.data(), val.data(), tables.data());
      ++total;
      if (err) {
        ++detected;
      } else {
        for (uint32_t e = 0; e < 200; ++e) {
          ASSERT_LT(idx[e], vc);
          if (e) {
            ASSERT_GT(idx[e], idx[e - 1]);
          }
        }
      }
    }
  // The rANS end-state and stream-length checks catch most flips on their own.
  EXPECT_GT(double(detected) / double(total), 0.5) << detected << " of " << total;
}

TEST(Codec, CorruptedPackedFilesAreRejectedCleanly) {
  std::vector<uint8_t> file = packedFile();
  ASSERT_TRUE(readTargetFile(file.data(), file.size()).isOk());
  std::mt19937 rng(8);
  for (int i = 0; i < 400; ++i) {
    std::vector<uint8_t> bad = file;
    size_t pos = rng() % bad.size();
    bad[pos] ^= uint8_t(1 + rng() % 255);
    auto r = readTargetFile(bad.data(), bad.size());
    if (!r.isOk()) {
      EXPECT_TRUE(r.status().code() == ErrorCode::kInvalidInput || r.status().code() == ErrorCode::kUnsupported)
          << r.status().message();
    }
  }
  for (size_t n = 0; n < file.size(); n += 7) {
    auto r = readTargetFile(file.data(), n);
    EXPECT_FALSE(r.isOk());
  }
}

TEST(Codec, RejectsBadPayloadsWithNamedReasons) {
  std::vector<uint32_t> idx(4), val(12), tables(rt::kTableScratchWords);
  auto decode = [&](std::vector<uint8_t> p, uint32_t n) {
    const char* err = rt::decodePayload(p.data(), p.size(), 2, 3, n, 10, nullptr, nullptr, 0, idx.data(),
                                        val.data(), tables.data());
    return std::string(err ? err : "ok");
  };
  EXPECT_EQ(decode({}, 0), "packed payload is empty");
  EXPECT_EQ(decode({0x04, 0, 0}, 0), "packed payload header has reserved bits set");
  EXPECT_EQ(decode({0x00, 0, 0}, 0), "ok");
  EXPECT_EQ(decode({0x00, 0, 0, 1}, 0), "packed payload padding is not zero");
  EXPECT_EQ(decode({0x00, 9, 0}, 0), "packed payload streams run past its end");
  EXPECT_EQ(decode({0x02, 1, 0, 0, 0, 0, 0}, 1), "reference channel is missing");
  EXPECT_EQ(decode({0x00, 0, 0}, 1), "packed payload has a malformed entropy-coded stream");
}

namespace {
std::vector<uint8_t> slurp(const std::string& path) {
  std::vector<uint8_t> b;
  if (FILE* f = std::fopen(path.c_str(), "rb")) {
    uint8_t buf[4096];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) b.insert(b.end(), buf, buf + n);
    std::fclose(f);
  }
  return b;
}
}  // namespace

TEST(Codec, GoldenPackedFilesDecodeExactly) {
  // testdata/golden/face.NAME.v1.mtp is morph-pack of face.NAME.v1.mtf (scripts/regen-packed-goldens.sh).
  for (const char* name : {"diff", "threshold", "quantize"}) {
    std::string dir = std::string(MORPHPACK_TESTDATA) + "/golden/face." + name;
    std::vector<uint8_t> packed = slurp(dir + ".v1.mtp");
    std::vector<uint8_t> plain = slurp(dir + ".v1.mtf");
    ASSERT_FALSE(packed.empty()) << dir;
    ASSERT_FALSE(plain.empty()) << dir;
    auto set = readTargetFile(packed.data(), packed.size());
    ASSERT_TRUE(set.isOk()) << name << ": " << set.status().message();
    auto unpacked = writeTargetFile(*set, WriteOptions{false});
    ASSERT_TRUE(unpacked.isOk());
    EXPECT_EQ(*unpacked, plain) << name << ": unpacking the golden does not give the plain golden";
    auto from_plain = readTargetFile(plain.data(), plain.size());
    ASSERT_TRUE(from_plain.isOk());
    auto repacked = writeTargetFile(*from_plain, WriteOptions{true});
    ASSERT_TRUE(repacked.isOk());
    EXPECT_EQ(*repacked, packed) << name << ": packing the plain golden does not give the packed golden";
  }
}
