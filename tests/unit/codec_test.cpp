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
    WriteOptions v1;  // format 1.0: no plain payloads (the v9 goldens have them)
    v1.packed = true;
    v1.plain_payloads = false;
    v1.compact_framing = false;
    auto repacked = writeTargetFile(*from_plain, v1);
    ASSERT_TRUE(repacked.isOk());
    EXPECT_EQ(*repacked, packed) << name << ": packing the plain golden does not give the packed golden";
  }
}

// ---------------------------------------------------------------------------------------------
// Format 2.0: prediction graphs and the graph predictors.

#include "morphpack/formats/obj.h"
#include "morphpack/prediction_graph.h"

namespace {

Mesh faceBase() {
  std::vector<uint8_t> text = slurp(std::string(MORPHPACK_TESTDATA) + "/face/base.obj");
  auto mesh = readObj(reinterpret_cast<const char*>(text.data()), text.size());
  EXPECT_TRUE(mesh.isOk()) << mesh.status().message();
  return mesh.isOk() ? *mesh : Mesh{};
}

// A mirror-symmetric grid (x from -w/2 to w/2) of quads, vertices in row order.
Mesh gridMesh(uint32_t w, uint32_t h) {
  Mesh m;
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x) {
      m.positions.push_back(float(x) - float(w - 1) / 2);
      m.positions.push_back(float(y));
      m.positions.push_back(0.01f * float((x - float(w - 1) / 2) * (x - float(w - 1) / 2)));
    }
  for (uint32_t y = 0; y + 1 < h; ++y)
    for (uint32_t x = 0; x + 1 < w; ++x) {
      m.face_sizes.push_back(4);
      for (uint32_t v : {y * w + x, y * w + x + 1, (y + 1) * w + x + 1, (y + 1) * w + x}) m.face_indices.push_back(v);
    }
  return m;
}

// Targets over `mesh`: an _L/_R pair mirrored in x, a symmetric one, and one with extreme
// integers (wrap-around in the predictors), all sparse-quantized.
TargetSet graphRig(const Mesh& mesh, std::mt19937& rng) {
  TargetSet s;
  s.bases.push_back(fingerprintMesh(mesh));
  const uint32_t vc = mesh.vertexCount();
  auto add = [&](const std::string& name, auto f) {
    Target t;
    t.name = name;
    Channel c;
    c.storage = Storage::kSparseQuantized;
    c.step = 0.001f;
    for (uint32_t i = 0; i < vc; ++i) {
      int32_t q[3];
      if (!f(i, q)) continue;
      c.indices.push_back(i);
      c.quantized.insert(c.quantized.end(), q, q + 3);
    }
    t.channels.push_back(c);
    s.targets.push_back(t);
  };
  std::uniform_int_distribution<int32_t> noise(-2, 2);
  auto bump = [&](uint32_t i, float side, int32_t* q) {
    float x = mesh.positions[3 * i] * side, y = mesh.positions[3 * i + 1];
    float d = (x - 8) * (x - 8) + (y - 12) * (y - 12);
    if (d > 81) return false;
    float a = 300 * (1 - d / 81) * (1 - d / 81) * (1 + 0.5f * std::sin(0.7f * x + 0.3f * y));
    q[0] = int32_t(side * a) + noise(rng);
    q[1] = int32_t(a / 2) + noise(rng);
    q[2] = noise(rng);
    return true;
  };
  add("smile_L", [&](uint32_t i, int32_t* q) { return bump(i, 1, q); });
  add("smile_R", [&](uint32_t i, int32_t* q) { return bump(i, -1, q); });
  add("jawOpen", [&](uint32_t i, int32_t* q) {
    float y = mesh.positions[3 * i + 1];
    if (y > 12) return false;
    float x = mesh.positions[3 * i];
    q[0] = int32_t(x * 10 * std::cos(0.2f * y)) + noise(rng);
    q[1] = int32_t(-(12 - y) * (12 - y) * (4 + std::cos(0.15f * x))) + noise(rng);
    q[2] = noise(rng);
    return true;
  });
  add("wild", [&](uint32_t i, int32_t* q) {
    if (rng() % 3) return false;
    for (int k = 0; k < 3; ++k) q[k] = int32_t(rng());  // anything, including INT32_MIN/MAX
    return true;
  });
  EXPECT_TRUE(validateTargetSet(s).isOk()) << validateTargetSet(s).message();
  return s;
}

