// Detection (thesis chapter 6; METHOD.md "Detection"; docs/DETECTION.md).
#include "furnigraph/detect.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <system_error>
#include <unordered_map>

#include <opencv2/imgproc.hpp>

#include "furnigraph/error.h"
#include "furnigraph/io.h"

namespace fs = std::filesystem;

namespace fg {

std::vector<ParamSpec> DetectionParams::describe() {
  ParamTable<DetectionParams> t;
  t.real("candidate-threshold", &DetectionParams::candidate_threshold, "", 0, 1,
         "a scene H component whose similarity to a model's main node reaches this is a candidate (Table 6.1)")
      .real("detection-threshold", &DetectionParams::detection_threshold, "", 0, 1,
            "graph similarity (eq. 5.11) a detection needs")
      .real("scene-adjacency", &DetectionParams::adjacency_distance, "m", 0.001, 1,
            "scene components this close join a scene graph, and H fragments this close (within merge-height) merge")
      .real("wall-height", &DetectionParams::wall_height, "m", 0.1, 10,
            "V components reaching this high and at least wall-length long are walls (in no scene graph)")
      .real("wall-length", &DetectionParams::wall_length, "m", 0.1, 50, "see wall-height")
      .real("min-area-share", &DetectionParams::min_area_share, "", 0, 10,
            "the matched scene components' area must be at least this share of the subgraph's area")
      .real("occluder-reach", &DetectionParams::occluder_reach, "m", 0, 5,
            "a component hiding the main H's edge, within this floor distance of it, joins its graph as optional (0: "
            "none)")
      .real("occluder-share", &DetectionParams::occluder_share, "", 0, 1,
            "... if it hides at least this share of the outline")
      .boolean(
          "occluder-parts", &DetectionParams::occluder_parts,
          "an H smaller than the main H and rising above it (rise-height - 5 cm: a couch's arm top in front of its "
          "seat) may be an occluder too, and the components adjacent to such an H occluder (the arm's side, the "
          "backrest's top) join the graph as optional parts")
      .real("leg-foot", &DetectionParams::leg_foot, "m", 0, 2,
            "a leg whose foot is higher above the floor rules no subgraph out (0: every leg does)")
      .real("no-match-share", &DetectionParams::no_match_share, "", 0, 1,
            "a scene component of a type the subgraph has no node of rules the subgraph out (Table 6.2) if it holds "
            "at least this share of the scene graph's area; a smaller one (a 139-point sliver of a chest's edge taken "
            "for a leg) only counts against it, unmatched")
      .real("no-match-share-h", &DetectionParams::no_match_share_h, "", 0, 1,
            "the same for a horizontal plane, which is never a sliver of noise (min-plane-area, min-plane-width): "
            "a couch's arm top rules the beds out")
      .real("main-fit", &DetectionParams::main_fit, "", 0, 10,
            "occlusion only shrinks a plane: a scene H whose floor extents exceed this times the model main node's "
            "(+ 5 cm) rules the model out (0: off)")
      .real("part-fit", &DetectionParams::part_fit, "", 0, 10,
            "the same for every other part: one that exceeds a node's floor length or height so (+ 5 cm) is no match "
            "for it (0: off)")
      .real("rise-height", &DetectionParams::rise_height, "m", 0, 2,
            "a part whose top is this far above the main plane rises above it (a backrest, a headboard); a scene "
            "component matches a node only if both rise or neither does, within 5 cm (0: off)")
      .boolean("rise-rules-out", &DetectionParams::rise_rules_out,
               "a scene part that rises above the main plane (rise-height + 5 cm) rules out a subgraph none of whose "
               "nodes rises, as a part of a type it lacks does")
      .boolean("rise-required", &DetectionParams::rise_required,
               "a subgraph with a node that rises above the main plane is ruled out where nothing of the scene graph "
               "rises (rise-height - 5 cm) and its H is in view whole: seen whole (whole-edge) and clear of the "
               "image's border (a stool is no chair)")
      .real("inner-face", &DetectionParams::inner_face, "m", 0, 5,
            "a V adjacent to a scene H, below it (not rising), whose face the sensor sees looks at the H's centre "
            "from at least this far (an inner face: a desk's side panel seen through its knee space) rules out a "
            "subgraph with no V node below its main node facing its centre so; a box's sides are seen from outside "
            "(0: off; an organized scene only)")
      .real("post-rise", &DetectionParams::post_rise, "m", 0, 2,
            "a leg standing on the scene H (its foot within 8 cm of the H's height) and rising at least this far "
            "above it is a post (a crib's bars, an open backrest's); two or more rule out a subgraph with no leg node "
            "rising above its main node (0: off)")
      .real("whole-edge", &DetectionParams::whole_edge, "", 0, 1,
            "a scene H whose floor outline is at least this share (of its length) its own edge in the sensor's image "
            "(nothing nearer the sensor beside it but the faces hanging from it) is seen whole")
      .real("whole-fit", &DetectionParams::whole_fit, "", 0, 1,
            "a scene H seen whole (whole-edge) whose longer or shorter floor extent is less than this times the "
            "model main node's is another piece: it rules the model out (0: off)")
      .real("merge-height", &DetectionParams::merge_height, "m", 0, 0.5,
            "adjacent H components this close in height are one surface split by occlusion")
      .real("rest-inside", &DetectionParams::rest_inside, "", 0, 1,
            "a component adjacent to a scene graph's H, standing on it (an H above it by merge-height, a V or leg "
            "whose foot is at its height or above) with at least this share of its points inside the outline "
            "(convex hull) of the H's points, rest-margin in from its edge, lies on it (a book on a table): it joins "
            "no comparison of that graph (0: off)")
      .real("rest-margin", &DetectionParams::rest_margin, "m", 0, 1,
            "see rest-inside: a part standing at the plane's edge (a backrest, an arm) is no thing lying on it")
      .real("rest-layer", &DetectionParams::rest_layer, "m", 0, 0.5,
            "an adjacent H smaller than a scene graph's H and at most this far above it lies on it wherever it is, "
            "inside its outline or beyond its edge (a pillow at a bed's head, a folded blanket; an arm's top is "
            "higher): it joins no comparison of that graph (0: off)")
      .real("suppress-overlap", &DetectionParams::suppress_overlap, "", 0, 1,
            "a detection whose floor box overlaps a better one's by this share (IoU) is a duplicate")
      .real("zero-guard", &DetectionParams::zero_guard, "", 1e-9, 1, "model features below this divide by it (eq. 5.3)")
      .boolean("verify", &DetectionParams::verify,
               "pose each model a scene graph matches, verify it against the sensor (what the sensor sees through "
               "where the posed model says there is something) and decide on both (docs/DETECTION.md "
               "\"Verification\"); needs the models' clouds and the scene's sensor position")
      .real("verify-weight", &DetectionParams::verify_weight, "", 0, 10,
            "with verify: the decision score is the graph score less this times the seen-through share of the posed "
            "model's main node beyond verify-allowance, ...")
      .real("verify-parts-weight", &DetectionParams::verify_parts_weight, "", 0, 10,
            "... less this times the seen-through share of its other points (its parts, which vary more between "
            "pieces of a class) beyond verify-allowance")
      .real("verify-allowance", &DetectionParams::verify_allowance, "", 0, 1,
            "the share of a posed model's points with evidence that may be seen through at no cost")
      .real("verify-intrusion-weight", &DetectionParams::verify_intrusion_weight, "", 0, 10,
            "with verify: the decision score also drops by this times the share of the scene graph's points inside "
            "the posed model's volume that no model surface explains (something solid where the model is open) "
            "beyond verify-intrusion-allowance")
      .real("verify-intrusion-allowance", &DetectionParams::verify_intrusion_allowance, "", 0, 1,
            "the share of the scene points inside a posed model that may be no part of it at no cost (things under "
            "or inside a piece, pose error)")
      .boolean("verify-without-sensor", &DetectionParams::verify_without_sensor,
               "with verify, a cloud whose sensor is unknown (a world frame): pose each model by fitting it to the "
               "scene's points and count what intrudes into it (no ray, so nothing is seen through); false: such a "
               "cloud's models keep their graph score less the rules' costs")
      .real(
          "cost-no-match", &DetectionParams::cost_no_match, "", 0, 1,
          "with verify: the cost of a scene component of a type the subgraph has no node of (1: it rules the subgraph "
          "out, Table 6.2)")
      .real("cost-rise-rules-out", &DetectionParams::cost_rise_rules_out, "", 0, 1,
            "with verify: the cost of a scene part rising above the plane where no node does (1: a veto)")
      .real("cost-inner-face", &DetectionParams::cost_inner_face, "", 0, 1,
            "with verify: the cost of an inner face no node has (1: a veto)")
      .real("cost-posts", &DetectionParams::cost_posts, "", 0, 1,
            "with verify: the cost of posts on the plane where no leg rises (1: a veto)")
      .real("cost-rise-required", &DetectionParams::cost_rise_required, "", 0, 1,
            "with verify: the cost of a rising node where nothing of a plane in view whole rises (1: a veto)")
      .real("cost-main-fit", &DetectionParams::cost_main_fit, "", 0, 1,
            "with verify: the cost of a scene plane larger than the main node (main-fit; 1: a veto)")
      .real("cost-whole-fit", &DetectionParams::cost_whole_fit, "", 0, 1,
            "with verify: the cost of a plane seen whole and smaller than the main node (whole-fit; 1: a veto)")
      .real("cost-area-share", &DetectionParams::cost_area_share, "", 0, 1,
            "with verify: the cost of showing less than min-area-share of the subgraph's area (1: a veto)")
      .real("unmatched-weight", &DetectionParams::unmatched_weight, "", 0, 10,
            "with verify: the decision score drops by this times the share of the graph's area in components no node "
            "took that lie inside the posed model (outside it they are another object's and cost nothing)");
  return t.specs();
}

namespace {

/// The shape of model `m` from its merged cloud, or a problem: a library still detects without it.
void loadShape(ModelLibrary& lib, std::size_t m) {
  const FurnitureModelFile& model = lib.models[m];
  if (model.cloud.empty()) {
    lib.warnings.push_back({lib.files[m], lib.files[m] + ": names no merged cloud: it is not verified"});
    return;
  }
  const std::string path = (fs::path(lib.files[m]).parent_path() / model.cloud).string();
  try {
    lib.shapes[m] = makeModelShape(loadPcd(path), model.graph);
  } catch (const InputError& e) {
    lib.warnings.push_back({path, std::string(e.what()) + " (the model is not verified)"});
  }
}

}  // namespace

const char* ruleName(int bit) {
  static const char* const kNames[kRuleCount] = {"no-match",      "rise-rules-out", "inner-face", "posts",
                                                 "rise-required", "main-fit",       "whole-fit",  "area-share"};
  return bit >= 0 && bit < kRuleCount ? kNames[bit] : "?";
}

float DetectionParams::ruleCost(unsigned rules) const {
  const float costs[kRuleCount] = {cost_no_match,      cost_rise_rules_out, cost_inner_face, cost_posts,
                                   cost_rise_required, cost_main_fit,       cost_whole_fit,  cost_area_share};
  float sum = 0.0f;
  for (int b = 0; b < kRuleCount; ++b)
    if (rules & (1u << b)) sum += costs[b];
  return sum;
}

ModelLibrary loadModelLibrary(const std::string& dir, bool shapes) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw InputError(dir, "no such folder");
  if (!fs::is_directory(dir, ec)) throw InputError(dir, "is not a folder (a model library is a folder of *.fgm.json)");
  std::vector<std::string> paths;
  fs::directory_iterator it(dir, ec), end;
  if (ec) throw InputError(dir, "cannot read the folder: " + ec.message());
  for (; it != end; it.increment(ec)) {
    if (ec) throw InputError(dir, "cannot read the folder: " + ec.message());
    const std::string name = it->path().filename().string();
    if (name.size() > 9 && name.compare(name.size() - 9, 9, ".fgm.json") == 0) paths.push_back(it->path().string());
  }
  std::sort(paths.begin(), paths.end());
  ModelLibrary lib;
  for (const std::string& p : paths) {
    try {
      lib.models.push_back(readModel(p));
      lib.files.push_back(p);
    } catch (const InputError& e) {
      lib.problems.push_back({p, e.what()});
    }
  }
  if (paths.empty()) throw InputError(dir, "holds no model files (*.fgm.json)");
  if (lib.models.empty())
    throw InputError(dir, "no model file loads (" + std::to_string(lib.problems.size()) +
                              " broken; first: " + lib.problems.front().message + ")");
  lib.shapes.assign(lib.models.size(), {});
  if (shapes) loadModelShapes(lib);
  return lib;
}

