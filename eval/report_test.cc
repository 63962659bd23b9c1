#include "eval/report.h"

#include <filesystem>
#include <fstream>
#include <regex>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "eval/input_error.h"

namespace procamsim {
namespace {

namespace fs = std::filesystem;

int Count(const std::string& s, const std::string& what) {
  int n = 0;
  for (size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

class ReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / "procamsim_report_test";
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path root_;
};

// A regress --out directory: each scenario's metrics become its section, the
// paper rows of the ones that reproduce a published figure come first, and
// the metric names give the plots (error against points, against distance).
TEST_F(ReportTest, ARegressDirectoryGivesPaperRowsMetricTablesAndPlots) {
  fs::create_directories(root_ / "depth_accuracy_kinect_v1");
  std::ofstream(root_ / "depth_accuracy_kinect_v1/metrics.json")
      << R"({"scenario": "depth_accuracy_kinect_v1", "seed": 3, "experiment": "depth_accuracy",
            "metrics": {"noise_std_mm_at_1m": 1.9, "noise_std_mm_at_2m": 5.9,
                        "noise_std_mm_at_3m": 13.8, "worst_mean_abs_error_mm": 1.7}})";
  fs::create_directories(root_ / "dlt");
  std::ofstream(root_ / "dlt/metrics.json")
      << R"({"scenario": "mine", "metrics": {"true_rms_px_n10": 2.2, "true_rms_px_n20": 0.97,
            "true_rms_px_n30": 0.9}})";
  cv::imwrite((root_ / "dlt/depth_0000.png").string(), cv::Mat1w(48, 64, uint16_t(1000)));
  ReportSummary sum;
  const std::string html = BuildReport(root_.string(), &sum);
  EXPECT_EQ(sum.scenarios, 2);
  EXPECT_EQ(sum.paper_rows, 4);  // the three noise figures and the ground-plane error
  EXPECT_EQ(sum.plots, 2);
  EXPECT_EQ(sum.frames, 1);
  EXPECT_EQ(Count(html, "<svg class=\"plot\""), 2);
  EXPECT_NE(html.find("14.04 mm"), std::string::npos);  // Nguyen's figure at 3 m beside ours
  EXPECT_NE(html.find("<td>13.8</td>"), std::string::npos);
  EXPECT_NE(html.find("Calibration error against the number of points"), std::string::npos);
  EXPECT_NE(html.find("data:image/png;base64,iVBORw0KGgo"), std::string::npos);  // a PNG's magic
  EXPECT_EQ(html.find("http://"), html.find("http://www.w3.org/2000/svg"));      // no fetch
}

