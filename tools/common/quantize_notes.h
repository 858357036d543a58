// morphpack: what morph-quantize and morph-build share of the quantizer: the --step-rule and
// --no-data-grid flags, and what the graph rate choice of quantizeDeltas decided
// (QuantizeReport) as --verbose notes.
#pragma once

#include <string>

#include "morphpack/quantize.h"
#include "tool.h"

namespace morphpack {

/// Adds --step-rule (auto, the default; largest; guaranteed) to `app`; `rule` receives the name.
void addStepRuleOption(CLI::App& app, std::string* rule);
/// Adds --no-data-grid (QuantizeOptions::data_grid cleared) to `app`.
void addDataGridOption(CLI::App& app, bool* no_data_grid);
/// The StepRule of a name that addStepRuleOption accepts.
StepRule stepRuleNamed(const std::string& rule);

/// Notes (Tool::note) which aim the rate choice kept and, for --lattice auto, which lattice:
/// nothing when the report is empty (no graph rate choice ran).
void noteQuantizeChoice(const Tool& tool, const QuantizeReport& report);

}  // namespace morphpack
