#include "eval/output.h"

#include <atomic>
#include <thread>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <cmath>
#include <cstring>
#include <set>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "eval/input_error.h"

namespace procamsim {
namespace {

namespace fs = std::filesystem;

fs::path Temp(const std::string& name) {
  return fs::temp_directory_path() / ("procamsim_output_test_" + name);
}

TEST(OutputTest, DirectoryAppearsOnlyOnCommitAndReplacesOldContents) {
  const fs::path dir = Temp("dir");
  fs::remove_all(dir);
  {
    OutputDir out(dir.string());
    std::ofstream(out.Path("a.txt")) << "a";
    EXPECT_FALSE(fs::exists(dir));
  }  // not committed: nothing left behind
  EXPECT_FALSE(fs::exists(dir));
  for (const auto& e : fs::directory_iterator(fs::temp_directory_path()))
    EXPECT_EQ(e.path().filename().string().find(".procamsim_output_test_dir.partial"),
              std::string::npos);
  {
    OutputDir out(dir.string());
    std::ofstream(out.Path("a.txt")) << "a";
    out.Commit();
  }
  EXPECT_TRUE(fs::exists(dir / "a.txt"));
  {
    OutputDir out(dir.string());
    std::ofstream(out.Path("b.txt")) << "b";
    out.Commit();
  }
  EXPECT_FALSE(fs::exists(dir / "a.txt"));
  EXPECT_TRUE(fs::exists(dir / "b.txt"));
  fs::remove_all(dir);
}

// Every entry under `dir` (recursive), with its size: "nothing touched" means this is unchanged.
std::set<std::string> Listing(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    out.insert(e.path().string() +
               (e.is_regular_file() ? ":" + std::to_string(e.file_size()) : "/"));
  return out;
}

// Whether `dir` holds exactly `names` (recursive), the marker excluded.
bool IsSameEntries(const fs::path& dir, std::set<std::string> names) {
  std::set<std::string> got;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename() != kOutputMarker) got.insert(fs::relative(e.path(), dir).string());
  return got == names;
}

// A pid that belonged to a process that has exited.
long DeadPid() {
  const pid_t child = fork();
  if (child == 0) _exit(0);
  waitpid(child, nullptr, 0);
  return child;
}

class OutputRulesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = Temp("rules_" + std::to_string(getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_ / "inputs");
    std::ofstream(root_ / "inputs/s.yaml") << "name: x\n";
    std::ofstream(root_ / "a_file") << "user data";
    fs::create_directories(root_ / "foreign");
    std::ofstream(root_ / "foreign/keep.txt") << "user data";
    old_cwd_ = fs::current_path();
    fs::current_path(root_ / "inputs");
  }
  void TearDown() override {
    fs::current_path(old_cwd_);
    fs::remove_all(root_);
  }
  fs::path root_, old_cwd_;
};

TEST_F(OutputRulesTest, RefusesEverythingItDidNotWriteAndTouchesNothing) {
  const std::string scenario = (root_ / "inputs/s.yaml").string();
  const auto before = Listing(root_);
  for (const std::string& bad :
       {std::string("."), std::string(".."), std::string("/"), scenario,
        (root_ / "inputs").string(), root_.string(), (root_ / "a_file").string(),
        (root_ / "foreign").string(), (root_ / "foreign/").string(), std::string("")}) {
    try {
      OutputDir out(bad, {scenario});
      ADD_FAILURE() << "accepted " << bad;
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("error: "), std::string::npos) << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
    EXPECT_EQ(Listing(root_), before) << bad;
  }
  fs::create_symlink(root_ / "foreign", root_ / "link");
  EXPECT_THROW(OutputDir((root_ / "link").string()), InputError);
}

