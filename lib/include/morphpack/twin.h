// morphpack: the left/right twin of a target, by name, which the packed encoder predicts a
// target from and the graph rate choice of the quantizer aims at.
#pragma once

#include <string>

namespace morphpack {

/// The name of a target's mirror twin ("smile_L" <-> "smile_R", "browLeft" <-> "browRight";
/// also `_l`/`_r`, `left`/`right`, `_Left`/`_Right`; the marker last or, for the `_` forms,
/// before a '.'), or "" when the name has no side marker.
std::string twinTargetName(const std::string& name);

}  // namespace morphpack
