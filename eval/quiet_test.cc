#include "eval/quiet.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

namespace procamsim {
namespace {

namespace fs = std::filesystem;

TEST(QuietTest, StderrIsSilencedOnlyInsideTheScope) {
  testing::internal::CaptureStderr();
  {
    QuietStderr q;
    std::fputs("hidden\n", stderr);
  }
  std::fputs("shown\n", stderr);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "shown\n");
}

TEST(QuietTest, ImreadReadsGoodFilesAndReturnsEmptyOnCorruptOnesSilently) {
  const fs::path dir =
      fs::temp_directory_path() / ("procamsim_quiet_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  cv::Mat3b img(4, 6, cv::Vec3b(10, 20, 30));
  ASSERT_TRUE(cv::imwrite((dir / "ok.png").string(), img));
  const cv::Mat back = QuietImread((dir / "ok.png").string());
  ASSERT_EQ(back.size(), img.size());
  EXPECT_EQ(back.at<cv::Vec3b>(2, 3), cv::Vec3b(10, 20, 30));
  // A PNG cut in the middle of its data: libpng complains; nothing reaches stderr.
  std::ifstream in(dir / "ok.png", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  std::ofstream(dir / "cut.png", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  testing::internal::CaptureStderr();
  EXPECT_TRUE(QuietImread((dir / "cut.png").string()).empty());
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace procamsim
