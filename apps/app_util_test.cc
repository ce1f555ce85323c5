#include "app_util.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace mocap {
namespace {

// A ProgressLine writing to memory with a clock the test sets.
class ProgressLineTest : public ::testing::Test {
 protected:
  void SetUp() override { out_ = open_memstream(&buffer_, &size_); }
  void TearDown() override {
    if (out_ != nullptr) std::fclose(out_);
    std::free(buffer_);
  }
  ProgressLineOptions Options(bool terminal, bool quiet = false) {
    ProgressLineOptions options;
    options.out = out_;
    options.terminal = terminal ? 1 : 0;
    options.quiet = quiet;
    options.clock = [this] { return now_; };
    return options;
  }
  std::string Output() {
    std::fflush(out_);
    return std::string(buffer_, size_);
  }

  FILE* out_ = nullptr;
  char* buffer_ = nullptr;
  size_t size_ = 0;
  double now_ = 100.0;
};

TEST_F(ProgressLineTest, OffTerminalALineEveryIntervalAndAtFinish) {
  {
    ProgressLine progress("mocap-track", "frames", 300, Options(false));
    // 10 frames a second for 12 s, an update every 0.1 s.
    for (int step = 1; step <= 120; ++step) {
      now_ = 100.0 + step / 10.0;
      progress.Update(step);
    }
    progress.Finish("20 frames, mean 3 ms");
  }
  EXPECT_EQ(Output(),
            "mocap-track: 50/300 frames, 10.0 fps, ETA 0:25\n"
            "mocap-track: 100/300 frames, 10.0 fps, ETA 0:20\n"
            "mocap-track: 120/300 frames, 10.0 fps, took 0:12\n"
            "mocap-track: 20 frames, mean 3 ms\n");
}

TEST_F(ProgressLineTest, OffTerminalAShortRunGetsItsFinalLine) {
  ProgressLine progress("mocap-synth", "frames", 4, Options(false));
  progress.Note("not said at the end: it was of the running run");
  for (int done = 1; done <= 4; ++done) {
    now_ += 0.25;
    progress.Update(done);
  }
  EXPECT_EQ(Output(), "");
  progress.Finish("");
  EXPECT_EQ(Output(), "mocap-synth: 4/4 frames, 4.0 fps, took 0:01\n");
}

TEST_F(ProgressLineTest, QuietPrintsOnlyTheReport) {
  ProgressLine progress("mocap-track", "frames", 300, Options(false, /*quiet=*/true));
  progress.Note("writing joints.csv");
  for (int done = 1; done <= 300; ++done) {
    now_ += 0.1;
    progress.Update(done);
  }
  progress.Finish("300 frames");
  EXPECT_EQ(Output(), "mocap-track: 300 frames\n");
}

TEST_F(ProgressLineTest, StagesNameTheirLinesAndNeverTwoInASecond) {
  ProgressLine progress("mocap-calibrate", "frames", 0, Options(false));
  progress.Stage("tracking cam0 alone", "frames", 60);
  now_ += 6.0;
  progress.Update(60);                                   // a periodic line at 6 s
  progress.Stage("refining rig pass 1", "frames", 120);  // cam0's end: 0 s after that line
  now_ += 2.0;
  progress.Update(40);
  progress.Stage("refining rig pass 2", "frames", 120);  // pass 1's end: 2 s after it
  now_ += 4.0;
  progress.Update(40);
  progress.Finish("");
  EXPECT_EQ(Output(),
            "mocap-calibrate: tracking cam0 alone: 60/60 frames\n"
            "mocap-calibrate: refining rig pass 1: 40/120 frames, took 0:02\n"
            "mocap-calibrate: refining rig pass 2: 40/120 frames, took 0:04\n");
}

TEST_F(ProgressLineTest, OnATerminalOneLineRewrittenAtMostTenTimesASecond) {
  {
    ProgressLine progress("mocap-train-detector", "images", 3, Options(true));
    now_ += 1.0;
    progress.Update(1);
    now_ += 0.01;
    progress.Update(2);  // too soon: not drawn
    now_ += 0.99;
    progress.Update(3);  // the last: always drawn
    progress.Finish("accuracy 0.7");
  }
  EXPECT_EQ(Output(),
            "\rmocap-train-detector: 1/3 images"
            "\rmocap-train-detector: 3/3 images, 2.0 images/s"
            "\rmocap-train-detector: 3/3 images, 2.0 images/s, took 0:02\n"
            "mocap-train-detector: accuracy 0.7\n");
}

TEST_F(ProgressLineTest, ANoteComesWithTheNextLine) {
  ProgressLine progress("mocap-track", "frames", 100, Options(false));
  progress.Note("joints.csv as it is tracked: /tmp/.r.mocap-tmp.1.0/joints.csv");
  now_ += 5.0;
  progress.Update(10);
  EXPECT_EQ(Output(),
            "mocap-track: joints.csv as it is tracked: /tmp/.r.mocap-tmp.1.0/joints.csv\n"
            "mocap-track: 10/100 frames\n");
}

// Paths compare as the file system sees them: "..", trailing separators, relative paths and
// symbolic links to what exists; a sibling whose name starts like the folder is not inside it.
TEST(CheckOutputsApartTest, RefusesAnOutputInsideTheFolderOrAroundIt) {
  const std::filesystem::path root =
      std::filesystem::temp_directory_path() / ("app_util_apart_" + std::to_string(::getpid()));
  std::filesystem::remove_all(root);
  std::filesystem::create_directories(root / "run");
  std::filesystem::create_symlink(root / "run", root / "link");
  const std::string run = (root / "run").string();
  const auto apart = [&](const std::string& other) {
    return CheckOutputsApart({"--out", run}, {{"--overlay", other}});
  };
  EXPECT_FALSE(apart(run + "/pictures").ok());
  EXPECT_FALSE(apart(run).ok());
  EXPECT_FALSE(apart(run + "/").ok());
  EXPECT_FALSE(apart((root / "x" / ".." / "run" / "a" / "b.png").string()).ok());
  EXPECT_FALSE(apart((root / "link" / "pictures").string()).ok());  // through the link
  EXPECT_FALSE(apart(root.string()).ok());                          // the folder inside it
  const Status inside = apart(run + "/pictures");
  EXPECT_NE(inside.message().find("--overlay " + run + "/pictures lies inside --out " + run),
            std::string::npos)
      << inside.message();
  EXPECT_TRUE(apart(run + "-pictures").ok());
  EXPECT_TRUE(apart((root / "pictures").string()).ok());
  EXPECT_TRUE(apart("").ok());  // not asked for
  EXPECT_TRUE(CheckOutputsApart({"--out", ""}, {{"--overlay", run}}).ok());
  // Relative to the working folder.
  const std::filesystem::path cwd = std::filesystem::current_path();
  std::filesystem::current_path(root);
  EXPECT_FALSE(CheckOutputsApart({"--out", "run"}, {{"--pose", run + "/pose.csv"}}).ok());
  EXPECT_TRUE(CheckOutputsApart({"--out", "run"}, {{"--pose", "pose.csv"}}).ok());
  std::filesystem::current_path(cwd);
  std::filesystem::remove_all(root);
}

TEST(VersionTest, NamesTheToolAndTheLibrary) {
  const std::string text = VersionText("mocap-track");
  EXPECT_EQ(text.rfind("mocap-track ", 0), 0u) << text;
  EXPECT_NE(text.find("(libmocap "), std::string::npos) << text;
}

TEST(ParseCommandLineTest, VersionExitsZeroWithoutRunning) {
  CLI::App app("test", "mocap-test");
  std::string out;
  app.add_option("--out", out)->required();
  std::vector<std::string> args = {"mocap-test", "--version"};
  std::vector<char*> argv;
  for (std::string& arg : args) argv.push_back(arg.data());
  int exit_code = -1;
  ::testing::internal::CaptureStdout();
  EXPECT_FALSE(ParseCommandLine(app, static_cast<int>(argv.size()), argv.data(), &exit_code));
  const std::string printed = ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(exit_code, kExitOk);
  EXPECT_EQ(printed, VersionText("mocap-test") + "\n");
}

TEST(ParseCommandLineTest, QuietIsAFlag) {
  CLI::App app("test", "mocap-test");
  bool quiet = false;
  AddQuietFlag(app, &quiet);
  std::vector<std::string> args = {"mocap-test", "--quiet"};
  std::vector<char*> argv;
  for (std::string& arg : args) argv.push_back(arg.data());
  int exit_code = -1;
  EXPECT_TRUE(ParseCommandLine(app, static_cast<int>(argv.size()), argv.data(), &exit_code));
  EXPECT_TRUE(quiet);
}

}  // namespace
}  // namespace mocap
