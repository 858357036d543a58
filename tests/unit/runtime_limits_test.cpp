// The runtime's limits and failure contracts (morphpack/runtime.h): entry counts that sum past
// 32 bits, scratch bounded by the file size, nothing half decoded left behind by a failure, and
// misaligned scratch (docs/runtime.md, docs/reliability.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "face_testdata.h"
#include "morphpack/formats/target_file.h"
#include "morphpack/runtime.h"
#include "../fuzz/check.h"  // fixChecksums

using namespace morphpack;

namespace {

using testing_data::faceMesh;
using testing_data::testdata;

void put32(std::vector<uint8_t>& b, uint32_t v) {
  for (int k = 0; k < 4; ++k) b.push_back(uint8_t(v >> (8 * k)));
}
void put64(std::vector<uint8_t>& b, uint64_t v) {
  put32(b, uint32_t(v));
  put32(b, uint32_t(v >> 32));
}
void putF32(std::vector<uint8_t>& b, float f) {
  uint32_t v;
  std::memcpy(&v, &f, 4);
  put32(b, v);
}
void putString(std::vector<uint8_t>& b, const std::string& s) {
  put32(b, uint32_t(s.size()));
  b.insert(b.end(), s.begin(), s.end());
}

// One channel of a crafted file: one color component (semantic 3), of `storage`.
struct CraftedChannel {
  uint8_t storage;
  uint32_t entries;
  float step;
  std::vector<uint8_t> payload;
};

// A packed format 9.0 file with one base of `vertex_count` vertices and one target per channel,
// its checksums right (as the review's crafting scripts wrote them). Identical payloads
// share one checksum computation, so that 64 payloads of 1 MiB take one.
std::vector<uint8_t> craftFile(uint32_t vertex_count, const std::vector<CraftedChannel>& channels) {
  std::vector<uint8_t> base;
  put32(base, 1);
  putString(base, "");
  put32(base, 0);
  put32(base, 0);
  put32(base, vertex_count);
  put64(base, 0);
  put64(base, 0);
  for (float f : {0.0f, 0.0f, 0.0f, 1.0f, 1.0f, 1.0f}) putF32(base, f);
  std::vector<uint8_t> tgts;
  put32(tgts, uint32_t(channels.size()));
  for (size_t t = 0; t < channels.size(); ++t) {
    putString(tgts, "t" + std::to_string(t));
    put32(tgts, 0);  // base
    put32(tgts, 1);  // channels
    tgts.push_back(rt::kColor);
    tgts.push_back(channels[t].storage);
    tgts.push_back(1);  // components
    tgts.push_back(0);
    put32(tgts, 0);  // set
    putString(tgts, "");
    put32(tgts, channels[t].entries);
    putF32(tgts, channels[t].step);
    put64(tgts, 0);  // error bound (f64 0)
    put32(tgts, uint32_t(2 + t));
  }
  std::vector<const std::vector<uint8_t>*> sections = {&base, &tgts};
  for (const CraftedChannel& c : channels) sections.push_back(&c.payload);
  const size_t count = sections.size();
  size_t offset = (32 + 24 * count + 7) & ~size_t(7);
  std::vector<uint8_t> table;
  std::vector<size_t> offsets;
  const std::vector<uint8_t>* last = nullptr;
  uint32_t last_crc = 0;
  for (size_t i = 0; i < count; ++i) {
    const std::vector<uint8_t>& p = *sections[i];
    const char* type = i == 0 ? "BASE" : i == 1 ? "TGTS" : "CHAN";
    table.insert(table.end(), type, type + 4);
    if (!last || *last != p) last_crc = rt::crc32(p.data(), p.size());
    last = &p;
    put32(table, last_crc);
    put64(table, offset);
    put64(table, p.size());
    offsets.push_back(offset);
    offset = (offset + p.size() + 7) & ~size_t(7);
  }
  const size_t size = offsets.back() + sections.back()->size();
  std::vector<uint8_t> header = {'M', 'R', 'P', 'H', 9, 0, 0, 0};  // format 9.0
  put32(header, 1);  // packed
  put32(header, uint32_t(count));
  put64(header, size);
  put32(header, rt::crc32(table.data(), table.size(), rt::crc32(header.data(), 24)));
  put32(header, 0);
  std::vector<uint8_t> file(size, 0);
  std::memcpy(file.data(), header.data(), header.size());
  std::memcpy(file.data() + header.size(), table.data(), table.size());
  for (size_t i = 0; i < count; ++i)
    if (!sections[i]->empty()) std::memcpy(file.data() + offsets[i], sections[i]->data(), sections[i]->size());
  return file;
}

// A plain payload (format 9.0, predictor 0) of 2^26 one-component entries in 1 MiB: exactly
// the limit of 64 values per payload byte.
std::vector<uint8_t> bigPlainPayload() {
  std::vector<uint8_t> p(size_t(1) << 20, 0xff);
  p[0] = rt::kPlainBit;
  return p;
}

// Scratch of `bytes` that is never written as a whole: operator new[] of uint64_t, uninitialized,
// so that a refused call costs no memory (the pages are never touched).
std::unique_ptr<uint64_t[]> untouchedScratch(size_t bytes) {
  return std::unique_ptr<uint64_t[]>(new uint64_t[(bytes + 7) / 8]);
}

size_t scratchLimit(size_t file_size) {
  return rt::kTableScratchWords * 4 + rt::kMaxScratchBytesPerFileByte * file_size;
}

std::vector<float> zeros(size_t n) { return std::vector<float>(n, 0.0f); }

}  // namespace

