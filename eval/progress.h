// Progress with ETA on stderr for long work: rewritten in place on a terminal,
// a line every few seconds otherwise (the command line enables it off a
// terminal only with --progress). Never affects results.
#pragma once

#include <chrono>
#include <string>

namespace procamsim {

class Progress {
 public:
  Progress(std::string label, int total, bool enabled);
  ~Progress();
  void Step(int n = 1);

 private:
  std::string label_;
  int total_, done_ = 0;
  bool enabled_, tty_;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace procamsim
