// Format 11.0's short plain payloads (docs/format-packed.md "Format 11.0: short plain
// payloads"): a plain payload's mode byte holds the zero-component bit and the first five bits
// of the raw stream, and with that bit set the stream starts with a mask of the components that
// are zero in every entry, which then code no value. The writer makes a file 11.0 only where a
// plain payload gets shorter. (The mutation sweep of the 11.0 golden is plain_payload_test.cpp's.)
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "face_testdata.h"
#include "morphpack/codec.h"
#include "morphpack/formats/target_file.h"
#include "morphpack/runtime.h"
#include "mutation_sweep.h"
#include "plain_payload_testdata.h"

using namespace morphpack;

namespace {

using testing_data::expectSameChannels;
using testing_data::payloadsOf;
using testing_data::quantizedChannel;
using testing_data::readSet;
using testing_data::runtimeDecode;
using testing_data::testdata;

// One target a channel, "t0", "t1", ...
TargetSet setOf(uint32_t vertex_count, std::vector<Channel> channels) {
  TargetSet set = testing_data::oneTargetSet(vertex_count, {});
  set.targets.clear();
  for (size_t i = 0; i < channels.size(); ++i) {
    Target t;
    t.name = "t" + std::to_string(i);
    t.channels.push_back(std::move(channels[i]));
    set.targets.push_back(std::move(t));
  }
  return set;
}

// Decodes a one-channel payload with the runtime decoder under 11.0's rules (or `version`'s).
const char* decodeShort(const std::vector<uint8_t>& payload, uint32_t storage, uint32_t components, uint32_t entries,
                        uint32_t vertex_count, std::vector<uint32_t>* idx, std::vector<uint32_t>* val,
                        rt::PayloadVersion version = rt::kPayloadV11) {
  return testing_data::decodeOne(payload, storage, components, entries, vertex_count, idx, val, version);
}

// The value words a channel's decoded payload must give (int32 words, or float bits).
std::vector<uint32_t> wordsOf(const Channel& c) {
  std::vector<uint32_t> w;
  if (c.storage == Storage::kSparseQuantized) {
    for (int32_t q : c.quantized) w.push_back(uint32_t(q));
  } else {
    for (float f : c.values) {
      uint32_t b;
      std::memcpy(&b, &f, 4);
      w.push_back(b);
    }
  }
  return w;
}

}  // namespace

TEST(ShortPlainPayloads, OneEntryAsTheSpecSpellsIt) {
  // Entry at vertex 2, (-1, 1, 0), as in Khronos's SimpleMorph. The raw stream, least
  // significant bit first: gap 2 -> 3 = 011, zigzag(-1) = 1 -> 2 = 010, zigzag(1) = 2 -> 3 =
  // 011, 0 -> 1 = 1: 10 bits, which format 9.0 stores as 80 96 03. In 11.0 the mode byte takes
  // the first five (0 1 1 0 1 = 0x16, in bits 2-6: 0x58) and the next byte the other five
  // (0 0 1 1 1 = 0x1c): d8 1c. The entry (1, 1, 0) gives d8 1d.
  const Channel a = quantizedChannel({2}, {-1, 1, 0});
  const Channel b = quantizedChannel({2}, {1, 1, 0});
  EXPECT_EQ(encodePlainPayload(a, 3), (std::vector<uint8_t>{0x80, 0x96, 0x03}));
  EXPECT_EQ(encodePlainPayload(a, 3, true), (std::vector<uint8_t>{0xd8, 0x1c}));
  EXPECT_EQ(encodePlainPayload(b, 3, true), (std::vector<uint8_t>{0xd8, 0x1d}));
  std::vector<uint32_t> idx, val;
  ASSERT_EQ(decodeShort({0xd8, 0x1c}, rt::kSparseQuantized, 3, 1, 3, &idx, &val), nullptr);
  EXPECT_EQ(idx, std::vector<uint32_t>{2});
  EXPECT_EQ(val, (std::vector<uint32_t>{uint32_t(-1), 1, 0}));
  // The 30 bits of format 9.0's example, (-45, 45, 0): 80 06 6a c0 2d there; here the mode byte
  // takes 0x06's low five bits and the other 25 bits follow, in as many bytes as before.
  const Channel c = quantizedChannel({2}, {-45, 45, 0});
  const std::vector<uint8_t> p = encodePlainPayload(c, 3, true);
  EXPECT_EQ(p, (std::vector<uint8_t>{0x98, 0x50, 0x03, 0x6e, 0x01}));
  ASSERT_EQ(decodeShort(p, rt::kSparseQuantized, 3, 1, 3, &idx, &val), nullptr);
  EXPECT_EQ(val, (std::vector<uint32_t>{uint32_t(-45), 45, 0}));
  // No entries: the mode byte alone, as in 9.0.
  EXPECT_EQ(encodePlainPayload(quantizedChannel({}, {}), 3, true), std::vector<uint8_t>{0x80});
  ASSERT_EQ(decodeShort({0x80}, rt::kSparseQuantized, 3, 0, 3, &idx, &val), nullptr);
}

