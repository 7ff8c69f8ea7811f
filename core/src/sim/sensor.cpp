// The virtual RGB-D sensor: Embree ray casting + the Kinect v1 noise model.
#include "furnigraph/sim/sensor.h"

#include <chrono>
#include <cmath>
#include <limits>

#include <embree3/rtcore.h>

#include "furnigraph/error.h"

namespace fg::sim {

std::vector<ParamSpec> SensorParams::describe() {
  ParamTable<SensorParams> t;
  t.integer("width", &SensorParams::width, "px", 16, 4096, "image width")
      .integer("height", &SensorParams::height, "px", 16, 4096, "image height")
      .real("fx", &SensorParams::fx, "px", 1, 1e5, "focal length x")
      .real("fy", &SensorParams::fy, "px", 1, 1e5, "focal length y")
      .real("cx", &SensorParams::cx, "px", -1e4, 1e4, "principal point x")
      .real("cy", &SensorParams::cy, "px", -1e4, 1e4, "principal point y")
      .real("min-range", &SensorParams::min_range, "m", 0, 100, "closer returns are missing")
      .real("max-range", &SensorParams::max_range, "m", 0.1, 100, "farther returns are missing")
      .boolean("noise", &SensorParams::noise, "Kinect noise and dropouts (false: noise-free)")
      .real("axial-a", &SensorParams::axial_a, "m", 0, 1, "axial noise sigma(z) = a + b (z - z0)^2")
      .real("axial-b", &SensorParams::axial_b, "1/m", 0, 1, "see axial-a")
      .real("axial-z0", &SensorParams::axial_z0, "m", 0, 10, "see axial-a")
      .real("lateral-sigma", &SensorParams::lateral_sigma_px, "px", 0, 5, "jitter of each pixel's ray")
      .real("disparity-step", &SensorParams::disparity_step_px, "px", 0, 1, "disparity resolution (0 = none)")
      .real("baseline", &SensorParams::baseline, "m", 0.001, 1, "IR projector offset along +x")
      .real("grazing-start", &SensorParams::grazing_start_deg, "deg", 0, 90,
            "incidence where returns start to go missing")
      .real("grazing-end", &SensorParams::grazing_end_deg, "deg", 0, 90, "incidence beyond which all are missing")
      .real("shadow-drop", &SensorParams::shadow_drop, "", 0, 1,
            "probability a pixel in the projector's shadow is missing")
      .boolean("color", &SensorParams::color, "shade an RGB colour per object")
      .real("flying-pixels", &SensorParams::flying_pixels, "", 0, 1,
            "share of pixels on a depth step whose return mixes both depths (time-of-flight)")
      .real("flying-edge", &SensorParams::flying_edge, "m", 0.01, 10, "depth step that makes a flying pixel");
  return t.specs();
}

SensorParams sensorProfile(const std::string& name) {
  SensorParams p;
  if (name == "kinect1") return p;
  if (name != "tof") throw InputError("--profile", "unknown sensor profile '" + name + "' (kinect1 or tof)");
  p.profile = "tof";
  p.width = 512;
  p.height = 424;
  p.fx = p.fy = 365.0;
  p.cx = 255.5;
  p.cy = 211.5;
  p.min_range = 0.5f;
  p.max_range = 6.0f;
  p.axial_a = 0.0015f;
  p.axial_b = 0.00025f;
  p.axial_z0 = 0.5f;
  p.lateral_sigma_px = 0.3f;
  p.disparity_step_px = 0.0f;
  p.shadow_drop = 0.0f;
  p.grazing_start_deg = 78.0f;
  p.grazing_end_deg = 88.0f;
  p.flying_pixels = 0.3f;
  p.flying_edge = 0.1f;
  return p;
}

std::vector<std::string> sensorProfileNames() {
  return {"kinect1", "tof"};
}

Eigen::Isometry3f lookAt(const Eigen::Vector3f& eye, const Eigen::Vector3f& target) {
  const Eigen::Vector3f z = (target - eye).normalized();  // forward
  Eigen::Vector3f x = z.cross(Eigen::Vector3f::UnitZ());  // right (world up is +z)
  if (x.norm() < 1e-6f) x = Eigen::Vector3f::UnitX();
  x.normalize();
  const Eigen::Vector3f y = z.cross(x);  // down
  Eigen::Isometry3f t = Eigen::Isometry3f::Identity();
  t.linear().col(0) = x;
  t.linear().col(1) = y;
  t.linear().col(2) = z;
  t.translation() = eye;
  return t;
}

struct Renderer::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<std::uint32_t> ids;     // geomID -> object id
  std::vector<std::uint32_t> colors;  // geomID -> colour
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

Renderer::Renderer(const std::vector<WorldObject>& objects) : impl_(std::make_unique<Impl>()) {
  impl_->device = rtcNewDevice("threads=1");
  if (!impl_->device) throw Error("", "cannot create the Embree device");
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  for (const WorldObject& o : objects) {
    if (o.mesh.triangles.empty()) continue;
    RTCGeometry g = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), o.mesh.vertices.size()));
    for (std::size_t i = 0; i < o.mesh.vertices.size(); ++i)
      for (int k = 0; k < 3; ++k) v[3 * i + std::size_t(k)] = o.mesh.vertices[i][k];
    auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                             3 * sizeof(unsigned), o.mesh.triangles.size()));
    for (std::size_t i = 0; i < o.mesh.triangles.size(); ++i)
      for (int k = 0; k < 3; ++k) t[3 * i + std::size_t(k)] = unsigned(o.mesh.triangles[i][k]);
    rtcCommitGeometry(g);
    const unsigned gid = rtcAttachGeometry(impl_->scene, g);
    rtcReleaseGeometry(g);
    if (impl_->ids.size() <= gid) {
      impl_->ids.resize(gid + 1, 0);
      impl_->colors.resize(gid + 1, 0);
    }
    impl_->ids[gid] = o.id;
    impl_->colors[gid] = o.color;
  }
  rtcCommitScene(impl_->scene);
}

