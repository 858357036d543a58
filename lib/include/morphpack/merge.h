// morphpack: merge target sets of the same bases (the first step of morph-pack).
#pragma once

#include <cstddef>
#include <vector>

#include "morphpack/status.h"
#include "morphpack/target_set.h"

namespace morphpack {

/// Which inputs a failed merge is about (indices into its `sets`).
struct MergeFailure {
  size_t input = 0;  ///< the set at fault
  size_t other = 0;  ///< the set it disagrees with: the first, or the one that has its target's name
};

/// Concatenates the targets of `sets`, which must all have the same bases (same geometry, in
/// the same order). Target names must be unique per base across all sets. On failure, the
/// message is about one set (`failure->input`, when not null) and names the other as "the first
/// input" or "an earlier input" (`failure->other`), so the caller can name both files.
Result<TargetSet> mergeTargetSets(const std::vector<TargetSet>& sets, MergeFailure* failure = nullptr);

}  // namespace morphpack
