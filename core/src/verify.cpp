// Verification against the sensor (docs/DETECTION.md "Verification"): the visibility buffer of a
// scene, a model's shape posed on a scene H, what the sensor says about each of its points, and the
// pose hypotheses with their refinement.
#include "furnigraph/verify.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <utility>

#include "furnigraph/graph.h"
#include "nn.h"
#include "voxel.h"

namespace fg {

std::vector<ParamSpec> VerifyParams::describe() {
  ParamTable<VerifyParams> t;
  t.real("verify-bin", &VerifyParams::bin_deg, "deg", 0.05, 5,
         "finest direction cell of the scene's visibility buffer (coarser where the scene's sampling is)")
      .real("verify-tolerance", &VerifyParams::surface_tol, "m", 0.005, 0.5,
            "a posed model point this near the return along its ray is explained (plus the sensor's noise and the "
            "cell's width at its range)")
      .real("verify-violation-weight", &VerifyParams::violation_weight, "", 0, 20,
            "a pose is ranked by its explained points minus this times its seen-through points")
      .real("verify-reach", &VerifyParams::refine_reach, "m", 0.01, 1,
            "the refinement pairs a visible model point with the nearest scene point this near")
      .integer("verify-iterations", &VerifyParams::refine_iterations, "", 0, 50,
               "alignment steps of the refinement after the best hypothesis")
      .boolean("verify-align-height", &VerifyParams::align_height,
               "bring the model's main surface to the scene plane's height, by at most the main node's height "
               "uncertainty (a piece stands on the floor)");
  return t.specs();
}

namespace {

constexpr float kFloorThreshold = 0.03f;  // [m] the extraction's floor band: model points below say nothing
constexpr float kNoise = 0.0025f;         // [1/m] range noise grows as kNoise x range^2 (a structured-light sensor)

/// One point per cell of `voxel`: the mean of the points in it (cells in first-seen order).
std::vector<Eigen::Vector3f> thinned(const std::vector<Eigen::Vector3f>& pts, float voxel) {
  std::unordered_map<std::int64_t, std::uint32_t> slot;
  slot.reserve(pts.size() / 4 + 1);
  std::vector<Eigen::Vector3f> sum;
  std::vector<std::uint32_t> count;
  const float inv = 1.0f / voxel;
  for (const Eigen::Vector3f& p : pts) {
    if (!isFinite(p)) continue;
    const auto [it, fresh] = slot.try_emplace(detail::voxelKey(p, inv, 0, 0, 0), std::uint32_t(sum.size()));
    if (fresh) sum.emplace_back(Eigen::Vector3f::Zero()), count.push_back(0);
    sum[it->second] += p;
    ++count[it->second];
  }
  for (std::size_t k = 0; k < sum.size(); ++k) sum[k] /= float(count[k]);
  return sum;
}

}  // namespace

ModelShape makeModelShape(const Cloud& cloud, const FurnitureGraph& model) {
  ModelShape s;
  for (const Eigen::Vector3f& p : thinned(cloud.points, kShapeVoxel))
    if (p.z() >= kFloorThreshold) s.points.push_back(p);
  if (const Node* main = model.node(model.mainNode()))
    s.main_box = main->box, s.main_height = main->features.height, s.main_height_eps = main->uncertainty.height;
  s.front = model.front;
  markMainNode(s);
  indexShape(s);
  return s;
}

void indexShape(ModelShape& s) {
  // A model point's surface spans its cell and the next (the model's and the scene's sampling and
  // the pose's error are about a cell).
  constexpr int kReach = 1;
  ModelShape::Volume& v = s.volume;
  v = {};
  if (s.points.empty()) return;
  Eigen::Vector3f lo = s.points.front(), hi = lo;
  for (const Eigen::Vector3f& p : s.points) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  lo.head<2>() -= Eigen::Vector2f::Constant(kShapeVoxel), hi.head<2>() += Eigen::Vector2f::Constant(kShapeVoxel);
  lo.z() = 0.0f;  // the floor
  const float inv = 1.0f / kShapeVoxel;
  v.lo = lo;
  v.nx = int((hi.x() - lo.x()) * inv) + 1, v.ny = int((hi.y() - lo.y()) * inv) + 1,
  v.nz = int((hi.z() - lo.z()) * inv) + 1;
  if (std::size_t(v.nx) * std::size_t(v.ny) * std::size_t(v.nz) > 8000000) return;  // over 7 x 7 x 5 m: not indexed
  v.near.assign(std::size_t(v.nx) * std::size_t(v.ny) * std::size_t(v.nz), 0);
  v.foot.assign(std::size_t(v.nx) * std::size_t(v.ny), 0);
  for (const Eigen::Vector3f& p : s.points) {
    const int x = int((p.x() - lo.x()) * inv), y = int((p.y() - lo.y()) * inv), z = int((p.z() - lo.z()) * inv);
    v.foot[std::size_t(y) * std::size_t(v.nx) + std::size_t(x)] = 1;
    for (int dz = -kReach; dz <= kReach; ++dz)
      for (int dy = -kReach; dy <= kReach; ++dy)
        for (int dx = -kReach; dx <= kReach; ++dx) {
          const int a = x + dx, b = y + dy, c = z + dz;
          if (a < 0 || b < 0 || c < 0 || a >= v.nx || b >= v.ny || c >= v.nz) continue;
          v.near[(std::size_t(c) * std::size_t(v.ny) + std::size_t(b)) * std::size_t(v.nx) + std::size_t(a)] = 1;
        }
  }
}

void markMainNode(ModelShape& s) {
  constexpr float kGrow = 0.03f;  // [m]
  const OrientedBox& b = s.main_box;
  const float c = std::cos(b.yaw), sn = std::sin(b.yaw);
  s.on_main.assign(s.points.size(), 0);
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    const Eigen::Vector3f d = s.points[i] - b.center;
    const Eigen::Vector3f l(c * d.x() + sn * d.y(), -sn * d.x() + c * d.y(), d.z());
    s.on_main[i] = (l.cwiseAbs() - 0.5f * b.size).maxCoeff() <= kGrow;
  }
}

