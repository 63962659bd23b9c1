#include "eval/landmark_model.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/util/testing.h"

namespace procamsim {
namespace {

// A hand in the image: wrist at (300, 400), middle MCP straight up (u = -y), palm width 50 px
// with the index MCP on the left (v = -x).
std::array<Eigen::Vector2d, 21> Truth() {
  std::array<Eigen::Vector2d, 21> p;
  for (auto& q : p) q = {300, 330};
  p[0] = {300, 400};
  p[9] = {300, 320};
  p[5] = {275, 325};
  p[17] = {325, 325};
  p[8] = {280, 250};
  p[4] = {240, 300};
  return p;
}

TEST(LandmarkModel, ZeroModelIsTheTruth) {
  LandmarkModel m({}, 30, 1);
  const auto truth = Truth();
  for (int f = 0; f < 50; ++f) {
    const auto h = m.Detect(truth, 0.3, f);
    ASSERT_TRUE(h);
    for (size_t i = 0; i < 21; ++i) {
      EXPECT_FLOAT_EQ(h->px[i].x, float(truth[i].x()));
      EXPECT_FLOAT_EQ(h->px[i].y, float(truth[i].y()));
    }
  }
}

TEST(LandmarkModel, BiasIsInPalmWidthsInTheHandsFrameBlendedByPinchWeight) {
  LandmarkModelParams p;
  p.bias_open[8] = {0.1, 0};    // 5 px towards the fingers (image -y)
  p.bias_pinch[8] = {0, 0.2};   // 10 px towards the index side (image -x)
  LandmarkModel m(p, 30, 1);
  const auto truth = Truth();
  const auto open = m.Detect(truth, 0, 0), half = m.Detect(truth, 0.5, 1);
  EXPECT_NEAR(open->px[8].x, 280, 1e-4);
  EXPECT_NEAR(open->px[8].y, 245, 1e-4);
  EXPECT_NEAR(half->px[8].x, 275, 1e-4);
  EXPECT_NEAR(half->px[8].y, 247.5, 1e-4);
  EXPECT_NEAR(half->px[0].x, 300, 1e-4);  // other landmarks untouched
}

// A still hand's jitter: its stationary std and lag-1 correlation come out as set.
TEST(LandmarkModel, JitterHasTheStdAndCorrelationItWasGiven) {
  LandmarkModelParams p;
  p.still_std = {0.04, 0.02};
  p.still_rho = 0.8;
  LandmarkModel m(p, 30, 42);
  const auto truth = Truth();
  const int n = 40000;
  std::vector<double> x(n), y(n);
  for (int f = 0; f < n; ++f) {
    const auto h = m.Detect(truth, 0, f);
    x[size_t(f)] = -(h->px[0].y - 400) / 50;  // u = -image y
    y[size_t(f)] = -(h->px[0].x - 300) / 50;  // v = -image x
  }
  double sx = 0, sy = 0, c = 0, c0 = 0;
  for (int f = 0; f < n; ++f) sx += x[size_t(f)] * x[size_t(f)], sy += y[size_t(f)] * y[size_t(f)];
  for (int f = 1; f < n; ++f) c += x[size_t(f)] * x[size_t(f) - 1], c0 += x[size_t(f) - 1] * x[size_t(f) - 1];
  EXPECT_NEAR(std::sqrt(sx / n), 0.04, 0.04 * 0.05);
  EXPECT_NEAR(std::sqrt(sy / n), 0.02, 0.02 * 0.05);
  EXPECT_NEAR(c / c0, 0.8, 0.02);
}

TEST(LandmarkModel, MissesComeInRunsAtTheStationaryRate) {
  LandmarkModelParams p;
  p.p_hit_to_miss = 0.05, p.p_miss_to_hit = 0.5;
  LandmarkModel m(p, 30, 3);
  const auto truth = Truth();
  int misses = 0, runs = 0;
  bool prev = true;
  const int n = 100000;
  for (int f = 0; f < n; ++f) {
    const bool found = m.Detect(truth, 0, f).has_value();
    misses += !found;
    runs += !found && prev;
    prev = found;
  }
  EXPECT_NEAR(double(misses) / n, 0.05 / 0.55, 0.005);
  EXPECT_NEAR(double(misses) / runs, 2.0, 0.1);  // mean run of misses 1 / p_miss_to_hit
}

// The pose error stays put while the hand is still and decorrelates as it moves: rho per
// motion_per_frame of motion.
TEST(LandmarkModel, PoseErrorAdvancesWithTheHandsMotion) {
  LandmarkModelParams p;
  p.common_std = {0.05, 0.05}, p.common_rho = 0.7, p.motion_per_frame = 0.1;
  LandmarkModel still(p, 30, 8), moving(p, 30, 8);
  const auto truth = Truth();
  const auto first = still.Detect(truth, 0, 0);
  for (int f = 1; f < 50; ++f) EXPECT_EQ(still.Detect(truth, 0, f)->px[0], first->px[0]);
  // Moving 0.1 palm widths (5 px) a frame: lag-1 correlation 0.7 of the error.
  double c = 0, c0 = 0, prev = 0;
  for (int f = 0; f < 40000; ++f) {
    auto t = truth;
    for (auto& q : t) q.x() += 5.0 * f;
    const double x = moving.Detect(t, 0, f)->px[9].y - 320;
    if (f) c += x * prev, c0 += prev * prev;
    prev = x;
  }
  EXPECT_NEAR(c / c0, 0.7, 0.02);
}

// Frames the app dropped do not change a still hand's jitter and misses in the frames it took.
TEST(LandmarkModel, SkippedFramesDoNotChangeTheOthers) {
  LandmarkModelParams p;
  p.still_std = {0.05, 0.05}, p.still_rho = 0.6;
  p.p_hit_to_miss = 0.1;
  LandmarkModel all(p, 30, 9), some(p, 30, 9);
  const auto truth = Truth();
  std::optional<HandLandmarks> a, b;
  for (int f = 0; f <= 7; ++f) a = all.Detect(truth, 0, f);
  b = some.Detect(truth, 0, 2);
  b = some.Detect(truth, 0, 7);
  ASSERT_EQ(a.has_value(), b.has_value());
  if (a) {
    for (size_t i = 0; i < 21; ++i) EXPECT_EQ(a->px[i], b->px[i]);
  }
  EXPECT_THROW(some.Detect(truth, 0, 7), std::logic_error);
}

// A model fitted at 30 fps used at 60: the per-frame correlation is the square root.
TEST(LandmarkModel, CorrelationCarriesToAnotherFrameRate) {
  LandmarkModelParams p;
  p.still_std = {0.05, 0.05}, p.still_rho = 0.81;
  LandmarkModel m(p, 60, 5);
  const auto truth = Truth();
  double c = 0, c0 = 0, prev = 0;
  for (int f = 0; f < 40000; ++f) {
    const double x = m.Detect(truth, 0, f)->px[0].x - 300;
    if (f) c += x * prev, c0 += prev * prev;
    prev = x;
  }
  EXPECT_NEAR(c / c0, 0.9, 0.02);
}

TEST(LandmarkModel, LoadsTheFitsJsonAndNamesWhatIsWrong) {
  const auto dir = std::filesystem::temp_directory_path() / "landmark_model_test";
  std::filesystem::create_directories(dir);
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  std::string pairs = "[";
  for (int i = 0; i < 21; ++i) pairs += std::string(i ? "," : "") + "[0.01, -0.02]";
  pairs += "]";
  std::string stds = "[";
  for (int i = 0; i < 21; ++i) stds += std::string(i ? "," : "") + "[0.01, 0.02]";
  stds += "]";
  const std::string good = "{\"fps\": 30, \"p_hit_to_miss\": 0.01, \"p_miss_to_hit\": 0.4, \"bias_open\": " + pairs +
                           ", \"bias_pinch\": " + pairs + ", \"landmark_std\": " + stds +
                           ", \"common_std\": [0.02, 0.03], \"common_rho\": 0.7, \"landmark_rho\": 0.2, "
                           "\"motion_per_frame\": 0.04, \"still_std\": [0.01, 0.01], \"still_rho\": 0.5}";
  const LandmarkModelParams p = LoadLandmarkModel(write("good.json", good));
  EXPECT_DOUBLE_EQ(p.p_miss_to_hit, 0.4);
  EXPECT_DOUBLE_EQ(p.common_std.y(), 0.03);
  EXPECT_DOUBLE_EQ(p.bias_pinch[20].y(), -0.02);
  const auto expect_error = [&](const std::string& file, const std::string& needle) {
    try {
      LoadLandmarkModel(file);
      ADD_FAILURE() << "no error for " << file;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    }
  };
  expect_error(write("bad.json", "{nope"), "not JSON");
  expect_error(
      write("deep.json", "{\"fps\": " + std::string(200000, '[') + std::string(200000, ']') + "}"),
      "nested more than 64");
  std::string no_rho = good;
  no_rho.replace(no_rho.find("\"common_rho\": 0.7"), 17, "\"common_roh\": 0.7");
  expect_error(write("typo.json", no_rho), "unknown field 'common_roh'");
  std::string big = good;
  big.replace(big.find("\"common_rho\": 0.7"), 17, "\"common_rho\": 1.5");
  expect_error(write("range.json", big), "common_rho");
  expect_error((dir / "missing.json").string(), "cannot read");
  expect_error(dir.string(), "not a regular file");
  std::string typo = good;
  typo.replace(typo.find("\"landmark_rho\""), 14, "\"landmark_roh\"");
  expect_error(write("unknown.json", typo), "unknown field 'landmark_roh'");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace procamsim