void loadModelShapes(ModelLibrary& lib) {
  lib.shapes.resize(lib.models.size());
  lib.warnings.clear();  // they are the shapes' only: the ones still missing are listed again
  for (std::size_t m = 0; m < lib.models.size() && m < lib.files.size(); ++m)
    if (lib.shapes[m].empty()) loadShape(lib, m);
}

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

Features featuresOf(const Component& c) {
  return {c.height, c.height_std, c.area};
}

float topOf(const OrientedBox& b) {
  return b.center.z() + 0.5f * b.size.z();
}
float bottomOf(const OrientedBox& b) {
  return b.center.z() - 0.5f * b.size.z();
}

/// The floor extents of a box, longer first.
std::pair<float, float> floorExtents(const OrientedBox& b) {
  return {std::max(b.size.x(), b.size.y()), std::min(b.size.x(), b.size.y())};
}

/// Slack of the rise test on the scene's side [m]: a scene part whose top is within this of
/// rise_height above its main plane may match a node that rises and one that does not.
constexpr float kRiseSlack = 0.05f;
/// Absolute slack of the main-fit test [m] (noise at a plane's edges).
constexpr float kFitSlack = 0.05f;
/// The main-fit test: a scene plane's floor box whose longer or shorter extent exceeds `fit`
/// times the model main node's (+ kFitSlack) is larger than that node.
bool largerThanMain(const OrientedBox& scene, const OrientedBox& main, float fit) {
  const auto [sl, sw] = floorExtents(scene);
  const auto [ml, mw] = floorExtents(main);
  return sl > fit * ml + kFitSlack || sw > fit * mw + kFitSlack;
}

const char* typePhrase(ComponentType t) {
  switch (t) {
    case ComponentType::Horizontal: return "horizontal plane";
    case ComponentType::Vertical: return "vertical plane";
    case ComponentType::Leg: return "leg";
  }
  return "?";
}

/// The floor rectangle (cv::RotatedRect, world x/y as the image's x/y) of a box.
cv::RotatedRect floorRect(const OrientedBox& b) {
  return cv::RotatedRect(cv::Point2f(b.center.x(), b.center.y()), cv::Size2f(b.size.x(), b.size.y()),
                         b.yaw * float(180.0 / M_PI));
}

float floorIoU(const OrientedBox& a, const OrientedBox& b) {
  const cv::RotatedRect ra = floorRect(a), rb = floorRect(b);
  std::vector<cv::Point2f> poly;
  const int kind = cv::rotatedRectangleIntersection(ra, rb, poly);
  if (kind == cv::INTERSECT_NONE || poly.size() < 3) return 0.0f;
  std::vector<cv::Point2f> hull;
  cv::convexHull(poly, hull);
  const double inter = cv::contourArea(hull);
  const double uni = double(ra.size.area()) + double(rb.size.area()) - inter;
  return uni > 0 ? float(inter / uni) : 0.0f;
}

/// The oriented box of the given components: the minimum-area floor rectangle around the corners
/// of their own boxes (robust 1st-99th percentile extents, computeFeatures), and z from the lowest
/// to the highest of them. A few points, not all of theirs: a detection's box costs microseconds.
OrientedBox boxOf(const std::vector<Component>& comps, const std::vector<int>& which) {
  std::vector<cv::Point2f> xy;
  float zlo = std::numeric_limits<float>::max(), zhi = -zlo;
  for (int c : which) {
    const OrientedBox& b = comps[std::size_t(c)].box;
    const float cy = std::cos(b.yaw), sy = std::sin(b.yaw);
    for (float u : {-0.5f, 0.5f})
      for (float v : {-0.5f, 0.5f}) {
        const float lx = u * b.size.x(), ly = v * b.size.y();
        xy.emplace_back(b.center.x() + cy * lx - sy * ly, b.center.y() + sy * lx + cy * ly);
      }
    zlo = std::min(zlo, b.center.z() - 0.5f * b.size.z());
    zhi = std::max(zhi, b.center.z() + 0.5f * b.size.z());
  }
  OrientedBox b;
  if (xy.empty()) return b;
  const cv::RotatedRect r = cv::minAreaRect(xy);
  float yaw = r.angle * float(M_PI / 180.0);
  // One of the two equivalent descriptions: yaw in (-90, 90] degrees.
  while (yaw > float(M_PI / 2)) yaw -= float(M_PI);
  while (yaw <= -float(M_PI / 2)) yaw += float(M_PI);
  b.center = Eigen::Vector3f(r.center.x, r.center.y, 0.5f * (zlo + zhi));
  b.size = Eigen::Vector3f(r.size.width, r.size.height, zhi - zlo);
  b.yaw = yaw;
  return b;
}

/// Records that rule `rule` rules the subgraph out; the first rule's text is its rejection.
void reject(SubgraphScore& ss, unsigned rule, std::string text) {
  ss.rules |= rule;
  if (ss.rejection.empty()) ss.rejection = std::move(text);
}

/// `b` in the piece's frame: its yaw such that the front faces (sin yaw, -cos yaw), its size
/// [width, depth, height] with the depth the side along the front.
OrientedBox facing(OrientedBox b, const Eigen::Vector2f& front) {
  const Eigen::Vector2f ax(std::cos(b.yaw), std::sin(b.yaw));
  if (std::abs(front.dot(ax)) > std::abs(front.dot(Eigen::Vector2f(-ax.y(), ax.x()))))
    std::swap(b.size.x(), b.size.y());  // the box's x side runs along the front: it is the depth
  b.yaw = std::atan2(front.x(), -front.y());
  return b;
}

}  // namespace

