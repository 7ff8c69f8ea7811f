// Levelling (METHOD.md "Frames and units"): apply VIEWPOINT, find the floor as the largest
// plane near the up prior with nothing below it (PCL RANSAC on a voxel-downsampled copy), refine it by
// least squares on the full-resolution points, rotate its normal to +z and move it to z = 0.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include <pcl/common/common.h>
#include <pcl/console/print.h>
#include <pcl/features/normal_3d.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <Eigen/Eigenvalues>

#include "furnigraph/error.h"
#include "furnigraph/io.h"
#include "furnigraph/level.h"
#include "nn.h"

namespace fg {
namespace {

constexpr float kDeg = float(M_PI / 180.0);

std::vector<ParamSpec> levelSpecs() {
  ParamTable<LevelParams> t;
  t.choice("level", &LevelParams::mode, {"auto", "force", "off"},
           "auto: keep a level cloud, level one that is not; force: always re-estimate the floor; off: only apply "
           "VIEWPOINT")
      .choice("up", &LevelParams::up, {"sensor", "+x", "-x", "+y", "-y", "+z", "-z"},
              "prior for the up direction: the sensor's own (-y of its optical frame through VIEWPOINT) or an axis")
      .real("level-voxel", &LevelParams::voxel, "m", 0.005, 0.5, "leaf size of the copy RANSAC runs on")
      .real("level-distance", &LevelParams::distance_threshold, "m", 0.002, 0.2, "RANSAC inlier distance to the floor")
      .real("level-max-angle", &LevelParams::max_prior_angle_deg, "deg", 1, 89,
            "the floor normal is at most this far from the up prior")
      .real("level-min-floor", &LevelParams::min_floor_fraction, "", 0.001, 0.9,
            "share of the downsampled points the floor must hold")
      .integer("level-max-planes", &LevelParams::max_planes, "", 1, 50, "planes tried before choosing the floor")
      .integer("level-iterations", &LevelParams::ransac_iterations, "", 10, 100000, "RANSAC iterations per plane")
      .real("level-tolerance", &LevelParams::level_tolerance, "m", 0, 0.5,
            "a floor this close to z = 0 (and within level-tolerance-deg of +z) counts as level")
      .real("level-tolerance-deg", &LevelParams::level_tolerance_deg, "deg", 0, 30, "see level-tolerance")
      .real("level-max-below", &LevelParams::max_below_fraction, "", 0, 0.5,
            "share of points allowed below the floor (noise, reflections)");
  return t.specs();
}

Eigen::Vector3f axisOf(UpPrior up) {
  switch (up) {
    case UpPrior::PosX: return Eigen::Vector3f::UnitX();
    case UpPrior::NegX: return -Eigen::Vector3f::UnitX();
    case UpPrior::PosY: return Eigen::Vector3f::UnitY();
    case UpPrior::NegY: return -Eigen::Vector3f::UnitY();
    case UpPrior::PosZ: return Eigen::Vector3f::UnitZ();
    case UpPrior::NegZ: return -Eigen::Vector3f::UnitZ();
    case UpPrior::Sensor: break;
  }
  return -Eigen::Vector3f::UnitY();  // optical frame: y points down
}

struct FloorSearch {
  std::vector<FloorCandidate> candidates;
  int chosen = -1;
  std::size_t downsampled = 0;
};

/// The voxel copy the floor search runs on, with a normal per point; made once per cloud (the
/// automatic mode searches twice: near +z, then near the up prior).
struct Downsampled {
  pcl::PointCloud<pcl::PointXYZ>::Ptr points{new pcl::PointCloud<pcl::PointXYZ>};
  std::vector<Eigen::Vector3f> normals;  ///< NaN where the neighbourhood is degenerate
  float leaf = 0.0f;
};

/// Normals of the voxel centroids: the plane of the centroids within two leaves (about the 12
/// nearest neighbours of a surface sampled at the leaf, which PCL's NormalEstimation took), found
/// on a hash grid (nn.h) instead of a kd-tree: PCL's 12-NN search took 80 % of the levelling's
/// time (docs/PERFORMANCE.md).
std::vector<Eigen::Vector3f> voxelNormals(const pcl::PointCloud<pcl::PointXYZ>& pts, float leaf) {
  std::vector<Eigen::Vector3f> out(pts.size(), Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  if (pts.empty()) return out;
  const detail::RadiusGrid grid(pts.points[0].data, pts.size(), sizeof(pcl::PointXYZ) / sizeof(float), 2.0f * leaf);
  pcl::Indices nb;
  Eigen::Vector4f plane;
  float curvature = 0.0f;
  grid.forEachNeighbourhood(nb, [&](std::size_t i, const pcl::Indices& n) {
    if (pcl::computePointNormal(pts, n, plane, curvature)) out[i] = plane.head<3>();
  });
  return out;
}

Downsampled downsample(const pcl::PointCloud<pcl::PointXYZ>::Ptr& world, const LevelParams& p) {
  Downsampled d;
  // Core never prints (docs/ARCHITECTURE.md): PCL's console messages are silenced.
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  // Voxel leaf large enough that PCL's voxel indices cannot overflow (clouds in millimetres).
  Eigen::Vector4f lo, hi;
  pcl::getMinMax3D(*world, lo, hi);
  const Eigen::Vector3f ext = (hi - lo).head<3>().cwiseMax(1e-3f);
  d.leaf = std::max(p.voxel, std::cbrt(ext.prod() / 1.5e9f) * 1.01f);
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(world);
  grid.setLeafSize(d.leaf, d.leaf, d.leaf);
  grid.filter(*d.points);
  d.normals = voxelNormals(*d.points, d.leaf);
  return d;
}

/// Extracts up to max_planes planes near `prior` (within `eps_deg`) and picks the floor: the
/// lowest one with enough points and (almost) nothing below it.
FloorSearch findFloor(const Downsampled& ds, const Eigen::Vector3f& prior, float eps_deg, const LevelParams& p,
                      Progress* progress, double p0, double p1) {
  FloorSearch out;
  const auto& down = ds.points;
  out.downsampled = down->size();
  if (down->size() < 10) return out;
  const auto all = down;                                   // for the below-the-plane test
  const float scale = ds.leaf / std::max(p.voxel, 1e-6f);  // thresholds grow with the leaf (mm clouds)
  const float dist = p.distance_threshold * std::max(1.0f, scale);

  // RANSAC only on points whose local normal lies in the prior's cone: a small floor strip
  // below a large wall is then most of the samples, not a few percent (office1.pcd).
  reportProgress(progress, p0 + 0.3 * (p1 - p0), "finding the floor");
  const float cos_eps = std::cos(eps_deg * kDeg);
  pcl::PointCloud<pcl::PointXYZ>::Ptr rest(new pcl::PointCloud<pcl::PointXYZ>);
  for (std::size_t i = 0; i < down->size(); ++i) {
    const Eigen::Vector3f& nn = ds.normals[i];
    if (nn.allFinite() && std::abs(nn.dot(prior)) >= cos_eps) rest->push_back((*down)[i]);
  }

  pcl::SACSegmentation<pcl::PointXYZ> seg;
  seg.setOptimizeCoefficients(true);
  seg.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setAxis(prior);
  seg.setEpsAngle(eps_deg * kDeg);
  seg.setDistanceThreshold(dist);
  seg.setMaxIterations(p.ransac_iterations);
  const std::size_t min_inliers = std::max<std::size_t>(30, std::size_t(p.min_floor_fraction * float(all->size())));
  for (int k = 0; k < p.max_planes && rest->size() >= min_inliers; ++k) {
    reportProgress(progress, p0 + (p1 - p0) * (0.3 + 0.7 * k / p.max_planes), "finding the floor");
    pcl::ModelCoefficients coeff;
    pcl::PointIndices inl;
    seg.setInputCloud(rest);
    seg.segment(inl, coeff);
    if (inl.indices.size() < min_inliers || coeff.values.size() != 4) break;
    Eigen::Vector3f n(coeff.values[0], coeff.values[1], coeff.values[2]);
    float d = coeff.values[3];
    const float len = n.norm();
    if (!(len > 1e-6f)) break;
    n /= len;
    d /= len;
    if (n.dot(prior) < 0) {
      n = -n;
      d = -d;
    }
    FloorCandidate c;
    c.normal = n;
    c.offset = d;
    c.inliers = inl.indices.size();
    c.angle_to_prior_deg = std::acos(std::clamp(n.dot(prior), -1.0f, 1.0f)) / kDeg;
    std::size_t below = 0;
    for (const auto& q : all->points)
      if (n.dot(q.getVector3fMap()) + d < -3.0f * dist) ++below;
    c.below_fraction = float(below) / float(all->size());
    c.verdict = c.below_fraction > p.max_below_fraction ? "points below it: not the floor" : "possible floor";
    out.candidates.push_back(c);
    // Remove this plane's inliers and look for the next one.
    pcl::PointCloud<pcl::PointXYZ>::Ptr next(new pcl::PointCloud<pcl::PointXYZ>);
    next->reserve(rest->size() - inl.indices.size());
    std::vector<char> is_in(rest->size(), 0);
    for (int i : inl.indices) is_in[std::size_t(i)] = 1;
    for (std::size_t i = 0; i < rest->size(); ++i)
      if (!is_in[i]) next->push_back((*rest)[i]);
    rest = next;
  }
  // The floor has (almost) nothing below it; a table top, a seat or a bed has the floor below.
  // Of the planes left, the largest is the floor (the others are slivers of it, fitted through
  // the noisy far range).
  std::size_t best_inliers = 0;
  for (std::size_t i = 0; i < out.candidates.size(); ++i) {
    const auto& c = out.candidates[i];
    if (c.below_fraction > p.max_below_fraction) continue;
    if (c.inliers > best_inliers) {
      best_inliers = c.inliers;
      out.chosen = int(i);
    }
  }
  if (out.chosen >= 0) {
    for (auto& c : out.candidates)
      if (c.verdict == "possible floor") c.verdict = "smaller than the floor";
    out.candidates[std::size_t(out.chosen)].chosen = true;
    out.candidates[std::size_t(out.chosen)].verdict = "floor";
  }
  return out;
}

/// Least-squares refinement of the plane on the full-resolution points near it.
void refinePlane(const pcl::PointCloud<pcl::PointXYZ>& world, Eigen::Vector3f& n, float& d, float thr,
                 std::size_t& count, Eigen::Vector3f& center) {
  for (int it = 0; it < 3; ++it) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d sq = Eigen::Matrix3d::Zero();
    std::size_t m = 0;
    for (const auto& q : world.points) {
      const Eigen::Vector3f v = q.getVector3fMap();
      if (std::abs(n.dot(v) + d) > thr) continue;
      const Eigen::Vector3d vd = v.cast<double>();
      sum += vd;
      sq += vd * vd.transpose();
      ++m;
    }
    count = m;
    if (m < 10) return;
    const Eigen::Vector3d mean = sum / double(m);
    const Eigen::Matrix3d cov = sq / double(m) - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    Eigen::Vector3f nn = es.eigenvectors().col(0).cast<float>();
    if (nn.dot(n) < 0) nn = -nn;
    n = nn.normalized();
    d = -n.dot(mean.cast<float>());
    center = mean.cast<float>();
    thr *= 0.75f;
  }
}

pcl::PointCloud<pcl::PointXYZ>::Ptr toPcl(const Cloud& cloud, const Eigen::Isometry3f& t) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
  pc->reserve(cloud.size());
  for (const auto& p : cloud.points)
    if (p.allFinite()) {
      const Eigen::Vector3f w = t * p;
      pc->push_back(pcl::PointXYZ(w.x(), w.y(), w.z()));
    }
  return pc;
}

std::string fmt(float v, int prec = 2) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(prec);
  os << v;
  return os.str();
}

