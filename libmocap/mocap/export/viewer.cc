#include "mocap/export/viewer.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "mocap/body/body_model.h"
#include "mocap/export/exporter.h"
#include "mocap/export/viewer_page_js.h"  // kViewerPageJs, generated from viewer_page.js
#include "mocap/io/file_util.h"
#include "mocap/io/motion_csv.h"
#include "mocap/io/result_io.h"
#include "mocap/io/rig_io.h"

namespace mocap {

namespace fs = std::filesystem;

namespace {

constexpr const char* kGeneratorMeta = "<meta name=\"generator\" content=\"libmocap mocap-view\">";

std::string Base64(const void* data, size_t size) {
  static const char* const kAlphabet =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* bytes = static_cast<const uint8_t*>(data);
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (size_t i = 0; i < size; i += 3) {
    const uint32_t b0 = bytes[i], b1 = i + 1 < size ? bytes[i + 1] : 0,
                   b2 = i + 2 < size ? bytes[i + 2] : 0;
    const uint32_t n = (b0 << 16) | (b1 << 8) | b2;
    out += kAlphabet[(n >> 18) & 63];
    out += kAlphabet[(n >> 12) & 63];
    out += i + 1 < size ? kAlphabet[(n >> 6) & 63] : '=';
    out += i + 2 < size ? kAlphabet[n & 63] : '=';
  }
  return out;
}

template <typename T>
std::string Base64(const std::vector<T>& values) {
  return Base64(values.data(), values.size() * sizeof(T));
}

// Text safe inside <script>: no "</" (JSON allows "<\/").
std::string ScriptSafe(std::string text) {
  for (size_t at = text.find("</"); at != std::string::npos; at = text.find("</", at + 3)) {
    text.replace(at, 2, "<\\/");
  }
  return text;
}

std::string HtmlEscape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// Skeleton lines between the 15 evaluation joints.
const std::pair<const char*, const char*> kBones[] = {{"head", "neck"},
                                                      {"neck", "torso"},
                                                      {"neck", "left_shoulder"},
                                                      {"neck", "right_shoulder"},
                                                      {"left_shoulder", "left_elbow"},
                                                      {"left_elbow", "left_wrist"},
                                                      {"right_shoulder", "right_elbow"},
                                                      {"right_elbow", "right_wrist"},
                                                      {"torso", "left_hip"},
                                                      {"torso", "right_hip"},
                                                      {"left_hip", "right_hip"},
                                                      {"left_hip", "left_knee"},
                                                      {"left_knee", "left_ankle"},
                                                      {"right_hip", "right_knee"},
                                                      {"right_knee", "right_ankle"}};

// A relative path as mocap-track was given it: from here, else beside the result folder.
std::string Beside(const std::string& path, const std::string& result_dir) {
  std::error_code error;
  if (path.empty() || fs::path(path).is_absolute() || fs::exists(path, error)) return path;
  const fs::path beside = fs::path(WithoutTrailingSlashes(result_dir)).parent_path() / path;
  return fs::exists(beside, error) ? beside.string() : path;
}

Status ReadCameras(const std::string& rig_spec, nlohmann::json* cameras) {
  std::error_code error;
  const std::string path =
      fs::is_directory(rig_spec, error) ? JoinPath(rig_spec, "rig.yaml") : rig_spec;
  CameraRig rig;
  RigReadOptions options;
  options.require_extrinsics = false;
  MOCAP_RETURN_IF_ERROR(ReadRig(path, &rig, options));
  *cameras = nlohmann::json::array();
  for (const RigCamera& camera : rig.cameras) {
    if (!camera.has_extrinsics) continue;
    const Eigen::Matrix4d m = camera.camera.world_from_camera.matrix();
    std::vector<double> row_major;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) row_major.push_back(m(r, c));
    }
    const CameraIntrinsics& k = camera.camera.intrinsics;
    cameras->push_back({{"name", camera.camera.name},
                        {"world_from_camera", row_major},
                        {"width", k.width},
                        {"height", k.height},
                        {"fx", k.fx},
                        {"fy", k.fy},
                        {"cx", k.cx},
                        {"cy", k.cy}});
  }
  return Status::Ok();
}

Status ReadTruth(const std::string& truth, JointTrack* track) {
  std::error_code error;
  const std::string path =
      fs::is_directory(truth, error) ? JoinPath(JoinPath(truth, "truth"), "joints.csv") : truth;
  return ReadJointsCsv(path, track);
}

}  // namespace

std::string ViewerSummary::BriefReport() const {
  std::ostringstream out;
  out << frames << " frames at " << fps << " fps, "
      << (mesh_vertices > 0 ? "body mesh of " + std::to_string(mesh_vertices) + " vertices"
                            : std::string("skeleton only"))
      << ", " << cameras << " cameras";
  if (truth_frames > 0) {
    out.precision(1);
    out << std::fixed << ", truth on " << truth_frames << " frames (mean error " << mean_error_mm
        << " mm)";
  }
  out << ", " << (page_bytes + 512 * 1024) / (1024 * 1024) << " MB";
  return out.str();
}

