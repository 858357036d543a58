// codec_bench: packed sizes of the ICT-FaceKit expressions, and (Google Benchmark, one core,
// one run) decoding and blending them with the runtime side by side with
// meshopt_decodeVertexBuffer on the same quantized values.
//
//   codec_bench [benchmark flags] [<dir with generic_neutral_mesh.obj and the expression OBJs>]
//
// The directory defaults to $MORPHPACK_ICT_DIR, else /tmp/morphpack-bench/ict/FaceXModel (where
// scripts/bench-pipeline.py unpacks the corpus). Reads the OBJ `v` lines itself (so that it
// depends on nothing but lib/ and the target file writer), thresholds the position deltas at
// 1e-4, quantizes them to a max error of 1e-3 (and again on the parity lattice, --lattice bcc,
// for the format 4.0 rows), packs them into target files in memory, checks
// that every decoder gives the quantized values back, prints the sizes, runs the benchmarks and
// ends with a table of their times relative to meshopt's.
#include <benchmark/benchmark.h>
#include <meshoptimizer.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <dirent.h>
#include <string>
#include <vector>

#include "min_reporter.h"
#include "morphpack/block_codec.h"
#include "morphpack/codec.h"
#include "morphpack/formats/obj.h"
#include "morphpack/formats/target_file.h"
#include "morphpack/quantize.h"
#include "morphpack/runtime.h"
#include "morphpack/threshold.h"

using namespace morphpack;

