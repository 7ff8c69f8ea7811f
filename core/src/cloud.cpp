#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <Eigen/Eigenvalues>

#include "furnigraph/cloud.h"

namespace fg {

Eigen::Isometry3f Pose::matrix() const {
  Eigen::Isometry3f m = Eigen::Isometry3f::Identity();
  m.linear() = rotation.normalized().toRotationMatrix();
  m.translation() = translation;
  return m;
}

Pose Pose::fromMatrix(const Eigen::Isometry3f& m) {
  Pose p;
  p.translation = m.translation();
  p.rotation = Eigen::Quaternionf(m.rotation()).normalized();
  return p;
}

bool Pose::isIdentity(float tolerance) const {
  // q and -q are the same rotation.
  const float w = std::abs(rotation.normalized().w());
  return translation.norm() <= tolerance && 1.0f - w <= tolerance;
}

CloudStats computeStats(const Cloud& cloud) {
  CloudStats s;
  s.points = cloud.size();
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  for (const auto& p : cloud.points) {
    if (!p.allFinite()) continue;
    ++s.finite;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  if (s.finite) {
    s.min = lo;
    s.max = hi;
  }
  return s;
}

void transformPoints(Cloud& cloud, const Eigen::Isometry3f& t) {
  if (t.matrix() == Eigen::Matrix4f::Identity()) return;  // exactly: a 0.01 mm correction is a move
  for (auto& p : cloud.points)
    if (p.allFinite()) p = t * p;
  cloud.origin = t * cloud.origin;
  cloud.known_level = false;
}

Eigen::Isometry3f applyViewpoint(Cloud& cloud) {
  const Eigen::Isometry3f t = cloud.viewpoint.matrix();
  if (!cloud.viewpoint.isIdentity()) transformPoints(cloud, t), cloud.sensor_at_origin = true;
  cloud.viewpoint = Pose{};
  return t;
}

Cloud finitePoints(const Cloud& cloud) {
  Cloud out;
  out.viewpoint = cloud.viewpoint;
  out.origin = cloud.origin;
  out.fields = cloud.fields;
  out.known_level = cloud.known_level;
  out.sensor_at_origin = cloud.sensorKnown();  // an organized cloud's origin stays its sensor's
  out.points.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!cloud.points[i].allFinite()) continue;
    out.points.push_back(cloud.points[i]);
    if (cloud.hasColor()) out.rgb.push_back(cloud.rgb[i]);
    if (cloud.hasLabel()) out.label.push_back(cloud.label[i]);
  }
  out.width = std::uint32_t(out.points.size());
  out.height = 1;
  return out;
}

namespace {

std::string metres(double m) {
  char buf[64];
  if (m >= 1000.0)
    std::snprintf(buf, sizeof buf, "%.0f km", m / 1000.0);
  else if (m >= 10.0)
    std::snprintf(buf, sizeof buf, "%.0f m", m);
  else
    std::snprintf(buf, sizeof buf, "%.2f m", m);
  return buf;
}

}  // namespace

std::string geometryProblem(const Cloud& cloud) {
  constexpr double kFlat = 0.01;      // [m] "on" a spot, line or plane
  constexpr double kRoom = 100.0;     // [m] the bulk of a scene spans less
  constexpr double kOutlier = 500.0;  // [m] no sensor of this kind sees that far
  // Pass 1: centroid and covariance (double: a million points 1 km out keep their digits).
  std::size_t n = 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : cloud.points)
    if (p.allFinite()) mean += p.cast<double>(), ++n;
  if (n == 0) return "no finite points";
  mean /= double(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : cloud.points)
    if (p.allFinite()) {
      const Eigen::Vector3d d = p.cast<double>() - mean;
      cov.noalias() += d * d.transpose();
    }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov / double(n));
  const Eigen::Vector3d line = es.eigenvectors().col(2), normal = es.eigenvectors().col(0);
  // Pass 2: farthest distances from the centroid, the principal line and the principal plane.
  double spot = 0, off_line = 0, off_plane = 0;
  std::size_t far_index = 0;
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    const auto& p = cloud.points[i];
    if (!p.allFinite()) continue;
    const Eigen::Vector3d d = p.cast<double>() - mean;
    const double r = d.squaredNorm();
    if (r > spot) spot = r, far_index = i;
    off_line = std::max(off_line, (d - d.dot(line) * line).squaredNorm());
    off_plane = std::max(off_plane, std::abs(d.dot(normal)));
  }
  spot = std::sqrt(spot);
  off_line = std::sqrt(off_line);
  const std::string count = std::to_string(n) + " finite point" + (n == 1 ? "" : "s");
  if (spot < kFlat) return "all " + count + " lie in the same spot (within 1 cm): nothing to level or extract";
  if (off_line < kFlat) return "all " + count + " lie on one line (within 1 cm): no floor, no furniture";
  if (off_plane < kFlat)
    return "all " + count + " lie on one plane (within 1 cm): a bare floor or wall, nothing stands on it";
  // The bulk's extent: 0.5 % and 99.5 % quantiles per axis on an even sample of at most 100,000 points.
  const std::size_t stride = std::max<std::size_t>(1, cloud.points.size() / 100000);
  std::vector<float> axis[3];
  for (std::size_t i = 0; i < cloud.points.size(); i += stride)
    if (cloud.points[i].allFinite())
      for (int c = 0; c < 3; ++c) axis[c].push_back(cloud.points[i][c]);
  double bulk = 0;
  for (auto& a : axis) {
    if (a.empty()) continue;
    const auto lo = a.begin() + std::ptrdiff_t(0.005 * double(a.size()));
    const auto hi = a.begin() + std::ptrdiff_t(0.995 * double(a.size() - 1));
    std::nth_element(a.begin(), lo, a.end());
    const float vlo = *lo;
    std::nth_element(a.begin(), hi, a.end());
    bulk = std::max(bulk, double(*hi) - double(vlo));
  }
  if (bulk > kRoom) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.0f", bulk);
    return std::string("the points span ") + buf +
           " units across, where a room spans a few metres: FurniGraph works in metres (millimetres? scale by 0.001)";
  }
  if (spot > kOutlier)
    return "point " + std::to_string(far_index) + " lies " + metres(spot) +
           " from the centre of the rest (which span " + metres(bulk) + "): far outliers; crop the cloud";
  return {};
}

}  // namespace fg
