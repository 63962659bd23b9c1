#include "eval/golden.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "eval/input_error.h"
#include "eval/output.h"

namespace procamsim {

Golden LoadGolden(const std::string& path) {
  // Bounded in size and nesting before it is parsed.
  const std::string text = ReadRegularFile(path, uintmax_t(16) << 20);
  CheckJsonNesting(text, path);
  nlohmann::json j;
  // A key given twice in one object would silently keep the last value (a gate
  // that passes on the wrong number): refused.
  std::vector<std::set<std::string>> keys;
  std::string duplicate;
  auto check = [&](int depth, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    if (event == nlohmann::json::parse_event_t::object_start)
      keys.resize(size_t(depth) + 1), keys[depth].clear();
    if (event == nlohmann::json::parse_event_t::key && depth > 0 &&
        !keys[depth - 1].insert(parsed.get<std::string>()).second && duplicate.empty())
      duplicate = parsed.get<std::string>();
    return true;
  };
  try {
    j = nlohmann::json::parse(text, check);
  } catch (const nlohmann::json::exception&
               e) {  // parse_error, and out_of_range for numbers beyond double (1e400)
    throw InputError(path, std::string("not valid JSON: ") + e.what());
  }
  if (!duplicate.empty()) throw InputError(path, "duplicate key '" + duplicate + "' in one object");
  Golden g;
  g.file = path;
  if (!j.is_object() || !j.contains("scenario") || !j["scenario"].is_string() ||
      !j.contains("metrics") || !j["metrics"].is_object())
    throw InputError(path, "expected {\"scenario\": name, \"metrics\": {...}}");
  g.scenario = j["scenario"];
  for (const auto& [name, m] : j["metrics"].items()) {
    if (!m.is_object() || !m.contains("value") || !m["value"].is_number() ||
        !m.contains("tol_abs") || !m["tol_abs"].is_number())
      throw InputError(path,
                       "metric '" + name +
                           "': expected {\"value\": number, \"tol_abs\": number, \"better\": ...}");
    for (const auto& [k, _] : m.items())
      if (k != "value" && k != "tol_abs" && k != "better" && k != "note")
        throw InputError(path, "metric '" + name + "': unknown key '" + k + "'");
    GoldenMetric gm;
    gm.value = m["value"];
    gm.tol_abs = m["tol_abs"];
    if (!(gm.tol_abs >= 0)) throw InputError(path, "metric '" + name + "': tol_abs must be >= 0");
    if (m.contains("better")) {
      if (!m["better"].is_string())
        throw InputError(path, "metric '" + name + "': better must be a string");
      gm.better = m["better"];
      if (gm.better != "lower" && gm.better != "higher" && gm.better != "either")
        throw InputError(path, "metric '" + name + "': better must be lower, higher or either");
    }
    g.metrics[name] = gm;
  }
  if (g.metrics.empty()) throw InputError(path, "no metrics: a golden must check at least one");
  return g;
}

std::vector<Verdict> Compare(const Golden& golden, const std::map<std::string, double>& got) {
  std::vector<Verdict> out;
  for (const auto& [name, gm] : golden.metrics) {
    Verdict v;
    v.scenario = golden.scenario;
    v.metric = name;
    v.golden = gm.value;
    v.tol = gm.tol_abs;
    auto it = got.find(name);
    if (it == got.end() || !std::isfinite(it->second)) {
      v.present = false;
      v.got = NAN;
      v.verdict = "MISSING";
    } else {
      v.got = it->second;
      const double diff = v.got - v.golden;
      if (std::abs(diff) <= gm.tol_abs)
        v.verdict = "ok";
      else if ((gm.better == "lower" && diff < 0) || (gm.better == "higher" && diff > 0))
        v.verdict = "improved";
      else
        v.verdict = "REGRESSED";
    }
    out.push_back(v);
  }
  return out;
}

std::string FormatVerdictTable(const std::vector<Verdict>& verdicts) {
  size_t w = 6;
  for (const auto& v : verdicts) w = std::max(w, v.scenario.size() + 1 + v.metric.size());
  std::ostringstream s;
  char line[512];
  std::snprintf(line, sizeof line, "%-*s %12s %12s %10s  %s\n", int(w), "metric", "golden", "got",
                "tolerance", "verdict");
  s << line;
  for (const auto& v : verdicts) {
    const std::string name = v.scenario + "/" + v.metric;
    if (v.present)
      std::snprintf(line, sizeof line, "%-*s %12.6g %12.6g %10.4g  %s\n", int(w), name.c_str(),
                    v.golden, v.got, v.tol, v.verdict.c_str());
    else
      std::snprintf(line, sizeof line, "%-*s %12.6g %12s %10.4g  %s\n", int(w), name.c_str(),
                    v.golden, "-", v.tol, v.verdict.c_str());
    s << line;
  }
  return s.str();
}

std::string XmlEscape(const std::string& in) {
  std::string out;
  for (char c : in) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string JunitXml(const std::vector<Verdict>& verdicts,
                     const std::map<std::string, double>& seconds) {
  std::map<std::string, std::vector<const Verdict*>> by;
  for (const auto& v : verdicts) by[v.scenario].push_back(&v);
  int total = 0, failures = 0;
  for (const auto& v : verdicts) total++, failures += v.failed();
  std::ostringstream s;
  s << kJunitHeader;
  s << kJunitSignature << " tests=\"" << total << "\" failures=\"" << failures << "\">\n";
  for (const auto& [scenario, vs] : by) {
    int f = 0;
    for (auto* v : vs) f += v->failed();
    const auto t = seconds.find(scenario);
    s << "  <testsuite name=\"" << XmlEscape(scenario) << "\" tests=\"" << vs.size()
      << "\" failures=\"" << f << "\" time=\"" << (t == seconds.end() ? 0.0 : t->second) << "\">\n";
    for (auto* v : vs) {
      s << "    <testcase classname=\"" << XmlEscape(scenario) << "\" name=\""
        << XmlEscape(v->metric) << "\"";
      if (!v->failed()) {
        s << "/>\n";
        continue;
      }
      char msg[256];
      std::snprintf(msg, sizeof msg, "%s: golden %.6g, got %.6g, tolerance %.4g",
                    v->verdict.c_str(), v->golden, v->got, v->tol);
      s << ">\n      <failure message=\"" << XmlEscape(msg) << "\"/>\n    </testcase>\n";
    }
    s << "  </testsuite>\n";
  }
  s << "</testsuites>\n";
  return s.str();
}

}  // namespace procamsim
