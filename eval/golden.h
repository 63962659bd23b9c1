// Golden metrics: per metric a value, a tolerance and which way is better.
//   {"scenario": "...", "metrics": {"m": {"value": 2.1, "tol_abs": 0.3, "better": "lower"}}}
// better: "lower" | "higher" | "either". A metric beyond tolerance in the
// better direction is "improved" (passes, but the golden should be updated);
// beyond it the other way, or "either", is "REGRESSED"; absent is "MISSING".
#pragma once

#include <map>
#include <string>
#include <vector>

namespace procamsim {

struct GoldenMetric {
  double value = 0;
  double tol_abs = 0;
  std::string better = "either";
};

struct Golden {
  std::string file;
  std::string scenario;
  std::map<std::string, GoldenMetric> metrics;
};

// Throws InputError on a missing or malformed file.
Golden LoadGolden(const std::string& path);

struct Verdict {
  std::string scenario, metric;
  double golden = 0, got = 0, tol = 0;
  bool present = true;
  std::string verdict;  // "ok", "improved", "REGRESSED", "MISSING"
  bool failed() const { return verdict == "REGRESSED" || verdict == "MISSING"; }
};

std::vector<Verdict> Compare(const Golden& golden, const std::map<std::string, double>& got);

// A fixed-width table: metric, golden, got, tolerance, verdict.
// &, <, > and " as entities (XML and HTML text and attributes).
std::string XmlEscape(const std::string& in);

std::string FormatVerdictTable(const std::vector<Verdict>& verdicts);

// JUnit XML, one testsuite per scenario, one testcase per metric.
// The root element's opening of every JUnit file regress writes (how it recognises its own files).
inline constexpr const char* kJunitHeader = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
inline constexpr const char* kJunitSignature = "<testsuites name=\"procamsim regress\"";
std::string JunitXml(const std::vector<Verdict>& verdicts,
                     const std::map<std::string, double>& seconds_by_scenario);

}  // namespace procamsim