Eigen::Vector3f FloorPose::apply(const Eigen::Vector3f& p) const {
  const float c = std::cos(yaw), s = std::sin(yaw);
  return {c * p.x() - s * p.y() + t.x(), s * p.x() + c * p.y() + t.y(), p.z() + dz};
}

namespace {

/// atan2 to within 2e-5 rad (a minimax polynomial for atan on [0, 1]): the cells are 0.3 deg or
/// more, and the scene and the model go through the same function.
inline float fastAtan2(float y, float x) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float hi = std::max(ax, ay), lo = std::min(ax, ay);
  if (hi == 0.0f) return 0.0f;
  const float t = lo / hi, t2 = t * t;
  float a =
      t * (0.99997726f +
           t2 * (-0.33262347f + t2 * (0.19354346f + t2 * (-0.11643287f + t2 * (0.05265332f + t2 * -0.01172120f)))));
  if (ay > ax) a = float(M_PI / 2) - a;
  if (x < 0) a = float(M_PI) - a;
  return y < 0 ? -a : a;
}

/// Azimuth (about `axis`) and elevation of `d`.
inline void directionOf(const Eigen::Vector3f& d, const Eigen::Vector2f& axis, float& az, float& el) {
  const float along = axis.x() * d.x() + axis.y() * d.y(), across = axis.x() * d.y() - axis.y() * d.x();
  az = fastAtan2(across, along);
  el = fastAtan2(d.z(), std::sqrt(d.x() * d.x() + d.y() * d.y()));
}

