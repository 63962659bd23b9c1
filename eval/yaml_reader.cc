#include "eval/yaml_reader.h"

#include <charconv>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <yaml-cpp/eventhandler.h>

namespace procamsim {

int EditDistance(const std::string& a, const std::string& b) {
  std::vector<int> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = int(j);
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = int(i);
    for (size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string DidYouMean(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  int best_d = 1 << 30;
  for (const auto& c : candidates) {
    const int d = EditDistance(word, c);
    if (d < best_d) best_d = d, best = c;
  }
  const int allowed = std::max<int>(2, (int(word.size()) + 2) / 3);
  return best_d <= allowed ? best : "";
}

YamlMap::YamlMap(const YAML::Node& node, std::string file, std::string context)
    : node_(node),
      file_(std::move(file)),
      context_(std::move(context)),
      asked_(std::make_shared<std::set<std::string>>()) {}

std::string YamlAt(const std::string& path, const YAML::Mark& m) {
  return m.line < 0 ? path
                    : path + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
}

namespace {

// Every map key a name, none twice; a bounded number of nodes (aliases can
// make a small file a huge tree).
void CheckTree(const YAML::Node& n, const std::string& path, size_t* budget, int depth = 0) {
  if (*budget == 0)
    throw InputError(YamlAt(path, n.Mark()), "too many YAML nodes (more than 1000000; aliases?)");
  if (depth > 200)
    throw InputError(YamlAt(path, n.Mark()),
                     "nested more than 200 levels deep (a recursive alias?)");
  --*budget;
  if (n.IsSequence()) {
    for (const auto& e : n) CheckTree(e, path, budget, depth + 1);
  } else if (n.IsMap()) {
    std::map<std::string, YAML::Mark> seen;
    for (auto it = n.begin(); it != n.end(); ++it) {
      if (!it->first.IsScalar())
        throw InputError(YamlAt(path, it->first.Mark()),
                         "expected a key name, got a " +
                             std::string(it->first.IsMap()        ? "map"
                                         : it->first.IsSequence() ? "list"
                                                                  : "null") +
                             " (complex keys are not supported)");
      const std::string& key = it->first.Scalar();
      const auto [first, fresh] = seen.emplace(key, it->first.Mark());
      if (!fresh)
        throw InputError(YamlAt(path, it->first.Mark()),
                         "duplicate key '" + key + "' (first given at line " +
                             std::to_string(first->second.line + 1) + ")");
      CheckTree(it->second, path, budget, depth + 1);
    }
  }
}

// Where a document's root node starts, from yaml-cpp's parser events.
struct RootMark : YAML::EventHandler {
  YAML::Mark mark = YAML::Mark::null_mark();
  bool seen = false;
  void Node(const YAML::Mark& m) {
    if (!seen) seen = true, mark = m;
  }
  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& m, YAML::anchor_t) override { Node(m); }
  void OnAlias(const YAML::Mark& m, YAML::anchor_t) override { Node(m); }
  void OnScalar(const YAML::Mark& m, const std::string&, YAML::anchor_t,
                const std::string&) override {
    Node(m);
  }
  void OnSequenceStart(const YAML::Mark& m, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    Node(m);
  }
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark& m, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {
    Node(m);
  }
  void OnMapEnd() override {}
};

}  // namespace

YamlMap YamlMap::LoadFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path, "no such scenario file");
  constexpr uintmax_t kMaxBytes = 16u << 20;
  if (std::filesystem::file_size(path, ec) > kMaxBytes)
    throw InputError(path, "file is larger than 16 MiB: not a scenario");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot read");
  std::ostringstream text;
  text << in.rdbuf();
  // The first document, then the parser's events for at most one more:
  // YAML::LoadAll never returns on a document whose root is a ',' (yaml-cpp
  // 0.7 makes empty documents without consuming it until memory runs out).
  YAML::Node doc;
  try {
    doc = YAML::Load(text.str());
    if (!doc.IsMap()) throw InputError(path + ":1:1", "expected a YAML map at the top level");
    std::istringstream again(text.str());
    YAML::Parser parser(again);
    RootMark first, second;
    if (parser.HandleNextDocument(first) && parser.HandleNextDocument(second))
      throw InputError(YamlAt(path, second.mark),
                       "a second YAML document: a scenario file holds one ('---' starts another)");
  } catch (const YAML::ParserException& e) {
    throw InputError(YamlAt(path, e.mark), "YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw InputError(path, std::string("cannot read: ") + e.msg);
  }
  size_t budget = 1000000;
  CheckTree(doc, path, &budget);
  return YamlMap(doc, path, "");
}

std::string YamlMap::Where(const YAML::Mark& m) const {
  if (m.line < 0) return file_;
  return file_ + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
}

std::string YamlMap::WhereMap() const { return Where(node_.Mark()); }

std::string YamlMap::Where(const std::string& key) const {
  for (auto it = node_.begin(); it != node_.end(); ++it)
    if (it->first.as<std::string>() == key) return Where(it->second.Mark());
  return WhereMap();
}

std::string YamlMap::Describe(const std::string& key) const {
  return "'" + key + "'" + (context_.empty() ? "" : " in " + context_);
}

InputError YamlMap::Error(const std::string& key, const std::string& message) const {
  return InputError(Where(key), Describe(key) + ": " + message);
}

bool YamlMap::Has(const std::string& key) {
  asked_->insert(key);
  const YAML::Node& n = node_;  // const access: never inserts the key
  return bool(n[key]);
}

YAML::Node YamlMap::Required(const std::string& key) {
  asked_->insert(key);
  const YAML::Node& map = node_;
  const YAML::Node n = map[key];
  if (!n) throw InputError(WhereMap(), "missing required key " + Describe(key));
  if (n.IsNull()) throw Error(key, "has no value");
  return n;
}

double YamlMap::ToDouble(const std::string& key, const YAML::Node& n) const {
  double v;
  if (!n.IsScalar()) throw InputError(Where(n.Mark()), Describe(key) + ": expected a number");
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    throw InputError(Where(n.Mark()),
                     Describe(key) + ": expected a number, got '" + n.Scalar() + "'");
  }
  if (!std::isfinite(v))
    throw InputError(Where(n.Mark()),
                     Describe(key) + ": expected a finite number, got " + n.Scalar());
  return v;
}