TEST(ShortPlainPayloads, ZeroComponentMaskAsTheSpecSpellsIt) {
  // Khronos's SparseCube: 12 entries, each (1, 0, 0). Components 1 and 2 are zero in every
  // entry: the mask 0 1 1 (3 bits) saves 24. Predictor 1: the first value z = 2 (011), the
  // others 0 (1). With the gaps (4 -> 00110, then 0 as 1, 2 as 011, 1 as 010) the stream is 43
  // bits: 5 in the mode byte (0 1 1 0 0 = 6, so 0x18 with the zero-component bit 0x02 and
  // predictor 1), then 38 in 5 bytes. Format 9.0 takes 9 bytes.
  std::vector<uint32_t> indices = {4, 5, 6, 7, 8, 11, 12, 15, 17, 19, 20, 23};
  std::vector<int32_t> q;
  for (size_t i = 0; i < indices.size(); ++i) q.insert(q.end(), {1, 0, 0});
  const Channel c = quantizedChannel(indices, q);
  EXPECT_EQ(encodePlainPayload(c, 24).size(), 9u);
  const std::vector<uint8_t> p = encodePlainPayload(c, 24, true);
  EXPECT_EQ(p, (std::vector<uint8_t>{0x9b, 0xf3, 0xbf, 0xef, 0xaa, 0x3b}));
  EXPECT_TRUE(p[0] & rt::kPlainZeroBit);
  std::vector<uint32_t> idx, val;
  ASSERT_EQ(decodeShort(p, rt::kSparseQuantized, 3, 12, 24, &idx, &val), nullptr);
  EXPECT_EQ(idx, indices);
  EXPECT_EQ(val, std::vector<uint32_t>(q.begin(), q.end()));
  // One entry: the mask (3 bits) would save 1 bit; it is not used.
  EXPECT_FALSE(encodePlainPayload(quantizedChannel({0}, {5, 0, 0}), 3, true)[0] & rt::kPlainZeroBit);
}

TEST(ShortPlainPayloads, EveryStorageRoundTripsAndIsNeverLonger) {
  std::mt19937 rng(7);
  size_t shorter = 0, masked = 0, cases = 0;
  for (int round = 0; round < 400; ++round) {
    const uint32_t vc = 1 + rng() % 60;
    const uint32_t nc = 1 + rng() % 4;
    const uint32_t kind = rng() % 3;  // sparse quantized, sparse float, dense float
    const uint32_t zero = rng() % (1u << nc);  // components left zero in every entry
    Channel c;
    c.components = nc;
    c.storage = kind == 0 ? Storage::kSparseQuantized : kind == 1 ? Storage::kSparseFloat : Storage::kDenseFloat;
    c.step = 0.01f;
    c.error_bound = kind == 0 ? 0.005 : 0.0;
    for (uint32_t v = 0; v < vc; ++v) {
      if (kind != 2 && rng() % 3 != 0) continue;
      if (kind != 2) c.indices.push_back(v);
      for (uint32_t k = 0; k < nc; ++k) {
        const int32_t x = (zero >> k) & 1u ? 0 : int32_t(rng() % 2001) - 1000;
        if (kind == 0)
          c.quantized.push_back(x);
        else
          c.values.push_back(float(x) * 0.001f);
      }
    }
    const uint32_t entries = uint32_t(c.entryCount(vc));
    const std::vector<uint8_t> v9 = encodePlainPayload(c, vc);
    const std::vector<uint8_t> v11 = encodePlainPayload(c, vc, true);
    ASSERT_LE(v11.size(), v9.size()) << round;
    // The container's bound on values per payload byte holds.
    ASSERT_LE(uint64_t(entries) * nc, uint64_t(v11.size()) * kMaxValuesPerPackedByte) << round;
    shorter += v11.size() < v9.size();
    masked += (v11[0] & rt::kPlainZeroBit) != 0;
    ++cases;
    const uint32_t storage = kind == 0 ? rt::kSparseQuantized : kind == 1 ? rt::kSparseFloat : rt::kDenseFloat;
    std::vector<uint32_t> idx, val;
    ASSERT_EQ(decodeShort(v11, storage, nc, entries, vc, &idx, &val), nullptr) << round;
    if (kind != 2) {
      EXPECT_EQ(idx, c.indices) << round;
    }
    EXPECT_EQ(val, wordsOf(c)) << round;
  }
  // Most get a byte shorter, and some leave components uncoded.
  EXPECT_GT(shorter, cases / 2);
  EXPECT_GT(masked, cases / 10);
}

