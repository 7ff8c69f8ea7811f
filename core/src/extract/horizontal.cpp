// Step 4 of the extraction (§4.3.1): per histogram peak, a floor-projection image of its band's
// points; its regions separate planes at the same height (Fig. 4.6); small and thin regions (wall
// slivers, Fig. 4.7) are dropped. Rounds 2 and 3 look again where round 1's peaks hid others
// (docs/EXTRACTION.md); round 3 is in local_tiles.cpp.
#include <algorithm>
#include <array>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "extract/stages.h"
#include "furnigraph/progress.h"

namespace fg::extract {
namespace {

cv::Mat closeKernel(int radius) {
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1));
}

/// The kernels of the horizontal stage. A single organized view samples a plane in the sensor's
/// rows, and on a far plane seen at a grazing angle they lie further apart than close_gap (a chest's
/// top 4 m away, 0.4 m below a sensor 1.2 m high: 5-6 cm), so the plane falls apart into rows that
/// the opening then removes. There the closing bridges the rows' expected spacing (a decision of
/// ours, docs/EXTRACTION.md): a ray that falls by the angle phi below the horizontal meets a plane
/// dh below the sensor at the floor distance d = dh / tan(phi), and one row further (delta, the
/// angle between rows) at s = delta (d^2 + dh^2) / dh further. A merged cloud (no grid) keeps
/// close_gap.
RegionKernels regionKernels(const Cloud& cloud, const ExtractionParams& p) {
  RegionKernels k;
  k.open_r = std::max(1, int(std::floor(0.5f * p.min_plane_width / p.cell_size)));
  k.disk = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * k.open_r + 1, 2 * k.open_r + 1));
  k.close_r = std::max(1, int(std::round(p.close_gap / p.cell_size / 2)));
  k.close_kernel = closeKernel(k.close_r);
  k.row_step = p.close_gap_max > p.close_gap ? rowAngleStep(cloud) : 0.0f;
  k.close_r_max = k.row_step > 0 ? std::max(k.close_r, int(std::round(p.close_gap_max / p.cell_size / 2))) : k.close_r;
  return k;
}

/// One peak's band on its image: the band's points (cloud indices, and their positions in the
/// sorted buffers), the global grid cropped to their cells, and the region labels found on it.
struct Band {
  std::size_t pi = 0;              ///< the peak
  std::size_t b0 = 0;              ///< its first position in buf.by_bin
  std::vector<std::uint32_t> sel;  ///< with a window: the band's sorted positions inside it
  bool windowed = false;
  std::vector<int> idx;  ///< cloud index of each of the band's points
  Grid g;                ///< the crop of hg
  int u0 = 0, v0 = 0;    ///< the crop's first cell in hg
  ProjectionImage img;
  std::size_t cell_base = 0;    ///< the band's first entry of r.peak_point_cells
  std::vector<int> cell_label;  ///< per cell of g: its region (0: none)
  int max_label = 0;
  cv::Rect roi;  ///< the cells the morphology ran on

  std::size_t pos(std::size_t j) const { return windowed ? std::size_t(sel[j]) : b0 + j; }
};