TEST_F(OutputRulesTest, ReplacesOnlyMarkedOrEmptyDirectoriesAndLeavesNoSiblings) {
  const fs::path target = root_ / "out";
  fs::create_directories(target);  // empty: may be used
  {
    OutputDir out(target.string());
    std::ofstream(out.Path("a.txt")) << "a";
    out.Commit();
  }
  EXPECT_TRUE(fs::exists(target / kOutputMarker));
  {
    OutputDir out(target.string());
    std::ofstream(out.Path("b.txt")) << "b";
    out.Commit();
  }
  EXPECT_FALSE(fs::exists(target / "a.txt"));
  EXPECT_TRUE(fs::exists(target / "b.txt"));
  for (const auto& e : fs::directory_iterator(root_))
    EXPECT_EQ(e.path().filename().string().rfind(".out.", 0), std::string::npos) << e.path();
  // A file the user put into procamsim's output is never deleted with it.
  std::ofstream(target / "my_notes.txt") << "user data";
  try {
    OutputDir out(target.string());
    ADD_FAILURE() << "replaced a directory holding a user's file";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("holds 'my_notes.txt'"), std::string::npos) << e.what();
  }
  fs::remove(target / "my_notes.txt");
  fs::remove(target / kOutputMarker);  // now foreign
  EXPECT_THROW(OutputDir(target.string()), InputError);
  EXPECT_TRUE(fs::exists(target / "b.txt"));
}

// An empty directory the user made stays theirs: the same inode and mode after
// every run, filled in place, marked adopted; a later run replaces its files in
// place too, and a file the user adds is never deleted with them.
TEST_F(OutputRulesTest, AUsersEmptyDirectoryIsFilledInPlaceAndKeepsItsInodeAndMode) {
  const fs::path target = root_ / "mine";
  fs::create_directories(target);
  fs::permissions(target, fs::perms::owner_all);  // 0700
  struct stat before {};
  ASSERT_EQ(::stat(target.c_str(), &before), 0);
  auto same_directory = [&] {
    struct stat now {};
    EXPECT_EQ(::stat(target.c_str(), &now), 0);
    EXPECT_EQ(now.st_ino, before.st_ino);
    EXPECT_EQ(now.st_mode & 07777, 0700u);
  };
  {
    OutputDir out(target.string());
    std::ofstream(out.Path("a.txt")) << "a";
    fs::create_directories(out.Path("frames"));
    std::ofstream(out.Path("frames/0.png")) << "png";
    out.Commit();
  }
  same_directory();
  EXPECT_TRUE(fs::exists(target / "a.txt"));
  EXPECT_TRUE(fs::exists(target / "frames/0.png"));
  {
    std::ifstream marker(target / kOutputMarker);
    std::string header, adopted, first;
    std::getline(marker, header), std::getline(marker, adopted), std::getline(marker, first);
    EXPECT_EQ(header, kOutputMarkerHeader);
    EXPECT_EQ(adopted, kOutputMarkerAdopted);
    EXPECT_EQ(first, "a.txt");
  }
  {
    OutputDir out(target.string());
    std::ofstream(out.Path("b.txt")) << "b";
    out.Commit();
  }
  same_directory();
  EXPECT_FALSE(fs::exists(target / "a.txt"));
  EXPECT_FALSE(fs::exists(target / "frames"));
  EXPECT_TRUE(fs::exists(target / "b.txt"));
  for (const auto& e : fs::directory_iterator(root_))
    EXPECT_EQ(e.path().filename().string().rfind(".mine.", 0), std::string::npos) << e.path();
  { OutputDir out(target.string()); }  // not committed: the user's directory and result stay
  same_directory();
  EXPECT_TRUE(fs::exists(target / "b.txt"));
  std::ofstream(target / "my_notes.txt") << "user data";
  EXPECT_THROW(OutputDir(target.string()), InputError);
  EXPECT_TRUE(fs::exists(target / "my_notes.txt"));
  EXPECT_TRUE(fs::exists(target / "b.txt"));
}

// A file the user drops into their directory after the run's last check, while
// its commit is about to fill the directory in place, is neither moved aside
// nor deleted: the commit refuses, for an empty directory and a filled one.
TEST_F(OutputRulesTest, AFileDroppedInJustBeforeAnInPlaceCommitIsKept) {
  const fs::path target = root_ / "mine";
  fs::create_directories(target);
  for (int round = 0; round < 2; ++round) {
    if (round == 1) {  // a filled, adopted directory this time
      fs::remove(target / "late.txt");
      OutputDir out(target.string());
      std::ofstream(out.Path("a.txt")) << "a";
      out.Commit();
    }
    OutputDir out(target.string());
    std::ofstream(out.Path("b.txt")) << "b";
    ::setenv("PROCAMSIM_TEST_INPLACE_PAUSE_MS", "300", 1);
    std::thread user([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      std::ofstream(target / "late.txt") << "user data";
    });
    EXPECT_THROW(out.Commit(), InputError) << "round " << round;
    user.join();
    ::unsetenv("PROCAMSIM_TEST_INPLACE_PAUSE_MS");
    std::ifstream late(target / "late.txt");
    std::string text;
    std::getline(late, text);
    EXPECT_EQ(text, "user data") << "round " << round;
    EXPECT_EQ(fs::exists(target / "a.txt"), round == 1);
    EXPECT_FALSE(fs::exists(target / "b.txt"));
  }
}

