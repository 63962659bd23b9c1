// The touch-detector registry: the one table where a name in a scenario's
// `detectors:` list becomes a detector under test (core/touch/touch_detector.h).
// The poi_click parser, `procamsim list` and `--help` read it.
//
// To add a detector:
//   1. implement TouchDetector (core/touch/<name>.{h,cc} for procamsim's own;
//      anywhere for yours) with an options struct whose Validate() holds every
//      range;
//   2. register a TouchDetectorKind: name, one-line summary, and a parser of
//      its options map (defaults from the struct, no ranges: Finish() reports
//      Validate()'s message at the key it names) returning a factory.
//      procamsim's own: one line in the table in eval/touch_detectors.cc.
//      Yours (installed package): RegisterTouchDetector() before RunCli()
//      (examples/cpp_detector/), or no C++ at all: the `external` detector
//      runs any program that speaks docs/protocol.md.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/touch/poi_touch.h"
#include "core/touch/touch_detector.h"

namespace procamsim {

class YamlMap;

// What a detector's parser may use besides its own options.
struct DetectorContext {
  std::string scenario_dir;          // relative paths in options resolve against it
  std::vector<std::string>* inputs;  // files the detector reads (the output dir may not hold them)
  PoiTouchOptions
      poi_defaults;   // the scenario's top-level POI options (the poi detector's defaults)
  std::string label;  // the detector's label in this scenario (metric prefix)
};

using DetectorFactory = std::function<std::unique_ptr<TouchDetector>()>;

struct TouchDetectorKind {
  std::string name;
  std::string summary;  // one line, for --help and `procamsim list`
  // `options`: the map under the detector's name, or nullptr for a bare name.
  std::function<DetectorFactory(YamlMap* options, const DetectorContext& context)> parse;
};

// Built-in detectors, then registered ones, in order.
const std::vector<TouchDetectorKind>& TouchDetectors();
const TouchDetectorKind* FindTouchDetector(const std::string& name);
// Adds a detector (before any scenario is parsed); std::invalid_argument if the name is taken or
// empty.
void RegisterTouchDetector(TouchDetectorKind kind);

// The POI options keys (the top-level trials keys of poi_click, and the poi detector's map).
PoiTouchOptions ParsePoiTouchOptions(YamlMap& m, PoiTouchOptions defaults);

}  // namespace procamsim