Renderer::~Renderer() = default;

namespace {

/// A small, fast, fully specified generator (splitmix64 + Box-Muller): the same numbers on every
/// platform and standard library, unlike std::normal_distribution.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  float uniform() { return float(next() >> 40) * (1.0f / 16777216.0f); }  ///< [0, 1)
  float normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const float u1 = (float(next() >> 40) + 1.0f) * (1.0f / 16777217.0f);  // (0, 1)
    const float u2 = uniform();
    const float r = std::sqrt(-2.0f * std::log(u1)), a = 2.0f * float(M_PI) * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }

 private:
  std::uint64_t state_;
  float spare_ = 0.0f;
  bool has_spare_ = false;
};

/// Time-of-flight flying pixels: a pixel whose 4-neighbour lies more than `flying_edge` farther
/// integrates both surfaces; with probability `flying_pixels` its depth becomes a mix of the two
/// (uniform between them), on its own ray. Decided on the depths before any change.
void addFlyingPixels(Cloud& c, const SensorParams& p, Rng& rng) {
  const int w = int(c.width), h = int(c.height);
  std::vector<float> z(c.points.size());
  for (std::size_t i = 0; i < z.size(); ++i) z[i] = c.points[i].z();  // NaN where no return
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const std::size_t i = std::size_t(v) * std::size_t(w) + std::size_t(u);
      if (!std::isfinite(z[i])) continue;
      float far = -1.0f;
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        const int uu = u + du[k], vv = v + dv[k];
        if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
        const float zn = z[std::size_t(vv) * std::size_t(w) + std::size_t(uu)];
        if (std::isfinite(zn) && zn - z[i] > p.flying_edge) far = std::max(far, zn);
      }
      if (far < 0 || rng.uniform() >= p.flying_pixels) continue;
      c.points[i] *= (z[i] + rng.uniform() * (far - z[i])) / z[i];
    }
}

/// What every ray of one render shares: the sensor's pose, the projector, the noise's constants.
struct RaySetup {
  Eigen::Matrix3f R;
  Eigen::Vector3f eye, projector;
  float bf;  ///< disparity (px) = bf / z
  float cos_start, cos_end;
  bool jitter;
};

