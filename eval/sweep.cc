#include "eval/sweep.h"
#include "eval/frame_cache.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <fstream>
#include <map>
#include <set>
#include <regex>
#include <sstream>

#include <signal.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "core/util/random.h"
#include "eval/experiment.h"
#include "eval/input_error.h"
#include "eval/output.h"
#include "eval/poi_click.h"
#include "eval/progress.h"
#include "eval/scenario.h"
#include "eval/yaml_reader.h"

namespace procamsim {

namespace fs = std::filesystem;

static_assert(kMaxSharedSlots <= kMaxPoiClickDetectors, "a shared run is one poi_click run");

namespace {

constexpr const char* kSweepMarker = ".procamsim-sweep";
constexpr const char* kSweepMarkerHeader =
    "This directory holds a procamsim sweep: procamsim adds its units here and rewrites its "
    "results. Plan:";

// A copy without the source's marks: a value set from the sweep file would
// otherwise be reported at the sweep's line under the base scenario's name.
YAML::Node Unmarked(const YAML::Node& n) {
  if (n.IsScalar()) return YAML::Node(n.Scalar());
  if (n.IsSequence()) {
    YAML::Node s(YAML::NodeType::Sequence);
    for (const auto& e : n) s.push_back(Unmarked(e));
    return s;
  }
  if (n.IsMap()) {
    YAML::Node m(YAML::NodeType::Map);
    for (const auto& kv : n) m[kv.first.Scalar()] = Unmarked(kv.second);
    return m;
  }
  return YAML::Node();
}

std::string Flow(const YAML::Node& n) {
  if (n.IsScalar()) return n.Scalar();
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

// `trials.detectors[0].poi.band_low_mm`: map keys, each optionally indexed.
struct Segment {
  std::string key;
  int index = -1;
};

std::vector<Segment> ParsePath(const std::string& path, const std::string& where) {
  std::vector<Segment> out;
  std::stringstream ss(path);
  std::string part;
  auto bad = [&](const std::string& why) {
    throw InputError(where, "parameter path '" + path + "': " + why +
                                " (expected keys joined by '.', a list item as key[i], e.g. "
                                "trials.detectors[0].poi.min_pixels)");
  };
  if (path.empty() || path.size() > 200) bad("expected 1-200 characters");
  if (path == "seed")
    throw InputError(where, "the seed is not a parameter: give the sweep's seeds: or repeats:");
  while (std::getline(ss, part, '.')) {
    Segment s;
    const size_t br = part.find('[');
    s.key = part.substr(0, br);
    if (s.key.empty()) bad("an empty key");
    for (char c : s.key)
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_'))
        bad("a key with '" + std::string(1, c) + "'");
    if (br != std::string::npos) {
      const std::string idx = part.substr(br + 1);
      if (idx.size() < 2 || idx.back() != ']' ||
          idx.substr(0, idx.size() - 1).find_first_not_of("0123456789") != std::string::npos ||
          idx.size() > 4)
        bad("a list index other than [0]..[999]");
      s.index = std::stoi(idx.substr(0, idx.size() - 1));
    }
    out.push_back(s);
  }
  if (path.back() == '.') bad("a trailing '.'");
  return out;
}

// Sets `value` at `path` in `root`: missing map keys are added; a list index
// must name an item the scenario has.
void SetAt(YAML::Node root, const std::string& path, const YAML::Node& value,
           const std::string& where) {
  const std::vector<Segment> segs = ParsePath(path, where);
  YAML::Node n;
  n.reset(root);
  std::string walked;
  for (size_t i = 0; i < segs.size(); ++i) {
    const Segment& s = segs[i];
    const bool last = i + 1 == segs.size();
    if (!n.IsMap())
      throw InputError(where, "cannot set '" + path +
                                  "': " + (walked.empty() ? "the scenario" : walked) +
                                  " is not a map in the base scenario");
    walked += (walked.empty() ? "" : ".") + s.key;
    if (s.index < 0) {
      if (last) {
        n[s.key] = value;
        return;
      }
      if (!n[s.key].IsDefined() || n[s.key].IsNull()) n[s.key] = YAML::Node(YAML::NodeType::Map);
      YAML::Node next = n[s.key];
      n.reset(next);
      continue;
    }
    YAML::Node list = n[s.key];
    if (!list.IsDefined() || !list.IsSequence() || int(list.size()) <= s.index)
      throw InputError(
          where, "cannot set '" + path + "': the scenario has no " + walked + "[" +
                     std::to_string(s.index) + "] (" +
                     (list.IsDefined() && list.IsSequence() ? std::to_string(list.size()) + " items"
                                                            : "not a list") +
                     "); give the whole list in set: first");
    walked += "[" + std::to_string(s.index) + "]";
    if (last) {
      list[s.index] = value;
      return;
    }
    YAML::Node next = list[s.index];
    n.reset(next);
  }
}

std::string Num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

double ScalarDouble(const YAML::Node& n, const std::string& where, const std::string& what) {
  try {
    if (n.IsScalar()) {
      const double v = n.as<double>();
      if (std::isfinite(v)) return v;
    }
  } catch (const YAML::Exception&) {
  }
  throw InputError(where, what + ": expected a finite number");
}

// The detectors of a point as list items (default [poi]), and their labels.
std::vector<YAML::Node> DetectorItems(const YAML::Node& tree) {
  std::vector<YAML::Node> out;
  const YAML::Node t = tree["trials"];
  if (!t.IsMap() || !t["detectors"].IsDefined()) {
    out.push_back(YAML::Node("poi"));
    return out;
  }
  for (const auto& e : t["detectors"]) out.push_back(YAML::Clone(e));
  return out;
}

std::string ItemLabel(const YAML::Node& item) {
  if (item.IsScalar()) return item.Scalar();
  if (item.IsMap()) {
    if (item["label"].IsDefined() && item["label"].IsScalar()) return item["label"].Scalar();
    for (const auto& kv : item)
      if (kv.first.Scalar() != "label") return kv.first.Scalar();
  }
  return "detector";
}

YAML::Node Relabelled(const YAML::Node& item, const std::string& label) {
  YAML::Node m(YAML::NodeType::Map);
  if (item.IsScalar()) {
    m[item.Scalar()] = YAML::Node(YAML::NodeType::Map);
  } else {
    for (const auto& kv : item)
      if (kv.first.Scalar() != "label") m[kv.first.Scalar()] = YAML::Clone(kv.second);
  }
  m["label"] = label;
  return m;
}

std::string SlotLabel(int slot, const std::string& label) {
  return "s" + std::to_string(slot) + "_" + label;
}

// The tree of a shared run: the group's common world, every point's detectors.
YAML::Node SharedTree(const SweepPlan& plan, const std::vector<int>& points) {
  YAML::Node tree = YAML::Clone(plan.points[size_t(points[0])].tree);
  YAML::Node list(YAML::NodeType::Sequence);
  int slot = 0;
  for (int p : points)
    for (const auto& item : DetectorItems(plan.points[size_t(p)].tree))
      list.push_back(Relabelled(item, SlotLabel(slot++, ItemLabel(item))));
  tree["trials"]["detectors"] = list;
  return tree;
}

// Whether the point's frames do not depend on its detectors (see sweep.h).
bool Shareable(const Scenario& sc) {
  if (sc.experiment != "poi_click" || sc.rgb_camera) return false;
  const auto& t = sc.Trials<PoiClickTrials>();
  return !t.user.reacts && t.extra_min_pixels.empty();
}

// "<where>: <message>", to quote inside another message.
std::string Quoted(const InputError& e) { return e.where + ": " + e.message; }

}  // namespace

SweepPlan LoadSweep(const std::string& path) {
  YamlMap root = YamlMap::LoadFile(path);  // syntax, size, duplicate keys: checked there
  const YAML::Node raw = YAML::LoadFile(path);
  SweepPlan plan;
  plan.file = path;
  plan.name = root.String("name");
  if (plan.name.empty()) throw root.Error("name", "must not be empty");
  plan.description = root.String("description", "");
  plan.base_text = root.String("base");
  const fs::path dir = fs::path(path).parent_path();
  plan.base = (dir / plan.base_text).lexically_normal().string();
  if (fs::path(plan.base_text).is_absolute()) plan.base = plan.base_text;
  YAML::Node base;
  try {
    YamlMap b = YamlMap::LoadFile(plan.base);  // its own checks (size, syntax, duplicate keys)
    (void)b;
    base = YAML::LoadFile(plan.base);
  } catch (const InputError& e) {
    throw InputError(root.Where("base"), "base scenario: " + Quoted(e));
  }
  std::set<std::string> swept;
  // set: path -> value, for every point
  std::vector<std::pair<std::string, YAML::Node>> fixed;
  std::vector<std::string> fixed_where;
  if (root.Has("set")) {
    const YAML::Node s = raw["set"];
    if (!s.IsMap()) throw root.Error("set", "expected a map of parameter paths to values");
    for (const auto& kv : s) {
      const std::string where = YamlAt(path, kv.first.Mark());
      ParsePath(kv.first.Scalar(), where);
      fixed.push_back({kv.first.Scalar(), kv.second});
      fixed_where.push_back(where);
    }
  }
  // The points: each a list of (path, value, where).
  struct Value {
    YAML::Node node;
    std::string where;
    bool given = true;  // false: a grids: part that does not vary this parameter
  };
  std::vector<std::vector<Value>> values;  // [point][parameter]
  std::vector<std::string> wheres;         // per parameter: its line
  // grids: parts, each with its own set: values on top of the sweep's.
  struct Part {
    std::string name, where;
    std::vector<std::pair<std::string, YAML::Node>> fixed;
    std::vector<std::string> fixed_where;
  };
  std::vector<Part> parts;
  std::vector<int> part_of;  // per point, -1 without grids:
  const int modes = int(root.Has("grid")) + int(root.Has("grids")) + int(root.Has("points")) +
                    int(root.Has("random"));
  if (modes != 1)
    throw InputError(path, "give exactly one of grid:, grids:, points: or random: (" +
                               std::to_string(modes) + " given)");
  // A parameter's column: a new one, or (grids: parts) the one an earlier part made.
  auto add_parameter = [&](const std::string& p, const std::string& where,
                           bool shared_column = false) {
    ParsePath(p, where);
    for (const auto& [f, v] : fixed)
      if (f == p) throw InputError(where, "parameter '" + p + "' is also in set:");
    if (!swept.insert(p).second) {
      if (!shared_column) throw InputError(where, "parameter '" + p + "' given twice");
      return size_t(std::find(plan.parameters.begin(), plan.parameters.end(), p) -
                    plan.parameters.begin());
    }
    if (plan.parameters.size() >= size_t(kMaxSweepParameters))
      throw InputError(where, "more than " + std::to_string(kMaxSweepParameters) + " parameters");
    plan.parameters.push_back(p);
    wheres.push_back(where);
    return plan.parameters.size() - 1;
  };
  // One grid: every combination of its axes, the last fastest; `part` >= 0
  // for a grids: part (its columns shared with the other parts').
  auto add_grid = [&](const YAML::Node& g, const std::string& gwhere, int part) {
    if (!g.IsMap() || g.size() == 0)
      throw InputError(gwhere, "expected a map of parameter paths to value lists");
    std::vector<std::vector<Value>> axes;
    std::vector<size_t> columns;
    std::set<std::string> here;
    double total = 1;
    for (const auto& kv : g) {
      const std::string where = YamlAt(path, kv.first.Mark());
      if (!here.insert(kv.first.Scalar()).second)
        throw InputError(where, "parameter '" + kv.first.Scalar() + "' given twice");
      if (part >= 0)
        for (const auto& [f, v] : parts[size_t(part)].fixed)
          if (f == kv.first.Scalar())
            throw InputError(where, "parameter '" + f + "' is also in this part's set:");
      columns.push_back(add_parameter(kv.first.Scalar(), where, part >= 0));
      std::vector<Value> axis;
      if (kv.second.IsSequence()) {
        for (const auto& v : kv.second) axis.push_back({v, YamlAt(path, v.Mark())});
      } else if (kv.second.IsMap() && kv.second["from"] && kv.second["to"] && kv.second["steps"] &&
                 kv.second.size() == 3) {
        const double a = ScalarDouble(kv.second["from"], where, "from");
        const double b = ScalarDouble(kv.second["to"], where, "to");
        const double n = ScalarDouble(kv.second["steps"], where, "steps");
        if (n != std::floor(n) || n < 1 || n > kMaxSweepPoints)
          throw InputError(where, "steps: expected a whole number in [1, " +
                                      std::to_string(kMaxSweepPoints) + "]");
        for (int i = 0; i < int(n); ++i)
          axis.push_back({YAML::Node(Num(n == 1 ? a : a + (b - a) * i / (n - 1))), where});
      } else {
        throw InputError(where, "expected a list of values or {from: A, to: B, steps: N}");
      }
      if (axis.empty()) throw InputError(where, "expected at least one value");
      total *= double(axis.size());
      if (total + double(values.size()) > kMaxSweepPoints)
        throw InputError(where,
                         "the sweep has more than " + std::to_string(kMaxSweepPoints) + " points");
      axes.push_back(axis);
    }
    std::vector<size_t> idx(axes.size(), 0);
    for (int p = 0; p < int(total); ++p) {
      std::vector<Value> row(plan.parameters.size(), Value{YAML::Node(), "", false});
      for (size_t a = 0; a < axes.size(); ++a) row[columns[a]] = axes[a][idx[a]];
      values.push_back(row);
      part_of.push_back(part);
      for (int a = int(axes.size()) - 1; a >= 0; --a) {  // the last parameter fastest
        if (++idx[size_t(a)] < axes[size_t(a)].size()) break;
        idx[size_t(a)] = 0;
      }
    }
  };
  if (root.Has("grid")) {
    add_grid(raw["grid"], root.Where("grid"), -1);
  } else if (root.Has("grids")) {
    const YAML::Node gs = raw["grids"];
    if (!gs.IsSequence() || gs.size() == 0 || gs.size() > 100)
      throw root.Error("grids",
                       "expected a list of 1-100 parts {name: N, set: {...}, grid: {...}}");
    std::set<std::string> names;
    for (const auto& item : gs) {
      const std::string where = YamlAt(path, item.Mark());
      if (!item.IsMap())
        throw InputError(where, "expected a part {name: N, set: {...}, grid: {...}}");
      Part part;
      part.where = where;
      for (const auto& kv : item) {
        const std::string k = kv.first.Scalar();
        if (k != "name" && k != "set" && k != "grid") {
          const std::string hint = DidYouMean(k, {"name", "set", "grid"});
          throw InputError(YamlAt(path, kv.first.Mark()),
                           "unknown key '" + k + "' in a grids: part" +
                               (hint.empty() ? "" : " (did you mean '" + hint + "'?)") +
                               "; expected name, set and grid");
        }
      }
      const auto name_ok = [](const std::string& n) {
        size_t chars = 0;
        for (unsigned char c : n) {
          if (c < 0x20 || c == 0x7f || c == ',' || c == '"') return false;
          chars += (c & 0xC0) != 0x80;  // UTF-8: count the lead bytes
        }
        return chars >= 1 && chars <= 64 && n.find_first_not_of(' ') != std::string::npos;
      };
      if (!item["name"] || !item["name"].IsScalar() || !name_ok(item["name"].Scalar()))
        throw InputError(where,
                         "a part needs name: (1-64 characters, no comma, quote or control "
                         "character, not only spaces)");
      part.name = item["name"].Scalar();
      if (!names.insert(part.name).second)
        throw InputError(YamlAt(path, item["name"].Mark()), "part '" + part.name + "' named twice");
      if (item["set"]) {
        const YAML::Node ps = item["set"];
        if (!ps.IsMap())
          throw InputError(YamlAt(path, ps.Mark()), "expected a map of parameter paths to values");
        for (const auto& kv : ps) {
          const std::string w = YamlAt(path, kv.first.Mark());
          ParsePath(kv.first.Scalar(), w);
          for (const auto& [f, v] : fixed)
            if (f == kv.first.Scalar())
              throw InputError(w, "'" + f + "' is also in the sweep's set:");
          part.fixed.push_back({kv.first.Scalar(), kv.second});
          part.fixed_where.push_back(w);
        }
      }
      if (!item["grid"]) throw InputError(where, "a part needs grid: (parameter paths to values)");
      parts.push_back(part);
      add_grid(item["grid"], YamlAt(path, item["grid"].Mark()), int(parts.size()) - 1);
    }
    // Earlier parts' rows: a column for every parameter.
    for (auto& row : values) row.resize(plan.parameters.size(), Value{YAML::Node(), "", false});
    // A parameter one part varies and another sets: the column shows the set value.
    for (size_t p = 0; p < values.size(); ++p)
      for (size_t a = 0; a < plan.parameters.size(); ++a) {
        const Part& part = parts[size_t(part_of[p])];
        for (size_t f = 0; f < part.fixed.size(); ++f)
          if (!values[p][a].given && part.fixed[f].first == plan.parameters[a])
            values[p][a] = {part.fixed[f].second, part.fixed_where[f], true};
      }
  } else if (root.Has("points")) {
    const YAML::Node ps = raw["points"];
    if (!ps.IsSequence() || ps.size() == 0 || ps.size() > size_t(kMaxSweepPoints))
      throw root.Error("points", "expected a list of 1-" + std::to_string(kMaxSweepPoints) +
                                     " maps of parameter paths to values");
    for (const auto& item : ps) {
      const std::string where = YamlAt(path, item.Mark());
      if (!item.IsMap() || item.size() == 0)
        throw InputError(where, "expected a map of parameter paths to values");
      if (plan.parameters.empty())
        for (const auto& kv : item) add_parameter(kv.first.Scalar(), YamlAt(path, kv.first.Mark()));
      std::vector<Value> row(plan.parameters.size());
      if (item.size() != plan.parameters.size())
        throw InputError(where, "every point sets the same parameters as the first (" +
                                    std::to_string(plan.parameters.size()) + ")");
      for (const auto& kv : item) {
        const auto it =
            std::find(plan.parameters.begin(), plan.parameters.end(), kv.first.Scalar());
        if (it == plan.parameters.end())
          throw InputError(YamlAt(path, kv.first.Mark()),
                           "'" + kv.first.Scalar() + "' is not among the first point's parameters");
        row[size_t(it - plan.parameters.begin())] = {kv.second, YamlAt(path, kv.second.Mark())};
      }
      values.push_back(row);
    }
  } else {
    YamlMap r = root.Map("random");
    if (!r.Has("samples")) throw r.Error("samples", "required: how many points to draw");
    const int samples = int(r.IntIn("samples", 0, 1, kMaxSweepPoints));
    const uint64_t seed = uint64_t(r.IntIn("seed", 0, 0, INT64_MAX));
    if (!r.Has("parameters")) throw r.Error("parameters", "required: the parameters to draw");
    const YAML::Node ps = raw["random"]["parameters"];
    if (!ps.IsMap() || ps.size() == 0)
      throw r.Error("parameters",
                    "expected a map of parameter paths to {uniform: [a, b]}, "
                    "{integers: [a, b]} or {choice: [values]}");
    struct Draw {
      std::string kind;
      double a = 0, b = 0;
      std::vector<YAML::Node> choices;
      std::string where;
    };
    std::vector<Draw> draws;
    for (const auto& kv : ps) {
      const std::string where = YamlAt(path, kv.first.Mark());
      add_parameter(kv.first.Scalar(), where);
      Draw d;
      d.where = where;
      const YAML::Node& v = kv.second;
      if (!v.IsMap() || v.size() != 1)
        throw InputError(where,
                         "expected {uniform: [a, b]}, {integers: [a, b]} or {choice: [...]}");
      d.kind = v.begin()->first.Scalar();
      const YAML::Node arg = v.begin()->second;
      if (d.kind == "uniform" || d.kind == "integers") {
        if (!arg.IsSequence() || arg.size() != 2)
          throw InputError(where, d.kind + ": expected [low, high]");
        d.a = ScalarDouble(arg[0], where, d.kind), d.b = ScalarDouble(arg[1], where, d.kind);
        if (!(d.a <= d.b)) throw InputError(where, d.kind + ": expected low <= high");
        if (d.kind == "integers" && (d.a != std::floor(d.a) || d.b != std::floor(d.b) ||
                                     std::abs(d.a) > 1e9 || std::abs(d.b) > 1e9))
          throw InputError(where, "integers: expected whole numbers within +-1e9");
      } else if (d.kind == "choice") {
        if (!arg.IsSequence() || arg.size() == 0)
          throw InputError(where, "choice: expected a list of values");
        for (const auto& c : arg) d.choices.push_back(c);
      } else {
        const std::string hint = DidYouMean(d.kind, {"uniform", "integers", "choice"});
        throw InputError(where, "unknown draw '" + d.kind + "'" +
                                    (hint.empty() ? "" : " (did you mean '" + hint + "'?)") +
                                    "; expected uniform, integers or choice");
      }
      draws.push_back(d);
    }
    r.ReportUnused();
    for (int p = 0; p < samples; ++p) {
      std::vector<Value> row;
      for (size_t a = 0; a < draws.size(); ++a) {
        const Draw& d = draws[a];
        const double u = UniformAt(StreamKey(seed, uint64_t(p), "sweep_random"), a);
        if (d.kind == "uniform")
          row.push_back({YAML::Node(Num(d.a + (d.b - d.a) * u)), d.where});
        else if (d.kind == "integers")
          row.push_back(
              {YAML::Node(Num(std::min(d.b, std::floor(d.a + (d.b - d.a + 1) * u)))), d.where});
        else
          row.push_back(
              {d.choices[std::min(d.choices.size() - 1, size_t(u * double(d.choices.size())))],
               d.where});
      }
      values.push_back(row);
    }
  }
  part_of.resize(values.size(), -1);
  // Seeds: a list, or `repeats: N` (the base's seed and the N-1 after it).
  const uint64_t base_seed = [&] {
    const YAML::Node s = base["seed"];
    try {
      return s.IsDefined() ? s.as<uint64_t>() : uint64_t(0);
    } catch (const YAML::Exception&) {
      return uint64_t(0);  // the base's own parse reports it
    }
  }();
  if (root.Has("seeds") && root.Has("repeats"))
    throw root.Error("repeats", "give seeds: or repeats:, not both");
  if (root.Has("seeds")) {
    const YAML::Node s = raw["seeds"];
    if (!s.IsSequence() || s.size() == 0 || s.size() > size_t(kMaxSweepSeeds))
      throw root.Error("seeds",
                       "expected a list of 1-" + std::to_string(kMaxSweepSeeds) + " seeds");
    for (const auto& e : s) {
      uint64_t v = 0;
      try {
        const std::string t = e.IsScalar() ? e.Scalar() : "";
        if (t.empty() || t.size() > 19 || t.find_first_not_of("0123456789") != std::string::npos ||
            (t.size() == 19 && t > "9223372036854775807"))
          throw YAML::Exception(e.Mark(), "");
        v = std::stoull(t);
      } catch (const YAML::Exception&) {
        throw InputError(YamlAt(path, e.Mark()), "seeds: expected whole numbers in [0, 2^63-1]");
      }
      if (std::find(plan.seeds.begin(), plan.seeds.end(), v) != plan.seeds.end())
        throw InputError(YamlAt(path, e.Mark()), "seed " + std::to_string(v) + " given twice");
      plan.seeds.push_back(v);
    }
  } else {
    const int repeats = int(root.IntIn("repeats", 1, 1, kMaxSweepSeeds));
    if (base_seed > uint64_t(INT64_MAX) - uint64_t(repeats - 1))
      throw root.Error("repeats", "the base's seed + repeats - 1 is beyond 2^63-1; give seeds:");
    for (int i = 0; i < repeats; ++i) plan.seeds.push_back(base_seed + uint64_t(i));
  }
  if (double(values.size()) * double(plan.seeds.size()) > kMaxSweepRuns)
    throw InputError(path, "more than " + std::to_string(kMaxSweepRuns) +
                               " runs (points x seeds): split the sweep");
  // Objective and curve: metric names, checked against the results.
  if (auto o = root.OptionalMap("objective")) {
    if (o->Has("maximize") == o->Has("minimize"))
      throw root.Error("objective", "expected one of maximize: METRIC or minimize: METRIC");
    plan.maximize = o->Has("maximize");
    plan.objective_metric = o->String(plan.maximize ? "maximize" : "minimize");
    if (auto st = o->OptionalMap("subject_to")) {
      for (const std::string& k : st->Keys()) {
        YamlMap c = st->Map(k);
        SweepConstraint sc{k, std::nullopt, std::nullopt};
        if (c.Has("min")) sc.min = c.Double("min");
        if (c.Has("max")) sc.max = c.Double("max");
        if (!sc.min && !sc.max) throw st->Error(k, "expected {min: X} and/or {max: Y}");
        c.ReportUnused();
        plan.constraints.push_back(sc);
      }
    }
    o->ReportUnused();
  }
  if (auto c = root.OptionalMap("curve")) {
    plan.curve_x = c->String("x");
    plan.curve_y = c->String("y");
    c->ReportUnused();
  }
  root.ReportUnused();

  // Every point holds its own tree of the base: bounded before they are built
  // (a yaml-cpp node takes ~1 KB; a 600 KB base took 60 MB a point).
  {
    std::function<size_t(const YAML::Node&)> count = [&](const YAML::Node& n) -> size_t {
      size_t c = 1;
      if (n.IsSequence() || n.IsMap())
        for (const auto& e : n) c += n.IsMap() ? count(e.second) + 1 : count(e);
      return c;
    };
    const size_t nodes = count(base);
    if (double(nodes) * double(values.size()) > kMaxSweepNodeCopies)
      throw InputError(path, std::to_string(values.size()) + " points of a base scenario of " +
                                 std::to_string(nodes) + " YAML nodes: more than " +
                                 std::to_string(int(kMaxSweepNodeCopies)) +
                                 " node copies; split the sweep or shrink the base");
  }
  // Every point's scenario, checked now: a bad value fails before any run.
  Hash128 h;
  h.Add("procamsim sweep v2");
  std::set<std::string> inputs;
  for (size_t p = 0; p < values.size(); ++p) {
    SweepPlan::Point pt;
    pt.tree = Unmarked(base);
    std::string label;
    for (size_t i = 0; i < fixed.size(); ++i)
      SetAt(pt.tree, fixed[i].first, Unmarked(fixed[i].second), fixed_where[i]);
    if (part_of[p] >= 0) {
      const Part& part = parts[size_t(part_of[p])];
      pt.part = part.name;
      label = "part " + part.name;
      for (size_t i = 0; i < part.fixed.size(); ++i)
        SetAt(pt.tree, part.fixed[i].first, Unmarked(part.fixed[i].second), part.fixed_where[i]);
    }
    for (size_t a = 0; a < values[p].size(); ++a) {
      if (!values[p][a].given) {
        pt.values.push_back("");
        continue;
      }
      SetAt(pt.tree, plan.parameters[a], Unmarked(values[p][a].node),
            part_of[p] >= 0 ? values[p][a].where : wheres[a]);
      pt.values.push_back(Flow(values[p][a].node));
      label += (label.empty() ? "" : ", ") + plan.parameters[a] + " = " + pt.values.back();
    }
    try {
      const Scenario sc = LoadScenarioFromTree(pt.tree, plan.base);
      for (const auto& in : sc.inputs) inputs.insert(in);
      pt.detectors = Shareable(sc) ? int(DetectorItems(pt.tree).size()) : 0;
      pt.frames = sc.experiment + "\n" + sc.frames_text;
    } catch (const InputError& e) {
      std::string where = part_of[p] >= 0 ? parts[size_t(part_of[p])].where : path;
      for (const auto& v : values[p])
        if (v.given) {
          where = v.where;
          break;
        }
      throw InputError(where, "point " + std::to_string(p) + " (" + label + "): " + Quoted(e));
    }
    h.Add(YAML::Dump(pt.tree)).Add(pt.part);
    plan.points.push_back(pt);
  }
  for (uint64_t s : plan.seeds) h.Add(s);
  plan.inputs.assign(inputs.begin(), inputs.end());
  for (const auto& in : plan.inputs) h.Add(in).Add(ReadRegularFile(in, 1u << 30));

  // Units: shareable points grouped by everything but their detectors, in
  // point order, at most kMaxSharedSlots detectors a run; then every seed.
  std::vector<std::vector<int>> groups;
  std::map<std::string, size_t> open;  // group key -> index of its last chunk
  for (int p = 0; p < int(plan.points.size()); ++p) {
    const auto& pt = plan.points[size_t(p)];
    if (pt.detectors == 0 || pt.detectors > kMaxSharedSlots) {
      groups.push_back({p});
      continue;
    }
    YAML::Node key = YAML::Clone(pt.tree);
    key["trials"].remove("detectors");
    const std::string k = YAML::Dump(key);
    auto it = open.find(k);
    if (it != open.end()) {
      int slots = 0;
      for (int q : groups[it->second]) slots += plan.points[size_t(q)].detectors;
      if (slots + pt.detectors <= kMaxSharedSlots) {
        groups[it->second].push_back(p);
        continue;
      }
    }
    open[k] = groups.size();
    groups.push_back({p});
  }
  for (const auto& g : groups)
    for (uint64_t s : plan.seeds)
      plan.units.push_back({g, s, plan.points[size_t(g[0])].detectors > 0});
  for (const auto& u : plan.units) {
    std::string t = std::to_string(u.seed) + (u.shared ? " shared" : "");
    for (int p : u.points) t += " " + std::to_string(p);
    h.Add(t);
  }
  plan.hash = h.Hex();
  return plan;
}

namespace {

// Written whole or not at all: a temporary name beside it, then a rename.
void WriteAtomic(const fs::path& file, const std::string& text) {
  const fs::path tmp = file.parent_path() /
                       ("." + file.filename().string() + ".partial-" + std::to_string(::getpid()));
  {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    out.close();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw InputError(file.string(), "cannot write");
    }
  }
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw InputError(file.string(), "cannot write (" + ec.message() + ")");
  }
}

// Partials of killed runs (their process gone) are removed.
void RemoveStalePartials(const fs::path& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    const size_t at = n.rfind(".partial-");
    if (n.empty() || n[0] != '.' || at == std::string::npos) continue;
    const std::string pid = n.substr(at + 9), base = n.substr(1, at - 1);
    if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos || pid.size() > 9)
      continue;
    // Only the names procamsim writes here: a user's file is never removed.
    static const std::regex ours(
        R"(^(plan\.json|results\.csv|summary\.json|curve\.csv|\.procamsim-sweep|u\d{6}\.json)$)");
    if (!std::regex_match(base, ours)) continue;
    if (::kill(std::stoi(pid), 0) == 0 && std::stoi(pid) != ::getpid()) continue;  // alive
    fs::remove(e.path(), ec);
  }
}

