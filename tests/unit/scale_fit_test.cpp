// ScaleFit: the scale fit of the packer's and the rate choice's scaled predictors.
#include "morphpack/scale_fit.h"

#include <gtest/gtest.h>

#include "morphpack/runtime.h"

namespace morphpack {
namespace {

TEST(ScaleFit, ExactPairsGiveTheirScale) {
  ScaleFit f;
  for (int i = -50; i <= 50; ++i) f.add(i, 1.5 * i);
  EXPECT_EQ(f.fixedScale(), 6144);  // 1.5 in 1/4096
}

TEST(ScaleFit, FewLargeResidualsDoNotPullTheScale) {
  // 200 pairs on y = 2x, residuals of at most 1, and 4 pairs far off the line. Least squares
  // lands near 2.9; the reweighted fit stays at 2 within 1/4096 steps of the small residuals.
  ScaleFit f;
  double sxy = 0, sxx = 0;
  for (int i = 0; i < 200; ++i) {
    const double x = (i % 40) - 20, y = 2 * x + ((i * 7) % 3) - 1;
    f.add(x, y);
    sxy += x * y;
    sxx += x * x;
  }
  for (double x : {10.0, -12.0, 15.0, -9.0}) {
    f.add(x, 40 * x);
    sxy += x * 40 * x;
    sxx += x * x;
  }
  const double least_squares = sxy / sxx;
  EXPECT_GT(least_squares, 2.5);
  const int32_t s = f.fixedScale();
  EXPECT_NEAR(double(s) / 4096, 2.0, 0.02) << "least squares " << least_squares;
}

TEST(ScaleFit, ManyPairsAreReweightedFromEveryNthPair) {
  // 20,000 pairs (more than kRoundPairs) on y = -0.75x with small residuals, 1% of them far off:
  // the rounds read every 5th pair and still find the bulk's scale.
  ScaleFit f;
  double sxy = 0, sxx = 0;
  for (int i = 0; i < 20000; ++i) {
    const double x = (i % 200) - 100;
    const double y = (i % 100 == 7) ? 30 * x : -0.75 * x + ((i * 13) % 5 - 2) * 0.25;
    f.add(x, y);
    sxy += x * y;
    sxx += x * x;
  }
  ASSERT_GT(20000u, ScaleFit::kRoundPairs);
  EXPECT_GT(sxy / sxx, -0.5);  // least squares, pulled by the 1%
  EXPECT_NEAR(double(f.fixedScale()) / 4096, -0.75, 0.01);
}

TEST(ScaleFit, ClampsToTheFormatsRangeAndGivesZeroWithoutSignal) {
  ScaleFit big;
  for (int i = 1; i <= 10; ++i) big.add(i, 100.0 * i);
  EXPECT_EQ(big.fixedScale(), rt::kMaxScale);
  ScaleFit neg;
  for (int i = 1; i <= 10; ++i) neg.add(i, -100.0 * i);
  EXPECT_EQ(neg.fixedScale(), -rt::kMaxScale);
  ScaleFit none;
  EXPECT_EQ(none.fixedScale(), 0);
  for (int i = 0; i < 5; ++i) none.add(0, i);
  EXPECT_EQ(none.fixedScale(), 0);
}

TEST(ScaleFit, ClearForgetsThePairs) {
  ScaleFit f;
  for (int i = 1; i <= 10; ++i) f.add(i, 3.0 * i);
  f.clear();
  for (int i = 1; i <= 10; ++i) f.add(i, -1.0 * i);
  EXPECT_EQ(f.fixedScale(), -4096);
}

}  // namespace
}  // namespace morphpack
