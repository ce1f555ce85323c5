#include "mocap/io/motion_csv.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <glog/logging.h>

#include "mocap/core/text.h"
#include "mocap/io/csv.h"

namespace mocap {

const std::vector<std::string>& EvaluationJointNames() {
  static const std::vector<std::string> names = {
      "head",       "neck",        "torso",      "left_shoulder", "right_shoulder",
      "left_elbow", "right_elbow", "left_wrist", "right_wrist",   "left_hip",
      "right_hip",  "left_knee",   "right_knee", "left_ankle",    "right_ankle"};
  return names;
}

int EvaluationJointIndex(const std::string& name) {
  const std::vector<std::string>& names = EvaluationJointNames();
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

int JointTrack::JointIndex(const std::string& name) const {
  const auto it = std::find(joint_names.begin(), joint_names.end(), name);
  return it == joint_names.end() ? -1 : static_cast<int>(it - joint_names.begin());
}

void JointTrack::AddFrame(int frame, double time, std::vector<Eigen::Vector3d> joint_positions) {
  CHECK_EQ(joint_positions.size(), joint_names.size());
  frames.push_back(frame);
  times.push_back(time);
  positions.push_back(std::move(joint_positions));
}

int JointTrack::FindFrame(int frame) const {
  const auto it = std::lower_bound(frames.begin(), frames.end(), frame);
  return it != frames.end() && *it == frame ? static_cast<int>(it - frames.begin()) : -1;
}

Status ReadJointsCsv(const std::string& path, JointTrack* track) {
  CsvReader csv;
  MOCAP_RETURN_IF_ERROR(csv.Open(path));
  int c_frame, c_time, c_joint, c_x, c_y, c_z;
  MOCAP_RETURN_IF_ERROR(csv.RequireColumn("frame", &c_frame));
  MOCAP_RETURN_IF_ERROR(csv.RequireColumn("time", &c_time));
  MOCAP_RETURN_IF_ERROR(csv.RequireColumn("joint", &c_joint));
  MOCAP_RETURN_IF_ERROR(csv.RequireColumn("x", &c_x));
  MOCAP_RETURN_IF_ERROR(csv.RequireColumn("y", &c_y));
  MOCAP_RETURN_IF_ERROR(csv.RequireColumn("z", &c_z));
  const int c_confidence = csv.Column("confidence");  // optional

  JointTrack result;
  // The frame being assembled: joints seen so far and their positions (and confidences).
  std::vector<Eigen::Vector3d> current;
  std::vector<double> current_confidence;
  std::vector<bool> seen;
  int current_frame = 0;
  double current_time = 0;
  bool in_frame = false;
  bool first_frame_done = false;
  int frame_start_line = 0;

  const auto finish_frame = [&]() -> Status {
    if (!first_frame_done) {
      first_frame_done = true;
    } else {
      for (size_t j = 0; j < seen.size(); ++j) {
        if (!seen[j]) {
          return Status::Error(path + ":" + std::to_string(frame_start_line) + ": frame " +
                               std::to_string(current_frame) + " has no row for joint '" +
                               result.joint_names[j] + "'");
        }
      }
    }
    result.frames.push_back(current_frame);
    result.times.push_back(current_time);
    result.positions.push_back(current);
    if (c_confidence >= 0) result.confidence.push_back(current_confidence);
    return Status::Ok();
  };

  while (true) {
    bool end = false;
    MOCAP_RETURN_IF_ERROR(csv.Next(&end));
    if (end) break;
    int frame = 0;
    double time = 0;
    Eigen::Vector3d p;
    const std::string& joint = csv.field(c_joint);
    MOCAP_RETURN_IF_ERROR(csv.GetInt(c_frame, &frame));
    MOCAP_RETURN_IF_ERROR(csv.GetDouble(c_time, &time));
    MOCAP_RETURN_IF_ERROR(csv.GetDouble(c_x, &p.x()));
    MOCAP_RETURN_IF_ERROR(csv.GetDouble(c_y, &p.y()));
    MOCAP_RETURN_IF_ERROR(csv.GetDouble(c_z, &p.z()));
    double confidence = 1.0;
    if (c_confidence >= 0) {
      MOCAP_RETURN_IF_ERROR(csv.GetDouble(c_confidence, &confidence));
      if (confidence < 0.0 || confidence > 1.0) {
        return csv.ColumnError(c_confidence, "must be in [0, 1]");
      }
    }
    if (EvaluationJointIndex(joint) < 0) {
      return csv.ColumnError(c_joint, "unknown joint " + Excerpt(joint));
    }
    if (!in_frame || frame != current_frame) {
      if (in_frame) {
        if (frame < current_frame || (frame != current_frame && result.FindFrame(frame) >= 0)) {
          return csv.Error("frame " + std::to_string(frame) + " after frame " +
                           std::to_string(current_frame) +
                           " (frames must increase and a frame's rows must be together)");
        }
        MOCAP_RETURN_IF_ERROR(finish_frame());
      }
      in_frame = true;
      current_frame = frame;
      current_time = time;
      frame_start_line = csv.line();
      if (first_frame_done) {
        current.assign(result.joint_names.size(), Eigen::Vector3d::Zero());
        current_confidence.assign(result.joint_names.size(), 1.0);
        seen.assign(result.joint_names.size(), false);
      } else {
        current.clear();
        current_confidence.clear();
      }
    }
    if (time != current_time) {
      return csv.ColumnError(c_time, "time differs from the frame's first row");
    }
    if (!first_frame_done) {
      // The first frame defines the joint set and order.
      if (std::find(result.joint_names.begin(), result.joint_names.end(), joint) !=
          result.joint_names.end()) {
        return csv.Error("joint " + Excerpt(joint) + " twice in frame " + std::to_string(frame));
      }
      result.joint_names.push_back(joint);
      current.push_back(p);
      current_confidence.push_back(confidence);
    } else {
      const int j = result.JointIndex(joint);
      if (j < 0) {
        return csv.Error("joint " + Excerpt(joint) + " is not in the first frame");
      }
      if (seen[j])
        return csv.Error("joint " + Excerpt(joint) + " twice in frame " + std::to_string(frame));
      seen[j] = true;
      current[j] = p;
      current_confidence[j] = confidence;
    }
  }
  if (in_frame) MOCAP_RETURN_IF_ERROR(finish_frame());
  *track = std::move(result);
  return Status::Ok();
}

Status WriteJointsCsv(const std::string& path, const JointTrack& track) {
  CHECK_EQ(track.frames.size(), track.times.size());
  CHECK_EQ(track.frames.size(), track.positions.size());
  for (const std::string& name : track.joint_names) {
    if (EvaluationJointIndex(name) < 0) {
      return Status::Error(path + ": " + Excerpt(name) + " is not an evaluation joint");
    }
  }
  const bool with_confidence = !track.confidence.empty();
  if (with_confidence) CHECK_EQ(track.confidence.size(), track.frames.size());
  std::vector<std::string> header = {"frame", "time", "joint", "x", "y", "z"};
  if (with_confidence) header.push_back("confidence");
  CsvWriter csv(header);
  for (size_t i = 0; i < track.frames.size(); ++i) {
    CHECK_EQ(track.positions[i].size(), track.joint_names.size());
    if (with_confidence) CHECK_EQ(track.confidence[i].size(), track.joint_names.size());
    if (i > 0 && track.frames[i] <= track.frames[i - 1]) {
      return Status::Error(path + ": frame numbers must increase (frame " +
                           std::to_string(track.frames[i]) + " after " +
                           std::to_string(track.frames[i - 1]) + ")");
    }
    if (!std::isfinite(track.times[i])) {
      return Status::Error(path + ": frame " + std::to_string(track.frames[i]) +
                           ": time is not finite");
    }
    for (size_t j = 0; j < track.joint_names.size(); ++j) {
      const Eigen::Vector3d& p = track.positions[i][j];
      if (!p.allFinite()) {
        return Status::Error(path + ": frame " + std::to_string(track.frames[i]) + ": joint '" +
                             track.joint_names[j] + "' is not finite");
      }
      csv.Add(track.frames[i]).Add(track.times[i]).Add(track.joint_names[j]);
      csv.Add(p.x()).Add(p.y()).Add(p.z());
      if (with_confidence) {
        const double c = track.confidence[i][j];
        if (!(c >= 0.0 && c <= 1.0)) {
          return Status::Error(path + ": frame " + std::to_string(track.frames[i]) + ": joint '" +
                               track.joint_names[j] + "': confidence must be in [0, 1]");
        }
        csv.Add(c);
      }
      csv.EndRow();
    }
  }
  return csv.Write(path);
}

namespace {

std::vector<std::string> JointsCsvHeader() { return {"frame", "time", "joint", "x", "y", "z"}; }

}  // namespace

Status JointsCsvAppender::Open(const std::string& path, std::vector<std::string> joint_names) {
  path_ = path;
  joint_names_ = std::move(joint_names);
  file_.close();
  file_.open(path, std::ios::binary | std::ios::trunc);
  CsvWriter header(JointsCsvHeader());
  file_ << header.contents();
  file_.flush();
  if (!file_) return Status::Error(path + ": cannot write");
  return Status::Ok();
}

Status JointsCsvAppender::Append(int frame, double time,
                                 const std::vector<Eigen::Vector3d>& positions) {
  CHECK_EQ(positions.size(), joint_names_.size());
  CsvWriter csv(JointsCsvHeader());
  const size_t header_size = csv.contents().size();
  for (size_t j = 0; j < joint_names_.size(); ++j) {
    csv.Add(frame).Add(time).Add(joint_names_[j]);
    csv.Add(positions[j].x()).Add(positions[j].y()).Add(positions[j].z());
    csv.EndRow();
  }
  file_.write(csv.contents().data() + header_size,
              static_cast<std::streamsize>(csv.contents().size() - header_size));
  file_.flush();
  if (!file_) return Status::Error(path_ + ": cannot write");
  return Status::Ok();
}

void PoseTrack::AddFrame(int frame, double time, const Eigen::VectorXd& row) {
  CHECK_EQ(static_cast<size_t>(row.size()), column_names.size());
  frames.push_back(frame);
  times.push_back(time);
  values.push_back(row);
}

Status ReadPosesCsv(const std::string& path, PoseTrack* track) {
  CsvReader csv;
  MOCAP_RETURN_IF_ERROR(csv.Open(path));
  const std::vector<std::string>& header = csv.header();
  if (header.size() < 2 || header[0] != "frame" || header[1] != "time") {
    return Status::Error(path + ": the header must start with frame,time");
  }
  PoseTrack result;
  result.column_names.assign(header.begin() + 2, header.end());
  const int n = static_cast<int>(result.column_names.size());
  Eigen::VectorXd row(n);
  while (true) {
    bool end = false;
    MOCAP_RETURN_IF_ERROR(csv.Next(&end));
    if (end) break;
    int frame = 0;
    double time = 0;
    MOCAP_RETURN_IF_ERROR(csv.GetInt(0, &frame));
    MOCAP_RETURN_IF_ERROR(csv.GetDouble(1, &time));
    for (int k = 0; k < n; ++k) MOCAP_RETURN_IF_ERROR(csv.GetDouble(k + 2, &row[k]));
    if (!result.frames.empty() && frame <= result.frames.back()) {
      return csv.Error("frame " + std::to_string(frame) + " after frame " +
                       std::to_string(result.frames.back()) + " (frames must increase)");
    }
    result.AddFrame(frame, time, row);
  }
  *track = std::move(result);
  return Status::Ok();
}

Status WritePosesCsv(const std::string& path, const PoseTrack& track) {
  CHECK_EQ(track.frames.size(), track.times.size());
  CHECK_EQ(track.frames.size(), track.values.size());
  std::vector<std::string> header = {"frame", "time"};
  std::set<std::string> names;
  for (const std::string& name : track.column_names) {
    if (name.empty() || name == "frame" || name == "time" || !names.insert(name).second) {
      return Status::Error(path + ": bad or duplicate column name " + Excerpt(name));
    }
    header.push_back(name);
  }
  CsvWriter csv(header);
  for (size_t i = 0; i < track.frames.size(); ++i) {
    CHECK_EQ(static_cast<size_t>(track.values[i].size()), track.column_names.size());
    if (i > 0 && track.frames[i] <= track.frames[i - 1]) {
      return Status::Error(path + ": frame numbers must increase (frame " +
                           std::to_string(track.frames[i]) + " after " +
                           std::to_string(track.frames[i - 1]) + ")");
    }
    if (!std::isfinite(track.times[i]) || !track.values[i].allFinite()) {
      return Status::Error(path + ": frame " + std::to_string(track.frames[i]) +
                           ": a value is not finite");
    }
    csv.Add(track.frames[i]).Add(track.times[i]);
    for (int k = 0; k < track.values[i].size(); ++k) csv.Add(track.values[i][k]);
    csv.EndRow();
  }
  return csv.Write(path);
}

OutputKind JointsCsvKind() { return FileKindByPrefix("joints CSV file", "frame,time,joint,x,y,z"); }

OutputKind PosesCsvKind() { return FileKindByPrefix("poses CSV file", "frame,time,"); }

}  // namespace mocap
