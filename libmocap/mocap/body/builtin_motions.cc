#include "mocap/body/builtin_motions.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include <glog/logging.h>

#include "mocap/core/rotation.h"

namespace mocap {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegree = kPi / 180.0;
constexpr double kFps = 30.0;

// Values are keyed in degrees (rotations) and metres (translations). The root's rotation is keyed
// as yaw (about world +Y), then pitch (forward lean, about the turned +X), then roll: the names
// "root_yaw", "root_pitch", "root_roll" stand for it.
struct Key {
  double time;
  double value;
};

// Quintic Hermite through the keys with zero acceleration at every key and Fritsch-Carlson-like
// velocities (0 at a hold or an extremum, else the harmonic mean of the neighbouring slopes):
// C2 everywhere, passing through keys in motion where the motion goes on, without overshoot
// between keys that move one way.
class Track {
 public:
  Track() = default;
  explicit Track(std::vector<Key> keys) : keys_(std::move(keys)) {
    CHECK(!keys_.empty());
    const size_t n = keys_.size();
    velocity_.assign(n, 0.0);
    for (size_t i = 1; i + 1 < n; ++i) {
      const double left =
          (keys_[i].value - keys_[i - 1].value) / (keys_[i].time - keys_[i - 1].time);
      const double right =
          (keys_[i + 1].value - keys_[i].value) / (keys_[i + 1].time - keys_[i].time);
      if (left * right > 0) velocity_[i] = 2.0 / (1.0 / left + 1.0 / right);
    }
  }

  double operator()(double t) const {
    if (keys_.empty()) return 0;
    if (t <= keys_.front().time) return keys_.front().value;
    if (t >= keys_.back().time) return keys_.back().value;
    size_t i = 0;
    while (keys_[i + 1].time < t) ++i;
    const double span = keys_[i + 1].time - keys_[i].time;
    const double s = (t - keys_[i].time) / span;
    const double s3 = s * s * s, s4 = s3 * s, s5 = s4 * s;
    const double h1 = 10 * s3 - 15 * s4 + 6 * s5;
    const double g0 = s - 6 * s3 + 8 * s4 - 3 * s5;
    const double g1 = -4 * s3 + 7 * s4 - 3 * s5;
    return keys_[i].value + h1 * (keys_[i + 1].value - keys_[i].value) +
           span * (g0 * velocity_[i] + g1 * velocity_[i + 1]);
  }

 private:
  std::vector<Key> keys_;
  std::vector<double> velocity_;
};

// A smooth (C2) step from 0 at t0 to 1 at t1.
double Ease(double t, double t0, double t1) {
  const double s = std::clamp((t - t0) / (t1 - t0), 0.0, 1.0);
  return s * s * s * (10 - 15 * s + 6 * s * s);
}

// max(0, x)^3: a C2 half-wave, for one foot lifting while the other stands.
double HalfWave(double x) { return x > 0 ? x * x * x : 0.0; }

// Smooth minimum (-tau log mean exp(-x / tau)): exact when the points are level (a flat foot),
// at most tau log(n) above the true minimum when one point is far lowest; keeps the root height
// C2 while the lowest foot point changes.
double SoftMin(const std::vector<double>& values, double tau) {
  const double lowest = *std::min_element(values.begin(), values.end());
  double sum = 0;
  for (double v : values) sum += std::exp(-(v - lowest) / tau);
  return lowest - tau * std::log(sum / values.size());
}

// A motion script: keyed tracks plus procedural additions, per DoF name.
class Script {
 public:
  Script(const Skeleton& skeleton, double duration) : skeleton_(skeleton), duration_(duration) {}

  void Keys(const std::string& name, std::vector<Key> keys) {
    tracks_[Check(name)] = Track(std::move(keys));
  }
  // Adds f(t) (degrees or metres) on top of the keys.
  void Add(const std::string& name, std::function<double(double)> f) {
    extras_[Check(name)].push_back(std::move(f));
  }
  // Both feet stay planted: the root moves horizontally so that their mean position holds still.
  void PlantFeet() { plant_feet_ = true; }

