// Small poi_click scenarios for the tests (poi_click_paper's rig and hands, few trials).
#pragma once

#include <string>

#include "eval/poi_click.h"
#include "eval/scenario.h"

namespace procamsim {

// Under the sanitizers (which look for memory errors, ~8x slower) reacting
// users give up sooner: a touch that never clicks would otherwise hold 3 x 1 s.
// The normal build runs the defaults.
inline void ShortenHoldsWhenSanitized(Scenario& sc) {
#ifdef PROCAMSIM_SANITIZED
  auto& user = sc.Trials<PoiClickTrials>().user;
  user.max_dwell_s = 0.5, user.attempts = 2;
#else
  (void)sc;
#endif
}

// Small()'s trials: 4 touches, 2 hovers, 2 near misses, 1 drag; half under
// the sanitizers, where poi_click_test's two halves were CI's longest jobs
// (1208 s and more), and every code path still runs. (Until session 14 the
// drags were left at poi_click_paper's 50, most of every Small() run's frames.)
#ifdef PROCAMSIM_SANITIZED
constexpr int kSmallTouches = 2, kSmallHovers = 1, kSmallNearMisses = 1, kSmallDrags = 1;
#else
constexpr int kSmallTouches = 4, kSmallHovers = 2, kSmallNearMisses = 2, kSmallDrags = 1;
#endif

inline Scenario Small(const std::string& model) {
  Scenario sc = LoadScenario("scenarios/poi_click_paper.yaml");
  ShortenHoldsWhenSanitized(sc);
  sc.depth_camera->sensor.model = model;
  if (model == "ideal") {
    sc.depth_camera->sensor.axial_noise = AxialNoise::kNone;
    sc.depth_camera->sensor.lateral_noise = LateralNoise::kNone;
  }
  auto& t = sc.Trials<PoiClickTrials>();
  t.touch_trials = kSmallTouches, t.hover_trials = kSmallHovers,
  t.near_miss_trials = kSmallNearMisses, t.drag_trials = kSmallDrags;
  return sc;
}

// Near misses that stop 10-25 mm short: the fingertip's top stays above the
// band (T2 = 20 mm), so with ideal depth they never click. (The default range
// starts at 2 mm, where they do: NearMissesJustAboveThePlateClickWithIdealDepth.)
inline Scenario SmallClear(const std::string& model) {
  Scenario sc = Small(model);
  sc.Trials<PoiClickTrials>().near_miss_height_m = {Distribution::kUniform, 0.010, 0.025};
  return sc;
}

}  // namespace procamsim