// One channel of 1 entry and 64 of 2^26 entries for one base and semantic: 2^32 + 1 entries
// together. decodeTargets summed them in 32 bits (to 1), sized the sparse form for 1 entry and
// wrote 2^26 entries past it. It now sums in 64 bits and fails before decoding anything.
TEST(RuntimeLimits, EntryCountsSummingPast32BitsFailCleanly) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<CraftedChannel> channels = {{rt::kSparseFloat, 1, 0.0f, {rt::kPlainBit, 0x03}}};
  const std::vector<uint8_t> big = bigPlainPayload();
  for (int i = 0; i < 64; ++i) channels.push_back({rt::kSparseFloat, 1u << 26, 0.0f, big});
  const std::vector<uint8_t> file = craftFile(1u << 26, channels);
  EXPECT_EQ(file.size(), 67113632u);  // the size of the review's crafted file
  rt::TargetFile f;
  std::string error;
  ASSERT_TRUE(f.open(file.data(), file.size(), &error)) << error;
  ASSERT_EQ(f.channelCount(), 65u);
  EXPECT_LE(f.scratchBytes(), scratchLimit(file.size()));
  std::unique_ptr<uint64_t[]> scratch = untouchedScratch(f.scratchBytes());
  rt::SparseTargets st;
  EXPECT_FALSE(f.decodeTargets(0, rt::kColor, &st, scratch.get(), f.scratchBytes(), &error));
  EXPECT_EQ(error, "the channels hold 4294967297 entries together, more than a SparseTargets can hold (2^32 - 1)");
  EXPECT_TRUE(st.channels.empty());
  EXPECT_TRUE(st.indices.empty());
  EXPECT_TRUE(st.values.empty());
  EXPECT_EQ(st.vertex_count, 0u);
  // The first channel alone is no problem.
  std::vector<uint32_t> idx(1);
  std::vector<float> d(1);
  ASSERT_TRUE(f.decodeChannel(0, idx.data(), d.data(), scratch.get(), f.scratchBytes(), &error)) << error;
  EXPECT_EQ(idx[0], 0u);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(seconds, 5.0);  // about 0.3 s: building the 67 MB file and checking its checksums
}

