// Partial views and scenes with ground truth (issue: virtual RGB-D sensor).
#include "furnigraph/sim/generate.h"

#include "furnigraph/register.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "../voxel.h"
#include "furnigraph/error.h"

namespace fg::sim {
namespace {

using V = Eigen::Vector3f;
constexpr float kDeg = float(M_PI / 180.0);

std::uint32_t colorFor(const std::string& kind, const std::string& cls) {
  if (kind == "floor") return 0xFF9C8A74u;  // wooden floor
  if (kind == "wall") return 0xFFD8D4CCu;   // off-white
  if (kind == "clutter") return 0xFF5F7FA8u;
  if (cls == "dining_table") return 0xFFA0703Cu;
  if (cls == "chair") return 0xFF7A4E2Au;
  if (cls == "couch") return 0xFF4C6E8Au;
  if (cls == "center_table") return 0xFF8C6A4Au;
  if (cls == "bed") return 0xFFC9C2B0u;
  if (cls == "chest_of_drawers") return 0xFF6E4B33u;
  return 0xFF8A8F86u;  // distractors
}

/// A rotation of up to `max_deg` about a random axis, a translation of up to `max_t` in a random direction.
Eigen::Isometry3f poseError(std::mt19937_64& rng, float max_t, float max_deg) {
  std::normal_distribution<float> g(0, 1);
  std::uniform_real_distribution<float> u(0, 1);
  Eigen::Isometry3f e = Eigen::Isometry3f::Identity();
  if (max_deg > 0) {
    V axis(g(rng), g(rng), g(rng));
    e.linear() = Eigen::AngleAxisf(max_deg * kDeg * u(rng), axis.normalized()).toRotationMatrix();
  }
  if (max_t > 0) {
    V dir(g(rng), g(rng), g(rng));
    e.translation() = dir.normalized() * max_t * u(rng);
  }
  return e;
}

nlohmann::json poseJson(const Eigen::Isometry3f& t) {
  const Eigen::Quaternionf q(t.rotation());
  return {{"translation", {t.translation().x(), t.translation().y(), t.translation().z()}},
          {"rotation_wxyz", {q.w(), q.x(), q.y(), q.z()}}};
}

nlohmann::json objectJson(const PlacedObject& o, const std::map<std::uint32_t, std::size_t>* pixels) {
  const Eigen::AlignedBox3f lb = o.model.mesh.bounds();
  const float yaw = std::atan2(o.pose.linear()(1, 0), o.pose.linear()(0, 0));
  nlohmann::json j = {
      {"id", o.id},
      {"kind", o.kind},
      {"class", o.model.cls},
      {"instance", o.model.instance},
      {"pose", poseJson(o.pose)},
      {"center", {o.pose.translation().x(), o.pose.translation().y(), 0.5f * (lb.min().z() + lb.max().z())}},
      {"yaw", yaw},
      {"size", {o.model.size.x(), o.model.size.y(), o.model.size.z()}},
      {"front", {std::sin(yaw), -std::cos(yaw)}},
      {"split", o.kind == "furniture" || o.kind == "distractor" ? o.model.split : std::string()},
      {"main_height", o.model.main_height}};
  nlohmann::json parts = nlohmann::json::array();
  for (const Part& p : o.model.parts)
    parts.push_back({{"name", p.name},
                     {"component", p.component},
                     {"min_local", {p.box.min().x(), p.box.min().y(), p.box.min().z()}},
                     {"max_local", {p.box.max().x(), p.box.max().y(), p.box.max().z()}}});
  j["parts"] = parts;
  if (pixels) {
    auto it = pixels->find(o.id);
    j["pixels"] = it == pixels->end() ? 0 : it->second;
  }
  return j;
}

/// The 2D footprint corners of an object (for overlap tests), grown by `margin`.
std::array<Eigen::Vector2f, 4> footprint(const PlacedObject& o, float margin) {
  const Eigen::AlignedBox3f b = o.model.mesh.bounds();
  std::array<Eigen::Vector2f, 4> c;
  int k = 0;
  for (float x : {b.min().x() - margin, b.max().x() + margin})
    for (float y : {b.min().y() - margin, b.max().y() + margin}) {
      const V w = o.pose * V(x, y, 0);
      c[std::size_t(k++)] = w.head<2>();
    }
  std::swap(c[2], c[3]);  // make it a polygon order
  return c;
}

/// Separating-axis test for two convex quads.
bool overlaps(const std::array<Eigen::Vector2f, 4>& a, const std::array<Eigen::Vector2f, 4>& b) {
  for (const auto* poly : {&a, &b})
    for (std::size_t i = 0; i < 4; ++i) {
      const Eigen::Vector2f e = (*poly)[(i + 1) % 4] - (*poly)[i];
      const Eigen::Vector2f n(-e.y(), e.x());
      float amin = 1e30f, amax = -1e30f, bmin = 1e30f, bmax = -1e30f;
      for (const auto& p : a) amin = std::min(amin, n.dot(p)), amax = std::max(amax, n.dot(p));
      for (const auto& p : b) bmin = std::min(bmin, n.dot(p)), bmax = std::max(bmax, n.dot(p));
      if (amax < bmin || bmax < amin) return false;
    }
  return true;
}

}  // namespace

std::vector<ParamSpec> ViewsParams::describe() {
  ParamTable<ViewsParams> t;
  t.integer("count", &ViewsParams::count, "", 1, 64, "views on the circle")
      .real("radius", &ViewsParams::radius, "m", 0.8, 4.0, "sensor distance from the furniture's centre")
      .real("sensor-height", &ViewsParams::height, "m", 0.3, 2.5, "sensor height (a robot's head)")
      .real("start-angle", &ViewsParams::start_deg, "deg", -360, 360, "direction of the first view (0 = front)")
      .real("room-size", &ViewsParams::room_size, "m", 3, 20, "side of the square room")
      .real("pose-error", &ViewsParams::pose_error_translation, "m", 0, 1, "VIEWPOINT translation error, up to")
      .real("pose-error-deg", &ViewsParams::pose_error_rotation_deg, "deg", 0, 45, "VIEWPOINT rotation error, up to")
      .boolean("parametric", &ViewsParams::parametric, "parametric model (true) or the class's catalog mesh")
      .boolean("typical", &ViewsParams::typical,
               "parametric model with the middle of every dimension range (size 0.5), not drawn from the seed")
      .real("size", &ViewsParams::size, "", -1, 1,
            "parametric model with every dimension at this quantile of its range (0 = the smallest piece, 1 = the "
            "largest; the shipped models use 1/8, 3/8, 1/2, 5/8, 7/8); negative = drawn from the seed");
  return t.specs();
}

std::vector<ParamSpec> ScenesParams::describe() {
  ParamTable<ScenesParams> t;
  t.integer("min-objects", &ScenesParams::min_objects, "", 0, 8, "pieces of furniture per scene, at least")
      .integer("max-objects", &ScenesParams::max_objects, "", 0, 8, "pieces of furniture per scene, at most")
      .real("distractors", &ScenesParams::distractor_probability, "", 0, 1,
            "chance of a piece from outside the library")
      .integer("max-clutter", &ScenesParams::max_clutter, "", 0, 20, "small boxes on the floor, at most")
      .real("room-min", &ScenesParams::room_min, "m", 3, 20, "room side, at least")
      .real("room-max", &ScenesParams::room_max, "m", 3, 20, "room side, at most")
      .real("mesh-share", &ScenesParams::mesh_probability, "", 0, 1, "chance a piece is a catalog mesh")
      .real("empty", &ScenesParams::empty_probability, "", 0, 1, "chance of an empty room")
      .real("eye-height-min", &ScenesParams::eye_height_min, "m", 0.3, 2.5, "sensor height, at least")
      .real("eye-height-max", &ScenesParams::eye_height_max, "m", 0.3, 2.5, "sensor height, at most")
      .real("tilt-min", &ScenesParams::tilt_min, "deg", 0, 60, "sensor tilt down from the horizon, at least")
      .real("tilt-max", &ScenesParams::tilt_max, "deg", 0, 60, "sensor tilt down from the horizon, at most")
      .real("distance-min", &ScenesParams::distance_min, "m", 0.5, 10, "a piece's distance from the sensor, at least")
      .real("distance-max", &ScenesParams::distance_max, "m", 0.5, 10, "a piece's distance from the sensor, at most")
      .real("tof", &ScenesParams::tof_probability, "", 0, 1,
            "chance a scene is taken by the time-of-flight profile (like Kinect v2) instead of the given sensor")
      .real("arrangements", &ScenesParams::arrangement_probability, "", 0, 1,
            "chance a piece comes touching others: a bed against a wall with night stands, chairs pushed under a "
            "table, a couch with a centre table before it, neighbours side by side")
      .real("on-top", &ScenesParams::on_top_probability, "", 0, 1,
            "chance a piece carries things on its main surface (pillows and a blanket, books, boxes)")
      .real("fused", &ScenesParams::fused_probability, "", 0, 1,
            "chance a scene is one unorganized cloud fused from several views and decimated (a room scan)")
      .integer("fused-views", &ScenesParams::fused_views, "", 2, 16, "views a fused scene is made of")
      .real("density-min", &ScenesParams::density_min, "1/m^2", 10, 1e6,
            "a fused scene's points per square metre, at least")
      .real("density-max", &ScenesParams::density_max, "1/m^2", 10, 1e6,
            "a fused scene's points per square metre, at most")
      .real("viewpoint", &ScenesParams::viewpoint_probability, "", 0, 1,
            "chance a fused scene keeps a VIEWPOINT (else its points are in the world frame, z up)");
  return t.specs();
}

std::vector<WorldObject> Room::worldObjects() const {
  std::vector<WorldObject> out;
  for (const PlacedObject& o : objects) {
    WorldObject w;
    w.id = o.id;
    w.mesh = o.model.mesh;
    w.mesh.transform(o.pose);
    w.color = colorFor(o.kind, o.model.cls);
    out.push_back(std::move(w));
  }
  return out;
}

Room makeRoom(const Eigen::Vector2f& lo, const Eigen::Vector2f& hi, float wall_height) {
  Room r;
  r.min = lo;
  r.max = hi;
  r.wall_height = wall_height;
  PlacedObject floor;
  floor.id = kFloorId;
  floor.kind = "floor";
  floor.model.cls = "floor";
  floor.model.instance = "floor";
  floor.model.mesh = makeBox(V(lo.x(), lo.y(), -0.05f), V(hi.x(), hi.y(), 0.0f));
  floor.model.size = floor.model.mesh.bounds().sizes();
  r.objects.push_back(floor);
  const float t = 0.1f;
  const V boxes[4][2] = {{V(lo.x() - t, lo.y() - t, 0), V(hi.x() + t, lo.y(), wall_height)},
                         {V(lo.x() - t, hi.y(), 0), V(hi.x() + t, hi.y() + t, wall_height)},
                         {V(lo.x() - t, lo.y(), 0), V(lo.x(), hi.y(), wall_height)},
                         {V(hi.x(), lo.y(), 0), V(hi.x() + t, hi.y(), wall_height)}};
  for (int k = 0; k < 4; ++k) {
    PlacedObject w;
    w.id = kFirstWallId + std::uint32_t(k);
    w.kind = "wall";
    w.model.cls = "wall";
    w.model.instance = "wall_" + std::to_string(k);
    w.model.mesh = makeBox(boxes[k][0], boxes[k][1]);
    w.model.size = w.model.mesh.bounds().sizes();
    w.model.parts.push_back({"wall", "vertical", w.model.mesh.bounds()});
    r.objects.push_back(w);
  }
  return r;
}

ViewSet simulateViews(FurnitureClass cls, const ViewsParams& p, const SensorParams& sensor, std::uint64_t seed,
                      const std::string& mesh_dir) {
  std::mt19937 model_rng(std::uint32_t(seed * 2654435761u + 17u));
  FurnitureModel model;
  if (p.parametric) {
    if (p.size >= 0.0f)
      model = makeFurniture(cls, nullptr, p.size);
    else
      model = makeFurniture(cls, p.typical ? nullptr : &model_rng);
  } else {
    std::string name;
    for (const CatalogEntry& e : readCatalog(mesh_dir))
      if (e.cls == className(cls) && (p.mesh.empty() ? name.empty() : e.name == p.mesh)) name = e.name;
    if (name.empty())
      throw InputError(mesh_dir, p.mesh.empty() ? std::string("no catalog mesh of class ") + className(cls)
                                                : "no catalog mesh '" + p.mesh + "' of class " + className(cls));
    model = loadCatalogFurniture(mesh_dir, name);
  }
  return simulateViewsOf(model, p, sensor, seed);
}

const FurnitureModel& PieceSource::model(const CorpusPiece& piece) {
  auto it = cache.find(piece.id());
  if (it == cache.end()) it = cache.emplace(piece.id(), loadCorpusFurniture(catalog_dir, piece)).first;
  return it->second;
}

Cloud decimate(const Cloud& cloud, float density, std::uint64_t seed) {
  std::vector<std::size_t> order;
  order.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (cloud.points[i].allFinite()) order.push_back(i);
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  // Poisson-disk thinning: a point stays when no kept point is within r. Kept points then lie
  // evenly on each surface however noisy its points are (a voxel grid would keep two layers of a
  // noisy floor); a maximal random disk packing holds about 0.70 / r^2 points per m^2.
  const float r = std::sqrt(0.70f / density), inv = 1.0f / r;
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> grid;
  Cloud out;
  out.fields = cloud.fields;
  out.viewpoint = cloud.viewpoint;
  out.origin = cloud.origin;
  for (std::size_t i : order) {
    const Eigen::Vector3f& q = cloud.points[i];
    bool near = false;
    for (int dx = -1; dx <= 1 && !near; ++dx)
      for (int dy = -1; dy <= 1 && !near; ++dy)
        for (int dz = -1; dz <= 1 && !near; ++dz) {
          const auto it = grid.find(detail::voxelKey(q, inv, dx, dy, dz));
          if (it == grid.end()) continue;
          for (std::uint32_t k : it->second)
            if ((out.points[k] - q).squaredNorm() < r * r) {
              near = true;
              break;
            }
        }
    if (near) continue;
    grid[detail::voxelKey(q, inv, 0, 0, 0)].push_back(std::uint32_t(out.points.size()));
    out.points.push_back(q);
    if (cloud.hasColor()) out.rgb.push_back(cloud.rgb[i]);
    if (cloud.hasLabel()) out.label.push_back(cloud.label[i]);
  }
  out.width = std::uint32_t(out.points.size());
  out.height = 1;
  return out;
}

namespace {

/// Builds one scene: the room, the sensor's pose, the pieces (alone or in touching arrangements),
/// the things lying on them and the clutter. `rng` draws exactly what scenes drew before the
/// arrangements, things on top, sensor profiles and fused clouds existed; those draw from
/// `extra`, so a scene with their probabilities at 0 is the same scene as before.
struct SceneBuilder {
  const ScenesParams& p;
  PieceSource* source;
  std::string mesh_dir;
  SimulatedScene& s;
  std::mt19937_64 rng, extra;
  std::mt19937 model_rng;
  std::uniform_real_distribution<float> u01{0.0f, 1.0f};
  std::vector<std::array<Eigen::Vector2f, 4>> taken{};
  std::vector<CatalogEntry> catalog{};
  V eye = V::Zero();
  float cam_yaw = 0.0f;
  std::uint32_t next_id = kFirstFurnitureId, next_clutter = kFirstClutterId;

