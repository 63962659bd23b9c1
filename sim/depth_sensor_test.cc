#include "sim/depth_sensor.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/util/random.h"
#include "sim/depth_models.h"
#include "sim/hand.h"
#include "sim/test_scenes.h"

namespace procamsim {
namespace {


DepthSensorOptions Kinect(AxialNoise axial, LateralNoise lateral) {
  DepthSensorOptions o;
  o.axial_noise = axial;
  o.lateral_noise = lateral;
  return o;
}

struct ErrorStats {
  double mean_mm = 0, std_mm = 0, max_abs_mm = 0, valid_fraction = 0;
};

ErrorStats Errors(const DepthCapture& c) {
  double s = 0, s2 = 0, mx = 0;
  int n = 0, total = 0;
  for (int v = 0; v < c.gt_ids.rows; ++v)
    for (int u = 0; u < c.gt_ids.cols; ++u) {
      if (!c.gt_ids(v, u)) continue;
      ++total;
      const uint16_t mm = c.frame.depth_mm(v, u);
      if (!mm) continue;
      const double e = mm - 1000.0 * c.gt_planar_z_m(v, u);
      s += e, s2 += e * e, mx = std::max(mx, std::abs(e));
      ++n;
    }
  ErrorStats r;
  r.mean_mm = s / n;
  r.std_mm = std::sqrt(s2 / n - r.mean_mm * r.mean_mm);
  r.max_abs_mm = mx;
  r.valid_fraction = double(n) / total;
  return r;
}

TEST(DepthSensorTest, NoiseOffEqualsAnalyticPlaneToTheQuantizationStep) {
  const RayTracer tracer(FrontalWall());
  ThreadPool pool(2);
  const DepthSensor sensor(Kinect(AxialNoise::kNone, LateralNoise::kNone));
  for (double d : {0.7, 1.0, 2.0, 3.0}) {
    const DepthCapture c =
        sensor.Capture(tracer, WorldFromCameraLookAt({0, 0, d}, {0, 0, 0}), 1, 0, pool);
    const ErrorStats e = Errors(c);
    EXPECT_EQ(e.valid_fraction, 1.0) << d;
    // Half a disparity step plus half a millimetre of output rounding.
    EXPECT_LE(e.max_abs_mm, 1000 * sensor.DepthStepM(d) / 2 + 0.5 + 1e-3) << d;
    // The exact planar z of a frontal wall is d everywhere.
    EXPECT_NEAR(c.gt_planar_z_m(0, 0), d, 1e-6);
    EXPECT_NEAR(c.gt_planar_z_m(240, 320), d, 1e-6);
  }
  const DepthSensorOptions ideal_opts = [] {
    DepthSensorOptions o;
    o.model = "ideal";
    return o;
  }();
  const DepthCapture c =
      DepthSensor(ideal_opts)
          .Capture(tracer, WorldFromCameraLookAt({0, 0, 1.2345}, {0, 0, 0}), 1, 0, pool);
  EXPECT_LE(Errors(c).max_abs_mm, 0.5 + 1e-3);
}

TEST(DepthSensorTest, FrontalPlaneStdMatchesThePublishedModelsWithinTenPercent) {
  const RayTracer tracer(FrontalWall());
  ThreadPool pool(2);
  for (AxialNoise model : {AxialNoise::kNguyen2012, AxialNoise::kKhoshelham2012}) {
    const DepthSensor sensor(Kinect(model, LateralNoise::kNguyen2012));
    for (double d : {1.0, 2.0, 3.0}) {
      const DepthCapture c = sensor.Capture(tracer, WorldFromCameraLookAt({0, 0, d}, {0, 0, 0}),
                                            StreamKey(3, int(d), "t"), 0, pool);
      const ErrorStats e = Errors(c);
      const double model_mm = 1000 * sensor.AxialSigmaM(d, 0);
      EXPECT_NEAR(e.std_mm / model_mm, 1.0, 0.10)
          << "model " << int(model) << " at " << d << " m: " << e.std_mm << " mm vs " << model_mm
          << " mm";
      EXPECT_LT(std::abs(e.mean_mm), 0.1 * model_mm) << d;
      EXPECT_GT(e.valid_fraction, 0.999) << d;
    }
  }
}

TEST(DepthSensorTest, ShadowBandBesideABoxHasTheWidthGeometryPredicts) {
  // Camera 1 m above the table looking down, image x = world x, emitter at +x.
  // A box 0.1 m tall whose left face is at x0 = -0.25 m. The table strip the
  // camera sees but the emitter does not is
  //   x in ((x0 - b*h/H) / (1 - h/H), x0 / (1 - h/H)),  width b*h / (H - h).
  const double H = 1.0, h = 0.1, x0 = -0.25, b = 0.075;
  Scene s;
  s.objects.push_back(MakeBox(1, {2, 2, 0.02}, {0, 0, -0.01}));
  s.objects.push_back(MakeBox(2, {0.2, 0.2, h}, {x0 + 0.1, 0, h / 2}));
  const RayTracer tracer(s);
  ThreadPool pool(2);
  const DepthSensor sensor(Kinect(AxialNoise::kNone, LateralNoise::kNone));
  const DepthCapture c =
      sensor.Capture(tracer, WorldFromCameraLookAt({0, 0, H}, {0, 0, 0}), 1, 0, pool);
  const auto& k = sensor.options().intrinsics;
  const double predicted_px = k.fx * b * h / (H - h);
  const double lo_px = k.cx + k.fx * (x0 - b * h / H) / (1 - h / H),
               hi_px = k.cx + k.fx * x0 / (1 - h / H);
  for (int v : {200, 240, 280}) {
    int invalid_left = 0, invalid_right = 0;
    double first = 1e9, last = -1e9;
    for (int u = 0; u < k.width; ++u) {
      if (c.gt_ids(v, u) != 1 || c.frame.depth_mm(v, u)) continue;
      if (u < k.cx)
        ++invalid_left, first = std::min(first, double(u)), last = std::max(last, double(u));
      else
        ++invalid_right;
    }
    EXPECT_NEAR(invalid_left, predicted_px, 1.0) << "row " << v;
    EXPECT_EQ(invalid_right, 0) << "row " << v;  // no shadow on the emitter's side
    EXPECT_GE(first, std::floor(lo_px));
    EXPECT_LE(last, std::ceil(hi_px));
  }
  // The box's top is valid and 0.9 m away (to a quantization step).
  EXPECT_NEAR(c.frame.depth_mm(240, int(k.cx + k.fx * (x0 + 0.1) / (H - h))), 900,
              1000 * sensor.DepthStepM(0.9));
}

TEST(DepthSensorTest, RangeAndGrazingIncidenceInvalidate) {
  const RayTracer tracer(FrontalWall());
  ThreadPool pool(1);
  const DepthSensor sensor(Kinect(AxialNoise::kNone, LateralNoise::kNone));
  EXPECT_EQ(
      Errors(sensor.Capture(tracer, WorldFromCameraLookAt({0, 0, 0.45}, {0, 0, 0}), 1, 0, pool))
          .valid_fraction,
      0);
  EXPECT_EQ(
      Errors(sensor.Capture(tracer, WorldFromCameraLookAt({0, 0, 4.2}, {0, 0, 0}), 1, 0, pool))
          .valid_fraction,
      0);
  // Looking at the wall at 85 deg from its normal: all beyond the 80 deg cut-off
  // except where the field of view brings rays closer to the normal.
  const Eigen::Vector3d eye(0, 0, 1);
  const Eigen::Vector3d target =
      eye + Eigen::Vector3d(std::sin(85 * M_PI / 180), 0, -std::cos(85 * M_PI / 180));
  const DepthCapture c =
      sensor.Capture(tracer, WorldFromCameraLookAt(eye, target, {0, 0, 1}), 1, 0, pool);
  int hit = 0, valid = 0;
  for (int v = 0; v < c.gt_ids.rows; ++v)
    for (int u = 0; u < c.gt_ids.cols; ++u)
      if (c.gt_ids(v, u)) {
        ++hit;
        const double z = c.gt_planar_z_m(v, u);
        const Eigen::Vector3d ray =
            sensor.options().intrinsics.Unproject({double(u), double(v)}).normalized();
        const Eigen::Vector3d n_cam =
            WorldFromCameraLookAt(eye, target, {0, 0, 1}).linear().transpose() *
            Eigen::Vector3d::UnitZ();
        const double inc = std::acos(std::abs(ray.dot(n_cam))) * 180 / M_PI;
        if (c.frame.depth_mm(v, u)) {
          ++valid;
          EXPECT_LE(inc, 80.05);
          EXPECT_LE(z, 4.0 + 1e-3);
        }
      }
  EXPECT_GT(hit, 1000);
  EXPECT_LT(valid, hit);
}

TEST(DepthSensorTest, DeterministicPerSeedAndThreadCountInvariant) {
  const RayTracer tracer(TableWithClutter());
  ThreadPool one(1), two(2);
  const DepthSensor sensor(Kinect(AxialNoise::kNguyen2012, LateralNoise::kNguyen2012));
  const Rigid3 pose = WorldFromCameraLookAt({0.02, -0.05, 1.0}, {0, 0, 0});
  const DepthCapture a = sensor.Capture(tracer, pose, StreamKey(7, 0, "depth"), 0, one);
  const DepthCapture b = sensor.Capture(tracer, pose, StreamKey(7, 0, "depth"), 0, two);
  const DepthCapture c = sensor.Capture(tracer, pose, StreamKey(7, 1, "depth"), 0, two);
  EXPECT_EQ(cv::countNonZero(a.frame.depth_mm != b.frame.depth_mm), 0);
  EXPECT_GT(cv::countNonZero(a.frame.depth_mm != c.frame.depth_mm), 10000);
  EXPECT_EQ(cv::countNonZero(a.gt_ids != c.gt_ids), 0);
}

TEST(DepthSensorTest, CaptureOverEqualsCaptureOfTheUnion) {
  const Scene table = TableWithClutter();
  const RayTracer statics(table);
  ThreadPool one(1), two(2);
  const DepthSensor sensor(Kinect(AxialNoise::kNguyen2012, LateralNoise::kNguyen2012));
  const Rigid3 pose = WorldFromCameraLookAt({0.02, -0.05, 1.0}, {0, 0, 0});
  const DepthBackground bg = sensor.Background(statics, pose, two);
  DepthWorkspace ws1, ws2;
  const DepthCapture bare = sensor.Capture(statics, pose, StreamKey(5, 0, "d"), 0, two);
  // Two frames in a row through the same workspace: the second must not see the first's hand.
  for (const Eigen::Vector3d& at : HandPlaces()) {
    const Scene hand = HandOver(at);
    const RayTracer moving(hand), full(WithObjectsOf(table, hand));
    const uint64_t key = StreamKey(5, 1, "d");
    const DepthCapture want = sensor.Capture(full, pose, key, 0, two);
    const DepthCapture got = sensor.CaptureOver(bg, moving, key, 0, two, &ws2);
    const DepthCapture got1 = sensor.CaptureOver(bg, moving, key, 0, one, &ws1);
    EXPECT_EQ(cv::countNonZero(got.frame.depth_mm != got1.frame.depth_mm), 0);
    // The reused workspaces keep their truth pixel by pixel (the previous
    // frame's hand restored): the same images as a fresh workspace's copy.
    DepthWorkspace fresh;
    const DepthCapture& first = sensor.CaptureOver(bg, moving, key, 0, two, &fresh);
    EXPECT_EQ(cv::countNonZero(first.gt_ids != got.gt_ids), 0);
    EXPECT_EQ(cv::countNonZero(first.gt_planar_z_m != got.gt_planar_z_m), 0);
    EXPECT_EQ(cv::countNonZero(first.gt_planar_z_m != got1.gt_planar_z_m), 0);
    // The same hand as a rigid tracer moved into place (built once, as per trial).
    Scene local = hand;
    const Rigid3 world_from_hand = local.objects[0].world_from_object;
    local.objects[0].world_from_object = Rigid3::Identity();
    RayTracer rigid(local, RayTracer::RigidTag{});
    rigid.SetPose(world_from_hand);
    DepthWorkspace ws3;
    const DepthCapture& got3 = sensor.CaptureOver(bg, rigid, key, 0, two, &ws3);
    EXPECT_LE(cv::countNonZero(got3.frame.depth_mm != want.frame.depth_mm), 20);
    EXPECT_LE(cv::countNonZero(got3.gt_ids != want.gt_ids), 2);
    const int hand_px = cv::countNonZero(want.gt_ids == 9);
    EXPECT_GT(hand_px, 3000);
    EXPECT_LE(cv::countNonZero(got.gt_ids != want.gt_ids), 2);
    // The hand's emitter shadow on the table: valid without the hand, invalid with it.
    const int shadow = cv::countNonZero((want.gt_ids != 9) & (want.frame.depth_mm == 0) &
                                        (bare.frame.depth_mm != 0));
    EXPECT_GT(shadow, 300);
    EXPECT_LE(cv::countNonZero(got.frame.depth_mm != want.frame.depth_mm), 20);
  }
}

TEST(DepthSensorTest, OptionsValidate) {
  DepthSensorOptions o;
  EXPECT_EQ(o.Validate(), "");
  o.max_range_m = 0.2;
  EXPECT_NE(o.Validate(), "");
  o = DepthSensorOptions();
  o.intrinsics.fx = 0;
  EXPECT_NE(o.Validate(), "");
  o = DepthSensorOptions();
  o.emitter_in_camera_m.setZero();
  EXPECT_NE(o.Validate(), "");
  o.model = "ideal";
  EXPECT_EQ(o.Validate(), "");
}

TEST(DepthSensorTest, EveryModelInTheTableIsFoundByNameAndNamesItself) {
  ASSERT_GE(DepthModels().size(), 2u);
  for (const DepthModelInfo& info : DepthModels()) {
    ASSERT_EQ(FindDepthModel(info.name), &info);
    EXPECT_GT(std::string(info.summary).size(), 20u) << info.name;
    DepthSensorOptions o;
    o.model = info.name;
    const DepthSensor sensor(o);
    EXPECT_EQ(sensor.model().name(), info.name);
    EXPECT_GT(sensor.DepthStepM(1.0), 0) << info.name;
    EXPECT_FALSE(sensor.model().Sidecar().empty()) << info.name;
  }
  EXPECT_EQ(FindDepthModel("kinect_v3"), nullptr);
  DepthSensorOptions o;
  o.model = "kinect_v3";
  EXPECT_NE(o.Validate().find("unknown depth model 'kinect_v3'"), std::string::npos)
      << o.Validate();
  // A bad option passed from C++ throws, naming the field.
  o = DepthSensorOptions();
  o.max_incidence_deg = 120;
  try {
    DepthSensor sensor(o);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_incidence_deg"), std::string::npos) << e.what();
  }
}

TEST(DepthSensorTest, IdealModelIsThePlanarDepthInWholeMillimetres) {
  Scene s;
  s.objects.push_back(MakeBox(1, {10, 10, 0.02}, {0, 0, -0.01}));
  const RayTracer tracer(s);
  ThreadPool pool(2);
  DepthSensorOptions o;
  o.model = "ideal";
  const DepthSensor sensor(o);
  EXPECT_FALSE(sensor.model().UsesEmitter());
  const DepthCapture c =
      sensor.Capture(tracer, WorldFromCameraLookAt({0, 0, 1.2345}, {0, 0, 0}), 1, 0, pool);
  int bad = 0;
  for (int v = 0; v < c.gt_ids.rows; ++v)
    for (int u = 0; u < c.gt_ids.cols; ++u)
      bad += c.frame.depth_mm(v, u) != uint16_t(c.gt_planar_z_m(v, u) * 1000 + 0.5f);
  EXPECT_EQ(bad, 0);
  EXPECT_EQ(c.frame.depth_mm(240, 320), 1235);
}

TEST(DepthSensorTest, PublishedModelValues) {
  EXPECT_NEAR(NguyenAxialSigmaM(1.0, 0.0), 0.0012 + 0.0019 * 0.36, 1e-12);
  EXPECT_NEAR(NguyenAxialSigmaM(2.0, 0.5), 0.0012 + 0.0019 * 2.56, 1e-12);
  EXPECT_GT(NguyenAxialSigmaM(2.0, 70 * M_PI / 180), NguyenAxialSigmaM(2.0, 0.5));
  EXPECT_NEAR(NguyenLateralSigmaPx(0), 0.8, 1e-12);
  EXPECT_NEAR(KhoshelhamAxialSigmaM(3.0), 1.425e-3 * 9, 1e-12);
}

}  // namespace
}  // namespace procamsim
