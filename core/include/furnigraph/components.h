// Geometric components: horizontal planes (H), vertical planes (V) and legs (L) of a levelled
// cloud by the height-histogram method (thesis chapter 4, §5.1, §5.3.2; METHOD.md "Geometric
// components"). Decisions where the method leaves room are in docs/EXTRACTION.md.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "furnigraph/cloud.h"
#include "furnigraph/params.h"
#include "furnigraph/progress.h"

namespace fg {

enum class ComponentType { Horizontal, Vertical, Leg };
const char* componentTypeName(ComponentType t);  ///< "horizontal", "vertical", "leg"
bool parseComponentType(const std::string& name, ComponentType& out);

/// A z-aligned oriented box: centre, size along its own x/y/z, rotation about z.
struct OrientedBox {
  Eigen::Vector3f center = Eigen::Vector3f::Zero();
  Eigen::Vector3f size = Eigen::Vector3f::Zero();
  float yaw = 0.0f;  ///< [rad] of the box's x axis from the world's x axis
};

struct Component {
  int id = 0;
  ComponentType type = ComponentType::Horizontal;
  std::vector<int> indices;  ///< into the input cloud
  // Features (§5.1.1): the similarity uses height, height_std and area.
  float height = 0.0f;      ///< [m] mean z of its points
  float height_std = 0.0f;  ///< [m] standard deviation of z
  float area = 0.0f;        ///< [m^2] occupied cells of a grid in the component's plane x cell area
  Eigen::Vector3f center = Eigen::Vector3f::Zero();            ///< mean point
  Eigen::Vector3f eigenvalues = Eigen::Vector3f::Zero();       ///< PCA of the points, ascending
  Eigen::Matrix3f eigenvectors = Eigen::Matrix3f::Identity();  ///< columns, matching eigenvalues
  OrientedBox box;                                             ///< oriented extent (bounding boxes)
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();           ///< H: +z; V/L: horizontal normal of its plane
  int peak = -1;                                               ///< H: index of its histogram peak
};

struct ExtractionParams {
  float floor_threshold = 0.03f;  ///< [m] points below are floor and removed (METHOD step 1)
  float max_height = 3.0f;        ///< [m] points above are ignored (ceilings)
  float bin_size = 0.02f;         ///< [m] height-histogram bin (thesis Fig. 4.3)
  float rdp_epsilon = 0.05f;      ///< Douglas-Peucker tolerance, share of the highest count (§4.1.2)
  int min_peak_points = 150;      ///< peaks with fewer points are dropped
  bool residual_peaks = true;     ///< round 2: peaks of the histogram without the planes found (docs/EXTRACTION.md)
  float local_tile =
      0.8f;  ///< [m] round 3: peaks of the residual of each floor tile this wide (half-overlapping; 0: none)
  float local_min_area = 0.02f;   ///< [m^2] a round-3 plane has at least this area
  float wall_cell = 0.05f;        ///< [m] floor grid cell that finds tall vertical structure
  float wall_cell_std = 0.20f;    ///< [m] a cell whose heights spread more is left out of the peak histogram (0: none)
  float max_band = 0.25f;         ///< [m] a wider peak band shrinks to the bins above half its height
  float cell_size = 0.02f;        ///< [m] cell of the floor-projection images (§4.3.1)
  float min_plane_area = 0.01f;   ///< [m^2] smaller regions are noise or slivers (Fig. 4.7)
  float min_plane_width = 0.08f;  ///< [m] regions thinner than this are wall slivers, not planes
  float planar_fraction = 0.3f;   ///< share of a cell's points that must lie in the peak's band (walls: a few %)
  float close_gap = 0.04f;        ///< [m] gaps between sampled rows (grazing views) a plane may have
  float close_gap_max = 0.12f;    ///< [m] an organized view's far grazing planes: up to this, their rows' expected
                                  ///< spacing (0: close_gap only)
  float max_plane_std =
      0.06f;  ///< [m] an H region's heights may spread this much (a bucket seat 5.6 cm; wall slivers 7.5+ cm)
  float vertical_cell = 0.02f;        ///< [m] cell of the 2D floor histogram for vertical structure (§4.3.2)
  int vertical_min_count = 4;         ///< points a cell needs to be lit (threshold)
  float vertical_min_span = 0.15f;    ///< [m] height span of a cell's points for it to be vertical
  float line_width = 0.10f;           ///< [m] a cluster thinner than this is one line
  int max_lines = 4;                  ///< lines a multi-line cluster is split into, at most
  float vertical_gap = 0.06f;         ///< [m] a V/L candidate is split where its heights have a gap this large
  int min_component_points = 60;      ///< smaller candidates are dropped
  float min_vertical_height = 0.10f;  ///< [m] V/L candidates must span this much height
  float leg_max_extent = 0.08f;       ///< [m] both horizontal extents below: a leg (§5.3.2)
  float leg_max_bottom = 0.10f;       ///< [m] a leg's lowest point is below this (it stands on the floor)
  float steep_plane = 75.0f;  ///< [deg] an H region whose flattest direction is this far from vertical is a V (0: off)
  float post_foot = 0.08f;  ///< [m] ... or this close to the height of an H it stands over (its box grown by as much):
                            ///< an open backrest's post; 0: off
  float area_cell = 0.01f;  ///< [m] grid cell of the area feature
  bool follow_spacing =
      true;  ///< a cloud sampled sparser than cell_size: grids, gaps and point counts scaled to its spacing

