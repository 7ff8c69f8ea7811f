// furnigraph-cli detect|evaluate: furniture in scenes against a model library (thesis chapter 6).
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <map>

#include "common.h"
#include "furnigraph/detect.h"
#include "furnigraph/error.h"
#include "furnigraph/evaluate.h"
#include "furnigraph/level.h"

namespace fs = std::filesystem;

namespace fg::cli {
namespace {

struct DetectArgs {
  std::vector<std::string> scenes;
  std::string models, json, scenes_dir;
  bool force = false, explain = false;
  bool keep_going = false;  ///< evaluate: a scene that cannot be levelled counts as nothing detected
  InputOptions input;
  LevelParams level;
  ExtractionParams extraction;
  DetectionParams detection;
  EvaluationParams evaluation;
};

void addCommon(CLI::App* c, DetectArgs& a) {
  c->add_option("--models", a.models, "folder of model files (*.fgm.json)")->required();
  c->add_flag("--force", a.force, "replace existing output files");
  a.input.add(c);
  addParamOptions(c, LevelParams::describe(), &a.level, "Levelling");
  addParamOptions(c, ExtractionParams::describe(), &a.extraction, "Extraction");
  addParamOptions(c, DetectionParams::describe(), &a.detection, "Detection");
  addParamOptions(c, VerifyParams::describe(), &a.detection.verification, "Verification (with --verify)");
}

ModelLibrary loadLibrary(const DetectArgs& a, const GlobalOptions& g) {
  ModelLibrary lib = loadModelLibrary(a.models, a.detection.verify);
  // A broken model file is reported and skipped; the rest is used.
  for (const auto& p : lib.problems) std::fprintf(stderr, "furnigraph-cli: skipped %s\n", p.message.c_str());
  for (const auto& p : lib.warnings) std::fprintf(stderr, "furnigraph-cli: warning: %s\n", p.message.c_str());
  if (!g.quiet && a.json != "-") {
    std::printf("%zu models from %s:", lib.models.size(), a.models.c_str());
    for (const auto& m : lib.models) std::printf(" %s (%s)", m.name.c_str(), m.cls.c_str());
    std::printf("\n");
  }
  return lib;
}

/// Tables 6.1 and 6.2 of the thesis, for one scene.
void printExplanation(const DetectionResult& r, const ModelLibrary& lib) {
  const auto& comps = r.components;
  auto tag = [&](int c) {
    const ComponentType t = comps[std::size_t(c)].type;
    return (t == ComponentType::Leg ? "L" : t == ComponentType::Vertical ? "V" : "H") + std::to_string(c);
  };
  std::printf("  Scene graphs (an H and its adjacent components):\n");
  for (const SceneGraph& g : r.graphs) {
    std::string line;
    for (int c : g.components) line += " " + tag(c);
    if (line.empty()) line = " -";  // nothing adjacent (what follows is not adjacent either)
    auto note = [&](const char* what, const std::vector<int>& cs) {  // "  (what: V4 L7)", if any
      if (cs.empty()) return;
      line += std::string("  (") + what + ":";
      for (int c : cs) line += " " + tag(c);
      line += ")";
    };
    note("lying on it", g.resting);
    note("hiding its edge", g.occluders);
    note(g.own_parts ? "beside an H hiding it, no piece itself" : "beside an H hiding it", g.occluder_parts);
    note("seen from inside", g.inner_faces);
    if (g.secondary_to >= 0) line += "  (secondary to " + tag(g.secondary_to) + ")";
    std::printf("  %-6s%s\n", tag(g.main).c_str(), line.c_str());
  }
  std::printf("  Main-node similarity (Table 6.1; * = candidate):\n  %-6s", "");
  for (const auto& m : lib.models) std::printf(" %14.14s", m.name.c_str());
  std::printf("\n");
  for (std::size_t gi = 0; gi < r.graphs.size(); ++gi) {
    std::printf("  H%-5d", r.graphs[gi].main);
    for (const ModelComparison& mc : r.comparisons[gi])
      std::printf(" %13.4f%s", double(mc.main.s), mc.candidate ? "*" : " ");
    std::printf("\n");
  }
  std::printf("  Graph comparison (Table 6.2):\n  %-6s %-22s %-9s %-40s %s\n", "main", "model (main sim.)", "subgraph",
              "adjacent nodes (similarity)", "graph similarity");
  for (std::size_t gi = 0; gi < r.graphs.size(); ++gi)
    for (const ModelComparison& mc : r.comparisons[gi]) {
      if (!mc.candidate) continue;
      const FurnitureModelFile& m = lib.models[std::size_t(mc.model)];
      const SubgraphScore* s =
          mc.best >= 0 ? &mc.subgraphs[std::size_t(mc.best)] : (mc.subgraphs.empty() ? nullptr : &mc.subgraphs.front());
      std::string adj;
      if (s)
        for (std::size_t k = 1; k < s->nodes.size(); ++k) {
          const NodeMatch& nm = s->nodes[k];
          if (nm.component < 0) continue;
          char buf[96];
          std::snprintf(buf, sizeof buf, "%s->%s %.3f ", tag(nm.component).c_str(),
                        m.graph.node(nm.node)->label.c_str(), double(nm.similarity.s));
          adj += buf;
        }
      char head[64];
      std::snprintf(head, sizeof head, "%s %.4f", m.name.c_str(), double(mc.main.s));
      std::string verdict = mc.best >= 0 ? std::to_string(mc.score).substr(0, 6) : "X: " + mc.rejection;
      if (mc.verification.done) {  // the decision score and what the sensor said (docs/DETECTION.md "Verification")
        char v[128];
        const Verification& w = mc.verification;
        if (w.sensor)
          std::snprintf(v, sizeof v, "  decision %.3f (seen through: main %.0f %%, parts %.0f %%; intruding %.0f %%)",
                        double(mc.decision), 100.0 * double(w.violatedShareMain()),
                        100.0 * double(w.violatedShareParts()), 100.0 * double(w.intrudingShare()));
        else
          std::snprintf(v, sizeof v, "  decision %.3f (fitted, no sensor known; intruding %.0f %%)",
                        double(mc.decision), 100.0 * double(w.intrudingShare()));
        verdict += v;
      }
      std::printf("  H%-5d %-22s %-9.9s %-40s %s\n", r.graphs[gi].main, head, s ? s->name.c_str() : "-",
                  adj.empty() ? "-" : adj.c_str(), verdict.c_str());
    }
}

void printDetections(const std::string& file, const DetectionResult& r) {
  std::printf("%s: %zu components, %zu scene graphs, %zu detections in %.0f ms\n", file.c_str(), r.components.size(),
              r.graphs.size(), r.detections.size(), r.timings.total_ms);
  for (const Detection& d : r.detections) {
    std::printf("  %-16s %-20s score %.3f  at (%5.2f, %5.2f, %4.2f)  size (%4.2f, %4.2f, %4.2f)  yaw %6.1f deg  [%s]\n",
                d.cls.c_str(), d.model_name.c_str(), double(d.score), double(d.box.center.x()),
                double(d.box.center.y()), double(d.box.center.z()), double(d.box.size.x()), double(d.box.size.y()),
                double(d.box.size.z()), double(d.box.yaw) * 180.0 / M_PI, d.subgraph.c_str());
    const Verification& v = d.verification;
    if (v.done && v.sensor)
      std::printf(
          "  %-16s verified: decision %.3f, front (%5.2f, %5.2f), %d of %d visible points explained, %d seen "
          "through, %d hidden; %d of %d scene points inside it intrude\n",
          "", double(d.decision), double(v.front.x()), double(v.front.y()), v.explained, v.visible, v.violated,
          v.hidden, v.intruding, v.inside);
    else if (v.done)  // a world-frame cloud: no sensor, the model fitted to the scene's points
      std::printf(
          "  %-16s fitted (no sensor known): decision %.3f, front (%5.2f, %5.2f), %d of %d model points on "
          "the scene's; %d of %d scene points inside it intrude\n",
          "", double(d.decision), double(v.front.x()), double(v.front.y()), v.explained, v.visible, v.intruding,
          v.inside);
  }
}

void runDetect(const DetectArgs& a, const GlobalOptions& g) {
  for (const std::string& s : a.scenes) protectInput(s);
  checkOutputs({a.json}, a.force);
  const ModelLibrary lib = loadLibrary(a, g);
  auto progress = makeProgress(g);
  nlohmann::json doc;
  doc["models"] = lib.files;
  doc["scenes"] = nlohmann::json::array();
  // Every scene is processed before anything is written: a bad one stops the run with no output.
  std::vector<std::pair<std::string, DetectionResult>> results;
  for (const std::string& file : a.scenes) {
    Cloud cloud = a.input.load(file);
    const LevelResult lr = levelCloud(cloud, a.level, file, progress.get());
    DetectionResult r = detectFurniture(cloud, lib, a.detection, a.extraction, progress.get());
    doc["scenes"].push_back(nlohmann::json::parse(sceneReportJson(file, lr.summary, r, lib)));
    if (g.quiet || a.json == "-") printLevelWarnings(file, lr);
    if (!g.quiet && a.json != "-") {
      progress.reset();
      printLevelWarnings(file, lr);
      printDetections(file, r);
      if (a.explain) printExplanation(r, lib);
      progress = makeProgress(g);
    }
  }
  progress.reset();
  if (!a.json.empty()) writeJson(doc, a.json, a.force);
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(q * double(v.size() - 1) + 0.5))];
}

