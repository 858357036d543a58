// kernels_bench: Google Benchmark timings of the per-target kernels on ICT-FaceKit-sized data:
// OBJ parsing (bytes/s), diffMeshes, thresholdDeltas and quantizeDeltas; and
// buildPredictionGraph on the ICT-FaceKit base and on a synthetic mesh with a cluster of nearly
// coincident vertices (the second needs no corpus).
//
// Reads the unpacked ICT-FaceKit expressions from $MORPHPACK_ICT_DIR (default
// /tmp/morphpack-bench/ict/FaceXModel, where scripts/bench-pipeline.py unpacks them); every
// benchmark is skipped with an error when they are absent.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <dirent.h>
#include <string>
#include <vector>

#include "morphpack/diff.h"
#include "morphpack/formats/file_io.h"
#include "morphpack/formats/obj.h"
#include "morphpack/prediction_graph.h"
#include "morphpack/quantize.h"
#include "morphpack/threshold.h"

using namespace morphpack;

namespace {

struct Corpus {
  bool ok = false;
  std::vector<uint8_t> base_bytes;
  std::vector<std::vector<uint8_t>> target_bytes;  // the first few expressions
  Mesh base;
  std::vector<Mesh> targets;
  TargetSet set;  // all loaded targets diffed against the base
  size_t target_total_bytes = 0;
};

const Corpus& corpus() {
  static Corpus c = [] {
    Corpus r;
    const char* env = std::getenv("MORPHPACK_ICT_DIR");
    std::string dir = env ? env : "/tmp/morphpack-bench/ict/FaceXModel";
    std::vector<std::string> files;
    if (DIR* d = opendir(dir.c_str())) {
      while (dirent* e = readdir(d)) {
        std::string n = e->d_name;
        if (n.size() > 4 && n.compare(n.size() - 4, 4, ".obj") == 0 && n != "generic_neutral_mesh.obj")
          files.push_back(dir + "/" + n);
      }
      closedir(d);
    }
    std::sort(files.begin(), files.end());
    if (files.size() > 8) files.resize(8);
    Result<std::vector<uint8_t>> b = readInput(dir + "/generic_neutral_mesh.obj");
    if (!b || files.empty()) return r;
    r.base_bytes = std::move(*b);
    Result<Mesh> bm = readObj(reinterpret_cast<const char*>(r.base_bytes.data()), r.base_bytes.size());
    if (!bm) return r;
    r.base = std::move(*bm);
    r.set.bases.push_back(fingerprintMesh(r.base));
    DiffOptions opt;
    for (const std::string& f : files) {
      Result<std::vector<uint8_t>> t = readInput(f);
      if (!t) return r;
      Result<Mesh> m = readObj(reinterpret_cast<const char*>(t->data()), t->size());
      if (!m) return r;
      Result<Target> tg = diffMeshes(r.base, *m, f, opt);
      if (!tg) return r;
      r.set.targets.push_back(std::move(*tg));
      r.target_total_bytes += t->size();
      r.target_bytes.push_back(std::move(*t));
      r.targets.push_back(std::move(*m));
    }
    r.ok = true;
    return r;
  }();
  return c;
}

bool ready(benchmark::State& state) {
  if (corpus().ok) return true;
  state.SkipWithError("ICT-FaceKit OBJ files not found (set MORPHPACK_ICT_DIR)");
  return false;
}

void BM_ObjParse(benchmark::State& state) {
  if (!ready(state)) return;
  const Corpus& c = corpus();
  size_t i = 0;
  for (auto _ : state) {
    const std::vector<uint8_t>& b = c.target_bytes[i++ % c.target_bytes.size()];
    Result<Mesh> m = readObj(reinterpret_cast<const char*>(b.data()), b.size());
    benchmark::DoNotOptimize(m);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) *
                          static_cast<int64_t>(c.target_total_bytes / c.target_bytes.size()));
  state.counters["vertices"] = c.base.vertexCount();
}
BENCHMARK(BM_ObjParse)->Unit(benchmark::kMillisecond);