namespace {

std::vector<float> readObjPositions(const std::string& path) {
  std::vector<float> v;
  FILE* f = std::fopen(path.c_str(), "r");
  if (!f) return v;
  char line[512];
  while (std::fgets(line, sizeof line, f)) {
    if (line[0] == 'v' && line[1] == ' ') {
      float x, y, z;
      if (std::sscanf(line + 2, "%f %f %f", &x, &y, &z) == 3) {
        v.push_back(x);
        v.push_back(y);
        v.push_back(z);
      }
    }
  }
  std::fclose(f);
  return v;
}

// Everything the benchmarks share, built once before they run.
struct Corpus {
  TargetSet q;                       // quantized position deltas
  std::vector<uint8_t> file;         // the packed target file
  rt::TargetFile packed;             // a view of `file`
  std::vector<uint64_t> scratch;     // packed.scratchBytes()
  std::vector<ByteSpan> payloads;    // each channel's payload, for decodePackedChannels
  std::vector<uint32_t> counts;
  std::vector<std::vector<unsigned char>> meshopt;  // per target: {index, qx, qy, qz} int32
  size_t max_entries = 0;
  std::vector<float> weights;        // all non-zero
  // Format 2.0: the same targets packed with the base's prediction graph (morph-pack --base).
  std::vector<uint8_t> file2;
  rt::TargetFile packed2;
  std::vector<uint64_t> scratch2;
  // Format 3.0: the block layout (morph-pack --layout block).
  std::vector<uint8_t> file3;
  rt::TargetFile packed3;
  std::vector<uint64_t> scratch3;
  // Format 4.0: the targets quantized on the parity lattice (morph-quantize --lattice bcc)
  // packed with the base's prediction graph (morph-pack --base): the parity bit.
  TargetSet q4;
  std::vector<uint8_t> file4;
  rt::TargetFile packed4;
  std::vector<uint64_t> scratch4;
  // Format 6.0: the cubic targets packed with the base's prediction graph and graph contexts
  // (morph-pack --base --no-shared-tables; the 2.0 and 4.0 files are also --no-graph-contexts).
  std::vector<uint8_t> file6;
  rt::TargetFile packed6;
  std::vector<uint64_t> scratch6;
  // Format 7.0: the same with frequency tables shared by the file (morph-pack --base, the
  // default since 7.0).
  std::vector<uint8_t> file7;
  rt::TargetFile packed7;
  std::vector<uint64_t> scratch7;
  // A variant of the block payloads, measured for docs/format-block.md: values only (no
  // residuals from the previous entry).
  std::vector<std::vector<uint8_t>> block_values_only;
};
Corpus corpus;

// Builds `corpus` from the OBJ directory; returns an error message or "".
std::string loadCorpus(const std::string& dir) {
  std::vector<float> base = readObjPositions(dir + "/generic_neutral_mesh.obj");
  if (base.empty()) return "cannot read " + dir + "/generic_neutral_mesh.obj";
  std::vector<std::string> names;
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* e = readdir(d)) {
      std::string n = e->d_name;
      if (n.size() > 4 && n.substr(n.size() - 4) == ".obj" && n != "generic_neutral_mesh.obj")
        names.push_back(n.substr(0, n.size() - 4));
    }
    closedir(d);
  }
  std::sort(names.begin(), names.end());
  // The base with its faces (for the fingerprint and the prediction graph).
  Mesh mesh;
  {
    FILE* f = std::fopen((dir + "/generic_neutral_mesh.obj").c_str(), "rb");
    if (!f) return "cannot read " + dir + "/generic_neutral_mesh.obj";
    std::string text;
    char buf[1 << 16];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
    std::fclose(f);
    Result<Mesh> m = readObj(text.data(), text.size());
    if (!m) return "base: " + m.status().message();
    mesh = std::move(*m);
  }
  TargetSet set;
  BaseFingerprint b = fingerprintMesh(mesh);
  if (b.vertex_count != base.size() / 3) return "base: vertex counts disagree";
  set.bases.push_back(b);
  for (const std::string& n : names) {
    std::vector<float> p = readObjPositions(dir + "/" + n + ".obj");
    if (p.size() != base.size()) continue;
    Target t;
    t.name = n;
    Channel c;
    c.storage = Storage::kDenseFloat;
    c.values.resize(p.size());
    for (size_t i = 0; i < p.size(); ++i) c.values[i] = p[i] - base[i];
    t.channels.push_back(std::move(c));
    set.targets.push_back(std::move(t));
  }
  if (set.targets.empty()) return "no expression OBJs in " + dir;
  ThresholdOptions to;
  to.position = 1e-4;
  Result<TargetSet> th = thresholdDeltas(set, to);
  if (!th) return "threshold: " + th.status().message();
  QuantizeOptions qo;
  qo.max_error = 1e-3;
  Result<TargetSet> q = quantizeDeltas(*th, qo);
  if (!q) return "quantize: " + q.status().message();
  Corpus& c = corpus;
  c.q = std::move(*q);
  // The files of formats 1.0 to 7.0 (format 10.0's framing is measured by file_decode_bench).
  WriteOptions wo1{true};
  wo1.compact_framing = false;
  Result<std::vector<uint8_t>> file = writeTargetFile(c.q, wo1);
  if (!file) return "pack: " + file.status().message();
  c.file = std::move(*file);
  std::string error;
  if (!c.packed.open(c.file.data(), c.file.size(), &error)) return "runtime: " + error;
  c.scratch.resize((c.packed.scratchBytes() + 7) / 8);
  WriteOptions wo2;
  wo2.packed = true;
  wo2.prediction_bases = {&mesh};
  wo2.graph_contexts = false;
  wo2.shared_tables = false;
  wo2.compact_framing = false;
  Result<std::vector<uint8_t>> file2 = writeTargetFile(c.q, wo2);
  if (!file2) return "pack (2.0): " + file2.status().message();
  c.file2 = std::move(*file2);
  if (!c.packed2.open(c.file2.data(), c.file2.size(), &error)) return "runtime (2.0): " + error;
  if (c.packed2.versionMajor() != 2) return "pack (2.0): the prediction graph did not give a 2.0 file";
  c.scratch2.resize((c.packed2.scratchBytes() + 7) / 8);
  WriteOptions wo6 = wo2;
  wo6.graph_contexts = true;
  Result<std::vector<uint8_t>> file6 = writeTargetFile(c.q, wo6);
  if (!file6) return "pack (6.0): " + file6.status().message();
  c.file6 = std::move(*file6);
  if (!c.packed6.open(c.file6.data(), c.file6.size(), &error)) return "runtime (6.0): " + error;
  if (c.packed6.versionMajor() != 6) return "pack (6.0): graph contexts did not give a 6.0 file";
  c.scratch6.resize((c.packed6.scratchBytes() + 7) / 8);
  WriteOptions wo7 = wo6;
  wo7.shared_tables = true;
  Result<std::vector<uint8_t>> file7 = writeTargetFile(c.q, wo7);
  if (!file7) return "pack (7.0): " + file7.status().message();
  c.file7 = std::move(*file7);
  if (!c.packed7.open(c.file7.data(), c.file7.size(), &error)) return "runtime (7.0): " + error;
  if (c.packed7.versionMajor() != 7) return "pack (7.0): shared tables did not give a 7.0 file";
  c.scratch7.resize((c.packed7.scratchBytes() + 7) / 8);
  WriteOptions wo3;
  wo3.packed = true;
  wo3.layout = PackedLayout::kBlock;
  Result<std::vector<uint8_t>> file3 = writeTargetFile(c.q, wo3);
  if (!file3) return "pack (3.0): " + file3.status().message();
  c.file3 = std::move(*file3);
  if (!c.packed3.open(c.file3.data(), c.file3.size(), &error)) return "runtime (3.0): " + error;
  c.scratch3.resize((c.packed3.scratchBytes() + 7) / 8);
  qo.lattice = Lattice::kBcc;
  Result<TargetSet> q4 = quantizeDeltas(*th, qo);
  if (!q4) return "quantize (bcc): " + q4.status().message();
  c.q4 = std::move(*q4);
  Result<std::vector<uint8_t>> file4 = writeTargetFile(c.q4, wo2);
  if (!file4) return "pack (4.0): " + file4.status().message();
  c.file4 = std::move(*file4);
  if (!c.packed4.open(c.file4.data(), c.file4.size(), &error)) return "runtime (4.0): " + error;
  if (c.packed4.versionMajor() != 4) return "pack (4.0): the parity lattice did not give a 4.0 file";
  c.scratch4.resize((c.packed4.scratchBytes() + 7) / 8);
  for (const Target& t : c.q.targets) {
    Result<std::vector<uint8_t>> p = encodeBlockChannel(t.channels[0], BlockEncodeOptions{false});
    if (!p) return "block (values only): " + p.status().message();
    c.block_values_only.push_back(std::move(*p));
  }
  for (size_t i = 0; i < c.packed.channelCount(); ++i) {
    c.payloads.push_back({c.packed.channel(i).payload, c.packed.channel(i).payload_size});
    c.counts.push_back(c.packed.channel(i).entries);
  }
  for (const Target& t : c.q.targets) {
    const Channel& ch = t.channels[0];
    size_t n = ch.indices.size();
    c.max_entries = std::max(c.max_entries, n);
    std::vector<int32_t> vb(n * 4);
    for (size_t e = 0; e < n; ++e) {
      vb[e * 4] = int32_t(ch.indices[e]);
      for (int k = 0; k < 3; ++k) vb[e * 4 + 1 + k] = ch.quantized[e * 3 + k];
    }
    std::vector<unsigned char> buf(meshopt_encodeVertexBufferBound(n, 16));
    buf.resize(meshopt_encodeVertexBuffer(buf.data(), buf.size(), vb.data(), n, 16));
    c.meshopt.push_back(std::move(buf));
  }
  c.weights.assign(c.q.targets.size(), 0.0f);
  for (size_t t = 0; t < c.weights.size(); ++t) c.weights[t] = 0.25f + float(t % 7) * 0.125f;

  // Every decoder must give the quantized values back.
  rt::SparseTargets st, st2, st3, st4, st6, st7;
  if (!c.packed.decodeTargets(0, rt::kPosition, &st, c.scratch.data(), c.scratch.size() * 8, &error))
    return "decodeTargets: " + error;
  if (!c.packed2.decodeTargets(0, rt::kPosition, &st2, c.scratch2.data(), c.scratch2.size() * 8, &error))
    return "decodeTargets (2.0): " + error;
  if (st2.indices != st.indices || st2.values != st.values) return "decodeTargets (2.0) differs from 1.0";
  if (!c.packed6.decodeTargets(0, rt::kPosition, &st6, c.scratch6.data(), c.scratch6.size() * 8, &error))
    return "decodeTargets (6.0): " + error;
  if (st6.indices != st.indices || st6.values != st.values) return "decodeTargets (6.0) differs from 1.0";
  if (!c.packed7.decodeTargets(0, rt::kPosition, &st7, c.scratch7.data(), c.scratch7.size() * 8, &error))
    return "decodeTargets (7.0): " + error;
  if (st7.indices != st.indices || st7.values != st.values) return "decodeTargets (7.0) differs from 1.0";
  if (!c.packed3.decodeTargets(0, rt::kPosition, &st3, c.scratch3.data(), c.scratch3.size() * 8, &error))
    return "decodeTargets (3.0): " + error;
  if (st3.indices != st.indices || st3.values != st.values) return "decodeTargets (3.0) differs from 1.0";
  if (!c.packed4.decodeTargets(0, rt::kPosition, &st4, c.scratch4.data(), c.scratch4.size() * 8, &error))
    return "decodeTargets (4.0): " + error;
  for (size_t i = 0; i < c.q4.targets.size(); ++i) {
    const Channel& ch = c.q4.targets[i].channels[0];
    const rt::SparseTargets::Channel& sc = st4.channels[i];
    if (sc.entries != ch.indices.size() || !std::equal(ch.indices.begin(), ch.indices.end(), st4.indices.begin() + sc.first) ||
        std::memcmp(ch.quantized.data(), &st4.values[size_t(sc.first) * 3], ch.quantized.size() * 4) != 0)
      return "decodeTargets (4.0): target " + std::to_string(i) + " differs";
  }
  {
    std::vector<uint32_t> idx(c.max_entries), val(c.max_entries * 3);
    for (size_t i = 0; i < c.block_values_only.size(); ++i) {
      const auto& p = c.block_values_only[i];
      const rt::SparseTargets::Channel& sc = st.channels[i];
      if (const char* err = rt::decodeBlockPayload(p.data(), p.size(), 3, sc.entries, c.q.bases[0].vertex_count,
                                                   idx.data(), val.data()))
        return std::string("block (values only): ") + err;
      if (!std::equal(idx.begin(), idx.begin() + sc.entries, st.indices.begin() + sc.first) ||
          !std::equal(val.begin(), val.begin() + size_t(sc.entries) * 3, st.values.begin() + size_t(sc.first) * 3))
        return "block (values only): target " + std::to_string(i) + " differs";
    }
  }
  {  // blending straight from the block payloads gives the decode-once blend, bit for bit
    std::vector<float> a(size_t(c.q.bases[0].vertex_count) * 3, 0.0f), b(a.size(), 0.0f);
    if (!c.packed3.accumulate(0, rt::kPosition, c.weights.data(), a.data(), c.scratch3.data(), c.scratch3.size() * 8,
                              &error))
      return "accumulate (3.0): " + error;
    st.accumulate(c.weights.data(), b.data());
    if (std::memcmp(a.data(), b.data(), a.size() * 4) != 0) return "accumulate (3.0) differs from the sparse blend";
  }
  for (size_t i = 0; i < c.q.targets.size(); ++i) {
    const Channel& ch = c.q.targets[i].channels[0];
    const rt::SparseTargets::Channel& sc = st.channels[i];
    if (sc.entries != ch.indices.size() ||
        !std::equal(ch.indices.begin(), ch.indices.end(), st.indices.begin() + sc.first) ||
        std::memcmp(ch.quantized.data(), &st.values[size_t(sc.first) * 3], ch.quantized.size() * 4) != 0)
      return "decodeTargets: target " + std::to_string(i) + " differs";
  }
  std::vector<int32_t> out(c.max_entries * 4);
  for (size_t i = 0; i < c.meshopt.size(); ++i) {
    const Channel& ch = c.q.targets[i].channels[0];
    size_t n = ch.indices.size();
    if (meshopt_decodeVertexBuffer(out.data(), n, 16, c.meshopt[i].data(), c.meshopt[i].size()) != 0)
      return "meshopt_decodeVertexBuffer failed";
    for (size_t e = 0; e < n; ++e)
      if (out[e * 4] != int32_t(ch.indices[e]) || std::memcmp(&out[e * 4 + 1], &ch.quantized[e * 3], 12) != 0)
        return "meshopt: target " + std::to_string(i) + " differs";
  }
  return "";
}