  float uniform(float lo, float hi) { return lo + (hi - lo) * u01(rng); }
  float uniformExtra(float lo, float hi) { return lo + (hi - lo) * u01(extra); }
  std::size_t pick(std::size_t n, std::mt19937_64& r) { return std::size_t(u01(r) * float(n) * 0.999f); }

  /// Inside the room by more than `tol` (0: touching a wall is allowed).
  bool inside(const std::array<Eigen::Vector2f, 4>& fp, float tol) const {
    for (const auto& q : fp)
      if (!(q.x() > s.room.min.x() + tol && q.x() < s.room.max.x() - tol && q.y() > s.room.min.y() + tol &&
            q.y() < s.room.max.y() - tol))
        return false;
    return true;
  }
  bool clear(const std::array<Eigen::Vector2f, 4>& fp) const {
    for (const auto& t : taken)
      if (overlaps(fp, t)) return false;
    return true;
  }

  /// A group of objects whose poses are relative to the group's frame, put at `where`: inside
  /// the room (walls may be touched) and clear of everything placed so far (within the group
  /// anything goes: a chair pushed under its table).
  bool tryPlace(const std::vector<PlacedObject>& group, const Eigen::Isometry3f& where, float margin, bool wall_ok) {
    std::vector<std::array<Eigen::Vector2f, 4>> fps;
    for (const PlacedObject& o : group) {
      PlacedObject w = o;
      w.pose = where * o.pose;
      fps.push_back(footprint(w, margin));
      if (!inside(wall_ok ? footprint(w, 0.0f) : fps.back(), wall_ok ? 0.0f : 0.05f) || !clear(fps.back()))
        return false;
    }
    for (std::size_t k = 0; k < group.size(); ++k) {
      PlacedObject w = group[k];
      w.pose = where * group[k].pose;
      taken.push_back(fps[k]);
      s.room.objects.push_back(std::move(w));
    }
    return true;
  }

