#include "quantize_notes.h"

#include <string>

namespace morphpack {

void noteQuantizeChoice(const Tool& tool, const QuantizeReport& report) {
  const std::string aimed = std::to_string(report.graph_aimed_bytes), previous = std::to_string(report.previous_bytes);
  if (report.graph_aimed_bytes > 0 && report.previous_bytes == 0)
    tool.note("aimed at the prediction graph: " + aimed + " packed bytes (graph included), at most 7/8 of the " +
              std::to_string(report.aimed_without_graph_bytes) + " estimated for 1.0");
  else if (report.graph_aimed_bytes > 0)
    tool.note(report.graph_aimed ? "aimed at the prediction graph: " + aimed + " packed bytes (graph included) against " +
                                       previous + " aimed at the previous entry (1.0)"
                                 : "aimed at the previous entry: " + previous + " packed bytes (format 1.0) against " +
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
}

}  // namespace morphpack
