// furnigraph-cli info CLOUD: what a cloud holds, where it stands, whether it is level.
#include <cmath>
#include <cstdio>
#include <iostream>

#include "common.h"
#include "furnigraph/level.h"

namespace fg::cli {
namespace {

struct InfoArgs {
  std::string cloud;
  std::string json;
  bool force = false;
  InputOptions input;
  LevelParams level;
};

void runInfo(const InfoArgs& a, const GlobalOptions& g) {
  protectInput(a.cloud);
  checkOutputs({a.json}, a.force);
  const Cloud cloud = a.input.load(a.cloud);
  const CloudStats st = computeStats(cloud);
  const LevelCheck lc = checkLevel(cloud, a.level);
  const Eigen::AngleAxisf aa(cloud.viewpoint.rotation);
  nlohmann::json j;
  j["file"] = a.cloud;
  j["points"] = st.points;
  j["finite_points"] = st.finite;
  j["organized"] = cloud.organized();
  j["width"] = cloud.width;
  j["height"] = cloud.height;
  j["fields"] = cloud.fields;
  j["has_color"] = cloud.hasColor();
  j["has_label"] = cloud.hasLabel();
  j["bounds"] = {{"min", toJson(st.min)}, {"max", toJson(st.max)}};
  j["viewpoint"] = {{"translation", toJson(cloud.viewpoint.translation)},
                    {"rotation_wxyz",
                     {cloud.viewpoint.rotation.w(), cloud.viewpoint.rotation.x(), cloud.viewpoint.rotation.y(),
                      cloud.viewpoint.rotation.z()}},
                    {"identity", cloud.viewpoint.isIdentity()}};
  j["level"] = {{"level", lc.level}, {"floor_found", lc.floor_found}, {"marked", lc.marked}};
  if (lc.floor_found) {
    j["level"]["floor_height"] = lc.floor_height;
    j["level"]["tilt_deg"] = lc.tilt_deg;
  }
  if (!a.json.empty()) writeJson(j, a.json, a.force);
  if (a.json == "-" || g.quiet) return;
  std::printf("file        %s\n", a.cloud.c_str());
  std::printf("points      %zu (%zu finite, %.1f %%)\n", st.points, st.finite,
              100.0 * double(st.finite) / double(st.points));
  if (cloud.organized())
    std::printf("organized   yes, %u x %u\n", cloud.width, cloud.height);
  else
    std::printf("organized   no\n");
  std::string fields;
  for (const auto& f : cloud.fields) fields += (fields.empty() ? "" : " ") + f;
  std::printf("fields      %s%s\n", fields.c_str(), cloud.hasColor() ? "  (colour)" : "");
  std::printf("bounds      x [%.3f, %.3f]  y [%.3f, %.3f]  z [%.3f, %.3f] m\n", double(st.min.x()), double(st.max.x()),
              double(st.min.y()), double(st.max.y()), double(st.min.z()), double(st.max.z()));
  if (cloud.viewpoint.isIdentity()) {
    std::printf("viewpoint   identity (points in the sensor frame, or already in the world frame)\n");
  } else {
    const auto& t = cloud.viewpoint.translation;
    std::printf("viewpoint   sensor at (%.3f, %.3f, %.3f), rotated %.1f deg about (%.3f, %.3f, %.3f)\n", double(t.x()),
                double(t.y()), double(t.z()), double(aa.angle() * 180.0f / float(M_PI)), double(aa.axis().x()),
                double(aa.axis().y()), double(aa.axis().z()));
  }
  if (lc.marked)
    std::printf(
        "level       yes (no floor at z = 0, but marked level by the file: an object cloud without its floor)\n");
  else if (lc.level)
    std::printf("level       yes (floor %.1f cm from z = 0, tilt %.2f deg)\n", double(lc.floor_height * 100.0f),
                double(lc.tilt_deg));
  else if (lc.floor_found)
    std::printf("level       no (a floor-like plane at z = %.3f m, tilt %.2f deg; run `level`)\n",
                double(lc.floor_height), double(lc.tilt_deg));
  else
    std::printf("level       no (no floor near z = 0 with +z up; run `level`)\n");
}

}  // namespace

void addInfoCommand(CLI::App& app, const GlobalOptions& g) {
  auto a = std::make_shared<InfoArgs>();
  CLI::App* sub =
      app.add_subcommand("info", "Describe a cloud: points, organization, fields, bounds, viewpoint, level");
  sub->add_option("CLOUD", a->cloud, "PCD, PLY or 16-bit depth PNG")->required();
  sub->add_option("--json", a->json, "also write the description as JSON to this file (- = stdout only)");
  sub->add_flag("--force", a->force, "replace the --json file if it exists");
  a->input.add(sub);
  sub->callback([a, &g] { runInfo(*a, g); });
}

}  // namespace fg::cli