  /// Somewhere the sensor sees: ahead within +-25 degrees of its heading, at a drawn distance.
  bool placeFree(const std::vector<PlacedObject>& group, std::mt19937_64& r) {
    for (int attempt = 0; attempt < 60; ++attempt) {
      const float dist = p.distance_min + (p.distance_max - p.distance_min) * u01(r);
      const float bearing = cam_yaw + (-25.0f + 50.0f * u01(r)) * kDeg;
      Eigen::Isometry3f where = Eigen::Isometry3f::Identity();
      where.linear() = Eigen::AngleAxisf(-float(M_PI) + 2.0f * float(M_PI) * u01(r), V::UnitZ()).toRotationMatrix();
      where.translation() = V(eye.x() + dist * std::sin(bearing), eye.y() + dist * std::cos(bearing), 0);
      if (tryPlace(group, where, 0.15f, false)) return true;
    }
    return false;
  }

  /// The group's back (+y of its frame) against one of the three walls the sensor faces, within
  /// 3 cm of it, somewhere along it the sensor can see.
  bool placeAgainstWall(const std::vector<PlacedObject>& group) {
    Eigen::AlignedBox2f box;
    for (const PlacedObject& o : group)
      for (const auto& q : footprint(o, 0.0f)) box.extend(q);
    for (int attempt = 0; attempt < 60; ++attempt) {
      const int wall = int(pick(3, extra));  // 0: far (+y), 1: left (-x), 2: right (+x)
      const float yaw = wall == 0 ? 0.0f : wall == 1 ? float(M_PI / 2) : -float(M_PI / 2);
      const float gap = uniformExtra(0.0f, 0.03f);
      Eigen::Isometry3f where = Eigen::Isometry3f::Identity();
      where.linear() = Eigen::AngleAxisf(yaw, V::UnitZ()).toRotationMatrix();
      const float back = box.max().y() + gap + 0.001f;
      if (wall == 0)
        where.translation() = V(uniformExtra(s.room.min.x() + 0.3f, s.room.max.x() - 0.3f), s.room.max.y() - back, 0);
      else if (wall == 1)
        where.translation() = V(s.room.min.x() + back, uniformExtra(s.room.min.y() + 1.0f, s.room.max.y() - 0.3f), 0);
      else
        where.translation() = V(s.room.max.x() - back, uniformExtra(s.room.min.y() + 1.0f, s.room.max.y() - 0.3f), 0);
      where.translation().head<2>() -= where.linear().topLeftCorner<2, 2>() * Eigen::Vector2f(box.center().x(), 0.0f);
      const Eigen::Vector2f c = (where * V(box.center().x(), box.center().y(), 0)).head<2>();
      const Eigen::Vector2f d = c - eye.head<2>();
      const float off = std::abs(std::remainder(std::atan2(d.x(), d.y()) - cam_yaw, 2.0f * float(M_PI)));
      if (d.norm() > p.distance_max + 1.0f || off > 30.0f * kDeg) continue;
      if (tryPlace(group, where, 0.1f, true)) return true;
    }
    return false;
  }

