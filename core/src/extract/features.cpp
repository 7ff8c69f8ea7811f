// Step 7 of the extraction (§5.1.1, §5.3.2): each component's features (height, spread, area, PCA,
// oriented box), leg or vertical plane, and the components' final order and ids.
#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>

#include "extract/stages.h"
#include "furnigraph/progress.h"

namespace fg::extract {
namespace {

/// The cell of an H's per-area height and spread, in area cells (pass 4 of featuresOf).
constexpr float kFeatureCellFactor = 4.0f;

/// A component's points in its own axes: s along the horizontal principal axis, b across it (H) or
/// the height (V, L); their ranges, and an evenly spaced sample (s, t across) for robust extents.
struct OwnAxes {
  Eigen::Vector3f ref;  ///< the first point: sums are taken relative to it (precision in float)
  Eigen::Vector2f major, minor, m2;
  bool horizontal = true;
  float s_lo = 1e30f, s_hi = -1e30f, b_lo = 1e30f, b_hi = -1e30f, zlo = 1e30f, zhi = -1e30f;
  std::vector<float> s, t;

  std::pair<float, float> coords(const Eigen::Vector3f& q) const {
    const Eigen::Vector2f d = q.head<2>() - m2;
    return std::make_pair(d.dot(major), horizontal ? d.dot(minor) : q.z());
  }
};

/// Pass 1: the copy into `pts`, mean and covariance; c's centre, height, spread and PCA, and the
/// horizontal principal direction (from the xy block of the same covariance).
OwnAxes moments(const std::vector<Eigen::Vector3f>& points, std::vector<Eigen::Vector3f>& pts, Component& c) {
  const std::size_t n = c.indices.size();
  OwnAxes ax;
  ax.ref = points[std::size_t(c.indices[0])];
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sq = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3f pt = points[std::size_t(c.indices[k])];
    pts[k] = pt;
    const Eigen::Vector3d q = (pt - ax.ref).cast<double>();
    sum += q;
    sq.noalias() += q * q.transpose();
  }
  const Eigen::Vector3d mrel = sum / double(n);
  Eigen::Matrix3d cov = sq / double(n) - mrel * mrel.transpose();
  cov = 0.5 * (cov + cov.transpose());
  c.center = ax.ref + mrel.cast<float>();
  c.height = c.center.z();
  c.height_std = float(std::sqrt(std::max(0.0, cov(2, 2))));
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  c.eigenvalues = es.eigenvalues().cwiseMax(0.0).cast<float>();
  c.eigenvectors = es.eigenvectors().cast<float>();
  if (!c.eigenvectors.allFinite()) c.eigenvectors.setIdentity();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es2(cov.topLeftCorner<2, 2>());
  ax.major = es2.eigenvectors().col(1).cast<float>();
  if (!ax.major.allFinite() || ax.major.norm() < 1e-6f) ax.major = Eigen::Vector2f::UnitX();
  ax.major.normalize();
  ax.minor = Eigen::Vector2f(-ax.major.y(), ax.major.x());
  ax.m2 = c.center.head<2>();
  ax.horizontal = c.type == ComponentType::Horizontal;
  return ax;
}

/// Pass 2: the ranges in the component's own axes, the footprint, and the sample of at most 4096
/// points.
void ranges(const std::vector<Eigen::Vector3f>& pts, OwnAxes& ax, FootprintSums& footprint) {
  const std::size_t n = pts.size();
  const std::size_t step = std::max<std::size_t>(1, n / 4096);
  ax.s.reserve(n / step + 1);
  ax.t.reserve(n / step + 1);
  FootprintSums f;
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3f& q = pts[k];
    const auto [a, b] = ax.coords(q);
    ax.s_lo = std::min(ax.s_lo, a), ax.s_hi = std::max(ax.s_hi, a);
    ax.b_lo = std::min(ax.b_lo, b), ax.b_hi = std::max(ax.b_hi, b);
    ax.zlo = std::min(ax.zlo, q.z()), ax.zhi = std::max(ax.zhi, q.z());
    f.add(q);
  }
  footprint = f;
  for (std::size_t k = 0; k < n; k += step) {  // every step-th point
    const Eigen::Vector2f d = pts[k].head<2>() - ax.m2;
    ax.s.push_back(d.dot(ax.major));
    ax.t.push_back(d.dot(ax.minor));
  }
}

