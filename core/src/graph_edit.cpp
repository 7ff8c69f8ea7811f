// Graph edits (furnigraph/graph_edit.h; docs/AUTHORING.md "Editing a model").
#include "furnigraph/graph_edit.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "furnigraph/error.h"

namespace fg {
namespace {

[[noreturn]] void bad(const std::string& what) {
  throw InputError("graph", what);
}

Node& nodeRef(FurnitureGraph& g, int id) {
  for (Node& n : g.nodes)
    if (n.id == id) return n;
  bad("no node " + std::to_string(id));
}

std::pair<int, int> ordered(int a, int b) {
  return a < b ? std::pair{a, b} : std::pair{b, a};
}

/// Renumbers the nodes 0..n-1 in their order and remaps edges and opposite pairs (dropping pairs
/// that lost a node or became self-pairs, and duplicates).
void renumber(FurnitureGraph& g) {
  std::vector<int> map;
  for (const Node& n : g.nodes) map.resize(std::max<std::size_t>(map.size(), std::size_t(n.id) + 1), -1);
  for (std::size_t k = 0; k < g.nodes.size(); ++k) map[std::size_t(g.nodes[k].id)] = int(k), g.nodes[k].id = int(k);
  auto remap = [&](int id) { return id >= 0 && std::size_t(id) < map.size() ? map[std::size_t(id)] : -1; };
  std::vector<Edge> edges;
  for (const Edge& e : g.edges) {
    const int a = remap(e.a), b = remap(e.b);
    if (a < 0 || b < 0 || a == b) continue;
    const auto [lo, hi] = ordered(a, b);
    edges.push_back({lo, hi});
  }
  std::sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) {
    return std::pair{x.a, x.b} < std::pair{y.a, y.b};
  });
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  g.edges = edges;
  std::vector<std::pair<int, int>> opp;
  for (const auto& [x, y] : g.opposite) {
    const int a = remap(x), b = remap(y);
    if (a < 0 || b < 0 || a == b) continue;
    opp.push_back(ordered(a, b));
  }
  std::sort(opp.begin(), opp.end());
  opp.erase(std::unique(opp.begin(), opp.end()), opp.end());
  g.opposite = opp;
}

/// The largest H node other than `except`, -1 if none.
int largestHorizontal(const FurnitureGraph& g, int except) {
  int best = -1;
  float area = -1;
  for (const Node& n : g.nodes)
    if (n.id != except && n.type == ComponentType::Horizontal && n.features.area > area)
      best = n.id, area = n.features.area;
  return best;
}

void checkFeatures(const Features& f, const std::string& what) {
  for (float v : {f.height, f.height_std, f.area})
    if (!std::isfinite(v) || v < 0) bad(what + ": every value must be a finite number >= 0");
}

}  // namespace

void setNodeType(FurnitureGraph& g, int id, ComponentType type) {
  Node& n = nodeRef(g, id);
  if (n.type == type) return;
  if (n.main) {
    const int other = largestHorizontal(g, id);
    if (other < 0) bad("node " + std::to_string(id) + " is the only horizontal node: the main node must be horizontal");
    n.main = false;
    nodeRef(g, other).main = true;
  }
  n.type = type;
  if (type != ComponentType::Vertical)  // opposite pairs are of V planes
    g.opposite.erase(std::remove_if(g.opposite.begin(), g.opposite.end(),
                                    [&](const auto& p) { return p.first == id || p.second == id; }),
                     g.opposite.end());
  updateSubgraphs(g);
}

void setMainNode(FurnitureGraph& g, int id) {
  Node& n = nodeRef(g, id);
  if (n.type != ComponentType::Horizontal)
    bad("node " + std::to_string(id) + " is not horizontal: the main node must be");
  for (Node& m : g.nodes) m.main = false;
  n.main = true;
  updateSubgraphs(g);
}

void setNodeLabel(FurnitureGraph& g, int id, const std::string& label) {
  nodeRef(g, id).label = label;
}