std::vector<std::string> sceneTruths(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir, "is not a folder of simulated scenes");
  std::vector<std::string> truths;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    if (n.size() > 5 && n.compare(n.size() - 5, 5, ".json") == 0 && n.rfind("scene_", 0) == 0)
      truths.push_back(e.path().string());
  }
  if (ec) throw InputError(dir, "cannot read the folder: " + ec.message());
  std::sort(truths.begin(), truths.end());
  if (truths.empty()) throw InputError(dir, "holds no scene ground truth (scene_*.json; see simulate scenes)");
  return truths;
}

// Recall by how much of its top each expected piece showed (top_share): where the misses are.
constexpr double kShareEdges[] = {0.0, 0.1, 0.25, 0.5, 1.0};
constexpr std::size_t kShareBins = std::size(kShareEdges) - 1;

/// What evaluate adds up over the scenes of one split.
struct SplitTally {
  EvaluationTally tally;
  std::size_t scenes = 0;
  std::size_t level_failed = 0;  ///< scenes the levelling found no floor in (nothing detected)
  std::array<std::size_t, kShareBins> share_expected{}, share_found{};
  std::vector<PoseError> pose;   ///< of the true positives
  std::vector<float> front_deg;  ///< verified true positives of the classes with a front: the front's error [deg]
  std::map<std::string, std::size_t> miss_kinds;  ///< misses by MissReason::kind
};

