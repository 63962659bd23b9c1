#include "eval/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <cstring>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "eval/golden.h"
#include "eval/input_error.h"
#include "eval/output.h"
#include "eval/quiet.h"
#include "eval/sweep.h"

namespace procamsim {

namespace fs = std::filesystem;

const std::vector<PaperFigure>& PaperFigures() {
  static const std::vector<PaperFigure> rows = {
      {"depth_accuracy_kinect_v1", "Kinect error at the ground plane, camera 0.7-1.2 m above it",
       "< 5 mm", "worst_mean_abs_error_mm", "tabletop AR, section IV"},
      {"depth_accuracy_kinect_v1", "Kinect axial noise at 1 m", "1.88 mm", "noise_std_mm_at_1m",
       "Nguyen et al. 2012 (the model implemented)"},
      {"depth_accuracy_kinect_v1", "Kinect axial noise at 2 m", "6.06 mm", "noise_std_mm_at_2m",
       "Nguyen et al. 2012 (the model implemented)"},
      {"depth_accuracy_kinect_v1", "Kinect axial noise at 3 m", "14.04 mm", "noise_std_mm_at_3m",
       "Nguyen et al. 2012 (the model implemented)"},
      {"tabletop_heightmap", "Height above the registered marker at the ground plane", "< 5 mm",
       "worst_ground_error_mm_mean", "tabletop AR, sections III-B, III-C, IV"},
      {"aruco_homography_indoor", "Four-marker ArUco homography, 48 points: RMS", "0.32 px",
       "grid48_rms_px", "ECE 445, sections 2.4.1 and 3.2"},
      {"aruco_homography_indoor", "Four-marker ArUco homography, 48 points: max", "0.87 px",
       "grid48_max_px", "ECE 445, sections 2.4.1 and 3.2"},
      {"aruco_ambient", "ArUco detection in direct sunlight", "~70%", "detect_rate_direct_sun",
       "ECE 445, section 5.2"},
      {"calib_procam_board", "Projector-camera calibration reprojection RMS, camera",
       "0.12-0.35 px (real rigs)", "camera_reproj_rms_px", "Moreno & Taubin 2012; Huang et al."},
      {"calib_procam_board", "Projector-camera calibration reprojection RMS, projector",
       "0.64-1.59 px (real rigs)", "projector_reproj_rms_px", "Moreno & Taubin 2012; Huang et al."},
      {"calib_procam_graycode", "Gray-code calibration reprojection RMS, camera",
       "0.12-0.35 px (real rigs)", "camera_reproj_rms_px", "Moreno & Taubin 2012"},
      {"calib_procam_graycode", "Gray-code calibration reprojection RMS, projector",
       "0.64-1.59 px (real rigs)", "projector_reproj_rms_px", "Moreno & Taubin 2012"},
      {"calib_dlt_disks", "About 30 disks give reasonable precision (true RMS, 30 points)",
       "qualitative", "true_rms_px_n30", "POI, section 3.4"},
      {"poi_click_paper", "POI virtual buttons (Tf 150, T1..T2 5..20 mm): click TPR",
       "works (no rate given)", "click_tpr", "POI, section 3.5"},
      {"poi_click_paper", "POI virtual buttons: click TNR", "works (no rate given)", "click_tnr",
       "POI, section 3.5"},
      {"poi_click_child", "Children need Tf 70-100: click TPR at Tf 85", "qualitative",
       "click_tpr_tf85", "POI, section 3.5"},
      {"pinch_click_paper", "Pinch click, 50 pinches: TPR", "94%", "pinch_tpr",
       "ECE 445, section 3.2"},
      {"pinch_click_paper", "Pinch click, 50 hovers: TNR", "92%", "hover_tnr",
       "ECE 445, section 3.2"},
      {"cursor_jitter", "Cursor jitter, x, raw", "4.7 px", "jitter_std_px_x_raw",
       "ECE 445, section 3.2"},
      {"cursor_jitter", "Cursor jitter, x, after the EMA", "1.1 px", "jitter_std_px_x_ema",
       "ECE 445, section 3.2"},
      {"pinch_latency", "Pinch to visible response, filmed at 120 fps: mean", "72 ms (± 18)",
       "latency_ms_mean", "ECE 445, section 3.2"},
      {"pinch_latency", "Pinch to visible response, filmed at 120 fps: max", "105 ms",
       "latency_ms_max", "ECE 445, section 3.2"},
      {"poi_latency", "Touch to visible response, filmed as ECE 445 filmed pinches: mean",
       "72 ms (± 18; their rig)", "observed_latency_ms_mean", "ECE 445, section 3.2"},
      {"tabletop_highlight", "Tabletop objects found and highlighted: detection rate",
       "qualitative", "detection_rate", "projection-mapping UI, sections 2.2-2.3"},
      {"tabletop_highlight", "Tabletop objects highlighted: IoU in the projector image",
       "qualitative", "highlight_iou_mean", "projection-mapping UI, sections 2.2-2.3"},
      {"tabletop_fingertips", "Coloured fingertip markers and pinch: pinch TPR", "qualitative",
       "pinch_tpr", "tabletop AR, section VI (ARBlocks)"},
  };
  return rows;
}

namespace {

constexpr uintmax_t kMaxTextBytes = 64u << 20;
constexpr uintmax_t kMaxImageBytes = 64u << 20;
constexpr int kMaxFramesPerKind = 3;

std::string ReadText(const fs::path& p) { return ReadRegularFile(p.string(), kMaxTextBytes); }

// JSON text, its nesting bounded before it is parsed (CheckJsonNesting).
nlohmann::json ParseJson(const std::string& text, const fs::path& p) {
  CheckJsonNesting(text, p.string());
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(p.string(), std::string("not valid JSON: ") + e.what());
  }
}

nlohmann::json ReadJson(const fs::path& p) { return ParseJson(ReadText(p), p); }

// Numbered files in their numbers' order (truth_10000 after truth_9999).
bool NumberLess(const std::string& a, const std::string& b) {
  return a.size() != b.size() ? a.size() < b.size() : a < b;
}

// Rows of a CSV file with a header (quoted fields as procamsim writes them).
// At most `max_rows` lines (procamsim's CSVs have at most ~10000): a row
// object per line costs ~75x the file's bytes.
std::vector<std::vector<std::string>> ReadCsv(const fs::path& p, size_t max_rows = 20000) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(ReadText(p));
  std::string line;
  while (std::getline(in, line)) {
    if (rows.size() >= max_rows)
      throw InputError(p.string(), "more than " + std::to_string(max_rows) +
                                       " lines: not a file procamsim writes");
    if (!line.empty() && line.back() == '\r') line.pop_back();  // CRLF
    std::vector<std::string> row;
    std::string f;
    bool quoted = false;
    for (size_t i = 0; i < line.size(); ++i) {
      const char c = line[i];
      if (quoted) {
        if (c == '"' && i + 1 < line.size() && line[i + 1] == '"')
          f += '"', ++i;
        else if (c == '"')
          quoted = false;
        else
          f += c;
      } else if (c == '"') {
        quoted = true;
      } else if (c == ',') {
        row.push_back(f), f.clear();
      } else {
        f += c;
      }
    }
    row.push_back(f);
    rows.push_back(row);
  }
  return rows;
}

