#include "core/touch/wilson_touch.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace procamsim {
namespace {

// A camera 1 m above a flat table, looking straight down; the "projector" is
// the camera itself (calibration: identity), the menu covers the image's top-left 600 x 400.
struct Rig {
  CameraIntrinsics k;
  TouchSetup setup;
  Rig() {
    setup.depth_intrinsics = k;
    setup.menu = MenuLayout::Grid({600, 400}, 3, 2, 20);
    setup.menu_to_projector = cv::Matx23d(1, 0, 0, 0, 1, 0);
    setup.projector_size = {640, 480};
    setup.calibration = [](const cv::Point2d& px, double) { return px; };
  }
  // The table at 1000 mm with +-1 mm of seeded noise, plus a disc `above_mm` over it.
  DepthFrame Frame(int seed, cv::Point centre = {-100, -100}, int radius = 0,
                   double above_mm = 0) const {
    DepthFrame f;
    f.intrinsics = k;
    f.depth_mm = cv::Mat1w(k.height, k.width);
    cv::RNG rng(uint64(seed) + 1);
    for (int v = 0; v < k.height; ++v)
      for (int u = 0; u < k.width; ++u) f.depth_mm(v, u) = uint16_t(1000 + rng.uniform(-1, 2));
    if (radius > 0) cv::circle(f.depth_mm, centre, radius, cv::Scalar(1000 - above_mm), cv::FILLED);
    return f;
  }
  // The empty frame, then 30 surface frames from seeds `seed`..
  void SetUp(WilsonTouchDetector* det, int seed) const {
    TouchSetupFrames frames;
    frames.empty = Frame(0);
    for (int i = 0; i < 30; ++i) frames.surface.push_back(Frame(seed + i));
    std::string why;
    ASSERT_TRUE(det->SetUp(setup, frames, &why)) << why;
  }
};

TEST(WilsonTouchTest, AFingertipInTheBandClicksItsButtonAndAHoverDoesNot) {
  Rig rig;
  WilsonTouchDetector det{WilsonTouchOptions()};
  rig.SetUp(&det, 100);
  // Button 4 is the bottom row's middle one: (220..380, 210..380).
  const cv::Point tip(300, 300);
  std::vector<TouchEvent> all;
  auto feed = [&](TouchDetector& d, const DepthFrame& f) {
    for (const auto& e : d.Process(f)) all.push_back(e);
  };
  auto hover = det.Clone();
  for (int i = 0; i < 4; ++i)
    feed(*hover, rig.Frame(200 + i, tip, 7, 40));  // 40 mm up: above the near threshold
  EXPECT_TRUE(all.empty());
  auto small = det.Clone();
  for (int i = 0; i < 4; ++i)
    feed(*small, rig.Frame(300 + i, tip, 1, 8));  // 5 pixels: below min_blob_px
  EXPECT_TRUE(all.empty());
  auto touch = det.Clone();
  feed(*touch, rig.Frame(400, tip, 7, 8));
  EXPECT_TRUE(all.empty());  // press_frames = 2
  feed(*touch, rig.Frame(401, tip, 7, 8));
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0].kind, TouchEvent::kDown);
  EXPECT_EQ(all[0].button, 4);
  EXPECT_NEAR(all[0].menu_px.x, 300, 0.5);
  EXPECT_NEAR(all[0].menu_px.y, 300, 0.5);
  EXPECT_EQ(touch->pressed(), 4);
  EXPECT_EQ(det.pressed(), -1);  // the original is untouched by its clone
  feed(*touch, rig.Frame(402));
  feed(*touch, rig.Frame(403));
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[1].kind, TouchEvent::kUp);
}

// Detectors that differ only in the smallest blob and the debouncing measure
// alike: deciding on another's measurement gives the events of their own
// Process, frame by frame, over touches with blobs of 5 to 150 pixels.
TEST(WilsonTouchTest, ProcessMeasuredGivesTheEventsOfItsOwnProcess) {
  Rig rig;
  WilsonTouchOptions oa, ob, oc;
  ob.min_blob_px = 40, ob.press_frames = 1, ob.release_frames = 3;
  oc.near_mm = 12;
  WilsonTouchDetector a(oa), b(ob), own(ob), c(oc);
  rig.SetUp(&a, 100), rig.SetUp(&b, 100), rig.SetUp(&own, 100), rig.SetUp(&c, 100);
  EXPECT_TRUE(b.MeasuresLike(a));
  EXPECT_TRUE(a.MeasuresLike(b));
  EXPECT_FALSE(c.MeasuresLike(a));  // another near threshold: another touch image
  WilsonTouchDetector later(ob);
  rig.SetUp(&later, 500);  // another background
  EXPECT_FALSE(later.MeasuresLike(a));
  int events = 0, downs = 0, seed = 1000;
  for (const cv::Point tip : {cv::Point(100, 100), cv::Point(300, 300), cv::Point(500, 120)})
    for (const int radius : {1, 3, 5, 7})
      for (int k = 0; k < 8; ++k) {
        const DepthFrame f = k < 4 ? rig.Frame(seed++, tip, radius, 8) : rig.Frame(seed++);
        a.Process(f);
        const auto want = own.Process(f);
        const auto got = b.ProcessMeasured(a, f);
        ASSERT_EQ(got, want) << "radius " << radius << " frame "
                             << k;  // kind, button, time, menu px
        for (const TouchEvent& e : got) downs += e.kind == TouchEvent::kDown;
        events += int(got.size());
        EXPECT_EQ(b.pressed(), own.pressed());
        EXPECT_EQ(b.last_point().has_value(), own.last_point().has_value());
      }
  // Discs of ~81 and ~149 px click; ~5 and ~29 px (below 40) do not.
  EXPECT_EQ(downs, 6);
  EXPECT_EQ(events, 2 * downs);
}

TEST(WilsonTouchTest, TheSurfaceItselfNeverTouches) {
  Rig rig;
  WilsonTouchDetector det{WilsonTouchOptions()};
  rig.SetUp(&det, 500);
  for (int i = 0; i < 20; ++i) {
    EXPECT_TRUE(det.Process(rig.Frame(600 + i)).empty());
    EXPECT_EQ(cv::countNonZero(det.last_touch_image()), 0) << i;
  }
}

TEST(WilsonTouchTest, BadOptionsThrowNamingTheField) {
  WilsonTouchOptions o;
  o.near_mm = 1;  // below far_margin_mm
  EXPECT_NE(o.Validate().find("near_mm"), std::string::npos);
  try {
    WilsonTouchDetector d(o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("near_mm"), std::string::npos);
  }
  o = WilsonTouchOptions();
  o.smooth_px = 4;
  EXPECT_NE(o.Validate().find("smooth_px"), std::string::npos);
}

}  // namespace
}  // namespace procamsim