// The predictor (mode byte) of every CHAN payload of a packed file.
std::vector<uint8_t> payloadModes(const std::vector<uint8_t>& file) {
  TargetFileInfo info;
  auto set = readTargetFile(file.data(), file.size(), &info);
  EXPECT_TRUE(set.isOk()) << set.status().message();
  std::vector<uint8_t> modes;
  for (const SectionInfo& s : info.sections)
    if (s.type == "CHAN") modes.push_back(file[s.offset]);
  return modes;
}

// Sets the header's major version and repairs the table checksum.
void setMajor(std::vector<uint8_t>& b, uint16_t major) {
  b[4] = uint8_t(major);
  b[5] = uint8_t(major >> 8);
  uint32_t sections;
  std::memcpy(&sections, &b[12], 4);
  uint32_t tcrc = crc32(b.data() + 32, 24 * size_t(sections), crc32(b.data(), 24));
  std::memcpy(&b[24], &tcrc, 4);
}

}  // namespace

TEST(CodecV2, GoldenFilesDecodeExactlyAndRepackByteForByte) {
  // testdata/golden/face.NAME.v2.mtp is morph-pack face.NAME.v1.mtf --base testdata/face/base.obj
  // --force-v2 --no-graph-contexts; without --force-v2 the writer gives the 1.0 golden (the 2.0
  // file is larger).
  const Mesh mesh = faceBase();
  for (const char* name : {"diff", "quantize"}) {
    std::string dir = std::string(MORPHPACK_TESTDATA) + "/golden/face." + name;
    std::vector<uint8_t> packed = slurp(dir + ".v2.mtp");
    std::vector<uint8_t> plain = slurp(dir + ".v1.mtf");
    ASSERT_FALSE(packed.empty()) << dir;
    TargetFileInfo info;
    auto set = readTargetFile(packed.data(), packed.size(), &info);
    ASSERT_TRUE(set.isOk()) << name << ": " << set.status().message();
    EXPECT_EQ(info.version_major, 2u);
    EXPECT_EQ(info.version_minor, 0u);
    ASSERT_GE(info.sections.size(), 3u);
    EXPECT_EQ(info.sections[2].type, "GRPH");
    auto unpacked = writeTargetFile(*set, WriteOptions{false});
    ASSERT_TRUE(unpacked.isOk());
    EXPECT_EQ(*unpacked, plain) << name << ": unpacking the v2 golden does not give the plain golden";
    auto from_plain = readTargetFile(plain.data(), plain.size());
    ASSERT_TRUE(from_plain.isOk());
    WriteOptions wo;
    wo.packed = true;
    wo.prediction_bases = {&mesh};
    wo.force_version2 = true;
    wo.graph_contexts = false;
    wo.shared_tables = false;
    wo.plain_payloads = false;
    wo.compact_framing = false;
    for (unsigned threads : {1u, 2u, 3u}) {
      wo.threads = threads;
      auto repacked = writeTargetFile(*from_plain, wo);
      ASSERT_TRUE(repacked.isOk()) << repacked.status().message();
      EXPECT_EQ(*repacked, packed) << name << ": packing with --base does not give the v2 golden (threads "
                                   << threads << ")";
    }
    wo.force_version2 = false;
    WriteReport report;
    wo.report = &report;
    auto chosen = writeTargetFile(*from_plain, wo);
    ASSERT_TRUE(chosen.isOk());
    EXPECT_EQ(*chosen, slurp(dir + ".v1.mtp")) << name << ": the writer should keep 1.0 when 2.0 is larger";
    EXPECT_EQ(report.version_major, 1u);
    EXPECT_EQ(report.reason, "format 1.0: the 2.0 file (" + std::to_string(packed.size()) +
                                 " bytes, prediction graph included) is not smaller than the 1.0 file (" +
                                 std::to_string(chosen->size()) + " bytes)");
  }
  // The quantized golden uses the graph predictors.
  std::vector<uint8_t> modes = payloadModes(slurp(std::string(MORPHPACK_TESTDATA) + "/golden/face.quantize.v2.mtp"));
  EXPECT_TRUE(std::any_of(modes.begin(), modes.end(), [](uint8_t m) { return m >= rt::kPredictNeighbours; }));
}

