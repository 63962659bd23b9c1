// One program in another process speaking a JSON-lines protocol over its stdin
// and stdout (docs/protocol.md): procamsim's external touch detectors and hand
// landmark detectors both run through it. Its stderr goes to a file.
//
// Faults are errors, not hangs: every write and read has a timeout, and a
// program that exits, closes a pipe, prints garbage or reports an error ends
// the run with one line (an InputError at the scenario's `where`) naming the
// command, what it was doing (SetContext) and the last line of its stderr.
#pragma once

#include <string>
#include <vector>

#include <sys/types.h>

#include <nlohmann/json.hpp>

namespace procamsim {

class ProtocolChild {
 public:
  // Starts `command` (argv; command[0] looked up in PATH unless it has a '/') in its own
  // process group, stderr appended to `stderr_path`.
  ProtocolChild(std::vector<std::string> command, std::string where, std::string stderr_path);
  ~ProtocolChild();
  ProtocolChild(const ProtocolChild&) = delete;
  ProtocolChild& operator=(const ProtocolChild&) = delete;

  // EOF on its stdin.
  void CloseInput();
  // EOF on its stdin, then up to `timeout_s` for it to exit; "" if it exited
  // with status 0, else what happened (it is killed past the timeout).
  std::string Close(double timeout_s);

  [[noreturn]] void Fail(const std::string& what) const;
  void SetContext(const std::string& c) { context_ = c; }
  // The option a timeout message names ("timeout_s" unless set).
  void SetTimeoutOption(const std::string& name) { timeout_option_ = name; }

  void Write(const void* data, size_t n, double timeout_s);
  void WriteLine(const nlohmann::json& j, double timeout_s);
  // One line of its stdout (without the newline), within the timeout.
  std::string ReadLine(double timeout_s);
  // One line that must be a JSON object of "type" `type` (an "error" message fails).
  nlohmann::json ReadJson(double timeout_s, const char* type);

 private:
  static std::string Seconds(double s);
  static std::string Clip(const std::string& s);
  std::string ExitText(const char* otherwise);

  std::vector<std::string> command_;
  std::string where_, stderr_path_;
  pid_t pid_ = -1;
  int to_ = -1, from_ = -1;
  std::string buf_, context_, timeout_option_ = "timeout_s";
};

// "" if `command` can be an argv (a program, at most 256 words of under 4096 bytes, no NUL),
// else what is wrong.
std::string ValidateCommand(const std::vector<std::string>& command);
// The command as one line ("prog arg ...").
std::string Joined(const std::vector<std::string>& argv);
// Text from a program, safe on a terminal: control bytes and non-ASCII as '?'.
std::string Printable(std::string s);
// "; its stderr ends: '...'" with the last non-empty line the program wrote, or "".
std::string StderrTail(const std::string& path);
// A new empty temporary file for a program's stderr (procamsim-external-XXXXXX), there as
// long as this object is. It is unlinked at once and reached through path()
// (/proc/self/fd/N), so that a procamsim killed or interrupted leaves nothing in the
// temporary directory (without /proc: the named file, removed by the destructor). The
// constructor throws std::runtime_error if no file can be made.
class StderrFile {
 public:
  StderrFile();
  ~StderrFile();
  StderrFile(const StderrFile&) = delete;
  StderrFile& operator=(const StderrFile&) = delete;
  const std::string& path() const { return path_; }

 private:
  int fd_ = -1;
  std::string path_, named_;  // named_: the file to remove, when it could not be unlinked early
};

}  // namespace procamsim
