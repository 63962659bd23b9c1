#include "eval/external_detector.h"

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include <sys/stat.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>

#include "core/util/options.h"
#include "eval/input_error.h"
#include "eval/protocol_child.h"

namespace procamsim {


std::string ResolveProgram(const std::string& program, std::string* why) {
  auto runnable = [](const std::string& p) {
    struct stat st;
    return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(p.c_str(), X_OK) == 0;
  };
  if (program.empty()) return *why = "the command is empty", "";
  if (program.find('/') != std::string::npos) {
    if (runnable(program)) return program;
    struct stat st;
    if (::stat(program.c_str(), &st) != 0)
      return *why = "'" + program + "': " +
                    (errno == ENOENT ? std::string("does not exist") : std::strerror(errno)),
             "";
    return *why = "'" + program + "' is not an executable file", "";
  }
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin:/bin");
  for (std::string dir; std::getline(dirs, dir, ':');)
    if (!dir.empty() && runnable(dir + "/" + program)) return dir + "/" + program;
  return *why = "'" + program + "' is not in PATH", "";
}

std::string ExternalDetectorOptions::Validate() const {
  if (const std::string c = ValidateCommand(command); !c.empty()) return c;
  if (!(timeout_s > 0 && timeout_s <= 3600)) return "timeout_s must be in (0, 3600] seconds";
  if (surface_frames < 1 || surface_frames > 1000) return "surface_frames must be in 1..1000";
  return "";
}

struct ExternalDetector::Shared {
  ExternalDetectorOptions options;
  TouchSetup setup;
  nlohmann::json hello;
  std::vector<std::pair<std::string, std::vector<uint16_t>>>
      setup_data;  // kept for processes started later
  int menu_buttons = 0;
  std::mutex mu;
  std::vector<std::unique_ptr<ProtocolChild>> idle;
  std::vector<std::unique_ptr<StderrFile>> stderr_files;
  ~Shared() { idle.clear(); }

  // A process that has had the hello and the set-up frames and answered ready.
  std::unique_ptr<ProtocolChild> Acquire() {
    {
      std::lock_guard<std::mutex> lock(mu);
      if (!idle.empty()) {
        auto p = std::move(idle.back());
        idle.pop_back();
        return p;
      }
    }
    auto file = std::make_unique<StderrFile>();
    const std::string path = file->path();
    {
      std::lock_guard<std::mutex> lock(mu);
      stderr_files.push_back(std::move(file));
    }
    auto p = std::make_unique<ProtocolChild>(options.command, options.where, path);
    const double t = options.timeout_s;
    p->SetContext("at set-up: ");
    p->WriteLine(hello, t);
    for (const auto& [kind, data] : setup_data) {
      p->WriteLine({{"type", "setup"}, {"kind", kind}, {"bytes", data.size() * 2}}, t);
      p->Write(data.data(), data.size() * 2, t);
    }
    p->WriteLine({{"type", "setup_done"}}, t);
    const nlohmann::json ready = p->ReadJson(6 * t, "ready");
    if (ready.size() != 1)
      p->Fail("a \"ready\" message has only \"type\": " + Printable(ready.dump()));
    return p;
  }
  void Release(std::unique_ptr<ProtocolChild> p) {
    std::lock_guard<std::mutex> lock(mu);
    idle.push_back(std::move(p));
  }
};

ExternalDetector::ExternalDetector(const ExternalDetectorOptions& options)
    : shared_(std::make_shared<Shared>()) {
  RequireValid(options, "ExternalDetectorOptions");
  shared_->options = options;
}

ExternalDetector::ExternalDetector(std::shared_ptr<Shared> shared) : shared_(std::move(shared)) {}

ExternalDetector::~ExternalDetector() { Release(); }

void ExternalDetector::Release() {
  if (process_) shared_->Release(std::move(process_));
}

int ExternalDetector::SurfaceFramesWanted() const { return shared_->options.surface_frames; }

namespace {
nlohmann::json Matx(const cv::Matx33d& H) {
  nlohmann::json m = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) m.push_back({H(r, 0), H(r, 1), H(r, 2)});
  return m;
}
}  // namespace