TEST(CodecV2, VersionAndGraphSectionMustAgree) {
  std::string g = std::string(MORPHPACK_TESTDATA) + "/golden/face.quantize.";
  // A 2.0 file relabelled 1.0: GRPH is an unknown required section there.
  std::vector<uint8_t> v2 = slurp(g + "v2.mtp");
  setMajor(v2, 1);
  auto r = readTargetFile(v2.data(), v2.size());
  ASSERT_FALSE(r.isOk());
  EXPECT_EQ(r.status().code(), ErrorCode::kUnsupported);
  EXPECT_EQ(r.status().message(), "unknown required section 'GRPH'");
  // A 1.0 file relabelled 2.0 lacks its GRPH section.
  std::vector<uint8_t> v1 = slurp(g + "v1.mtp");
  setMajor(v1, 2);
  r = readTargetFile(v1.data(), v1.size());
  ASSERT_FALSE(r.isOk());
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(r.status().message(), "a format 2.0 file must have section 2 'GRPH'");
  // Version 7 is unsupported (3.0 is the block layout, tests/unit/block_layout_test.cpp; 4.0
  // the parity bit, tests/unit/parity_test.cpp; 5.0 derived graphs, derived_graph_test.cpp, and
  // 6.0 graph contexts, graph_context_test.cpp, whose files need GRPH as 2.0 files do).
  v1 = slurp(g + "v1.mtp");
  for (uint16_t major : {5, 6, 7, 8}) {
    setMajor(v1, major);
    r = readTargetFile(v1.data(), v1.size());
    ASSERT_FALSE(r.isOk());
    EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput);
    EXPECT_EQ(r.status().message(), "a format " + std::to_string(major) + ".0 file must have section 2 'GRPH'");
  }
  // Format 9.0 has GRPH optional (plain payloads, plain_payload_test.cpp): the 1.0 file relabelled
  // 9.0 reads as the same targets. Relabelled 10.0 its payloads are read in the compact framing
  // (compact_framing_test.cpp), which they are not in, and so are they relabelled 11.0
  // (short_plain_test.cpp). Version 12 is unsupported.
  setMajor(v1, 9);
  r = readTargetFile(v1.data(), v1.size());
  ASSERT_TRUE(r.isOk()) << r.status().message();
  Result<TargetSet> r1 = readTargetFile(slurp(g + "v1.mtp").data(), slurp(g + "v1.mtp").size());
  ASSERT_TRUE(r1.isOk());
  EXPECT_EQ(writeTargetFile(r.value(), {}).value(), writeTargetFile(r1.value(), {}).value());
  setMajor(v1, 10);
  r = readTargetFile(v1.data(), v1.size());
  ASSERT_FALSE(r.isOk());
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput);
  setMajor(v1, 11);
  r = readTargetFile(v1.data(), v1.size());
  ASSERT_FALSE(r.isOk());
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput);
  setMajor(v1, 12);
  r = readTargetFile(v1.data(), v1.size());
  ASSERT_FALSE(r.isOk());
  EXPECT_EQ(r.status().code(), ErrorCode::kUnsupported);
  EXPECT_EQ(r.status().message(), "format version 12.0 is not supported (this reader reads 1.x, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0 and 11.0 files)");
  // The runtime agrees.
  rt::TargetFile f;
  std::string error;
  v2 = slurp(g + "v2.mtp");
  EXPECT_TRUE(f.open(v2.data(), v2.size(), &error)) << error;
  EXPECT_EQ(f.versionMajor(), 2u);
  setMajor(v2, 1);
  EXPECT_FALSE(f.open(v2.data(), v2.size(), &error));
  EXPECT_EQ(error, "unknown required section");
}

