#include "eval/landmark_model.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "core/util/options.h"
#include "core/util/random.h"
#include "eval/input_error.h"
#include "eval/output.h"

namespace procamsim {

std::string LandmarkModelParams::Validate() const {
  if (!(fps > 0 && fps <= 1000)) return "fps must be in (0, 1000]";
  if (!(p_hit_to_miss >= 0 && p_hit_to_miss <= 1)) return "p_hit_to_miss must be in [0, 1]";
  if (!(p_miss_to_hit > 0 && p_miss_to_hit <= 1)) return "p_miss_to_hit must be in (0, 1]";
  if (!(p_hit_to_miss_pinch >= 0 && p_hit_to_miss_pinch <= 1)) return "p_hit_to_miss_pinch must be in [0, 1]";
  if (!(p_miss_to_hit_pinch > 0 && p_miss_to_hit_pinch <= 1)) return "p_miss_to_hit_pinch must be in (0, 1]";
  if (!(common_rho >= 0 && common_rho < 1)) return "common_rho must be in [0, 1)";
  if (!(landmark_rho >= 0 && landmark_rho < 1)) return "landmark_rho must be in [0, 1)";
  if (!(score >= 0 && score <= 1)) return "score must be in [0, 1]";
  if (!(motion_per_frame > 0 && motion_per_frame <= 10)) return "motion_per_frame must be in (0, 10] palm widths";
  if (!(still_rho >= 0 && still_rho < 1)) return "still_rho must be in [0, 1)";
  const auto ok = [](const Eigen::Vector2d& v, double lim) {
    return std::isfinite(v.x()) && std::isfinite(v.y()) && std::abs(v.x()) <= lim && std::abs(v.y()) <= lim;
  };
  if (!ok(common_std, 5) || common_std.minCoeff() < 0) return "common_std must be in [0, 5] palm widths";
  if (!ok(still_std, 5) || still_std.minCoeff() < 0) return "still_std must be in [0, 5] palm widths";
  for (int i = 0; i < 21; ++i) {
    if (!ok(bias_open[size_t(i)], 5) || !ok(bias_pinch[size_t(i)], 5))
      return "bias_open / bias_pinch must be within 5 palm widths";
    if (!ok(landmark_std[size_t(i)], 5) || landmark_std[size_t(i)].minCoeff() < 0)
      return "landmark_std must be in [0, 5] palm widths";
    if (!ok(landmark_std_pinch[size_t(i)], 5) || landmark_std_pinch[size_t(i)].minCoeff() < 0)
      return "landmark_std_pinch must be in [0, 5] palm widths";
  }
  return "";
}

namespace {

double Number(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.contains(key) || !j[key].is_number()) throw std::runtime_error(where + ": '" + key + "' must be a number");
  return j[key].get<double>();
}

Eigen::Vector2d Pair(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 2 || !j[0].is_number() || !j[1].is_number())
    throw std::runtime_error(where + ": expected a pair [u, v] of numbers");
  return {j[0].get<double>(), j[1].get<double>()};
}

std::array<Eigen::Vector2d, 21> Pairs21(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != 21)
    throw std::runtime_error(where + ": '" + key + "' must be 21 pairs [u, v]");
  std::array<Eigen::Vector2d, 21> out;
  for (size_t i = 0; i < 21; ++i) out[i] = Pair(j[key][i], where + ": " + key);
  return out;
}

}  // namespace

LandmarkModelParams LoadLandmarkModel(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw std::runtime_error(path + (std::filesystem::exists(path, ec) ? ": not a regular file (a landmark model is a JSON file)"
                                                                       : ": cannot read the landmark model (no such file)"));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read the landmark model");
  in.seekg(0, std::ios::end);
  if (in.tellg() > (1 << 20)) throw std::runtime_error(path + ": a landmark model is at most 1 MiB");
  in.seekg(0);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  try {
    CheckJsonNesting(text, path);
  } catch (const InputError& e) {
    throw std::runtime_error(path + ": " + e.message);
  }
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": not JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw std::runtime_error(path + ": expected a JSON object");
  static const std::set<std::string> known = {
      "fps", "p_hit_to_miss", "p_miss_to_hit", "p_hit_to_miss_pinch", "p_miss_to_hit_pinch", "bias_open",
      "bias_pinch", "common_std", "common_rho", "landmark_std", "landmark_std_pinch", "landmark_rho",
      "motion_per_frame", "still_std", "still_rho", "score",
      "fitted_by", "source", "frames", "frames_found"};  // the last four: the fit's notes
  for (const auto& [key, value] : j.items())
    if (!known.count(key)) throw std::runtime_error(path + ": unknown field '" + key + "'");
  LandmarkModelParams p;
  p.fps = Number(j, "fps", path);
  p.p_hit_to_miss = Number(j, "p_hit_to_miss", path);
  p.p_miss_to_hit = Number(j, "p_miss_to_hit", path);
  p.p_hit_to_miss_pinch = j.contains("p_hit_to_miss_pinch") ? Number(j, "p_hit_to_miss_pinch", path) : p.p_hit_to_miss;
  p.p_miss_to_hit_pinch = j.contains("p_miss_to_hit_pinch") ? Number(j, "p_miss_to_hit_pinch", path) : p.p_miss_to_hit;
  p.bias_open = Pairs21(j, "bias_open", path);
  p.bias_pinch = Pairs21(j, "bias_pinch", path);
  p.landmark_std = Pairs21(j, "landmark_std", path);
  p.landmark_std_pinch = j.contains("landmark_std_pinch") ? Pairs21(j, "landmark_std_pinch", path) : p.landmark_std;
  if (!j.contains("common_std")) throw std::runtime_error(path + ": 'common_std' is missing");
  p.common_std = Pair(j["common_std"], path + ": common_std");
  p.common_rho = Number(j, "common_rho", path);
  p.landmark_rho = Number(j, "landmark_rho", path);
  p.motion_per_frame = Number(j, "motion_per_frame", path);
  if (!j.contains("still_std")) throw std::runtime_error(path + ": 'still_std' is missing");
  p.still_std = Pair(j["still_std"], path + ": still_std");
  p.still_rho = Number(j, "still_rho", path);
  if (j.contains("score")) p.score = Number(j, "score", path);
  if (const std::string why = p.Validate(); !why.empty()) throw std::runtime_error(path + ": " + why);
  return p;
}

