// Levelling: bring a cloud into the method's world frame (z up, floor at z = 0, metres).
// METHOD.md "Frames and units"; thesis §4.1 (height histograms need gravity-aligned clouds).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "furnigraph/cloud.h"
#include "furnigraph/params.h"
#include "furnigraph/progress.h"

namespace fg {

enum class LevelMode {
  Auto,   ///< apply VIEWPOINT; keep a cloud that is already level, level one that is not
  Force,  ///< apply VIEWPOINT, then always re-estimate the floor and level on it
  Off     ///< apply VIEWPOINT only
};

/// The axis that points up (roughly) before levelling, used as the floor's prior.
enum class UpPrior {
  Sensor,  ///< the sensor's own up axis: -y of its optical frame, carried through VIEWPOINT
  PosX,
  NegX,
  PosY,
  NegY,
  PosZ,
  NegZ
};

struct LevelParams {
  LevelMode mode = LevelMode::Auto;   ///< see LevelMode
  UpPrior up = UpPrior::Sensor;       ///< prior for the floor normal
  float voxel = 0.03f;                ///< [m] leaf of the downsampled copy RANSAC runs on
  float distance_threshold = 0.02f;   ///< [m] RANSAC inlier distance to the plane
  float max_prior_angle_deg = 45.0f;  ///< [deg] floor normal at most this far from the up prior
  float min_floor_fraction = 0.02f;   ///< share of the downsampled points the floor must hold
  int max_planes = 8;                 ///< planes extracted before choosing the floor
  int ransac_iterations = 400;        ///< RANSAC iterations per plane
  float level_tolerance = 0.02f;      ///< [m] a floor this close to z = 0 ...
  float level_tolerance_deg = 2.0f;   ///< [deg] ... and this close to +z counts as level
  float max_below_fraction = 0.05f;   ///< share of points allowed below the floor (noise)

  static std::vector<ParamSpec> describe();
};

/// One plane RANSAC found and why it was or was not taken as the floor.
struct FloorCandidate {
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();  ///< unit, oriented along the up prior
  float offset = 0.0f;                                ///< plane: normal . x + offset = 0 (frame after VIEWPOINT)
  std::size_t inliers = 0;                            ///< on the downsampled copy
  float angle_to_prior_deg = 0.0f;
  float below_fraction = 0.0f;  ///< share of points below the plane
  bool chosen = false;
  std::string verdict;  ///< "floor", "points below it", ...
};

struct LevelResult {
  Eigen::Isometry3f transform = Eigen::Isometry3f::Identity();  ///< applied to the input points
  bool viewpoint_applied = false;
  bool was_level = false;  ///< the cloud (after VIEWPOINT) already had its floor at z = 0
  bool levelled = false;   ///< a floor was estimated and the cloud rotated/translated onto it
  bool floor_found = false;
  Eigen::Vector3f up_prior = Eigen::Vector3f::UnitZ();
  float tilt_deg = 0.0f;      ///< angle of the floor normal to +z before levelling
  float floor_height = 0.0f;  ///< [m] floor plane's offset from the origin along its normal, before levelling
  Eigen::Vector3f floor_center = Eigen::Vector3f::Zero();  ///< centroid of the floor points, before levelling
  std::size_t floor_points = 0;                            ///< full-resolution points within the threshold of the floor
  std::size_t downsampled_points = 0;
  std::vector<FloorCandidate> candidates;
  double time_ms = 0.0;
  std::string summary;  ///< one readable sentence: what was done
  /// Why the floor found may not be the floor (kPlausibleHeight): the sensor more than that above
  /// it, or a tenth of the points. Empty when it is plausible, or no floor was found.
  std::vector<std::string> warnings;
};

/// [m] no room is higher, and no sensor looking at furniture: a floor found with the sensor or a
/// tenth of the points further above it is likely a wall, or a table top seen from below
/// (LevelResult::warnings).
constexpr float kPlausibleHeight = 3.0f;

/// Estimates the levelling transform of `cloud` without changing it. Throws InputError (naming
/// `source`) when a floor is needed and none is found.
LevelResult estimateLevel(const Cloud& cloud, const LevelParams& params = {}, const std::string& source = {},
                          Progress* progress = nullptr);

/// Levels `cloud` in place (its VIEWPOINT becomes the identity) and returns what was done.
LevelResult levelCloud(Cloud& cloud, const LevelParams& params = {}, const std::string& source = {},
                       Progress* progress = nullptr);

/// True when the cloud, as it is, has a floor within the tolerances of z = 0 / +z (no VIEWPOINT
/// applied). Cheap check used by `info`.
struct LevelCheck {
  bool level = false;
  bool marked = false;  ///< level because the file says so (Cloud::known_level): no level floor was found
  bool floor_found = false;
  float tilt_deg = 0.0f;
  float floor_height = 0.0f;  ///< [m] z of the floor points' centroid
};
LevelCheck checkLevel(const Cloud& cloud, const LevelParams& params = {});

}  // namespace fg
