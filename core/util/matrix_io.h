// Calibration results as OpenCV FileStorage YAML: written to a temporary file
// and renamed (never half-written), read back with shape checks.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

namespace procamsim {

void SaveMatrixYaml(const std::string& path, const std::string& key,
                    const cv::Mat& m);  // throws std::runtime_error
// Several named matrices (or scalars as 1x1) in one file.
void SaveMatricesYaml(const std::string& path,
                      const std::vector<std::pair<std::string, cv::Mat>>& entries);
// The CV_64F matrix of the given shape stored under `key` in a FileStorage YAML
// file as the above write it (at most 1 MiB; read by procamsim, not by
// cv::FileStorage; XML and JSON are refused); throws std::runtime_error
// otherwise, naming file:line where there is one.
cv::Mat LoadMatrixYaml(const std::string& path, const std::string& key, int rows, int cols);

}  // namespace procamsim
