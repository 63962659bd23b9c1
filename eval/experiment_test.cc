#include "eval/experiment.h"

#include <filesystem>

#include <gtest/gtest.h>

namespace procamsim {
namespace {

namespace fs = std::filesystem;

// The shipped scenarios dispatch to their runners; render writes what it says.
TEST(ExperimentTest, RenderWritesTheRequestedFramesOfEachKind) {
  ThreadPool pool(2);
  struct Kind {
    std::string file, first;
    int files_per_frame;
    int setup_files = 0;  // poi_click: app.json, then setup_empty + setup_surface_0000, PNG + sidecar each
  };
  for (const Kind& k :
       std::vector<Kind>{{"scenarios/depth_accuracy_kinect_v1.yaml", "depth_0000.png", 4},
                         {"scenarios/aruco_homography_indoor.yaml", "color_0000.png", 4},
                         {"scenarios/calib_dlt_disks.yaml", "gt_ids_0000.png", 4},
                         {"scenarios/poi_click_paper.yaml", "hand_mask_0000.png", 6, 5}}) {
    const Scenario sc = LoadScenario(k.file);
    const fs::path dir = fs::temp_directory_path() / ("procamsim_experiment_test_" + sc.name);
    OutputDir out(dir.string());
    EXPECT_EQ(RenderExperiment(sc, 2, pool, out, false), 2) << k.file;
    out.Commit();
    EXPECT_TRUE(fs::exists(dir / k.first)) << k.file;
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()),
              2 * k.files_per_frame + k.setup_files + 1)
        << k.file;  // + the .procamsim-output marker
    fs::remove_all(dir);
  }
}

}  // namespace
}  // namespace procamsim