TEST(CodecV2, PredictionGraphOfTheFaceIsItsMeshAndMirror) {
  const Mesh mesh = faceBase();
  auto g = buildPredictionGraph(mesh);
  ASSERT_TRUE(g.isOk()) << g.status().message();
  ASSERT_TRUE(validatePredictionGraph(*g).isOk());
  const uint32_t vc = mesh.vertexCount();
  // Every polygon edge (a, b), a > b, is listed at a; nothing else.
  std::vector<std::vector<uint32_t>> expect(vc);
  size_t at = 0;
  for (uint32_t n : mesh.face_sizes) {
    for (uint32_t t = 0; t < n; ++t) {
      uint32_t a = mesh.face_indices[at + t], b = mesh.face_indices[at + (t + 1) % n];
      if (a < b) std::swap(a, b);
      if (a != b && std::find(expect[a].begin(), expect[a].end(), b) == expect[a].end()) expect[a].push_back(b);
    }
    at += n;
  }
  for (uint32_t i = 0; i < vc; ++i) {
    std::sort(expect[i].begin(), expect[i].end(), std::greater<uint32_t>());
    if (expect[i].size() > kMaxGraphNeighbours) expect[i].resize(kMaxGraphNeighbours);  // the poles
    std::vector<uint32_t> got(g->neighbours.begin() + g->first[i], g->neighbours.begin() + g->first[i + 1]);
    ASSERT_EQ(got, expect[i]) << "vertex " << i;
  }
  // The head is exactly mirror-symmetric in x: every vertex has its mirror, an involution.
  for (uint32_t i = 0; i < vc; ++i) {
    ASSERT_NE(g->mirror[i], kNoMirror) << i;
    const uint32_t m = g->mirror[i];
    EXPECT_EQ(g->mirror[m], i);
    EXPECT_EQ(mesh.positions[3 * m], -mesh.positions[3 * i]) << i;
    EXPECT_EQ(mesh.positions[3 * m + 1], mesh.positions[3 * i + 1]) << i;
    EXPECT_EQ(mesh.positions[3 * m + 2], mesh.positions[3 * i + 2]) << i;
  }
  // The record decodes to exactly this graph.
  std::vector<uint8_t> rec = encodePredictionGraph(*g);
  EXPECT_LE(vc + g->neighbours.size(), rec.size() * rt::kMaxGraphItemsPerByte);
  auto back = decodePredictionGraph({rec.data(), rec.size()}, vc);
  ASSERT_TRUE(back.isOk()) << back.status().message();
  EXPECT_EQ(back->first, g->first);
  EXPECT_EQ(back->neighbours, g->neighbours);
  EXPECT_EQ(back->mirror, g->mirror);
  // A mesh without symmetry gets no mirror map; bad options are usage errors.
  Mesh skew = mesh;
  for (uint32_t i = 0; i < vc; ++i) {
    const float y = skew.positions[3 * i + 1], z = skew.positions[3 * i + 2];
    skew.positions[3 * i] += 0.05f * y * y * y + 0.3f * z;  // no plane of symmetry left
  }
  auto gs = buildPredictionGraph(skew);
  ASSERT_TRUE(gs.isOk());
  EXPECT_EQ(std::count(gs->mirror.begin(), gs->mirror.end(), kNoMirror), std::ptrdiff_t(vc));
  PredictionGraphOptions bad;
  bad.mirror_tolerance = 0;
  EXPECT_EQ(buildPredictionGraph(mesh, bad).status().code(), ErrorCode::kUsage);
}

