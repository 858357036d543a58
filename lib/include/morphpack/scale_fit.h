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

}  // namespace morphpack