namespace {

/// One scene graph against one model (compareWithModel): the inputs and what every subgraph's
/// score shares; one function per rule of docs/DETECTION.md.
class Comparison {
 public:
  Comparison(const std::vector<Component>& comps, const SceneGraph& graph, const FurnitureGraph& model,
             const DetectionParams& p, const Node& main)
      : comps_(comps),
        graph_(graph),
        model_(model),
        p_(p),
        main_(main),
        h_(comps[std::size_t(graph.main)]),
        scene_h_(h_.height),
        model_h_(main.features.height) {
    // The optional members: occluders and the parts adjacent to an H occluder.
    optional_ = graph.occluders;
    optional_.insert(optional_.end(), graph.occluder_parts.begin(), graph.occluder_parts.end());
    graph_area_ = double(h_.area);  // the scene graph's area: its H and every adjacent component
    for (int c : graph.components) graph_area_ += double(comps[std::size_t(c)].area);
  }

  void mainMisfit(std::string& misfit, unsigned& misfit_rule) const;
  SubgraphScore score(const Subgraph& sg, int si, const ComponentSimilarity& main_similarity, const std::string& misfit,
                      unsigned misfit_rule) const;

 private:
  float weightOf(const Subgraph& sg, int id) const {
    for (std::size_t k = 0; k < sg.nodes.size(); ++k)
      if (sg.nodes[k] == id && k < sg.weights.size()) return sg.weights[k];
    return 0.0f;
  }
  bool nodeRises(const Node& n) const { return topOf(n.box) - model_h_ > p_.rise_height; }
  /// Part fit: a part along its longer floor extent and its height fits its node (a couch's 1.6 m
  /// back is no 0.9 m chest back): a pair that does not fit is no match.
  bool partFits(const Component& c, const Node& n) const {
    if (p_.part_fit <= 0) return true;
    return floorExtents(c.box).first <= p_.part_fit * floorExtents(n.box).first + kFitSlack &&
           c.box.size.z() <= p_.part_fit * n.box.size.z() + kFitSlack;
  }
  /// Rise (a decision of ours): whether a part rises above the main plane (a backrest, a headboard)
  /// or stays below it (legs, sides, a front) is part of the piece's structure. A scene component
  /// matches a node only if both rise or neither does; the scene's side has kRiseSlack either way
  /// (noise, a part partly hidden).
  bool riseCompatible(const Component& c, const Node& n) const {
    if (p_.rise_height <= 0) return true;
    const float up = topOf(c.box) - scene_h_;
    return nodeRises(n) ? up > p_.rise_height - kRiseSlack : up < p_.rise_height + kRiseSlack;
  }
  bool isOptional(int c) const { return std::find(optional_.begin(), optional_.end(), c) != optional_.end(); }

  void matchType(const Subgraph& sg, ComponentType t, SubgraphScore& ss) const;
  void ruleRiseRulesOut(const Node* rising, SubgraphScore& ss) const;
  void ruleInnerFace(const Subgraph& sg, SubgraphScore& ss) const;
  void rulePosts(const Subgraph& sg, SubgraphScore& ss) const;
  void ruleRiseRequired(const Node* rising, SubgraphScore& ss) const;
  void scoreAndShare(SubgraphScore& ss) const;

  const std::vector<Component>& comps_;
  const SceneGraph& graph_;
  const FurnitureGraph& model_;
  const DetectionParams& p_;
  const Node& main_;
  const Component& h_;
  const float scene_h_, model_h_;
  std::vector<int> optional_;
  double graph_area_ = 0.0;
};

/// Main fit (a decision of ours, docs/DETECTION.md): occlusion and partial views only shrink a
/// plane, so a scene H much longer or wider than the model's main node is another piece (a couch's
/// 1.9 m backrest top is no 0.9 m chest top, however alike their heights). Whole fit: the other way
/// round, a plane seen whole (its outline is its own edge, not an occluder's or the frame's) is as
/// large as it will get (a chair's whole seat is no centre table top); its floor extents, not its
/// area: a far plane seen at a grazing angle is sampled in rows, and its area (occupied cells) can
/// be a third of its outline's. Either rules out every subgraph (the candidate stays a candidate,
/// as in Table 6.1): `misfit` gets the text, `misfit_rule` the rule.
void Comparison::mainMisfit(std::string& misfit, unsigned& misfit_rule) const {
  const auto [sl, sw] = floorExtents(h_.box);
  const auto [ml, mw] = floorExtents(main_.box);
  if (p_.main_fit > 0 && largerThanMain(h_.box, main_.box, p_.main_fit)) {
    misfit_rule = kRuleMainFit;
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "the scene plane (%.2f x %.2f m) is larger than the model's main node (%.2f x %.2f m)", double(sl),
                  double(sw), double(ml), double(mw));
    misfit = buf;
    return;
  }
  if (p_.whole_fit > 0 && graph_.free_outline >= p_.whole_edge && (sl < p_.whole_fit * ml || sw < p_.whole_fit * mw)) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "the scene plane is seen whole (%.0f %% of its outline is its edge) and is %.2f x %.2f m, the "
                  "model's main node %.2f x %.2f m",
                  100.0 * double(graph_.free_outline), double(sl), double(sw), double(ml), double(mw));
    misfit = buf;
    misfit_rule = kRuleWholeFit;
  }
}

/// The scene components of type t matched one-to-one to the subgraph's nodes of that type (the best
/// total of w_j s_j); a component with no node of its type at all rules the subgraph out (Table
/// 6.2). The graph's own components are required, the optional ones (occluders and their parts)
/// may match.
void Comparison::matchType(const Subgraph& sg, ComponentType t, SubgraphScore& ss) const {
  const auto& fw = model_.feature_weights;
  std::vector<int> rows, cols;
  for (int c : graph_.components)
    if (comps_[std::size_t(c)].type == t) rows.push_back(c);
  const std::size_t required = rows.size();
  for (int c : optional_)
    if (comps_[std::size_t(c)].type == t) rows.push_back(c);
  for (int id : sg.nodes) {
    const Node* n = model_.node(id);
    if (n && n->id != main_.id && n->type == t) cols.push_back(id);
  }
  // Not a sliver (no-match-share), and not a "leg" whose foot is off the floor (leg-foot: a leg
  // stands on the floor; a vertical sliver of a sofa's arm does not; docs/DETECTION.md).
  const float share = t == ComponentType::Horizontal ? p_.no_match_share_h : p_.no_match_share;
  if (required > 0 && cols.empty())
    for (std::size_t r = 0; r < required; ++r)
      if (const int c = rows[r];
          double(comps_[std::size_t(c)].area) >= double(share) * graph_area_ &&
          !(t == ComponentType::Leg && p_.leg_foot > 0 && bottomOf(comps_[std::size_t(c)].box) > p_.leg_foot)) {
        reject(ss, kRuleNoMatch,
               std::string("no match for ") + typePhrase(t) + " (component " + std::to_string(c) + ")");
        break;
      }
  std::vector<ComponentSimilarity> sims(rows.size() * cols.size());
  std::vector<float> gain(rows.size() * cols.size(), 0.0f);
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t c = 0; c < cols.size(); ++c) {
      const Node* n = model_.node(cols[c]);
      const Component& k = comps_[std::size_t(rows[r])];
      sims[r * cols.size() + c] =
          componentSimilarity(n->features, n->uncertainty, featuresOf(k), fw[std::size_t(t)], p_.zero_guard);
      // A part below the main plane is no match for a node above it (a box's side for a
      // backrest), nor a part larger than its node.
      if (riseCompatible(k, *n) && partFits(k, *n))
        gain[r * cols.size() + c] = weightOf(sg, n->id) * sims[r * cols.size() + c].s;
    }
  const std::vector<int> asg = assignMaxGain(gain, int(rows.size()), int(cols.size()));
  for (std::size_t c = 0; c < cols.size(); ++c) {
    NodeMatch m;
    m.node = cols[c];
    m.weight = weightOf(sg, cols[c]);
    for (std::size_t r = 0; r < rows.size(); ++r)
      if (asg[r] == int(c)) m.component = rows[r], m.similarity = sims[r * cols.size() + c];
    ss.nodes.push_back(m);
  }
  for (std::size_t r = 0; r < required; ++r)
    if (asg[r] < 0) ss.unmatched.push_back(rows[r]);
}

/// Rise rules out (a decision of ours, docs/DETECTION.md): a scene part rising above the plane (a
/// backrest) where nothing of the subgraph rises is a part the subgraph lacks, as one of a type it
/// has no node of is (Table 6.2). An H occluder's parts count too where that H is no piece of its
/// own (own_parts: a couch's back beside the arm top that hides its seat; not a chest's front
/// beside the chest's top).
void Comparison::ruleRiseRulesOut(const Node* rising, SubgraphScore& ss) const {
  if (!p_.rise_rules_out || p_.rise_height <= 0 || rising) return;
  auto risesOut = [&](int c) {
    const Component& k = comps_[std::size_t(c)];
    return topOf(k.box) - scene_h_ > p_.rise_height + kRiseSlack &&
           double(k.area) >= double(p_.no_match_share) * graph_area_;
  };
  std::vector<int> parts = graph_.components;
  if (graph_.own_parts) parts.insert(parts.end(), graph_.occluder_parts.begin(), graph_.occluder_parts.end());
  if (const auto it = std::find_if(parts.begin(), parts.end(), risesOut); it != parts.end())
    reject(ss, kRuleRiseRulesOut, "no part of it rises above the main plane like component " + std::to_string(*it));
}