/// Pass 3: the area (§5.1.1), occupied cells of a grid in the component's own plane, in a bitmap.
float occupiedArea(const std::vector<Eigen::Vector3f>& pts, const OwnAxes& ax, float area_cell) {
  const std::size_t n = pts.size();
  const float inv = 1.0f / area_cell;
  const std::size_t wa = std::size_t((ax.s_hi - ax.s_lo) * inv) + 1, wb = std::size_t((ax.b_hi - ax.b_lo) * inv) + 1;
  std::size_t cells = 0;
  if (wa * wb <= (std::size_t(1) << 24)) {
    std::vector<std::uint8_t> bits(wa * wb, 0);
    for (std::size_t k = 0; k < n; ++k) {
      const auto [a, b] = ax.coords(pts[k]);
      const std::size_t cell = std::size_t((a - ax.s_lo) * inv) * wb + std::size_t((b - ax.b_lo) * inv);
      cells += bits[cell] == 0;
      bits[cell] = 1;
    }
  } else {  // a huge sparse extent (a cloud in millimetres): count distinct cells by sorting
    std::vector<std::int64_t> keys(n);
    for (std::size_t k = 0; k < n; ++k) {
      const auto [a, b] = ax.coords(pts[k]);
      keys[k] = (std::int64_t(std::floor(a * inv)) << 32) ^ (std::int64_t(std::floor(b * inv)) & 0xFFFFFFFF);
    }
    std::sort(keys.begin(), keys.end());
    cells = std::size_t(std::unique(keys.begin(), keys.end()) - keys.begin());
  }
  return float(cells) * area_cell * area_cell;
}

/// Pass 4, H only: height and its spread per area, not per point (a decision of ours,
/// docs/EXTRACTION.md "Features"). The sensor samples a surface unevenly: a mattress seen from afar
/// at a grazing angle gets a return every few centimetres on its flat top and many on its rounded
/// rim facing the sensor, a few cm lower, and per point the rim held half the plane. Each point
/// weighs 1 / (the points in its cell of a grid kFeatureCellFactor area cells wide), so each patch
/// of surface counts by its area, as in a model merged from many views on a voxel grid.
void areaWeightedHeight(const std::vector<Eigen::Vector3f>& pts, const OwnAxes& ax, float area_cell, Component& c) {
  const std::size_t n = pts.size();
  const float ginv = 1.0f / area_cell / kFeatureCellFactor;
  const std::size_t ga = std::size_t((ax.s_hi - ax.s_lo) * ginv) + 1, gb = std::size_t((ax.b_hi - ax.b_lo) * ginv) + 1;
  if (ga * gb > (std::size_t(1) << 22)) return;
  std::vector<std::uint32_t> count(ga * gb, 0);
  auto cellOf = [&](std::size_t k) {
    const auto [a, b] = ax.coords(pts[k]);
    return std::size_t((a - ax.s_lo) * ginv) * gb + std::size_t((b - ax.b_lo) * ginv);
  };
  for (std::size_t k = 0; k < n; ++k) ++count[cellOf(k)];
  double w_sum = 0, z_sum = 0, zz_sum = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double w = 1.0 / double(count[cellOf(k)]);
    const double z = double(pts[k].z() - ax.ref.z());
    w_sum += w, z_sum += w * z, zz_sum += w * z * z;
  }
  const double mz = z_sum / w_sum;
  c.height = ax.ref.z() + float(mz);
  c.height_std = float(std::sqrt(std::max(0.0, zz_sum / w_sum - mz * mz)));
}

