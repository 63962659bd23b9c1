#include "eval/output.h"

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <variant>

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cmath>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <zlib.h>

#include "eval/input_error.h"
#include "sim/depth_models.h"

namespace procamsim {

namespace fs = std::filesystem;

namespace {}  // namespace

fs::path ResolvedPath(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path), ec);
  if (ec || p.empty()) throw InputError(path, "cannot resolve the path: " + ec.message());
  if (p.filename().empty() && p.has_parent_path() && p != p.root_path()) p = p.parent_path();
  return p;
}

bool IsSameOrAncestor(const fs::path& a, const fs::path& b) {
  auto bi = b.begin();
  for (auto ai = a.begin(); ai != a.end(); ++ai, ++bi)
    if (bi == b.end() || *ai != *bi) return false;
  return true;
}

bool ProcessAlive(long pid) {
  return pid == ::getpid() ? false : ::kill(pid_t(pid), 0) == 0 || errno == EPERM;
}

namespace {

// Whether the live process `pid` may be the one that made `sibling` (named
// after its pid). Pids are reused (pid_max is 32768 here, and a test suite
// wraps it): a thread id, a program other than procamsim, or a process that
// started after the sibling was last written cannot own it. Where /proc cannot
// tell, it may.
bool MayOwn(long pid, const fs::path& sibling) {
  if (!ProcessAlive(pid)) return false;
  const std::string proc = "/proc/" + std::to_string(pid);
  std::ifstream status(proc + "/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("Tgid:", 0) == 0 && std::stol(line.substr(5)) != pid) return false;  // a thread of another process
  struct stat self_exe, other_exe;
  if (::stat("/proc/self/exe", &self_exe) == 0 && ::stat((proc + "/exe").c_str(), &other_exe) == 0 &&
      (self_exe.st_dev != other_exe.st_dev || self_exe.st_ino != other_exe.st_ino))
    return false;  // another program
  // Its start (boot time + start ticks, field 22 of /proc/PID/stat) after the sibling's last change.
  std::ifstream stat_file(proc + "/stat"), boot("/proc/stat");
  std::string stat_line((std::istreambuf_iterator<char>(stat_file)), std::istreambuf_iterator<char>());
  const size_t close = stat_line.rfind(')');
  long long btime = -1;
  for (std::string line; std::getline(boot, line);)
    if (line.rfind("btime ", 0) == 0) btime = std::stoll(line.substr(6));
  struct stat st;
  if (close == std::string::npos || btime < 0 || ::lstat(sibling.c_str(), &st) != 0) return true;
  std::istringstream fields(stat_line.substr(close + 2));
  std::string field;
  unsigned long long start_ticks = 0;
  for (int i = 3; i <= 22 && fields >> field; ++i)
    if (i == 22) start_ticks = std::stoull(field);
  const double started = double(btime) + double(start_ticks) / double(::sysconf(_SC_CLK_TCK));
  const double changed = double(st.st_mtim.tv_sec) + 1e-9 * double(st.st_mtim.tv_nsec);
  return started <= changed + 1.5;  // btime has whole seconds
}

// Every run holds an exclusive flock on its partial (and on its previous
// output while it sets it aside) for as long as it lives; the kernel drops it
// when the process dies, however it dies. Returns the descriptor, or -1.
int LockPath(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
  if (fd < 0) return -1;
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

void Unlock(int* fd) {
  if (*fd >= 0) ::close(*fd);
  *fd = -1;
}

// Whether a live process holds `path`'s lock (or it cannot be told: then yes).
bool LockedByOther(const fs::path& path) {
  int fd = LockPath(path.string());
  if (fd < 0) return errno != ENOENT;
  Unlock(&fd);
  return false;
}

// ".<name>.<kind>-<pid>" -> pid, or -1.
long SiblingPid(const std::string& entry, const std::string& name, const std::string& kind) {
  const std::string prefix = "." + name + "." + kind + "-";
  if (entry.size() <= prefix.size() || entry.compare(0, prefix.size(), prefix) != 0) return -1;
  const std::string digits = entry.substr(prefix.size());
  if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) return -1;
  return std::stol(digits);
}

fs::path Sibling(const fs::path& target, const std::string& kind) {
  std::string name = ".";
  name += target.filename().string();
  name += "." + kind + "-" + std::to_string(::getpid());
  return target.parent_path() / name;
}

// Everything under `dir` (relative paths, sorted), the marker excluded.
std::vector<std::string> Contents(const fs::path& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    const std::string rel = fs::relative(it->path(), dir, ec).string();
    if (rel != kOutputMarker) out.push_back(rel);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// What the marker in `dir` lists (false: no marker of procamsim's there).
bool Listed(const fs::path& dir, std::set<std::string>* listed) {
  std::ifstream marker(dir / kOutputMarker);
  std::string line;
  if (!marker || !std::getline(marker, line) || line != kOutputMarkerHeader) return false;
  while (std::getline(marker, line))
    if (line != kOutputMarkerAdopted) listed->insert(line);
  return true;
}

// A directory procamsim may replace: empty, or marked and holding nothing but
// what the marker lists (a file a user put in is never deleted with it).
// `foreign` gets the first entry that is not procamsim's.
bool IsReplaceable(const fs::path& dir, std::string* foreign = nullptr) {
  std::error_code ec;
  if (fs::is_empty(dir, ec)) return true;
  std::set<std::string> listed;
  if (!Listed(dir, &listed)) return false;
  for (const auto& entry : Contents(dir))
    if (!listed.count(entry)) {
      if (foreign) *foreign = entry;
      return false;
    }
  return true;
}

// Holds procamsim's marker (a partial has it from its first moment).
bool IsMarked(const fs::path& dir) {
  std::ifstream marker(dir / kOutputMarker);
  std::string line;
  return marker && std::getline(marker, line) && line == kOutputMarkerHeader;
}

// Marked as a directory its user made (see kOutputMarkerAdopted).
bool IsAdopted(const fs::path& dir) {
  std::ifstream marker(dir / kOutputMarker);
  std::string line;
  return marker && std::getline(marker, line) && line == kOutputMarkerHeader &&
         std::getline(marker, line) && line == kOutputMarkerAdopted;
}

// The entries directly under `dir`, the marker excluded.
std::vector<fs::path> TopEntries(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename() != kOutputMarker) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

void WriteMarker(const fs::path& file, bool adopted, const std::vector<std::string>& entries,
                 const std::string& dir) {
  std::ofstream marker(file);
  marker << kOutputMarkerHeader << "\n";
  if (adopted) marker << kOutputMarkerAdopted << "\n";
  for (const auto& entry : entries) marker << entry << "\n";
  marker.close();
  if (!marker) throw InputError(dir, "cannot write the output marker");
}

std::string Head(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::string head(65536, '\0');
  in.read(head.data(), std::streamsize(head.size()));
  head.resize(size_t(in.gcount()));
  return head;
}

// Test hooks for the kill test: sleep for the milliseconds in `variable`.
void PauseForTests(const char* variable) {
  if (const char* ms = std::getenv(variable))
    std::this_thread::sleep_for(std::chrono::milliseconds(std::atoi(ms)));
}
// Inside a commit, between its renames.
void CommitPauseForTests() { PauseForTests("PROCAMSIM_TEST_COMMIT_PAUSE_MS"); }

// Removes a directory of procamsim's with its marker last, so that a run
// killed while removing it leaves a directory that is still recognisably ours
// (a marker and some of what it lists) for the next run to finish removing.
void RemoveMarkedDir(const fs::path& dir) {
  std::error_code ec;
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().filename() != kOutputMarker) entries.push_back(e.path());
  for (size_t i = 0; i < entries.size(); ++i) {
    fs::remove_all(entries[i], ec);
    if (i == 0) PauseForTests("PROCAMSIM_TEST_REMOVE_PAUSE_MS");
  }
  fs::remove(dir / kOutputMarker, ec);
  fs::remove(dir, ec);
}

// "o/", "o/." and "./o" all name o.
fs::path NormalTarget(const std::string& dir) {
  fs::path p = fs::path(dir).lexically_normal();
  while (p.has_parent_path() && p != p.parent_path() &&
         (p.filename().empty() || p.filename() == "."))
    p = p.parent_path();
  return p;
}

long PidMax() {
  std::ifstream in("/proc/sys/kernel/pid_max");
  long v = 0;
  return in >> v && v > 0 ? v : 4194304;
}

// Leftovers of killed runs for `target`, each proven procamsim's before it is
// touched: an aside copy of the previous output (a marked directory holding
// only what its marker lists) is put back if the target is missing; stale
// partials (marked directories; for files, empty or recognised by `file_ours`)
// and aside copies whose process is gone are removed. `file_ours` null: the
// target is a directory (files never have aside copies).
void RecoverSiblings(const fs::path& target, const OutputFile::Recogniser* file_ours) {
  std::error_code ec;
  if (!fs::is_directory(target.parent_path(), ec)) return;
  const bool directories = file_ours == nullptr;
  const std::string name = target.filename().string();
  const long pid_max = PidMax();
  std::vector<fs::path> stale;
  for (const auto& e : fs::directory_iterator(target.parent_path(), ec)) {
    const std::string entry = e.path().filename().string();
    for (const std::string kind : {"partial", "old"}) {
      if (!directories && kind == "old") continue;
      const long pid = SiblingPid(entry, name, kind);
      if (pid <= 0 || pid > pid_max || MayOwn(pid, e.path())) continue;
      const fs::file_status st = fs::symlink_status(e.path(), ec);
      bool ours;
      if (directories)
        ours = fs::is_directory(st) &&
               (kind == "old" ? IsReplaceable(e.path()) && fs::exists(e.path() / kOutputMarker, ec)
                              : IsMarked(e.path()));
      else
        ours = fs::is_regular_file(st) &&
               (fs::file_size(e.path(), ec) == 0 || (*file_ours)(Head(e.path())));
      // Proven ours, it may still be a live run's (it holds the lock): the pid
      // test alone was fooled once, and a live run's partial was removed.
      if (!ours || LockedByOther(e.path())) continue;
      if (kind == "old" && !fs::exists(fs::symlink_status(target, ec))) {
        fs::rename(e.path(), target, ec);  // a commit was killed between its two renames
        if (!ec) continue;
      }
      stale.push_back(e.path());
    }
  }
  for (const auto& p : stale) {
    if (directories)
      RemoveMarkedDir(p);
    else
      fs::remove(p, ec);
  }
}

}  // namespace

void RecoverOutput(const std::string& dir) {
  if (dir.empty()) return;
  const fs::path p = NormalTarget(dir);
  RecoverSiblings(fs::absolute(p), nullptr);
}

namespace {

void CheckDirTarget(const std::string& dir, const std::vector<std::string>& inputs) {
  if (dir.empty()) throw InputError("--out", "empty output path");
  const fs::path t = ResolvedPath(dir);
  auto refuse = [&](const std::string& why) {
    throw InputError(dir, "refusing to use as output directory: " + why);
  };
  if (t == t.root_path()) refuse("it is the root directory");
  if (IsSameOrAncestor(t, ResolvedPath(fs::current_path().string())))
    refuse("it is the current directory or one of its parents");
  for (const auto& in : inputs) {
    const fs::path ip = ResolvedPath(in);
    if (t == ip) refuse("it is an input of this run");
    if (IsSameOrAncestor(t, ip)) refuse("it holds " + in + ", an input of this run");
  }
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(dir, ec);
  if (!fs::exists(st)) return;
  if (fs::is_symlink(st)) refuse("it is a symbolic link");
  if (!fs::is_directory(st)) refuse("it exists and is not a directory");
  // Replacing or filling it needs write access to it; found now, not after the run.
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    refuse("it is not writable (" + std::string(std::strerror(errno)) +
           "); make it writable or choose a new path");
  std::string foreign;
  if (!IsReplaceable(dir, &foreign)) {
    if (!foreign.empty())
      refuse("it holds '" + foreign +
             "', which procamsim did not write there; move it or choose a new path");
    refuse(std::string("it is a non-empty directory procamsim did not write (no ") + kOutputMarker +
           " inside); choose a new path or empty it yourself");
  }
}

void CheckFileTarget(const std::string& path, const OutputFile::Recogniser& ours) {
  if (path.empty()) throw InputError("--out", "empty output path");
  auto refuse = [&](const std::string& why) {
    throw InputError(path, "refusing to write: " + why);
  };
  std::error_code ec;
  const fs::path p(path);
  const fs::path parent = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  if (!fs::is_directory(parent, ec)) refuse("no such directory " + parent.string());
  const fs::file_status st = fs::symlink_status(p, ec);
  if (!fs::exists(st)) return;
  if (fs::is_symlink(st)) refuse("it is a symbolic link");
  if (!fs::is_regular_file(st)) refuse("it exists and is not a regular file");
  if (!ours(Head(p)))
    refuse("it exists and was not written by procamsim; choose a new name or remove it yourself");
}

}  // namespace

OutputDir::OutputDir(const std::string& dir, const std::vector<std::string>& inputs)
    : dir_(dir), inputs_(inputs) {
  CheckDirTarget(dir_, inputs_);
  const fs::path p = NormalTarget(dir);
  dir_ = p.string();
  std::error_code ec;
  for (fs::path a = fs::absolute(p).parent_path(); !a.empty() && !fs::exists(a, ec);
       a = a.parent_path()) {
    created_parents_.insert(created_parents_.begin(), a.string());
    if (a == a.parent_path()) break;
  }
  try {
    fs::create_directories(fs::absolute(p).parent_path());
    RecoverSiblings(fs::absolute(p), nullptr);
    CheckDirTarget(dir_, inputs_);  // a restored aside copy is a marked directory
    // A path of that name that is not ours (RecoverSiblings left it) is never written into or
    // deleted.
    const std::string tmp = Sibling(fs::absolute(p), "partial").string();
    if (!fs::create_directory(tmp))
      throw fs::filesystem_error("exists and is not procamsim's", tmp,
                                 std::make_error_code(std::errc::file_exists));
    tmp_ = tmp;
    lock_fd_ = LockPath(tmp_);  // before the marker: a marked partial is always locked
    if (lock_fd_ < 0)
      throw fs::filesystem_error("cannot lock", tmp_, std::error_code(errno, std::generic_category()));
    std::ofstream marker(fs::path(tmp_) / kOutputMarker);
    marker << kOutputMarkerHeader << "\n";
    if (!marker)
      throw fs::filesystem_error("cannot write the marker file", tmp_,
                                 std::make_error_code(std::errc::io_error));
  } catch (const fs::filesystem_error& e) {
    const std::error_code code = e.code();
    if (!tmp_.empty()) RemoveMarkedDir(tmp_);
    Unlock(&lock_fd_);
    for (auto it = created_parents_.rbegin(); it != created_parents_.rend(); ++it)
      fs::remove(*it, ec);
    throw InputError(dir, "cannot write here: " + code.message());
  }
}

OutputDir::~OutputDir() {
  if (committed_) return;
  std::error_code ec;
  RemoveMarkedDir(tmp_);
  Unlock(&lock_fd_);
  for (auto it = created_parents_.rbegin(); it != created_parents_.rend(); ++it)
    fs::remove(*it, ec);  // only if empty
}

std::string OutputDir::Path(const std::string& name) const {
  return (fs::path(tmp_) / name).string();
}

void OutputDir::Commit() {
  CheckDirTarget(dir_, inputs_);  // the target may have changed while the run worked
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(dir_, ec);
  if (fs::is_directory(st) && (fs::is_empty(dir_, ec) || IsAdopted(dir_))) {
    CommitInPlace();  // the user's own directory: never renamed or removed
    return;
  }
  // the marker lists what this run wrote: only that may be deleted with it later
  WriteMarker(fs::path(tmp_) / kOutputMarker, false, Contents(tmp_), dir_);
  if (fs::exists(st)) {
    const fs::path aside = Sibling(fs::absolute(dir_), "old");
    if (fs::exists(
            fs::symlink_status(aside, ec)))  // not ours, or RecoverSiblings would have taken it
      throw InputError(dir_,
                       "cannot replace: " + aside.string() + " exists and is not procamsim's");
    // Locked before it is renamed aside, so that no other run takes the aside
    // copy for a killed run's (the lock follows the directory).
    int old_lock = LockPath(dir_);
    if (old_lock < 0) throw InputError(dir_, "cannot replace: another run is replacing it");
    fs::rename(dir_, aside);
    CommitPauseForTests();
    fs::rename(tmp_, dir_, ec);
    if (ec) {
      fs::rename(aside, dir_);
      Unlock(&old_lock);
      throw InputError(dir_, "cannot replace: " + ec.message());
    }
    committed_ = true;
    Unlock(&lock_fd_);
    RemoveMarkedDir(aside);
    Unlock(&old_lock);
  } else {
    CommitPauseForTests();
    fs::rename(tmp_, dir_);
    committed_ = true;
    Unlock(&lock_fd_);
  }
}

// Fills the user's directory in place. Every moment, each directory involved is
// one the next run recognises as procamsim's: the target holds a marker listing
// what it holds (the previous one until the new one is renamed over it); the
// aside copy and the partial are marked and locked.
void OutputDir::CommitInPlace() {
  std::error_code ec;
  const fs::path target(dir_);
  const fs::path aside = Sibling(fs::absolute(dir_), "old");
  if (fs::exists(fs::symlink_status(aside, ec)))
    throw InputError(dir_, "cannot replace: " + aside.string() + " exists and is not procamsim's");
  PauseForTests("PROCAMSIM_TEST_INPLACE_PAUSE_MS");  // after the run's last check
  int target_lock = LockPath(dir_);
  if (target_lock < 0) throw InputError(dir_, "cannot replace: another run is replacing it");
  const std::vector<std::string> fresh = Contents(tmp_);
  // Checked again under the lock, and only what the marker lists is moved: a
  // file the user put in since the run's last check is never taken aside
  // (and deleted with the aside copy).
  std::set<std::string> listed;
  Listed(target, &listed);
  std::vector<fs::path> previous = TopEntries(target);
  for (const auto& p : previous)
    if (!listed.count(p.filename().string())) {
      Unlock(&target_lock);
      throw InputError(dir_, "refusing to use as output directory: it holds '" +
                                 p.filename().string() +
                                 "', which procamsim did not write there; move it or choose a "
                                 "new path");
    }
  int aside_lock = -1;
  bool marker_in = false;
  std::vector<fs::path> moved;  // previous entries now aside
  try {
    if (!previous.empty()) {  // the previous files go aside, into a marked directory
      fs::create_directory(aside);
      aside_lock = LockPath(aside.string());
      WriteMarker(aside / kOutputMarker, false, Contents(target), dir_);
      for (const auto& p : previous) {
        fs::rename(p, aside / p.filename());
        moved.push_back(p);
      }
    }
    CommitPauseForTests();
    // The new marker (written in the partial, then renamed over the old one)
    // lists the files before they come in.
    const fs::path next = fs::path(tmp_) / (std::string(kOutputMarker) + ".next");
    WriteMarker(next, true, fresh, dir_);
    fs::rename(next, target / kOutputMarker);
    marker_in = true;
    for (const auto& p : TopEntries(tmp_)) fs::rename(p, target / p.filename());
  } catch (const fs::filesystem_error& e) {
    // Before the new marker came in, the previous result is whole: put it back.
    if (!marker_in) {
      for (const auto& p : moved) fs::rename(aside / p.filename(), p, ec);
      if (fs::exists(aside, ec)) RemoveMarkedDir(aside);
    }
    Unlock(&aside_lock);
    Unlock(&target_lock);
    throw InputError(dir_, std::string("cannot fill in place: ") + e.code().message());
  }
  committed_ = true;
  RemoveMarkedDir(tmp_);
  Unlock(&lock_fd_);
  if (!previous.empty()) RemoveMarkedDir(aside);
  Unlock(&aside_lock);
  Unlock(&target_lock);
}

OutputFile::OutputFile(const std::string& path, Recogniser ours)
    : path_(path), ours_(std::move(ours)) {
  CheckFileTarget(path_, ours_);
  const fs::path abs = fs::absolute(path_);
  RecoverSiblings(abs, &ours_);
  const std::string tmp = Sibling(abs, "partial").string();
  std::error_code ec;
  if (fs::exists(
          fs::symlink_status(tmp, ec)))  // not ours, or RecoverSiblings would have removed it
    throw InputError(path_, "cannot write: " + tmp + " exists and is not procamsim's");
  std::ofstream probe(tmp, std::ios::binary);
  if (!probe) throw InputError(path_, "cannot write here: " + std::string(std::strerror(errno)));
  tmp_ = tmp;
  lock_fd_ = LockPath(tmp_);
}

OutputFile::~OutputFile() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(tmp_, ec);
  }
  Unlock(&lock_fd_);
}