// The slot-table entries decodeTargets fills for every context of every payload of `file`
// (2^precision each; a context that takes a table of the file's TABS section, format 7.0,
// builds it from that table), and how many contexts take a shared table.
struct SlotCount {
  uint64_t contexts = 0, shared = 0, slots = 0;
};
SlotCount countSlots(const std::vector<uint8_t>& bytes, const rt::TargetFile& file) {
  SlotCount n;
  std::vector<rt::TableGroup> groups;
  TargetFileInfo info;
  if (readTargetFile(bytes.data(), bytes.size(), &info))
    for (const SectionInfo& s : info.sections)
      if (s.type == "TABS" && rt::readTableGroups(bytes.data() + s.offset, s.size, groups)) return {};
  const rt::PayloadVersion version = file.versionMajor() == 7 ? rt::kPayloadV7
                                     : file.versionMajor() == 6 ? rt::kPayloadV6
                                     : file.versionMajor() == 4 ? rt::kPayloadV4
                                     : file.versionMajor() == 1 ? rt::kPayloadV1
                                                                : rt::kPayloadV2;
  for (size_t i = 0; i < file.channelCount(); ++i) {
    const rt::ChannelInfo& ch = file.channel(i);
    rt::PayloadHeader h;
    if (ch.entries == 0 || rt::readPayloadHeader(ch.payload, ch.payload_size, ch.storage, ch.components, &h, version))
      continue;
    rt::BitReader br;
    br.init(h.raw, h.raw_size);
    const uint32_t gaps = h.graph_contexts ? rt::kGraphGapContexts : rt::kGapContexts;
    const uint32_t count = gaps + ch.components * (h.graph_contexts ? rt::kGraphValueClasses : rt::kValueClasses);
    const rt::TableGroup* shared = nullptr;
    for (const rt::TableGroup& g : groups)
      if (h.shared_tables && g.graph_contexts == h.graph_contexts && g.components == ch.components) shared = &g;
    for (uint32_t x = ch.storage == rt::kDenseFloat ? gaps : 0; x < count; ++x) {
      uint16_t freq[rt::kTokenCount];
      uint32_t nsym = 0, pb = 0;
      const uint32_t tables = shared ? shared->tables[x] : 0;
      if (tables && br.read(1)) {
        pb = shared->freqs[shared->first[x] + br.read(rt::tableIndexBits(tables))].pb;
        ++n.shared;
      } else if (rt::readFrequencies(br, freq, &nsym, &pb)) {
        return {};
      }
      n.slots += 1u << pb;
      ++n.contexts;
    }
  }
  return n;
}

