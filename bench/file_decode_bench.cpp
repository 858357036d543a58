// file_decode_bench: how fast the runtime decodes given packed target files (Google Benchmark,
// one core): rt::TargetFile::decodeTargets of every position channel of base 0, and
// rt::TargetFile::accumulate of all of them at weight 1, per file, then a table of the times
// relative to the first file's.
//
//   file_decode_bench [benchmark flags] FILE.mtp...
//
// For comparing encodings of the same targets side by side in one run, e.g. a format 8.0 file
// and the 7.0 file of `morph-pack --no-two-references` (docs/runtime.md, "Speed"). Files whose
// graphs are derived from the base mesh (format 5.0 and later with --graph faces) are refused:
// pack them with the graph stored.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "min_reporter.h"
#include "morphpack/formats/file_io.h"
#include "morphpack/runtime.h"

using namespace morphpack;

namespace {

struct File {
  std::string path;
  std::vector<uint8_t> bytes;
  rt::TargetFile file;
  std::vector<uint64_t> scratch;
  size_t targets = 0;
};
std::vector<File> files;

void decodeTargets(benchmark::State& state, const File* f) {
  rt::SparseTargets st;
  std::string error;
  for (auto _ : state) {
    if (!f->file.decodeTargets(0, rt::kPosition, &st, const_cast<uint64_t*>(f->scratch.data()), f->scratch.size() * 8,
                               &error))
      state.SkipWithError(error.c_str());
    benchmark::DoNotOptimize(st.values.data());
  }
}

void accumulate(benchmark::State& state, const File* f) {
  std::vector<float> weights(f->file.targetCount(), 1.0f);
  std::vector<float> out(size_t(f->file.base(0).vertex_count) * 3);
  std::string error;
  for (auto _ : state) {
    std::fill(out.begin(), out.end(), 0.0f);
    if (!f->file.accumulate(0, rt::kPosition, weights.data(), out.data(), const_cast<uint64_t*>(f->scratch.data()),
                            f->scratch.size() * 8, &error))
      state.SkipWithError(error.c_str());
    benchmark::DoNotOptimize(out.data());
  }
}

// Prints, after the runs, each benchmark's minimum CPU time and its ratio to the first file's
// (decodeTargets to decodeTargets, accumulate to accumulate).
class RatioReporter : public MinTimeReporter {
 public:
  void Finalize() override {
    ConsoleReporter::Finalize();
    const auto& min_ms = minTimes();
    std::printf("\none core, CPU time (min over the repetitions), against the first file:\n");
    for (size_t i = 0; i < min_ms.size(); ++i)
      std::printf("  %-48s %9.3f ms  %6.2f x\n", min_ms[i].first.c_str(), min_ms[i].second,
                  min_ms[i].second / min_ms[i % 2].second);
  }
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (argc < 2) {
    std::fprintf(stderr, "file_decode_bench: usage: file_decode_bench [benchmark flags] FILE.mtp...\n");
    return 1;
  }
  files.resize(size_t(argc - 1));
  for (int i = 1; i < argc; ++i) {
    File& f = files[size_t(i - 1)];
    f.path = argv[i];
    Result<std::vector<uint8_t>> bytes = readInput(f.path);
    if (!bytes) {
      std::fprintf(stderr, "file_decode_bench: error: '%s': %s\n", f.path.c_str(), bytes.status().message().c_str());
      return 2;
    }
    f.bytes = std::move(*bytes);
    std::string error;
    if (!f.file.open(f.bytes.data(), f.bytes.size(), &error)) {
      std::fprintf(stderr, "file_decode_bench: error: '%s': %s\n", f.path.c_str(), error.c_str());
      return 3;
    }
    if (f.file.baseCount() == 0 || f.file.needsBaseMesh(0)) {
      std::fprintf(stderr, "file_decode_bench: error: '%s': no base, or its graph is derived from the base mesh\n",
                   f.path.c_str());
      return 3;
    }
    f.scratch.assign((f.file.scratchBytes() + 7) / 8, 0);
    std::printf("%s: format %u.0, %zu bytes, %zu targets\n", f.path.c_str(), f.file.versionMajor(), f.bytes.size(),
                f.file.targetCount());
  }
  auto min = [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); };
  for (const File& f : files) {
    const std::string tag = " " + f.path.substr(f.path.find_last_of('/') + 1);
    benchmark::RegisterBenchmark(("decodeTargets" + tag).c_str(), decodeTargets, &f)
        ->Unit(benchmark::kMillisecond)
        ->Repetitions(5)
        ->ComputeStatistics("min", min)
        ->ReportAggregatesOnly(true);
    benchmark::RegisterBenchmark(("accumulate" + tag).c_str(), accumulate, &f)
        ->Unit(benchmark::kMillisecond)
        ->Repetitions(5)
        ->ComputeStatistics("min", min)
        ->ReportAggregatesOnly(true);
  }
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
