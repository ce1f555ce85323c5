#include "mocap/eval/evaluate.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <set>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "mocap/io/file_util.h"
#include "mocap/testing/testing.h"

namespace mocap {
namespace {

// Rest positions of the 15 evaluation joints (x left, y up, z forward), canonical order.
std::vector<Eigen::Vector3d> RestJoints() {
  return {{0, 1.65, 0},       {0, 1.5, 0},        {0, 1.2, 0},        {0.18, 1.45, 0},
          {-0.18, 1.45, 0},   {0.2, 1.15, 0},     {-0.2, 1.15, 0},    {0.22, 0.9, 0.05},
          {-0.22, 0.9, 0.05}, {0.09, 0.93, 0},    {-0.09, 0.93, 0},   {0.1, 0.5, 0.01},
          {-0.1, 0.5, 0.01},  {0.1, 0.08, -0.01}, {-0.1, 0.08, -0.01}};
}

// A subject that walks and turns about the vertical, with some arm swing so that the motion is
// not rigid. `turn` scales the turning.
JointTrack Truth(int frames, double turn = 1.0, int first_frame = 0) {
  JointTrack track;
  track.joint_names = EvaluationJointNames();
  const std::vector<Eigen::Vector3d> rest = RestJoints();
  for (int k = 0; k < frames; ++k) {
    const Eigen::Matrix3d rotation =
        Eigen::AngleAxisd(turn * 0.05 * k, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Eigen::Vector3d translation(0.01 * k, 0.0, 0.02 * k);
    std::vector<Eigen::Vector3d> positions;
    for (size_t j = 0; j < rest.size(); ++j) {
      Eigen::Vector3d p = rest[j];
      if (j >= 5 && j <= 8) p.z() += 0.1 * std::sin(0.3 * k + j);  // arms swing
      positions.push_back(rotation * p + translation);
    }
    track.AddFrame(first_frame + k, (first_frame + k) / 30.0, positions);
  }
  return track;
}

// The truth pelvis frame of one frame (as docs/metrics.md defines it).
Eigen::Matrix3d Pelvis(const std::vector<Eigen::Vector3d>& p) {
  const Eigen::Vector3d x = (p[9] - p[10]).normalized();
  Eigen::Vector3d y = p[2] - 0.5 * (p[9] + p[10]);
  y = (y - y.dot(x) * x).normalized();
  Eigen::Matrix3d r;
  r << x, y, x.cross(y);
  return r;
}

TEST(EvaluateTest, PerfectResultIsZero) {
  const JointTrack truth = Truth(20);
  EvalReport report;
  ASSERT_TRUE(Evaluate(truth, truth, EvalOptions(), &report).ok());
  EXPECT_EQ(report.frames, 20);
  EXPECT_NEAR(report.mpjpe_mm, 0.0, 1e-9);
  EXPECT_NEAR(report.mpjpe13_mm, 0.0, 1e-9);
  EXPECT_NEAR(report.mpjpe_offset_corrected_mm, 0.0, 1e-9);
  EXPECT_DOUBLE_EQ(report.pck10, 1.0);
  ASSERT_EQ(report.per_joint_mm.size(), 15u);
  for (double e : report.per_joint_mm) EXPECT_NEAR(e, 0.0, 1e-9);
}

TEST(EvaluateTest, ConstantOffsetIsRemovedByTheOffsetCorrection) {
  // An offset fixed in the subject's pelvis frame (a different skeleton definition), different
  // per joint, while the subject turns: mpjpe shows it, the correction removes it.
  const JointTrack truth = Truth(30);
  JointTrack result = truth;
  std::vector<Eigen::Vector3d> offsets;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> uniform(-0.04, 0.04);
  for (int j = 0; j < 15; ++j) offsets.emplace_back(uniform(rng), uniform(rng), uniform(rng));
  for (int k = 0; k < result.num_frames(); ++k) {
    const Eigen::Matrix3d pelvis = Pelvis(truth.positions[k]);
    for (int j = 0; j < 15; ++j) result.positions[k][j] += pelvis * offsets[j];
  }
  EvalReport report;
  ASSERT_TRUE(Evaluate(result, truth, EvalOptions(), &report).ok());
  double mean = 0, mean13 = 0;
  for (int j = 0; j < 15; ++j) {
    EXPECT_NEAR(report.per_joint_mm[j], 1000 * offsets[j].norm(), 1e-6);
    EXPECT_TRUE(report.per_joint_offset[j].isApprox(offsets[j], 1e-9));
    mean += 1000 * offsets[j].norm() / 15;
    if (j < 13) mean13 += 1000 * offsets[j].norm() / 13;  // the ankles are the last two
  }
  EXPECT_NEAR(report.mpjpe_mm, mean, 1e-6);
  EXPECT_NEAR(report.mpjpe13_mm, mean13, 1e-6);
  EXPECT_GT(report.mpjpe_mm, 20.0);
  EXPECT_LT(report.mpjpe_offset_corrected_mm, 1e-6);

  // One world-fixed offset for a subject that does not turn: the same.
  const JointTrack straight = Truth(30, 0.0);
  JointTrack shifted = straight;
  const Eigen::Vector3d offset(0.03, -0.02, 0.04);
  for (auto& frame : shifted.positions) {
    for (auto& p : frame) p += offset;
  }
  ASSERT_TRUE(Evaluate(shifted, straight, EvalOptions(), &report).ok());
  EXPECT_NEAR(report.mpjpe_mm, 1000 * offset.norm(), 1e-6);
  EXPECT_NEAR(report.mpjpe13_mm, 1000 * offset.norm(), 1e-6);
  EXPECT_LT(report.mpjpe_offset_corrected_mm, 1e-6);
}

TEST(EvaluateTest, RigidAlignmentRecoversTheTransform) {
  const JointTrack truth = Truth(25);
  // The result lives in a world of its own: result = result_from_truth * truth, plus noise.
  Eigen::Isometry3d truth_from_result = Eigen::Isometry3d::Identity();
  truth_from_result.linear() =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, 1.0, -0.1).normalized()).toRotationMatrix();
  truth_from_result.translation() = Eigen::Vector3d(1.5, -0.2, 0.8);
  const Eigen::Isometry3d result_from_truth = truth_from_result.inverse();
  JointTrack result = truth;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.002);
  for (auto& frame : result.positions) {
    for (auto& p : frame)
      p = result_from_truth * p + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  }