  PlacedObject piece(FurnitureModel model, const std::string& kind) {
    PlacedObject o;
    o.id = next_id++;
    o.kind = kind;
    o.model = std::move(model);
    return o;
  }

  /// A piece of furniture of the library's classes, as scenes drew them before corpus sources.
  FurnitureModel drawFurniture() {
    if (source && !source->furniture.empty()) {
      std::vector<std::string> classes;
      for (const CorpusPiece& c : source->furniture)
        if (std::find(classes.begin(), classes.end(), c.cls) == classes.end()) classes.push_back(c.cls);
      const std::string cls = classes[pick(classes.size(), rng)];
      std::vector<const CorpusPiece*> of;
      for (const CorpusPiece& c : source->furniture)
        if (c.cls == cls) of.push_back(&c);
      return source->model(*of[pick(of.size(), rng)]);
    }
    const auto cls = FurnitureClass(int(u01(rng) * kFurnitureClassCount * 0.999f));
    return drawOfClass(cls, rng);
  }

  FurnitureModel drawOfClass(FurnitureClass cls, std::mt19937_64& r) {
    if (source && !source->furniture.empty()) {
      std::vector<const CorpusPiece*> of;
      for (const CorpusPiece& c : source->furniture)
        if (c.cls == className(cls)) of.push_back(&c);
      if (!of.empty()) return source->model(*of[pick(of.size(), r)]);
      return makeFurniture(cls, &model_rng);
    }
    std::vector<const CatalogEntry*> meshes;
    for (const auto& e : catalog)
      if (e.cls == className(cls)) meshes.push_back(&e);
    if (!meshes.empty() && u01(r) < p.mesh_probability)
      return loadCatalogFurniture(mesh_dir, meshes[pick(meshes.size(), r)]->name);
    return makeFurniture(cls, &model_rng);
  }

