// The point cloud type of FurniGraph's core: plain arrays, cheap to include.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace fg {

/// A rigid pose. For a cloud's VIEWPOINT (PCL's convention) it is the sensor's pose in the world
/// frame: points are stored in the sensor frame and applying the pose gives world coordinates.
struct Pose {
  Eigen::Vector3f translation = Eigen::Vector3f::Zero();
  Eigen::Quaternionf rotation = Eigen::Quaternionf::Identity();

  Eigen::Isometry3f matrix() const;
  static Pose fromMatrix(const Eigen::Isometry3f& m);
  bool isIdentity(float tolerance = 1e-6f) const;
};

/// A point cloud. Organized clouds (height > 1) keep their grid and mark missing returns with NaN.
struct Cloud {
  std::uint32_t width = 0;
  std::uint32_t height = 1;
  std::vector<Eigen::Vector3f> points;  ///< metres; NaN in all three = no return
  std::vector<std::uint32_t> rgb;       ///< empty, or one 0xAARRGGBB per point (PCL's rgb/rgba layout)
  std::vector<std::uint32_t> label;     ///< empty, or one label per point (e.g. the simulator's object id)
  Pose viewpoint;                       ///< sensor pose in the world frame (PCD VIEWPOINT)
  /// The sensor's position in the points' frame: 0 as read; transformPoints moves it with the
  /// points (after levelCloud it is where the sensor stood in the levelled frame).
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  std::vector<std::string> fields;  ///< field names as found in the file (x y z rgb ...)
  /// The file says its points are level (z up, floor at z = 0) though they hold no floor to find:
  /// FurniGraph marks so the merged object clouds it writes (`# furnigraph level` in a PCD header,
  /// `comment furnigraph level` in a PLY's). levelCloud's auto mode keeps such a cloud as it is;
  /// transformPoints by anything but the identity clears the mark.
  bool known_level = false;
  /// `origin` is where the one sensor of an unorganized cloud stood: the cloud had a VIEWPOINT
  /// other than the identity when it was levelled (applyViewpoint, levelCloud), or a caller says so.
  /// An organized cloud's origin is its sensor's anyway (sensorKnown()).
  bool sensor_at_origin = false;

  std::size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
  bool organized() const { return height > 1; }
  /// The sensor's position is `origin`: the pixel grid is one sensor's, or sensor_at_origin.
  bool sensorKnown() const { return organized() || sensor_at_origin; }
  bool hasColor() const { return !rgb.empty(); }
  bool hasLabel() const { return !label.empty(); }
};

inline bool isFinite(const Eigen::Vector3f& p) {
  return p.allFinite();
}

struct CloudStats {
  std::size_t points = 0;
  std::size_t finite = 0;
  Eigen::Vector3f min = Eigen::Vector3f::Zero();  ///< of the finite points
  Eigen::Vector3f max = Eigen::Vector3f::Zero();
};
CloudStats computeStats(const Cloud& cloud);

/// Applies `t` to every finite point (NaNs stay NaN) and to `origin`. Does not touch the viewpoint.
void transformPoints(Cloud& cloud, const Eigen::Isometry3f& t);

/// Brings the points into the world frame by applying the VIEWPOINT, which becomes the identity.
/// Returns the transform that was applied.
Eigen::Isometry3f applyViewpoint(Cloud& cloud);

/// A copy with only the finite points (unorganized; colour and label kept).
Cloud finitePoints(const Cloud& cloud);

/// Why a well-formed cloud is of no use to the method (docs/RELIABILITY.md), or "" when it is usable:
/// every point in one spot (within 1 cm), on one straight line or on one plane (within 1 cm: a bare
/// floor or wall, nothing standing on it), coordinates that span more than 100 m (millimetres rather
/// than metres?) or single points farther than 500 m from the rest. Two passes over the points.
std::string geometryProblem(const Cloud& cloud);

}  // namespace fg