std::string Esc(const std::string& s) { return XmlEscape(s); }

std::string Num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

bool ToDouble(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end && *end == '\0' && std::isfinite(*v);
}

// Base64 of bytes, for images inline (data: URIs). Written by hand: none of
// procamsim's dependencies offers a public encoder.
std::string Base64(const std::vector<uchar>& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string o;
  o.reserve((in.size() + 2) / 3 * 4);
  for (size_t i = 0; i < in.size(); i += 3) {
    const uint32_t n = (uint32_t(in[i]) << 16) |
                       (i + 1 < in.size() ? uint32_t(in[i + 1]) << 8 : 0) |
                       (i + 2 < in.size() ? uint32_t(in[i + 2]) : 0);
    o += t[(n >> 18) & 63], o += t[(n >> 12) & 63];
    o += i + 1 < in.size() ? t[(n >> 6) & 63] : '=';
    o += i + 2 < in.size() ? t[n & 63] : '=';
  }
  return o;
}

// A line or scatter plot as inline SVG. Written by hand: no dependency here
// draws SVG (the report must open with no network and no script).
struct Series {
  std::string name;
  std::vector<std::pair<double, double>> xy;
  bool line = true;
};

// At most `bytes` bytes of `s`, not cut inside a UTF-8 sequence.
std::string Utf8Prefix(const std::string& s, size_t bytes) {
  if (s.size() <= bytes) return s;
  size_t n = bytes;
  while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;
  return s.substr(0, n);
}

double NiceStep(double span) {
  if (!(span > 0) || !std::isfinite(span)) return 1;
  const double raw = span / 5;
  const double mag = std::pow(10, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (raw <= m * mag) return m * mag;
  return 10 * mag;
}

// `unit_range`: the values are shares (rates, fractions): the axis stays in [0, 1].
std::string Plot(const std::string& title, const std::string& xlabel, const std::string& ylabel,
                 std::vector<Series> series, const std::vector<std::string>& notes = {},
                 bool y_unit_range = false, bool x_unit_range = false) {
  static const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                                  "#ff7f0e", "#8c564b", "#e377c2", "#17becf"};
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (auto& s : series) {
    s.xy.erase(std::remove_if(s.xy.begin(), s.xy.end(),
                              [](const auto& p) {
                                return !std::isfinite(p.first) || !std::isfinite(p.second) ||
                                       std::abs(p.first) > 1e15 || std::abs(p.second) > 1e15;
                              }),
               s.xy.end());
    for (const auto& [x, y] : s.xy)
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  }
  if (!(x0 <= x1) || !(y0 <= y1)) return "";  // nothing finite to draw
  // A range with room around the marks (5% a side), nice steps, at most ~8 ticks.
  auto range = [](double* lo, double* hi, bool unit) {
    const double span = *hi - *lo;
    const double pad = span > 1e-12 * std::max(1.0, std::abs(*hi))
                           ? 0.05 * span
                           : std::max(0.05, 0.05 * std::abs(*hi));
    *lo -= pad, *hi += pad;
    if (unit) *lo = std::max(*lo, 0.0), *hi = std::min(*hi, 1.0);
    const double step = NiceStep(*hi - *lo);
    *lo = std::floor(*lo / step) * step, *hi = std::ceil(*hi / step) * step;
    if (unit) *lo = std::max(*lo, 0.0), *hi = std::min(*hi, 1.0);
    return step;
  };
  const double xs = range(&x0, &x1, x_unit_range), ys = range(&y0, &y1, y_unit_range);
  // Marks outside a clamped axis (a share below 0 or above 1) are left out:
  // every mark is inside the frame.
  for (auto& s : series)
    s.xy.erase(std::remove_if(s.xy.begin(), s.xy.end(),
                              [&](const auto& p) {
                                return p.first < x0 || p.first > x1 || p.second < y0 ||
                                       p.second > y1;
                              }),
               s.xy.end());
  const int nx = int(std::lround((x1 - x0) / xs)), ny = int(std::lround((y1 - y0) / ys));
  if (!(xs > 0) || !(ys > 0) || nx < 1 || ny < 1 || nx > 20 || ny > 20) return "";
  // A tick's label: its value rounded to the step (no -5.55e-17 for 0).
  auto tick = [](double v, double step) { return Num(std::round(v / step) * step + 0.0); };
  const double W = 600, H = 340, L = 70, R = 170, T = 30, B = 50;
  auto px = [&](double x) { return L + (x - x0) / (x1 - x0) * (W - L - R); };
  auto py = [&](double y) { return H - B - (y - y0) / (y1 - y0) * (H - T - B); };
  std::ostringstream o;
  o << "<figure><svg class=\"plot\" xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W
    << "\" height=\"" << H << "\" viewBox=\"0 0 " << W << " " << H << "\">";
  o << "<text x=\"" << L << "\" y=\"18\" font-size=\"14\" font-weight=\"bold\">" << Esc(title)
    << "</text>";
  o << "<rect x=\"" << L << "\" y=\"" << T << "\" width=\"" << W - L - R << "\" height=\""
    << H - T - B << "\" fill=\"none\" stroke=\"#444\"/>";
  for (int i = 0; i <= nx; ++i) {
    const double x = x0 + i * xs;
    o << "<line x1=\"" << px(x) << "\" x2=\"" << px(x) << "\" y1=\"" << H - B << "\" y2=\""
      << H - B + 5 << "\" stroke=\"#444\"/><text x=\"" << px(x) << "\" y=\"" << H - B + 18
      << "\" font-size=\"11\" text-anchor=\"middle\">" << tick(x, xs) << "</text>";
  }
  for (int i = 0; i <= ny; ++i) {
    const double y = y0 + i * ys;
    o << "<line x1=\"" << L - 5 << "\" x2=\"" << W - R << "\" y1=\"" << py(y) << "\" y2=\"" << py(y)
      << "\" stroke=\"#ddd\"/><text x=\"" << L - 8 << "\" y=\"" << py(y) + 4
      << "\" font-size=\"11\" text-anchor=\"end\">" << tick(y, ys) << "</text>";
  }
  o << "<text x=\"" << (L + W - R) / 2 << "\" y=\"" << H - 10
    << "\" font-size=\"12\" text-anchor=\"middle\">" << Esc(xlabel) << "</text>";
  o << "<text x=\"14\" y=\"" << (T + H - B) / 2 << "\" font-size=\"12\" text-anchor=\"middle\" "
    << "transform=\"rotate(-90 14 " << (T + H - B) / 2 << ")\">" << Esc(ylabel) << "</text>";
  for (size_t i = 0; i < series.size(); ++i) {
    const auto& s = series[i];
    const char* c = colours[i % 8];
    if (s.line && s.xy.size() > 1) {
      o << "<polyline class=\"series\" fill=\"none\" stroke=\"" << c
        << "\" stroke-width=\"1.8\" points=\"";
      for (const auto& [x, y] : s.xy) o << px(x) << "," << py(y) << " ";
      o << "\"/>";
    }
    if (!s.line || s.xy.size() <= 40)
      for (const auto& [x, y] : s.xy)
        o << "<circle class=\"point\" cx=\"" << px(x) << "\" cy=\"" << py(y) << "\" r=\"3\" fill=\""
          << c << "\"/>";
    o << "<rect x=\"" << W - R + 12 << "\" y=\"" << T + 4 + 18 * i
      << "\" width=\"12\" height=\"12\" fill=\"" << c << "\"/><text x=\"" << W - R + 30 << "\" y=\""
      << T + 14 + 18 * i << "\" font-size=\"11\">" << Esc(Utf8Prefix(s.name, 24)) << "</text>";
  }
  o << "</svg>";
  for (const auto& n : notes) o << "<figcaption>" << Esc(n) << "</figcaption>";
  o << "</figure>\n";
  return o.str();
}

