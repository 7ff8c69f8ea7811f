// The furniture graph (thesis §5.2.1-5.2.2, §5.3.2-5.3.3).
#include "furnigraph/graph.h"

#include "furnigraph/error.h"

#include "voxel.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <unordered_map>

namespace fg {

using detail::voxelKey;
namespace {

constexpr float kDeg = float(M_PI / 180.0);
/// [m] a V plane whose top is this far above the main node's height shows its inner face.
constexpr float kInnerFaceRise = 0.15f;
/// A V plane faces its sensors when the share of its points seen from one side exceeds the share
/// seen from the other by this much (of all its points).
constexpr double kSeenFromOneSide = 0.5;

/// True for a V node whose top rises kInnerFaceRise above the main node (`main_top`, its height):
/// its inner face shows above the main surface (a backrest, a headboard; docs/AUTHORING.md).
bool showsInnerFace(const Node& n, float main_top) {
  return n.type == ComponentType::Vertical && n.box.center.z() + 0.5f * n.box.size.z() > main_top + kInnerFaceRise;
}

/// A component's points in voxels of the adjacency distance, for the adjacency test: each voxel's
/// points (their coordinates, one run per voxel) with their bounding box, and the box of them all.
struct VoxelPoints {
  struct Voxel {
    Eigen::Vector3f lo, hi;    // the bounding box of its points
    std::uint32_t begin, end;  // its points: points[begin .. end)
  };
  std::unordered_map<std::int64_t, std::uint32_t> index;  // voxel key -> voxels[]
  std::vector<Voxel> voxels;
  std::vector<Eigen::Vector3f> points;
  Eigen::Vector3f lo, hi;
};

VoxelPoints voxelsOf(const Cloud& cloud, const std::vector<int>& idx, float inv) {
  VoxelPoints g;
  g.index.reserve(idx.size() / 8 + 1);
  std::vector<std::uint32_t> of(idx.size());  // each point's voxel
  std::vector<std::uint32_t> count;
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const auto [it, fresh] =
        g.index.try_emplace(voxelKey(cloud.points[std::size_t(idx[k])], inv, 0, 0, 0), std::uint32_t(count.size()));
    if (fresh) count.push_back(0);
    of[k] = it->second;
    ++count[it->second];
  }
  g.voxels.resize(count.size());
  std::uint32_t at = 0;
  for (std::size_t v = 0; v < count.size(); ++v) {
    g.voxels[v] = {Eigen::Vector3f::Constant(std::numeric_limits<float>::max()),
                   Eigen::Vector3f::Constant(std::numeric_limits<float>::lowest()), at, at};
    at += count[v];
  }
  g.points.resize(idx.size());
  g.lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), g.hi = -g.lo;
  for (std::size_t k = 0; k < idx.size(); ++k) {
    VoxelPoints::Voxel& v = g.voxels[of[k]];
    const Eigen::Vector3f& p = cloud.points[std::size_t(idx[k])];
    g.points[v.end++] = p;
    v.lo = v.lo.cwiseMin(p), v.hi = v.hi.cwiseMax(p);
    g.lo = g.lo.cwiseMin(p), g.hi = g.hi.cwiseMax(p);
  }
  return g;
}

/// The squared distance between the boxes [alo, ahi] and [blo, bhi] (0 where they overlap).
float boxGap2(const Eigen::Vector3f& alo, const Eigen::Vector3f& ahi, const Eigen::Vector3f& blo,
              const Eigen::Vector3f& bhi) {
  float d2 = 0.0f;
  for (int k = 0; k < 3; ++k) {
    const float g = std::max({0.0f, alo[k] - bhi[k], blo[k] - ahi[k]});
    d2 += g * g;
  }
  return d2;
}

/// A box skips what is farther than d² x this from it: the margin covers the rounding of a box's
/// distance, so a box never skips a pair of points the exact test (squared distance <= d²) takes.
constexpr float kBoxSkip = 1.0001f;