/// One judged detection's entry in the evaluate JSON; a true positive's pose error (and, verified,
/// its front's) is added to `t`.
nlohmann::json detectionEntry(const Detection& d, const JudgedDetection& jd, const SceneTruth& truth, SplitTally& t) {
  nlohmann::json e = {{"class", d.cls},
                      {"model", d.model_name},
                      {"score", d.score},
                      {"center", toJson(d.box.center)},
                      {"verdict", verdictName(jd.verdict)},
                      {"truth", jd.truth >= 0 ? nlohmann::json(truth.objects[std::size_t(jd.truth)].instance)
                                              : nlohmann::json(nullptr)},
                      {"truth_class", jd.truth_class}};
  if (d.verification.done)
    e["verification"] = {{"decision", d.decision},
                         {"visible", d.verification.visible},
                         {"explained", d.verification.explained},
                         {"seen_through", d.verification.violated},
                         {"hidden", d.verification.hidden},
                         {"front", toJson(Eigen::Vector3f(d.verification.front.x(), d.verification.front.y(), 0))}};
  if (jd.verdict == Verdict::TruePositive) {
    const OrientedBox& tb = truth.objects[std::size_t(jd.truth)].box;
    const PoseError pe = poseError(d.box, tb);
    t.pose.push_back(pe);
    e["pose_error"] = {{"center", pe.center},
                       {"side_long", pe.side_long},
                       {"side_short", pe.side_short},
                       {"height", pe.height},
                       {"axis_deg", pe.axis_deg}};
    // The front the verified pose gives against the piece's (sin yaw, -cos yaw): for the classes
    // whose shape has a front (a table's turned half round is the same table).
    static const std::vector<std::string> kFronted = {"chair", "couch", "bed", "chest_of_drawers"};
    if (d.verification.done && std::find(kFronted.begin(), kFronted.end(), d.cls) != kFronted.end()) {
      const Eigen::Vector2f f(std::sin(tb.yaw), -std::cos(tb.yaw));
      const float deg =
          std::acos(std::clamp(f.dot(d.verification.front.normalized()), -1.0f, 1.0f)) * float(180 / M_PI);
      t.front_deg.push_back(deg);
      e["pose_error"]["front_deg"] = deg;
    }
  }
  return e;
}

