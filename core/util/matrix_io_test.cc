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

// Fuzz findings (calibration_fuzz): OpenCV's cv::Exception (not a
// std::runtime_error) escaped for a top level that is not a map and for a
// matrix node without rows (cols given twice).
TEST(MatrixIoTest, MalformedFilesThrowRuntimeError) {
  const std::string path = (std::filesystem::temp_directory_path() / "procamsim_matrix_io_malformed_test.yaml").string();
  for (const char* text : {"%YAML:1.\n-\n",
                           "%YAML:1.0\n---\nthing: !!opencv-matrix\n   cols: 3\n   cols: 4\n   dt: d\n   data: [ 1, 2 ]\n"}) {
    std::ofstream(path) << text;
    try {
      LoadMatrixYaml(path, "thing", 3, 4);
      ADD_FAILURE() << "accepted " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("no 3x4 thing"), std::string::npos) << e.what();
    }
  }
  std::filesystem::remove(path);
}

// Fuzz finding (calibration_fuzz): OpenCV 4.6's XML reader dereferenced a
// null pointer (SEGV) on "<?xml t=": only FileStorage YAML is read now.
TEST(MatrixIoTest, OnlyYamlIsRead) {
  const std::string path = (std::filesystem::temp_directory_path() / "procamsim_matrix_io_xml_test.yaml").string();
  for (const char* text : {"<?xml t=", "{\"thing\": 1}", ""}) {
    std::ofstream(path) << text;
    try {
      LoadMatrixYaml(path, "thing", 3, 4);
      ADD_FAILURE() << "accepted " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("not an OpenCV FileStorage YAML file"), std::string::npos) << e.what();
    }
  }
  std::filesystem::resize_file(path, (1u << 20) + 1);
  EXPECT_THROW(LoadMatrixYaml(path, "thing", 3, 4), std::runtime_error);
  std::filesystem::remove(path);
  EXPECT_THROW(LoadMatrixYaml(std::filesystem::temp_directory_path().string(), "thing", 3, 4), std::runtime_error);
}

// Fuzz finding (calibration_fuzz): "cols:(4" made OpenCV allocate a 48 GB
// matrix before it looked at the data; the shape is checked first now, so
// these are refused without OpenCV's read.
TEST(MatrixIoTest, ShapeIsCheckedBeforeAllocation) {
  const std::string path = (std::filesystem::temp_directory_path() / "procamsim_matrix_io_shape_test.yaml").string();
  const std::string head = "%YAML:1.0\n---\nthing: !!opencv-matrix\n   rows: 3\n";
  for (const std::string& rest : {std::string("   cols:(4\n   dt: d\n"), std::string("   cols: 2000000000\n   dt: d\n   data: [ 1 ]\n"),
                                  std::string("   cols: 4\n   sizes: [ 100000, 100000 ]\n   dt: d\n   data: [ 1 ]\n")}) {
    std::ofstream(path) << head << rest;
    try {
      LoadMatrixYaml(path, "thing", 3, 4);
      ADD_FAILURE() << "accepted " << rest;
    } catch (const std::runtime_error& e) {  // refused before OpenCV's read (which would add its reason)
      EXPECT_EQ(std::string(e.what()), path + ": no 3x4 thing") << rest;
    }
  }
  std::filesystem::remove(path);
}

// Fuzz finding (calibration_fuzz): OpenCV's YAML reader threw std::length_error
// (basic_string::_M_create), not a std::runtime_error, on these 16 bytes.
TEST(MatrixIoTest, YamlReaderLengthErrorIsRuntimeError) {
  const std::string path = (std::filesystem::temp_directory_path() / "procamsim_matrix_io_length_test.yaml").string();
  std::ofstream(path) << "%YAML:1.\n s:]\n :";
  try {
    LoadMatrixYaml(path, "thing", 3, 4);
    ADD_FAILURE() << "accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), path + ": not an OpenCV FileStorage file");
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace procamsim