double YamlMap::Double(const std::string& key) { return ToDouble(key, Required(key)); }

double YamlMap::Double(const std::string& key, double fallback) {
  return Has(key) ? Double(key) : fallback;
}

double YamlMap::DoubleIn(const std::string& key, double fallback, double lo, double hi,
                         bool open_lo, bool open_hi) {
  const double v = Double(key, fallback);
  const bool ok = (open_lo ? v > lo : v >= lo) && (open_hi ? v < hi : v <= hi);
  if (!ok) {
    std::ostringstream m;
    m << "expected a value in " << (open_lo ? "(" : "[") << lo << ", " << hi
      << (open_hi ? ")" : "]") << ", got ";
    // The value as given: the shortest digits that read back as it (200.0001
    // is not "200", -0.1 is not -0.10000000000000001).
    char digits[32];
    const auto r = std::to_chars(digits, digits + sizeof digits, v);
    m << std::string(digits, r.ptr);
    throw Error(key, m.str());
  }
  return v;
}

int64_t YamlMap::Int(const std::string& key) {
  const YAML::Node n = Required(key);
  try {
    if (!n.IsScalar()) throw YAML::Exception(n.Mark(), "");
    return n.as<int64_t>();
  } catch (const YAML::Exception&) {
    throw Error(
        key, "expected an integer" + (n.IsScalar() ? ", got '" + n.Scalar() + "'" : std::string()));
  }
}

int64_t YamlMap::Int(const std::string& key, int64_t fallback) {
  return Has(key) ? Int(key) : fallback;
}

int64_t YamlMap::IntIn(const std::string& key, int64_t fallback, int64_t lo, int64_t hi) {
  const int64_t v = Int(key, fallback);
  if (v < lo || v > hi)
    throw Error(key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                         "], got " + std::to_string(v));
  return v;
}

bool YamlMap::Bool(const std::string& key, bool fallback) {
  if (!Has(key)) return fallback;
  const YAML::Node n = Required(key);
  // YAML 1.2's booleans only: yaml-cpp would also take YAML 1.1's y, yes,
  // on, off..., which read as a typo's guess rather than what was meant.
  if (n.IsScalar()) {
    const std::string& v = n.Scalar();
    if (v == "true" || v == "True" || v == "TRUE") return true;
    if (v == "false" || v == "False" || v == "FALSE") return false;
    throw Error(key, "expected true or false, got '" + v + "'");
  }
  throw Error(key, "expected true or false");
}

std::string YamlMap::String(const std::string& key) {
  const YAML::Node n = Required(key);
  if (!n.IsScalar()) throw Error(key, "expected a string");
  return n.Scalar();
}

std::string YamlMap::String(const std::string& key, const std::string& fallback) {
  return Has(key) ? String(key) : fallback;
}

std::string YamlMap::Choice(const std::string& key, const std::string& fallback,
                            const std::vector<std::string>& choices) {
  const std::string v =
      fallback.empty() ? String(key) : String(key, fallback);  // no fallback: required
  if (std::find(choices.begin(), choices.end(), v) != choices.end()) return v;
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
  const std::string hint = DidYouMean(v, choices);
  throw Error(key, "unknown value '" + v + "' (expected one of: " + list + ")" +
                       (hint.empty() ? "" : "; did you mean '" + hint + "'?"));
}

