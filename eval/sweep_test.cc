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
  EXPECT_EQ(plan.hash.size(), 32u);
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
            "  - {trials.detectors: [{wilson2010: {near_mm: 12, min_blob_px: 40, press_frames: "
            "1}}]}\n"
            "seeds: [41, 5]\nobjective: {maximize: click_tpr, subject_to: {click_tnr: {min: 0}}}\n"
            "curve: {x: click_tnr, y: click_tpr}\n")
          .string());
  ASSERT_EQ(plan.units.size(), 2u);
  ASSERT_EQ(plan.units[0].points.size(), 5u);
  const fs::path whole = root_ / "whole";
  const SweepRunReport r = RunSweep(plan, whole.string(), 1, 1, 2, false);
  EXPECT_EQ(r.run, 2);
  EXPECT_TRUE(r.complete);
  const nlohmann::json unit = nlohmann::json::parse(Read(whole / "units/u000000.json"));
  ThreadPool pool(2);
  for (int p = 0; p < 5; ++p) {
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
    if (p == 2) {
      EXPECT_TRUE(got.contains("p2.click_tpr"));
    }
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

// Points of an experiment that is not shared in one run (tabletop_fingertips)
// that differ only in algorithm keys share their frames in memory: the first
// renders, the others read, and each point's metrics are its own run's.
TEST_F(SweepTest, PointsThatDifferOnlyInAlgorithmKeysShareFramesInMemory) {
  const fs::path f = root_ / "f.yaml";
  std::ofstream(f)
      << "name: f\nbase: " << fs::absolute("scenarios/tabletop_fingertips.yaml").string()
      << "\nset: {trials.trials: 8}\n"  // (fewer: a seed may draw no open hand)
      << "points:\n  - {trials.detector.pinch_threshold_mm: 20, trials.hand.scale: 1}\n"
         "  - {trials.detector.pinch_threshold_mm: 40, trials.hand.scale: 1}\n"
         "  - {trials.detector.pinch_threshold_mm: 20, trials.hand.scale: 1.1}\n"
         "seeds: [3, 4]\n";
  const SweepPlan plan = LoadSweep(f.string());
  ASSERT_EQ(plan.units.size(), 6u);
  const SweepRunReport r = RunSweep(plan, (root_ / "out").string(), 1, 1, 2, false);
  const int trials = plan.points[0].tree["trials"]["trials"].as<int>();
  EXPECT_EQ(r.memory_trials_kept, 2 * trials);  // points 0 and 1, per seed; point 2 renders alone
  EXPECT_EQ(r.memory_trials_read, 2 * trials);
  EXPECT_EQ(r.memory_trials_over_budget, 0);
  ThreadPool pool(2);
  for (size_t u = 0; u < plan.units.size(); ++u) {
    const nlohmann::json unit = nlohmann::json::parse(
        Read(root_ / "out" / "units" / ("u00000" + std::to_string(u) + ".json")));
    Scenario sc =
        LoadScenarioFromTree(plan.points[size_t(plan.units[u].points[0])].tree, plan.base);
    sc.seed = plan.units[u].seed;
    RunStats stats;
    const Metrics own = RunExperiment(sc, pool, false, &stats);
    const nlohmann::json& got = unit["runs"][0]["metrics"];
    EXPECT_EQ(got.size(), own.size()) << "unit " << u;
    for (const auto& [k, v] : own) EXPECT_EQ(got.value(k, -1.0), v) << "unit " << u << " " << k;
  }
}

// Every sweep shipped in scenarios/sweeps/ loads (its points checked).
TEST(SweepExamplesTest, EveryShippedSweepLoads) {
  int n = 0;
  for (const auto& e : fs::directory_iterator("scenarios/sweeps")) {
    if (e.path().extension() != ".yaml") continue;
    SCOPED_TRACE(e.path().string());
    const SweepPlan plan = LoadSweep(e.path().string());
    EXPECT_FALSE(plan.points.empty());
    ++n;
  }
  EXPECT_GE(n, 4);
}

// grids: a union of named grids, each with its own set: on top of the
// sweep's; columns shared by name, "" where a part does not vary one; one
// shared run for all; the best point of each part beside the best overall.
TEST_F(SweepTest, GridsAreTheUnionOfTheirPartsAndEachPartGetsItsBestPoint) {
  const SweepPlan plan = LoadSweep(
      Write("grids:\n"
            "  - name: poi\n    set: {trials.detectors: [{poi: {}}]}\n"
            "    grid: {'trials.detectors[0].poi.min_pixels': [100, 200]}\n"
            "  - name: wilson\n    set: {trials.detectors: [{wilson2010: {}}]}\n"
            "    grid: {'trials.detectors[0].wilson2010.near_mm': [14, 20]}\n"
            "  - name: poi_t1\n    set: {trials.detectors: [{poi: {}}]}\n"
            "    grid:\n      trials.detectors[0].poi.band_low_mm: [3]\n"
            "      trials.detectors[0].poi.min_pixels: [120]\n"
            // A cap that some points pass and some do not (TNR is 1 at these few trials).
            "seeds: [41]\nobjective: {maximize: click_tpr, subject_to: {click_tpr: {max: 0.9}}}\n")
          .string());
  ASSERT_EQ(plan.points.size(), 5u);
  EXPECT_EQ(plan.parameters, (std::vector<std::string>{"trials.detectors[0].poi.min_pixels",
                                                       "trials.detectors[0].wilson2010.near_mm",
                                                       "trials.detectors[0].poi.band_low_mm"}));
  EXPECT_EQ(plan.points[1].values, (std::vector<std::string>{"200", "", ""}));
  EXPECT_EQ(plan.points[2].values, (std::vector<std::string>{"", "14", ""}));
  EXPECT_EQ(plan.points[4].values, (std::vector<std::string>{"120", "", "3"}));
  EXPECT_EQ(plan.points[0].part, "poi");
  EXPECT_EQ(plan.points[3].part, "wilson");
  EXPECT_EQ(plan.points[3].tree["trials"]["detectors"][0]["wilson2010"]["near_mm"].as<int>(), 20);
  EXPECT_FALSE(plan.points[3].tree["trials"]["detectors"][0]["poi"].IsDefined());
  EXPECT_EQ(plan.points[4].tree["trials"]["detectors"][0]["poi"]["band_low_mm"].as<int>(), 3);
  EXPECT_EQ(plan.points[4].tree["trials"]["drag_trials"].as<int>(), 0);  // the sweep's set:
  ASSERT_EQ(plan.units.size(), 1u);
  EXPECT_EQ(plan.units[0].points.size(), 5u);
  const fs::path d = root_ / "g";
  ASSERT_TRUE(RunSweep(plan, d.string(), 1, 1, 2, false).complete);
  const std::string csv = Read(d / "results.csv");
  EXPECT_EQ(csv.rfind("point,seed,part,trials.detectors[0].poi.min_pixels,", 0), 0u) << csv;
  EXPECT_NE(csv.find("\n2,41,wilson,,14,,"), std::string::npos) << csv;
  const nlohmann::json s = nlohmann::json::parse(Read(d / "summary.json"));
  EXPECT_EQ(s["points"][2]["part"], "wilson");
  EXPECT_EQ(s["points"][2]["values"].size(), 1u);  // only what its part varies
  // Each part's best, recomputed from the points' means.
  int feasible = 0;
  for (const std::string part : {"poi", "wilson", "poi_t1"}) {
    int best = -1;
    double best_tpr = -1;
    for (const auto& p : s["points"]) {
      if (p["part"] != part || p["metrics"]["click_tpr"].get<double>() > 0.9) continue;
      ++feasible;
      if (p["metrics"]["click_tpr"].get<double>() > best_tpr)
        best_tpr = p["metrics"]["click_tpr"].get<double>(), best = p["point"].get<int>();
    }
    if (best < 0) {
      EXPECT_TRUE(s["best_by_part"][part].is_null()) << part;
    } else {
      EXPECT_EQ(s["best_by_part"][part]["point"].get<int>(), best) << part;
    }
  }
  EXPECT_EQ(s["feasible_points"].get<int>(), feasible);
  EXPECT_FALSE(s.contains("parts"));
  // Merged from itself: the parts are part of the plan.
  EXPECT_EQ(MergeSweeps({d.string()}, (root_ / "m").string()), 1);
  EXPECT_EQ(Read(root_ / "m/summary.json"), Read(d / "summary.json"));
  // Bad parts, each at its line.
  auto refused = [&](const std::string& body, const std::string& what) {
    try {
      LoadSweep(Write(body).string());
      ADD_FAILURE() << "accepted: " << body;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("s.yaml:"), std::string::npos) << e.what();
    }
  };
  refused("grids:\n  - {name: a, grd: {trials.min_pixels: [1]}}\n", "did you mean 'grid'");
  refused("grids:\n  - {grid: {trials.min_pixels: [100]}}\n", "a part needs name:");
  refused(
      "grids:\n  - {name: a, grid: {trials.min_pixels: [100]}}\n"
      "  - {name: a, grid: {trials.min_pixels: [200]}}\n",
      "part 'a' named twice");
  refused("grids:\n  - {name: a, set: {trials.min_pixels: 1}, grid: {trials.min_pixels: [100]}}\n",
          "also in this part's set:");
  refused("grids:\n  - {name: a, set: {trials.drag_trials: 1}, grid: {trials.min_pixels: [100]}}\n",
          "also in the sweep's set:");
  refused("grids:\n  - {name: a, grid: {trials.min_pixels: [lots]}}\n", "point 0 (part a");
  refused("grid: {trials.min_pixels: [1]}\ngrids:\n  - {name: a, grid: {trials.x: [1]}}\n",
          "exactly one of");
}

