#include "eval/frame_cache.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>

#include "core/util/random.h"
#include "eval/input_error.h"
#include "eval/output.h"

namespace procamsim {
namespace fs = std::filesystem;

namespace {

constexpr char kMagic[] = "procamsim-frames 2\n";
constexpr size_t kMagicSize = sizeof kMagic - 1;
constexpr char kMarkerText[] =
    "This directory is a procamsim frame cache: rendered depth frames, one file per trial,\n"
    "under a key that hashes everything that determines them. procamsim adds and replaces\n"
    "entries here; delete the directory whenever you like.\n";

// The header after the magic: the key (kKeySize bytes, padded), then the
// trial, the frame count, the width and the height (little-endian u32).
constexpr size_t kKeySize = 64, kHeader = kKeySize + 16;
std::string KeyField(const std::string& key) {
  std::string k = key.substr(0, kKeySize);
  k.resize(kKeySize, ' ');
  return k;
}

void PutU32(std::string* s, uint32_t v) {
  for (int i = 0; i < 4; ++i) s->push_back(char((v >> (8 * i)) & 0xff));
}
uint32_t GetU32(const std::string& s, size_t at) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= uint32_t(static_cast<unsigned char>(s[at + i])) << (8 * i);
  return v;
}

std::string HostName() {
  char h[256] = {};
  if (::gethostname(h, sizeof h - 1) != 0 || !h[0]) return "host";
  std::string s(h);
  for (char& c : s)
    if (c == '/' || c == '-') c = '_';  // the partial name splits on '-'
  return s;
}

void Warn(const std::string& path, const std::string& why) {
  std::fprintf(stderr, "procamsim: warning: frame cache %s: %s; the trial is rendered again\n",
               path.c_str(), why.c_str());
}

// Leftover partial entries of this host's processes that are gone, in the key
// directory of `key` (once per directory and process). Only what procamsim
// wrote there is removed: a regular file (not a link) named as its partials
// are, of a pid that no longer runs, that begins with the entry magic and this
// directory's key. Anything else, an empty partial of a run killed before
// its first write included, is left alone.
void RemoveDeadPartials(const fs::path& dir, const std::string& key) {
  static std::mutex mu;
  static std::set<std::string> done;
  {
    std::lock_guard<std::mutex> lock(mu);
    if (!done.insert(dir.string()).second) return;
  }
  const std::string tag = ".partial-" + HostName() + "-";
  const std::string head = std::string(kMagic, kMagicSize) + KeyField(key);
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    const size_t at = n.rfind(tag);
    if (n.empty() || n[0] != '.' || at == std::string::npos) continue;
    const std::string pid = n.substr(at + tag.size());
    if (pid.empty() || pid.size() > 9 || pid.find_first_not_of("0123456789") != std::string::npos ||
        ProcessAlive(std::stol(pid)) || std::stol(pid) == long(::getpid()))
      continue;
    if (!fs::is_regular_file(fs::symlink_status(e.path(), ec))) continue;
    std::ifstream in(e.path(), std::ios::binary);
    std::string got(head.size(), '\0');
    if (!in.read(got.data(), std::streamsize(got.size())) || got != head) continue;
    in.close();
    fs::remove(e.path(), ec);
  }
}

}  // namespace

const std::string& CodeIdentity() {
  static const std::string id = [] {
    Hash128 h;
    std::ifstream exe("/proc/self/exe", std::ios::binary);
    std::string chunk(1 << 20, '\0');
    while (exe.read(chunk.data(), std::streamsize(chunk.size())) || exe.gcount() > 0) {
      h.Add(chunk.substr(0, size_t(exe.gcount())));
      if (exe.eof()) break;
    }
    std::set<std::string> libs;
    std::ifstream maps("/proc/self/maps");
    for (std::string line; std::getline(maps, line);) {
      const size_t slash = line.find('/');
      if (slash != std::string::npos && line.find(".so", slash) != std::string::npos)
        libs.insert(line.substr(slash));
    }
    for (const std::string& lib : libs) {
      struct stat st {};
      if (::stat(lib.c_str(), &st) != 0) continue;
      h.Add(lib)
          .Add(uint64_t(st.st_size))
          .Add(uint64_t(st.st_mtim.tv_sec))
          .Add(uint64_t(st.st_mtim.tv_nsec));
    }
    return h.Hex();
  }();
  return id;
}

