// The height-histogram extraction of geometric components (thesis chapter 4, §5.1, §5.3.2).
// METHOD.md "Geometric components" steps 1-7; decisions in docs/EXTRACTION.md.
#include "furnigraph/components.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <tuple>
#include <unordered_map>
#include <utility>

#include <Eigen/Eigenvalues>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "furnigraph/error.h"
#include "nn.h"
#include "select.h"
#include "voxel.h"

namespace fg {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

/// xy bounds and grid geometry of a set of points.
struct Grid {
  Eigen::Vector2f origin;
  float cell = 0.02f;
  float inv = 50.0f;  // 1 / cell: a multiply per point, not a division
  int w = 0, h = 0;
  /// The cell as v * w + u, and packed as (v << 16) | u (gridOver keeps w and h below 2^16): the
  /// passes over a peak's band read u and v back without a division per point.
  int cellOf(const Eigen::Vector3f& p, int& packed) const {
    const int u = std::clamp(int((p.x() - origin.x()) * inv), 0, w - 1);
    const int v = std::clamp(int((p.y() - origin.y()) * inv), 0, h - 1);
    packed = (v << 16) | u;
    return v * w + u;
  }
  int cellOf(const Eigen::Vector3f& p) const {
    int packed;
    return cellOf(p, packed);
  }
  Eigen::Vector2f centre(int u, int v) const {
    return origin + Eigen::Vector2f((float(u) + 0.5f) * cell, (float(v) + 0.5f) * cell);
  }
};

/// The grid of cells of `cell` over the xy bounds [lo, hi].
Grid gridOver(const Eigen::Vector2f& lo, const Eigen::Vector2f& hi, float cell) {
  Grid g;
  // Never more than 2048 cells a side (a cloud in millimetres would otherwise ask for gigabytes).
  const float ext = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  g.cell = std::max(cell, ext / 2040.0f);
  g.inv = 1.0f / g.cell;
  g.origin = lo - Eigen::Vector2f::Constant(2 * g.cell);
  g.w = std::max(1, int((hi.x() - g.origin.x()) / g.cell) + 3);
  g.h = std::max(1, int((hi.y() - g.origin.y()) / g.cell) + 3);
  return g;
}

void fillImage(ProjectionImage& img, const Grid& g) {
  img.origin = g.origin;
  img.cell = g.cell;
  img.width = g.w;
  img.height = g.h;
  img.counts.assign(std::size_t(g.w) * std::size_t(g.h), 0);
  img.regions.assign(img.counts.size(), -1);
}

std::vector<Eigen::Vector2f> contourOf(const cv::Mat& mask, const Grid& g) {
  std::vector<std::vector<cv::Point>> cs;
  cv::findContours(mask, cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  std::vector<Eigen::Vector2f> out;
  std::size_t best = 0;
  for (std::size_t k = 1; k < cs.size(); ++k)
    if (cs[k].size() > cs[best].size()) best = k;
  if (cs.empty()) return out;
  for (const cv::Point& q : cs[best]) out.push_back(g.centre(q.x, q.y));
  return out;
}

/// Robust extent of values (their 1st and 99th percentile), in O(n) from a 512-bin histogram: exact
/// to (max - min) / 512, a fraction of a centimetre for furniture.
std::pair<float, float> robustRange(const std::vector<float>& v) {
  if (v.empty()) return {0.0f, 0.0f};
  const auto mm = std::minmax_element(v.begin(), v.end());
  const float lo = *mm.first, hi = *mm.second;
  if (!(hi > lo)) return {lo, hi};
  constexpr int kBins = 512;
  std::array<std::uint32_t, kBins> h{};
  const float scale = float(kBins) / (hi - lo);
  if (!std::isfinite(hi - lo) || !std::isfinite(scale) || !(scale > 0))
    return {lo, hi};  // no float scale holds the spread
  for (float x : v) ++h[std::size_t(std::min(kBins - 1, int((x - lo) * scale)))];
  const std::size_t cut = v.size() / 100;
  std::size_t acc = 0;
  int a = 0, b = kBins - 1;
  while (a < kBins - 1 && acc + h[std::size_t(a)] <= cut) acc += h[std::size_t(a++)];
  acc = 0;
  while (b > a && acc + h[std::size_t(b)] <= cut) acc += h[std::size_t(b--)];
  return {lo + float(a) / scale, lo + float(b + 1) / scale};
}

/// The xy bounding box of points and the float sum of their xy, in the order of the points (the
/// leg test's first pass; the features compute the same in their own pass).
struct FootprintSums {
  Eigen::Vector2f lo{1e30f, 1e30f}, hi{-1e30f, -1e30f}, sum = Eigen::Vector2f::Zero();
  void add(const Eigen::Vector3f& p) {
    const Eigen::Vector2f q = p.head<2>();
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
    sum += q;
  }
};

/// A leg's horizontal cross-section: both extents at most `max_extent`. Measured like a minimum-area
/// rectangle (orientations every 5 degrees; a square leg seen diagonally shows an L whose principal
/// axis is its diagonal), each extent noise-robustly as the 5th-95th percentile range / 0.9 (the
/// share of a uniform width that range spans).
bool isLegLike(const std::vector<Eigen::Vector3f>& pts, float max_extent, const FootprintSums* known = nullptr) {
  const std::size_t n = pts.size();
  if (n < 3) return false;
  // One pass (unless the caller has made it): a structure whose bounding box is far larger than a
  // leg is no leg (walls).
  FootprintSums f;
  if (known) {
    f = *known;
  } else {
    for (const Eigen::Vector3f& p : pts) f.add(p);
  }
  if ((f.hi - f.lo).minCoeff() > 2.5f * max_extent) return false;
  const Eigen::Vector2f m = f.sum / float(n);
  // The orientation scan on at most 512 evenly spaced points.
  const std::size_t step = std::max<std::size_t>(1, n / 512);
  std::vector<Eigen::Vector2f> d;
  d.reserve(n / step + 1);
  for (std::size_t k = 0; k < n; k += step) d.push_back(pts[k].head<2>() - m);
  std::vector<float> a(d.size());
  // Exact early rejection (most candidates are walls and planes): if the scan below accepts at some
  // orientation (u, v), both 5-95 % ranges are at most 0.9 B with B = 1.5 max_extent, so at least
  // n - 4 (n / 20) points lie in a 0.9 B square, and along any direction w their projections span at
  // most 0.9 sqrt(2) B. Along the principal axis, a histogram bounds from below the shortest window
  // holding that many points (core/src/select.h); wider means no orientation can accept.
  // Whatever this test lets through gets the full scan, so the answer is the scan's own.
  {
    Eigen::Matrix2f cov = Eigen::Matrix2f::Zero();
    for (const Eigen::Vector2f& q : d) cov.noalias() += q * q.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2f> es(cov);
    Eigen::Vector2f w = es.eigenvectors().col(1);
    if (!w.allFinite() || w.norm() < 0.5f) w = Eigen::Vector2f::UnitX();
    for (std::size_t k = 0; k < d.size(); ++k) a[k] = d[k].dot(w);
    const float bound = 0.9f * std::sqrt(2.0f) * 1.5f * max_extent;
    if (detail::shortestWindowLowerBound(a, a.size() - 4 * (a.size() / 20)) > bound) return false;
  }
  std::vector<float> tmp;
  auto extent = [&](const Eigen::Vector2f& dir) {
    for (std::size_t k = 0; k < d.size(); ++k) a[k] = d[k].dot(dir);
    const std::size_t lo = a.size() / 20, hi = a.size() - 1 - a.size() / 20;
    const auto [x0, x1] = detail::orderStatistics(a, lo, hi, tmp);
    return (x1 - x0) / 0.9f;
  };
  // A leg's cross-section fits max_extent both ways; or, a little larger (a merged cloud's leg,
  // blurred by noise and registration by a centimetre or two), it is compact: no longer than
  // 1.5 max_extent and at most twice as long as wide (a plane's section is many times longer).
  for (int deg = 0; deg < 90; deg += 5) {
    const float t = float(deg) * float(M_PI) / 180.0f;
    const Eigen::Vector2f u(std::cos(t), std::sin(t)), v(-u.y(), u.x());
    const float eu = extent(u), ev = extent(v);
    const float big = std::max(eu, ev), small = std::min(eu, ev);
    if (big <= max_extent || (big <= 1.5f * max_extent && big <= 2.0f * small)) return true;
  }
  return false;
}

/// An allocator whose resize leaves new elements uninitialised: every per-point buffer below is
/// written before it is read, and resize, which grows each back to the cloud's size on every frame,
/// would otherwise zero 1.2 MB a buffer per 640x480 frame for nothing.
template <class T>
struct NoInitAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = NoInitAllocator<U>;
  };
  NoInitAllocator() = default;
  template <class U>
  NoInitAllocator(const NoInitAllocator<U>&) noexcept {}
  template <class U>
  void construct(U* at) noexcept {
    ::new (static_cast<void*>(at)) U;
  }
  template <class U, class... Args>
  void construct(U* at, Args&&... args) {
    ::new (static_cast<void*>(at)) U(std::forward<Args>(args)...);
  }
};
template <class T>
using Scratch = std::vector<T, NoInitAllocator<T>>;

/// A point sorted by height bin: its cell of the peaks' grid (packed, Grid::cellOf) and its height.
struct CellZ {
  int cell;
  float z;
};

/// Per-point buffers, kept per thread between calls (capacity reused: no page faults on every frame
/// at camera rate); each call clears them first. Reached through a function that is not inlined:
/// a thread_local in a shared library costs a __tls_get_addr call on every access the compiler
/// does not hoist (3 % of the extraction's time), and a reference bound to it directly is no help.
struct Buffers {
  Scratch<int> above, bin_of, by_bin, wall_cell;
  Scratch<CellZ> bin_cz;
  std::vector<char> in_plane;
};
[[gnu::noinline]] Buffers& threadBuffers() {
  thread_local Buffers buffers;
  return buffers;
}

}  // namespace

std::vector<ParamSpec> ExtractionParams::describe() {
  ParamTable<ExtractionParams> t;
  t.real("floor-threshold", &ExtractionParams::floor_threshold, "m", 0, 0.5, "points below are floor and removed")
      .real("max-height", &ExtractionParams::max_height, "m", 0.2, 20, "points above are ignored (ceilings)")
      .real("bin-size", &ExtractionParams::bin_size, "m", 0.002, 0.2, "height-histogram bin (thesis Fig. 4.3)")
      .real("rdp-epsilon", &ExtractionParams::rdp_epsilon, "", 0.001, 0.5,
            "Douglas-Peucker tolerance, share of the highest histogram count")
      .integer("min-peak-points", &ExtractionParams::min_peak_points, "", 1, 10000000,
               "peaks with fewer points are dropped")
      .boolean("residual-peaks", &ExtractionParams::residual_peaks,
               "search the histogram again without the planes found (a small seat beside a large table top)")
      .real("local-tile", &ExtractionParams::local_tile, "m", 0, 20,
            "with residual-peaks, in a view of a room (an organized cloud): search the residual of each floor tile "
            "this wide (tiles overlap by half) for the peaks of small planes that other furniture's points bury in "
            "the whole room's histogram (0: none)")
      .real("local-min-area", &ExtractionParams::local_min_area, "m^2", 0, 100,
            "a plane found in a tile's residual (local-tile) has at least this area")
      .real("cell-size", &ExtractionParams::cell_size, "m", 0.002, 0.2, "cell of the floor-projection images")
      .real("min-plane-area", &ExtractionParams::min_plane_area, "m^2", 0, 100, "smaller regions are noise or slivers")
      .real("min-plane-width", &ExtractionParams::min_plane_width, "m", 0, 2, "thinner regions are wall slivers")
      .real("close-gap", &ExtractionParams::close_gap, "m", 0, 0.5,
            "gaps between sampled rows a plane may have (grazing views) before it falls apart")
      .real("close-gap-max", &ExtractionParams::close_gap_max, "m", 0, 0.5,
            "an organized view samples a far plane seen at a grazing angle in rows further apart than close-gap: "
            "there the gap allowed is the rows' expected spacing, up to this (0: close-gap everywhere)")
      .real("max-plane-std", &ExtractionParams::max_plane_std, "m", 0.001, 1,
            "an H region's heights may spread this much (a wall's sliver spreads over the band)")
      .real("planar-fraction", &ExtractionParams::planar_fraction, "", 0, 1,
            "share of a cell's points that must lie in the peak's band (a wall's cells hold a few %)")
      .real("vertical-cell", &ExtractionParams::vertical_cell, "m", 0.002, 0.2, "cell of the 2D floor histogram")
      .integer("vertical-min-count", &ExtractionParams::vertical_min_count, "", 1, 100000,
               "points a cell needs to be lit")
      .real("vertical-min-span", &ExtractionParams::vertical_min_span, "m", 0, 3,
            "height span of a vertical cell's points")
      .real("line-width", &ExtractionParams::line_width, "m", 0.01, 2, "a cluster thinner than this is one line")
      .integer("max-lines", &ExtractionParams::max_lines, "", 1, 16, "lines a cluster is split into, at most")
      .real("vertical-gap", &ExtractionParams::vertical_gap, "m", 0.005, 3,
            "a V/L candidate is split where its heights have a gap this large")
      .integer("min-component-points", &ExtractionParams::min_component_points, "", 3, 10000000,
               "smaller candidates are dropped")
      .real("min-vertical-height", &ExtractionParams::min_vertical_height, "m", 0, 3,
            "V/L candidates span this height at least")
      .real("wall-cell", &ExtractionParams::wall_cell, "m", 0.01, 1,
            "cell of the floor grid that finds tall vertical structure for the peak histogram")
      .real("wall-cell-std", &ExtractionParams::wall_cell_std, "m", 0, 5,
            "a cell whose heights spread more is vertical structure, left out of the peak histogram (0: none)")
      .real("max-band", &ExtractionParams::max_band, "m", 0.02, 5,
            "a peak band wider than this shrinks to the bins above half its height (small peaks on walls)")
      .real("leg-max-extent", &ExtractionParams::leg_max_extent, "m", 0.005, 1, "both horizontal extents below: a leg")
      .real("leg-max-bottom", &ExtractionParams::leg_max_bottom, "m", 0, 3,
            "a leg's lowest point is below this (it stands on the floor); thin uprights ending higher are dropped")
      .real("steep-plane", &ExtractionParams::steep_plane, "deg", 0, 90,
            "an H region whose flattest direction (PCA) is this far from vertical is a vertical plane: a "
            "headboard's upper strip in one height band (0: off)")
      .real("post-foot", &ExtractionParams::post_foot, "m", 0, 1,
            "... unless their lowest point is this close to an H plane's height, over the plane's box: a post "
            "standing on it (an open backrest's; 0: off)")
      .real("area-cell", &ExtractionParams::area_cell, "m", 0.002, 0.2, "grid cell of the area feature")
      .boolean("follow-spacing", &ExtractionParams::follow_spacing,
               "a cloud sampled sparser than cell-size (a room scan): the cells, the gaps closed and the point "
               "counts scale to its point spacing");
  return t.specs();
}