  EvalReport none;
  ASSERT_TRUE(Evaluate(result, truth, EvalOptions(), &none).ok());
  EXPECT_GT(none.mpjpe_mm, 500.0);
  EXPECT_LT(none.pck10, 0.05);

  EvalOptions rigid_options;
  rigid_options.align = Align::kRigid;
  EvalReport rigid;
  ASSERT_TRUE(Evaluate(result, truth, rigid_options, &rigid).ok());
  EXPECT_LT(rigid.mpjpe_mm, 5.0);  // the noise: 2 mm per axis, ~3.2 mm in 3-D
  EXPECT_DOUBLE_EQ(rigid.pck10, 1.0);
  EXPECT_TRUE(rigid.alignment.isApprox(truth_from_result.matrix(), 2e-3))
      << rigid.alignment << "\n vs\n"
      << truth_from_result.matrix();
  EXPECT_NEAR(rigid.alignment.block(0, 0, 3, 3).determinant(), 1.0, 1e-12);
}

TEST(EvaluateTest, FitRigidTransformIsExactAndNeverReflects) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> uniform(-1, 1);
  Eigen::Matrix3Xd source(3, 10);
  for (int i = 0; i < 10; ++i)
    source.col(i) = Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng));
  const Eigen::Matrix3d rotation =
      Eigen::AngleAxisd(2.5, Eigen::Vector3d(1, -1, 0.5).normalized()).toRotationMatrix();
  const Eigen::Vector3d translation(0.3, 2.0, -1.0);
  const Eigen::Matrix3Xd target = (rotation * source).colwise() + translation;
  Eigen::Matrix4d fitted;
  ASSERT_TRUE(FitRigidTransform(source, target, &fitted).ok());
  EXPECT_TRUE(fitted.block(0, 0, 3, 3).isApprox(rotation, 1e-9));
  EXPECT_TRUE(fitted.block(0, 3, 3, 1).isApprox(translation, 1e-9));

  // A mirrored target: the best proper rotation, not the mirror.
  Eigen::Matrix3Xd mirrored = source;
  mirrored.row(0) *= -1;
  ASSERT_TRUE(FitRigidTransform(source, mirrored, &fitted).ok());
  EXPECT_NEAR(fitted.block(0, 0, 3, 3).determinant(), 1.0, 1e-9);

  Eigen::Matrix3Xd line(3, 5);
  for (int i = 0; i < 5; ++i) line.col(i) = Eigen::Vector3d(i, 2 * i, 0);
  EXPECT_FALSE(FitRigidTransform(line, line, &fitted).ok());
  EXPECT_FALSE(FitRigidTransform(source.leftCols(2), target.leftCols(2), &fitted).ok());
}

