// mocap-body export builtin:default|BODY_DIR --out DIR [--shape k=v,...]
// mocap-body import-makehuman MAKEHUMAN_DIR [--target FILE.target[:WEIGHT] ...] [--height M]
//            --out DIR
// mocap-body info builtin:default|BODY_DIR [--shape k=v,...]
// Body folders (DESIGN.md §4, docs/body_model.md): write the generated body, import MakeHuman's
// base mesh, or describe a body.
#include <array>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "app_util.h"
#include "mocap/body/body_io.h"
#include "mocap/body/body_shape.h"
#include "mocap/body/makehuman_import.h"
#include "mocap/body/mesh_check.h"
#include "mocap/io/csv.h"

namespace {

using namespace mocap;

// "FILE.target" or "FILE.target:WEIGHT" (split at the last ':'; a path with a ':' of its own
// needs the weight spelt out).
Status ParseTarget(const std::string& text, MakeHumanTarget* target) {
  const size_t colon = text.rfind(':');
  target->path = text.substr(0, colon);
  target->weight = 1.0;
  if (colon != std::string::npos &&
      !ParseDouble(std::string_view(text).substr(colon + 1), &target->weight)) {
    return Status::Error("--target " + text + ": the weight '" + text.substr(colon + 1) +
                         "' is not a finite number");
  }
  if (target->path.empty()) return Status::Error("--target " + text + ": no file");
  return Status::Ok();
}

void PrintInfo(const std::string& spec, const BodyModel& body) {
  const MeshTopologyReport topology = AnalyseMeshTopology(body.rest_vertices, body.triangles);
  std::array<int, kNumParts> counts{};
  for (uint8_t label : body.labels) ++counts[label];
  std::printf("body: %s\n", spec.c_str());
  std::printf("vertices: %d\n", body.num_vertices());
  std::printf("faces: %d\n", body.num_triangles());
  std::printf("height: %.3f m\n",
              body.rest_vertices.row(1).maxCoeff() - body.rest_vertices.row(1).minCoeff());
  std::printf("volume: %.4f m^3\n", topology.volume);
  std::printf("watertight: %s\n", topology.watertight() ? "yes" : "no");
  if (!topology.watertight()) std::printf("topology: %s\n", topology.ToString().c_str());
  std::printf("parts (vertices labelled):\n");
  for (int p = 0; p < kNumParts; ++p) {
    std::printf("  %-16s %6d\n", PartName(PartFromIndex(p)), counts[p]);
  }
}

}  // namespace

int main(int argc, char** argv) {
  InitTool(argv[0]);
  const std::string tool = "mocap-body";
  CLI::App app(
      "Writes, imports and describes body models (folders of skeleton.yaml, mesh.ply, "
      "skinning.csv).",
      tool);
  app.require_subcommand(1);

  std::string export_spec, export_out, export_shape;
  CLI::App* export_cmd = app.add_subcommand("export", "write a body as a body folder");
  export_cmd->add_option("body", export_spec, "builtin:default or a body folder")->required();
  export_cmd->add_option("--out", export_out, "body folder to write")->required();
  export_cmd->add_option("--shape", export_shape,
                         "shape of builtin:default, e.g. height=1.8,hip_width=1.1");

  std::string makehuman_dir, makehuman_out;
  std::vector<std::string> makehuman_targets;
  double makehuman_height = 0.0;
  CLI::App* import_cmd = app.add_subcommand(
      "import-makehuman", "import MakeHuman's hm08 base mesh with the cmu_mb rig and weights");
  import_cmd
      ->add_option("makehuman", makehuman_dir,
                   "folder with base.obj, basemesh_vertex_groups.json and rigs/")
      ->required();
  import_cmd->add_option("--out", makehuman_out, "body folder to write")->required();
  import_cmd
      ->add_option("--target", makehuman_targets,
                   "morph target FILE.target[:WEIGHT] applied before rigging (repeatable; weight "
                   "in [0, 1], default 1; the offsets add)")
      ->allow_extra_args(false);
  import_cmd->add_option("--height", makehuman_height,
                         "scale the body uniformly about the floor to this height in metres "
                         "(1.0 to 2.5)");

  std::string info_spec, info_shape;
  CLI::App* info_cmd = app.add_subcommand("info", "print a body's size, topology and parts");
  info_cmd->add_option("body", info_spec, "builtin:default or a body folder")->required();
  info_cmd->add_option("--shape", info_shape, "shape of builtin:default");

  int exit_code = kExitOk;
  if (!ParseCommandLine(app, argc, argv, &exit_code)) return exit_code;

  // A malformed --shape is bad usage, found before a body is built.
  for (const std::string* shape : {&export_shape, &info_shape}) {
    BodyShape parsed;
    const Status status = shape->empty() ? Status::Ok() : BodyShape::Parse(*shape, &parsed);
    if (!status.ok()) return ReportUsageError(tool, status.WithContext("--shape"));
  }
  MakeHumanImportOptions makehuman_options;
  makehuman_options.height = makehuman_height;
  for (const std::string& text : makehuman_targets) {
    MakeHumanTarget target;
    const Status status = ParseTarget(text, &target);
    if (!status.ok()) return ReportUsageError(tool, status);
    makehuman_options.targets.push_back(target);
  }
  if (const Status status = makehuman_options.Validate(); !status.ok()) {
    return ReportUsageError(tool, status);
  }
  if (import_cmd->parsed() && import_cmd->count("--height") > 0 && makehuman_height == 0.0) {
    return ReportUsageError(tool, Status::Error("--height: 0 m is not in [1, 2.5] m"));
  }
  BodyModel body;
  if (export_cmd->parsed()) {
    Status status = LoadBody(export_spec, export_shape, &body);
    if (status.ok()) status = WriteBodyFolder(export_out, body);
    if (!status.ok()) return ReportStatus(tool, status);
    std::cerr << tool << ": wrote " << export_out << " (" << body.num_vertices() << " vertices, "
              << body.num_triangles() << " triangles)\n";
  } else if (import_cmd->parsed()) {
    MakeHumanImportSummary summary;
    Status status = ImportMakeHuman(makehuman_dir, makehuman_options, &body, &summary);
    if (status.ok()) status = WriteBodyFolder(makehuman_out, body);
    if (!status.ok()) return ReportStatus(tool, status);
    std::cerr << tool << ": " << summary.ToString() << "\n";
    std::istringstream targets(summary.TargetsReport());
    for (std::string line; std::getline(targets, line);) std::cerr << tool << ": " << line << "\n";
    std::cerr << tool << ": wrote " << makehuman_out << "\n";
  } else if (info_cmd->parsed()) {
    const Status status = LoadBody(info_spec, info_shape, &body);
    if (!status.ok()) return ReportStatus(tool, status);
    PrintInfo(info_spec, body);
  }
  return kExitOk;
}
