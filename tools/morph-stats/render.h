// morph-stats: rendering of the statistics as a text table, JSON (morphpack-stats/1) or CSV.
#pragma once

#include <algorithm>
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

// An aligned table: text columns left-aligned, number columns right-aligned.
class Table {
 public:
  Table() = default;
  Table(std::vector<std::string> header, std::string numeric) : numeric_(std::move(numeric)) {
    rows_.push_back(std::move(header));
  }
  void add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
  std::string str(const std::string& indent) const {
    std::vector<size_t> w(rows_[0].size(), 0);
    for (const auto& r : rows_)
      for (size_t i = 0; i < r.size(); ++i) w[i] = std::max(w[i], r[i].size());
    std::string out;
    for (const auto& r : rows_) {
      std::string line = indent;
      for (size_t i = 0; i < r.size(); ++i) {
        if (i) line += "  ";
        std::string pad(w[i] - r[i].size(), ' ');
        line += numeric(i) ? pad + r[i] : r[i] + (i + 1 < r.size() ? pad : "");
      }
      while (!line.empty() && line.back() == ' ') line.pop_back();
      out += line + "\n";
    }
    return out;
  }

  /// The header row, then the data rows.
  const std::vector<std::vector<std::string>>& rows() const { return rows_; }
  /// Whether column `i` holds numbers (right-aligned).
  bool numeric(size_t i) const { return i < numeric_.size() && numeric_[i] == 'n'; }

 private:
  std::string numeric_;
  std::vector<std::vector<std::string>> rows_;
};

/// The tables of the report, shared by the text and HTML renderers (same rows, same order).
struct ReportTables {
  Table parts;                 ///< where the bytes go
  Table baselines;             ///< size baselines and ratios
  Table sizes;                 ///< per target and channel
  std::optional<Table> errors; ///< with --reference
  std::optional<Table> blends; ///< with --reference and blend samples
};
ReportTables buildTables(const StatsView& view);
/// "file 'P': N bytes, format 1.0, ..." (the first line of the text report).
std::string fileSummary(const StatsView& view);
std::string errorsTitle(const StatsView& view);
std::string blendsTitle(const StatsView& view);
/// The gate summary line and one line per failure; empty when no gate was requested.
std::vector<std::string> gateLines(const StatsView& view);

std::string renderText(const StatsView& view);
std::string renderJson(const StatsView& view);
std::string renderCsv(const StatsView& view);

}  // namespace morphpack
