#include "eval/protocol_child.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "eval/input_error.h"
#include "eval/output.h"

extern char** environ;

namespace procamsim {

namespace {
constexpr size_t kMaxLine = 64u << 20;  // an answer line: 64 MiB (a projector image as base64 fits)
// The values in an answer at most (events, 21 landmarks of a few hands: a few
// hundred); checked before the line is parsed.
constexpr size_t kMaxAnswerValues = 1u << 16;
}  // namespace

std::string Joined(const std::vector<std::string>& argv) {
  std::string s;
  for (const auto& a : argv) s += (s.empty() ? "" : " ") + a;
  return s;
}

std::string Printable(std::string s) {
  for (char& c : s)
    if ((unsigned char)c < 0x20 || (unsigned char)c >= 0x7f) c = '?';
  return s;
}

std::string StderrTail(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return "";
  f.seekg(0, std::ios::end);
  const std::streamoff size = f.tellg();
  const std::streamoff from = std::max<std::streamoff>(0, size - 4096);
  f.seekg(from);
  std::string text(size_t(size - from), '\0');
  f.read(text.data(), std::streamsize(text.size()));
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r' || text.back() == ' '))
    text.pop_back();
  if (text.empty()) return "";
  std::string last =
      text.substr(text.find_last_of('\n') == std::string::npos ? 0 : text.find_last_of('\n') + 1);
  for (char& c : last)
    if (c == '\r' || c == '\t') c = ' ';
  if (last.size() > 200) last = last.substr(0, 200) + "...";
  return "; its stderr ends: '" + Printable(last) + "'";
}

std::string ValidateCommand(const std::vector<std::string>& command) {
  if (command.empty() || command[0].empty()) return "command must name a program and its arguments";
  if (command.size() > 256) return "command has more than 256 words";
  for (const auto& a : command) {
    if (a.find('\0') != std::string::npos) return "command words must not contain NUL bytes";
    if (a.size() > 4096) return "command words must be under 4096 bytes";
  }
  return "";
}

StderrFile::StderrFile() {
  std::string path =
      (std::filesystem::temp_directory_path() / "procamsim-external-XXXXXX").string();
  fd_ = ::mkostemp(path.data(), O_CLOEXEC);  // not inherited by the programs started
  if (fd_ < 0) throw std::runtime_error("cannot create a temporary file for the detector's stderr");
  const std::string by_fd = "/proc/self/fd/" + std::to_string(fd_);
  if (::access(by_fd.c_str(), R_OK | W_OK) == 0 && ::unlink(path.c_str()) == 0) {
    path_ = by_fd;
  } else {
    path_ = named_ = path;
  }
}

StderrFile::~StderrFile() {
  ::close(fd_);
  if (!named_.empty()) ::unlink(named_.c_str());
}

ProtocolChild::ProtocolChild(std::vector<std::string> command, std::string where,
                             std::string stderr_path)
    : command_(std::move(command)), where_(std::move(where)), stderr_path_(std::move(stderr_path)) {
  std::signal(SIGPIPE, SIG_IGN);  // a dead reader is an EPIPE, not the end of procamsim
  int in[2], out[2];
  if (::pipe2(in, O_CLOEXEC) != 0 || ::pipe2(out, O_CLOEXEC) != 0)
    Fail("cannot create pipes: " + std::string(std::strerror(errno)));
  const int err = ::open(stderr_path_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, in[0], 0);
  posix_spawn_file_actions_adddup2(&fa, out[1], 1);
  if (err >= 0) posix_spawn_file_actions_adddup2(&fa, err, 2);
  std::vector<char*> argv;
  for (const auto& a : command_) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  // Its own process group: what it starts is ended with it.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  const int rc = posix_spawnp(&pid_, command_[0].c_str(), &fa, &attr, argv.data(), environ);
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&fa);
  ::close(in[0]), ::close(out[1]);
  if (err >= 0) ::close(err);
  to_ = in[1], from_ = out[0];
  // Writes never block past the timeout: a program that stops reading is a fault, not a hang.
  ::fcntl(to_, F_SETFL, ::fcntl(to_, F_GETFL) | O_NONBLOCK);
  if (rc != 0) {
    pid_ = -1;
    Fail("cannot start: " + std::string(std::strerror(rc)));
  }
}
ProtocolChild::~ProtocolChild() { Close(0.5); }

