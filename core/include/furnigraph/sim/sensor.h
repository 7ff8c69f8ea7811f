// A virtual RGB-D sensor: a pinhole camera ray cast with Embree, Kinect v1 by default, with a
// noise model that matches the sensor (axial sigma(z) = 0.0012 + 0.0019 (z - 0.4)^2 m, Nguyen,
// Izadi, Lovell 2012; lateral jitter; disparity quantisation; missing returns at grazing angles
// and in the IR projector's shadow along depth edges), deterministic from a seed.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "furnigraph/cloud.h"
#include "furnigraph/params.h"
#include "furnigraph/sim/mesh.h"

namespace fg::sim {

struct SensorParams {
  int width = 640;                   ///< [px]
  int height = 480;                  ///< [px]
  double fx = 525.0;                 ///< [px]
  double fy = 525.0;                 ///< [px]
  double cx = 319.5;                 ///< [px]
  double cy = 239.5;                 ///< [px]
  float min_range = 0.5f;            ///< [m] closer returns are missing
  float max_range = 4.5f;            ///< [m] farther returns are missing
  bool noise = true;                 ///< false: exact depth, no dropouts (noise-free mode)
  float axial_a = 0.0012f;           ///< [m] sigma(z) = a + b (z - z0)^2
  float axial_b = 0.0019f;           ///< [1/m]
  float axial_z0 = 0.4f;             ///< [m]
  float lateral_sigma_px = 0.4f;     ///< [px] jitter of the ray through each pixel
  float disparity_step_px = 0.125f;  ///< [px] Kinect disparity resolution (1/8 px)
  float baseline = 0.075f;           ///< [m] IR projector to camera, along +x (quantisation, shadows)
  float grazing_start_deg = 75.0f;   ///< [deg] returns start to go missing at this incidence
  float grazing_end_deg = 88.0f;     ///< [deg] and are all missing beyond it
  float shadow_drop = 0.9f;          ///< probability a pixel in the projector's shadow is missing
  bool color = true;                 ///< shade an RGB colour per object
  /// Time-of-flight mixing at depth edges: the share of pixels on a depth step (a 4-neighbour
  /// more than `flying_edge` farther) whose return mixes the two depths (flying pixels). 0: none.
  float flying_pixels = 0.0f;
  float flying_edge = 0.1f;         ///< [m] depth step that makes a flying pixel
  std::string profile = "kinect1";  ///< the profile these values came from (ground truth)

  static std::vector<ParamSpec> describe();
};

/// The sensor profiles: "kinect1" (the defaults above: structured light, 640x480) and "tof", a
/// time-of-flight camera like Kinect v2 (512x424, fx = fy = 365 px; axial sigma 1.5 mm + 0.25 mm/m^2
/// (z - 0.5 m)^2 after Fankhauser et al. 2015; no disparity steps and no projector shadow, the
/// emitter sits beside the lens; 30 % flying pixels on depth steps over 10 cm; range 0.5-6 m).
/// InputError for another name.
SensorParams sensorProfile(const std::string& name);
std::vector<std::string> sensorProfileNames();

/// Kinect's axial noise for depth z (metres).
inline float axialSigma(const SensorParams& p, float z) {
  return p.axial_a + p.axial_b * (z - p.axial_z0) * (z - p.axial_z0);
}

/// A pose for the sensor's optical frame (z forward, x right, y down) at `eye` looking at `target`.
Eigen::Isometry3f lookAt(const Eigen::Vector3f& eye, const Eigen::Vector3f& target);

/// One object of a world to render.
struct WorldObject {
  std::uint32_t id = 0;  ///< written to the label field / id image (0 = no object)
  TriangleMesh mesh;     ///< in world coordinates
  std::uint32_t color = 0xFFB0B0B0u;
};

struct RenderResult {
  Cloud cloud;  ///< organized, optical frame, NaN = no return, label = object id, VIEWPOINT = given pose
  std::map<std::uint32_t, std::size_t> pixels;  ///< returns per object id
  double time_ms = 0.0;
};

/// Builds the Embree scene once; render() may then be called for many poses.
class Renderer {
 public:
  explicit Renderer(const std::vector<WorldObject>& objects);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Renders from `true_pose` (optical frame -> world). The cloud's VIEWPOINT is `given_pose`
  /// (the pose a robot believes, e.g. with a localisation error); the true one goes to the
  /// ground truth. Deterministic in `seed`.
  RenderResult render(const Eigen::Isometry3f& true_pose, const Eigen::Isometry3f& given_pose,
                      const SensorParams& params, std::uint64_t seed) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fg::sim