namespace {

// The marker procamsim wrote: a regular file (not a link) whose first line is
// the marker's.
bool IsMarker(const fs::path& p) {
  std::error_code ec;
  if (!fs::is_regular_file(fs::symlink_status(p, ec)) || fs::file_size(p, ec) > 4096) return false;
  std::ifstream in(p, std::ios::binary);
  std::string line;
  std::getline(in, line);
  const std::string text = kMarkerText;
  return line == text.substr(0, text.find('\n'));
}

}  // namespace

FrameCache::FrameCache(const std::string& dir) : dir_(ResolvedPath(dir).string()) {
  std::error_code ec;
  const fs::path d(dir_);
  const auto st = fs::status(d, ec);
  if (fs::exists(st) && !fs::is_directory(st))
    throw InputError(dir, "not a directory (the frame cache is a directory procamsim makes)");
  if (fs::exists(st) && !IsMarker(d / kFrameCacheMarker) && (!fs::is_empty(d, ec) || ec))
    throw InputError(dir, "holds files and no " + std::string(kFrameCacheMarker) +
                              " marker: not a frame cache procamsim made (give a new or an "
                              "empty directory)");
  // Made (with its marker) by the first entry written: a run that fails
  // first, or stores nothing, leaves nothing.
}

bool FrameCache::Made() const {
  std::lock_guard<std::mutex> lock(made_mu_);
  if (made_ || unusable_) return made_;
  std::error_code ec;
  const fs::path d(dir_);
  fs::create_directories(d, ec);
  if (IsMarker(d / kFrameCacheMarker)) return made_ = true;
  std::string why;
  if (!fs::is_directory(d, ec))
    why = "cannot make the directory";
  else if (!fs::is_empty(d, ec))
    why = "it holds files and no marker now";
  else {
    std::ofstream m(d / kFrameCacheMarker, std::ios::binary);
    m << kMarkerText;
    m.close();
    if (m) return made_ = true;
    why = "cannot write its marker";
  }
  unusable_ = true;
  std::fprintf(stderr, "procamsim: warning: frame cache %s: %s; nothing is stored\n", dir_.c_str(),
               why.c_str());
  return false;
}

std::string FrameCache::EntryPath(const std::string& key, int trial) const {
  char b[32];
  std::snprintf(b, sizeof b, "t%06d.frames", trial);
  return (fs::path(dir_) / key / b).string();
}

std::optional<std::vector<cv::Mat1w>> FrameCache::Read(const std::string& key, int trial,
                                                       int frames, cv::Size size) const {
  const std::string path = EntryPath(key, trial);
  std::error_code ec;
  if (!fs::exists(path, ec)) return std::nullopt;
  // Bounded before it is read: a deflated frame is at most its raw bytes plus
  // zlib's stored-block overhead (compressBound).
  const uint64_t per_frame = 4 + compressBound(uLong(2 * uint64_t(size.area())));
  const uint64_t max_bytes = kMagicSize + kHeader + uint64_t(frames) * per_frame + 4;
  const uint64_t bytes = fs::file_size(path, ec);
  if (ec) return Warn(path, "cannot read its size: " + ec.message()), std::nullopt;
  if (bytes > max_bytes || bytes < kMagicSize + kHeader + 4)
    return Warn(path, std::to_string(bytes) + " bytes, not a trial of " + std::to_string(frames) +
                          " frames"),
           std::nullopt;
  std::string s(bytes, '\0');
  {
    std::ifstream in(path, std::ios::binary);
    in.read(s.data(), std::streamsize(bytes));
    if (in.gcount() != std::streamsize(bytes)) return Warn(path, "a short read"), std::nullopt;
  }
  const uint32_t crc =
      uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(s.data()), uInt(bytes - 4)));
  if (s.compare(0, kMagicSize, kMagic) != 0 || GetU32(s, bytes - 4) != crc)
    return Warn(path, "not a whole entry (its header or checksum does not match)"), std::nullopt;
  // The entry's own key and trial: one copied or moved to another name is not read.
  const size_t h = kMagicSize + kKeySize;
  if (s.compare(kMagicSize, kKeySize, KeyField(key)) != 0 || GetU32(s, h) != uint32_t(trial))
    return Warn(path, "holds another key's or trial's frames"), std::nullopt;
  if (GetU32(s, h + 4) != uint32_t(frames) || GetU32(s, h + 8) != uint32_t(size.width) ||
      GetU32(s, h + 12) != uint32_t(size.height))
    return Warn(path, "holds " + std::to_string(GetU32(s, h + 4)) + " frames of " +
                          std::to_string(GetU32(s, h + 8)) + "x" +
                          std::to_string(GetU32(s, h + 12)) + ", expected " +
                          std::to_string(frames) + " of " + std::to_string(size.width) + "x" +
                          std::to_string(size.height)),
           std::nullopt;
  std::vector<cv::Mat1w> out;
  out.reserve(size_t(frames));
  size_t at = kMagicSize + kHeader;
  const size_t n_px = size_t(size.area());
  std::vector<Bytef> planes(2 * n_px);
  for (int f = 0; f < frames; ++f) {
    if (at + 4 > bytes - 4) return Warn(path, "ends early"), std::nullopt;
    const uint32_t n = GetU32(s, at);
    at += 4;
    if (n > per_frame || at + n > bytes - 4) return Warn(path, "ends early"), std::nullopt;
    uLongf got = uLongf(planes.size());
    if (uncompress(planes.data(), &got, reinterpret_cast<const Bytef*>(s.data() + at), uLong(n)) !=
            Z_OK ||
        got != planes.size())
      return Warn(path, "frame " + std::to_string(f) + " does not inflate"), std::nullopt;
    at += n;
    cv::Mat1w img(size);
    uint16_t* px = img.ptr<uint16_t>();  // (continuous: made here)
    for (size_t i = 0; i < n_px; ++i) px[i] = uint16_t((planes[i] << 8) | planes[n_px + i]);
    out.push_back(img);
  }
  if (at != bytes - 4) return Warn(path, "has bytes after its last frame"), std::nullopt;
  ++read_;
  return out;
}

