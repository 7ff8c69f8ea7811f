// Helpers shared by the extraction's stages: grids, contours, robust ranges, the leg test, the
// rows' angle, the per-thread buffers.
#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>

#include "extract/stages.h"
#include "select.h"

namespace fg::extract {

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

/// A leg's horizontal cross-section: both extents at most `max_extent`. Measured like a minimum-area
/// rectangle (orientations every 5 degrees; a square leg seen diagonally shows an L whose principal
/// axis is its diagonal), each extent noise-robustly as the 5th-95th percentile range / 0.9 (the
/// share of a uniform width that range spans).
bool isLegLike(const std::vector<Eigen::Vector3f>& pts, float max_extent, const FootprintSums* known) {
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

Buffers& threadBuffers() {
  thread_local Buffers buffers;
  return buffers;
}

Context::Context(const Cloud& c, const ExtractionParams& params, ExtractionResult& result, Progress* prog, Buffers& b)
    : cloud(c),
      p(params),
      r(result),
      progress(prog),
      buf(b),
      nbins(std::max(1, int(std::ceil((params.max_height - params.floor_threshold) / params.bin_size)))),
      inv_bin(1.0f / params.bin_size) {}

}  // namespace fg::extract
