#pragma once

// Joint tracks (truth/joints.csv, RESULT/joints.csv) and pose tracks (RESULT/poses.csv) of
// DESIGN.md §5. (Issue 3, ready for the simulator.) io does not know the body model: poses are
// named columns of numbers, and the body module maps the names to its DoFs.

#include <fstream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/core/status.h"
#include "mocap/io/atomic_output.h"

namespace mocap {

// The 15 evaluation joints of DESIGN.md §5 in their canonical order: head, neck, torso,
// left_shoulder, right_shoulder, left_elbow, right_elbow, left_wrist, right_wrist, left_hip,
// right_hip, left_knee, right_knee, left_ankle, right_ankle.
const std::vector<std::string>& EvaluationJointNames();
// Index in EvaluationJointNames(), or -1.
int EvaluationJointIndex(const std::string& name);

// Joint positions over frames: positions[i][j] is joint joint_names[j] in frames[i] at times[i].
struct JointTrack {
  std::vector<std::string> joint_names;
  std::vector<int> frames;
  std::vector<double> times;                            // seconds
  std::vector<std::vector<Eigen::Vector3d>> positions;  // world metres
  // How sure the tracker is of each joint, in [0, 1], per frame and joint (the optional trailing
  // `confidence` column of joints.csv); empty when the file has none.
  std::vector<std::vector<double>> confidence;

  int num_frames() const { return static_cast<int>(frames.size()); }
  // Index of a joint in joint_names, or -1.
  int JointIndex(const std::string& name) const;
  // Appends a frame; CHECKs that it has one position per joint name.
  void AddFrame(int frame, double time, std::vector<Eigen::Vector3d> joint_positions);
  // Index of the row for frame number `frame`, or -1 (frames are increasing: binary search).
  int FindFrame(int frame) const;
};

// joints.csv: header frame,time,joint,x,y,z[,confidence]; one row per frame and joint, a frame's
// rows together. Reading: a `confidence` column, when present, must hold numbers in [0, 1]; joint
// names must be evaluation joints; joint_names is their order in the first frame,
// and every frame must hold exactly those joints once each; frame numbers strictly increase;
// numbers must be finite. Errors name the file and line.
Status ReadJointsCsv(const std::string& path, JointTrack* track);
// Standalone joints / poses CSV files a tool writes (mocap-scan --joints, --pose): an existing
// file is replaced only when it starts with our header.
OutputKind JointsCsvKind();
OutputKind PosesCsvKind();
// Writes atomically (with the confidence column when track.confidence is not empty); CHECKs the
// track's shape, returns an error for non-finite numbers or joint
// names that are not evaluation joints.
Status WriteJointsCsv(const std::string& path, const JointTrack& track);

// joints.csv written as a run goes, so that it can be followed (mocap-track writes it into the
// staged result folder): the header at Open, each frame's rows appended and flushed. The rows
// are WriteJointsCsv's (no confidence column). Errors name the file.
class JointsCsvAppender {
 public:
  Status Open(const std::string& path, std::vector<std::string> joint_names);
  // One position per joint name; frame numbers increasing.
  Status Append(int frame, double time, const std::vector<Eigen::Vector3d>& positions);
  void Close() { file_.close(); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::vector<std::string> joint_names_;
  std::ofstream file_;
};

// poses.csv: header frame,time,<name>,...; one row per frame.
struct PoseTrack {
  std::vector<std::string> column_names;  // the named DoFs after frame and time
  std::vector<int> frames;
  std::vector<double> times;            // seconds
  std::vector<Eigen::VectorXd> values;  // one entry per column name

  int num_frames() const { return static_cast<int>(frames.size()); }
  void AddFrame(int frame, double time, const Eigen::VectorXd& row);
};

// Reading: the header must start with frame,time and name every further column once; frame
// numbers strictly increase; every number finite.
Status ReadPosesCsv(const std::string& path, PoseTrack* track);
Status WritePosesCsv(const std::string& path, const PoseTrack& track);

}  // namespace mocap
