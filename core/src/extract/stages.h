// The stages of the height-histogram extraction (thesis chapter 4, §5.1, §5.3.2; METHOD.md
// "Geometric components" steps 1-7), each a function over one Context that holds the inputs, the
// result being filled and the buffers the stages share. extractComponents (core/src/components.cpp)
// runs them in order:
//   heightHistogram  steps 1-2: floor removal, the height histogram           (peaks.cpp)
//   sortByBin        the points sorted by bin, the peaks' grid, tall cells     (peaks.cpp)
//   findPeaks        step 3: the histogram's peaks, rounds 1-3                 (peaks.cpp)
//   horizontalPlanes step 4: regions of each peak's floor image, rounds 1-3    (horizontal.cpp, local_tiles.cpp)
//   verticalStructure steps 5-6: the other points' floor histogram, lines, splits (vertical.cpp)
//   finishComponents step 7: features, leg or plane, final ids                 (features.cpp)
// Internal to core: the tests call the stages one by one (tests/core/test_extract_stages.cpp).
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "furnigraph/components.h"

namespace fg::extract {

using Clock = std::chrono::steady_clock;
inline double msSince(Clock::time_point t) {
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

/// The grid of cells of `cell` over the xy bounds [lo, hi] (at most 2048 cells a side).
Grid gridOver(const Eigen::Vector2f& lo, const Eigen::Vector2f& hi, float cell);
/// `img` sized to `g`, counts 0 and regions -1.
void fillImage(ProjectionImage& img, const Grid& g);
/// The longest outer contour of `mask`, as world xy of `g`'s cell centres.
std::vector<Eigen::Vector2f> contourOf(const cv::Mat& mask, const Grid& g);
/// Robust extent of values (their 1st and 99th percentile), exact to (max - min) / 512.
std::pair<float, float> robustRange(const std::vector<float>& v);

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

/// A leg's horizontal cross-section (§5.3.2): both extents at most `max_extent`, measured like a
/// minimum-area rectangle. `known`: the points' footprint, when the caller has made it.
bool isLegLike(const std::vector<Eigen::Vector3f>& pts, float max_extent, const FootprintSums* known = nullptr);

/// The angle between the rays of two neighbouring rows of an organized cloud [rad]; 0 for an
/// unorganized cloud (a merged model cloud has no rows).
float rowAngleStep(const Cloud& cloud);

/// A band less than this below the sensor (or above it) is seen edge-on or from below: it shows
/// no top sampled in rows, and the wider closing leaves it alone.
constexpr float kMinSensorRise = 0.05f;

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

/// A point's cell of a grid and its height.
struct CellZ {
  int cell;
  float z;
};

/// Per-point buffers, kept per thread between calls (capacity reused: no page faults on every frame
/// at camera rate); each stage resizes the ones it fills. The vertical stage's two take the storage
/// of two the horizontal stage is done with (swapped in and back by the driver), so that the peak
/// memory of a 4-million-point cloud stays within docs/RELIABILITY.md's budget.
struct Buffers {
  Scratch<int> above;          ///< the cloud index of every point above the floor
  Scratch<int> bin_of;         ///< its height bin (same order as `above`)
  Scratch<int> wall_cell;      ///< its cell of the wall grid (same order as `above`)
  Scratch<int> by_bin;         ///< the cloud indices sorted by bin (a counting sort)
  Scratch<CellZ> bin_cz;       ///< their packed cells of the peaks' grid and heights (same order as `by_bin`)
  std::vector<char> in_plane;  ///< per cloud point: it belongs to an H component
  Scratch<int> rest;           ///< vertical stage: the cloud index of each point above the floor in no H
  Scratch<CellZ> rest_cz;      ///< vertical stage: its cell of the vertical grid and its height
};
/// The calling thread's buffers. Not inlined: a thread_local in a shared library costs a
/// __tls_get_addr call on every access the compiler does not hoist, and a reference bound to it
/// directly is no help.
Buffers& threadBuffers();

/// Per H component, gathered while its points are assigned: the sums of its heights (the spread
/// test) and its footprint (the vertical stage's straddle split).
struct PlaneSums {
  double z = 0, zz = 0;
  Eigen::AlignedBox2f footprint;
};

/// The horizontal stage's morphology, from the parameters and the cloud's rows (made once per
/// extraction by horizontalPlanes).
struct RegionKernels {
  int open_r = 1;         ///< [cells] the opening's radius: regions thinner than min_plane_width go
  cv::Mat disk;           ///< its kernel
  int close_r = 1;        ///< [cells] the closing's radius (close_gap)
  cv::Mat close_kernel;   ///< its kernel
  float row_step = 0.0f;  ///< [rad] the angle between an organized view's rows (0: none)
  int close_r_max = 1;    ///< [cells] the wider closing's largest radius (close_gap_max; close_r: none)
};

/// What the stages share: the inputs, the result being filled and the buffers. Each stage's
/// comment says which members it fills.
struct Context {
  Context(const Cloud& c, const ExtractionParams& params, ExtractionResult& result, Progress* prog, Buffers& b);

  const Cloud& cloud;
  const ExtractionParams& p;  ///< scaled to the cloud's spacing
  ExtractionResult& r;
  Progress* progress;
  Buffers& buf;
  int nbins;      ///< height bins from floor_threshold to max_height
  float inv_bin;  ///< 1 / bin_size

  // heightHistogram:
  Eigen::Vector2f above_lo{1e30f, 1e30f}, above_hi{-1e30f, -1e30f};  ///< xy bounds of the points above the floor
  // sortByBin:
  Grid hg;                               ///< the peaks' grid (cell_size): the horizontal stage's images
  std::vector<std::uint32_t> all_count;  ///< per cell of hg: the points above the floor
  std::vector<int> start;                ///< the points of bin b are buf.by_bin[start[b] .. start[b + 1])
  Grid wg;                               ///< the wall grid (wall_cell)
  std::vector<char> tall;                ///< per cell of wg: vertical structure (empty: wall_cell_std 0)
  // horizontalPlanes:
  std::vector<PlaneSums> plane_sums;  ///< per component
  cv::Mat plane_cells;  ///< round 2 on: cells of hg of round 1's planes, grown by kFootprintGrow (made when needed)
  bool round2 = false;  ///< round 1's planes are known: besidePlanes may look at them
  RegionKernels kernels;

  /// The band's bin of a height.
  std::size_t binOf(float z) const {
    return std::size_t(std::min(nbins - 1, std::max(0, int((z - p.floor_threshold) * inv_bin))));
  }
};

/// Round 2 on: a plane's cells are grown by this many cells (besidePlanes, the same-height merge).
constexpr int kFootprintGrow = 2;

// ---- Steps 1-3 (peaks.cpp)

/// Steps 1-2 (§4.1, §4.3.1): the finite points above floor_threshold and below max_height
/// (buf.above, buf.bin_of, above_lo/hi) and r.histogram, r.finite_points, floor_points, above_points.
void heightHistogram(Context& ctx);
/// The points sorted by bin (buf.by_bin, buf.bin_cz, start), the peaks' grid hg and its counts
/// all_count, and (wall_cell_std > 0) the wall grid's tall cells, whose points leave
/// r.peak_histogram.
void sortByBin(Context& ctx);
/// Step 3 (§4.1.1-4.1.2): the peaks of `hist`, appended to r.peaks; `polyline` gets the simplified
/// curve. Round 2 is the call with `taken` (the bins of the bands examined before); round 3 adds the
/// floor tile (cells of hg) whose residual `hist` is.
void findPeaks(Context& ctx, const std::vector<std::uint32_t>& hist, std::vector<Eigen::Vector2f>& polyline,
               const std::vector<char>* taken, const cv::Rect* tile = nullptr);

// ---- Step 4 (horizontal.cpp, local_tiles.cpp)

/// Step 4 (§4.3.1): per kept peak, a floor-projection image whose regions are H components
/// (r.components, r.peak_images, r.peak_point_indices, r.peak_point_cells, buf.in_plane,
/// plane_sums); then rounds 2 and 3 (r.residual_histogram, their peaks and planes).
void horizontalPlanes(Context& ctx);
/// The H regions of peak `pi`'s band, on the whole grid or (round 3) within `window` (cells of hg).
void planesAt(Context& ctx, std::size_t pi, const cv::Rect* window = nullptr);
/// Components from `from` on with too few points or heights spread like a wall's lose their points.
void dropWeak(Context& ctx, std::size_t from);
/// Room in r.peak_point_cells for the points of the kept peaks from `from` on.
void reserveCells(Context& ctx, std::size_t from);
/// Round 3 (docs/EXTRACTION.md "Round 3"): the residual of each floor tile, searched as round 2's;
/// `taken` holds the bins rounds 1 and 2 examined and comes back with round 3's too.
void localTilePlanes(Context& ctx, std::vector<char>& taken);

// ---- Steps 5-6 (vertical.cpp)

/// Steps 5-6 (§4.3.2, §5.3.2): a 2D floor histogram of the points in no H (r.vertical_image),
/// clusters split into lines, at height gaps, into connected pieces and at the H planes they
/// straddle; each piece tall enough becomes a Vertical component (leg or plane is decided in step 7).
/// Uses buf.rest and buf.rest_cz.
void verticalStructure(Context& ctx);

// ---- Step 7 (features.cpp)

/// computeFeatures on the component's points, which its first pass copies in order into `pts`
/// (`pts[k]` is point c.indices[k]: the later passes, and the leg test, read contiguous memory
/// instead of the cloud at random). `footprint` gets the points' xy box and sum (the leg test).
void featuresOf(const std::vector<Eigen::Vector3f>& points, std::vector<Eigen::Vector3f>& pts, Component& c,
                float area_cell, FootprintSums& footprint);
/// Step 7 (§5.1.1, §5.3.2): features of every component, steep H regions made V, V made legs,
/// legs that do not stand on the floor (or on an H) dropped; components ordered H, V, L with
/// final ids; the region maps renamed; r.horizontal_points, vertical_points, unassigned_points.
void finishComponents(Context& ctx);

}  // namespace fg::extract
