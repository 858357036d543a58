// morphpack: the fit of a predictor's scale (y ~ a * x per component), which the packed
// encoder and the graph rate choice of the quantizer both use.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace morphpack {

/// Pairs (x, y) of one component, and the scale a of y ~ a * x that they fit.
///
/// Least squares is pulled towards the few pairs with large residuals, while the coder pays
/// about log2 of each residual. So the least-squares scale is refitted kRounds times, each pair
/// weighted by 1 / ((3 + |r|) * max(|r|, 1/2)), r = y - a * x under the previous round's scale:
/// iteratively reweighted least squares of that cost (stopping early where a round gives the
/// scale it started from, which every further round would give again). The rounds read at most
/// kRoundPairs pairs, every n-th one in the order added, since the scale only has 1/4096 steps.
/// Deterministic: the sums run in the order the pairs were added.
class ScaleFit {
 public:
  static constexpr int kRounds = 8;
  static constexpr size_t kRoundPairs = 4096;

  void clear() {
    x_.clear();
    y_.clear();
  }
  void add(double x, double y) {
    if (x == 0) return;  // adds nothing to any round's sums
    x_.push_back(x);
    y_.push_back(y);
  }
  /// The fitted scale in the format's fixed point (1/4096), clamped to +-rt::kMaxScale; 0
  /// without pairs of x != 0.
  int32_t fixedScale() const;

 private:
  std::vector<double> x_, y_;
};

/// Triples (x1, x2, y) of one component, and the scales (a, b) of y ~ a * x1 + b * x2 that they
/// fit (predictor 8: the residuals of two references): least squares in two unknowns, then the
/// rounds of ScaleFit with the same weights and the same cap on the pairs they read. Where the
/// two terms are nearly collinear, the fit of x1 alone (b = 0). Deterministic as ScaleFit.
class TwoScaleFit {
 public:
  void clear() {
    x1_.clear();
    x2_.clear();
    y_.clear();
  }
  void add(double x1, double x2, double y) {
    if (x1 == 0 && x2 == 0) return;
    x1_.push_back(x1);
    x2_.push_back(x2);
    y_.push_back(y);
  }
  /// The fitted scales in the format's fixed point, each clamped to +-rt::kMaxScale.
  void fixedScales(int32_t* a, int32_t* b) const;

 private:
  std::vector<double> x1_, x2_, y_;
};

}  // namespace morphpack
