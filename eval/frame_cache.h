// The frame cache (`run` / `sweep --frame-cache DIR`, and a sweep's units
// that share their frames, in memory): a trial's rendered images (depth
// frames, colour images, their truth), stored once under a key that hashes
// everything that determines them, read back instead of rendering again.
//
// The key (each experiment's FramesKey) covers this program and the shared
// libraries it loaded (CodeIdentity), the scenario without its name,
// description, seed and the trials' keys that change no frame
// (ExperimentKind::algorithm_keys; Scenario::frames_text), the contents of
// every file the scenario reads, the seed and what the experiment stores. A
// run that reads its frames gives byte-identical metrics to one that renders
// them (eval/frame_cache_test, eval/tabletop_*_test).
//
// Layout: DIR/.procamsim-frame-cache (the marker), DIR/<key>/t<trial>.frames.
// An entry is written to ".t<trial>.frames.partial-<host>-<pid>" and renamed:
// a killed run leaves no half entry, and shards on several hosts may share DIR.
// An entry that does not read back whole (truncated, wrong size, a checksum
// that does not match) is reported on stderr, rendered again and replaced.
#pragma once

#include <atomic>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/util/random.h"

namespace procamsim {

inline constexpr const char* kFrameCacheMarker = ".procamsim-frame-cache";
// The first line of every entry (its format version).
inline constexpr char kFrameCacheMagic[] = "procamsim-frames 3\n";

// This executable's bytes and each mapped shared library's path, size and
// modification time, hashed once per process (a rebuild or a library update
// changes every key).
const std::string& CodeIdentity();

struct Scenario;

// The frame cache's key of a scenario's trials: this program
// (CodeIdentity), the scenario's frames_text, its seed, the path and bytes of
// every file it reads (but the scenario itself, which frames_text covers) and
// `what` (what the experiment stores, e.g. the region of each frame).
std::string FramesKey(const Scenario& sc, const std::string& what);

// The type and size of one stored image (what an entry must hold to be read).
struct ImageShape {
  int type = 0;  // OpenCV's: CV_16UC1, CV_8UC3, CV_32FC1, ...
  int rows = 0, cols = 0;
};

class FrameCache {
 public:
  // Opens DIR (resolved: links and ".." followed, dir() is the result);
  // refuses, with an InputError, a path that is not a directory or a
  // directory that holds files and no marker (not a cache procamsim made).
  // Nothing is made on disk until the first entry is written.
  explicit FrameCache(const std::string& dir);
  // A cache held in this process's memory (a sweep's units that share their
  // frames), dir() "": entries are kept while `bytes_left` (shared by every
  // such cache of the process) covers them, and dropped with the cache.
  static std::shared_ptr<FrameCache> InMemory(std::shared_ptr<std::atomic<int64_t>> bytes_left);
  ~FrameCache();
  const std::string& dir() const { return dir_; }
  bool in_memory() const { return memory_ != nullptr; }

  // A trial's images (of these shapes, in order), or nullopt if the entry is
  // absent or damaged or holds other shapes (a warning on stderr: rendered
  // again).
  std::optional<std::vector<cv::Mat>> Read(const std::string& key, int trial,
                                           const std::vector<ImageShape>& shapes) const;
  // Stores a trial's images (any OpenCV type; read back bit for bit).
  void Write(const std::string& key, int trial, const std::vector<cv::Mat>& images) const;
  // The same for `frames` 16-bit depth frames of one size.
  std::optional<std::vector<cv::Mat1w>> Read(const std::string& key, int trial, int frames,
                                             cv::Size size) const;
  void Write(const std::string& key, int trial, const std::vector<cv::Mat1w>& frames) const;

  // On disk: whether it could not be made or used (warned once); nothing is stored then.
  bool unusable() const {
    std::lock_guard<std::mutex> lock(made_mu_);
    return unusable_;
  }
  int trials_read() const { return read_; }
  int trials_written() const { return written_; }
  // In memory: trials not kept because the budget was spent.
  int trials_over_budget() const { return memory_ ? memory_->over_budget.load() : 0; }

 private:
  struct Memory {
    std::mutex mu;
    std::map<std::string, std::string> entries;  // EntryPath -> the entry's bytes
    std::shared_ptr<std::atomic<int64_t>> bytes_left;
    std::atomic<int> over_budget{0};
  };
  FrameCache() = default;
  std::string EntryPath(const std::string& key, int trial) const;
  // Makes the directory and its marker on first use; false (warned once) if
  // it cannot be made or has been filled with something else meanwhile.
  bool Made() const;

  std::string dir_;
  std::unique_ptr<Memory> memory_;
  mutable std::atomic<int> read_{0}, written_{0};
  mutable std::mutex made_mu_;
  mutable bool made_ = false, unusable_ = false;
};

}  // namespace procamsim
