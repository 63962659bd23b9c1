#include "core/util/random.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

namespace procamsim {
namespace {

TEST(Hash128Test, LengthsAndOrderAreHashed) {
  EXPECT_NE(Hash128().Add("ab").Add("c").Hex(), Hash128().Add("a").Add("bc").Hex());
  EXPECT_NE(Hash128().Add("ab").Hex(), Hash128().Add("ba").Hex());
  EXPECT_NE(Hash128().Add(std::string("\0", 1)).Hex(), Hash128().Add("").Hex());
  EXPECT_EQ(Hash128().Add("procamsim").Add(7).Hex(), Hash128().Add("procamsim").Add(7).Hex());
  EXPECT_EQ(Hash128().Hex().size(), 32u);
}

TEST(RandomTest, StreamsDifferByEveryComponent) {
  const uint64_t k = StreamKey(7, 3, "depth_noise");
  EXPECT_EQ(k, StreamKey(7, 3, "depth_noise"));
  EXPECT_NE(k, StreamKey(8, 3, "depth_noise"));
  EXPECT_NE(k, StreamKey(7, 4, "depth_noise"));
  EXPECT_NE(k, StreamKey(7, 3, "lateral_noise"));
}

TEST(RandomTest, InverseNormalCdfMatchesKnownQuantiles) {
  EXPECT_NEAR(InverseNormalCdf(0.5), 0.0, 1e-14);
  EXPECT_NEAR(InverseNormalCdf(0.975), 1.959963984540054, 1e-12);
  EXPECT_NEAR(InverseNormalCdf(0.001), -3.090232306167813, 1e-12);
  EXPECT_NEAR(InverseNormalCdf(1e-10), -6.361340902404056, 1e-9);
}

TEST(RandomTest, TabulatedNormalHasUnitMomentsAndGaussianTails) {
  const uint64_t key = StreamKey(1, 0, "test");
  const int n = 2000000;
  double s = 0, s2 = 0, s4 = 0;
  int beyond2 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = NormalAt(key, i);
    s += x;
    s2 += x * x;
    s4 += x * x * x * x;
    beyond2 += std::abs(x) > 2;
  }
  const double mean = s / n, var = s2 / n - mean * mean;
  EXPECT_NEAR(mean, 0, 3e-3);
  EXPECT_NEAR(var, 1, 4e-3);
  EXPECT_NEAR(s4 / n, 3.0, 0.05);                    // kurtosis of a Gaussian
  EXPECT_NEAR(double(beyond2) / n, 0.0455, 0.0015);  // P(|x| > 2)
}

TEST(RandomTest, ThreeNormalsPerDrawAreUnitAndUncorrelated) {
  const uint64_t key = StreamKey(5, 0, "three");
  const int n = 1000000;
  double s[3] = {0, 0, 0}, s2[3] = {0, 0, 0}, cross01 = 0, cross12 = 0;
  for (int i = 0; i < n; ++i) {
    float x[3];
    ThreeNormalsFromBits(BitsAt(key, i), &x[0], &x[1], &x[2]);
    for (int j = 0; j < 3; ++j) s[j] += x[j], s2[j] += double(x[j]) * x[j];
    cross01 += double(x[0]) * x[1];
    cross12 += double(x[1]) * x[2];
  }
  for (int j = 0; j < 3; ++j) {
    EXPECT_NEAR(s[j] / n, 0, 4e-3);
    EXPECT_NEAR(s2[j] / n, 1, 5e-3);
  }
  EXPECT_NEAR(cross01 / n, 0, 4e-3);
  EXPECT_NEAR(cross12 / n, 0, 4e-3);
}

TEST(RandomTest, SequentialUniformInRangeAndNormalMoments) {
  Rng rng(StreamKey(2, 0, "seq"));
  double s = 0, s2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double u = rng.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    const double x = rng.Normal(2.0, 0.5);
    s += x;
    s2 += x * x;
  }
  EXPECT_NEAR(s / n, 2.0, 0.01);
  EXPECT_NEAR(std::sqrt(s2 / n - (s / n) * (s / n)), 0.5, 0.005);
}

}  // namespace
}  // namespace procamsim
