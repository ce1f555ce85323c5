#include "mocap/io/opensim_files.h"

#include <cmath>

#include <gtest/gtest.h>

namespace mocap {
namespace {

TrcData MakeTrc() {
  TrcData data;
  data.file_name = "walk.trc";
  data.generator = "libmocap mocap-export";
  data.data_rate = 30;
  data.camera_rate = 30;
  data.units = "mm";
  data.orig_data_start_frame = 4;
  data.markers = {"head", "left_knee"};
  for (int f = 0; f < 3; ++f) {
    data.frame_numbers.push_back(4 + f);
    data.times.push_back((3 + f) / 30.0);
    data.positions.push_back(
        {Eigen::Vector3d(1.5, 1700.25 + f, -0.1), Eigen::Vector3d(90, 510, 1e-7)});
  }
  data.positions[1][1].setConstant(std::nan(""));  // missing in the middle frame
  return data;
}

std::vector<std::string> SplitLines(const std::string& text) {
  std::vector<std::string> lines;
  size_t at = 0;
  while (at < text.size()) {
    const size_t end = text.find('\n', at);
    lines.push_back(text.substr(at, end - at));
    at = end + 1;
  }
  return lines;
}

TEST(OpenSimFiles, TrcHasTheHeaderLinesOpenSimExpects) {
  std::string text;
  ASSERT_TRUE(FormatTrc(MakeTrc(), &text).ok());
  const std::vector<std::string> lines = SplitLines(text);
  ASSERT_EQ(lines.size(), 9u);
  EXPECT_EQ(lines[0], "PathFileType\t4\t(X/Y/Z)\twalk.trc\tlibmocap mocap-export");
  EXPECT_EQ(lines[1],
            "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame"
            "\tOrigNumFrames");
  EXPECT_EQ(lines[2], "30\t30\t3\t2\tmm\t30\t4\t3");
  EXPECT_EQ(lines[3], "Frame#\tTime\thead\t\t\tleft_knee\t\t");
  EXPECT_EQ(lines[4], "\t\tX1\tY1\tZ1\tX2\tY2\tZ2");
  EXPECT_EQ(lines[5], "");
  EXPECT_EQ(lines[6], "4\t0.1\t1.5\t1700.25\t-0.1\t90\t510\t1e-07");
  EXPECT_EQ(lines[7], "5\t0.13333333333333333\t1.5\t1701.25\t-0.1\t\t\t");  // missing: empty
}

TEST(OpenSimFiles, TrcRoundTripIsExact) {
  const TrcData data = MakeTrc();
  std::string text, again;
  ASSERT_TRUE(FormatTrc(data, &text).ok());
  TrcData back;
  ASSERT_TRUE(ParseTrc(text, "t.trc", &back).ok());
  EXPECT_EQ(back.markers, data.markers);
  EXPECT_EQ(back.frame_numbers, data.frame_numbers);
  EXPECT_EQ(back.times, data.times);
  EXPECT_EQ(back.units, "mm");
  EXPECT_EQ(back.generator, data.generator);
  EXPECT_TRUE(back.positions[1][1].hasNaN());
  EXPECT_EQ(back.positions[2][1], data.positions[2][1]);
  ASSERT_TRUE(FormatTrc(back, &again).ok());
  EXPECT_EQ(again, text);
}

TEST(OpenSimFiles, TrcOfOtherWritersAndErrors) {
  // OpenSim's own writer: trailing tabs, no generator, CRLF from Windows tools.
  const std::string other =
      "PathFileType\t4\t(X/Y/Z)\tsubject01.trc\r\n"
      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\t"
      "OrigNumFrames\r\n"
      "60\t60\t2\t1\tm\t60\t1\t2\r\n"
      "Frame#\tTime\tLASI\t\t\t\r\n"
      "\t\tX1\tY1\tZ1\t\r\n"
      "\r\n"
      "1\t0\t0.1\t0.9\t0.2\t\r\n"
      "2\t0.0166667\t0.11\t0.91\t0.21\t\r\n";
  TrcData data;
  ASSERT_TRUE(ParseTrc(other, "o.trc", &data).ok());
  EXPECT_EQ(data.markers, std::vector<std::string>{"LASI"});
  EXPECT_EQ(data.units, "m");
  EXPECT_EQ(data.positions[1][0], Eigen::Vector3d(0.11, 0.91, 0.21));
  EXPECT_TRUE(data.generator.empty());

  std::string text;
  ASSERT_TRUE(FormatTrc(MakeTrc(), &text).ok());
  EXPECT_EQ(ParseTrc("hello\n\n\n\n\n", "t.trc", &data).message(),
            "t.trc:1: not a TRC file (expected 'PathFileType')");
  std::string bad = text;
  bad.replace(bad.find("1700.25"), 7, "x");
  EXPECT_EQ(ParseTrc(bad, "t.trc", &data).message(), "t.trc:7: marker 'head': not a number 'x'");
  EXPECT_EQ(ParseTrc(text.substr(0, text.rfind("\n6\t") + 1), "t.trc", &data).message(),
            "t.trc: NumFrames is 3 but 2 rows follow");
  TrcData bad_name = MakeTrc();
  bad_name.markers[0] = "left knee";
  EXPECT_FALSE(FormatTrc(bad_name, &text).ok());
}

TEST(OpenSimFiles, MotRoundTripAndHeader) {
  MotData data;
  data.name = "walk joint angles";
  data.header = {{"generator", "libmocap mocap-export"}, {"units", "degrees"}};
  data.columns = {"pelvis_tilt", "left_knee_flexion"};
  for (int r = 0; r < 4; ++r) {
    data.times.push_back(r / 30.0);
    data.rows.push_back(Eigen::Vector2d(0.5 * r, 30.0 + 1.0 / 3.0));
  }
  std::string text;
  ASSERT_TRUE(FormatMot(data, &text).ok());
  const std::vector<std::string> lines = SplitLines(text);
  EXPECT_EQ(lines[0], "walk joint angles");
  EXPECT_EQ(lines[1], "version=1");
  EXPECT_EQ(lines[2], "nRows=4");
  EXPECT_EQ(lines[3], "nColumns=3");
  EXPECT_EQ(lines[4], "inDegrees=yes");
  EXPECT_EQ(lines[5], "generator=libmocap mocap-export");
  EXPECT_EQ(lines[7], "endheader");
  EXPECT_EQ(lines[8], "time\tpelvis_tilt\tleft_knee_flexion");
  EXPECT_EQ(lines[9], "0\t0\t30.333333333333332");
  MotData back;
  ASSERT_TRUE(ParseMot(text, "t.mot", &back).ok());
  EXPECT_EQ(back.columns, data.columns);
  EXPECT_EQ(back.times, data.times);
  EXPECT_EQ(back.rows[3], data.rows[3]);
  EXPECT_EQ(back.HeaderValue("generator"), "libmocap mocap-export");
  std::string again;
  ASSERT_TRUE(FormatMot(back, &again).ok());
  EXPECT_EQ(again, text);

  EXPECT_EQ(ParseMot("x\nversion=1\n", "t.mot", &back).message(), "t.mot: no 'endheader' line");
  std::string bad = text;
  bad.replace(bad.find("nRows=4"), 7, "nRows=5");
  EXPECT_EQ(ParseMot(bad, "t.mot", &back).message(), "t.mot: nRows is 5 but 4 rows follow");
  bad = text;
  bad.replace(bad.rfind("\t30.3"), 5, "\tabc");
  EXPECT_NE(ParseMot(bad, "t.mot", &back).message().find("t.mot:13: column 'left_knee_flexion'"),
            std::string::npos);
}

}  // namespace
}  // namespace mocap