std::vector<int> simplifyPolyline(const std::vector<Eigen::Vector2f>& pts, float epsilon) {
  std::vector<int> keep;
  if (pts.empty()) return keep;
  if (pts.size() < 3) {
    for (std::size_t i = 0; i < pts.size(); ++i) keep.push_back(int(i));
    return keep;
  }
  std::vector<char> mark(pts.size(), 0);
  mark.front() = mark.back() = 1;
  std::vector<std::pair<int, int>> stack{{0, int(pts.size()) - 1}};
  while (!stack.empty()) {  // iterative: no recursion depth limit
    const auto [a, b] = stack.back();
    stack.pop_back();
    const Eigen::Vector2f pa = pts[std::size_t(a)], d = pts[std::size_t(b)] - pa;
    const float len = d.norm();
    float best = -1.0f;
    int at = -1;
    for (int i = a + 1; i < b; ++i) {
      const Eigen::Vector2f q = pts[std::size_t(i)] - pa;
      const float dist = len > 1e-12f ? std::abs(d.x() * q.y() - d.y() * q.x()) / len : q.norm();
      if (dist > best) best = dist, at = i;
    }
    if (at >= 0 && best > epsilon) {
      mark[std::size_t(at)] = 1;
      stack.push_back({a, at});
      stack.push_back({at, b});
    }
  }
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (mark[i]) keep.push_back(int(i));
  return keep;
}

namespace {

/// The cell of an H's per-area height and spread, in area cells (pass 4 of featuresOf).
constexpr float kFeatureCellFactor = 4.0f;

/// computeFeatures on the component's points, which its first pass copies in order into `pts`
/// (`pts[k]` is point c.indices[k]: the later passes, and the leg test, read contiguous memory
/// instead of the cloud at random). `footprint` gets the points' xy box and sum (the leg test).
void featuresOf(const std::vector<Eigen::Vector3f>& points, std::vector<Eigen::Vector3f>& pts, Component& c,
                float area_cell, FootprintSums& footprint) {
  const std::size_t n = c.indices.size();
  pts.resize(n);
  if (n == 0) return;
  // Pass 1: the copy, mean and covariance (relative to the first point, for precision in float sums).
  const Eigen::Vector3f ref = points[std::size_t(c.indices[0])];
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sq = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3f pt = points[std::size_t(c.indices[k])];
    pts[k] = pt;
    const Eigen::Vector3d q = (pt - ref).cast<double>();
    sum += q;
    sq.noalias() += q * q.transpose();
  }
  const Eigen::Vector3d mrel = sum / double(n);
  Eigen::Matrix3d cov = sq / double(n) - mrel * mrel.transpose();
  cov = 0.5 * (cov + cov.transpose());
  c.center = ref + mrel.cast<float>();
  c.height = c.center.z();
  c.height_std = float(std::sqrt(std::max(0.0, cov(2, 2))));
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  c.eigenvalues = es.eigenvalues().cwiseMax(0.0).cast<float>();
  c.eigenvectors = es.eigenvectors().cast<float>();
  if (!c.eigenvectors.allFinite()) c.eigenvectors.setIdentity();
  // The horizontal principal direction: from the xy block of the same covariance.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es2(cov.topLeftCorner<2, 2>());
  Eigen::Vector2f major = es2.eigenvectors().col(1).cast<float>();
  if (!major.allFinite() || major.norm() < 1e-6f) major = Eigen::Vector2f::UnitX();
  major.normalize();
  const Eigen::Vector2f minor(-major.y(), major.x());
  const Eigen::Vector2f m2 = c.center.head<2>();
  // Pass 2: ranges in the component's own axes (s along the principal axis, t across, z), and an
  // evenly spaced sample of at most 4096 points for the robust extents.
  const bool horizontal = c.type == ComponentType::Horizontal;
  const std::size_t step = std::max<std::size_t>(1, n / 4096);
  std::vector<float> s, t;
  s.reserve(n / step + 1);
  t.reserve(n / step + 1);
  float s_lo = 1e30f, s_hi = -1e30f, b_lo = 1e30f, b_hi = -1e30f, zlo = 1e30f, zhi = -1e30f;
  FootprintSums f;
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3f& q = pts[k];
    const Eigen::Vector2f d = q.head<2>() - m2;
    const float a = d.dot(major), b = horizontal ? d.dot(minor) : q.z();
    s_lo = std::min(s_lo, a), s_hi = std::max(s_hi, a);
    b_lo = std::min(b_lo, b), b_hi = std::max(b_hi, b);
    zlo = std::min(zlo, q.z()), zhi = std::max(zhi, q.z());
    f.add(q);
  }
  footprint = f;
  for (std::size_t k = 0; k < n; k += step) {  // every step-th point
    const Eigen::Vector2f d = pts[k].head<2>() - m2;
    s.push_back(d.dot(major));
    t.push_back(d.dot(minor));
  }
  // Pass 3: area (§5.1.1), occupied cells of a grid in the component's own plane, in a bitmap.
  const float inv = 1.0f / area_cell;
  const std::size_t wa = std::size_t((s_hi - s_lo) * inv) + 1, wb = std::size_t((b_hi - b_lo) * inv) + 1;
  std::size_t cells = 0;
  auto coords = [&](std::size_t k) {
    const Eigen::Vector3f& q = pts[k];
    const Eigen::Vector2f d = q.head<2>() - m2;
    return std::make_pair(d.dot(major), horizontal ? d.dot(minor) : q.z());
  };
  if (wa * wb <= (std::size_t(1) << 24)) {
    std::vector<std::uint8_t> bits(wa * wb, 0);
    for (std::size_t k = 0; k < n; ++k) {
      const auto [a, b] = coords(k);
      const std::size_t cell = std::size_t((a - s_lo) * inv) * wb + std::size_t((b - b_lo) * inv);
      cells += bits[cell] == 0;
      bits[cell] = 1;
    }
  } else {  // a huge sparse extent (a cloud in millimetres): count distinct cells by sorting
    std::vector<std::int64_t> keys(n);
    for (std::size_t k = 0; k < n; ++k) {
      const auto [a, b] = coords(k);
      keys[k] = (std::int64_t(std::floor(a * inv)) << 32) ^ (std::int64_t(std::floor(b * inv)) & 0xFFFFFFFF);
    }
    std::sort(keys.begin(), keys.end());
    cells = std::size_t(std::unique(keys.begin(), keys.end()) - keys.begin());
  }
  c.area = float(cells) * area_cell * area_cell;
  // Pass 4, H only: height and its spread per area, not per point (a decision of ours,
  // docs/EXTRACTION.md "Features"). The sensor samples a surface unevenly: a mattress seen from
  // 3 m at a grazing angle gets a return every few centimetres on its flat top and many on its
  // rounded rim facing the sensor, 3-6 cm lower, and per point the rim held half the plane
  // (height_std 0.027 m against the model's 0.006: no candidate, Table 6.1). Each point weighs
  // 1 / (the points in its cell of a grid four area cells wide, 4 cm by default), so each patch
  // of surface counts by its area, as in a model merged from many views on a voxel grid.
  if (horizontal && n > 1) {
    const float ginv = inv / kFeatureCellFactor;
    const std::size_t ga = std::size_t((s_hi - s_lo) * ginv) + 1, gb = std::size_t((b_hi - b_lo) * ginv) + 1;
    if (ga * gb <= (std::size_t(1) << 22)) {
      std::vector<std::uint32_t> count(ga * gb, 0);
      auto cellOf = [&](std::size_t k) {
        const auto [a, b] = coords(k);
        return std::size_t((a - s_lo) * ginv) * gb + std::size_t((b - b_lo) * ginv);
      };
      for (std::size_t k = 0; k < n; ++k) ++count[cellOf(k)];
      double w_sum = 0, z_sum = 0, zz_sum = 0;
      for (std::size_t k = 0; k < n; ++k) {
        const double w = 1.0 / double(count[cellOf(k)]);
        const double z = double(pts[k].z() - ref.z());
        w_sum += w, z_sum += w * z, zz_sum += w * z * z;
      }
      const double mz = z_sum / w_sum;
      c.height = ref.z() + float(mz);
      c.height_std = float(std::sqrt(std::max(0.0, zz_sum / w_sum - mz * mz)));
    }
  }
  // Oriented extent: the horizontal principal axis gives a V's and a leg's box its yaw (an H's: below).
  auto [s0, s1] = robustRange(s);
  auto [t0, t1] = robustRange(t);
  Eigen::Vector2f ax = major, ay = minor;
  // An H seen in part (a bed's mattress cut along its diagonal by an occluder or the frame) has
  // its principal axis along the part seen, not along the plane's edges, and its box along that
  // axis can be longer than the whole plane (a decision of ours, docs/EXTRACTION.md "Features"):
  // an H's box lies along the minimum-area rectangle around the sample's convex hull, one of
  // whose sides lies on a hull edge, the plane's own edge where one is seen; the extents are the
  // robust ones along it. (The smaller of the two robust boxes would not do: on a right triangle
  // the box along its principal axis is as small as the one along its legs, and longer.)
  if (horizontal && s.size() >= 8) {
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
    ax = ca * major + sa * minor;
    ay = -sa * major + ca * minor;
    if (s1 - s0 < t1 - t0) {  // x along the longer side, as the principal axis is
      const Eigen::Vector2f a = ax;
      ax = ay, ay = -a;
      std::tie(s0, s1, t0, t1) = std::make_tuple(t0, t1, -s1, -s0);
    }
  }
  const Eigen::Vector2f mid = m2 + ax * (0.5f * (s0 + s1)) + ay * (0.5f * (t0 + t1));
  c.box.center = Eigen::Vector3f(mid.x(), mid.y(), 0.5f * (zlo + zhi));
  c.box.size = Eigen::Vector3f(s1 - s0, t1 - t0, zhi - zlo);
  c.box.yaw = std::atan2(ax.y(), ax.x());
  c.normal = c.type == ComponentType::Horizontal ? Eigen::Vector3f::UnitZ() : Eigen::Vector3f(minor.x(), minor.y(), 0);
}

}  // namespace

void setImageThreads(int threads) {
  cv::setNumThreads(threads < 0 ? -1 : threads);
}

void computeFeatures(const Cloud& cloud, Component& c, float area_cell) {
  std::vector<Eigen::Vector3f> pts;
  FootprintSums footprint;
  featuresOf(cloud.points, pts, c, area_cell, footprint);
}

namespace {
/// A band less than this below the sensor (or above it) is seen edge-on or from below: it shows
/// no top sampled in rows, and the wider closing leaves it alone (applied there, it gave the real
/// office1 cloud 53 components, not 46).
constexpr float kMinSensorRise = 0.05f;

/// The angle between the rays of two neighbouring rows of an organized cloud [rad] (1/fy at the
/// image's middle): the median over up to 400 pairs of finite points in the middle columns, rays
/// from cloud.origin. 0 for an unorganized cloud (a merged model cloud has no rows).
float rowAngleStep(const Cloud& cloud) {
  if (!cloud.organized() || cloud.width < 3 || cloud.height < 3 ||
      cloud.points.size() != std::size_t(cloud.width) * cloud.height)
    return 0.0f;
  std::vector<float> steps;
  steps.reserve(400);
  const std::uint32_t w = cloud.width, h = cloud.height;
  // Up to 20 columns about the middle (all of a narrower image's).
  const std::uint32_t u0 = w > 20 ? w / 2 - 10 : 0, u1 = std::min(w, u0 + 20);
  for (std::uint32_t u = u0; u < u1 && steps.size() < 400; ++u) {
    for (std::uint32_t v = h / 4; v + 1 < 3 * h / 4 && steps.size() < 400; v += std::max<std::uint32_t>(1, h / 40)) {
      const Eigen::Vector3f& a = cloud.points[std::size_t(v) * w + u];
      const Eigen::Vector3f& b = cloud.points[std::size_t(v + 1) * w + u];
      if (!a.allFinite() || !b.allFinite()) continue;
      const Eigen::Vector3f ra = (a - cloud.origin).normalized(), rb = (b - cloud.origin).normalized();
      steps.push_back(std::atan2(ra.cross(rb).norm(), ra.dot(rb)));
    }
  }
  if (steps.size() < 10) return 0.0f;
  std::nth_element(steps.begin(), steps.begin() + std::ptrdiff_t(steps.size() / 2), steps.end());
  return steps[steps.size() / 2];
}
}  // namespace

