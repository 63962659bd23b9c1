#include "eval/experiment.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "eval/input_error.h"

namespace procamsim {
namespace {

namespace fs = std::filesystem;

// The shipped scenarios dispatch to their runners; render writes what it says.
TEST(ExperimentTest, RenderWritesTheRequestedFramesOfEachKind) {
  ThreadPool pool(2);
  for (const auto& [file, first] : std::vector<std::pair<std::string, std::string>>{
           {"scenarios/depth_accuracy_kinect_v1.yaml", "depth_0000.png"},
           {"scenarios/aruco_homography_indoor.yaml", "color_0000.png"}}) {
    const Scenario sc = LoadScenario(file);
    const fs::path dir = fs::temp_directory_path() / ("procamsim_experiment_test_" + sc.name);
    OutputDir out(dir.string());
    EXPECT_EQ(RenderExperiment(sc, 2, pool, out, false), 2);
    out.Commit();
    EXPECT_TRUE(fs::exists(dir / first)) << file;
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 2 * 4) << file;
    fs::remove_all(dir);
  }
  const Scenario dlt = LoadScenario("scenarios/calib_dlt_disks.yaml");
  OutputDir out((fs::temp_directory_path() / "procamsim_experiment_test_dlt").string());
  EXPECT_THROW(RenderExperiment(dlt, 1, pool, out, false), InputError);
}

}  // namespace
}  // namespace procamsim