/// The oriented box: along the horizontal principal axis (a V's and a leg's). An H seen in part (a
/// bed's mattress cut along its diagonal by an occluder or the frame) has its principal axis along
/// the part seen, not along the plane's edges, and its box along that axis can be longer than the
/// whole plane (a decision of ours, docs/EXTRACTION.md "Features"): an H's box lies along the
/// minimum-area rectangle around the sample's convex hull, one of whose sides lies on a hull edge,
/// the plane's own edge where one is seen; the extents are the robust ones along it. (The smaller
/// of the two robust boxes would not do: on a right triangle the box along its principal axis is as
/// small as the one along its legs, and longer.)
void orientedBox(const OwnAxes& ax, Component& c) {
  const std::vector<float>&s = ax.s, &t = ax.t;
  auto [s0, s1] = robustRange(s);
  auto [t0, t1] = robustRange(t);
  Eigen::Vector2f bx = ax.major, by = ax.minor;
  if (ax.horizontal && s.size() >= 8) {
    // The hull of at most 1024 of the sample's points (its direction, not its extents).
    const std::size_t hstep = s.size() / 1024 + 1;
    std::vector<cv::Point2f> st, hull;
    st.reserve(s.size() / hstep + 1);
    for (std::size_t k = 0; k < s.size(); k += hstep) st.emplace_back(s[k], t[k]);
    cv::convexHull(st, hull);
    const float ang = cv::minAreaRect(hull).angle * float(M_PI / 180.0);
    const float ca = std::cos(ang), sa = std::sin(ang);
    std::vector<float> u(s.size()), v(s.size());
    for (std::size_t k = 0; k < s.size(); ++k) u[k] = ca * s[k] + sa * t[k], v[k] = -sa * s[k] + ca * t[k];
    std::tie(s0, s1) = robustRange(u);
    std::tie(t0, t1) = robustRange(v);
    bx = ca * ax.major + sa * ax.minor;
    by = -sa * ax.major + ca * ax.minor;
    if (s1 - s0 < t1 - t0) {  // x along the longer side, as the principal axis is
      const Eigen::Vector2f a = bx;
      bx = by, by = -a;
      std::tie(s0, s1, t0, t1) = std::make_tuple(t0, t1, -s1, -s0);
    }
  }
  const Eigen::Vector2f mid = ax.m2 + bx * (0.5f * (s0 + s1)) + by * (0.5f * (t0 + t1));
  c.box.center = Eigen::Vector3f(mid.x(), mid.y(), 0.5f * (ax.zlo + ax.zhi));
  c.box.size = Eigen::Vector3f(s1 - s0, t1 - t0, ax.zhi - ax.zlo);
  c.box.yaw = std::atan2(bx.y(), bx.x());
  c.normal = ax.horizontal ? Eigen::Vector3f::UnitZ() : Eigen::Vector3f(ax.minor.x(), ax.minor.y(), 0);
}

/// A leg stands on the floor: a thin upright that ends higher is something else (a column of drawer
/// handles, a lamp's stem) and is no component (docs/EXTRACTION.md), unless it stands on an H (an
/// open backrest's post: within post_foot of the height of an H among components [0, k) it stands
/// over, that H's box grown by post_foot).
bool standsOnSomething(const Context& ctx, const std::vector<Eigen::Vector3f>& pts, const Component& c, std::size_t k) {
  const ExtractionParams& p = ctx.p;
  float lowest = std::numeric_limits<float>::max();
  for (const Eigen::Vector3f& q : pts) lowest = std::min(lowest, q.z());
  if (lowest <= p.leg_max_bottom) return true;
  if (p.post_foot <= 0) return false;
  const Eigen::Vector3f& mid = c.box.center;
  for (std::size_t j = 0; j < k; ++j) {
    const Component& h = ctx.r.components[j];
    if (h.type != ComponentType::Horizontal || h.indices.size() < 3) continue;
    if (std::abs(lowest - h.height) > p.post_foot) continue;
    const Eigen::Vector2f d = mid.head<2>() - h.box.center.head<2>();
    const float cy = std::cos(h.box.yaw), sy = std::sin(h.box.yaw);
    const float u = d.x() * cy + d.y() * sy, v = -d.x() * sy + d.y() * cy;
    if (std::abs(u) <= 0.5f * h.box.size.x() + p.post_foot && std::abs(v) <= 0.5f * h.box.size.y() + p.post_foot)
      return true;
  }
  return false;
}