/// The band's points and the crop of hg around their cells (plus a margin for the morphology).
void cropBand(const Context& ctx, const HistogramPeak& pk, const cv::Rect* window, Band& band) {
  const Buffers& buf = ctx.buf;
  const Grid& hg = ctx.hg;
  band.b0 = std::size_t(ctx.start[std::size_t(pk.bin_lo)]);
  const std::size_t b1 = std::size_t(ctx.start[std::size_t(pk.bin_hi) + 1]);
  band.windowed = window != nullptr;
  if (window)
    for (std::size_t k = band.b0; k < b1; ++k)
      if (window->contains(cv::Point(buf.bin_cz[k].cell & 0xFFFF, buf.bin_cz[k].cell >> 16)))
        band.sel.push_back(std::uint32_t(k));
  const std::size_t n_band = window ? band.sel.size() : b1 - band.b0;
  band.idx.resize(n_band);
  for (std::size_t j = 0; j < n_band; ++j) band.idx[j] = buf.by_bin[band.pos(j)];
  int u0 = hg.w, v0 = hg.h, u1 = -1, v1 = -1;
  for (std::size_t j = 0; j < n_band; ++j) {
    const int cell = buf.bin_cz[band.pos(j)].cell, u = cell & 0xFFFF, v = cell >> 16;
    u0 = std::min(u0, u), v0 = std::min(v0, v), u1 = std::max(u1, u), v1 = std::max(v1, v);
  }
  if (u1 < 0) u0 = v0 = u1 = v1 = 0;  // no point in the window
  const int margin = 2 * ctx.kernels.open_r + 2;
  u0 = std::max(0, u0 - margin), v0 = std::max(0, v0 - margin);
  u1 = std::min(hg.w - 1, u1 + margin), v1 = std::min(hg.h - 1, v1 + margin);
  band.g = hg;
  band.g.w = u1 - u0 + 1;
  band.g.h = v1 - v0 + 1;
  band.g.origin = hg.origin + Eigen::Vector2f(float(u0) * hg.cell, float(v0) * hg.cell);
  band.u0 = u0, band.v0 = v0;
}

/// The band's counts per cell (band.img), each point's cell in r.peak_point_cells, and the mask of
/// the planar cells: the band holds planar_fraction of all the cell's points (a wall's cells hold
/// the band's share of the wall's height) and its band points do not spread in height (the cells
/// along a chest's front edge hold the front's points across the whole band). `box` gets the
/// planar cells' bounds (u0, v0, u1, v1; u1 < 0: none).
cv::Mat planarMask(Context& ctx, const HistogramPeak& pk, Band& band, std::array<int, 4>& box) {
  const Grid& g = band.g;
  fillImage(band.img, g);
  band.cell_base = ctx.r.peak_point_cells.size();
  std::vector<float> zs(band.img.counts.size(), 0.0f), zq(band.img.counts.size(), 0.0f);
  for (std::size_t j = 0; j < band.idx.size(); ++j) {
    const std::size_t k = band.pos(j);
    const float z = ctx.buf.bin_cz[k].z - pk.z_max;
    const int packed = ctx.buf.bin_cz[k].cell;
    const int c = ((packed >> 16) - band.v0) * g.w + ((packed & 0xFFFF) - band.u0);
    ctx.r.peak_point_cells.push_back(c);
    if (band.img.counts[std::size_t(c)] < 65535) ++band.img.counts[std::size_t(c)];
    zs[std::size_t(c)] += z;
    zq[std::size_t(c)] += z * z;
  }
  cv::Mat mask(g.h, g.w, CV_8U);
  const float max_var = ctx.p.max_plane_std * ctx.p.max_plane_std;
  box = {g.w, g.h, -1, -1};
  for (int v = 0; v < g.h; ++v) {
    const std::uint32_t* all_row =
        ctx.all_count.data() + std::size_t(v + band.v0) * std::size_t(ctx.hg.w) + std::size_t(band.u0);
    for (int u = 0; u < g.w; ++u) {
      const std::size_t c = std::size_t(v) * std::size_t(g.w) + std::size_t(u);
      const float n = float(band.img.counts[c]);
      bool planar = n > 0 && n >= ctx.p.planar_fraction * float(all_row[u]);
      if (planar && n >= 3) {
        const float mean = zs[c] / n;
        planar = zq[c] / n - mean * mean <= max_var;
      }
      mask.data[c] = planar ? 255 : 0;
      if (planar) box = {std::min(box[0], u), std::min(box[1], v), std::max(box[2], u), std::max(box[3], v)};
    }
  }
  return mask;
}