TEST(CodecV2, ArbitraryGraphsRoundTripAndCorruptRecordsAreRejectedCleanly) {
  std::mt19937 rng(404);
  for (int trial = 0; trial < 30; ++trial) {
    PredictionGraph g;
    g.vertex_count = trial == 0 ? 0 : 1 + rng() % 300;
    g.first.push_back(0);
    for (uint32_t i = 0; i < g.vertex_count; ++i) {
      std::vector<uint32_t> l;
      uint32_t n = std::min<uint32_t>(i, rng() % (trial % 3 == 0 ? 17 : 4));
      while (l.size() < n) {
        uint32_t j = rng() % 4 ? i - 1 - rng() % std::min<uint32_t>(i, 5) : rng() % i;
        if (std::find(l.begin(), l.end(), j) == l.end()) l.push_back(j);
      }
      std::sort(l.begin(), l.end(), std::greater<uint32_t>());
      g.neighbours.insert(g.neighbours.end(), l.begin(), l.end());
      g.first.push_back(uint32_t(g.neighbours.size()));
      g.mirror.push_back(rng() % 5 == 0 ? kNoMirror : (rng() % 2 ? g.vertex_count - 1 - i : uint32_t(rng() % g.vertex_count)));
    }
    ASSERT_TRUE(validatePredictionGraph(g).isOk()) << validatePredictionGraph(g).message();
    std::vector<uint8_t> rec = encodePredictionGraph(g);
    auto back = decodePredictionGraph({rec.data(), rec.size()}, g.vertex_count);
    ASSERT_TRUE(back.isOk()) << trial << ": " << back.status().message();
    ASSERT_EQ(back->first, g.first) << trial;
    ASSERT_EQ(back->neighbours, g.neighbours) << trial;
    ASSERT_EQ(back->mirror, g.mirror) << trial;
    // Every truncation and random byte changes: rejected, or a valid graph (never a crash).
    for (size_t len = 0; len < rec.size(); ++len) {
      auto r = decodePredictionGraph({rec.data(), len}, g.vertex_count);
      if (r.isOk()) EXPECT_TRUE(validatePredictionGraph(*r).isOk());
      else EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput);
    }
    for (int m = 0; m < 200 && !rec.empty(); ++m) {
      std::vector<uint8_t> bad = rec;
      bad[rng() % bad.size()] ^= uint8_t(1 + rng() % 255);
      auto r = decodePredictionGraph({bad.data(), bad.size()}, g.vertex_count);
      if (r.isOk()) EXPECT_TRUE(validatePredictionGraph(*r).isOk());
      else EXPECT_EQ(r.status().code(), ErrorCode::kInvalidInput);
    }
    // The vertex count is bounded by the record size before anything is allocated.
    EXPECT_LE(g.vertex_count + g.neighbours.size(), rec.size() * rt::kMaxGraphItemsPerByte);
    auto big = decodePredictionGraph({rec.data(), rec.size()}, uint32_t(rec.size() * rt::kMaxGraphItemsPerByte + 1));
    ASSERT_FALSE(big.isOk());
    EXPECT_EQ(big.status().message(), "prediction graph record is too short for its vertex count");
  }
}