void OutputFile::Commit() {
  CheckFileTarget(path_, ours_);
  CommitPauseForTests();
  fs::rename(tmp_, path_);
  committed_ = true;
}

namespace {

// -0.0 reads as a sign where there is none (e.g. a rotation's zero entries).
void PositiveZeros(nlohmann::json* j) {
  if (j->is_number_float()) {
    if (j->get<double>() == 0) *j = 0.0;
  } else if (j->is_structured()) {
    for (auto& e : *j) PositiveZeros(&e);
  }
}

// An sRGB chunk (rendering intent: perceptual) right after IHDR. OpenCV's PNG
// writer cannot add one; the chunk is 13 bytes with a CRC (zlib).
std::vector<uchar> WithSrgbChunk(std::vector<uchar> png) {
  constexpr size_t kAfterIhdr = 8 + 4 + 4 + 13 + 4;
  CV_Assert(png.size() > kAfterIhdr && std::memcmp(&png[12], "IHDR", 4) == 0);
  const uchar body[5] = {'s', 'R', 'G', 'B', 0};
  const uint32_t crc = uint32_t(crc32(crc32(0, nullptr, 0), body, 5));
  const uchar chunk[13] = {0,
                           0,
                           0,
                           1,
                           body[0],
                           body[1],
                           body[2],
                           body[3],
                           body[4],
                           uchar(crc >> 24),
                           uchar(crc >> 16),
                           uchar(crc >> 8),
                           uchar(crc)};
  png.insert(png.begin() + kAfterIhdr, chunk, chunk + 13);
  return png;
}

}  // namespace

