#include "eval/external_landmarks.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>

#include "core/util/options.h"
#include "eval/external_detector.h"
#include "eval/input_error.h"
#include "eval/yaml_reader.h"

namespace procamsim {

std::string ExternalLandmarkOptions::Validate() const {
  if (const std::string c = ValidateCommand(command); !c.empty()) return c;
  if (!(timeout_s > 0 && timeout_s <= 3600)) return "timeout_s must be in (0, 3600] seconds";
  if (!(ready_timeout_s > 0 && ready_timeout_s <= 3600))
    return "ready_timeout_s must be in (0, 3600] seconds";
  return "";
}

ExternalLandmarkDetector::ExternalLandmarkDetector(const ExternalLandmarkOptions& options,
                                                   int width, int height)
    : options_(options), width_(width), height_(height) {
  RequireValid(options_, "ExternalLandmarkOptions");
  std::string why;
  if (ResolveProgram(options_.command[0], &why).empty())
    throw InputError(options_.where, "hand-landmark detector: " + why);
  if (width <= 0 || height <= 0 || width > 8192 || height > 8192)
    throw std::invalid_argument("ExternalLandmarkDetector: frame size out of 1..8192");
  try {
    child_ = std::make_unique<ProtocolChild>(options_.command, options_.where, stderr_file_.path());
    child_->SetContext("at set-up: ");
    child_->SetTimeoutOption("ready_timeout_s");
    child_->WriteLine({{"type", "hello"},
                       {"protocol", 1},
                       {"kind", "hand_landmarks"},
                       {"label", options_.label},
                       {"rgb", {{"width", width}, {"height", height}, {"format", "bgr8"}}}},
                      options_.ready_timeout_s);
    const nlohmann::json ready = child_->ReadJson(options_.ready_timeout_s, "ready");
    if (ready.size() != 1)
      child_->Fail("a \"ready\" message has only \"type\": " + Printable(ready.dump()));
    child_->SetTimeoutOption("timeout_s");
  } catch (...) {  // no destructor runs: end the program here (members end their files)
    child_.reset();
    throw;
  }
}

ExternalLandmarkDetector::~ExternalLandmarkDetector() { child_.reset(); }

std::vector<HandLandmarks> ExternalLandmarkDetector::Detect(const cv::Mat3b& bgr) {
  if (!child_) throw std::logic_error("ExternalLandmarkDetector::Detect after Finish");
  if (bgr.cols != width_ || bgr.rows != height_)
    throw std::invalid_argument("ExternalLandmarkDetector: a frame unlike the hello's size");
  ProtocolChild& p = *child_;
  const int index = index_++;
  p.SetContext("frame " + std::to_string(index) + ": ");
  const size_t bytes = size_t(width_) * height_ * 3;
  const auto t0 = std::chrono::steady_clock::now();
  p.WriteLine({{"type", "frame"}, {"index", index}, {"bytes", bytes}}, options_.timeout_s);
  if (bgr.isContinuous()) {
    p.Write(bgr.data, bytes, options_.timeout_s);
  } else {
    for (int v = 0; v < height_; ++v) p.Write(bgr.ptr(v), size_t(width_) * 3, options_.timeout_s);
  }
  const nlohmann::json j = p.ReadJson(options_.timeout_s, "hands");
  round_trip_ms_ =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  static const std::set<std::string> kFields = {"type", "index", "hands", "inference_ms"};
  for (const auto& [k, v] : j.items())
    if (!kFields.count(k))
      p.Fail("unknown field \"" + Printable(k) +
             "\" in a \"hands\" message (fields: type, index, hands, inference_ms)");
  if (!j.contains("index") || !j["index"].is_number_integer() || j["index"] != index)
    p.Fail("answered for frame " + Printable(j.contains("index") ? j["index"].dump() : "?") +
           ", expected \"index\": " + std::to_string(index));
  inference_ms_ = 0;
  if (j.contains("inference_ms")) {
    if (!j["inference_ms"].is_number() || !(j["inference_ms"].get<double>() >= 0) ||
        !std::isfinite(j["inference_ms"].get<double>()))
      p.Fail("\"inference_ms\" must be a finite number >= 0");
    inference_ms_ = j["inference_ms"].get<double>();
  }
  if (!j.contains("hands") || !j["hands"].is_array() || j["hands"].size() > 16)
    p.Fail("a \"hands\" message needs \"hands\": an array of at most 16 hands");
  std::vector<HandLandmarks> out;
  for (const auto& h : j["hands"]) {
    const std::string what = " in hand " + std::to_string(out.size()) + ": " +
                             Printable(h.dump().substr(0, 120));
    if (!h.is_object() || h.size() != 3 || !h.contains("handedness") || !h.contains("score") ||
        !h.contains("landmarks"))
      p.Fail("a hand is {\"handedness\", \"score\", \"landmarks\"}" + what);
    HandLandmarks hl;
    if (h["handedness"] != "right" && h["handedness"] != "left")
      p.Fail("\"handedness\" must be \"right\" or \"left\"" + what);
    hl.right = h["handedness"] == "right";
    if (!h["score"].is_number() || !(h["score"].get<double>() >= 0 && h["score"].get<double>() <= 1))
      p.Fail("\"score\" must be a number in [0, 1]" + what);
    hl.score = h["score"].get<double>();
    const auto& lm = h["landmarks"];
    if (!lm.is_array() || lm.size() != 21) p.Fail("\"landmarks\" must be 21 [x, y] pairs" + what);
    for (int i = 0; i < 21; ++i) {
      const auto& q = lm[size_t(i)];
      if (!q.is_array() || q.size() != 2 || !q[0].is_number() || !q[1].is_number() ||
          !std::isfinite(q[0].get<double>()) || !std::isfinite(q[1].get<double>()) ||
          std::abs(q[0].get<double>()) > 1e6 || std::abs(q[1].get<double>()) > 1e6)
        p.Fail("landmark " + std::to_string(i) + " must be [x, y], finite pixels" + what);
      hl.px[size_t(i)] = cv::Point2f(q[0].get<float>(), q[1].get<float>());
    }
    out.push_back(hl);
  }
  return out;
}

std::string ExternalLandmarkDetector::StderrText() const {
  std::ifstream f(stderr_file_.path(), std::ios::binary);
  if (!f) return "";
  f.seekg(0, std::ios::end);
  const std::streamoff size = f.tellg();
  const std::streamoff from = std::max<std::streamoff>(0, size - (std::streamoff(16) << 20));
  f.seekg(from);
  std::string text(size_t(size - from), '\0');
  f.read(text.data(), std::streamsize(text.size()));
  return text;
}

std::string ExternalLandmarkDetector::Finish() {
  if (!child_) return "";
  const std::string problem = child_->Close(10);
  child_.reset();
  return problem.empty() ? "" : "hand-landmark detector '" + Joined(options_.command) + "' " + problem;
}

void CheckLandmarkCommand(const std::vector<std::string>& command, const std::string& where) {
  if (const std::string c = ValidateCommand(command); !c.empty()) throw InputError(where, c);
  std::string why;
  if (ResolveProgram(command[0], &why).empty())
    throw InputError(where, "hand-landmark detector: " + why +
                                " (a relative path is taken from procamsim's working directory)");
}

std::string ParseLabel(YamlMap& m, const std::string& key, const std::string& fallback) {
  const std::string label = m.String(key, fallback);
  if (label.empty() || label.size() > 64 ||
      label.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_") != std::string::npos)
    throw m.Error(key, "a label is 1 to 64 lower-case letters, digits and '_'");
  return label;
}

}  // namespace procamsim
