#include "eval/frame_cache.h"

#include <dirent.h>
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
#include "eval/scenario.h"

namespace procamsim {
namespace fs = std::filesystem;

namespace {

constexpr const char* kMagic = kFrameCacheMagic;
constexpr size_t kMagicSize = sizeof kFrameCacheMagic - 1;
constexpr char kMarkerText[] =
    "This directory is a procamsim frame cache: rendered frames (depth, colour, their truth),\n"
    "one file per trial, under a key that hashes everything that determines them. procamsim\n"
    "adds and replaces entries here; delete the directory whenever you like.\n";
// The marker of caches made before (their entries are not read: another format).
constexpr char kOldMarkerText[] =
    "This directory is a procamsim frame cache: rendered depth frames, one file per trial,\n"
    "under a key that hashes everything that determines them. procamsim adds and replaces\n"
    "entries here; delete the directory whenever you like.\n";

// The header after the magic: the key (kKeySize bytes, padded), then the
// trial and the number of images (little-endian u32); see Encode.
constexpr size_t kKeySize = 64;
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
void RemoveDeadPartials(int dir_fd, const fs::path& dir, const std::string& key) {
  static std::mutex mu;
  static std::set<std::string> done;
  {
    std::lock_guard<std::mutex> lock(mu);
    if (!done.insert(dir.string()).second) return;
  }
  const std::string tag = ".partial-" + HostName() + "-";
  const std::string head = std::string(kMagic, kMagicSize) + KeyField(key);
  const int list_fd = ::dup(dir_fd);
  DIR* d = list_fd < 0 ? nullptr : ::fdopendir(list_fd);
  if (!d) {
    if (list_fd >= 0) ::close(list_fd);
    return;
  }
  std::vector<std::string> dead;
  while (const dirent* e = ::readdir(d)) {
    const std::string n = e->d_name;
    const size_t at = n.rfind(tag);
    if (n.empty() || n[0] != '.' || at == std::string::npos) continue;
    const std::string pid = n.substr(at + tag.size());
    if (pid.empty() || pid.size() > 9 || pid.find_first_not_of("0123456789") != std::string::npos ||
        ProcessAlive(std::stol(pid)) || std::stol(pid) == long(::getpid()))
      continue;
    dead.push_back(n);
  }
  ::closedir(d);
  for (const std::string& n : dead) {
    // Opened without following a link, in this directory (not through one).
    const int fd = ::openat(dir_fd, n.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) continue;
    struct stat st {};
    std::string got(head.size(), '\0');
    const bool ours = ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) &&
                      ::read(fd, got.data(), got.size()) == ssize_t(got.size()) && got == head;
    ::close(fd);
    if (ours) ::unlinkat(dir_fd, n.c_str(), 0);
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
  std::ostringstream text;
  text << in.rdbuf();
  return text.str() == kMarkerText || text.str() == kOldMarkerText;  // all of it, as written
}

}  // namespace

FrameCache::FrameCache(const std::string& dir) : dir_(ResolvedPath(dir).string()) {
  std::error_code ec;
  const fs::path d(dir_);
  const auto st = fs::status(d, ec);
  if (fs::exists(st) && !fs::is_directory(st))
    throw InputError(dir, "not a directory (the frame cache is a directory procamsim makes)");
  // A new one is made inside its nearest existing ancestor: a directory.
  fs::path up = d;
  while (!fs::exists(fs::status(up, ec)) && up.has_parent_path() && up != up.parent_path())
    up = up.parent_path();
  if (!fs::is_directory(fs::status(up, ec)))
    throw InputError(dir,
                     up.string() + " is not a directory: the frame cache cannot be made in it");
  if (fs::exists(st) && !IsMarker(d / kFrameCacheMarker) && (!fs::is_empty(d, ec) || ec))
    throw InputError(dir, "holds files and no " + std::string(kFrameCacheMarker) +
                              " marker: not a frame cache procamsim made (give a new or an "
                              "empty directory)");
  // Made (with its marker) by the first entry written: a run that fails
  // first, or stores nothing, leaves nothing.
}

std::string FramesKey(const Scenario& sc, const std::string& what) {
  Hash128 h;
  h.Add(CodeIdentity()).Add(sc.frames_text).Add(sc.seed).Add(what);
  // The files' bytes, not their paths: the same file reached another way (a
  // relative path, a link, another host's mount) is the same frames.
  for (size_t i = 1; i < sc.inputs.size(); ++i)
    h.Add(ReadRegularFile(sc.inputs[i], uintmax_t(1) << 30));
  return h.Hex();
}

std::shared_ptr<FrameCache> FrameCache::InMemory(std::shared_ptr<std::atomic<int64_t>> bytes_left) {
  std::shared_ptr<FrameCache> c(new FrameCache());
  c->memory_ = std::make_unique<Memory>();
  c->memory_->bytes_left = std::move(bytes_left);
  return c;
}

FrameCache::~FrameCache() {
  if (!memory_) return;
  int64_t held = 0;
  for (const auto& [path, bytes] : memory_->entries) held += int64_t(bytes.size());
  memory_->bytes_left->fetch_add(held);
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

namespace {

// An entry's bytes: the magic, the key field, the trial and the number of
// images, then per image its OpenCV type, rows, columns and the deflated
// (zlib level 2) byte planes of its elements (plane b holds byte b of every
// element: the high and low bytes of 16-bit depth, a colour's channels),
// then a CRC-32 of everything before it. Byte planes with zlib: 105 KB for a
// noisy 640x480 Kinect frame (PNG at level 1: 153 KB, 3x slower), and one
// format for every image type (PNG has no float).
std::string Encode(const std::string& key, int trial, const std::vector<cv::Mat>& mats) {
  std::string s(kMagic, kMagicSize);
  s += KeyField(key);
  PutU32(&s, uint32_t(trial));
  PutU32(&s, uint32_t(mats.size()));
  std::vector<Bytef> planes, packed;
  for (const cv::Mat& m0 : mats) {
    const cv::Mat m = m0.isContinuous() ? m0 : m0.clone();
    const size_t n_px = m.total(), e = m.elemSize();
    planes.resize(n_px * e);
    const unsigned char* px = m.ptr<unsigned char>();
    for (size_t i = 0; i < n_px; ++i)
      for (size_t b = 0; b < e; ++b) planes[b * n_px + i] = px[i * e + b];
    uLongf n = compressBound(uLong(planes.size()));
    packed.resize(n);
    compress2(packed.data(), &n, planes.data(), uLong(planes.size()), 2);
    PutU32(&s, uint32_t(m.type()));
    PutU32(&s, uint32_t(m.rows));
    PutU32(&s, uint32_t(m.cols));
    PutU32(&s, uint32_t(n));
    s.append(reinterpret_cast<const char*>(packed.data()), n);
  }
  PutU32(&s, uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(s.data()), uInt(s.size()))));
  return s;
}

std::string ShapeText(int type, int rows, int cols) {
  return std::to_string(cols) + "x" + std::to_string(rows) + " " + cv::typeToString(type);
}

// The largest entry of these shapes (bounds a file before it is read).
uint64_t MaxEntryBytes(const std::vector<ImageShape>& shapes) {
  uint64_t n = kMagicSize + kKeySize + 8 + 4;
  for (const ImageShape& sh : shapes)
    n += 16 + compressBound(
                  uLong(uint64_t(sh.rows) * uint64_t(sh.cols) * uint64_t(CV_ELEM_SIZE(sh.type))));
  return n;
}

// The images of entry bytes `s` (read from `where`), or nullopt (warned) if
// they are not whole, not the key's and trial's, or not of these shapes.
std::optional<std::vector<cv::Mat>> Decode(const std::string& s, const std::string& where,
                                           const std::string& key, int trial,
                                           const std::vector<ImageShape>& shapes) {
  const size_t bytes = s.size();
  if (bytes < kMagicSize + kKeySize + 12)
    return Warn(where, "not a whole entry (" + std::to_string(bytes) + " bytes)"), std::nullopt;
  const uint32_t crc =
      uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(s.data()), uInt(bytes - 4)));
  if (s.compare(0, kMagicSize, kMagic) != 0 || GetU32(s, bytes - 4) != crc)
    return Warn(where, "not a whole entry (its header or checksum does not match)"), std::nullopt;
  // The entry's own key and trial: one copied or moved to another name is not read.
  size_t at = kMagicSize + kKeySize;
  if (s.compare(kMagicSize, kKeySize, KeyField(key)) != 0 || GetU32(s, at) != uint32_t(trial))
    return Warn(where, "holds another key's or trial's frames"), std::nullopt;
  if (GetU32(s, at + 4) != uint32_t(shapes.size()))
    return Warn(where, "holds " + std::to_string(GetU32(s, at + 4)) + " images, expected " +
                           std::to_string(shapes.size())),
           std::nullopt;
  at += 8;
  std::vector<cv::Mat> out;
  out.reserve(shapes.size());
  std::vector<Bytef> planes;
  for (size_t k = 0; k < shapes.size(); ++k) {
    const ImageShape& sh = shapes[k];
    if (at + 16 > bytes - 4) return Warn(where, "ends early"), std::nullopt;
    const int type = int(GetU32(s, at)), rows = int(GetU32(s, at + 4)),
              cols = int(GetU32(s, at + 8));
    if (type != sh.type || rows != sh.rows || cols != sh.cols)
      return Warn(where, "image " + std::to_string(k) + " is " + ShapeText(type, rows, cols) +
                             ", expected " + ShapeText(sh.type, sh.rows, sh.cols)),
             std::nullopt;
    const uint32_t n = GetU32(s, at + 12);
    at += 16;
    if (n > bytes - 4 - at) return Warn(where, "ends early"), std::nullopt;
    cv::Mat m(rows, cols, type);
    const size_t n_px = m.total(), e = m.elemSize();
    planes.resize(n_px * e);
    uLongf got = uLongf(planes.size());
    if (uncompress(planes.data(), &got, reinterpret_cast<const Bytef*>(s.data() + at), uLong(n)) !=
            Z_OK ||
        got != planes.size())
      return Warn(where, "image " + std::to_string(k) + " does not inflate"), std::nullopt;
    at += n;
    unsigned char* px = m.ptr<unsigned char>();  // (continuous: made here)
    for (size_t i = 0; i < n_px; ++i)
      for (size_t b = 0; b < e; ++b) px[i * e + b] = planes[b * n_px + i];
    out.push_back(m);
  }
  if (at != bytes - 4) return Warn(where, "has bytes after its last image"), std::nullopt;
  return out;
}

}  // namespace