/// One 4x4 tile of pixels' rays in Embree's 16-wide packets (neighbouring pixels' rays are
/// coherent, which is what packets are fast at), with the shadow rays to the projector.
struct TileRays {
  alignas(64) RTCRayHit16 rh;
  alignas(64) RTCRay16 sh;
  alignas(64) int valid[16];
  alignas(64) int shadow_valid[16];
  int pu[16], pv[16];
  float depth[16], cosi[16];  ///< depth < 0: no return
};

/// The tile's primary rays from the eye through its pixels (jittered by lateral_sigma_px).
void primaryRays(const RaySetup& s, const SensorParams& p, Rng& rng, int tx, int ty, TileRays& t) {
  for (int k = 0; k < 16; ++k) {
    const int u = tx + (k & 3), v = ty + (k >> 2);
    t.pu[k] = u;
    t.pv[k] = v;
    t.valid[k] = (u < p.width && v < p.height) ? -1 : 0;
    float ju = 0, jv = 0;
    if (s.jitter && t.valid[k]) {
      ju = p.lateral_sigma_px * rng.normal();
      jv = p.lateral_sigma_px * rng.normal();
    }
    // Not normalised (optical z = 1): the hit distance t is then the optical depth z.
    const Eigen::Vector3f d = s.R * Eigen::Vector3f(float((double(float(u) + ju) - p.cx) / p.fx),
                                                    float((double(float(v) + jv) - p.cy) / p.fy), 1.0f);
    RTCRayHit16& rh = t.rh;
    rh.ray.org_x[k] = s.eye.x();
    rh.ray.org_y[k] = s.eye.y();
    rh.ray.org_z[k] = s.eye.z();
    rh.ray.dir_x[k] = d.x();
    rh.ray.dir_y[k] = d.y();
    rh.ray.dir_z[k] = d.z();
    rh.ray.tnear[k] = 0.0f;
    rh.ray.tfar[k] = p.max_range * 1.5f;
    rh.ray.mask[k] = 0xFFFFFFFFu;
    rh.ray.flags[k] = 0;
    rh.ray.time[k] = 0;
    rh.ray.id[k] = unsigned(k);
    rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
  }
}