nlohmann::json PlanJson(const SweepPlan& plan);

// The marker: the plan's hash (of its scenarios, seeds and input files) and a
// hash of the work plan.json describes (parameters, seeds, points, parts,
// units), so a plan.json edited after the run is refused. The objective and
// curve are not in it: a sweep run again with another objective re-scores.
std::string MarkerText(const SweepPlan& plan) {
  nlohmann::json w = PlanJson(plan);
  for (const char* k : {"sweep", "description", "base", "objective", "curve"}) w.erase(k);
  return std::string(kSweepMarkerHeader) + "\n" + plan.hash + "\nwork " +
         Hash128().Add("procamsim sweep work v2").Add(w.dump()).Hex() + "\n";
}

// Opens (makes, adopts an empty one, or resumes) a sweep directory of this plan.
// `also` are files besides the plan's inputs it may not hold (the sweep file).
void OpenSweepDir(const SweepPlan& plan, const std::string& out,
                  const std::vector<std::string>& also = {}) {
  if (out.empty()) throw InputError("--out", "empty output path");
  std::error_code ec;
  fs::path o = fs::path(out).lexically_normal();  // "o/" and "o/." name o (and its link)
  while (!o.empty() && !o.has_filename() && o != o.root_path()) o = o.parent_path();
  const fs::file_status st = fs::symlink_status(o, ec);
  auto refuse = [&](const std::string& why) {
    throw InputError(out, "refusing to use as sweep directory: " + why);
  };
  const fs::path canon = fs::weakly_canonical(fs::absolute(o), ec);
  std::vector<std::string> inputs = plan.inputs;
  inputs.insert(inputs.end(), also.begin(), also.end());
  for (const auto& in : inputs) {
    const fs::path ip = fs::weakly_canonical(fs::absolute(in), ec);
    const auto rel = ip.lexically_relative(canon);
    if (ip == canon || (!rel.empty() && *rel.begin() != ".."))
      refuse("it holds " + in + ", an input of this sweep");
  }
  if (canon == fs::weakly_canonical(fs::current_path(), ec) || canon == canon.root_path())
    refuse("it is the current or the root directory");
  if (fs::exists(st)) {
    if (fs::is_symlink(st)) refuse("it is a symbolic link");
    if (!fs::is_directory(st)) refuse("it exists and is not a directory");
    if (::access(out.c_str(), W_OK | X_OK) != 0) refuse("it is not writable");
    if (fs::exists(o / kSweepMarker)) {
      const std::string m = ReadRegularFile((o / kSweepMarker).string());
      if (m.rfind(kSweepMarkerHeader, 0) != 0)
        refuse(std::string(kSweepMarker) + " is not procamsim's");
      if (m != MarkerText(plan))
        refuse(
            "it holds another sweep's units (its plan differs from this one: other points, "
            "seeds or input files); choose a new path");
    } else if (!fs::is_empty(o, ec)) {
      refuse(std::string("it is a non-empty directory procamsim did not write (no ") +
             kSweepMarker + " inside); choose a new path or empty it yourself");
    }
  } else {
    const fs::path parent = fs::absolute(o).parent_path();
    if (!fs::is_directory(parent, ec)) refuse("no such directory " + parent.string());
    fs::create_directory(o, ec);
    if (ec && !fs::is_directory(o)) refuse("cannot create it: " + ec.message());
  }
  for (const char* name : {kSweepMarker, "plan.json", "results.csv", "summary.json", "curve.csv"}) {
    const fs::file_status fst = fs::symlink_status(o / name, ec);
    if (fs::exists(fst) && !fs::is_regular_file(fst))
      refuse(std::string(name) + " in it is not a regular file");
  }
  const fs::file_status ust = fs::symlink_status(o / "units", ec);
  if (fs::exists(ust) && !fs::is_directory(ust)) refuse("units in it is not a directory");
  if (!fs::exists(o / kSweepMarker)) WriteAtomic(o / kSweepMarker, MarkerText(plan));
  fs::create_directory(o / "units", ec);
  if (!fs::is_directory(o / "units", ec)) refuse("cannot make its units folder");
  RemoveStalePartials(o);
  RemoveStalePartials(o / "units");
}