  /// A distractor: from the source, or from the bundled meshes outside the six classes.
  /// `small`: one that fits beside a bed (a night stand): at most 0.7 m wide and deep, 0.8 m high.
  bool drawDistractor(std::mt19937_64& r, bool small, FurnitureModel& out) {
    auto fits = [&](const Eigen::Vector3f& size_m) {
      return !small || (size_m.x() <= 0.7f && size_m.y() <= 0.7f && size_m.z() <= 0.8f);
    };
    if (source) {
      std::vector<const CorpusPiece*> of;
      for (const CorpusPiece& c : source->distractors)
        if (fits(c.size_cm / 100.0f)) of.push_back(&c);
      if (of.empty()) return false;
      out = source->model(*of[pick(of.size(), r)]);
      return true;
    }
    std::vector<const CatalogEntry*> others;
    for (const auto& e : catalog)
      if (e.cls.empty() && fits(e.size_cm / 100.0f)) others.push_back(&e);
    if (others.empty()) return false;
    out = loadCatalogFurniture(mesh_dir, others[pick(others.size(), r)]->name);
    return true;
  }

  static Eigen::Isometry3f at(float x, float y, float yaw) {
    Eigen::Isometry3f t = Eigen::Isometry3f::Identity();
    t.linear() = Eigen::AngleAxisf(yaw, V::UnitZ()).toRotationMatrix();
    t.translation() = V(x, y, 0);
    return t;
  }

  /// The pieces that come with `anchor` in a touching arrangement, in the anchor's frame (front
  /// towards -y): night stands beside a bed's head, a centre table before a couch, chairs pushed
  /// under a dining table, or a neighbour side by side. Returns whether the group goes against
  /// a wall.
  bool arrange(std::vector<PlacedObject>& group) {
    const FurnitureModel& a = group.front().model;
    const Eigen::AlignedBox3f ab = a.mesh.bounds();
    const std::string& cls = a.cls;
    if (cls == "bed") {
      const int stands = 1 + int(pick(2, extra));
      for (int k = 0; k < stands; ++k) {
        FurnitureModel ns;
        if (!drawDistractor(extra, true, ns)) break;
        const Eigen::AlignedBox3f nb = ns.mesh.bounds();
        const float side = k == 0 ? 1.0f : -1.0f, gap = uniformExtra(0.0f, 0.05f);
        const float x = side > 0 ? ab.max().x() + gap - nb.min().x() : ab.min().x() - gap - nb.max().x();
        PlacedObject o = piece(std::move(ns), "distractor");
        o.pose = at(x, ab.max().y() - nb.max().y(), 0.0f);
        group.push_back(std::move(o));
      }
      return true;
    }
    if (cls == "couch") {
      FurnitureModel t = drawOfClass(FurnitureClass::CenterTable, extra);
      const Eigen::AlignedBox3f tb = t.mesh.bounds();
      PlacedObject o = piece(std::move(t), "furniture");
      o.pose = at(uniformExtra(-0.2f, 0.2f), ab.min().y() - uniformExtra(0.25f, 0.45f) - tb.max().y(), 0.0f);
      group.push_back(std::move(o));
      return u01(extra) < 0.7f;
    }
    if (cls == "chair") {
      // The chair comes with its table: the table is the group's frame, the chair faces it from
      // its front (and a second one from behind), its seat 10-25 cm under the top's edge.
      PlacedObject chair = std::move(group.front());
      group.clear();
      FurnitureModel t = drawOfClass(FurnitureClass::DiningTable, extra);
      const Eigen::AlignedBox3f tb = t.mesh.bounds();
      group.push_back(piece(std::move(t), "furniture"));
      const Eigen::AlignedBox3f cb = chair.model.mesh.bounds();
      const float push = uniformExtra(0.10f, 0.25f), x = uniformExtra(-0.25f, 0.25f) * tb.sizes().x();
      chair.pose = at(x, tb.min().y() + push - cb.max().y(), float(M_PI));
      group.push_back(std::move(chair));
      if (u01(extra) < 0.5f) {
        PlacedObject second = piece(drawOfClass(FurnitureClass::Chair, extra), "furniture");
        const Eigen::AlignedBox3f sb = second.model.mesh.bounds();
        second.pose = at(-x, tb.max().y() - push - sb.min().y(), 0.0f);
        group.push_back(std::move(second));
      }
      return false;
    }
    FurnitureModel nb_model;
    if (!drawDistractor(extra, false, nb_model)) return true;
    const Eigen::AlignedBox3f nb = nb_model.mesh.bounds();
    PlacedObject o = piece(std::move(nb_model), "distractor");
    o.pose = at(ab.max().x() + uniformExtra(0.0f, 0.02f) - nb.min().x(), ab.max().y() - nb.max().y(), 0.0f);
    group.push_back(std::move(o));
    return true;
  }