// The crafted file of gen2.py: one sparse-float channel of 2^26 entries in 1 MiB sets the
// largest entry count; K empty quantized channels, each the reference of a channel K later,
// are all live at once. Every reference slot used to be sized for the largest channel of the
// file (2^26 x 5 words), so that 1 MB asked for (K + 1) x 1.34 GB of scratch (135 GB for K =
// 100). A slot now holds what its channels need, and the scratch stays below the documented
// bound whatever K is.
TEST(RuntimeLimits, ScratchStaysWithinAFixedMultipleOfTheFileSize) {
  size_t first_scratch = 0;
  for (uint32_t k : {1u, 100u}) {
    std::vector<CraftedChannel> channels = {{rt::kSparseFloat, 1u << 26, 0.0f, bigPlainPayload()}};
    for (uint32_t i = 0; i < k; ++i) channels.push_back({rt::kSparseQuantized, 0, 1.0f, {rt::kPlainBit}});
    for (uint32_t i = 0; i < k; ++i)  // predictor 2, distance k, scale 0, no streams
      channels.push_back({rt::kSparseQuantized, 0, 1.0f, {rt::kPredictReference, uint8_t(k), 0, 0, 0}});
    const std::vector<uint8_t> file = craftFile(1u << 26, channels);
    rt::TargetFile f;
    std::string error;
    ASSERT_TRUE(f.open(file.data(), file.size(), &error)) << error;
    ASSERT_EQ(f.channel(1 + k).ref, 1);
    ASSERT_EQ(f.channel(k).slot, int32_t(k - 1));  // all k references live at once
    EXPECT_LE(f.scratchBytes(), scratchLimit(file.size())) << "k = " << k << ", " << file.size() << " bytes";
    // The tables and one channel's buffers (2^26 indices and values): the slots take nothing.
    EXPECT_EQ(f.scratchBytes(), rt::kTableScratchWords * 4 + (size_t(2) << 28) + (2 * k + 1 + 3) / 4 * 4 + 8);
    if (k == 1) first_scratch = f.scratchBytes();
    else EXPECT_LT(f.scratchBytes() - first_scratch, 256u);  // 1 byte a channel more
    // The references decode through their (empty) slots.
    std::unique_ptr<uint64_t[]> scratch = untouchedScratch(f.scratchBytes());
    for (uint32_t c = 1 + k; c < 1 + 2 * k; c += 33)
      ASSERT_TRUE(f.decodeChannel(c, nullptr, nullptr, scratch.get(), f.scratchBytes(), &error)) << c << ": " << error;
  }
}

// Every stored test file and the unit tests' rigs stay far below the bound.
TEST(RuntimeLimits, EveryGoldenFileIsWithinTheScratchBound) {
  const Mesh mesh = faceMesh();
  for (const char* name : {"face.diff.v1.mtp", "face.diff.v2.mtp", "face.diff.v7.mtp", "face.diff.v9.mtp",
                           "face.quantize.v1.mtp", "face.quantize.v2.mtp", "face.quantize.v3.mtp",
                           "face.quantize.v4.mtp", "face.quantize.v5.mtp", "face.quantize.v6.mtp",
                           "face.quantize.v9.mtp", "face.threshold.v1.mtp", "flag.quantize.v8.mtp"}) {
    const std::vector<uint8_t> file = testdata(std::string("golden/") + name);
    rt::TargetFile f;
    std::string error;
    ASSERT_TRUE(f.open(file.data(), file.size(), &error)) << name << ": " << error;
    EXPECT_LE(f.scratchBytes(), scratchLimit(file.size())) << name;
  }
}