/// The scene's line (and its false detections and misses) on the terminal.
void printScene(const std::string& file, const SceneTruth& truth, const DetectionResult& r, const SceneJudgement& j,
                const std::string& level_failure, const nlohmann::json& why) {
  std::size_t tps = 0, fps = 0;
  for (const auto& jd : j.detections)
    tps += jd.verdict == Verdict::TruePositive, fps += jd.verdict == Verdict::FalsePositive;
  std::printf("  %-16s %-10s %2zu detections: %zu true, %zu false, %zu missed  %5.0f ms\n",
              fs::path(file).filename().c_str(), truth.split().c_str(), r.detections.size(), tps, fps, j.missed.size(),
              r.timings.total_ms);
  if (!level_failure.empty()) std::printf("      not levelled, nothing detected: %s\n", level_failure.c_str());
  for (std::size_t k = 0; k < r.detections.size(); ++k)
    if (j.detections[k].verdict == Verdict::FalsePositive)
      std::printf(
          "      false: %s %.3f on %s\n", r.detections[k].cls.c_str(), double(r.detections[k].score),
          j.detections[k].truth >= 0 ? truth.objects[std::size_t(j.detections[k].truth)].instance.c_str() : "nothing");
  for (std::size_t k = 0; k < j.missed.size(); ++k) {
    const TruthObject& o = truth.objects[std::size_t(j.missed[k])];
    std::printf("      missed: %s (%zu returns, %zu on its top: %.0f %% of it): %s\n", o.instance.c_str(), o.pixels,
                o.main_pixels, 100.0 * double(o.main_share), why[k]["why"].get<std::string>().c_str());
  }
}

/// One scene (`truth`, read from `truth_path`): levelled (a world-frame cloud by its own up
/// axis), detected, judged, added to `t`.
nlohmann::json evaluateScene(const DetectArgs& a, const ModelLibrary& lib, const std::vector<std::string>& classes,
                             SceneTruth truth, const std::string& truth_path, SplitTally& t, std::vector<double>& times,
                             std::size_t& not_expected, const GlobalOptions& g) {
  const std::string file = (fs::path(truth_path).parent_path() / truth.file).string();
  Cloud cloud = a.input.load(file);
  LevelParams level = a.level;
  if (truth.up == "+z" && level.up == UpPrior::Sensor) level.up = UpPrior::PosZ;
  // With --keep-going, a scene the levelling cannot bring to the floor is one the detector finds
  // nothing in: its pieces count as missed (judged in the simulator's world frame), the run goes
  // on. Without it, that scene is bad input (exit 2), as for detect.
  std::string level_failure;
  try {
    levelCloud(cloud, level, file, nullptr);
  } catch (const InputError& e) {
    if (!a.keep_going) throw;
    level_failure = e.what();
    if (truth.up.empty()) applyViewpoint(cloud);
  }
  DetectionResult r;
  if (level_failure.empty()) r = detectFurniture(cloud, lib, a.detection, a.extraction, nullptr);
  markExpected(truth, cloud, a.evaluation);
  const SceneJudgement j = judgeDetections(r.detections, truth, classes, a.evaluation);
  t.tally.add(j, r.detections, truth);
  ++t.scenes;
  times.push_back(r.timings.total_ms);
  auto missed = [&](std::size_t k) { return std::find(j.missed.begin(), j.missed.end(), int(k)) != j.missed.end(); };
  for (std::size_t k = 0; k < truth.objects.size(); ++k) {
    const TruthObject& o = truth.objects[k];
    if (!o.expected || std::find(classes.begin(), classes.end(), o.cls) == classes.end()) continue;
    std::size_t b = 0;
    while (b + 1 < kShareBins && double(o.main_share) >= kShareEdges[b + 1]) ++b;
    ++t.share_expected[b];
    t.share_found[b] += !missed(k);
  }
  nlohmann::json dets = nlohmann::json::array();
  for (std::size_t k = 0; k < r.detections.size(); ++k)
    dets.push_back(detectionEntry(r.detections[k], j.detections[k], truth, t));
  nlohmann::json miss = nlohmann::json::array(), pieces = nlohmann::json::array(), why = nlohmann::json::array();
  for (int m : j.missed) {
    const TruthObject& o = truth.objects[std::size_t(m)];
    miss.push_back(o.cls + " (" + o.instance + ")");
    const MissReason w = level_failure.empty() ? whyMissed(r, lib, o, a.evaluation, a.detection)
                                               : MissReason{"not_levelled", "the scene was not levelled"};
    why.push_back({{"piece", o.cls + " (" + o.instance + ")"}, {"kind", w.kind}, {"why", w.text}});
    ++t.miss_kinds[w.kind];
  }
  for (std::size_t k = 0; k < truth.objects.size(); ++k) {
    const TruthObject& o = truth.objects[k];
    if (o.kind != "furniture") continue;
    not_expected += !o.expected;
    // "id" names the piece when two share an instance name (two parametric couches).
    pieces.push_back({{"id", o.id},
                      {"instance", o.instance},
                      {"class", o.cls},
                      {"split", o.split},
                      {"expected", o.expected},
                      {"missed", missed(k)},
                      {"returns", o.pixels},
                      {"top_returns", o.main_pixels},
                      {"top_share", o.main_share}});
  }
  if (!g.quiet && a.json != "-") printScene(file, truth, r, j, level_failure, why);
  nlohmann::json out = {{"file", file},       {"split", truth.split()}, {"time_ms", r.timings.total_ms},
                        {"detections", dets}, {"missed", miss},         {"why_missed", why},
                        {"furniture", pieces}};
  if (!level_failure.empty()) out["level_failed"] = level_failure;
  t.level_failed += !level_failure.empty();
  return out;
}