// A sweep of named parts: each part's best with its values, the objective
// and the constraint against each numeric parameter (a series per setting of
// the others, the part in the title), the part column; a run's latency
// survival gives its histogram (the survival's drop per bin).
TEST_F(ReportTest, ASweepOfPartsGetsParameterPlotsAndARunItsLatencyHistogram) {
  fs::create_directories(root_ / "sweep");
  std::ofstream(root_ / "sweep/.procamsim-sweep") << "plan";
  std::ofstream(root_ / "sweep/summary.json") << R"({"sweep": "s", "base": "b.yaml",
    "parameters": ["d[0].poi.t1", "d[0].poi.tf", "d[0].w.near"], "seeds": [1],
    "objective": {"maximize": "click_tpr", "subject_to": {"click_tnr": {"min": 0.9}}},
    "points": [
      {"point": 0, "part": "poi", "values": {"d[0].poi.t1": "3", "d[0].poi.tf": "100"},
       "metrics": {"click_tpr": 0.7, "click_tnr": 0.95}},
      {"point": 1, "part": "poi", "values": {"d[0].poi.t1": "3", "d[0].poi.tf": "150"},
       "metrics": {"click_tpr": 0.6, "click_tnr": 0.99}},
      {"point": 2, "part": "poi", "values": {"d[0].poi.t1": "5", "d[0].poi.tf": "100"},
       "metrics": {"click_tpr": 0.65, "click_tnr": 0.96}},
      {"point": 3, "part": "poi", "values": {"d[0].poi.t1": "5", "d[0].poi.tf": "150"},
       "metrics": {"click_tpr": 0.55, "click_tnr": 0.99}},
      {"point": 4, "part": "w", "values": {"d[0].w.near": "14"},
       "metrics": {"click_tpr": 0.2, "click_tnr": 1}},
      {"point": 5, "part": "w", "values": {"d[0].w.near": "20"},
       "metrics": {"click_tpr": 0.6, "click_tnr": 0.8}}],
    "feasible_points": 3,
    "best_point": {"point": 1, "part": "poi", "values": {}, "metrics": {}},
    "best_by_part": {"poi": {"point": 1, "part": "poi",
                             "values": {"d[0].poi.t1": "3", "d[0].poi.tf": "150"},
                             "metrics": {"click_tpr": 0.6, "click_tnr": 0.99}},
                     "w": {"point": 4, "values": {"d[0].w.near": "14"},
                           "metrics": {"click_tpr": 0.2, "click_tnr": 1}}}})";
  fs::create_directories(root_ / "run");
  std::ofstream(root_ / "run/metrics.json")
      << R"({"scenario": "mine", "metrics": {"click_tpr": 0.5}})";
  // Half the touches clicked at 60-70 ms, a quarter at 90-100 ms.
  {
    std::ofstream c(root_ / "run/latency_survival.csv");
    c << "detector,ms_since_contact,share_not_clicked\n";
    for (int ms = 0; ms <= 200; ms += 10)
      c << "poi," << ms << "," << (ms < 70 ? 1.0 : ms < 100 ? 0.5 : 0.25) << "\n";
  }
  ReportSummary sum;
  const std::string html = BuildReport(root_.string(), &sum);
  // click_tpr and click_tnr against t1, tf (part poi) and near (part w).
  for (const char* t : {"click_tpr against t1 (part poi)", "click_tpr against tf (part poi)",
                        "click_tnr against near (part w)", "click_tnr against tf (part poi)"})
    EXPECT_NE(html.find(t), std::string::npos) << t;
  EXPECT_NE(html.find(">tf 100<"), std::string::npos);  // a series per setting of the other
  EXPECT_NE(html.find("best of part poi: point 1 (t1 3, tf 150: click_tpr 0.6, click_tnr 0.99)"),
            std::string::npos);
  EXPECT_NE(html.find("<td>poi</td>"), std::string::npos);  // the part column
  // The histogram: 0.5 in the bin from 60 ms, 0.25 from 90 ms, drawn 60..100.
  const size_t h = html.find("Latency histogram: touches first clicked in each 10 ms");
  ASSERT_NE(h, std::string::npos);
  EXPECT_NE(html.find("Touches not yet clicked against the time since contact"), std::string::npos);
  EXPECT_EQ(sum.plots, 6 + 2);
}

