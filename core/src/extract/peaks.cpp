// Steps 1-3 of the extraction (§4.1, §4.1.1-4.1.2, §4.3.1): floor removal, the height histogram,
// the points sorted by height bin, and the histogram's peaks.
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "extract/stages.h"
#include "furnigraph/components.h"

namespace fg::extract {

void heightHistogram(Context& ctx) {
  const ExtractionParams& p = ctx.p;
  const Cloud& cloud = ctx.cloud;
  ExtractionResult& r = ctx.r;
  const int nbins = ctx.nbins;
  r.histogram.assign(std::size_t(nbins), 0);
  Scratch<int>&above = ctx.buf.above, &bin_of = ctx.buf.bin_of;
  above.resize(cloud.size());
  bin_of.resize(cloud.size());
  std::size_t n_above = 0, n_finite = 0, n_floor = 0;
  Eigen::Vector2f lo(1e30f, 1e30f), hi(-1e30f, -1e30f);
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
    const int b = std::min(nbins - 1, int((q.z() - p.floor_threshold) * ctx.inv_bin));
    above[n_above] = int(i);
    bin_of[n_above++] = b;
    ++r.histogram[std::size_t(b)];
    lo = lo.cwiseMin(q.head<2>());
    hi = hi.cwiseMax(q.head<2>());
  }
  ctx.above_lo = lo, ctx.above_hi = hi;
  r.finite_points = n_finite;
  r.floor_points = n_floor;
  above.resize(n_above);
  bin_of.resize(n_above);
  r.above_points = above.size();
}

namespace {

/// Moves point k of buf.above into its place of the counting sort by bin (`fill`: each bin's next
/// position), with its packed cell of hg and its height.
inline void sortIn(Buffers& buf, std::vector<int>& fill, std::size_t k, const Eigen::Vector3f& q, int packed) {
  const std::size_t at = std::size_t(fill[std::size_t(buf.bin_of[k])]++);
  buf.by_bin[at] = buf.above[k];
  buf.bin_cz[at] = {packed, q.z()};
}

/// The wall grid's tall cells: those whose points' heights spread by more than wall_cell_std
/// (vertical structure). The same pass counts every point's cell of hg and sorts it in.
void tallCells(Context& ctx, std::vector<int>& fill) {
  const ExtractionParams& p = ctx.p;
  Buffers& buf = ctx.buf;
  ctx.wg = gridOver(ctx.above_lo, ctx.above_hi, p.wall_cell);
  struct Sums {
    float n = 0, z = 0, zz = 0;
  };
  std::vector<Sums> sums(std::size_t(ctx.wg.w) * std::size_t(ctx.wg.h));
  buf.wall_cell.resize(buf.above.size());
  for (std::size_t k = 0; k < buf.above.size(); ++k) {
    const Eigen::Vector3f& q = ctx.cloud.points[std::size_t(buf.above[k])];
    const int c = ctx.wg.cellOf(q);
    buf.wall_cell[k] = c;
    Sums& m = sums[std::size_t(c)];
    m.n += 1.0f;
    m.z += q.z();
    m.zz += q.z() * q.z();
    int packed;
    ++ctx.all_count[std::size_t(ctx.hg.cellOf(q, packed))];
    sortIn(buf, fill, k, q, packed);
  }
  const float max_var = p.wall_cell_std * p.wall_cell_std;
  ctx.tall.assign(sums.size(), 0);
  for (std::size_t c = 0; c < sums.size(); ++c)
    if (sums[c].n > 1) {
      const float m = sums[c].z / sums[c].n;
      ctx.tall[c] = sums[c].zz / sums[c].n - m * m > max_var;
    }
  for (std::size_t k = 0; k < buf.above.size(); ++k)
    if (ctx.tall[std::size_t(buf.wall_cell[k])]) --ctx.r.peak_histogram[std::size_t(buf.bin_of[k])];
}

}  // namespace

