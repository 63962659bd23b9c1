#include "eval/frame_cache.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <limits>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "eval/experiment.h"
#include "eval/input_error.h"
#include "eval/poi_click.h"
#include "eval/scenario.h"
#include "sim/thread_pool.h"

namespace procamsim {
namespace {

namespace fs = std::filesystem;

class FrameCacheTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("procamsim_frame_cache_test_" +
             std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path root_;
};

std::vector<cv::Mat1w> Frames(int n, cv::Size size, int seed) {
  std::vector<cv::Mat1w> out;
  cv::RNG rng{uint64_t(seed)};
  for (int i = 0; i < n; ++i) {
    cv::Mat1w f(size);
    rng.fill(f, cv::RNG::UNIFORM, 0, 65536);
    f(cv::Rect(0, 0, size.width / 2, size.height / 2)) = 1000 + i;  // some runs, some noise
    out.push_back(f);
  }
  return out;
}

bool Equal(const std::vector<cv::Mat1w>& a, const std::vector<cv::Mat1w>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i].size() != b[i].size() || cv::countNonZero(a[i] != b[i]) != 0) return false;
  return true;
}

TEST(CodeIdentityTest, IsA128BitHexHash) {
  EXPECT_EQ(CodeIdentity().size(), 32u);
  EXPECT_EQ(CodeIdentity().find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_NE(CodeIdentity(), Hash128().Hex());  // something was hashed
}

TEST_F(FrameCacheTest, ATrialReadsBackAsItWasStored) {
  const FrameCache cache((root_ / "c").string());
  EXPECT_FALSE(fs::exists(root_ / "c"));  // made by the first entry
  const auto frames = Frames(5, {37, 23}, 1);
  EXPECT_FALSE(cache.Read("k", 3, 5, {37, 23}));  // absent: no entry, no warning
  cache.Write("k", 3, frames);
  EXPECT_TRUE(fs::is_regular_file(root_ / "c" / kFrameCacheMarker));
  const auto back = cache.Read("k", 3, 5, {37, 23});
  ASSERT_TRUE(back);
  EXPECT_TRUE(Equal(*back, frames));
  EXPECT_EQ(cache.trials_written(), 1);
  EXPECT_EQ(cache.trials_read(), 1);
  // Another key or trial is another entry; a different count or size is refused.
  EXPECT_FALSE(cache.Read("k2", 3, 5, {37, 23}));
  EXPECT_FALSE(cache.Read("k", 3, 4, {37, 23}));
  EXPECT_FALSE(cache.Read("k", 3, 5, {23, 37}));
  // An entry copied to another trial's name, or another key's, is not read.
  fs::create_directories(root_ / "c" / "k2");
  fs::copy_file(root_ / "c" / "k" / "t000003.frames", root_ / "c" / "k" / "t000004.frames");
  fs::copy_file(root_ / "c" / "k" / "t000003.frames", root_ / "c" / "k2" / "t000003.frames");
  EXPECT_FALSE(cache.Read("k", 4, 5, {37, 23}));
  EXPECT_FALSE(cache.Read("k2", 3, 5, {37, 23}));
  // A cache opened again (a later run) reads it.
  const FrameCache again((root_ / "c").string());
  EXPECT_TRUE(again.Read("k", 3, 5, {37, 23}));
}

TEST_F(FrameCacheTest, ImagesOfAnyTypeReadBackBitForBitInMemoryWithinItsBudget) {
  cv::RNG rng(5);
  cv::Mat3b colour(31, 17);
  cv::Mat1f z(9, 11);
  cv::Mat1w ids(9, 11);
  rng.fill(colour, cv::RNG::UNIFORM, 0, 256);
  rng.fill(z, cv::RNG::NORMAL, 1.0, 0.3);
  rng.fill(ids, cv::RNG::UNIFORM, 0, 5);
  z(2, 3) = std::numeric_limits<float>::quiet_NaN();  // NaN and -0 kept as bits
  z(4, 4) = -0.0f;
  const std::vector<cv::Mat> images = {colour, z, ids(cv::Rect(1, 1, 5, 4))};  // a view too
  const std::vector<ImageShape> shapes = {{CV_8UC3, 31, 17}, {CV_32FC1, 9, 11}, {CV_16UC1, 4, 5}};
  const auto same = [&](const std::vector<cv::Mat>& back) {
    if (back.size() != images.size()) return false;
    for (size_t i = 0; i < back.size(); ++i) {
      const cv::Mat a = images[i].clone(), b = back[i];
      if (a.type() != b.type() || a.size() != b.size() ||
          std::memcmp(a.data, b.data, a.total() * a.elemSize()) != 0)
        return false;
    }
    return true;
  };
  const FrameCache disk((root_ / "c").string());
  disk.Write("k", 7, images);
  const auto from_disk = disk.Read("k", 7, shapes);
  ASSERT_TRUE(from_disk);
  EXPECT_TRUE(same(*from_disk));
  auto wrong = shapes;
  wrong[1].type = CV_32FC2;
  EXPECT_FALSE(disk.Read("k", 7, wrong));  // another shape: not read
  wrong = shapes;
  wrong.pop_back();
  EXPECT_FALSE(disk.Read("k", 7, wrong));  // another count
  // In memory: the same bytes, nothing on disk, the budget shared and given back.
  const auto budget = std::make_shared<std::atomic<int64_t>>(int64_t(1) << 20);
  {
    const auto memory = FrameCache::InMemory(budget);
    EXPECT_TRUE(memory->in_memory());
    EXPECT_EQ(memory->dir(), "");
    EXPECT_FALSE(memory->Read("k", 7, shapes));
    memory->Write("k", 7, images);
    const auto back = memory->Read("k", 7, shapes);
    ASSERT_TRUE(back);
    EXPECT_TRUE(same(*back));
    EXPECT_LT(budget->load(), int64_t(1) << 20);
    const auto tight = FrameCache::InMemory(std::make_shared<std::atomic<int64_t>>(100));
    tight->Write("k", 7, images);  // over its budget: not kept, counted
    EXPECT_FALSE(tight->Read("k", 7, shapes));
    EXPECT_EQ(tight->trials_over_budget(), 1);
    EXPECT_EQ(tight->trials_written(), 0);
  }
  EXPECT_EQ(budget->load(), int64_t(1) << 20);
}

TEST_F(FrameCacheTest, ADamagedEntryIsNotReadAndIsReplacedByTheNextWrite) {
  const FrameCache cache((root_ / "c").string());
  const auto frames = Frames(4, {64, 48}, 2);
  cache.Write("k", 0, frames);
  const fs::path entry = root_ / "c" / "k" / "t000000.frames";
  ASSERT_TRUE(fs::is_regular_file(entry));
  std::string bytes;
  {
    std::ifstream in(entry, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    bytes = s.str();
  }
  const auto damaged = [&](const std::string& b) {
    std::ofstream(entry, std::ios::binary | std::ios::trunc) << b;
    return !cache.Read("k", 0, 4, {64, 48});
  };
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x10;
  EXPECT_TRUE(damaged(flipped));                              // checksum
  EXPECT_TRUE(damaged(bytes.substr(0, bytes.size() - 9)));    // truncated
  EXPECT_TRUE(damaged(bytes + "xx"));                         // trailing bytes
  EXPECT_TRUE(damaged(""));                                   // empty
  EXPECT_TRUE(damaged(std::string(bytes.size() * 40, 'z')));  // too large for 4 frames
  EXPECT_EQ(cache.trials_read(), 0);
  cache.Write("k", 0, frames);
  const auto back = cache.Read("k", 0, 4, {64, 48});
  ASSERT_TRUE(back);
  EXPECT_TRUE(Equal(*back, frames));
}

TEST_F(FrameCacheTest, OnlyANewAnEmptyOrAMarkedDirectoryIsACache) {
  std::ofstream(root_ / "file") << "mine";
  EXPECT_THROW(FrameCache((root_ / "file").string()), InputError);
  EXPECT_EQ(fs::file_size(root_ / "file"), 4u);
  fs::create_directories(root_ / "full");
  std::ofstream(root_ / "full" / "notes.txt") << "mine";
  try {
    FrameCache c((root_ / "full").string());
    ADD_FAILURE() << "a foreign directory was taken";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no .procamsim-frame-cache marker"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(root_ / "full" / kFrameCacheMarker));  // nothing written there
  // The same through a missing folder and "..", or a trailing separator.
  EXPECT_THROW(FrameCache((root_ / "full" / "missing" / "..").string()), InputError);
  EXPECT_THROW(FrameCache((root_ / "full").string() + "/"), InputError);
  EXPECT_FALSE(fs::exists(root_ / "full" / "missing"));
  // A marker must be procamsim's: not a link to some file, not another text.
  fs::create_symlink(root_ / "full" / "notes.txt", root_ / "full" / kFrameCacheMarker);
  EXPECT_THROW(FrameCache((root_ / "full").string()), InputError);
  fs::remove(root_ / "full" / kFrameCacheMarker);
  std::ofstream(root_ / "full" / kFrameCacheMarker) << "my own notes\n";
  EXPECT_THROW(FrameCache((root_ / "full").string()), InputError);
  // Nor procamsim's first line alone: the whole text.
  std::ofstream(root_ / "full" / kFrameCacheMarker)
      << "This directory is a procamsim frame cache: rendered frames (depth, colour, their "
         "truth),\n";
  EXPECT_THROW(FrameCache((root_ / "full").string()), InputError);
  // Nor a new one under a file.
  EXPECT_THROW(FrameCache((root_ / "file" / "sub").string()), InputError);
  fs::create_directories(root_ / "empty");
  const FrameCache empty((root_ / "empty").string());
  empty.Write("k", 0, Frames(1, {4, 4}, 5));
  EXPECT_TRUE(fs::is_regular_file(root_ / "empty" / kFrameCacheMarker));
  const FrameCache fresh((root_ / "new" / "deeper").string());
  EXPECT_EQ(fresh.dir(), (fs::absolute(root_) / "new" / "deeper").string());
  EXPECT_FALSE(fs::exists(root_ / "new"));
  fresh.Write("k", 0, Frames(1, {4, 4}, 5));
  EXPECT_TRUE(fs::is_regular_file(root_ / "new" / "deeper" / kFrameCacheMarker));
  EXPECT_TRUE(FrameCache((root_ / "new" / "deeper").string()).Read("k", 0, 1, {4, 4}));
  // A key directory that is a link (a shared cache): not written through.
  fs::create_directories(root_ / "victim");
  std::ofstream(root_ / "victim" / "t000000.frames") << "precious";
  fs::create_symlink(root_ / "victim", root_ / "new" / "deeper" / "k2");
  fresh.Write("k2", 0, Frames(1, {4, 4}, 5));
  fresh.Write("k2", 1, Frames(1, {4, 4}, 5));
  std::ifstream victim(root_ / "victim" / "t000000.frames");
  std::string text;
  std::getline(victim, text);
  EXPECT_EQ(text, "precious");
  EXPECT_FALSE(fs::exists(root_ / "victim" / "t000001.frames"));
  EXPECT_EQ(std::distance(fs::directory_iterator(root_ / "victim"), fs::directory_iterator()), 1);
}

// The key: a mesh's external buffer is an input (its bytes change the key);
// the files' bytes count, not how their paths are spelled; an algorithm key
// that leaves its map empty takes the map along.
TEST_F(FrameCacheTest, TheKeyHashesEveryFileReadByItsBytes) {
  const fs::path d = root_ / "s";
  fs::create_directories(d);
  std::ofstream(d / "tri.gltf")
      << R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
         R"("meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"accessors":[{"bufferView":0,)"
         R"("componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[0.1,0.1,0]}],)"
         R"("bufferViews":[{"buffer":0,"byteLength":36}],"buffers":[{"uri":"tri.bin","byteLength":36}]})";
  const auto write_bin = [&](float s) {
    const float v[9] = {0, 0, 0, s, 0, 0, 0, s, 0};
    std::ofstream(d / "tri.bin", std::ios::binary)
        .write(reinterpret_cast<const char*>(v), sizeof v);
  };
  write_bin(0.1f);
  YAML::Node tree = YAML::LoadFile("scenarios/tabletop_fingertips.yaml");
  tree["world"]["objects"].push_back(
      YAML::Load("{type: mesh, id: 7, file: tri.gltf, position_m: [0.3, 0.3, 0.001]}"));
  const std::string file = (d / "s.yaml").string();
  std::ofstream(file) << YAML::Dump(tree);
  const Scenario a = LoadScenario(file);
  EXPECT_NE(
      std::find_if(a.inputs.begin(), a.inputs.end(),
                   [](const std::string& p) { return p.find("tri.bin") != std::string::npos; }),
      a.inputs.end());
  const std::string key = FramesKey(a, "x");
  EXPECT_EQ(FramesKey(LoadScenario((d / "." / "s.yaml").string()), "x"), key);  // spelled otherwise
  write_bin(0.05f);
  EXPECT_NE(FramesKey(LoadScenario(file), "x"), key);  // the buffer changed
  // aruco_ambient has no trials.aruco: setting only its algorithm keys is the same frames.
  YAML::Node ar = YAML::LoadFile("scenarios/aruco_ambient.yaml");
  const std::string plain = LoadScenarioFromTree(ar, "scenarios/aruco_ambient.yaml").frames_text;
  ar["trials"]["aruco"] = YAML::Load("{ransac_threshold_px: 3, stable_frames: 7}");
  EXPECT_EQ(LoadScenarioFromTree(ar, "scenarios/aruco_ambient.yaml").frames_text, plain);
  ar["trials"]["aruco"]["marker_px"] = 150;  // a world key beside them: other frames
  EXPECT_NE(LoadScenarioFromTree(ar, "scenarios/aruco_ambient.yaml").frames_text, plain);
}

TEST_F(FrameCacheTest, AKilledWritersPartialIsRemovedOthersAreLeft) {
  const FrameCache cache((root_ / "c").string());
  cache.Write("other", 0, Frames(1, {8, 8}, 3));  // the cache is made
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);  // a pid that is gone
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  std::string h(host);
  for (char& c : h)
    if (c == '/' || c == '-') c = '_';
  fs::create_directories(root_ / "c" / "k");
  const fs::path dead =
      root_ / "c" / "k" / (".t000001.frames.partial-" + h + "-" + std::to_string(child));
  const fs::path live = root_ / "c" / "k" / (".t000002.frames.partial-" + h + "-1");
  const fs::path other =
      root_ / "c" / "k" / (".t000003.frames.partial-elsewhere-" + std::to_string(child));
  const fs::path foreign =
      root_ / "c" / "k" / (".t000004.frames.partial-" + h + "-" + std::to_string(child));
  std::string key_field = "k";
  key_field.resize(64, ' ');
  const std::string ours = kFrameCacheMagic + key_field + "half an entry";
  for (const auto& p : {dead, live, other}) std::ofstream(p) << ours;
  std::ofstream(foreign) << "a dead pid's name, not procamsim's bytes";
  cache.Write("k", 0, Frames(1, {8, 8}, 3));
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(live));     // pid 1 lives
  EXPECT_TRUE(fs::exists(other));    // another host's: not ours to judge
  EXPECT_TRUE(fs::exists(foreign));  // not what procamsim writes: not removed
  // A link left at this process's own partial name is not written through.
  std::ofstream(root_ / "victim") << "user data";
  fs::create_symlink(
      root_ / "victim",
      root_ / "c" / "k" / (".t000005.frames.partial-" + h + "-" + std::to_string(::getpid())));
  cache.Write("k", 5, Frames(2, {8, 8}, 4));
  std::ifstream victim(root_ / "victim");
  std::string text;
  std::getline(victim, text);
  EXPECT_EQ(text, "user data");
  // Nor removed: the entry is not stored, the link stays.
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(
      root_ / "c" / "k" / (".t000005.frames.partial-" + h + "-" + std::to_string(::getpid())))));
  EXPECT_FALSE(cache.Read("k", 5, 2, {8, 8}));
  EXPECT_EQ(cache.trials_written(), 2);
}

