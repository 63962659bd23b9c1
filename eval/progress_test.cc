#include "eval/progress.h"

#include <gtest/gtest.h>

namespace procamsim {
namespace {

TEST(ProgressTest, PrintsCountsAndEtaWhenEnabledAndNothingWhenNot) {
  testing::internal::CaptureStderr();
  {
    Progress p("work", 3, true);
    p.Step();
    p.Step();
    p.Step();  // the last step always prints
  }
  const std::string on = testing::internal::GetCapturedStderr();
  EXPECT_NE(on.find("work: 3/3"), std::string::npos) << on;
  EXPECT_NE(on.find("ETA"), std::string::npos);
  testing::internal::CaptureStderr();
  {
    Progress p("quiet", 3, false);
    p.Step(3);
  }
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

}  // namespace
}  // namespace procamsim