bool HasParts(const SweepPlan& plan) {
  return !plan.points.empty() && !plan.points[0].part.empty();
}

nlohmann::json PlanJson(const SweepPlan& plan) {
  nlohmann::json j;
  j["sweep"] = plan.name;
  j["description"] = plan.description;
  j["base"] = plan.base_text;
  j["hash"] = plan.hash;
  j["parameters"] = plan.parameters;
  j["seeds"] = plan.seeds;
  j["points"] = nlohmann::json::array();
  for (const auto& p : plan.points) j["points"].push_back(p.values);
  if (HasParts(plan)) {
    j["parts"] = nlohmann::json::array();
    for (const auto& p : plan.points) j["parts"].push_back(p.part);
  }
  j["units"] = nlohmann::json::array();
  for (const auto& u : plan.units)
    j["units"].push_back({{"points", u.points}, {"seed", u.seed}, {"shared", u.shared}});
  if (!plan.objective_metric.empty()) {
    j["objective"] = {{plan.maximize ? "maximize" : "minimize", plan.objective_metric}};
    for (const auto& c : plan.constraints) {
      nlohmann::json b = nlohmann::json::object();
      if (c.min) b["min"] = *c.min;
      if (c.max) b["max"] = *c.max;
      j["objective"]["subject_to"][c.metric] = b;
    }
  }
  if (!plan.curve_x.empty()) j["curve"] = {{"x", plan.curve_x}, {"y", plan.curve_y}};
  return j;
}