std::optional<std::vector<cv::Mat>> FrameCache::Read(const std::string& key, int trial,
                                                     const std::vector<ImageShape>& shapes) const {
  const std::string path = EntryPath(key, trial);
  std::optional<std::vector<cv::Mat>> out;
  if (memory_) {
    std::string s;
    {
      std::lock_guard<std::mutex> lock(memory_->mu);
      const auto it = memory_->entries.find(path);
      if (it == memory_->entries.end()) return std::nullopt;
      s = it->second;
    }
    out = Decode(s, "(in memory) " + path, key, trial, shapes);
  } else {
    std::error_code ec;
    if (!fs::exists(path, ec)) return std::nullopt;
    // Bounded before it is read.
    const uint64_t max_bytes = MaxEntryBytes(shapes);
    const uint64_t bytes = fs::file_size(path, ec);
    if (ec) return Warn(path, "cannot read its size: " + ec.message()), std::nullopt;
    if (bytes > max_bytes)
      return Warn(path, std::to_string(bytes) + " bytes, more than an entry of " +
                            std::to_string(shapes.size()) + " such images"),
             std::nullopt;
    std::string s(bytes, '\0');
    {
      std::ifstream in(path, std::ios::binary);
      in.read(s.data(), std::streamsize(bytes));
      if (in.gcount() != std::streamsize(bytes)) return Warn(path, "a short read"), std::nullopt;
    }
    out = Decode(s, path, key, trial, shapes);
  }
  if (out) ++read_;
  return out;
}