/// The hits' depths (t.depth), missing returns at grazing incidence dropped, and the shadow rays
/// to the projector (the IR projector must see the point too: shadows along depth edges). Returns
/// whether any shadow ray is to be cast.
bool hitDepths(const RaySetup& s, const SensorParams& p, Rng& rng, TileRays& t) {
  bool any_shadow = false;
  for (int k = 0; k < 16; ++k) {
    t.shadow_valid[k] = 0;
    t.depth[k] = -1.0f;
    if (!t.valid[k] || t.rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
    const float z = t.rh.ray.tfar[k];
    if (z < p.min_range || z > p.max_range) continue;
    const Eigen::Vector3f d(t.rh.ray.dir_x[k], t.rh.ray.dir_y[k], t.rh.ray.dir_z[k]);
    const Eigen::Vector3f ng(t.rh.hit.Ng_x[k], t.rh.hit.Ng_y[k], t.rh.hit.Ng_z[k]);
    t.cosi[k] = std::abs(ng.normalized().dot(d.normalized()));
    if (p.noise) {
      if (t.cosi[k] < s.cos_end) continue;
      if (t.cosi[k] < s.cos_start && rng.uniform() < (s.cos_start - t.cosi[k]) / (s.cos_start - s.cos_end)) continue;
    }
    if (p.noise && p.shadow_drop > 0) {
      const Eigen::Vector3f hit = s.eye + z * d, to = s.projector - hit;
      RTCRay16& sh = t.sh;
      sh.org_x[k] = hit.x();
      sh.org_y[k] = hit.y();
      sh.org_z[k] = hit.z();
      sh.dir_x[k] = to.x();
      sh.dir_y[k] = to.y();
      sh.dir_z[k] = to.z();
      sh.tnear[k] = 1e-3f;
      sh.tfar[k] = 0.999f;
      sh.mask[k] = 0xFFFFFFFFu;
      sh.flags[k] = 0;
      sh.time[k] = 0;
      sh.id[k] = unsigned(k);
      t.shadow_valid[k] = -1;
      any_shadow = true;
    }
    t.depth[k] = z;
  }
  return any_shadow;
}

/// The tile's returns into the cloud: shadowed ones dropped, axial noise (Nguyen et al. 2012) and
/// disparity quantisation added, back-projected through the pixel centre (the jitter becomes
/// lateral error), with their object's id and shaded colour.
void storeReturns(const RaySetup& s, const SensorParams& p, Rng& rng, const TileRays& t,
                  const std::vector<std::uint32_t>& ids, const std::vector<std::uint32_t>& colors, RenderResult& r) {
  Cloud& c = r.cloud;
  for (int k = 0; k < 16; ++k) {
    float z = t.depth[k];
    if (z < 0) continue;
    if (p.noise) {
      if (t.shadow_valid[k] && t.sh.tfar[k] < 0 && rng.uniform() < p.shadow_drop) continue;  // tfar = -inf: occluded
      z += axialSigma(p, z) * rng.normal();
      if (p.disparity_step_px > 0 && z > 0) {
        const float disp = std::round(s.bf / z / p.disparity_step_px) * p.disparity_step_px;
        if (disp <= 0) continue;
        z = s.bf / disp;
      }
      if (z < p.min_range || z > p.max_range) continue;
    }
    const int u = t.pu[k], v = t.pv[k];
    const std::size_t i = std::size_t(v) * std::size_t(p.width) + std::size_t(u);
    c.points[i] = Eigen::Vector3f(float((u - p.cx) / p.fx) * z, float((v - p.cy) / p.fy) * z, z);
    const unsigned gid = t.rh.hit.geomID[k];
    const std::uint32_t id = ids[gid];
    c.label[i] = id;
    ++r.pixels[id];
    if (p.color) {
      const std::uint32_t base = colors[gid];
      const float shade = 0.35f + 0.65f * t.cosi[k];
      auto ch = [&](int sh) { return std::uint32_t(std::min(255.0f, float((base >> sh) & 0xFFu) * shade)); };
      c.rgb[i] = 0xFF000000u | ch(16) << 16 | ch(8) << 8 | ch(0);
    }
  }
}

/// An empty organized cloud of the sensor's size (NaN points, label 0) with its fields and VIEWPOINT.
void emptyFrame(const SensorParams& p, const Eigen::Isometry3f& given_pose, Cloud& c) {
  const std::size_t n = std::size_t(p.width) * std::size_t(p.height);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  c.width = std::uint32_t(p.width);
  c.height = std::uint32_t(p.height);
  c.points.assign(n, Eigen::Vector3f(nan, nan, nan));
  c.label.assign(n, 0);
  if (p.color) c.rgb.assign(n, 0);
  c.fields = {"x", "y", "z"};
  if (p.color) c.fields.push_back("rgb");
  c.fields.push_back("label");
  c.viewpoint = Pose::fromMatrix(given_pose);
}

}  // namespace

RenderResult Renderer::render(const Eigen::Isometry3f& pose, const Eigen::Isometry3f& given_pose, const SensorParams& p,
                              std::uint64_t seed) const {
  const auto t0 = std::chrono::steady_clock::now();
  RenderResult r;
  emptyFrame(p, given_pose, r.cloud);
  Rng rng(seed);
  RaySetup s;
  s.R = pose.linear();
  s.eye = pose.translation();
  s.projector = pose * Eigen::Vector3f(p.baseline, 0, 0);
  s.bf = float(double(p.baseline) * p.fx);
  s.cos_start = std::cos(p.grazing_start_deg * float(M_PI) / 180.0f);
  s.cos_end = std::cos(p.grazing_end_deg * float(M_PI) / 180.0f);
  s.jitter = p.noise && p.lateral_sigma_px > 0;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  TileRays tile;
  for (int ty = 0; ty < p.height; ty += 4)
    for (int tx = 0; tx < p.width; tx += 4) {
      primaryRays(s, p, rng, tx, ty, tile);
      rtcIntersect16(tile.valid, impl_->scene, &ctx, &tile.rh);
      if (hitDepths(s, p, rng, tile)) rtcOccluded16(tile.shadow_valid, impl_->scene, &ctx, &tile.sh);
      storeReturns(s, p, rng, tile, impl_->ids, impl_->colors, r);
    }
  if (p.noise && p.flying_pixels > 0) addFlyingPixels(r.cloud, p, rng);
  r.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace fg::sim