/// The verified true positives' front errors (chairs, couches, beds, chests): median and the share
/// within 20 degrees.
nlohmann::json frontJson(const std::vector<float>& deg) {
  if (deg.empty()) return "not given: the detections were not verified (--verify true gives the front)";
  std::vector<double> v(deg.begin(), deg.end());
  const double within =
      double(std::count_if(v.begin(), v.end(), [](double d) { return d <= 20.0; })) / double(v.size());
  return {{"verified", v.size()}, {"median_deg", percentile(v, 0.5)}, {"within_20_deg", within}};
}

nlohmann::json countsJson(const ClassCounts& k) {
  return {{"tp", k.tp},           {"fp", k.fp},  {"fn", k.fn}, {"precision", k.precision()},
          {"recall", k.recall()}, {"f1", k.f1()}};
}

/// Medians of the true positives' pose errors; the front's error where the detections were verified.
nlohmann::json poseJson(const std::vector<PoseError>& pose, const std::vector<float>& front_deg) {
  auto med = [&](float PoseError::*f) {
    std::vector<double> v;
    for (const PoseError& e : pose) v.push_back(double(e.*f));
    return v.empty() ? nlohmann::json(nullptr) : nlohmann::json(percentile(v, 0.5));
  };
  return {{"true_positives", pose.size()},
          {"center_m", med(&PoseError::center)},
          {"side_long_m", med(&PoseError::side_long)},
          {"side_short_m", med(&PoseError::side_short)},
          {"height_m", med(&PoseError::height)},
          {"axis_deg", med(&PoseError::axis_deg)},
          {"front", frontJson(front_deg)}};
}

nlohmann::json splitJson(const SplitTally& t) {
  nlohmann::json cls = nlohmann::json::object();
  for (const auto& [c, k] : t.tally.per_class) cls[c] = countsJson(k);
  nlohmann::json by_share = nlohmann::json::array();
  for (std::size_t b = 0; b < kShareBins; ++b)
    by_share.push_back(
        {{"from", kShareEdges[b]},
         {"to", kShareEdges[b + 1]},
         {"expected", t.share_expected[b]},
         {"found", t.share_found[b]},
         {"recall", t.share_expected[b] ? double(t.share_found[b]) / double(t.share_expected[b]) : 0.0}});
  return {{"scenes", t.scenes},
          {"level_failed", t.level_failed},
          {"classes", cls},
          {"overall", countsJson(t.tally.overall)},
          {"confusion", t.tally.confusion},
          {"recall_by_top_share", by_share},
          {"pose_error_median", poseJson(t.pose, t.front_deg)},
          {"misses_by_kind", t.miss_kinds}};
}

