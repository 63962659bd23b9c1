#include "eval/sweep.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "eval/experiment.h"
#include "eval/input_error.h"
#include "eval/scenario.h"

namespace procamsim {
namespace {

namespace fs = std::filesystem;

std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Few trials; fewer under the sanitizers (~8x slower), the same code paths.
#ifdef PROCAMSIM_SANITIZED
constexpr const char* kTrials =
    "  trials.touch_trials: 1\n  trials.hover_trials: 1\n  trials.near_miss_trials: 1\n";
#else
constexpr const char* kTrials =
    "  trials.touch_trials: 3\n  trials.hover_trials: 2\n  trials.near_miss_trials: 2\n";
#endif

class SweepTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("procamsim_sweep_test_" +
             std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  // A sweep over poi_click_paper with few trials and users who do not react.
  fs::path Write(const std::string& body, const std::string& reacts = "false") {
    const fs::path f = root_ / "s.yaml";
    std::ofstream(f) << "name: t\nbase: " << fs::absolute("scenarios/poi_click_paper.yaml").string()
                     << "\nset:\n"
                     << kTrials
                     << "  trials.drag_trials: 0\n"
                        "  trials.user: {reacts: "
                     << reacts << "}\n"
                     << body;
    return f;
  }
  fs::path root_;
};

TEST_F(SweepTest, AGridSetsEveryCombinationAtItsPathAndSharesOneRunPerSeed) {
  const SweepPlan plan =
      LoadSweep(Write("  trials.detectors: [{poi: {}}]\n"
                      "grid:\n  trials.detectors[0].poi.band_low_mm: [3, 5]\n"
                      "  trials.detectors[0].poi.min_pixels: {from: 100, to: 200, steps: 3}\n"
                      "seeds: [41, 7]\n")
                    .string());
  ASSERT_EQ(plan.points.size(), 6u);
  EXPECT_EQ(plan.parameters[1], "trials.detectors[0].poi.min_pixels");
  // The last parameter fastest.
  EXPECT_EQ(plan.points[0].values, (std::vector<std::string>{"3", "100"}));
  EXPECT_EQ(plan.points[1].values, (std::vector<std::string>{"3", "150"}));
  EXPECT_EQ(plan.points[5].values, (std::vector<std::string>{"5", "200"}));
  EXPECT_EQ(plan.points[4].tree["trials"]["detectors"][0]["poi"]["min_pixels"].as<int>(), 150);
  EXPECT_EQ(plan.points[4].tree["trials"]["drag_trials"].as<int>(), 0);
  ASSERT_EQ(plan.units.size(), 2u);  // one shared run per seed
  EXPECT_TRUE(plan.units[0].shared);
  EXPECT_EQ(plan.units[0].points.size(), 6u);
  EXPECT_EQ(plan.units[0].seed, 41u);
  EXPECT_EQ(plan.units[1].seed, 7u);
  EXPECT_EQ(plan.hash.size(), 16u);
}

// Users who react to the first detector's highlight move as it lets them:
// the frames depend on the detector, so every point runs on its own.
TEST_F(SweepTest, ReactingUsersGetARunPerPoint) {
  const SweepPlan plan = LoadSweep(
      Write("  trials.detectors: [{poi: {}}]\ngrid:\n  trials.detectors[0].poi.min_pixels: [100, "
            "150]\n",
            "true")
          .string());
  ASSERT_EQ(plan.units.size(), 2u);
  EXPECT_FALSE(plan.units[0].shared);
  EXPECT_EQ(plan.units[1].points, std::vector<int>{1});
}

TEST_F(SweepTest, ABadPointIsRefusedAtTheSweepsLineBeforeAnyRun) {
  const fs::path f = Write(
      "  trials.detectors: [{poi: {}}]\ngrid:\n  trials.detectors[0].poi.min_pixels: [100, "
      "lots]\n");
  try {
    LoadSweep(f.string());
    FAIL() << "accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(f.string() + ":11:45:"), std::string::npos) << m;
    EXPECT_NE(m.find("point 1 (trials.detectors[0].poi.min_pixels = lots)"), std::string::npos)
        << m;
  }
  const fs::path g = Write("grid:\n  trials.detectors[2].poi.min_pixels: [100]\n");
  EXPECT_THROW(LoadSweep(g.string()), InputError);
  const fs::path h = Write("grid:\n  trials..x: [1]\n");
  EXPECT_THROW(LoadSweep(h.string()), InputError);
}

// The exactness of render-once: each point's metrics from the shared run are
// those of a run of its own scenario (poi with two settings and Wilson's
// baseline side by side; the last differs from the first only in Tf and
// debouncing, and decides on the first's measurement of each frame), and the shards merge to the
// bytes of one run.
TEST_F(SweepTest, SharedRunsGiveEachPointItsOwnRunsMetricsAndShardsMergeByteForByte) {
  const SweepPlan plan = LoadSweep(
      Write("points:\n  - {trials.detectors: [poi]}\n"
            "  - {trials.detectors: [{poi: {band_low_mm: 3, min_pixels: 100}}]}\n"
            "  - {trials.detectors: [{wilson2010: {near_mm: 12}}, {poi: {}, label: p2}]}\n"
            "  - {trials.detectors: [{poi: {min_pixels: 90, press_frames: 1}}]}\n"
            "seeds: [41, 5]\nobjective: {maximize: click_tpr, subject_to: {click_tnr: {min: 0}}}\n"
            "curve: {x: click_tnr, y: click_tpr}\n")
          .string());
  ASSERT_EQ(plan.units.size(), 2u);
  ASSERT_EQ(plan.units[0].points.size(), 4u);
  const fs::path whole = root_ / "whole";
  const SweepRunReport r = RunSweep(plan, whole.string(), 1, 1, 2, false);
  EXPECT_EQ(r.run, 2);
  EXPECT_TRUE(r.complete);
  const nlohmann::json unit = nlohmann::json::parse(Read(whole / "units/u000000.json"));
  ThreadPool pool(2);
  for (int p = 0; p < 4; ++p) {
    Scenario sc = LoadScenarioFromTree(plan.points[size_t(p)].tree, plan.base);
    sc.seed = 41;
    RunStats stats;
    Metrics own = RunExperiment(sc, pool, false, &stats);
    for (auto it = own.begin(); it != own.end();)
      it = it->first.rfind("click_tpr_tf", 0) == 0 ? own.erase(it) : std::next(it);
    const nlohmann::json& got = unit["runs"][size_t(p)]["metrics"];
    EXPECT_EQ(got.size(), own.size()) << "point " << p << ": " << got.dump();
    for (const auto& [k, v] : own) {
      ASSERT_TRUE(got.contains(k)) << "point " << p << " lacks " << k;
      EXPECT_EQ(got[k].get<double>(), v) << "point " << p << " " << k;
    }
    if (p == 2) EXPECT_TRUE(got.contains("p2.click_tpr"));
  }
  // Run again: nothing to do.
  EXPECT_EQ(RunSweep(plan, whole.string(), 1, 1, 2, false).skipped, 2);
  // Two shards, each in its own directory, merged.
  const SweepRunReport a = RunSweep(plan, (root_ / "a").string(), 1, 2, 1, false);
  EXPECT_EQ(a.run, 1);
  EXPECT_FALSE(a.complete);
  EXPECT_FALSE(fs::exists(root_ / "a/results.csv"));
  RunSweep(plan, (root_ / "b").string(), 2, 2, 1, false);
  EXPECT_EQ(MergeSweeps({(root_ / "a").string(), (root_ / "b").string()}, (root_ / "m").string()),
            2);
  for (const char* f : {"results.csv", "summary.json", "curve.csv", "plan.json",
                        "units/u000000.json", "units/u000001.json", ".procamsim-sweep"})
    EXPECT_EQ(Read(root_ / "m" / f), Read(whole / f)) << f;
  const nlohmann::json s = nlohmann::json::parse(Read(whole / "summary.json"));
  ASSERT_FALSE(s["best_point"].is_null());
  double best = -1;
  for (const auto& p : s["points"]) best = std::max(best, p["metrics"]["click_tpr"].get<double>());
  EXPECT_EQ(s["best_point"]["metrics"]["click_tpr"].get<double>(), best);
  // A merge missing a unit writes nothing; a corrupt unit file is refused,
  // naming it; a user's file named like a partial is left alone.
  EXPECT_THROW(MergeSweeps({(root_ / "a").string()}, (root_ / "m2").string()), InputError);
  EXPECT_FALSE(fs::exists(root_ / "m2"));
  std::ofstream(root_ / "a/.notes.partial-99999") << "mine";
  {
    nlohmann::json u = nlohmann::json::parse(Read(root_ / "a/units/u000000.json"));
    u["runs"] = nlohmann::json::array();
    std::ofstream(root_ / "a/units/u000000.json") << u.dump();
  }
  try {
    RunSweep(plan, (root_ / "a").string(), 1, 2, 1, false);
    ADD_FAILURE() << "a corrupt unit was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("u000000.json"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::exists(root_ / "a/.notes.partial-99999"));
  // Another plan may not add its units to this directory.
  const SweepPlan other = LoadSweep(Write("points:\n  - {trials.detectors: [poi]}\n").string());
  EXPECT_THROW(RunSweep(other, whole.string(), 1, 1, 1, false), InputError);
}

}  // namespace
}  // namespace procamsim