/// The wider closing (close_r_max > close_r: an organized view) where the rows lie further apart
/// than close_r bridges, s > cell (2 close_r + 1): beyond the floor distance
/// sqrt(cell (2 close_r + 1) dh / delta - dh^2). It runs on the box around the band's planar cells
/// beyond that distance (grown by its reach), not on the band's whole image. There a cell's state
/// is the wider closing's of the planar cells that are not tall: it replaces the plain closing's in
/// `closed`, so a far wall's tall cells drop out of the region image (a wall's noisy line is no
/// plane's rows, docs/EXTRACTION.md).
void closeFarRows(const Context& ctx, const HistogramPeak& pk, const Band& band, const cv::Mat& mask_roi,
                  cv::Mat& closed) {
  const RegionKernels& kr = ctx.kernels;
  const Cloud& cloud = ctx.cloud;
  const Grid& g = band.g;
  const float dh = cloud.origin.z() - pk.z_max;
  if (kr.close_r_max <= kr.close_r || !(dh > kMinSensorRise)) return;
  const float near2 = g.cell * float(2 * kr.close_r + 1) * dh / kr.row_step - dh * dh;
  auto isTall = [&](const Eigen::Vector2f& xy) {
    return !ctx.tall.empty() && ctx.tall[std::size_t(ctx.wg.cellOf(Eigen::Vector3f(xy.x(), xy.y(), 0.0f)))];
  };
  // The planar cells that are not tall, and the box around those beyond the near distance.
  std::vector<cv::Point> on, flat;
  cv::findNonZero(mask_roi, on);
  flat.reserve(on.size());
  cv::Rect box;  // in roi coordinates; empty: no far cell
  for (const cv::Point& q : on) {
    const Eigen::Vector2f xy = g.centre(q.x + band.roi.x, q.y + band.roi.y);
    if (isTall(xy)) continue;
    flat.push_back(q);
    if ((xy - cloud.origin.head<2>()).squaredNorm() > near2)
      box = box.empty() ? cv::Rect(q.x, q.y, 1, 1) : (box | cv::Rect(q.x, q.y, 1, 1));
  }
  if (box.empty()) return;
  const int grow = kr.close_r_max + 1;
  cv::Rect sub(box.x - grow, box.y - grow, box.width + 2 * grow, box.height + 2 * grow);
  sub &= cv::Rect(0, 0, band.roi.width, band.roi.height);
  // Each cell's radius from the rows' spacing at its floor distance: a gap of s between rows leaves
  // s / cell - 1 empty cells, which a closing of radius half that fills.
  cv::Mat radius(sub.height, sub.width, CV_8U);
  int r_hi = kr.close_r;
  for (int v = 0; v < sub.height; ++v)
    for (int u = 0; u < sub.width; ++u) {
      const Eigen::Vector2f xy = g.centre(u + sub.x + band.roi.x, v + sub.y + band.roi.y);
      const float s = kr.row_step * ((xy - cloud.origin.head<2>()).squaredNorm() + dh * dh) / dh;
      const int rad = std::clamp(int(std::ceil(0.5f * (s / g.cell - 1.0f))), kr.close_r, kr.close_r_max);
      radius.at<std::uint8_t>(v, u) = std::uint8_t(rad);
      r_hi = std::max(r_hi, rad);
    }
  // The near cells in the box too: the rows join them.
  cv::Mat sparse(sub.height, sub.width, CV_8U, cv::Scalar(0)), wider;
  for (const cv::Point& q : flat)
    if (sub.contains(q)) sparse.at<std::uint8_t>(q.y - sub.y, q.x - sub.x) = 255;
  cv::Mat closed_sub = closed(cv::Rect(sub.x, sub.y, sub.width, sub.height));
  for (int rad = kr.close_r + 1; rad <= r_hi; ++rad) {
    cv::morphologyEx(sparse, wider, cv::MORPH_CLOSE, closeKernel(rad));
    for (int v = 0; v < sub.height; ++v)
      for (int u = 0; u < sub.width; ++u)
        if (radius.at<std::uint8_t>(v, u) == rad) closed_sub.at<std::uint8_t>(v, u) = wider.at<std::uint8_t>(v, u);
  }
}