  /// Things lying on the main surface of the piece `o` (its first horizontal part): pillows and
  /// a blanket on a bed or a couch, books and boxes elsewhere.
  void addOnTop(const PlacedObject& o) {
    const Part* top = nullptr;
    for (const Part& part : o.model.parts)
      if (part.component == "horizontal") {
        top = &part;
        break;
      }
    if (!top || o.model.main_height < 0.25f) return;
    const Eigen::AlignedBox3f tb = top->box;
    const float z = tb.max().z();
    const bool soft = o.model.cls == "bed" || o.model.cls == "couch";
    const int count = 1 + int(pick(3, extra));
    for (int k = 0; k < count && next_clutter < kFirstFurnitureId; ++k) {
      PlacedObject c;
      c.id = next_clutter++;
      c.kind = "clutter";
      c.model.cls = "clutter";
      V half;
      if (soft && k == 0 && o.model.cls == "bed" && u01(extra) < 0.5f) {
        // A blanket over the foot end of the mattress, a little wider than it.
        const float len = uniformExtra(0.4f, 0.7f) * tb.sizes().y();
        c.model.instance = "blanket";
        c.model.mesh = makeCushion(V(tb.min().x() - 0.02f, tb.min().y() - 0.02f, z - 0.01f),
                                   V(tb.max().x() + 0.02f, tb.min().y() + len, z + uniformExtra(0.02f, 0.04f)), -0.01f);
        c.model.size = c.model.mesh.bounds().sizes();
        c.pose = o.pose;
        s.room.objects.push_back(std::move(c));
        continue;
      }
      if (soft) {
        c.model.instance = "pillow";
        half = V(uniformExtra(0.2f, 0.3f), uniformExtra(0.15f, 0.2f), uniformExtra(0.08f, 0.15f));
      } else if (u01(extra) < 0.5f) {
        c.model.instance = "book";
        half = V(uniformExtra(0.07f, 0.15f), uniformExtra(0.05f, 0.12f), uniformExtra(0.02f, 0.06f));
      } else {
        c.model.instance = "box";
        half = V(uniformExtra(0.05f, 0.18f), uniformExtra(0.05f, 0.18f), uniformExtra(0.05f, 0.25f));
      }
      if (2 * half.x() > tb.sizes().x() || 2 * half.y() > tb.sizes().y()) continue;
      c.model.mesh = soft ? makeCushion(V(-half.x(), -half.y(), 0), V(half.x(), half.y(), half.z()), -0.02f)
                          : makeBox(V(-half.x(), -half.y(), 0), V(half.x(), half.y(), half.z()));
      c.model.size = c.model.mesh.bounds().sizes();
      // Pillows lie at the back (a bed's head, a couch's backrest), the rest anywhere on the top.
      const float y = soft ? tb.max().y() - half.y() - uniformExtra(0.0f, 0.1f)
                           : uniformExtra(tb.min().y() + half.y(), tb.max().y() - half.y());
      const float x = uniformExtra(tb.min().x() + half.x(), tb.max().x() - half.x());
      c.pose = o.pose * at(x, y, soft ? 0.0f : uniformExtra(-0.5f, 0.5f)) * Eigen::Translation3f(0, 0, z);
      s.room.objects.push_back(std::move(c));
    }
  }

  void addPieces() {
    const bool empty = u01(rng) < p.empty_probability;
    const int count = empty ? 0 : p.min_objects + int(u01(rng) * float(p.max_objects - p.min_objects + 1) * 0.999f);
    for (int k = 0; k < count; ++k) {
      std::vector<PlacedObject> group{piece(drawFurniture(), "furniture")};
      const bool arranged = p.arrangement_probability > 0 && u01(extra) < p.arrangement_probability;
      const bool wall = arranged && arrange(group);
      const std::size_t before = s.room.objects.size();
      if (arranged && (wall ? placeAgainstWall(group) : placeFree(group, extra))) {
        // placed
      } else if (!arranged || group.size() == 1) {
        placeFree({group.front()}, rng);
      }
      if (p.on_top_probability > 0)
        for (std::size_t i = before; i < s.room.objects.size(); ++i)
          if (s.room.objects[i].kind == "furniture" && u01(extra) < p.on_top_probability) addOnTop(s.room.objects[i]);
    }
    if (!empty && u01(rng) < p.distractor_probability) {
      FurnitureModel d;
      if (drawDistractor(rng, false, d)) placeFree({piece(std::move(d), "distractor")}, rng);
    }
  }

