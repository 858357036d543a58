#include "quantize_notes.h"

#include <string>

namespace morphpack {

void addStepRuleOption(CLI::App& app, std::string* rule) {
  *rule = "auto";
  app.add_option("--step-rule", *rule,
                 "Step of --max-error channels: 'largest' (per channel the largest step a search "
                 "finds within the bound), 'guaranteed' (the step that bounds every entry's rounding, "
                 "the same for every channel of a bound and lattice), or 'auto' (with --base and "
                 "--rounding rate: both, the set that packs smaller kept; otherwise 'largest')")
      ->check(CLI::IsMember({"auto", "largest", "guaranteed"}))
      ->capture_default_str();
}

void addDataGridOption(CLI::App& app, bool* no_data_grid) {
  app.add_flag("--no-data-grid", *no_data_grid,
               "Keep each bounded channel at its bound's step even where its deltas all lie on a grid "
               "coarser than the bound (by default such a channel takes that grid's step, exact, where "
               "it packs smaller)");
}

StepRule stepRuleNamed(const std::string& rule) {
  return rule == "largest" ? StepRule::kLargest : rule == "guaranteed" ? StepRule::kGuaranteed : StepRule::kAuto;
}

void noteQuantizeChoice(const Tool& tool, const QuantizeReport& report) {
  const std::string aimed = std::to_string(report.graph_aimed_bytes), previous = std::to_string(report.previous_bytes);
  if (report.graph_aimed_bytes > 0 && report.previous_bytes == 0)
    tool.note("aimed at the prediction graph: " + aimed + " packed bytes (graph included), at most 7/8 of the " +
              std::to_string(report.aimed_without_graph_bytes) + " estimated without it");
  else if (report.graph_aimed_bytes > 0)
    tool.note(report.graph_aimed ? "aimed at the prediction graph: " + aimed + " packed bytes (graph included) against " +
                                       previous + " aimed at the previous entry (without the graph)"
                                 : "aimed at the previous entry: " + previous + " packed bytes (without the graph) against " +
                                       aimed + " aimed at the prediction graph (graph included)");
  if (report.all_cubic)
    tool.note("--lattice auto: every channel took the cubic lattice, so the set was not quantized again on it");
  if (report.auto_bytes > 0)
    tool.note(report.cubic_kept ? "--lattice auto: the cubic lattice for every channel, " +
                                      std::to_string(report.cubic_bytes) + " packed bytes against " +
                                      std::to_string(report.auto_bytes) + " with each channel's lattice chosen"
                                : "--lattice auto: each channel's lattice chosen, " + std::to_string(report.auto_bytes) +
                                      " packed bytes against " + std::to_string(report.cubic_bytes) +
                                      " with the cubic lattice for every channel");
  if (report.same_steps)
    tool.note("--step-rule auto: no channel's step search went beyond the guaranteed step, so the set was not "
              "quantized again at the guaranteed steps");
  if (report.largest_bytes > 0)
    tool.note(report.guaranteed_kept ? "--step-rule auto: the guaranteed step for every channel, " +
                                           std::to_string(report.guaranteed_bytes) + " packed bytes against " +
                                           std::to_string(report.largest_bytes) + " at each channel's largest step"
                                     : "--step-rule auto: each channel's largest step, " +
                                           std::to_string(report.largest_bytes) + " packed bytes against " +
                                           std::to_string(report.guaranteed_bytes) + " at the guaranteed steps");
  if (report.grid_bytes > 0)
    tool.note(report.grid_kept ? "data grid: " + std::to_string(report.grid_bytes) + " packed bytes against " +
                                     std::to_string(report.no_grid_bytes) + " without it (--no-data-grid)"
                               : "data grid left out: " + std::to_string(report.no_grid_bytes) +
                                     " packed bytes without it against " + std::to_string(report.grid_bytes) +
                                     " with it");
  if (report.every_grid_bytes > 0)
    tool.note(report.every_grid_kept
                  ? "data grid: every channel on its grid, " + std::to_string(report.every_grid_bytes) +
                        " packed bytes against " + std::to_string(report.weighed_grid_bytes) +
                        " for the set chosen above (some grids left out)"
                  : "data grid: the set chosen above (some grids left out), " +
                        std::to_string(report.weighed_grid_bytes) + " packed bytes against " +
                        std::to_string(report.every_grid_bytes) + " with every channel on its grid");
  if (report.rate_bytes > 0)
    tool.note(report.nearest_kept ? "--rounding rate: the nearest integers, " + std::to_string(report.nearest_bytes) +
                                        " packed bytes against " + std::to_string(report.rate_bytes) +
                                        " for the rate choice"
                                  : "--rounding rate: " + std::to_string(report.rate_bytes) + " packed bytes against " +
                                        std::to_string(report.nearest_bytes) + " with the nearest integers");
}

}  // namespace morphpack