TEST(CodecV2, GraphPredictorsRoundTripExactly) {
  std::mt19937 rng(77);
  const Mesh mesh = gridMesh(41, 30);
  TargetSet s = graphRig(mesh, rng);
  WriteOptions wo;
  wo.packed = true;
  wo.prediction_bases = {&mesh};
  wo.force_version2 = true;  // the wild target makes the 2.0 file larger than 1.0
  wo.shared_tables = false;  // the payloads as chosen (format 7.0's tables: shared_tables_test.cpp)
  auto bytes = writeTargetFile(s, wo);
  ASSERT_TRUE(bytes.isOk()) << bytes.status().message();
  auto back = readTargetFile(bytes->data(), bytes->size());
  ASSERT_TRUE(back.isOk()) << back.status().message();
  expectSameBits(s, *back);
  // smile_R predicts from its twin's mirror (predictor 5 with a reference), the symmetric jaw
  // from itself or its neighbours; the v1 file of the same set is larger.
  // Format 6.0: the graph predictors' payloads take their contexts from the graph (mode bit 5).
  std::vector<uint8_t> modes = payloadModes(*bytes);
  ASSERT_EQ(modes.size(), 4u);
  EXPECT_EQ(modes[1], rt::kPredictMirrorResidual | rt::kGraphContextBit);
  EXPECT_GE(modes[2] & 0x0f, rt::kPredictNeighbours);
  EXPECT_EQ(modes[2] & rt::kGraphContextBit, rt::kGraphContextBit);
  WriteOptions v1_options;  // format 1.0
  v1_options.packed = true;
  v1_options.plain_payloads = false;
  v1_options.compact_framing = false;
  auto v1 = writeTargetFile(s, v1_options);
  ASSERT_TRUE(v1.isOk());
  auto smoothBytes = [](const std::vector<uint8_t>& file) {  // payloads of the three smooth targets
    TargetFileInfo info;
    EXPECT_TRUE(readTargetFile(file.data(), file.size(), &info).isOk());
    uint64_t sum = 0;
    for (size_t t = 0; t < 3; ++t) sum += info.sections[info.channel_sections[t][0]].size;
    return sum;
  };
  EXPECT_LT(smoothBytes(*bytes), smoothBytes(*v1));
  wo.threads = 4;
  auto threaded = writeTargetFile(s, wo);
  ASSERT_TRUE(threaded.isOk());
  EXPECT_EQ(*threaded, *bytes);
  // A mesh that is not the set's base is refused, naming its place in the list.
  Mesh other = gridMesh(5, 5);
  wo.prediction_bases = {&mesh, &other};
  auto wrong = writeTargetFile(s, wo);
  ASSERT_FALSE(wrong.isOk());
  EXPECT_EQ(wrong.status().code(), ErrorCode::kInvalidInput);
  EXPECT_EQ(wrong.status().message(),
            "prediction base 1 (25 vertices) matches no base of the targets (vertex count, position and topology hash)");
  wo.packed = false;
  wo.prediction_bases = {&mesh};
  EXPECT_EQ(writeTargetFile(s, wo).status().code(), ErrorCode::kUsage);
}

