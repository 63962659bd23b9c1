#include "core/util/matrix_io.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

namespace procamsim {
namespace {

TEST(MatrixIoTest, RoundTripAndShapeChecks) {
  const std::string path = (std::filesystem::temp_directory_path() / "procamsim_matrix_io_test.yaml").string();
  const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 2, 3, 4, 5, 6.5);
  SaveMatrixYaml(path, "thing", m);
  EXPECT_FALSE(std::filesystem::exists(path + ".partial.yaml"));
  EXPECT_EQ(cv::norm(LoadMatrixYaml(path, "thing", 2, 3) - m), 0);
  EXPECT_THROW(LoadMatrixYaml(path, "thing", 3, 3), std::runtime_error);
  EXPECT_THROW(LoadMatrixYaml(path, "other", 2, 3), std::runtime_error);
  std::ofstream(path) << "garbage: [";
  EXPECT_THROW(LoadMatrixYaml(path, "thing", 2, 3), std::runtime_error);
  std::filesystem::remove(path);
  EXPECT_THROW(LoadMatrixYaml(path, "thing", 2, 3), std::runtime_error);
}

}  // namespace
}  // namespace procamsim