std::string UnitName(size_t u) {
  char b[32];
  std::snprintf(b, sizeof b, "u%06zu.json", u);
  return b;
}

// One unit's runs: each point's metrics as `procamsim run` of its scenario
// gives them (shared runs: its detectors' metrics, split out; see sweep.h).
nlohmann::json RunUnit(const SweepPlan& plan, size_t u, ThreadPool& pool, bool progress,
                       const std::shared_ptr<const FrameCache>& cache) {
  const SweepPlan::Unit& unit = plan.units[u];
  const YAML::Node tree =
      unit.shared ? SharedTree(plan, unit.points) : plan.points[size_t(unit.points[0])].tree;
  Scenario sc = LoadScenarioFromTree(tree, plan.base);
  sc.seed = unit.seed;
  sc.frame_cache = cache;
  RunStats stats;
  const Metrics all = RunExperiment(sc, pool, progress, &stats);
  nlohmann::json j = {
      {"unit", u}, {"seed", unit.seed}, {"points", unit.points}, {"frames", stats.frames}};
  j["runs"] = nlohmann::json::array();
  if (!unit.shared) {
    nlohmann::json m = nlohmann::json::object();
    for (const auto& [k, v] : all) m[k] = v;
    j["runs"].push_back({{"point", unit.points[0]}, {"metrics", m}});
    return j;
  }
  // Slot j's metrics: the run's first slot unprefixed, the others under
  // "s<j>_<label>."; click_tpr_tf<Tf> (the first slot's click_tpr again) is
  // left out so that every point reads the same.
  std::map<std::string, Metrics> by_slot;
  const std::string first =
      SlotLabel(0, ItemLabel(DetectorItems(plan.points[size_t(unit.points[0])].tree)[0]));
  for (const auto& [k, v] : all) {
    const size_t dot = k.find('.');
    if (dot == std::string::npos) {
      if (k == "plate_found" || k.rfind("click_tpr_tf", 0) == 0) continue;
      by_slot[first][k] = v;
    } else {
      by_slot[k.substr(0, dot)][k.substr(dot + 1)] = v;
    }
  }
  int slot = 0;
  for (int p : unit.points) {
    nlohmann::json m = nlohmann::json::object();
    if (all.count("plate_found")) m["plate_found"] = all.at("plate_found");
    const auto items = DetectorItems(plan.points[size_t(p)].tree);
    for (size_t d = 0; d < items.size(); ++d, ++slot) {
      const std::string label = ItemLabel(items[d]);
      const auto it = by_slot.find(SlotLabel(slot, label));
      if (it == by_slot.end()) continue;  // the plate was not found: nothing per detector
      for (const auto& [k, v] : it->second) m[d == 0 ? k : label + "." + k] = v;
    }
    j["runs"].push_back({{"point", p}, {"metrics", m}});
  }
  return j;
}