float pointSpacing(const Cloud& cloud, float z_lo, float z_hi) {
  auto inRange = [&](const Eigen::Vector3f& q) { return q.allFinite() && q.z() >= z_lo && q.z() < z_hi; };
  std::vector<float> d2s;  // squared distances to the nearest neighbour
  constexpr std::size_t kSample = 1000;
  if (cloud.organized() && cloud.points.size() == std::size_t(cloud.width) * cloud.height && cloud.width > 1) {
    // The nearest of a pixel's eight neighbours, for an even sample of the pixels.
    const std::size_t w = cloud.width, h = cloud.height, step = std::max<std::size_t>(1, w * h / (4 * kSample));
    for (std::size_t i = 0; i < w * h && d2s.size() < kSample; i += step) {
      const Eigen::Vector3f& q = cloud.points[i];
      if (!inRange(q)) continue;
      const std::size_t u = i % w, v = i / w;
      float best = std::numeric_limits<float>::max();
      for (std::size_t y = v > 0 ? v - 1 : 0; y <= std::min(h - 1, v + 1); ++y)
        for (std::size_t x = u > 0 ? u - 1 : 0; x <= std::min(w - 1, u + 1); ++x)
          if ((x != u || y != v) && cloud.points[y * w + x].allFinite())
            best = std::min(best, (cloud.points[y * w + x] - q).squaredNorm());
      if (best < std::numeric_limits<float>::max()) d2s.push_back(best);
    }
  } else {
    std::vector<std::size_t> in;
    for (std::size_t i = 0; i < cloud.points.size(); ++i)
      if (inRange(cloud.points[i])) in.push_back(i);
    const std::size_t step = std::max<std::size_t>(2, in.size() / kSample);
    // First the neighbours within kNear, looked up in the 27 voxels of that size around each
    // sample (every point that near lies in them; only those voxels are filled): exact for a
    // densely sampled cloud, where most neighbours are that near, at one pass over the points.
    constexpr float kNear = 0.01f, inv = 1.0f / kNear;
    std::unordered_map<std::int64_t, std::vector<std::size_t>> near;
    std::vector<std::uint64_t> filled(4096, 0);  // a 262,144-bit filter of the voxels' keys: most points skip the map
    auto bit = [](std::int64_t key) { return std::uint64_t(key) * 0x9E3779B97F4A7C15ull >> 46; };
    for (std::size_t k = 0; k < in.size(); k += step)
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const std::int64_t key = detail::voxelKey(cloud.points[in[k]], inv, dx, dy, dz);
            near.try_emplace(key);
            filled[bit(key) >> 6] |= std::uint64_t(1) << (bit(key) & 63);
          }
    for (std::size_t i : in) {
      const std::int64_t key = detail::voxelKey(cloud.points[i], inv, 0, 0, 0);
      if (!(filled[bit(key) >> 6] >> (bit(key) & 63) & 1)) continue;
      if (auto it = near.find(key); it != near.end()) it->second.push_back(i);
    }
    std::size_t within = 0;
    for (std::size_t k = 0; k < in.size(); k += step) {
      const Eigen::Vector3f& q = cloud.points[in[k]];
      float best = std::numeric_limits<float>::max();
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
            for (std::size_t j : near[detail::voxelKey(q, inv, dx, dy, dz)])
              if (j != in[k]) best = std::min(best, (cloud.points[j] - q).squaredNorm());
      within += best <= kNear * kNear;
      d2s.push_back(best);
    }
    if (2 * within <= d2s.size()) {
      // A sparse cloud: the sample's nearest neighbours among the other points in range, from a
      // kd-tree of those.
      d2s.clear();
      std::vector<float> rest;
      rest.reserve(3 * in.size());
      for (std::size_t k = 0; k < in.size(); ++k)
        if (k % step != 0)
          for (int a = 0; a < 3; ++a) rest.push_back(cloud.points[in[k]][a]);
      detail::KdTree3 tree;
      tree.build(rest.data(), rest.size() / 3, 3);
      for (std::size_t k = 0; k < in.size() && !tree.empty(); k += step) {
        float d2 = 0;
        if (tree.nearest(cloud.points[in[k]].data(), d2) >= 0) d2s.push_back(d2);
      }
    }
  }
  if (d2s.size() < 20) return 0.0f;
  std::nth_element(d2s.begin(), d2s.begin() + std::ptrdiff_t(d2s.size() / 2), d2s.end());
  return std::sqrt(d2s[d2s.size() / 2]);
}

ExtractionParams scaledToSpacing(const ExtractionParams& p, float spacing, float* scale) {
  // At most 8: a cloud whose points lie further apart than 8 cells (16 cm by default) shows no
  // furniture's components, and its grids stay within the parameters' ranges.
  const float k = spacing > p.cell_size ? std::min(8.0f, spacing / p.cell_size) : 1.0f;
  if (scale) *scale = k;
  if (k == 1.0f) return p;
  ExtractionParams q = p;
  for (float* len : {&q.cell_size, &q.vertical_cell, &q.wall_cell, &q.close_gap, &q.close_gap_max}) *len *= k;
  // The area feature's grid as wide as the spacing: about one point in each cell of a surface, so
  // the area is the surface's, as on the densely sampled model it is compared with (eq. 5.11).
  q.area_cell = std::max(p.area_cell, k * p.cell_size);
  // Within the parameters' documented ranges (close_gap_max, 0.12 m by default, would pass 0.5 m).
  for (const ParamSpec& spec : ExtractionParams::describe())
    if (spec.kind == ParamSpec::Kind::Real) spec.set(&q, std::clamp(spec.get(&q), spec.min_value, spec.max_value));
  for (int* count : {&q.min_peak_points, &q.min_component_points})
    *count = std::max(3, int(std::lround(float(*count) / (k * k))));
  return q;
}

namespace {

/// extractComponents in the cloud's own frame.
ExtractionResult extractInFrame(const Cloud& cloud, const ExtractionParams& given, Progress* progress) {
  const auto t_start = Clock::now();
  // A sparse cloud (a room scan's vertices, a far or low-resolution sensor) is sampled coarser
  // than the images' cells: the grids follow its spacing (docs/EXTRACTION.md "Sparse clouds").
  const float spacing = given.follow_spacing ? pointSpacing(cloud, given.floor_threshold, given.max_height) : 0.0f;
  float grid_scale = 1.0f;
  const ExtractionParams p = scaledToSpacing(given, spacing, &grid_scale);
  ExtractionResult r;
  r.point_spacing = spacing;
  r.grid_scale = grid_scale;
  r.input_points = cloud.size();
  r.bin_size = p.bin_size;
  r.histogram_z0 = p.floor_threshold;
  reportProgress(progress, 0.0, "height histogram");

  // ---- 1-2. Floor removal and the height histogram, each bin keeping its points (§4.1, §4.3.1).
  auto t = Clock::now();
  const int nbins = std::max(1, int(std::ceil((p.max_height - p.floor_threshold) / p.bin_size)));
  r.histogram.assign(std::size_t(nbins), 0);
  Buffers& buffers = threadBuffers();  // per-thread per-point buffers, reused between calls
  Scratch<int>&above = buffers.above, &bin_of = buffers.bin_of, &by_bin = buffers.by_bin, &cell_of = buffers.wall_cell;
  // The vertical stage's per-point arrays take the storage of three the peaks and horizontal stages
  // are done with (the peak memory of a 4-million-point cloud stays within docs/RELIABILITY.md's
  // budget).
  Scratch<int>&rest = buffers.wall_cell, &vcell = buffers.bin_of;
  Scratch<CellZ>& bin_cz = buffers.bin_cz;
  // The vertical stage keeps its points' heights in the z of bin_cz (free by then).
  auto rest_z = [&bin_cz](std::size_t k) -> float& { return bin_cz[k].z; };
  std::vector<char>& in_plane = buffers.in_plane;
  above.resize(cloud.size());
  bin_of.resize(cloud.size());
  std::size_t n_above = 0;
  const float inv_bin = 1.0f / p.bin_size;
  Eigen::Vector2f above_lo(1e30f, 1e30f), above_hi(-1e30f, -1e30f);  // xy bounds of the points above the floor
  std::size_t n_finite = 0, n_floor = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& q = cloud.points[i];
    // x - x is 0 for a finite x and NaN for an infinite or NaN one: one test for all three.
    if (!((q.x() - q.x()) + (q.y() - q.y()) + (q.z() - q.z()) == 0.0f)) continue;
    ++n_finite;
    if (q.z() < p.floor_threshold) {
      ++n_floor;
      continue;
    }
    if (q.z() >= p.max_height) continue;
    const int b = std::min(nbins - 1, int((q.z() - p.floor_threshold) * inv_bin));
    above[n_above] = int(i);
    bin_of[n_above++] = b;
    ++r.histogram[std::size_t(b)];
    above_lo = above_lo.cwiseMin(q.head<2>());
    above_hi = above_hi.cwiseMax(q.head<2>());
  }
  r.finite_points = n_finite;
  r.floor_points = n_floor;
  above.resize(n_above);
  bin_of.resize(n_above);
  r.above_points = above.size();
  r.timings.histogram_ms = msSince(t);

