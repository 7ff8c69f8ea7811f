// Segmentation of the object in a view: floor, walls (large vertical structure), clusters.
#include "furnigraph/segment.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <unordered_map>

#include <Eigen/Dense>

#include "furnigraph/components.h"
#include "furnigraph/error.h"
#include "voxel.h"

namespace fg {

using detail::voxelKey;

std::vector<ParamSpec> SegmentParams::describe() {
  ParamTable<SegmentParams> t;
  t.real("seg-floor", &SegmentParams::floor_threshold, "m", 0, 0.5, "points below are floor")
      .real("wall-min-height", &SegmentParams::wall_min_height, "m", 0.1, 10,
            "a wall is at least this tall (visible) ...")
      .real("wall-min-length", &SegmentParams::wall_min_length, "m", 0.1, 50, "... and this long")
      .real("wall-tall", &SegmentParams::wall_tall, "m", 0.1, 10, "... or this tall, whatever its length")
      .real("wall-top", &SegmentParams::wall_top, "m", 0.1, 10, "a wall-high structure reaching this high is a wall")
      .real("cluster-tolerance", &SegmentParams::cluster_tolerance, "m", 0.005, 1, "points closer are one cluster")
      .real("cluster-floor", &SegmentParams::cluster_floor, "m", 0, 1,
            "clusters form above this height (far floor noise would join everything)")
      .integer("min-cluster-points", &SegmentParams::min_cluster_points, "", 1, 10000000,
               "smaller clusters are clutter")
      .real("min-object-height", &SegmentParams::min_object_height, "m", 0, 3,
            "flatter clusters are clutter or floor noise");
  return t.specs();
}

Eigen::Vector3f focusOfViews(const std::vector<Eigen::Isometry3f>& poses, float fallback_height) {
  if (poses.empty()) return Eigen::Vector3f(0, 0, fallback_height);
  if (poses.size() == 1) {
    const Eigen::Vector3f o = poses[0].translation(), d = poses[0].linear().col(2);
    const float t = std::abs(d.z()) > 1e-3f ? (fallback_height - o.z()) / d.z() : 2.0f;
    return o + std::max(0.5f, t) * d;
  }
  // Minimise the sum of squared distances to the lines: sum (I - d d^T) (x - o) = 0.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const auto& p : poses) {
    const Eigen::Vector3d d = p.linear().col(2).cast<double>().normalized(), o = p.translation().cast<double>();
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += P;
    b += P * o;
  }
  return A.ldlt().solve(b).cast<float>();
}

