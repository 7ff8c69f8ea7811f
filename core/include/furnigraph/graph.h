// The furniture graph (thesis §5.2, §5.3; METHOD.md "The furniture graph", "Similarity and weights"):
// nodes are geometric components, edges join adjacent ones, one main node, opposite-side pairs,
// four quadrant subgraphs (partial views) with their node weights.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "furnigraph/components.h"
#include "furnigraph/params.h"

namespace fg {

/// The three features the similarity uses (§5.1.1), or their uncertainties ε (§5.3.2).
struct Features {
  float height = 0.0f;
  float height_std = 0.0f;
  float area = 0.0f;
};

/// Feature weights of one component type (Table 5.1).
struct FeatureWeights {
  float height = 0.0f, height_std = 0.0f, area = 0.0f;
};

/// Table 5.1 as printed (H sums to 1.05; see METHOD.md).
std::array<FeatureWeights, 3> defaultFeatureWeights();  ///< indexed by ComponentType

struct Node {
  int id = 0;
  ComponentType type = ComponentType::Horizontal;
  std::string label;  ///< "seat", "leg_0", ... (user-editable)
  bool main = false;
  Features features;
  Features uncertainty;  ///< ε per feature (§5.3.2)
  Eigen::Vector3f center = Eigen::Vector3f::Zero();
  Eigen::Vector3f normal =
      Eigen::Vector3f::UnitZ();  ///< V: outward: towards the sensors that saw it, else away from the furniture's centre
  Eigen::Vector3f eigenvalues = Eigen::Vector3f::Zero();
  Eigen::Matrix3f eigenvectors = Eigen::Matrix3f::Identity();
  OrientedBox box;
  std::size_t points = 0;
  /// Its points in the cloud the graph was built from (in memory only, not in the model file; the
  /// workbench draws them). Shared: copies of a graph (undo snapshots) do not copy the points.
  std::shared_ptr<const std::vector<int>> indices;
};

struct Edge {
  int a = 0, b = 0;
  bool operator==(const Edge& o) const { return a == o.a && b == o.b; }
};

/// The four viewing quadrants around the front direction (Fig. 5.3).
enum class Quadrant { FrontLeft, FrontRight, BackLeft, BackRight };
const char* quadrantName(Quadrant q);  ///< "front_left", ...

/// A partial view (§5.2.2): the nodes visible from one or more quadrants, with its own weights (§5.3.3).
struct Subgraph {
  std::vector<Quadrant> quadrants;  ///< identical subgraphs collapse into one
  std::vector<int> nodes;           ///< node ids, ascending
  std::vector<float> weights;       ///< one per node: its share of the subgraph's area
  std::string name() const;         ///< "front_left+front_right"
};

struct FurnitureGraph {
  std::vector<Node> nodes;
  std::vector<Edge> edges;                         ///< a < b, sorted
  std::vector<std::pair<int, int>> opposite;       ///< node id pairs, first < second
  Eigen::Vector2f front = Eigen::Vector2f(0, -1);  ///< the direction the furniture's front faces (xy, unit)
  std::vector<float> weights;                      ///< whole graph: one per node, its share of the total area
  std::vector<Subgraph> subgraphs;
  std::array<FeatureWeights, 3> feature_weights = defaultFeatureWeights();

  const Node* node(int id) const;
  int mainNode() const;  ///< id of the main node, -1 if none
};

struct GraphParams {
  float adjacency_distance = 0.05f;  ///< [m] point sets this close are adjacent (an edge)
  float merge_height = 0.03f;  ///< [m] adjacent H components this close in height are one node (mergeSurfaceFragments)
  float area_cell = 0.01f;     ///< [m] grid cell of a merged node's area (as the extraction's area-cell)
  float opposite_angle_deg = 150.0f;  ///< [deg] V planes whose outward normals are at least this far apart are opposite
  float default_height_eps = 0.02f;   ///< [m] ε of height when it cannot be measured
  float default_std_eps = 0.01f;      ///< [m] ε of height_std
  float default_area_eps = 0.10f;     ///< ε of area, as a share of the node's area

  static std::vector<ParamSpec> describe();
};

/// Adjacency (§5.2.1, METHOD.md): the pairs (a < b, indices into `components`) whose point sets
/// come within `distance` of each other. Used for model graphs and for the scene graphs of detection.
std::vector<Edge> componentEdges(const Cloud& cloud, const std::vector<Component>& components, float distance);

/// Components with adjacent H fragments merged (mergeSurfaceFragments).
struct MergedComponents {
  std::vector<Component> components;          ///< ids renumbered 0..n-1
  std::vector<std::vector<int>> merged_from;  ///< per component: the input indices it holds
  std::vector<Edge> edges;                    ///< adjacency between the merged components
};

/// Adjacent H components whose heights differ by at most `max_height_difference` are one surface
/// cut in pieces (by something in front of it, or the extraction's region test at its edges): they
/// become one component, features recomputed (`area_cell`). The edges come from the parts'.
MergedComponents mergeSurfaceFragments(const Cloud& cloud, const std::vector<Component>& components,
                                       float adjacency_distance, float max_height_difference, float area_cell);

/// Builds the graph of the components of a (merged, segmented) cloud: H fragments merged
/// (mergeSurfaceFragments), nodes, adjacency edges, the main node (the largest H), suggested
/// opposite pairs, default uncertainties, then subgraphs and weights (updateSubgraphs).
/// `seen_from`, when given, holds for every point of `cloud` the position of the sensor that saw
/// it: a V plane's outward normal then faces the sensors that saw most of its points (a couch's
/// backrest shows its inner face to the front), and points away from the furniture's centre only
/// where its points were seen from both sides in like numbers (a thin headboard).
FurnitureGraph buildGraph(const Cloud& cloud, const std::vector<Component>& components, const Eigen::Vector2f& front,
                          const GraphParams& params = {}, const std::vector<Eigen::Vector3f>* seen_from = nullptr);

/// Recomputes the quadrant subgraphs (§5.2.2) and all node weights (§5.3.3) from the nodes, the
/// opposite pairs and the front direction; call it after every edit.
void updateSubgraphs(FurnitureGraph& graph);

/// Node weights: each node's share of the total area of `nodes` (§5.3.3, Tables 5.2 and 5.3).
std::vector<float> areaWeights(const FurnitureGraph& graph, const std::vector<int>& nodes);

}  // namespace fg