nlohmann::json AppDescription(const TouchSetup& setup, int surface_frames) {
  const CameraIntrinsics& k = setup.depth_intrinsics;
  nlohmann::json buttons = nlohmann::json::array();
  for (const auto& b : setup.menu.buttons) buttons.push_back({b.x, b.y, b.width, b.height});
  // The app's camera -> projector mapping, as the exact homography of each
  // plane at height h above the table (a plane's points map by one; exact
  // while the depth camera has no lens distortion, a fit over the image otherwise).
  nlohmann::json homographies = nlohmann::json::array();
  for (double h = 0; h <= 100; h += 5) {
    std::vector<cv::Point2f> cam, proj;
    for (int v = 0; v <= 8; ++v)
      for (int u = 0; u <= 8; ++u) {
        const cv::Point2d c(u * (k.width - 1) / 8.0, v * (k.height - 1) / 8.0);
        const cv::Point2d q = setup.calibration(c, h);
        if (!std::isfinite(q.x) || !std::isfinite(q.y)) continue;
        cam.emplace_back(c), proj.emplace_back(q);
      }
    if (cam.size() < 4) continue;
    const cv::Mat H = cv::findHomography(cam, proj, 0);
    if (H.empty()) continue;
    homographies.push_back({{"height_mm", h}, {"camera_to_projector", Matx(cv::Matx33d(H))}});
  }
  const auto& M = setup.menu_to_projector;
  return {{"depth",
           {{"width", k.width},
            {"height", k.height},
            {"fx", k.fx},
            {"fy", k.fy},
            {"cx", k.cx},
            {"cy", k.cy},
            {"distortion", k.distortion.OpenCvCoefficients()},
            {"format", "uint16le"},
            {"unit", "mm"},
            {"semantics", "planar_z"},
            {"invalid_value", 0}}},
          {"fps", setup.fps},
          {"menu",
           {{"width", setup.menu.size.width},
            {"height", setup.menu.size.height},
            {"buttons", buttons}}},
          {"menu_to_projector", {{M(0, 0), M(0, 1), M(0, 2)}, {M(1, 0), M(1, 1), M(1, 2)}}},
          {"projector",
           {{"width", setup.projector_size.width}, {"height", setup.projector_size.height}}},
          {"plate_height_mm", setup.plate_height_mm},
          {"camera_to_projector_at_height", homographies},
          {"setup_frames", {{"empty", 1}, {"surface", surface_frames}}}};
}

bool ExternalDetector::SetUp(const TouchSetup& setup, const TouchSetupFrames& frames,
                             std::string* why) {
  Shared& s = *shared_;
  std::string cannot;
  if (ResolveProgram(s.options.command[0], &cannot).empty())
    throw InputError(s.options.where, "external detector '" + Joined(s.options.command) +
                                          "': cannot run it: " + cannot);
  s.setup = setup;
  s.menu_buttons = int(setup.menu.buttons.size());
  s.hello = AppDescription(setup, int(frames.surface.size()));
  s.hello["type"] = "hello";
  s.hello["protocol"] = kProtocolVersion;
  s.hello["label"] = s.options.label;
  auto raw = [](const DepthFrame& f) {
    std::vector<uint16_t> d(size_t(f.depth_mm.rows) * f.depth_mm.cols);
    for (int v = 0; v < f.depth_mm.rows; ++v)
      std::memcpy(&d[size_t(v) * f.depth_mm.cols], f.depth_mm.ptr<uint16_t>(v),
                  f.depth_mm.cols * sizeof(uint16_t));
    return d;
  };
  s.setup_data.clear();
  s.setup_data.emplace_back("empty", raw(frames.empty));
  for (const auto& f : frames.surface) s.setup_data.emplace_back("surface", raw(f));
  // Start one process now: a program that cannot set up fails the run before any trial.
  s.Release(s.Acquire());
  (void)why;
  return true;
}

std::unique_ptr<TouchDetector> ExternalDetector::Clone() const {
  return std::unique_ptr<TouchDetector>(new ExternalDetector(shared_));
}

void ExternalDetector::BeginTrial(int trial) {
  if (!process_) process_ = shared_->Acquire();
  trial_ = trial, frame_ = 0, pressed_ = -1;
  process_->SetContext("trial " + std::to_string(trial) + ": ");
  process_->WriteLine({{"type", "trial"}, {"trial", trial}}, shared_->options.timeout_s);
}

