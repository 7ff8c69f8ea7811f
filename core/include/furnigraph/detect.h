// Detection of furniture in a scene by graphs of geometric components (thesis chapter 6;
// METHOD.md "Detection"): every scene H component against every model's main node (Table 6.1),
// the candidates' scene graphs against the models' subgraphs (eq. 5.11, Table 6.2), the best model
// above a threshold, duplicates suppressed. Decisions the method leaves open: docs/DETECTION.md.
#pragma once

#include <string>
#include <vector>

#include "furnigraph/components.h"
#include "furnigraph/model.h"
#include "furnigraph/params.h"
#include "furnigraph/progress.h"
#include "furnigraph/similarity.h"
#include "furnigraph/verify.h"

namespace fg {

/// The models a detector compares with: every `*.fgm.json` of a folder.
struct ModelLibrary {
  std::vector<FurnitureModelFile> models;
  std::vector<std::string> files;  ///< one per model
  std::vector<ModelShape> shapes;  ///< one per model: its merged cloud, thinned (empty: no cloud, or not loaded)
  struct Problem {
    std::string file, message;  ///< message: the reader's one line ("FILE: nodes[3]...: ...")
  };
  std::vector<Problem> problems;  ///< broken files, skipped
  std::vector<Problem> warnings;  ///< models kept without a shape (their cloud missing or broken): not verified
};

/// Loads every *.fgm.json in `dir` (sorted by name). A broken file is listed in `problems` and
/// skipped. InputError when `dir` is not a readable folder or holds no model that loads. With
/// `shapes`, each model's merged cloud is read too (the verification's shape); a model whose cloud
/// is missing or broken keeps an empty shape and is listed in `warnings` with the reason.
ModelLibrary loadModelLibrary(const std::string& dir, bool shapes = false);

/// Reads the shape of every model of `lib` that has none yet (what loadModelLibrary does with
/// `shapes`): for a library loaded without them when verification is turned on later. `warnings`
/// lists the models still without one.
void loadModelShapes(ModelLibrary& lib);

struct DetectionParams {
  float candidate_threshold =
      0.7f;  ///< a scene H whose similarity to a main node reaches this is a candidate (Table 6.1)
  float detection_threshold = 0.5f;  ///< graph similarity a detection needs (eq. 5.11)
  float adjacency_distance = 0.15f;  ///< [m] components this close join a scene graph, H fragments this close merge
                                     ///< (the models' edges: 0.05 m)
  float wall_height = 1.6f;          ///< [m] V components reaching this high and ...
  float wall_length = 1.5f;          ///< [m] ... at least this long are walls: in no scene graph
  float min_area_share = 0.10f;      ///< the matched components' area must be this share of the subgraph's area
  float occluder_reach =
      0.5f;  ///< [m] a component hiding the H's edge within this floor distance joins its graph as optional (0: none)
  float occluder_share = 0.05f;  ///< ... if it hides at least this share of the H's outline
  bool occluder_parts =
      true;  ///< a smaller H rising above the H (an arm top before a seat) may occlude it too; its adjacent parts join
  float leg_foot =
      0.06f;  ///< [m] a leg whose foot is higher rules no subgraph out (a leg stands on the floor; 0: every leg does)
  float no_match_share =
      0.02f;  ///< a component of a type the subgraph lacks rules it out if it holds this share of the graph's area
  float no_match_share_h = 0.01f;  ///< the same for a scene H (an arm top 1.3 % of a couch's graph rules the beds out)
  float main_fit = 1.2f;  ///< a scene H larger than this times the model's main node + 5 cm rules the model out; 0: off
  float part_fit = 1.3f;  ///< a scene part larger than this times a node + 5 cm is no match for it; 0: off
  bool rise_rules_out =
      true;  ///< a scene part rising above the main plane rules out a subgraph none of whose nodes rises
  bool rise_required =
      true;  ///< ... and a subgraph with a rising node is ruled out where nothing rises and the H is in view whole
  float inner_face = 0.10f;  ///< [m] a V below the H whose seen face looks at its centre from this far rules out
                             ///< subgraphs with none; 0: off
  float post_rise = 0.30f;   ///< [m] 2+ legs standing on the H and rising this far above it (a crib's bars) rule out
                             ///< subgraphs with no rising leg; 0: off
  float rise_height =
      0.10f;  ///< [m] a part whose top is this far above the main plane rises above it (a backrest); 0: off
  float whole_edge =
      0.7f;  ///< a scene H whose floor outline is at least this share (by length) its own edge is seen whole
  float whole_fit =
      0.65f;  ///< a whole scene H with a floor extent under this times a main node's rules that model out; 0: off
  float merge_height = 0.03f;  ///< [m] adjacent H components this close in height are one surface split by occlusion
  float rest_inside =
      0.75f;  ///< a component on a graph's H with this share of its points over it (rest-margin in) lies on it; 0: off
  float rest_margin = 0.05f;  ///< [m] "over it": inside the outline (convex hull) of the H's points by this (a backrest
                              ///< stands at the edge)
  float rest_layer = 0.08f;  ///< [m] an adjacent smaller H at most this far above a graph's H lies on it wherever it is
                             ///< (a pillow); 0: off
  float suppress_overlap =
      0.3f;                  ///< a detection whose floor box overlaps a better one's by this share (IoU) is a duplicate
  float zero_guard = 1e-3f;  ///< model features below this divide by it (eq. 5.3)
  bool verify = false;       ///< pose each surviving model and verify it against the sensor; the decision uses both
  float verify_weight =
      1.0f;  ///< the decision score: s_F - this x (the main node's seen-through share - verify-allowance)+ ...
  float verify_parts_weight = 0.0f;  ///< ... - this x (the other points' seen-through share - verify-allowance)+ ...
  float verify_allowance = 0.15f;    ///< ... the seen-through share a true piece shows (pose error, thin parts)
  float verify_intrusion_weight =
      0.5f;  ///< ... - this x (the intruding share of the scene points inside the posed model - the next)+
  float verify_intrusion_allowance = 0.15f;  ///< ... the share a true piece shows (things under it, pose error)
  bool verify_without_sensor =
      true;  ///< a world-frame cloud (no sensor): fit the models to its points, count what intrudes
  /// With verify: a subgraph a rule rules out still counts, its score less the rule's cost (1: a
  /// veto), one per RuleBit in its order. Fitted on the tune split; 0 where the ablation on the
  /// validation split found that the rule does not earn its place (docs/DETECTION.md).
  float cost_no_match = 0.05f, cost_rise_rules_out = 0.0f, cost_inner_face = 0.0f, cost_posts = 0.0f,
        cost_rise_required = 0.0f, cost_main_fit = 1.0f, cost_whole_fit = 0.1f, cost_area_share = 0.1f;
  float ruleCost(unsigned rules) const;  ///< the sum of the costs of `rules`; >= 1: ruled out
  float unmatched_weight =
      0.0f;  ///< with verify: the score drops by this x the graph's area share no node took inside the posed model
  VerifyParams verification;  ///< the verification's own parameters (VerifyParams::describe)

