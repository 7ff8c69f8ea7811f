// furnigraph-cli simulate views|scenes: simulated Kinect data with ground truth.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include <unistd.h>

#include "common.h"
#include "furnigraph/error.h"
#include "furnigraph/sim/corpus.h"
#include "furnigraph/sim/generate.h"

namespace fs = std::filesystem;

namespace fg::cli {
namespace {

struct SimArgs {
  std::string out;
  std::string meshes;
  std::string corpus;  ///< folder of the corpus table (resources/corpus)
  std::string catalogs = sim::kDefaultCatalogDir;
  std::string profile = "kinect1";
  CLI::App* app = nullptr;  ///< the subcommand, to tell which sensor options were given
  std::string encoding = "binary_compressed";
  std::uint64_t seed = 1;
  bool force = false;
  sim::SensorParams sensor;
};

struct ViewsArgs : SimArgs {
  std::string furniture;
  std::string piece;  ///< a corpus entry ("Scopia#33") instead of a class
  sim::ViewsParams views;
};

struct ScenesArgs : SimArgs {
  int count = 10;
  std::string split;                ///< non-empty: the pieces are the corpus entries of this split
  std::vector<std::string> pieces;  ///< with split: only these entries (and the split's distractors)
  sim::ScenesParams scenes;
};

SaveOptions saveOptions(const SimArgs& a) {
  SaveOptions so;
  so.overwrite = a.force;
  so.pcd_encoding = a.encoding == "binary"  ? PcdEncoding::Binary
                    : a.encoding == "ascii" ? PcdEncoding::Ascii
                                            : PcdEncoding::BinaryCompressed;
  return so;
}

/// Refuses (before writing anything) to replace files without --force, or to write what is no regular file.
void checkOutput(const SimArgs& a, const std::vector<std::string>& names) {
  std::error_code ec;
  if (fs::exists(a.out, ec) && !fs::is_directory(a.out, ec)) throw InputError(a.out, "exists and is not a folder");
  for (const auto& n : names) checkOutputs({(fs::path(a.out) / n).string()}, a.force);
}

void writeText(const std::string& path, const std::string& text, bool overwrite, OutputSet& files) {
  files.add(path, overwrite, [&](std::ostream& os) { os << text; });
}

/// The sensor: the profile's values, with every sensor option given on the command line over them.
sim::SensorParams sensorOf(const SimArgs& a) {
  if (a.profile == "kinect1") return a.sensor;
  sim::SensorParams s = sim::sensorProfile(a.profile);
  for (const ParamSpec& spec : sim::SensorParams::describe())
    if (a.app && a.app->count("--" + spec.name) > 0) spec.set(&s, spec.get(&a.sensor));
  return s;
}

std::vector<sim::CorpusPiece> corpusTable(const SimArgs& a) {
  return sim::readCorpusTable((fs::path(dataDir(a.corpus, "corpus")) / "pieces.tsv").string());
}

const sim::CorpusPiece& findPiece(const std::vector<sim::CorpusPiece>& table, const std::string& id) {
  for (const auto& p : table)
    if (p.id() == id) return p;
  // The table holds no reserved entry; say so when one is asked for by name.
  for (const sim::ReservedEntry& r : sim::reservedEntries())
    if (id == std::string(r.catalog) + "#" + std::to_string(r.index))
      throw InputError(id, "is reserved for an independent evaluation and is never read");
  throw InputError(id, "is not in the corpus table (CATALOG#INDEX, e.g. Scopia#33; see resources/corpus/pieces.tsv)");
}

void runViews(const ViewsArgs& a, const GlobalOptions& g) {
  sim::FurnitureClass cls = sim::FurnitureClass::Chair;
  if (!a.piece.empty()) {
    // checked below, after the output's names
  } else if (a.furniture.empty()) {
    throw InputError("--furniture", "give a class (--furniture) or a corpus entry (--piece)");
  } else if (!sim::parseClassName(a.furniture, cls)) {
    std::string all;
    for (const auto& n : sim::classNames()) all += (all.empty() ? "" : ", ") + n;
    throw InputError("--furniture", "unknown class '" + a.furniture + "' (one of " + all + ")");
  }
  std::vector<std::string> names;
  for (int k = 0; k < a.views.count; ++k) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "view_%02d.pcd", k);
    names.emplace_back(buf);
  }
  names.emplace_back("views.json");
  checkOutput(a, names);
  auto progress = makeProgress(g);
  reportProgress(progress.get(), 0.0, "rendering views");
  const sim::ViewSet set =
      a.piece.empty() ? sim::simulateViews(cls, a.views, sensorOf(a), a.seed, dataDir(a.meshes, "meshes"))
                      : sim::simulateViewsOf(sim::loadCorpusFurniture(a.catalogs, findPiece(corpusTable(a), a.piece)),
                                             a.views, sensorOf(a), a.seed);
  OutputFolder folder(a.out);  // every file or none, and no folder left when none
  OutputSet files;
  SaveOptions so = saveOptions(a);
  so.output_set = &files;
  for (std::size_t k = 0; k < set.views.size(); ++k) {
    reportProgress(progress.get(), 0.5 + 0.5 * double(k) / double(set.views.size()), "writing views");
    savePcd(set.views[k].cloud, (fs::path(a.out) / names[k]).string(), so);
  }
  writeText((fs::path(a.out) / "views.json").string(),
            sim::viewsGroundTruthJson(set, {names.begin(), names.end() - 1}, a.seed), a.force, files);
  files.commit();
  folder.keep();
  progress.reset();
  if (g.quiet) return;
  const auto& obj = set.room.objects.back();
  std::printf("%s: %zu views of %s (%.2f x %.2f x %.2f m) -> %s\n", obj.model.cls.c_str(), set.views.size(),
              obj.model.instance.c_str(), double(obj.model.size.x()), double(obj.model.size.y()),
              double(obj.model.size.z()), a.out.c_str());
  for (std::size_t k = 0; k < set.views.size(); ++k) {
    const auto it = set.views[k].pixels.find(set.furniture_id);
    std::printf("  %s  %7zu furniture pixels\n", names[k].c_str(), it == set.views[k].pixels.end() ? 0 : it->second);
  }
}