// A poi_click render: a touch clicked, a touch missed and a hover clicked
// are drawn over their depth frames, captioned with the click's distance
// from the true fingertip; a trial with no such frame shows none.
TEST_F(ReportTest, APoiRenderShowsItsDetectionsAgainstTheTruth) {
  const fs::path r = root_ / "render";
  fs::create_directories(r);
  // trial, frame, kind, in contact, a click-down (its plate point x offset from the pad, m)
  struct F {
    int trial, frame;
    const char* kind;
    bool contact, down;
    double dx;
  };
  const F frames[] = {{0, 0, "touch", false, false, 0},
                      {0, 1, "touch", true, true, 0.012},
                      {1, 0, "touch", true, false, 0},
                      {2, 0, "hover", false, true, 0.0},
                      {3, 0, "hover", false, false, 0}};
  for (size_t i = 0; i < std::size(frames); ++i) {
    const F& f = frames[i];
    char n[8];
    std::snprintf(n, sizeof n, "%04zu", i);
    cv::Mat1w depth(96, 128, uint16_t(1000));
    depth(cv::Rect(40, 30, 20, 20)) = 950;
    cv::imwrite((r / ("depth_" + std::string(n) + ".png")).string(), depth);
    cv::imwrite((r / ("hand_mask_" + std::string(n) + ".png")).string(), cv::Mat1b(depth == 950));
    nlohmann::json t = {{"trial", f.trial},
                        {"trial_frame", f.frame},
                        {"trial_kind", f.kind},
                        {"in_contact", f.contact},
                        {"index_pad_world_m", {0.1, 0.21, 0.024}},
                        {"target_world_m", {0.1, 0.2, 0.02}},
                        {"index_pad_depth_px", {50, 40}},
                        {"target_depth_px", {52, 41}},
                        {"detector", "poi"},
                        {"detections", nlohmann::json::array()}};
    if (f.down)
      t["detections"].push_back({{"kind", "down"},
                                 {"button", 4},
                                 {"menu_px", {10, 20}},
                                 {"plate_world_m", {0.1 + f.dx, 0.2, 0.02}},
                                 {"depth_px", {55, 40}}});
    std::ofstream(r / ("truth_" + std::string(n) + ".json")) << t.dump();
  }
  ReportSummary sum;
  const std::string html = BuildReport(r.string(), &sum);
  const size_t at = html.find("<h3>Detections against truth</h3>");
  ASSERT_NE(at, std::string::npos);
  const std::string section = html.substr(at);
  EXPECT_EQ(Count(section, "<figure"), 3);
  EXPECT_NE(section.find("truth_0001: trial 0, frame 1: a touch, clicked; poi down on button 4, "
                         "12.0 mm from the target"),
            std::string::npos);
  EXPECT_NE(section.find("truth_0002: trial 1, frame 0: a touch the detector missed"),
            std::string::npos);
  EXPECT_NE(section.find("truth_0003: trial 2, frame 0: a click without a touch (a hover); poi "
                         "down on button 4, 0.0 mm from the target"),
            std::string::npos);
  EXPECT_EQ(section.find("truth_0004"), std::string::npos);  // a hover not clicked: not shown
  EXPECT_EQ(sum.frames, 3 + 3);  // three sample depth frames, three with detections
  // Bad truth files are named: not JSON, a wrong type, nested too deep, a
  // trial out of range; a depth frame that is not a PNG is refused.
  const auto refused = [&](const std::string& file, const std::string& text,
                           const std::string& says) {
    std::ofstream(r / file, std::ios::binary | std::ios::trunc) << text;
    try {
      BuildReport(r.string(), &sum);
      ADD_FAILURE() << file << " was read: " << text.substr(0, 60);
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
    fs::remove(r / file);
  };
  refused("truth_0005.json", "{not json", "not valid JSON");
  refused("truth_0005.json", R"({"trial": 9, "trial_kind": 5, "detections": []})",
          "unexpected content");
  refused("truth_0005.json", R"({"trial": 1099511627776, "detections": []})", "[0, 10^9]");
  refused("truth_0005.json",
          "{\"trial\": 9, \"detections\": [], \"x\": " + std::string(100000, '[') +
              std::string(100000, ']') + "}",
          "nested more than 64 deep");
  refused("depth_0001.png", "II*\0\0\0\0\0\0\0\0\0IHDR\0\0\0\x10\0\0\0\x10xxxx", "not a PNG");
  // Past frame 9999 the numbers keep their order: truth_10000 comes after truth_9999.
  fs::remove_all(r);
  fs::create_directories(r);
  for (const std::string n : {"9999", "10000"}) {
    cv::imwrite((r / ("depth_" + n + ".png")).string(), cv::Mat1w(48, 64, uint16_t(1000)));
    std::ofstream(r / ("truth_" + n + ".json"))
        << nlohmann::json({{"trial", 0},
                           {"trial_frame", n == "9999" ? 1 : 2},
                           {"trial_kind", "touch"},
                           {"in_contact", true},
                           {"detections", {{{"kind", "down"}, {"button", 0}}}}})
               .dump();
  }
  const std::string later = BuildReport(r.string(), &sum);
  EXPECT_NE(later.find("truth_9999: trial 0, frame 1: a touch, clicked"), std::string::npos);
  EXPECT_EQ(later.find("truth_10000: trial 0"), std::string::npos);
}

TEST_F(ReportTest, NothingToReportOrACorruptMetricsFileIsRefused) {
  ReportSummary sum;
  EXPECT_THROW(BuildReport(root_.string(), &sum), InputError);
  EXPECT_THROW(BuildReport((root_ / "missing").string(), &sum), InputError);
  std::ofstream(root_ / "metrics.json") << "{\"metrics\": ";
  try {
    BuildReport(root_.string(), &sum);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("metrics.json"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace procamsim
