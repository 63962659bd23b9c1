#include "core/hand/pinch_click.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/util/testing.h"

namespace procamsim {
namespace {

// An open hand in camera pixels: palm width d(5,17) = 40 px, index tip at `tip`, the thumb tip
// `gap` pixels to its left.
HandLandmarks Hand(cv::Point2f tip, double gap) {
  HandLandmarks h;
  for (auto& p : h.px) p = tip + cv::Point2f(0, 60);
  h.px[5] = tip + cv::Point2f(-20, 40);
  h.px[17] = tip + cv::Point2f(20, 40);
  h.px[8] = tip;
  h.px[4] = tip - cv::Point2f(float(gap), 0);
  h.score = 0.9;
  return h;
}

const cv::Matx33d kScale2Shift(2, 0, 10, 0, 2, 20, 0, 0, 1);

TEST(PinchClick, RatioIsTipDistanceOverPalmWidth) {
  EXPECT_DOUBLE_EQ(PinchRatio(Hand({100, 100}, 12)), 12.0 / 40);
  HandLandmarks h = Hand({100, 100}, 12);
  h.px[17] = h.px[5];
  EXPECT_TRUE(std::isinf(PinchRatio(h)));
}

TEST(PinchClick, CursorIsTheIndexTipThroughTheHomography) {
  PinchClicker c({}, kScale2Shift);
  const PinchStep s = c.Step({Hand({100, 50}, 30)});
  EXPECT_EQ(s.state, PinchState::kHover);
  EXPECT_DOUBLE_EQ(s.cursor_raw.x, 210);
  EXPECT_DOUBLE_EQ(s.cursor_raw.y, 120);
  EXPECT_DOUBLE_EQ(s.cursor.x, 210);  // the first position starts the EMA
}

TEST(PinchClick, EmaFollowsAStepGeometrically) {
  PinchClickOptions o;
  o.ema_alpha = 0.2;
  PinchClicker c(o, cv::Matx33d::eye());
  c.Step({Hand({0, 0}, 30)});
  for (int n = 1; n <= 10; ++n) {
    const PinchStep s = c.Step({Hand({100, 0}, 30)});
    EXPECT_NEAR(s.cursor.x, 100 * (1 - std::pow(0.8, n)), 1e-9) << n;
  }
}

TEST(PinchClick, EmaCutsWhiteJitterBySqrtAlphaOverTwoMinusAlpha) {
  PinchClickOptions o;
  o.ema_alpha = 0.2;
  PinchClicker c(o, cv::Matx33d::eye());
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0, 3);
  double raw2 = 0, ema2 = 0;
  const int N = 40000;
  for (int i = 0; i < N; ++i) {
    const PinchStep s = c.Step({Hand({float(500 + n(rng)), 300}, 30)});
    raw2 += (s.cursor_raw.x - 500) * (s.cursor_raw.x - 500);
    ema2 += (s.cursor.x - 500) * (s.cursor.x - 500);
  }
  EXPECT_NEAR(std::sqrt(ema2 / raw2), std::sqrt(0.2 / 1.8), 0.01);
}

TEST(PinchClick, OneClickPerPinchReleasedWhenTheFingersPart) {
  PinchClicker c({}, cv::Matx33d::eye());
  int presses = 0, releases = 0;
  // Open, closing, held closed (the ratio wavering under the threshold), opening.
  const double gaps[] = {30, 25, 20, 16.5, 15, 10, 12, 9, 14, 15.9, 11, 17, 25, 30};
  for (double g : gaps) {
    const PinchStep s = c.Step({Hand({200, 200}, g)});
    presses += s.press, releases += s.release;
    EXPECT_EQ(s.state, g / 40 <= 0.4 ? PinchState::kPinch : PinchState::kHover) << g;
  }
  EXPECT_EQ(presses, 1);
  EXPECT_EQ(releases, 1);
}

TEST(PinchClick, LosingTheHandReleasesAndAPinchAfterClicksAgain) {
  PinchClicker c({}, cv::Matx33d::eye());
  EXPECT_TRUE(c.Step({Hand({0, 0}, 8)}).press);
  const PinchStep lost = c.Step({});
  EXPECT_EQ(lost.state, PinchState::kNoHand);
  EXPECT_TRUE(lost.release);
  EXPECT_FALSE(c.Step({}).release);
  EXPECT_TRUE(c.Step({Hand({0, 0}, 8)}).press);
}

TEST(PinchClick, LowScoredHandsAreSkipped) {
  PinchClickOptions o;
  o.min_score = 0.5;
  PinchClicker c(o, cv::Matx33d::eye());
  HandLandmarks weak = Hand({0, 0}, 8), strong = Hand({300, 0}, 30);
  weak.score = 0.2;
  const PinchStep s = c.Step({weak, strong});
  EXPECT_EQ(s.state, PinchState::kHover);
  EXPECT_DOUBLE_EQ(s.cursor_raw.x, 300);
}

TEST(PinchClick, FeedbackIsAHollowGreenRingOrAFilledRedDisk) {
  PinchClicker c({}, cv::Matx33d::eye());
  cv::Mat3b img(200, 300, cv::Vec3b(0, 0, 0));
  c.DrawFeedback(img);
  EXPECT_EQ(cv::countNonZero(img.reshape(1)), 0);  // no hand yet: nothing drawn
  c.Step({Hand({100, 100}, 30)});
  c.DrawFeedback(img);
  EXPECT_EQ(img(100, 100), cv::Vec3b(0, 0, 0));  // hollow
  EXPECT_EQ(img(100, 108), cv::Vec3b(0, 255, 0));
  EXPECT_EQ(img(92, 100), cv::Vec3b(0, 255, 0));
  img.setTo(cv::Vec3b(0, 0, 0));
  c.Step({Hand({100, 100}, 4)});
  c.DrawFeedback(img);
  EXPECT_EQ(img(100, 100), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(img(100, 112), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(img(100, 86), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(img(100, 84), cv::Vec3b(0, 0, 0));
}

TEST(PinchClick, OptionsValidate) {
  PinchClickOptions o;
  o.ema_alpha = 0;
  ExpectThrowsNaming([&] { PinchClicker(o, cv::Matx33d::eye()); }, "ema_alpha");
  o = {};
  o.pinch_threshold = -1;
  ExpectThrowsNaming([&] { PinchClicker(o, cv::Matx33d::eye()); }, "pinch_threshold");
  o = {};
  o.pinch_radius_px = 0;
  ExpectThrowsNaming([&] { PinchClicker(o, cv::Matx33d::eye()); }, "pinch_radius_px");
}

}  // namespace
}  // namespace procamsim
