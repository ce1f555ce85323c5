// Training samples for the joint definition (docs/shape.md, "Where the joints are"): MakeHuman
// subjects made from the shared morph targets, the template fitted to each one's whole rest
// surface, and where the template puts the joints against where the subject's own cmu_mb rig
// does. bench/joint_regressor.py learns the correction from these rows.
//
//   joint_samples --makehuman DIR --out FILE.csv [--subjects N] [--seed S] [--first K]
//
// Subjects 0-7 are the eight shared targets at weight 1 (heights 1.50-1.95 m in turn); from 8 on,
// two distinct targets with random weights and a random height (std::mt19937_64 with the seed,
// so a run is reproducible). `--first K` skips the first K subjects (to split a run over
// processes). `--subject a:0.8+b:0.3@1.95` fits one subject of your own instead (target names
// as in the shared folder; the rows' last three columns then say how far the shipped joint
// definition is from that subject's rig when the template fits its whole surface: what a perfect
// scan would leave). One row per subject and joint (the 16 part joints and the head centre),
// appended:
//   subject,name,joint, anatomy rest joint (3), the rig's joint in the fitted template's rest
//   frame (3), rig joint - fitted template's joint in the world (3), fit rms, shape fields.
// The anatomy joints are those of the fitted shape without the shipped offsets
// (TemplateBodyOptions::rig_joints false), so a new table can be learned with any table shipped.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "mocap/body/body_shape.h"
#include "mocap/body/makehuman_import.h"
#include "mocap/body/skeleton.h"
#include "mocap/body/template_body.h"
#include "mocap/shape/scan_cloud.h"
#include "mocap/shape/shape_fit.h"

