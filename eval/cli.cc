#include "eval/cli.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "eval/experiment.h"
#include "eval/frame_cache.h"
#include "eval/registry.h"
#include "eval/touch_detectors.h"
#include "eval/golden.h"
#include "eval/input_error.h"
#include "eval/output.h"
#include "eval/quiet.h"
#include "eval/yaml_reader.h"
#include "eval/scenario.h"
#include "eval/report.h"
#include "eval/sweep.h"
#include "sim/depth_models.h"
#include "sim/gltf_mesh.h"
#include "sim/hand.h"

namespace procamsim {

namespace fs = std::filesystem;

namespace {

// A message as one line: newlines (from a key, a path) shown as \n.
std::string OneLine(const std::string& s) {
  std::string out;
  for (char c : s)
    out += c == '\n' ? std::string("\\n") : c == '\r' ? std::string("\\r") : std::string(1, c);
  return out;
}

int DefaultThreads() { return int(std::max(1u, std::thread::hardware_concurrency())); }

nlohmann::json MetricsJson(const Scenario& sc, const std::map<std::string, double>& metrics) {
  nlohmann::json m = nlohmann::json::object();
  for (const auto& [k, v] : metrics) m[k] = v;
  return {{"scenario", sc.name}, {"seed", sc.seed}, {"experiment", sc.experiment}, {"metrics", m}};
}

struct Timed {
  std::map<std::string, double> metrics;
  RunStats stats;
  double wall_s = 0;
};

Timed RunTimed(const Scenario& sc, int threads, bool progress) {
  ThreadPool pool(threads);
  Timed t;
  const auto start = std::chrono::steady_clock::now();
  t.metrics = RunExperiment(sc, pool, progress, &t.stats);
  t.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return t;
}

std::vector<fs::path> FilesIn(const std::string& dir, const std::string& ext) {
  if (!fs::is_directory(dir))
    throw InputError(
        dir,
        "no such directory (looked for " + fs::absolute(dir).string() +
            "; run from the procamsim checkout or name the directory with --scenarios / --golden)");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ext) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

// The frame cache of `--frame-cache DIR` (none for ""): not the output
// directory, inside it or holding it (a replaced output would take it along).
std::shared_ptr<const FrameCache> OpenFrameCache(const std::string& dir, const std::string& out) {
  if (dir.empty()) return nullptr;
  if (dir[0] == '-')
    throw InputError("--frame-cache", "'" + dir + "' looks like an option, not a path (give ./" +
                                          dir + " for a name that starts with '-')");
  const fs::path c = ResolvedPath(dir);
  const fs::path o = out.empty() ? fs::path() : ResolvedPath(out);
  if (!out.empty() && (IsSameOrAncestor(o, c) || IsSameOrAncestor(c, o)))
    throw InputError("--frame-cache", "'" + dir + "' is, holds or lies inside the output '" + out +
                                          "': give the cache a directory of its own");
  return std::make_shared<const FrameCache>(dir);  // (nothing made on disk yet)
}

// The cache's counts after a run (stdout), as timing.json records them.
void PrintFrameCache(const FrameCache* cache) {
  if (cache && cache->unusable()) {
    std::printf(
        "frame cache %s: unusable (see the warning above): nothing stored, %d trial%s read\n",
        cache->dir().c_str(), cache->trials_read(), cache->trials_read() == 1 ? "" : "s");
  } else if (cache && cache->trials_read() == 0 && cache->trials_written() == 0) {
    std::string users;  // the experiments that store frames (those with algorithm keys)
    for (const ExperimentKind& k : Experiments())
      if (!k.algorithm_keys.empty())
        users += (users.empty() ? "" : ", ") + k.name +
                 (k.name == "poi_click" ? " (users who do not react)" : "");
    std::printf("frame cache %s: not used (it holds the frames of %s)\n", cache->dir().c_str(),
                users.c_str());
  } else if (cache)
    std::printf("frame cache %s: %d trial%s read, %d rendered and stored\n", cache->dir().c_str(),
                cache->trials_read(), cache->trials_read() == 1 ? "" : "s",
                cache->trials_written());
}

void WriteRunOutputs(OutputDir& dir, const Scenario& sc, const Timed& t, int threads) {
  WriteJson(dir.Path("metrics.json"), MetricsJson(sc, t.metrics));
  nlohmann::json timing = {{"scenario", sc.name},
                           {"threads", threads},
                           {"wall_s", t.wall_s},
                           {"frames", t.stats.frames},
                           {"frames_per_s", t.stats.frames / t.wall_s},
                           {"simulated_s", t.stats.simulated_s},
                           {"realtime_factor", t.stats.simulated_s / t.wall_s}};
  if (t.stats.solve_s > 0)
    timing["solve_s"] = t.stats.solve_s, timing["solve_fraction"] = t.stats.solve_s / t.wall_s;
  for (const auto& [label, ms] : t.stats.detector_ms_per_frame)
    timing["detector_ms_per_frame"][label] = ms;
  if (sc.frame_cache)
    timing["frame_cache"] = {{"dir", sc.frame_cache->dir()},
                             {"trials_read", sc.frame_cache->trials_read()},
                             {"trials_rendered_and_stored", sc.frame_cache->trials_written()}};
  WriteJson(dir.Path("timing.json"), timing);
  for (const auto& [name, write] : t.stats.artifacts) write(dir.Path(name));
  dir.Commit();
}

int CmdRun(const std::string& path, const std::string& out, std::optional<uint64_t> seed,
           int threads, bool progress, const std::string& frame_cache) {
  RecoverOutput(out);
  Scenario sc = LoadScenario(path);
  if (seed) sc.seed = *seed;
  OutputDir dir(out, sc.inputs);  // refused or unwritable: before any work
  sc.frame_cache = OpenFrameCache(frame_cache, out);
  const Timed t = RunTimed(sc, threads, progress);
  WriteRunOutputs(dir, sc, t, threads);
  for (const auto& [k, v] : t.metrics) std::printf("%-36s %.6g\n", k.c_str(), v);
  std::printf("wrote %s/metrics.json (%d frames in %.2f s, realtime factor %.1f)\n",
              dir.target().c_str(), t.stats.frames, t.wall_s, t.stats.simulated_s / t.wall_s);
  PrintFrameCache(sc.frame_cache.get());
  return 0;
}

int CmdRender(const std::string& path, const std::string& out, std::optional<uint64_t> seed,
              int frames, int threads, bool progress) {
  RecoverOutput(out);
  Scenario sc = LoadScenario(path);
  if (seed) sc.seed = *seed;
  ThreadPool pool(threads);
  OutputDir dir(out, sc.inputs);
  const int n = RenderExperiment(sc, frames, pool, dir, progress);
  dir.Commit();
  std::printf("wrote %d frame%s to %s\n", n, n == 1 ? "" : "s", dir.target().c_str());
  return 0;
}

int CmdRegress(const std::string& golden_dir, const std::string& scenario_dir,
               const std::string& junit, const std::string& out, int threads, bool progress) {
  std::vector<Golden> goldens;
  for (const auto& f : FilesIn(golden_dir, ".json")) goldens.push_back(LoadGolden(f.string()));
  if (goldens.empty()) throw InputError(golden_dir, "no golden files (*.json)");
  std::vector<Scenario> scenarios;
  for (size_t i = 0; i < goldens.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (goldens[i].scenario == goldens[j].scenario)
        throw InputError(goldens[i].file, "golden for scenario '" + goldens[i].scenario +
                                              "', which " + goldens[j].file +
                                              " already checks: one golden per scenario");
  for (const auto& g : goldens) {
    const fs::path p = fs::path(scenario_dir) / (g.scenario + ".yaml");
    if (!fs::exists(p))
      throw InputError(g.file, "golden for '" + g.scenario + "' but no " + p.string());
    scenarios.push_back(LoadScenario(p.string()));
    if (scenarios.back().name != g.scenario)
      throw InputError(p.string(), "scenario is named '" + scenarios.back().name +
                                       "', golden expects '" + g.scenario + "'");
  }
  // Every output is checked (and its partial created) before any work.
  std::vector<std::string> inputs;
  for (const auto& g : goldens) inputs.push_back(g.file);
  for (const auto& sc : scenarios) inputs.insert(inputs.end(), sc.inputs.begin(), sc.inputs.end());
  std::unique_ptr<OutputFile> junit_file;
  if (!junit.empty())
    junit_file = std::make_unique<OutputFile>(junit, [](const std::string& head) {
      return head.rfind(std::string(kJunitHeader) + kJunitSignature, 0) ==
             0;  // starts like what regress writes
    });
  std::vector<std::unique_ptr<OutputDir>> dirs;
  if (!out.empty())
    for (const auto& sc : scenarios)
      dirs.push_back(std::make_unique<OutputDir>((fs::path(out) / sc.name).string(), inputs));
  std::vector<Verdict> all;
  std::map<std::string, double> seconds;
  std::vector<Timed> runs;  // outputs are committed only once every scenario ran
  for (size_t i = 0; i < goldens.size(); ++i) {
    const Timed t = RunTimed(scenarios[i], threads, progress);
    seconds[goldens[i].scenario] = t.wall_s;
    if (!out.empty()) runs.push_back(t);
    const auto v = Compare(goldens[i], t.metrics);
    all.insert(all.end(), v.begin(), v.end());
  }
  for (size_t i = 0; i < runs.size(); ++i)
    WriteRunOutputs(*dirs[i], scenarios[i], runs[i], threads);
  std::fputs(FormatVerdictTable(all).c_str(), stdout);
  int failed = 0, improved = 0;
  for (const auto& v : all) failed += v.failed(), improved += v.verdict == "improved";
  std::printf("%zu scenarios, %zu metrics: %d regressed or missing, %d improved beyond tolerance\n",
              goldens.size(), all.size(), failed, improved);
  std::printf("regress: %zu passed, %d failed\n", all.size() - failed, failed);
  if (junit_file) {
    std::ofstream f(junit_file->partial());
    f << JunitXml(all, seconds);
    f.close();
    if (!f) throw InputError(junit, "cannot write");
    junit_file->Commit();
  }
  return failed ? 1 : 0;
}

// The parametric hand as a skinned glTF, written whole or not at all.
int CmdMakeHand(const std::string& out, const HandOptions& o) {
  std::string err = o.Validate();
  for (const auto& [field, flag] :
       {std::pair<std::string, std::string>{"capsule_segments", "--segments"},
        {"finger_width_scale", "--finger-width"},
        {"hand scale", "--scale"}})
    if (err.rfind(field, 0) == 0) err = flag + err.substr(field.size());
  if (!err.empty()) throw InputError("make-hand", err);
  const fs::path target(out);
  const std::string ext = target.extension().string();
  if (ext != ".glb" && ext != ".gltf") throw InputError(out, "expected a .glb or .gltf file name");
  OutputFile file(out, [](const std::string& head) {
    // asset.generator exactly "procamsim" (compact in .glb, pretty in .gltf).
    return head.find(std::string("\"generator\":\"") + kGltfSignature + "\"") !=
               std::string::npos ||
           head.find(std::string("\"generator\": \"") + kGltfSignature + "\"") != std::string::npos;
  });
  try {
    SaveSkinnedGltf(MakeSkinnedHand(o), file.partial(), ext == ".glb");
  } catch (const AssetError& e) {
    throw InputError(out, std::string("cannot write: ") + e.what());
  }
  file.Commit();
  std::printf("wrote %s (%s hand, scale %g, 21 joints)\n", out.c_str(), o.right ? "right" : "left",
              o.scale);
  return 0;
}

// What the registries hold: experiments, depth models, touch detectors.
std::string RegistryText() {
  std::string s = "experiments:\n";
  auto row = [&](const std::string& name, const std::string& summary) {
    char line[64];
    std::snprintf(line, sizeof line, "  %-22s ", name.c_str());
    s += line + summary + "\n";
  };
  for (const auto& e : Experiments()) row(e.name, e.summary);
  s += "depth models (rig.depth_camera.model):\n";
  for (const auto& m : DepthModels()) row(m.name, m.summary);
  s += "touch detectors (poi_click trials.detectors):\n";
  for (const auto& d : TouchDetectors()) row(d.name, d.summary);
  return s;
}

int CmdList(const std::string& scenario_dir, bool dir_given) {
  if (!dir_given &&
      !fs::is_directory(
          scenario_dir)) {  // outside a checkout (an installed procamsim): the registries only
    std::printf("(no %s/ here: pass --scenarios DIR for the scenario catalogue)\n\n%s",
                scenario_dir.c_str(), RegistryText().c_str());
    return 0;
  }
  for (const auto& f : FilesIn(scenario_dir, ".yaml")) {
    const Scenario sc = LoadScenario(f.string());
    std::printf("%-32s %-16s %s\n", sc.name.c_str(), sc.experiment.c_str(), sc.description.c_str());
  }
  std::printf("\n%s", RegistryText().c_str());
  return 0;
}

int CmdScore(const std::string& path, const std::string& events, const std::string& out,
             std::optional<uint64_t> seed, int threads) {
  if (!out.empty()) RecoverOutput(out);
  Scenario sc = LoadScenario(path);
  if (seed) sc.seed = *seed;
  const ExperimentKind* k = FindExperiment(sc.experiment);
  if (!k || !k->score)
    throw InputError(sc.file,
                     "experiment " + sc.experiment + " has no event log to score (poi_click has)");
  sc.inputs.push_back(events);
  std::unique_ptr<OutputDir> dir;
  if (!out.empty()) dir = std::make_unique<OutputDir>(out, sc.inputs);
  ThreadPool pool(threads);
  Metrics metrics;
  try {
    metrics = k->score(sc, pool, events);
  } catch (const std::invalid_argument& e) {
    // "line N: ..." from the scorer -> events:N.
    const std::string what = e.what();
    if (what.rfind("line ", 0) == 0 && what.find(": ") != std::string::npos)
      throw InputError(events + ":" + what.substr(5, what.find(": ") - 5),
                       what.substr(what.find(": ") + 2));
    throw InputError(events, what);
  }
  for (const auto& [name, v] : metrics)
    if (!std::isfinite(v)) throw std::runtime_error("metric " + name + " is not finite");
  if (dir) {
    WriteJson(dir->Path("metrics.json"), MetricsJson(sc, metrics));
    dir->Commit();
  }
  for (const auto& [name, v] : metrics) std::printf("%-36s %.6g\n", name.c_str(), v);
  if (dir) std::printf("wrote %s/metrics.json\n", dir->target().c_str());
  return 0;
}

// "K/N" with 1 <= K <= N <= 100000.
std::pair<int, int> ParseShard(const std::string& text) {
  const size_t slash = text.find('/');
  auto num = [&](const std::string& s) {
    if (s.empty() || s.size() > 6 || s.find_first_not_of("0123456789") != std::string::npos)
      throw InputError("--shard", "expected K/N (e.g. 2/4), got '" + text + "'");
    return std::stoi(s);
  };
  if (slash == std::string::npos)
    throw InputError("--shard", "expected K/N (e.g. 2/4), got '" + text + "'");
  const int k = num(text.substr(0, slash)), n = num(text.substr(slash + 1));
  if (k < 1 || k > n || n > 100000)
    throw InputError("--shard", "expected K/N with 1 <= K <= N <= 100000, got '" + text + "'");
  return {k, n};
}

int CmdSweep(const std::string& path, const std::string& out, const std::string& shard_text,
             bool check, int threads, bool progress, const std::string& frame_cache) {
  const auto [k, n] = shard_text.empty() ? std::pair<int, int>{1, 1} : ParseShard(shard_text);
  const SweepPlan plan = LoadSweep(path);
  int shared = 0;
  for (const auto& u : plan.units) shared += u.shared && u.points.size() > 1;
  auto count = [](size_t n, const char* one, const char* many) {
    return std::to_string(n) + " " + (n == 1 ? one : many);
  };
  std::printf("%s: %s x %s in %s (%s)\n", plan.name.c_str(),
              count(plan.points.size(), "point", "points").c_str(),
              count(plan.seeds.size(), "seed", "seeds").c_str(),
              count(plan.units.size(), "unit", "units").c_str(),
              count(size_t(shared), "shared run", "shared runs").c_str());
  // Shards past the unit count have nothing to run: say so (a shared run is one unit).
  if (size_t(n) > plan.units.size())
    std::fprintf(stderr,
                 "procamsim: warning: %d shards for %s: shards %zu..%d have nothing to run "
                 "(points that share a run are one unit; give more seeds or fewer shards)\n",
                 n, count(plan.units.size(), "unit", "units").c_str(), plan.units.size() + 1, n);
  if (check) {  // the points (the first 50) and the units this shard would run
    for (size_t i = 0; i < plan.points.size() && i < 50; ++i) {
      std::string line = plan.points[i].part.empty() ? "" : "(" + plan.points[i].part + ")";
      for (size_t a = 0; a < plan.parameters.size(); ++a)
        if (!plan.points[i].values[a].empty())
          line +=
              (line.empty() ? "" : ", ") + plan.parameters[a] + " = " + plan.points[i].values[a];
      std::printf("  point %zu: %s\n", i, line.c_str());
    }
    if (plan.points.size() > 50) std::printf("  ... %zu more points\n", plan.points.size() - 50);
    int mine = 0;
    for (size_t u = 0; u < plan.units.size(); ++u) mine += int(u % size_t(n)) == k - 1;
    std::printf("shard %d/%d would run %d of the %zu units\n", k, n, mine, plan.units.size());
    return 0;
  }
  if (out.empty()) throw InputError("--out", "required (or --check: only check the sweep)");
  const auto cache = OpenFrameCache(frame_cache, out);
  const SweepRunReport r = RunSweep(plan, out, k, n, threads, progress, cache);
  std::printf(
      "shard %d/%d: ran %d unit%s, %d already done, %d not done by other shards yet (%.2f s)\n", k,
      n, r.run, r.run == 1 ? "" : "s", r.skipped, r.other_shards, r.wall_s);
  PrintFrameCache(cache.get());
  if (r.memory_trials_kept + r.memory_trials_over_budget > 0)
    std::printf(
        "frames shared in memory by units that differ only in algorithm keys: %d trial%s "
        "read, %d rendered and kept%s\n",
        r.memory_trials_read, r.memory_trials_read == 1 ? "" : "s", r.memory_trials_kept,
        r.memory_trials_over_budget
            ? (", " + std::to_string(r.memory_trials_over_budget) + " not kept (over " +
               std::to_string(kSweepMemoryBytes >> 30) + " GiB)")
                  .c_str()
            : "");
  if (r.complete)
    std::printf("wrote %s/results.csv, summary.json%s\n", out.c_str(),
                plan.curve_x.empty() ? "" : " and curve.csv");
  else
    std::printf(
        "%s not done yet: run the other shards, then procamsim merge\n",
        (r.missing == 1 ? std::string("1 unit is") : std::to_string(r.missing) + " units are")
            .c_str());
  return 0;
}

int CmdReport(const std::string& dir, const std::string& out) {
  OutputFile file(out, [](const std::string& head) {
    return head.rfind("<!DOCTYPE html>\n<!-- procamsim report -->\n", 0) == 0;
  });
  ReportSummary sum;
  const std::string html = BuildReport(dir, &sum);
  WriteText(file.partial(), html);
  file.Commit();
  std::printf(
      "wrote %s (%d scenario runs, %d sweeps, %d paper rows, %d plots, %d frames; %zu bytes)\n",
      out.c_str(), sum.scenarios, sum.sweeps, sum.paper_rows, sum.plots, sum.frames, html.size());
  return 0;
}

int CmdMerge(const std::vector<std::string>& dirs, const std::string& out) {
  const int units = MergeSweeps(dirs, out);
  std::printf(
      "merged %d unit%s into %s (results.csv, summary.json and, with a curve:, "
      "curve.csv)\n",
      units, units == 1 ? "" : "s", out.c_str());
  return 0;
}

}  // namespace

int RunCli(int argc, const char* const* argv) {
  CLI::App app{
      "procamsim: simulate projector-camera rigs and score the real algorithms against ground "
      "truth"};
  app.require_subcommand(1);
  app.footer("\n" + RegistryText());
  app.fallthrough();  // global flags may also follow the subcommand
  int threads = DefaultThreads();
  bool no_progress = false, progress_lines = false;
  app.add_option("--threads", threads, "worker threads (results do not depend on it)")
      ->check(CLI::Range(1, 256));
  CLI::Option* quiet = app.add_flag("--no-progress", no_progress, "no progress on stderr");
  app.add_flag("--progress", progress_lines,
               "progress on stderr even when it is not a terminal (a line every 5 s)")
      ->excludes(quiet);

  std::string scenario, out, seed_text;
  std::optional<uint64_t> seed;
  auto* run =
      app.add_subcommand("run", "run a scenario, write DIR/metrics.json and DIR/timing.json");
  run->add_option("scenario", scenario, "scenario YAML file")->required();
  run->add_option("--out", out,
                  "output directory (written on success: a new one, one procamsim wrote before "
                  "(replaced), or an empty one you made (filled in place))")
      ->required();
  run->add_option("--seed", seed_text, "override the scenario's seed (0 .. 2^63-1)");
  std::string frame_cache;
  const char* frame_cache_help =
      "on-disk frame cache: trials whose frames depend only on the world are read from it, or "
      "rendered and stored (a new or empty directory, or a cache procamsim made; see the "
      "README: The frame cache)";
  run->add_option("--frame-cache", frame_cache, frame_cache_help);
  run->add_option("--threads", threads, "worker threads (results do not depend on it)")
      ->check(CLI::Range(1, 256));

  int frames = -1;
  auto* render = app.add_subcommand(
      "render", "write a scenario's frames (depth and colour images with their truth; see the README)");
  render->add_option("scenario", scenario, "scenario YAML file")->required();
  render
      ->add_option("--out", out,
                   "output directory (written on success: a new one, one procamsim wrote before "
                   "(replaced), or an empty one you made (filled in place))")
      ->required();
  render->add_option("--frames", frames, "number of frames (default: all)")
      ->check(CLI::Validator(
          [](std::string& v) {
            return v.find_first_not_of("0123456789") == std::string::npos && !v.empty() &&
                           v.size() <= 7
                       ? std::string()
                       : "expected a whole number of frames in [0, 9999999], got '" + v + "'";
          },
          "FRAMES"));
  render->add_option("--threads", threads, "worker threads")->check(CLI::Range(1, 256));
  render->add_option("--seed", seed_text,
                     "override the scenario's seed, as run --seed (0 .. 2^63-1)");

  std::string golden_dir = "golden", scenario_dir = "scenarios", junit;
  auto* regress = app.add_subcommand(
      "regress", "run every scenario with a golden file and compare; exit 1 on regression");
  regress->add_option("--golden", golden_dir, "directory of golden JSON files");
  regress->add_option("--scenarios", scenario_dir, "directory of scenario YAML files");
  regress->add_option("--junit", junit, "also write JUnit XML here");
  std::string regress_out;
  regress->add_option("--out", regress_out,
                      "also write each scenario's metrics.json and timing.json to DIR/<scenario>/");
  regress->add_option("--threads", threads, "worker threads")->check(CLI::Range(1, 256));

  HandOptions hand;
  bool left = false;
  auto* make_hand = app.add_subcommand(
      "make-hand", "write the parametric hand as a skinned glTF (21-joint skeleton)");
  make_hand->add_option("--out", out, "output file, .glb or .gltf")->required();
  make_hand->add_flag("--left", left, "a left hand (default right)");
  make_hand->add_option("--scale", hand.scale, "global scale: adult 1.0, child ~0.7");
  make_hand->add_option("--finger-width", hand.finger_width_scale, "finger radius multiplier");
  make_hand->add_option("--segments", hand.capsule_segments, "tessellation around each capsule");

  std::string events;
  auto* score = app.add_subcommand(
      "score",
      "score an event log (from run's events.jsonl or any tool) as run scores its detectors");
  score->add_option("scenario", scenario, "scenario YAML file")->required();
  score
      ->add_option("--events", events,
                   "events .jsonl: one JSON object per event (docs/protocol.md)")
      ->required();
  score->add_option("--out", out, "also write DIR/metrics.json (replaced whole on success)");
  score->add_option("--seed", seed_text,
                    "the seed the events were made with, as run --seed (0 .. 2^63-1)");
  score->add_option("--threads", threads, "worker threads")->check(CLI::Range(1, 256));

  std::string shard;
  auto* sweep = app.add_subcommand(
      "sweep", "run a parameter sweep over a base scenario (DIR/results.csv, DIR/summary.json)");
  sweep->add_option("sweep", scenario, "sweep YAML file (see the README: Sweeps)")->required();
  sweep->add_option("--out", out,
                    "sweep directory: new, empty, or this sweep's own (finished units are kept "
                    "and skipped); required unless --check");
  bool sweep_check = false;
  sweep->add_flag("--check", sweep_check, "check the sweep and print its plan; run nothing");
  sweep->add_option("--shard", shard, "run every N-th unit only: K/N (1 <= K <= N)");
  sweep->add_option("--frame-cache", frame_cache, frame_cache_help);
  sweep->add_option("--threads", threads, "worker threads (results do not depend on it)")
      ->check(CLI::Range(1, 256));
  std::vector<std::string> merge_dirs;
  auto* merge = app.add_subcommand(
      "merge", "combine the directories of a sharded sweep into one (byte-identical to one run)");
  merge->add_option("dirs", merge_dirs, "sweep directories (the shards)")->required();
  merge->add_option("--out", out, "merged sweep directory")->required();

  std::string report_dir;
  auto* report = app.add_subcommand(
      "report",
      "one self-contained HTML report of a run, regress --out, render or sweep directory");
  report->add_option("dir", report_dir, "the directory to report")->required();
  report->add_option("--out", out, "the HTML file (replaced only if procamsim wrote it)")
      ->required();

  auto* list = app.add_subcommand(
      "list", "print the scenario catalogue, the experiments, depth models and touch detectors");
  auto* list_dir =
      list->add_option("--scenarios", scenario_dir, "directory of scenario YAML files");

  // The first word that is not a global flag (or its value) must name a command.
  int word = 1;
  while (word < argc && argv[word][0] == '-')
    word += std::string(argv[word]) == "--threads" ? 2 : 1;
  if (word < argc) {
    std::vector<std::string> known;
    for (const auto* sub : app.get_subcommands([](const CLI::App*) { return true; }))
      known.push_back(sub->get_name());
    if (std::find(known.begin(), known.end(), argv[word]) == known.end()) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      const std::string hint = DidYouMean(argv[word], known);
      std::fprintf(stderr, "procamsim: error: unknown command '%s'%s (known: %s)\n", argv[word],
                   hint.empty() ? "" : (" (did you mean '" + hint + "'?)").c_str(), list.c_str());
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::string msg = e.what();
    for (auto& c : msg)
      if (c == '\n') c = ' ';
    std::fprintf(stderr, "procamsim: error: %s (see procamsim --help)\n", msg.c_str());
    return 2;
  }
  // On a terminal by default; a log (CI, a batch job) gets it with --progress.
  const bool progress = !no_progress && (progress_lines || isatty(2));
  SilenceLibraryLogs();
  try {
    // `--out --progress` takes the flag as the path: refused, not written.
    for (const std::string* o : {&out, &regress_out})
      if (!o->empty() && (*o)[0] == '-')
        throw InputError("--out", "'" + *o + "' looks like an option, not a path (give ./" + *o +
                                      " for a name that starts with '-')");
    if (!seed_text.empty()) {
      // 0 .. 2^63-1, as in scenario files; no wrapping of -1 or 2^64.
      const bool digits =
          seed_text.find_first_not_of("0123456789") == std::string::npos && seed_text.size() <= 19;
      if (!digits || (seed_text.size() == 19 && seed_text > "9223372036854775807"))
        throw InputError("--seed", "expected a whole number in [0, 9223372036854775807], got '" +
                                       seed_text + "'");
      seed = std::stoull(seed_text);
    }
    if (*run) return CmdRun(scenario, out, seed, threads, progress, frame_cache);
    if (*render) return CmdRender(scenario, out, seed, frames, threads, progress);
    if (*regress)
      return CmdRegress(golden_dir, scenario_dir, junit, regress_out, threads, progress);
    if (*sweep) return CmdSweep(scenario, out, shard, sweep_check, threads, progress, frame_cache);
    if (*merge) return CmdMerge(merge_dirs, out);
    if (*report) return CmdReport(report_dir, out);
    if (*list) return CmdList(scenario_dir, list_dir->count() > 0);
    if (*score) return CmdScore(scenario, events, out, seed, threads);
    if (*make_hand) {
      hand.right = !left;
      return CmdMakeHand(out, hand);
    }
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s\n", OneLine(e.what()).c_str());
    return 2;
  } catch (const fs::filesystem_error& e) {
    std::fprintf(stderr, "procamsim: error: %s\n", OneLine(e.what()).c_str());
    return 2;
  } catch (const std::exception& e) {  // a bug, not bad input: still one line, no core dump
    std::string msg = e.what();
    for (auto& c : msg)
      if (c == '\n') c = ' ';
    std::fprintf(stderr, "procamsim: internal error: %s\n", msg.c_str());
    return 1;
  }
  return 2;
}

}  // namespace procamsim