void sortByBin(Context& ctx) {
  ExtractionResult& r = ctx.r;
  Buffers& buf = ctx.buf;
  // The peaks are found on the histogram of the points outside tall vertical structure: a wall's
  // points spread over every height and bury a small plane's peak (a far chair's seat holds a few
  // hundred points; a wall adds thousands to every bin). A cell of `wall_cell` whose points'
  // heights spread by more than `wall_cell_std` is such structure (docs/EXTRACTION.md).
  r.peak_histogram = r.histogram;
  // The same pass fills the horizontal stage's grid (step 4): one grid for all peaks, and the
  // number of points of every height in each cell.
  ctx.hg = buf.above.empty() ? Grid{} : gridOver(ctx.above_lo, ctx.above_hi, ctx.p.cell_size);
  ctx.all_count.assign(std::size_t(ctx.hg.w) * std::size_t(ctx.hg.h), 0);
  // The same pass sorts the points by bin (a counting sort: the points of bin b are
  // by_bin[start[b] .. start[b+1])), with their cells and heights alongside: the horizontal stage
  // reads a peak's band as contiguous runs.
  ctx.start.assign(std::size_t(ctx.nbins) + 1, 0);
  for (int b = 0; b < ctx.nbins; ++b)
    ctx.start[std::size_t(b) + 1] = ctx.start[std::size_t(b)] + int(r.histogram[std::size_t(b)]);
  buf.by_bin.resize(buf.above.size());
  buf.bin_cz.resize(buf.above.size());
  std::vector<int> fill(ctx.start.begin(), ctx.start.end() - 1);
  ctx.tall.clear();
  if (ctx.p.wall_cell_std > 0 && !buf.above.empty()) {
    tallCells(ctx, fill);
  } else {
    for (std::size_t k = 0; k < buf.above.size(); ++k) {
      const Eigen::Vector3f& q = ctx.cloud.points[std::size_t(buf.above[k])];
      int packed;
      ++ctx.all_count[std::size_t(ctx.hg.cellOf(q, packed))];
      sortIn(buf, fill, k, q, packed);
    }
  }
}

namespace {

/// A round-2 peak's maximum is at least this many times the median count between its vertices.
constexpr float kResidualProminence = 1.5f;
/// A round-2 maximum this many bins or fewer from a band round 1 examined is that band's shoulder.
constexpr int kShoulderBins = 2;

/// Is a round-2 maximum beside a taken band another surface at nearly that height (a far centre
/// table 3 cm below a near one)? Its bins' points that are in no plane must mostly lie outside
/// round 1's planes, and be a peak's worth; a plane's shoulder (its rim, its spread) lies on it.
bool besidePlanes(Context& ctx, const HistogramPeak& pk, const cv::Rect* tile) {
  if (!ctx.round2) return false;
  const Buffers& buf = ctx.buf;
  cv::Mat& plane_cells = ctx.plane_cells;
  if (plane_cells.empty()) {  // made when round 2 first needs it
    plane_cells = cv::Mat::zeros(ctx.hg.h, ctx.hg.w, CV_8U);
    for (std::size_t k = 0; k < buf.by_bin.size(); ++k)
      if (buf.in_plane[std::size_t(buf.by_bin[k])])
        plane_cells.at<unsigned char>(buf.bin_cz[k].cell >> 16, buf.bin_cz[k].cell & 0xFFFF) = 1;
    cv::dilate(plane_cells, plane_cells,
               cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * kFootprintGrow + 1, 2 * kFootprintGrow + 1)));
  }
  std::size_t outside = 0, all = 0;
  for (int b = std::max(0, pk.bin_max - 1); b <= std::min(ctx.nbins - 1, pk.bin_max + 1); ++b)
    for (int k = ctx.start[std::size_t(b)]; k < ctx.start[std::size_t(b) + 1]; ++k) {
      if (buf.in_plane[std::size_t(buf.by_bin[std::size_t(k)])]) continue;
      const int cell = buf.bin_cz[std::size_t(k)].cell;
      if (tile && !tile->contains(cv::Point(cell & 0xFFFF, cell >> 16))) continue;
      ++all;
      outside += plane_cells.at<unsigned char>(cell >> 16, cell & 0xFFFF) == 0;
    }
  return outside >= std::size_t(ctx.p.min_peak_points) && 2 * outside >= all;
}