/// Inner faces (a decision of ours, docs/DETECTION.md): a face below the plane that looks at the
/// plane's centre is seen from inside the piece, through an opening under it (a desk's side panel
/// through its knee space). A box's sides are seen from outside: a subgraph with no node below its
/// main node facing its centre so is ruled out, as by a part of a type it lacks.
void Comparison::ruleInnerFace(const Subgraph& sg, SubgraphScore& ss) const {
  if (p_.inner_face <= 0 || graph_.inner_faces.empty()) return;
  bool faces_in = false;
  for (int id : sg.nodes)
    if (const Node* n = model_.node(id); n && n->type == ComponentType::Vertical && !nodeRises(*n)) {
      const Eigen::Vector2f nn = n->normal.head<2>();
      faces_in =
          faces_in || (nn.norm() > 1e-6f && nn.normalized().dot((main_.center - n->center).head<2>()) >= p_.inner_face);
    }
  const auto it = std::find_if(graph_.inner_faces.begin(), graph_.inner_faces.end(), [&](int c) {
    return double(comps_[std::size_t(c)].area) >= double(p_.no_match_share) * graph_area_;
  });
  if (!faces_in && it != graph_.inner_faces.end())
    reject(ss, kRuleInnerFace,
           "its face of component " + std::to_string(*it) +
               " below the plane looks at the plane's centre, and no node of it does");
}

/// Posts (a decision of ours, docs/DETECTION.md): legs that stand on the plane and rise high above
/// it (a crib's bars round its mattress, an open backrest's posts on a seat) are a part the piece
/// has. Two or more rule out a subgraph none of whose legs rises, as a part of a type it lacks
/// does; one alone may be the edge of a headboard or an arm taken for a leg.
void Comparison::rulePosts(const Subgraph& sg, SubgraphScore& ss) const {
  if (p_.post_rise <= 0) return;
  constexpr float kPostFoot = 0.08f;  // [m] "stands on the plane" (the extraction's post-foot)
  constexpr int kMinPosts = 2;
  bool rising_leg = false;
  for (int id : sg.nodes)
    if (const Node* n = model_.node(id); n && n->type == ComponentType::Leg && nodeRises(*n)) rising_leg = true;
  int posts = 0;
  for (int c : graph_.components) {
    const Component& k = comps_[std::size_t(c)];
    posts += k.type == ComponentType::Leg && std::abs(bottomOf(k.box) - scene_h_) <= kPostFoot &&
             topOf(k.box) - scene_h_ >= p_.post_rise;
  }
  if (!rising_leg && posts >= kMinPosts)
    reject(ss, kRulePosts,
           std::to_string(posts) + " posts stand on the main plane and rise above it, and no leg of it does");
}

/// Rise required (a decision of ours, docs/DETECTION.md): a subgraph with a node that rises (a
/// backrest, a chair's open posts) is ruled out where nothing of the scene graph rises, if the
/// graph's H is in view whole: seen whole (whole-edge) and clear of the image's border, beyond which
/// a part above it could be. A stool's seat is no chair's.
void Comparison::ruleRiseRequired(const Node* rising, SubgraphScore& ss) const {
  if (!p_.rise_required || p_.rise_height <= 0 || !rising || graph_.free_outline < p_.whole_edge ||
      graph_.border_px <= 0)
    return;
  auto up = [&](int c) { return topOf(comps_[std::size_t(c)].box) - scene_h_ > p_.rise_height - kRiseSlack; };
  if (std::none_of(graph_.components.begin(), graph_.components.end(), up) &&
      std::none_of(optional_.begin(), optional_.end(), up))
    reject(ss, kRuleRiseRequired, "nothing of it rises above the main plane as the model's " + rising->label + " does");
}

/// Eq. 5.11: s_F = Σ_j w_Fj s_Gc,j (unmatched nodes contribute zero), and the share of the
/// subgraph's area the scene shows: its graph's own components (an occluder may be another thing
/// in front of it, and it cannot make a sliver of a plane a fair share of a model).
void Comparison::scoreAndShare(SubgraphScore& ss) const {
  double score = 0.0, seen = 0.0, model_area = 0.0;
  for (const NodeMatch& m : ss.nodes) {
    score += double(m.weight) * double(m.similarity.s);
    model_area += double(model_.node(m.node)->features.area);
    if (m.component >= 0 && !isOptional(m.component)) seen += double(comps_[std::size_t(m.component)].area);
  }
  ss.score = float(score);
  ss.area_share = model_area > 0 ? float(seen / model_area) : 0.0f;
}

SubgraphScore Comparison::score(const Subgraph& sg, int si, const ComponentSimilarity& main_similarity,
                                const std::string& misfit, unsigned misfit_rule) const {
  SubgraphScore ss;
  ss.subgraph = si;
  ss.name = sg.quadrants.empty() ? "whole" : sg.name();
  NodeMatch mm;
  mm.node = main_.id;
  mm.component = graph_.main;
  mm.weight = weightOf(sg, main_.id);
  mm.similarity = main_similarity;
  ss.nodes.push_back(mm);
  for (ComponentType t : {ComponentType::Horizontal, ComponentType::Vertical, ComponentType::Leg}) matchType(sg, t, ss);
  // The subgraph's first node that rises above its main node (a backrest, a headboard), if any:
  // both rise rules ask for it.
  const Node* rising = nullptr;
  for (int id : sg.nodes)
    if (const Node* n = model_.node(id); n && n->id != main_.id && nodeRises(*n)) {
      rising = n;
      break;
    }
  ruleRiseRulesOut(rising, ss);
  ruleInnerFace(sg, ss);
  rulePosts(sg, ss);
  ruleRiseRequired(rising, ss);
  scoreAndShare(ss);
  if (!misfit.empty()) reject(ss, misfit_rule, misfit);
  // The similarity saturates (d <= 1): a box's 0.04 m^2 top at a bed's height is 0.75 similar to a
  // 2.5 m^2 mattress. What the scene shows must be a fair share of what the subgraph holds.
  if (ss.area_share < p_.min_area_share) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "shows %.0f %% of the model's area (at least %.0f %%)",
                  100.0 * double(ss.area_share), 100.0 * double(p_.min_area_share));
    reject(ss, kRuleAreaShare, buf);
  }
  return ss;
}

}  // namespace

ModelComparison compareWithModel(const std::vector<Component>& comps, const SceneGraph& graph,
                                 const FurnitureGraph& model, const DetectionParams& p) {
  ModelComparison mc;
  const Node* main = model.node(model.mainNode());
  if (!main) {
    mc.rejection = "the model has no main node";
    return mc;
  }
  const Component& h = comps[std::size_t(graph.main)];
  mc.main = componentSimilarity(main->features, main->uncertainty, featuresOf(h),
                                model.feature_weights[std::size_t(ComponentType::Horizontal)], p.zero_guard);
  mc.candidate = mc.main.s >= p.candidate_threshold;
  if (!mc.candidate) return mc;
  const Comparison cmp(comps, graph, model, p, *main);
  std::string misfit;
  unsigned misfit_rule = 0;
  cmp.mainMisfit(misfit, misfit_rule);
  std::vector<Subgraph> subs = model.subgraphs;
  if (subs.empty()) {  // a model without partial views: its whole graph
    Subgraph whole;
    for (const Node& n : model.nodes) whole.nodes.push_back(n.id);
    whole.weights = model.weights.size() == whole.nodes.size() ? model.weights : areaWeights(model, whole.nodes);
    subs.push_back(whole);
  }
  for (std::size_t si = 0; si < subs.size(); ++si)
    mc.subgraphs.push_back(cmp.score(subs[si], int(si), mc.main, misfit, misfit_rule));
  for (std::size_t k = 0; k < mc.subgraphs.size(); ++k) {
    const SubgraphScore& s = mc.subgraphs[k];
    if (s.rejection.empty() && (mc.best < 0 || s.score > mc.subgraphs[std::size_t(mc.best)].score)) mc.best = int(k);
  }
  if (mc.best >= 0)
    mc.score = mc.subgraphs[std::size_t(mc.best)].score;
  else if (!mc.subgraphs.empty())
    mc.rejection = mc.subgraphs.front().rejection;
  return mc;
}

