// Detection alone (issue "pose detection"): every Nth frame of a sequence detected independently
// from both cameras — the background-free foreground inside the capture cylinder (as the tracker
// prepares it for detection), the shipped forest, joint proposals and the skeleton fit, taking
// the fit with the lowest cost (no tracking energy) — against the truth joints. Prints the mean
// joint error and the median milliseconds per frame (preprocessing excluded, one thread).
//
//   build/bin/detection_bench SEQ [EVERY=5] [FOREST=data/detector/parts.forest] [STRIDE=2]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "mocap/body/body_io.h"
#include "mocap/detection/pose_detector.h"
#include "mocap/io/file_util.h"
#include "mocap/io/motion_csv.h"
#include "mocap/io/sequence.h"
#include "mocap/preprocess/preprocessor.h"
#include "mocap/tracking/tracker.h"

namespace {

int Fail(const mocap::Status& status) {
  std::fprintf(stderr, "detection_bench: %s\n", status.message().c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace mocap;
  if (argc < 2) {
    std::fprintf(stderr, "usage: detection_bench SEQ [EVERY] [FOREST] [STRIDE]\n");
    return 2;
  }
  const std::string seq = argv[1];
  const int every = argc > 2 ? std::max(1, std::atoi(argv[2])) : 5;
  const std::string forest_path = argc > 3 ? argv[3] : "data/detector/parts.forest";
  SequenceReader reader;
  Status status = reader.Open(seq);
  if (!status.ok()) return Fail(status);
  BodyModel body;
  status = LoadBody(JoinPath(JoinPath(seq, "truth"), "body"), "", &body);
  if (!status.ok()) return Fail(status);
  PartForest forest;
  status = forest.Read(forest_path);
  if (!status.ok()) return Fail(status);
  JointTrack truth;
  status = reader.ReadTruth(&truth);
  if (!status.ok()) return Fail(status);

  std::vector<Camera> cameras;
  std::vector<std::unique_ptr<Preprocessor>> preprocessors;
  PreprocessOptions options;
  options.temporal_denoise = false;
  options.floor = FloorSource::kExtrinsics;
  options.floor_margin_m = 0.1;
  for (const RigCamera& camera : reader.rig().cameras) {
    cameras.push_back(camera.camera);
    preprocessors.push_back(std::make_unique<Preprocessor>(camera.camera, options));
  }
  const Eigen::Vector3d centre = CaptureCentre(cameras);  // as the tracker's detection
  const double radius = TrackerOptions().detection_region_radius_m;

  PoseDetectorOptions detector_options;
  if (argc > 4) detector_options.stride = std::max(1, std::atoi(argv[4]));
  PoseDetector detector(&forest, &body, detector_options);
  std::vector<PreprocessedFrame> frames(cameras.size());
  std::vector<double> errors, milliseconds, classify_ms, propose_ms, fit_ms;
  DepthImage depth;
  for (int f = 0; f < truth.num_frames(); f += every) {
    std::vector<const FloatImage*> depths;
    std::vector<const LabelImage*> masks;
    for (size_t c = 0; c < cameras.size(); ++c) {
      status = reader.ReadDepth(static_cast<int>(c), truth.frames[f], &depth);
      if (!status.ok()) return Fail(status);
      KeepInsideCaptureCylinder(cameras[c], centre, radius, &depth);
      status = preprocessors[c]->Process(depth, &frames[c]);
      if (!status.ok()) return Fail(status);
      depths.push_back(&frames[c].depth);
      masks.push_back(&frames[c].foreground);
    }
    const auto start = std::chrono::steady_clock::now();
    PoseDetection detection;
    status = detector.Detect(cameras, depths, masks, &detection);
    milliseconds.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
            .count());
    if (!status.ok()) {
      std::fprintf(stderr, "frame %d: %s\n", truth.frames[f], status.message().c_str());
      continue;
    }
    classify_ms.push_back(detection.classify_ms);
    propose_ms.push_back(detection.propose_ms);
    fit_ms.push_back(detection.fit_ms);
    PosedSkeleton posed;
    posed.Compute(body.skeleton, detection.candidates[0]);
    double sum = 0.0;
    for (size_t j = 0; j < truth.joint_names.size(); ++j) {
      const int site = body.skeleton.SiteIndex(truth.joint_names[j]);
      sum += (posed.SitePosition(body.skeleton.sites()[site]) - truth.positions[f][j]).norm();
    }
    errors.push_back(1000.0 * sum / truth.joint_names.size());
  }
  if (errors.empty()) return Fail(Status::Error(seq + ": no frame detected"));
  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  std::sort(milliseconds.begin(), milliseconds.end());
  double mean = 0.0;
  for (double e : errors) mean += e / errors.size();
  const auto median = [](std::vector<double> values) {
    std::sort(values.begin(), values.end());
    return values[values.size() / 2];
  };
  std::printf("%s: %zu frames detected of %zu; mean joint error %.1f mm (median %.1f); "
              "%.1f ms per frame (median, detection without preprocessing: classify %.1f, "
              "proposals %.1f, fit %.1f)\n",
              seq.c_str(), errors.size(), milliseconds.size(), mean, sorted[sorted.size() / 2],
              milliseconds[milliseconds.size() / 2], median(classify_ms), median(propose_ms),
              median(fit_ms));
  return 0;
}