/// The angle between the rays of horizontally adjacent returns of an organized scene (median of a
/// sample), or 0 when it has none.
float pixelAngle(const Cloud& scene) {
  std::vector<float> a;
  const std::size_t w = scene.width;
  for (std::size_t i = 0; i + 1 < scene.size(); i += 61) {  // a few thousand pairs
    if ((i + 1) % w == 0) continue;
    const Eigen::Vector3f p = scene.points[i] - scene.origin, q = scene.points[i + 1] - scene.origin;
    if (!isFinite(p) || !isFinite(q) || p.norm() < 0.1f || q.norm() < 0.1f) continue;
    a.push_back(std::acos(std::clamp(p.normalized().dot(q.normalized()), -1.0f, 1.0f)));
  }
  if (a.empty()) return 0.0f;
  std::nth_element(a.begin(), a.begin() + std::ptrdiff_t(a.size() / 2), a.end());
  return a[a.size() / 2];
}

}  // namespace

void VisibilityBuffer::build(const Cloud& scene, const VerifyParams& params) {
  cells_.clear();
  origin_ = scene.origin;
  // The view's mean direction, from a sample of the returns.
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();
  std::size_t n = 0, sampled = 0;
  for (std::size_t i = 0; i < scene.size(); ++i) {
    const Eigen::Vector3f d = scene.points[i] - origin_;
    if (!isFinite(d) || d.squaredNorm() < 0.01f) continue;
    if (n++ % 8 == 0) mean += d.normalized(), ++sampled;
  }
  if (n == 0) return;
  mean /= float(sampled);
  // A view within a cone (a camera's frame) is projected onto the plane across its mean direction:
  // no trigonometry per return. A wider one (a room scan all round) uses azimuth and elevation.
  planar_ = mean.norm() > 0.7f;
  if (planar_) {
    fwd_ = mean.normalized();
    right_ = fwd_.cross(Eigen::Vector3f::UnitZ());
    if (right_.norm() < 1e-3f) right_ = Eigen::Vector3f::UnitX();  // looking straight down
    right_.normalize();
    up_ = right_.cross(fwd_);
  } else {
    const Eigen::Vector2f h = mean.head<2>();
    axis_ = h.norm() > 0.05f ? Eigen::Vector2f(h.normalized()) : Eigen::Vector2f(1, 0);
  }
  // Each return's direction and range, once.
  thread_local std::vector<Eigen::Vector3f> dir;  // the two direction coordinates and the range
  dir.clear();
  dir.reserve(n);
  float az_lo = 1e9f, az_hi = -1e9f, el_lo = 1e9f, el_hi = -1e9f;
  for (const Eigen::Vector3f& p : scene.points) {
    const Eigen::Vector3f d = p - origin_;
    const float range = d.norm();
    float az, el;
    if (!std::isfinite(range) || range < 0.1f || !direction(d, range, az, el)) continue;
    dir.emplace_back(az, el, range);
    az_lo = std::min(az_lo, az), az_hi = std::max(az_hi, az), el_lo = std::min(el_lo, el), el_hi = std::max(el_hi, el);
  }
  if (dir.empty()) return;
  const float span = std::max(az_hi - az_lo, 1e-3f) * std::max(el_hi - el_lo, 1e-3f);
  float bin = params.bin_deg * float(M_PI / 180.0);
  // The scene's own sampling: neighbouring pixels of an organized scene, else the mean spacing of
  // its points over the directions they cover (about four per cell).
  bin = std::max(bin, scene.organized() ? 1.5f * pixelAngle(scene) : 2.0f * std::sqrt(span / float(n)));
  bin = std::max(bin, std::sqrt(span / 4e6f));  // at most four million cells
  bin_ = bin;
  az0_ = az_lo, el0_ = el_lo;
  cols_ = int((az_hi - az_lo) / bin) + 1, rows_ = int((el_hi - el_lo) / bin) + 1;
  // Cells with no return hold +inf while the buffer is made (every range is finite, so a minimum
  // never takes it over a return) and NaN after.
  constexpr float kNone = std::numeric_limits<float>::infinity();
  cells_.assign(std::size_t(cols_) * std::size_t(rows_), kNone);
  const float inv = 1.0f / bin;
  for (const Eigen::Vector3f& a : dir) {
    const int u = std::min(int((a.x() - az0_) * inv), cols_ - 1), v = std::min(int((a.y() - el0_) * inv), rows_ - 1);
    float& r = cells_[std::size_t(v) * std::size_t(cols_) + std::size_t(u)];
    r = std::min(r, a.z());
  }
  // The least range of each cell's 3 x 3 neighbourhood: a model point at the piece's silhouette
  // (its ray may pass just beside the surface) is seen through only where its neighbours are too.
  // Rows first, then columns (the minimum is separable).
  thread_local std::vector<float> rows;
  rows.resize(cells_.size());
  const std::size_t w = std::size_t(cols_);
  for (std::size_t v = 0; v < std::size_t(rows_); ++v) {
    const float* c = &cells_[v * w];
    float* o = &rows[v * w];
    for (std::size_t u = 0; u < w; ++u) o[u] = std::min({c[u > 0 ? u - 1 : u], c[u], c[u + 1 < w ? u + 1 : u]});
  }
  near_.resize(cells_.size());
  const std::size_t last = cells_.size() - w;
  for (std::size_t k = 0; k < cells_.size(); ++k)
    near_[k] = std::min({rows[k >= w ? k - w : k], rows[k], rows[k < last ? k + w : k]});
  for (std::size_t k = 0; k < cells_.size(); ++k) {
    if (cells_[k] == kNone) cells_[k] = std::numeric_limits<float>::quiet_NaN();
    if (near_[k] == kNone) near_[k] = std::numeric_limits<float>::quiet_NaN();
  }
}

