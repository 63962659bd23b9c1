#include "eval/touch_detectors.h"

#include <mutex>
#include <stdexcept>

#include "core/touch/wilson_touch.h"
#include "eval/external_detector.h"
#include "eval/scenario_parse.h"
#include "eval/yaml_reader.h"

namespace procamsim {

PoiTouchOptions ParsePoiTouchOptions(YamlMap& m, PoiTouchOptions o) {
  o.band_low_mm = m.Double("band_low_mm", o.band_low_mm);
  o.band_high_mm = m.Double("band_high_mm", o.band_high_mm);
  o.min_pixels = int(m.IntIn("min_pixels", o.min_pixels, -1000000000, 1000000000));
  o.open_iterations = int(m.IntIn("open_iterations", o.open_iterations, -1000, 1000));
  o.press_frames = int(m.IntIn("press_frames", o.press_frames, -1000000, 1000000));
  o.release_frames = int(m.IntIn("release_frames", o.release_frames, -1000000, 1000000));
  return o;
}

namespace {

TouchDetectorKind PoiKind() {
  return {"poi",
          "the POI pipeline (seed 000): height band above the detected plate, warped into the "
          "menu, opened, Tf pixels per button",
          [](YamlMap* m, const DetectorContext& ctx) -> DetectorFactory {
            PoiTouchOptions o = ctx.poi_defaults;
            if (m) {
              o = ParsePoiTouchOptions(*m, o);
              Finish(*m, o.Validate());
            }
            return [o] { return std::make_unique<PoiTouchDetector>(o); };
          }};
}

TouchDetectorKind WilsonKind() {
  return {"wilson2010",
          "Wilson, ITS 2010: per-pixel surface histogram, pixels between far and near thresholds, "
          "median, largest blob",
          [](YamlMap* m, const DetectorContext&) -> DetectorFactory {
            WilsonTouchOptions o;
            if (m) {
              o.background_frames =
                  int(m->IntIn("background_frames", o.background_frames, -1000000, 1000000));
              o.far_margin_mm = m->Double("far_margin_mm", o.far_margin_mm);
              o.near_mm = m->Double("near_mm", o.near_mm);
              o.smooth_px = int(m->IntIn("smooth_px", o.smooth_px, -1000, 1000));
              o.min_blob_px = int(m->IntIn("min_blob_px", o.min_blob_px, -1000000000, 1000000000));
              o.press_frames = int(m->IntIn("press_frames", o.press_frames, -1000000, 1000000));
              o.release_frames =
                  int(m->IntIn("release_frames", o.release_frames, -1000000, 1000000));
              Finish(*m, o.Validate());
            }
            return [o] { return std::make_unique<WilsonTouchDetector>(o); };
          }};
}

TouchDetectorKind ExternalKind() {
  return {
      "external",
      "any program speaking docs/protocol.md on stdin/stdout (depth frames in, button events out)",
      [](YamlMap* m, const DetectorContext& ctx) -> DetectorFactory {
        if (!m)
          throw std::invalid_argument(
              "external needs its options: {external: {command: [program, args...]}}");
        ExternalDetectorOptions o;
        o.where = m->Where("command");
        o.label = ctx.label;
        o.command = m->Strings("command");
        o.timeout_s = m->Double("timeout_s", o.timeout_s);
        o.surface_frames = int(m->IntIn("surface_frames", o.surface_frames, -1000000, 1000000));
        Finish(*m, o.Validate());
        // Whether the program can run is checked when a run sets it up
        // (score and render never start it).
        return [o] { return std::make_unique<ExternalDetector>(o); };
      }};
}

std::vector<TouchDetectorKind>& Table() {
  static std::vector<TouchDetectorKind> table = {
      PoiKind(),
      WilsonKind(),
      ExternalKind(),
  };
  return table;
}

}  // namespace

const std::vector<TouchDetectorKind>& TouchDetectors() { return Table(); }

const TouchDetectorKind* FindTouchDetector(const std::string& name) {
  for (const auto& k : Table())
    if (k.name == name) return &k;
  return nullptr;
}

void RegisterTouchDetector(TouchDetectorKind kind) {
  if (kind.name.empty() || !kind.parse)
    throw std::invalid_argument("RegisterTouchDetector: a detector needs a name and a parser");
  if (FindTouchDetector(kind.name))
    throw std::invalid_argument("RegisterTouchDetector: '" + kind.name + "' is already registered");
  Table().push_back(std::move(kind));
}

}  // namespace procamsim