std::string Table(const std::vector<std::string>& header,
                  const std::vector<std::vector<std::string>>& rows, const std::string& cls = "") {
  std::ostringstream o;
  o << "<div class=\"scroll\"><table" << (cls.empty() ? "" : " class=\"" + cls + "\"") << "><tr>";
  for (const auto& h : header) o << "<th>" << Esc(h) << "</th>";
  o << "</tr>\n";
  for (const auto& r : rows) {
    o << "<tr>";
    for (const auto& c : r) o << "<td>" << Esc(c) << "</td>";
    o << "</tr>\n";
  }
  o << "</table></div>\n";
  return o.str();
}

// Plots from a run's metric names: calibration error vs points
// (true_rms_px_n<N>) and anything measured at a distance, height, angle or
// light level (<name>_at_<v>[p<frac>]<unit>).
// What a metric measures, from its name: a share (0..1), mm, px or other.
std::string Quantity(const std::string& name) {
  for (const char* share : {"rate", "fraction", "tpr", "tnr", "share"})
    if (name.find(share) != std::string::npos) return "share";
  if (name.find("_mm") != std::string::npos) return "mm";
  if (name.find("_px") != std::string::npos) return "px";
  if (name.find("_deg") != std::string::npos) return "deg";
  return "value";
}

std::vector<std::string> MetricPlots(const std::map<std::string, double>& m) {
  std::vector<std::string> plots;
  static const std::regex n_points(R"(^(.*)_n(\d+)$)");
  static const std::regex at(R"(^(.*)_at_(\d+)(?:p(\d+))?(m|mm|deg|lx)(?:_(.*))?$)");
  std::map<std::string, Series> by_points;
  std::map<std::string, std::map<std::string, Series>> by_unit;  // unit -> series
  for (const auto& [k, v] : m) {
    std::smatch s;
    double x = 0;
    if (k.size() > 200) continue;
    if (std::regex_match(k, s, n_points) && s[1].str().find("rms") != std::string::npos &&
        ToDouble(s[2], &x)) {
      auto& ser = by_points[s[1]];
      ser.name = s[1];
      ser.xy.push_back({x, v});
    } else if (std::regex_match(k, s, at) &&
               ToDouble(s[2].str() + (s[3].matched ? "." + s[3].str() : ""), &x)) {
      const std::string name = s[1].str() + (s[5].matched ? " (" + s[5].str() + ")" : "");
      // One plot per axis unit and measured quantity (no mm beside a fraction).
      auto& ser = by_unit[s[4].str() + "|" + Quantity(s[1].str())][name];
      ser.name = name;
      ser.xy.push_back({x, v});
    }
  }
  std::vector<Series> pts;
  for (auto& [k, s] : by_points)
    if (s.xy.size() > 1) std::sort(s.xy.begin(), s.xy.end()), pts.push_back(s);
  if (!pts.empty()) {
    const std::string p =
        Plot("Calibration error against the number of points", "points", "px", pts);
    if (!p.empty()) plots.push_back(p);
  }
  static const std::map<std::string, std::string> unit_names = {{"m", "distance (m)"},
                                                                {"mm", "height (mm)"},
                                                                {"deg", "angle (deg)"},
                                                                {"lx", "illuminance (lx)"}};
  for (auto& [key, group] : by_unit) {
    const std::string unit = key.substr(0, key.find('|')), what = key.substr(key.find('|') + 1);
    std::vector<Series> ss;
    for (auto& [k, s] : group)
      if (s.xy.size() > 1) std::sort(s.xy.begin(), s.xy.end()), ss.push_back(s);
    if (ss.size() > 8) ss.resize(8);
    if (ss.empty()) continue;
    const std::string p = Plot(
        (what == "share" ? "Shares" : "Metrics in " + what) + " against " + unit_names.at(unit),
        unit_names.at(unit), what, ss, {}, what == "share");
    if (!p.empty()) plots.push_back(p);
  }
  return plots;
}