/// True when some point of `a` is within `d` of some point of `b`: only voxels of `a` with a
/// voxel of `b` among their 27 neighbours are looked at, and only the points of voxel pairs (and
/// the points of a voxel) whose bounding boxes come within `d` are compared: the same answer as
/// comparing every pair.
bool within(const VoxelPoints& a, const VoxelPoints& b, float d) {
  const float inv = 1.0f / d, d2 = d * d, skip2 = d2 * kBoxSkip;
  if (boxGap2(a.lo, a.hi, b.lo, b.hi) > skip2) return false;
  for (const VoxelPoints::Voxel& va : a.voxels) {
    if (boxGap2(va.lo, va.hi, b.lo, b.hi) > skip2) continue;
    const Eigen::Vector3f& p0 = a.points[va.begin];
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const auto it = b.index.find(voxelKey(p0, inv, dx, dy, dz));
          if (it == b.index.end()) continue;
          const VoxelPoints::Voxel& vb = b.voxels[it->second];
          if (boxGap2(va.lo, va.hi, vb.lo, vb.hi) > skip2) continue;
          for (std::uint32_t i = va.begin; i < va.end; ++i) {
            const Eigen::Vector3f& p = a.points[i];
            if (boxGap2(p, p, vb.lo, vb.hi) > skip2) continue;
            for (std::uint32_t j = vb.begin; j < vb.end; ++j)
              if ((b.points[j] - p).squaredNorm() <= d2) return true;
          }
        }
  }
  return false;
}

Eigen::Vector2f rotate(const Eigen::Vector2f& v, float deg) {
  const float c = std::cos(deg * kDeg), s = std::sin(deg * kDeg);
  return Eigen::Vector2f(c * v.x() - s * v.y(), s * v.x() + c * v.y());
}

}  // namespace

const Node* FurnitureGraph::node(int id) const {
  for (const Node& n : nodes)
    if (n.id == id) return &n;
  return nullptr;
}

int FurnitureGraph::mainNode() const {
  for (const Node& n : nodes)
    if (n.main) return n.id;
  return -1;
}

std::vector<ParamSpec> GraphParams::describe() {
  ParamTable<GraphParams> t;
  t.real("adjacency-distance", &GraphParams::adjacency_distance, "m", 0.001, 1,
         "point sets this close are adjacent (an edge)")
      .real("opposite-angle", &GraphParams::opposite_angle_deg, "deg", 90, 180,
            "V planes whose outward normals are at least this far apart are suggested as opposite")
      .real("eps-height", &GraphParams::default_height_eps, "m", 0, 1, "default uncertainty of height")
      .real("eps-height-std", &GraphParams::default_std_eps, "m", 0, 1, "default uncertainty of height_std")
      .real("merge-height", &GraphParams::merge_height, "m", 0, 0.5,
            "adjacent H components this close in height are one node")
      .real("graph-area-cell", &GraphParams::area_cell, "m", 0.001, 0.5, "grid cell of a merged node's area")
      .real("eps-area", &GraphParams::default_area_eps, "", 0, 1, "default uncertainty of area, share of the area");
  return t.specs();
}

std::vector<float> areaWeights(const FurnitureGraph& g, const std::vector<int>& ids) {
  // §5.3.3: "the weights for each vertex ... the percentage of its area in comparison to the total area".
  double total = 0;
  for (int id : ids)
    if (const Node* n = g.node(id)) total += double(n->features.area);
  std::vector<float> w;
  for (int id : ids) {
    const Node* n = g.node(id);
    w.push_back(total > 0 && n ? float(double(n->features.area) / total) : 0.0f);
  }
  return w;
}