void CheckJsonNesting(const std::string& text, const std::string& where, int max_depth,
                      size_t max_values) {
  int depth = 0;
  size_t separators = 0;  // ',' and ':' outside strings: the values, within one
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if ((c == '[' || c == '{') && ++depth > max_depth) {
      throw InputError(where, "JSON nested more than " + std::to_string(max_depth) + " deep");
    } else if (c == ']' || c == '}') {
      --depth;
    } else if ((c == ',' || c == ':') && max_values && ++separators >= max_values) {
      throw InputError(where, "JSON of more than " + std::to_string(max_values) + " values");
    }
  }
}

std::string ReadRegularFile(const std::string& path, uintmax_t max_bytes) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path, "not a regular file");
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) throw InputError(path, "cannot read: " + ec.message());
  if (size > max_bytes)
    throw InputError(path, "larger than " + std::to_string(max_bytes >> 20) +
                               " MiB: not a file procamsim reads");
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  if (!in && !in.eof()) throw InputError(path, "cannot read");
  return s.str();
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path);
}

void WriteJson(const std::string& path, const nlohmann::json& j) {
  nlohmann::json clean = j;
  PositiveZeros(&clean);
  std::ofstream out(path);
  out << clean.dump(2) << "\n";
  if (!out) throw std::runtime_error("cannot write " + path);
}