void printSizes() {
  const Corpus& c = corpus;
  size_t entries = 0, packed = 0, mo = 0;
  int predictors[4] = {0, 0, 0, 0};
  for (const Target& t : c.q.targets) entries += t.channels[0].indices.size();
  for (const ByteSpan& p : c.payloads) {
    packed += p.size;
    predictors[p.data[0] & 3]++;
  }
  for (const auto& m : c.meshopt) mo += m.size();
  size_t alone = 0;  // each target packed on its own (no cross-target prediction)
  for (const Target& t : c.q.targets) {
    TargetSet one;
    one.bases = c.q.bases;
    one.targets.push_back(t);
    auto e = encodePackedChannels(one);
    if (e) alone += (*e)[0].size();
  }
  std::printf("targets %zu, vertices %u, stored entries %zu (plain %zu bytes)\n", c.q.targets.size(),
              c.q.bases[0].vertex_count, entries, entries * 16);
  std::printf("packed payloads: %zu bytes (%.2f bits/entry); each target alone: %zu bytes\n", packed,
              packed * 8.0 / double(entries), alone);
  std::printf("predictors: zero %d, previous %d, reference %d, reference-gradient %d\n", predictors[0],
              predictors[1], predictors[2], predictors[3]);
  std::printf("meshopt_encodeVertexBuffer of {index,qx,qy,qz} int32: %zu bytes\n", mo);
  {
    size_t graph = 0, payloads2 = 0;
    int modes[7] = {0, 0, 0, 0, 0, 0, 0};
    for (size_t i = 0; i < c.packed2.channelCount(); ++i) {
      payloads2 += c.packed2.channel(i).payload_size;
      modes[c.packed2.channel(i).payload[0] % 7]++;
    }
    TargetFileInfo info;
    if (readTargetFile(c.file2.data(), c.file2.size(), &info))
      for (const SectionInfo& s : info.sections)
        if (s.type == "GRPH") graph = s.size;
    std::printf("format 2.0 (--base): file %zu bytes (1.0: %zu), graph %zu, payloads %zu (%.2f bits/entry); "
                "predictors 0..6: %d %d %d %d %d %d %d; scratch %zu bytes\n",
                c.file2.size(), c.file.size(), graph, payloads2, payloads2 * 8.0 / double(entries), modes[0],
                modes[1], modes[2], modes[3], modes[4], modes[5], modes[6], c.packed2.scratchBytes());
  }
  {
    size_t payloads3 = 0, values_only = 0, blocks = 0, delta = 0;
    for (size_t i = 0; i < c.packed3.channelCount(); ++i) {
      const rt::ChannelInfo& ch = c.packed3.channel(i);
      payloads3 += ch.payload_size;
      size_t pos = 0;
      for (uint32_t done = 0; done < ch.entries; done += rt::kBlockEntries, ++blocks) {
        const uint32_t m = std::min(rt::kBlockEntries, ch.entries - done);
        const uint8_t* h = ch.payload + pos;
        pos += 8 + rt::detail::fieldBytes(m, h[4]);
        for (int k = 0; k < 3; ++k) {
          delta += (h[5 + k] & rt::kBlockDeltaFlag) != 0;
          pos += rt::detail::fieldBytes(m, h[5 + k] & rt::kBlockWidthMask);
        }
      }
    }
    for (const auto& p : c.block_values_only) values_only += p.size();
    std::printf("format 3.0 (--layout block): file %zu bytes, payloads %zu (%.2f bits/entry), %zu blocks, "
                "%.1f%% of block components as residuals; values only: payloads %zu (%.2f bits/entry)\n",
                c.file3.size(), payloads3, payloads3 * 8.0 / double(entries), blocks,
                100.0 * double(delta) / double(3 * blocks), values_only, values_only * 8.0 / double(entries));
  }
  {
    size_t entries4 = 0, payloads4 = 0, parity = 0;
    for (const Target& t : c.q4.targets) entries4 += t.channels[0].indices.size();
    for (size_t i = 0; i < c.packed4.channelCount(); ++i) {
      payloads4 += c.packed4.channel(i).payload_size;
      parity += (c.packed4.channel(i).payload[0] & rt::kParityBit) != 0;
    }
    std::printf("format 4.0 (--lattice bcc, --base): file %zu bytes (cubic 2.0: %zu), stored entries %zu, payloads %zu "
                "(%.2f bits/entry), %zu of %zu payloads with the parity bit\n",
                c.file4.size(), c.file2.size(), entries4, payloads4, payloads4 * 8.0 / double(entries4), parity,
                c.packed4.channelCount());
  }
  {
    size_t payloads6 = 0, contexts = 0;
    for (size_t i = 0; i < c.packed6.channelCount(); ++i) {
      payloads6 += c.packed6.channel(i).payload_size;
      contexts += (c.packed6.channel(i).payload[0] & rt::kGraphContextBit) != 0;
    }
    std::printf("format 6.0 (--base, graph contexts): file %zu bytes (2.0: %zu), payloads %zu, %zu of %zu payloads "
                "with graph contexts\n",
                c.file6.size(), c.file2.size(), payloads6, contexts, c.packed6.channelCount());
  }
  {
    size_t tables = 0, payloads7 = 0, shared = 0;
    for (size_t i = 0; i < c.packed7.channelCount(); ++i) {
      payloads7 += c.packed7.channel(i).payload_size;
      shared += (c.packed7.channel(i).payload[0] & rt::kSharedTableBit) != 0;
    }
    TargetFileInfo info;
    if (readTargetFile(c.file7.data(), c.file7.size(), &info))
      for (const SectionInfo& s : info.sections)
        if (s.type == "TABS") tables = s.size;
    std::printf("format 7.0 (--base, shared tables): file %zu bytes (6.0: %zu), tables %zu, payloads %zu, %zu of %zu "
                "payloads with shared tables\n",
                c.file7.size(), c.file6.size(), tables, payloads7, shared, c.packed7.channelCount());
    const SlotCount s6 = countSlots(c.file6, c.packed6), s7 = countSlots(c.file7, c.packed7);
    std::printf("slot-table entries built by decodeTargets: 6.0 %llu (%llu contexts), 7.0 %llu (%llu contexts, %llu "
                "of them from shared tables)\n",
                (unsigned long long)s6.slots, (unsigned long long)s6.contexts, (unsigned long long)s7.slots,
                (unsigned long long)s7.contexts, (unsigned long long)s7.shared);
  }
  std::printf("runtime: scratch %zu bytes; SparseTargets of all targets %zu bytes\n\n",
              c.packed.scratchBytes(), [&] {
                rt::SparseTargets st;
                std::string error;
                c.packed.decodeTargets(0, rt::kPosition, &st, const_cast<uint64_t*>(c.scratch.data()),
                                       c.scratch.size() * 8, &error);
                return st.bytes();
              }());
}