std::vector<TouchEvent> ExternalDetector::Process(const DepthFrame& frame) {
  if (!process_) BeginTrial(0);
  const double t = shared_->options.timeout_s;
  ProtocolChild& p = *process_;
  const int index = frame_++;
  p.SetContext("frame " + std::to_string(index) + " of trial " + std::to_string(trial_) + ": ");
  const size_t n = size_t(frame.depth_mm.rows) * frame.depth_mm.cols;
  p.WriteLine({{"type", "frame"},
               {"trial", trial_},
               {"index", index},
               {"timestamp_s", frame.timestamp_s},
               {"bytes", n * 2}},
              t);
  if (frame.depth_mm.isContinuous()) {
    p.Write(frame.depth_mm.data, n * 2, t);
  } else {
    for (int v = 0; v < frame.depth_mm.rows; ++v)
      p.Write(frame.depth_mm.ptr<uint16_t>(v), frame.depth_mm.cols * 2, t);
  }
  const nlohmann::json j = p.ReadJson(t, "events");
  if (!j.contains("trial") || !j.contains("index") || !j["trial"].is_number_integer() ||
      !j["index"].is_number_integer() || j["trial"] != trial_ || j["index"] != index)
    p.Fail("answered for trial " + (j.contains("trial") ? j["trial"].dump() : "?") + " frame " +
           (j.contains("index") ? j["index"].dump() : "?") + ", expected trial " +
           std::to_string(trial_) + " frame " + std::to_string(index));
  if (!j.contains("events") || !j["events"].is_array())
    p.Fail("an \"events\" message needs an \"events\" list");
  for (const auto& [key, value] : j.items())
    if (key != "type" && key != "trial" && key != "index" && key != "events")
      p.Fail("unknown field \"" + key +
             "\" in an \"events\" message (fields: type, trial, index, events)");
  std::vector<TouchEvent> out;
  for (const auto& e : j["events"]) {
    if (!e.is_object() || !e.contains("kind") || (e["kind"] != "down" && e["kind"] != "up"))
      p.Fail("an event needs \"kind\": \"down\" or \"up\": " + e.dump());
    for (const auto& [key, value] : e.items())
      if (key != "kind" && key != "button" && key != "menu_px")
        p.Fail("unknown field \"" + key +
               "\" in an event (fields: kind, button, menu_px): " + e.dump());
    TouchEvent te;
    te.kind = e["kind"] == "down" ? TouchEvent::kDown : TouchEvent::kUp;
    te.timestamp_s = frame.timestamp_s;
    if (!e.contains("button") || !e["button"].is_number_integer() ||
        e["button"].get<int64_t>() < 0 || e["button"].get<int64_t>() >= shared_->menu_buttons)
      p.Fail("an event needs \"button\": 0.." + std::to_string(shared_->menu_buttons - 1) + ": " +
             e.dump());
    te.button = int(e["button"].get<int64_t>());
    if (te.kind == TouchEvent::kDown) {
      const auto& m = e.contains("menu_px") ? e["menu_px"] : nlohmann::json();
      if (!m.is_array() || m.size() != 2 || !m[0].is_number() || !m[1].is_number() ||
          !std::isfinite(m[0].get<double>()) || !std::isfinite(m[1].get<double>()) ||
          std::abs(m[0].get<double>()) > 1e6 || std::abs(m[1].get<double>()) > 1e6)
        p.Fail("a \"down\" event needs \"menu_px\": [x, y], finite: " + e.dump());
      te.menu_px = cv::Point2f(float(m[0].get<double>()), float(m[1].get<double>()));
      if (pressed_ >= 0)
        p.Fail("a \"down\" while button " + std::to_string(pressed_) +
               " is pressed (send its \"up\" first): " + e.dump());
      pressed_ = te.button;
    } else {
      if (te.button != pressed_)
        p.Fail("an \"up\" for button " + std::to_string(te.button) + " while " +
               (pressed_ < 0 ? std::string("none") : "button " + std::to_string(pressed_)) +
               " is pressed: " + e.dump());
      pressed_ = -1;
    }
    out.push_back(te);
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> ExternalDetector::Finish() {
  Release();
  Shared& s = *shared_;
  std::vector<std::unique_ptr<ProtocolChild>> children;
  {
    std::lock_guard<std::mutex> lock(s.mu);
    children.swap(s.idle);
  }
  // EOF to every program first, then wait: they wind down in parallel.
  for (auto& c : children) c->CloseInput();
  std::string problem;
  for (auto& c : children) {
    const std::string p = c->Close(s.options.timeout_s);
    if (problem.empty() && !p.empty()) problem = p;
  }
  std::string all;
  for (size_t i = 0; i < s.stderr_files.size(); ++i) {
    std::ifstream f(s.stderr_files[i]->path(), std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    std::string text = ss.str();
    if (text.size() > (16u << 20))
      text = text.substr(0, 16u << 20) + "\n[procamsim: cut at 16 MiB]\n";
    all += "== process " + std::to_string(i + 1) + " of " + std::to_string(s.stderr_files.size()) +
           " ==\n" + text;
  }
  if (!problem.empty())
    throw InputError(s.options.where,
                     "external detector '" + Joined(s.options.command) + "': " + problem +
                         StderrTail(s.stderr_files.empty() ? "" : s.stderr_files.back()->path()));
  return {{s.options.label + ".stderr", all}};
}

}  // namespace procamsim
