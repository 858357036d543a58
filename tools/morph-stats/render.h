// morph-stats: rendering of the statistics as a text table, JSON (morphpack-stats/1) or CSV.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "morphpack/stats.h"
#include "morphpack/target_set.h"

namespace morphpack {

/// How rows of the text and CSV tables are ordered.
enum class SortOrder { kFile, kName, kError, kSize };

/// Everything the renderers print. Pointers are non-owning; `errors` may be null.
struct StatsView {
  std::string path;                 ///< the file as named on the command line
  uint16_t version_major = 0;
  uint16_t version_minor = 0;
  const TargetSet* set = nullptr;
  const SizeReport* sizes = nullptr;
  const ErrorReport* errors = nullptr;
  std::string reference_path;
  uint64_t reference_size = 0;
  std::vector<std::pair<std::string, uint64_t>> inputs;  ///< --input files and their sizes
  uint32_t samples = 0;
  uint64_t seed = 0;
  SortOrder sort = SortOrder::kFile;
  GateOptions gate;
  bool gate_requested = false;
  std::vector<GateFailure> failures;
};

std::string renderText(const StatsView& view);
std::string renderJson(const StatsView& view);
std::string renderCsv(const StatsView& view);

}  // namespace morphpack