void runScenes(const ScenesArgs& a, const GlobalOptions& g) {
  if (a.scenes.min_objects > a.scenes.max_objects) throw InputError("--min-objects", "is larger than --max-objects");
  if (a.scenes.room_min > a.scenes.room_max) throw InputError("--room-min", "is larger than --room-max");
  std::vector<std::string> names;
  for (int k = 0; k < a.count; ++k) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "scene_%03d", k);
    names.push_back(std::string(buf) + ".pcd");
    names.push_back(std::string(buf) + ".json");
  }
  checkOutput(a, names);
  const std::string mesh_dir = dataDir(a.meshes, "meshes");
  std::unique_ptr<sim::PieceSource> source;
  if (!a.split.empty()) {
    source = std::make_unique<sim::PieceSource>();
    source->catalog_dir = a.catalogs;
    const std::vector<sim::CorpusPiece> table = corpusTable(a);
    for (const auto& id : a.pieces) {
      const sim::CorpusPiece& p = findPiece(table, id);
      if (p.split != a.split) throw InputError(id, "is a " + p.split + " piece, not " + a.split);
      if (p.cls == "distractor") throw InputError(id, "is a distractor; --pieces lists furniture of the six classes");
    }
    for (const auto& p : table) {
      if (p.split != a.split) continue;
      if (p.cls == "distractor")
        source->distractors.push_back(p);
      else if (a.pieces.empty() || std::find(a.pieces.begin(), a.pieces.end(), p.id()) != a.pieces.end())
        source->furniture.push_back(p);
    }
  } else if (!a.pieces.empty()) {
    throw InputError("--pieces", "needs --split (the corpus split they belong to)");
  }
  auto progress = makeProgress(g);
  OutputFolder folder(a.out);  // every file or none, and no folder left when none
  OutputSet files;
  SaveOptions so = saveOptions(a);
  so.output_set = &files;
  for (int k = 0; k < a.count; ++k) {
    reportProgress(progress.get(), double(k) / double(a.count), "rendering scenes");
    const std::uint64_t seed = a.seed * 100003u + std::uint64_t(k);
    const sim::SimulatedScene s = sim::simulateScene(a.scenes, sensorOf(a), seed, mesh_dir, source.get());
    const std::string pcd = names[2 * std::size_t(k)], js = names[2 * std::size_t(k) + 1];
    savePcd(s.view.cloud, (fs::path(a.out) / pcd).string(), so);
    writeText((fs::path(a.out) / js).string(), sim::sceneGroundTruthJson(s, pcd, seed), a.force, files);
    if (!g.quiet) {
      progress->update(double(k + 1) / double(a.count), "rendering scenes");
      std::string what;
      for (const auto& o : s.room.objects)
        if (o.kind == "furniture" || o.kind == "distractor") what += " " + o.model.cls;
      std::printf("  %s:%s\n", pcd.c_str(), what.empty() ? " (empty room)" : what.c_str());
    }
  }
  files.commit();
  folder.keep();
  progress.reset();
  if (!g.quiet) std::printf("%d scenes -> %s\n", a.count, a.out.c_str());
}