namespace {

/// Marks the non-finite points and the floor's (below floor_threshold).
void removeFloor(const Cloud& world, const SegmentParams& p, std::vector<char>& removed, SegmentResult& r) {
  for (std::size_t i = 0; i < world.size(); ++i) {
    const auto& q = world.points[i];
    if (!q.allFinite()) {
      removed[i] = 1;
    } else if (q.z() < p.floor_threshold) {
      removed[i] = 1;
      ++r.floor_points;
    }
  }
}

/// Walls: the extraction's vertical components that are tall and long (a couch's backrest is long,
/// not tall; a wardrobe-sized piece would be tall: wall_tall). Their neighbourhood goes with them
/// (a wall's foot in a corner, a sliver a shadow cut off): every point in or next to a wall's xy
/// column (cells of cluster_tolerance).
void removeWalls(const Cloud& world, const SegmentParams& p, std::vector<char>& removed, SegmentResult& r) {
  ExtractionParams ep;
  ep.floor_threshold = p.floor_threshold;
  const ExtractionResult ex = extractComponents(world, ep);
  for (const Component& c : ex.components) {
    if (c.type != ComponentType::Vertical) continue;
    const float height = c.box.size.z(), length = std::max(c.box.size.x(), c.box.size.y());
    // Walls also reach higher than the furniture (the chest of drawers' 1.2 m top is the highest;
    // a wall cut into pieces by a shadow is still that tall).
    const float top = c.box.center.z() + 0.5f * c.box.size.z();
    if ((height >= p.wall_min_height && (length >= p.wall_min_length || top >= p.wall_top)) || height >= p.wall_tall) {
      for (int i : c.indices) removed[std::size_t(i)] = 1;
      r.wall_points += c.indices.size();
    }
  }
  const float inv = 1.0f / p.cluster_tolerance;
  auto col = [&](const Eigen::Vector3f& q, int dx, int dy) {
    return ((detail::floorToInt64(q.x() * inv) + dx) & 0xFFFFFFF) |
           (((detail::floorToInt64(q.y() * inv) + dy) & 0xFFFFFFF) << 28);
  };
  std::unordered_map<std::int64_t, char> wall_cols;
  for (const Component& c : ex.components)
    if (c.type == ComponentType::Vertical && !c.indices.empty() && removed[std::size_t(c.indices[0])])
      for (int i : c.indices) wall_cols.emplace(col(world.points[std::size_t(i)], 0, 0), 1);
  if (wall_cols.empty()) return;
  for (std::size_t i = 0; i < world.size(); ++i) {
    if (removed[i]) continue;
    bool near_wall = false;
    for (int dy = -1; dy <= 1 && !near_wall; ++dy)
      for (int dx = -1; dx <= 1 && !near_wall; ++dx) near_wall = wall_cols.count(col(world.points[i], dx, dy)) > 0;
    if (near_wall) {
      removed[i] = 1;
      ++r.wall_points;
    }
  }
}

/// Clusters of the points `rest`: connected voxels of cluster_tolerance (26-neighbourhood), by
/// union-find over the voxels (a representative point per voxel gives the neighbours' keys).
std::unordered_map<int, std::vector<int>> voxelClusters(const Cloud& world, const std::vector<int>& rest, float inv) {
  auto key = [&](const Eigen::Vector3f& q, int dx, int dy, int dz) { return voxelKey(q, inv, dx, dy, dz); };
  std::unordered_map<std::int64_t, int> voxel;  // voxel -> index into `cells`
  std::vector<std::int64_t> cells;
  std::vector<int> cell_of(rest.size());
  for (std::size_t k = 0; k < rest.size(); ++k) {
    const auto kk = key(world.points[std::size_t(rest[k])], 0, 0, 0);
    auto [it, fresh] = voxel.emplace(kk, int(cells.size()));
    if (fresh) cells.push_back(kk);
    cell_of[k] = it->second;
  }
  std::vector<int> parent(cells.size());
  for (std::size_t c = 0; c < cells.size(); ++c) parent[c] = int(c);
  auto find = [&](int x) {
    while (parent[std::size_t(x)] != x) x = parent[std::size_t(x)] = parent[std::size_t(parent[std::size_t(x)])];
    return x;
  };
  std::vector<Eigen::Vector3f> rep(cells.size());
  for (std::size_t k = 0; k < rest.size(); ++k) rep[std::size_t(cell_of[k])] = world.points[std::size_t(rest[k])];
  for (std::size_t c = 0; c < cells.size(); ++c)
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const auto it = voxel.find(key(rep[c], dx, dy, dz));
          if (it != voxel.end()) parent[std::size_t(find(int(c)))] = find(it->second);
        }
  std::unordered_map<int, std::vector<int>> clusters;
  for (std::size_t k = 0; k < rest.size(); ++k) clusters[find(cell_of[k])].push_back(rest[k]);
  return clusters;
}