TEST(ShortPlainPayloads, MalformedPayloadsAreRejected) {
  std::vector<uint32_t> idx, val;
  // An empty channel: the mode byte alone, with no stream bits and no zero-component bit.
  EXPECT_STREQ(decodeShort({0x84}, rt::kSparseQuantized, 3, 0, 3, &idx, &val),
               "packed payload of an empty channel has streams");
  EXPECT_STREQ(decodeShort({0x82}, rt::kSparseQuantized, 3, 0, 3, &idx, &val),
               "packed payload of an empty channel has streams");
  EXPECT_STREQ(decodeShort({0x80, 0x00}, rt::kSparseQuantized, 3, 0, 3, &idx, &val),
               "packed payload of an empty channel has streams");
  // A byte more, a set bit after the last code, a byte less.
  EXPECT_STREQ(decodeShort({0xd8, 0x1c, 0x00}, rt::kSparseQuantized, 3, 1, 3, &idx, &val),
               "raw bit stream length does not match its contents");
  EXPECT_STREQ(decodeShort({0xd8, 0x3c}, rt::kSparseQuantized, 3, 1, 3, &idx, &val),
               "raw bit stream padding is not zero");
  EXPECT_STREQ(decodeShort({0xd8}, rt::kSparseQuantized, 3, 1, 3, &idx, &val),
               "plain payload has a malformed value code");
  // A stream that ends within the mode byte: one dense float of +0.0f is the 1 bit of z = 0,
  // 0x84. Its unused mode bits must be 0, and no byte may follow.
  ASSERT_EQ(decodeShort({0x84}, rt::kDenseFloat, 1, 1, 1, &idx, &val), nullptr);
  EXPECT_EQ(val, std::vector<uint32_t>{0});
  EXPECT_STREQ(decodeShort({0x8c}, rt::kDenseFloat, 1, 1, 1, &idx, &val), "raw bit stream padding is not zero");
  EXPECT_STREQ(decodeShort({0x84, 0x00}, rt::kDenseFloat, 1, 1, 1, &idx, &val),
               "raw bit stream length does not match its contents");
  // The zero-component bit with an empty mask.
  EXPECT_STREQ(decodeShort({0x82, 0xff}, rt::kSparseQuantized, 3, 1, 3, &idx, &val),
               "plain payload has an empty zero-component mask");
  // An index past the vertex count.
  EXPECT_STREQ(decodeShort({0xd8, 0x1c}, rt::kSparseQuantized, 3, 1, 2, &idx, &val),
               "index gap runs past the vertex count");
  // Under 10.0's rules the same bytes are a plain payload with predictor 8 (bit 3), and a mode
  // byte whose third stream bit is set (0x90) one with the parity bit (bit 4).
  EXPECT_STREQ(decodeShort({0xd8, 0x1c}, rt::kSparseQuantized, 3, 1, 3, &idx, &val, rt::kPayloadV10),
               "plain-coding bit on a payload with a predictor other than 0 or 1");
  EXPECT_STREQ(decodeShort({0x90, 0x00}, rt::kSparseQuantized, 3, 1, 3, &idx, &val, rt::kPayloadV10),
               "plain-coding bit with the parity, graph-context or shared-table bit");
}

