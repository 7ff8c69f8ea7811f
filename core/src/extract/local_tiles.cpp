// Round 3 of the horizontal stage (a decision of ours, docs/EXTRACTION.md "Round 3"): the residual
// of the whole room still buries a small plane under other furniture's points at its height (a
// chair's seat far away on a couch's back that adds to every bin; a sofa's seat beside a bed's
// side). Each floor tile of local_tile (overlapping its neighbours by half) gets the residual of
// its own points, searched as round 2's; a band found is examined in the tile's window, the tile
// grown by local_tile each side (3 local_tile wide), and taken there: a later tile whose window
// meets it does not find it again.
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "extract/stages.h"

namespace fg::extract {
namespace {

/// A tile's window: the tile grown by this many squares (half tiles) each side.
constexpr int kWindowSquares = 2;

/// Per cell of hg: beside a tall cell of the wall grid (empty: no tall cells). At the edge of a far
/// wall's noisy line a cell gets the points of a few image rows, each at one height, and their peaks
/// made strips along the wall. (The wall grid's test, on the horizontal grid's cells: a lookup per
/// point.)
std::vector<char> nearTallCells(const Context& ctx) {
  std::vector<char> near_tall;
  if (ctx.tall.empty()) return near_tall;
  const Grid &wg = ctx.wg, &hg = ctx.hg;
  std::vector<char> grown(ctx.tall.size(), 0);
  for (int v = 0; v < wg.h; ++v)
    for (int u = 0; u < wg.w; ++u) {
      if (!ctx.tall[std::size_t(v) * std::size_t(wg.w) + std::size_t(u)]) continue;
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
  return near_tall;
}

/// The residual histogram of each square of stride cells (tw x th squares, nbins each): only the
/// points round 2's residual counts (in no plane, in no tall cell), nor those beside a tall cell.
std::vector<std::uint32_t> squareHistograms(const Context& ctx, int stride, int tw, int th) {
  const std::vector<char> near_tall = nearTallCells(ctx);
  const Buffers& buf = ctx.buf;
  const int nbins = ctx.nbins;
  std::vector<std::uint32_t> square(std::size_t(tw) * std::size_t(th) * std::size_t(nbins), 0);
  for (int b = 0; b < nbins; ++b)
    for (int k = ctx.start[std::size_t(b)]; k < ctx.start[std::size_t(b) + 1]; ++k) {
      if (buf.in_plane[std::size_t(buf.by_bin[std::size_t(k)])]) continue;
      const int cell = buf.bin_cz[std::size_t(k)].cell, u = cell & 0xFFFF, v = cell >> 16;
      if (!near_tall.empty() && near_tall[std::size_t(v) * std::size_t(ctx.hg.w) + std::size_t(u)]) continue;
      ++square[(std::size_t(v / stride) * std::size_t(tw) + std::size_t(u / stride)) * std::size_t(nbins) +
               std::size_t(b)];
    }
  return square;
}

/// The kept peaks of every tile's residual (appended to r.peaks from `from2` on), each with the
/// window it is examined in. Tile (i, j) spans the squares [i, i + 2) x [j, j + 2): each square's
/// residual is counted once and a tile's is the sum of its four.
std::vector<cv::Rect> tilePeaks(Context& ctx, std::vector<char>& taken, std::size_t from2) {
  ExtractionResult& r = ctx.r;
  const Grid& hg = ctx.hg;
  const int nbins = ctx.nbins;
  const int stride = std::max(1, int(std::round(0.5f * ctx.p.local_tile / hg.cell)));
  const int tw = (hg.w + stride - 1) / stride, th = (hg.h + stride - 1) / stride;
  const std::vector<std::uint32_t> square = squareHistograms(ctx, stride, tw, th);
  std::vector<std::uint32_t> hist(static_cast<std::size_t>(nbins));
  std::vector<Eigen::Vector2f> unused;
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
      if (total < std::uint64_t(ctx.p.min_peak_points)) continue;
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
      findPeaks(ctx, hist, unused, &taken, &tile);
      // Only the kept ones stay (a tile's small bumps would fill the list).
      std::size_t out = before;
      for (std::size_t q = before; q < r.peaks.size(); ++q)
        if (r.peaks[q].kept) {
          r.peaks[out++] = r.peaks[q];
          windows.push_back(window);
        }
      r.peaks.resize(out);
    }
  return windows;
}

/// A tile's small peak makes small planes as easily as the one it was looking for (a bed frame's
/// rail under the mattress): round 3's planes (components from `from3` on) need local_min_area.
void dropSmallLocalPlanes(Context& ctx, std::size_t from3) {
  ExtractionResult& r = ctx.r;
  for (std::size_t ci = from3; ci < r.components.size(); ++ci) {
    Component& c = r.components[ci];
    if (c.indices.empty()) continue;
    std::vector<int> cells;
    cells.reserve(c.indices.size());
    for (int i : c.indices) cells.push_back(ctx.hg.cellOf(ctx.cloud.points[std::size_t(i)]));
    std::sort(cells.begin(), cells.end());
    const float area = float(std::unique(cells.begin(), cells.end()) - cells.begin()) * ctx.hg.cell * ctx.hg.cell;
    if (area < ctx.p.local_min_area) {
      for (int i : c.indices) ctx.buf.in_plane[std::size_t(i)] = 0;
      c.indices.clear();
    }
  }
}

}  // namespace

void localTilePlanes(Context& ctx, std::vector<char>& taken) {
  ExtractionResult& r = ctx.r;
  const std::size_t from2 = r.peaks.size();
  for (std::size_t pi = 0; pi < from2; ++pi)
    if (r.peaks[pi].kept && r.peaks[pi].round == 2)
      for (int b = r.peaks[pi].bin_lo; b <= r.peaks[pi].bin_hi; ++b) taken[std::size_t(b)] = 1;
  const std::vector<cv::Rect> windows = tilePeaks(ctx, taken, from2);
  if (r.peaks.size() == from2) return;
  const std::size_t from3 = r.components.size();
  reserveCells(ctx, from2);
  for (std::size_t pi = from2; pi < r.peaks.size(); ++pi) planesAt(ctx, pi, &windows[pi - from2]);
  dropWeak(ctx, from3);
  dropSmallLocalPlanes(ctx, from3);
}

}  // namespace fg::extract
