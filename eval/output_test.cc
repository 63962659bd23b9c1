#include "eval/output.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

namespace procamsim {
namespace {

namespace fs = std::filesystem;

fs::path Temp(const std::string& name) { return fs::temp_directory_path() / ("procamsim_output_test_" + name); }

TEST(OutputTest, DirectoryAppearsOnlyOnCommitAndReplacesOldContents) {
  const fs::path dir = Temp("dir");
  fs::remove_all(dir);
  {
    OutputDir out(dir.string());
    std::ofstream(out.Path("a.txt")) << "a";
    EXPECT_FALSE(fs::exists(dir));
  }  // not committed: nothing left behind
  EXPECT_FALSE(fs::exists(dir));
  for (const auto& e : fs::directory_iterator(fs::temp_directory_path()))
    EXPECT_EQ(e.path().filename().string().find(".procamsim_output_test_dir.partial"), std::string::npos);
  {
    OutputDir out(dir.string());
    std::ofstream(out.Path("a.txt")) << "a";
    out.Commit();
  }
  EXPECT_TRUE(fs::exists(dir / "a.txt"));
  {
    OutputDir out(dir.string());
    std::ofstream(out.Path("b.txt")) << "b";
    out.Commit();
  }
  EXPECT_FALSE(fs::exists(dir / "a.txt"));
  EXPECT_TRUE(fs::exists(dir / "b.txt"));
  fs::remove_all(dir);
}

TEST(OutputTest, ExrIsFloat32AndPngIsUint16) {
  cv::Mat1f z(4, 5);
  for (int i = 0; i < 20; ++i) z(i / 5, i % 5) = 1.0f + 1e-7f * i;  // needs all 24 mantissa bits
  const std::string exr = Temp("z.exr").string(), png = Temp("d.png").string();
  WriteImage(exr, z);
  const cv::Mat back = cv::imread(exr, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(back.type(), CV_32FC1);
  EXPECT_EQ(cv::countNonZero(back != z), 0);
  cv::Mat1w d(3, 3, uint16_t(1234));
  d(1, 1) = 65535;
  WriteImage(png, d);
  const cv::Mat dback = cv::imread(png, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(dback.type(), CV_16UC1);
  EXPECT_EQ(dback.at<uint16_t>(1, 1), 65535);
  fs::remove(exr);
  fs::remove(png);
}

TEST(OutputTest, SidecarStatesSemanticsScaleAndPose) {
  DepthSensorOptions o;
  o.intrinsics.distortion.k1 = 0.01;
  const Rigid3 pose = WorldFromCameraLookAt({0, 0, 1}, {0, 0, 0});
  const nlohmann::json j = DepthSidecar(o, pose, 0.5, 15);
  EXPECT_EQ(j["semantics"], "planar_z");
  EXPECT_EQ(j["depth_scale"], 0.001);
  EXPECT_EQ(j["invalid_value"], 0);
  EXPECT_EQ(j["intrinsics"]["fx"], 580.0);
  EXPECT_EQ(j["distortion"]["k1"], 0.01);
  EXPECT_EQ(j["sensor"]["model"], "kinect_v1");
  EXPECT_EQ(j["sensor"]["noise"], "nguyen2012");
  EXPECT_EQ(j["sensor_pose"]["position_m"][2], 1.0);
  EXPECT_EQ(j["sensor_pose"]["world_from_sensor"][2][2], -1.0);
  EXPECT_EQ(j["frame"], 15);
}

}  // namespace
}  // namespace procamsim