LandmarkModel::LandmarkModel(const LandmarkModelParams& params, double fps, uint64_t key)
    : p_(params), key_(key) {
  RequireValid(p_, "LandmarkModelParams");
  // Per-frame figures of the fit's frame rate, carried to this camera's.
  const double k = p_.fps / fps;
  rho_still_ = std::pow(p_.still_rho, k);
  k_ = k;
}

void LandmarkModel::Advance(int to, double motion, double w) {
  const auto gauss = [&](int f, int n) { return double(NormalAt(key_, uint64_t(f) * 64 + uint64_t(n))); };
  const auto u = [&](int f) { return UniformAt(key_ ^ 0x6d697373ULL, uint64_t(f)); };
  const bool first = frame_ < 0;
  if (first) {  // frame 0: every process in its stationary state
    const int f = frame_ = 0;
    const double hm = (1 - w) * p_.p_hit_to_miss + w * p_.p_hit_to_miss_pinch;
    const double mh = (1 - w) * p_.p_miss_to_hit + w * p_.p_miss_to_hit_pinch;
    const double miss_rate = hm / (hm + mh);
    found_ = u(f) >= miss_rate;
    for (int a = 0; a < 2; ++a) common_[a] = p_.common_std[a] * gauss(f, a);
    for (int a = 0; a < 2; ++a) still_[a] = p_.still_std[a] * gauss(f, 44 + a);
    for (int i = 0; i < 21; ++i)
      for (int a = 0; a < 2; ++a) own_[size_t(i)][a] = gauss(f, 2 + 2 * i + a);  // unit: scaled at use
  }
  const double hit_stay = std::pow(1 - ((1 - w) * p_.p_hit_to_miss + w * p_.p_hit_to_miss_pinch), k_);
  const double miss_stay = std::pow(1 - ((1 - w) * p_.p_miss_to_hit + w * p_.p_miss_to_hit_pinch), k_);
  // Misses and jitter frame by frame; the pose error once, by the motion since the last frame.
  while (frame_ < to) {
    const int f = ++frame_;
    found_ = found_ ? u(f) < hit_stay : u(f) >= miss_stay;
    const double is = std::sqrt(1 - rho_still_ * rho_still_);
    for (int a = 0; a < 2; ++a) still_[a] = rho_still_ * still_[a] + is * p_.still_std[a] * gauss(f, 44 + a);
  }
  if (first) return;  // the pose error: its stationary draw until the hand has moved
  const double steps = motion / p_.motion_per_frame;
  const double rc = std::pow(p_.common_rho, steps), rl = std::pow(p_.landmark_rho, steps);
  const double ic = std::sqrt(1 - rc * rc), il = std::sqrt(1 - rl * rl);
  for (int a = 0; a < 2; ++a) common_[a] = rc * common_[a] + ic * p_.common_std[a] * gauss(to, a);
  for (int i = 0; i < 21; ++i)
    for (int a = 0; a < 2; ++a)
      own_[size_t(i)][a] = rl * own_[size_t(i)][a] + il * gauss(to, 2 + 2 * i + a);
}

std::optional<HandLandmarks> LandmarkModel::Detect(const std::array<Eigen::Vector2d, 21>& truth, double w,
                                                   int frame, bool right) {
  if (frame <= frame_) throw std::logic_error("LandmarkModel::Detect: frames must increase");
  // The hand's image frame.
  const double s = (truth[5] - truth[17]).norm();
  double motion = 0;
  if (last_truth_ && s > 0) {
    for (size_t i = 0; i < 21; ++i) motion += (truth[i] - (*last_truth_)[i]).norm();
    motion /= 21 * s;
  }
  last_truth_ = truth;
  Advance(frame, motion, std::clamp(w, 0.0, 1.0));
  if (!found_) return std::nullopt;
  Eigen::Vector2d uax = truth[9] - truth[0];
  if (!(s > 0) || !(uax.norm() > 0)) return std::nullopt;
  uax.normalize();
  Eigen::Vector2d vax = truth[5] - truth[17];
  vax -= vax.dot(uax) * uax;
  vax = vax.norm() > 0 ? vax.normalized() : Eigen::Vector2d(-uax.y(), uax.x());
  HandLandmarks h;
  h.right = right;
  h.score = p_.score;
  for (size_t i = 0; i < 21; ++i) {
    const Eigen::Vector2d e = (1 - w) * p_.bias_open[i] + w * p_.bias_pinch[i] + common_ + still_ +
                              ((1 - w) * p_.landmark_std[i] + w * p_.landmark_std_pinch[i]).cwiseProduct(own_[i]);
    const Eigen::Vector2d q = truth[i] + s * (e.x() * uax + e.y() * vax);
    h.px[i] = cv::Point2f(float(q.x()), float(q.y()));
  }
  return h;
}

}  // namespace procamsim