void updateSubgraphs(FurnitureGraph& g) {
  std::vector<int> all;  // in node order: g.weights[k] is nodes[k]'s weight
  for (const Node& n : g.nodes) all.push_back(n.id);
  g.weights = areaWeights(g, all);
  g.subgraphs.clear();
  Eigen::Vector2f front = g.front.norm() > 1e-6f ? g.front.normalized() : Eigen::Vector2f(0, -1);
  // Viewing directions (from the furniture towards the viewer) of the four quadrants. Left and
  // right are as a viewer in front of the furniture, facing it, sees them (docs/MODEL_FORMAT.md):
  // front_left is in front and to that viewer's left, back_left behind on the same side.
  const std::pair<Quadrant, float> quads[4] = {{Quadrant::FrontLeft, -45.0f},
                                               {Quadrant::FrontRight, 45.0f},
                                               {Quadrant::BackLeft, -135.0f},
                                               {Quadrant::BackRight, 135.0f}};
  // A V plane whose outward normal faces away from a viewer still shows its inner face where it
  // rises clear above the main surface: the backrest of a chair or a couch and a headboard are seen
  // from the front (METHOD.md leaves this open; docs/AUTHORING.md "Partial views").
  const Node* main = g.node(g.mainNode());
  auto risesAboveMain = [&](const Node& n) { return main && showsInnerFace(n, main->features.height); };
  for (const auto& [q, deg] : quads) {
    const Eigen::Vector2f view = rotate(front, deg);
    std::vector<int> visible;
    for (const Node& n : g.nodes) {
      // H and L nodes are visible from every quadrant; a V plane when its outward normal faces the
      // viewer or it rises above the main surface.
      if (n.type != ComponentType::Vertical || n.normal.head<2>().dot(view) > 0 || risesAboveMain(n))
        visible.push_back(n.id);
    }
    // Of every opposite pair at most one is visible: the one facing the viewer more.
    for (const auto& [a, b] : g.opposite) {
      auto ia = std::find(visible.begin(), visible.end(), a), ib = std::find(visible.begin(), visible.end(), b);
      if (ia == visible.end() || ib == visible.end()) continue;
      const float da = g.node(a)->normal.head<2>().dot(view), db = g.node(b)->normal.head<2>().dot(view);
      visible.erase(da >= db ? ib : ia);
    }
    std::sort(visible.begin(), visible.end());
    auto same =
        std::find_if(g.subgraphs.begin(), g.subgraphs.end(), [&](const Subgraph& s) { return s.nodes == visible; });
    if (same != g.subgraphs.end()) {
      same->quadrants.push_back(q);  // identical subgraphs collapse (the dining table has one)
    } else {
      Subgraph s;
      s.quadrants = {q};
      s.nodes = visible;
      g.subgraphs.push_back(s);
    }
  }
  for (Subgraph& s : g.subgraphs) s.weights = areaWeights(g, s.nodes);
}

std::vector<Edge> componentEdges(const Cloud& cloud, const std::vector<Component>& comps, float distance) {
  std::vector<Edge> edges;
  const float inv = 1.0f / distance;
  std::vector<VoxelPoints> voxels(comps.size());
  std::vector<char> built(comps.size(), 0);
  auto grid = [&](std::size_t c) -> const VoxelPoints& {
    if (!built[c]) voxels[c] = voxelsOf(cloud, comps[c].indices, inv), built[c] = 1;
    return voxels[c];
  };
  for (std::size_t a = 0; a < comps.size(); ++a)
    for (std::size_t b = a + 1; b < comps.size(); ++b) {
      // Cheap rejection by the boxes' bounding spheres.
      const float ra = 0.5f * comps[a].box.size.norm(), rb = 0.5f * comps[b].box.size.norm();
      if ((comps[a].box.center - comps[b].box.center).norm() > ra + rb + distance) continue;
      if (comps[a].indices.empty() || comps[b].indices.empty()) continue;
      const VoxelPoints &ga = grid(a), &gb = grid(b);
      if (ga.voxels.size() <= gb.voxels.size() ? within(ga, gb, distance) : within(gb, ga, distance))
        edges.push_back({int(a), int(b)});
    }
  return edges;
}