// Reads a unit file of this plan; nullopt if it is not there.
std::optional<nlohmann::json> ReadUnit(const SweepPlan& plan, const fs::path& dir, size_t u) {
  const fs::path f = dir / "units" / UnitName(u);
  std::error_code ec;
  if (!fs::exists(f, ec)) return std::nullopt;
  nlohmann::json j;
  try {
    const std::string text = ReadRegularFile(f.string());
    CheckJsonNesting(text, f.string());
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(f.string(), std::string("corrupt unit file (") + e.what() +
                                     "); remove it to run the unit again");
  }
  if (!j.is_object() || !j.contains("unit") || j["unit"] != nlohmann::json(u) ||
      !j.contains("points") || j["points"] != nlohmann::json(plan.units[u].points) ||
      !j.contains("seed") || j["seed"] != nlohmann::json(plan.units[u].seed))
    throw InputError(f.string(), "unit file of another plan; remove it to run the unit again");
  // Every run: its point, in order, and a map of finite numbers.
  const auto& pts = plan.units[u].points;
  bool ok = j.contains("runs") && j["runs"].is_array() && j["runs"].size() == pts.size();
  for (size_t i = 0; ok && i < pts.size(); ++i) {
    const auto& r = j["runs"][i];
    ok = r.is_object() && r.contains("point") && r["point"] == nlohmann::json(pts[i]) &&
         r.contains("metrics") && r["metrics"].is_object();
    if (ok)
      for (const auto& [k, v] : r["metrics"].items())
        ok = ok && v.is_number() && std::isfinite(v.get<double>()) && !k.empty() && k.size() <= 200;
  }
  if (!ok)
    throw InputError(f.string(),
                     "corrupt unit file (expected one run per point of the unit, each "
                     "a map of finite metrics); remove it to run the unit again");
  return j;
}

