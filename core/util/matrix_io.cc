#include "core/util/matrix_io.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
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
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw std::runtime_error(path + ": cannot read");
  constexpr uintmax_t kMaxBytes = 1u << 20;  // what SaveMatricesYaml writes is a few KB
  if (std::filesystem::file_size(path, ec) > kMaxBytes)
    throw std::runtime_error(path + ": larger than 1 MiB: not a calibration file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Only FileStorage's YAML (what SaveMatricesYaml writes): OpenCV 4.6's XML
  // reader, which FileStorage picks for a file starting "<?xml", crashes
  // (SEGV) on malformed input such as "<?xml t=".
  if (text.compare(0, 5, "%YAML") != 0)
    throw std::runtime_error(path + ": not an OpenCV FileStorage YAML file (expected '%YAML:1.0' first)");
  cv::FileStorage fs;
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  } catch (const cv::Exception&) {
    throw std::runtime_error(path + ": not an OpenCV FileStorage file");
  } catch (const std::length_error&) {  // OpenCV 4.6's YAML reader on e.g. "%YAML:1.\n s:]\n :"
    throw std::runtime_error(path + ": not an OpenCV FileStorage file");
  }
  if (!fs.isOpened()) throw std::runtime_error(path + ": cannot read");
  const std::string no_matrix = path + ": no " + std::to_string(rows) + "x" + std::to_string(cols) + " " + key;
  cv::Mat m;
  try {  // OpenCV asserts (cv::Exception) on a top level that is not a map and on malformed matrices
    const cv::FileNode n = fs[key];
    // The shape first: cv::read allocates rows x cols before it looks at the data.
    if (!n.isMap() || !n["sizes"].empty() || !n["rows"].isInt() || !n["cols"].isInt() || int(n["rows"]) != rows ||
        int(n["cols"]) != cols)
      throw std::runtime_error(no_matrix);
    n >> m;
  } catch (const cv::Exception& e) {
    throw std::runtime_error(no_matrix + " (" + e.err + ")");
  }
  if (m.rows != rows || m.cols != cols || m.type() != CV_64F) throw std::runtime_error(no_matrix);
  return m;
}

}  // namespace procamsim
