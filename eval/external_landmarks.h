// A hand-landmark detector in another process, in any language (docs/protocol.md, "Hand landmark
// detectors"): procamsim sends a hello with the frame size, then each frame as raw BGR bytes, and
// reads the hands the program found, 21 landmarks each in pixels. The shipped one is
// detectors/mediapipe_hands (MediaPipe Hands in headless chromium). One process for the
// detector's life (a warm browser); faults end the run with one line (ProtocolChild).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/hand/hand_landmarks.h"
#include "eval/protocol_child.h"

namespace procamsim {

struct ExternalLandmarkOptions {
  std::vector<std::string> command;  // argv; command[0] is looked up in PATH unless it has a '/'
  double timeout_s = 30;             // longest wait for one frame's answer
  double ready_timeout_s = 120;      // longest wait for "ready" (a browser and a model to load)
  std::string where;                 // the scenario's file:line:col (for messages)
  std::string label = "external";
  std::string Validate() const;  // empty if valid
};

class YamlMap;

// A scenario's hand-landmark detector `command`: argv within ValidateCommand's limits and its
// program found (a relative path from procamsim's working directory); InputErrors at `where`.
void CheckLandmarkCommand(const std::vector<std::string>& command, const std::string& where);
// A metric-prefix label (1 to 64 lower-case letters, digits and '_'); an InputError at the key.
std::string ParseLabel(YamlMap& m, const std::string& key, const std::string& fallback);

class ExternalLandmarkDetector final : public HandLandmarkDetector {
 public:
  // Starts the program and waits for its "ready" to frames of width x height.
  ExternalLandmarkDetector(const ExternalLandmarkOptions& options, int width, int height);
  ~ExternalLandmarkDetector() override;
  std::vector<HandLandmarks> Detect(const cv::Mat3b& bgr) override;
  std::string Finish() override;

  // The last frame's round trip (send to answer) and the inference time the program reported
  // (its own measure; 0 if it reports none), in ms: their difference is the bridge's overhead.
  double last_round_trip_ms() const { return round_trip_ms_; }
  double last_inference_ms() const { return inference_ms_; }
  // What the program wrote to its stderr so far (its last 16 MiB).
  std::string StderrText() const;

 private:
  ExternalLandmarkOptions options_;
  int width_, height_;
  StderrFile stderr_file_;
  std::unique_ptr<ProtocolChild> child_;
  int index_ = 0;
  double round_trip_ms_ = 0, inference_ms_ = 0;
};

}  // namespace procamsim
