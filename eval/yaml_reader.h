// Strict, typed access to a YAML map, pbrt-v4 style: every key a parser asks
// for is recorded; ReportUnused() turns any key nobody asked for into an
// InputError at its file:line:column with a did-you-mean among the keys that
// were asked for. Runners never see YAML: parsers fill option structs.
#pragma once

#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <yaml-cpp/yaml.h>

#include "eval/input_error.h"

namespace procamsim {

// "file:line:col" of a mark (1-based), or the file alone for a mark with no line.
std::string YamlAt(const std::string& path, const YAML::Mark& m);

// Levenshtein distance, for did-you-mean suggestions.
int EditDistance(const std::string& a, const std::string& b);
// The closest candidate within a small edit distance, or "".
std::string DidYouMean(const std::string& word, const std::vector<std::string>& candidates);

struct YamlItem;

class YamlMap {
 public:
  // `context` names the map in messages ("rig.depth_camera", "world.objects[2]").
  YamlMap(const YAML::Node& node, std::string file, std::string context);

  // Reads a whole file; errors (missing, unreadable, not YAML, not a map) are InputErrors.
  static YamlMap LoadFile(const std::string& path);

  bool Has(const std::string& key);  // marks the key as known
  std::string Where(
      const std::string& key) const;  // file:line:col of the key's value (or of the map)
  std::string WhereMap() const;
  InputError Error(const std::string& key, const std::string& message) const;

  double Double(const std::string& key);
  double Double(const std::string& key, double fallback);
  // A finite number in [lo, hi] (inclusive unless open_lo/open_hi).
  double DoubleIn(const std::string& key, double fallback, double lo, double hi,
                  bool open_lo = false, bool open_hi = false);
  int64_t Int(const std::string& key);
  int64_t Int(const std::string& key, int64_t fallback);
  int64_t IntIn(const std::string& key, int64_t fallback, int64_t lo, int64_t hi);
  bool Bool(const std::string& key, bool fallback);
  std::string String(const std::string& key);
  std::string String(const std::string& key, const std::string& fallback);
  // One of `choices`, with a did-you-mean on a miss.
  std::string Choice(const std::string& key, const std::string& fallback,
                     const std::vector<std::string>& choices);
  std::vector<double> Doubles(const std::string& key, size_t min_count = 1);
  std::vector<std::string> Strings(const std::string& key, size_t min_count = 1);
  Eigen::Vector3d Vec3(const std::string& key);
  Eigen::Vector3d Vec3(const std::string& key, const Eigen::Vector3d& fallback);
  YamlMap Map(const std::string& key);
  std::optional<YamlMap> OptionalMap(const std::string& key);
  // The key's value as a map if it is one (for keys that take a number or a map).
  std::optional<YamlMap> OptionalMapIfMap(const std::string& key);
  std::vector<YamlMap> MapList(const std::string& key);
  // A list whose items are names or maps (`detectors: [poi, {wilson2010: {...}}]`).
  std::vector<YamlItem> NamesOrMaps(const std::string& key);
  // The map's keys, in document order.
  std::vector<std::string> Keys() const;

  // Throws at the first (in document order) key that nothing asked for.
  void ReportUnused() const;

  const std::string& file() const { return file_; }
  const std::string& context() const { return context_; }
  const YAML::Node& node() const { return node_; }

 private:
  YAML::Node Required(const std::string& key);
  std::string Where(const YAML::Mark& m) const;
  std::string Describe(const std::string& key) const;  // "key 'x' in context"
  double ToDouble(const std::string& key, const YAML::Node& n) const;

  YAML::Node node_;
  std::string file_, context_;
  std::shared_ptr<std::set<std::string>> asked_;
};

struct YamlItem {
  std::string name;            // a scalar item, or ""
  std::optional<YamlMap> map;  // a map item
  std::string where;           // file:line:col of the item
  std::string context;         // "trials.detectors[1]"
};

}  // namespace procamsim