/// The regions of the planar cells (band.cell_label, max_label, roi). The image work runs on the
/// planar cells' bounding box only (the band's points span the room: the walls' points are at every
/// height), with a margin wider than what the closing, opening and dilation reach, so the result is
/// the same as on the whole image.
void labelRegions(const Context& ctx, const HistogramPeak& pk, const cv::Mat& mask, const std::array<int, 4>& box,
                  Band& band) {
  const RegionKernels& kr = ctx.kernels;
  const Grid& g = band.g;
  band.cell_label.assign(band.img.counts.size(), 0);
  band.max_label = 0;
  band.roi = cv::Rect();
  if (box[2] < 0) return;
  const int reach = 2 * kr.close_r_max + 2 * kr.open_r + 4;
  band.roi = cv::Rect(std::max(0, box[0] - reach), std::max(0, box[1] - reach), 0, 0);
  band.roi.width = std::min(g.w - 1, box[2] + reach) - band.roi.x + 1;
  band.roi.height = std::min(g.h - 1, box[3] + reach) - band.roi.y + 1;
  // Opening removes what is thinner than min_plane_width; each core region then takes back the mask
  // cells within the opening's radius (its corners), but not a sliver beyond that. Closing first: a
  // surface seen at a grazing angle is sampled in rows a few cm apart, which leaves empty rows of
  // cells between them.
  cv::Mat closed;
  cv::morphologyEx(mask(band.roi).clone(), closed, cv::MORPH_CLOSE, kr.close_kernel);
  closeFarRows(ctx, pk, band, mask(band.roi), closed);
  cv::Mat core;
  cv::morphologyEx(closed, core, cv::MORPH_OPEN, kr.disk);
  // Core regions, then each takes back the mask cells within the opening's radius: a dilation of
  // the label image (where two regions meet, the larger label wins the few cells between).
  cv::Mat lab32, lab16, grown;
  const int ncore = cv::connectedComponents(core, lab32, 8, CV_32S);
  lab32.convertTo(lab16, CV_16U);
  cv::dilate(lab16, grown, kr.disk);
  band.max_label = ncore > 0 ? ncore - 1 : 0;
  for (int v = 0; v < band.roi.height; ++v)
    for (int u = 0; u < band.roi.width; ++u)
      if (closed.at<std::uint8_t>(v, u))
        band.cell_label[std::size_t(v + band.roi.y) * std::size_t(g.w) + std::size_t(u + band.roi.x)] =
            grown.at<std::uint16_t>(v, u);
}

/// A component per region of at least min_plane_area, its points (buf.in_plane, plane_sums);
/// returns the component of each label (-1: none).
std::vector<int> regionComponents(Context& ctx, const Band& band) {
  ExtractionResult& r = ctx.r;
  const Grid& g = band.g;
  const cv::Rect& roi = band.roi;
  std::vector<int> label_cells(std::size_t(band.max_label) + 1, 0);
  for (int v = roi.y; v < roi.y + roi.height; ++v)
    for (int u = roi.x; u < roi.x + roi.width; ++u)
      ++label_cells[std::size_t(band.cell_label[std::size_t(v) * std::size_t(g.w) + std::size_t(u)])];
  std::vector<int> comp_of_label(std::size_t(band.max_label) + 1, -1);
  for (int l = 1; l <= band.max_label; ++l) {
    if (float(label_cells[std::size_t(l)]) * g.cell * g.cell < ctx.p.min_plane_area) continue;
    Component comp;
    comp.type = ComponentType::Horizontal;
    comp.peak = int(band.pi);
    comp_of_label[std::size_t(l)] = int(r.components.size());
    r.components.push_back(std::move(comp));
  }
  ctx.plane_sums.resize(r.components.size());
  for (std::size_t k = 0; k < band.idx.size(); ++k) {
    const int c = r.peak_point_cells[band.cell_base + k];
    const int ci = comp_of_label[std::size_t(band.cell_label[std::size_t(c)])];
    if (ci < 0) continue;
    r.components[std::size_t(ci)].indices.push_back(band.idx[k]);
    ctx.buf.in_plane[std::size_t(band.idx[k])] = 1;
    PlaneSums& ps = ctx.plane_sums[std::size_t(ci)];
    const double z = double(ctx.buf.bin_cz[band.pos(k)].z);
    ps.z += z;
    ps.zz += z * z;
    ps.footprint.extend(ctx.cloud.points[std::size_t(band.idx[k])].head<2>());
  }
  return comp_of_label;
}