namespace {
/// Calls f(i, u, v, d) for each pixel i = (u, v) on the outline of component `c` in an organized
/// scene's image (a point of `c` whose 4-neighbours are not all in `c`, or on the frame) and each
/// of the four directions d (kDu[d], kDv[d]); f looks at the neighbour that way.
constexpr int kDu[4] = {-1, 1, 0, 0}, kDv[4] = {0, 0, -1, 1};
template <class F>
void forEachOutlineStep(const Cloud& scene, const std::vector<int>& owner, const Component& k, int c, F&& f) {
  const std::size_t w = scene.width, h = scene.height;
  for (int i : k.indices) {
    const std::size_t u = std::size_t(i) % w, v = std::size_t(i) / w;
    // Inside the component (the most of its pixels): nothing to look at.
    if (u > 0 && v > 0 && u + 1 < w && v + 1 < h && owner[std::size_t(i) - 1] == c && owner[std::size_t(i) + 1] == c &&
        owner[std::size_t(i) - w] == c && owner[std::size_t(i) + w] == c)
      continue;
    for (int d = 0; d < 4; ++d) f(std::size_t(i), long(u), long(v), d);
  }
}
/// The floor outline (convex hull in xy) of a component's points, from at most ~4096 of them;
/// empty when they are fewer than 3.
std::vector<cv::Point2f> floorHull(const Cloud& scene, const Component& k) {
  std::vector<cv::Point2f> xy, hull;
  const std::size_t step = std::max<std::size_t>(1, k.indices.size() / 4096);
  for (std::size_t n = 0; n < k.indices.size(); n += step) {
    const Eigen::Vector3f& q = scene.points[std::size_t(k.indices[n])];
    xy.emplace_back(q.x(), q.y());
  }
  if (xy.size() >= 3) cv::convexHull(xy, hull);
  return hull;
}
/// The nearest of a set of floor points to a query: a grid of kCell cells, searched ring by ring
/// out from the query's cell until no nearer point can lie further out. Exact; the points of one
/// outline (hundreds to a few thousand) make a flann tree's build cost more than its queries.
class NearestOnFloor {
 public:
  explicit NearestOnFloor(const std::vector<cv::Point2f>& pts) : pts_(pts) {
    cv::Point2f hi = pts.front();
    lo_ = hi;
    for (const cv::Point2f& q : pts)
      lo_ = {std::min(lo_.x, q.x), std::min(lo_.y, q.y)}, hi = {std::max(hi.x, q.x), std::max(hi.y, q.y)};
    cell_ = std::max(kCell, std::sqrt((hi.x - lo_.x) * (hi.y - lo_.y) / float(kMaxCells)));
    nx_ = int((hi.x - lo_.x) / cell_) + 1;
    ny_ = int((hi.y - lo_.y) / cell_) + 1;
    start_.assign(std::size_t(nx_) * std::size_t(ny_) + 1, 0);
    for (const cv::Point2f& q : pts) ++start_[cellOf(q) + 1];
    for (std::size_t k = 1; k < start_.size(); ++k) start_[k] += start_[k - 1];
    order_.resize(pts.size());
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < pts.size(); ++i) order_[std::size_t(fill[cellOf(pts[i])]++)] = int(i);
  }
  std::size_t operator()(float x, float y) const {
    const int cx = std::clamp(int((x - lo_.x) / cell_), 0, nx_ - 1);
    const int cy = std::clamp(int((y - lo_.y) / cell_), 0, ny_ - 1);
    float best = std::numeric_limits<float>::max();
    std::size_t arg = 0;
    for (int r = 0;; ++r) {
      for (int gy = std::max(0, cy - r); gy <= std::min(ny_ - 1, cy + r); ++gy)
        for (int gx = std::max(0, cx - r); gx <= std::min(nx_ - 1, cx + r); ++gx) {
          if (std::max(std::abs(gx - cx), std::abs(gy - cy)) != r) continue;  // ring r only
          const std::size_t k = std::size_t(gy) * std::size_t(nx_) + std::size_t(gx);
          for (int j = start_[k]; j < start_[k + 1]; ++j) {
            const std::size_t i = std::size_t(order_[std::size_t(j)]);
            const float dx = pts_[i].x - x, dy = pts_[i].y - y, d2 = dx * dx + dy * dy;
            if (d2 < best) best = d2, arg = i;
          }
        }
      // Points beyond ring r are at least r cells away; the grid's whole extent searched: done.
      if ((best < std::numeric_limits<float>::max() && best <= float(r * r) * cell_ * cell_) ||
          (r >= cx && r >= cy && r >= nx_ - 1 - cx && r >= ny_ - 1 - cy))
        return arg;
    }
  }

 private:
  static constexpr float kCell = 0.03f;  // [m]
  static constexpr int kMaxCells = 1 << 14;
  std::size_t cellOf(const cv::Point2f& q) const {
    const int gx = std::min(nx_ - 1, int((q.x - lo_.x) / cell_)), gy = std::min(ny_ - 1, int((q.y - lo_.y) / cell_));
    return std::size_t(gy) * std::size_t(nx_) + std::size_t(gx);
  }
  const std::vector<cv::Point2f>& pts_;
  cv::Point2f lo_;
  float cell_ = kCell;
  int nx_ = 1, ny_ = 1;
  std::vector<int> start_, order_;
};
}  // namespace

float freeOutline(const Cloud& scene, const std::vector<Component>& comps, const std::vector<int>& owner, int c,
                  float margin) {
  const std::size_t w = scene.width, h = scene.height;
  const Component& k = comps[std::size_t(c)];
  if (!scene.organized() || scene.size() != w * h || owner.size() != scene.size() || k.indices.empty()) return -1.0f;
  // A face below the plane's edge: the pixel beside the outline is in a V or leg that reaches no
  // higher than the plane (+ margin) and is at most this far below it there.
  constexpr float kFaceDrop = 0.10f;  // [m]
  constexpr int kGapScan = 3;         // [px]
  // Each outline step's verdict at its pixel's floor position.
  std::vector<cv::Point2f> at;
  std::vector<char> hid;
  std::size_t free = 0, hidden = 0;
  at.reserve(1024);
  hid.reserve(1024);
  auto record = [&](std::size_t i, bool cut) {
    const Eigen::Vector3f& q = scene.points[i];
    at.emplace_back(q.x(), q.y());  // (a pixel with several steps: one per step)
    hid.push_back(char(cut));
    (cut ? hidden : free) += 1;
  };
  forEachOutlineStep(scene, owner, k, c, [&](std::size_t i, long u, long v, int d) {
    const long u1 = u + kDu[d], v1 = v + kDv[d];
    if (u1 < 0 || v1 < 0 || u1 >= long(w) || v1 >= long(h)) {
      record(i, true);  // the frame cuts the surface
      return;
    }
    // A pixel without a return beside the outline (a far top seen at a grazing angle loses most
    // of its returns): the first pixel with one, up to kGapScan further on, decides.
    std::size_t n = std::size_t(v1) * w + std::size_t(u1);
    for (int step = 2; step <= kGapScan + 1 && !scene.points[n].allFinite(); ++step) {
      const long u2 = u + step * kDu[d], v2 = v + step * kDv[d];
      if (u2 < 0 || v2 < 0 || u2 >= long(w) || v2 >= long(h)) break;
      n = std::size_t(v2) * w + std::size_t(u2);
    }
    const int o = owner[n];
    if (o == c) return;
    const Eigen::Vector3f& q = scene.points[n];
    if (!q.allFinite()) return;
    // Nearer: an occluder -- unless it is a face that hangs from the plane's edge (a chest's front
    // below its top): seen at a grazing angle, each image row of a far top spans centimetres of
    // depth, so the face's top pixel beside the top's nearest row is nearer than it, yet the
    // surface ends there. Another H component at the plane's height: the surface goes on beyond
    // this one (cut by the extraction's region test, or by something in front of it).
    const float range = (scene.points[i] - scene.origin).norm();
    bool cut = (q - scene.origin).norm() < range - margin;
    if (cut && o >= 0 && comps[std::size_t(o)].type != ComponentType::Horizontal && q.z() >= k.height - kFaceDrop) {
      const OrientedBox& b = comps[std::size_t(o)].box;
      cut = b.center.z() + 0.5f * b.size.z() > k.height + margin;
    }
    if (!cut && o >= 0 && comps[std::size_t(o)].type == ComponentType::Horizontal &&
        std::abs(comps[std::size_t(o)].height - k.height) <= margin)
      cut = true;
    record(i, cut);
  });
  if (free + hidden == 0) return -1.0f;
  // The share of the outline's length, not of its pixels (a decision of ours, docs/DETECTION.md):
  // a plane seen at a grazing angle has many pixels along its near and far edges and few along
  // its sides, however long they are. The floor outline (convex hull of its outline pixels' points
  // with a verdict: a plane's image and its floor outline are one projective map apart, so the
  // hull's corners are outline pixels) is walked in steps of kSampleStep; each step takes the
  // verdict of the outline pixel nearest it.
  std::vector<cv::Point2f> outline;
  cv::convexHull(at, outline);
  if (outline.size() < 3) return float(double(free) / double(free + hidden));
  constexpr double kSampleStep = 0.02;  // [m]
  const NearestOnFloor nearest(at);
  double len_free = 0, len_hidden = 0;
  for (std::size_t e = 0; e < outline.size(); ++e) {
    const cv::Point2f a = outline[e], b = outline[(e + 1) % outline.size()];
    const double len = std::hypot(double(b.x - a.x), double(b.y - a.y));
    const int steps = std::max(1, int(std::ceil(len / kSampleStep)));
    for (int t = 0; t < steps; ++t) {
      const float f = (float(t) + 0.5f) / float(steps);
      (hid[nearest(a.x + f * (b.x - a.x), a.y + f * (b.y - a.y))] ? len_hidden : len_free) += len / steps;
    }
  }
  return len_free + len_hidden > 0 ? float(len_free / (len_free + len_hidden)) : -1.0f;
}