// Channels of different sizes share reference slots (each slot as large as the largest channel
// it holds): every channel, the sparse form and the blend still decode exactly as the library
// reads them.
TEST(RuntimeLimits, SlotsSizedByTheirChannelsDecodeExactly) {
  TargetSet s;
  BaseFingerprint b;
  b.vertex_count = 3000;
  b.position_hash = 3000;
  b.topology_hash = 1;
  s.bases.push_back(b);
  std::mt19937 rng(5);
  // Similar targets of very different sizes (3000 entries, then two of 43 on the same
  // vertices, and again), so that the encoder predicts each from the one before and the slots
  // hold channels of 43 and 3000 entries.
  for (int t = 0; t < 12; ++t) {
    const uint32_t stride = t % 3 == 0 ? 1 : 70;
    Target tg;
    tg.name = "shape" + std::to_string(t);
    Channel c;
    c.storage = Storage::kSparseQuantized;
    c.step = 0.001f;
    for (uint32_t i = 0; i < 3000; i += stride) {
      c.indices.push_back(i);
      for (int k = 0; k < 3; ++k)
        c.quantized.push_back(int32_t(std::lround(400 * std::sin(0.01 * i + k))) + int32_t(rng() % 3));
    }
    tg.channels.push_back(c);
    s.targets.push_back(tg);
  }
  ASSERT_TRUE(validateTargetSet(s).isOk());
  Result<std::vector<uint8_t>> bytes = writeTargetFile(s, WriteOptions{true});
  ASSERT_TRUE(bytes.isOk()) << bytes.status().message();
  const std::vector<uint8_t>& file = *bytes;
  rt::TargetFile f;
  std::string error;
  ASSERT_TRUE(f.open(file.data(), file.size(), &error)) << error;
  int refs = 0;
  for (size_t c = 0; c < f.channelCount(); ++c) refs += f.channel(c).ref >= 0;
  ASSERT_GE(refs, 4) << "the encoder no longer predicts these targets from each other";
  Result<TargetSet> lib = readTargetFile(file.data(), file.size());
  ASSERT_TRUE(lib.isOk()) << lib.status().message();
  // Scratch that starts out as garbage.
  std::vector<uint64_t> scratch((f.scratchBytes() + 7) / 8, 0x5a5a5a5a5a5a5a5aull);
  for (size_t c = 0; c < f.channelCount(); ++c) {
    const Channel& lc = lib->targets[c].channels[0];
    const rt::ChannelInfo& ci = f.channel(c);
    std::vector<uint32_t> idx(ci.entries);
    std::vector<float> d(size_t(ci.entries) * 3);
    ASSERT_TRUE(f.decodeChannel(c, idx.data(), d.data(), scratch.data(), scratch.size() * 8, &error)) << error;
    ASSERT_EQ(idx, lc.indices) << c;
    for (size_t e = 0; e < d.size(); ++e) ASSERT_EQ(d[e], float(lc.quantized[e]) * lc.step) << c << " " << e;
  }
  rt::SparseTargets st;
  ASSERT_TRUE(f.decodeTargets(0, rt::kPosition, &st, scratch.data(), scratch.size() * 8, &error)) << error;
  std::vector<float> w(f.targetCount());
  for (size_t t = 0; t < w.size(); ++t) w[t] = t % 3 == 1 ? 0.0f : 0.1f * float(t + 1);
  std::vector<float> a = zeros(3000 * 3), c = a;
  ASSERT_TRUE(f.accumulate(0, rt::kPosition, w.data(), a.data(), scratch.data(), scratch.size() * 8, &error)) << error;
  st.accumulate(w.data(), c.data());
  EXPECT_EQ(0, std::memcmp(a.data(), c.data(), a.size() * 4));
  std::vector<float> want = zeros(3000 * 3);
  for (size_t t = 0; t < lib->targets.size(); ++t) {
    const Channel& lc = lib->targets[t].channels[0];
    if (w[t] == 0.0f) continue;
    for (size_t e = 0; e < lc.indices.size(); ++e)
      for (int k = 0; k < 3; ++k) want[lc.indices[e] * 3 + k] += float(lc.quantized[e * 3 + k]) * (w[t] * lc.step);
  }
  EXPECT_EQ(0, std::memcmp(a.data(), want.data(), a.size() * 4));
}