std::optional<std::vector<cv::Mat1w>> FrameCache::Read(const std::string& key, int trial,
                                                       int frames, cv::Size size) const {
  const auto mats = Read(
      key, trial, std::vector<ImageShape>(size_t(frames), {CV_16UC1, size.height, size.width}));
  if (!mats) return std::nullopt;
  return std::vector<cv::Mat1w>(mats->begin(), mats->end());
}

void FrameCache::Write(const std::string& key, int trial,
                       const std::vector<cv::Mat1w>& frames) const {
  Write(key, trial, std::vector<cv::Mat>(frames.begin(), frames.end()));
}

void FrameCache::Write(const std::string& key, int trial, const std::vector<cv::Mat>& mats) const {
  const fs::path path = EntryPath(key, trial);
  if (memory_) {
    std::string s = Encode(key, trial, mats);
    std::lock_guard<std::mutex> lock(memory_->mu);
    if (memory_->bytes_left->fetch_sub(int64_t(s.size())) < int64_t(s.size())) {
      memory_->bytes_left->fetch_add(int64_t(s.size()));
      ++memory_->over_budget;
      return;
    }
    memory_->entries[path.string()] = std::move(s);
    ++written_;
    return;
  }
  if (!Made()) return;
  const auto warn = [&](const std::string& why) {
    std::fprintf(stderr, "procamsim: warning: frame cache %s: not stored (%s)\n", path.c_str(),
                 why.c_str());
  };
  // The key's directory, made here or already there, and used through its
  // descriptor: never through a link left at its name (a shared cache).
  const fs::path key_dir = path.parent_path();
  ::mkdir(key_dir.c_str(), 0755);
  const int dir_fd = ::open(key_dir.c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (dir_fd < 0) return warn(key_dir.string() + " is not a directory procamsim can use (a link?)");
  RemoveDeadPartials(dir_fd, key_dir, key);
  const std::string s = Encode(key, trial, mats);
  std::string name = ".";  // (built up: g++ 12 warns falsely on "." + string here)
  name += path.filename().string();
  name += ".partial-" + HostName() + "-" + std::to_string(::getpid());
  // A new file, never through a link someone left at the partial's name:
  // O_EXCL | O_NOFOLLOW. Whatever holds the name already is not removed
  // (procamsim may not have made it): the entry is then not stored.
  const int fd =
      ::openat(dir_fd, name.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  const int open_errno = errno;
  bool ok = fd >= 0;
  for (size_t at = 0; ok && at < s.size();) {
    const ssize_t n = ::write(fd, s.data() + at, s.size() - at);
    if (n < 0 && errno == EINTR) continue;
    ok = n > 0;
    if (ok) at += size_t(n);
  }
  if (fd >= 0 && ::close(fd) != 0) ok = false;
  if (ok && ::renameat(dir_fd, name.c_str(), dir_fd, path.filename().c_str()) != 0) {
    ok = false;
    warn("cannot rename it into place");
  } else if (!ok) {
    warn(fd < 0 && open_errno == EEXIST
             ? "something else already holds " + (key_dir / name).string()
         : fd < 0 ? "cannot make its partial file"
                  : "cannot write it: disk full?");
  }
  if (!ok && fd >= 0) ::unlinkat(dir_fd, name.c_str(), 0);  // the partial made here
  ::close(dir_fd);
  if (!ok) return;
  ++written_;
}

}  // namespace procamsim
