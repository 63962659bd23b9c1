#include "core/util/matrix_io.h"

#include <cstdio>
#include <stdexcept>

namespace procamsim {

void SaveMatricesYaml(const std::string& path, const std::vector<std::pair<std::string, cv::Mat>>& entries) {
  const std::string tmp = path + ".partial.yaml";
  {
    cv::FileStorage fs(tmp, cv::FileStorage::WRITE);
    if (!fs.isOpened()) throw std::runtime_error("cannot write " + path);
    for (const auto& [key, m] : entries) fs << key << m;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot write " + path);
}

void SaveMatrixYaml(const std::string& path, const std::string& key, const cv::Mat& m) {
  SaveMatricesYaml(path, {{key, m}});
}

cv::Mat LoadMatrixYaml(const std::string& path, const std::string& key, int rows, int cols) {
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception&) {
    throw std::runtime_error(path + ": not an OpenCV FileStorage file");
  }
  if (!fs.isOpened()) throw std::runtime_error(path + ": cannot read");
  const std::string no_matrix = path + ": no " + std::to_string(rows) + "x" + std::to_string(cols) + " " + key;
  cv::Mat m;
  try {  // OpenCV asserts (cv::Exception) on a top level that is not a map and on malformed matrices
    fs[key] >> m;
  } catch (const cv::Exception& e) {
    throw std::runtime_error(no_matrix + " (" + e.err + ")");
  }
  if (m.rows != rows || m.cols != cols || m.type() != CV_64F) throw std::runtime_error(no_matrix);
  return m;
}

}  // namespace procamsim
