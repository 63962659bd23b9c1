#include "eval/report.h"

#include <filesystem>
#include <fstream>
#include <regex>

#include <gtest/gtest.h>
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