int VisibilityBuffer::cell(const Eigen::Vector3f& p, float& range) const {
  float az, el;
  return cell(p, range, az, el);
}

bool VisibilityBuffer::direction(const Eigen::Vector3f& d, float range, float& a, float& b) const {
  if (!planar_) {
    directionOf(d, axis_, a, b);
    return true;
  }
  const float t = d.dot(fwd_);
  if (t < 0.17f * range) return false;  // more than 80 deg off the view's direction
  a = d.dot(right_) / t, b = d.dot(up_) / t;
  return true;
}

int VisibilityBuffer::cell(const Eigen::Vector3f& p, float& range, float& az, float& el) const {
  const Eigen::Vector3f d = p - origin_;
  range = d.norm();
  if (cells_.empty() || !std::isfinite(range) || !direction(d, range, az, el)) return -1;
  const int u = int(std::floor((az - az0_) / bin_)), v = int(std::floor((el - el0_) / bin_));
  if (u < 0 || v < 0 || u >= cols_ || v >= rows_) return -1;
  return v * cols_ + u;
}

namespace {

enum PointState : std::uint8_t { kOut, kSelfHidden, kExplained, kViolated, kHidden, kUnknown };

/// What the sensor says about every `stride`-th point of `shape` posed by `pose` (`state`, one per
/// point; the others kOut). The model hides its own far side: a point farther than the nearest
/// model point of its direction (in cells as wide as the shape's voxel seen from its mean range) is
/// no visible point.
Verification classify(const VisibilityBuffer& buf, const ModelShape& shape, const FloorPose& pose,
                      const VerifyParams& params, std::vector<std::uint8_t>& state, std::size_t stride = 1) {
  Verification v;
  v.done = true;
  v.pose = pose;
  const float c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  v.front = Eigen::Vector2f(c * shape.front.x() - s * shape.front.y(), s * shape.front.x() + c * shape.front.y());
  const std::size_t n = shape.points.size();
  state.assign(n, kOut);
  struct Seen {
    float az, el, range;
    int cell;
    std::int64_t key;  // its coarse direction cell (self-occlusion)
    std::uint32_t i;
  };
  thread_local std::vector<Seen> seen;
  seen.clear();
  double mean_range = 0;
  for (std::size_t i = 0; i < n; i += stride) {
    Seen e{};
    e.i = std::uint32_t(i);
    e.cell = buf.cell(pose.apply(shape.points[i]), e.range, e.az, e.el);
    if (e.cell < 0) continue;  // out of the sensor's view
    mean_range += double(e.range);
    seen.push_back(e);
  }
  if (seen.empty()) return v;
  mean_range /= double(seen.size());
  const float self_bin = std::max(buf.bin(), 1.2f * kShapeVoxel / float(std::max(mean_range, 0.3)));
  // The model's own nearest range per coarse direction cell, on a grid over its directions.
  float a0 = 1e9f, b0 = 1e9f, a1 = -1e9f, b1 = -1e9f;
  for (const Seen& e : seen)
    a0 = std::min(a0, e.az), a1 = std::max(a1, e.az), b0 = std::min(b0, e.el), b1 = std::max(b1, e.el);
  const float inv = 1.0f / self_bin;
  const int cols = int((a1 - a0) * inv) + 1, rows = int((b1 - b0) * inv) + 1;
  if (std::size_t(cols) * std::size_t(rows) > 4 * seen.size() + 4096)
    return v;  // a model spread over the whole view: no evidence
  thread_local std::vector<float> nearest;
  nearest.assign(std::size_t(cols) * std::size_t(rows), std::numeric_limits<float>::infinity());
  for (Seen& e : seen) {
    e.key = std::int64_t(int((e.el - b0) * inv)) * cols + int((e.az - a0) * inv);
    float& m = nearest[std::size_t(e.key)];
    m = std::min(m, e.range);
  }
  for (const Seen& e : seen) {
    const float r = e.range;
    if (r > nearest[std::size_t(e.key)] + params.surface_tol + self_bin * r) {
      state[e.i] = kSelfHidden;
      continue;
    }
    ++v.visible;
    const float at = buf.rangeAt(e.cell), around = buf.nearestAround(e.cell);
    const float tol = params.surface_tol + kNoise * r * r + buf.bin() * r;
    const bool main = !shape.on_main.empty() && shape.on_main[e.i];
    if (std::abs(at - r) <= tol || std::abs(around - r) <= tol)
      state[e.i] = kExplained, ++v.explained, v.explained_main += main;
    else if (at < r - tol)
      state[e.i] = kHidden, ++v.hidden;
    else if (around > r + tol)
      state[e.i] = kViolated, ++v.violated, v.violated_main += main;  // and every neighbour
    else
      state[e.i] = kUnknown, ++v.unknown;  // no return here (nearer neighbours hide nothing of it)
  }
  return v;
}

/// classify without a sensor: every `stride`-th posed point is visible, explained when a point of
/// `near` is within `surface_tol` of it, else counted as no return; all stay candidates for the
/// alignment (state kHidden), as no ray says which of them the scan saw.
Verification classifyByFit(const GraphPoints& near, const ModelShape& shape, const FloorPose& pose,
                           const VerifyParams& params, std::vector<std::uint8_t>& state, std::size_t stride = 1) {
  Verification v;
  v.done = true, v.sensor = false;
  v.pose = pose;
  const float c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  v.front = Eigen::Vector2f(c * shape.front.x() - s * shape.front.y(), s * shape.front.x() + c * shape.front.y());
  state.assign(shape.points.size(), kOut);
  const float tol2 = params.surface_tol * params.surface_tol;
  for (std::size_t i = 0; i < shape.points.size(); i += stride) {
    const Eigen::Vector3f a = pose.apply(shape.points[i]);
    ++v.visible;
    float d2 = 0;
    if (near.tree->nearestWithin(a.data(), tol2, d2) >= 0) {
      state[i] = kExplained, ++v.explained;
      v.explained_main += !shape.on_main.empty() && shape.on_main[i];
    } else {
      state[i] = kHidden, ++v.unknown;
    }
  }
  return v;
}

float rank(const Verification& v, const VerifyParams& p) {
  return float(v.explained) - p.violation_weight * float(v.violated);
}

/// One alignment step: the floor rotation and shift (2D Procrustes) that bring the visible points
/// of `shape` posed by `pose` onto their nearest scene points within reach, composed with `pose`.
bool alignStep(const GraphPoints& near, const ModelShape& shape, const std::vector<std::uint8_t>& state,
               const VerifyParams& params, FloorPose& pose) {
  std::vector<std::pair<Eigen::Vector2f, Eigen::Vector2f>> pairs;
  const float reach2 = params.refine_reach * params.refine_reach;
  for (std::size_t i = 0; i < shape.points.size(); ++i) {
    if (state[i] != kExplained && state[i] != kViolated && state[i] != kHidden) continue;
    const Eigen::Vector3f a = pose.apply(shape.points[i]);
    float d2 = 0;
    const int k = near.tree->nearestWithin(a.data(), reach2, d2);
    if (k >= 0) pairs.emplace_back(a.head<2>(), near.points[std::size_t(k)].head<2>());
  }
  if (pairs.size() < 10) return false;
  Eigen::Vector2f ma = Eigen::Vector2f::Zero(), mb = Eigen::Vector2f::Zero();
  for (const auto& [a, b] : pairs) ma += a, mb += b;
  ma /= float(pairs.size()), mb /= float(pairs.size());
  float sxx = 0, sxy = 0;  // the rotation that best maps the a's onto the b's about their centroids
  for (const auto& [a, b] : pairs) {
    const Eigen::Vector2f da = a - ma, db = b - mb;
    sxx += da.dot(db);
    sxy += da.x() * db.y() - da.y() * db.x();
  }
  const float dyaw = std::atan2(sxy, sxx), c = std::cos(dyaw), s = std::sin(dyaw);
  const Eigen::Matrix2f r = (Eigen::Matrix2f() << c, -s, s, c).finished();
  // new(p) = r (old(p) - ma) + mb
  pose.yaw += dyaw;
  pose.t = r * (pose.t - ma) + mb;
  return true;
}

}  // namespace

