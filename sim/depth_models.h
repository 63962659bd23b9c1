// Depth-sensor models: one class per model behind DepthModel, looked up by
// name in DepthModels(). DepthSensor (sim/depth_sensor.h) casts the rays and
// hands the hits to its model; everything model-specific lives in the model.
//
// To add a depth model:
//   1. Write a class deriving from DepthModel in sim/<your_model>.{h,cc}
//      (or beside the two below): what it needs from the cast (UsesEmitter),
//      its clean returns per pixel (ComputeReturns), its synthesis of a frame
//      from them (Synthesize), its noise and step (AxialSigmaM, DepthStepM) and
//      the fields it writes into every frame's sidecar (SidecarFields).
//   2. Add one line to the table in DepthModels() (sim/depth_models.cc).
//   3. New options go in DepthSensorOptions (validated in its Validate()) and
//      are read by ParseDepthCamera (eval/scenario.cc), which lists the keys of
//      every model and refuses those that do not apply to the chosen one.
// The scenario parser, the sidecar writer, `procamsim list` and `--help`
// read the table; nothing else names a model.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "sim/depth_sensor.h"

namespace procamsim {

// A value in a frame's sidecar "sensor" object.
using SidecarValue = std::variant<std::string, double, int, Eigen::Vector3d>;
using SidecarFields = std::vector<std::pair<std::string, SidecarValue>>;

class DepthModel {
 public:
  virtual ~DepthModel() = default;
  virtual std::string_view name() const = 0;
  // Whether a return needs the emitter to see the hit (a shadow ray per pixel
  // from DepthSensorOptions::emitter_in_camera_m).
  virtual bool UsesEmitter() const = 0;
  // Total axial sigma (metres) at depth z and incidence theta; 0 for a noiseless model.
  virtual double AxialSigmaM(double z_m, double theta_rad) const = 0;
  // Depth quantization step (metres) at depth z.
  virtual double DepthStepM(double z_m) const = 0;
  // The clean returns of every pixel of `hits`, or of the listed pixels only
  // (`out` already sized). `ir_reflectivity` is indexed like HitBuffer::object_index.
  virtual void ComputeReturns(const HitBuffer& hits, const std::vector<float>& ir_reflectivity,
                              DepthReturns* out, ThreadPool& pool) const = 0;
  virtual void ComputeReturns(const HitBuffer& hits, const std::vector<float>& ir_reflectivity,
                              const std::vector<uint32_t>& pixels, DepthReturns* out) const = 0;
  // The frame's depth_mm (allocated H x W by the caller) from the returns;
  // pixels outside `roi` are 0. (DepthSensor fills the truth images.)
  virtual void Synthesize(const HitBuffer& hits, const DepthReturns& returns, uint64_t noise_key,
                          ThreadPool& pool, const PixelRect& roi, DepthCapture* out) const = 0;
  // The model's own fields of the sidecar's "sensor" object (besides model and fps).
  virtual SidecarFields Sidecar() const = 0;
  // How far outside a region of interest a pixel's return can still change an
  // output pixel inside it (DepthSensor::CaptureOver re-casts that far).
  virtual int RoiCastMargin() const { return DepthSensor::kRoiCastMargin; }
  // How far (pixels, each way) a pixel's return depends on its neighbours'
  // hits: ComputeReturns(pixels) is given every pixel within this reach of a
  // pixel whose hit changed.
  virtual int ReturnReach() const { return 0; }
};

struct DepthModelInfo {
  const char* name;
  const char* summary;
  std::unique_ptr<DepthModel> (*make)(const DepthSensorOptions& options);
};

// Every depth model, in the order `procamsim list` prints them.
const std::vector<DepthModelInfo>& DepthModels();
// nullptr if there is no model of that name.
const DepthModelInfo* FindDepthModel(std::string_view name);

// Copies the hits' truth (planar z, ids) into the capture's gt_* images
// (allocated): all of it, or pixel p.
void CopyTruth(const HitBuffer& hits, DepthCapture* out);
void CopyTruthPixel(const HitBuffer& hits, size_t p, DepthCapture* out);

}  // namespace procamsim