/// The object (r.object): the large cluster nearest the focus (in xy, by its nearest point), with
/// the large clusters mostly inside `extent` (the other views' object) joined to it.
void chooseObject(const Cloud& world, const Eigen::Vector3f& focus, const SegmentParams& p,
                  const Eigen::AlignedBox2f* extent, const std::unordered_map<int, std::vector<int>>& clusters,
                  SegmentResult& r) {
  float best = 1e30f;
  const std::vector<int>* chosen = nullptr;
  std::vector<const std::vector<int>*> inside;
  for (const auto& [root, pts] : clusters) {
    float top = -1e30f;
    for (int i : pts) top = std::max(top, world.points[std::size_t(i)].z());
    // Small clusters, and flat ones (a far floor's noise reaches 10-12 cm), are not objects.
    if (pts.size() < std::size_t(p.min_cluster_points) || top < p.min_object_height) {
      r.small_points += pts.size();
      continue;
    }
    ++r.clusters;
    float d = 1e30f;
    for (int i : pts) d = std::min(d, (world.points[std::size_t(i)].head<2>() - focus.head<2>()).squaredNorm());
    if (d < best) best = d, chosen = &pts;
    if (extent) {
      std::size_t in = 0;
      for (int i : pts) in += extent->contains(world.points[std::size_t(i)].head<2>());
      if (5 * in >= 4 * pts.size()) inside.push_back(&pts);
    }
  }
  if (!chosen) return;
  r.object = *chosen;
  for (const std::vector<int>* c : inside)
    if (c != chosen) r.object.insert(r.object.end(), c->begin(), c->end()), ++r.joined;
}

/// The low points (leg feet, below cluster_floor) come back in the columns of the object's own
/// lowest points (its legs), not the floor under a seat.
void addFeet(const Cloud& world, const SegmentParams& p, const std::vector<int>& low, float inv, SegmentResult& r) {
  auto column = [&](int i) {
    const Eigen::Vector3f& q = world.points[std::size_t(i)];
    return voxelKey(Eigen::Vector3f(q.x(), q.y(), 0), inv, 0, 0, 0);
  };
  std::unordered_map<std::int64_t, char> columns;
  for (int i : r.object)
    if (world.points[std::size_t(i)].z() < p.cluster_floor + 2 * p.cluster_tolerance) columns.emplace(column(i), 1);
  for (int i : low)
    if (columns.count(column(i))) r.object.push_back(i);
}

std::string segmentSummary(const SegmentResult& r) {
  std::ostringstream os;
  os << r.object.size() << " object points kept; removed " << r.floor_points << " floor, " << r.wall_points << " wall, "
     << r.other_points << " in " << (r.clusters > 0 ? r.clusters - 1 - r.joined : 0) << " other objects, "
     << r.small_points << " in small or flat clusters";
  if (r.joined > 0)
    os << "; " << r.joined << (r.joined == 1 ? " cluster" : " clusters") << " inside the other views' object joined it";
  return os.str();
}

}  // namespace

SegmentResult segmentObject(const Cloud& world, const Eigen::Vector3f& focus, const SegmentParams& p,
                            const Eigen::AlignedBox3f* roi, const std::string& source,
                            const Eigen::AlignedBox2f* extent) {
  validateParams(SegmentParams::describe(), &p);
  SegmentResult r;
  std::vector<char> removed(world.size(), 0);
  removeFloor(world, p, removed, r);
  removeWalls(world, p, removed, r);
  std::vector<int> rest, low;  // low: between the floor threshold and cluster_floor
  for (std::size_t i = 0; i < world.size(); ++i)
    if (!removed[i]) (world.points[i].z() < p.cluster_floor ? low : rest).push_back(int(i));
  if (roi) {
    for (int i : rest)
      if (roi->contains(world.points[std::size_t(i)])) r.object.push_back(i);
    r.other_points = rest.size() - r.object.size();
  } else {
    const float inv = 1.0f / p.cluster_tolerance;
    chooseObject(world, focus, p, extent, voxelClusters(world, rest, inv), r);
    if (!r.object.empty()) addFeet(world, p, low, inv, r);
    r.other_points = rest.size() + low.size() - r.small_points - r.object.size();
  }
  if (r.object.size() < 3)
    throw InputError(source, roi ? "no points left inside the --roi box after removing floor and walls"
                                 : "no object left after removing the floor and walls");
  std::sort(r.object.begin(), r.object.end());
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i : r.object) c += world.points[std::size_t(i)].cast<double>();
  r.object_center = (c / double(r.object.size())).cast<float>();
  r.summary = segmentSummary(r);
  return r;
}

}  // namespace fg