TEST(EvaluateTest, PckCountsEstimatesWithinTenCentimetres) {
  const JointTrack truth = Truth(10);
  JointTrack result = truth;
  // Frames 0-3: every joint 5 cm off; frames 4-9: the heads 15 cm off, the rest exact.
  for (int k = 0; k < 10; ++k) {
    for (int j = 0; j < 15; ++j) {
      if (k < 4) result.positions[k][j].x() += 0.05;
      if (k >= 4 && j == 0) result.positions[k][j].y() += 0.15;
    }
  }
  EvalReport report;
  ASSERT_TRUE(Evaluate(result, truth, EvalOptions(), &report).ok());
  EXPECT_NEAR(report.pck10, (150.0 - 6.0) / 150.0, 1e-12);
  EXPECT_NEAR(report.per_joint_pck10[0], 0.4, 1e-12);
  EXPECT_NEAR(report.per_joint_pck10[1], 1.0, 1e-12);
  EXPECT_NEAR(report.per_joint_mm[0], (4 * 50.0 + 6 * 150.0) / 10, 1e-9);
  EXPECT_NEAR(report.per_joint_mm[1], 4 * 50.0 / 10, 1e-9);
}

TEST(EvaluateTest, FramesAreMatchedByNumber) {
  // Truth 0..39 with a gap at 20..22 (markers lost); the result covers 10..45.
  const JointTrack full = Truth(46);
  JointTrack truth;
  truth.joint_names = full.joint_names;
  for (int k = 0; k < 40; ++k) {
    if (k < 20 || k > 22) truth.AddFrame(k, k / 30.0, full.positions[k]);
  }
  JointTrack result;
  result.joint_names = truth.joint_names;
  for (int k = 10; k <= 45; ++k) {
    // Frames without truth get garbage: a large error if they were matched.
    result.AddFrame(k, k / 30.0,
                    (k >= 20 && k <= 22) || k >= 40 ? full.positions[0] : full.positions[k]);
  }
  EvalReport report;
  ASSERT_TRUE(Evaluate(result, truth, EvalOptions(), &report).ok());
  EXPECT_EQ(report.frames, 30 - 3);
  EXPECT_EQ(report.frames_without_truth, 3 + 6);
  EXPECT_NEAR(report.mpjpe_mm, 0.0, 1e-9);

  // Joint columns in another order are matched by name.
  JointTrack shuffled;
  shuffled.joint_names = truth.joint_names;
  std::reverse(shuffled.joint_names.begin(), shuffled.joint_names.end());
  for (int k = 0; k < 40; ++k) {
    std::vector<Eigen::Vector3d> p = full.positions[k];
    std::reverse(p.begin(), p.end());
    shuffled.AddFrame(k, k / 30.0, p);
  }
  ASSERT_TRUE(Evaluate(shuffled, truth, EvalOptions(), &report).ok());
  EXPECT_NEAR(report.mpjpe_mm, 0.0, 1e-9);
}