  static std::vector<ParamSpec> describe();
};

/// A peak of the height histogram (§4.1.1): bounded by its neighbouring vertices of the simplified curve.
struct HistogramPeak {
  int bin_lo = 0, bin_hi = 0, bin_max = 0;  ///< inclusive bounds, and the vertex of the maximum
  float z_lo = 0.0f, z_hi = 0.0f, z_max = 0.0f;
  std::size_t points = 0;
  bool kept = false;  ///< has at least min_peak_points
  int round = 1;  ///< 1: a peak of peak_histogram; 2: of residual_histogram (bands round 1 examined excluded); 3: of a
                  ///< floor tile's residual (bands rounds 1-2 examined excluded)
};

/// A floor-projection image (counts per cell) with its labelled regions and contours.
struct ProjectionImage {
  Eigen::Vector2f origin = Eigen::Vector2f::Zero();  ///< world x, y of cell (0, 0)'s corner
  float cell = 0.02f;
  int width = 0, height = 0;
  std::vector<std::uint16_t> counts;                   ///< row-major, saturating
  std::vector<std::int32_t> regions;                   ///< row-major: component id owning the cell, -1 none
  std::vector<std::vector<Eigen::Vector2f>> contours;  ///< world xy, one per kept region
};

struct ExtractionTimings {
  double histogram_ms = 0, peaks_ms = 0, horizontal_ms = 0, vertical_ms = 0, features_ms = 0, total_ms = 0;
  double residual_ms = 0;  ///< of horizontal_ms: rounds 2 and 3 (the residual histograms, the room's and each floor
                           ///< tile's, their peaks and planes)
};

struct ExtractionResult {
  std::vector<Component> components;
  // Intermediate products (the GUI draws them).
  float histogram_z0 = 0.0f;  ///< lower edge of bin 0
  float bin_size = 0.02f;
  std::vector<std::uint32_t> histogram;       ///< points per bin
  std::vector<std::uint32_t> peak_histogram;  ///< the same without tall vertical structure: the peaks are found on it
  std::vector<Eigen::Vector2f> polyline;      ///< simplified peak_histogram: (bin centre z, count)
  std::vector<std::uint32_t> residual_histogram;  ///< peak_histogram without round 1's plane points (empty: no round 2)
  std::vector<Eigen::Vector2f> residual_polyline;  ///< simplified residual_histogram
  std::vector<HistogramPeak> peaks;                ///< round 1's, then round 2's
  std::vector<ProjectionImage> peak_images;        ///< one per kept peak, same order as the kept peaks
  ProjectionImage vertical_image;                  ///< 2D histogram of the non-H points
  std::vector<std::vector<int>>
      peak_point_indices;  ///< per kept peak: its points (input indices; a round-3 peak's in its tile's window)
  std::vector<int> peak_point_cells;  ///< per point of all peaks (concatenated): its cell, the per-pixel index
  // Diagnostics.
  std::size_t input_points = 0, finite_points = 0, floor_points = 0, above_points = 0;
  std::size_t horizontal_points = 0, vertical_points = 0, unassigned_points = 0;
  /// [rad] the angle between the sensor's neighbouring rows, measured on an organized cloud (0: an
  /// unorganized one, or close_gap_max off): the H stage's closing bridges the rows it predicts.
  float row_angle_step = 0.0f;
  float point_spacing = 0.0f;  ///< [m] pointSpacing() of the cloud (0: follow_spacing off, or too few points)
  float grid_scale = 1.0f;     ///< the factor scaledToSpacing() applied (1: the parameters as given)
  ExtractionTimings timings;
};

/// The typical distance between neighbouring points of a surface [m]: the median distance from a
/// point to its nearest neighbour over an even sample of up to 1000 finite points with z in
/// [z_lo, z_hi). An organized cloud's neighbours are its neighbouring pixels; an unorganized
/// cloud's are looked up within 1 cm on a voxel hash of the samples' surroundings, and in a
/// kd-tree of its points in that range when most are further. 0 with fewer than 20 such points.
float pointSpacing(const Cloud& cloud, float z_lo, float z_hi);

/// The extraction's parameters for a cloud whose points lie `spacing` apart (docs/EXTRACTION.md
/// "Sparse clouds"). Unchanged while spacing <= cell_size. Beyond, the images' cells (cell_size,
/// vertical_cell, wall_cell) and the gaps closed (close_gap, close_gap_max) grow by
/// k = spacing / cell_size (at most 8) and the point counts (min_peak_points,
/// min_component_points) shrink by k^2: a surface then lights the same cells with as many points
/// in each as a densely sampled one. The area feature's cell becomes the spacing (k x cell_size),
/// about one point per cell of a surface. Geometric sizes (plane widths and areas, heights, leg
/// extents) stay. `scale` receives k.
ExtractionParams scaledToSpacing(const ExtractionParams& p, float spacing, float* scale = nullptr);

/// Extracts the components of a levelled cloud (z up, floor at z = 0, metres). With
/// follow_spacing, the parameters are first scaledToSpacing() of the cloud's pointSpacing().
ExtractionResult extractComponents(const Cloud& cloud, const ExtractionParams& params = {},
                                   Progress* progress = nullptr);

/// Threads OpenCV may use in the image steps (morphology, labelling) of the extraction and the
/// detection: 1 runs them in the calling thread; a negative value restores OpenCV's default (a
/// pool of one thread per core). The images are a few hundred cells a side, and handing each one
/// to the pool costs more than it saves (docs/PERFORMANCE.md). The CLI, the GUI and the benchmark
/// set 1 at start-up. Process-wide: call it before any extraction runs, not during one.
void setImageThreads(int threads);

/// Features of a set of points as a component of `type` (used by extraction and by tests).
void computeFeatures(const Cloud& cloud, Component& c, float area_cell);

/// Ramer-Douglas-Peucker simplification (§4.1.2) of a polyline; returns the kept vertex indices
/// (always the first and the last).
std::vector<int> simplifyPolyline(const std::vector<Eigen::Vector2f>& points, float epsilon);

}  // namespace fg
