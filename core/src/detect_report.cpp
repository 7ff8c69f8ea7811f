// The JSON report of one scene's detection (furnigraph/detect.h sceneReportJson): what
// `furnigraph-cli detect --json` writes per scene and the inspector exports.
#include <nlohmann/json.hpp>

#include "furnigraph/detect.h"

namespace fg {
namespace {

using json = nlohmann::json;

json vec3(const Eigen::Vector3f& v) {
  return json::array({v.x(), v.y(), v.z()});
}

json similarityJson(const ComponentSimilarity& s) {
  json terms = json::object();
  const char* names[3] = {"height", "height_std", "area"};
  for (int i = 0; i < 3; ++i) {
    const auto& t = s.terms[std::size_t(i)];
    terms[names[i]] = {{"model", t.model}, {"scene", t.scene}, {"eps", t.eps}, {"d", t.d}, {"weight", t.weight}};
  }
  return {{"s", s.s}, {"terms", terms}};
}

json matchesJson(const std::vector<NodeMatch>& nodes, const FurnitureGraph& model) {
  json out = json::array();
  for (const NodeMatch& m : nodes) {
    const Node* n = model.node(m.node);
    out.push_back({{"node", m.node},
                   {"label", n ? n->label : std::string()},
                   {"type", n ? componentTypeName(n->type) : "?"},
                   {"component", m.component >= 0 ? json(m.component) : json(nullptr)},
                   {"weight", m.weight},
                   {"similarity", m.similarity.s}});
  }
  return out;
}

json verificationJson(const Verification& v) {
  if (!v.done) return nullptr;
  return {{"sensor", v.sensor},
          {"yaw", v.pose.yaw},
          {"shift", {v.pose.t.x(), v.pose.t.y(), v.pose.dz}},
          {"front", {v.front.x(), v.front.y()}},
          {"visible", v.visible},
          {"explained", v.explained},
          {"seen_through", v.violated},
          {"hidden", v.hidden},
          {"no_return", v.unknown},
          {"explained_share", v.explainedShare()},
          {"seen_through_share", v.violatedShare()},
          {"seen_through_share_main", v.violatedShareMain()},
          {"seen_through_share_parts", v.violatedShareParts()},
          {"inside", v.inside},
          {"intruding", v.intruding},
          {"intruding_share", v.intrudingShare()},
          {"hypotheses", v.hypotheses}};
}

json detectionJson(const Detection& d, const ModelLibrary& lib) {
  return {{"class", d.cls},
          {"model", d.model_name},
          {"score", d.score},
          {"decision", d.decision},
          {"verification", verificationJson(d.verification)},
          {"center", vec3(d.box.center)},
          {"size", vec3(d.box.size)},
          {"yaw", d.box.yaw},
          {"front",
           d.verification.done ? json::array({d.verification.front.x(), d.verification.front.y()}) : json(nullptr)},
          {"subgraph", d.subgraph},
          {"main_component", d.components.empty() ? -1 : d.components.front()},
          {"components", d.components},
          {"assignment", matchesJson(d.assignment, lib.models[std::size_t(d.model)].graph)}};
}

/// Everything one scene's detection computed, as JSON: components, Table 6.1 and 6.2 content, detections.
}  // namespace

std::string sceneReportJson(const std::string& file, const std::string& level, const DetectionResult& r,
                            const ModelLibrary& lib) {
  json j;
  j["file"] = file;
  j["level"] = level;
  j["time_ms"] = r.timings.total_ms;
  j["timings_ms"] = {{"extract", r.timings.extract_ms},
                     {"graphs", r.timings.graphs_ms},
                     {"match", r.timings.match_ms},
                     {"verify", r.timings.verify_ms}};
  j["components"] = json::array();
  for (std::size_t c = 0; c < r.components.size(); ++c) {
    const Component& k = r.components[c];
    j["components"].push_back(
        {{"id", int(c)},
         {"type", componentTypeName(k.type)},
         {"points", k.indices.size()},
         {"height", k.height},
         {"height_std", k.height_std},
         {"area", k.area},
         {"center", vec3(k.center)},
         {"box", {{"center", vec3(k.box.center)}, {"size", vec3(k.box.size)}, {"yaw", k.box.yaw}}},
         {"wall", bool(r.wall[c])},
         {"extracted", r.merged_from[c]}});
  }
  j["graphs"] = json::array();
  for (std::size_t gi = 0; gi < r.graphs.size(); ++gi) {
    json models = json::array();
    for (const ModelComparison& mc : r.comparisons[gi]) {
      const FurnitureModelFile& m = lib.models[std::size_t(mc.model)];
      json e = {{"model", m.name},
                {"class", m.cls},
                {"main_similarity", similarityJson(mc.main)},
                {"candidate", mc.candidate},
                {"score", mc.score},
                {"rejection", mc.rejection},
                {"decision", mc.decision},
                {"verification", verificationJson(mc.verification)}};
      json subs = json::array();
      for (const SubgraphScore& s : mc.subgraphs)
        subs.push_back({{"name", s.name},
                        {"score", s.score},
                        {"rejection", s.rejection},
                        {"nodes", matchesJson(s.nodes, m.graph)},
                        {"unmatched", s.unmatched}});
      e["subgraphs"] = subs;
      e["best_subgraph"] = mc.best >= 0 ? json(mc.subgraphs[std::size_t(mc.best)].name) : json(nullptr);
      models.push_back(e);
    }
    const SceneGraph& g = r.graphs[gi];
    j["graphs"].push_back({{"main", g.main},
                           {"components", g.components},
                           {"resting", g.resting},
                           {"occluders", g.occluders},
                           {"occluder_parts", g.occluder_parts},
                           {"own_parts", g.own_parts},
                           {"inner_faces", g.inner_faces},
                           {"secondary_to", g.secondary_to >= 0 ? json(g.secondary_to) : json()},
                           {"free_outline", g.free_outline >= 0 ? json(g.free_outline) : json()},
                           {"border_px", g.border_px >= 0 ? json(g.border_px) : json()},
                           {"models", models}});
  }
  j["detections"] = json::array();
  for (const Detection& d : r.detections) j["detections"].push_back(detectionJson(d, lib));
  j["suppressed"] = json::array();
  for (const Detection& d : r.suppressed) j["suppressed"].push_back(detectionJson(d, lib));
  return j.dump();
}

}  // namespace fg