  static std::vector<ParamSpec> describe();
};

/// A scene graph (chapter 6): a scene H component and the components adjacent to it.
struct SceneGraph {
  int main = -1;  ///< index into the scene's components
  std::vector<int>
      components;  ///< adjacent components (indices into DetectionResult::components), ascending; walls excluded
  std::vector<int> resting;    ///< adjacent components lying on the main H (a book, a box): in no comparison, ascending
  std::vector<int> occluders;  ///< not adjacent, but hiding the main H's edge from near it: matched if they fit a node,
                               ///< never against it
  std::vector<int> occluder_parts;  ///< adjacent to an H occluder (an arm's side beside its top), not to the main H:
                                    ///< optional like occluders
  bool own_parts =
      false;  ///< no H occluder is detected as a piece of its own: the parts' rise rules out like the H's own parts
  std::vector<int>
      inner_faces;  ///< adjacent V's below the H whose seen face looks at its centre (a desk's side panel), ascending
  int secondary_to = -1;  ///< >= 0: the larger H of the same piece (they share a component); no detection starts here
  float free_outline =
      -1;  ///< share (by length) of the main H's floor outline that is its own edge in the image; -1: unknown
  int border_px = -1;  ///< organized scene: the main H's pixels' least distance to the image's border [px]; -1: unknown
};

/// One model node matched by a scene component in a subgraph comparison.
struct NodeMatch {
  int node = -1;                   ///< model node id
  int component = -1;              ///< scene component index, -1: no scene component for this node
  float weight = 0.0f;             ///< w_F of the node in the subgraph (§5.3.3)
  ComponentSimilarity similarity;  ///< s_Gc (zero when unmatched)
};

/// The rules that may rule a subgraph out (docs/DETECTION.md): bits of SubgraphScore::rules.
enum RuleBit : unsigned {
  kRuleNoMatch = 1u << 0,       ///< a scene component of a type the subgraph has no node of (Table 6.2)
  kRuleRiseRulesOut = 1u << 1,  ///< a scene part rises above the plane, no node does
  kRuleInnerFace = 1u << 2,     ///< a face below the plane looks at its centre, no node does
  kRulePosts = 1u << 3,         ///< posts stand on the plane, no leg of the subgraph rises
  kRuleRiseRequired = 1u << 4,  ///< a node rises, nothing of a plane in view whole does
  kRuleMainFit = 1u << 5,       ///< the scene plane is larger than the main node
  kRuleWholeFit = 1u << 6,      ///< the scene plane is seen whole and smaller than the main node
  kRuleAreaShare = 1u << 7,     ///< the scene shows too small a share of the subgraph's area
};
constexpr int kRuleCount = 8;
const char* ruleName(int bit_index);  ///< "no-match", "rise-rules-out", ... (the cost parameters' names)

/// One subgraph of a model against a scene graph (eq. 5.11).
struct SubgraphScore {
  int subgraph = -1;
  std::string name;              ///< "front_left+front_right"
  float score = 0.0f;            ///< s_F = Σ w_j s_j
  float area_share = 0.0f;       ///< matched scene components' area / the subgraph's nodes' area
  std::string rejection;         ///< non-empty: ruled out ("no match for leg"): the first rule's text
  unsigned rules = 0;            ///< every rule that rules it out (RuleBit)
  std::vector<NodeMatch> nodes;  ///< every node of the subgraph, the main node first
  std::vector<int> unmatched;    ///< scene components of the graph no node took
};

/// A scene graph against one model: Table 6.1's entry and, for candidates, Table 6.2's rows.
struct ModelComparison {
  int model = -1;                        ///< index into the library
  ComponentSimilarity main;              ///< the scene H against the model's main node (Table 6.1)
  bool candidate = false;                ///< main.s >= candidate_threshold
  std::vector<SubgraphScore> subgraphs;  ///< candidates only: one per subgraph
  int best = -1;              ///< index into subgraphs of the best one not ruled out (with verify: the best by
                              ///< score less its rules' costs, which may be ruled out), -1 none
  float score = 0.0f;         ///< the best subgraph's score (0 if none)
  std::string rejection;      ///< why no subgraph counts, when every one is ruled out
  Verification verification;  ///< with DetectionParams::verify: the posed model against the sensor
  float decision = 0.0f;  ///< the decision score: `score`; with verify less the rules' costs and what the sensor says
};

struct Detection {
  int graph = -1;  ///< index into DetectionResult::graphs
  int model = -1;  ///< index into the library
  std::string cls, model_name;
  float score = 0.0f;                 ///< graph similarity of the best subgraph
  float decision = 0.0f;              ///< the decision score (`score` without verify)
  Verification verification;          ///< the posed model against the sensor (done: false when not verified)
  std::string subgraph;               ///< its name
  std::vector<NodeMatch> assignment;  ///< model node -> scene component
  std::vector<int> components;        ///< the matched scene components (main first)
  /// Around the matched components' own boxes (z from the lowest to the highest); yaw in (-90, 90]
  /// deg. Verified: in the piece's frame, yaw with the front facing (sin yaw, -cos yaw) and size =
  /// [width, depth, height].
  OrientedBox box;
};

struct DetectionTimings {
  double extract_ms = 0, graphs_ms = 0, match_ms = 0, total_ms = 0;
  double verify_ms = 0;  ///< of match_ms: the verification (DetectionParams::verify)
};

struct DetectionResult {
  ExtractionResult extraction;  ///< the scene's components and their intermediate products
  /// The components the scene graphs use: the extraction's, with adjacent H components at one
  /// height (a table top cut in pieces by a chair in front of it) merged into one.
  std::vector<Component> components;
  std::vector<std::vector<int>> merged_from;              ///< per component: the extraction's component ids it holds
  std::vector<Edge> adjacency;                            ///< between components (indices into `components`)
  std::vector<char> wall;                                 ///< per component: a wall, in no scene graph
  std::vector<SceneGraph> graphs;                         ///< one per scene H component
  std::vector<std::vector<ModelComparison>> comparisons;  ///< [graph][model]
  std::vector<Detection> detections;                      ///< best first
  std::vector<Detection> suppressed;                      ///< duplicates of a better detection
  DetectionTimings timings;
};

/// Extracts the components of a levelled scene and detects furniture in it.
DetectionResult detectFurniture(const Cloud& scene, const ModelLibrary& library, const DetectionParams& params = {},
                                const ExtractionParams& extraction = {}, Progress* progress = nullptr);

/// Everything after the extraction (merging, scene graphs, similarities, detections) on
/// `result.extraction`: what a change of a threshold re-runs. `extraction` gives the area grid.
void matchScene(const Cloud& scene, const ModelLibrary& library, const DetectionParams& params,
                const ExtractionParams& extraction, DetectionResult& result);

/// Everything one scene's detection computed, as JSON text: the components, Table 6.1 (every scene
/// graph against every model's main node) and 6.2 (the candidates' subgraphs, node by node), the
/// detections and the suppressed duplicates. `furnigraph-cli detect --json` writes one per scene;
/// the inspector exports the same.
std::string sceneReportJson(const std::string& file, const std::string& level_summary, const DetectionResult& result,
                            const ModelLibrary& library);

/// Share of the floor outline of H component `c` (the convex hull of its outline pixels' points),
/// by length, that is the surface's own edge in an organized scene's image (the whole-fit and
/// rise-required rules): the pixel beside the image outline holds a return neither nearer the
/// sensor (`scene.origin`) by more than `margin` (an occluder; a V or leg that reaches no higher
/// than the plane + `margin`, a face hanging from its edge, is no occluder) nor in another H
/// component within `margin` of its height (the surface goes on beyond it). Each stretch of the
/// floor outline takes the verdict of the outline pixel nearest it. `owner`: per scene point, the
/// component holding it or -1. Beside a pixel without a return, the first pixel with one up to
/// 3 px further decides (none: the step does not count); the image border counts as hidden (the
/// frame cuts the surface). -1 when the scene is not organized or nothing counts.
float freeOutline(const Cloud& scene, const std::vector<Component>& components, const std::vector<int>& owner, int c,
                  float margin = 0.03f);

/// Compares a scene graph with one model (Table 6.1 entry and, if a candidate, every subgraph).
ModelComparison compareWithModel(const std::vector<Component>& components, const SceneGraph& graph,
                                 const FurnitureGraph& model, const DetectionParams& params);

}  // namespace fg
