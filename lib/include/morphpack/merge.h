// morphpack: merge target sets of the same bases (the first step of morph-pack).
#pragma once

#include <vector>

#include "morphpack/status.h"
#include "morphpack/target_set.h"

namespace morphpack {

/// Concatenates the targets of `sets`, which must all have the same bases (same geometry, in
/// the same order). Target names must be unique per base across all sets.
Result<TargetSet> mergeTargetSets(const std::vector<TargetSet>& sets);

}  // namespace morphpack