MergedComponents mergeSurfaceFragments(const Cloud& cloud, const std::vector<Component>& ex, float distance,
                                       float max_dh, float area_cell) {
  MergedComponents out;
  const std::vector<Edge> edges = componentEdges(cloud, ex, distance);
  std::vector<int> parent(ex.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int a) {
    while (parent[std::size_t(a)] != a) a = parent[std::size_t(a)] = parent[std::size_t(parent[std::size_t(a)])];
    return a;
  };
  // Closest heights first, and a group's heights must stay within max_dh of each other: chains of
  // small steps (a seat at 0.45 m, its rim, an arm top at 0.59 m) are no single surface.
  std::vector<Edge> hh;
  for (const Edge& e : edges)
    if (ex[std::size_t(e.a)].type == ComponentType::Horizontal &&
        ex[std::size_t(e.b)].type == ComponentType::Horizontal)
      hh.push_back(e);
  auto dh = [&](const Edge& e) { return std::abs(ex[std::size_t(e.a)].height - ex[std::size_t(e.b)].height); };
  std::stable_sort(hh.begin(), hh.end(), [&](const Edge& x, const Edge& y) { return dh(x) < dh(y); });
  std::vector<float> lo(ex.size()), hi(ex.size());
  for (std::size_t c = 0; c < ex.size(); ++c) lo[c] = hi[c] = ex[c].height;
  for (const Edge& e : hh) {
    const int ra = find(e.a), rb = find(e.b);
    if (ra == rb) continue;
    const float l = std::min(lo[std::size_t(ra)], lo[std::size_t(rb)]),
                h = std::max(hi[std::size_t(ra)], hi[std::size_t(rb)]);
    if (h - l > max_dh) continue;
    const int root = std::min(ra, rb);
    parent[std::size_t(std::max(ra, rb))] = root;
    lo[std::size_t(root)] = l, hi[std::size_t(root)] = h;
  }
  std::vector<int> root_slot(ex.size(), -1), slot(ex.size(), -1);
  for (std::size_t c = 0; c < ex.size(); ++c) {
    int& rs = root_slot[std::size_t(find(int(c)))];
    if (rs < 0) {
      rs = int(out.components.size());
      out.components.push_back(ex[c]);
      out.merged_from.push_back({int(c)});
    } else {
      Component& m = out.components[std::size_t(rs)];
      m.indices.insert(m.indices.end(), ex[c].indices.begin(), ex[c].indices.end());
      out.merged_from[std::size_t(rs)].push_back(int(c));
    }
    slot[c] = rs;
  }
  for (std::size_t c = 0; c < out.components.size(); ++c) {
    out.components[c].id = int(c);
    if (out.merged_from[c].size() > 1) computeFeatures(cloud, out.components[c], area_cell);
  }
  // A merged component's points are its parts' points: its edges are theirs.
  for (const Edge& e : edges) {
    const Edge m{std::min(slot[std::size_t(e.a)], slot[std::size_t(e.b)]),
                 std::max(slot[std::size_t(e.a)], slot[std::size_t(e.b)])};
    if (m.a != m.b && std::find(out.edges.begin(), out.edges.end(), m) == out.edges.end()) out.edges.push_back(m);
  }
  std::sort(out.edges.begin(), out.edges.end(),
            [](const Edge& x, const Edge& y) { return x.a != y.a ? x.a < y.a : x.b < y.b; });
  return out;
}