void BM_Diff(benchmark::State& state) {
  if (!ready(state)) return;
  const Corpus& c = corpus();
  DiffOptions opt;
  size_t i = 0;
  for (auto _ : state) {
    Result<Target> t = diffMeshes(c.base, c.targets[i++ % c.targets.size()], "t", opt);
    benchmark::DoNotOptimize(t);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * c.base.vertexCount());
}
BENCHMARK(BM_Diff)->Unit(benchmark::kMicrosecond);

void BM_Threshold(benchmark::State& state) {
  if (!ready(state)) return;
  const Corpus& c = corpus();
  ThresholdOptions opt;
  opt.position = 1e-4;
  size_t entries = 0;
  for (const Target& t : c.set.targets) entries += t.channels[0].indices.size();
  for (auto _ : state) {
    Result<TargetSet> r = thresholdDeltas(c.set, opt);
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * entries));
  state.counters["targets"] = static_cast<double>(c.set.targets.size());
}
BENCHMARK(BM_Threshold)->Unit(benchmark::kMillisecond);

void BM_Quantize(benchmark::State& state) {
  if (!ready(state)) return;
  const Corpus& c = corpus();
  ThresholdOptions topt;
  topt.position = 1e-4;
  Result<TargetSet> thr = thresholdDeltas(c.set, topt);
  if (!thr) {
    state.SkipWithError("threshold failed");
    return;
  }
  QuantizeOptions opt;
  opt.max_error = 1e-3;
  size_t entries = 0;
  for (const Target& t : thr->targets) entries += t.channels[0].indices.size();
  for (auto _ : state) {
    Result<TargetSet> r = quantizeDeltas(*thr, opt);
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * entries));
  state.counters["targets"] = static_cast<double>(thr->targets.size());
}
BENCHMARK(BM_Quantize)->Unit(benchmark::kMillisecond);

void BM_PredictionGraph(benchmark::State& state) {
  if (!ready(state)) return;
  const Corpus& c = corpus();
  for (auto _ : state) {
    Result<PredictionGraph> g = buildPredictionGraph(c.base);
    benchmark::DoNotOptimize(g);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * c.base.vertexCount());
}
BENCHMARK(BM_PredictionGraph)->Unit(benchmark::kMillisecond);

// A mirror-symmetric strip of triangles (x -> -x) plus state.range(0) vertices scattered within
// 1e-6 of a point of the mirror plane (unused vertices welded by a float transform, say): every
// one of them is within the mirror tolerance of all the others.
Mesh clusterMesh(uint32_t cluster) {
  Mesh m;
  uint32_t state = 12345;
  auto next = [&state] {
    state = state * 1664525u + 1013904223u;
    return float(state >> 8) / float(1u << 24) - 0.5f;
  };
  for (int y = 0; y <= 100; ++y)
    for (int x = -2; x <= 2; ++x) {
      m.positions.push_back(float(x));
      m.positions.push_back(float(y));
      m.positions.push_back(0.0f);
    }
  for (uint32_t y = 0; y < 100; ++y)
    for (uint32_t x = 0; x < 4; ++x) {
      const uint32_t a = y * 5 + x;
      for (uint32_t v : {a, a + 1, a + 5, a + 1, a + 6, a + 5}) m.face_indices.push_back(v);
      m.face_sizes.push_back(3);
      m.face_sizes.push_back(3);
    }
  for (uint32_t i = 0; i < cluster; ++i) {
    m.positions.push_back(2e-6f * next());
    m.positions.push_back(50.0f + 2e-6f * next());
    m.positions.push_back(1.0f + 2e-6f * next());
  }
  return m;
}

void BM_PredictionGraphCluster(benchmark::State& state) {
  const Mesh m = clusterMesh(uint32_t(state.range(0)));
  for (auto _ : state) {
    Result<PredictionGraph> g = buildPredictionGraph(m);
    benchmark::DoNotOptimize(g);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * m.vertexCount());
}
BENCHMARK(BM_PredictionGraphCluster)->Arg(2000)->Arg(20000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
