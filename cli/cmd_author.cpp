// furnigraph-cli register|author: partial views of one piece of furniture -> merged cloud -> model.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "common.h"
#include "furnigraph/author.h"
#include "furnigraph/error.h"
#include "furnigraph/model.h"
#include "furnigraph/version.h"

namespace fs = std::filesystem;

namespace fg::cli {
namespace {

struct AuthorArgs {
  std::vector<std::string> views;
  std::string name, cls, out, report;
  std::vector<float> roi, front;
  bool force = false;
  InputOptions input;
  AuthorParams params;
};

Eigen::AlignedBox3f parseRoi(const std::vector<float>& v) {
  if (v.size() != 6) throw InputError("--roi", "expected six numbers xmin,ymin,zmin,xmax,ymax,zmax");
  const Eigen::AlignedBox3f b(Eigen::Vector3f(v[0], v[1], v[2]), Eigen::Vector3f(v[3], v[4], v[5]));
  if (!(b.min().array() < b.max().array()).all()) throw InputError("--roi", "each minimum must be below its maximum");
  return b;
}

void addOptions(CLI::App* c, AuthorArgs& a) {
  c->add_option("VIEWS", a.views, "the views (PCD, PLY, depth PNG), VIEWPOINT = the sensor's pose")->required();
  c->add_option("--roi", a.roi, "the object's box in the world frame: xmin,ymin,zmin,xmax,ymax,zmax")
      ->delimiter(',')
      ->expected(6);
  c->add_option("--report", a.report, "write everything measured as JSON here");
  c->add_flag("--force", a.force, "replace existing files");
  a.input.add(c);
  addParamOptions(c, LevelParams::describe(), &a.params.level, "Levelling");
  addParamOptions(c, SegmentParams::describe(), &a.params.segment, "Segmentation");
  addParamOptions(c, RegistrationParams::describe(), &a.params.registration, "Registration");
}

nlohmann::json registrationJson(const ViewRegistration& r) {
  return nlohmann::json::parse(viewRegistrationJson(r));
}

nlohmann::json reportJson(const AuthorResult& r) {
  nlohmann::json views = nlohmann::json::array();
  for (std::size_t k = 0; k < r.views.size(); ++k) {
    const AuthorView& v = r.views[k];
    views.push_back({{"file", v.name},
                     {"level", v.level.summary},
                     {"object", v.has_object ? v.segment.summary : v.problem},
                     {"object_points", v.segment.object.size()},
                     {"given_pose", toJson(v.given_pose)},
                     {"final_pose", toJson(v.final_pose)},
                     {"registration", registrationJson(r.registration.views[k])}});
  }
  const RegistrationResult& g = r.registration;
  return {{"views", views},
          {"focus", toJson(r.focus)},
          {"registration",
           {{"summary", g.summary},
            {"accepted", g.accepted},
            {"anchor", g.anchor},
            {"attempts", g.attempts},
            {"merged_points", g.merged.size()},
            {"time_ms", g.time_ms},
            {"prepare_ms", g.prepare_ms},
            {"icp_ms", g.icp_ms},
            {"merge_ms", g.merge_ms},
            {"joint",
             {{"iterations", g.joint.iterations},
              {"converged", g.joint.converged},
              {"pairs", g.joint.pairs},
              {"rmse_before", g.joint.rmse_before},
              {"rmse_after", g.joint.rmse_after},
              {"reverted", g.joint.reverted},
              {"time_ms", g.joint.time_ms}}}}},
          {"time_ms",
           {{"level", r.level_ms},
            {"segment", r.segment_ms},
            {"register", r.register_ms},
            {"extract", r.extract_ms},
            {"graph", r.graph_ms},
            {"total", r.total_ms}}}};
}

void printViews(const AuthorResult& r) {
  std::printf("%-28s %-9s %6s %6s %7s %9s %8s  %s\n", "view", "verdict", "iter", "fit", "rmse", "moved", "turned",
              "reason / object");
  for (std::size_t k = 0; k < r.views.size(); ++k) {
    const ViewRegistration& v = r.registration.views[k];
    const std::string name = fs::path(r.views[k].name).filename().string();
    std::printf("%-28s %-9s %6d %5.0f%% %5.1fmm %7.1fcm %6.2fdeg  %s\n", name.c_str(),
                v.verdict == ViewVerdict::Accepted ? (v.anchor ? "anchor" : "accepted") : "REJECTED", v.iterations,
                100 * v.fitness, 1000 * v.rmse, 100 * v.correction_translation, v.correction_rotation_deg,
                v.verdict == ViewVerdict::Accepted ? r.views[k].segment.summary.c_str() : v.reason.c_str());
  }
  std::printf("%s\n", r.registration.summary.c_str());
}

std::vector<Cloud> loadViews(const AuthorArgs& a) {
  std::vector<Cloud> clouds;
  clouds.reserve(a.views.size());
  for (const auto& f : a.views) clouds.push_back(a.input.load(f));  // a bad file stops everything, before any output
  return clouds;
}

/// Runs the pipeline up to the merged cloud, or all of it (`model`).
AuthorResult run(const AuthorArgs& a, const GlobalOptions& g, bool model) {
  const std::optional<Eigen::AlignedBox3f> roi =
      a.roi.empty() ? std::nullopt : std::optional<Eigen::AlignedBox3f>(parseRoi(a.roi));
  std::vector<Cloud> clouds = loadViews(a);
  AuthorParams p = a.params;
  auto progress = makeProgress(g);
  AuthorResult r;
  if (model) {
    r = authorModel(clouds, a.views, p, roi ? &*roi : nullptr, progress.get());
  } else {
    r = registerViewsOf(clouds, a.views, p, roi ? &*roi : nullptr, progress.get());
  }
  progress.reset();
  return r;
}

void runRegister(const AuthorArgs& a, const GlobalOptions& g) {
  for (const std::string& v : a.views) protectInput(v);
  checkOutputs({a.out, a.report}, a.force);
  const AuthorResult r = run(a, g, false);
  SaveOptions so;
  so.overwrite = a.force;
  so.pcd_encoding = PcdEncoding::BinaryCompressed;
  OutputSet files;  // the merged cloud and the report: both or neither
  so.output_set = &files;
  saveCloud(r.registration.merged, a.out, so);
  if (!a.report.empty()) writeJson(reportJson(r), a.report, a.force, &files);
  files.commit();
  if (!g.quiet) {
    printViews(r);
    std::printf("wrote %s\n", a.out.c_str());
  }
}

void runAuthor(const AuthorArgs& a, const GlobalOptions& g) {
  if (!a.front.empty() && (a.front.size() != 2 || std::hypot(a.front[0], a.front[1]) < 1e-6f))
    throw InputError("--front", "expected two numbers x,y of a non-zero direction");
  for (const std::string& v : a.views) protectInput(v);
  checkModelOutput(a.out, a.name, a.cls, a.force);
  checkOutputs({a.report}, a.force);
  AuthorArgs args = a;
  if (!a.front.empty()) args.params.front = Eigen::Vector2f(a.front[0], a.front[1]);
  const AuthorResult r = run(args, g, true);

  std::vector<std::string> sources;
  for (const std::string& v : a.views) sources.push_back(sourcePathFor(v, a.out));
  const FurnitureModelFile m = makeModelFile(r, r.graph, args.params, a.name, a.cls, sources);
  OutputSet files;  // model, cloud and report: all or none
  writeModelAndCloud(m, r.registration.merged, a.out, a.force, &files);
  if (!a.report.empty()) {
    nlohmann::json rep = reportJson(r);
    nlohmann::json unc = nlohmann::json::array();
    for (const auto& u : r.uncertainty)
      unc.push_back({{"node", u.node}, {"full_views", u.full_views}, {"measured", u.measured}});
    rep["uncertainty"] = unc;
    rep["components"] = r.extraction.components.size();
    rep["model"] = a.out;
    writeJson(rep, a.report, a.force, &files);
  }
  files.commit();
  if (!g.quiet) {
    printViews(r);
    std::printf("wrote %s and %s (%.0f ms)\n\n", a.out.c_str(),
                (fs::path(a.out).parent_path() / m.cloud).string().c_str(), r.total_ms);
    printModel(m);
  }
}

}  // namespace

void addAuthorCommands(CLI::App& app, const GlobalOptions& g) {
  auto ra = std::make_shared<AuthorArgs>();
  CLI::App* reg = app.add_subcommand(
      "register", "Register partial views of one piece of furniture (ICP) and write the merged object cloud");
  reg->add_option("--out,-o", ra->out, "merged cloud (PCD or PLY)")->required();
  addOptions(reg, *ra);
  reg->callback([ra, &g] { runRegister(*ra, g); });

  auto aa = std::make_shared<AuthorArgs>();
  CLI::App* author = app.add_subcommand(
      "author",
      "Make a model from partial views: level, segment, register, extract, graph, write NAME.fgm.json + NAME.pcd");
  author->add_option("--name", aa->name, "model name (NAME.pcd is written beside the model)")->required();
  author->add_option("--class", aa->cls, "furniture class (dining_table, chair, ...)")->required();
  author->add_option("--out,-o", aa->out, "output model file NAME.fgm.json")->required();
  author->add_option("--front", aa->front, "direction the front faces, x,y (default: towards the first view)")
      ->delimiter(',')
      ->expected(2);
  addOptions(author, *aa);
  addParamOptions(author, ExtractionParams::describe(), &aa->params.extraction, "Extraction");
  addParamOptions(author, GraphParams::describe(), &aa->params.graph, "Graph");
  addParamOptions(author, AuthorParams::describe(), &aa->params, "Authoring");
  author->callback([aa, &g] { runAuthor(*aa, g); });
}

}  // namespace fg::cli