// The curves a poi_click run writes beside its metrics.
std::vector<std::string> CurvePlots(const fs::path& dir) {
  std::vector<std::string> plots;
  std::error_code ec;
  if (fs::is_regular_file(dir / "latency_survival.csv", ec)) {
    std::map<std::string, Series> by;
    const auto rows = ReadCsv(dir / "latency_survival.csv");
    for (size_t i = 1; i < rows.size(); ++i) {
      double x, y;
      if (rows[i].size() == 3 && ToDouble(rows[i][1], &x) && ToDouble(rows[i][2], &y))
        by[rows[i][0]].name = rows[i][0], by[rows[i][0]].xy.push_back({x, y});
    }
    std::vector<Series> ss;
    for (auto& [k, s] : by) ss.push_back(s);
    if (!ss.empty())
      plots.push_back(Plot("Touches not yet clicked against the time since contact",
                           "ms since contact", "share not clicked", ss,
                           {"latency_survival.csv: the latency distribution of every touch trial"},
                           true));
    // The histogram: the share of all touches first clicked in each bin (the
    // survival's drop over it), drawn as steps between the first and last
    // bins that hold a click.
    std::vector<Series> hs;
    double lo = INFINITY, hi = -INFINITY;
    for (auto& s : ss) {
      std::sort(s.xy.begin(), s.xy.end());
      Series h{s.name, {}, true};
      for (size_t i = 1; i < s.xy.size(); ++i) {
        const double drop = s.xy[i - 1].second - s.xy[i].second;
        if (!(s.xy[i].first > s.xy[i - 1].first)) continue;
        h.xy.push_back({s.xy[i - 1].first, drop});
        h.xy.push_back({s.xy[i].first, drop});
        if (drop > 0) lo = std::min(lo, s.xy[i - 1].first), hi = std::max(hi, s.xy[i].first);
      }
      hs.push_back(h);
    }
    if (lo < hi) {
      for (auto& h : hs)
        h.xy.erase(std::remove_if(h.xy.begin(), h.xy.end(),
                                  [&](const auto& p) { return p.first < lo || p.first > hi; }),
                   h.xy.end());
      const double bin = ss[0].xy.size() > 1 ? ss[0].xy[1].first - ss[0].xy[0].first : 0;
      plots.push_back(
          Plot("Latency histogram: touches first clicked in each " + Num(bin) + " ms since contact",
               "ms since contact", "share of touches", hs,
               {"latency_survival.csv: the drop of the share not clicked over each bin; "
                "touches never clicked are not in it"},
               true));
    }
  }
  if (fs::is_regular_file(dir / "click_by_height.csv", ec)) {
    std::map<std::string, Series> by;
    const auto rows = ReadCsv(dir / "click_by_height.csv");
    for (size_t i = 1; i < rows.size(); ++i) {
      double a, b, r;
      if (rows[i].size() == 6 && ToDouble(rows[i][1], &a) && ToDouble(rows[i][2], &b) &&
          ToDouble(rows[i][5], &r))
        by[rows[i][0]].name = rows[i][0], by[rows[i][0]].xy.push_back({(a + b) / 2, r});
    }
    std::vector<Series> ss;
    for (auto& [k, s] : by) ss.push_back(s);
    if (!ss.empty())
      plots.push_back(Plot("Click rate against the fingertip's lowest height", "lowest height (mm)",
                           "click rate", ss, {"click_by_height.csv: 1 mm bins over every pass"},
                           true));
  }
  return plots;
}

std::string ImageTag(const cv::Mat& img, const std::string& caption) {
  cv::Mat shown = img;
  if (shown.cols > 480)
    cv::resize(img, shown, {480, int(std::lround(480.0 * img.rows / img.cols))}, 0, 0,
               cv::INTER_AREA);
  std::vector<uchar> png;
  cv::imencode(".png", shown, png);
  return "<figure class=\"frame\"><img alt=\"" + Esc(caption) + "\" src=\"data:image/png;base64," +
         Base64(png) + "\"/><figcaption>" + Esc(caption) + "</figcaption></figure>\n";
}

// A 16-bit depth image in millimetres, colourized between its 1st and 99th
// percentiles of valid depth (invalid pixels black).
cv::Mat Colourize(const cv::Mat& depth) {
  std::vector<uint16_t> v;
  for (int r = 0; r < depth.rows; ++r)
    for (int c = 0; c < depth.cols; ++c)
      if (const uint16_t d = depth.at<uint16_t>(r, c)) v.push_back(d);
  cv::Mat out(depth.size(), CV_8UC3, cv::Scalar(0, 0, 0));
  if (v.empty()) return out;
  std::sort(v.begin(), v.end());
  const double lo = v[v.size() / 100], hi = std::max<double>(lo + 1, v[v.size() * 99 / 100]);
  cv::Mat1b g(depth.size());
  for (int r = 0; r < depth.rows; ++r)
    for (int c = 0; c < depth.cols; ++c)
      g(r, c) = uchar(std::clamp((depth.at<uint16_t>(r, c) - lo) / (hi - lo) * 255, 0.0, 255.0));
  cv::applyColorMap(g, out, cv::COLORMAP_TURBO);
  for (int r = 0; r < depth.rows; ++r)
    for (int c = 0; c < depth.cols; ++c)
      if (!depth.at<uint16_t>(r, c)) out.at<cv::Vec3b>(r, c) = {0, 0, 0};
  return out;
}

// The image at `file`, bounded by its PNG header (size on disk, at most
// 8192x8192) before it is decoded.
cv::Mat ReadFrame(const fs::path& file) {
  std::error_code ec;
  if (fs::file_size(file, ec) > kMaxImageBytes)
    throw InputError(file.string(), "over " + std::to_string(kMaxImageBytes >> 20) + " MiB");
  {
    std::ifstream in(file, std::ios::binary);
    unsigned char h[24] = {};
    in.read(reinterpret_cast<char*>(h), 24);
    const uint64_t w = (uint64_t(h[16]) << 24) | (h[17] << 16) | (h[18] << 8) | h[19];
    const uint64_t ht = (uint64_t(h[20]) << 24) | (h[21] << 16) | (h[22] << 8) | h[23];
    static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (in.gcount() != 24 || std::memcmp(h, kPng, 8) != 0 || std::memcmp(h + 12, "IHDR", 4) != 0)
      throw InputError(file.string(), "not a PNG (no PNG signature and IHDR header)");
    if (w == 0 || ht == 0 || w > 8192 || ht > 8192)
      throw InputError(file.string(), "a " + std::to_string(w) + "x" + std::to_string(ht) +
                                          " image: frames are at most 8192x8192");
  }
  cv::Mat img;
  {
    const QuietStderr quiet;  // libpng's own lines (the report runs on one thread)
    try {
      img = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception&) {
    }
  }
  if (img.empty()) throw InputError(file.string(), "not a readable PNG");
  return img;
}

// A [x, y] pixel of a truth file, if it is one (finite, within +-1e6).
std::optional<cv::Point2d> PixelOf(const nlohmann::json& j) {
  if (!j.is_array() || j.size() != 2 || !j[0].is_number() || !j[1].is_number()) return std::nullopt;
  const cv::Point2d p(j[0].get<double>(), j[1].get<double>());
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || std::abs(p.x) > 1e6 || std::abs(p.y) > 1e6)
    return std::nullopt;
  return p;
}