// A poi_click run over few trials, as a sweep point makes it (a tree).
Scenario Poi(const std::string& edit = "", bool reacts = false) {
  YAML::Node tree = YAML::LoadFile("scenarios/poi_click_paper.yaml");
#ifdef PROCAMSIM_SANITIZED
  tree["trials"]["touch_trials"] = 1, tree["trials"]["hover_trials"] = 1;
#else
  tree["trials"]["touch_trials"] = 3, tree["trials"]["hover_trials"] = 2;
#endif
  tree["trials"]["near_miss_trials"] = 1, tree["trials"]["drag_trials"] = 0;
  tree["trials"]["user"]["reacts"] = reacts;
  if (reacts) tree["trials"]["user"]["max_dwell_s"] = 0.5, tree["trials"]["user"]["attempts"] = 1;
  tree["trials"]["detectors"] = YAML::Load("[{poi: {}}]");
  if (edit == "t1") tree["trials"]["detectors"] = YAML::Load("[{poi: {band_low_mm: 7}}]");
  if (edit == "world") tree["trials"]["plate_rotation_deg"] = 10;
  return LoadScenarioFromTree(tree, "scenarios/poi_click_paper.yaml");
}

TEST_F(FrameCacheTest, APoiRunReadsTheFramesItStoredAndScoresExactlyTheSame) {
  ThreadPool pool(2);
  const auto cache = std::make_shared<const FrameCache>((root_ / "c").string());
  const auto run = [&](Scenario sc, bool cached) {
    if (cached) sc.frame_cache = cache;
    RunStats stats;
    return RunExperiment(sc, pool, false, &stats);
  };
  const int trials = Poi().Trials<PoiClickTrials>().total_trials();
  const Metrics rendered = run(Poi(), false);
  ASSERT_TRUE(rendered.count("click_tpr"));
  EXPECT_EQ(run(Poi(), true), rendered);  // rendered and stored
  EXPECT_EQ(cache->trials_written(), trials);
  std::vector<fs::path> keys;
  for (const auto& d : fs::directory_iterator(root_ / "c"))
    if (d.is_directory()) keys.push_back(d.path());
  ASSERT_EQ(keys.size(), 1u);
  const fs::path key_dir = keys[0];
  EXPECT_EQ(cache->trials_read(), 0);
  EXPECT_EQ(run(Poi(), true), rendered);  // read
  EXPECT_EQ(cache->trials_read(), trials);
  // (Under the sanitizers, ~8x slower, only the store, the read and the
  // damaged entry: the key's cases below are the same code paths.)
#ifndef PROCAMSIM_SANITIZED
  // Another threshold: the same frames, read; its own metrics.
  const Metrics t1 = run(Poi("t1"), false);
  EXPECT_EQ(run(Poi("t1"), true), t1);
  EXPECT_EQ(cache->trials_read(), 2 * trials);
  // Another world or seed: other frames, rendered.
  EXPECT_EQ(run(Poi("world"), true), run(Poi("world"), false));
  Scenario seeded = Poi();
  seeded.seed = 99;
  EXPECT_EQ(run(seeded, true), run(seeded, false));
  EXPECT_EQ(cache->trials_read(), 2 * trials);
  EXPECT_EQ(cache->trials_written(), 3 * trials);
  // Users who react move with the detector's feedback: never cached.
  const Metrics reacting = run(Poi("", true), true);
  EXPECT_EQ(reacting, run(Poi("", true), false));
  EXPECT_EQ(cache->trials_read(), 2 * trials);
  EXPECT_EQ(cache->trials_written(), 3 * trials);
#endif
  // A damaged entry: rendered again (the same metrics), and replaced.
  const fs::path entry = key_dir / "t000000.frames";
  ASSERT_TRUE(fs::is_regular_file(entry));
  fs::resize_file(entry, fs::file_size(entry) / 2);
  const int read = cache->trials_read(), written = cache->trials_written();
  EXPECT_EQ(run(Poi(), true), rendered);
  EXPECT_EQ(cache->trials_written(), written + 1);
  EXPECT_EQ(cache->trials_read(), read + trials - 1);
  EXPECT_EQ(run(Poi(), true), rendered);
  EXPECT_EQ(cache->trials_read(), read + 2 * trials - 1);
}