TEST(EvaluateTest, BadInputsAreErrors) {
  const JointTrack truth = Truth(10);
  EvalReport report;

  // A missing joint.
  JointTrack fewer;
  fewer.joint_names = truth.joint_names;
  fewer.joint_names.pop_back();
  for (int k = 0; k < 10; ++k) {
    std::vector<Eigen::Vector3d> p = truth.positions[k];
    p.pop_back();
    fewer.AddFrame(k, k / 30.0, p);
  }
  Status status = Evaluate(fewer, truth, EvalOptions(), &report);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("right_ankle"), std::string::npos) << status.message();
  EXPECT_NE(status.message().find("result"), std::string::npos) << status.message();

  // A missing frame inside the result's span.
  JointTrack gap;
  gap.joint_names = truth.joint_names;
  for (int k = 0; k < 10; ++k) {
    if (k != 4) gap.AddFrame(k, k / 30.0, truth.positions[k]);
  }
  status = Evaluate(gap, truth, EvalOptions(), &report);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("frame 4"), std::string::npos) << status.message();

  // No frame in common.
  status = Evaluate(Truth(5, 1.0, 100), truth, EvalOptions(), &report);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("no frame in common"), std::string::npos) << status.message();

  // NaN.
  JointTrack nan = truth;
  nan.positions[3][2].y() = std::nan("");
  status = Evaluate(nan, truth, EvalOptions(), &report);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("torso"), std::string::npos) << status.message();
  status = Evaluate(truth, nan, EvalOptions(), &report);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("truth"), std::string::npos) << status.message();
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

