// Writing results users read: an output directory that appears whole or not
// at all, sorted-key JSON, 16-bit depth PNGs with JSON sidecars, float EXRs.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "core/geometry/pose.h"
#include "sim/depth_sensor.h"
#include "sim/projector.h"
#include "sim/rgb_camera.h"

namespace procamsim {

// Output paths procamsim writes are replaced only if procamsim wrote them.
//
// A directory procamsim writes holds the marker file kOutputMarker, which lists
// the files it wrote. An existing target is replaced only if it is such a
// directory holding nothing else (or is empty);
// anything else (a file, a foreign non-empty directory, a symbolic link, "/",
// the current directory or one of its parents, a directory holding one of the
// run's inputs) is refused with an InputError naming the reason, before any
// work is done and without touching anything.
//
// Files go to a hidden sibling ".<name>.partial-<pid>"; Commit() swaps it in
// atomically: the old output is renamed aside to ".<name>.old-<pid>", the new
// one renamed in, then the old one deleted. A later run for the same target
// restores an aside copy left by a killed commit (if the target is missing)
// and removes stale partial / aside siblings whose process is gone. If never
// committed (error, exception), the partial and any parent directories this
// object created are removed.
//
// An empty directory the user made is filled in place instead (its inode, mode
// and owner stay the user's): the marker records it as adopted, and every later
// replacement of it happens in place too: the previous files are moved into an
// aside copy, the new marker and files moved in, the aside copy deleted. That
// is not atomic: a run killed inside it leaves a marked directory holding part
// of the new files (replaced by the next run); the previous files are gone.
inline constexpr const char* kOutputMarker =
    ".procamsim-output";  // lists the files procamsim wrote
// The marker's first line; the files follow, one per line.
inline constexpr const char* kOutputMarkerHeader =
    "This directory was written by procamsim; procamsim may replace it. Its files:";
// The marker's second line in a directory the user made: procamsim fills it in
// place and never removes or renames the directory itself.
inline constexpr const char* kOutputMarkerAdopted =
    "(Adopted: made by its user, filled in place, never removed by procamsim.)";

// What OutputDir's constructor does first, on its own: the leftovers of a killed
// commit for `dir` are put back / removed. The CLI calls it before parsing, so a
// run that then fails on its input still restores the previous result.
void RecoverOutput(const std::string& dir);

// An absolute path with links and "." / ".." resolved (as far as it exists) and
// no trailing separator; an InputError naming `path` if it cannot be resolved.
std::filesystem::path ResolvedPath(const std::string& path);
// Whether `a` is `b` or one of its ancestors (both resolved).
bool IsSameOrAncestor(const std::filesystem::path& a, const std::filesystem::path& b);
// Whether another process `pid` exists (this process's own pid: false).
bool ProcessAlive(long pid);

class OutputDir {
 public:
  // `inputs`: files the run reads; the target may not be one or hold one.
  explicit OutputDir(const std::string& dir, const std::vector<std::string>& inputs = {});
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;
  std::string Path(const std::string& name) const;
  const std::string& target() const { return dir_; }
  void Commit();

 private:
  void CommitInPlace();

  std::string dir_, tmp_;
  std::vector<std::string> inputs_;
  std::vector<std::string> created_parents_;  // deepest last
  bool committed_ = false;
  int lock_fd_ = -1;  // flock on the partial (then the committed directory) while this run lives
};

// One output file (make-hand's glTF, regress's JUnit XML), the same rules: an
// existing file is replaced only if `ours(first 64 KiB)` says procamsim wrote
// it (e.g. it starts with the JUnit header procamsim writes); written to
// ".<name>.partial-<pid>" and renamed over the target on Commit().
class OutputFile {
 public:
  using Recogniser = std::function<bool(const std::string& head)>;
  OutputFile(const std::string& path, Recogniser ours);
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  const std::string& partial() const { return tmp_; }  // write here
  const std::string& target() const { return path_; }
  void Commit();

 private:
  std::string path_, tmp_;
  Recogniser ours_;
  bool committed_ = false;
  int lock_fd_ = -1;  // flock on the partial while this run lives
};

// A regular file's bytes, at most `max_bytes` (a FIFO, device or directory
// is refused, never opened): an InputError naming the file otherwise.
std::string ReadRegularFile(const std::string& path, uintmax_t max_bytes = uintmax_t(64) << 20);
// JSON text nested at most `max_depth` arrays / objects deep, else an
// InputError at `where`: checked before it is parsed (a parsed tree is
// copied and printed recursively: 150000 nested arrays overflowed the stack).
// With `max_values` (not 0), also at most that many values (what the parsed
// tree costs: a 60 MiB array of zeros took 1.2 GB).
void CheckJsonNesting(const std::string& text, const std::string& where, int max_depth = 64,
                      size_t max_values = 0);

// Pretty JSON (objects have sorted keys) with a trailing newline.
// The bytes of `text`, as they are.
void WriteText(const std::string& path, const std::string& text);
void WriteJson(const std::string& path, const nlohmann::json& j);
void WriteImage(const std::string& path,
                const cv::Mat& image);  // throws std::runtime_error on failure
// An 8-bit colour PNG that says it is sRGB (an sRGB chunk after IHDR).
void WriteSrgbPng(const std::string& path, const cv::Mat& image);
// float32 EXR of where projector pixels light camera pixels, channels named for
// what they hold: R = u, G = v (projector pixels), B = 1; all NaN where no
// projector pixel lights the camera pixel.
void WriteProjectorUvExr(const std::string& path, const cv::Mat2f& uv);

// "depth_0007" etc.: the stem of frame i's files.
std::string FrameStem(const char* prefix, int i);
// How many of `available` frames a render of `max_frames` (< 0: all) writes.
int FrameCount(int max_frames, size_t available);
// Frame i of a depth camera: depth PNG + sidecar, truth depth EXR, truth ids.
void WriteDepthFrame(const OutputDir& out, int i, const DepthSensorOptions& camera,
                     const Rigid3& world_from_camera, const DepthCapture& capture,
                     double timestamp_s, int frame);
// Frame i of an RGB camera: sRGB PNG + sidecar, projector-uv truth EXR, truth
// ids; with `world`, the sidecar also records its sun and lamps.
void WriteColorFrame(const OutputDir& out, int i, const RgbCameraOptions& camera,
                     const ProjectorOptions& projector, const Rigid3& world_from_camera,
                     const Rigid3& world_from_projector, const RgbCapture& capture,
                     double ambient_lux, int frame, const Scene* world = nullptr);

nlohmann::json PoseJson(const Rigid3& world_from_sensor);
nlohmann::json DepthSensorJson(const DepthSensorOptions& o);
// Sidecar of color_NNNN.png.
nlohmann::json ColorSidecar(const RgbCameraOptions& camera, const Rigid3& world_from_camera,
                            const Rigid3& world_from_projector, const ProjectorOptions& projector,
                            double timestamp_s, double exposure_s, double ambient_lux, int frame);
nlohmann::json IntrinsicsJson(const CameraIntrinsics& k);
// The world's sun and lamps, for a colour sidecar's "lights".
nlohmann::json LightsJson(const Scene& world);
// Sidecar of depth_NNNN.png.
nlohmann::json DepthSidecar(const DepthSensorOptions& o, const Rigid3& world_from_sensor,
                            double timestamp_s, int frame);

}  // namespace procamsim