// Running mean: finite for finite values, however large.
double Mean(const std::vector<double>& v) {
  double m = 0;
  // (x - m can overflow for finite values of opposite signs; x/n - m/n cannot.)
  for (size_t i = 0; i < v.size(); ++i) m += v[i] / double(i + 1) - m / double(i + 1);
  return m;
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string G17(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

// The objective's and the curve's metrics are among `names` (a run's).
// `final`: `names` are every unit's (a metric none has is an error). Before
// that (one unit done), only a likely misspelling fails early: a point that
// never clicks has no latency, say, and another unit may have it.
void CheckMetricNames(const SweepPlan& plan, const std::set<std::string>& names,
                      bool final = true) {
  auto check = [&](const std::string& what, const std::string& metric) {
    if (names.count(metric)) return;
    const std::string hint =
        DidYouMean(metric, std::vector<std::string>(names.begin(), names.end()));
    if (!final && hint.empty()) return;
    throw InputError(plan.file, what + ": the runs have no metric '" + metric + "'" +
                                    (hint.empty() ? "" : " (did you mean '" + hint + "'?)") +
                                    "; finished units are kept: fix the sweep and run it again");
  };
  if (!plan.objective_metric.empty()) check("objective", plan.objective_metric);
  for (const auto& c : plan.constraints) check("objective.subject_to", c.metric);
  if (!plan.curve_x.empty()) check("curve.x", plan.curve_x), check("curve.y", plan.curve_y);
}

std::set<std::string> MetricNames(const nlohmann::json& unit) {
  std::set<std::string> names;
  for (const auto& r : unit["runs"])
    for (const auto& [k, v] : r["metrics"].items()) names.insert(k);
  return names;
}

// results.csv, summary.json and curve.csv from the unit files alone.
void WriteResults(const SweepPlan& plan, const fs::path& dir,
                  const std::vector<nlohmann::json>& units) {
  const size_t np = plan.points.size();
  // metrics[point][seed index] -> map
  std::vector<std::map<uint64_t, std::map<std::string, double>>> runs(np);
  std::set<std::string> names;
  for (const auto& u : units)
    for (const auto& r : u["runs"]) {
      auto& m = runs[r["point"].get<size_t>()][u["seed"].get<uint64_t>()];
      for (const auto& [k, v] : r["metrics"].items()) m[k] = v.get<double>(), names.insert(k);
    }
  CheckMetricNames(plan, names);

  const bool parts = HasParts(plan);
  std::string csv = parts ? "point,seed,part" : "point,seed";
  for (const auto& p : plan.parameters) csv += "," + CsvField(p);
  for (const auto& n : names) csv += "," + CsvField(n);
  csv += "\n";
  nlohmann::json summary = PlanJson(plan);
  summary.erase("units");
  summary.erase("parts");  // each point names its own
  summary["points"] = nlohmann::json::array();
  std::vector<std::map<std::string, double>> means(np);
  for (size_t p = 0; p < np; ++p) {
    nlohmann::json pj;
    pj["point"] = p;
    if (parts) pj["part"] = plan.points[p].part;
    pj["values"] = nlohmann::json::object();
    for (size_t a = 0; a < plan.parameters.size(); ++a)
      if (!plan.points[p].values[a].empty() || !parts)
        pj["values"][plan.parameters[a]] = plan.points[p].values[a];
    std::map<std::string, std::vector<double>> per;
    for (uint64_t s : plan.seeds) {
      const auto& m = runs[p][s];
      csv += std::to_string(p) + "," + std::to_string(s);
      if (parts) csv += "," + CsvField(plan.points[p].part);
      for (const auto& v : plan.points[p].values) csv += "," + CsvField(v);
      for (const auto& n : names) {
        const auto it = m.find(n);
        csv += ",";
        if (it != m.end()) csv += G17(it->second), per[n].push_back(it->second);
      }
      csv += "\n";
    }
    pj["metrics"] = nlohmann::json::object();
    for (const auto& [n, v] : per) {
      means[p][n] = Mean(v);
      pj["metrics"][n] = means[p][n];
      if (plan.seeds.size() > 1) {
        double s2 = 0;
        for (double x : v) s2 += (x - means[p][n]) * (x - means[p][n]);
        const double sd = v.size() > 1 ? std::sqrt(s2 / double(v.size() - 1)) : 0.0;
        if (std::isfinite(sd)) pj["std"][n] = sd;
        pj["runs"][n] = v.size();
      }
    }
    summary["points"].push_back(pj);
  }
  if (!plan.objective_metric.empty()) {
    // The best feasible point among those `in` takes (ties: the first point).
    auto best_of = [&](const std::function<bool(size_t)>& in, int* feasible) {
      int best = -1;
      for (size_t p = 0; p < np; ++p) {
        const auto& m = means[p];
        if (!in(p) || !m.count(plan.objective_metric)) continue;
        bool ok = true;
        for (const auto& c : plan.constraints) {
          const auto it = m.find(c.metric);
          ok &=
              it != m.end() && (!c.min || it->second >= *c.min) && (!c.max || it->second <= *c.max);
        }
        if (!ok) continue;
        ++*feasible;
        const double v = m.at(plan.objective_metric);
        if (best < 0 || (plan.maximize ? v > means[size_t(best)].at(plan.objective_metric)
                                       : v < means[size_t(best)].at(plan.objective_metric)))
          best = int(p);
      }
      return best < 0 ? nlohmann::json() : summary["points"][size_t(best)];
    };
    int feasible = 0;
    summary["best_point"] = best_of([](size_t) { return true; }, &feasible);
    summary["feasible_points"] = feasible;
    if (parts) {
      summary["best_by_part"] = nlohmann::json::object();
      for (size_t p = 0; p < np; ++p) {
        const std::string& name = plan.points[p].part;
        if (summary["best_by_part"].contains(name)) continue;
        int f = 0;
        summary["best_by_part"][name] =
            best_of([&](size_t q) { return plan.points[q].part == name; }, &f);
      }
    }
  }
  if (!plan.curve_x.empty()) {
    struct C {
      size_t p;
      double x, y;
    };
    std::vector<C> cs;
    for (size_t p = 0; p < np; ++p)
      if (means[p].count(plan.curve_x) && means[p].count(plan.curve_y))
        cs.push_back({p, means[p].at(plan.curve_x), means[p].at(plan.curve_y)});
    std::sort(cs.begin(), cs.end(), [](const C& a, const C& b) {
      return a.x != b.x ? a.x < b.x : a.y != b.y ? a.y < b.y : a.p < b.p;
    });
    std::string curve =
        "point," + CsvField(plan.curve_x) + "," + CsvField(plan.curve_y) + ",frontier\n";
    for (const auto& c : cs) {
      bool dominated = false;  // another point at least as good in both, better in one
      for (const auto& d : cs) dominated |= d.x >= c.x && d.y >= c.y && (d.x > c.x || d.y > c.y);
      curve += std::to_string(c.p) + "," + G17(c.x) + "," + G17(c.y) + "," +
               (dominated ? "0" : "1") + "\n";
    }
    WriteAtomic(dir / "curve.csv", curve);
  }
  WriteAtomic(dir / "results.csv", csv);
  WriteAtomic(dir / "summary.json", summary.dump(2) + "\n");
}

std::vector<nlohmann::json> AllUnits(const SweepPlan& plan, const fs::path& dir, int* missing) {
  std::vector<nlohmann::json> out;
  *missing = 0;
  for (size_t u = 0; u < plan.units.size(); ++u) {
    auto j = ReadUnit(plan, dir, u);
    if (j)
      out.push_back(*j);
    else
      ++*missing;
  }
  return out;
}

}  // namespace

SweepRunReport RunSweep(const SweepPlan& plan, const std::string& out, int shard, int shards,
                        int threads, bool progress, std::shared_ptr<const FrameCache> cache) {
  if (shards < 1 || shard < 1 || shard > shards)
    throw InputError("--shard", "expected K/N with 1 <= K <= N");
  const auto start = std::chrono::steady_clock::now();
  OpenSweepDir(plan, out, {plan.file});
  const fs::path dir(out);
  SweepRunReport rep;
  std::vector<size_t> todo;
  std::optional<nlohmann::json> some_unit;  // one already here, for the metric-name check
  for (size_t u = 0; u < plan.units.size(); ++u) {
    auto j = ReadUnit(plan, dir, u);  // a corrupt one is refused before anything is written
    if (j && !some_unit) some_unit = j;
    if (int(u % size_t(shards)) != shard - 1) {
      rep.other_shards += !j;
      continue;
    }
    if (j)
      ++rep.skipped;
    else
      todo.push_back(u);
  }
  if (some_unit) CheckMetricNames(plan, MetricNames(*some_unit), false);
  WriteAtomic(dir / "plan.json", PlanJson(plan).dump(2) + "\n");
  ThreadPool pool(threads);
  // One unit to run (a shared run, say): its own progress, trial by trial.
  const bool inner = progress && todo.size() == 1;
  Progress bar(plan.name, int(todo.size()), progress && !inner);
  // Units whose frames are the same (the same frames_text and seed: points
  // that differ only in algorithm keys, beyond one shared run) share them in
  // memory, from the first to the last of them, when no cache is given.
  std::map<std::string, int> uses;  // frames + seed -> units of `todo` left
  const auto frames_of = [&](size_t u) {
    return plan.points[size_t(plan.units[u].points[0])].frames + "\nseed " +
           std::to_string(plan.units[u].seed);
  };
  if (!cache)
    for (size_t u : todo) ++uses[frames_of(u)];
  const auto budget = std::make_shared<std::atomic<int64_t>>(kSweepMemoryBytes);
  std::map<std::string, std::shared_ptr<FrameCache>> in_memory;
  for (size_t u : todo) {
    std::shared_ptr<const FrameCache> unit_cache = cache;
    const std::string frames = cache ? "" : frames_of(u);
    if (!cache && (in_memory.count(frames) || uses[frames] > 1)) {
      auto& m = in_memory[frames];
      if (!m) m = FrameCache::InMemory(budget);
      unit_cache = m;
    }
    const nlohmann::json j = RunUnit(plan, u, pool, inner, unit_cache);
    if (!cache && --uses[frames] == 0 && in_memory.count(frames)) {  // its last unit: freed
      const auto& m = in_memory[frames];
      rep.memory_trials_read += m->trials_read();
      rep.memory_trials_kept += m->trials_written();
      rep.memory_trials_over_budget += m->trials_over_budget();
      in_memory.erase(frames);
    }
    WriteAtomic(dir / "units" / UnitName(u), j.dump(1) + "\n");
    // A misspelt objective fails after the first unit, not after the sweep.
    if (rep.run == 0 && !some_unit) CheckMetricNames(plan, MetricNames(j), false);
    ++rep.run;
    bar.Step();
  }
  const std::vector<nlohmann::json> units = AllUnits(plan, dir, &rep.missing);
  rep.complete = rep.missing == 0;
  if (rep.complete) WriteResults(plan, dir, units);
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return rep;
}

namespace {

// A plan rebuilt from a sweep directory's plan.json (enough to read its
// units and write its results), checked against the directory's marker and
// for indices in range.
SweepPlan PlanFromDir(const std::string& d) {
  const fs::path pj_path = fs::path(d) / "plan.json";
  if (!fs::is_regular_file(fs::path(d) / kSweepMarker) || !fs::is_regular_file(pj_path))
    throw InputError(d,
                     "not a sweep directory (no " + std::string(kSweepMarker) + " and plan.json)");
  SweepPlan plan;
  plan.file = pj_path.string();
  try {
    const std::string pj_text = ReadRegularFile(pj_path.string());
    CheckJsonNesting(pj_text, pj_path.string());
    const nlohmann::json pj = nlohmann::json::parse(pj_text);
    plan.name = pj.at("sweep"), plan.description = pj.at("description");
    plan.base_text = pj.at("base"), plan.hash = pj.at("hash");
    plan.parameters = pj.at("parameters").get<std::vector<std::string>>();
    if (plan.parameters.size() > size_t(kMaxSweepParameters))
      throw InputError(pj_path.string(), "more parameters than a sweep has");
    for (const auto& e : pj.at("seeds"))
      if (!e.is_number_unsigned()) throw InputError(pj_path.string(), "seeds: not whole numbers");
    plan.seeds = pj.at("seeds").get<std::vector<uint64_t>>();
    if (pj.at("points").size() > size_t(kMaxSweepPoints) ||
        plan.seeds.size() > size_t(kMaxSweepSeeds))
      throw InputError(pj_path.string(), "more points or seeds than a sweep has");
    for (const auto& v : pj.at("points")) {
      SweepPlan::Point p;
      p.values = v.get<std::vector<std::string>>();
      if (p.values.size() != plan.parameters.size())
        throw InputError(pj_path.string(), "a point without a value for every parameter");
      plan.points.push_back(p);
    }
    if (pj.contains("parts")) {
      const auto parts = pj["parts"].get<std::vector<std::string>>();
      if (parts.size() != plan.points.size())
        throw InputError(pj_path.string(), "parts: not one per point");
      for (size_t i = 0; i < parts.size(); ++i) {
        if (parts[i].empty()) throw InputError(pj_path.string(), "parts: an empty name");
        plan.points[i].part = parts[i];
      }
    }
    if (pj.at("units").size() > size_t(kMaxSweepRuns))
      throw InputError(pj_path.string(), "more units than a sweep has");
    for (const auto& u : pj.at("units")) {
      for (const auto& q : u.at("points"))
        if (!q.is_number_integer())
          throw InputError(pj_path.string(), "a unit's points: not indices");
      SweepPlan::Unit unit{u.at("points").get<std::vector<int>>(), u.at("seed").get<uint64_t>(),
                           u.at("shared").get<bool>()};
      if (unit.points.empty() ||
          std::find(plan.seeds.begin(), plan.seeds.end(), unit.seed) == plan.seeds.end())
        throw InputError(pj_path.string(), "a unit with no point or a seed not in the plan");
      for (int q : unit.points)
        if (q < 0 || q >= int(plan.points.size()))
          throw InputError(pj_path.string(), "a unit names point " + std::to_string(q) +
                                                 ", which the plan does not have");
      plan.units.push_back(unit);
    }
    if (pj.contains("objective")) {
      const auto& o = pj["objective"];
      if (!o.is_object() || o.contains("maximize") == o.contains("minimize") ||
          (o.contains("subject_to") && !o["subject_to"].is_object()))
        throw InputError(pj_path.string(), "objective: not one of maximize or minimize");
      if (o.contains("subject_to"))
        for (const auto& [k, b] : o["subject_to"].items())
          if (!b.is_object() || (!b.contains("min") && !b.contains("max")))
            throw InputError(pj_path.string(), "objective.subject_to." + k + ": no min or max");
      plan.maximize = o.contains("maximize");
      plan.objective_metric = o.at(plan.maximize ? "maximize" : "minimize");
      if (o.contains("subject_to"))
        for (const auto& [k, b] : o["subject_to"].items()) {
          SweepConstraint c{k, std::nullopt, std::nullopt};
          if (b.contains("min")) c.min = b["min"].get<double>();
          if (b.contains("max")) c.max = b["max"].get<double>();
          plan.constraints.push_back(c);
        }
    }
    if (pj.contains("curve"))
      plan.curve_x = pj["curve"].at("x"), plan.curve_y = pj["curve"].at("y");
  } catch (const nlohmann::json::exception& e) {
    throw InputError(pj_path.string(), std::string("corrupt plan: ") + e.what());
  }
  if (ReadRegularFile((fs::path(d) / kSweepMarker).string()) != MarkerText(plan))
    throw InputError(d, "its marker does not match its plan.json");
  return plan;
}

bool SameWork(const SweepPlan& a, const SweepPlan& b) {
  if (a.hash != b.hash || a.parameters != b.parameters || a.seeds != b.seeds ||
      a.points.size() != b.points.size() || a.units.size() != b.units.size())
    return false;
  for (size_t i = 0; i < a.points.size(); ++i)
    if (a.points[i].values != b.points[i].values || a.points[i].part != b.points[i].part)
      return false;
  for (size_t i = 0; i < a.units.size(); ++i)
    if (a.units[i].points != b.units[i].points || a.units[i].seed != b.units[i].seed ||
        a.units[i].shared != b.units[i].shared)
      return false;
  return true;
}

}  // namespace

int MergeSweeps(const std::vector<std::string>& dirs, const std::string& out) {
  if (dirs.empty()) throw InputError("merge", "name the sweep directories to merge");
  // The work from the first directory (its objective and curve too); the
  // others must hold the same points, seeds and units.
  const SweepPlan plan = PlanFromDir(dirs[0]);
  for (size_t i = 1; i < dirs.size(); ++i)
    if (!SameWork(PlanFromDir(dirs[i]), plan))
      throw InputError(
          dirs[i], "holds another sweep than " + dirs[0] + " (other points, seeds or input files)");
  // Every unit found and checked before anything is written; the output's
  // own units count too (merging into a directory of the same sweep).
  std::vector<std::string> dirs_and_out = dirs;
  std::error_code ec;
  if (fs::is_regular_file(fs::path(out) / kSweepMarker, ec) &&
      ReadRegularFile((fs::path(out) / kSweepMarker).string()) == MarkerText(plan))
    dirs_and_out.push_back(out);
  std::vector<std::string> texts(plan.units.size());
  for (size_t u = 0; u < plan.units.size(); ++u) {
    std::string first;  // the directory texts[u] came from
    for (const auto& d : dirs_and_out) {
      if (!ReadUnit(plan, d, u)) continue;
      const std::string t = ReadRegularFile((fs::path(d) / "units" / UnitName(u)).string());
      if (!texts[u].empty() && t != texts[u])
        throw InputError(d + "/units/" + UnitName(u),
                         "differs from the same unit in " + first +
                             "/units/ (one of the two was edited, or a run is not deterministic)");
      if (texts[u].empty()) first = d;
      texts[u] = t;
    }
    if (texts[u].empty())
      throw InputError(dirs[0], "unit " + std::to_string(u) + " of " +
                                    std::to_string(plan.units.size()) +
                                    " is in none of the directories: run its shard first");
  }
  int missing = 0;
  {
    std::vector<nlohmann::json> units;
    for (const auto& t : texts) units.push_back(nlohmann::json::parse(t));
    std::set<std::string> names;
    for (const auto& j : units)
      for (const auto& n : MetricNames(j)) names.insert(n);
    CheckMetricNames(plan, names);
  }
  OpenSweepDir(plan, out);
  const fs::path o(out);
  for (size_t u = 0; u < plan.units.size(); ++u)
    if (!fs::exists(o / "units" / UnitName(u), ec) ||
        ReadRegularFile((o / "units" / UnitName(u)).string()) != texts[u])
      WriteAtomic(o / "units" / UnitName(u), texts[u]);
  WriteAtomic(o / "plan.json", ReadRegularFile((fs::path(dirs[0]) / "plan.json").string()));
  WriteResults(plan, o, AllUnits(plan, o, &missing));
  return int(plan.units.size());
}

}  // namespace procamsim