TEST(EvaluateRunTest, ReadsFilesAndTheSummary) {
  const std::string dir = testing::MakeTempDir("eval_run");
  const std::string seq = JoinPath(dir, "seq");
  const std::string result = JoinPath(dir, "result");
  ASSERT_TRUE(EnsureDirectory(JoinPath(seq, "truth")).ok());
  ASSERT_TRUE(EnsureDirectory(result).ok());
  const JointTrack truth = Truth(50);
  ASSERT_TRUE(WriteJointsCsv(JoinPath(seq, "truth/joints.csv"), truth).ok());
  JointTrack shifted = truth;
  for (auto& frame : shifted.positions) {
    for (auto& p : frame) p.y() += 0.02;
  }
  ASSERT_TRUE(WriteJointsCsv(JoinPath(result, "joints.csv"), shifted).ok());

  EvalReport report;
  // No summary yet: those keys are null.
  ASSERT_TRUE(EvaluateRun(result, seq, EvalOptions(), &report).ok());
  EXPECT_NEAR(report.mpjpe_mm, 20.0, 1e-6);
  EXPECT_FALSE(report.effective_ratio.has_value());
  nlohmann::json json = nlohmann::json::parse(EvalReportToJson(report));
  EXPECT_TRUE(json["effective_ratio"].is_null());
  EXPECT_TRUE(json["reinit_fraction"].is_null());
  EXPECT_TRUE(json["ms_per_frame"].is_null());

  WriteText(JoinPath(result, "summary.json"),
            R"({"frames": 50, "reinit_frames": [3, 17], "effective_ratio": [0.897, 0.909],
                "ms_per_frame": {"mean": 120.5, "median": 110, "p95": 200}})");
  // The truth given as a file works too.
  EvalOptions rigid;
  rigid.align = Align::kRigid;
  ASSERT_TRUE(EvaluateRun(result, JoinPath(seq, "truth/joints.csv"), rigid, &report).ok());
  EXPECT_LT(report.mpjpe_mm, 1e-6);
  ASSERT_TRUE(report.reinit_fraction.has_value());
  EXPECT_DOUBLE_EQ(*report.reinit_fraction, 2.0 / 50.0);
  ASSERT_TRUE(report.effective_ratio.has_value());
  EXPECT_EQ(report.effective_ratio->size(), 2u);
  EXPECT_DOUBLE_EQ(report.ms_per_frame->median, 110.0);

  // Exactly the keys of DESIGN.md §6 (+ alignment with rigid, + our format marker).
  json = nlohmann::json::parse(EvalReportToJson(report));
  std::set<std::string> keys;
  for (auto it = json.begin(); it != json.end(); ++it) keys.insert(it.key());
  const std::set<std::string> expected = {
      "mpjpe_mm", "mpjpe13_mm",      "per_joint_mm",    "mpjpe_offset_corrected_mm",
      "pck10",    "effective_ratio", "reinit_fraction", "ms_per_frame",
      "frames",   "alignment",       "format"};
  EXPECT_EQ(keys, expected);
  EXPECT_EQ(json["per_joint_mm"].size(), 15u);
  EXPECT_EQ(json["frames"].get<int>(), 50);
  EXPECT_EQ(json["alignment"].size(), 4u);
  EXPECT_NEAR(json["alignment"][1][3].get<double>(), -0.02, 1e-9);
  EXPECT_NEAR(json["effective_ratio"][1].get<double>(), 0.909, 1e-12);
  ASSERT_TRUE(EvaluateRun(result, seq, EvalOptions(), &report).ok());
  json = nlohmann::json::parse(EvalReportToJson(report));
  EXPECT_FALSE(json.contains("alignment"));

  // The table names every joint.
  const std::string table = FormatEvalTable(report);
  for (const std::string& joint : EvaluationJointNames()) {
    EXPECT_NE(table.find(joint), std::string::npos) << joint;
  }

  // The chart is a PNG.
  const std::string png = JoinPath(dir, "chart.png");
  ASSERT_TRUE(WriteErrorChart(report, png).ok());
  std::string bytes;
  ASSERT_TRUE(ReadFile(png, &bytes).ok());
  ASSERT_GT(bytes.size(), 1000u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
  // A missing folder is made; a path under a file is an error that names it.
  ASSERT_TRUE(WriteErrorChart(report, JoinPath(dir, "new/folder/chart.png")).ok());
  const Status under_file = WriteErrorChart(report, JoinPath(png, "chart.png"));
  EXPECT_FALSE(under_file.ok());
  EXPECT_NE(under_file.message().find("chart.png"), std::string::npos) << under_file.message();
}

// Frames the tracker declared skipped (summary.json skipped_frames, e.g. nobody in view) may be
// missing from the result; they are counted, not evaluated. Any other missing frame is an error.
TEST(EvaluateRunTest, FramesTheTrackerSkippedAreCountedNotErrors) {
  const std::string dir = testing::MakeTempDir("eval_skipped");
  const std::string seq = JoinPath(dir, "seq");
  const std::string result = JoinPath(dir, "result");
  ASSERT_TRUE(EnsureDirectory(JoinPath(seq, "truth")).ok());
  ASSERT_TRUE(EnsureDirectory(result).ok());
  const JointTrack truth = Truth(20);
  ASSERT_TRUE(WriteJointsCsv(JoinPath(seq, "truth/joints.csv"), truth).ok());
  JointTrack gaps;
  gaps.joint_names = truth.joint_names;
  for (int k = 0; k < truth.num_frames(); ++k) {
    if (truth.frames[k] >= 5 && truth.frames[k] < 8) continue;  // frames 5, 6, 7 missing
    gaps.AddFrame(truth.frames[k], truth.times[k], truth.positions[k]);
  }
  ASSERT_TRUE(WriteJointsCsv(JoinPath(result, "joints.csv"), gaps).ok());
  EvalReport report;
  WriteText(JoinPath(result, "summary.json"),
            R"({"frames": 17, "skipped_frames": [{"frame": 5, "reason": "nobody found"},
                {"frame": 6, "reason": "nobody found"}]})");
  const Status one_undeclared = EvaluateRun(result, seq, EvalOptions(), &report);
  ASSERT_FALSE(one_undeclared.ok());
  EXPECT_NE(one_undeclared.message().find("frame 7 is missing"), std::string::npos)
      << one_undeclared.message();
  WriteText(JoinPath(result, "summary.json"),
            R"({"frames": 17, "skipped_frames": [{"frame": 5, "reason": "nobody found"},
                {"frame": 6, "reason": "nobody found"}, {"frame": 7, "reason": "nobody found"}]})");
  const Status declared = EvaluateRun(result, seq, EvalOptions(), &report);
  ASSERT_TRUE(declared.ok()) << declared.message();
  EXPECT_EQ(report.frames, 17);
  EXPECT_EQ(report.frames_skipped_by_tracker, 3);
  EXPECT_LT(report.mpjpe_mm, 1e-9);
  EXPECT_NE(FormatEvalTable(report).find("3 truth frames the tracker skipped"), std::string::npos);
}

