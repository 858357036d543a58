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

namespace {

// The solution of [s11 s12; s12 s22] (a, b) = (s1y, s2y) in fixed point; b = 0 (a from s11
// alone) where the system is singular or nearly so.
void solveTwo(double s11, double s12, double s22, double s1y, double s2y, int32_t* a, int32_t* b) {
  const double det = s11 * s22 - s12 * s12;
  if (!(det > 1e-9 * s11 * s22) || s11 <= 0 || s22 <= 0) {
    *a = toFixed(s1y, s11);
    *b = 0;
    return;
  }
  *a = toFixed((s1y * s22 - s2y * s12) / det, 1);
  *b = toFixed((s2y * s11 - s1y * s12) / det, 1);
}

}  // namespace

void TwoScaleFit::fixedScales(int32_t* a, int32_t* b) const {
  double s11 = 0, s12 = 0, s22 = 0, s1y = 0, s2y = 0;
  for (size_t i = 0; i < y_.size(); ++i) {
    s11 += x1_[i] * x1_[i];
    s12 += x1_[i] * x2_[i];
    s22 += x2_[i] * x2_[i];
    s1y += x1_[i] * y_[i];
    s2y += x2_[i] * y_[i];
  }
  solveTwo(s11, s12, s22, s1y, s2y, a, b);
  const size_t stride = y_.size() > ScaleFit::kRoundPairs ? (y_.size() + ScaleFit::kRoundPairs - 1) / ScaleFit::kRoundPairs : 1;
  for (int round = 0; round < ScaleFit::kRounds; ++round) {
    const double fa = double(*a) / (1 << rt::kScaleBits), fb = double(*b) / (1 << rt::kScaleBits);
    s11 = s12 = s22 = s1y = s2y = 0;
    for (size_t i = 0; i < y_.size(); i += stride) {
      const double r = std::fabs(y_[i] - fa * x1_[i] - fb * x2_[i]);
      const double w = 1 / ((3 + r) * std::max(r, 0.5));
      s11 += w * x1_[i] * x1_[i];
      s12 += w * x1_[i] * x2_[i];
      s22 += w * x2_[i] * x2_[i];
      s1y += w * x1_[i] * y_[i];
      s2y += w * x2_[i] * y_[i];
    }
    int32_t na, nb;
    solveTwo(s11, s12, s22, s1y, s2y, &na, &nb);
    if (na == *a && nb == *b) break;
    *a = na;
    *b = nb;
  }
}

}  // namespace morphpack
