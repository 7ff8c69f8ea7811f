// Steps 5-6 of the extraction (§4.3.2, §5.3.2): a 2D floor histogram of the points in no H plane;
// threshold, morphology, clusters; a cluster is one line, or several split at their intersections;
// the structures are split at height gaps, into connected pieces and where they straddle an H
// plane above legs. Leg or vertical plane is decided on the features (features.cpp).
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "extract/stages.h"
#include "furnigraph/progress.h"

namespace fg::extract {
namespace {

/// A cluster is one line when one line's band holds this share of its cells: the front and the end
/// of a chest of drawers seen at its corner, the end seen face-on and the front at a grazing angle,
/// fill so few cells beyond the end's band that a lower share would make the corner one V plane
/// (docs/EXTRACTION.md).
constexpr double kOneLineShare = 0.90;

/// The vertical stage's state. Point k of the stage is cloud point rest[k] (`rp(k)`), its height
/// rest_cz[k].z and its cell of the vertical grid rest_cz[k].cell; the groups hold stage indices k,
/// turned into cloud indices when they become components.
struct Vertical {
  explicit Vertical(Context& c) : ctx(c), p(c.p), rest(c.buf.rest), rest_cz(c.buf.rest_cz) {}

  Context& ctx;
  const ExtractionParams& p;
  Scratch<int>& rest;
  Scratch<CellZ>& rest_cz;
  Grid g;  ///< the vertical grid
  std::size_t ncell = 0;
  std::vector<float> zlo, zhi;  ///< per cell: its points' height range
  std::vector<int> group_of_cell;
  int groups = 0;
  std::uint64_t lcg = 0x2545F4914F6CDD1Dull;  ///< deterministic line sampling
  std::vector<int> mark;                      ///< per cell: -1 free; used by the connectivity splits
  // Per group: its points, its box (heights from its cells' while z_ok, xy once xy_ok), the height
  // histogram of its points (before the splits), its component.
  std::vector<std::vector<int>> group_points;
  std::vector<Eigen::AlignedBox3f> group_box;
  std::vector<char> z_ok, xy_ok;
  std::vector<std::uint32_t> group_hist;
  std::vector<int> comp_of_group;
  // splitAtPlane's buffers: most pairs fail, and they keep their capacity from pair to pair.
  std::vector<int> below, uniq, by_piece;
  std::vector<std::size_t> piece_start;
  std::vector<Eigen::Vector3f> leg_pts;

  const Eigen::Vector3f& rp(std::size_t k) const { return ctx.cloud.points[std::size_t(rest[k])]; }
  std::size_t rnd(std::size_t n) {
    lcg = lcg * 6364136223846793005ull + 1442695040888963407ull;
    return std::size_t((lcg >> 33) % n);
  }