// poi_click's render: frames of the first detector's touches against the
// truth, drawn over the colourized depth: the first clicks of touch trials,
// a touch it missed (in contact, no click in its trial) and a click where
// there was no touch (a hover's or near miss's), each as it happened.
std::string DetectionsSection(const fs::path& dir, int* count) {
  static const std::regex truth(R"(^truth_(\d{4,})\.json$)");
  std::vector<std::pair<std::string, fs::path>> files;  // (number, path)
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::smatch m;
    const std::string n = e.path().filename().string();
    if (e.is_regular_file(ec) && std::regex_match(n, m, truth)) files.push_back({m[1], e.path()});
    if (files.size() > 100000)
      throw InputError(dir.string(),
                       "more than 100000 truth files: report a render of fewer frames");
  }
  std::sort(files.begin(), files.end(),
            [](const auto& a, const auto& b) { return NumberLess(a.first, b.first); });
  struct Frame {
    std::string number;
    fs::path path;  // read again when drawn (kept whole, 100000 truths could take GBs)
  };
  // Per trial: its kind, whether the detector clicked, its frames in contact.
  struct Trial {
    std::string kind;
    bool clicked = false;
    std::vector<Frame> downs, contact;
  };
  // A truth file's JSON; a wrong type in it is an InputError naming it.
  const auto read_truth = [](const fs::path& path) {
    return ParseJson(ReadRegularFile(path.string(), 1u << 20), path);
  };
  std::map<int, Trial> trials;
  for (const auto& [number, path] : files) {
    try {
      const nlohmann::json t = read_truth(path);
      if (!t.is_object() || !t.contains("detections") || !t["detections"].is_array() ||
          !t.contains("trial"))
        continue;  // another experiment's truth, or a render before detections were written
      if (!t["trial"].is_number_integer() || t["trial"].get<int64_t>() < 0 ||
          t["trial"].get<int64_t>() > 1000000000)
        throw InputError(path.string(), "\"trial\": expected a whole number in [0, 10^9]");
      Trial& tr = trials[int(t["trial"].get<int64_t>())];
      if (t.contains("trial_kind")) {
        tr.kind = t["trial_kind"].get<std::string>();
        std::replace(tr.kind.begin(), tr.kind.end(), '_', ' ');  // "near miss"
      }
      bool down = false;
      for (const auto& d : t["detections"])
        down = down || (d.is_object() && d.value("kind", "") == "down");
      if (down && !tr.clicked) tr.downs.push_back({number, path});
      tr.clicked = tr.clicked || down;
      if (t.value("in_contact", false) && tr.contact.empty()) tr.contact.push_back({number, path});
    } catch (const nlohmann::json::exception& e) {
      throw InputError(path.string(), std::string("unexpected content: ") + e.what());
    }
  }
  std::vector<std::pair<Frame, std::string>> shown;  // (frame, why)
  int hits = 0, misses = 0, false_clicks = 0;
  for (const auto& [n, tr] : trials) {
    const bool touches = tr.kind == "touch" || tr.kind == "drag";  // (a drag lands, then slides)
    if (touches && tr.clicked && hits < 2 && !tr.downs.empty())
      shown.push_back({tr.downs[0], "a " + tr.kind + ", clicked"}), ++hits;
    else if (touches && !tr.clicked && misses < 1 && !tr.contact.empty())
      shown.push_back(
          {tr.contact[0], "a " + tr.kind + " the detector missed (no click in its trial)"}),
          ++misses;
    else if (!touches && tr.clicked && false_clicks < 1 && !tr.downs.empty())
      shown.push_back({tr.downs[0], "a click without a touch (a " + tr.kind + ")"}), ++false_clicks;
  }
  std::string html;
  for (const auto& [f, why] : shown) {
    try {
      const fs::path depth = dir / ("depth_" + f.number + ".png");
      if (!fs::is_regular_file(depth, ec)) continue;
      const cv::Mat d = ReadFrame(depth);
      if (d.type() != CV_16UC1) continue;
      cv::Mat full = Colourize(d);
      const fs::path mask = dir / ("hand_mask_" + f.number + ".png");
      if (fs::is_regular_file(mask, ec)) {
        const cv::Mat m = ReadFrame(mask);
        if (m.type() == CV_8UC1 && m.size() == full.size()) {
          std::vector<std::vector<cv::Point>> contours;
          cv::findContours(m, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
          cv::drawContours(full, contours, -1, {255, 255, 255}, 1);
        }
      }
      const nlohmann::json t = read_truth(f.path);
      // A third of the frame around the fingertip, enlarged (nearest: the
      // depth pixels stay visible), the marks drawn at that scale.
      const auto pad_px = PixelOf(t.value("index_pad_depth_px", nlohmann::json()));
      const cv::Size crop_size(std::max(1, full.cols / 3), std::max(1, full.rows / 3));
      const cv::Point2d centre = pad_px ? *pad_px : cv::Point2d(full.cols / 2.0, full.rows / 2.0);
      const cv::Rect crop(std::clamp(int(std::lround(centre.x)) - crop_size.width / 2, 0,
                                     full.cols - crop_size.width),
                          std::clamp(int(std::lround(centre.y)) - crop_size.height / 2, 0,
                                     full.rows - crop_size.height),
                          crop_size.width, crop_size.height);
      const double k = std::min(480.0 / crop.width, 480.0 / crop.height);  // within 480x480
      cv::Mat img;
      cv::resize(full(crop), img,
                 {std::max(1, int(std::lround(k * crop.width))),
                  std::max(1, int(std::lround(k * crop.height)))},
                 0, 0, cv::INTER_NEAREST);
      const auto at_scale = [&](const cv::Point2d& p) {
        return cv::Point(int(std::lround((p.x - crop.x + 0.5) * k)),
                         int(std::lround((p.y - crop.y + 0.5) * k)));
      };
      std::string caption = "truth_" + f.number + ": trial " +
                            std::to_string(t.value("trial", -1)) + ", frame " +
                            std::to_string(t.value("trial_frame", -1)) + ": " + why;
      if (pad_px) cv::circle(img, at_scale(*pad_px), 10, {0, 255, 0}, 2);
      for (const auto& det : t.at("detections")) {
        if (!det.is_object() || det.value("kind", "") != "down") continue;
        const auto p = PixelOf(det.value("depth_px", nlohmann::json()));
        if (!p) continue;
        cv::drawMarker(img, at_scale(*p), {255, 0, 255}, cv::MARKER_TILTED_CROSS, 24, 2);
        caption += "; " + t.value("detector", std::string("detector")) + " down on button " +
                   std::to_string(det.value("button", -1));
        // From the target (where the finger lands): what the run's position error measures.
        const auto pad = t.value("target_world_m", nlohmann::json());
        const auto at = det.value("plate_world_m", nlohmann::json());
        if (pad.is_array() && at.is_array() && pad.size() == 3 && at.size() == 3) {
          double d2 = 0;
          bool ok = true;
          for (int i = 0; i < 3; ++i) {
            ok = ok && pad[i].is_number() && at[i].is_number();
            if (ok) d2 += std::pow(pad[i].get<double>() - at[i].get<double>(), 2);
          }
          char b[64];
          std::snprintf(b, sizeof b, ", %.1f mm from the target", 1000 * std::sqrt(d2));
          if (ok && std::isfinite(d2)) caption += b;
        }
      }
      // The target last, thin, in yellow: visible over the click's mark.
      if (const auto p = PixelOf(t.value("target_depth_px", nlohmann::json())))
        cv::drawMarker(img, at_scale(*p), {0, 255, 255}, cv::MARKER_CROSS, 28, 1);
      html += ImageTag(img, caption);
      ++*count;
    } catch (const nlohmann::json::exception& e) {
      throw InputError(f.path.string(), std::string("unexpected content: ") + e.what());
    }
  }
  return html.empty()
             ? ""
             : "<h3>Detections against truth</h3>\n<p class=\"legend\">Colourized depth around the "
               "fingertip (a third of the frame, enlarged); white: "
               "the true hand outline; green circle: the index fingertip's pad; yellow "
               "cross: the trial's target, where the finger lands on the plate; magenta x: "
               "where the first detector's click-down says the touch is (its menu position "
               "on the plate); the distance is the click's from the target, as the run's "
               "position error measures it.</p>\n<div class=\"frames\">" +
                   html + "</div>\n";
}