GraphPoints graphPoints(const Cloud& scene, const std::vector<Component>& components, const std::vector<int>& which) {
  std::vector<Eigen::Vector3f> pts;
  for (int c : which)
    for (int i : components[std::size_t(c)].indices) pts.push_back(scene.points[std::size_t(i)]);
  GraphPoints g;
  g.points = thinned(pts, 0.5f * kShapeVoxel);
  g.tree = std::make_shared<detail::KdTree3>();
  g.tree->build(g.points.empty() ? nullptr : g.points.front().data(), g.points.size(), 3);
  return g;
}

Verification verifyPose(const VisibilityBuffer& buffer, const ModelShape& shape, const FloorPose& pose,
                        const VerifyParams& params) {
  if (buffer.empty() || shape.empty()) return {};
  std::vector<std::uint8_t> state;
  return classify(buffer, shape, pose, params, state);
}

std::vector<FloorPose> poseHypotheses(const OrientedBox& h, const OrientedBox& m) {
  std::vector<FloorPose> out;
  const Eigen::Vector2f cs = h.center.head<2>(), cm = m.center.head<2>();
  const float cy = std::cos(h.yaw), sy = std::sin(h.yaw);
  const Eigen::Vector2f ax(cy, sy), ay(-sy, cy);  // the scene box's axes
  for (int k = 0; k < 4; ++k) {
    FloorPose p;
    p.yaw = h.yaw - m.yaw + float(k) * float(M_PI / 2);
    const float c = std::cos(p.yaw), s = std::sin(p.yaw);
    const Eigen::Vector2f rc(c * cm.x() - s * cm.y(), s * cm.x() + c * cm.y());
    // The model's half extents along the scene box's axes (a quarter turn swaps them).
    const float ex = 0.5f * (k % 2 ? m.size.y() : m.size.x()), ey = 0.5f * (k % 2 ? m.size.x() : m.size.y());
    p.t = cs - rc;
    out.push_back(p);
    for (float a : {-1.0f, 1.0f})
      for (float b : {-1.0f, 1.0f}) {
        FloorPose q = p;
        q.t += ax * (a * (0.5f * h.size.x() - ex)) + ay * (b * (0.5f * h.size.y() - ey));
        out.push_back(q);
      }
  }
  return out;
}