namespace {
/// Occluders of H component `c` (a decision of ours, docs/DETECTION.md): the components that hide
/// at least occluder_share of its outline in the sensor's image (the pixel beside the outline is
/// nearer by 3 cm, as in freeOutline, and it or the first component pixel within 8 px beyond it is
/// theirs) and come within occluder_reach of its points' floor outline,
/// but are not adjacent to it. A bed's footboard rises above the mattress and hides its foot end,
/// 30 cm from what is seen of it; a couch seen from the end of an arm has that arm in front of
/// its seat.
std::vector<int> occludersOf(const Cloud& scene, const std::vector<Component>& comps, const std::vector<int>& owner,
                             int c, const std::vector<int>& skip, const DetectionParams& p) {
  std::vector<int> out;
  const std::size_t w = scene.width, h = scene.height;
  const Component& k = comps[std::size_t(c)];
  if (p.occluder_reach <= 0 || !scene.organized() || scene.size() != w * h || owner.size() != scene.size() ||
      k.indices.empty())
    return out;
  constexpr float kMargin = 0.03f;  // [m] nearer by this: an occluder (freeOutline's margin)
  constexpr int kOccluderScan = 8;  // [px] how far out the occluder's component is looked for
  std::unordered_map<int, std::size_t> hides;
  std::size_t total = 0;
  forEachOutlineStep(scene, owner, k, c, [&](std::size_t i, long u, long v, int d) {
    const long u1 = u + kDu[d], v1 = v + kDv[d];
    if (u1 < 0 || v1 < 0 || u1 >= long(w) || v1 >= long(h)) {
      ++total;
      return;
    }
    const std::size_t n = std::size_t(v1) * w + std::size_t(u1);
    if (owner[n] == c || !scene.points[n].allFinite()) return;
    ++total;
    const float range = (scene.points[i] - scene.origin).norm();
    if ((scene.points[n] - scene.origin).norm() >= range - kMargin) return;
    // Nearer: the occluder is the first component further out along this direction (the
    // occluder's own edge pixels may belong to no component).
    for (int step = 1; step <= kOccluderScan; ++step) {
      const long u2 = u + step * kDu[d], v2 = v + step * kDv[d];
      if (u2 < 0 || v2 < 0 || u2 >= long(w) || v2 >= long(h)) break;
      const std::size_t m = std::size_t(v2) * w + std::size_t(u2);
      if (!scene.points[m].allFinite()) continue;
      if (owner[m] == c || (scene.points[m] - scene.origin).norm() >= range - kMargin) break;
      if (owner[m] >= 0) {
        ++hides[owner[m]];
        break;
      }
    }
  });
  std::vector<cv::Point2f> hull;  // the H points' floor outline, made for the first candidate
  for (const auto& [o, count] : hides) {
    if (double(count) < double(p.occluder_share) * double(total)) continue;
    if (std::find(skip.begin(), skip.end(), o) != skip.end()) continue;
    if (hull.empty() && (hull = floorHull(scene, k)).empty()) return out;
    const Component& q = comps[std::size_t(o)];
    float nearest = std::numeric_limits<float>::max();
    const std::size_t qs = std::max<std::size_t>(1, q.indices.size() / 512);
    for (std::size_t n = 0; n < q.indices.size(); n += qs) {
      const Eigen::Vector3f& a = scene.points[std::size_t(q.indices[n])];
      nearest = std::min(nearest, float(-cv::pointPolygonTest(hull, cv::Point2f(a.x(), a.y()), true)));
    }
    if (nearest <= p.occluder_reach) out.push_back(o);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Lying on (a decision of ours, docs/DETECTION.md): a component standing on the graph's H (an H
// above it, a V or leg whose foot is at its height or above), with most of its points over the
// H's surface away from its edges, is a thing lying on the piece (a book on a table), not one of
// its parts. The models hold no such node, and as a component of a type the subgraph lacks it
// would rule the piece out (Table 6.2's "no match"). "Over the surface": inside the floor
// outline (convex hull) of the H's points, at least rest-margin from its edge; the outline
// spans the surface the thing hides. A chair's backrest and a couch's back and arms stand at the
// seat's edge; a headboard and a chest's sides reach below the main plane. An H just above the
// graph's (rest-layer) lies on it wherever it is.
bool liesOn(const Cloud& scene, const Component& k, const Component& base, const DetectionParams& p) {
  if (base.type != ComponentType::Horizontal || k.indices.empty() || k.area >= base.area) return false;
  constexpr float kFootSlack = 0.03f;  // [m] noise at the foot of a V, and the H's own spread
  // A thin layer on the H (pillows at a bed's head, 3-5 cm above its mattress): it hides the plane
  // under it, so it lies beside the H's points rather than over them, and no outline tells.
  if (k.type == ComponentType::Horizontal && p.rest_layer > 0 && k.height >= base.height &&
      k.height <= base.height + p.rest_layer)
    return true;
  if (p.rest_inside <= 0) return false;
  if (k.type == ComponentType::Horizontal ? k.height < base.height + p.merge_height
                                          : bottomOf(k.box) < base.height - kFootSlack)
    return false;
  const std::vector<cv::Point2f> hull = floorHull(scene, base);
  if (hull.empty()) return false;
  std::size_t over = 0;
  for (int i : k.indices) {
    const Eigen::Vector3f& q = scene.points[std::size_t(i)];
    over += cv::pointPolygonTest(hull, cv::Point2f(q.x(), q.y()), true) >= double(p.rest_margin);
  }
  return double(over) >= double(p.rest_inside) * double(k.indices.size());
}
}  // namespace

namespace {

/// The share of the graph's area (its H and adjacent parts) held by `unmatched` components inside
/// the model posed by `pose`: its points' box (5 cm larger) in the model's frame.
float unmatchedInside(const Cloud& scene, const std::vector<Component>& comps, const SceneGraph& g,
                      const std::vector<int>& unmatched, const ModelShape& shape, const FloorPose& pose) {
  if (unmatched.empty()) return 0.0f;
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e9f), hi = -lo;
  for (const Eigen::Vector3f& q : shape.points) lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
  lo -= Eigen::Vector3f::Constant(0.05f), hi += Eigen::Vector3f::Constant(0.05f);
  const float c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  double area = comps[std::size_t(g.main)].area, inside = 0;
  for (int k : g.components) area += double(comps[std::size_t(k)].area);
  for (int k : unmatched) {
    const Component& u = comps[std::size_t(k)];
    if (u.indices.empty()) continue;
    const std::size_t step = std::max<std::size_t>(1, u.indices.size() / 200);
    std::size_t in = 0, n = 0;
    for (std::size_t i = 0; i < u.indices.size(); i += step, ++n) {
      const Eigen::Vector3f w =
          scene.points[std::size_t(u.indices[i])] - Eigen::Vector3f(pose.t.x(), pose.t.y(), pose.dz);
      const Eigen::Vector3f m(c * w.x() + s * w.y(), -s * w.x() + c * w.y(), w.z());  // into the model's frame
      in += (m.array() >= lo.array()).all() && (m.array() <= hi.array()).all();
    }
    inside += double(u.area) * double(in) / double(n);
  }
  return area > 0 ? float(inside / area) : 0.0f;
}

/// The subgraph a model counts with under verification: the best by graph score less the costs of
/// the rules that rule it out (a cost of 1 is a veto). -1: none.
int softBest(const ModelComparison& mc, const DetectionParams& p, float& score) {
  int best = -1;
  for (std::size_t k = 0; k < mc.subgraphs.size(); ++k) {
    const SubgraphScore& s = mc.subgraphs[k];
    const float cost = p.ruleCost(s.rules);
    if (cost >= 1.0f) continue;
    const float v = s.score - cost;
    if (best < 0 || v > score) best = int(k), score = v;
  }
  return best;
}

/// The verification of detector v2 (docs/DETECTION.md "Verification"): the models a scene graph
/// matches are posed on the graph's H and verified against the sensor, best graph score (less the
/// rules' costs) first. A model's decision score is that score less what the sensor sees through
/// of its main node and of its parts beyond verify-allowance, and the unmatched components inside
/// the posed model (unmatched-weight):
/// never more than its graph score, so the models whose graph score cannot beat the best decision
/// so far are not verified (they keep their graph score as the decision). Sets, per graph, the best
/// model by decision score (>= detection-threshold).
void verifyGraphs(const Cloud& scene, const ModelLibrary& lib, const DetectionParams& p, DetectionResult& r,
                  std::vector<int>& best_model) {
  // The scene's own points are the z-buffer, from where its sensor stood: an organized scene's
  // origin, or an unorganized one's with a VIEWPOINT (Cloud::sensorKnown). A cloud fused from
  // several views is buffered from its VIEWPOINT's view: the least range per direction is the
  // first surface any view saw along that ray, and that view saw every surface in its own frame,
  // so space is called free wrongly only behind it, where no view saw the nearer surface. An
  // unorganized cloud without a sensor (a world frame) has no rays: its models are fitted to its
  // points (fitModel), and what intrudes into them is all the verification says.
  VisibilityBuffer buffer;
  bool built = false;  // made when the first model is verified: a scene with no candidate needs none
  for (std::size_t gi = 0; gi < r.graphs.size(); ++gi) {
    const SceneGraph& g = r.graphs[gi];
    std::vector<std::pair<float, std::size_t>> order;  // (graph score less the rules' costs, comparison)
    for (std::size_t k = 0; k < r.comparisons[gi].size(); ++k) {
      ModelComparison& mc = r.comparisons[gi][k];
      float score = 0.0f;
      const int sub = softBest(mc, p, score);
      if (sub < 0) continue;
      mc.best = sub;
      mc.score = mc.subgraphs[std::size_t(sub)].score;
      mc.decision = score;
      order.emplace_back(score, k);
    }
    std::stable_sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    GraphPoints near;
    int& best = best_model[gi];
    best = -1;
    for (const auto& [score, k] : order) {
      if (score < p.detection_threshold || (best >= 0 && score <= r.comparisons[gi][std::size_t(best)].decision)) break;
      ModelComparison& mc = r.comparisons[gi][k];
      const std::size_t m = std::size_t(mc.model);
      if (!built && scene.sensorKnown() && m < lib.shapes.size() && !lib.shapes[m].empty()) {
        buffer.build(scene, p.verification);
        built = true;
      }
      if (m < lib.shapes.size() && !lib.shapes[m].empty() &&
          (!buffer.empty() || (!scene.sensorKnown() && p.verify_without_sensor))) {
        if (!near.tree) {
          std::vector<int> members = {g.main};
          for (const auto* list : {&g.components, &g.occluders, &g.occluder_parts})
            members.insert(members.end(), list->begin(), list->end());
          near = graphPoints(scene, r.components, members);
        }
        const Component& h = r.components[std::size_t(g.main)];
        mc.verification = scene.sensorKnown() ? verifyModel(buffer, near, h, lib.shapes[m], p.verification)
                                              : fitModel(near, h, lib.shapes[m], p.verification);
        const Verification& v = mc.verification;
        const float foreign =
            p.unmatched_weight > 0 && v.done
                ? unmatchedInside(scene, r.components, g, mc.subgraphs[std::size_t(mc.best)].unmatched, lib.shapes[m],
                                  mc.verification.pose)
                : 0.0f;
        if (v.done)
          mc.decision = score - p.verify_weight * std::max(0.0f, v.violatedShareMain() - p.verify_allowance) -
                        p.verify_parts_weight * std::max(0.0f, v.violatedShareParts() - p.verify_allowance) -
                        p.verify_intrusion_weight * std::max(0.0f, v.intrudingShare() - p.verify_intrusion_allowance) -
                        p.unmatched_weight * foreign;
      }
      if (mc.decision >= p.detection_threshold &&
          (best < 0 || mc.decision > r.comparisons[gi][std::size_t(best)].decision))
        best = int(m);
    }
  }
}

/// Walls (r.wall): V components that reach wall-height and are wall-length long.
void markWalls(const DetectionParams& p, DetectionResult& r) {
  r.wall.assign(r.components.size(), 0);
  for (std::size_t c = 0; c < r.components.size(); ++c) {
    const Component& k = r.components[c];
    const float top = k.box.center.z() + 0.5f * k.box.size.z();
    r.wall[c] = k.type == ComponentType::Vertical && top >= p.wall_height &&
                std::max(k.box.size.x(), k.box.size.y()) >= p.wall_length;
  }
}

/// The distance of an H's pixels to the organized image's border [px].
int borderDistance(const Cloud& scene, const Component& h) {
  int u0 = int(scene.width), v0 = int(scene.height), u1 = -1, v1 = -1;
  for (int i : h.indices) {
    const int u = i % int(scene.width), v = i / int(scene.width);
    u0 = std::min(u0, u), v0 = std::min(v0, v), u1 = std::max(u1, u), v1 = std::max(v1, v);
  }
  return std::min({u0, v0, int(scene.width) - 1 - u1, int(scene.height) - 1 - v1});
}

/// Inner faces of graph g: a V below its H (its top no higher than rise-height - 5 cm above it)
/// whose face seen from the sensor looks at the H's centre from inner-face or further.
void findInnerFaces(const Cloud& scene, const std::vector<Component>& comps, const DetectionParams& p, SceneGraph& g) {
  const Component& h = comps[std::size_t(g.main)];
  for (int o : g.components) {
    const Component& k = comps[std::size_t(o)];
    if (k.type != ComponentType::Vertical || topOf(k.box) - h.height > p.rise_height - kRiseSlack) continue;
    Eigen::Vector2f n = k.normal.head<2>();
    if (n.norm() < 1e-6f) continue;
    n.normalize();
    if (n.dot((scene.origin - k.center).head<2>()) < 0) n = -n;  // the face the sensor sees
    if (n.dot((h.center - k.center).head<2>()) >= p.inner_face) g.inner_faces.push_back(o);
  }
}

/// The occluders of graph g, and the parts of its H occluders. An H is no occluder (a table's top
/// in front of a couch is another piece, and a surface at the H's height goes on beyond it) -- but
/// for one smaller than the H that rises above it (occluder-parts, a decision of ours,
/// docs/DETECTION.md): a couch seen from the end of an arm has the arm's top in front of its seat.
/// The parts of an H occluder (the arm's side, the backrest's top beside it) are the piece's too:
/// what the seat's graph would hold if the arm did not hide the seat's end.
void findOccluders(const Cloud& scene, const DetectionResult& r, const std::vector<int>& owner,
                   const DetectionParams& p, SceneGraph& g) {
  const std::vector<Component>& comps = r.components;
  const std::size_t c = std::size_t(g.main);
  std::vector<int> skip = g.components;
  skip.insert(skip.end(), g.resting.begin(), g.resting.end());
  const float rises = comps[c].height + p.rise_height - kRiseSlack;
  for (std::size_t o = 0; o < comps.size(); ++o)
    if (r.wall[o] || o == c ||
        (comps[o].type == ComponentType::Horizontal &&
         (!p.occluder_parts || comps[o].area >= comps[c].area || comps[o].height < rises)))
      skip.push_back(int(o));
  g.occluders = occludersOf(scene, comps, owner, int(c), skip, p);
  for (int o : g.occluders) {
    if (comps[std::size_t(o)].type != ComponentType::Horizontal) continue;
    for (const Edge& e : r.adjacency) {
      const int q = e.a == o ? e.b : e.b == o ? e.a : -1;
      auto in = [q](const std::vector<int>& v) { return std::find(v.begin(), v.end(), q) != v.end(); };
      if (q >= 0 && q != int(c) && !r.wall[std::size_t(q)] && !in(g.components) && !in(g.resting) && !in(g.occluders) &&
          !in(g.occluder_parts))
        g.occluder_parts.push_back(q);
    }
  }
  std::sort(g.occluder_parts.begin(), g.occluder_parts.end());
}

/// Scene graphs (chapter 6, r.graphs): each H component with the components adjacent to it (those
/// lying on it apart), its outline seen whole, its inner faces and occluders.
void buildSceneGraphs(const Cloud& scene, const DetectionParams& p, DetectionResult& r) {
  const std::vector<Component>& comps = r.components;
  r.graphs.clear();
  // Which component holds each scene point (the outlines' and occluders' tests): a per-thread
  // buffer, all -1 between calls (only the components' points are set, and reset after).
  thread_local std::vector<int> owner_buffer;
  std::vector<int>& owner = owner_buffer;
  // The outline (seen whole) serves the whole-fit rule and rise-required.
  const bool outlines = (p.whole_fit > 0 || p.rise_required) && scene.organized(),
             occluders = p.occluder_reach > 0 && scene.organized();
  const bool image = outlines || occluders;  // the owner map is needed
  if (image && owner.size() != scene.size()) owner.assign(scene.size(), -1);
  // (Every component's points: freeOutline looks at the H ones, the occluders at all of them.)
  if (image)
    for (std::size_t c = 0; c < comps.size(); ++c)
      for (int i : comps[c].indices) owner[std::size_t(i)] = int(c);
  for (std::size_t c = 0; c < comps.size(); ++c) {
    if (comps[c].type != ComponentType::Horizontal) continue;
    SceneGraph g;
    g.main = int(c);
    if (outlines) g.free_outline = freeOutline(scene, comps, owner, int(c));
    if (scene.organized() && !comps[c].indices.empty()) g.border_px = borderDistance(scene, comps[c]);
    for (const Edge& e : r.adjacency) {
      const int other = e.a == int(c) ? e.b : e.b == int(c) ? e.a : -1;
      if (other < 0 || r.wall[std::size_t(other)]) continue;
      (liesOn(scene, comps[std::size_t(other)], comps[c], p) ? g.resting : g.components).push_back(other);
    }
    std::sort(g.components.begin(), g.components.end());
    std::sort(g.resting.begin(), g.resting.end());
    if (p.inner_face > 0 && scene.organized()) findInnerFaces(scene, comps, p, g);
    if (occluders) findOccluders(scene, r, owner, p, g);
    r.graphs.push_back(g);
  }
  if (image)
    for (const Component& k : comps)
      for (int i : k.indices) owner[std::size_t(i)] = -1;
}

/// Every graph against every model (r.comparisons), and per graph the best model by graph score
/// (>= detection-threshold; -1 none). Whose are an H occluder's parts (a decision of ours,
/// docs/DETECTION.md)? Where no H occluder of a graph is detected as a piece itself, its parts are
/// the graph's piece's (own_parts), and the graph is compared again: a couch's arm top is no piece,
/// and the back beside it rises above the seat as the couch's back does. A chest's top in front of
/// a centre table is a chest, and its front is the chest's.
std::vector<int> compareGraphs(const ModelLibrary& lib, const DetectionParams& p, DetectionResult& r) {
  r.comparisons.assign(r.graphs.size(), {});
  std::vector<int> best_model(r.graphs.size(), -1);
  auto compareGraph = [&](std::size_t gi) {
    int& best = best_model[gi];
    best = -1;
    r.comparisons[gi].clear();
    for (std::size_t m = 0; m < lib.models.size(); ++m) {
      ModelComparison mc = compareWithModel(r.components, r.graphs[gi], lib.models[m].graph, p);
      mc.model = int(m);
      mc.decision = mc.score;
      r.comparisons[gi].push_back(mc);
      if (mc.best < 0 || mc.score < p.detection_threshold) continue;
      if (best < 0 || mc.score > r.comparisons[gi][std::size_t(best)].score) best = int(m);
    }
  };
  for (std::size_t gi = 0; gi < r.graphs.size(); ++gi) compareGraph(gi);
  if (!p.rise_rules_out) return best_model;
  std::vector<int> graph_of(r.components.size(), -1);
  for (std::size_t gi = 0; gi < r.graphs.size(); ++gi) graph_of[std::size_t(r.graphs[gi].main)] = int(gi);
  for (std::size_t gi = 0; gi < r.graphs.size(); ++gi) {
    SceneGraph& g = r.graphs[gi];
    if (g.occluder_parts.empty()) continue;
    g.own_parts = std::none_of(g.occluders.begin(), g.occluders.end(), [&](int o) {
      return graph_of[std::size_t(o)] >= 0 && best_model[std::size_t(graph_of[std::size_t(o)])] >= 0;
    });
    if (g.own_parts) compareGraph(gi);
  }
  return best_model;
}

/// The main node of a piece is its largest H (METHOD.md): an H whose graph shares a component with
/// the graph of a larger H that is detected as a piece (a couch's arm top shares the arm with the
/// seat) is a secondary surface of that piece and starts no detection (secondary_to). A larger H
/// that is no piece at all (a couch's sloping back cushion) does not silence the seat.
void markSecondary(const std::vector<int>& best_model, DetectionResult& r) {
  const std::vector<Component>& comps = r.components;
  for (SceneGraph& g : r.graphs)
    for (std::size_t oi = 0; oi < r.graphs.size(); ++oi) {
      const SceneGraph& o = r.graphs[oi];
      if (&o == &g || best_model[oi] < 0 || comps[std::size_t(o.main)].area <= comps[std::size_t(g.main)].area)
        continue;
      const bool touches = std::find(o.components.begin(), o.components.end(), g.main) != o.components.end();
      bool shares = touches;
      for (int c : g.components)
        shares = shares || std::find(o.components.begin(), o.components.end(), c) != o.components.end();
      if (shares && (g.secondary_to < 0 || comps[std::size_t(o.main)].area > comps[std::size_t(g.secondary_to)].area))
        g.secondary_to = o.main;
    }
}

/// A detection per graph with a best model that is no secondary surface, best decision first.
std::vector<Detection> detectionsOf(const ModelLibrary& lib, const std::vector<int>& best_model,
                                    const DetectionResult& r) {
  std::vector<Detection> found;
  for (std::size_t gi = 0; gi < r.graphs.size(); ++gi) {
    const int best = best_model[gi];
    if (best < 0 || r.graphs[gi].secondary_to >= 0) continue;
    const ModelComparison& mc = r.comparisons[gi][std::size_t(best)];
    const SubgraphScore& ss = mc.subgraphs[std::size_t(mc.best)];
    Detection d;
    d.graph = int(gi);
    d.model = best;
    d.cls = lib.models[std::size_t(best)].cls;
    d.model_name = lib.models[std::size_t(best)].name;
    d.score = mc.score;
    d.decision = mc.decision;
    d.verification = mc.verification;
    d.subgraph = ss.name;
    d.assignment = ss.nodes;
    for (const NodeMatch& m : ss.nodes)
      if (m.component >= 0) d.components.push_back(m.component);
    d.box = boxOf(r.components, d.components);
    if (d.verification.done) d.box = facing(d.box, d.verification.front);
    found.push_back(std::move(d));
  }
  std::stable_sort(found.begin(), found.end(),
                   [](const Detection& a, const Detection& b) { return a.decision > b.decision; });
  return found;
}

/// Duplicates (r.suppressed; the rest r.detections): a detection sharing a component with a better
/// one, whose floor box overlaps a better one's by suppress_overlap (IoU), or whose main plane is
/// another fragment of a better one's (below), is the same piece seen through another H component.
void suppressDuplicates(const ModelLibrary& lib, const DetectionParams& p, std::vector<Detection>& found,
                        DetectionResult& r) {
  const std::vector<Component>& comps = r.components;
  r.detections.clear();
  r.suppressed.clear();
  for (Detection& d : found) {
    bool dup = false;
    for (const Detection& k : r.detections) {
      for (int c : d.components)
        dup = dup || std::find(k.components.begin(), k.components.end(), c) != k.components.end();
      dup = dup || floorIoU(d.box, k.box) >= p.suppress_overlap;
      // Fragments of one surface (a decision of ours, docs/DETECTION.md): a centre table's top cut
      // in two by something in front of it gives two H components with nothing between them, and
      // each can match the table. Same class, main planes at one height (merge-height), and the
      // two together no larger than the better one's model allows (main-fit): one piece.
      if (!dup && d.cls == k.cls && p.main_fit > 0) {
        const int hd = d.components.front(), hk = k.components.front();
        if (std::abs(comps[std::size_t(hd)].height - comps[std::size_t(hk)].height) <= p.merge_height) {
          const FurnitureGraph& model = lib.models[std::size_t(k.model)].graph;
          dup = !largerThanMain(boxOf(comps, {hd, hk}), model.node(model.mainNode())->box, p.main_fit);
        }
      }
    }
    (dup ? r.suppressed : r.detections).push_back(std::move(d));
  }
}

}  // namespace

void matchScene(const Cloud& scene, const ModelLibrary& lib, const DetectionParams& p, const ExtractionParams& ep,
                DetectionResult& r) {
  validateParams(DetectionParams::describe(), &p);
  validateParams(VerifyParams::describe(), &p.verification);
  const auto t0 = Clock::now();
  // H fragments: adjacent H components at one height are one surface that something in front of
  // it cut (the models' graphs are built the same way, buildGraph).
  // A sparse cloud's merged fragments: area_cell times the extraction's grid scale (half the spacing
  // the components' own area cell is: an open defect, docs/EXTRACTION.md "Sparse clouds").
  MergedComponents merged = mergeSurfaceFragments(scene, r.extraction.components, p.adjacency_distance, p.merge_height,
                                                  ep.area_cell * r.extraction.grid_scale);
  r.components = std::move(merged.components);
  r.merged_from = std::move(merged.merged_from);
  r.adjacency = std::move(merged.edges);
  markWalls(p, r);
  buildSceneGraphs(scene, p, r);
  r.timings.graphs_ms = msSince(t0);
  const auto t1 = Clock::now();
  std::vector<int> best_model = compareGraphs(lib, p, r);
  r.timings.verify_ms = 0;
  if (p.verify) {
    const auto tv = Clock::now();
    verifyGraphs(scene, lib, p, r, best_model);
    r.timings.verify_ms = msSince(tv);
  }
  markSecondary(best_model, r);
  std::vector<Detection> found = detectionsOf(lib, best_model, r);
  suppressDuplicates(lib, p, found, r);
  r.timings.match_ms = msSince(t1);
  r.timings.total_ms = r.timings.extract_ms + r.timings.graphs_ms + r.timings.match_ms;
}

DetectionResult detectFurniture(const Cloud& scene, const ModelLibrary& lib, const DetectionParams& p,
                                const ExtractionParams& ep, Progress* progress) {
  validateParams(DetectionParams::describe(), &p);
  DetectionResult r;
  const auto t0 = Clock::now();
  r.extraction = extractComponents(scene, ep, progress);
  r.timings.extract_ms = msSince(t0);
  reportProgress(progress, 0.95, "matching");
  matchScene(scene, lib, p, ep, r);
  reportProgress(progress, 1.0, "done");
  return r;
}

}  // namespace fg
