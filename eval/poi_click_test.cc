#include "eval/poi_click.h"

#include <cstdio>
#include <fstream>
#include <functional>
#include <map>

#include <gtest/gtest.h>

#include "core/calib/dlt.h"
#include "eval/registry.h"
#include "eval/touch_detectors.h"
#include "sim/hand.h"
#include "sim/projector.h"
#include "eval/poi_test_scenarios.h"

namespace procamsim {
namespace {

TEST(PoiClickTest, IdealDepthClicksEveryTouchAndNothingElse) {
  const Scenario sc = SmallClear("ideal");
  ThreadPool pool(2);
  int frames = 0;
  const Metrics m = PoiClickRunner(sc).Run(pool, false, &frames);
  EXPECT_GT(frames, (kSmallTouches + kSmallHovers + kSmallNearMisses) * 20);
  EXPECT_EQ(m.at("plate_found"), 1);
  EXPECT_EQ(m.at("click_tpr"), 1.0);
  EXPECT_EQ(m.at("click_tnr"), 1.0);
  EXPECT_EQ(m.at("wrong_button_rate"), 0.0);
  EXPECT_EQ(m.at("extra_click_rate"), 0.0);
  // A click needs press_frames = 2 frames in the band: one to two frame periods after contact.
  EXPECT_GT(m.at("latency_ms_mean"), 0);
  EXPECT_LT(m.at("latency_ms_mean"), 3 * 1000.0 / 30);
  EXPECT_LT(m.at("position_error_mm_mean"), 10);
}

// With ideal depth every touch still lands, once, and nothing else clicks when the trials are
// varied by `vary`.
void ExpectIdealTouchesClick(const std::function<void(PoiClickTrials&)>& vary) {
  Scenario sc = SmallClear("ideal");
  vary(sc.Trials<PoiClickTrials>());
  ThreadPool pool(2);
  int frames = 0;
  const Metrics m = PoiClickRunner(sc).Run(pool, false, &frames);
  EXPECT_EQ(m.at("click_tpr"), 1.0);
  EXPECT_EQ(m.at("extra_click_rate"), 0.0);
  EXPECT_EQ(m.at("click_tnr"), 1.0);
}

// A hand that starts flat and forms the pointing pose on the way down (the
// hand mesh changes every frame of the approach).
TEST(PoiClickTest, IdealDepthClicksWithAPoseChangingApproach) {
  ExpectIdealTouchesClick([](PoiClickTrials& t) { t.start_pose = HandPose::kFlat; });
}

// Approaching at 40 deg from vertical (from behind the finger): with ideal depth every touch
// gets exactly one click, on its button, and nothing else clicks. A click may come one frame
// before contact: the modelled approach slows to rest at contact, so the fingertip lingers in
// the band a mm or two above the plate (README, "Touch with block-matched depth"; issue 12's
// tap kinematics); the scorer counts such a click as early (here 1 of 4 touches with session
// 10's hand), so click_tpr alone cannot state the property.
TEST(PoiClickTest, IdealDepthClicksTiltedApproaches) {
  Scenario sc = SmallClear("ideal");
  sc.Trials<PoiClickTrials>().approach_angle_deg = Distribution::Fixed(40);
  ThreadPool pool(2);
  const PoiClickRunner runner(sc);
  std::map<std::string, std::vector<LoggedEvent>> events;
  int frames = 0;
  const Metrics m = runner.Run(pool, false, &frames, &events);
  EXPECT_EQ(m.at("click_tnr"), 1.0);
  EXPECT_EQ(m.at("wrong_button_rate"), 0.0);
  std::map<int, int> first_contact, button;
  std::map<int, std::string> kind;
  runner.Render(-1, pool, [&](const PoiFrameTruth& f) {
    kind[f.trial] = f.kind;
    button[f.trial] = f.target_button;
    if (f.in_contact && !first_contact.count(f.trial)) first_contact[f.trial] = f.frame;
  });
  std::map<int, std::vector<LoggedEvent>> downs;
  for (const LoggedEvent& e : events.at("poi"))
    if (e.event.kind == TouchEvent::kDown) downs[e.trial].push_back(e);
  int touches = 0, early = 0;
  for (const auto& [trial, k] : kind) {
    if (k != "touch") continue;
    ++touches;
    ASSERT_EQ(downs[trial].size(), 1u) << "trial " << trial;
    const LoggedEvent& d = downs[trial][0];
    EXPECT_EQ(d.event.button, button[trial]) << "trial " << trial;
    ASSERT_TRUE(first_contact.count(trial)) << "trial " << trial;
    EXPECT_GE(d.frame, first_contact[trial] - 1) << "trial " << trial;
    early += d.frame < first_contact[trial];
  }
  EXPECT_EQ(touches, kSmallTouches);
  EXPECT_NEAR(m.at("click_tpr"), 1.0 - double(early) / touches, 1e-12);
  std::printf("tilted approaches: %d touches, %d clicked one frame before contact\n", touches,
              early);
}

// Drags with the finger 40 deg down (its band strip in plain view): pressed
// from the second frame in contact; across a gap between buttons the old one
// is released and the new one pressed, a couple of frames each. (Steeper
// fingers seen from behind hide their own band: then a drag is tracked only
// once it has slid to where the camera sees under the knuckles.)
TEST(PoiClickTest, IdealDepthTracksDrags) {
  Scenario sc = Small("ideal");
  auto& t = sc.Trials<PoiClickTrials>();
  t.touch_trials = t.hover_trials = t.near_miss_trials = 0;
  t.drag_trials = 4;
  t.pitch_deg = Distribution::Fixed(40);
  ThreadPool pool(2);
  int frames = 0;
  const Metrics m = PoiClickRunner(sc).Run(pool, false, &frames);
  std::printf("drag_tracked_fraction %g\n", m.at("drag_tracked_fraction"));
  EXPECT_GT(m.at("drag_tracked_fraction"), 0.75);
  EXPECT_LE(m.at("drag_tracked_fraction"), 1.0);
  EXPECT_EQ(m.count("click_tnr"), 0u);
}

#ifdef PROCAMSIM_SANITIZED
constexpr bool kCompareRuns = false;  // see PROCAMSIM_SANITIZED in CMakeLists.txt
#else
constexpr bool kCompareRuns = true;
#endif

TEST(PoiClickTest, KinectRunIsThreadInvariant) {
  const Scenario sc = Small("kinect_v1");
  ThreadPool one(1), two(2);
  int f1 = 0, f2 = 0;
  const Metrics m2 = PoiClickRunner(sc).Run(two, false, &f2);
  EXPECT_GT(f2, 0);
  if (kCompareRuns) {
    EXPECT_EQ(PoiClickRunner(sc).Run(one, false, &f1), m2);
    EXPECT_EQ(f1, f2);
  }
}

// The plate ROI is a pure speed-up: the pipeline reads nothing outside it.
TEST(PoiClickTest, PlateRoiGivesTheMetricsOfWholeFrames) {
  Scenario sc = Small("kinect_v1");
  sc.Trials<PoiClickTrials>().drag_trials = 2;
  ThreadPool pool(2);
  int f1 = 0, f2 = 0;
  sc.Trials<PoiClickTrials>().depth_roi_plate = false;
  const Metrics full = PoiClickRunner(sc).Run(pool, false, &f2);
  EXPECT_GT(full.at("click_tpr"), 0);
  EXPECT_EQ(full.count("drag_tracked_fraction"), 1u);
  if (kCompareRuns) {  // the ROI path runs sanitized in every other test here
    sc.Trials<PoiClickTrials>().depth_roi_plate = true;
    EXPECT_EQ(PoiClickRunner(sc).Run(pool, false, &f1), full);
  }
}

// A DLT fitted to exact correspondences of this rig drives the pipeline as
// well as the true mapping does; a wrong one (another rig's) breaks it.
TEST(PoiClickTest, CalibrationDltDrivesThePipeline) {
  Scenario sc = Small("ideal");
  const CameraIntrinsics& k = sc.depth_camera->sensor.intrinsics;
  const Rigid3 camera_from_world = sc.depth_camera->WorldFromSensor().inverse();
  const Projector proj(sc.projector->options, sc.projector->WorldFromSensor());
  std::vector<Eigen::Vector3d> x;
  std::vector<Eigen::Vector2d> q;
  for (double h : {0.0, 0.05, 0.1})
    for (int i = 0; i < 8; ++i)
      for (int j = 0; j < 6; ++j) {
        const Eigen::Vector2d pq(100 + 100 * i, 100 + 100 * j);
        Eigen::Vector3d o, d;
        proj.PixelRay(pq, &o, &d);
        const Eigen::Vector2d px = k.Project(camera_from_world * (o + d * ((h - o.z()) / d.z())));
        x.emplace_back(px.x(), px.y(), 1000 * h);
        q.push_back(pq);
      }
  const auto fit = FitDlt11(x, q, DltOptions());
  ASSERT_TRUE(fit);
  // Not zero: (pixel x, pixel y, height) is not a projective image of the 3D
  // point (u, v divide by depth, the height does not), so the paper's
  // 11-parameter form has a model error of its own, small for a camera looking down.
  EXPECT_LT(fit->reproj_rms_px, 0.5);
  ThreadPool pool(2);
  int frames = 0;
  const Metrics truth = PoiClickRunner(sc).Run(pool, false, &frames);
  sc.Trials<PoiClickTrials>().calibration_dlt = fit->dlt;
  const Metrics calibrated = PoiClickRunner(sc).Run(pool, false, &frames);
  EXPECT_EQ(calibrated.at("click_tpr"), truth.at("click_tpr"));
  EXPECT_NEAR(calibrated.at("position_error_mm_mean"), truth.at("position_error_mm_mean"), 0.3);
  // Shift the projector by 30 projector pixels: the system now draws and reads the menu in the
  // wrong place.
  Dlt11 off = fit->dlt;
  off.P.row(0) += 30 * off.P.row(2);
  sc.Trials<PoiClickTrials>().calibration_dlt = off;
  const Metrics wrong = PoiClickRunner(sc).Run(pool, false, &frames);
  EXPECT_GT(wrong.at("position_error_mm_mean"), truth.at("position_error_mm_mean") + 1.0);
}

// The skinned glTF hand (make-hand's) in place of the capsules: the same touches click.
TEST(PoiClickTest, SkinnedGltfHandClicksLikeTheCapsuleHand) {
  Scenario sc = SmallClear("ideal");
  auto& t = sc.Trials<PoiClickTrials>();
  HandOptions o;
  o.capsule_segments = 16;
  t.hand_gltf = std::make_shared<SkinnedMesh>(MakeSkinnedHand(o));
  ThreadPool pool(2);
  int frames = 0;
  const Metrics m = PoiClickRunner(sc).Run(pool, false, &frames);
  sc.Trials<PoiClickTrials>().hand_gltf.reset();
  const Metrics capsules = PoiClickRunner(sc).Run(pool, false, &frames);
  EXPECT_EQ(m.at("click_tpr"), 1.0);
  EXPECT_EQ(m.at("click_tnr"), 1.0);
  EXPECT_NEAR(m.at("position_error_mm_mean"), capsules.at("position_error_mm_mean"), 0.5);
  EXPECT_NEAR(m.at("latency_ms_mean"), capsules.at("latency_ms_mean"), 1000.0 / 30 + 1);
}

// The half-click height: a clean step (linear between the blocks' mean
// heights), a violation pooled, and the two ends.
TEST(PoiClickTest, HalfClickHeightIsWhereTheDecreasingFitCrossesOneHalf) {
  EXPECT_DOUBLE_EQ(HalfClickHeight({{0, 1}, {2, 1}, {10, 0}, {12, 0}}), 6);  // from 2 to 10
  // (4, 0) then (6, 1) violate: pooled to 0.5 at 5, which is not below 1/2.
  EXPECT_DOUBLE_EQ(HalfClickHeight({{0, 1}, {4, 0}, {6, 1}, {20, 0}}), 5);
  EXPECT_EQ(HalfClickHeight({{0, 0}, {3, 0}}), 0);
  EXPECT_EQ(HalfClickHeight({{0, 1}, {3, 1}}), 3);
  EXPECT_EQ(HalfClickHeight({}), 0);
}

// Leave-one-out: with two clicks on a button each is measured against the
// other (so a 2-click button at +-d gives 2d each); a button clicked once
// gives nothing, where an in-sample mean would give 0.
TEST(PoiClickTest, OffsetCorrectionLeavesEachClickOut) {
  const std::vector<Eigen::Vector2d> e = {{1, 0}, {-1, 0}, {5, 5}, {3, 0}, {3, 0}, {6, 0}};
  const std::vector<double> r = LeaveOneOutResiduals(e, {0, 0, 1, 2, 2, 2});
  ASSERT_EQ(r.size(), 5u);
  EXPECT_DOUBLE_EQ(r[0], 2);
  EXPECT_DOUBLE_EQ(r[1], 2);
  EXPECT_DOUBLE_EQ(r[2], 1.5);  // 3 - (3 + 6) / 2
  EXPECT_DOUBLE_EQ(r[3], 1.5);
  EXPECT_DOUBLE_EQ(r[4], 3);    // 6 - 3
}

// A fingertip that stops 2-4 mm above the plate fills the 5-20 mm band as a
// touch does: even with exact depth POI clicks it (the trials can fail), and
// the half-click height lies between the near misses' heights and the band's
// top. The curves come with the run.
TEST(PoiClickTest, NearMissesJustAboveThePlateClickWithIdealDepth) {
  Scenario sc = Small("ideal");
  auto& t = sc.Trials<PoiClickTrials>();
  t.touch_trials = 2, t.hover_trials = 0, t.near_miss_trials = 4;
  t.near_miss_height_m = {Distribution::kUniform, 0.002, 0.004};
  const ExperimentKind* k = FindExperiment("poi_click");
  ThreadPool pool(2);
  RunStats stats;
  const Metrics m = k->run(sc, pool, false, &stats);
  std::printf("ideal depth, near misses 2-4 mm: click_tnr %g, click_rate_at_2mm %g, "
              "click_height_50_mm %g\n",
              m.at("click_tnr"), m.at("click_rate_at_2mm"), m.at("click_height_50_mm"));
  EXPECT_LE(m.at("click_tnr"), 0.5);
  EXPECT_GE(m.at("click_rate_at_2mm"), 0.5);
  EXPECT_EQ(m.count("click_rate_at_10mm"), 0u);  // no pass within 1 mm of 10 mm
  EXPECT_GT(m.at("click_height_50_mm"), 2);
  EXPECT_LE(m.at("click_height_50_mm"), 4);
  ASSERT_EQ(stats.artifacts.size(), 3u);
  EXPECT_EQ(stats.artifacts[0].first, "click_by_height.csv");
  const std::string file = testing::TempDir() + "/click_by_height.csv";
  stats.artifacts[0].second(file);
  std::ifstream in(file);
  std::string header, row0, row2;
  std::getline(in, header), std::getline(in, row0), std::getline(in, row2), std::getline(in, row2);
  EXPECT_EQ(header, "detector,height_mm_from,height_mm_to,passes,clicked,click_rate");
  EXPECT_EQ(row0, "poi,0,1,2,2,1.000000");  // the two touches
  EXPECT_EQ(row2.rfind("poi,2,3,", 0), 0u) << row2;
}

}  // namespace
}  // namespace procamsim

