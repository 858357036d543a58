// codec_bench: packed sizes and decode speed of the ICT-FaceKit expressions, side by side with
// meshopt_decodeVertexBuffer on the same quantized values.
//
//   codec_bench <dir with generic_neutral_mesh.obj and the 57 expression OBJs> [repeats]
//
// Reads the OBJ `v` lines itself (so that it depends on nothing but lib/), thresholds the
// position deltas at 1e-4, quantizes them to a max error of 1e-3, packs, and reports.
#include <meshoptimizer.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <dirent.h>
#include <time.h>
#include <string>
#include <vector>

#include "morphpack/codec.h"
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

// Thread CPU time: the benchmark machine is shared, wall time would measure the neighbours.
double now() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: codec_bench <FaceXModel dir> [repeats]\n");
    return 1;
  }
  std::string dir = argv[1];
  int repeats = argc > 2 ? std::atoi(argv[2]) : 20;
  std::vector<float> base = readObjPositions(dir + "/generic_neutral_mesh.obj");
  if (base.empty()) {
    std::fprintf(stderr, "cannot read %s/generic_neutral_mesh.obj\n", dir.c_str());
    return 2;
  }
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
  TargetSet set;
  BaseFingerprint b;
  b.vertex_count = uint32_t(base.size() / 3);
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
  ThresholdOptions to;
  to.position = 1e-4;
  Result<TargetSet> th = thresholdDeltas(set, to);
  QuantizeOptions qo;
  qo.max_error = 1e-3;
  Result<TargetSet> q = quantizeDeltas(*th, qo);
  if (!q) {
    std::fprintf(stderr, "quantize: %s\n", q.status().message().c_str());
    return 3;
  }
  size_t entries = 0;
  for (const Target& t : q->targets) entries += t.channels[0].indices.size();
  size_t raw_bytes = entries * 16;
  double t0 = now();
  auto enc = encodePackedChannels(*q);
  double t1 = now();
  if (!enc) {
    std::fprintf(stderr, "encode: %s\n", enc.status().message().c_str());
    return 4;
  }
  size_t packed = 0;
  int predictors[4] = {0, 0, 0, 0};
  for (const auto& p : *enc) {
    packed += p.size();
    predictors[p[0] & 3]++;
  }
  std::printf("targets %zu, vertices %u, stored entries %zu (plain %zu bytes)\n", q->targets.size(),
              b.vertex_count, entries, raw_bytes);
  std::printf("packed payloads: %zu bytes (%.1f KB, %.2f bits/entry), encode %.2f s\n", packed,
              packed / 1024.0, packed * 8.0 / entries, t1 - t0);
  std::printf("predictors: zero %d, previous %d, reference %d, reference-gradient %d\n",
              predictors[0], predictors[1], predictors[2], predictors[3]);

  if (getenv("BREAKDOWN")) {
    TargetSet z = *q;
    for (Target& t : z.targets) std::fill(t.channels[0].quantized.begin(), t.channels[0].quantized.end(), 0);
    auto ez = encodePackedChannels(z);
    size_t zb = 0;
    for (auto& p : *ez) zb += p.size();
    size_t raw = 0;
    for (auto& p : *enc) { rt::PayloadHeader h; rt::readPayloadHeader(p.data(), p.size(), 2, 3, &h); raw += h.raw_size; }
    std::printf("indices only (values zeroed): %zu bytes; raw bit streams (tables + extra bits): %zu bytes\n", zb, raw);
  }
  {
    // Without cross-target prediction: each target packed on its own.
    size_t alone = 0;
    for (const Target& t : q->targets) {
      TargetSet one;
      one.bases = q->bases;
      one.targets.push_back(t);
      auto e = encodePackedChannels(one);
      if (e) alone += (*e)[0].size();
    }
    std::printf("packed without cross-target prediction: %zu bytes (%.1f KB)\n", alone, alone / 1024.0);
  }
  // Decode everything with the runtime decoder (through decodePackedChannels' logic).
  std::vector<ByteSpan> spans;
  std::vector<uint32_t> counts;
  for (size_t i = 0; i < enc->size(); ++i) {
    spans.push_back({(*enc)[i].data(), (*enc)[i].size()});
    counts.push_back(uint32_t(q->targets[i].channels[0].indices.size()));
  }
  TargetSet shell;
  double best_ours = 1e9;
  for (int r = 0; r < repeats; ++r) {
    shell.bases = q->bases;
    shell.targets.clear();
    for (const Target& t : q->targets) {
      Target s;
      s.name = t.name;
      Channel c = t.channels[0];
      c.indices.clear();
      c.quantized.clear();
      s.channels.push_back(c);
      shell.targets.push_back(s);
    }
    double a = now();
    Status st = decodePackedChannels(shell, spans, counts);
    double d = now() - a;
    if (!st) {
      std::fprintf(stderr, "decode: %s\n", st.message().c_str());
      return 5;
    }
    best_ours = std::min(best_ours, d);
  }
  for (size_t i = 0; i < q->targets.size(); ++i)
    if (shell.targets[i].channels[0].indices != q->targets[i].channels[0].indices ||
        shell.targets[i].channels[0].quantized != q->targets[i].channels[0].quantized) {
      std::fprintf(stderr, "MISMATCH in target %zu\n", i);
      return 6;
    }

  // meshopt on the same values: per target a vertex buffer of {index, qx, qy, qz} int32.
  std::vector<std::vector<unsigned char>> mo;
  size_t mo_bytes = 0, max_n = 0;
  for (const Target& t : q->targets) {
    const Channel& c = t.channels[0];
    size_t n = c.indices.size();
    max_n = std::max(max_n, n);
    std::vector<int32_t> vb(n * 4);
    for (size_t e = 0; e < n; ++e) {
      vb[e * 4] = int32_t(c.indices[e]);
      for (int k = 0; k < 3; ++k) vb[e * 4 + 1 + k] = c.quantized[e * 3 + k];
    }
    std::vector<unsigned char> buf(meshopt_encodeVertexBufferBound(n, 16));
    buf.resize(meshopt_encodeVertexBuffer(buf.data(), buf.size(), vb.data(), n, 16));
    mo_bytes += buf.size();
    mo.push_back(std::move(buf));
  }
  std::vector<int32_t> out(max_n * 4);
  double best_mo = 1e9;
  for (int r = 0; r < repeats; ++r) {
    double a = now();
    for (size_t i = 0; i < mo.size(); ++i) {
      size_t n = q->targets[i].channels[0].indices.size();
      if (meshopt_decodeVertexBuffer(out.data(), n, 16, mo[i].data(), mo[i].size()) != 0) return 7;
    }
    best_mo = std::min(best_mo, now() - a);
  }
  std::printf("meshopt vertex codec on {index,qx,qy,qz} int32: %zu bytes (%.1f KB)\n", mo_bytes, mo_bytes / 1024.0);
  std::printf("decode all targets: morphpack %.3f ms, meshopt_decodeVertexBuffer %.3f ms (best of %d)\n",
              best_ours * 1e3, best_mo * 1e3, repeats);

  // Runtime: write a minimal packed file in memory is the formats library's job; here time the
  // blend loop of the runtime decoder directly on the payloads (all 57 weights non-zero).
  std::vector<uint32_t> tables(rt::kTableScratchWords);
  std::vector<uint32_t> idx(max_n), val(max_n * 3);
  std::vector<float> acc(size_t(b.vertex_count) * 3);
  double best_blend = 1e9;
  for (int r = 0; r < repeats; ++r) {
    std::fill(acc.begin(), acc.end(), 0.0f);
    double a = now();
    // Reference channels are kept decoded in `shell` (as a runtime keeps them in scratch slots).
    for (size_t i = 0; i < spans.size(); ++i) {
      rt::PayloadHeader h;
      rt::readPayloadHeader(spans[i].data, spans[i].size, 2, 3, &h);
      const Channel* ref = h.predictor >= 2 ? &shell.targets[i - h.ref_distance].channels[0] : nullptr;
      const char* err = rt::decodePayload(spans[i].data, spans[i].size, 2, 3, counts[i], b.vertex_count,
                                          ref ? ref->indices.data() : nullptr,
                                          ref ? ref->quantized.data() : nullptr,
                                          ref ? uint32_t(ref->indices.size()) : 0, idx.data(),
                                          val.data(), tables.data());
      if (err) return 8;
      float ws = 0.5f * q->targets[i].channels[0].step;
      for (uint32_t e = 0; e < counts[i]; ++e) {
        float* o = &acc[size_t(idx[e]) * 3];
        o[0] += float(int32_t(val[e * 3])) * ws;
        o[1] += float(int32_t(val[e * 3 + 1])) * ws;
        o[2] += float(int32_t(val[e * 3 + 2])) * ws;
      }
    }
    best_blend = std::min(best_blend, now() - a);
  }
  std::printf("blend all %zu targets from packed payloads: %.3f ms\n", spans.size(), best_blend * 1e3);
  return 0;
}
