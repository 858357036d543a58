#include "morphpack/scale_fit.h"

#include "morphpack/runtime.h"

#include <algorithm>
#include <cmath>

namespace morphpack {

namespace {

int32_t toFixed(double sxy, double sxx) {
  const double s = sxx > 0 ? sxy / sxx : 0;
  const double f = std::nearbyint(s * (1 << rt::kScaleBits));
  return int32_t(std::max<double>(-rt::kMaxScale, std::min<double>(rt::kMaxScale, f)));
}

}  // namespace

int32_t ScaleFit::fixedScale() const {
  double sxy = 0, sxx = 0;
  for (size_t i = 0; i < x_.size(); ++i) {
    sxy += x_[i] * y_[i];
    sxx += x_[i] * x_[i];
  }
  int32_t scale = toFixed(sxy, sxx);
  // The reweighting rounds read every stride-th pair, at most kRoundPairs of them.
  const size_t stride = x_.size() > kRoundPairs ? (x_.size() + kRoundPairs - 1) / kRoundPairs : 1;
  for (int round = 0; round < kRounds; ++round) {
    const double a = double(scale) / (1 << rt::kScaleBits);
    sxy = sxx = 0;
    for (size_t i = 0; i < x_.size(); i += stride) {
      const double r = std::fabs(y_[i] - a * x_[i]);
      const double w = 1 / ((3 + r) * std::max(r, 0.5));
      sxy += w * x_[i] * y_[i];
      sxx += w * x_[i] * x_[i];
    }
    const int32_t next = toFixed(sxy, sxx);
    if (next == scale) break;  // a fixed point: every further round gives it again
    scale = next;
  }
  return scale;
}

}  // namespace morphpack