// --- The benchmarks: each iteration handles all the targets. ---------------------------------

// Every target into its own part of one buffer (all kept, as rt_decodeTargets keeps them).
void meshoptDecode(benchmark::State& state) {
  const Corpus& c = corpus;
  size_t total = 0;
  for (uint32_t n : c.counts) total += n;
  std::vector<int32_t> out(total * 4);
  for (auto _ : state) {
    int32_t* o = out.data();
    for (size_t i = 0; i < c.meshopt.size(); o += size_t(c.counts[i]) * 4, ++i)
      if (meshopt_decodeVertexBuffer(o, c.counts[i], 16, c.meshopt[i].data(), c.meshopt[i].size()) != 0)
        state.SkipWithError("meshopt_decodeVertexBuffer failed");
    benchmark::DoNotOptimize(out.data());
  }
}

// The file of format kVersion (1, 2, 3, 4, 6 or 7) and its scratch.
template <int kVersion>
const rt::TargetFile& fileOf(Corpus& c) {
  return kVersion == 7 ? c.packed7 : kVersion == 6 ? c.packed6 : kVersion == 4 ? c.packed4 : kVersion == 3 ? c.packed3 : kVersion == 2 ? c.packed2 : c.packed;
}
template <int kVersion>
std::vector<uint64_t>& scratchOf(Corpus& c) {
  return kVersion == 7 ? c.scratch7 : kVersion == 6 ? c.scratch6 : kVersion == 4 ? c.scratch4 : kVersion == 3 ? c.scratch3 : kVersion == 2 ? c.scratch2 : c.scratch;
}