void addCommon(CLI::App* sub, SimArgs& a) {
  a.app = sub;
  sub->add_option("--out,-o", a.out, "output folder (created)")->required();
  sub->add_option("--seed", a.seed, "random seed: the same seed gives the same files")->capture_default_str();
  sub->add_option("--meshes", a.meshes, "folder of the catalog meshes (default: the installed or bundled ones)");
  sub->add_option("--corpus", a.corpus,
                  "folder of the corpus table pieces.tsv (default: the installed or bundled one)");
  sub->add_option("--catalogs", a.catalogs, "folder of the Sweet Home 3D catalogs (*.sh3f) the corpus reads")
      ->capture_default_str();
  sub->add_option("--profile", a.profile,
                  "sensor profile: kinect1, or tof (like Kinect v2); sensor options given here override its values")
      ->check(CLI::IsMember(sim::sensorProfileNames()))
      ->capture_default_str();
  sub->add_option("--encoding", a.encoding, "PCD encoding")
      ->check(CLI::IsMember({"binary", "binary_compressed", "ascii"}))
      ->capture_default_str();
  sub->add_flag("--force", a.force, "replace existing files");
  addParamOptions(sub, sim::SensorParams::describe(), &a.sensor, "Sensor");
}

}  // namespace

void addSimulateCommand(CLI::App& app, const GlobalOptions& g) {
  CLI::App* sim = app.add_subcommand("simulate", "Simulated Kinect views and scenes with ground truth");
  sim->require_subcommand(1);
  auto va = std::make_shared<ViewsArgs>();
  CLI::App* views = sim->add_subcommand("views", "Partial views on a circle around one piece of furniture");
  views->add_option("--furniture,-f", va->furniture,
                    "class: dining_table, chair, couch, center_table, bed, chest_of_drawers");
  views
      ->add_option("--piece", va->piece,
                   "a corpus entry CATALOG#INDEX (resources/corpus/pieces.tsv) instead of a class")
      ->excludes("--furniture");
  addCommon(views, *va);
  addParamOptions(views, sim::ViewsParams::describe(), &va->views, "Views");
  views->add_option("--mesh", va->views.mesh,
                    "with --parametric false: this catalog mesh (e.g. sofa2), not the class's first");
  views->callback([va, &g] { runViews(*va, g); });

  auto sa = std::make_shared<ScenesArgs>();
  CLI::App* scenes = sim->add_subcommand("scenes", "Rooms with 1-5 pieces of furniture, distractors and clutter");
  scenes->add_option("--count,-n", sa->count, "number of scenes")->check(CLI::Range(1, 100000))->capture_default_str();
  addCommon(scenes, *sa);
  addParamOptions(scenes, sim::ScenesParams::describe(), &sa->scenes, "Scenes");
  scenes->add_option("--split", sa->split, "draw the pieces from the corpus entries of this split (tune or validation)")
      ->check(CLI::IsMember({"tune", "validation"}));
  scenes->add_option("--pieces", sa->pieces, "with --split: only these corpus entries (CATALOG#INDEX,...)")
      ->delimiter(',');
  scenes->callback([sa, &g] { runScenes(*sa, g); });
}

std::string dataDir(const std::string& given, const std::string& what) {
  if (!given.empty()) {
    if (!fs::is_directory(given)) throw InputError(given, "no such folder");
    return given;
  }
  // Installed: <prefix>/bin/furnigraph-cli -> <prefix>/share/furnigraph/<what>; else the source tree.
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "share" / "furnigraph" / what;
    if (fs::is_directory(installed)) return installed.string();
  }
  const fs::path source = fs::path(FURNIGRAPH_SOURCE_DIR) / "resources" / what;
  if (fs::is_directory(source)) return source.string();
  throw InputError("--" + what, "cannot find the " + what + " folder; give it with --" + what);
}

}  // namespace fg::cli
