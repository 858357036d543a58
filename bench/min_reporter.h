// Benchmarks: console output plus each benchmark's minimum CPU time over its repetitions (the
// "min" statistic the benchmarks register), kept in the order they ran for a closing table.
#pragma once

#include <benchmark/benchmark.h>

#include <string>
#include <utility>
#include <vector>

namespace morphpack {

class MinTimeReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs)
      if (r.run_type == Run::RT_Aggregate && r.aggregate_name == "min")
        min_ms_.emplace_back(r.run_name.function_name, r.GetAdjustedCPUTime());  // in the benchmark's unit
  }

 protected:
  /// (benchmark name, minimum CPU time), in the order they ran.
  const std::vector<std::pair<std::string, double>>& minTimes() const { return min_ms_; }

 private:
  std::vector<std::pair<std::string, double>> min_ms_;
};

}  // namespace morphpack