namespace {

using mocap::Status;

const char* const kTargets[] = {
    "african-male-young",
    "asian-female-young",
    "caucasian-female-old",
    "caucasian-male-old",
    "universal-female-young-maxmuscle-averageweight",
    "universal-female-young-minmuscle-maxweight",
    "universal-male-old-averagemuscle-maxweight",
    "universal-male-young-minmuscle-minweight",
};
constexpr int kNumTargets = 8;

struct SubjectSpec {
  std::vector<std::pair<int, double>> targets;  // (target index, weight)
  double height = 1.75;
  std::string Name() const {
    std::string name;
    for (const auto& [t, w] : targets) {
      char buf[160];
      std::snprintf(buf, sizeof(buf), "%s%s:%.3f", name.empty() ? "" : "+", kTargets[t], w);
      name += buf;
    }
    char buf[32];
    std::snprintf(buf, sizeof(buf), "@%.3f", height);
    return name + buf;
  }
};

std::vector<SubjectSpec> Subjects(int count, uint64_t seed) {
  std::vector<SubjectSpec> specs;
  for (int i = 0; i < kNumTargets && i < count; ++i) {
    specs.push_back({{{i, 1.0}}, 1.50 + 0.45 * i / (kNumTargets - 1)});
  }
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> pick(0, kNumTargets - 1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  while (static_cast<int>(specs.size()) < count) {
    const int a = pick(rng);
    int b = pick(rng);
    while (b == a) b = pick(rng);
    const double wa = 0.3 + 0.7 * unit(rng);
    const double wb = (1.0 - wa) * unit(rng) + 0.1;
    specs.push_back({{{a, wa}, {b, std::min(wb, 1.0)}}, 1.50 + 0.45 * unit(rng)});
  }
  return specs;
}

// "a:0.8+b:0.3@1.95" (the form of the robustness bench's subject specs, without "mh:").
Status ParseSubject(const std::string& text, SubjectSpec* spec) {
  const size_t at = text.rfind('@');
  if (at == std::string::npos) return Status::Error("no @HEIGHT");
  char* end = nullptr;
  spec->height = std::strtod(text.c_str() + at + 1, &end);
  if (*end != '\0' || !(spec->height > 0)) return Status::Error("bad height");
  size_t begin = 0;
  while (begin < at) {
    size_t plus = text.find('+', begin);
    if (plus == std::string::npos || plus > at) plus = at;
    const std::string item = text.substr(begin, plus - begin);
    const size_t colon = item.rfind(':');
    if (colon == std::string::npos) return Status::Error("no :WEIGHT in " + item);
    const std::string name = item.substr(0, colon);
    int index = -1;
    for (int t = 0; t < kNumTargets; ++t) {
      if (name == kTargets[t]) index = t;
    }
    if (index < 0) return Status::Error("unknown target " + name);
    const double weight = std::strtod(item.c_str() + colon + 1, &end);
    if (*end != '\0' || !(weight > 0)) return Status::Error("bad weight in " + item);
    spec->targets.push_back({index, weight});
    begin = plus + 1;
  }
  if (spec->targets.empty()) return Status::Error("no target");
  return Status::Ok();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"MakeHuman subjects, the template fitted to each, and both sets of joints"};
  std::string makehuman_dir, out_path;
  int count = 32, first = 0, last = -1;
  uint64_t seed = 13;
  app.add_option("--makehuman", makehuman_dir, "the shared MakeHuman folder")->required();
  app.add_option("--out", out_path, "CSV to append the rows to")->required();
  app.add_option("--subjects", count, "subjects in all");
  app.add_option("--first", first, "first subject to fit");
  app.add_option("--last", last, "one past the last subject to fit (default: all)");
  app.add_option("--seed", seed, "seed of the random subjects");
  std::string subject_text;
  app.add_option("--subject", subject_text,
                 "one subject instead: TARGET:WEIGHT[+TARGET:WEIGHT...]@HEIGHT (target names as in "
                 "the shared folder, without .target)");
  CLI11_PARSE(app, argc, argv);

  std::vector<SubjectSpec> specs;
  if (!subject_text.empty()) {
    Status parsed = ParseSubject(subject_text, &specs.emplace_back());
    if (!parsed.ok()) {
      std::fprintf(stderr, "joint_samples: --subject %s: %s\n", subject_text.c_str(),
                   parsed.message().c_str());
      return 1;
    }
    count = 1;
    first = 0;
    last = 1;
  } else {
    specs = Subjects(count, seed);
  }
  if (last < 0 || last > count) last = count;
  for (int i = first; i < last; ++i) {
    const SubjectSpec& spec = specs[i];
    mocap::MakeHumanImportOptions import;
    for (const auto& [t, w] : spec.targets) {
      import.targets.push_back({makehuman_dir + "/targets/" + kTargets[t] + ".target", w});
    }
    import.height = spec.height;
    mocap::BodyModel subject;
    Status status = mocap::ImportMakeHuman(makehuman_dir, import, &subject);
    if (!status.ok()) {
      std::fprintf(stderr, "joint_samples: %s: %s\n", spec.Name().c_str(),
                   status.message().c_str());
      return 1;
    }
    const mocap::ScanCloud cloud = mocap::RestSurfaceCloud(subject);
    mocap::ShapeFitOptions options;
    mocap::ShapeFitSummary fit;
    mocap::BodyShape start;
    start.height = spec.height;
    status = mocap::FitShapeAndPose(cloud, start, options, &fit);
    if (!status.ok()) {
      std::fprintf(stderr, "joint_samples: %s: %s\n", spec.Name().c_str(),
                   status.message().c_str());
      return 1;
    }
    mocap::BodyModel fitted;
    status = mocap::MakeShapeTemplate(fit.shape, options.coarse_vertices, 0, &fitted);
    if (!status.ok()) {
      std::fprintf(stderr, "joint_samples: %s: %s\n", spec.Name().c_str(),
                   status.message().c_str());
      return 1;
    }
    // The same shape with the anatomy's own joints: the offsets are learned from there, whatever
    // the offsets the fit's templates had (the surface is the same; only the joints differ).
    mocap::BodyModel anatomy;
    mocap::TemplateBodyOptions anatomy_options;
    anatomy_options.rig_joints = false;
    anatomy_options.target_vertices = fitted.num_vertices();
    status = mocap::MakeTemplateBody(fit.shape, anatomy_options, &anatomy);
    if (!status.ok()) {
      std::fprintf(stderr, "joint_samples: %s: %s\n", spec.Name().c_str(),
                   status.message().c_str());
      return 1;
    }
    mocap::PosedSkeleton posed;
    posed.Compute(fitted.skeleton, fit.pose);

    std::ofstream out(out_path, std::ios::app);
    for (int p = 0; p <= mocap::kNumParts; ++p) {
      // p == kNumParts: the head centre (the "head" site).
      Eigen::Vector3d tmpl, rest_tmpl, truth;
      std::string name;
      // The part that carries the joint: the parent (a joint turns with its parent), the
      // pelvis for the root joint, the head for the head centre.
      mocap::Part carrier = mocap::Part::kHead;
      if (p < mocap::kNumParts) {
        const mocap::Part part = mocap::PartFromIndex(p);
        if (!mocap::ParentPart(part, &carrier)) carrier = mocap::Part::kPelvis;
        tmpl = posed.joint_position(part);
        rest_tmpl = anatomy.skeleton.rest_joint_centre(part);
        truth = subject.skeleton.rest_joint_centre(part);
        name = mocap::JointName(part);
      } else {
        const mocap::Site& site = fitted.skeleton.sites()[fitted.skeleton.SiteIndex("head")];
        tmpl = posed.SitePosition(site);
        rest_tmpl = anatomy.skeleton.sites()[anatomy.skeleton.SiteIndex("head")].rest_position;
        truth = subject.skeleton.sites()[subject.skeleton.SiteIndex("head")].rest_position;
        name = "head_centre";
      }
      // The truth in the fitted template's rest frame: where the template's skeleton would
      // have to put the joint.
      const Eigen::Vector3d truth_rest = posed.world_from_rest(carrier).inverse() * truth;
      out << i << ',' << spec.Name() << ',' << name;
      for (int k = 0; k < 3; ++k) out << ',' << rest_tmpl[k];
      for (int k = 0; k < 3; ++k) out << ',' << truth_rest[k];
      for (int k = 0; k < 3; ++k) out << ',' << (truth - tmpl)[k];
      out << ',' << fit.rms_m << ',' << fit.shape.ToString() << '\n';
    }
    std::fprintf(stderr, "joint_samples: %d %s: rms %.2f mm, %s\n", i, spec.Name().c_str(),
                 1000 * fit.rms_m, fit.shape.ToString().c_str());
  }
  return 0;
}