// The first frames of each kind a render directory holds.
std::string FramesSection(const fs::path& dir, int* count) {
  std::map<std::string, std::vector<fs::path>> kinds;
  static const std::regex frame(R"(^(depth|color|highlight|filmed|ir)_(\d{4,})\.png$)");
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::smatch s;
    const std::string n = e.path().filename().string();
    if (e.is_regular_file(ec) && std::regex_match(n, s, frame)) kinds[s[1]].push_back(e.path());
  }
  std::string html;
  for (auto& [kind, files] : kinds) {
    std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
      return NumberLess(a.filename().string(), b.filename().string());  // (one kind's prefix)
    });
    for (size_t i = 0; i < files.size() && int(i) < kMaxFramesPerKind; ++i) {
      if (fs::file_size(files[i], ec) > kMaxImageBytes) continue;
      const cv::Mat img = ReadFrame(files[i]);
      cv::Mat shown = img;
      std::string caption = files[i].filename().string();
      if (kind == "depth" && img.type() == CV_16UC1)
        shown = Colourize(img), caption += " (colourized: near blue, far red; black: no depth)";
      else if (img.depth() == CV_16U)
        img.convertTo(shown, CV_8U, 1.0 / 256);
      html += ImageTag(shown, caption);
      ++*count;
    }
  }
  const std::string detections = DetectionsSection(dir, count);
  return (html.empty() ? ""
                       : "<h3>Sample frames</h3>\n<div class=\"frames\">" + html + "</div>\n") +
         detections;
}

struct RunSection {
  std::string name, experiment, html, dir;
  std::map<std::string, double> metrics;
};

RunSection RunOf(const fs::path& dir, ReportSummary* sum) {
  nlohmann::json j = ReadJson(dir / "metrics.json");  // (not const: see SweepSection)
  RunSection r;
  if (!j.is_object() || !j.contains("metrics") || !j["metrics"].is_object())
    throw InputError((dir / "metrics.json").string(),
                     "not a procamsim metrics.json (no \"metrics\" map)");
  r.dir = dir.string();
  r.name = j.value("scenario", dir.filename().string());
  r.experiment = j.value("experiment", "");
  for (const auto& [k, v] : j["metrics"].items())
    if (v.is_number()) r.metrics[k] = v.get<double>();
  std::ostringstream o;
  o << "<section class=\"run\"><h2>" << Esc(r.name) << "</h2>\n";
  o << "<p>experiment <code>" << Esc(r.experiment) << "</code>, seed "
    << Esc(j.contains("seed") ? j["seed"].dump() : "?") << ", from <code>" << Esc(dir.string())
    << "</code></p>\n";
  int paper = 0;  // its rows are in the report's paper table, at the top
  for (const auto& f : PaperFigures()) paper += f.scenario == r.name && r.metrics.count(f.metric);
  for (const auto& p : MetricPlots(r.metrics)) o << p, ++sum->plots;
  for (const auto& p : CurvePlots(dir)) o << p, ++sum->plots;
  std::vector<std::vector<std::string>> rows;
  for (const auto& [k, v] : r.metrics) rows.push_back({k, Num(v)});
  o << "<h3>Metrics</h3>\n" << Table({"metric", "value"}, rows, "metrics");
  if (fs::is_regular_file(dir / "timing.json")) {
    nlohmann::json t = ReadJson(dir / "timing.json");
    o << "<p class=\"timing\">" << t.value("frames", 0) << " frames in "
      << Num(t.value("wall_s", 0.0)) << " s (realtime factor "
      << Num(t.value("realtime_factor", 0.0)) << ")</p>\n";
  }
  o << FramesSection(dir, &sum->frames);
  o << "</section>\n";
  r.html = o.str();
  sum->paper_rows += paper;
  return r;
}

// A parameter path's last key: `min_pixels` of `trials.detectors[0].poi.min_pixels`.
std::string LastKey(const std::string& path) { return path.substr(path.rfind('.') + 1); }

// Series keys: (part, the other parameters' values), numbers compared as numbers.
struct SeriesKeyLess {
  bool operator()(const std::vector<std::string>& a, const std::vector<std::string>& b) const {
    for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
      double x, y;
      if (a[i] == b[i]) continue;
      if (ToDouble(a[i], &x) && ToDouble(b[i], &y) && x != y) return x < y;
      return a[i] < b[i];
    }
    return a.size() < b.size();
  }
};

// `metric` against each numeric parameter the points vary: one series per
// setting of the point's other parameters (and its part), at most 8 a plot.
std::vector<std::string> ParameterPlots(const nlohmann::json& points,
                                        const std::vector<std::string>& params,
                                        const std::string& metric) {
  std::vector<std::string> plots;
  for (const std::string& x : params) {
    std::map<std::vector<std::string>, Series, SeriesKeyLess> by;
    std::set<double> xs;
    std::set<std::string> parts;
    for (const auto& p : points) {
      if (!p.is_object() || !p.contains("values") || !p["values"].is_object() ||
          !p.contains("metrics") || !p["metrics"].is_object())
        continue;
      const auto& vals = p["values"];
      double xv;
      if (!vals.contains(x) || !vals[x].is_string() || !ToDouble(vals[x].get<std::string>(), &xv) ||
          !p["metrics"].contains(metric) || !p["metrics"][metric].is_number())
        continue;
      const std::string part = p.contains("part") ? p["part"].get<std::string>() : "";
      std::vector<std::string> key = {part};
      std::string name;
      for (const auto& q : params)
        if (q != x && vals.contains(q) && vals[q].is_string()) {
          key.push_back(vals[q].get<std::string>());
          name += (name.empty() ? "" : ", ") + LastKey(q) + " " + key.back();
        }
      auto& ser = by[key];
      ser.name = name;
      ser.xy.push_back({xv, p["metrics"][metric].get<double>()});
      xs.insert(xv);
      parts.insert(part);
    }
    if (xs.size() < 2) continue;
    std::vector<Series> ss;
    for (auto& [k, ser] : by) {
      if (ser.xy.size() < 2) continue;
      // The part in the legend only where the plot has several.
      if (parts.size() > 1) ser.name = k[0] + (ser.name.empty() ? "" : ": " + ser.name);
      if (ser.name.empty()) ser.name = "points";
      std::sort(ser.xy.begin(), ser.xy.end());
      ss.push_back(ser);
    }
    if (ss.empty()) continue;
    std::vector<std::string> notes = {"summary.json: each point's mean over its seeds; x: " + x};
    if (ss.size() > 8) {
      notes.push_back("the first 8 of " + std::to_string(ss.size()) + " series");
      ss.resize(8);
    }
    const std::string title =
        metric + " against " + LastKey(x) +
        (parts.size() == 1 && !parts.begin()->empty() ? " (part " + *parts.begin() + ")" : "");
    const std::string plot =
        Plot(title, LastKey(x), metric, ss, notes, Quantity(metric) == "share");
    if (!plot.empty()) plots.push_back(plot);
  }
  return plots;
}