// A failed decodeTargets leaves the SparseTargets empty, as a failed open leaves the file: it
// used to keep the new file's vertex count and channels with the indices of the last good
// decode (or none), so that the accumulate after it (which cannot fail) read and wrote out of
// bounds.
TEST(RuntimeLimits, AFailedDecodeTargetsLeavesTheSparseFormEmpty) {
  const std::vector<uint8_t> face = testdata("golden/face.quantize.v1.mtp");
  rt::TargetFile good;
  std::string error;
  ASSERT_TRUE(good.open(face.data(), face.size(), &error)) << error;
  // A file whose last position channel is corrupt (its checksum repaired): the channels before
  // it decode, it does not.
  ASSERT_GE(good.findChannel(good.targetCount() - 1, rt::kPosition), 1);
  const size_t last = size_t(good.findChannel(good.targetCount() - 1, rt::kPosition));
  const size_t off = size_t(good.channel(last).payload - face.data());
  std::mt19937 rng(3);
  std::vector<uint8_t> bad;
  rt::TargetFile f;
  std::vector<uint64_t> scratch((good.scratchBytes() + 7) / 8 + 1);
  for (int tries = 0;; ++tries) {
    ASSERT_LT(tries, 1000);
    bad = face;
    bad[off + 1 + rng() % (good.channel(last).payload_size - 1)] ^= uint8_t(1u << (rng() % 8));
    fuzzcheck::fixChecksums(bad);
    if (!f.open(bad.data(), bad.size(), &error) || f.scratchBytes() > scratch.size() * 8) continue;
    std::vector<uint32_t> idx(f.channel(last).entries);
    std::vector<float> d(idx.size() * 3);
    if (!f.decodeChannel(last, idx.data(), d.data(), scratch.data(), scratch.size() * 8, &error)) break;
  }
  ASSERT_GT(f.channel(0).entries, 0u);
  rt::SparseTargets st;
  std::vector<float> w(f.targetCount(), 1.0f);
  auto expectEmpty = [&](const char* what) {
    EXPECT_TRUE(st.channels.empty()) << what;
    EXPECT_TRUE(st.indices.empty()) << what;
    EXPECT_TRUE(st.values.empty()) << what;
    EXPECT_EQ(st.components, 0u) << what;
    EXPECT_EQ(st.vertex_count, 0u) << what;
    EXPECT_EQ(st.bytes(), 0u) << what;
    std::vector<float> out = zeros(size_t(f.base(0).vertex_count) * 3);
    st.accumulate(w.data(), out.data());  // adds nothing
    EXPECT_EQ(out, zeros(out.size())) << what;
  };
  // Reused from a good decode of another file, as docs/runtime.md encourages.
  ASSERT_TRUE(good.decodeTargets(0, rt::kPosition, &st, scratch.data(), scratch.size() * 8, &error)) << error;
  ASSERT_FALSE(st.indices.empty());
  EXPECT_FALSE(f.decodeTargets(0, rt::kPosition, &st, scratch.data(), scratch.size() * 8, &error));
  expectEmpty("corrupt payload");
  // Every other failure too.
  ASSERT_TRUE(good.decodeTargets(0, rt::kPosition, &st, scratch.data(), scratch.size() * 8, &error)) << error;
  EXPECT_FALSE(good.decodeTargets(1, rt::kPosition, &st, scratch.data(), scratch.size() * 8, &error));
  EXPECT_EQ(error, "no such base");
  expectEmpty("no such base");
  ASSERT_TRUE(good.decodeTargets(0, rt::kPosition, &st, scratch.data(), scratch.size() * 8, &error)) << error;
  EXPECT_FALSE(good.decodeTargets(0, rt::kPosition, &st, scratch.data(), good.scratchBytes() - 1, &error));
  EXPECT_EQ(error, "scratch is too small");
  expectEmpty("scratch is too small");
  // Its memory is kept: decoding again does not allocate.
  ASSERT_TRUE(good.decodeTargets(0, rt::kPosition, &st, scratch.data(), scratch.size() * 8, &error)) << error;
  const uint32_t* values = st.values.data();
  EXPECT_FALSE(f.decodeTargets(0, rt::kPosition, &st, scratch.data(), scratch.size() * 8, &error));
  ASSERT_TRUE(good.decodeTargets(0, rt::kPosition, &st, scratch.data(), scratch.size() * 8, &error)) << error;
  EXPECT_EQ(st.values.data(), values);
  EXPECT_FALSE(good.decodeTargets(0, rt::kPosition, nullptr, scratch.data(), scratch.size() * 8, &error));
  EXPECT_EQ(error, "no SparseTargets to decode into");
}