// A metric the first unit lacks (its detector never clicks: no latency) but
// another has is not a misspelling: the sweep runs every unit and scores.
TEST_F(SweepTest, AMetricTheFirstUnitLacksIsFoundInTheOthers) {
  const SweepPlan plan = LoadSweep(
      Write("grids:\n"
            "  - {name: never, set: {trials.detectors: [{poi: {}}], trials.plate_rotation_deg: "
            "10}, grid: {'trials.detectors[0].poi.min_pixels': [1000000]}}\n"
            "  - {name: normal, set: {trials.detectors: [{poi: {}}], trials.plate_rotation_deg: "
            "20}, grid: {'trials.detectors[0].poi.min_pixels': [100]}}\n"
            "objective: {minimize: latency_ms_mean}\n")
          .string());
  ASSERT_EQ(plan.units.size(), 2u);
  const SweepRunReport r = RunSweep(plan, (root_ / "o").string(), 1, 1, 2, false);
  EXPECT_TRUE(r.complete);
  const nlohmann::json s = nlohmann::json::parse(Read(root_ / "o/summary.json"));
  EXPECT_FALSE(s["points"][0]["metrics"].contains("latency_ms_mean"));
  EXPECT_EQ(s["best_point"]["point"], 1);
  // A misspelt metric still fails after the first unit, naming the likely one.
  const SweepPlan typo = LoadSweep(
      Write("  trials.detectors: [{poi: {}}]\ngrid: {'trials.detectors[0].poi.min_pixels': "
            "[100]}\nobjective: {maximize: click_tpx}\n")
          .string());
  try {
    RunSweep(typo, (root_ / "t").string(), 1, 1, 2, false);
    ADD_FAILURE() << "a misspelt objective was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'click_tpr'"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace procamsim
