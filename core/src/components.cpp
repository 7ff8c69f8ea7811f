// The height-histogram extraction of geometric components (thesis chapter 4, §5.1, §5.3.2).
// METHOD.md "Geometric components" steps 1-7; decisions in docs/EXTRACTION.md.
#include "furnigraph/components.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>

#include "furnigraph/error.h"

namespace fg {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

/// xy bounds and grid geometry of a set of points.
struct Grid {
  Eigen::Vector2f origin;
  float cell = 0.02f;
  int w = 0, h = 0;
  int cellOf(const Eigen::Vector3f& p) const {
    const int u = std::clamp(int((p.x() - origin.x()) / cell), 0, w - 1);
    const int v = std::clamp(int((p.y() - origin.y()) / cell), 0, h - 1);
    return v * w + u;
  }
  Eigen::Vector2f centre(int u, int v) const {
    return origin + Eigen::Vector2f((float(u) + 0.5f) * cell, (float(v) + 0.5f) * cell);
  }
};

Grid gridFor(const Cloud& cloud, const std::vector<int>& idx, float cell) {
  Eigen::Vector2f lo(1e30f, 1e30f), hi(-1e30f, -1e30f);
  for (int i : idx) {
    const auto& p = cloud.points[std::size_t(i)];
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  Grid g;
  // Never more than 2048 cells a side (a cloud in millimetres would otherwise ask for gigabytes).
  const float ext = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  g.cell = std::max(cell, ext / 2040.0f);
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

/// Extents of points projected on a unit 2D direction (robust: 1st and 99th percentile).
std::pair<float, float> robustRange(std::vector<float>& v) {
  if (v.empty()) return {0.0f, 0.0f};
  const std::size_t a = v.size() / 100, b = v.size() - 1 - v.size() / 100;
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(a), v.end());
  const float lo = v[a];
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(b), v.end());
  return {lo, v[b]};
}

/// Horizontal principal direction of a component's points (unit, in xy).
Eigen::Vector2f majorDirection(const Cloud& cloud, const std::vector<int>& idx, const Eigen::Vector2f& mean) {
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (int i : idx) {
    const Eigen::Vector2d d = (cloud.points[std::size_t(i)].head<2>() - mean).cast<double>();
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
  Eigen::Vector2f dir = es.eigenvectors().col(1).cast<float>();
  if (!dir.allFinite() || dir.norm() < 1e-6f) dir = Eigen::Vector2f::UnitX();
  return dir.normalized();
}

}  // namespace

const char* componentTypeName(ComponentType t) {
  switch (t) {
    case ComponentType::Horizontal: return "horizontal";
    case ComponentType::Vertical: return "vertical";
    case ComponentType::Leg: return "leg";
  }
  return "?";
}

bool parseComponentType(const std::string& name, ComponentType& out) {
  for (ComponentType t : {ComponentType::Horizontal, ComponentType::Vertical, ComponentType::Leg})
    if (name == componentTypeName(t)) {
      out = t;
      return true;
    }
  return false;
}

std::vector<ParamSpec> ExtractionParams::describe() {
  ParamTable<ExtractionParams> t;
  t.real("floor-threshold", &ExtractionParams::floor_threshold, "m", 0, 0.5, "points below are floor and removed")
      .real("max-height", &ExtractionParams::max_height, "m", 0.2, 20, "points above are ignored (ceilings)")
      .real("bin-size", &ExtractionParams::bin_size, "m", 0.002, 0.2, "height-histogram bin (thesis Fig. 4.3)")
      .real("rdp-epsilon", &ExtractionParams::rdp_epsilon, "", 0.001, 0.5,
            "Douglas-Peucker tolerance, share of the highest histogram count")
      .integer("min-peak-points", &ExtractionParams::min_peak_points, "", 1, 10000000, "peaks with fewer points are dropped")
      .real("cell-size", &ExtractionParams::cell_size, "m", 0.002, 0.2, "cell of the floor-projection images")
      .real("min-plane-area", &ExtractionParams::min_plane_area, "m^2", 0, 100, "smaller regions are noise or slivers")
      .real("min-plane-width", &ExtractionParams::min_plane_width, "m", 0, 2, "thinner regions are wall slivers")
      .real("close-gap", &ExtractionParams::close_gap, "m", 0, 0.5,
            "gaps between sampled rows a plane may have (grazing views) before it falls apart")
      .real("max-plane-std", &ExtractionParams::max_plane_std, "m", 0.001, 1,
            "an H region's heights may spread this much (a wall's sliver spreads over the band)")
      .real("planar-fraction", &ExtractionParams::planar_fraction, "", 0, 1,
            "share of a cell's points that must lie in the peak's band (a wall's cells hold a few %)")
      .real("vertical-cell", &ExtractionParams::vertical_cell, "m", 0.002, 0.2, "cell of the 2D floor histogram")
      .integer("vertical-min-count", &ExtractionParams::vertical_min_count, "", 1, 100000, "points a cell needs to be lit")
      .real("vertical-min-span", &ExtractionParams::vertical_min_span, "m", 0, 3, "height span of a vertical cell's points")
      .real("line-width", &ExtractionParams::line_width, "m", 0.01, 2, "a cluster thinner than this is one line")
      .integer("max-lines", &ExtractionParams::max_lines, "", 1, 16, "lines a cluster is split into, at most")
      .real("vertical-gap", &ExtractionParams::vertical_gap, "m", 0.005, 3,
            "a V/L candidate is split where its heights have a gap this large")
      .integer("min-component-points", &ExtractionParams::min_component_points, "", 3, 10000000, "smaller candidates are dropped")
      .real("min-vertical-height", &ExtractionParams::min_vertical_height, "m", 0, 3, "V/L candidates span this height at least")
      .real("leg-max-extent", &ExtractionParams::leg_max_extent, "m", 0.005, 1, "both horizontal extents below: a leg")
      .real("area-cell", &ExtractionParams::area_cell, "m", 0.002, 0.2, "grid cell of the area feature");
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

void computeFeatures(const Cloud& cloud, Component& c, float area_cell) {
  const std::size_t n = c.indices.size();
  if (n == 0) return;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sq = Eigen::Matrix3d::Zero();
  for (int i : c.indices) {
    const Eigen::Vector3d p = cloud.points[std::size_t(i)].cast<double>();
    sum += p;
    sq += p * p.transpose();
  }
  const Eigen::Vector3d mean = sum / double(n);
  Eigen::Matrix3d cov = sq / double(n) - mean * mean.transpose();
  cov = 0.5 * (cov + cov.transpose());
  c.center = mean.cast<float>();
  c.height = float(mean.z());
  c.height_std = float(std::sqrt(std::max(0.0, cov(2, 2))));
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  c.eigenvalues = es.eigenvalues().cwiseMax(0.0).cast<float>();
  c.eigenvectors = es.eigenvectors().cast<float>();
  if (!c.eigenvectors.allFinite()) c.eigenvectors.setIdentity();

  // Oriented extent: the horizontal principal direction gives the box's yaw.
  const Eigen::Vector2f m2 = c.center.head<2>();
  const Eigen::Vector2f major = majorDirection(cloud, c.indices, m2);
  const Eigen::Vector2f minor(-major.y(), major.x());
  std::vector<float> s(n), t(n), z(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3f& p = cloud.points[std::size_t(c.indices[k])];
    const Eigen::Vector2f d = p.head<2>() - m2;
    s[k] = d.dot(major);
    t[k] = d.dot(minor);
    z[k] = p.z();
  }
  // Area (§5.1.1): occupied cells of a grid in the component's own plane.
  const float inv = 1.0f / area_cell;
  std::vector<std::int64_t> keys(n);
  for (std::size_t k = 0; k < n; ++k) {
    const float a = s[k], b = c.type == ComponentType::Horizontal ? t[k] : z[k];
    keys[k] = (std::int64_t(std::floor(a * inv)) << 32) ^ (std::int64_t(std::floor(b * inv)) & 0xFFFFFFFF);
  }
  std::sort(keys.begin(), keys.end());
  const std::size_t cells = std::size_t(std::unique(keys.begin(), keys.end()) - keys.begin());
  c.area = float(cells) * area_cell * area_cell;
  const auto [s0, s1] = robustRange(s);
  const auto [t0, t1] = robustRange(t);
  const auto zr = std::minmax_element(z.begin(), z.end());
  const Eigen::Vector2f mid = m2 + major * (0.5f * (s0 + s1)) + minor * (0.5f * (t0 + t1));
  c.box.center = Eigen::Vector3f(mid.x(), mid.y(), 0.5f * (*zr.first + *zr.second));
  c.box.size = Eigen::Vector3f(s1 - s0, t1 - t0, *zr.second - *zr.first);
  c.box.yaw = std::atan2(major.y(), major.x());
  c.normal = c.type == ComponentType::Horizontal ? Eigen::Vector3f::UnitZ() : Eigen::Vector3f(minor.x(), minor.y(), 0);
}

ExtractionResult extractComponents(const Cloud& cloud, const ExtractionParams& p, Progress* progress) {
  validateParams(ExtractionParams::describe(), &p);
  const auto t_start = Clock::now();
  ExtractionResult r;
  r.input_points = cloud.size();
  r.bin_size = p.bin_size;
  r.histogram_z0 = p.floor_threshold;
  reportProgress(progress, 0.0, "height histogram");

  // ---- 1-2. Floor removal and the height histogram, each bin keeping its points (§4.1, §4.3.1).
  auto t = Clock::now();
  const int nbins = std::max(1, int(std::ceil((p.max_height - p.floor_threshold) / p.bin_size)));
  r.histogram.assign(std::size_t(nbins), 0);
  std::vector<int> above;
  std::vector<int> bin_of;
  above.reserve(cloud.size());
  bin_of.reserve(cloud.size());
  const float inv_bin = 1.0f / p.bin_size;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& q = cloud.points[i];
    if (!q.allFinite()) continue;
    ++r.finite_points;
    if (q.z() < p.floor_threshold) {
      ++r.floor_points;
      continue;
    }
    if (q.z() >= p.max_height) continue;
    const int b = std::min(nbins - 1, int((q.z() - p.floor_threshold) * inv_bin));
    above.push_back(int(i));
    bin_of.push_back(b);
    ++r.histogram[std::size_t(b)];
  }
  r.above_points = above.size();
  // Counting sort: the points of bin b are by_bin[start[b] .. start[b+1]).
  std::vector<int> start(std::size_t(nbins) + 1, 0);
  for (int b = 0; b < nbins; ++b) start[std::size_t(b) + 1] = start[std::size_t(b)] + int(r.histogram[std::size_t(b)]);
  std::vector<int> by_bin(above.size());
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (std::size_t k = 0; k < above.size(); ++k) by_bin[std::size_t(fill[std::size_t(bin_of[k])]++)] = above[k];
  }
  r.timings.histogram_ms = msSince(t);