/// Per class: precision, recall, F1 of each split that has scenes, and tune F1 - validation F1.
void printSplitTable(const std::map<std::string, SplitTally>& splits, const std::vector<std::string>& classes) {
  std::printf("\n  %-18s", "class");
  for (const auto& [name, t] : splits)
    std::printf(" | %-10.10s %4s %4s %4s %6s %6s %6s", name.c_str(), "TP", "FP", "FN", "P", "R", "F1");
  const bool both = splits.size() == 2;
  if (both) std::printf(" | gap F1");
  std::printf("\n");
  auto row = [&](const std::string& label, auto get) {
    std::printf("  %-18s", label.c_str());
    std::vector<double> f1;
    for (const auto& [name, t] : splits) {
      const ClassCounts k = get(t);
      f1.push_back(k.f1());
      std::printf(" | %-10s %4zu %4zu %4zu %6.3f %6.3f %6.3f", "", k.tp, k.fp, k.fn, k.precision(), k.recall(), k.f1());
    }
    if (both) std::printf(" | %+6.3f%s", f1[0] - f1[1], std::abs(f1[0] - f1[1]) > 0.03 ? " overfits" : "");
    std::printf("\n");
  };
  for (const std::string& c : classes)
    row(c, [&](const SplitTally& t) {
      const auto it = t.tally.per_class.find(c);
      return it == t.tally.per_class.end() ? ClassCounts{} : it->second;
    });
  row("overall", [](const SplitTally& t) { return t.tally.overall; });
  std::printf("  (P = precision, R = recall; gap = tune F1 - validation F1, over 0.03: the change overfits)\n");
}

void printSplitDetails(const std::string& name, const SplitTally& t, const std::vector<std::string>& classes) {
  std::printf(
      "\n%s: %zu scenes (%zu not levelled: no floor found). Recall by how much of its top an expected piece showed:",
      name.c_str(), t.scenes, t.level_failed);
  for (std::size_t b = 0; b < kShareBins; ++b)
    std::printf("%s %.0f-%.0f %%: %zu of %zu", b ? "," : "", 100 * kShareEdges[b], 100 * kShareEdges[b + 1],
                t.share_found[b], t.share_expected[b]);
  const nlohmann::json pose = poseJson(t.pose, t.front_deg);
  if (!t.pose.empty())
    std::printf(
        "\n  true positives' pose error (median): centre %.3f m, sides %.3f / %.3f m, height %.3f m, long axis %.1f "
        "deg",
        pose["center_m"].get<double>(), pose["side_long_m"].get<double>(), pose["side_short_m"].get<double>(),
        pose["height_m"].get<double>(), pose["axis_deg"].get<double>());
  if (!t.front_deg.empty())
    std::printf("; front %.1f deg, %.0f %% within 20 deg", pose["front"]["median_deg"].get<double>(),
                100 * pose["front"]["within_20_deg"].get<double>());
  else if (!t.pose.empty())
    std::printf("; front: not given (not verified)");
  std::vector<std::string> cols = classes;
  cols.push_back("missed");
  if (!t.miss_kinds.empty()) {
    std::printf("\n  misses by the furthest stage reached:");
    const char* sep = " ";
    for (const auto& [kind, n] : t.miss_kinds) std::printf("%s%s %zu", sep, kind.c_str(), n), sep = ", ";
  }
  std::printf("\n  Confusion (rows: what a detection hit, or the class missed; columns: detected class)\n    %-18s",
              "");
  for (const auto& c : cols) std::printf(" %8.8s", c.c_str());
  std::printf("\n");
  for (const auto& [row, m] : t.tally.confusion) {
    std::printf("    %-18.18s", row.c_str());
    for (const auto& c : cols) {
      const auto it = m.find(c);
      std::printf(" %8zu", it == m.end() ? std::size_t(0) : it->second);
    }
    std::printf("\n");
  }
}