bool toggleEdge(FurnitureGraph& g, int a, int b) {
  nodeRef(g, a), nodeRef(g, b);
  if (a == b) bad("an edge joins two different nodes");
  const auto [lo, hi] = ordered(a, b);
  const Edge e{lo, hi};
  auto it = std::find(g.edges.begin(), g.edges.end(), e);
  bool present;
  if (it != g.edges.end()) {
    g.edges.erase(it);
    present = false;
  } else {
    g.edges.insert(std::upper_bound(g.edges.begin(), g.edges.end(), e,
                                    [](const Edge& x, const Edge& y) {
                                      return std::pair{x.a, x.b} < std::pair{y.a, y.b};
                                    }),
                   e);
    present = true;
  }
  updateSubgraphs(g);
  return present;
}

bool toggleOpposite(FurnitureGraph& g, int a, int b) {
  const Node& na = nodeRef(g, a);
  const Node& nb = nodeRef(g, b);
  if (a == b) bad("an opposite pair is of two different nodes");
  if (na.type != ComponentType::Vertical || nb.type != ComponentType::Vertical)
    bad("opposite pairs are of vertical planes (nodes " + std::to_string(a) + " and " + std::to_string(b) + ")");
  const auto p = ordered(a, b);
  auto it = std::find(g.opposite.begin(), g.opposite.end(), p);
  bool present;
  if (it != g.opposite.end()) {
    g.opposite.erase(it);
    present = false;
  } else {
    g.opposite.insert(std::upper_bound(g.opposite.begin(), g.opposite.end(), p), p);
    present = true;
  }
  updateSubgraphs(g);
  return present;
}

void setFront(FurnitureGraph& g, const Eigen::Vector2f& front) {
  if (!front.allFinite() || front.norm() < 1e-6f) bad("the front direction must be a finite, non-zero xy vector");
  g.front = front.normalized();
  updateSubgraphs(g);
}

void removeNode(FurnitureGraph& g, int id) {
  Node& n = nodeRef(g, id);
  if (n.main) {
    const int other = largestHorizontal(g, id);
    if (other < 0)
      bad("node " + std::to_string(id) + " is the main node and no other horizontal node can take its place");
    nodeRef(g, other).main = true;
  }
  g.nodes.erase(std::find_if(g.nodes.begin(), g.nodes.end(), [&](const Node& m) { return m.id == id; }));
  renumber(g);
  updateSubgraphs(g);
}

int mergeNodes(FurnitureGraph& g, int a, int b) {
  if (a == b) bad("a node cannot be merged with itself");
  Node& na = nodeRef(g, a);
  const Node nb = nodeRef(g, b);
  if (na.type != nb.type)
    bad(std::string("nodes of different types cannot be merged (") + componentTypeName(na.type) + " and " +
        componentTypeName(nb.type) + ")");
  // Points-weighted pooling; with no point counts (hand-made models) the areas weigh.
  double wa = double(na.points), wb = double(nb.points);
  if (wa + wb <= 0) wa = na.features.area, wb = nb.features.area;
  if (wa + wb <= 0) wa = wb = 1;
  const double s = wa + wb, fa = wa / s, fb = wb / s;
  const double ha = na.features.height, hb = nb.features.height;
  const double h = fa * ha + fb * hb;
  const double sa = na.features.height_std, sb = nb.features.height_std;
  const double var = fa * (sa * sa + (ha - h) * (ha - h)) + fb * (sb * sb + (hb - h) * (hb - h));
  na.features.height = float(h);
  na.features.height_std = float(std::sqrt(std::max(0.0, var)));
  na.features.area += nb.features.area;
  na.uncertainty.height = std::max(na.uncertainty.height, nb.uncertainty.height);
  na.uncertainty.height_std = std::max(na.uncertainty.height_std, nb.uncertainty.height_std);
  na.uncertainty.area += nb.uncertainty.area;
  na.center = (float(fa) * na.center + float(fb) * nb.center).eval();
  na.points += nb.points;
  if (na.indices || nb.indices) {
    auto all = std::make_shared<std::vector<int>>();
    if (na.indices) all->insert(all->end(), na.indices->begin(), na.indices->end());
    if (nb.indices) all->insert(all->end(), nb.indices->begin(), nb.indices->end());
    na.indices = std::move(all);
  }
  na.main = na.main || nb.main;
  // The union of the two boxes, in a's box frame.
  const float c = std::cos(na.box.yaw), sn = std::sin(na.box.yaw);
  const Eigen::Matrix2f R = (Eigen::Matrix2f() << c, -sn, sn, c).finished();
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = Eigen::Vector3f::Constant(-1e30f);
  const OrientedBox* boxes[2] = {&na.box, &nb.box};
  for (const OrientedBox* box : boxes) {
    const float bc = std::cos(box->yaw), bs = std::sin(box->yaw);
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3f half(k & 1 ? 0.5f : -0.5f, k & 2 ? 0.5f : -0.5f, k & 4 ? 0.5f : -0.5f);
      const Eigen::Vector3f local = half.cwiseProduct(box->size);
      const Eigen::Vector2f world =
          box->center.head<2>() + Eigen::Vector2f(bc * local.x() - bs * local.y(), bs * local.x() + bc * local.y());
      const Eigen::Vector2f in_a = R.transpose() * (world - na.box.center.head<2>());
      const Eigen::Vector3f p(in_a.x(), in_a.y(), box->center.z() + local.z());
      lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    }
  }
  const Eigen::Vector2f mid = R * Eigen::Vector2f(0.5f * (lo.x() + hi.x()), 0.5f * (lo.y() + hi.y()));
  na.box.center = Eigen::Vector3f(na.box.center.x() + mid.x(), na.box.center.y() + mid.y(), 0.5f * (lo.z() + hi.z()));
  na.box.size = hi - lo;
  // b's relations become a's.
  for (Edge& e : g.edges) {
    if (e.a == b) e.a = a;
    if (e.b == b) e.b = a;
    if (e.a > e.b) std::swap(e.a, e.b);
  }
  for (auto& [x, y] : g.opposite) {
    if (x == b) x = a;
    if (y == b) y = a;
    if (x > y) std::swap(x, y);
  }
  g.nodes.erase(std::find_if(g.nodes.begin(), g.nodes.end(), [&](const Node& m) { return m.id == b; }));
  const int before = int(std::count_if(g.nodes.begin(), g.nodes.end(), [&](const Node& m) { return m.id < a; }));
  renumber(g);
  updateSubgraphs(g);
  return before;
}