/// Features of component k and its final type; a component that is none (too small an H, a leg in
/// the air) loses its points.
void classify(Context& ctx, std::size_t k, std::vector<Eigen::Vector3f>& pts) {
  const ExtractionParams& p = ctx.p;
  Component& c = ctx.r.components[k];
  FootprintSums footprint;
  featuresOf(ctx.cloud.points, pts, c, p.area_cell, footprint);
  // A steep region is vertical structure that fits one height band (a headboard's upper strip above
  // a mattress, a couch's arm's inner face): a vertical plane (docs/EXTRACTION.md).
  if (c.type == ComponentType::Horizontal && p.steep_plane > 0 &&
      std::abs(c.eigenvectors.col(0).z()) < std::cos(p.steep_plane * float(M_PI / 180.0))) {
    c.type = ComponentType::Vertical;
    featuresOf(ctx.cloud.points, pts, c, p.area_cell, footprint);
  }
  // H regions must cover min_plane_area by the area feature itself (fine grid), not only by cells.
  if (c.type == ComponentType::Horizontal && c.area < p.min_plane_area) c.indices.clear();
  // Leg or vertical plane (§5.3.2): a leg has a small horizontal cross-section both ways.
  if (c.type != ComponentType::Horizontal && isLegLike(pts, p.leg_max_extent, &footprint)) c.type = ComponentType::Leg;
  if (c.type == ComponentType::Leg && !standsOnSomething(ctx, pts, c, k)) c.indices.clear();
}

/// The components ordered H, V, L (stable) with ids their positions; the region maps renamed.
void finalIds(ExtractionResult& r) {
  r.components.erase(
      std::remove_if(r.components.begin(), r.components.end(), [](const Component& c) { return c.indices.size() < 3; }),
      r.components.end());
  std::stable_sort(r.components.begin(), r.components.end(),
                   [](const Component& a, const Component& b) { return int(a.type) < int(b.type); });
  std::vector<int> old_to_new(r.components.empty() ? 0 : std::size_t(r.components.back().id) + 1, -1);
  for (const Component& c : r.components) old_to_new.resize(std::max(old_to_new.size(), std::size_t(c.id) + 1), -1);
  for (std::size_t k = 0; k < r.components.size(); ++k) {
    Component& c = r.components[k];
    old_to_new[std::size_t(c.id)] = int(k);
    c.id = int(k);
    (c.type == ComponentType::Horizontal ? r.horizontal_points : r.vertical_points) += c.indices.size();
  }
  auto remap = [&](ProjectionImage& img) {
    for (auto& v : img.regions) v = (v < 0 || std::size_t(v) >= old_to_new.size()) ? -1 : old_to_new[std::size_t(v)];
  };
  for (auto& img : r.peak_images) {
    remap(img);
    for (auto& v : img.regions)  // a steep region, now a V, is no plane of its peak
      if (v >= 0 && r.components[std::size_t(v)].type != ComponentType::Horizontal) v = -1;
  }
  remap(r.vertical_image);
  r.unassigned_points = r.above_points - r.horizontal_points - r.vertical_points;
}

}  // namespace

void featuresOf(const std::vector<Eigen::Vector3f>& points, std::vector<Eigen::Vector3f>& pts, Component& c,
                float area_cell, FootprintSums& footprint) {
  pts.resize(c.indices.size());
  if (c.indices.empty()) return;
  OwnAxes ax = moments(points, pts, c);
  ranges(pts, ax, footprint);
  c.area = occupiedArea(pts, ax, area_cell);
  if (ax.horizontal && pts.size() > 1) areaWeightedHeight(pts, ax, area_cell, c);
  orientedBox(ax, c);
}

void finishComponents(Context& ctx) {
  reportProgress(ctx.progress, 0.9, "features");
  std::vector<Eigen::Vector3f> pts;  // the component's points, contiguous
  for (std::size_t k = 0; k < ctx.r.components.size(); ++k) {
    Component& c = ctx.r.components[k];
    c.id = int(k);  // index before sorting
    if (c.indices.size() >= 3) classify(ctx, k, pts);
  }
  finalIds(ctx.r);
}

}  // namespace fg::extract
