// An example of a user's own touch detector: heights above the table plane
// (procamsim's FitReferencePlane on the empty frame), pixels in a band just
// above the surface the app projects on (the plate's height, from TouchSetup),
// the largest blob, its centroid through the app's calibration to a button,
// debounced. Not a published method: a plain baseline to show the interface.
#pragma once

#include <optional>
#include <string>

#include "core/calib/reference_plane.h"
#include "core/touch/touch_detector.h"

struct BandOptions {
  double low_mm = 4, high_mm = 22;  // band above the plate
  int min_blob_px = 12;
  std::string Validate() const;
};

class BandDetector final : public procamsim::TouchDetector {
 public:
  explicit BandDetector(const BandOptions& o) : o_(o) {}
  bool SetUp(const procamsim::TouchSetup& setup, const procamsim::TouchSetupFrames& frames,
             std::string* why) override;
  std::unique_ptr<procamsim::TouchDetector> Clone() const override {
    return std::make_unique<BandDetector>(*this);
  }
  std::vector<procamsim::TouchEvent> Process(const procamsim::DepthFrame& frame) override;
  int pressed() const override { return debounce_.pressed(); }

 private:
  BandOptions o_;
  procamsim::TouchSetup setup_;
  std::optional<procamsim::Plane> table_;
  cv::Matx23d projector_to_menu_;
  procamsim::ButtonDebouncer debounce_{2, 2};
};

// Registers "band_threshold" (options: low_mm, high_mm, min_blob_px).
void RegisterBandDetector();