void setUncertainty(FurnitureGraph& g, int id, const Features& eps) {
  Node& n = nodeRef(g, id);
  checkFeatures(eps, "the uncertainty of node " + std::to_string(id));
  n.uncertainty = eps;
}

void setFeatureWeights(FurnitureGraph& g, ComponentType type, const FeatureWeights& w) {
  checkFeatures({w.height, w.height_std, w.area}, std::string("the feature weights of ") + componentTypeName(type));
  g.feature_weights[std::size_t(type)] = w;
}

void setNodeWeight(FurnitureGraph& g, int subgraph, int node, float w) {
  if (!std::isfinite(w) || w < 0 || w > 1) bad("a node weight is a number in [0, 1]");
  std::vector<float>* weights = nullptr;
  std::vector<int> ids;
  if (subgraph < 0) {
    weights = &g.weights;
    for (const Node& n : g.nodes) ids.push_back(n.id);
  } else {
    if (std::size_t(subgraph) >= g.subgraphs.size()) bad("no subgraph " + std::to_string(subgraph));
    weights = &g.subgraphs[std::size_t(subgraph)].weights;
    ids = g.subgraphs[std::size_t(subgraph)].nodes;
  }
  if (weights->size() != ids.size()) bad("the weights do not match the nodes; rebuild the subgraphs");
  const auto pos = std::find(ids.begin(), ids.end(), node);
  if (pos == ids.end()) bad("node " + std::to_string(node) + " is not in this subgraph");
  const std::size_t k = std::size_t(pos - ids.begin());
  double rest = 0;
  for (std::size_t i = 0; i < weights->size(); ++i)
    if (i != k) rest += double((*weights)[i]);
  const std::size_t others = weights->size() - 1;
  for (std::size_t i = 0; i < weights->size(); ++i) {
    if (i == k) continue;
    // Scale the others to 1 - w; if they were all 0, share 1 - w equally.
    const double wi = double((*weights)[i]), rest_w = 1.0 - double(w);
    (*weights)[i] = rest > 0 ? float(wi * rest_w / rest) : float(rest_w / double(others));
  }
  (*weights)[k] = others == 0 ? 1.0f : w;
}

}  // namespace fg