/// The region map and one contour per kept region (on the region's bounding box only).
void regionContours(const Band& band, const std::vector<int>& comp_of_label, ProjectionImage& img) {
  const Grid& g = band.g;
  const cv::Rect& roi = band.roi;
  std::vector<std::array<int, 4>> bbox(std::size_t(band.max_label) + 1, {g.w, g.h, -1, -1});
  for (int v = roi.y; v < roi.y + roi.height; ++v)
    for (int u = roi.x; u < roi.x + roi.width; ++u) {
      const std::size_t c = std::size_t(v) * std::size_t(g.w) + std::size_t(u);
      const int l = band.cell_label[c];
      if (l == 0 || comp_of_label[std::size_t(l)] < 0) continue;
      img.regions[c] = comp_of_label[std::size_t(l)];
      auto& b = bbox[std::size_t(l)];
      b = {std::min(b[0], u), std::min(b[1], v), std::max(b[2], u), std::max(b[3], v)};
    }
  for (int l = 1; l <= band.max_label; ++l) {
    if (comp_of_label[std::size_t(l)] < 0) continue;
    const auto& b = bbox[std::size_t(l)];
    cv::Mat m(b[3] - b[1] + 3, b[2] - b[0] + 3, CV_8U, cv::Scalar(0));
    for (int v = b[1]; v <= b[3]; ++v)
      for (int u = b[0]; u <= b[2]; ++u)
        if (band.cell_label[std::size_t(v) * std::size_t(g.w) + std::size_t(u)] == l)
          m.at<std::uint8_t>(v - b[1] + 1, u - b[0] + 1) = 255;
    Grid sub = g;
    sub.origin = g.origin + Eigen::Vector2f(float(b[0] - 1) * g.cell, float(b[1] - 1) * g.cell);
    img.contours.push_back(contourOf(m, sub));
  }
}

/// Round 2's residual histogram (r.residual_histogram): peak_histogram without the points of round
/// 1's planes. Each band bin loses the points that are in a plane (a plane point in a tall cell was
/// never counted: the count stops at 0); `taken` gets round 1's bands.
void residualHistogram(Context& ctx, std::size_t round1_peaks, std::vector<char>& taken) {
  ExtractionResult& r = ctx.r;
  r.residual_histogram = r.peak_histogram;
  taken.assign(std::size_t(ctx.nbins), 0);
  for (std::size_t pi = 0; pi < round1_peaks; ++pi) {
    const HistogramPeak& pk = r.peaks[pi];
    if (!pk.kept) continue;
    for (int b = pk.bin_lo; b <= pk.bin_hi; ++b) {
      taken[std::size_t(b)] = 1;
      std::uint32_t planar = 0;
      for (int k = ctx.start[std::size_t(b)]; k < ctx.start[std::size_t(b) + 1]; ++k)
        planar += ctx.buf.in_plane[std::size_t(ctx.buf.by_bin[std::size_t(k)])];
      auto& n = r.residual_histogram[std::size_t(b)];
      n = n > planar ? n - planar : 0;
    }
  }
}

