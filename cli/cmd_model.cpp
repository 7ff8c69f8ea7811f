// furnigraph-cli model show|build: read and validate model files; build one from a merged cloud.
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>

#include "common.h"
#include "furnigraph/components.h"
#include "furnigraph/error.h"
#include "furnigraph/level.h"
#include "furnigraph/model.h"
#include "furnigraph/version.h"

namespace fs = std::filesystem;

namespace fg::cli {
namespace {

struct ShowArgs {
  std::string file;
  bool json = false;
};

struct BuildArgs {
  std::string cloud, name, cls, out;
  std::vector<float> front{0.0f, -1.0f};
  bool force = false;
  InputOptions input;
  LevelParams level;
  ExtractionParams extraction;
  GraphParams graph;
};

}  // namespace

void printModel(const FurnitureModelFile& m) {
  const FurnitureGraph& g = m.graph;
  std::printf("model       %s (%s)\n", m.name.c_str(), m.cls.c_str());
  std::printf("cloud       %s\n", m.cloud.empty() ? "(none)" : m.cloud.c_str());
  std::printf("front       (%.2f, %.2f)\n", double(g.front.x()), double(g.front.y()));
  std::printf("made by     %s on %s from %zu source(s)\n", m.tool.c_str(), m.date.c_str(), m.sources.size());
  std::printf("nodes       %zu\n", g.nodes.size());
  std::printf("  id  type        label          main  height  h.std    area   weight   eps(h, std, area)\n");
  for (std::size_t k = 0; k < g.nodes.size(); ++k) {
    const Node& n = g.nodes[k];
    std::printf("  %2d  %-10s  %-13s  %-4s  %6.3f  %5.3f  %6.3f  %6.1f%%   %.3f %.3f %.3f\n", n.id,
                componentTypeName(n.type), n.label.c_str(), n.main ? "yes" : "", double(n.features.height),
                double(n.features.height_std), double(n.features.area),
                k < g.weights.size() ? 100.0 * double(g.weights[k]) : 0.0, double(n.uncertainty.height),
                double(n.uncertainty.height_std), double(n.uncertainty.area));
  }
  std::string edges;
  for (const Edge& e : g.edges) edges += " " + std::to_string(e.a) + "-" + std::to_string(e.b);
  std::printf("edges      %s\n", edges.empty() ? " (none)" : edges.c_str());
  std::string opp;
  for (const auto& [a, b] : g.opposite) opp += " " + std::to_string(a) + "|" + std::to_string(b);
  std::printf("opposite   %s\n", opp.empty() ? " (none)" : opp.c_str());
  std::printf("subgraphs   %zu\n", g.subgraphs.size());
  for (const Subgraph& s : g.subgraphs) {
    std::string w;
    for (std::size_t k = 0; k < s.nodes.size(); ++k) {
      char buf[48];
      std::snprintf(buf, sizeof buf, " %d:%.1f%%", s.nodes[k], 100.0 * double(s.weights[k]));
      w += buf;
    }
    std::printf("  %-45s%s\n", s.name().c_str(), w.c_str());
  }
}

namespace {

void runShow(const ShowArgs& a, const GlobalOptions& g) {
  const FurnitureModelFile m = readModel(a.file);
  if (a.json) {
    std::fputs(modelToJson(m).c_str(), stdout);
    return;
  }
  if (!g.quiet) printModel(m);
}

void runBuild(const BuildArgs& a, const GlobalOptions& g) {
  if (a.front.size() != 2 || std::hypot(a.front[0], a.front[1]) < 1e-6f)
    throw InputError("--front", "expected two numbers x,y of a non-zero direction");
  const std::string cloud_name = a.name + ".pcd";
  const fs::path cloud_path = fs::path(a.out).parent_path() / cloud_name;
  protectInput(a.cloud);
  checkModelOutput(a.out, a.name, a.cls, a.force);
  Cloud cloud = a.input.load(a.cloud);
  auto progress = makeProgress(g);
  const LevelResult lr = levelCloud(cloud, a.level, a.cloud, progress.get());
  const Cloud finite = finitePoints(cloud);
  const ExtractionResult r = extractComponents(finite, a.extraction, progress.get());
  progress.reset();
  printLevelWarnings(a.cloud, lr);
  if (std::none_of(r.components.begin(), r.components.end(),
                   [](const Component& c) { return c.type == ComponentType::Horizontal; }))
    throw InputError(a.cloud, "no horizontal plane found: a model needs a main horizontal plane");
  FurnitureModelFile m;
  m.name = a.name;
  m.cls = a.cls;
  m.cloud = cloud_name;
  m.graph = buildGraph(finite, r.components, Eigen::Vector2f(a.front[0], a.front[1]), a.graph);
  m.parameters = nlohmann::json{{"level", paramsJson(LevelParams::describe(), &a.level)},
                                {"extraction", paramsJson(ExtractionParams::describe(), &a.extraction)},
                                {"graph", paramsJson(GraphParams::describe(), &a.graph)}}
                     .dump();
  m.tool = std::string("furnigraph ") + FURNIGRAPH_VERSION;
  m.date = isoNow();
  ModelSource src;
  src.file = fs::absolute(a.cloud).string();
  src.transform = lr.transform;
  m.sources.push_back(src);
  writeModelAndCloud(m, finite, a.out, a.force);
  if (!g.quiet) {
    std::printf("%s: %s\n", a.cloud.c_str(), lr.summary.c_str());
    std::printf("wrote %s and %s\n\n", a.out.c_str(), cloud_path.string().c_str());
    printModel(m);
  }
}

}  // namespace

void addModelCommand(CLI::App& app, const GlobalOptions& g) {
  CLI::App* model = app.add_subcommand("model", "Read, validate and build furniture model files (.fgm.json)");
  model->require_subcommand(1);
  auto sa = std::make_shared<ShowArgs>();
  CLI::App* show =
      model->add_subcommand("show", "Print a model readably; validates it (exit 2 with the first problem)");
  show->add_option("FILE", sa->file, "model file (.fgm.json)")->required();
  show->add_flag("--json", sa->json, "print the (normalised) JSON instead");
  show->callback([sa, &g] { runShow(*sa, g); });

  auto ba = std::make_shared<BuildArgs>();
  CLI::App* build = model->add_subcommand(
      "build", "Build a model from one merged, segmented cloud of a piece of furniture (extract, graph, write)");
  build->add_option("CLOUD", ba->cloud, "the furniture's points alone (PCD, PLY)")->required();
  build->add_option("--name", ba->name, "model name (NAME.pcd is written beside the model)")->required();
  build->add_option("--class", ba->cls, "furniture class (dining_table, chair, ...)")->required();
  build->add_option("--out,-o", ba->out, "output model file NAME.fgm.json")->required();
  build->add_option("--front", ba->front, "direction the furniture's front faces, x,y")->delimiter(',')->expected(2);
  build->add_flag("--force", ba->force, "replace existing files");
  ba->input.add(build);
  addParamOptions(build, LevelParams::describe(), &ba->level, "Levelling");
  addParamOptions(build, ExtractionParams::describe(), &ba->extraction, "Extraction");
  addParamOptions(build, GraphParams::describe(), &ba->graph, "Graph");
  build->callback([ba, &g] { runBuild(*ba, g); });
}

}  // namespace fg::cli