  // ---- 3. Peaks: Douglas-Peucker on the normalised curve, local maxima bounded by their neighbours (§4.1.1-4.1.2).
  t = Clock::now();
  // The peaks are found on the histogram of the points outside tall vertical structure: a wall's
  // points spread over every height and bury a small plane's peak (a chair's seat 3 m away holds
  // 400 points; a wall adds 2,500 to every bin). A cell of `wall_cell` whose points' heights
  // spread by more than `wall_cell_std` is such structure (docs/EXTRACTION.md).
  r.peak_histogram = r.histogram;
  // The same pass fills the horizontal stage's grid (step 4): one grid for all peaks, and the
  // number of points of every height in each cell.
  const Grid hg = above.empty() ? Grid{} : gridOver(above_lo, above_hi, p.cell_size);
  std::vector<std::uint32_t> all_count(std::size_t(hg.w) * std::size_t(hg.h), 0);
  // The same pass sorts the points by bin (a counting sort: the points of bin b are
  // by_bin[start[b] .. start[b+1])), with their cells and heights alongside: the horizontal stage
  // reads a peak's band as contiguous runs.
  std::vector<int> start(std::size_t(nbins) + 1, 0);
  for (int b = 0; b < nbins; ++b) start[std::size_t(b) + 1] = start[std::size_t(b)] + int(r.histogram[std::size_t(b)]);
  by_bin.resize(above.size());
  bin_cz.resize(above.size());
  std::vector<int> fill(start.begin(), start.end() - 1);
  auto sortIn = [&](std::size_t k, const Eigen::Vector3f& q, int packed) {
    const std::size_t at = std::size_t(fill[std::size_t(bin_of[k])]++);
    by_bin[at] = above[k];
    bin_cz[at] = {packed, q.z()};
  };
  // Tall cells (vertical structure) of the wall grid: also kept from the horizontal stage's wider
  // closing (a far wall's noisy line is no plane's rows).
  Grid wg;
  std::vector<char> tall;
  if (p.wall_cell_std > 0 && !above.empty()) {
    wg = gridOver(above_lo, above_hi, p.wall_cell);
    struct Sums {
      float n = 0, z = 0, zz = 0;
    };
    std::vector<Sums> sums(std::size_t(wg.w) * std::size_t(wg.h));
    cell_of.resize(above.size());  // the wall grid's cell of every point above the floor
    for (std::size_t k = 0; k < above.size(); ++k) {
      const Eigen::Vector3f& q = cloud.points[std::size_t(above[k])];
      const int c = wg.cellOf(q);
      cell_of[k] = c;
      Sums& m = sums[std::size_t(c)];
      m.n += 1.0f;
      m.z += q.z();
      m.zz += q.z() * q.z();
      int packed;
      ++all_count[std::size_t(hg.cellOf(q, packed))];
      sortIn(k, q, packed);
    }
    const float max_var = p.wall_cell_std * p.wall_cell_std;
    tall.assign(sums.size(), 0);
    for (std::size_t c = 0; c < sums.size(); ++c)
      if (sums[c].n > 1) {
        const float m = sums[c].z / sums[c].n;
        tall[c] = sums[c].zz / sums[c].n - m * m > max_var;
      }
    for (std::size_t k = 0; k < above.size(); ++k)
      if (tall[std::size_t(cell_of[k])]) --r.peak_histogram[std::size_t(bin_of[k])];
  } else {
    for (std::size_t k = 0; k < above.size(); ++k) {
      const Eigen::Vector3f& q = cloud.points[std::size_t(above[k])];
      int packed;
      ++all_count[std::size_t(hg.cellOf(q, packed))];
      sortIn(k, q, packed);
    }
  }
  in_plane.assign(cloud.size(), 0);  // point belongs to an H component
  // A round-2 peak's maximum is at least this many times the median count between its vertices.
  constexpr float kResidualProminence = 1.5f;
  // A round-2 maximum this many bins or fewer from a band round 1 examined is that band's shoulder.
  constexpr int kShoulderBins = 2;
  // Round 2: the cells of round 1's planes, grown by kFootprintGrow cells.
  constexpr int kFootprintGrow = 2;
  cv::Mat plane_cells;
  // Is a round-2 maximum beside a taken band another surface at nearly that height (a far centre
  // table 3 cm below a near one)? Its bins' points that are in no plane must mostly lie outside
  // round 1's planes, and be a peak's worth; a plane's shoulder (its rim, its spread) lies on it.
  bool round2 = false;
  auto besidePlanes = [&](const HistogramPeak& pk, const cv::Rect* tile) {
    if (!round2) return false;
    if (plane_cells.empty()) {  // made when round 2 first needs it
      plane_cells = cv::Mat::zeros(hg.h, hg.w, CV_8U);
      for (std::size_t k = 0; k < by_bin.size(); ++k)
        if (in_plane[std::size_t(by_bin[k])])
          plane_cells.at<unsigned char>(bin_cz[k].cell >> 16, bin_cz[k].cell & 0xFFFF) = 1;
      cv::dilate(plane_cells, plane_cells,
                 cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * kFootprintGrow + 1, 2 * kFootprintGrow + 1)));
    }
    std::size_t outside = 0, all = 0;
    for (int b = std::max(0, pk.bin_max - 1); b <= std::min(nbins - 1, pk.bin_max + 1); ++b)
      for (int k = start[std::size_t(b)]; k < start[std::size_t(b) + 1]; ++k) {
        if (in_plane[std::size_t(by_bin[std::size_t(k)])]) continue;
        const int cell = bin_cz[std::size_t(k)].cell;
        if (tile && !tile->contains(cv::Point(cell & 0xFFFF, cell >> 16))) continue;
        ++all;
        outside += plane_cells.at<unsigned char>(cell >> 16, cell & 0xFFFF) == 0;
      }
    return outside >= std::size_t(p.min_peak_points) && 2 * outside >= all;
  };
  // Peaks of `hist` (§4.1.1-4.1.2), appended to r.peaks; `polyline` gets the simplified curve.
  // Round 2 (the residual histogram) is the call with `taken`, the bins of round 1's bands; round
  // 3 adds the floor tile (in cells of hg) whose residual `hist` is.
  auto findPeaks = [&](const std::vector<std::uint32_t>& hist, std::vector<Eigen::Vector2f>& polyline,
                       const std::vector<char>* taken, const cv::Rect* tile = nullptr) {
    const std::uint32_t top = hist.empty() ? 0 : *std::max_element(hist.begin(), hist.end());
    if (top == 0) return;
    std::vector<Eigen::Vector2f> norm(static_cast<std::size_t>(nbins));
    for (int b = 0; b < nbins; ++b)
      norm[std::size_t(b)] =
          Eigen::Vector2f((float(b) + 0.5f) / float(nbins), float(hist[std::size_t(b)]) / float(top));
    const std::vector<int> keep = simplifyPolyline(norm, p.rdp_epsilon);
    for (int k : keep)
      polyline.emplace_back(p.floor_threshold + (float(k) + 0.5f) * p.bin_size, float(hist[std::size_t(k)]));
    int prev_hi = -1;
    for (std::size_t j = 0; j < keep.size(); ++j) {
      const float y = norm[std::size_t(keep[j])].y();
      const bool left = j == 0 || y > norm[std::size_t(keep[j - 1])].y();
      const bool right = j + 1 == keep.size() || y > norm[std::size_t(keep[j + 1])].y();
      if (!left || !right || y <= 0) continue;
      HistogramPeak pk;
      pk.bin_lo = j == 0 ? keep[j] : keep[j - 1];
      pk.bin_hi = j + 1 == keep.size() ? keep[j] : keep[j + 1];
      if (pk.bin_lo <= prev_hi) pk.bin_lo = prev_hi + 1;  // a valley bin belongs to one peak only
      prev_hi = pk.bin_hi;
      pk.bin_max = pk.bin_lo;
      for (int b = pk.bin_lo; b <= pk.bin_hi; ++b)
        if (hist[std::size_t(b)] > hist[std::size_t(pk.bin_max)]) pk.bin_max = b;
      // A small peak on a high background (a chest's top among walls' points) sits between
      // vertices far apart: its band would span half a metre, and the plane test would see the
      // walls' heights in it. A band wider than max_band keeps the bins around the maximum that
      // stand above half-way between the band's lower end and the maximum (docs/EXTRACTION.md).
      if (float(pk.bin_hi - pk.bin_lo + 1) * p.bin_size > p.max_band) {
        const float base = float(std::min(hist[std::size_t(pk.bin_lo)], hist[std::size_t(pk.bin_hi)]));
        const float half = 0.5f * (base + float(hist[std::size_t(pk.bin_max)]));
        int lo = pk.bin_max, hi = pk.bin_max;
        while (lo > pk.bin_lo && float(hist[std::size_t(lo - 1)]) >= half) --lo;
        while (hi < pk.bin_hi && float(hist[std::size_t(hi + 1)]) >= half) ++hi;
        pk.bin_lo = lo, pk.bin_hi = hi;
      }
      if (tile && (*taken)[std::size_t(pk.bin_max)]) continue;  // round 3: a band examined (by an earlier tile too)
      if (taken) {                                              // round 2: what round 1 examined is not examined again
        // Nor its shoulders: the bins beside a plane's band hold its edges and its spread
        // (a table top's rim), not another plane.
        bool near = false;
        for (int b = std::max(0, pk.bin_max - kShoulderBins); b <= std::min(nbins - 1, pk.bin_max + kShoulderBins); ++b)
          near = near || (*taken)[std::size_t(b)];
        if (near && !besidePlanes(pk, tile)) continue;
        // On the residual, whatever structure is left (a headboard's or a leg's points, spread
        // over their height) makes plateaus whose corners are vertices; a peak must stand out of
        // the bins between its neighbouring vertices (their median).
        const int v0 = j > 0 ? keep[j - 1] : keep[j], v1 = j + 1 < keep.size() ? keep[j + 1] : keep[j];
        std::vector<std::uint32_t> span(hist.begin() + v0, hist.begin() + v1 + 1);
        std::nth_element(span.begin(), span.begin() + std::ptrdiff_t(span.size() / 2), span.end());
        if (float(hist[std::size_t(pk.bin_max)]) < kResidualProminence * float(span[span.size() / 2])) continue;
        int lo = pk.bin_max, hi = pk.bin_max;  // the bins around the maximum up to a taken one
        while (lo > pk.bin_lo && !(*taken)[std::size_t(lo - 1)]) --lo;
        while (hi < pk.bin_hi && !(*taken)[std::size_t(hi + 1)]) ++hi;
        pk.bin_lo = lo, pk.bin_hi = hi;
      }
      pk.round = tile ? 3 : taken ? 2 : 1;
      for (int b = pk.bin_lo; b <= pk.bin_hi; ++b) pk.points += hist[std::size_t(b)];
      pk.z_lo = p.floor_threshold + float(pk.bin_lo) * p.bin_size;
      pk.z_hi = p.floor_threshold + float(pk.bin_hi + 1) * p.bin_size;
      pk.z_max = p.floor_threshold + (float(pk.bin_max) + 0.5f) * p.bin_size;
      pk.kept = pk.points >= std::size_t(p.min_peak_points);
      r.peaks.push_back(pk);
    }
  };
  findPeaks(r.peak_histogram, r.polyline, nullptr);
  r.timings.peaks_ms = msSince(t);

  // ---- 4. Horizontal planes: per peak, a floor-projection image; regions separate planes at the
  // same height (Fig. 4.6); small and thin regions (wall slivers, Fig. 4.7) are dropped (§4.3.1).
  t = Clock::now();
  // The grid hg and the points per cell (all_count) were made with the peaks: a cell is planar at
  // a peak when the peak's band holds planar_fraction of its points (a wall's cells hold only the
  // band's share of the wall's height).
  const int open_r = std::max(1, int(std::floor(0.5f * p.min_plane_width / p.cell_size)));
  const cv::Mat disk = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * open_r + 1, 2 * open_r + 1));
  const int close_r = std::max(1, int(std::round(p.close_gap / p.cell_size / 2)));
  auto closeKernel = [](int radius) {
    return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1));
  };
  const cv::Mat close_kernel = closeKernel(close_r);
  // A single organized view samples a plane in the sensor's rows, and on a far plane seen at a
  // grazing angle they lie further apart than close_gap (a chest's top 4 m away, 0.4 m below a
  // sensor 1.2 m high: 5-6 cm), so the plane falls apart into rows that the opening then removes.
  // There the closing bridges the rows' expected spacing (a decision of ours, docs/EXTRACTION.md):
  // a ray that falls by the angle phi below the horizontal meets a plane dh below the sensor at the
  // floor distance d = dh / tan(phi), and one row further (delta, the angle between rows) at
  // s = delta (d^2 + dh^2) / dh further. A merged cloud (no grid) keeps close_gap.
  const float row_step = p.close_gap_max > p.close_gap ? rowAngleStep(cloud) : 0.0f;
  r.row_angle_step = row_step;
  const int close_r_max =
      row_step > 0 ? std::max(close_r, int(std::round(p.close_gap_max / p.cell_size / 2))) : close_r;
  // Per H region, gathered while its points are assigned: the sums of its heights (the spread test
  // below) and its footprint (the vertical stage's straddle split).
  struct PlaneSums {
    double z = 0, zz = 0;
    Eigen::AlignedBox2f footprint;
  };
  std::vector<PlaneSums> plane_sums;
  // The band of peak pi on the whole grid, or (round 3) only its points within `window` (cells of hg).
  auto planesAt = [&](std::size_t pi, const cv::Rect* window = nullptr) {
    const HistogramPeak& pk = r.peaks[pi];
    if (!pk.kept) return;
    reportProgress(progress, 0.1 + 0.4 * double(pi) / double(r.peaks.size()), "horizontal planes");
    const std::size_t b0 = std::size_t(start[std::size_t(pk.bin_lo)]),
                      b1 = std::size_t(start[std::size_t(pk.bin_hi) + 1]);
    std::vector<std::uint32_t> sel;  // with a window: the band's sorted positions inside it
    if (window)
      for (std::size_t k = b0; k < b1; ++k)
        if (window->contains(cv::Point(bin_cz[k].cell & 0xFFFF, bin_cz[k].cell >> 16))) sel.push_back(std::uint32_t(k));
    const std::size_t n_band = window ? sel.size() : b1 - b0;
    auto pos = [&](std::size_t j) { return window ? std::size_t(sel[j]) : b0 + j; };
    std::vector<int> idx(n_band);
    for (std::size_t j = 0; j < n_band; ++j) idx[j] = by_bin[pos(j)];
    // The peak's image: the global grid cropped to its points' cells (plus a margin for morphology).
    int u0 = hg.w, v0 = hg.h, u1 = -1, v1 = -1;
    for (std::size_t j = 0; j < n_band; ++j) {
      const int cell = bin_cz[pos(j)].cell, u = cell & 0xFFFF, v = cell >> 16;
      u0 = std::min(u0, u), v0 = std::min(v0, v), u1 = std::max(u1, u), v1 = std::max(v1, v);
    }
    if (u1 < 0) u0 = v0 = u1 = v1 = 0;  // no point in the window
    const int margin = 2 * open_r + 2;
    u0 = std::max(0, u0 - margin), v0 = std::max(0, v0 - margin);
    u1 = std::min(hg.w - 1, u1 + margin), v1 = std::min(hg.h - 1, v1 + margin);
    Grid g = hg;
    g.w = u1 - u0 + 1;
    g.h = v1 - v0 + 1;
    g.origin = hg.origin + Eigen::Vector2f(float(u0) * hg.cell, float(v0) * hg.cell);
    auto local = [&](int packed) { return ((packed >> 16) - v0) * g.w + ((packed & 0xFFFF) - u0); };
    ProjectionImage img;
    fillImage(img, g);
    const std::size_t cell_base = r.peak_point_cells.size();
    std::vector<float> zs(img.counts.size(), 0.0f), zq(img.counts.size(), 0.0f);
    for (std::size_t j = 0; j < n_band; ++j) {
      const std::size_t k = pos(j);
      const float z = bin_cz[k].z - pk.z_max;
      const int c = local(bin_cz[k].cell);
      r.peak_point_cells.push_back(c);
      if (img.counts[std::size_t(c)] < 65535) ++img.counts[std::size_t(c)];
      zs[std::size_t(c)] += z;
      zq[std::size_t(c)] += z * z;
    }
    // A cell is planar at this peak when the band holds planar_fraction of all its points (a wall's
    // cells hold the band's share of the wall's height) and its band points do not spread in height
    // (the cells along a chest's front edge hold the front's points across the whole band).
    // The image work below runs on the planar cells' bounding box only (the band's points span
    // the room: the walls' points are at every height), with a margin wider than what the closing,
    // opening and dilation reach, so the result is the same as on the whole image.
    cv::Mat mask(g.h, g.w, CV_8U);
    const float max_var = p.max_plane_std * p.max_plane_std;
    int mu0 = g.w, mv0 = g.h, mu1 = -1, mv1 = -1;
    for (int v = 0; v < g.h; ++v) {
      const std::uint32_t* all_row = all_count.data() + std::size_t(v + v0) * std::size_t(hg.w) + std::size_t(u0);
      for (int u = 0; u < g.w; ++u) {
        const std::size_t c = std::size_t(v) * std::size_t(g.w) + std::size_t(u);
        const float n = float(img.counts[c]);
        bool planar = n > 0 && n >= p.planar_fraction * float(all_row[u]);
        if (planar && n >= 3) {
          const float mean = zs[c] / n;
          planar = zq[c] / n - mean * mean <= max_var;
        }
        mask.data[c] = planar ? 255 : 0;
        if (planar) mu0 = std::min(mu0, u), mv0 = std::min(mv0, v), mu1 = std::max(mu1, u), mv1 = std::max(mv1, v);
      }
    }
    std::vector<int> cell_label(img.counts.size(), 0);
    int max_label = 0;
    cv::Rect roi;
    if (mu1 >= 0) {
      const int reach = 2 * close_r_max + 2 * open_r + 4;
      roi = cv::Rect(std::max(0, mu0 - reach), std::max(0, mv0 - reach), 0, 0);
      roi.width = std::min(g.w - 1, mu1 + reach) - roi.x + 1;
      roi.height = std::min(g.h - 1, mv1 + reach) - roi.y + 1;
      // Opening removes what is thinner than min_plane_width; each core region then takes back the
      // mask cells within the opening's radius (its corners), but not a sliver beyond that.
      // Closing first: a surface seen at a grazing angle is sampled in rows a few cm apart, which
      // leaves empty rows of cells between them.
      cv::Mat closed;
      cv::morphologyEx(mask(roi).clone(), closed, cv::MORPH_CLOSE, close_kernel);
      // The wider closing (close_r_max > close_r: an organized view) is needed where the rows lie
      // further apart than close_r bridges, s > cell (2 close_r + 1): beyond the floor distance
      // sqrt(cell (2 close_r + 1) dh / delta - dh^2). It runs on the box around the band's planar
      // cells beyond that distance (grown by its reach), not on the band's whole image. There a
      // cell's state is the wider closing's of the planar cells that are not tall: it replaces the
      // plain closing's, so a far wall's tall cells drop out of the region image (a wall's noisy
      // line is no plane's rows; adding the wider closing's cells to the plain closing's instead
      // kept two false chests on far walls, docs/EXTRACTION.md).
      const float dh = cloud.origin.z() - pk.z_max;
      if (close_r_max > close_r && dh > kMinSensorRise) {
        const float near2 = g.cell * float(2 * close_r + 1) * dh / row_step - dh * dh;
        auto isTall = [&](const Eigen::Vector2f& xy) {
          return !tall.empty() && tall[std::size_t(wg.cellOf(Eigen::Vector3f(xy.x(), xy.y(), 0.0f)))];
        };
        // The planar cells that are not tall, and the box around those beyond the near distance.
        std::vector<cv::Point> on, flat;
        cv::findNonZero(mask(roi), on);
        flat.reserve(on.size());
        cv::Rect box;  // in roi coordinates; empty: no far cell
        for (const cv::Point& q : on) {
          const Eigen::Vector2f xy = g.centre(q.x + roi.x, q.y + roi.y);
          if (isTall(xy)) continue;
          flat.push_back(q);
          if ((xy - cloud.origin.head<2>()).squaredNorm() > near2)
            box = box.empty() ? cv::Rect(q.x, q.y, 1, 1) : (box | cv::Rect(q.x, q.y, 1, 1));
        }
        if (!box.empty()) {
          const int grow = close_r_max + 1;
          cv::Rect sub(box.x - grow, box.y - grow, box.width + 2 * grow, box.height + 2 * grow);
          sub &= cv::Rect(0, 0, roi.width, roi.height);
          // Each cell's radius from the rows' spacing at its floor distance: a gap of s between
          // rows leaves s / cell - 1 empty cells, which a closing of radius half that fills.
          cv::Mat radius(sub.height, sub.width, CV_8U);
          int r_hi = close_r;
          for (int v = 0; v < sub.height; ++v)
            for (int u = 0; u < sub.width; ++u) {
              const Eigen::Vector2f xy = g.centre(u + sub.x + roi.x, v + sub.y + roi.y);
              const float s = row_step * ((xy - cloud.origin.head<2>()).squaredNorm() + dh * dh) / dh;
              const int rad = std::clamp(int(std::ceil(0.5f * (s / g.cell - 1.0f))), close_r, close_r_max);
              radius.at<std::uint8_t>(v, u) = std::uint8_t(rad);
              r_hi = std::max(r_hi, rad);
            }
          // The near cells in the box too: the rows join them.
          cv::Mat sparse(sub.height, sub.width, CV_8U, cv::Scalar(0)), wider;
          for (const cv::Point& q : flat)
            if (sub.contains(q)) sparse.at<std::uint8_t>(q.y - sub.y, q.x - sub.x) = 255;
          cv::Mat closed_sub = closed(cv::Rect(sub.x, sub.y, sub.width, sub.height));
          for (int rad = close_r + 1; rad <= r_hi; ++rad) {
            cv::morphologyEx(sparse, wider, cv::MORPH_CLOSE, closeKernel(rad));
            for (int v = 0; v < sub.height; ++v)
              for (int u = 0; u < sub.width; ++u)
                if (radius.at<std::uint8_t>(v, u) == rad)
                  closed_sub.at<std::uint8_t>(v, u) = wider.at<std::uint8_t>(v, u);
          }
        }
      }
      cv::Mat core;
      cv::morphologyEx(closed, core, cv::MORPH_OPEN, disk);
      // Core regions, then each takes back the mask cells within the opening's radius: a dilation
      // of the label image (where two regions meet, the larger label wins the few cells between).
      cv::Mat lab32, lab16, grown;
      const int ncore = cv::connectedComponents(core, lab32, 8, CV_32S);
      lab32.convertTo(lab16, CV_16U);
      cv::dilate(lab16, grown, disk);
      max_label = ncore > 0 ? ncore - 1 : 0;
      for (int v = 0; v < roi.height; ++v)
        for (int u = 0; u < roi.width; ++u)
          if (closed.at<std::uint8_t>(v, u))
            cell_label[std::size_t(v + roi.y) * std::size_t(g.w) + std::size_t(u + roi.x)] =
                grown.at<std::uint16_t>(v, u);
    }
    std::vector<int> label_cells(std::size_t(max_label) + 1, 0);
    for (int v = roi.y; v < roi.y + roi.height; ++v)
      for (int u = roi.x; u < roi.x + roi.width; ++u)
        ++label_cells[std::size_t(cell_label[std::size_t(v) * std::size_t(g.w) + std::size_t(u)])];
    std::vector<int> comp_of_label(std::size_t(max_label) + 1, -1);
    for (int l = 1; l <= max_label; ++l) {
      if (float(label_cells[std::size_t(l)]) * g.cell * g.cell < p.min_plane_area) continue;
      Component comp;
      comp.type = ComponentType::Horizontal;
      comp.peak = int(pi);
      comp_of_label[std::size_t(l)] = int(r.components.size());
      r.components.push_back(std::move(comp));
    }
    plane_sums.resize(r.components.size());
    for (std::size_t k = 0; k < idx.size(); ++k) {
      const int c = r.peak_point_cells[cell_base + k];
      const int ci = comp_of_label[std::size_t(cell_label[std::size_t(c)])];
      if (ci < 0) continue;
      r.components[std::size_t(ci)].indices.push_back(idx[k]);
      in_plane[std::size_t(idx[k])] = 1;
      PlaneSums& ps = plane_sums[std::size_t(ci)];
      const double z = double(bin_cz[pos(k)].z);
      ps.z += z;
      ps.zz += z * z;
      ps.footprint.extend(cloud.points[std::size_t(idx[k])].head<2>());
    }
    // Region map and one contour per kept region (on the region's bounding box only).
    std::vector<std::array<int, 4>> bbox(std::size_t(max_label) + 1, {g.w, g.h, -1, -1});
    for (int v = roi.y; v < roi.y + roi.height; ++v)
      for (int u = roi.x; u < roi.x + roi.width; ++u) {
        const std::size_t c = std::size_t(v) * std::size_t(g.w) + std::size_t(u);
        const int l = cell_label[c];
        if (l == 0 || comp_of_label[std::size_t(l)] < 0) continue;
        img.regions[c] = comp_of_label[std::size_t(l)];
        auto& b = bbox[std::size_t(l)];
        b = {std::min(b[0], u), std::min(b[1], v), std::max(b[2], u), std::max(b[3], v)};
      }
    for (int l = 1; l <= max_label; ++l) {
      if (comp_of_label[std::size_t(l)] < 0) continue;
      const auto& b = bbox[std::size_t(l)];
      cv::Mat m(b[3] - b[1] + 3, b[2] - b[0] + 3, CV_8U, cv::Scalar(0));
      for (int v = b[1]; v <= b[3]; ++v)
        for (int u = b[0]; u <= b[2]; ++u)
          if (cell_label[std::size_t(v) * std::size_t(g.w) + std::size_t(u)] == l)
            m.at<std::uint8_t>(v - b[1] + 1, u - b[0] + 1) = 255;
      Grid sub = g;
      sub.origin = g.origin + Eigen::Vector2f(float(b[0] - 1) * g.cell, float(b[1] - 1) * g.cell);
      img.contours.push_back(contourOf(m, sub));
    }
    r.peak_point_indices.push_back(std::move(idx));
    r.peak_images.push_back(std::move(img));
  };
  // Drop H regions with too few points (a region can be large but sparse) or whose heights spread
  // like a wall's over the whole band.
  auto z_std = [&](std::size_t ci) {
    const double n = double(std::max<std::size_t>(1, r.components[ci].indices.size()));
    const double a = plane_sums[ci].z, b = plane_sums[ci].zz;
    return std::sqrt(std::max(0.0, b / n - (a / n) * (a / n)));
  };
  auto dropWeak = [&](std::size_t from) {
    for (std::size_t ci = from; ci < r.components.size(); ++ci) {
      Component& c = r.components[ci];
      if (c.indices.size() < std::size_t(p.min_component_points) || z_std(ci) > double(p.max_plane_std)) {
        for (int i : c.indices) in_plane[std::size_t(i)] = 0;
        c.indices.clear();
      }
    }
  };
  const std::size_t round1_peaks = r.peaks.size();
  // Every kept band's points get their cell in r.peak_point_cells: room for them all at once.
  auto reserveCells = [&](std::size_t from) {
    std::size_t n = r.peak_point_cells.size();
    for (std::size_t pi = from; pi < r.peaks.size(); ++pi)
      if (r.peaks[pi].kept)
        n += std::size_t(start[std::size_t(r.peaks[pi].bin_hi) + 1] - start[std::size_t(r.peaks[pi].bin_lo)]);
    r.peak_point_cells.reserve(n);
  };
  reserveCells(0);
  for (std::size_t pi = 0; pi < round1_peaks; ++pi) planesAt(pi);
  dropWeak(0);
  // Round 2 (a decision of ours, docs/EXTRACTION.md): eq. 4.1's tolerance is a share of the
  // highest count, so one large plane (a dining table's 80,000 points in a bin) hides the peak of
  // a chair's seat 1,000 points high beside it. The residual histogram, without the points of the
  // planes found, is simplified and searched again with its own highest count; the bands round 1
  // examined are not examined again.
  if (p.residual_peaks && !r.peak_histogram.empty()) {
    const auto t2 = Clock::now();
    // The planes' points are in round 1's bands: each band bin loses the points that are in a
    // plane (a plane point in a tall cell was never counted: the count stops at 0).
    r.residual_histogram = r.peak_histogram;
    std::vector<char> taken(std::size_t(nbins), 0);
    for (std::size_t pi = 0; pi < round1_peaks; ++pi) {
      const HistogramPeak& pk = r.peaks[pi];
      if (!pk.kept) continue;
      for (int b = pk.bin_lo; b <= pk.bin_hi; ++b) {
        taken[std::size_t(b)] = 1;
        std::uint32_t planar = 0;
        for (int k = start[std::size_t(b)]; k < start[std::size_t(b) + 1]; ++k)
          planar += in_plane[std::size_t(by_bin[std::size_t(k)])];
        auto& n = r.residual_histogram[std::size_t(b)];
        n = n > planar ? n - planar : 0;
      }
    }
    round2 = true;
    findPeaks(r.residual_histogram, r.residual_polyline, &taken);
    const std::size_t from = r.components.size();
    reserveCells(round1_peaks);
    for (std::size_t pi = round1_peaks; pi < r.peaks.size(); ++pi) planesAt(pi);
    dropWeak(from);
    // Round 3 (a decision of ours, docs/EXTRACTION.md): the residual of the whole room still buries
    // a small plane under other furniture's points at its height (a chair's seat, 350 points 4 m
    // away, on a couch's back that adds 1,900 to every bin; a sofa's seat beside a bed's side).
    // Each floor tile of local_tile (overlapping its neighbours by half) gets the residual of its
    // own points, searched as round 2's; a band found is examined in the tile's window, the tile
    // grown by local_tile each side (3 local_tile wide), and taken there: a later tile whose
    // window meets it does not find it again. (On the whole grid, as the first form had it, a
    // band cost as much as a round-1 band, the walls' points at its heights included; the window
    // holds a plane the tile sees in part, and the six sets' F1 did not drop.)
    // Only in a view of a room (an organized cloud): a model's merged cloud holds one piece, and
    // there round 3 found a headboard's top rows and a sofa's back cushion as planes of their own,
    // which one view of the piece in a room does not show (the beds' models then took couches).
    if (p.local_tile > 0 && hg.w > 0 && cloud.organized()) {
      const std::size_t from2 = r.peaks.size();
      for (std::size_t pi = round1_peaks; pi < from2; ++pi)
        if (r.peaks[pi].kept)
          for (int b = r.peaks[pi].bin_lo; b <= r.peaks[pi].bin_hi; ++b) taken[std::size_t(b)] = 1;
      const int stride = std::max(1, int(std::round(0.5f * p.local_tile / hg.cell)));
      const int tw = (hg.w + stride - 1) / stride, th = (hg.h + stride - 1) / stride;
      // Tile (i, j) spans the squares of stride cells [i, i + 2) x [j, j + 2): each square's
      // residual is counted once and a tile's is the sum of its four. Only the points round 2's
      // residual counts: in no plane, in no tall cell. Nor beside a tall cell: at the edge of a
      // far wall's noisy line a cell gets the points of a few image rows, each at one height, and
      // their peaks made strips along the wall. (The wall grid's test, on the horizontal grid's
      // cells: a lookup per point.)
      std::vector<char> near_tall;
      if (!tall.empty()) {
        std::vector<char> grown(tall.size(), 0);
        for (int v = 0; v < wg.h; ++v)
          for (int u = 0; u < wg.w; ++u) {
            if (!tall[std::size_t(v) * std::size_t(wg.w) + std::size_t(u)]) continue;
            for (int dv = std::max(0, v - 1); dv <= std::min(wg.h - 1, v + 1); ++dv)
              for (int du = std::max(0, u - 1); du <= std::min(wg.w - 1, u + 1); ++du)
                grown[std::size_t(dv) * std::size_t(wg.w) + std::size_t(du)] = 1;
          }
        near_tall.assign(std::size_t(hg.w) * std::size_t(hg.h), 0);
        for (int v = 0; v < hg.h; ++v)
          for (int u = 0; u < hg.w; ++u) {
            const Eigen::Vector2f c = hg.centre(u, v);
            near_tall[std::size_t(v) * std::size_t(hg.w) + std::size_t(u)] =
                grown[std::size_t(wg.cellOf(Eigen::Vector3f(c.x(), c.y(), 0)))];
          }
      }
      std::vector<std::uint32_t> square(std::size_t(tw) * std::size_t(th) * std::size_t(nbins), 0);
      for (int b = 0; b < nbins; ++b)
        for (int k = start[std::size_t(b)]; k < start[std::size_t(b) + 1]; ++k) {
          if (in_plane[std::size_t(by_bin[std::size_t(k)])]) continue;
          const int cell = bin_cz[std::size_t(k)].cell, u = cell & 0xFFFF, v = cell >> 16;
          if (!near_tall.empty() && near_tall[std::size_t(v) * std::size_t(hg.w) + std::size_t(u)]) continue;
          ++square[(std::size_t(v / stride) * std::size_t(tw) + std::size_t(u / stride)) * std::size_t(nbins) +
                   std::size_t(b)];
        }
      std::vector<std::uint32_t> hist(static_cast<std::size_t>(nbins));
      std::vector<Eigen::Vector2f> unused;
      // A tile's window: the tile grown by kWindowSquares squares (half tiles) each side.
      constexpr int kWindowSquares = 2;
      const std::vector<char> taken12 = taken;
      std::vector<cv::Rect> windows;  // of round 3's kept peaks, r.peaks[from2 + q]
      const cv::Rect whole(0, 0, hg.w, hg.h);
      for (int jv = 0; jv < th; ++jv)
        for (int iu = 0; iu < tw; ++iu) {
          std::fill(hist.begin(), hist.end(), 0u);
          std::uint64_t total = 0;
          for (int dj = 0; dj < 2 && jv + dj < th; ++dj)
            for (int di = 0; di < 2 && iu + di < tw; ++di) {
              const std::uint32_t* h0 =
                  square.data() + (std::size_t(jv + dj) * std::size_t(tw) + std::size_t(iu + di)) * std::size_t(nbins);
              for (int b = 0; b < nbins; ++b) hist[std::size_t(b)] += h0[b], total += h0[b];
            }
          if (total < std::uint64_t(p.min_peak_points)) continue;
          const cv::Rect tile(iu * stride, jv * stride, 2 * stride, 2 * stride);
          const int grow = kWindowSquares * stride;
          const cv::Rect window =
              cv::Rect(tile.x - grow, tile.y - grow, tile.width + 2 * grow, tile.height + 2 * grow) & whole;
          taken = taken12;
          for (std::size_t q = 0; q < windows.size(); ++q)
            if ((windows[q] & window).area() > 0)
              for (int b = r.peaks[from2 + q].bin_lo; b <= r.peaks[from2 + q].bin_hi; ++b) taken[std::size_t(b)] = 1;
          const std::size_t before = r.peaks.size();
          unused.clear();
          findPeaks(hist, unused, &taken, &tile);
          // Only the kept ones stay (a tile's small bumps would fill the list).
          std::size_t out = before;
          for (std::size_t q = before; q < r.peaks.size(); ++q)
            if (r.peaks[q].kept) {
              r.peaks[out++] = r.peaks[q];
              windows.push_back(window);
            }
          r.peaks.resize(out);
        }
      if (r.peaks.size() > from2) {
        const std::size_t from3 = r.components.size();
        reserveCells(from2);
        for (std::size_t pi = from2; pi < r.peaks.size(); ++pi) planesAt(pi, &windows[pi - from2]);
        dropWeak(from3);
        // A tile's small peak makes small planes as easily as the one it was looking for (a bed
        // frame's rail 0.013 m^2 under the mattress): round 3's planes need local_min_area.
        for (std::size_t ci = from3; ci < r.components.size(); ++ci) {
          Component& c = r.components[ci];
          if (c.indices.empty()) continue;
          std::vector<int> cells;
          cells.reserve(c.indices.size());
          for (int i : c.indices) cells.push_back(hg.cellOf(cloud.points[std::size_t(i)]));
          std::sort(cells.begin(), cells.end());
          const float area = float(std::unique(cells.begin(), cells.end()) - cells.begin()) * hg.cell * hg.cell;
          if (area < p.local_min_area) {
            for (int i : c.indices) in_plane[std::size_t(i)] = 0;
            c.indices.clear();
          }
        }
      }
    }
    // A round-2 plane at a round-1 plane's height (within kSameHeight) that touches its cells
    // holds that plane's own points which round 1's band left out (the noise, growing with the
    // range, spreads them into the next bin): it joins that plane. The dining table of
    // Extraction.DiningTableGivesOneHorizontalTopAndFourLegs came out as two planes at 0.745 m,
    // 12,051 and 5,551 points on the same cells, when round 2 first looked beside the bands.
    constexpr float kSameHeight = 0.015f;
    const float grow = float(kFootprintGrow) * hg.cell;
    for (std::size_t ci = from; ci < r.components.size() && !plane_cells.empty(); ++ci) {
      Component& c = r.components[ci];
      if (c.indices.empty()) continue;
      const double zi = plane_sums[ci].z / double(c.indices.size());
      bool touches = false;
      for (int i : c.indices) {
        int packed;
        hg.cellOf(cloud.points[std::size_t(i)], packed);
        if (plane_cells.at<unsigned char>(packed >> 16, packed & 0xFFFF)) {
          touches = true;
          break;
        }
      }
      if (!touches) continue;
      Eigen::AlignedBox2f box = plane_sums[ci].footprint;
      box.min().array() -= grow;
      box.max().array() += grow;
      for (std::size_t cj = 0; cj < from; ++cj) {
        Component& o = r.components[cj];
        if (o.indices.empty() || o.type != ComponentType::Horizontal) continue;
        if (std::abs(plane_sums[cj].z / double(o.indices.size()) - zi) >= double(kSameHeight) ||
            !box.intersects(plane_sums[cj].footprint))
          continue;
        o.indices.insert(o.indices.end(), c.indices.begin(), c.indices.end());
        plane_sums[cj].z += plane_sums[ci].z;
        plane_sums[cj].zz += plane_sums[ci].zz;
        plane_sums[cj].footprint.extend(plane_sums[ci].footprint);
        c.indices.clear();
        break;
      }
    }
    r.timings.residual_ms = msSince(t2);
  }
  r.timings.horizontal_ms = msSince(t);

  // ---- 5-6. Vertical structure: a 2D floor histogram of the other points; threshold, morphology,
  // clusters; a cluster is one line, or several split at their intersections (§4.3.2); then leg or
  // vertical plane by PCA (§5.3.2).
  t = Clock::now();
  reportProgress(progress, 0.5, "vertical structure");
  // Point k of the stage is cloud point rest[k] (`rp(k)`), its height rest_z(k); the groups hold
  // stage indices k, turned into cloud indices when they become components.
  // The vertical grid's cell of every point of the stage (vcell) and the cells' counts and height
  // ranges come from the same pass when the vertical grid is the peaks' grid hg: the same cell size
  // and the same bounds, i.e. the stage's points reach as far as all points above the floor (walls
  // and clutter define them, as a rule). Otherwise a second pass makes them on the stage's own grid.
  rest.resize(above.size());
  vcell.resize(above.size());
  Eigen::Vector2f rest_lo(1e30f, 1e30f), rest_hi(-1e30f, -1e30f);
  const bool try_shared = p.vertical_cell == p.cell_size && !above.empty();
  std::vector<std::uint16_t> shared_count;
  std::vector<float> zlo, zhi;
  if (try_shared) {
    shared_count.assign(all_count.size(), 0);
    zlo.assign(all_count.size(), 1e30f);
    zhi.assign(all_count.size(), -1e30f);
  }
  {
    std::size_t n_rest = 0;
    for (int i : above)
      if (!in_plane[std::size_t(i)]) {
        const Eigen::Vector3f& q = cloud.points[std::size_t(i)];
        rest_lo = rest_lo.cwiseMin(q.head<2>());
        rest_hi = rest_hi.cwiseMax(q.head<2>());
        if (try_shared) {
          const int c = hg.cellOf(q);
          vcell[n_rest] = c;
          auto& cnt = shared_count[std::size_t(c)];
          if (cnt < 65535) ++cnt;
          zlo[std::size_t(c)] = std::min(zlo[std::size_t(c)], q.z());
          zhi[std::size_t(c)] = std::max(zhi[std::size_t(c)], q.z());
        }
        rest_z(n_rest) = q.z();
        rest[n_rest++] = i;
      }
    rest.resize(n_rest);
    vcell.resize(n_rest);
  }
  auto rp = [&](std::size_t k) -> const Eigen::Vector3f& { return cloud.points[std::size_t(rest[k])]; };
  auto binOf = [&](float z) {
    return std::size_t(std::min(nbins - 1, std::max(0, int((z - p.floor_threshold) * inv_bin))));
  };
  if (!rest.empty()) {
    const Grid g = gridOver(rest_lo, rest_hi, p.vertical_cell);
    const bool shared = try_shared && g.origin == hg.origin && g.cell == hg.cell && g.w == hg.w && g.h == hg.h;
    fillImage(r.vertical_image, g);
    const std::size_t ncell = r.vertical_image.counts.size();
    if (shared) {
      std::copy(shared_count.begin(), shared_count.end(), r.vertical_image.counts.begin());
    } else {
      zlo.assign(ncell, 1e30f);
      zhi.assign(ncell, -1e30f);
      for (std::size_t k = 0; k < rest.size(); ++k) {
        const Eigen::Vector3f& q = rp(k);
        const int c = g.cellOf(q);
        vcell[k] = c;
        auto& cnt = r.vertical_image.counts[std::size_t(c)];
        if (cnt < 65535) ++cnt;
        zlo[std::size_t(c)] = std::min(zlo[std::size_t(c)], q.z());
        zhi[std::size_t(c)] = std::max(zhi[std::size_t(c)], q.z());
      }
    }
    cv::Mat lit(g.h, g.w, CV_8U);
    for (std::size_t c = 0; c < ncell; ++c)
      lit.data[c] =
          (r.vertical_image.counts[c] >= p.vertical_min_count && zhi[c] - zlo[c] >= p.vertical_min_span) ? 255 : 0;
    cv::morphologyEx(lit, lit, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
    cv::Mat labels;
    const int nl = cv::connectedComponents(lit, labels, 8, CV_32S);
    // Cells of each cluster.
    std::vector<std::vector<int>> cluster_cells(std::size_t(std::max(nl, 1)));
    for (int v = 0; v < g.h; ++v)
      for (int u = 0; u < g.w; ++u) {
        const int l = labels.at<int>(v, u);
        if (l > 0) cluster_cells[std::size_t(l)].push_back(v * g.w + u);
      }
    std::vector<int> group_of_cell(ncell, -1);
    int groups = 0;
    const float width_cells = p.line_width / g.cell;
    std::uint64_t lcg = 0x2545F4914F6CDD1Dull;  // deterministic line sampling
    auto rnd = [&lcg](std::size_t n) {
      lcg = lcg * 6364136223846793005ull + 1442695040888963407ull;
      return std::size_t((lcg >> 33) % n);
    };
    for (int l = 1; l < nl; ++l) {
      const auto& cells = cluster_cells[std::size_t(l)];
      std::vector<cv::Point2f> pts;
      pts.reserve(cells.size());
      for (int c : cells) pts.emplace_back(float(c % g.w), float(c / g.w));
      const cv::RotatedRect rr = cv::minAreaRect(pts);
      bool single = std::min(rr.size.width, rr.size.height) <= width_cells || cells.size() < 8;
      if (!single) {
        // Polygon approximation and convex hull: a solid blob (a bulky object) is one structure.
        const cv::Rect box = cv::boundingRect(pts);
        cv::Mat m(box.height + 2, box.width + 2, CV_8U, cv::Scalar(0));
        for (int c : cells) m.at<std::uint8_t>(c / g.w - box.y + 1, c % g.w - box.x + 1) = 255;
        std::vector<std::vector<cv::Point>> cs;
        cv::findContours(m, cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
        std::vector<cv::Point> poly, hull;
        std::size_t big = 0;
        for (std::size_t k = 1; k < cs.size(); ++k)
          if (cs[k].size() > cs[big].size()) big = k;
        if (!cs.empty()) cv::approxPolyDP(cs[big], poly, 1.5, true);
        if (poly.size() >= 3) cv::convexHull(poly, hull);
        const double hull_area = hull.size() >= 3 ? cv::contourArea(hull) : 0.0;
        single = hull_area <= 0 || double(cells.size()) / hull_area > 0.75;
      }
      // Line fits on the cluster's cells: one line explaining most cells = one plane (a noisy far
      // wall is a thick band); otherwise several lines meeting (a corner, furniture against a wall).
      // Two tolerances: "is it one line?" allows a noisy far wall's thickness (a band of twice the
      // line width); splitting uses a band of one line width, so that the short sides of a piece of
      // furniture are not eaten by its front and back.
      const float tol = std::max(2.0f, width_cells);
      const float split_tol = std::max(1.5f, 0.5f * width_cells);
      auto fitBest = [&](const std::vector<int>& set, Eigen::Vector3f& best, float band) {
        // Hypotheses are scored on at most 256 sampled cells, the winner on all of them.
        std::vector<int> sample;
        if (set.size() <= 256) {
          sample = set;
        } else {
          for (int k = 0; k < 256; ++k) sample.push_back(set[rnd(set.size())]);
        }
        // The samples' coordinates once (not a division per sample and hypothesis).
        std::vector<float> sx(sample.size()), sy(sample.size());
        for (std::size_t k = 0; k < sample.size(); ++k) sx[k] = float(sample[k] % g.w), sy[k] = float(sample[k] / g.w);
        std::size_t best_n = 0;
        for (int it = 0; it < 96 && set.size() >= 2; ++it) {
          const int c1 = set[rnd(set.size())], c2 = set[rnd(set.size())];
          const Eigen::Vector2f a(float(c1 % g.w), float(c1 / g.w)), b(float(c2 % g.w), float(c2 / g.w));
          const Eigen::Vector2f d = b - a;
          if (d.norm() < 2.0f) continue;
          const Eigen::Vector2f nrm = Eigen::Vector2f(-d.y(), d.x()).normalized();
          const Eigen::Vector3f line(nrm.x(), nrm.y(), -nrm.dot(a));
          std::size_t n = 0;
          for (std::size_t k = 0; k < sx.size(); ++k)
            n += std::abs(line.x() * sx[k] + line.y() * sy[k] + line.z()) <= band;
          if (n > best_n) best_n = n, best = line;
        }
        std::size_t all = 0;
        for (int c : set) all += std::abs(best.x() * float(c % g.w) + best.y() * float(c / g.w) + best.z()) <= band;
        return all;
      };
      Eigen::Vector3f first(0, 0, 0);
      // 90 %: the front and the end of a chest of drawers seen at its corner, the end seen
      // face-on and the front at a grazing angle, fill so few cells beyond the end's band that a
      // lower share would make the corner one V plane (docs/EXTRACTION.md).
      constexpr double kOneLineShare = 0.90;
      if (!single && fitBest(cells, first, tol) >= std::size_t(kOneLineShare * double(cells.size()))) single = true;
      if (single) {
        for (int c : cells) group_of_cell[std::size_t(c)] = groups;
        ++groups;
        continue;
      }
      // Split: sequential line fits; each cell then goes to its nearest line, so the split falls at
      // the lines' intersection (§4.3.2).
      std::vector<Eigen::Vector3f> lines;  // a x + b y + c = 0, (a, b) unit
      std::vector<int> remaining(cells.begin(), cells.end());
      while (int(lines.size()) < p.max_lines && remaining.size() >= 8) {
        Eigen::Vector3f best(0, 0, 0);
        if (fitBest(remaining, best, split_tol) < 6) break;
        // Refit by least squares (cv::fitLine) on its inliers.
        std::vector<cv::Point2f> in;
        std::vector<int> keep;
        for (int c : remaining) {
          const float x = float(c % g.w), y = float(c / g.w);
          if (std::abs(best.x() * x + best.y() * y + best.z()) <= split_tol)
            in.emplace_back(x, y);
          else
            keep.push_back(c);
        }
        cv::Vec4f fl;
        cv::fitLine(in, fl, cv::DIST_L2, 0, 0.01, 0.01);
        const Eigen::Vector2f nrm(-fl[1], fl[0]);
        const Eigen::Vector3f line(nrm.x(), nrm.y(), -(nrm.x() * fl[2] + nrm.y() * fl[3]));
        remaining.swap(keep);
        // A line parallel to and near one already found is the same plane's noisy edge.
        bool dup = false;
        for (const auto& other : lines)
          dup = dup || (std::abs(other.head<2>().dot(line.head<2>())) > std::cos(0.35f) &&
                        std::abs(other.x() * fl[2] + other.y() * fl[3] + other.z()) < 3.0f * split_tol);
        if (!dup) lines.push_back(line);
      }
      if (lines.empty()) {
        for (int c : cells) group_of_cell[std::size_t(c)] = groups;
        ++groups;
        continue;
      }
      for (int c : cells) {
        const float x = float(c % g.w), y = float(c / g.w);
        std::size_t nearest = 0;
        float nd = 1e30f;
        for (std::size_t k = 0; k < lines.size(); ++k) {
          const float dd = std::abs(lines[k].x() * x + lines[k].y() * y + lines[k].z());
          if (dd < nd) nd = dd, nearest = k;
        }
        group_of_cell[std::size_t(c)] = groups + int(nearest);
      }
      groups += int(lines.size());
    }
    std::vector<int> comp_of_group(static_cast<std::size_t>(groups), -1);
    std::vector<int> mark(ncell, -1);  // per cell: -1 free; used by the connectivity splits
    // Numbers the 8-connected pieces of `cells` (each marked -2 beforehand): mark[c] = its piece.
    // Returns the number of pieces; the caller resets the cells to -1.
    auto labelPieces = [&](const std::vector<int>& cells) {
      int pieces = 0;
      for (int c0 : cells) {
        if (mark[std::size_t(c0)] != -2) continue;
        std::vector<int> stack{c0};
        mark[std::size_t(c0)] = pieces;
        while (!stack.empty()) {
          const int c = stack.back();
          stack.pop_back();
          const int u = c % g.w, v = c / g.w;
          for (int dv = -1; dv <= 1; ++dv)
            for (int du = -1; du <= 1; ++du) {
              const int uu = u + du, vv = v + dv;
              if (uu < 0 || vv < 0 || uu >= g.w || vv >= g.h) continue;
              const int nc = vv * g.w + uu;
              if (mark[std::size_t(nc)] == -2) {
                mark[std::size_t(nc)] = pieces;
                stack.push_back(nc);
              }
            }
        }
        ++pieces;
      }
      return pieces;
    };
    // Each group's points, with (in the same pass) its height histogram; its height range from its
    // cells' (every point of a cell is in the cell's group), its xy box when the straddle test
    // below needs it. A group split later drops both (z_ok, xy_ok); they are recomputed where needed.
    std::vector<std::vector<int>> group_points(static_cast<std::size_t>(groups));
    std::vector<Eigen::AlignedBox3f> group_box(static_cast<std::size_t>(groups));
    std::vector<char> z_ok(static_cast<std::size_t>(groups), 1), xy_ok(static_cast<std::size_t>(groups), 0);
    std::vector<std::uint32_t> group_hist(std::size_t(groups) * std::size_t(nbins), 0);
    {  // each group's size from its cells' counts (exact unless a count has saturated at 65535)
      std::vector<std::size_t> group_size(static_cast<std::size_t>(groups), 0);
      for (std::size_t c = 0; c < ncell; ++c) {
        const int gi = group_of_cell[c];
        if (gi < 0 || r.vertical_image.counts[c] == 0) continue;
        group_size[std::size_t(gi)] += r.vertical_image.counts[c];
        Eigen::AlignedBox3f& b = group_box[std::size_t(gi)];
        b.min().z() = std::min(b.min().z(), zlo[c]);
        b.max().z() = std::max(b.max().z(), zhi[c]);
      }
      const bool exact = std::find(r.vertical_image.counts.begin(), r.vertical_image.counts.end(), 65535) ==
                         r.vertical_image.counts.end();
      if (exact) {
        // The sizes are exact: the points go straight to their places, the current group's write
        // position and histogram row in registers while its run lasts (a row of an organized
        // cloud across a wall is one long run).
        std::vector<int*> cursor(group_size.size());
        for (std::size_t gi = 0; gi < group_size.size(); ++gi) {
          group_points[gi].resize(group_size[gi]);
          cursor[gi] = group_points[gi].data();
        }
        int cur = -1;
        int* out = nullptr;
        std::uint32_t* row = nullptr;
        for (std::size_t k = 0; k < rest.size(); ++k) {
          const int gi = group_of_cell[std::size_t(vcell[k])];
          if (gi < 0) continue;
          if (gi != cur) {
            if (cur >= 0) cursor[std::size_t(cur)] = out;
            cur = gi;
            out = cursor[std::size_t(gi)];
            row = group_hist.data() + std::size_t(gi) * std::size_t(nbins);
          }
          *out++ = int(k);
          ++row[binOf(rest_z(k))];
        }
      } else {
        for (std::size_t gi = 0; gi < group_size.size(); ++gi) group_points[gi].reserve(group_size[gi]);
        for (std::size_t k = 0; k < rest.size(); ++k) {
          const int gi = group_of_cell[std::size_t(vcell[k])];
          if (gi < 0) continue;
          group_points[std::size_t(gi)].push_back(int(k));
          ++group_hist[std::size_t(gi) * std::size_t(nbins) + binOf(rest_z(k))];
        }
      }
    }
    // The box of a group's points (all three axes, or xy only when its heights are known).
    auto boxOf = [&](std::size_t gi, bool with_z) {
      Eigen::AlignedBox3f& b = group_box[gi];
      if (with_z) b.setEmpty();
      Eigen::Vector2f lo(1e30f, 1e30f), hi(-1e30f, -1e30f);
      for (int i : group_points[gi]) {
        const Eigen::Vector3f& q = rp(std::size_t(i));
        lo = lo.cwiseMin(q.head<2>()), hi = hi.cwiseMax(q.head<2>());
        if (with_z) b.min().z() = std::min(b.min().z(), q.z()), b.max().z() = std::max(b.max().z(), q.z());
      }
      b.min().head<2>() = lo, b.max().head<2>() = hi;
      z_ok[gi] = xy_ok[gi] = 1;
    };
    auto addPiece = [&](std::vector<int>&& pts) {
      group_points.push_back(std::move(pts));
      comp_of_group.push_back(-1);
      group_box.emplace_back();
      z_ok.push_back(0);
      xy_ok.push_back(0);
    };
    // A structure is split where its height profile has a gap (a chair's back legs below its
    // backrest share the backrest's cells; the seat between them is gone).
    {
      const int gap_bins = std::max(1, int(std::ceil(p.vertical_gap / p.bin_size)));
      const std::size_t n_groups = group_points.size();
      for (std::size_t gi = 0; gi < n_groups; ++gi) {
        if (group_points[gi].size() < std::size_t(p.min_component_points)) continue;
        const std::uint32_t* hist = group_hist.data() + gi * std::size_t(nbins);
        // Segment id per bin: a new segment after every run of >= gap_bins empty bins.
        std::vector<int> seg(std::size_t(nbins), 0);
        int cur = 0, empty = 0;
        bool seen = false;
        for (int b = 0; b < nbins; ++b) {
          if (hist[std::size_t(b)] == 0) {
            ++empty;
          } else {
            if (seen && empty >= gap_bins) ++cur;
            empty = 0;
            seen = true;
          }
          seg[std::size_t(b)] = cur;
        }
        if (cur == 0) continue;
        std::vector<std::vector<int>> parts(std::size_t(cur) + 1);
        for (int i : group_points[gi]) {
          parts[std::size_t(seg[binOf(rest_z(std::size_t(i)))])].push_back(i);
        }
        group_points[gi] = std::move(parts[0]);
        z_ok[gi] = xy_ok[gi] = 0;
        for (std::size_t k = 1; k < parts.size(); ++k) addPiece(std::move(parts[k]));
      }
      // Each piece is split again into its 8-connected groups of cells (the two back legs under a
      // backrest share its line, not its cells).
      const std::size_t n_pieces = group_points.size();
      for (std::size_t gi = 0; gi < n_pieces; ++gi) {
        if (group_points[gi].size() < std::size_t(p.min_component_points)) continue;
        std::vector<int> cells;
        for (int i : group_points[gi]) {
          const int c = vcell[std::size_t(i)];
          if (mark[std::size_t(c)] == -1) {
            mark[std::size_t(c)] = -2;
            cells.push_back(c);
          }
        }
        const int ncomp = labelPieces(cells);
        if (ncomp > 1) {
          std::vector<std::vector<int>> parts(static_cast<std::size_t>(ncomp));
          for (int i : group_points[gi]) parts[std::size_t(mark[std::size_t(vcell[std::size_t(i)])])].push_back(i);
          group_points[gi] = std::move(parts[0]);
          z_ok[gi] = xy_ok[gi] = 0;
          for (std::size_t k = 1; k < parts.size(); ++k) addPiece(std::move(parts[k]));
        }
        for (int c : cells) mark[std::size_t(c)] = -1;
      }
    }
    // A structure that straddles an H plane above its footprint is split at the plane's height
    // when what is below consists of legs: a chair's back legs run on as the backrest's posts.
    {
      std::vector<std::pair<float, Eigen::AlignedBox2f>> planes;
      for (std::size_t ci = 0; ci < r.components.size(); ++ci) {  // only H components so far
        const Component& h = r.components[ci];
        if (h.type != ComponentType::Horizontal || h.indices.size() < std::size_t(p.min_component_points)) continue;
        planes.emplace_back(float(plane_sums[ci].z / double(h.indices.size())), plane_sums[ci].footprint);
      }
      std::vector<Eigen::Vector3f> leg_pts;
      std::vector<int> below, uniq, by_piece;
      std::vector<std::size_t> piece_start;
      const std::size_t n_pieces = planes.empty() ? 0 : group_points.size();
      for (std::size_t gi = 0; gi < n_pieces; ++gi) {
        auto& pts = group_points[gi];
        if (pts.size() < std::size_t(p.min_component_points)) continue;
        if (!z_ok[gi]) boxOf(gi, true);
        for (const auto& [hz, fb] : planes) {
          const Eigen::AlignedBox2f grown(fb.min() - Eigen::Vector2f::Constant(0.05f),
                                          fb.max() + Eigen::Vector2f::Constant(0.05f));
          if (hz < group_box[gi].min().z() + 0.1f || hz > group_box[gi].max().z() - 0.1f) continue;
          if (!xy_ok[gi]) boxOf(gi, false);
          const Eigen::AlignedBox3f& bb = group_box[gi];
          if (!grown.intersects(Eigen::AlignedBox2f(bb.min().head<2>(), bb.max().head<2>()))) continue;
          // Points just under the plane (its slab's edge faces, which join the legs) go with the part
          // above. Most pairs fail (a wall behind a table): the part above is only made for a success,
          // and the buffers keep their capacity from pair to pair.
          const float cut = hz - p.vertical_gap;
          below.clear();
          for (int i : pts)
            if (rest_z(std::size_t(i)) < cut) below.push_back(i);
          if (pts.size() - below.size() < std::size_t(p.min_component_points)) continue;
          // What is below must be legs: 8-connected pieces of leg size (the cells below, labelled with
          // the shared mark array, reset after use), each piece's points a contiguous run of `by_piece`
          // (a stable counting sort: in the order of `pts`).
          uniq.clear();
          for (int i : below) {
            const int c = vcell[std::size_t(i)];
            if (mark[std::size_t(c)] == -1) {
              mark[std::size_t(c)] = -2;
              uniq.push_back(c);
            }
          }
          const int pieces = labelPieces(uniq);
          piece_start.assign(std::size_t(pieces) + 1, 0);
          for (int i : below) ++piece_start[std::size_t(mark[std::size_t(vcell[std::size_t(i)])]) + 1];
          for (int k = 0; k < pieces; ++k) piece_start[std::size_t(k) + 1] += piece_start[std::size_t(k)];
          by_piece.resize(below.size());
          {
            std::vector<std::size_t> at(piece_start.begin(), piece_start.end() - 1);
            for (int i : below) by_piece[at[std::size_t(mark[std::size_t(vcell[std::size_t(i)])])]++] = i;
          }
          for (int c : uniq) mark[std::size_t(c)] = -1;
          // Stray cells of lateral noise are not pieces.
          const std::size_t stray = std::size_t(p.min_component_points / 4 + 3);
          bool all_legs = false;
          for (int k = 0; k < pieces; ++k) {
            const std::size_t k0 = piece_start[std::size_t(k)], k1 = piece_start[std::size_t(k) + 1];
            if (k1 - k0 < stray) continue;
            leg_pts.resize(k1 - k0);
            for (std::size_t j = k0; j < k1; ++j) leg_pts[j - k0] = rp(std::size_t(by_piece[j]));
            all_legs = isLegLike(leg_pts, 1.5f * p.leg_max_extent);
            if (!all_legs) break;
          }
          if (!all_legs) continue;
          std::vector<int> above_h;
          above_h.reserve(pts.size() - below.size());
          for (int i : pts)
            if (rest_z(std::size_t(i)) >= cut) above_h.push_back(i);
          for (int k = 0; k < pieces; ++k) {
            const std::size_t k0 = piece_start[std::size_t(k)], k1 = piece_start[std::size_t(k) + 1];
            if (k1 - k0 >= stray)
              addPiece(std::vector<int>(by_piece.begin() + std::ptrdiff_t(k0), by_piece.begin() + std::ptrdiff_t(k1)));
          }
          group_points[gi] = std::move(above_h);  // after addPiece: `pts` may have moved with the vector
          z_ok[gi] = xy_ok[gi] = 0;
          break;
        }
      }
    }
    for (std::size_t gi = 0; gi < group_points.size(); ++gi) {
      auto& pts = group_points[gi];
      if (pts.size() < std::size_t(p.min_component_points)) continue;
      float z0 = 1e30f, z1 = -1e30f;
      if (z_ok[gi]) {
        z0 = group_box[gi].min().z(), z1 = group_box[gi].max().z();
      } else {
        for (int i : pts) z0 = std::min(z0, rest_z(std::size_t(i))), z1 = std::max(z1, rest_z(std::size_t(i)));
      }
      if (z1 - z0 < p.min_vertical_height) continue;
      Component comp;
      comp.indices = std::move(pts);
      for (int& i : comp.indices) i = rest[std::size_t(i)];  // stage index -> cloud index
      comp.type = ComponentType::Vertical;                   // leg or plane is decided on its features below
      comp_of_group[gi] = int(r.components.size());
      r.components.push_back(std::move(comp));
    }
    for (std::size_t c = 0; c < ncell; ++c)
      r.vertical_image.regions[c] = group_of_cell[c] < 0 ? -1 : comp_of_group[std::size_t(group_of_cell[c])];
  }
  r.timings.vertical_ms = msSince(t);

  // ---- 7. Features (§5.1.1) and ids: H first, then V, then L.
  t = Clock::now();
  reportProgress(progress, 0.9, "features");
  std::vector<Eigen::Vector3f> pts;  // the component's points, contiguous
  for (std::size_t k = 0; k < r.components.size(); ++k) {
    Component& c = r.components[k];
    c.id = int(k);  // index before sorting
    if (c.indices.size() < 3) continue;
    FootprintSums footprint;
    featuresOf(cloud.points, pts, c, p.area_cell, footprint);
    // A steep region is vertical structure that fits one height band (a headboard's upper strip
    // above a mattress, a couch's arm's inner face): a vertical plane (docs/EXTRACTION.md).
    if (c.type == ComponentType::Horizontal && p.steep_plane > 0 &&
        std::abs(c.eigenvectors.col(0).z()) < std::cos(p.steep_plane * float(M_PI / 180.0))) {
      c.type = ComponentType::Vertical;
      featuresOf(cloud.points, pts, c, p.area_cell, footprint);
    }
    // H regions must cover min_plane_area by the area feature itself (fine grid), not only by cells.
    if (c.type == ComponentType::Horizontal && c.area < p.min_plane_area) c.indices.clear();
    // Leg or vertical plane (§5.3.2): a leg has a small horizontal cross-section both ways.
    if (c.type != ComponentType::Horizontal && isLegLike(pts, p.leg_max_extent, &footprint))
      c.type = ComponentType::Leg;
    // A leg stands on the floor: a thin upright that ends higher is something else (a column of
    // drawer handles, a lamp's stem) and is no component (docs/EXTRACTION.md).
    if (c.type == ComponentType::Leg) {
      float lowest = std::numeric_limits<float>::max();
      for (const Eigen::Vector3f& q : pts) lowest = std::min(lowest, q.z());
      bool post = false;  // a post standing on a plane (an open backrest's): H components come first
      if (lowest > p.leg_max_bottom && p.post_foot > 0) {
        const Eigen::Vector3f& mid = c.box.center;
        for (std::size_t j = 0; j < k && !post; ++j) {
          const Component& h = r.components[j];
          if (h.type != ComponentType::Horizontal || h.indices.size() < 3) continue;
          if (std::abs(lowest - h.height) > p.post_foot) continue;
          const Eigen::Vector2f d = mid.head<2>() - h.box.center.head<2>();
          const float cy = std::cos(h.box.yaw), sy = std::sin(h.box.yaw);
          const float u = d.x() * cy + d.y() * sy, v = -d.x() * sy + d.y() * cy;
          post =
              std::abs(u) <= 0.5f * h.box.size.x() + p.post_foot && std::abs(v) <= 0.5f * h.box.size.y() + p.post_foot;
        }
      }
      if (lowest > p.leg_max_bottom && !post) c.indices.clear();
    }
  }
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
  // The region maps name components by their final ids.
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
  r.timings.features_ms = msSince(t);
  r.timings.total_ms = msSince(t_start);
  reportProgress(progress, 1.0, "components");
  return r;
}

/// [m] a cloud whose middle lies further than this from its frame's origin is extracted in a
/// local frame: float coordinates a kilometre out keep a tenth of a millimetre, and their squares,
/// summed for a fit, nothing of a wall's spread.
constexpr float kLocalFrameDistance = 10.0f;

/// The xy shift to a local frame: the middle of the xy bounds of every 64th finite point, rounded
/// to a metre; 0 when that middle is within kLocalFrameDistance of the origin.
Eigen::Vector2f localShift(const Cloud& cloud) {
  Eigen::Vector2f lo(std::numeric_limits<float>::max(), std::numeric_limits<float>::max()), hi = -lo;
  for (std::size_t i = 0; i < cloud.points.size(); i += 64)
    if (cloud.points[i].allFinite()) {
      lo = lo.cwiseMin(cloud.points[i].head<2>());
      hi = hi.cwiseMax(cloud.points[i].head<2>());
    }
  if (!(lo.x() <= hi.x())) return Eigen::Vector2f::Zero();
  const Eigen::Vector2f mid = 0.5f * (lo + hi);
  if (mid.norm() <= kLocalFrameDistance) return Eigen::Vector2f::Zero();
  return Eigen::Vector2f(std::round(mid.x()), std::round(mid.y()));
}

/// Moves what an extraction in a local frame found by `d` (back into the cloud's frame).
void moveBy(ExtractionResult& r, const Eigen::Vector2f& d) {
  for (Component& c : r.components) {
    c.center.head<2>() += d;
    c.box.center.head<2>() += d;
  }
  auto move = [&](ProjectionImage& img) {
    img.origin += d;
    for (auto& contour : img.contours)
      for (Eigen::Vector2f& q : contour) q += d;
  };
  for (ProjectionImage& img : r.peak_images) move(img);
  move(r.vertical_image);
}

}  // namespace

ExtractionResult extractComponents(const Cloud& cloud, const ExtractionParams& params, Progress* progress) {
  validateParams(ExtractionParams::describe(), &params);
  // Features that do not depend on where the cloud lies: far from its frame's origin, the points
  // are extracted relative to their middle (the same indices; positions moved back after).
  const Eigen::Vector2f shift = localShift(cloud);
  if (shift.isZero()) return extractInFrame(cloud, params, progress);
  const auto t0 = Clock::now();
  Cloud local;
  local.width = cloud.width, local.height = cloud.height;
  local.origin = cloud.origin - Eigen::Vector3f(shift.x(), shift.y(), 0.0f);
  local.points.resize(cloud.points.size());
  for (std::size_t i = 0; i < cloud.points.size(); ++i)  // NaN stays NaN
    local.points[i] = cloud.points[i] - Eigen::Vector3f(shift.x(), shift.y(), 0.0f);
  ExtractionResult r = extractInFrame(local, params, progress);
  moveBy(r, shift);
  r.timings.total_ms = msSince(t0);  // the copy too
  return r;
}

}  // namespace fg