// Every target into indices + quantized integers (what meshopt decodes to), each once; from the
// 1.0 file, the 2.0 file with the graph predictors, the 3.0 file (block layout), the 4.0
// file (the parity lattice's integers, with the graph predictors and the parity bit), the 6.0
// file (graph contexts) or the 7.0 file (graph contexts and tables shared by the file).
template <int kVersion>
void runtimeDecodeTargets(benchmark::State& state) {
  Corpus& c = corpus;
  const rt::TargetFile& file = fileOf<kVersion>(c);
  std::vector<uint64_t>& scratch = scratchOf<kVersion>(c);
  rt::SparseTargets st;
  std::string error;
  for (auto _ : state) {
    if (!file.decodeTargets(0, rt::kPosition, &st, scratch.data(), scratch.size() * 8, &error))
      state.SkipWithError(error.c_str());
    benchmark::DoNotOptimize(st.values.data());
  }
}

// One target at a time from the 2.0 file (decodeChannel: includes clearing the dense scratch).
void runtimeDecodeChannelV2(benchmark::State& state) {
  Corpus& c = corpus;
  std::vector<uint32_t> idx(c.max_entries);
  std::vector<float> d(c.max_entries * 3);
  std::string error;
  for (auto _ : state)
    for (size_t i = 0; i < c.packed2.channelCount(); ++i)
      if (!c.packed2.decodeChannel(i, idx.data(), d.data(), c.scratch2.data(), c.scratch2.size() * 8, &error))
        state.SkipWithError(error.c_str());
}