void countIntruding(const GraphPoints& near, const ModelShape& shape, const FloorPose& pose, Verification& v) {
  v.inside = v.intruding = 0;
  const ModelShape::Volume& vol = shape.volume;
  if (vol.empty()) return;
  // Scene to model frame: the pose's inverse (a floor rotation and shift, and dz).
  const float c = std::cos(pose.yaw), s = std::sin(pose.yaw), inv = 1.0f / kShapeVoxel;
  const float z_lo = kFloorThreshold + kShapeVoxel;  // above the floor band and the legs' feet
  for (const Eigen::Vector3f& q : near.points) {
    const float x = q.x() - pose.t.x(), y = q.y() - pose.t.y(), z = q.z() - pose.dz;
    const float mx = c * x + s * y, my = -s * x + c * y;
    const int a = int(std::floor((mx - vol.lo.x()) * inv)), b = int(std::floor((my - vol.lo.y()) * inv)),
              k = int(std::floor((z - vol.lo.z()) * inv));
    if (z < z_lo || a < 0 || b < 0 || k < 0 || a >= vol.nx || b >= vol.ny || k >= vol.nz - 1)
      continue;  // below its top cell
    if (!vol.foot[std::size_t(b) * std::size_t(vol.nx) + std::size_t(a)]) continue;
    ++v.inside;
    v.intruding +=
        !vol.near[(std::size_t(k) * std::size_t(vol.ny) + std::size_t(b)) * std::size_t(vol.nx) + std::size_t(a)];
  }
}