TEST(ShortPlainPayloads, TheWriterWritesElevenOnlyWhereAPlainPayloadGetsShorter) {
  WriteOptions wo;
  wo.packed = true;
  EXPECT_TRUE(wo.short_plain);  // the default
  // SimpleMorph's two targets: 11.0, 2 bytes a payload.
  const TargetSet simple = setOf(3, {quantizedChannel({2}, {-1, 1, 0}), quantizedChannel({2}, {1, 1, 0})});
  auto f11 = writeTargetFile(simple, wo);
  ASSERT_TRUE(f11.isOk()) << f11.status().message();
  TargetFileInfo info;
  EXPECT_EQ(payloadsOf(*f11, &info), (std::vector<std::vector<uint8_t>>{{0xd8, 0x1c}, {0xd8, 0x1d}}));
  EXPECT_EQ(info.version_major, 11u);
  expectSameChannels(readSet(*f11), simple);
  // The runtime reads it as the library does.
  const testing_data::Decoded d = runtimeDecode(*f11);
  ASSERT_EQ(d.indices.size(), 2u);
  EXPECT_EQ(d.indices[0], std::vector<uint32_t>{2});
  EXPECT_EQ(d.deltas[1], (std::vector<float>{0.01f, 0.01f, 0.0f}));
  // Relabelled 10.0, its payloads break 10.0's rules.
  std::vector<uint8_t> relabelled = *f11;
  relabelled[4] = 10;
  fuzzcheck::fixChecksums(relabelled);
  EXPECT_FALSE(readTargetFile(relabelled.data(), relabelled.size()).isOk());
  // Without the short form, or without the compact framing: 9.0, the payloads of 9.0.
  for (int off = 0; off < 2; ++off) {
    WriteOptions o = wo;
    (off ? o.compact_framing : o.short_plain) = false;
    auto f9 = writeTargetFile(simple, o);
    ASSERT_TRUE(f9.isOk());
    EXPECT_EQ(payloadsOf(*f9, &info), (std::vector<std::vector<uint8_t>>{{0x80, 0x96, 0x03}, {0x80, 0xb6, 0x03}}));
    EXPECT_EQ(info.version_major, 9u) << off;
  }
  // (-45, 45, 0) takes 5 bytes either way: the file stays 9.0.
  auto same = writeTargetFile(setOf(3, {quantizedChannel({2}, {-45, 45, 0})}), wo);
  ASSERT_TRUE(same.isOk());
  EXPECT_EQ(payloadsOf(*same, &info), (std::vector<std::vector<uint8_t>>{{0x80, 0x06, 0x6a, 0xc0, 0x2d}}));
  EXPECT_EQ(info.version_major, 9u);
}

TEST(ShortPlainPayloads, GoldenFileDecodesExactlyAndRepacksByteForByte) {
  // testdata/golden/face.quantize.v11.mtp is morph-pack of face.quantize.v1.mtf with the
  // defaults (scripts/regen-packed-goldens.sh): five plain payloads in the short form, the jaw
  // entropy-coded in the compact framing. Without the short form it is the 10.0 file whose
  // payloads are those of the 9.0 golden but the jaw's.
  const std::vector<uint8_t> v11 = testdata("golden/face.quantize.v11.mtp");
  const std::vector<uint8_t> plain = testdata("golden/face.quantize.v1.mtf");
  ASSERT_FALSE(v11.empty());
  TargetFileInfo info;
  const std::vector<std::vector<uint8_t>> payloads = payloadsOf(v11, &info);
  EXPECT_EQ(info.version_major, 11u);
  size_t n_plain = 0;
  for (const std::vector<uint8_t>& p : payloads) n_plain += payloadUsesPlainCoding(p);
  EXPECT_EQ(n_plain, 5u);
  auto unpacked = writeTargetFile(readSet(v11), WriteOptions{false});
  ASSERT_TRUE(unpacked.isOk());
  EXPECT_EQ(*unpacked, plain);
  const TargetSet from_plain = readSet(plain);
  WriteOptions wo;
  wo.packed = true;
  for (unsigned threads : {1u, 3u}) {
    wo.threads = threads;
    auto again = writeTargetFile(from_plain, wo);
    ASSERT_TRUE(again.isOk()) << again.status().message();
    EXPECT_EQ(*again, v11) << threads << " threads";
  }
  wo.short_plain = false;
  auto v10 = writeTargetFile(from_plain, wo);
  ASSERT_TRUE(v10.isOk());
  TargetFileInfo info10;
  const std::vector<std::vector<uint8_t>> p10 = payloadsOf(*v10, &info10);
  EXPECT_EQ(info10.version_major, 10u);
  EXPECT_LT(v11.size(), v10->size());
  ASSERT_EQ(p10.size(), payloads.size());
  for (size_t k = 0; k < payloads.size(); ++k) {
    if (payloadUsesPlainCoding(payloads[k])) {
      EXPECT_LE(payloads[k].size(), p10[k].size()) << k;
    } else {
      EXPECT_EQ(payloads[k], p10[k]) << k;
    }
  }
  const testing_data::Decoded d11 = runtimeDecode(v11), d10 = runtimeDecode(*v10);
  EXPECT_EQ(d11.indices, d10.indices);
  EXPECT_EQ(d11.deltas, d10.deltas);
}