TEST(EvaluateRunTest, BadFilesNameTheFile) {
  const std::string dir = testing::MakeTempDir("eval_bad");
  const std::string seq = JoinPath(dir, "seq");
  const std::string result = JoinPath(dir, "result");
  ASSERT_TRUE(EnsureDirectory(JoinPath(seq, "truth")).ok());
  ASSERT_TRUE(EnsureDirectory(result).ok());
  const std::string truth_csv = JoinPath(seq, "truth/joints.csv");
  const std::string result_csv = JoinPath(result, "joints.csv");
  EvalReport report;

  // No joints.csv in the result.
  ASSERT_TRUE(WriteJointsCsv(truth_csv, Truth(5)).ok());
  Status status = EvaluateRun(result, seq, EvalOptions(), &report);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find(result_csv), std::string::npos) << status.message();

  // No truth.
  ASSERT_TRUE(WriteJointsCsv(result_csv, Truth(5)).ok());
  status = EvaluateRun(result, JoinPath(dir, "elsewhere"), EvalOptions(), &report);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("elsewhere"), std::string::npos) << status.message();

  // A NaN and an unknown joint.
  WriteText(result_csv, "frame,time,joint,x,y,z\n0,0,head,nan,1,2\n");
  status = EvaluateRun(result, seq, EvalOptions(), &report);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find(result_csv), std::string::npos) << status.message();
  WriteText(result_csv, "frame,time,joint,x,y,z\n0,0,nose,0,1,2\n");
  status = EvaluateRun(result, seq, EvalOptions(), &report);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find(result_csv), std::string::npos) << status.message();

  // A result without all the joints, and one without common frames.
  JointTrack fewer = Truth(5);
  fewer.joint_names.resize(14);
  for (auto& frame : fewer.positions) frame.resize(14);
  ASSERT_TRUE(WriteJointsCsv(result_csv, fewer).ok());
  status = EvaluateRun(result, seq, EvalOptions(), &report);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find(result_csv), std::string::npos) << status.message();
  EXPECT_NE(status.message().find("right_ankle"), std::string::npos) << status.message();
  ASSERT_TRUE(WriteJointsCsv(result_csv, Truth(5, 1.0, 500)).ok());
  status = EvaluateRun(result, seq, EvalOptions(), &report);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find(result_csv), std::string::npos) << status.message();

  // A broken summary.
  ASSERT_TRUE(WriteJointsCsv(result_csv, Truth(5)).ok());
  const std::string summary = JoinPath(result, "summary.json");
  WriteText(summary, "{\"frames\": 5, ");
  status = EvaluateRun(result, seq, EvalOptions(), &report);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find(summary), std::string::npos) << status.message();
  WriteText(summary, R"({"frames": 5, "effective_ratio": "high"})");
  status = EvaluateRun(result, seq, EvalOptions(), &report);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.message().find("effective_ratio"), std::string::npos) << status.message();
}

}  // namespace
}  // namespace mocap