void WriteImage(const std::string& path, const cv::Mat& image) {
  std::vector<int> params;
  if (path.size() > 4 && path.compare(path.size() - 4, 4, ".exr") == 0)
    params = {cv::IMWRITE_EXR_TYPE, cv::IMWRITE_EXR_TYPE_FLOAT};  // 32-bit, never half
  if (!cv::imwrite(path, image, params)) throw std::runtime_error("cannot write " + path);
}

void WriteSrgbPng(const std::string& path, const cv::Mat& image) {
  CV_Assert(image.depth() == CV_8U);
  std::vector<uchar> png;
  if (!cv::imencode(".png", image, png)) throw std::runtime_error("cannot encode " + path);
  png = WithSrgbChunk(std::move(png));
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(png.data()), std::streamsize(png.size()));
  if (!out) throw std::runtime_error("cannot write " + path);
}

void WriteProjectorUvExr(const std::string& path, const cv::Mat2f& uv) {
  // OpenCV names a 3-channel EXR's channels B, G, R for Mat channels 0, 1, 2.
  cv::Mat3f bgr(uv.rows, uv.cols);
  for (int v = 0; v < uv.rows; ++v)
    for (int u = 0; u < uv.cols; ++u) {
      const cv::Vec2f q = uv(v, u);
      bgr(v, u) = cv::Vec3f(std::isnan(q[0]) ? NAN : 1.f, q[1], q[0]);
    }
  WriteImage(path, bgr);
}