void runEvaluate(const DetectArgs& a, const GlobalOptions& g) {
  const std::vector<std::string> truths = sceneTruths(a.scenes_dir);
  for (const std::string& t : truths) protectInput(t);  // the report never replaces a ground truth
  checkOutputs({a.json}, a.force);
  const ModelLibrary lib = loadLibrary(a, g);
  std::vector<std::string> classes;
  for (const auto& m : lib.models)
    if (std::find(classes.begin(), classes.end(), m.cls) == classes.end()) classes.push_back(m.cls);
  std::map<std::string, SplitTally> splits;  // "tune" sorts before "validation"
  std::vector<double> times;
  nlohmann::json per_scene = nlohmann::json::array();
  std::size_t not_expected = 0;
  for (const std::string& tp : truths) {
    SceneTruth truth = readSceneTruth(tp);
    SplitTally& t = splits[truth.split()];
    if (t.scenes == 0)
      for (const auto& c : classes) t.tally.per_class[c];
    per_scene.push_back(evaluateScene(a, lib, classes, std::move(truth), tp, t, times, not_expected, g));
  }
  // The whole set, as evaluate has always reported it.
  SplitTally all;
  for (const auto& c : classes) all.tally.per_class[c];
  for (const auto& [name, t] : splits) {
    all.scenes += t.scenes;
    all.level_failed += t.level_failed;
    for (const auto& [c, k] : t.tally.per_class) {
      ClassCounts& x = all.tally.per_class[c];
      x.tp += k.tp, x.fp += k.fp, x.fn += k.fn;
    }
    all.tally.overall.tp += t.tally.overall.tp, all.tally.overall.fp += t.tally.overall.fp,
        all.tally.overall.fn += t.tally.overall.fn;
    for (const auto& [row, m] : t.tally.confusion)
      for (const auto& [col, n] : m) all.tally.confusion[row][col] += n;
    for (std::size_t b = 0; b < kShareBins; ++b)
      all.share_expected[b] += t.share_expected[b], all.share_found[b] += t.share_found[b];
    all.pose.insert(all.pose.end(), t.pose.begin(), t.pose.end());
    all.front_deg.insert(all.front_deg.end(), t.front_deg.begin(), t.front_deg.end());
    for (const auto& [kind, n] : t.miss_kinds) all.miss_kinds[kind] += n;
  }
  nlohmann::json doc = splitJson(all);
  doc["scenes_dir"] = a.scenes_dir;
  doc["scenes"] = per_scene;
  doc["splits"] = nlohmann::json::object();
  for (const auto& [name, t] : splits) doc["splits"][name] = splitJson(t);
  if (splits.size() == 2) {
    nlohmann::json gap = nlohmann::json::object();
    for (const auto& c : classes)
      gap[c] = splits["tune"].tally.per_class[c].f1() - splits["validation"].tally.per_class[c].f1();
    gap["overall"] = splits["tune"].tally.overall.f1() - splits["validation"].tally.overall.f1();
    doc["f1_gap"] = gap;
  }
  doc["time_ms"] = {{"median", percentile(times, 0.5)}, {"p95", percentile(times, 0.95)}};
  doc["not_expected"] = not_expected;
  if (!a.json.empty()) writeJson(doc, a.json, a.force);
  if (g.quiet || a.json == "-") return;
  std::printf("\n%zu scenes, %zu pieces too little visible to count\n", truths.size(), not_expected);
  printSplitTable(splits, classes);
  for (const auto& [name, t] : splits) printSplitDetails(name, t, classes);
  std::printf("\ntime per scene: median %.0f ms, p95 %.0f ms\n", percentile(times, 0.5), percentile(times, 0.95));
}

}  // namespace

void addDetectCommands(CLI::App& app, const GlobalOptions& g) {
  {
    auto a = std::make_shared<DetectArgs>();
    CLI::App* c = app.add_subcommand("detect", "Detect furniture in scenes against a library of models");
    c->add_option("SCENES", a->scenes, "scenes (PCD, PLY, depth PNG); levelled automatically")->required();
    c->add_option("--json", a->json, "write the detections and every similarity as JSON (- = stdout)");
    c->add_flag("--explain", a->explain, "print the similarity tables (thesis Tables 6.1 and 6.2) per scene");
    addCommon(c, *a);
    c->callback([a, &g] { runDetect(*a, g); });
  }
  {
    auto a = std::make_shared<DetectArgs>();
    CLI::App* c = app.add_subcommand("evaluate",
                                     "Detection on simulated scenes against their ground truth: precision, recall, F1");
    c->add_option("SCENES_DIR", a->scenes_dir, "folder made by 'simulate scenes' (scene_*.pcd + scene_*.json)")
        ->required();
    c->add_option("--json", a->json, "write the per-scene verdicts and the totals as JSON (- = stdout)");
    c->add_flag("--keep-going", a->keep_going,
                "a scene whose floor cannot be found counts as one where nothing is detected (else: exit 2)");
    addCommon(c, *a);
    addParamOptions(c, EvaluationParams::describe(), &a->evaluation, "Evaluation");
    c->callback([a, &g] { runEvaluate(*a, g); });
  }
}

}  // namespace fg::cli