// What a kill inside an in-place commit leaves (the new marker and part of the
// new files in the target, the rest in the partial, the previous files aside):
// the next run removes the leftovers and fills the same directory again.
TEST_F(OutputRulesTest, AKilledInPlaceCommitIsFinishedByTheNextRunInTheSameDirectory) {
  const fs::path target = root_ / "mine";
  fs::create_directories(target);
  {
    OutputDir out(target.string());
    std::ofstream(out.Path("a.txt")) << "a";
    std::ofstream(out.Path("b.txt")) << "b";
    out.Commit();
  }
  struct stat before {};
  ASSERT_EQ(::stat(target.c_str(), &before), 0);
  const long pid = DeadPid();
  const fs::path aside = root_ / (".mine.old-" + std::to_string(pid));
  const fs::path partial = root_ / (".mine.partial-" + std::to_string(pid));
  fs::create_directories(aside);
  std::ofstream(aside / kOutputMarker) << kOutputMarkerHeader << "\na.txt\nb.txt\n";
  fs::rename(target / "a.txt", aside / "a.txt");
  fs::rename(target / "b.txt", aside / "b.txt");
  std::ofstream(target / kOutputMarker) << kOutputMarkerHeader << "\n"
                                        << kOutputMarkerAdopted << "\nc.txt\nd.txt\n";
  std::ofstream(target / "c.txt") << "c";
  fs::create_directories(partial);
  std::ofstream(partial / kOutputMarker) << kOutputMarkerHeader << "\n";
  std::ofstream(partial / "d.txt") << "d";
  {
    OutputDir out(target.string());
    EXPECT_FALSE(fs::exists(aside));
    EXPECT_FALSE(fs::exists(partial));
    std::ofstream(out.Path("e.txt")) << "e";
    out.Commit();
  }
  struct stat now {};
  ASSERT_EQ(::stat(target.c_str(), &now), 0);
  EXPECT_EQ(now.st_ino, before.st_ino);
  EXPECT_TRUE(fs::exists(target / "e.txt"));
  EXPECT_FALSE(fs::exists(target / "c.txt"));
  EXPECT_TRUE(IsSameEntries(target, {"e.txt"}));
}

TEST_F(OutputRulesTest, AUsersPathNamedLikeOurPartialIsNeitherWrittenNorDeleted) {
  const fs::path mine = root_ / (".out.partial-" + std::to_string(getpid()));
  fs::create_directories(mine);
  std::ofstream(mine / "keep.txt") << "user data";
  EXPECT_THROW(OutputDir((root_ / "out").string()), InputError);
  EXPECT_TRUE(fs::exists(mine / "keep.txt"));
  EXPECT_FALSE(fs::exists(mine / kOutputMarker));
  const fs::path file = root_ / (".r.xml.partial-" + std::to_string(getpid()));
  std::ofstream(file) << "user data";
  EXPECT_THROW(OutputFile((root_ / "r.xml").string(),
                          [](const std::string& h) { return h.rfind("<ours", 0) == 0; }),
               InputError);
  EXPECT_EQ(fs::file_size(file), 9u);
}

TEST_F(OutputRulesTest, ParentsItCreatedGoAwayWhenNotCommitted) {
  { OutputDir out((root_ / "new/deeper/out").string()); }
  EXPECT_FALSE(fs::exists(root_ / "new"));
}