nlohmann::json PoseJson(const Rigid3& T) {
  nlohmann::json m = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < 4; ++c) row.push_back(T.matrix()(r, c));
    m.push_back(row);
  }
  const Eigen::Quaterniond q(T.linear());
  return {{"world_from_sensor", m},
          {"position_m", {T.translation().x(), T.translation().y(), T.translation().z()}},
          {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}},
          {"convention", "opencv camera frame: x right, y down, z forward"}};
}

nlohmann::json DepthSensorJson(const DepthSensorOptions& o) {
  nlohmann::json j = {{"model", o.model}, {"fps", o.fps}};
  for (const auto& [key, value] : FindDepthModel(o.model)->make(o)->Sidecar())
    std::visit(
        [&, &key = key](const auto& v) {
          if constexpr (std::is_same_v<std::decay_t<decltype(v)>, Eigen::Vector3d>)
            j[key] = {v.x(), v.y(), v.z()};
          else
            j[key] = v;
        },
        value);
  return j;
}

nlohmann::json IntrinsicsJson(const CameraIntrinsics& k) {
  return {{"width", k.width},
          {"height", k.height},
          {"fx", k.fx},
          {"fy", k.fy},
          {"cx", k.cx},
          {"cy", k.cy},
          {"distortion", [&] {
             nlohmann::json d = {{"model", k.distortion.HasThinPrism() ? "brown_conrady_thin_prism"
                                                                        : "brown_conrady"},
                                 {"k1", k.distortion.k1},
                                 {"k2", k.distortion.k2},
                                 {"p1", k.distortion.p1},
                                 {"p2", k.distortion.p2},
                                 {"k3", k.distortion.k3}};
             if (k.distortion.HasThinPrism()) {
               d["s1"] = k.distortion.s1, d["s2"] = k.distortion.s2;
               d["s3"] = k.distortion.s3, d["s4"] = k.distortion.s4;
               d["opencv"] = k.distortion.OpenCvCoefficients();
             }
             return d;
           }()}};
}