void ProtocolChild::CloseInput() {
  if (to_ >= 0) ::close(to_), to_ = -1;
}
std::string ProtocolChild::Close(double timeout_s) {
  CloseInput();
  if (from_ >= 0) ::close(from_), from_ = -1;
  if (pid_ <= 0) return "";
  const pid_t pid = pid_;
  pid_ = -1;
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  do {
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      ::kill(-pid, SIGKILL);  // whatever it started and left running
      if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return "";
      return WIFEXITED(status) ? "exited with status " + std::to_string(WEXITSTATUS(status)) +
                                     " at the end of the run (expected 0)"
                               : "was killed by signal " + std::to_string(WTERMSIG(status)) +
                                     " at the end of the run";
    }
    ::usleep(5000);
  } while (std::chrono::steady_clock::now() < deadline);
  ::kill(-pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  return "did not exit within " + Seconds(timeout_s) + " of the end of its input; killed";
}
void ProtocolChild::Fail(const std::string& what) const {
  throw InputError(where_, "external detector '" + Joined(command_) + "': " + context_ + what +
                               StderrTail(stderr_path_));
}

void ProtocolChild::Write(const void* data, size_t n, double timeout_s) {
  const char* p = static_cast<const char*>(data);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (n > 0) {
    pollfd pf{to_, POLLOUT, 0};
    const int ms = int(std::max(
        0.0, std::chrono::duration<double, std::milli>(deadline - std::chrono::steady_clock::now())
                 .count()));
    const int r = ::poll(&pf, 1, ms);
    if (r == 0)
      Fail("did not read its input within " + Seconds(timeout_s) + " (the " + timeout_option_ + " option)");
    if (r < 0 && errno == EINTR) continue;
    if (r > 0 && (pf.revents & (POLLERR | POLLHUP)) && !(pf.revents & POLLOUT))
      Fail(ExitText("closed its stdin"));
    const ssize_t w = ::write(to_, p, n);
    if (w < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      Fail(errno == EPIPE ? ExitText("closed its stdin")
                          : "cannot write to it: " + std::string(std::strerror(errno)));
    }
    p += w, n -= size_t(w);
  }
}
void ProtocolChild::WriteLine(const nlohmann::json& j, double timeout_s) {
  const std::string s = j.dump() + "\n";
  Write(s.data(), s.size(), timeout_s);
}

std::string ProtocolChild::ReadLine(double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    const size_t nl = buf_.find('\n');
    if (nl != std::string::npos) {
      std::string line = buf_.substr(0, nl);
      buf_.erase(0, nl + 1);
      return line;
    }
    if (buf_.size() > kMaxLine) Fail("printed a line longer than 64 MiB");
    pollfd pf{from_, POLLIN, 0};
    const int ms = int(std::max(
        0.0, std::chrono::duration<double, std::milli>(deadline - std::chrono::steady_clock::now())
                 .count()));
    const int r = ::poll(&pf, 1, ms);
    if (r == 0) Fail("no answer within " + Seconds(timeout_s) + " (the " + timeout_option_ + " option)");
    if (r < 0) {
      if (errno == EINTR) continue;
      Fail("cannot read from it: " + std::string(std::strerror(errno)));
    }
    char tmp[65536];
    const ssize_t n = ::read(from_, tmp, sizeof tmp);
    if (n == 0) Fail(ExitText("closed its stdout"));
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      Fail("cannot read from it: " + std::string(std::strerror(errno)));
    }
    buf_.append(tmp, size_t(n));
  }
}

nlohmann::json ProtocolChild::ReadJson(double timeout_s, const char* type) {
  const std::string line = ReadLine(timeout_s);
  try {
    CheckJsonNesting(line, "its answer", 64, kMaxAnswerValues);
  } catch (const InputError& e) {
    Fail("printed " + e.message + " (stdout is the protocol: one short JSON object a line)");
  }
  nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
  if (j.is_discarded() || !j.is_object())
    Fail("printed something that is not a JSON object: '" + Clip(line) +
         "' (stdout is the protocol; log to stderr)");
  if (j.contains("type") && j["type"] == "error")
    Fail("reported an error: " + Printable(j.contains("message") && j["message"].is_string()
                                               ? j["message"].get<std::string>()
                                               : j.dump()));
  if (!j.contains("type") || j["type"] != type)
    Fail("answered '" + Clip(line) + "', expected a \"" + type + "\" message");
  return j;
}

std::string ProtocolChild::Seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%g s", s);
  return b;
}
std::string ProtocolChild::Clip(const std::string& s) {
  return Printable(s.size() > 120 ? s.substr(0, 120) + "..." : s);
}
std::string ProtocolChild::ExitText(const char* otherwise) {
  int status = 0;
  for (int i = 0; i < 100 && pid_ > 0; ++i) {  // up to 1 s for it to be reaped
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      ::kill(-pid_, SIGKILL);
      pid_ = -1;
      if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
      if (WIFSIGNALED(status)) return "was killed by signal " + std::to_string(WTERMSIG(status));
    }
    ::usleep(10000);
  }
  return otherwise;
}

}  // namespace procamsim
