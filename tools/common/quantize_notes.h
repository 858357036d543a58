// morphpack: what the graph rate choice of quantizeDeltas decided (QuantizeReport), as the
// --verbose notes of morph-quantize and morph-build.
#pragma once

#include "morphpack/quantize.h"
#include "tool.h"

namespace morphpack {

/// Notes (Tool::note) which aim the rate choice kept and, for --lattice auto, which lattice:
/// nothing when the report is empty (no graph rate choice ran).
void noteQuantizeChoice(const Tool& tool, const QuantizeReport& report);

}  // namespace morphpack