OutputKind ViewerPageKind() {
  OutputKind kind;
  kind.folder = false;
  kind.description = "viewer page";
  kind.is_ours = [](const std::string& path) {
    std::string text;
    if (ReadFile(path, &text).ok()) {
      const size_t head = text.find("</head>");
      if (head != std::string::npos &&
          text.substr(0, head).find(kGeneratorMeta) != std::string::npos) {
        return Status::Ok();
      }
    }
    return Status::Error(
        path +
        ": exists and was not written by mocap-view (no generator meta tag of "
        "ours); refusing to replace it (remove it yourself or choose another --out)");
  };
  return kind;
}

Status WriteViewer(const std::string& result_dir, const std::string& out,
                   const ViewerOptions& options, ViewerSummary* summary) {
  MOCAP_RETURN_IF_ERROR(CheckOutput(out, ViewerPageKind()));
  if (options.three_js_path.empty()) return Status::Error("no three.module.min.js given");
  std::string three;
  MOCAP_RETURN_IF_ERROR(ReadFile(options.three_js_path, &three));
  if (three.find("three") == std::string::npos || three.find("export") == std::string::npos) {
    return Status::Error(options.three_js_path + ": not three.js's ES module build");
  }
  ResultFolder result;
  MOCAP_RETURN_IF_ERROR(ReadResultFolder(result_dir, &result));
  const JointTrack& joints = result.joints;
  if (joints.num_frames() == 0) {
    return Status::Error(JoinPath(result_dir, "joints.csv") + ": no frames to show");
  }
  ViewerSummary out_summary;
  out_summary.frames = joints.num_frames();
  MOCAP_RETURN_IF_ERROR(ResultFrameRate(joints.frames, joints.times, &out_summary.fps)
                            .WithContext(JoinPath(result_dir, "joints.csv")));

  nlohmann::json data;
  data["title"] = options.title.empty()
                      ? fs::path(WithoutTrailingSlashes(result_dir)).filename().string()
                      : options.title;
  data["fps"] = out_summary.fps;
  data["frames"] = joints.frames;
  data["times"] = joints.times;
  data["joint_names"] = joints.joint_names;
  nlohmann::json bones = nlohmann::json::array();
  for (const auto& [a, b] : kBones) {
    const int i = joints.JointIndex(a), j = joints.JointIndex(b);
    if (i >= 0 && j >= 0) bones.push_back({i, j});
  }
  data["bones"] = bones;
  std::vector<float> joint_values;
  for (const auto& frame : joints.positions) {
    for (const Eigen::Vector3d& p : frame) {
      for (int k = 0; k < 3; ++k) joint_values.push_back(static_cast<float>(p[k]));
    }
  }
  data["joints"] = Base64(joint_values);

  // The body, when it is there and is the result's.
  data["mesh"] = nullptr;
  data["parts"] = nullptr;
  if (options.body != "none") {
    BodyModel body;
    std::vector<BodyPose> poses;
    std::string resolved;
    const Status loaded =
        LoadResultBody(result_dir, result, options.body, &body, &poses, &resolved);
    if (!loaded.ok() && !options.body.empty()) return loaded;
    if (!loaded.ok()) {
      out_summary.warnings.push_back("no body mesh: " + loaded.message());
    } else {
      std::vector<float> positions, weights, part_values;
      std::vector<uint32_t> indices;
      std::vector<uint16_t> skin_index;
      for (int v = 0; v < body.num_vertices(); ++v) {
        for (int k = 0; k < 3; ++k)
          positions.push_back(static_cast<float>(body.rest_vertices(k, v)));
        for (int k = 0; k < 4; ++k) {
          skin_index.push_back(body.weights[v].parts[k]);
          weights.push_back(body.weights[v].weights[k]);
        }
      }
      for (int t = 0; t < body.num_triangles(); ++t) {
        for (int k = 0; k < 3; ++k) indices.push_back(static_cast<uint32_t>(body.triangles(k, t)));
      }
      PosedSkeleton posed;
      for (const BodyPose& pose : poses) {
        posed.Compute(body.skeleton, pose);
        for (int p = 0; p < kNumParts; ++p) {
          const Eigen::Isometry3d& t = posed.world_from_rest(PartFromIndex(p));
          const Eigen::Quaterniond q(t.linear());
          for (double v : {t.translation().x(), t.translation().y(), t.translation().z(), q.x(),
                           q.y(), q.z(), q.w()}) {
            part_values.push_back(static_cast<float>(v));
          }
        }
      }
      data["mesh"] = {{"positions", Base64(positions)},
                      {"indices", Base64(indices)},
                      {"skin_index", Base64(skin_index)},
                      {"skin_weight", Base64(weights)}};
      data["parts"] = Base64(part_values);
      out_summary.mesh_vertices = body.num_vertices();
    }
  }

  // The rig's cameras.
  data["cameras"] = nlohmann::json::array();
  if (options.rig != "none") {
    const std::string rig =
        options.rig.empty() ? Beside(result.summary.sequence.path, result_dir) : options.rig;
    nlohmann::json cameras;
    const Status read = rig.empty() ? Status::NotFound("summary.json names no sequence")
                                    : ReadCameras(rig, &cameras);
    if (read.ok()) {
      data["cameras"] = cameras;
      out_summary.cameras = static_cast<int>(cameras.size());
    } else if (!options.rig.empty()) {
      return read;
    } else {
      out_summary.warnings.push_back("no cameras: " + read.message());
    }
  }

  // Truth: the true joints per result frame (NaN where the truth has no such frame).
  data["truth"] = nullptr;
  if (!options.truth.empty()) {
    JointTrack truth;
    MOCAP_RETURN_IF_ERROR(ReadTruth(options.truth, &truth));
    std::vector<float> values;
    double sum = 0;
    int count = 0;
    for (int f = 0; f < joints.num_frames(); ++f) {
      const int row = truth.FindFrame(joints.frames[f]);
      out_summary.truth_frames += row >= 0;
      for (size_t j = 0; j < joints.joint_names.size(); ++j) {
        const int k = truth.JointIndex(joints.joint_names[j]);
        Eigen::Vector3d p = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
        if (row >= 0 && k >= 0) {
          p = truth.positions[row][k];
          sum += (p - joints.positions[f][j]).norm();
          ++count;
        }
        for (int c = 0; c < 3; ++c) values.push_back(static_cast<float>(p[c]));
      }
    }
    if (out_summary.truth_frames == 0) {
      return Status::Error(options.truth + ": the truth has none of the result's frames");
    }
    out_summary.mean_error_mm = count > 0 ? 1000.0 * sum / count : 0.0;
    data["truth"] = Base64(values);
  }
  std::ostringstream info;
  info << out_summary.frames << " frames, " << out_summary.fps << " fps";
  if (!result.summary.body.empty()) info << ", body " << result.summary.body;
  if (!result.summary.sequence.path.empty()) info << ", from " << result.summary.sequence.path;
  data["summary"] = info.str();

  const std::string title = HtmlEscape(data["title"].get<std::string>());
  std::string page;
  page.reserve(three.size() * 4 / 3 + joint_values.size() * 6 + 4096);
  page += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  page += std::string(kGeneratorMeta) + "\n";
  page += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  page += "<title>" + title + " - mocap-view</title>\n";
  page +=
      "<style>\n"
      "html, body { margin: 0; height: 100%; overflow: hidden; background: #1d2127; "
      "font: 13px sans-serif; color: #e8eaf0; }\n"
      "#view { display: block; width: 100vw; height: 100vh; }\n"
      "#panel { position: absolute; top: 8px; left: 8px; padding: 8px 10px; max-width: 380px; "
      "background: rgba(20, 23, 28, 0.82); border-radius: 6px; }\n"
      "#panel h1 { font-size: 15px; margin: 0 0 6px; }\n"
      "#frame { width: 300px; }\n"
      "#errors { border-collapse: collapse; margin-top: 6px; }\n"
      "#errors td, #errors th { padding: 0 6px; text-align: right; }\n"
      "#errors td:first-child, #errors th:first-child { text-align: left; }\n"
      "#info { color: #9aa4b8; margin-top: 4px; }\n"
      "</style>\n</head>\n<body>\n<canvas id=\"view\"></canvas>\n"
      "<div id=\"panel\">\n<h1 id=\"title\"></h1>\n"
      "<button id=\"play\">play</button> <span id=\"frame-label\"></span><br>\n"
      "<input id=\"frame\" type=\"range\" min=\"0\" max=\"0\" step=\"1\" value=\"0\"><br>\n"
      "<label><input id=\"show-body\" type=\"checkbox\" checked> body</label>\n"
      "<label><input id=\"show-skeleton\" type=\"checkbox\" checked> skeleton</label>\n"
      "<label><input id=\"show-truth\" type=\"checkbox\" checked> truth</label>\n"
      "<label><input id=\"show-cameras\" type=\"checkbox\" checked> cameras</label>\n"
      "<label><input id=\"show-floor\" type=\"checkbox\" checked> floor</label>\n"
      "<table id=\"errors\"></table>\n<div id=\"info\"></div>\n</div>\n";
  // three.js as a data: URL module, so the page needs no network and no files beside it.
  page += "<script type=\"importmap\">{\"imports\": {\"three\": \"data:text/javascript;base64,";
  page += Base64(three.data(), three.size());
  page += "\"}}</script>\n";
  page += "<script id=\"mocap-data\" type=\"application/json\">" + ScriptSafe(data.dump()) +
          "</script>\n";
  page +=
      "<script type=\"module\">\n" + ScriptSafe(kViewerPageJs) + "</script>\n</body>\n</html>\n";
  out_summary.page_bytes = page.size();
  MOCAP_RETURN_IF_ERROR(ReplaceFileAtomically(out, ViewerPageKind(), page));
  *summary = std::move(out_summary);
  return Status::Ok();
}

}  // namespace mocap
