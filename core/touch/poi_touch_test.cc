#include "core/touch/poi_touch.h"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace procamsim {
namespace {

// A camera 1 m above a flat reference plane; depths are planar, so a point h
// mm above the plane reads 1000 - h everywhere.
DepthFrame Flat(double timestamp = 0) {
  DepthFrame f;
  f.depth_mm = cv::Mat1w(480, 640, uint16_t(1000));
  f.timestamp_s = timestamp;
  return f;
}

// camera -> projector: a fixed similarity (what a calibration would provide).
cv::Point2d CamToProj(const cv::Point2d& c, double) { return {1.6 * c.x + 10, 1.6 * c.y + 5}; }
cv::Point2d ProjToCam(const cv::Point2d& q) { return {(q.x - 10) / 1.6, (q.y - 5) / 1.6}; }

struct Rig {
  PoiTouchOptions options;
  MenuLayout menu = MenuLayout::Grid({600, 400}, 3, 2, 20);
  cv::RotatedRect plate{{320, 240}, {300, 200}, 30};
  DepthFrame WithPlate(double t = 0) const {
    DepthFrame f = Flat(t);
    cv::Point2f c[4];
    plate.points(c);
    std::vector<cv::Point> poly(c, c + 4);
    cv::fillConvexPoly(f.depth_mm, poly, cv::Scalar(980));  // 20 mm plate
    return f;
  }
  // A fingertip of radius r camera px, `above_mm` over the plate, at button b, plus a hand above
  // it.
  DepthFrame WithFinger(const PoiTouchPipeline& p, int b, double above_mm, int r, double t) const {
    DepthFrame f = WithPlate(t);
    const cv::Rect& br = menu.buttons[b];
    const cv::Matx23d& M = p.plate()->menu_to_projector;
    const cv::Point2d m(br.x + br.width / 2.0, br.y + br.height / 2.0);
    const cv::Point2d q(M(0, 0) * m.x + M(0, 1) * m.y + M(0, 2),
                        M(1, 0) * m.x + M(1, 1) * m.y + M(1, 2));
    const cv::Point2d cam = ProjToCam(q);
    cv::circle(f.depth_mm, cam, r, cv::Scalar(980 - above_mm), cv::FILLED);
    // The rest of the hand, 70 mm up, beside the fingertip: outside the band.
    cv::circle(f.depth_mm, cam + cv::Point2d(0, 2.5 * r), int(1.5 * r), cv::Scalar(980 - 70),
               cv::FILLED);
    return f;
  }
};

TEST(PoiTouchTest, FindsThePlateItsHeightAndRotation) {
  Rig rig;
  PoiTouchPipeline p(rig.options, rig.menu, CamToProj);
  ASSERT_TRUE(p.SetReference(Flat()));
  ASSERT_TRUE(p.DetectPlate(rig.WithPlate()));
  EXPECT_NEAR(p.plate()->height_mm, 20, 1.0);
  const cv::RotatedRect r = p.plate()->outline_camera;
  EXPECT_NEAR(r.size.area(), 300.0 * 200, 0.03 * 300 * 200);
  // The long side runs at 30 deg (minAreaRect may report it as w or h).
  const double angle = std::fmod(r.size.width > r.size.height ? r.angle : r.angle + 90, 180.0);
  EXPECT_NEAR(angle, 30, 1.5);
}

TEST(PoiTouchTest, TouchOnEachButtonClicksItAndLiftingReleases) {
  Rig rig;
  PoiTouchPipeline p(rig.options, rig.menu, CamToProj);
  ASSERT_TRUE(p.SetReference(Flat()));
  ASSERT_TRUE(p.DetectPlate(rig.WithPlate()));
  double t = 0;
  for (int b = 0; b < 6; ++b) {
    std::vector<TouchEvent> ev;
    for (int k = 0; k < 4; ++k, t += 1.0 / 30) {
      auto e = p.Process(rig.WithFinger(p, b, 12, 9, t));
      ev.insert(ev.end(), e.begin(), e.end());
    }
    ASSERT_EQ(ev.size(), 1u) << "button " << b;
    EXPECT_EQ(ev[0].kind, TouchEvent::kDown);
    EXPECT_EQ(ev[0].button, b);
    EXPECT_NEAR(ev[0].timestamp_s, t - 3.0 / 30, 1e-9);  // on the second frame (press_frames = 2)
    EXPECT_EQ(rig.menu.ButtonAt(ev[0].menu_px), b);
    ev.clear();
    for (int k = 0; k < 3; ++k, t += 1.0 / 30) {
      auto e = p.Process(rig.WithPlate(t));
      ev.insert(ev.end(), e.begin(), e.end());
    }
    ASSERT_EQ(ev.size(), 1u);
    EXPECT_EQ(ev[0].kind, TouchEvent::kUp);
    EXPECT_EQ(ev[0].button, b);
  }
}

TEST(PoiTouchTest, HoverAndSmallFingersDoNotClickUnlessTfIsLowered) {
  Rig rig;
  PoiTouchPipeline p(rig.options, rig.menu, CamToProj);
  ASSERT_TRUE(p.SetReference(Flat()));
  ASSERT_TRUE(p.DetectPlate(rig.WithPlate()));
  for (int k = 0; k < 5; ++k)
    EXPECT_TRUE(p.Process(rig.WithFinger(p, 2, 40, 9, k)).empty());  // hover 40 mm
  for (int k = 0; k < 5; ++k)
    EXPECT_TRUE(p.Process(rig.WithFinger(p, 2, 12, 3, k)).empty());  // a small finger
  const int small_count = p.last_count();
  EXPECT_GT(small_count, 0);
  EXPECT_LT(small_count, 150);
  PoiTouchOptions child = rig.options;
  child.min_pixels = 40;
  PoiTouchPipeline q(child, rig.menu, CamToProj);
  ASSERT_TRUE(q.SetReference(Flat()));
  ASSERT_TRUE(q.DetectPlate(rig.WithPlate()));
  int downs = 0;
  for (int k = 0; k < 5; ++k)
    for (const auto& e : q.Process(rig.WithFinger(q, 2, 12, 3, k)))
      downs += e.kind == TouchEvent::kDown && e.button == 2;
  EXPECT_EQ(downs, 1);
}

// A pipeline that differs from another only in Tf and debouncing measures
// like it: deciding on the other's measurement of each frame gives the events
// its own Process gives. Another band does not measure like it.
TEST(PoiTouchTest, ADetectorDecidingOnAnothersMeasurementGivesItsOwnEvents) {
  Rig rig;
  auto make = [&](const PoiTouchOptions& o) {
    PoiTouchPipeline p(o, rig.menu, CamToProj);
    EXPECT_TRUE(p.SetReference(Flat()));
    EXPECT_TRUE(p.DetectPlate(rig.WithPlate()));
    return p;
  };
  PoiTouchPipeline a = make(rig.options);
  PoiTouchOptions lower = rig.options;
  lower.min_pixels = 40, lower.press_frames = 1, lower.release_frames = 3;
  PoiTouchPipeline own = make(lower), shared = make(lower);
  PoiTouchOptions other_band = rig.options;
  other_band.band_low_mm = 3;
  EXPECT_TRUE(own.MeasuresLike(a));
  EXPECT_FALSE(make(other_band).MeasuresLike(a));
  PoiTouchPipeline unset(rig.options, rig.menu, CamToProj);
  EXPECT_FALSE(unset.MeasuresLike(a));
  double t = 0;
  int downs = 0, events = 0;
  for (int b = 0; b < 6; ++b)
    for (int k = 0; k < 9; ++k, t += 1.0 / 30) {
      // Small fingers (Tf 40 clicks them, 150 not), then big ones, then the plate alone.
      const DepthFrame f = k < 3   ? rig.WithFinger(a, b, 12, 4, t)
                           : k < 6 ? rig.WithFinger(a, b, 12, 9, t)
                                   : rig.WithPlate(t);
      a.Process(f);
      const auto want = own.Process(f);
      const auto got = shared.ProcessMeasured(a, f.timestamp_s);
      ASSERT_EQ(got, want) << "button " << b << " frame " << k;  // kind, button, time, menu px
      for (const TouchEvent& e : got) downs += e.kind == TouchEvent::kDown;
      events += int(got.size());
      EXPECT_EQ(shared.last_candidate(), own.last_candidate());
      EXPECT_EQ(shared.pressed(), own.pressed());
    }
  EXPECT_EQ(downs, 6);  // the test has events to compare
  EXPECT_EQ(events, 12);
}

TEST(PoiTouchTest, ProjectorImageHighlightsThePressedButtonWhereItLands) {
  Rig rig;
  PoiTouchPipeline p(rig.options, rig.menu, CamToProj);
  ASSERT_TRUE(p.SetReference(Flat()));
  ASSERT_TRUE(p.DetectPlate(rig.WithPlate()));
  for (int k = 0; k < 3; ++k) p.Process(rig.WithFinger(p, 4, 12, 9, k));
  ASSERT_EQ(p.pressed(), 4);
  const cv::Mat3b img = p.ProjectorImage({1024, 768});
  const cv::Rect& br = rig.menu.buttons[4];
  const cv::Matx23d& M = p.plate()->menu_to_projector;
  const cv::Point2d m(br.x + br.width / 2.0, br.y + br.height / 2.0);
  const cv::Point q(int(M(0, 0) * m.x + M(0, 1) * m.y + M(0, 2)),
                    int(M(1, 0) * m.x + M(1, 1) * m.y + M(1, 2)));
  EXPECT_EQ(img(q), cv::Vec3b(60, 220, 60));
  PoiTouchOptions bad;
  bad.band_low_mm = 20, bad.band_high_mm = 5;
  EXPECT_FALSE(bad.Check());
}

// Process warps and opens only the menu window the band can reach; the mask
// must be the one of the whole-image procedure (heights everywhere, warp the
// whole band, open the whole menu image), for blobs anywhere and scattered noise.
TEST(PoiTouchTest, WindowedMaskEqualsTheWholeImageProcedure) {
  Rig rig;
  PoiTouchPipeline p(rig.options, rig.menu, CamToProj);
  ASSERT_TRUE(p.SetReference(Flat()));
  ASSERT_TRUE(p.DetectPlate(rig.WithPlate()));
  cv::RNG rng(7);
  int compared = 0, nonzero = 0;
  for (int i = 0; i < 40; ++i) {
    DepthFrame f = rig.WithPlate(i / 30.0);
    const int blobs = i % 4;
    for (int k = 0; k < blobs; ++k)
      cv::circle(f.depth_mm, {rng.uniform(150, 490), rng.uniform(100, 380)}, rng.uniform(3, 14),
                 cv::Scalar(980 - rng.uniform(6, 19)), cv::FILLED);
    if (i % 5 == 4)  // scattered single pixels in the band (noise)
      for (int k = 0; k < 60; ++k)
        f.depth_mm(rng.uniform(0, 480), rng.uniform(0, 640)) = uint16_t(968);
    p.Process(f);
    const cv::Mat1f h = HeightMapMm(f, *p.reference());
    const cv::Mat1b band = (h > p.plate()->height_mm + 5) & (h < p.plate()->height_mm + 20);
    cv::Mat1b want;
    cv::warpPerspective(band, want, cv::Mat(p.plate()->camera_to_menu), rig.menu.size,
                        cv::INTER_NEAREST);
    cv::morphologyEx(want, want, cv::MORPH_OPEN, cv::Mat::ones(3, 3, CV_8U), cv::Point(-1, -1), 2);
    const int diff = cv::countNonZero(want != p.last_menu_mask());
    nonzero += cv::countNonZero(want);
    EXPECT_LE(diff, 4) << "frame " << i;
    ++compared;
  }
  EXPECT_EQ(compared, 40);
  EXPECT_GT(nonzero, 20000);
}

}  // namespace
}  // namespace procamsim
