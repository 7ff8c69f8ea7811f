// furnigraph-cli extract CLOUD: geometric components by the height-histogram method.
#include <cstdio>
#include <filesystem>
#include <optional>

#include "common.h"
#include "furnigraph/components.h"
#include "furnigraph/error.h"
#include "furnigraph/level.h"

namespace fs = std::filesystem;

namespace fg::cli {
namespace {

struct ExtractArgs {
  std::string cloud, json, points_out;
  bool force = false;
  InputOptions input;
  LevelParams level;
  ExtractionParams extraction;
};

nlohmann::json componentJson(const Component& c) {
  nlohmann::json evec = nlohmann::json::array();
  for (int k = 0; k < 3; ++k) evec.push_back(toJson(Eigen::Vector3f(c.eigenvectors.col(k))));
  return {{"id", c.id},
          {"type", componentTypeName(c.type)},
          {"points", c.indices.size()},
          {"height", c.height},
          {"height_std", c.height_std},
          {"area", c.area},
          {"center", toJson(c.center)},
          {"normal", toJson(c.normal)},
          {"pca", {{"eigenvalues", toJson(c.eigenvalues)}, {"eigenvectors", evec}}},
          {"box", {{"center", toJson(c.box.center)}, {"size", toJson(c.box.size)}, {"yaw", c.box.yaw}}}};
}

void runExtract(const ExtractArgs& a, const GlobalOptions& g) {
  protectInput(a.cloud);
  checkOutputs({a.json}, a.force);
  if (!a.points_out.empty() && fs::exists(a.points_out) && !fs::is_directory(a.points_out))
    throw InputError(a.points_out, "exists and is not a folder");
  Cloud cloud = a.input.load(a.cloud);
  auto progress = makeProgress(g);
  const LevelResult lr = levelCloud(cloud, a.level, a.cloud, progress.get());
  const ExtractionResult r = extractComponents(cloud, a.extraction, progress.get());
  progress.reset();
  printLevelWarnings(a.cloud, lr);
  // The component clouds and the JSON: all or none; a folder made here goes again if writing fails.
  std::optional<OutputFolder> folder;
  if (!a.points_out.empty()) folder.emplace(a.points_out);
  OutputSet files;
  if (!a.points_out.empty()) {
    std::vector<std::string> names;
    for (const Component& c : r.components) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "component_%02d_%s.pcd", c.id, componentTypeName(c.type));
      names.emplace_back(buf);
      checkOutputs({(fs::path(a.points_out) / buf).string()}, a.force);
    }
    SaveOptions so;
    so.overwrite = a.force;
    so.output_set = &files;
    for (std::size_t k = 0; k < r.components.size(); ++k) {
      Cloud part;
      for (int i : r.components[k].indices) {
        part.points.push_back(cloud.points[std::size_t(i)]);
        if (cloud.hasColor()) part.rgb.push_back(cloud.rgb[std::size_t(i)]);
      }
      part.width = std::uint32_t(part.size());
      part.known_level = cloud.known_level;
      savePcd(part, (fs::path(a.points_out) / names[k]).string(), so);
    }
  }
  nlohmann::json j;
  j["file"] = a.cloud;
  j["level"] = lr.summary;
  j["time_ms"] = r.timings.total_ms;
  j["timings_ms"] = {{"histogram", r.timings.histogram_ms},   {"peaks", r.timings.peaks_ms},
                     {"horizontal", r.timings.horizontal_ms}, {"residual", r.timings.residual_ms},
                     {"vertical", r.timings.vertical_ms},     {"features", r.timings.features_ms}};
  j["counts"] = {{"input", r.input_points},           {"finite", r.finite_points},
                 {"floor", r.floor_points},           {"above_floor", r.above_points},
                 {"horizontal", r.horizontal_points}, {"vertical_and_legs", r.vertical_points},
                 {"unassigned", r.unassigned_points}};
  j["sampling"] = {{"point_spacing", r.point_spacing}, {"grid_scale", r.grid_scale}};
  j["histogram"] = {{"z0", r.histogram_z0},
                    {"bin_size", r.bin_size},
                    {"counts", r.histogram},
                    {"peak_counts", r.peak_histogram},
                    {"residual_counts", r.residual_histogram}};
  nlohmann::json peaks = nlohmann::json::array();
  for (const auto& pk : r.peaks)
    peaks.push_back({{"z_lo", pk.z_lo},
                     {"z_hi", pk.z_hi},
                     {"z_max", pk.z_max},
                     {"points", pk.points},
                     {"kept", pk.kept},
                     {"round", pk.round}});
  j["peaks"] = peaks;
  j["components"] = nlohmann::json::array();
  for (const Component& c : r.components) j["components"].push_back(componentJson(c));
  if (!a.json.empty()) writeJson(j, a.json, a.force, &files);
  files.commit();
  if (folder) folder->keep();
  if (g.quiet || a.json == "-") return;
  std::printf("%s: %s\n", a.cloud.c_str(), lr.summary.c_str());
  std::printf("%zu components in %.2f ms (%zu points above the floor, %zu peaks)\n", r.components.size(),
              r.timings.total_ms, r.above_points, r.peaks.size());
  if (r.grid_scale > 1.0f)
    std::printf("points %.1f cm apart: the grids scaled by %.2f\n", double(r.point_spacing) * 100,
                double(r.grid_scale));
  std::printf("  id  type        points  height  h.std    area   center (x, y, z)          size (x, y, z)\n");
  for (const Component& c : r.components)
    std::printf("  %2d  %-10s %7zu  %6.3f  %5.3f  %6.3f   (%6.2f, %6.2f, %5.2f)   (%4.2f, %4.2f, %4.2f)\n", c.id,
                componentTypeName(c.type), c.indices.size(), double(c.height), double(c.height_std), double(c.area),
                double(c.center.x()), double(c.center.y()), double(c.center.z()), double(c.box.size.x()),
                double(c.box.size.y()), double(c.box.size.z()));
}

}  // namespace

void addExtractCommand(CLI::App& app, const GlobalOptions& g) {
  auto a = std::make_shared<ExtractArgs>();
  CLI::App* sub = app.add_subcommand("extract", "Geometric components (H, V, legs) by the height-histogram method");
  sub->add_option("CLOUD", a->cloud, "PCD, PLY or 16-bit depth PNG")->required();
  sub->add_option("--json", a->json, "write the components as JSON (- = stdout)");
  sub->add_option("--points-out", a->points_out, "write each component's points as PCD into this folder");
  sub->add_flag("--force", a->force, "replace existing output files");
  a->input.add(sub);
  addParamOptions(sub, LevelParams::describe(), &a->level, "Levelling");
  addParamOptions(sub, ExtractionParams::describe(), &a->extraction, "Extraction");
  sub->callback([a, &g] { runExtract(*a, g); });
}

}  // namespace fg::cli
