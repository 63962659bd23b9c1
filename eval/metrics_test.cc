#include "eval/metrics.h"

#include <gtest/gtest.h>

namespace procamsim {
namespace {

TEST(MetricsTest, Tags) {
  EXPECT_EQ(LengthTag(1), "1m");
  EXPECT_EQ(LengthTag(3.0), "3m");
  EXPECT_EQ(LengthTag(0.7), "0p70m");
  EXPECT_EQ(LengthTag(1.25), "1p25m");
  EXPECT_EQ(ValueTag(10, "mm"), "10mm");
  EXPECT_EQ(ValueTag(2.5, "deg"), "2p50deg");
  // As many decimals as the value needs, so 1.004 m and 1 m never share a name.
  EXPECT_EQ(LengthTag(1.004), "1p004m");
  EXPECT_EQ(LengthTag(0.12345), "0p12345m");
  // Huge values still make a short, valid name.
  EXPECT_EQ(ValueTag(1e308, "mm"), "1p000eP308mm");
  EXPECT_EQ(ValueTag(-2.5, "deg"), "m2p50deg");
}

}  // namespace
}  // namespace procamsim