/// A later round's plane at a round-1 plane's height (within kSameHeight) that touches its cells
/// holds that plane's own points which round 1's band left out (the noise, growing with the range,
/// spreads them into the next bin): it joins that plane. Components [from, end) are the later
/// rounds'.
void mergeSameHeight(Context& ctx, std::size_t from) {
  constexpr float kSameHeight = 0.015f;
  ExtractionResult& r = ctx.r;
  std::vector<PlaneSums>& sums = ctx.plane_sums;
  const float grow = float(kFootprintGrow) * ctx.hg.cell;
  for (std::size_t ci = from; ci < r.components.size() && !ctx.plane_cells.empty(); ++ci) {
    Component& c = r.components[ci];
    if (c.indices.empty()) continue;
    const double zi = sums[ci].z / double(c.indices.size());
    bool touches = false;
    for (int i : c.indices) {
      int packed;
      ctx.hg.cellOf(ctx.cloud.points[std::size_t(i)], packed);
      if (ctx.plane_cells.at<unsigned char>(packed >> 16, packed & 0xFFFF)) {
        touches = true;
        break;
      }
    }
    if (!touches) continue;
    Eigen::AlignedBox2f box = sums[ci].footprint;
    box.min().array() -= grow;
    box.max().array() += grow;
    for (std::size_t cj = 0; cj < from; ++cj) {
      Component& o = r.components[cj];
      if (o.indices.empty() || o.type != ComponentType::Horizontal) continue;
      if (std::abs(sums[cj].z / double(o.indices.size()) - zi) >= double(kSameHeight) ||
          !box.intersects(sums[cj].footprint))
        continue;
      o.indices.insert(o.indices.end(), c.indices.begin(), c.indices.end());
      sums[cj].z += sums[ci].z;
      sums[cj].zz += sums[ci].zz;
      sums[cj].footprint.extend(sums[ci].footprint);
      c.indices.clear();
      break;
    }
  }
}

/// A later round's band may hold a bin an earlier round examined (round 2's maximum in a taken bin,
/// beside the planes found there), and its regions then hold points of the planes found before: a
/// point found again stays with the first component that holds it (the plane it joined, with
/// mergeSameHeight), and a component left with fewer than min_component_points is none. Components
/// [from, end) are the later rounds'; their sums and footprints are made again from what they keep.
void dropPointsFoundTwice(Context& ctx, std::size_t from) {
  ExtractionResult& r = ctx.r;
  std::vector<char> seen(ctx.cloud.size(), 0);
  for (std::size_t ci = 0; ci < r.components.size(); ++ci) {
    Component& c = r.components[ci];
    if (c.type != ComponentType::Horizontal) continue;
    std::size_t out = 0;
    for (int i : c.indices)
      if (!seen[std::size_t(i)]) seen[std::size_t(i)] = 1, c.indices[out++] = i;
    if (out == c.indices.size()) continue;
    c.indices.resize(out);
    PlaneSums& ps = ctx.plane_sums[ci];
    ps = PlaneSums();
    for (int i : c.indices) {
      const Eigen::Vector3f& q = ctx.cloud.points[std::size_t(i)];
      ps.z += double(q.z());
      ps.zz += double(q.z()) * double(q.z());
      ps.footprint.extend(q.head<2>());
    }
  }
  for (std::size_t ci = from; ci < r.components.size(); ++ci) {
    Component& c = r.components[ci];
    if (c.indices.empty() || c.indices.size() >= std::size_t(ctx.p.min_component_points)) continue;
    for (int i : c.indices) ctx.buf.in_plane[std::size_t(i)] = 0;  // held by no other: `seen` kept it here
    c.indices.clear();
  }
}

}  // namespace

