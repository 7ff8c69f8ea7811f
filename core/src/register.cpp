// Registration of partial views with PCL ICP (thesis §3.4; METHOD.md "Frames"; docs/AUTHORING.md).
//
// Every view arrives levelled: its floor was fitted and put at z = 0, which fixes z, roll and pitch
// absolutely. ICP then refines what the floor cannot see (x, y, yaw) and whatever is left of the
// rest, on voxel copies of the object plus the floor around it. Views are taken greedily (the one
// whose sensor is nearest to a registered one next) against the model built so far; then every
// view is registered once more against all the others, and judged: a view that does not converge,
// moves further than a pose error can explain, or whose object does not overlap the others (a view
// of the wrong object) is rejected and the rest goes on.
#include "furnigraph/register.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include <pcl/common/io.h>
#include <pcl/features/normal_3d.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/correspondence_rejection_surface_normal.h>
#include <pcl/registration/icp.h>
#include <pcl/registration/transformation_estimation.h>
#include <pcl/registration/transformation_estimation_svd.h>
#include <pcl/search/kdtree.h>

#include "furnigraph/error.h"
#include "nn.h"
#include "voxel.h"

namespace fg {

std::vector<ParamSpec> RegistrationParams::describe() {
  ParamTable<RegistrationParams> t;
  t.choice("icp", &RegistrationParams::method, {"point-to-plane", "point-to-point"}, "ICP variant (PCL)")
      .real("icp-voxel", &RegistrationParams::voxel, "m", 0.002, 0.2, "leaf of the voxel copies ICP runs on")
      .real("icp-floor-voxel", &RegistrationParams::floor_voxel, "m", 0.002, 1, "leaf of the floor points in ICP")
      .integer("icp-max-points", &RegistrationParams::max_points, "", 0, 10000000,
               "a view's object copy is made coarser until it has at most this many points (0: no limit)")
      .boolean("skewed-grid", &RegistrationParams::skewed_grid,
               "the ICP copies' voxel grid turned so no vertical or horizontal face lies along its planes (false: "
               "along the axes)")
      .real("normal-radius", &RegistrationParams::normal_radius, "m", 0.005, 0.5, "neighbourhood of the normals")
      .real("floor-margin", &RegistrationParams::floor_margin, "m", 0, 5,
            "floor points this close (xy) to the object join it in ICP")
      .real("icp-floor", &RegistrationParams::floor_height, "m", 0, 0.5, "points below are floor")
      .real("coarse-distance", &RegistrationParams::coarse_distance, "m", 0.005, 1,
            "correspondence distance, first ICP stage")
      .real("max-normal-angle", &RegistrationParams::max_normal_angle_deg, "deg", 1, 180,
            "point-to-plane: matched points' normals (facing their sensors) differ by less")
      .boolean("reverse-pairs", &RegistrationParams::reverse_pairs,
               "point-to-plane: also match each target point to its nearest source point, along the source's normal")
      .boolean("reverse-coarse", &RegistrationParams::reverse_coarse,
               "reverse pairs in the coarse ICP stage too (false: the fine stage only)")
      .real("reverse-max-curvature", &RegistrationParams::reverse_max_curvature, "", 0, 1,
            "reverse pairs only at source points whose neighbourhood is this flat (surface variation)")
      .real("boundary-offset", &RegistrationParams::boundary_offset, "", 0, 1,
            "a point whose neighbours' centroid lies this far along the surface (share of normal-radius) is on its "
            "view's boundary")
      .boolean("edges", &RegistrationParams::edges,
               "point-to-plane: an organized view's occluding edges join its ICP copy, their normal the edge's outward "
               "direction")
      .real("edge-jump", &RegistrationParams::edge_jump, "m", 0.005, 2,
            "a pixel is on an occluding edge when the pixels beyond it are this much farther from the sensor (or "
            "missing)")
      .real("edge-max-ray-cos", &RegistrationParams::edge_max_ray_cos, "", 0, 1,
            "edges only where the outward direction is this square to the sensor's ray at most (|cos|; along the ray "
            "an edge is poorly placed)")
      .real("fine-distance", &RegistrationParams::fine_distance, "m", 0.002, 1, "correspondence distance, second stage")
      .integer("icp-iterations", &RegistrationParams::max_iterations, "", 1, 1000, "ICP iterations per stage")
      .real("inlier-distance", &RegistrationParams::inlier_distance, "m", 0.001, 0.5,
            "an object point this close to another view overlaps it")
      .real("min-fitness", &RegistrationParams::min_fitness, "", 0, 1,
            "share of a view's object points that must overlap the other views")
      .real("min-fitness-sequential", &RegistrationParams::min_fitness_sequential, "", 0, 1,
            "the same during the first pass, while the model grows")
      .real("max-rmse", &RegistrationParams::max_rmse, "m", 0.0005, 1, "inlier RMSE above this rejects a view")
      .real("max-correction", &RegistrationParams::max_translation, "m", 0.001, 10,
            "a larger translation correction means ICP diverged")
      .real("max-correction-deg", &RegistrationParams::max_rotation_deg, "deg", 0.01, 180,
            "a larger rotation correction means ICP diverged")
      .integer("global-rounds", &RegistrationParams::global_rounds, "", 0, 10,
               "passes re-registering every view against all the others")
      .integer(
          "joint-iterations", &RegistrationParams::joint_iterations, "", 0, 200,
          "point-to-plane, x/y/yaw: Gauss-Newton steps refining every view at once on every pair of views (0: none)")
      .boolean("joint-skip-creases", &RegistrationParams::joint_skip_creases,
               "joint refinement: points whose normal is neither near vertical nor near horizontal (a thin top's rim) "
               "are not matched to the other views (they stay targets)")
      .boolean("remove-gauge", &RegistrationParams::remove_gauge,
               "take out the views' mean x, y, yaw correction (their pose errors average out)")
      .real("merge-voxel", &RegistrationParams::merge_voxel, "m", 0, 0.2,
            "leaf of the merged cloud (0 keeps every point)");
  return t.specs();
}

const char* icpMethodName(IcpMethod m) {
  switch (m) {
    case IcpMethod::PointToPlane: return "point-to-plane";
    case IcpMethod::PointToPoint: return "point-to-point";
  }
  return "?";
}

double rotationAngleDeg(const Eigen::Isometry3f& t) {
  const double c = std::clamp((double(t.linear().trace()) - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

namespace {

using PN = pcl::PointNormal;
using PNCloud = pcl::PointCloud<PN>;
using XYZCloud = pcl::PointCloud<pcl::PointXYZ>;
using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

std::string fmt(double v, int digits) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(digits);
  os << v;
  return os.str();
}

/// PCL ICP classes keep the iteration count protected; this exposes it.
template <class Base>
struct Counted : Base {
  int iterations() const { return this->nr_iterations_; }
};

/// A PCL transformation estimation that never hands ICP a non-finite step. Should a solver return
/// one (degenerate matches), ICP would search its kd-tree with NaN points and PCL aborts on an
/// assertion; a non-finite step becomes "no step", ICP stops there, and the view is judged on
/// what it reached (and rejected if that is not good enough).
template <template <class, class, class> class Estimation, class S, class T>
struct FiniteStep : Estimation<S, T, float> {
  using Base = Estimation<S, T, float>;
  using Base::estimateRigidTransformation;
  void estimateRigidTransformation(const pcl::PointCloud<S>& src, const pcl::PointCloud<T>& tgt,
                                   const pcl::Correspondences& matches, typename Base::Matrix4& m) const override {
    Base::estimateRigidTransformation(src, tgt, matches, m);
    if (!m.allFinite()) m.setIdentity();
  }
};

/// The reverse pairs of one ICP iteration (see NearestCorrespondences): (source, target) indices
/// whose residual is measured along the source point's normal. Shared by the correspondence
/// estimation that finds them and the transformation estimation that uses them; PCL's pipeline
/// (and its normal rejector) sees only the forward pairs.
struct ReversePairs {
  std::vector<std::pair<int, int>> pairs;
};

/// Point-to-plane in x, y and yaw for levelled views: each ICP iteration's step is the linear
/// least-squares solution of the point-to-plane residuals linearised about the current pose
/// (like PCL's TransformationEstimationPointToPlaneLLS, restricted to the three free degrees of
/// freedom; the levelled floor fixes z, roll and pitch). For a source point p, target point q and
/// target normal n: r = n.(p - q), dr/d(tx, ty, yaw) = (n_x, n_y, n_y p_x - n_x p_y) with p taken
/// about the source centroid (a well-conditioned 3x3 system). It replaces PCL's
/// Levenberg-Marquardt fit with numerical derivatives (TransformationEstimationPointToPlane with
/// WarpPointRigid3D): the same fixed point (the benchmark's errors agree to 0.1 mm), one pass over
/// the matches per step.
class PlanarPointToPlane
    : public pcl::registration::TransformationEstimation<pcl::PointNormal, pcl::PointNormal, float> {
 public:
  using Base = pcl::registration::TransformationEstimation<pcl::PointNormal, pcl::PointNormal, float>;
  using typename Base::Matrix4;
  explicit PlanarPointToPlane(std::shared_ptr<const ReversePairs> reverse = nullptr) : reverse_(std::move(reverse)) {}
  void estimateRigidTransformation(const pcl::PointCloud<pcl::PointNormal>& src,
                                   const pcl::PointCloud<pcl::PointNormal>& tgt, Matrix4& m) const override {
    const std::size_t n = std::min(src.size(), tgt.size());
    solve(
        [&](auto&& f) {
          for (std::size_t i = 0; i < n; ++i) f(src[i], tgt[i]);
        },
        m);
  }
  void estimateRigidTransformation(const pcl::PointCloud<pcl::PointNormal>& src, const pcl::Indices& is,
                                   const pcl::PointCloud<pcl::PointNormal>& tgt, Matrix4& m) const override {
    const std::size_t n = std::min(is.size(), tgt.size());
    solve(
        [&](auto&& f) {
          for (std::size_t i = 0; i < n; ++i) f(src[std::size_t(is[i])], tgt[i]);
        },
        m);
  }
  void estimateRigidTransformation(const pcl::PointCloud<pcl::PointNormal>& src, const pcl::Indices& is,
                                   const pcl::PointCloud<pcl::PointNormal>& tgt, const pcl::Indices& it,
                                   Matrix4& m) const override {
    const std::size_t n = std::min(is.size(), it.size());
    solve(
        [&](auto&& f) {
          for (std::size_t i = 0; i < n; ++i) f(src[std::size_t(is[i])], tgt[std::size_t(it[i])]);
        },
        m);
  }
  void estimateRigidTransformation(const pcl::PointCloud<pcl::PointNormal>& src,
                                   const pcl::PointCloud<pcl::PointNormal>& tgt, const pcl::Correspondences& c,
                                   Matrix4& m) const override {
    solve(
        [&](auto&& f) {
          for (const auto& k : c) f(src[std::size_t(k.index_query)], tgt[std::size_t(k.index_match)]);
          if (!reverse_) return;
          for (const auto& [i, j] : reverse_->pairs) {
            // r = n_source . (p - q): the target point against the source's surface. (The source's
            // normal turns with it; that term is second order in the residual and left out.)
            pcl::PointNormal q = tgt[std::size_t(j)];
            q.getNormalVector3fMap() = src[std::size_t(i)].getNormalVector3fMap();
            f(src[std::size_t(i)], q);
          }
        },
        m);
  }

 private:
  std::shared_ptr<const ReversePairs> reverse_;

  template <class Pairs>
  static void solve(Pairs&& pairs, Matrix4& m) {
    m.setIdentity();
    // The centroid of the matched source points: the rotation is about it.
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    std::size_t count = 0;
    pairs([&](const pcl::PointNormal& a, const pcl::PointNormal&) {
      c += Eigen::Vector2d(a.x, a.y);
      ++count;
    });
    if (count < 3) return;
    c /= double(count);
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    pairs([&](const pcl::PointNormal& a, const pcl::PointNormal& t) {
      const double nx = t.normal_x, ny = t.normal_y, nz = t.normal_z;
      if (!std::isfinite(nx) || !std::isfinite(ny) || !std::isfinite(nz)) return;
      const double px = double(a.x) - c.x(), py = double(a.y) - c.y();
      const double r =
          nx * (double(a.x) - double(t.x)) + ny * (double(a.y) - double(t.y)) + nz * (double(a.z) - double(t.z));
      const Eigen::Vector3d J(nx, ny, ny * px - nx * py);
      A.noalias() += J * J.transpose();
      b.noalias() -= J * r;
    });
    // Only vertical normals (a floor, a table top): x, y and yaw are not observed; no step.
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
    if (A.trace() < 1e-9 || ldlt.info() != Eigen::Success || ldlt.vectorD().minCoeff() < 1e-9 * A.trace()) return;
    const Eigen::Vector3d x = ldlt.solve(b);
    if (!x.allFinite()) return;
    const double ct = std::cos(x.z()), st = std::sin(x.z());
    // p' = R (p - c) + c + t
    m(0, 0) = float(ct), m(0, 1) = float(-st), m(1, 0) = float(st), m(1, 1) = float(ct);
    m(0, 3) = float(c.x() - (ct * c.x() - st * c.y()) + x.x());
    m(1, 3) = float(c.y() - (st * c.x() + ct * c.y()) + x.y());
  }
};

/// PCL's correspondence estimation (each source point's nearest target point within the
/// distance) with the search on KdTree3 (nn.h): PCL's own called flann once per point through an
/// OpenMP region each time. The tree is built once per target cloud (PCL's ICP also builds one
/// per align() call; registerOne's two stages share this one). align() makes a new estimation for
/// every registration, so a target is never a freed cloud's successor at the same address.
class NearestCorrespondences
    : public pcl::registration::CorrespondenceEstimation<pcl::PointNormal, pcl::PointNormal, float> {
 public:
  using Base = pcl::registration::CorrespondenceEstimation<pcl::PointNormal, pcl::PointNormal, float>;
  /// What the reverse pairs need; `pairs` null: none.
  struct Reverse {
    std::shared_ptr<ReversePairs> pairs;
    double max_distance = 0.0;   ///< only in stages whose correspondence distance is at most this
    float min_cos = 0.5f;        ///< the normals' test, as the forward pairs' rejector
    float max_curvature = 0.1f;  ///< at flat source points only
  };
  NearestCorrespondences() = default;
  explicit NearestCorrespondences(Reverse r) : reverse_(std::move(r)) {}
  NearestCorrespondences(const NearestCorrespondences& o)
      : Base(o), reverse_(o.reverse_) {}  // the copy builds its own trees
  void determineCorrespondences(pcl::Correspondences& out, double max_distance) override {
    out.clear();
    if (!input_ || !target_) return;
    if (target_.get() != built_for_) {
      tree_.build(target_->points.empty() ? nullptr : target_->points[0].data, target_->size(),
                  sizeof(pcl::PointNormal) / sizeof(float));
      built_for_ = target_.get();
    }
    const float lim = float(max_distance * max_distance);
    out.reserve(input_->size());
    for (std::size_t i = 0; i < input_->size(); ++i) {
      float d2 = 0.0f;
      const int j = tree_.nearestWithin((*input_)[i].data, lim, d2);
      if (j >= 0) out.emplace_back(int(i), j, d2);  // squared distance, as PCL's
    }
    if (reverse_.pairs) findReverse(max_distance);
  }
  typename Base::CorrespondenceEstimationBase::Ptr clone() const override {
    return std::make_shared<NearestCorrespondences>(*this);
  }

 private:
  /// The reverse pairs: each target point near the source, matched to its nearest source point
  /// (within the distance, normals within the angle, the source point flat and not on its view's
  /// boundary). Forward pairs alone let a precise source slide inside a thick, noisy target: a
  /// far view's face seen head-on is a slab of points 3-4 cm thick (the sensor's noise along the
  /// ray), and every source point finds a target point at its own height in it, so nothing pulls
  /// the source to the slab's middle. The slab's points, matched back to the source's surface, do
  /// (docs/AUTHORING.md "Registration", reverse pairs). Source boundary points are left out: target points
  /// beyond the edge of what the source saw would match them and pull along the surface.
  void findReverse(double max_distance) {
    reverse_.pairs->pairs.clear();
    if (max_distance > reverse_.max_distance + 1e-9 || input_->empty()) return;
    const float lim = float(max_distance * max_distance);
    src_tree_.build(input_->points[0].data, input_->size(), sizeof(pcl::PointNormal) / sizeof(float));
    // Candidates: the target points within twice the distance of the source, found again every
    // 8 iterations (the source moves by millimetres per iteration in the fine stage).
    if (candidates_for_ != target_.get() || candidates_distance_ != max_distance || ++calls_ % 8 == 0) {
      candidates_.clear();
      for (std::size_t j = 0; j < target_->size(); ++j) {
        float d2 = 0.0f;
        if (src_tree_.nearestWithin((*target_)[j].data, 4.0f * lim, d2) >= 0) candidates_.push_back(int(j));
      }
      candidates_for_ = target_.get(), candidates_distance_ = max_distance;
    }
    for (int j : candidates_) {
      const pcl::PointNormal& q = (*target_)[std::size_t(j)];
      float d2 = 0.0f;
      const int i = src_tree_.nearestWithin(q.data, lim, d2);
      if (i < 0) continue;
      const pcl::PointNormal& a = (*input_)[std::size_t(i)];
      // curvature < 0: on the view's boundary (prepare()); NaN normals fail both tests.
      if (!(a.curvature >= 0.0f && a.curvature <= reverse_.max_curvature)) continue;
      if (!(a.getNormalVector3fMap().dot(q.getNormalVector3fMap()) >= reverse_.min_cos)) continue;
      reverse_.pairs->pairs.emplace_back(i, j);
    }
  }

  detail::KdTree3 tree_;
  const pcl::PointCloud<pcl::PointNormal>* built_for_ = nullptr;
  Reverse reverse_;
  detail::KdTree3 src_tree_;
  std::vector<int> candidates_;
  const void* candidates_for_ = nullptr;
  double candidates_distance_ = -1.0;
  int calls_ = 0;
};

/// A view's voxel copy: object points first (object_count of them), then the floor around it,
/// then the object's occluding edges (occludingEdges; not in the overlap a view is judged by).
/// Each point's curvature is its neighbourhood's surface variation, or -1 on the view's boundary
/// (marked only when reverse pairs are used) and at the edge points.
struct Prepared {
  PNCloud::Ptr cloud{new PNCloud};
  std::size_t object_count = 0;
  std::size_t edge_count = 0;
};

/// One real point per voxel: the one nearest the middle of the voxel's points, in the sensor's
/// image when `pix` gives each point's pixel (an organized view), else in space. Voxel centroids
/// themselves would move surfaces at edges and corners (a voxel across a box's edge holds one face
/// in one view, both in another), by up to a quarter voxel. The first point in scan order would
/// sit at the corner of each voxel's patch that the view scans first, so two views would sample a
/// face up to a voxel apart along it, in a direction set by where they looked from. Where
/// the target's normal is not square to that offset (a chest's front lip, the edges) the residual
/// was not zero at the true pose: two noise-free chest views registered 8.2 mm apart, 1.0 mm with
/// the middle point (docs/AUTHORING.md "Registration", copies). In the image, the
/// choice does not depend on the depth noise: the point nearest the 3D centroid is the one whose
/// noise carried it towards the voxel's middle, and the bed's views slid further with it.
///
/// `turn` (skewedGrid()) turns the grid: the voxel of p is that of turn * p. A grid along the
/// world's axes aliases with furniture, whose faces are vertical and horizontal and, in a room's
/// frame, often along the axes too: a face 1.5 deg off a grid plane (the pose error) crosses a
/// layer of voxels every leaf / tan(1.5 deg), 0.4-0.7 m, about the width of a face. Every voxel
/// keeps one point, so where the face's noisy slab (4-8 mm) straddles two layers both keep one,
/// and a layer holding only the slab's tail keeps a point from that tail: the sampled face bends
/// with a period of the face's width, and its fitted plane turns. A chest's front, fitted on the
/// raw points within 0.03 deg of its true plane, came out 0.29-0.36 deg turned in its 1.4 cm
/// copies (the 8000-point cap), and views seeing it from either side registered 0.6 deg apart
/// (docs/AUTHORING.md "Registration", the skewed grid).
XYZCloud::Ptr voxelized(const std::vector<Eigen::Vector3f>& pts, float leaf, const std::vector<Eigen::Vector2f>* pix,
                        const Eigen::Matrix3f* turn) {
  // The middle is the mean of the voxel's points: in the image (u, v, 0) or in space.
  auto where = [&](std::size_t i) { return pix ? Eigen::Vector3f((*pix)[i].x(), (*pix)[i].y(), 0.0f) : pts[i]; };
  std::unordered_map<std::int64_t, std::uint32_t> slot_of;
  slot_of.reserve(pts.size() / 4);
  std::vector<Eigen::Vector3f> mean;
  std::vector<std::uint32_t> count, slot(pts.size());
  const float inv = 1.0f / leaf;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto [it, fresh] = slot_of.try_emplace(
        detail::voxelKey(turn ? Eigen::Vector3f(*turn * pts[i]) : pts[i], inv, 0, 0, 0), std::uint32_t(mean.size()));
    if (fresh) mean.emplace_back(Eigen::Vector3f::Zero()), count.push_back(0);
    mean[it->second] += where(i);
    ++count[it->second];
    slot[i] = it->second;
  }
  for (std::size_t s = 0; s < mean.size(); ++s) mean[s] /= float(count[s]);
  std::vector<float> best_d(mean.size(), std::numeric_limits<float>::max());
  std::vector<std::uint32_t> best(mean.size(), 0);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const std::uint32_t s = slot[i];
    const float d = (where(i) - mean[s]).squaredNorm();
    if (d < best_d[s]) best_d[s] = d, best[s] = std::uint32_t(i);
  }
  XYZCloud::Ptr out(new XYZCloud);
  out->reserve(mean.size());
  for (std::uint32_t i : best) out->push_back(pcl::PointXYZ(pts[i].x(), pts[i].y(), pts[i].z()));
  return out;
}

/// The turn of skewedGrid: the grid's body diagonal (1, 1, 1) made vertical. Each of its axes is
/// then 54.7 deg off the vertical and their horizontal parts 120 deg apart, so no vertical plane
/// (whatever its yaw) is within 35 deg of a grid plane, nor a horizontal one within 54 deg: every
/// face crosses the layers at most 1.7 leaves apart and the sampling's error averages out on it.
const Eigen::Matrix3f& skewedGrid() {
  static const Eigen::Matrix3f turn =
      Eigen::Quaternionf::FromTwoVectors(Eigen::Vector3f(1, 1, 1).normalized(), Eigen::Vector3f::UnitZ())
          .toRotationMatrix();
  return turn;
}

/// Reverse pairs are a part of our x/y/yaw point-to-plane ICP only.
bool usesReversePairs(const RegistrationParams& p) {
  return p.reverse_pairs && p.method == IcpMethod::PointToPlane;
}

/// Marks the points on the boundary of what the view saw (curvature := -1): those whose
/// neighbours within `radius` have their centroid more than `offset` * radius away along the
/// surface (a point inside a surface has them all around it; one at a half-disc's edge, 0.42 r).
void markBoundary(PNCloud& c, float radius, float offset) {
  if (c.empty()) return;
  const detail::RadiusGrid grid(c.points[0].data, c.size(), sizeof(PN) / sizeof(float), radius);
  std::vector<char> edge(c.size(), 0);
  pcl::Indices nb;
  grid.forEachNeighbourhood(nb, [&](std::size_t i, const pcl::Indices& near) {
    Eigen::Vector3f mean = Eigen::Vector3f::Zero();
    for (int j : near) mean += c[std::size_t(j)].getVector3fMap();
    Eigen::Vector3f d = mean / float(near.size()) - c[i].getVector3fMap();
    const Eigen::Vector3f n = c[i].getNormalVector3fMap();
    d -= n * n.dot(d);
    edge[i] = d.norm() > offset * radius;
  });
  for (std::size_t i = 0; i < c.size(); ++i)
    if (edge[i]) c[i].curvature = -1.0f;
}

/// Occluding edges are a part of our x/y/yaw point-to-plane ICP only.
bool usesEdges(const RegistrationParams& p) {
  return p.edges && p.method == IcpMethod::PointToPlane;
}

/// The occluding edges of an organized view's object (the foreground side of its depth jumps:
/// where the surface the view sees ends), as points whose normal is the edge's outward direction
/// in that surface, made horizontal. A box's faces give point-to-plane nothing to tie the views
/// that see opposite faces: the views in front of a bed see only the faces turned to -y, those
/// behind it only the faces turned to +y, and how far apart the two groups sit along y was held
/// only by the blurred normals at the edges, which pulled the views apart by up to 14 mm at the
/// fixed point (docs/AUTHORING.md "Registration", occluding edges). The headboard's end, seen from the side,
/// ends where its back face is: an edge point there with normal +y is the back face's plane, and
/// the views behind the bed match it. An edge is placed well across the sensor's ray (to a pixel)
/// and poorly along it (the depth noise, a grazing pixel's long footprint): only edges whose
/// outward direction is square enough to the ray are kept.
///
/// A pixel is an edge pixel in image direction d when the object continues 2 px against d (at a
/// range within half the jump) and the 3 pixels along d are missing or farther by the jump. Its
/// outward direction is from that inner pixel to it, made square to the edge's line (the edge
/// pixels up to 3 px either side across d), then horizontal. One point per voxel of `leaf` and
/// direction.
std::vector<PN> occludingEdges(const Cloud& c, const std::vector<int>& object, const Eigen::Vector3f& sensor,
                               const RegistrationParams& p, float leaf) {
  std::vector<PN> out;
  if (!c.organized() || c.width < 16 || c.height < 16) return out;
  const int W = int(c.width), H = int(c.height);
  const auto at = [&](int u, int w) { return std::size_t(w) * std::size_t(W) + std::size_t(u); };
  std::vector<char> mask(c.points.size(), 0);
  for (int i : object)
    if (c.points[std::size_t(i)].allFinite() && c.points[std::size_t(i)].z() >= p.floor_height)
      mask[std::size_t(i)] = 1;
  constexpr int kDir[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  constexpr int kMargin = 4;
  const float jump = p.edge_jump;
  std::vector<unsigned char> bits(c.points.size(), 0);  // bit e: an edge pixel in direction kDir[e]
  for (int w = kMargin; w < H - kMargin; ++w)
    for (int u = kMargin; u < W - kMargin; ++u) {
      const std::size_t i = at(u, w);
      if (!mask[i]) continue;
      const float r = (c.points[i] - sensor).norm();
      for (int e = 0; e < 4; ++e) {
        const std::size_t inner = at(u - 2 * kDir[e][0], w - 2 * kDir[e][1]);
        if (!mask[inner] || std::abs((c.points[inner] - sensor).norm() - r) > 0.5f * jump) continue;
        bool edge = true;
        for (int k = 1; k <= 3 && edge; ++k) {
          const Eigen::Vector3f& q = c.points[at(u + k * kDir[e][0], w + k * kDir[e][1])];
          edge = !q.allFinite() || (q - sensor).norm() >= r + jump;
        }
        if (edge) bits[i] |= static_cast<unsigned char>(1u << e);
      }
    }
  std::unordered_map<std::int64_t, char> seen[4];
  const float inv = 1.0f / leaf;
  for (int w = kMargin; w < H - kMargin; ++w)
    for (int u = kMargin; u < W - kMargin; ++u) {
      const std::size_t i = at(u, w);
      if (!bits[i]) continue;
      const Eigen::Vector3f& P = c.points[i];
      for (int e = 0; e < 4; ++e) {
        const unsigned char bit = static_cast<unsigned char>(1u << e);
        if (!(bits[i] & bit)) continue;
        Eigen::Vector3f o = P - c.points[at(u - 2 * kDir[e][0], w - 2 * kDir[e][1])];
        if (!(o.norm() > 1e-4f && o.norm() < 0.06f)) continue;  // 2 px; more is a jump inside the object
        o.normalize();
        // The edge's line: the farthest edge pixels (same direction) within 3 px across d.
        Eigen::Vector3f lo = P, hi = P;
        for (int k = 1; k <= 3; ++k) {
          const int ua = u + k * kDir[e][1], wa = w + k * kDir[e][0], ub = u - k * kDir[e][1], wb = w - k * kDir[e][0];
          if (ua >= 0 && ua < W && wa >= 0 && wa < H && (bits[at(ua, wa)] & bit)) hi = c.points[at(ua, wa)];
          if (ub >= 0 && ub < W && wb >= 0 && wb < H && (bits[at(ub, wb)] & bit)) lo = c.points[at(ub, wb)];
        }
        if ((hi - lo).norm() > 1e-3f) {
          const Eigen::Vector3f line = (hi - lo).normalized();
          o -= line * line.dot(o);
          if (o.norm() < 0.3f) continue;  // the inner pixel lies along the edge, not inside
          o.normalize();
        }
        Eigen::Vector3f h(o.x(), o.y(), 0.0f);  // x, y and yaw see only its horizontal part
        if (h.norm() < 0.8f) continue;          // a top edge, a bottom edge: nothing for x, y
        h.normalize();
        if (std::abs((P - sensor).normalized().dot(h)) > p.edge_max_ray_cos) continue;
        if (!seen[e].try_emplace(detail::voxelKey(P, inv, 0, 0, 0), 1).second) continue;
        PN q;
        q.getVector3fMap() = P;
        q.getNormalVector3fMap() = h;
        q.curvature = -1.0f;  // not a surface point: never a reverse pair's source
        out.push_back(q);
      }
    }
  return out;
}

Prepared prepare(const RegistrationView& v, const RegistrationParams& p) {
  const Cloud& c = *v.cloud;
  std::vector<Eigen::Vector3f> object, floor;
  std::vector<Eigen::Vector2f> object_pix;
  object.reserve(v.object.size());
  Eigen::AlignedBox2f box;
  for (int i : v.object) {
    const Eigen::Vector3f& q = c.points[std::size_t(i)];
    if (!q.allFinite() || q.z() < p.floor_height) continue;
    object.push_back(q);
    if (c.organized()) object_pix.emplace_back(float(std::size_t(i) % c.width), float(std::size_t(i) / c.width));
    box.extend(q.head<2>());
  }
  Prepared out;
  if (object.empty()) return out;
  box.min().array() -= p.floor_margin;
  box.max().array() += p.floor_margin;
  for (const auto& q : c.points)
    if (q.allFinite() && std::abs(q.z()) < p.floor_height && box.contains(q.head<2>())) floor.push_back(q);
  const std::vector<Eigen::Vector2f>* pix = object_pix.size() == object.size() ? &object_pix : nullptr;
  const Eigen::Matrix3f* turn = p.skewed_grid ? &skewedGrid() : nullptr;
  XYZCloud::Ptr xyz = voxelized(object, p.voxel, pix, turn);
  for (float leaf = p.voxel; p.max_points > 0 && xyz->size() > std::size_t(p.max_points);) {
    leaf *= std::sqrt(float(xyz->size()) / float(p.max_points)) * 1.05f;  // surfaces: points ~ 1 / leaf^2
    xyz = voxelized(object, leaf, pix, turn);
  }
  // Normals as PCL's NormalEstimation computes them (the plane of the neighbours within
  // normal_radius, turned to face the sensor), the neighbours from a hash grid (nn.h): a third of
  // the time of PCL's NormalEstimationOMP with its kd-tree radius search.
  const Eigen::Vector3f s = v.sensor.translation();
  pcl::PointCloud<pcl::Normal> normals;
  normals.resize(xyz->size());
  {
    const detail::RadiusGrid grid(xyz->points.empty() ? nullptr : xyz->points[0].data, xyz->size(),
                                  sizeof(pcl::PointXYZ) / sizeof(float), p.normal_radius);
    pcl::Indices nb;
    Eigen::Vector4f plane;
    grid.forEachNeighbourhood(nb, [&](std::size_t i, const pcl::Indices& near) {
      pcl::Normal& n = normals[i];
      if (pcl::computePointNormal(*xyz, near, plane, n.curvature))
        pcl::flipNormalTowardsViewpoint((*xyz)[i], s.x(), s.y(), s.z(), plane);
      n.normal_x = plane[0], n.normal_y = plane[1], n.normal_z = plane[2];  // NaN when no plane
    });
  }
  out.cloud->reserve(xyz->size());
  // Horizontal surfaces (a table top) hold only z, roll and pitch, which the floor already fixes,
  // and they outnumber the edges and legs that hold x, y and yaw: point-to-plane ICP would slide
  // along them and stop early. Keep them sparse (the floor's leaf), like a normal-space sampling.
  std::unordered_map<std::int64_t, char> coarse;
  const float coarse_inv = 1.0f / std::max(p.floor_voxel, p.voxel);
  for (std::size_t i = 0; i < xyz->size(); ++i) {
    const auto& n = normals[i];
    if (!std::isfinite(n.normal_x) || !std::isfinite(n.normal_y) || !std::isfinite(n.normal_z)) continue;
    if (std::abs(n.normal_z) > 0.9f &&
        !coarse.try_emplace(detail::voxelKey((*xyz)[i].getVector3fMap(), coarse_inv, 0, 0, 0), 1).second)
      continue;
    PN q;
    q.x = (*xyz)[i].x, q.y = (*xyz)[i].y, q.z = (*xyz)[i].z;
    q.normal_x = n.normal_x, q.normal_y = n.normal_y, q.normal_z = n.normal_z, q.curvature = n.curvature;
    out.cloud->push_back(q);
  }
  if (usesReversePairs(p)) markBoundary(*out.cloud, p.normal_radius, p.boundary_offset);  // only they read it
  out.object_count = out.cloud->size();
  // The floor was fitted when the view was levelled: its normal is +z (sparse points, no estimate).
  // (The pointer is held: `for (x : *f())` would iterate a cloud its temporary pointer has freed.)
  const XYZCloud::Ptr floor_points = voxelized(floor, p.floor_voxel, nullptr, turn);
  for (const auto& f : *floor_points) {
    PN q;
    q.x = f.x, q.y = f.y, q.z = f.z;
    q.normal_x = 0, q.normal_y = 0, q.normal_z = 1, q.curvature = 0;
    out.cloud->push_back(q);
  }
  if (usesEdges(p)) {
    const std::vector<PN> edges = occludingEdges(c, v.object, s, p, p.voxel);
    out.cloud->insert(out.cloud->end(), edges.begin(), edges.end());
    out.edge_count = edges.size();
  }
  return out;
}

PNCloud::Ptr transformed(const Prepared& v, const Eigen::Isometry3f& t, bool object_only) {
  PNCloud::Ptr out(new PNCloud);
  const std::size_t n = object_only ? v.object_count : v.cloud->size();
  out->resize(n);
  const Eigen::Matrix3f R = t.linear();
  for (std::size_t i = 0; i < n; ++i) {
    const PN& a = (*v.cloud)[i];
    PN& b = (*out)[i];
    b.getVector3fMap() = t * a.getVector3fMap();
    b.getNormalVector3fMap() = R * a.getNormalVector3fMap();
    b.curvature = a.curvature;
  }
  return out;
}

struct Aligned {
  Eigen::Isometry3f delta = Eigen::Isometry3f::Identity();  ///< applied on top of the source's correction
  bool converged = false;
  int iterations = 0;
  int state = 0;  ///< pcl::registration::DefaultConvergenceCriteria state of the last stage
};

template <class Reg, class Cl>
Aligned runStages(Reg& reg, typename Cl::Ptr src, typename Cl::Ptr tgt, const RegistrationParams& p) {
  reg.setInputSource(src);
  reg.setInputTarget(tgt);
  reg.setMaximumIterations(p.max_iterations);
  // Stop on the transform's change only: PCL's default also stops when the MSE changes by less
  // than 1e-5 (relative, the "euclidean fitness epsilon"), too early while ICP slides along planes.
  reg.setTransformationEpsilon(1e-8);                // translation change^2 [m^2]: 0.1 mm
  reg.setTransformationRotationEpsilon(1.0 - 1e-7);  // cosine: ~0.026 deg
  reg.setEuclideanFitnessEpsilon(1e-12);
  Aligned a;
  Eigen::Matrix4f guess = Eigen::Matrix4f::Identity();
  Cl out;
  for (float dist : {p.coarse_distance, p.fine_distance}) {
    reg.setMaxCorrespondenceDistance(dist);
    reg.align(out, guess);
    a.iterations += reg.iterations();
    a.converged = reg.hasConverged();
    if (auto cc = reg.getConvergeCriteria()) a.state = int(cc->getConvergenceState());
    if (!a.converged) break;
    guess = reg.getFinalTransformation();
  }
  a.delta.matrix() = guess;
  return a;
}

Aligned align(PNCloud::Ptr src, PNCloud::Ptr tgt, const RegistrationParams& p) {
  if (src->empty() || tgt->size() < 3) return {};
  switch (p.method) {
    case IcpMethod::PointToPlane: {
      Counted<pcl::IterativeClosestPointWithNormals<PN, PN>> icp;
      const float min_cos = std::cos(p.max_normal_angle_deg * float(M_PI) / 180.0f);
      NearestCorrespondences::Reverse reverse;
      if (usesReversePairs(p))
        reverse = {std::make_shared<ReversePairs>(),
                   double(p.reverse_coarse ? std::max(p.coarse_distance, p.fine_distance) : p.fine_distance), min_cos,
                   p.reverse_max_curvature};
      icp.setCorrespondenceEstimation(std::make_shared<NearestCorrespondences>(reverse));
      // ICP's own kd-tree of the target is never used with that estimation: not built.
      icp.setSearchMethodTarget(std::make_shared<pcl::search::KdTree<PN>>(), true);
      // Normals face each view's sensor: the two faces of a thin leg or a table top's edges, seen
      // from opposite sides, must not be matched (it would shift the views by the leg's width).
      auto normals = std::make_shared<pcl::registration::CorrespondenceRejectorSurfaceNormal>();
      normals->setThreshold(min_cos);
      icp.addCorrespondenceRejector(normals);
      // Levelled views: only x, y and yaw are left to find.
      icp.setTransformationEstimation(std::make_shared<PlanarPointToPlane>(reverse.pairs));
      return runStages<decltype(icp), PNCloud>(icp, src, tgt, p);
    }
    case IcpMethod::PointToPoint: {
      XYZCloud::Ptr s(new XYZCloud), t(new XYZCloud);
      pcl::copyPointCloud(*src, *s);
      pcl::copyPointCloud(*tgt, *t);
      Counted<pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>> icp;
      icp.setTransformationEstimation(
          std::make_shared<FiniteStep<pcl::registration::TransformationEstimationSVD, pcl::PointXYZ, pcl::PointXYZ>>());
      return runStages<decltype(icp), XYZCloud>(icp, s, t, p);
    }
  }
  return {};
}

/// The normals' agreement overlap() asks for: ICP's (max-normal-angle).
float overlapMinCos(const RegistrationParams& p) {
  return std::cos(p.max_normal_angle_deg * float(M_PI) / 180.0f);
}

/// Share of `src`'s points within `dist` of `tgt`, and the RMSE of those inliers' distances to
/// the target's tangent planes (point-to-point distances would measure the sampling, not the fit).
/// With `min_cos` above -1 a point overlaps only where its nearest target point's normal agrees
/// (both face their sensors, as ICP's rejector wants): the back of a chair's 2 cm backrest, seen
/// from behind, is within 2 cm of its front seen from ahead, and counting it put the noise-free
/// views behind a chair at an RMSE of 13-15 mm, over max-rmse: rejected at their true poses.
std::pair<double, double> overlap(const PNCloud& src, PNCloud::Ptr tgt, float dist, float min_cos) {
  if (src.empty() || tgt->empty()) return {0.0, 0.0};
  detail::KdTree3 tree;
  tree.build(tgt->points[0].data, tgt->size(), sizeof(PN) / sizeof(float));
  std::size_t in = 0;
  double sum = 0.0;
  const float lim = dist * dist;
  for (const PN& q : src) {
    float d2 = 0.0f;
    const int j = tree.nearestWithin(q.data, lim, d2);
    if (j >= 0) {
      const PN& t = (*tgt)[std::size_t(j)];
      if (!(t.getNormalVector3fMap().dot(q.getNormalVector3fMap()) >= min_cos)) continue;
      ++in;
      const double e = double(t.getNormalVector3fMap().dot(q.getVector3fMap() - t.getVector3fMap()));
      sum += e * e;
    }
  }
  return {double(in) / double(src.size()), in ? std::sqrt(sum / double(in)) : 0.0};
}

struct State {
  std::vector<Eigen::Isometry3f> correction;
  std::vector<ViewRegistration> reg;
  std::vector<char> accepted;
  std::size_t count() const { return std::size_t(std::count(accepted.begin(), accepted.end(), 1)); }
};

/// The model made of the accepted views other than `skip`: one point per voxel of `leaf`.
PNCloud::Ptr modelOf(const std::vector<Prepared>& prep, const State& s, int skip, bool object_only, float leaf) {
  PNCloud::Ptr m(new PNCloud);
  std::unordered_map<std::int64_t, char> seen;
  const float inv = 1.0f / leaf;
  for (std::size_t k = 0; k < prep.size(); ++k) {
    if (!s.accepted[k] || int(k) == skip) continue;
    const PNCloud::Ptr view = transformed(prep[k], s.correction[k], object_only);
    for (const PN& q : *view)
      if (seen.try_emplace(detail::voxelKey(q.getVector3fMap(), inv, 0, 0, 0), 1).second) m->push_back(q);
  }
  return m;
}

/// Registers view k against `target` (its correction composed on top), then judges it.
void registerOne(const std::vector<Prepared>& prep, State& s, std::size_t k, PNCloud::Ptr target,
                 PNCloud::Ptr target_object, float min_fitness, const RegistrationParams& p, double& icp_ms) {
  ViewRegistration& r = s.reg[k];
  const auto t0 = Clock::now();
  const Aligned a = align(transformed(prep[k], s.correction[k], false), target, p);
  icp_ms += msSince(t0);
  r.iterations += a.iterations;
  r.converged = a.converged;
  const Eigen::Isometry3f corr = a.delta * s.correction[k];
  const double dt = corr.translation().norm(), dr = rotationAngleDeg(corr);
  const auto [fit, rmse] =
      overlap(*transformed(prep[k], corr, true), target_object, p.inlier_distance, overlapMinCos(p));
  r.fitness = fit;
  r.rmse = rmse;
  r.time_ms += msSince(t0);
  if (!a.converged) {
    r.reason =
        a.state == int(pcl::registration::DefaultConvergenceCriteria<float>::CONVERGENCE_CRITERIA_NO_CORRESPONDENCES)
            ? "ICP found no correspondences: the view does not overlap the others"
            : "ICP did not converge";
  } else if (dt > double(p.max_translation) || dr > double(p.max_rotation_deg)) {
    r.reason = "ICP moved it " + fmt(dt * 100, 1) + " cm / " + fmt(dr, 1) + " deg, more than a pose error (" +
               fmt(p.max_translation * 100, 0) + " cm / " + fmt(p.max_rotation_deg, 0) + " deg): diverged";
  } else if (fit < double(min_fitness)) {
    r.reason = "only " + fmt(fit * 100, 0) + " % of its object points overlap the other views (at least " +
               fmt(min_fitness * 100, 0) + " % needed): too little overlap, or another object";
  } else if (rmse > double(p.max_rmse)) {
    r.reason = "inlier RMSE " + fmt(rmse * 1000, 1) + " mm above " + fmt(p.max_rmse * 1000, 1) + " mm";
  } else {
    r.reason.clear();
  }
  if (r.reason.empty()) {
    s.correction[k] = corr;
    s.accepted[k] = 1;
    r.verdict = ViewVerdict::Accepted;
  } else {
    s.accepted[k] = 0;
    r.verdict = ViewVerdict::Rejected;
  }
}

/// A point whose normal is neither within 26 deg of vertical (|n_z| > 0.9, a horizontal surface, as
/// prepare() takes them) nor within 17.5 deg of horizontal (|n_z| < 0.3, a vertical one): in
/// furniture, where a thin top's upper face meets its rim (2.6-3.4 cm, under the 4.5 cm normal
/// radius), or a rounded cushion.
bool onCrease(const PN& x) {
  const float nz = std::abs(x.normal_z);
  return nz > 0.3f && nz < 0.9f;
}

/// Moves every view but the anchor by its (x, y, yaw) of the joint step `x` (columns `col`), the
/// rotation about `middle`; true when the largest move is below 0.05 mm and 0.01 deg (converged).
bool applyJointStep(const Eigen::VectorXd& x, const std::vector<int>& col, const std::vector<std::size_t>& ids,
                    const Eigen::Vector3f& middle, State& s) {
  double largest_t = 0.0, largest_r = 0.0;
  for (std::size_t a = 0; a < ids.size(); ++a) {
    if (col[a] < 0) continue;
    const Eigen::Vector3d d = x.segment<3>(col[a]);
    largest_t = std::max(largest_t, d.head<2>().norm()), largest_r = std::max(largest_r, std::abs(d.z()));
    // p' = R (p - c) + c + t
    const Eigen::Isometry3f step = Eigen::Translation3f(middle + Eigen::Vector3f(float(d.x()), float(d.y()), 0.0f)) *
                                   Eigen::AngleAxisf(float(d.z()), Eigen::Vector3f::UnitZ()) *
                                   Eigen::Translation3f(-middle);
    s.correction[ids[a]] = step * s.correction[ids[a]];
  }
  return largest_t < 5e-5 && largest_r < 0.01 * M_PI / 180.0;
}

/// The joint refinement (docs/AUTHORING.md "Registration", joint refinement): Gauss-Newton on one energy, the
/// sum over every ordered pair of accepted views (i, j) of the point-to-plane residuals of view i's
/// points (object and occluding edges) against their nearest object points of view j, within the
/// fine distance and with compatible normals: r = n_q . (p - q), both ends moving with their views'
/// x, y, yaw. Registering one view at a time against the others (the passes above) is block
/// coordinate descent on that energy: where a group of views can move together against another
/// (the views in front of a bed against those behind it, which see no face in common and are
/// held only by edges), each view is held by its own group and the passes stop short of the
/// minimum: noise-free views started at their true poses drifted 5-7 mm apart in groups. The
/// joint step moves the groups (docs/AUTHORING.md: 185 -> 192 of 192 such views within 5 mm /
/// 0.3 deg, and 174 -> 180 of 184 noisy ones, with the 1 cm leaf). A view's points are
/// matched to each other view separately, so every pair of views has its own term (the model of
/// the passes above keeps one view's point per voxel, so each view sees a different sampling and
/// the passes do not minimise one sum). Pairs in both directions also hold a noisy view's thick
/// slab to its middle, what the reverse pairs do in a single registration. The anchor stays fixed
/// (the gauge; removeGauge takes out the mean afterwards).
///
/// Points on a crease (onCrease) are not matched as sources (`joint_skip_creases`; they stay
/// targets). A crease is sampled differently by each view: the one in front of a thin top sees
/// its rim and upper face, the one behind it the upper face running out at the far edge; the
/// crease's points sit where that view's noisy slab rounds the corner, and their residuals pulled
/// a centre table's front views 6-7 mm from its back views: from their true poses too, so it was
/// the energy's minimum, not a local one. As targets they still hold the flat points of the other
/// views (the far edge of the upper face against the rim behind it); left out both ways, a dining
/// table's views slid 6 mm towards its middle (docs/AUTHORING.md "Registration", creases).
RegistrationResult::Joint refineJointly(const std::vector<Prepared>& prep, State& s, int anchor,
                                        const RegistrationParams& p) {
  RegistrationResult::Joint out;
  const auto t0 = Clock::now();
  std::vector<std::size_t> ids;
  for (std::size_t k = 0; k < prep.size(); ++k)
    if (s.accepted[k] && prep[k].object_count > 0) ids.push_back(k);
  const std::size_t m = ids.size();
  if (m < 2 || p.joint_iterations <= 0) return out;
  // Each view's object points in a tree in its own frame, built once: a query point goes into the
  // target view's frame instead (its correction's inverse), so no tree is rebuilt as views move.
  std::vector<detail::KdTree3> trees(m);
  for (std::size_t a = 0; a < m; ++a)
    trees[a].build(prep[ids[a]].cloud->points[0].data, prep[ids[a]].object_count, sizeof(PN) / sizeof(float));
  // The rotations are about the object's middle: a well-conditioned system.
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  std::size_t nc = 0;
  for (std::size_t a = 0; a < m; ++a)
    for (std::size_t i = 0; i < prep[ids[a]].object_count; ++i)
      c += (s.correction[ids[a]] * (*prep[ids[a]].cloud)[i].getVector3fMap()).head<2>().cast<double>(), ++nc;
  c /= double(std::max<std::size_t>(nc, 1));
  const Eigen::Vector3f middle(float(c.x()), float(c.y()), 0.0f);
  // Unknowns: x, y, yaw of every view but the anchor.
  std::vector<int> col(m, -1);
  int unknowns = 0;
  for (std::size_t a = 0; a < m; ++a)
    if (int(ids[a]) != anchor) col[a] = unknowns, unknowns += 3;
  if (unknowns == 0) return out;
  const float lim = p.fine_distance * p.fine_distance;
  const float min_cos = std::cos(p.max_normal_angle_deg * float(M_PI) / 180.0f);
  Eigen::MatrixXd H(unknowns, unknowns);
  Eigen::VectorXd g(unknowns);
  // Pairs of views that share (almost) nothing, fewer pairs than 5 % of the source's object points
  // (a chest's front and back views: a few points of its top), are found in the first step and
  // left out after it: a third of the time on a chest, the same poses.
  std::vector<char> linked(m * m, 1);
  const std::vector<Eigen::Isometry3f> before = s.correction;
  for (int it = 0; it < p.joint_iterations; ++it) {
    H.setZero();
    g.setZero();
    double sum = 0.0;
    std::size_t pairs = 0;
    for (std::size_t a = 0; a < m; ++a) {
      const Prepared& va = prep[ids[a]];
      const Eigen::Isometry3f& Ta = s.correction[ids[a]];
      const std::size_t edges_from = va.cloud->size() - va.edge_count;
      for (std::size_t b = 0; b < m; ++b) {
        if (b == a || !linked[a * m + b]) continue;
        const Prepared& vb = prep[ids[b]];
        const Eigen::Isometry3f& Tb = s.correction[ids[b]];
        const std::size_t pairs_before = pairs;
        const Eigen::Isometry3f ab = Tb.inverse() * Ta;  // view a's frame -> view b's
        Eigen::Matrix3d Haa = Eigen::Matrix3d::Zero(), Hbb = Eigen::Matrix3d::Zero(), Hab = Eigen::Matrix3d::Zero();
        Eigen::Vector3d ga = Eigen::Vector3d::Zero(), gb = Eigen::Vector3d::Zero();
        auto match = [&](std::size_t i) {
          const PN& x = (*va.cloud)[i];
          if (p.joint_skip_creases && onCrease(x)) return;  // (views turn about z: |n_z| is every frame's)
          const Eigen::Vector3f y = ab * x.getVector3fMap();
          float d2 = 0.0f;
          const int j = trees[b].nearestWithin(y.data(), lim, d2);
          if (j < 0) return;
          const PN& q = (*vb.cloud)[std::size_t(j)];
          if (!(q.curvature >= 0.0f)) return;  // on view b's boundary (prepare(), markBoundary)
          if (!((ab.linear() * x.getNormalVector3fMap()).dot(q.getNormalVector3fMap()) >= min_cos)) return;
          // In the world frame: p and q, n the target's normal.
          const Eigen::Vector3d pw = (Ta * x.getVector3fMap()).cast<double>();
          const Eigen::Vector3d qw = (Tb * q.getVector3fMap()).cast<double>();
          const Eigen::Vector3d n = (Tb.linear() * q.getNormalVector3fMap()).cast<double>();
          const double r = n.dot(pw - qw);
          const Eigen::Vector3d Ja(n.x(), n.y(), n.y() * (pw.x() - c.x()) - n.x() * (pw.y() - c.y()));
          const Eigen::Vector3d Jb(-n.x(), -n.y(), -(n.y() * (qw.x() - c.x()) - n.x() * (qw.y() - c.y())));
          Haa.noalias() += Ja * Ja.transpose();
          Hbb.noalias() += Jb * Jb.transpose();
          Hab.noalias() += Ja * Jb.transpose();
          ga.noalias() -= Ja * r;
          gb.noalias() -= Jb * r;
          sum += r * r;
          ++pairs;
        };
        for (std::size_t i = 0; i < va.object_count; ++i) match(i);
        for (std::size_t i = edges_from; i < va.cloud->size(); ++i) match(i);
        if (it == 0 && double(pairs - pairs_before) < 0.05 * double(va.object_count)) linked[a * m + b] = 0;
        const int ca = col[a], cb = col[b];
        if (ca >= 0) H.block<3, 3>(ca, ca) += Haa, g.segment<3>(ca) += ga;
        if (cb >= 0) H.block<3, 3>(cb, cb) += Hbb, g.segment<3>(cb) += gb;
        if (ca >= 0 && cb >= 0) H.block<3, 3>(ca, cb) += Hab, H.block<3, 3>(cb, ca) += Hab.transpose();
      }
    }
    const double rmse = pairs ? std::sqrt(sum / double(pairs)) : 0.0;
    if (it == 0) out.rmse_before = rmse;
    out.rmse_after = rmse;
    out.pairs = pairs;
    if (pairs < 3) break;
    // A view with no pairs (or only horizontal ones) has no x, y, yaw: a tiny ridge keeps it put.
    H.diagonal().array() += 1e-9 * std::max(H.trace() / double(unknowns), 1e-12);
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(H);
    if (ldlt.info() != Eigen::Success) break;
    const Eigen::VectorXd x = ldlt.solve(g);
    if (!x.allFinite()) break;
    ++out.iterations;
    if (applyJointStep(x, col, ids, middle, s)) {
      out.converged = true;
      break;
    }
  }
  // The step starts where the passes left the views, within the fine distance of each other: a
  // view that moved further (or turned more than 2 deg) did not converge to a nearby minimum.
  // Every view goes back, and the report says so.
  for (std::size_t a = 0; a < m; ++a) {
    const Eigen::Isometry3f moved = s.correction[ids[a]] * before[ids[a]].inverse();
    if ((moved * middle - middle).norm() > p.fine_distance || rotationAngleDeg(moved) > 2.0) out.reverted = true;
  }
  if (out.reverted) s.correction = before, out.converged = false;
  out.time_ms = msSince(t0);
  return out;
}

/// One whole attempt with view `anchor` fixed.
State attempt(const std::vector<Prepared>& prep, const std::vector<RegistrationView>& views, const State& initial,
              int anchor, const RegistrationParams& p, Progress* progress, double& icp_ms,
              RegistrationResult::Joint& joint) {
  State s = initial;
  const std::size_t n = prep.size();
  s.accepted[std::size_t(anchor)] = 1;
  s.reg[std::size_t(anchor)].anchor = true;
  s.reg[std::size_t(anchor)].verdict = ViewVerdict::Accepted;
  s.reg[std::size_t(anchor)].converged = true;
  std::vector<char> done(n, 0);
  done[std::size_t(anchor)] = 1;
  for (std::size_t k = 0; k < n; ++k)
    if (prep[k].object_count == 0) done[k] = 1;
  const std::size_t total = std::size_t(std::count(done.begin(), done.end(), 0)) * std::size_t(1 + p.global_rounds);
  std::size_t step = 0;
  // Greedy order: the view whose sensor is nearest to an already registered one.
  for (;;) {
    int next = -1;
    float best = 1e30f;
    for (std::size_t k = 0; k < n; ++k) {
      if (done[k]) continue;
      for (std::size_t j = 0; j < n; ++j)
        if (done[j] && prep[j].object_count > 0) {
          const float d = (views[k].sensor.translation() - views[j].sensor.translation()).norm();
          if (d < best) best = d, next = int(k);
        }
    }
    if (next < 0) break;
    reportProgress(progress, double(step++) / double(std::max<std::size_t>(total, 1)), "registering views");
    done[std::size_t(next)] = 1;
    registerOne(prep, s, std::size_t(next), modelOf(prep, s, next, false, p.voxel),
                modelOf(prep, s, next, true, p.voxel), p.min_fitness_sequential, p, icp_ms);
  }
  for (int round = 0; round < p.global_rounds; ++round) {
    for (std::size_t k = 0; k < n; ++k) {
      if (int(k) == anchor || prep[k].object_count == 0) continue;
      reportProgress(progress, double(step++) / double(std::max<std::size_t>(total, 1)), "global pass");
      if (!s.accepted[k] && s.reg[k].reason.rfind("ICP moved", 0) == 0) continue;  // diverged: stays out
      registerOne(prep, s, k, modelOf(prep, s, int(k), false, p.voxel), modelOf(prep, s, int(k), true, p.voxel),
                  p.min_fitness, p, icp_ms);
    }
  }
  if (p.method == IcpMethod::PointToPlane && p.joint_iterations > 0) {
    reportProgress(progress, 0.95, "joint refinement");
    joint = refineJointly(prep, s, anchor, p);
    // Each view's overlap with the others where the joint refinement left it, for the report.
    for (std::size_t k = 0; k < n; ++k)
      if (s.accepted[k] && int(k) != anchor)
        std::tie(s.reg[k].fitness, s.reg[k].rmse) =
            overlap(*transformed(prep[k], s.correction[k], true), modelOf(prep, s, int(k), true, p.voxel),
                    p.inlier_distance, overlapMinCos(p));
  }
  // The anchor's own overlap with the others, for the report.
  ViewRegistration& a = s.reg[std::size_t(anchor)];
  std::tie(a.fitness, a.rmse) =
      overlap(*transformed(prep[std::size_t(anchor)], s.correction[std::size_t(anchor)], true),
              modelOf(prep, s, anchor, true, p.voxel), p.inlier_distance, overlapMinCos(p));
  return s;
}

/// Takes out the mean x, y, yaw correction of the accepted views: the anchor's own pose error
/// would otherwise be every view's error, while the mean of eight independent errors is small.
void removeGauge(State& s) {
  Eigen::Vector2d t = Eigen::Vector2d::Zero();
  double yaw = 0.0;
  int n = 0;
  for (std::size_t k = 0; k < s.correction.size(); ++k) {
    if (!s.accepted[k]) continue;
    const Eigen::Isometry3f& c = s.correction[k];
    t += c.translation().head<2>().cast<double>();
    yaw += std::atan2(double(c.linear()(1, 0)), double(c.linear()(0, 0)));
    ++n;
  }
  if (n < 2) return;
  Eigen::Isometry3f g = Eigen::Isometry3f::Identity();
  g.linear() = Eigen::AngleAxisf(float(yaw / n), Eigen::Vector3f::UnitZ()).toRotationMatrix();
  g.translation() = Eigen::Vector3f(float(t.x() / n), float(t.y() / n), 0.0f);
  const Eigen::Isometry3f gi = g.inverse();
  for (std::size_t k = 0; k < s.correction.size(); ++k) s.correction[k] = gi * s.correction[k];
}

}  // namespace

RegistrationResult registerViews(const std::vector<RegistrationView>& views, const RegistrationParams& p,
                                 Progress* progress) {
  validateParams(RegistrationParams::describe(), &p);
  const auto t0 = Clock::now();
  RegistrationResult out;
  const std::size_t n = views.size();
  if (n == 0) throw InputError("", "no views to register");
  if (n > 65535) throw InputError("", "too many views (at most 65535)");

  reportProgress(progress, 0.0, "preparing views");
  std::vector<Prepared> prep(n);
  State init;
  init.correction.assign(n, Eigen::Isometry3f::Identity());
  init.reg.resize(n);
  init.accepted.assign(n, 0);
  for (std::size_t k = 0; k < n; ++k) {
    init.reg[k].name = views[k].name;
    if (views[k].cloud) prep[k] = prepare(views[k], p);
    init.reg[k].points = prep[k].cloud->size();
    init.reg[k].object_points = prep[k].object_count;
    init.reg[k].edge_points = prep[k].edge_count;
    if (prep[k].object_count == 0)
      init.reg[k].reason = "no object in this view";
    else if (prep[k].object_count < 30) {
      init.reg[k].reason = "too few object points (" + std::to_string(prep[k].object_count) + ")";
      prep[k].object_count = 0;
    }
  }
  out.prepare_ms = msSince(t0);

  // Anchors: the first view with an object, then others if most views were rejected with it.
  std::vector<int> candidates;
  for (std::size_t k = 0; k < n; ++k)
    if (prep[k].object_count > 0) candidates.push_back(int(k));
  if (candidates.empty()) throw InputError(views[0].name, "no view holds an object to register");
  State best;
  int best_anchor = -1;
  for (int anchor : candidates) {
    if (out.attempts >= 3) break;
    ++out.attempts;
    RegistrationResult::Joint joint;
    State s = attempt(prep, views, init, anchor, p, progress, out.icp_ms, joint);
    const bool better = best_anchor < 0 || s.count() > best.count();
    if (better) best = std::move(s), best_anchor = anchor, out.joint = joint;
    if (2 * best.count() > candidates.size()) break;
  }
  if (p.remove_gauge) removeGauge(best);

  // The merge: every accepted view's object points, corrected, one point per voxel (centroid).
  reportProgress(progress, 0.97, "merging views");
  const auto tm = Clock::now();
  Cloud& m = out.merged;
  bool color = true, label = true;
  for (std::size_t k = 0; k < n; ++k)
    if (best.accepted[k]) color = color && views[k].cloud->hasColor(), label = label && views[k].cloud->hasLabel();
  std::unordered_map<std::int64_t, std::uint32_t> cell;
  std::vector<Eigen::Vector3d> sum;
  std::vector<std::uint32_t> count;
  const float inv = p.merge_voxel > 0 ? 1.0f / p.merge_voxel : 0.0f;
  for (std::size_t k = 0; k < n; ++k) {
    if (!best.accepted[k]) continue;
    const Cloud& c = *views[k].cloud;
    for (int i : views[k].object) {
      const Eigen::Vector3f q = best.correction[k] * c.points[std::size_t(i)];
      if (!q.allFinite()) continue;
      if (inv > 0) {
        const auto [it, fresh] = cell.try_emplace(detail::voxelKey(q, inv, 0, 0, 0), std::uint32_t(m.points.size()));
        if (!fresh) {  // the voxel has its point: add to its centroid
          sum[it->second] += q.cast<double>();
          ++count[it->second];
          continue;
        }
      }
      m.points.push_back(q);
      sum.push_back(q.cast<double>());
      count.push_back(1);
      out.merged_view.push_back(std::uint16_t(k));
      if (color) m.rgb.push_back(c.rgb[std::size_t(i)]);
      if (label) m.label.push_back(c.label[std::size_t(i)]);
    }
  }
  for (std::size_t i = 0; i < m.points.size(); ++i) m.points[i] = (sum[i] / double(count[i])).cast<float>();
  m.width = std::uint32_t(m.points.size());
  m.height = 1;
  m.known_level = true;  // the views are level and the corrections keep z up: its file says so, floor or not
  m.fields = {"x", "y", "z"};
  if (color) m.fields.push_back("rgb");
  if (label) m.fields.push_back("label");
  out.merge_ms = msSince(tm);

  for (std::size_t k = 0; k < n; ++k) {
    ViewRegistration& r = best.reg[k];
    r.correction = best.accepted[k] ? best.correction[k] : Eigen::Isometry3f::Identity();
    r.correction_translation = r.correction.translation().norm();
    r.correction_rotation_deg = rotationAngleDeg(r.correction);
    if (!best.accepted[k]) {
      r.verdict = ViewVerdict::Rejected;
      if (r.reason.empty()) r.reason = "not registered";
    }
  }
  out.views = std::move(best.reg);
  out.accepted = best.count();
  out.anchor = best_anchor;
  out.time_ms = msSince(t0);
  out.summary = std::to_string(out.accepted) + " of " + std::to_string(n) + " views registered (" +
                icpMethodName(p.method) + " ICP" +
                (out.joint.iterations > 0 ? ", joint refinement " + std::to_string(out.joint.iterations) +
                                                " steps, RMS " + fmt(out.joint.rmse_after * 1000, 2) + " mm" +
                                                (out.joint.reverted ? ", reverted: a view moved too far" : "")
                                          : std::string()) +
                "), " + std::to_string(m.size()) + " merged points";
  if (out.accepted < 1) throw InputError(views[0].name, "no view could be registered");
  reportProgress(progress, 1.0, "registered");
  return out;
}

}  // namespace fg
