// Test helper shared by the quantizer tests: the measured error of a quantized channel.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "morphpack/target_set.h"

namespace morphpack {

/// The largest Euclidean distance between the reconstructed deltas of `q` and those of `in`
/// (both densified; a vertex missing from either side counts as 0).
inline double measuredError(const Channel& in, const Channel& q, uint32_t vertices) {
  std::vector<float> a = denseDeltas(in, vertices), b = denseDeltas(q, vertices);
  double worst = 0;
  for (uint32_t v = 0; v < vertices; ++v) {
    double e2 = 0;
    for (uint32_t k = 0; k < in.components; ++k) {
      double d = double(a[v * in.components + k]) - double(b[v * in.components + k]);
      e2 += d * d;
    }
    worst = std::fmax(worst, std::sqrt(e2));
  }
  return worst;
}

}  // namespace morphpack