nlohmann::json LightsJson(const Scene& world) {
  nlohmann::json sun = nullptr;
  if (world.sun.On()) {
    const SunLight& s = world.sun;
    sun = {{"illuminance_lux", s.illuminance_lux},
           {"to_sun", {s.to_sun.x(), s.to_sun.y(), s.to_sun.z()}}};
    if (s.window)
      sun["window"] = {
          {"centre_m", {s.window_centre_m.x(), s.window_centre_m.y(), s.window_centre_m.z()}},
          {"normal", {s.window_normal.x(), s.window_normal.y(), s.window_normal.z()}},
          {"width_m", s.window_width_m},
          {"height_m", s.window_height_m}};
  }
  nlohmann::json lamps = nlohmann::json::array();
  for (const PointLight& l : world.lamps)
    lamps.push_back({{"position_m", {l.position_m.x(), l.position_m.y(), l.position_m.z()}},
                     {"intensity_cd", l.intensity_cd},
                     {"beam_deg", l.beam_deg},  // 0: isotropic
                     {"aim", {l.aim.x(), l.aim.y(), l.aim.z()}},
                     {"profile", "I 2^-((2 psi / beam)^2) at psi off the aim"}});
  return {{"sun", sun}, {"lamps", lamps}};
}

nlohmann::json ColorSidecar(const RgbCameraOptions& c, const Rigid3& world_from_camera,
                            const Rigid3& world_from_projector, const ProjectorOptions& p,
                            double timestamp_s, double exposure_s, double ambient_lux, int frame) {
  const char* bayer = !c.bayer                             ? "none (three channels per pixel)"
                      : c.demosaic == Demosaic::kEdgeAware ? "RGGB, OpenCV edge-aware demosaicing"
                                                           : "RGGB, OpenCV bilinear demosaicing";
  return {
      {"frame", frame},
      {"timestamp_s", timestamp_s},
      {"exposure_s", exposure_s},
      {"ambient_lux", ambient_lux},
      {"encoding", "sRGB 8-bit (PNG sRGB chunk)"},
      {"gt_projector_uv_channels",
       {{"R", "u (projector px)"},
        {"G", "v (projector px)"},
        {"B", "1 where lit; all NaN where no projector pixel lights this pixel"}}},
      {"camera",
       {{"intrinsics", IntrinsicsJson(c.intrinsics)},
        {"pose", PoseJson(world_from_camera)},
        {"gain", c.gain},
        {"full_well_e", c.full_well_e},
        {"read_noise_e", c.read_noise_e},
        {"samples_per_pixel", c.samples_per_axis * c.samples_per_axis},
        {"aperture_mm", c.aperture_mm},
        {"focus_m", c.focus_m},
        {"vignetting_cos4_share", c.vignetting},
        {"bayer", bayer},
        {"prnu", c.prnu},
        {"dsnu_e", c.dsnu_e},
        {"adc_bits", c.adc_bits},
        {"sensor_seed", c.sensor_seed},
        {"ae_metering", c.ae_metering == AeMetering::kMean ? "mean" : "percentile"},
        {"jpeg_quality", c.jpeg_quality},
        {"motion_blur", c.motion_blur},
        {"rolling_shutter_readout_s", c.rolling_shutter / c.fps},
        {"row_exposure_centre",
         "timestamp_s + ((row + sensor_y0) / (sensor_rows - 1) - 1/2) * rolling_shutter_readout_s"},
        {"sensor_y0", c.sensor_y0},
        {"sensor_rows", c.sensor_rows ? c.sensor_rows : c.sensor_y0 + c.intrinsics.height}}},
      {"projector",
       {{"intrinsics", IntrinsicsJson(p.intrinsics)},
        {"pose", PoseJson(world_from_projector)},
        {"brightness_lm", p.brightness_lm},
        {"black_level", p.black_level},
        {"gamma", p.gamma},
        {"refresh_hz", p.refresh_hz},
        {"input_lag_ms", p.input_lag_ms},
        {"aperture_mm", p.aperture_mm},
        {"focus_m", p.focus_m},
        {"lens_samples_per_axis", p.lens_samples_per_axis},
        {"scanout", p.scanout == ProjectorOptions::Scanout::kGlobal ? "global" : "progressive"}}}};
}