namespace {

/// The pose search shared by verifyModel and fitModel: the hypotheses ranked by `count` on every
/// fourth point, the best counted on all and refined against `near` while its rank improves, and
/// what intrudes into it.
template <class Count>
Verification bestPose(const GraphPoints& near, const Component& h, const ModelShape& shape, const VerifyParams& params,
                      Count count) {
  std::vector<FloorPose> hyps = poseHypotheses(h.box, shape.main_box);
  // The main surfaces brought together in height, by at most the main node's uncertainty ε: the
  // model says its main surface may be that far off (a piece of another design, the sensor's
  // noise), and a model's seat a few centimetres above the scene's would be seen through wherever
  // the sensor looks down on it. No further: a piece stands on the floor.
  const float eps = params.align_height ? std::max(shape.main_height_eps, 0.0f) : 0.0f;
  for (FloorPose& pose : hyps) pose.dz = std::clamp(h.height - shape.main_height, -eps, eps);
  std::vector<std::uint8_t> state, best_state;
  Verification best;
  for (const FloorPose& pose : hyps) {
    Verification v = count(pose, state, 4);
    if (!best.done || rank(v, params) > rank(best, params)) best = v;
  }
  best = count(best.pose, best_state, 1);
  for (int it = 0; it < params.refine_iterations && near.tree && !near.tree->empty(); ++it) {
    FloorPose pose = best.pose;
    if (!alignStep(near, shape, best_state, params, pose)) break;
    Verification v = count(pose, state, 1);
    if (rank(v, params) <= rank(best, params)) break;
    best = v, best_state = state;
  }
  best.hypotheses = int(hyps.size());
  countIntruding(near, shape, best.pose, best);
  return best;
}

}  // namespace

Verification verifyModel(const VisibilityBuffer& buffer, const GraphPoints& near, const Component& h,
                         const ModelShape& shape, const VerifyParams& params) {
  if (buffer.empty() || shape.empty()) return {};
  return bestPose(near, h, shape, params,
                  [&](const FloorPose& pose, std::vector<std::uint8_t>& state, std::size_t stride) {
                    return classify(buffer, shape, pose, params, state, stride);
                  });
}

Verification fitModel(const GraphPoints& near, const Component& h, const ModelShape& shape,
                      const VerifyParams& params) {
  if (shape.empty() || !near.tree || near.tree->empty()) return {};
  return bestPose(near, h, shape, params,
                  [&](const FloorPose& pose, std::vector<std::uint8_t>& state, std::size_t stride) {
                    return classifyByFit(near, shape, pose, params, state, stride);
                  });
}

}  // namespace fg