  // ---- 3. Peaks: Douglas-Peucker on the normalised curve, local maxima bounded by their neighbours (§4.1.1-4.1.2).
  t = Clock::now();
  const std::uint32_t top = r.histogram.empty() ? 0 : *std::max_element(r.histogram.begin(), r.histogram.end());
  std::vector<char> in_plane(cloud.size(), 0);  // point belongs to an H component
  if (top > 0) {
    std::vector<Eigen::Vector2f> norm(static_cast<std::size_t>(nbins));
    for (int b = 0; b < nbins; ++b)
      norm[std::size_t(b)] = Eigen::Vector2f((float(b) + 0.5f) / float(nbins), float(r.histogram[std::size_t(b)]) / float(top));
    const std::vector<int> keep = simplifyPolyline(norm, p.rdp_epsilon);
    for (int k : keep)
      r.polyline.emplace_back(p.floor_threshold + (float(k) + 0.5f) * p.bin_size, float(r.histogram[std::size_t(k)]));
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
      for (int b = pk.bin_lo; b <= pk.bin_hi; ++b) {
        pk.points += r.histogram[std::size_t(b)];
        if (r.histogram[std::size_t(b)] > r.histogram[std::size_t(pk.bin_max)]) pk.bin_max = b;
      }
      pk.z_lo = p.floor_threshold + float(pk.bin_lo) * p.bin_size;
      pk.z_hi = p.floor_threshold + float(pk.bin_hi + 1) * p.bin_size;
      pk.z_max = p.floor_threshold + (float(pk.bin_max) + 0.5f) * p.bin_size;
      pk.kept = pk.points >= std::size_t(p.min_peak_points);
      r.peaks.push_back(pk);
    }
  }
  r.timings.peaks_ms = msSince(t);

  // ---- 4. Horizontal planes: per peak, a floor-projection image; regions separate planes at the
  // same height (Fig. 4.6); small and thin regions (wall slivers, Fig. 4.7) are dropped (§4.3.1).
  t = Clock::now();
  // One grid for all peaks, and the number of points of every height in each cell: a cell is
  // planar at a peak when the peak's band holds planar_fraction of its points (a wall's cells
  // hold only the band's share of the wall's height).
  const Grid hg = above.empty() ? Grid{} : gridFor(cloud, above, p.cell_size);
  std::vector<std::uint32_t> all_count(std::size_t(hg.w) * std::size_t(hg.h), 0);
  for (int i : above) ++all_count[std::size_t(hg.cellOf(cloud.points[std::size_t(i)]))];
  const int open_r = std::max(1, int(std::floor(0.5f * p.min_plane_width / p.cell_size)));
  const cv::Mat disk = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * open_r + 1, 2 * open_r + 1));
  const int close_r = std::max(1, int(std::round(p.close_gap / p.cell_size / 2)));
  const cv::Mat close_kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * close_r + 1, 2 * close_r + 1));
  for (std::size_t pi = 0; pi < r.peaks.size(); ++pi) {
    const HistogramPeak& pk = r.peaks[pi];
    if (!pk.kept) continue;
    reportProgress(progress, 0.1 + 0.4 * double(pi) / double(r.peaks.size()), "horizontal planes");
    std::vector<int> idx(by_bin.begin() + start[std::size_t(pk.bin_lo)], by_bin.begin() + start[std::size_t(pk.bin_hi) + 1]);
    const Grid& g = hg;
    ProjectionImage img;
    fillImage(img, g);
    const std::size_t cell_base = r.peak_point_cells.size();
    std::vector<float> zs(img.counts.size(), 0.0f), zq(img.counts.size(), 0.0f);
    for (int i : idx) {
      const float z = cloud.points[std::size_t(i)].z() - pk.z_max;
      const int c = g.cellOf(cloud.points[std::size_t(i)]);
      r.peak_point_cells.push_back(c);
      if (img.counts[std::size_t(c)] < 65535) ++img.counts[std::size_t(c)];
      zs[std::size_t(c)] += z;
      zq[std::size_t(c)] += z * z;
    }
    // A cell is planar at this peak when the band holds planar_fraction of all its points (a wall's
    // cells hold the band's share of the wall's height) and its band points do not spread in height
    // (the cells along a chest's front edge hold the front's points across the whole band).
    cv::Mat mask(g.h, g.w, CV_8U);
    const float max_var = p.max_plane_std * p.max_plane_std;
    for (std::size_t c = 0; c < img.counts.size(); ++c) {
      const float n = float(img.counts[c]);
      bool planar = n > 0 && n >= p.planar_fraction * float(all_count[c]);
      if (planar && n >= 3) {
        const float mean = zs[c] / n;
        planar = zq[c] / n - mean * mean <= max_var;
      }
      mask.data[c] = planar ? 255 : 0;
    }
    // Opening removes what is thinner than min_plane_width; each core region then takes back the
    // mask cells within the opening's radius (its corners), but not a sliver beyond that.
    // Closing first: a surface seen at a grazing angle is sampled in rows a few cm apart, which
    // leaves empty rows of cells between them.
    cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, close_kernel);
    cv::Mat core;
    cv::morphologyEx(mask, core, cv::MORPH_OPEN, disk);
    cv::Mat inv_core = 255 - core, dist, lab;
    cv::distanceTransform(inv_core, dist, lab, cv::DIST_L2, cv::DIST_MASK_5, cv::DIST_LABEL_CCOMP);
    // Label per mask cell (DIST_LABEL_CCOMP numbers the core's connected components from 1).
    std::vector<int> cell_label(img.counts.size(), 0);
    int max_label = 0;
    for (int v = 0; v < g.h; ++v)
      for (int u = 0; u < g.w; ++u) {
        const std::size_t c = std::size_t(v) * std::size_t(g.w) + std::size_t(u);
        if (!mask.data[c] || dist.at<float>(v, u) > float(open_r) + 0.5f) continue;
        const int l = lab.at<int>(v, u);
        cell_label[c] = l;
        max_label = std::max(max_label, l);
      }
    std::vector<int> label_cells(std::size_t(max_label) + 1, 0);
    for (int l : cell_label) ++label_cells[std::size_t(l)];
    std::vector<int> comp_of_label(std::size_t(max_label) + 1, -1);
    for (int l = 1; l <= max_label; ++l) {
      if (float(label_cells[std::size_t(l)]) * g.cell * g.cell < p.min_plane_area) continue;
      Component comp;
      comp.type = ComponentType::Horizontal;
      comp.peak = int(pi);
      comp_of_label[std::size_t(l)] = int(r.components.size());
      r.components.push_back(std::move(comp));
    }
    for (std::size_t k = 0; k < idx.size(); ++k) {
      const int c = r.peak_point_cells[cell_base + k];
      const int ci = comp_of_label[std::size_t(cell_label[std::size_t(c)])];
      if (ci < 0) continue;
      r.components[std::size_t(ci)].indices.push_back(idx[k]);
      in_plane[std::size_t(idx[k])] = 1;
    }
    for (int l = 1; l <= max_label; ++l) {
      const int ci = comp_of_label[std::size_t(l)];
      if (ci < 0) continue;
      cv::Mat m(g.h, g.w, CV_8U, cv::Scalar(0));
      for (std::size_t c = 0; c < cell_label.size(); ++c)
        if (cell_label[c] == l) {
          m.data[c] = 255;
          img.regions[c] = ci;
        }
      img.contours.push_back(contourOf(m, g));
    }
    r.peak_point_indices.push_back(std::move(idx));
    r.peak_images.push_back(std::move(img));
  }
  // Drop H regions with too few points (a region can be large but sparse) or whose heights spread
  // like a wall's over the whole band.
  auto z_std = [&](const std::vector<int>& idx) {
    double a = 0, b = 0;
    for (int i : idx) {
      const double z = double(cloud.points[std::size_t(i)].z());
      a += z;
      b += z * z;
    }
    const double n = double(std::max<std::size_t>(1, idx.size()));
    return std::sqrt(std::max(0.0, b / n - (a / n) * (a / n)));
  };
  for (auto& c : r.components)
    if (c.indices.size() < std::size_t(p.min_component_points) || z_std(c.indices) > double(p.max_plane_std)) {
      for (int i : c.indices) in_plane[std::size_t(i)] = 0;
      c.indices.clear();
    }
  r.timings.horizontal_ms = msSince(t);

  // ---- 5-6. Vertical structure: a 2D floor histogram of the other points; threshold, morphology,
  // clusters; a cluster is one line, or several split at their intersections (§4.3.2); then leg or
  // vertical plane by PCA (§5.3.2).
  t = Clock::now();
  reportProgress(progress, 0.5, "vertical structure");
  std::vector<int> rest;
  rest.reserve(above.size());
  for (int i : above)
    if (!in_plane[std::size_t(i)]) rest.push_back(i);
  if (!rest.empty()) {
    const Grid g = gridFor(cloud, rest, p.vertical_cell);
    fillImage(r.vertical_image, g);
    const std::size_t ncell = r.vertical_image.counts.size();
    std::vector<float> zlo(ncell, 1e30f), zhi(ncell, -1e30f);
    std::vector<int> cell_of(rest.size());
    for (std::size_t k = 0; k < rest.size(); ++k) {
      const Eigen::Vector3f& q = cloud.points[std::size_t(rest[k])];
      const int c = g.cellOf(q);
      cell_of[k] = c;
      auto& cnt = r.vertical_image.counts[std::size_t(c)];
      if (cnt < 65535) ++cnt;
      zlo[std::size_t(c)] = std::min(zlo[std::size_t(c)], q.z());
      zhi[std::size_t(c)] = std::max(zhi[std::size_t(c)], q.z());
    }
    cv::Mat lit(g.h, g.w, CV_8U);
    for (std::size_t c = 0; c < ncell; ++c)
      lit.data[c] = (r.vertical_image.counts[c] >= p.vertical_min_count && zhi[c] - zlo[c] >= p.vertical_min_span) ? 255 : 0;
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
        cv::Mat m(g.h, g.w, CV_8U, cv::Scalar(0));
        for (int c : cells) m.data[c] = 255;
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
      const float tol = std::max(2.0f, width_cells);
      auto fitBest = [&](const std::vector<int>& set, Eigen::Vector3f& best) {
        std::size_t best_n = 0;
        for (int it = 0; it < 200 && set.size() >= 2; ++it) {
          const int c1 = set[rnd(set.size())], c2 = set[rnd(set.size())];
          const Eigen::Vector2f a(float(c1 % g.w), float(c1 / g.w)), b(float(c2 % g.w), float(c2 / g.w));
          const Eigen::Vector2f d = b - a;
          if (d.norm() < 2.0f) continue;
          const Eigen::Vector2f nrm = Eigen::Vector2f(-d.y(), d.x()).normalized();
          const Eigen::Vector3f line(nrm.x(), nrm.y(), -nrm.dot(a));
          std::size_t n = 0;
          for (int c : set) n += std::abs(line.x() * float(c % g.w) + line.y() * float(c / g.w) + line.z()) <= tol;
          if (n > best_n) best_n = n, best = line;
        }
        return best_n;
      };
      Eigen::Vector3f first(0, 0, 0);
      if (!single && fitBest(cells, first) >= std::size_t(0.85 * double(cells.size()))) single = true;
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
        if (fitBest(remaining, best) < 6) break;
        // Refit by least squares (cv::fitLine) on its inliers.
        std::vector<cv::Point2f> in;
        std::vector<int> keep;
        for (int c : remaining) {
          const float x = float(c % g.w), y = float(c / g.w);
          if (std::abs(best.x() * x + best.y() * y + best.z()) <= tol) in.emplace_back(x, y);
          else keep.push_back(c);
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
                        std::abs(other.x() * fl[2] + other.y() * fl[3] + other.z()) < 3.0f * tol);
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
    std::vector<std::vector<int>> group_points(static_cast<std::size_t>(groups));
    for (std::size_t k = 0; k < rest.size(); ++k) {
      const int gi = group_of_cell[std::size_t(cell_of[k])];
      if (gi >= 0) group_points[std::size_t(gi)].push_back(rest[k]);
    }
    // A structure is split where its height profile has a gap (a chair's back legs below its
    // backrest share the backrest's cells; the seat between them is gone).
    {
      const int gap_bins = std::max(1, int(std::ceil(p.vertical_gap / p.bin_size)));
      const std::size_t n_groups = group_points.size();
      for (std::size_t gi = 0; gi < n_groups; ++gi) {
        if (group_points[gi].size() < std::size_t(p.min_component_points)) continue;
        std::vector<int> hist(std::size_t(nbins), 0);
        for (int i : group_points[gi])
          ++hist[std::size_t(std::min(nbins - 1, std::max(0, int((cloud.points[std::size_t(i)].z() - p.floor_threshold) * inv_bin))))];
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
          const int b = std::min(nbins - 1, std::max(0, int((cloud.points[std::size_t(i)].z() - p.floor_threshold) * inv_bin)));
          parts[std::size_t(seg[std::size_t(b)])].push_back(i);
        }
        group_points[gi] = std::move(parts[0]);
        for (std::size_t k = 1; k < parts.size(); ++k) {
          group_points.push_back(std::move(parts[k]));
          comp_of_group.push_back(-1);
        }
      }
      // Each piece is split again into its 8-connected groups of cells (the two back legs under a
      // backrest share its line, not its cells).
      std::vector<int> mark(ncell, -1);
      const std::size_t n_pieces = group_points.size();
      for (std::size_t gi = 0; gi < n_pieces; ++gi) {
        if (group_points[gi].size() < std::size_t(p.min_component_points)) continue;
        std::vector<int> cells;
        for (int i : group_points[gi]) {
          const int c = g.cellOf(cloud.points[std::size_t(i)]);
          if (mark[std::size_t(c)] == -1) {
            mark[std::size_t(c)] = -2;
            cells.push_back(c);
          }
        }
        int ncomp = 0;
        for (int c0 : cells) {
          if (mark[std::size_t(c0)] != -2) continue;
          std::vector<int> stack{c0};
          mark[std::size_t(c0)] = ncomp;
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
                  mark[std::size_t(nc)] = ncomp;
                  stack.push_back(nc);
                }
              }
          }
          ++ncomp;
        }
        if (ncomp > 1) {
          std::vector<std::vector<int>> parts(static_cast<std::size_t>(ncomp));
          for (int i : group_points[gi]) parts[std::size_t(mark[std::size_t(g.cellOf(cloud.points[std::size_t(i)]))])].push_back(i);
          group_points[gi] = std::move(parts[0]);
          for (std::size_t k = 1; k < parts.size(); ++k) {
            group_points.push_back(std::move(parts[k]));
            comp_of_group.push_back(-1);
          }
        }
        for (int c : cells) mark[std::size_t(c)] = -1;
      }
    }
    for (std::size_t gi = 0; gi < group_points.size(); ++gi) {
      auto& pts = group_points[gi];
      if (pts.size() < std::size_t(p.min_component_points)) continue;
      float z0 = 1e30f, z1 = -1e30f;
      for (int i : pts) z0 = std::min(z0, cloud.points[std::size_t(i)].z()), z1 = std::max(z1, cloud.points[std::size_t(i)].z());
      if (z1 - z0 < p.min_vertical_height) continue;
      Component comp;
      comp.indices = std::move(pts);
      // Leg or vertical plane (§5.3.2): a leg has a small horizontal cross-section both ways.
      Eigen::Vector2f m2 = Eigen::Vector2f::Zero();
      for (int i : comp.indices) m2 += cloud.points[std::size_t(i)].head<2>();
      m2 /= float(comp.indices.size());
      const Eigen::Vector2f major = majorDirection(cloud, comp.indices, m2), minor(-major.y(), major.x());
      std::vector<float> s, tt;
      s.reserve(comp.indices.size());
      tt.reserve(comp.indices.size());
      for (int i : comp.indices) {
        const Eigen::Vector2f d = cloud.points[std::size_t(i)].head<2>() - m2;
        s.push_back(d.dot(major));
        tt.push_back(d.dot(minor));
      }
      const auto [s0, s1] = robustRange(s);
      const auto [t0, t1] = robustRange(tt);
      comp.type = (s1 - s0 <= p.leg_max_extent && t1 - t0 <= p.leg_max_extent) ? ComponentType::Leg : ComponentType::Vertical;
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
  for (std::size_t k = 0; k < r.components.size(); ++k) r.components[k].id = int(k);  // index before sorting
  // H regions must cover min_plane_area by the area feature itself (fine grid), not only by cells.
  for (auto& c : r.components)
    if (c.type == ComponentType::Horizontal && c.indices.size() >= 3) {
      computeFeatures(cloud, c, p.area_cell);
      if (c.area < p.min_plane_area) c.indices.clear();
    }
  r.components.erase(std::remove_if(r.components.begin(), r.components.end(),
                                    [](const Component& c) { return c.indices.size() < 3; }),
                     r.components.end());
  std::stable_sort(r.components.begin(), r.components.end(),
                   [](const Component& a, const Component& b) { return int(a.type) < int(b.type); });
  std::vector<int> old_to_new(r.components.empty() ? 0 : std::size_t(r.components.back().id) + 1, -1);
  for (const Component& c : r.components) old_to_new.resize(std::max(old_to_new.size(), std::size_t(c.id) + 1), -1);
  for (std::size_t k = 0; k < r.components.size(); ++k) {
    Component& c = r.components[k];
    old_to_new[std::size_t(c.id)] = int(k);
    c.id = int(k);
    computeFeatures(cloud, c, p.area_cell);
    (c.type == ComponentType::Horizontal ? r.horizontal_points : r.vertical_points) += c.indices.size();
  }
  // The region maps name components by their final ids.
  auto remap = [&](ProjectionImage& img) {
    for (auto& v : img.regions)
      v = (v < 0 || std::size_t(v) >= old_to_new.size()) ? -1 : old_to_new[std::size_t(v)];
  };
  for (auto& img : r.peak_images) remap(img);
  remap(r.vertical_image);
  r.unassigned_points = r.above_points - r.horizontal_points - r.vertical_points;
  r.timings.features_ms = msSince(t);
  r.timings.total_ms = msSince(t_start);
  reportProgress(progress, 1.0, "components");
  return r;
}

}  // namespace fg