// The other experiments that read the cache: a scenario that differs only
// in its algorithm_keys (ExperimentKind) reads the frames another stored and
// scores exactly as if it had rendered them (a key listed wrongly, one that
// changes the frames, fails here); a world key misses.
Scenario Variant(const std::string& file, const std::string& edit) {
  YAML::Node tree = YAML::LoadFile(file);
  YAML::Node t = tree["trials"];
  if (file.find("aruco") != std::string::npos) {
    // (stable_frames 7: the app's loop takes two frames more than the base's 5.)
    if (edit == "algorithm")
      t["aruco"]["ransac_threshold_px"] = 2, t["aruco"]["stable_frames"] = 7,
      t["aruco"]["stable_tolerance_px"] = 1.5;
    if (edit == "world") t["ambient"] = "dim";
  } else if (file.find("graycode") != std::string::npos) {
    if (edit == "algorithm") t["bit_threshold"] = 8, t["fix_k3"] = false;
    if (edit == "world") t["tilt_deg"] = 25;
  } else if (file.find("fingertips") != std::string::npos) {
    t["trials"] = 12;
    if (edit == "algorithm")
      t["detector"] = YAML::Load("{pinch_threshold_mm: 12, open_iterations: 2, centre: median}"),
      t["min_visible_pixels"] = 60;
    if (edit == "world") t["hand"]["scale"] = 1.1;
  } else {
    t["camera_heights_m"] = YAML::Load("[0.8, 1.1]");
    t["scenes_per_height"] = 2, t["frames_per_scene"] = 2;
    if (edit == "algorithm")
      t["heightmap"] = YAML::Load("{inpaint: false}"),
      t["registration"] = YAML::Load("{ratio: 0.7}"),
      t["colour_calibration_error"] = YAML::Load("{rotation_deg: 0.5}"), t["min_top_cells"] = 3;
    if (edit == "world") t["frames_per_scene"] = 3;
  }
  return LoadScenarioFromTree(tree, file);
}