// The library's reader: into the vectors of a TargetSet (allocating them).
void libraryDecodePackedChannels(benchmark::State& state) {
  const Corpus& c = corpus;
  TargetSet shell;
  shell.bases = c.q.bases;
  for (auto _ : state) {
    state.PauseTiming();
    shell.targets.clear();
    for (const Target& t : c.q.targets) {
      Target s;
      s.name = t.name;
      Channel ch = t.channels[0];
      ch.indices.clear();
      ch.quantized.clear();
      s.channels.push_back(std::move(ch));
      shell.targets.push_back(std::move(s));
    }
    state.ResumeTiming();
    Status st = decodePackedChannels(shell, c.payloads, c.counts);
    if (!st) state.SkipWithError(st.message().c_str());
  }
}

// Blend straight from the packed data (format kVersion): decode and accumulate every frame
// (3.0: scatter-added block by block from the payload bytes).
template <int kVersion>
void runtimeAccumulatePacked(benchmark::State& state) {
  Corpus& c = corpus;
  const rt::TargetFile& file = fileOf<kVersion>(c);
  std::vector<uint64_t>& scratch = scratchOf<kVersion>(c);
  std::vector<float> out(size_t(c.q.bases[0].vertex_count) * 3);
  std::string error;
  for (auto _ : state) {
    std::fill(out.begin(), out.end(), 0.0f);
    if (!file.accumulate(0, rt::kPosition, c.weights.data(), out.data(), scratch.data(),
                         scratch.size() * 8, &error))
      state.SkipWithError(error.c_str());
    benchmark::DoNotOptimize(out.data());
  }
}