// accumulate on a file whose graph waits for setBaseMesh fails before it adds anything: it
// used to add the channels that do not predict from the graph and then fail at the first that
// does, leaving a partial sum in `out`.
TEST(RuntimeLimits, AccumulateFailsBeforeWritingWhenTheBaseMeshIsMissing) {
  const std::vector<uint8_t> file = testdata("golden/face.quantize.v5.mtp");
  rt::TargetFile f;
  std::string error;
  ASSERT_TRUE(f.open(file.data(), file.size(), &error)) << error;
  ASSERT_TRUE(f.needsBaseMesh(0));
  size_t plain = 0, graph = 0;
  for (size_t c = 0; c < f.channelCount(); ++c) (f.channel(c).uses_graph ? graph : plain) += f.channel(c).entries > 0;
  ASSERT_GT(graph, 0u);
  std::vector<uint64_t> scratch((f.scratchBytes() + 7) / 8);
  std::vector<float> w(f.targetCount(), 1.0f);
  std::vector<float> out = zeros(size_t(f.base(0).vertex_count) * 3);
  EXPECT_FALSE(f.accumulate(0, rt::kPosition, w.data(), out.data(), scratch.data(), scratch.size() * 8, &error));
  EXPECT_NE(error.find("give the mesh first (setBaseMesh)"), std::string::npos) << error;
  EXPECT_EQ(out, zeros(out.size()));
  // A target whose channel does not use the graph still blends alone.
  std::vector<float> one(f.targetCount(), 0.0f);
  for (size_t t = 0; t < f.targetCount(); ++t) {
    const int32_t c = f.findChannel(t, rt::kPosition);
    if (c >= 0 && !f.channel(size_t(c)).uses_graph && f.channel(size_t(c)).ref < 0 && f.channel(size_t(c)).entries) {
      one[t] = 1.0f;
      break;
    }
  }
  if (plain > 0 && std::count(one.begin(), one.end(), 1.0f) == 1) {
    EXPECT_TRUE(f.accumulate(0, rt::kPosition, one.data(), out.data(), scratch.data(), scratch.size() * 8, &error))
        << error;
    EXPECT_NE(out, zeros(out.size()));
  }
  // With the mesh, everything blends.
  const Mesh m = faceMesh();
  ASSERT_TRUE(f.setBaseMesh(0, m.positions.data(), m.vertexCount(), m.face_sizes.data(), m.face_sizes.size(),
                            m.face_indices.data(), m.face_indices.size(), &error))
      << error;
  std::fill(out.begin(), out.end(), 0.0f);
  EXPECT_TRUE(f.accumulate(0, rt::kPosition, w.data(), out.data(), scratch.data(), scratch.size() * 8, &error)) << error;
}

// Scratch must be 8-byte aligned (docs/runtime.md); a misaligned pointer used to be taken
// silently (UBSan: misaligned stores). Every call that takes scratch now refuses it.
TEST(RuntimeLimits, MisalignedScratchIsRefused) {
  const std::vector<uint8_t> file = testdata("golden/face.quantize.v2.mtp");
  rt::TargetFile f;
  std::string error;
  ASSERT_TRUE(f.open(file.data(), file.size(), &error)) << error;
  std::vector<uint64_t> scratch((f.scratchBytes() + 7) / 8 + 1);
  const rt::ChannelInfo& ci = f.channel(0);
  std::vector<uint32_t> idx(ci.entries);
  std::vector<float> d(size_t(ci.entries) * ci.components);
  std::vector<float> w(f.targetCount(), 1.0f), out = zeros(size_t(f.base(0).vertex_count) * 3);
  rt::SparseTargets st;
  for (size_t mis : {1, 2, 4}) {
    void* s = reinterpret_cast<uint8_t*>(scratch.data()) + mis;
    error.clear();
    EXPECT_FALSE(f.decodeChannel(0, idx.data(), d.data(), s, f.scratchBytes(), &error)) << mis;
    EXPECT_EQ(error, "scratch is not 8-byte aligned");
    error.clear();
    EXPECT_FALSE(f.accumulate(0, rt::kPosition, w.data(), out.data(), s, f.scratchBytes(), &error)) << mis;
    EXPECT_EQ(error, "scratch is not 8-byte aligned");
    error.clear();
    EXPECT_FALSE(f.decodeTargets(0, rt::kPosition, &st, s, f.scratchBytes(), &error)) << mis;
    EXPECT_EQ(error, "scratch is not 8-byte aligned");
  }
  EXPECT_EQ(out, zeros(out.size()));
  EXPECT_TRUE(f.accumulate(0, rt::kPosition, w.data(), out.data(), scratch.data(), f.scratchBytes(), &error)) << error;
}