TEST(CodecV2, NeighbourResidualPredictsFramesFromThePreviousFrame) {
  // Animation-like frames: a per-vertex pattern that every frame carries (the neighbour mean
  // cannot predict it, the previous frame can) plus a ramp along x - y that grows frame by
  // frame (the mean of a grid vertex's lower-index neighbours (x-1, y) and (x, y-1) predicts
  // it exactly; the previous frame and the previous entry cannot).
  std::mt19937 rng(5);
  const Mesh mesh = gridMesh(41, 30);
  const uint32_t vc = mesh.vertexCount();
  std::uniform_int_distribution<int32_t> pattern(-300, 300), noise(-1, 1);
  std::vector<int32_t> h(size_t(vc) * 3);
  for (int32_t& v : h) v = pattern(rng);
  TargetSet s;
  s.bases.push_back(fingerprintMesh(mesh));
  for (int f = 1; f <= 6; ++f) {
    Target t;
    t.name = "frame_" + std::to_string(f);
    Channel c;
    c.storage = Storage::kSparseQuantized;
    c.step = 0.001f;
    for (uint32_t i = 0; i < vc; ++i) {
      c.indices.push_back(i);
      for (uint32_t k = 0; k < 3; ++k)
        c.quantized.push_back(h[size_t(i) * 3 + k] + (40 - 30 * int32_t(k)) * f *
                                                     int32_t(mesh.positions[3 * i] - mesh.positions[3 * i + 1]) +
                              noise(rng));
    }
    t.channels.push_back(c);
    s.targets.push_back(t);
  }
  ASSERT_TRUE(validateTargetSet(s).isOk());
  WriteOptions wo;
  wo.packed = true;
  wo.prediction_bases = {&mesh};
  wo.shared_tables = false;  // the payloads as chosen (format 7.0's tables: shared_tables_test.cpp)
  wo.compact_framing = false;  // and framed as in 6.0 (10.0: compact_framing_test.cpp)
  WriteReport report;
  wo.report = &report;
  auto bytes = writeTargetFile(s, wo);
  ASSERT_TRUE(bytes.isOk()) << bytes.status().message();
  EXPECT_EQ(report.version_major, 6u) << report.reason;
  auto back = readTargetFile(bytes->data(), bytes->size());
  ASSERT_TRUE(back.isOk()) << back.status().message();
  expectSameBits(s, *back);
  std::vector<uint8_t> modes = payloadModes(*bytes);
  ASSERT_EQ(modes.size(), 6u);
  for (size_t f = 1; f < modes.size(); ++f)
    EXPECT_EQ(modes[f], rt::kPredictNeighbourResidual | rt::kGraphContextBit) << "frame " << f + 1;
  auto v1 = writeTargetFile(s, WriteOptions{true});
  ASSERT_TRUE(v1.isOk());
  EXPECT_LT(bytes->size(), v1->size());
  // The runtime decoder gives the same integers.
  rt::TargetFile file;
  std::string err;
  ASSERT_TRUE(file.open(bytes->data(), bytes->size(), &err)) << err;
  std::vector<uint64_t> scratch((file.scratchBytes() + 7) / 8);
  rt::SparseTargets st;
  ASSERT_TRUE(file.decodeTargets(0, rt::kPosition, &st, scratch.data(), scratch.size() * 8, &err)) << err;
  ASSERT_EQ(st.channels.size(), 6u);
  for (size_t f = 0; f < 6; ++f) {
    const Channel& c = s.targets[f].channels[0];
    ASSERT_EQ(st.channels[f].entries, c.indices.size());
    for (size_t e = 0; e < c.indices.size(); ++e) {
      ASSERT_EQ(st.indices[st.channels[f].first + e], c.indices[e]);
      for (uint32_t k = 0; k < 3; ++k)
        ASSERT_EQ(int32_t(st.values[(size_t(st.channels[f].first) + e) * 3 + k]), c.quantized[e * 3 + k]);
    }
  }
  // Predictor 7 needs a reference: ref_distance 0 is malformed.
  std::vector<uint8_t> p7 = {uint8_t(rt::kPredictNeighbourResidual), 0, 0, 0, 0, 0, 0};
  rt::PayloadHeader ph;
  EXPECT_STREQ(rt::readPayloadHeader(p7.data(), p7.size(), rt::kSparseQuantized, 3, &ph, rt::kPayloadV2),
               "packed payload has a malformed reference distance");
  p7[1] = 1;
  EXPECT_EQ(rt::readPayloadHeader(p7.data(), p7.size(), rt::kSparseQuantized, 3, &ph, rt::kPayloadV2), nullptr);
  EXPECT_STREQ(rt::readPayloadHeader(p7.data(), p7.size(), rt::kSparseQuantized, 3, &ph, rt::kPayloadV1),
               "packed payload header has reserved bits set");
}