namespace procamsim {
namespace {

void AddDetector(PoiClickTrials& t, const std::string& kind, const std::string& label) {
  DetectorContext ctx{"", nullptr, t.touch, label};
  t.detectors.push_back({kind, label, FindTouchDetector(kind)->parse(nullptr, ctx)});
}

// `score` on the event log `run` wrote gives run's metrics exactly, for every
// detector (POI, its Tf variant, the Wilson baseline), drags included.
TEST(PoiClickTest, ScoringRunsOwnEventLogGivesRunsMetricsExactly) {
  Scenario sc = Small("kinect_v1");
  auto& t = sc.Trials<PoiClickTrials>();
  t.drag_trials = 2;
  t.extra_min_pixels = {85};
  AddDetector(t, "wilson2010", "wilson2010");
  const ExperimentKind* k = FindExperiment("poi_click");
  ThreadPool pool(2);
  RunStats stats;
  const Metrics run = k->run(sc, pool, false, &stats);
  ASSERT_TRUE(run.count("wilson2010.click_tpr"));
  ASSERT_TRUE(run.count("click_tpr_tf85"));
  ASSERT_TRUE(run.count("drag_tracked_fraction"));
  ASSERT_EQ(stats.artifacts.size(), 3u);
  ASSERT_EQ(stats.artifacts[2].first, "events.jsonl");
  const std::string file = testing::TempDir() + "/poi_events.jsonl";
  stats.artifacts[2].second(file);
  const Metrics scored = k->score(sc, pool, file);
  EXPECT_EQ(scored, run);
  EXPECT_EQ(stats.detector_ms_per_frame.size(), 3u);  // poi, wilson2010, tf85
  std::remove(file.c_str());
}

// Wilson's baseline on ideal depth: every touch clicks once (no noise to
// fight), hovers and near misses do not.
TEST(PoiClickTest, WilsonBaselineOnIdealDepth) {
  ExpectIdealTouchesClick([](PoiClickTrials& t) {
    t.detectors.clear();
    AddDetector(t, "wilson2010", "wilson2010");
  });
}

}  // namespace
}  // namespace procamsim