/// LevelResult::warnings for the floor n.x + d = 0 of `world`, seen from `sensor` (in the same
/// frame; none: an unorganized cloud with no VIEWPOINT and its origin at 0, a world frame).
std::vector<std::string> implausibleFloor(const pcl::PointCloud<pcl::PointXYZ>& world, const Eigen::Vector3f& n,
                                          float d, const Eigen::Vector3f* sensor) {
  std::vector<std::string> out;
  if (sensor && n.dot(*sensor) + d > kPlausibleHeight)
    out.push_back("the floor found lies " + fmt(n.dot(*sensor) + d, 1) + " m below the sensor (more than " +
                  fmt(kPlausibleHeight, 0) + " m): it may be no floor; check --up or the cloud's VIEWPOINT");
  std::size_t high = 0;
  for (const auto& q : world.points) high += n.dot(q.getVector3fMap()) + d > kPlausibleHeight;
  if (!world.empty() && 10 * high > world.size())
    out.push_back(fmt(100.0f * float(high) / float(world.size()), 0) + " % of the points lie more than " +
                  fmt(kPlausibleHeight, 0) + " m above the floor found: it may be a wall; check --up");
  return out;
}

}  // namespace

std::vector<ParamSpec> LevelParams::describe() {
  return levelSpecs();
}

