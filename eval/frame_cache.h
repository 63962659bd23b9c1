// The on-disk frame cache (`run` / `sweep --frame-cache DIR`): a trial's
// rendered depth frames, stored once under a key that hashes everything that
// determines them, read back by later runs instead of rendering again.
//
// The key (FrameKey) covers this program and the shared libraries it loaded
// (CodeIdentity), the scenario without its detectors, name and description
// (Scenario::frames_text), the contents of every file the scenario reads, the
// seed and the pixels the detectors read. A run that reads its frames gives
// byte-identical metrics to one that renders them (eval/frame_cache_test).
//
// Layout: DIR/.procamsim-frame-cache (the marker), DIR/<key>/t<trial>.frames.
// An entry is written to ".t<trial>.frames.partial-<host>-<pid>" and renamed:
// a killed run leaves no half entry, and shards on several hosts may share DIR.
// An entry that does not read back whole (truncated, wrong size, a checksum
// that does not match) is reported on stderr, rendered again and replaced.
#pragma once

#include <atomic>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/util/random.h"

namespace procamsim {

inline constexpr const char* kFrameCacheMarker = ".procamsim-frame-cache";

// This executable's bytes and each mapped shared library's path, size and
// modification time, hashed once per process (a rebuild or a library update
// changes every key).
const std::string& CodeIdentity();

class FrameCache {
 public:
  // Opens DIR (resolved: links and ".." followed, dir() is the result);
  // refuses, with an InputError, a path that is not a directory or a
  // directory that holds files and no marker (not a cache procamsim made).
  // Nothing is made on disk until the first entry is written.
  explicit FrameCache(const std::string& dir);
  const std::string& dir() const { return dir_; }

  // A trial's frames (the detectors' region of each, `size`), or nullopt if
  // the entry is absent or damaged (a warning on stderr: rendered again).
  std::optional<std::vector<cv::Mat1w>> Read(const std::string& key, int trial, int frames,
                                             cv::Size size) const;
  // Stores a trial's frames (all of one size, 16-bit).
  void Write(const std::string& key, int trial, const std::vector<cv::Mat1w>& frames) const;

  int trials_read() const { return read_; }
  int trials_written() const { return written_; }

 private:
  std::string EntryPath(const std::string& key, int trial) const;
  // Makes the directory and its marker on first use; false (warned once) if
  // it cannot be made or has been filled with something else meanwhile.
  bool Made() const;

  std::string dir_;
  mutable std::atomic<int> read_{0}, written_{0};
  mutable std::mutex made_mu_;
  mutable bool made_ = false, unusable_ = false;
};

}  // namespace procamsim