// The values-only block variant, payload by payload into one buffer (as decodeTargets does).
void blockValuesOnlyDecode(benchmark::State& state) {
  Corpus& c = corpus;
  size_t total = 0;
  for (uint32_t n : c.counts) total += n;
  std::vector<uint32_t> idx(total), val(total * 3);
  for (auto _ : state) {
    size_t at = 0;
    for (size_t i = 0; i < c.block_values_only.size(); at += c.counts[i], ++i)
      if (rt::decodeBlockPayload(c.block_values_only[i].data(), c.block_values_only[i].size(), 3, c.counts[i],
                                 c.q.bases[0].vertex_count, idx.data() + at, val.data() + at * 3))
        state.SkipWithError("decodeBlockPayload failed");
    benchmark::DoNotOptimize(val.data());
  }
}

// Blend per frame from the form decoded once (decodeTargets outside the loop).
void runtimeAccumulateSparse(benchmark::State& state) {
  Corpus& c = corpus;
  rt::SparseTargets st;
  std::string error;
  if (!c.packed.decodeTargets(0, rt::kPosition, &st, c.scratch.data(), c.scratch.size() * 8, &error))
    state.SkipWithError(error.c_str());
  std::vector<float> out(size_t(c.q.bases[0].vertex_count) * 3);
  for (auto _ : state) {
    std::fill(out.begin(), out.end(), 0.0f);
    st.accumulate(c.weights.data(), out.data());
    benchmark::DoNotOptimize(out.data());
  }
}

// Console output plus, at the end, each benchmark's minimum CPU time over the repetitions
// next to meshopt's.
class RatioReporter : public MinTimeReporter {
 public:
  void Finalize() override {
    ConsoleReporter::Finalize();
    const auto& min_ms = minTimes();
    if (min_ms.size() < 2 || min_ms[0].first != "meshopt_decodeVertexBuffer") return;
    std::printf("\nall %zu targets, one core, CPU time (min over the repetitions):\n",
                corpus.q.targets.size());
    for (const auto& [name, ms] : min_ms)
      std::printf("  %-28s %8.3f ms  %6.2f x meshopt\n", name.c_str(), ms, ms / min_ms[0].second);
  }
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  const char* env = std::getenv("MORPHPACK_ICT_DIR");
  std::string dir = argc > 1 ? argv[1] : env ? env : "/tmp/morphpack-bench/ict/FaceXModel";
  std::string err = loadCorpus(dir);
  if (!err.empty()) {
    std::fprintf(stderr, "codec_bench: error: %s\n", err.c_str());
    return 2;
  }
  printSizes();
  auto min = [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); };
  for (auto [name, fn] : std::vector<std::pair<const char*, void (*)(benchmark::State&)>>{
           {"meshopt_decodeVertexBuffer", meshoptDecode},
           {"rt_decodeTargets", runtimeDecodeTargets<1>},
           {"decodePackedChannels", libraryDecodePackedChannels},
           {"rt_accumulate_packed", runtimeAccumulatePacked<1>},
           {"SparseTargets_accumulate", runtimeAccumulateSparse},
           {"rt_decodeTargets_v2", runtimeDecodeTargets<2>},
           {"rt_decodeChannel_each_v2", runtimeDecodeChannelV2},
           {"rt_accumulate_packed_v2", runtimeAccumulatePacked<2>},
           {"rt_decodeTargets_v4_parity", runtimeDecodeTargets<4>},
           {"rt_decodeTargets_v6_contexts", runtimeDecodeTargets<6>},
           {"rt_decodeTargets_v7_shared", runtimeDecodeTargets<7>},
           {"rt_accumulate_packed_v6_contexts", runtimeAccumulatePacked<6>},
           {"rt_accumulate_packed_v4_parity", runtimeAccumulatePacked<4>},
           {"rt_decodeTargets_v3_block", runtimeDecodeTargets<3>},
           {"rt_accumulate_packed_v3_block", runtimeAccumulatePacked<3>},
           {"block_values_only_decode", blockValuesOnlyDecode}})
    benchmark::RegisterBenchmark(name, fn)
        ->Unit(benchmark::kMillisecond)
        ->Repetitions(5)
        ->ComputeStatistics("min", min)
        ->ReportAggregatesOnly(true);
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