namespace procamsim {
namespace {

// `render` shows reacting users as `run` ran them: the first detector runs on
// the frames, so a clicked touch ends a reaction time after its highlight
// (not after the longest dwell of every attempt, as a user who never sees
// one), and each trial has as many frames as in `run`, which adds the set-up
// frames (the difference users who do not react give).
TEST(PoiClickTest, RenderShowsUsersWhoReactAsTheRunWent) {
  Scenario sc = Small("ideal");
  auto& t = sc.Trials<PoiClickTrials>();
  t.touch_trials = 2, t.hover_trials = 0, t.near_miss_trials = 0, t.drag_trials = 0;
  ThreadPool pool(2);
  const auto frames_of = [&](bool reacts, int* run_frames) {
    sc.Trials<PoiClickTrials>().user.reacts = reacts;
    std::map<std::string, std::vector<LoggedEvent>> events;
    PoiClickRunner(sc).Run(pool, false, run_frames, &events);
    int contact = 0;
    std::vector<LoggedEvent> seen;
    const int n = PoiClickRunner(sc).Render(-1, pool, [&](const PoiFrameTruth& f) {
      contact += f.in_contact;
      for (const auto& [e, at] : f.detections) {
        seen.push_back({f.trial, f.frame, e});
        // A click-down's point is on the plate, near the finger that made it.
        if (e.kind == TouchEvent::kDown) {
          EXPECT_LT((at - f.index_pad_world).norm(), 0.03);
        }
      }
    });
    EXPECT_GT(contact, 0);
    // The render's detections are the first detector's events in the run,
    // frame for frame (users who react or not).
    const auto& ran = events.at(sc.Trials<PoiClickTrials>().detectors[0].label);
    EXPECT_GE(ran.size(), 2u);  // the two touches' downs at least
    EXPECT_EQ(seen.size(), ran.size());
    for (size_t i = 0; i < std::min(seen.size(), ran.size()); ++i) {
      EXPECT_EQ(seen[i].trial, ran[i].trial);
      EXPECT_EQ(seen[i].frame, ran[i].frame);
      EXPECT_EQ(seen[i].event, ran[i].event);
    }
    return n;
  };
  int run_reacting = 0, run_holding = 0;
  const int reacting = frames_of(true, &run_reacting);
  const int holding = frames_of(false, &run_holding);
  std::printf("render frames: reacting users %d, users who hold %d\n", reacting, holding);
  EXPECT_EQ(run_reacting - reacting, run_holding - holding);  // the set-up frames
}

}  // namespace
}  // namespace procamsim
