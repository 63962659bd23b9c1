#include "eval/progress.h"

#include <cstdio>

#include <unistd.h>

namespace procamsim {

Progress::Progress(std::string label, int total, bool enabled)
    : label_(std::move(label)), total_(total), enabled_(enabled && total > 0), tty_(isatty(2)) {
  start_ = last_ = std::chrono::steady_clock::now();
}

Progress::~Progress() {
  if (enabled_ && tty_) std::fprintf(stderr, "\r\033[K");
}

void Progress::Step(int n) {
  done_ += n;
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since_last = std::chrono::duration<double>(now - last_).count();
  if (since_last < (tty_ ? 0.25 : 5.0) && done_ < total_) return;
  last_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double eta = done_ > 0 ? elapsed * (total_ - done_) / done_ : 0;
  std::fprintf(stderr, "%s%s: %d/%d, %.1f s elapsed, ETA %.1f s%s", tty_ ? "\r\033[K" : "",
               label_.c_str(), done_, total_, elapsed, eta, tty_ ? "" : "\n");
  std::fflush(stderr);
}

}  // namespace procamsim
