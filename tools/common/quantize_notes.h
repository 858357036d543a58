// morphpack: what morph-quantize and morph-build share of the quantizer: the --step-rule flag,
// and what the graph rate choice of quantizeDeltas decided (QuantizeReport) as --verbose notes.
#pragma once

#include <string>

#include "morphpack/quantize.h"
#include "tool.h"

namespace morphpack {

/// Adds --step-rule (auto, the default; largest; guaranteed) to `app`; `rule` receives the name.
void addStepRuleOption(CLI::App& app, std::string* rule);
/// The StepRule of a name that addStepRuleOption accepts.
StepRule stepRuleNamed(const std::string& rule);

/// Notes (Tool::note) which aim the rate choice kept and, for --lattice auto, which lattice:
/// nothing when the report is empty (no graph rate choice ran).
void noteQuantizeChoice(const Tool& tool, const QuantizeReport& report);

}  // namespace morphpack