TEST(CodecV2, CoincidentCornersOfATriangleListBecomeNeighbours) {
  // The grid as a triangle list, every corner its own vertex, in a scrambled order.
  const Mesh grid = gridMesh(9, 7);
  Mesh soup;
  std::vector<uint32_t> corners;
  for (uint32_t f = 0; f < grid.faceCount(); ++f) {
    const uint32_t* q = &grid.face_indices[4 * f];
    for (uint32_t v : {q[0], q[1], q[2], q[0], q[2], q[3]}) corners.push_back(v);
  }
  std::vector<uint32_t> slot(corners.size());
  for (uint32_t i = 0; i < slot.size(); ++i) slot[i] = (i * 37) % uint32_t(slot.size());  // 37 is coprime to 288
  std::vector<uint32_t> source(corners.size());
  for (uint32_t i = 0; i < slot.size(); ++i) source[slot[i]] = corners[i];
  for (uint32_t v : source)
    for (int a = 0; a < 3; ++a) soup.positions.push_back(grid.positions[3 * v + a]);
  for (uint32_t t = 0; t < corners.size() / 3; ++t) {
    soup.face_sizes.push_back(3);
    for (int c = 0; c < 3; ++c) soup.face_indices.push_back(slot[3 * t + c]);
  }
  auto g = buildPredictionGraph(soup);
  ASSERT_TRUE(g.isOk()) << g.status().message();
  ASSERT_TRUE(validatePredictionGraph(*g).isOk());
  const uint32_t vc = soup.vertexCount();
  std::vector<uint32_t> first_of(grid.vertexCount(), kNoMirror);  // the lowest vertex of each position
  for (uint32_t i = 0; i < vc; ++i)
    if (first_of[source[i]] == kNoMirror) first_of[source[i]] = i;
  for (uint32_t i = 0; i < vc; ++i) {
    const uint32_t* nb = &g->neighbours[g->first[i]];
    const uint32_t n = g->first[i + 1] - g->first[i];
    std::vector<uint32_t> want;
    if (first_of[source[i]] != i) {  // its coincident vertices below it, nearest first
      for (uint32_t j = i; j-- > 0;)
        if (source[j] == source[i]) want.push_back(j);
    } else {  // the first vertices of the grid positions it shares an edge with, below it
      const uint32_t x = source[i] % 9, y = source[i] / 9;
      for (uint32_t v = 0; v < grid.vertexCount(); ++v) {
        const uint32_t vx = v % 9, vy = v / 9;
        const bool edge = (vx == x && (vy + 1 == y || y + 1 == vy)) || (vy == y && (vx + 1 == x || x + 1 == vx)) ||
                          (vx + 1 == x && vy + 1 == y) || (x + 1 == vx && y + 1 == vy);  // the diagonal the split draws
        if (edge && first_of[v] < i) want.push_back(first_of[v]);
      }
      std::sort(want.begin(), want.end(), [](uint32_t p, uint32_t q) { return p > q; });
    }
    EXPECT_EQ(std::vector<uint32_t>(nb, nb + n), want) << "vertex " << i;
  }
}

TEST(CodecV2, GraphRecordsBoundTheirNeighboursByTheirSize) {
  // Every vertex lists its 16 predecessors: the streams take a few bytes, the padding the rest.
  PredictionGraph g;
  g.vertex_count = 4000;
  g.first.push_back(0);
  for (uint32_t i = 0; i < g.vertex_count; ++i) {
    for (uint32_t j = i; j-- > 0 && i - j <= kMaxGraphNeighbours;) g.neighbours.push_back(j);
    g.first.push_back(uint32_t(g.neighbours.size()));
    g.mirror.push_back(kNoMirror);
  }
  ASSERT_TRUE(validatePredictionGraph(g).isOk());
  std::vector<uint8_t> rec = encodePredictionGraph(g);
  const size_t items = g.vertex_count + g.neighbours.size();
  EXPECT_EQ(rec.size(), (items + rt::kMaxGraphItemsPerByte - 1) / rt::kMaxGraphItemsPerByte);
  ASSERT_TRUE(decodePredictionGraph({rec.data(), rec.size()}, g.vertex_count).isOk());
  // One padding byte less: the streams are intact but the record too short for its neighbours.
  ASSERT_GT(rec.size(), 64u);
  auto r = decodePredictionGraph({rec.data(), rec.size() - 1}, g.vertex_count);
  ASSERT_FALSE(r.isOk());
  EXPECT_EQ(r.status().message(), "prediction graph record is too short for its neighbours");
}