/// A small peak on a high background (a chest's top among walls' points) sits between vertices far
/// apart: its band would span half a metre, and the plane test would see the walls' heights in it.
/// A band wider than max_band keeps the bins around the maximum that stand above half-way between
/// the band's lower end and the maximum (docs/EXTRACTION.md).
void narrowBand(const ExtractionParams& p, const std::vector<std::uint32_t>& hist, HistogramPeak& pk) {
  if (float(pk.bin_hi - pk.bin_lo + 1) * p.bin_size <= p.max_band) return;
  const float base = float(std::min(hist[std::size_t(pk.bin_lo)], hist[std::size_t(pk.bin_hi)]));
  const float half = 0.5f * (base + float(hist[std::size_t(pk.bin_max)]));
  int lo = pk.bin_max, hi = pk.bin_max;
  while (lo > pk.bin_lo && float(hist[std::size_t(lo - 1)]) >= half) --lo;
  while (hi < pk.bin_hi && float(hist[std::size_t(hi + 1)]) >= half) ++hi;
  pk.bin_lo = lo, pk.bin_hi = hi;
}

/// Rounds 2 and 3: is `pk` (between the polyline's vertices v0 and v1) a peak of its own, not
/// what an examined band left? Narrows it to the bins around its maximum up to a taken one.
bool residualPeak(Context& ctx, const std::vector<std::uint32_t>& hist, const std::vector<char>& taken, int v0, int v1,
                  const cv::Rect* tile, HistogramPeak& pk) {
  // Not an examined band's shoulders: the bins beside a plane's band hold its edges and its spread
  // (a table top's rim), not another plane.
  bool near = false;
  for (int b = std::max(0, pk.bin_max - kShoulderBins); b <= std::min(ctx.nbins - 1, pk.bin_max + kShoulderBins); ++b)
    near = near || taken[std::size_t(b)];
  if (near && !besidePlanes(ctx, pk, tile)) return false;
  // On the residual, whatever structure is left (a headboard's or a leg's points, spread over their
  // height) makes plateaus whose corners are vertices; a peak must stand out of the bins between
  // its neighbouring vertices (their median).
  std::vector<std::uint32_t> span(hist.begin() + v0, hist.begin() + v1 + 1);
  std::nth_element(span.begin(), span.begin() + std::ptrdiff_t(span.size() / 2), span.end());
  if (float(hist[std::size_t(pk.bin_max)]) < kResidualProminence * float(span[span.size() / 2])) return false;
  int lo = pk.bin_max, hi = pk.bin_max;
  while (lo > pk.bin_lo && !taken[std::size_t(lo - 1)]) --lo;
  while (hi < pk.bin_hi && !taken[std::size_t(hi + 1)]) ++hi;
  pk.bin_lo = lo, pk.bin_hi = hi;
  return true;
}

}  // namespace

void findPeaks(Context& ctx, const std::vector<std::uint32_t>& hist, std::vector<Eigen::Vector2f>& polyline,
               const std::vector<char>* taken, const cv::Rect* tile) {
  const ExtractionParams& p = ctx.p;
  const int nbins = ctx.nbins;
  const std::uint32_t top = hist.empty() ? 0 : *std::max_element(hist.begin(), hist.end());
  if (top == 0) return;
  std::vector<Eigen::Vector2f> norm(static_cast<std::size_t>(nbins));
  for (int b = 0; b < nbins; ++b)
    norm[std::size_t(b)] = Eigen::Vector2f((float(b) + 0.5f) / float(nbins), float(hist[std::size_t(b)]) / float(top));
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
    narrowBand(p, hist, pk);
    if (tile && (*taken)[std::size_t(pk.bin_max)]) continue;  // round 3: a band examined (by an earlier tile too)
    // Round 2 on: what an earlier round examined is not examined again.
    const int v0 = j > 0 ? keep[j - 1] : keep[j], v1 = j + 1 < keep.size() ? keep[j + 1] : keep[j];
    if (taken && !residualPeak(ctx, hist, *taken, v0, v1, tile, pk)) continue;
    pk.round = tile ? 3 : taken ? 2 : 1;
    for (int b = pk.bin_lo; b <= pk.bin_hi; ++b) pk.points += hist[std::size_t(b)];
    pk.z_lo = p.floor_threshold + float(pk.bin_lo) * p.bin_size;
    pk.z_hi = p.floor_threshold + float(pk.bin_hi + 1) * p.bin_size;
    pk.z_max = p.floor_threshold + (float(pk.bin_max) + 0.5f) * p.bin_size;
    pk.kept = pk.points >= std::size_t(p.min_peak_points);
    ctx.r.peaks.push_back(pk);
  }
}

}  // namespace fg::extract