// "point 12 (band_low_mm 7, min_pixels 150: click_tpr 0.525, click_tnr 0.99)"
// of a summary point, with the metrics named (and its part, if `with_part`).
std::string PointText(const nlohmann::json& b, const std::vector<std::string>& metrics,
                      bool with_part) {
  if (!b.is_object()) return "none satisfies the constraints";
  std::string what = "point " + std::to_string(b.value("point", -1));
  if (with_part && b.contains("part") && b["part"].is_string())
    what += " of part " + b["part"].get<std::string>();
  std::string vs;
  if (b.contains("values") && b["values"].is_object())
    for (const auto& [k, v] : b["values"].items())
      if (v.is_string() && !v.get<std::string>().empty())
        vs += (vs.empty() ? "" : ", ") + LastKey(k) + " " + v.get<std::string>();
  std::string ms;
  for (const auto& m : metrics)
    if (b.contains("metrics") && b["metrics"].is_object() && b["metrics"].contains(m) &&
        b["metrics"][m].is_number())
      ms += (ms.empty() ? "" : ", ") + m + " " + Num(b["metrics"][m].get<double>());
  if (!vs.empty() || !ms.empty()) what += " (" + vs + (ms.empty() ? "" : ": " + ms) + ")";
  return what;
}

std::string SweepSection(const fs::path& dir, ReportSummary* sum) {
  nlohmann::json s =
      ReadJson(dir / "summary.json");  // not const: a missing key reads as null, then a type error
  std::ostringstream o;
  const std::string name = s.value("sweep", "sweep");
  o << "<section class=\"sweep\"><h2>Sweep " << Esc(name) << "</h2>\n";
  if (!s.value("description", "").empty())
    o << "<p>" << Esc(s.value("description", "")) << "</p>\n";
  o << "<p>from <code>" << Esc(dir.string()) << "</code>; base <code>" << Esc(s.value("base", ""))
    << "</code>; " << s.at("points").size() << " points x " << s.at("seeds").size()
    << " seeds</p>\n";
  std::vector<std::string> params = s.value("parameters", std::vector<std::string>{});
  if (!s.at("points").is_array() || s["points"].size() > size_t(kMaxSweepPoints) ||
      params.size() > size_t(kMaxSweepParameters))
    throw InputError((dir / "summary.json").string(),
                     "more than " + std::to_string(kMaxSweepPoints) + " points or " +
                         std::to_string(kMaxSweepParameters) +
                         " parameters: not a summary procamsim writes");
  // The metrics the sweep names first, then a few of the rest.
  std::vector<std::string> shown;
  auto add = [&](const std::string& m) {
    if (!m.empty() && std::find(shown.begin(), shown.end(), m) == shown.end()) shown.push_back(m);
  };
  std::string objective;
  bool maximize = true;
  if (s.contains("objective")) {
    maximize = s["objective"].contains("maximize");
    objective = s["objective"].value(maximize ? "maximize" : "minimize", "");
    add(objective);
    if (s["objective"].contains("subject_to"))
      for (const auto& [k, v] : s["objective"]["subject_to"].items()) add(k);
  }
  std::string cx, cy;
  if (s.contains("curve"))
    cx = s["curve"].value("x", ""), cy = s["curve"].value("y", ""), add(cx), add(cy);
  if (!s["points"].empty())
    for (const auto& [k, v] : s["points"][0]["metrics"].items())
      if (shown.size() < 8) add(k);
  // The objective, then each constraint.
  std::vector<std::string> decisive;
  if (!objective.empty()) decisive.push_back(objective);
  if (s.contains("objective") && s["objective"].contains("subject_to"))
    for (const auto& [k, v] : s["objective"]["subject_to"].items()) decisive.push_back(k);
  int best = -1;
  if (s.contains("best_point") && s["best_point"].is_object())
    best = s["best_point"].value("point", -1);
  if (!objective.empty())
    o << "<p class=\"best\">best point (" << (maximize ? "maximize " : "minimize ")
      << Esc(objective)
      << (s["objective"].contains("subject_to")
              ? ", subject to " + Esc(s["objective"]["subject_to"].dump())
              : "")
      << "): "
      << Esc(best < 0 ? std::string("none satisfies the constraints")
                      : PointText(s["best_point"], decisive, true))
      << "</p>\n";
  if (!cx.empty() && fs::is_regular_file(dir / "curve.csv")) {
    Series all{"points", {}, false}, front{"frontier", {}, true}, b{"best point", {}, false};
    // With grids:, the points of each part in their own colour.
    std::map<std::string, std::string> part_of;  // point index -> part
    for (const auto& p : s["points"])
      if (p.is_object() && p.contains("part") && p["part"].is_string())
        part_of[std::to_string(p.value("point", -1))] = p["part"].get<std::string>();
    std::map<std::string, Series> by_part;
    const auto rows = ReadCsv(dir / "curve.csv");
    for (size_t i = 1; i < rows.size(); ++i) {
      double x, y;
      if (rows[i].size() != 4 || !ToDouble(rows[i][1], &x) || !ToDouble(rows[i][2], &y)) continue;
      if (const auto it = part_of.find(rows[i][0]); it != part_of.end()) {
        by_part[it->second].name = it->second;
        by_part[it->second].line = false;
        by_part[it->second].xy.push_back({x, y});
      }
      all.xy.push_back({x, y});
      if (rows[i][3] == "1") front.xy.push_back({x, y});
      if (rows[i][0] == std::to_string(best)) b.xy.push_back({x, y});
    }
    std::vector<Series> ss;
    if (by_part.empty() || by_part.size() > 6)
      ss.push_back(all);
    else
      for (auto& [k, ser] : by_part) ss.push_back(ser);
    ss.push_back(front);
    if (!b.xy.empty()) ss.push_back(b);
    const std::string plot =
        Plot(cy + " against " + cx + " over the sweep's points", cx, cy, ss,
             {"curve.csv: each point's mean over its seeds; the frontier joins the points no "
              "other point matches in both and beats in one"},
             Quantity(cy) == "share", Quantity(cx) == "share");
    if (!plot.empty()) o << plot, ++sum->plots;
  }
  if (s.contains("best_by_part") && s["best_by_part"].is_object()) {
    o << "<ul class=\"best-by-part\">";
    for (const auto& [part, b] : s["best_by_part"].items()) {
      const std::string what = PointText(b, decisive, false);
      o << "<li>best of part " << Esc(part) << ": " << Esc(what) << "</li>";
    }
    o << "</ul>\n";
  }
  // The objective and constraints (or the curve's y) against each parameter.
  std::vector<std::string> against = decisive;
  if (against.empty() && !cy.empty()) against.push_back(cy);
  for (const auto& m : against)
    for (const auto& plot : ParameterPlots(s["points"], params, m)) o << plot, ++sum->plots;
  const bool parts = !s["points"].empty() && s["points"][0].contains("part");
  std::vector<std::string> header = {"point"};
  if (parts) header.push_back("part");
  for (const auto& p : params) header.push_back(p);
  for (const auto& m : shown) header.push_back(m);
  std::vector<std::vector<std::string>> rows;
  for (auto& p : s["points"]) {
    std::vector<std::string> row = {std::to_string(p.value("point", -1)) +
                                    (p.value("point", -1) == best ? " (best)" : "")};
    if (parts) row.push_back(p.value("part", ""));
    for (const auto& q : params) row.push_back(p["values"].value(q, ""));
    for (const auto& m : shown)
      row.push_back(p["metrics"].contains(m) ? Num(p["metrics"][m].get<double>()) : "");
    rows.push_back(row);
  }
  o << Table(header, rows, "sweep-points") << "</section>\n";
  ++sum->sweeps;
  return o.str();
}