TEST_F(OutputRulesTest, AKilledCommitsAsideCopyIsRestoredAndStalePartialsRemoved) {
  const fs::path target = root_ / "out";
  {
    OutputDir out(target.string());
    std::ofstream(out.Path("previous.txt")) << "complete result";
    out.Commit();
  }
  // What SIGKILL between the commit's two renames leaves: the previous result
  // aside, the new one still partial, no target.
  const long pid = DeadPid();
  const fs::path aside = root_ / (".out.old-" + std::to_string(pid));
  const fs::path partial = root_ / (".out.partial-" + std::to_string(pid));
  fs::rename(target, aside);
  fs::create_directories(partial);
  std::ofstream(partial / kOutputMarker) << kOutputMarkerHeader << "\n";
  fs::create_directories(root_ / ".out.partial-notapid");  // not ours: left alone
  fs::create_directories(
      root_ / ".out.old-20240101");  // a user's backup (no marker, pid > pid_max): left alone
  std::ofstream(root_ / ".out.old-20240101/kept.txt") << "user data";
  {
    OutputDir out(target.string());
    EXPECT_TRUE(fs::exists(target / "previous.txt"));  // restored before any work
    EXPECT_FALSE(fs::exists(aside));
    EXPECT_FALSE(fs::exists(partial));
  }  // this run fails too: the previous result is still there
  EXPECT_TRUE(fs::exists(target / "previous.txt"));
  EXPECT_TRUE(fs::exists(root_ / ".out.partial-notapid"));
  EXPECT_TRUE(fs::exists(root_ / ".out.old-20240101/kept.txt"));
}

// A live run's partial is kept even where its pid does not prove its owner
// (here: this process's own pid, which the pid test never counts as alive; a
// clock step once made it reject a live run too): the run holds a lock on it.
TEST_F(OutputRulesTest, ALiveRunsLockedPartialIsKeptWhateverItsPidSays) {
  const fs::path target = root_ / "out";
  OutputDir out(target.string());
  std::ofstream(out.Path("a.txt")) << "work in progress";
  RecoverOutput(target.string());  // what a second run on the same path does first
  // A second run in this process would want the same partial name: refused, not taken.
  EXPECT_THROW(OutputDir second(target.string()), InputError);
  EXPECT_TRUE(fs::exists(out.Path("a.txt")));
  out.Commit();
  EXPECT_TRUE(fs::exists(target / "a.txt"));
  // Once this run is gone (its lock with it), a partial under the same name is stale.
  const fs::path left = root_ / (".out.partial-" + std::to_string(getpid()));
  fs::create_directories(left);
  std::ofstream(left / kOutputMarker) << kOutputMarkerHeader << "\n";
  RecoverOutput(target.string());
  EXPECT_FALSE(fs::exists(left));
}

const OutputFile::Recogniser kSigned = [](const std::string& head) {
  return head.rfind("<x>SIGNED", 0) == 0 || head.rfind("<y>SIGNED", 0) == 0;
};

TEST_F(OutputRulesTest, FilesAreReplacedOnlyIfSigned) {
  const fs::path f = root_ / "report.xml";
  {
    OutputFile out(f.string(), kSigned);
    std::ofstream(out.partial()) << "<x>SIGNED</x>";
    out.Commit();
  }
  {
    OutputFile out(f.string(), kSigned);
    std::ofstream(out.partial()) << "<y>SIGNED</y>";
    out.Commit();
  }
  std::ifstream in(f);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(text, "<y>SIGNED</y>");
  EXPECT_THROW(OutputFile((root_ / "a_file").string(), kSigned), InputError);
  EXPECT_THROW(OutputFile((root_ / "foreign").string(), kSigned), InputError);
  EXPECT_THROW(OutputFile((root_ / "nodir/x.xml").string(), kSigned), InputError);
  // A stale partial of a killed writer goes; an unsaved one leaves nothing.
  const fs::path stale = root_ / (".report.xml.partial-" + std::to_string(DeadPid()));
  std::ofstream(stale) << "<x>SIGNED, half written";
  // Files that only look like leftovers are a user's: kept.
  const fs::path users = root_ / (".report.xml.partial-" + std::to_string(DeadPid()));
  std::ofstream(users) << "my draft";
  const fs::path users_old = root_ / ".report.xml.old-20240101";
  std::ofstream(users_old) << "my backup";
  { OutputFile out(f.string(), kSigned); }
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(users));
  EXPECT_TRUE(fs::exists(users_old));
  fs::remove(users), fs::remove(users_old);
  for (const auto& e : fs::directory_iterator(root_))
    EXPECT_EQ(e.path().filename().string().rfind(".report.xml.", 0), std::string::npos) << e.path();
}

