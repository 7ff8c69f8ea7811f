// furnigraph-cli level CLOUD --out OUT: bring a cloud to z up, floor at z = 0.
#include <cstdio>

#include "common.h"
#include "furnigraph/level.h"

namespace fg::cli {
namespace {

struct LevelArgs {
  std::string cloud, out, json;
  std::string encoding = "binary";
  bool force = false;
  InputOptions input;
  LevelParams level;
};

void runLevel(const LevelArgs& a, const GlobalOptions& g) {
  SaveOptions so;
  so.overwrite = a.force;
  if (a.encoding == "ascii")
    so.pcd_encoding = PcdEncoding::Ascii;
  else if (a.encoding == "binary_compressed")
    so.pcd_encoding = PcdEncoding::BinaryCompressed;
  // Refuse an output that cannot be written before doing any work.
  protectInput(a.cloud);
  checkOutputs({a.out, a.json}, a.force);
  Cloud cloud = a.input.load(a.cloud);
  auto progress = makeProgress(g);
  const LevelResult r = levelCloud(cloud, a.level, a.cloud, progress.get());
  progress.reset();
  printLevelWarnings(a.cloud, r);
  OutputSet files;  // the cloud and the JSON: both or neither
  so.output_set = &files;
  saveCloud(cloud, a.out, so);
  nlohmann::json j;
  j["file"] = a.cloud;
  j["out"] = a.out;
  j["viewpoint_applied"] = r.viewpoint_applied;
  j["was_level"] = r.was_level;
  j["levelled"] = r.levelled;
  j["floor_found"] = r.floor_found;
  j["tilt_deg"] = r.tilt_deg;
  j["floor_height"] = r.floor_height;
  j["floor_points"] = r.floor_points;
  j["transform"] = toJson(r.transform);
  j["time_ms"] = r.time_ms;
  j["summary"] = r.summary;
  j["warnings"] = r.warnings;
  nlohmann::json cands = nlohmann::json::array();
  for (const auto& c : r.candidates)
    cands.push_back({{"normal", toJson(c.normal)},
                     {"offset", c.offset},
                     {"inliers", c.inliers},
                     {"angle_to_prior_deg", c.angle_to_prior_deg},
                     {"below_fraction", c.below_fraction},
                     {"verdict", c.verdict}});
  j["candidates"] = cands;
  if (!a.json.empty()) writeJson(j, a.json, a.force, &files);
  files.commit();
  if (g.quiet || a.json == "-") return;
  std::printf("%s: %s\n", a.cloud.c_str(), r.summary.c_str());
  std::printf("transform applied (row-major 4x4):\n");
  for (int row = 0; row < 4; ++row)
    std::printf("  %9.5f %9.5f %9.5f %9.5f\n", double(r.transform.matrix()(row, 0)),
                double(r.transform.matrix()(row, 1)), double(r.transform.matrix()(row, 2)),
                double(r.transform.matrix()(row, 3)));
  std::printf("wrote %s (%zu points, %.0f ms)\n", a.out.c_str(), cloud.size(), r.time_ms);
}

}  // namespace

void addLevelCommand(CLI::App& app, const GlobalOptions& g) {
  auto a = std::make_shared<LevelArgs>();
  CLI::App* sub = app.add_subcommand("level", "Level a cloud: z up, floor at z = 0 (applies VIEWPOINT first)");
  sub->add_option("CLOUD", a->cloud, "PCD, PLY or 16-bit depth PNG")->required();
  sub->add_option("--out,-o", a->out, "output cloud (.pcd or .ply)")->required();
  sub->add_option("--json", a->json, "write what was done as JSON (- = stdout)");
  sub->add_option("--encoding", a->encoding, "PCD encoding of the output")
      ->check(CLI::IsMember({"binary", "binary_compressed", "ascii"}))
      ->capture_default_str();
  sub->add_flag("--force", a->force, "replace existing output files");
  a->input.add(sub);
  addParamOptions(sub, LevelParams::describe(), &a->level, "Levelling");
  sub->callback([a, &g] { runLevel(*a, g); });
}

}  // namespace fg::cli