  Motion Render() const {
    Motion motion;
    motion.fps = kFps;
    const int frames = static_cast<int>(std::lround(duration_ * kFps)) + 1;
    const double rest_height = skeleton_.rest_joint_centre(Part::kPelvis).y();
    PosedSkeleton posed;
    Eigen::Vector3d previous_rotation = Eigen::Vector3d::Zero();
    Eigen::Vector3d start_feet = Eigen::Vector3d::Zero();
    std::vector<double> heights;
    for (int f = 0; f < frames; ++f) {
      const double t = f / kFps;
      BodyPose pose = BodyPose::Zero();
      for (int i = kNumRootDofs; i < kNumBodyDofs; ++i)
        pose[i] = Value(skeleton_.dof(i).name, t) * kDegree;
      const Eigen::Matrix3d rotation =
          (Eigen::AngleAxisd(Value("root_yaw", t) * kDegree, Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(Value("root_pitch", t) * kDegree, Eigen::Vector3d::UnitX()) *
           Eigen::AngleAxisd(Value("root_roll", t) * kDegree, Eigen::Vector3d::UnitZ()))
              .toRotationMatrix();
      Eigen::Vector3d w = VectorFromRotation(rotation);
      if (f > 0) w = ContinuousRotationVector(w, previous_rotation);
      previous_rotation = w;
      pose.segment<3>(3) = w;
      pose[0] = Value("root_tx", t);
      pose[1] = rest_height;
      pose[2] = Value("root_tz", t);
      // The keys are within the standard limits; a skeleton with narrower ones gets them clamped.
      skeleton_.ClampToLimits(&pose);

      // Feet: the root height that puts the (smooth) lowest foot point on the floor, and for
      // planted motions the horizontal shift that holds the feet's mean position.
      posed.Compute(skeleton_, pose);
      heights.clear();
      Eigen::Vector3d feet = Eigen::Vector3d::Zero();
      for (bool left : {true, false}) {
        const Part foot = left ? Part::kLeftFoot : Part::kRightFoot;
        for (const Eigen::Vector3d& point : FootContactPoints(skeleton_, left)) {
          heights.push_back((posed.world_from_rest(foot) * point).y());
        }
        feet += 0.5 * posed.joint_position(foot);
      }
      pose[1] -= SoftMin(heights, 0.002);
      if (f == 0) start_feet = feet;
      if (plant_feet_) {
        pose[0] -= feet.x() - start_feet.x();
        pose[2] -= feet.z() - start_feet.z();
      }
      motion.poses.push_back(pose);
    }
    return motion;
  }

 private:
  std::string Check(const std::string& name) const {
    static const char* kRootNames[] = {"root_yaw", "root_pitch", "root_roll", "root_tx", "root_tz"};
    for (const char* root : kRootNames) {
      if (name == root) return name;
    }
    const int index = skeleton_.DofIndex(name);
    CHECK(index >= kNumRootDofs) << "not a joint DoF: " << name;
    return name;
  }

  double Value(const std::string& name, double t) const {
    double value = 0;
    const auto track = tracks_.find(name);
    if (track != tracks_.end()) value = track->second(t);
    const auto extra = extras_.find(name);
    if (extra != extras_.end()) {
      for (const auto& f : extra->second) value += f(t);
    }
    return value;
  }

  const Skeleton& skeleton_;
  double duration_;
  std::map<std::string, Track> tracks_;
  std::map<std::string, std::vector<std::function<double(double)>>> extras_;
  bool plant_feet_ = false;
};

// Keys the same poses (named value sets) at the given times: poses[i] at times[i].
using PoseValues = std::map<std::string, double>;
void KeyPoses(const std::vector<double>& times, const std::vector<PoseValues>& poses,
              Script* script) {
  CHECK_EQ(times.size(), poses.size());
  std::map<std::string, std::vector<Key>> keys;
  for (const PoseValues& pose : poses) {
    for (const auto& [name, value] : pose) keys[name];
  }
  for (auto& [name, list] : keys) {
    for (size_t i = 0; i < times.size(); ++i) {
      const auto it = poses[i].find(name);
      list.push_back({times[i], it == poses[i].end() ? 0.0 : it->second});
    }
    script->Keys(name, list);
  }
}

// Arms hanging relaxed beside the body (the rest is an A-pose with the arms at 45 degrees).
PoseValues RelaxedArms() {
  return {{"left_shoulder_abduction", -37}, {"left_shoulder_twist", 10},
          {"left_elbow_flexion", 20},       {"right_shoulder_abduction", -37},
          {"right_shoulder_twist", -10},    {"right_elbow_flexion", 20}};
}

PoseValues Merge(PoseValues a, const PoseValues& b) {
  for (const auto& [name, value] : b) a[name] = value;
  return a;
}

Motion ArmsCross(const Skeleton& skeleton) {
  Script script(skeleton, 6.0);
  const PoseValues relaxed = RelaxedArms();
  // Forearms level in front of the chest, the left one above (found by inverse kinematics on the
  // default skeleton; the same angles fit other proportions closely).
  const PoseValues crossed = {{"left_shoulder_flexion", 57},
                              {"left_shoulder_abduction", -41},
                              {"left_shoulder_twist", 49},
                              {"left_elbow_flexion", 79},
                              {"right_shoulder_flexion", 48},
                              {"right_shoulder_abduction", -46},
                              {"right_shoulder_twist", -56},
                              {"right_elbow_flexion", 74},
                              {"neck_flexion", 8}};
  KeyPoses({0.0, 1.0, 2.4, 4.2, 5.4}, {relaxed, relaxed, crossed, crossed, relaxed}, &script);
  script.PlantFeet();
  return script.Render();
}

Motion Turn360(const Skeleton& skeleton) {
  Script script(skeleton, 10.0);
  KeyPoses({0.0}, {RelaxedArms()}, &script);
  script.Keys("root_yaw", {{0, 0}, {1.0, 0}, {9.0, 360}, {10, 360}});
  // Marching in place, a step per foot every 1.25 s, easing in and out.
  const auto envelope = [](double t) { return Ease(t, 0.4, 1.4) * (1 - Ease(t, 8.6, 9.6)); };
  const auto lift = [envelope](double t, bool left) {
    const double phase = std::sin(2 * kPi * 0.8 * (t - 0.4));
    return envelope(t) * HalfWave(left ? phase : -phase);
  };
  for (bool left : {true, false}) {
    const std::string side = left ? "left_" : "right_";
    script.Add(side + "hip_flexion", [=](double t) { return 35 * lift(t, left); });
    script.Add(side + "knee_flexion", [=](double t) { return 60 * lift(t, left); });
    script.Add(side + "ankle_flexion", [=](double t) { return -10 * lift(t, left); });
    // The arm swings forward with the opposite leg.
    script.Add(side + "shoulder_flexion", [=](double t) {
      const double phase = std::sin(2 * kPi * 0.8 * (t - 0.4));
      return 14 * envelope(t) * (left ? -phase : phase);
    });
  }
  return script.Render();
}

Motion SquatStand(const Skeleton& skeleton) {
  Script script(skeleton, 6.0);
  const PoseValues relaxed = RelaxedArms();
  // Knee 100, hip 105 and a 30-degree lean: with the ankle at knee - hip + lean the feet stay flat
  // (the relation is linear, so it holds all along the interpolation). The arms reach forward,
  // level with the shoulders.
  PoseValues squat = {{"root_pitch", 30},
                      {"waist_flexion", 15},
                      {"neck_flexion", -35},
                      {"left_hip_flexion", 105},
                      {"right_hip_flexion", 105},
                      {"left_knee_flexion", 100},
                      {"right_knee_flexion", 100},
                      {"left_ankle_flexion", 25},
                      {"right_ankle_flexion", 25},
                      {"left_shoulder_flexion", 125},
                      {"left_shoulder_abduction", 27},
                      {"left_shoulder_twist", 0},
                      {"left_elbow_flexion", 5},
                      {"right_shoulder_flexion", 125},
                      {"right_shoulder_abduction", 27},
                      {"right_shoulder_twist", 0},
                      {"right_elbow_flexion", 5}};
  KeyPoses({0.0, 1.0, 2.5, 3.5, 5.0}, {relaxed, relaxed, squat, squat, relaxed}, &script);
  script.PlantFeet();
  return script.Render();
}

Motion Swing(const Skeleton& skeleton) {
  Script script(skeleton, 6.0);
  // Stance: feet apart, knees and hips bent, leaning 15 degrees, looking left at the pitcher,
  // hands together by the right shoulder (arm angles by inverse kinematics on the default body).
  const PoseValues legs = {
      {"root_pitch", 15},          {"waist_flexion", 10},      {"left_hip_flexion", 25},
      {"right_hip_flexion", 25},   {"left_hip_abduction", 12}, {"right_hip_abduction", 12},
      {"left_knee_flexion", 20},   {"right_knee_flexion", 20}, {"left_ankle_flexion", 10},
      {"right_ankle_flexion", 10}, {"neck_flexion", -15}};
  auto pose = [&](double yaw, double back_twist, double neck_twist, std::array<double, 8> arms) {
    PoseValues p = legs;
    p["root_yaw"] = yaw;
    // The legs turn back against the pelvis so that the feet keep pointing forward (a positive
    // twist about the downward thigh turns the leg to the right).
    p["left_hip_twist"] = 0.8 * yaw;
    p["right_hip_twist"] = 0.8 * yaw;
    p["upper_back_twist"] = back_twist;
    p["neck_twist"] = neck_twist;
    const char* names[8] = {"left_shoulder_flexion",  "left_shoulder_abduction",
                            "left_shoulder_twist",    "left_elbow_flexion",
                            "right_shoulder_flexion", "right_shoulder_abduction",
                            "right_shoulder_twist",   "right_elbow_flexion"};
    for (int k = 0; k < 8; ++k) p[names[k]] = arms[k];
    return p;
  };
  const PoseValues stance = pose(0, 0, 50, {51, -57, 12, 87, 15, -21, -9, 127});
  const PoseValues load = pose(-15, -20, 60, {77, -62, 9, 84, 1, 8, 4, 140});
  const PoseValues contact = pose(30, 25, -10, {76, -39, 1, 5, 68, -38, -3, 5});
  const PoseValues follow = pose(45, 40, -25, {-10, 9, -2, 127, 108, -50, -2, 43});
  KeyPoses({0.0, 1.0, 1.8, 2.15, 2.55, 3.05, 3.8, 5.2},
           {stance, stance, load, load, contact, follow, follow, stance}, &script);
  script.PlantFeet();
  return script.Render();
}

Motion Wave(const Skeleton& skeleton) {
  Script script(skeleton, 5.0);
  const PoseValues relaxed = RelaxedArms();
  // The right hand up beside the head, forearm vertical; waving swings the forearm sideways.
  const PoseValues raised = Merge(relaxed, {{"right_shoulder_flexion", 27},
                                            {"right_shoulder_abduction", 54},
                                            {"right_shoulder_twist", 58},
                                            {"right_elbow_flexion", 80},
                                            {"neck_twist", -10}});
  KeyPoses({0.0, 0.5, 1.5, 3.8, 4.8}, {relaxed, relaxed, raised, raised, relaxed}, &script);
  const auto envelope = [](double t) { return Ease(t, 1.3, 1.8) * (1 - Ease(t, 3.5, 4.0)); };
  script.Add("right_elbow_flexion",
             [=](double t) { return 22 * envelope(t) * std::sin(2 * kPi * 1.5 * (t - 1.3)); });
  script.Add("right_wrist_flexion",
             [=](double t) { return 15 * envelope(t) * std::sin(2 * kPi * 1.5 * (t - 1.3)); });
  script.PlantFeet();
  return script.Render();
}

Motion ScanPose(const Skeleton& skeleton) {
  Script script(skeleton, 8.0);
  // The rest pose is the A-pose; only the root turns, a half circle to the left over 5 s.
  script.Keys("root_yaw", {{0, 0}, {2.0, 0}, {7.0, 180}, {8.0, 180}});
  return script.Render();
}

struct Builtin {
  const char* name;
  Motion (*make)(const Skeleton&);
};
const Builtin kBuiltins[] = {
    {"arms-cross", ArmsCross}, {"turn-360", Turn360}, {"squat-stand", SquatStand},
    {"swing", Swing},          {"wave", Wave},        {"scan-pose", ScanPose}};

}  // namespace

std::vector<std::string> BuiltinMotionNames() {
  std::vector<std::string> names;
  for (const Builtin& builtin : kBuiltins) names.push_back(builtin.name);
  return names;
}

Status MakeBuiltinMotion(const std::string& name, const Skeleton& skeleton, Motion* motion) {
  CHECK(motion != nullptr);
  for (const Builtin& builtin : kBuiltins) {
    if (name == builtin.name) {
      MOCAP_RETURN_IF_ERROR(skeleton.Validate());
      *motion = builtin.make(skeleton);
      return Status::Ok();
    }
  }
  std::string known;
  for (const Builtin& builtin : kBuiltins)
    known += std::string(known.empty() ? "" : ", ") + builtin.name;
  return Status::Error("builtin:" + name + ": unknown built-in motion (known: " + known + ")");
}

}  // namespace mocap