  bool gatherPoints(std::vector<std::uint16_t>& shared_count, bool try_shared, Eigen::Vector2f& lo,
                    Eigen::Vector2f& hi);
  void cellImage(const Eigen::Vector2f& lo, const Eigen::Vector2f& hi, bool try_shared,
                 const std::vector<std::uint16_t>& shared_count);
  std::size_t fitBest(const std::vector<int>& set, Eigen::Vector3f& best, float band);
  bool isOneStructure(const std::vector<int>& cells);
  void groupCluster(const std::vector<int>& cells);
  void lineGroups();
  void groupPointsOf();
  void boxOf(std::size_t gi, bool with_z);
  void addPiece(std::vector<int>&& pts);
  int labelPieces(const std::vector<int>& cells);
  void splitAtGaps();
  void splitConnected();
  bool splitAtPlane(std::size_t gi, float hz, const Eigen::AlignedBox2f& footprint);
  void splitAtPlanes();
  void makeComponents();
};

/// The stage's points (those above the floor in no H: rest, rest_cz's heights) and their xy bounds.
/// When the vertical grid will be the peaks' grid hg (the same cell size and, `try_shared`, the same
/// bounds as a rule: walls and clutter define both), the same pass gives each point its cell of hg
/// and the cells' counts and height ranges. Returns whether any point is left.
bool Vertical::gatherPoints(std::vector<std::uint16_t>& shared_count, bool try_shared, Eigen::Vector2f& lo,
                            Eigen::Vector2f& hi) {
  const Scratch<int>& above = ctx.buf.above;
  rest.resize(above.size());
  rest_cz.resize(above.size());
  if (try_shared) {
    shared_count.assign(ctx.all_count.size(), 0);
    zlo.assign(ctx.all_count.size(), 1e30f);
    zhi.assign(ctx.all_count.size(), -1e30f);
  }
  std::size_t n_rest = 0;
  for (int i : above)
    if (!ctx.buf.in_plane[std::size_t(i)]) {
      const Eigen::Vector3f& q = ctx.cloud.points[std::size_t(i)];
      lo = lo.cwiseMin(q.head<2>());
      hi = hi.cwiseMax(q.head<2>());
      if (try_shared) {
        const int c = ctx.hg.cellOf(q);
        rest_cz[n_rest].cell = c;
        auto& cnt = shared_count[std::size_t(c)];
        if (cnt < 65535) ++cnt;
        zlo[std::size_t(c)] = std::min(zlo[std::size_t(c)], q.z());
        zhi[std::size_t(c)] = std::max(zhi[std::size_t(c)], q.z());
      }
      rest_cz[n_rest].z = q.z();
      rest[n_rest++] = i;
    }
  rest.resize(n_rest);
  rest_cz.resize(n_rest);
  return n_rest > 0;
}

/// The vertical grid g, r.vertical_image's counts, each point's cell and the cells' height ranges
/// (from gatherPoints when its grid is the same).
void Vertical::cellImage(const Eigen::Vector2f& lo, const Eigen::Vector2f& hi, bool try_shared,
                         const std::vector<std::uint16_t>& shared_count) {
  const Grid& hg = ctx.hg;
  ProjectionImage& img = ctx.r.vertical_image;
  g = gridOver(lo, hi, p.vertical_cell);
  const bool shared = try_shared && g.origin == hg.origin && g.cell == hg.cell && g.w == hg.w && g.h == hg.h;
  fillImage(img, g);
  ncell = img.counts.size();
  if (shared) {
    std::copy(shared_count.begin(), shared_count.end(), img.counts.begin());
    return;
  }
  zlo.assign(ncell, 1e30f);
  zhi.assign(ncell, -1e30f);
  for (std::size_t k = 0; k < rest.size(); ++k) {
    const Eigen::Vector3f& q = rp(k);
    const int c = g.cellOf(q);
    rest_cz[k].cell = c;
    auto& cnt = img.counts[std::size_t(c)];
    if (cnt < 65535) ++cnt;
    zlo[std::size_t(c)] = std::min(zlo[std::size_t(c)], q.z());
    zhi[std::size_t(c)] = std::max(zhi[std::size_t(c)], q.z());
  }
}

/// The line (a x + b y + c = 0 in cells, (a, b) unit) with the most of `set`'s cells within `band`:
/// hypotheses from pairs of cells, scored on at most 256 sampled cells; returns the winner's count
/// on all of them.
std::size_t Vertical::fitBest(const std::vector<int>& set, Eigen::Vector3f& best, float band) {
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
    for (std::size_t k = 0; k < sx.size(); ++k) n += std::abs(line.x() * sx[k] + line.y() * sy[k] + line.z()) <= band;
    if (n > best_n) best_n = n, best = line;
  }
  std::size_t all = 0;
  for (int c : set) all += std::abs(best.x() * float(c % g.w) + best.y() * float(c / g.w) + best.z()) <= band;
  return all;
}

/// Is a cluster one structure: thinner than line_width, or a solid blob (a bulky object: its cells
/// fill most of its polygon's convex hull)?
bool Vertical::isOneStructure(const std::vector<int>& cells) {
  std::vector<cv::Point2f> pts;
  pts.reserve(cells.size());
  for (int c : cells) pts.emplace_back(float(c % g.w), float(c / g.w));
  const cv::RotatedRect rr = cv::minAreaRect(pts);
  if (std::min(rr.size.width, rr.size.height) <= p.line_width / g.cell || cells.size() < 8) return true;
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
  return hull_area <= 0 || double(cells.size()) / hull_area > 0.75;
}

/// One cluster's groups (group_of_cell): one, or one per line of a split. Line fits on the
/// cluster's cells: one line explaining most cells is one plane (a noisy far wall is a thick band);
/// otherwise several lines meeting (a corner, furniture against a wall). Two tolerances: "is it one
/// line?" allows a noisy far wall's thickness (a band of twice the line width); splitting uses a
/// band of one line width, so that the short sides of a piece of furniture are not eaten by its
/// front and back.
void Vertical::groupCluster(const std::vector<int>& cells) {
  const float width_cells = p.line_width / g.cell;
  const float tol = std::max(2.0f, width_cells);
  const float split_tol = std::max(1.5f, 0.5f * width_cells);
  bool single = isOneStructure(cells);
  Eigen::Vector3f first(0, 0, 0);
  if (!single && fitBest(cells, first, tol) >= std::size_t(kOneLineShare * double(cells.size()))) single = true;
  // Split: sequential line fits; each cell then goes to its nearest line, so the split falls at the
  // lines' intersection (§4.3.2).
  std::vector<Eigen::Vector3f> lines;  // a x + b y + c = 0, (a, b) unit
  std::vector<int> remaining;
  if (!single) remaining.assign(cells.begin(), cells.end());
  while (!single && int(lines.size()) < p.max_lines && remaining.size() >= 8) {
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
    return;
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

/// The lit cells (enough points spanning vertical_min_span), closed, in 8-connected clusters, each
/// made one group or split into lines (group_of_cell, groups).
void Vertical::lineGroups() {
  const ProjectionImage& img = ctx.r.vertical_image;
  cv::Mat lit(g.h, g.w, CV_8U);
  for (std::size_t c = 0; c < ncell; ++c)
    lit.data[c] = (img.counts[c] >= p.vertical_min_count && zhi[c] - zlo[c] >= p.vertical_min_span) ? 255 : 0;
  cv::morphologyEx(lit, lit, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
  cv::Mat labels;
  const int nl = cv::connectedComponents(lit, labels, 8, CV_32S);
  std::vector<std::vector<int>> cluster_cells(std::size_t(std::max(nl, 1)));
  for (int v = 0; v < g.h; ++v)
    for (int u = 0; u < g.w; ++u) {
      const int l = labels.at<int>(v, u);
      if (l > 0) cluster_cells[std::size_t(l)].push_back(v * g.w + u);
    }
  group_of_cell.assign(ncell, -1);
  groups = 0;
  for (int l = 1; l < nl; ++l) groupCluster(cluster_cells[std::size_t(l)]);
}

/// Each group's points, with (in the same pass) its height histogram; its height range from its
/// cells' (every point of a cell is in the cell's group). A group split later drops both (z_ok,
/// xy_ok); they are recomputed where needed.
void Vertical::groupPointsOf() {
  const ProjectionImage& img = ctx.r.vertical_image;
  const std::size_t nbins = std::size_t(ctx.nbins);
  comp_of_group.assign(std::size_t(groups), -1);
  mark.assign(ncell, -1);
  group_points.assign(std::size_t(groups), {});
  group_box.assign(std::size_t(groups), Eigen::AlignedBox3f());
  z_ok.assign(std::size_t(groups), 1);
  xy_ok.assign(std::size_t(groups), 0);
  group_hist.assign(std::size_t(groups) * nbins, 0);
  // Each group's size from its cells' counts (exact unless a count has saturated at 65535).
  std::vector<std::size_t> group_size(static_cast<std::size_t>(groups), 0);
  for (std::size_t c = 0; c < ncell; ++c) {
    const int gi = group_of_cell[c];
    if (gi < 0 || img.counts[c] == 0) continue;
    group_size[std::size_t(gi)] += img.counts[c];
    Eigen::AlignedBox3f& b = group_box[std::size_t(gi)];
    b.min().z() = std::min(b.min().z(), zlo[c]);
    b.max().z() = std::max(b.max().z(), zhi[c]);
  }
  if (std::find(img.counts.begin(), img.counts.end(), 65535) != img.counts.end()) {
    for (std::size_t gi = 0; gi < group_size.size(); ++gi) group_points[gi].reserve(group_size[gi]);
    for (std::size_t k = 0; k < rest.size(); ++k) {
      const int gi = group_of_cell[std::size_t(rest_cz[k].cell)];
      if (gi < 0) continue;
      group_points[std::size_t(gi)].push_back(int(k));
      ++group_hist[std::size_t(gi) * nbins + ctx.binOf(rest_cz[k].z)];
    }
    return;
  }
  // The sizes are exact: the points go straight to their places, the current group's write position
  // and histogram row in registers while its run lasts (a row of an organized cloud across a wall is
  // one long run).
  std::vector<int*> cursor(group_size.size());
  for (std::size_t gi = 0; gi < group_size.size(); ++gi) {
    group_points[gi].resize(group_size[gi]);
    cursor[gi] = group_points[gi].data();
  }
  int cur = -1;
  int* out = nullptr;
  std::uint32_t* row = nullptr;
  for (std::size_t k = 0; k < rest.size(); ++k) {
    const int gi = group_of_cell[std::size_t(rest_cz[k].cell)];
    if (gi < 0) continue;
    if (gi != cur) {
      if (cur >= 0) cursor[std::size_t(cur)] = out;
      cur = gi;
      out = cursor[std::size_t(gi)];
      row = group_hist.data() + std::size_t(gi) * nbins;
    }
    *out++ = int(k);
    ++row[ctx.binOf(rest_cz[k].z)];
  }
}

/// The box of a group's points (all three axes, or xy only when its heights are known).
void Vertical::boxOf(std::size_t gi, bool with_z) {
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
}

void Vertical::addPiece(std::vector<int>&& pts) {
  group_points.push_back(std::move(pts));
  comp_of_group.push_back(-1);
  group_box.emplace_back();
  z_ok.push_back(0);
  xy_ok.push_back(0);
}

/// Numbers the 8-connected pieces of `cells` (each marked -2 beforehand): mark[c] = its piece.
/// Returns the number of pieces; the caller resets the cells to -1.
int Vertical::labelPieces(const std::vector<int>& cells) {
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
}

/// A structure is split where its height profile has a gap of vertical_gap (a chair's back legs
/// below its backrest share the backrest's cells; the seat between them is gone).
void Vertical::splitAtGaps() {
  const int nbins = ctx.nbins;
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
    for (int i : group_points[gi]) parts[std::size_t(seg[ctx.binOf(rest_cz[std::size_t(i)].z)])].push_back(i);
    group_points[gi] = std::move(parts[0]);
    z_ok[gi] = xy_ok[gi] = 0;
    for (std::size_t k = 1; k < parts.size(); ++k) addPiece(std::move(parts[k]));
  }
}

/// Each piece is split again into its 8-connected groups of cells (the two back legs under a
/// backrest share its line, not its cells).
void Vertical::splitConnected() {
  const std::size_t n_pieces = group_points.size();
  for (std::size_t gi = 0; gi < n_pieces; ++gi) {
    if (group_points[gi].size() < std::size_t(p.min_component_points)) continue;
    std::vector<int> cells;
    for (int i : group_points[gi]) {
      const int c = rest_cz[std::size_t(i)].cell;
      if (mark[std::size_t(c)] == -1) {
        mark[std::size_t(c)] = -2;
        cells.push_back(c);
      }
    }
    const int ncomp = labelPieces(cells);
    if (ncomp > 1) {
      std::vector<std::vector<int>> parts(static_cast<std::size_t>(ncomp));
      for (int i : group_points[gi]) parts[std::size_t(mark[std::size_t(rest_cz[std::size_t(i)].cell)])].push_back(i);
      group_points[gi] = std::move(parts[0]);
      z_ok[gi] = xy_ok[gi] = 0;
      for (std::size_t k = 1; k < parts.size(); ++k) addPiece(std::move(parts[k]));
    }
    for (int c : cells) mark[std::size_t(c)] = -1;
  }
}

/// Group gi straddles the H plane at height hz with footprint `footprint`: split it at the plane's
/// height when what is below consists of legs. Points just under the plane (its slab's edge faces,
/// which join the legs) go with the part above. Returns whether it was split.
bool Vertical::splitAtPlane(std::size_t gi, float hz, const Eigen::AlignedBox2f& footprint) {
  const Eigen::AlignedBox2f grown(footprint.min() - Eigen::Vector2f::Constant(0.05f),
                                  footprint.max() + Eigen::Vector2f::Constant(0.05f));
  if (hz < group_box[gi].min().z() + 0.1f || hz > group_box[gi].max().z() - 0.1f) return false;
  if (!xy_ok[gi]) boxOf(gi, false);
  const Eigen::AlignedBox3f& bb = group_box[gi];
  if (!grown.intersects(Eigen::AlignedBox2f(bb.min().head<2>(), bb.max().head<2>()))) return false;
  const std::vector<int>& pts = group_points[gi];
  const float cut = hz - p.vertical_gap;
  below.clear();
  for (int i : pts)
    if (rest_cz[std::size_t(i)].z < cut) below.push_back(i);
  if (pts.size() - below.size() < std::size_t(p.min_component_points)) return false;
  // What is below must be legs: 8-connected pieces of leg size (the cells below, labelled with the
  // shared mark array, reset after use), each piece's points a contiguous run of `by_piece` (a
  // stable counting sort: in the order of `pts`).
  uniq.clear();
  for (int i : below) {
    const int c = rest_cz[std::size_t(i)].cell;
    if (mark[std::size_t(c)] == -1) {
      mark[std::size_t(c)] = -2;
      uniq.push_back(c);
    }
  }
  const int pieces = labelPieces(uniq);
  piece_start.assign(std::size_t(pieces) + 1, 0);
  for (int i : below) ++piece_start[std::size_t(mark[std::size_t(rest_cz[std::size_t(i)].cell)]) + 1];
  for (int k = 0; k < pieces; ++k) piece_start[std::size_t(k) + 1] += piece_start[std::size_t(k)];
  by_piece.resize(below.size());
  {
    std::vector<std::size_t> at(piece_start.begin(), piece_start.end() - 1);
    for (int i : below) by_piece[at[std::size_t(mark[std::size_t(rest_cz[std::size_t(i)].cell)])]++] = i;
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
  if (!all_legs) return false;
  std::vector<int> above_h;
  above_h.reserve(pts.size() - below.size());
  for (int i : pts)
    if (rest_cz[std::size_t(i)].z >= cut) above_h.push_back(i);
  for (int k = 0; k < pieces; ++k) {
    const std::size_t k0 = piece_start[std::size_t(k)], k1 = piece_start[std::size_t(k) + 1];
    if (k1 - k0 >= stray)
      addPiece(std::vector<int>(by_piece.begin() + std::ptrdiff_t(k0), by_piece.begin() + std::ptrdiff_t(k1)));
  }
  group_points[gi] = std::move(above_h);  // after addPiece: `pts` may have moved with the vector
  z_ok[gi] = xy_ok[gi] = 0;
  return true;
}

/// A structure that straddles an H plane above its footprint is split at the plane's height when
/// what is below consists of legs: a chair's back legs run on as the backrest's posts. Most pairs
/// fail (a wall behind a table): the part above is only made for a success.
void Vertical::splitAtPlanes() {
  std::vector<std::pair<float, Eigen::AlignedBox2f>> planes;
  for (std::size_t ci = 0; ci < ctx.r.components.size(); ++ci) {  // only H components so far
    const Component& h = ctx.r.components[ci];
    if (h.type != ComponentType::Horizontal || h.indices.size() < std::size_t(p.min_component_points)) continue;
    planes.emplace_back(float(ctx.plane_sums[ci].z / double(h.indices.size())), ctx.plane_sums[ci].footprint);
  }
  const std::size_t n_pieces = planes.empty() ? 0 : group_points.size();
  for (std::size_t gi = 0; gi < n_pieces; ++gi) {
    if (group_points[gi].size() < std::size_t(p.min_component_points)) continue;
    if (!z_ok[gi]) boxOf(gi, true);
    for (const auto& [hz, fb] : planes)
      if (splitAtPlane(gi, hz, fb)) break;
  }
}

/// Each group tall enough (min_vertical_height) becomes a Vertical component; the region map names
/// its cells' components.
void Vertical::makeComponents() {
  ExtractionResult& r = ctx.r;
  for (std::size_t gi = 0; gi < group_points.size(); ++gi) {
    auto& pts = group_points[gi];
    if (pts.size() < std::size_t(p.min_component_points)) continue;
    float z0 = 1e30f, z1 = -1e30f;
    if (z_ok[gi]) {
      z0 = group_box[gi].min().z(), z1 = group_box[gi].max().z();
    } else {
      for (int i : pts) z0 = std::min(z0, rest_cz[std::size_t(i)].z), z1 = std::max(z1, rest_cz[std::size_t(i)].z);
    }
    if (z1 - z0 < p.min_vertical_height) continue;
    Component comp;
    comp.indices = std::move(pts);
    for (int& i : comp.indices) i = rest[std::size_t(i)];  // stage index -> cloud index
    comp.type = ComponentType::Vertical;                   // leg or plane is decided on its features
    comp_of_group[gi] = int(r.components.size());
    r.components.push_back(std::move(comp));
  }
  for (std::size_t c = 0; c < ncell; ++c)
    r.vertical_image.regions[c] = group_of_cell[c] < 0 ? -1 : comp_of_group[std::size_t(group_of_cell[c])];
}

}  // namespace

void verticalStructure(Context& ctx) {
  reportProgress(ctx.progress, 0.5, "vertical structure");
  Vertical vs(ctx);
  const bool try_shared = ctx.p.vertical_cell == ctx.p.cell_size && !ctx.buf.above.empty();
  std::vector<std::uint16_t> shared_count;
  Eigen::Vector2f lo(1e30f, 1e30f), hi(-1e30f, -1e30f);
  if (!vs.gatherPoints(shared_count, try_shared, lo, hi)) return;
  vs.cellImage(lo, hi, try_shared, shared_count);
  vs.lineGroups();
  vs.groupPointsOf();
  vs.splitAtGaps();
  vs.splitConnected();
  vs.splitAtPlanes();
  vs.makeComponents();
}

}  // namespace fg::extract