std::vector<double> YamlMap::Doubles(const std::string& key, size_t min_count) {
  const YAML::Node n = Required(key);
  if (!n.IsSequence()) throw Error(key, "expected a list of numbers");
  if (n.size() < min_count)
    throw Error(key, min_count == 1
                         ? std::string("expected a non-empty list of numbers")
                         : "expected at least " + std::to_string(min_count) + " numbers");
  std::vector<double> out;
  for (const auto& e : n) out.push_back(ToDouble(key, e));
  return out;
}

std::vector<std::string> YamlMap::Strings(const std::string& key, size_t min_count) {
  const YAML::Node n = Required(key);
  if (!n.IsSequence()) throw Error(key, "expected a list of names");
  if (n.size() < min_count)
    throw Error(key, min_count == 1 ? std::string("expected a non-empty list of names")
                                    : "expected at least " + std::to_string(min_count) + " names");
  std::vector<std::string> out;
  for (const auto& e : n) {
    if (!e.IsScalar()) throw InputError(Where(e.Mark()), Describe(key) + ": expected a name");
    out.push_back(e.Scalar());
  }
  return out;
}

Eigen::Vector3d YamlMap::Vec3(const std::string& key) {
  const YAML::Node n = Required(key);
  if (!n.IsSequence() || n.size() != 3) throw Error(key, "expected a list of 3 numbers [x, y, z]");
  return {ToDouble(key, n[0]), ToDouble(key, n[1]), ToDouble(key, n[2])};
}

Eigen::Vector3d YamlMap::Vec3(const std::string& key, const Eigen::Vector3d& fallback) {
  return Has(key) ? Vec3(key) : fallback;
}

YamlMap YamlMap::Map(const std::string& key) {
  const YAML::Node n = Required(key);
  if (!n.IsMap()) throw Error(key, "expected a map of keys");
  return YamlMap(n, file_, context_.empty() ? key : context_ + "." + key);
}

std::optional<YamlMap> YamlMap::OptionalMap(const std::string& key) {
  if (!Has(key)) return std::nullopt;
  return Map(key);
}

std::optional<YamlMap> YamlMap::OptionalMapIfMap(const std::string& key) {
  if (!Has(key)) return std::nullopt;
  const YAML::Node& map = node_;
  if (!map[key].IsMap()) return std::nullopt;
  return Map(key);
}

std::vector<YamlMap> YamlMap::MapList(const std::string& key) {
  const YAML::Node n = Required(key);
  if (!n.IsSequence()) throw Error(key, "expected a list of maps");
  std::vector<YamlMap> out;
  const std::string base = context_.empty() ? key : context_ + "." + key;
  for (size_t i = 0; i < n.size(); ++i) {
    if (!n[i].IsMap())
      throw InputError(Where(n[i].Mark()),
                       base + "[" + std::to_string(i) + "]: expected a map of keys");
    out.emplace_back(n[i], file_, base + "[" + std::to_string(i) + "]");
  }
  return out;
}

std::vector<YamlItem> YamlMap::NamesOrMaps(const std::string& key) {
  const YAML::Node n = Required(key);
  if (!n.IsSequence() || n.size() == 0)
    throw Error(key, "expected a non-empty list of names or maps");
  std::vector<YamlItem> out;
  const std::string base = context_.empty() ? key : context_ + "." + key;
  for (size_t i = 0; i < n.size(); ++i) {
    YamlItem item;
    item.where = Where(n[i].Mark());
    item.context = base + "[" + std::to_string(i) + "]";
    if (n[i].IsScalar())
      item.name = n[i].Scalar();
    else if (n[i].IsMap())
      item.map.emplace(n[i], file_, item.context);
    else
      throw InputError(item.where, item.context + ": expected a name or a map");
    out.push_back(std::move(item));
  }
  return out;
}

std::vector<std::string> YamlMap::Keys() const {
  std::vector<std::string> keys;
  for (auto it = node_.begin(); it != node_.end(); ++it) keys.push_back(it->first.Scalar());
  return keys;
}

void YamlMap::ReportUnused() const {
  const std::vector<std::string> known(asked_->begin(), asked_->end());
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    if (asked_->count(key)) continue;
    const std::string hint = DidYouMean(key, known);
    std::string list;
    for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
    throw InputError(Where(it->first.Mark()), "unknown key " + Describe(key) +
                                                  (!hint.empty() ? " (did you mean '" + hint + "'?)"
                                                   : known.empty()      ? ""
                                                   : known.size() <= 16 ? " (known: " + list + ")"
                                                                        : ""));
  }
}

}  // namespace procamsim
