#include "core/calib/dof_rms.h"

#include <gtest/gtest.h>

namespace procamsim {
namespace {

TEST(DofRmsTest, DividesByTheDegreesOfFreedomLeft) {
  // 100 points (200 residuals), 100 parameters: half the freedom is left.
  EXPECT_DOUBLE_EQ(DofCorrectedRms(1.0, 100, 100), std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(DofCorrectedRms(0.5, 30, 0), 0.5);
  EXPECT_TRUE(std::isnan(DofCorrectedRms(1.0, 10, 20)));
}

}  // namespace
}  // namespace procamsim