TEST(OutputTest, ExrIsFloat32AndPngIsUint16) {
  cv::Mat1f z(4, 5);
  for (int i = 0; i < 20; ++i) z(i / 5, i % 5) = 1.0f + 1e-7f * i;  // needs all 24 mantissa bits
  const std::string exr = Temp("z.exr").string(), png = Temp("d.png").string();
  WriteImage(exr, z);
  const cv::Mat back = cv::imread(exr, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(back.type(), CV_32FC1);
  EXPECT_EQ(cv::countNonZero(back != z), 0);
  cv::Mat1w d(3, 3, uint16_t(1234));
  d(1, 1) = 65535;
  WriteImage(png, d);
  const cv::Mat dback = cv::imread(png, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(dback.type(), CV_16UC1);
  EXPECT_EQ(dback.at<uint16_t>(1, 1), 65535);
  fs::remove(exr);
  fs::remove(png);
}

std::string Bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

TEST(OutputTest, ColorPngsCarryAnSrgbChunkAndReadBackUnchanged) {
  cv::Mat3b img(3, 5, cv::Vec3b(1, 2, 3));
  img(1, 4) = cv::Vec3b(200, 100, 50);
  const fs::path p = Temp("srgb.png");
  WriteSrgbPng(p.string(), img);
  const std::string b = Bytes(p);
  // Signature, IHDR (8 + 25 bytes), then the sRGB chunk: length 1, type, intent 0, CRC.
  ASSERT_GT(b.size(), 46u);
  EXPECT_EQ(b.substr(33, 9), std::string("\0\0\0\1sRGB\0", 9));
  const cv::Mat back = cv::imread(p.string(), cv::IMREAD_UNCHANGED);  // libpng checks the CRC
  ASSERT_EQ(back.type(), CV_8UC3);
  EXPECT_EQ(cv::countNonZero(cv::Mat(back != img).reshape(1)), 0);
  fs::remove(p);
}

TEST(OutputTest, ProjectorUvExrChannelsAreNamedForWhatTheyHold) {
  // Which name OpenCV gives each Mat channel: an uncompressed 1x1 EXR stores its
  // channels' floats last, in alphabetical name order (B, G, R).
  const fs::path raw = Temp("order.exr");
  ASSERT_TRUE(cv::imwrite(raw.string(), cv::Mat3f(1, 1, cv::Vec3f(10, 20, 30)),
                          {cv::IMWRITE_EXR_TYPE, cv::IMWRITE_EXR_TYPE_FLOAT,
                           cv::IMWRITE_EXR_COMPRESSION, cv::IMWRITE_EXR_COMPRESSION_NO}));
  const std::string b = Bytes(raw);
  float f[3];
  std::memcpy(f, b.data() + b.size() - 12, 12);
  EXPECT_EQ(f[0], 10.f);  // B = Mat channel 0
  EXPECT_EQ(f[2], 30.f);  // R = Mat channel 2
  EXPECT_NE(b.find(std::string("B\0", 2)), std::string::npos);
  fs::remove(raw);
  // The projector-uv writer: R = u, G = v, B = 1, NaN where unlit.
  cv::Mat2f uv(1, 2);
  uv(0, 0) = cv::Vec2f(123.5f, 45.25f);
  uv(0, 1) = cv::Vec2f(NAN, NAN);
  const fs::path p = Temp("uv.exr");
  WriteProjectorUvExr(p.string(), uv);
  const cv::Mat back = cv::imread(p.string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(back.type(), CV_32FC3);
  const cv::Vec3f lit = back.at<cv::Vec3f>(0, 0), unlit = back.at<cv::Vec3f>(0, 1);
  EXPECT_EQ(lit[2], 123.5f);  // R
  EXPECT_EQ(lit[1], 45.25f);  // G
  EXPECT_EQ(lit[0], 1.f);     // B
  EXPECT_TRUE(std::isnan(unlit[0]) && std::isnan(unlit[1]) && std::isnan(unlit[2]));
  fs::remove(p);
}

TEST(OutputTest, JsonHasNoNegativeZeros) {
  const fs::path p = Temp("z.json");
  WriteJson(p.string(), {{"a", -0.0}, {"b", {1.0, -0.0, -2.0}}});
  const std::string text = Bytes(p);
  EXPECT_EQ(text.find("-0.0"), std::string::npos) << text;
  EXPECT_NE(text.find("-2.0"), std::string::npos) << text;
  // A sidecar of a camera looking straight down has zero rotation entries.
  WriteJson(p.string(),
            DepthSidecar(DepthSensorOptions{}, WorldFromCameraLookAt({0, 0, 1}, {0, 0, 0}), 0, 0));
  EXPECT_EQ(Bytes(p).find("-0.0"), std::string::npos);
  fs::remove(p);
}

TEST(OutputTest, SidecarStatesSemanticsScaleAndPose) {
  DepthSensorOptions o;
  o.intrinsics.distortion.k1 = 0.01;
  const Rigid3 pose = WorldFromCameraLookAt({0, 0, 1}, {0, 0, 0});
  const nlohmann::json j = DepthSidecar(o, pose, 0.5, 15);
  EXPECT_EQ(j["semantics"], "planar_z");
  EXPECT_EQ(j["depth_scale"], 0.001);
  EXPECT_EQ(j["invalid_value"], 0);
  EXPECT_EQ(j["intrinsics"]["fx"], 580.0);
  EXPECT_EQ(j["distortion"]["k1"], 0.01);
  EXPECT_EQ(j["sensor"]["model"], "kinect_v1");
  EXPECT_EQ(j["sensor"]["noise"], "nguyen2012");
  EXPECT_EQ(j["sensor_pose"]["position_m"][2], 1.0);
  EXPECT_EQ(j["sensor_pose"]["world_from_sensor"][2][2], -1.0);
  EXPECT_EQ(j["frame"], 15);
}

// A partial named after a live pid is left alone only if that process could
// have made it: a procamsim (same program) that started before it was written.
// A reused pid (here: one of this process's own thread ids) does not protect it.
TEST_F(OutputRulesTest, APartialOfALiveOwnerIsKeptAndOfAReusedPidIsNot) {
  const fs::path target = root_ / "out";
  // A live process of this same program, started before the partial.
  const pid_t child = fork();
  if (child == 0) {
    ::sleep(30);
    _exit(0);
  }
  ::usleep(20000);
  const fs::path live = root_ / (".out.partial-" + std::to_string(child));
  fs::create_directories(live);
  std::ofstream(live / kOutputMarker) << kOutputMarkerHeader << "\n";
  // A thread's id is a pid-space number too, but never an owner.
  std::atomic<long> tid{0};
  std::atomic<bool> done{false};
  std::thread t([&] {
    tid = long(::gettid());
    while (!done) ::usleep(1000);
  });
  while (!tid) ::usleep(1000);
  const fs::path reused = root_ / (".out.partial-" + std::to_string(tid.load()));
  fs::create_directories(reused);
  std::ofstream(reused / kOutputMarker) << kOutputMarkerHeader << "\n";
  RecoverOutput(target.string());
  EXPECT_TRUE(fs::exists(live));
  EXPECT_FALSE(fs::exists(reused));
  done = true;
  t.join();
  ::kill(child, SIGKILL);
  waitpid(child, nullptr, 0);
}

TEST(OutputTest, JsonNestingIsBoundedBeforeParsing) {
  const auto nested = [](int n) {
    return std::string(size_t(n), '[') + std::string(size_t(n), ']');
  };
  EXPECT_NO_THROW(CheckJsonNesting(nested(64), "f.json"));
  EXPECT_THROW(CheckJsonNesting(nested(65), "f.json"), InputError);
  EXPECT_THROW(CheckJsonNesting("{\"a\": " + nested(200000) + "}", "f.json"), InputError);
  // Brackets inside strings, with escaped quotes, are text.
  EXPECT_NO_THROW(CheckJsonNesting("{\"s\": \"" + std::string(100, '[') + "\\\"[[[\"}", "f.json"));
  EXPECT_THROW(CheckJsonNesting("{\"s\": \"\\\"\", \"t\": " + nested(65) + "}", "f.json"),
               InputError);
  try {
    CheckJsonNesting(nested(70), "units/u000001.json", 10);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("units/u000001.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("nested more than 10 deep"), std::string::npos);
  }
}

}  // namespace
}  // namespace procamsim