TEST_F(FrameCacheTest, RunsShareFramesAcrossTheirAlgorithmKeysOnly) {
  ThreadPool pool(2);
#ifdef PROCAMSIM_SANITIZED  // (~8x slower: two of them; the code paths are the same)
  for (const std::string file :
       {"scenarios/tabletop_fingertips.yaml", "scenarios/aruco_homography_indoor.yaml"}) {
#else
  for (const std::string file :
       {"scenarios/tabletop_fingertips.yaml", "scenarios/tabletop_heightmap.yaml",
        "scenarios/calib_procam_graycode.yaml", "scenarios/aruco_homography_indoor.yaml"}) {
#endif
    SCOPED_TRACE(file);
    const auto cache = std::make_shared<const FrameCache>((root_ / fs::path(file).stem()).string());
    const auto run = [&](Scenario sc, bool cached) {
      if (cached) sc.frame_cache = cache;
      RunStats stats;
      return RunExperiment(sc, pool, false, &stats);
    };
    EXPECT_EQ(Variant(file, "").frames_text, Variant(file, "algorithm").frames_text);
    EXPECT_NE(Variant(file, "").frames_text, Variant(file, "world").frames_text);
    // (The Gray-code calibration renders 420 frames a run, ~30 s: its stored
    // run is not compared with an uncached one, nor is its world changed;
    // the other two check those paths.)
    const bool full = file.find("graycode") == std::string::npos;
    const Metrics other = run(Variant(file, "algorithm"), false);
    const Metrics stored = run(Variant(file, ""), true);  // rendered and stored
    if (full) EXPECT_EQ(stored, run(Variant(file, ""), false));
    EXPECT_NE(stored, other);  // the algorithm keys matter: the check below is not vacuous
    const int frames = cache->trials_written();
    EXPECT_GT(frames, 0);
    EXPECT_EQ(run(Variant(file, "algorithm"), true), other);  // read: another algorithm's frames
    // (The ArUco variant renders the two frames more that it takes.)
    const int extra = file.find("aruco") != std::string::npos ? 2 : 0;
    EXPECT_EQ(cache->trials_read(), frames);
    EXPECT_EQ(cache->trials_written(), frames + extra);
    // Some entries missing (trials 1 and 3: for the height map, the second
    // frames of its first two tables, the second table's first frame read):
    // those rendered, the rest read, the same metrics.
    std::vector<fs::path> keys;
    for (const auto& d : fs::directory_iterator(root_ / fs::path(file).stem()))
      if (d.is_directory()) keys.push_back(d.path());
    ASSERT_EQ(keys.size(), 1u);
    for (const char* t : {"t000001.frames", "t000003.frames"}) ASSERT_TRUE(fs::remove(keys[0] / t));
    EXPECT_EQ(run(Variant(file, ""), true), stored);
    EXPECT_EQ(cache->trials_read(), 2 * frames - 2);
    EXPECT_EQ(cache->trials_written(), frames + extra + 2);
#ifndef PROCAMSIM_SANITIZED
    if (!full) continue;
    EXPECT_EQ(run(Variant(file, "world"), true), run(Variant(file, "world"), false));
    EXPECT_EQ(cache->trials_read(), 2 * frames - 2);  // another world: rendered
#endif
  }
}

}  // namespace
}  // namespace procamsim