  void addClutter() {
    const int clutter = int(u01(rng) * float(p.max_clutter + 1) * 0.999f);
    for (int k = 0; k < clutter; ++k) {
      PlacedObject o;
      o.id = next_clutter++;
      o.kind = "clutter";
      o.model.cls = "clutter";
      o.model.instance = "box";
      const V half(uniform(0.08f, 0.25f), uniform(0.08f, 0.25f), 0);
      o.model.mesh = makeBox(V(-half.x(), -half.y(), 0), V(half.x(), half.y(), uniform(0.1f, 0.45f)));
      o.model.size = o.model.mesh.bounds().sizes();
      placeFree({o}, rng);
    }
  }
};

/// A sensor pose near the room's wall at -y looking in: `eye`, heading `yaw`, `tilt` down.
Eigen::Isometry3f sensorPose(const V& eye, float yaw, float tilt) {
  const V fwd(std::sin(yaw) * std::cos(tilt), std::cos(yaw) * std::cos(tilt), -std::sin(tilt));
  return lookAt(eye, eye + fwd);
}

/// The fused scene: the first view and `views - 1` more from the other walls, looking at the
/// room's centre, merged in the world frame and decimated to `density` points per m^2.
void fuse(SimulatedScene& s, const Renderer& renderer, const ScenesParams& p,
          const std::vector<std::array<Eigen::Vector2f, 4>>& taken, std::mt19937_64& extra, std::uint64_t seed) {
  std::uniform_real_distribution<float> u(0, 1);
  const Eigen::Vector2f lo = s.room.min, hi = s.room.max;
  s.fused_poses = {s.view.true_pose};
  const V centre(0.5f * (lo.x() + hi.x()), 0.5f * (lo.y() + hi.y()), 0.3f);
  for (int k = 1; k < p.fused_views; ++k) {
    // Around the room near its walls, at a place no piece stands on (turned on until one is free).
    for (int turn = 0; turn < 12; ++turn) {
      const float a = 2.0f * float(M_PI) * (float(k) + 0.08f * float(turn)) / float(p.fused_views);
      const V eye(centre.x() + 0.4f * (hi.x() - lo.x()) * std::sin(a),
                  centre.y() - 0.4f * (hi.y() - lo.y()) * std::cos(a), 1.0f + 0.6f * u(extra));
      const std::array<Eigen::Vector2f, 4> me = {
          Eigen::Vector2f(eye.x() - 0.2f, eye.y() - 0.2f), Eigen::Vector2f(eye.x() + 0.2f, eye.y() - 0.2f),
          Eigen::Vector2f(eye.x() + 0.2f, eye.y() + 0.2f), Eigen::Vector2f(eye.x() - 0.2f, eye.y() + 0.2f)};
      bool free = true;
      for (const auto& t : taken) free = free && !overlaps(me, t);
      if (!free) continue;
      s.fused_poses.push_back(lookAt(eye, centre));
      break;
    }
  }
  Cloud merged;
  merged.fields = s.view.cloud.fields;
  std::map<std::uint32_t, std::size_t> most;  // per object: its returns in the view that saw it most
  for (std::size_t k = 0; k < s.fused_poses.size(); ++k) {
    RenderResult r = k == 0 ? RenderResult{s.view.cloud, s.view.pixels, 0.0}
                            : renderer.render(s.fused_poses[k], s.fused_poses[k], s.sensor, seed * 7919u + 1u + k);
    for (const auto& [id, n] : r.pixels) most[id] = std::max(most[id], n);
    for (std::size_t i = 0; i < r.cloud.size(); ++i) {
      if (!r.cloud.points[i].allFinite()) continue;
      merged.points.push_back(s.fused_poses[k] * r.cloud.points[i]);
      if (r.cloud.hasColor()) merged.rgb.push_back(r.cloud.rgb[i]);
      merged.label.push_back(r.cloud.label[i]);
    }
  }
  s.fused = true;
  s.density = p.density_min + (p.density_max - p.density_min) * u(extra);
  Cloud c = decimate(merged, s.density, seed ^ 0xF05EDull);
  s.world_frame = u(extra) >= p.viewpoint_probability;
  if (!s.world_frame) {  // in the first view's optical frame, with its pose as VIEWPOINT
    const Eigen::Isometry3f inv = s.view.true_pose.inverse();
    for (auto& q : c.points) q = inv * q;
    c.viewpoint = Pose::fromMatrix(s.view.true_pose);
  }
  s.view.cloud = std::move(c);
  s.view.pixels = std::move(most);
}

}  // namespace

SimulatedScene simulateScene(const ScenesParams& p, const SensorParams& sensor, std::uint64_t seed,
                             const std::string& mesh_dir, PieceSource* source) {
  SimulatedScene s;
  SceneBuilder b{p,
                 source,
                 mesh_dir,
                 s,
                 std::mt19937_64(seed),
                 std::mt19937_64(seed ^ 0xA11A9E5EEDull),
                 std::mt19937(std::uint32_t(seed * 2654435761u + 5u))};
  const float sx = b.uniform(p.room_min, p.room_max), sy = b.uniform(p.room_min, p.room_max);
  s.sensor = sensor;
  if (p.tof_probability > 0 && b.u01(b.extra) < p.tof_probability) {
    s.sensor = sensorProfile("tof");
    s.sensor.noise = sensor.noise;
    s.sensor.color = sensor.color;
  }
  s.room = makeRoom(Eigen::Vector2f(-sx / 2, -sy / 2), Eigen::Vector2f(sx / 2, sy / 2));
  if (!mesh_dir.empty() && !source) b.catalog = readCatalog(mesh_dir);

  // The sensor stands near one wall and looks into the room.
  b.cam_yaw = b.uniform(-0.4f, 0.4f);
  b.eye = V(b.uniform(-0.3f, 0.3f) * sx, -sy / 2 + 0.4f, b.uniform(p.eye_height_min, p.eye_height_max));
  const float tilt = b.uniform(p.tilt_min, p.tilt_max) * kDeg;
  const Eigen::Isometry3f cam = sensorPose(b.eye, b.cam_yaw, tilt);
  {  // Keep the sensor's own footprint free.
    PlacedObject me;
    me.model.mesh = makeBox(V(-0.3f, -0.3f, 0), V(0.3f, 0.3f, 1));
    me.pose.translation() = V(b.eye.x(), b.eye.y(), 0);
    b.taken.push_back(footprint(me, 0.2f));
  }
  b.addPieces();
  b.addClutter();

  Renderer renderer(s.room.worldObjects());
  RenderResult r = renderer.render(cam, cam, s.sensor, seed * 7919u + 1u);
  s.view.true_pose = cam;
  s.view.given_pose = cam;
  s.view.cloud = std::move(r.cloud);
  s.view.pixels = std::move(r.pixels);
  if (p.fused_probability > 0 && b.u01(b.extra) < p.fused_probability) fuse(s, renderer, p, b.taken, b.extra, seed);
  return s;
}

ViewSet simulateViewsOf(const FurnitureModel& model, const ViewsParams& p, const SensorParams& sensor,
                        std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  ViewSet set;
  PlacedObject f;
  f.id = kFirstFurnitureId;
  f.kind = "furniture";
  f.model = model;
  const Eigen::AlignedBox3f b = f.model.mesh.bounds();
  // The sensor keeps at least 0.9 m from the furniture's footprint, the walls 0.6 m behind it.
  const float radius = std::max(p.radius, 0.5f * b.sizes().head<2>().norm() + 0.9f);
  const float half = std::max(0.5f * p.room_size, radius + 0.6f);
  set.room = makeRoom(Eigen::Vector2f(-half, -half), Eigen::Vector2f(half, half));
  set.room.objects.push_back(f);
  set.furniture_id = f.id;
  Renderer renderer(set.room.worldObjects());
  const V target(0, 0, 0.5f * std::min(b.max().z(), 0.9f));
  for (int k = 0; k < p.count; ++k) {
    // View k looks from direction start + k * 360/count; 0 deg = in front of the furniture (-y).
    const float a = (p.start_deg + 360.0f * float(k) / float(p.count) - 90.0f) * kDeg;
    const V eye(radius * std::cos(a), radius * std::sin(a), p.height);
    SimulatedView view;
    view.true_pose = lookAt(eye, target);
    view.given_pose = view.true_pose * poseError(rng, p.pose_error_translation, p.pose_error_rotation_deg);
    RenderResult r = renderer.render(view.true_pose, view.given_pose, sensor, seed * 1000003u + std::uint64_t(k));
    view.cloud = std::move(r.cloud);
    view.pixels = std::move(r.pixels);
    set.views.push_back(std::move(view));
  }
  return set;
}

std::string viewsGroundTruthJson(const ViewSet& set, const std::vector<std::string>& files, std::uint64_t seed) {
  nlohmann::json j;
  j["format"] = "furnigraph-sim-views";
  j["version"] = 1;
  j["seed"] = seed;
  j["room"] = {{"min", {set.room.min.x(), set.room.min.y()}},
               {"max", {set.room.max.x(), set.room.max.y()}},
               {"wall_height", set.room.wall_height}};
  j["objects"] = nlohmann::json::array();
  std::map<std::uint32_t, std::size_t> total;
  for (const auto& v : set.views)
    for (const auto& [id, n] : v.pixels) total[id] += n;
  for (const PlacedObject& o : set.room.objects) j["objects"].push_back(objectJson(o, &total));
  j["furniture_id"] = set.furniture_id;
  j["views"] = nlohmann::json::array();
  for (std::size_t k = 0; k < set.views.size(); ++k) {
    const SimulatedView& v = set.views[k];
    nlohmann::json pix = nlohmann::json::object();
    for (const auto& [id, n] : v.pixels) pix[std::to_string(id)] = n;
    j["views"].push_back({{"file", k < files.size() ? files[k] : ""},
                          {"true_pose", poseJson(v.true_pose)},
                          {"viewpoint", poseJson(v.given_pose)},
                          {"pixels", pix}});
  }
  return j.dump(2) + "\n";
}

std::string sceneGroundTruthJson(const SimulatedScene& s, const std::string& file, std::uint64_t seed) {
  nlohmann::json j;
  j["format"] = "furnigraph-sim-scene";
  j["version"] = 1;
  j["seed"] = seed;
  j["file"] = file;
  j["room"] = {{"min", {s.room.min.x(), s.room.min.y()}},
               {"max", {s.room.max.x(), s.room.max.y()}},
               {"wall_height", s.room.wall_height}};
  j["sensor"] = {{"true_pose", poseJson(s.view.true_pose)},
                 {"viewpoint", poseJson(s.view.given_pose)},
                 {"intrinsics",
                  {{"width", s.sensor.width},
                   {"height", s.sensor.height},
                   {"fx", s.sensor.fx},
                   {"fy", s.sensor.fy},
                   {"cx", s.sensor.cx},
                   {"cy", s.sensor.cy}}},
                 {"profile", s.sensor.profile}};
  j["cloud"] = {{"organized", !s.fused}, {"frame", s.world_frame ? "world" : "sensor"}};
  if (s.fused) {
    j["cloud"]["fused_views"] = s.fused_poses.size();
    j["cloud"]["density"] = s.density;
    nlohmann::json poses = nlohmann::json::array();
    for (const auto& t : s.fused_poses) poses.push_back(poseJson(t));
    j["cloud"]["view_poses"] = poses;
  }
  if (s.world_frame) j["up"] = "+z";
  j["objects"] = nlohmann::json::array();
  for (const PlacedObject& o : s.room.objects) j["objects"].push_back(objectJson(o, &s.view.pixels));
  return j.dump(2) + "\n";
}

std::vector<PoseErrorAt> poseErrorsAt(const std::vector<Eigen::Isometry3f>& estimated,
                                      const std::vector<Eigen::Isometry3f>& truth, const Eigen::Vector3f& point,
                                      bool remove_gauge) {
  std::vector<Eigen::Isometry3f> w;
  Eigen::Vector2d t = Eigen::Vector2d::Zero();
  double yaw = 0.0;
  for (std::size_t k = 0; k < estimated.size() && k < truth.size(); ++k) {
    w.push_back(estimated[k] * truth[k].inverse());  // the world-frame error of view k
    t += (w.back() * point - point).head<2>().cast<double>();
    yaw += std::atan2(double(w.back().linear()(1, 0)), double(w.back().linear()(0, 0)));
  }
  const double n = double(std::max<std::size_t>(w.size(), 1));
  Eigen::Isometry3f g = Eigen::Isometry3f::Identity();
  if (remove_gauge)  // the common offset: a rotation about the point and a shift
    g = Eigen::Translation3f(point + Eigen::Vector3f(float(t.x() / n), float(t.y() / n), 0)) *
        Eigen::AngleAxisf(float(yaw / n), Eigen::Vector3f::UnitZ()) * Eigen::Translation3f(-point);
  std::vector<PoseErrorAt> out;
  for (const auto& e : w) {
    const Eigen::Isometry3f er = g.inverse() * e;
    const Eigen::Vector3d d = (er * point - point).cast<double>();
    out.push_back({d.norm(), rotationAngleDeg(er), d,
                   std::atan2(double(er.linear()(1, 0)), double(er.linear()(0, 0))) * 180.0 / M_PI});
  }
  return out;
}

}  // namespace fg::sim