nlohmann::json DepthSidecar(const DepthSensorOptions& o, const Rigid3& world_from_sensor,
                            double timestamp_s, int frame) {
  const CameraIntrinsics& k = o.intrinsics;
  const nlohmann::json intr = IntrinsicsJson(k);
  return {{"frame", frame},
          {"timestamp_s", timestamp_s},
          {"width", k.width},
          {"height", k.height},
          {"intrinsics", {{"fx", k.fx}, {"fy", k.fy}, {"cx", k.cx}, {"cy", k.cy}}},
          {"distortion", intr["distortion"]},
          {"depth_scale", 0.001},
          {"depth_unit", "mm"},
          {"invalid_value", 0},
          {"semantics", "planar_z"},
          {"sensor_pose", PoseJson(world_from_sensor)},
          {"sensor", DepthSensorJson(o)}};
}

std::string FrameStem(const char* prefix, int i) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s_%04d", prefix, i);
  return buf;
}

int FrameCount(int max_frames, size_t available) {
  return max_frames < 0 ? int(available) : std::min<int>(max_frames, int(available));
}

void WriteDepthFrame(const OutputDir& out, int i, const DepthSensorOptions& cam,
                     const Rigid3& world_from_camera, const DepthCapture& c, double timestamp_s,
                     int frame) {
  WriteImage(out.Path(FrameStem("depth", i) + ".png"), c.frame.depth_mm);
  WriteJson(out.Path(FrameStem("depth", i) + ".json"),
            DepthSidecar(cam, world_from_camera, timestamp_s, frame));
  WriteImage(out.Path(FrameStem("gt_depth", i) + ".exr"), c.gt_planar_z_m);
  WriteImage(out.Path(FrameStem("gt_ids", i) + ".png"), c.gt_ids);
  if (!c.ir_dn.empty()) WriteImage(out.Path(FrameStem("ir", i) + ".png"), c.ir_dn);
  if (!c.disparity_px.empty())
    WriteImage(out.Path(FrameStem("disparity", i) + ".exr"), c.disparity_px);
}

void WriteColorFrame(const OutputDir& out, int i, const RgbCameraOptions& camera,
                     const ProjectorOptions& projector, const Rigid3& world_from_camera,
                     const Rigid3& world_from_projector, const RgbCapture& c, double ambient_lux,
                     int frame, const Scene* world) {
  WriteSrgbPng(out.Path(FrameStem("color", i) + ".png"), c.image);
  nlohmann::json sidecar = ColorSidecar(camera, world_from_camera, world_from_projector, projector,
                                        c.timestamp_s, c.exposure_s, ambient_lux, frame);
  if (world) sidecar["lights"] = LightsJson(*world);
  WriteJson(out.Path(FrameStem("color", i) + ".json"), sidecar);
  WriteProjectorUvExr(out.Path(FrameStem("gt_projector_uv", i) + ".exr"), c.gt_projector_uv);
  WriteImage(out.Path(FrameStem("gt_ids", i) + ".png"), c.gt_ids);
}

}  // namespace procamsim