void FrameCache::Write(const std::string& key, int trial,
                       const std::vector<cv::Mat1w>& frames) const {
  if (!Made()) return;
  const fs::path path = EntryPath(key, trial);
  std::error_code ec;
  fs::create_directories(path.parent_path(), ec);
  RemoveDeadPartials(path.parent_path(), key);
  std::string s(kMagic, kMagicSize);
  const cv::Size size = frames.empty() ? cv::Size() : frames[0].size();
  s += KeyField(key);
  PutU32(&s, uint32_t(trial));
  PutU32(&s, uint32_t(frames.size()));
  PutU32(&s, uint32_t(size.width));
  PutU32(&s, uint32_t(size.height));
  // Each frame's high bytes, then its low bytes, deflated (level 2): 105 KB
  // for a noisy 640x480 Kinect frame (PNG at level 1: 153 KB, 3x slower).
  // (zlib by hand, not PNG: the byte planes compress better than PNG's filters.)
  std::vector<Bytef> planes, packed;
  for (const cv::Mat1w& f : frames) {
    const size_t n_px = size_t(f.total());
    planes.resize(2 * n_px);
    size_t i = 0;
    for (int r = 0; r < f.rows; ++r) {
      const uint16_t* row = f.ptr<uint16_t>(r);
      for (int c = 0; c < f.cols; ++c, ++i)
        planes[i] = Bytef(row[c] >> 8), planes[n_px + i] = Bytef(row[c] & 0xff);
    }
    uLongf n = compressBound(uLong(planes.size()));
    packed.resize(n);
    compress2(packed.data(), &n, planes.data(), uLong(planes.size()), 2);
    PutU32(&s, uint32_t(n));
    s.append(reinterpret_cast<const char*>(packed.data()), n);
  }
  PutU32(&s, uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(s.data()), uInt(s.size()))));
  std::string name = ".";  // (built up: g++ 12 warns falsely on "." + string here)
  name += path.filename().string();
  name += ".partial-" + HostName() + "-" + std::to_string(::getpid());
  const fs::path tmp = path.parent_path() / name;
  {
    // A new file, never through a link someone left at the partial's name
    // (a shared cache directory): O_EXCL | O_NOFOLLOW. Whatever holds the
    // name already is not removed (procamsim may not have made it): the
    // entry is then not stored.
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    const int open_errno = errno;
    bool ok = fd >= 0;
    for (size_t at = 0; ok && at < s.size();) {
      const ssize_t n = ::write(fd, s.data() + at, s.size() - at);
      if (n < 0 && errno == EINTR) continue;
      ok = n > 0;
      if (ok) at += size_t(n);
    }
    if (fd >= 0 && ::close(fd) != 0) ok = false;
    if (!ok) {
      if (fd >= 0) fs::remove(tmp, ec);
      std::fprintf(stderr, "procamsim: warning: frame cache %s: not stored (%s)\n", path.c_str(),
                   fd < 0 && open_errno == EEXIST
                       ? ("something else already holds " + tmp.string()).c_str()
                   : fd < 0 ? "cannot make its partial file"
                            : "cannot write it: disk full?");
      return;
    }
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    std::fprintf(stderr, "procamsim: warning: frame cache %s: cannot rename it into place\n",
                 path.c_str());
    return;
  }
  ++written_;
}

}  // namespace procamsim
