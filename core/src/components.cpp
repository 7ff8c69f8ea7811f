// The height-histogram extraction of geometric components (thesis chapter 4, §5.1, §5.3.2).
// METHOD.md "Geometric components" steps 1-7; decisions in docs/EXTRACTION.md. This file holds
// the parameters, the sampling (pointSpacing, scaledToSpacing), the local frame and the driver
// over the stages of core/src/extract/stages.h.
#include "furnigraph/components.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <utility>

#include <opencv2/core/utility.hpp>

#include "extract/stages.h"
#include "furnigraph/error.h"
#include "nn.h"
#include "voxel.h"

namespace fg {

using extract::Clock;
using extract::msSince;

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

void setImageThreads(int threads) {
  cv::setNumThreads(threads < 0 ? -1 : threads);
}

void computeFeatures(const Cloud& cloud, Component& c, float area_cell) {
  std::vector<Eigen::Vector3f> pts;
  extract::FootprintSums footprint;
  extract::featuresOf(cloud.points, pts, c, area_cell, footprint);
}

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

/// extractComponents in the cloud's own frame: the stages of core/src/extract/stages.h in order.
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
  extract::Buffers& buffers = extract::threadBuffers();  // per-thread per-point buffers, reused between calls
  extract::Context ctx(cloud, p, r, progress, buffers);

  auto t = Clock::now();
  extract::heightHistogram(ctx);
  r.timings.histogram_ms = msSince(t);

  t = Clock::now();
  extract::sortByBin(ctx);
  extract::findPeaks(ctx, r.peak_histogram, r.polyline, nullptr);
  r.timings.peaks_ms = msSince(t);

  t = Clock::now();
  extract::horizontalPlanes(ctx);
  r.timings.horizontal_ms = msSince(t);

  t = Clock::now();
  // The vertical stage's buffers take the storage of two the horizontal stage is done with.
  buffers.rest.swap(buffers.wall_cell);
  buffers.rest_cz.swap(buffers.bin_cz);
  extract::verticalStructure(ctx);
  buffers.rest.swap(buffers.wall_cell);
  buffers.rest_cz.swap(buffers.bin_cz);
  r.timings.vertical_ms = msSince(t);

  t = Clock::now();
  extract::finishComponents(ctx);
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