void planesAt(Context& ctx, std::size_t pi, const cv::Rect* window) {
  ExtractionResult& r = ctx.r;
  const HistogramPeak& pk = r.peaks[pi];
  if (!pk.kept) return;
  reportProgress(ctx.progress, 0.1 + 0.4 * double(pi) / double(r.peaks.size()), "horizontal planes");
  Band band;
  band.pi = pi;
  cropBand(ctx, pk, window, band);
  std::array<int, 4> box;
  const cv::Mat mask = planarMask(ctx, pk, band, box);
  labelRegions(ctx, pk, mask, box, band);
  const std::vector<int> comp_of_label = regionComponents(ctx, band);
  regionContours(band, comp_of_label, band.img);
  r.peak_point_indices.push_back(std::move(band.idx));
  r.peak_images.push_back(std::move(band.img));
}

void dropWeak(Context& ctx, std::size_t from) {
  ExtractionResult& r = ctx.r;
  for (std::size_t ci = from; ci < r.components.size(); ++ci) {
    Component& c = r.components[ci];
    const double n = double(std::max<std::size_t>(1, c.indices.size()));
    const double a = ctx.plane_sums[ci].z, b = ctx.plane_sums[ci].zz;
    const double z_std = std::sqrt(std::max(0.0, b / n - (a / n) * (a / n)));
    if (c.indices.size() < std::size_t(ctx.p.min_component_points) || z_std > double(ctx.p.max_plane_std)) {
      for (int i : c.indices) ctx.buf.in_plane[std::size_t(i)] = 0;
      c.indices.clear();
    }
  }
}

void reserveCells(Context& ctx, std::size_t from) {
  const ExtractionResult& r = ctx.r;
  std::size_t n = r.peak_point_cells.size();
  for (std::size_t pi = from; pi < r.peaks.size(); ++pi)
    if (r.peaks[pi].kept)
      n += std::size_t(ctx.start[std::size_t(r.peaks[pi].bin_hi) + 1] - ctx.start[std::size_t(r.peaks[pi].bin_lo)]);
  ctx.r.peak_point_cells.reserve(n);
}

void horizontalPlanes(Context& ctx) {
  ExtractionResult& r = ctx.r;
  const ExtractionParams& p = ctx.p;
  ctx.buf.in_plane.assign(ctx.cloud.size(), 0);
  ctx.kernels = regionKernels(ctx.cloud, p);
  r.row_angle_step = ctx.kernels.row_step;
  const std::size_t round1_peaks = r.peaks.size();
  reserveCells(ctx, 0);
  for (std::size_t pi = 0; pi < round1_peaks; ++pi) planesAt(ctx, pi);
  dropWeak(ctx, 0);
  // Round 2 (a decision of ours, docs/EXTRACTION.md): eq. 4.1's tolerance is a share of the highest
  // count, so one large plane (a dining table's top) hides the peak of a chair's seat beside it. The
  // residual histogram, without the points of the planes found, is simplified and searched again
  // with its own highest count; the bands round 1 examined are not examined again.
  if (!p.residual_peaks || r.peak_histogram.empty()) return;
  const auto t2 = Clock::now();
  std::vector<char> taken;
  residualHistogram(ctx, round1_peaks, taken);
  ctx.round2 = true;
  findPeaks(ctx, r.residual_histogram, r.residual_polyline, &taken);
  const std::size_t from = r.components.size();
  reserveCells(ctx, round1_peaks);
  for (std::size_t pi = round1_peaks; pi < r.peaks.size(); ++pi) planesAt(ctx, pi);
  dropWeak(ctx, from);
  // Round 3, only in a view of a room (an organized cloud): a model's merged cloud holds one piece,
  // and there round 3 finds a headboard's top rows and a sofa's back cushion as planes of their own,
  // which one view of the piece in a room does not show.
  if (p.local_tile > 0 && ctx.hg.w > 0 && ctx.cloud.organized()) localTilePlanes(ctx, taken);
  mergeSameHeight(ctx, from);
  dropPointsFoundTwice(ctx, from);
  r.timings.residual_ms = msSince(t2);
}

}  // namespace fg::extract
