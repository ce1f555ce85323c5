#include "mocap/energy/term.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include <glog/logging.h>

#include "mocap/body/skinning.h"
#include "mocap/core/parallel.h"
#include "mocap/core/rotation.h"

namespace mocap {

void NormalEquations::Reset(int size) {
  if (jtr.size() != size) {
    jtj.resize(size, size);
    jtr.resize(size);
  }
  jtj.setZero();
  jtr.setZero();
  cost = 0.0;
  residuals = 0;
}

void NormalEquations::AddResidual(double residual, double weight, const int* indices,
                                  const double* values, int count) {
  cost += weight * residual * residual;
  ++residuals;
  if (recorder != nullptr) {
    recorder->residuals.push_back(residual);
    recorder->weights.push_back(weight);
    Eigen::VectorXd row = Eigen::VectorXd::Zero(size());
    for (int a = 0; a < count; ++a) row[indices[a]] = values[a];
    recorder->rows.push_back(std::move(row));
  }
  if (cost_only) return;
  double* h = jtj.data();
  const Eigen::Index stride = jtj.rows();  // column-major
  for (int a = 0; a < count; ++a) {
    const double wa = weight * values[a];
    const int ia = indices[a];
    jtr[ia] += wa * residual;
    for (int b = 0; b < count; ++b) {
      const int ib = indices[b];
      if (ib < ia) continue;  // upper triangle: row <= column
      h[ib * stride + ia] += wa * values[b];
    }
  }
}

void NormalEquations::AddDenseResidual(double residual, double weight, const double* row,
                                       int* index_buffer, double* value_buffer) {
  int count = 0;
  const int n = size();
  for (int k = 0; k < n; ++k) {
    if (row[k] == 0.0) continue;
    index_buffer[count] = k;
    value_buffer[count] = row[k];
    ++count;
  }
  AddResidual(residual, weight, index_buffer, value_buffer, count);
}

void NormalEquations::Add(const NormalEquations& other) {
  CHECK_EQ(other.size(), size());
  jtj += other.jtj;
  jtr += other.jtr;
  cost += other.cost;
  residuals += other.residuals;
}

namespace {

void PrepareScratch(int size, AccumulateScratch* scratch) {
  if (static_cast<int>(scratch->row.size()) != size) {
    scratch->row.assign(size, 0.0);
    scratch->values.assign(size, 0.0);
    scratch->indices.assign(size, 0);
  }
}

}  // namespace

void ParallelAccumulator::Run(int count, int threads, NormalEquations* system, const Work& work) {
  constexpr int kMinChunk = 512;  // below this a chunk's reset and sum cost more than it saves
  // The chunks do not depend on the thread count, and are summed in their order: the sums, and so
  // the results, are the same bit for bit with any number of threads (one runs them in turn).
  constexpr int kMaxChunks = 8;
  const int size = system->size();
  const int chunks = system->recorder == nullptr ? std::min(kMaxChunks, count / kMinChunk) : 1;
  if (chunks <= 1) {
    if (scratch_.empty()) scratch_.resize(1);
    PrepareScratch(size, &scratch_[0]);
    work(0, count, system, &scratch_[0]);
    return;
  }
  if (static_cast<int>(partials_.size()) < chunks) partials_.resize(chunks);
  if (static_cast<int>(scratch_.size()) < chunks) scratch_.resize(chunks);
  auto run_chunk = [&](int chunk) {
    NormalEquations& partial = partials_[chunk];
    partial.Reset(size);
    partial.cost_only = system->cost_only;
    PrepareScratch(size, &scratch_[chunk]);
    const int begin = static_cast<int>(static_cast<int64_t>(count) * chunk / chunks);
    const int end = static_cast<int>(static_cast<int64_t>(count) * (chunk + 1) / chunks);
    work(begin, end, &partial, &scratch_[chunk]);
  };
  ParallelForEach(chunks, threads, run_chunk);  // one thread: the chunks in turn
  for (int chunk = 0; chunk < chunks; ++chunk) {
    if (system->cost_only) {
      system->cost += partials_[chunk].cost;
      system->residuals += partials_[chunk].residuals;
    } else {
      system->Add(partials_[chunk]);
    }
  }
}

void NormalEquations::Symmetrize() { jtj.triangularView<Eigen::StrictlyLower>() = jtj.transpose(); }

// ---------------------------------------------------------------------------------------------

void PoseHistory::Push(double time, const Eigen::VectorXd& state, int max_size) {
  times.push_back(time);
  states.push_back(state);
  while (size() > max_size && !states.empty()) {
    times.erase(times.begin());
    states.erase(states.begin());
  }
}

// ---------------------------------------------------------------------------------------------

void EnergyContext::SetState(const Eigen::VectorXd& new_state) {
  CHECK(body != nullptr);
  CHECK_EQ(new_state.size(), layout.size());
  CHECK_EQ(static_cast<int>(cameras.size()), layout.num_cameras);
  state = new_state;
  pose = new_state.head<kNumBodyDofs>();
  posed.Compute(body->skeleton, pose);
  // With two or more threads over ranges of vertices and triangles, with the same results.
  SkinVertices(*body, posed, &vertices, threads);
  if (threads <= 1) {
    ComputeVertexNormals(vertices, body->triangles, &normals);
  } else {
    if (!vertex_triangles.Matches(body->triangles, body->num_vertices()))
      vertex_triangles.Build(body->triangles, body->num_vertices());
    ComputeVertexNormals(vertices, body->triangles, vertex_triangles, threads, &triangle_normals,
                         &normals);
  }
  for (int c = 0; c < layout.num_cameras; ++c) {
    CameraData& camera = cameras[c];
    camera.transform = MakeCameraTransform(layout, state, c, camera.camera, correction_pivot);
    // Field by field, so that the name's string keeps its buffer (no allocation per step).
    camera.render_camera.name = camera.camera.name;
    camera.render_camera.intrinsics = camera.camera.intrinsics;
    camera.render_camera.world_from_camera = camera.transform.camera_from_body_world.inverse();
  }
  static std::atomic<uint64_t> last_serial{0};
  state_serial = ++last_serial;
}

void EnergyContext::SetCorrectionPivot(const Eigen::Vector3d& pivot) {
  if (state.size() == layout.size()) ChangeCorrectionPivot(layout, correction_pivot, pivot, &state);
  correction_pivot = pivot;
}

Status EnergyContext::Validate() const {
  if (body == nullptr) return Status::Error("energy context: no body model");
  MOCAP_RETURN_IF_ERROR(body->Validate().WithContext("energy context: body"));
  if (layout.num_cameras < 1) return Status::Error("energy context: no cameras");
  if (static_cast<int>(cameras.size()) != layout.num_cameras) {
    return Status::Error("energy context: " + std::to_string(cameras.size()) +
                         " cameras for a layout of " + std::to_string(layout.num_cameras));
  }
  for (int c = 0; c < layout.num_cameras; ++c) {
    const CameraData& camera = cameras[c];
    const std::string name = "energy context: camera " + std::to_string(c) +
                             (camera.camera.name.empty() ? "" : " (" + camera.camera.name + ")");
    MOCAP_RETURN_IF_ERROR(camera.camera.intrinsics.Validate().WithContext(name));
    if (!IsRigidTransform(camera.camera.world_from_camera.matrix(), 1e-6)) {
      return Status::Error(name + ": world_from_camera is not a rigid transform");
    }
    if (camera.observation == nullptr) return Status::Error(name + ": no observation");
    const PreprocessedFrame& frame = *camera.observation;
    const int w = camera.camera.intrinsics.width, h = camera.camera.intrinsics.height;
    if (frame.depth.width() != w || frame.depth.height() != h || frame.foreground.width() != w ||
        frame.foreground.height() != h) {
      return Status::Error(name + ": observation is " + std::to_string(frame.depth.width()) + "x" +
                           std::to_string(frame.depth.height()) + ", camera is " +
                           std::to_string(w) + "x" + std::to_string(h));
    }
    if (frame.points.size() != frame.point_normals.size() ||
        frame.points.size() != frame.point_pixels.size()) {
      return Status::Error(name + ": observation points, normals and pixels differ in number");
    }
  }
  if (state.size() != layout.size()) {
    return Status::Error("energy context: state has " + std::to_string(state.size()) +
                         " entries, the layout " + std::to_string(layout.size()));
  }
  if (!state.allFinite()) return Status::Error("energy context: state is not finite");
  if (!correction_pivot.allFinite()) return Status::Error("energy context: pivot is not finite");
  if (!std::isfinite(time)) return Status::Error("energy context: time is not finite");
  if (history.times.size() != history.states.size()) {
    return Status::Error("energy context: history has different numbers of times and states");
  }
  for (int k = 0; k < history.size(); ++k) {
    const std::string name = "energy context: history state " + std::to_string(k);
    if (history.states[k].size() < kNumBodyDofs) {
      return Status::Error(name + " has " + std::to_string(history.states[k].size()) +
                           " entries, fewer than 36");
    }
    if (!history.states[k].allFinite()) return Status::Error(name + " is not finite");
    const double limit = k + 1 < history.size() ? history.times[k + 1] : time;
    if (!(history.times[k] < limit)) {
      return Status::Error(name + ": times must increase and precede the current frame's");
    }
  }
  return Status::Ok();
}

// ---------------------------------------------------------------------------------------------

double Term::Cost(const EnergyContext& context) {
  cost_system_.cost_only = true;
  cost_system_.recorder = nullptr;
  cost_system_.Reset(context.layout.size());
  Accumulate(context, &cost_system_);
  return cost_system_.cost;
}

// ---------------------------------------------------------------------------------------------

Status TermRegistry::Register(const std::string& name, Factory factory) {
  if (name.empty()) return Status::Error("term registry: empty term name");
  if (!factory) return Status::Error("term registry: no factory for '" + name + "'");
  if (Contains(name)) return Status::Error("term registry: '" + name + "' is already registered");
  factories_[name] = std::move(factory);
  return Status::Ok();
}

std::vector<std::string> TermRegistry::Names() const {
  std::vector<std::string> names;
  for (const auto& entry : factories_) names.push_back(entry.first);
  return names;
}

Status TermRegistry::Create(const TermConfig& config, std::unique_ptr<Term>* term) const {
  const auto it = factories_.find(config.name);
  if (it == factories_.end()) {
    std::string known;
    for (const auto& entry : factories_) known += (known.empty() ? "" : ", ") + entry.first;
    return Status::Error("unknown energy term '" + config.name + "' (known: " + known + ")");
  }
  if (!std::isfinite(config.weight) || config.weight < 0) {
    return Status::Error("energy term '" + config.name + "': weight must be finite and >= 0");
  }
  std::unique_ptr<Term> created = it->second(config);
  if (created == nullptr) {
    return Status::Error("energy term '" + config.name + "': its factory returned nothing");
  }
  created->set_weight(config.weight);
  *term = std::move(created);
  return Status::Ok();
}

Status TermRegistry::CreateAll(const std::vector<TermConfig>& configs,
                               std::vector<std::unique_ptr<Term>>* terms) const {
  std::vector<std::unique_ptr<Term>> created;
  for (const TermConfig& config : configs) {
    std::unique_ptr<Term> term;
    MOCAP_RETURN_IF_ERROR(Create(config, &term));
    created.push_back(std::move(term));
  }
  *terms = std::move(created);
  return Status::Ok();
}

Status ParseTermWeights(const std::string& text, std::vector<TermConfig>* terms) {
  if (text.empty()) return Status::Ok();
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, comma - start);
    start = comma + 1;
    const size_t equals = item.find('=');
    const std::string shown = item.size() > 40 ? item.substr(0, 40) + "..." : item;
    if (equals == std::string::npos || equals == 0 || equals + 1 >= item.size()) {
      return Status::Error("'" + shown + "': expected NAME=WEIGHT");
    }
    const std::string name = item.substr(0, equals);
    const char* number = item.c_str() + equals + 1;
    char* end = nullptr;
    errno = 0;
    const double weight = std::strtod(number, &end);
    if (end == number || *end != '\0' || errno == ERANGE || !std::isfinite(weight) ||
        weight < 0.0) {
      return Status::Error("'" + shown + "': the weight must be a finite number >= 0");
    }
    bool found = false;
    for (TermConfig& config : *terms) {
      if (config.name == name) {
        config.weight = weight;
        found = true;
      }
    }
    if (!found) terms->push_back({name, weight});
  }
  return Status::Ok();
}

}  // namespace mocap