FurnitureGraph buildGraph(const Cloud& cloud, const std::vector<Component>& parts, const Eigen::Vector2f& front,
                          const GraphParams& p, const std::vector<Eigen::Vector3f>* seen_from) {
  validateParams(GraphParams::describe(), &p);
  if (seen_from && seen_from->size() != cloud.size())
    throw InputError("", "graph: " + std::to_string(seen_from->size()) + " sensor positions for " +
                             std::to_string(cloud.size()) + " points");
  // Fragments of one surface are one node, as in the scenes a model is compared with (detect.h).
  MergedComponents merged = mergeSurfaceFragments(cloud, parts, p.adjacency_distance, p.merge_height, p.area_cell);
  const std::vector<Component>& comps = merged.components;
  FurnitureGraph g;
  g.front = front.norm() > 1e-6f ? front.normalized() : Eigen::Vector2f(0, -1);
  // Nodes (§5.2.1).
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();
  std::size_t total = 0;
  for (const Component& c : comps) {
    centre += c.center * float(c.indices.size());
    total += c.indices.size();
  }
  if (total) centre /= float(total);
  int counts[3] = {0, 0, 0};
  std::vector<char> seen_both_sides(comps.size(), 0);  // V nodes whose points were seen from both sides
  for (const Component& c : comps) {
    Node n;
    n.id = int(g.nodes.size());
    n.type = c.type;
    n.label = std::string(componentTypeName(c.type)) + "_" + std::to_string(counts[int(c.type)]++);
    n.features = {c.height, c.height_std, c.area};
    n.uncertainty = {p.default_height_eps, p.default_std_eps, p.default_area_eps * c.area};
    n.center = c.center;
    n.normal = c.normal;
    if (c.type == ComponentType::Vertical) {
      // Outward (§5.2.2): a surface is seen from the side it faces. The share of its points seen
      // from the normal's side, minus the share seen from behind it, decides when it is clear.
      double side = 0;
      if (seen_from)
        for (int i : c.indices) {
          const float d =
              n.normal.head<2>().dot(((*seen_from)[std::size_t(i)] - cloud.points[std::size_t(i)]).head<2>());
          side += d > 0 ? 1.0 : d < 0 ? -1.0 : 0.0;
        }
      const double balance = c.indices.empty() ? 0.0 : side / double(c.indices.size());
      const bool one_side = std::abs(balance) >= kSeenFromOneSide;
      if (one_side ? balance < 0 : n.normal.head<2>().dot((c.center - centre).head<2>()) < 0) n.normal = -n.normal;
      seen_both_sides[std::size_t(n.id)] = seen_from && !one_side;
    }
    n.eigenvalues = c.eigenvalues;
    n.eigenvectors = c.eigenvectors;
    n.box = c.box;
    n.points = c.indices.size();
    n.indices = std::make_shared<const std::vector<int>>(c.indices);
    g.nodes.push_back(n);
  }
  // The main node: the H node of largest area (METHOD.md).
  int main = -1;
  for (const Node& n : g.nodes)
    if (n.type == ComponentType::Horizontal && (main < 0 || n.features.area > g.nodes[std::size_t(main)].features.area))
      main = n.id;
  if (main >= 0) g.nodes[std::size_t(main)].main = true;
  // Edges: components whose point sets come within adjacency_distance (§5.2.1, METHOD.md).
  g.edges = std::move(merged.edges);
  // Suggested opposite pairs (§5.2.2): V planes whose outward normals point away from each other,
  // and that no view shows together. A plane whose inner face may show above the main surface is
  // no pair of one that does not rise: both show from the low one's side (a thin headboard and the
  // foot end; docs/AUTHORING.md). A rising plane seen from one side only faces that side (a
  // couch's rear panel): its pairs stand.
  const float cos_opp = std::cos(p.opposite_angle_deg * kDeg);
  const float main_top = main >= 0 ? g.nodes[std::size_t(main)].features.height : 0.0f;
  // A plane whose inner face may show above the main surface: it rises above it and its points
  // were seen from both sides (or nobody knows from where).
  auto rises = [&](const Node& n) { return main >= 0 && showsInnerFace(n, main_top); };
  auto innerShows = [&](const Node& n) { return rises(n) && (!seen_from || seen_both_sides[std::size_t(n.id)] != 0); };
  for (const Node& a : g.nodes)
    for (const Node& b : g.nodes)
      if (a.id < b.id && a.type == ComponentType::Vertical && b.type == ComponentType::Vertical &&
          a.normal.head<2>().normalized().dot(b.normal.head<2>().normalized()) <= cos_opp &&
          !(innerShows(a) && !rises(b)) && !(innerShows(b) && !rises(a)))
        g.opposite.emplace_back(a.id, b.id);
  updateSubgraphs(g);
  return g;
}

}  // namespace fg
