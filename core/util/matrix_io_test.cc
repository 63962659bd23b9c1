#include "core/util/matrix_io.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

namespace procamsim {
namespace {

TEST(MatrixIoTest, RoundTripAndShapeChecks) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "procamsim_matrix_io_test.yaml").string();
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

// Fuzz findings (calibration_fuzz): OpenCV's cv::Exception (not a
// std::runtime_error) escaped for a top level that is not a map and for a
// matrix node without rows (cols given twice).
TEST(MatrixIoTest, MalformedFilesThrowRuntimeError) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "procamsim_matrix_io_malformed_test.yaml").string();
  for (const auto& [text, message] :
       {std::pair<std::string, std::string>{"%YAML:1.\n-\n", ":2: expected 'name: value'"},
        {"%YAML:1.0\n---\nthing: !!opencv-matrix\n   cols: 3\n   cols: 4\n   dt: d\n   data: [ 1, "
         "2 ]\n",
         ":5: 'thing': cols given twice"}}) {
    std::ofstream(path) << text;
    try {
      LoadMatrixYaml(path, "thing", 3, 4);
      ADD_FAILURE() << "accepted " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), path + message);
    }
  }
  std::filesystem::remove(path);
}

// Fuzz finding (calibration_fuzz): OpenCV 4.6's XML reader dereferenced a
// null pointer (SEGV) on "<?xml t=": only FileStorage YAML is read now.
TEST(MatrixIoTest, OnlyYamlIsRead) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "procamsim_matrix_io_xml_test.yaml").string();
  for (const char* text : {"<?xml t=", "{\"thing\": 1}", ""}) {
    std::ofstream(path) << text;
    try {
      LoadMatrixYaml(path, "thing", 3, 4);
      ADD_FAILURE() << "accepted " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("not an OpenCV FileStorage YAML file"),
                std::string::npos)
          << e.what();
    }
  }
  std::filesystem::resize_file(path, (1u << 20) + 1);
  EXPECT_THROW(LoadMatrixYaml(path, "thing", 3, 4), std::runtime_error);
  std::filesystem::remove(path);
  EXPECT_THROW(LoadMatrixYaml(std::filesystem::temp_directory_path().string(), "thing", 3, 4),
               std::runtime_error);
}

// Fuzz finding (calibration_fuzz): "cols:(4" made OpenCV allocate a 48 GB
// matrix before it looked at the data; the shape is checked first now.
TEST(MatrixIoTest, ShapeIsCheckedBeforeAllocation) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "procamsim_matrix_io_shape_test.yaml").string();
  const std::string head = "%YAML:1.0\n---\nthing: !!opencv-matrix\n   rows: 3\n";
  for (const auto& [rest, message] :
       {std::pair<std::string, std::string>{"   cols:(4\n   dt: d\n",
                                            ":5: 'thing': cols must be a whole number, got '(4'"},
        {"   cols: 2000000000\n   dt: d\n   data: [ 1 ]\n",
         ":7: 'thing' is 3x2000000000, expected 3x4 (rows and cols first)"},
        {"   cols: 4\n   sizes: [ 100000, 100000 ]\n   dt: d\n   data: [ 1 ]\n",
         ":6: 'thing': unexpected field 'sizes' (expected rows, cols, dt, data)"}}) {
    std::ofstream(path) << head << rest;
    try {
      LoadMatrixYaml(path, "thing", 3, 4);
      ADD_FAILURE() << "accepted " << rest;
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), path + message);
    }
  }
  std::filesystem::remove(path);
}

// Fuzz finding (calibration_fuzz): OpenCV's YAML reader threw std::length_error
// (basic_string::_M_create), not a std::runtime_error, on these 16 bytes.
TEST(MatrixIoTest, YamlReaderLengthErrorIsRuntimeError) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "procamsim_matrix_io_length_test.yaml").string();
  std::ofstream(path) << "%YAML:1.\n s:]\n :";
  try {
    LoadMatrixYaml(path, "thing", 3, 4);
    ADD_FAILURE() << "accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), path + ": no 3x4 thing");
  }
  std::filesystem::remove(path);
}

// Fuzz finding (calibration_fuzz): OpenCV 4.6's YAML reader never returned
// (an endless loop in FileStorage::Impl::open) on these: a line at the top
// level that is no key after an indented map.
TEST(MatrixIoTest, HangingYamlIsRefused) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "procamsim_matrix_io_hang_test.yaml").string();
  for (const auto& [text, line] : {std::pair<std::string, int>{"%YAML:1.\n w:4\n--c-\n\x1e", 3},
                                   {"%YAML:1.0\n---\n w: 4\n--c-\nx", 4}}) {
    std::ofstream(path) << text;
    try {
      LoadMatrixYaml(path, "thing", 3, 4);
      ADD_FAILURE() << "accepted " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()),
                path + ":" + std::to_string(line) + ": expected 'name: value'");
    }
  }
  std::filesystem::remove(path);
}

// What cv::FileStorage writes reads back exactly (several keys, 1x1 and
// vectors, non-finite values), and so do hand edits: comments, CRLF, blank lines.
TEST(MatrixIoTest, ReadsWhatOpenCvWrites) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "procamsim_matrix_io_opencv_test.yaml").string();
  const cv::Mat k =
      (cv::Mat_<double>(3, 3) << 600.123456789012345, 0, 319.5, 0, 601, 239.25, 0, 0, 1);
  const cv::Mat d = (cv::Mat_<double>(1, 5) << -0.1, 0.01, 1e-300, -2.5e-17, NAN);
  const cv::Mat r = (cv::Mat_<double>(1, 1) << INFINITY);
  SaveMatricesYaml(path, {{"K", k}, {"D", d}, {"rms", r}});
  EXPECT_EQ(cv::norm(LoadMatrixYaml(path, "K", 3, 3) - k), 0);
  const cv::Mat d2 = LoadMatrixYaml(path, "D", 1, 5);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(d2.at<double>(i), d.at<double>(i));
  EXPECT_TRUE(std::isnan(d2.at<double>(4)));
  EXPECT_EQ(LoadMatrixYaml(path, "rms", 1, 1).at<double>(0), INFINITY);
  std::ofstream(path)
      << "%YAML:1.0\r\n---\r\n# a comment\r\nother: 3\r\n\r\nthing: !!opencv-matrix # K\r\n"
         "   rows: 1\r\n   cols: 2\r\n   dt: d\r\n   data: [ 1.5,  # first\r\n  -2e3 ]\r\n";
  const cv::Mat t = LoadMatrixYaml(path, "thing", 1, 2);
  EXPECT_EQ(t.at<double>(0), 1.5);
  EXPECT_EQ(t.at<double>(1), -2000);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace procamsim