LevelResult estimateLevel(const Cloud& cloud, const LevelParams& p, const std::string& source, Progress* progress) {
  const auto t0 = std::chrono::steady_clock::now();
  LevelResult r;
  const Eigen::Isometry3f vp = cloud.viewpoint.matrix();
  r.viewpoint_applied = !cloud.viewpoint.isIdentity();
  r.transform = r.viewpoint_applied ? vp : Eigen::Isometry3f::Identity();
  auto finish = [&](std::string summary) {
    r.summary = std::move(summary);
    r.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return r;
  };
  const std::string vp_note = r.viewpoint_applied ? "applied VIEWPOINT; " : "";
  // Clouds no step can use (one spot, line or plane; millimetres) are refused here, in every mode.
  requireUsableGeometry(cloud, source);
  if (p.mode == LevelMode::Off) return finish(vp_note + "levelling off");

  reportProgress(progress, 0.0, "levelling");
  const auto world = toPcl(cloud, r.transform);
  if (world->size() < 3) throw InputError(source, "too few finite points to find a floor");
  const Downsampled ds = downsample(world, p);

  // The sensor, in the frame after VIEWPOINT: an organized cloud's origin, or any cloud's with a
  // VIEWPOINT or an origin set (an unorganized cloud with neither is in a world frame).
  const bool has_sensor = cloud.organized() || r.viewpoint_applied || !cloud.origin.isZero();
  const Eigen::Vector3f sensor = r.transform * cloud.origin;
  auto accept = [&](const FloorSearch& s, const Eigen::Vector3f& prior) {
    const FloorCandidate& c = s.candidates[std::size_t(s.chosen)];
    Eigen::Vector3f n = c.normal;
    float d = c.offset;
    refinePlane(*world, n, d, 1.5f * p.distance_threshold, r.floor_points, r.floor_center);
    r.warnings = implausibleFloor(*world, n, d, has_sensor ? &sensor : nullptr);
    r.floor_found = true;
    r.up_prior = prior;
    r.tilt_deg = std::acos(std::clamp(n.z(), -1.0f, 1.0f)) / kDeg;
    r.floor_height = -d;
    r.candidates = s.candidates;
    r.downsampled_points = s.downsampled;
    return std::make_pair(n, d);
  };

  if (p.mode == LevelMode::Auto) {
    // Already level? Look for a floor near +z first.
    const float eps = std::max(4.0f * p.level_tolerance_deg, 5.0f);
    FloorSearch s = findFloor(ds, Eigen::Vector3f::UnitZ(), eps, p, progress, 0.0, 0.4);
    if (s.chosen >= 0) {
      (void)accept(s, Eigen::Vector3f::UnitZ());
      // Measured where the floor is (its centroid), not extrapolated to the origin.
      if (r.tilt_deg <= p.level_tolerance_deg && std::abs(r.floor_center.z()) <= p.level_tolerance) {
        r.was_level = true;
        return finish(vp_note + "already level (floor " + fmt(r.floor_center.z() * 100, 1) + " cm from z = 0, tilt " +
                      fmt(r.tilt_deg) + " deg); kept as it is");
      }
    }
    r.floor_found = false;
    r.warnings.clear();
    // No floor at z = 0 to check it on, but the file says it is level: an object cloud FurniGraph
    // wrote (register, author) has no floor left, and the search below would take one of its
    // sides for the floor.
    if (cloud.known_level && !r.viewpoint_applied) {
      r.was_level = true;
      return finish(
          "no floor at z = 0, but marked level by its file (an object cloud without its floor); kept as it "
          "is");
    }
  }

  Eigen::Vector3f prior = axisOf(p.up);
  // The sensor's up, in the world frame; a cloud its file marks level (Cloud::known_level: levelled
  // by FurniGraph) is in the world frame already, where up is +z, whatever sensor took it.
  if (p.up == UpPrior::Sensor)
    prior = cloud.known_level && !r.viewpoint_applied ? Eigen::Vector3f::UnitZ() : Eigen::Vector3f(vp.linear() * prior);
  FloorSearch s = findFloor(ds, prior.normalized(), p.max_prior_angle_deg, p, progress, 0.4, 0.9);
  if (s.chosen < 0) {
    std::size_t best = 0;
    for (const auto& c : s.candidates) best = std::max(best, c.inliers);
    std::ostringstream why;
    why << "no floor found: no large plane within " << fmt(p.max_prior_angle_deg, 0)
        << " deg of the up prior has the points above it";
    if (s.candidates.empty())
      why << " (no plane of at least " << fmt(100 * p.min_floor_fraction, 1) << " % of the points)";
    why << "; try --up or a manual pose";
    throw InputError(source, why.str());
  }
  const auto [n, d] = accept(s, prior.normalized());
  Eigen::Isometry3f level = Eigen::Isometry3f::Identity();
  level.linear() = Eigen::Quaternionf::FromTwoVectors(n, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  level.translation() = Eigen::Vector3f(0, 0, d);  // the floor (n.x = -d) goes to z = 0
  r.transform = level * r.transform;
  r.levelled = true;
  reportProgress(progress, 1.0, "levelled");
  return finish(vp_note + "levelled on the floor (tilt " + fmt(r.tilt_deg, 1) + " deg, " +
                fmt(std::abs(r.floor_height), 2) + " m " + (r.floor_height < 0 ? "below" : "above") + " the origin, " +
                std::to_string(r.floor_points) + " floor points)");
}

LevelResult levelCloud(Cloud& cloud, const LevelParams& params, const std::string& source, Progress* progress) {
  LevelResult r = estimateLevel(cloud, params, source, progress);
  transformPoints(cloud, r.transform);
  if (r.viewpoint_applied) cloud.sensor_at_origin = true;
  cloud.viewpoint = Pose{};
  if (r.levelled || r.was_level) cloud.known_level = true;  // what it writes says so (Cloud::known_level)
  return r;
}

LevelCheck checkLevel(const Cloud& cloud, const LevelParams& params) {
  LevelCheck c;
  // A cloud whose file marks it level and shows no level floor is level on the file's word.
  const bool marked = cloud.known_level && cloud.viewpoint.isIdentity();
  LevelParams p = params;
  p.mode = LevelMode::Auto;
  const auto world = toPcl(cloud, cloud.viewpoint.matrix());
  if (world->size() < 3) {
    c.level = c.marked = marked;
    return c;
  }
  const float eps = std::max(4.0f * p.level_tolerance_deg, 5.0f);
  FloorSearch s = findFloor(downsample(world, p), Eigen::Vector3f::UnitZ(), eps, p, nullptr, 0, 1);
  if (s.chosen < 0) {
    c.level = c.marked = marked;
    return c;
  }
  Eigen::Vector3f n = s.candidates[std::size_t(s.chosen)].normal;
  float d = s.candidates[std::size_t(s.chosen)].offset;
  std::size_t count = 0;
  Eigen::Vector3f center = Eigen::Vector3f::Zero();
  refinePlane(*world, n, d, 1.5f * p.distance_threshold, count, center);
  c.floor_found = true;
  c.tilt_deg = std::acos(std::clamp(n.z(), -1.0f, 1.0f)) / kDeg;
  c.floor_height = center.z();
  c.level = c.tilt_deg <= p.level_tolerance_deg && std::abs(c.floor_height) <= p.level_tolerance;
  if (!c.level && marked) c.level = c.marked = true;  // a mattress at 0.48 m is no floor
  return c;
}

}  // namespace fg