// A directory's JSON with unexpected types or keys: an InputError naming it.
template <class F>
auto Guarded(const fs::path& dir, const char* files, F fn) {
  try {
    return fn();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(dir.string(),
                     std::string("unexpected content in its ") + files + " (" + e.what() + ")");
  }
}

RunSection Run(const fs::path& d, ReportSummary* sum) {
  return Guarded(d, "metrics.json or timing.json", [&] { return RunOf(d, sum); });
}
std::string Sweep(const fs::path& d, ReportSummary* sum) {
  return Guarded(d, "summary.json", [&] { return SweepSection(d, sum); });
}

}  // namespace

std::string BuildReport(const std::string& dir_text, ReportSummary* sum) {
  const fs::path dir(dir_text);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir_text, "no such directory");
  std::vector<std::string> sections;
  std::vector<RunSection> runs;
  if (fs::is_regular_file(dir / ".procamsim-sweep", ec) &&
      fs::is_regular_file(dir / "summary.json", ec))
    sections.push_back(Sweep(dir, sum));
  if (fs::is_regular_file(dir / "metrics.json", ec)) runs.push_back(Run(dir, sum));
  std::vector<fs::path> subs;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_directory(ec)) subs.push_back(e.path());  // a link to a directory too (one level)
  std::sort(subs.begin(), subs.end());
  for (const auto& s : subs) {
    if (fs::is_regular_file(s / "metrics.json", ec))
      runs.push_back(Run(s, sum));
    else if (fs::is_regular_file(s / ".procamsim-sweep", ec) &&
             fs::is_regular_file(s / "summary.json", ec))
      sections.push_back(Sweep(s, sum));
    else if (const std::string f = FramesSection(s, &sum->frames); !f.empty())
      sections.push_back("<section class=\"render\"><h2>Rendered frames: " +
                         Esc(s.filename().string()) + "</h2>\n" + f + "</section>\n");
  }
  int frames = 0;
  const std::string loose_frames = runs.empty() || !fs::is_regular_file(dir / "metrics.json", ec)
                                       ? FramesSection(dir, &frames)
                                       : "";
  sum->frames += frames;
  sum->scenarios = int(runs.size());
  if (runs.empty() && sections.empty() && loose_frames.empty() &&
      fs::is_regular_file(dir / ".procamsim-sweep", ec))
    throw InputError(dir_text,
                     "a sweep without its results yet: run its other shards, or merge "
                     "them, then report the complete directory");
  if (runs.empty() && sections.empty() && loose_frames.empty())
    throw InputError(dir_text,
                     "nothing to report: expected a run (metrics.json), regress --out, "
                     "render or sweep directory");
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<!-- procamsim report -->\n<html lang=\"en\"><head><meta "
       "charset=\"utf-8\">"
    << "<title>procamsim report: " << Esc(dir.filename().string()) << "</title><style>"
    << "body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}"
    << "table{border-collapse:collapse;margin:0.5em 0 1em}td,th{border:1px solid #ccc;padding:3px "
       "8px;"
    << "font-size:13px;text-align:left}th{background:#f2f2f2}code{background:#f4f4f4}"
    << ".scroll{overflow-x:auto;max-width:100%}"
    << "figure{display:inline-block;margin:0.5em}figcaption{font-size:12px;color:#555;max-width:"
       "600px}"
    << ".frames img{border:1px solid #ccc}section{border-top:2px solid "
       "#ddd;margin-top:1.5em}</style>"
    << "</head><body>\n<h1>procamsim report</h1>\n<p>from <code>" << Esc(dir_text)
    << "</code>: " << runs.size() << " scenario run(s), " << sum->sweeps << " sweep(s)</p>\n";
  // The paper table over every scenario here first.
  std::vector<std::vector<std::string>> paper;
  for (const auto& r : runs)
    for (const auto& f : PaperFigures())
      if (f.scenario == r.name && r.metrics.count(f.metric))
        paper.push_back({r.name, f.claim, f.paper, Num(r.metrics.at(f.metric)), f.source, r.dir});
  if (!paper.empty())
    o << "<h2>Paper vs procamsim</h2>\n<p>Rows are matched by scenario name: a scenario you "
         "changed but did not rename is shown against the paper too.</p>\n"
      << Table({"scenario", "claim", "paper", "procamsim", "source", "from"}, paper, "paper");
  for (const auto& s : sections) o << s;
  for (const auto& r : runs) o << r.html;
  if (!loose_frames.empty())
    o << "<section class=\"render\"><h2>Rendered frames</h2>\n" << loose_frames << "</section>\n";
  o << "</body></html>\n";
  return o.str();
}

}  // namespace procamsim
