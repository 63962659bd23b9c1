// Library chatter kept off the user's terminal: OpenCV's logger and libpng's
// warnings would print lines before procamsim's own one-line error.
#pragma once

#include <string>

#include <opencv2/core.hpp>

namespace procamsim {

// While alive, file descriptor 2 goes to /dev/null (single-threaded use only:
// parsing, before any worker runs).
class QuietStderr {
 public:
  QuietStderr();
  ~QuietStderr();
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

 private:
  int saved_ = -1;
};

// cv::imread(path, IMREAD_COLOR) without library lines on stderr; empty on any failure.
cv::Mat QuietImread(const std::string& path);

// OpenCV's own log lines off (called once by the CLI).
void SilenceLibraryLogs();

}  // namespace procamsim
