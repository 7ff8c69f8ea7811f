// Partial views and scenes with ground truth (issue: virtual RGB-D sensor).
#include "furnigraph/sim/generate.h"

#include "furnigraph/register.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <nlohmann/json.hpp>

#include "furnigraph/error.h"

namespace fg::sim {
namespace {

using V = Eigen::Vector3f;
constexpr float kDeg = float(M_PI / 180.0);

std::uint32_t colorFor(const std::string& kind, const std::string& cls) {
  if (kind == "floor") return 0xFF9C8A74u;   // wooden floor
  if (kind == "wall") return 0xFFD8D4CCu;    // off-white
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
  nlohmann::json j = {{"id", o.id},
                      {"kind", o.kind},
                      {"class", o.model.cls},
                      {"instance", o.model.instance},
                      {"pose", poseJson(o.pose)},
                      {"center", {o.pose.translation().x(), o.pose.translation().y(), 0.5f * (lb.min().z() + lb.max().z())}},
                      {"yaw", yaw},
                      {"size", {o.model.size.x(), o.model.size.y(), o.model.size.z()}},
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
      .real("distractors", &ScenesParams::distractor_probability, "", 0, 1, "chance of a piece from outside the library")
      .integer("max-clutter", &ScenesParams::max_clutter, "", 0, 20, "small boxes on the floor, at most")
      .real("room-min", &ScenesParams::room_min, "m", 3, 20, "room side, at least")
      .real("room-max", &ScenesParams::room_max, "m", 3, 20, "room side, at most")
      .real("mesh-share", &ScenesParams::mesh_probability, "", 0, 1, "chance a piece is a catalog mesh")
      .real("empty", &ScenesParams::empty_probability, "", 0, 1, "chance of an empty room");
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
  std::mt19937_64 rng(seed);
  std::mt19937 model_rng(std::uint32_t(seed * 2654435761u + 17u));
  ViewSet set;
  PlacedObject f;
  f.id = kFirstFurnitureId;
  f.kind = "furniture";
  if (p.parametric) {
    if (p.size >= 0.0f)
      f.model = makeFurniture(cls, nullptr, p.size);
    else
      f.model = makeFurniture(cls, p.typical ? nullptr : &model_rng);
  } else {
    std::string name;
    for (const CatalogEntry& e : readCatalog(mesh_dir))
      if (e.cls == className(cls) && (p.mesh.empty() ? name.empty() : e.name == p.mesh)) name = e.name;
    if (name.empty())
      throw InputError(mesh_dir, p.mesh.empty() ? std::string("no catalog mesh of class ") + className(cls)
                                                : "no catalog mesh '" + p.mesh + "' of class " + className(cls));
    f.model = loadCatalogFurniture(mesh_dir, name);
  }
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

SimulatedScene simulateScene(const ScenesParams& p, const SensorParams& sensor, std::uint64_t seed,
                             const std::string& mesh_dir) {
  std::mt19937_64 rng(seed);
  std::mt19937 model_rng(std::uint32_t(seed * 2654435761u + 5u));
  std::uniform_real_distribution<float> u(0, 1);
  auto uniform = [&](float lo, float hi) { return lo + (hi - lo) * u(rng); };
  const float sx = uniform(p.room_min, p.room_max), sy = uniform(p.room_min, p.room_max);
  SimulatedScene s;
  s.sensor = sensor;
  s.room = makeRoom(Eigen::Vector2f(-sx / 2, -sy / 2), Eigen::Vector2f(sx / 2, sy / 2));
  const std::vector<CatalogEntry> catalog = mesh_dir.empty() ? std::vector<CatalogEntry>{} : readCatalog(mesh_dir);

  // The sensor stands near one wall and looks into the room, 1.0-1.4 m up, 15-35 degrees down.
  const float cam_yaw = uniform(-0.4f, 0.4f);
  const V eye(uniform(-0.3f, 0.3f) * sx, -sy / 2 + 0.4f, uniform(1.0f, 1.4f));
  const float pitch = uniform(15.0f, 35.0f) * kDeg;
  const V fwd(std::sin(cam_yaw) * std::cos(pitch), std::cos(cam_yaw) * std::cos(pitch), -std::sin(pitch));
  const Eigen::Isometry3f cam = lookAt(eye, eye + fwd);

  std::vector<std::array<Eigen::Vector2f, 4>> taken;
  // Keep the sensor's own footprint free.
  {
    PlacedObject me;
    me.model.mesh = makeBox(V(-0.3f, -0.3f, 0), V(0.3f, 0.3f, 1));
    me.pose.translation() = V(eye.x(), eye.y(), 0);
    taken.push_back(footprint(me, 0.2f));
  }
  auto place = [&](PlacedObject o) -> bool {
    // Somewhere the sensor sees: 1.2-4 m ahead, within +-25 degrees of its heading.
    for (int attempt = 0; attempt < 60; ++attempt) {
      const float dist = uniform(1.3f, 4.0f), bearing = cam_yaw + uniform(-25.0f, 25.0f) * kDeg;
      const V c(eye.x() + dist * std::sin(bearing), eye.y() + dist * std::cos(bearing), 0);
      o.pose = Eigen::Isometry3f::Identity();
      o.pose.linear() = Eigen::AngleAxisf(uniform(-float(M_PI), float(M_PI)), V::UnitZ()).toRotationMatrix();
      o.pose.translation() = c;
      const auto fp = footprint(o, 0.15f);
      bool inside = true;
      for (const auto& q : fp)
        inside = inside && q.x() > s.room.min.x() + 0.05f && q.x() < s.room.max.x() - 0.05f &&
                 q.y() > s.room.min.y() + 0.05f && q.y() < s.room.max.y() - 0.05f;
      if (!inside) continue;
      bool clear = true;
      for (const auto& t : taken) clear = clear && !overlaps(fp, t);
      if (!clear) continue;
      taken.push_back(fp);
      s.room.objects.push_back(std::move(o));
      return true;
    }
    return false;
  };

  std::uint32_t next_id = kFirstFurnitureId;
  const bool empty = u(rng) < p.empty_probability;
  const int count = empty ? 0 : p.min_objects + int(u(rng) * float(p.max_objects - p.min_objects + 1) * 0.999f);
  for (int k = 0; k < count; ++k) {
    PlacedObject o;
    o.id = next_id++;
    o.kind = "furniture";
    const auto cls = FurnitureClass(int(u(rng) * kFurnitureClassCount * 0.999f));
    std::vector<const CatalogEntry*> meshes;
    for (const auto& e : catalog)
      if (e.cls == className(cls)) meshes.push_back(&e);
    if (!meshes.empty() && u(rng) < p.mesh_probability)
      o.model = loadCatalogFurniture(mesh_dir, meshes[std::size_t(u(rng) * float(meshes.size()) * 0.999f)]->name);
    else
      o.model = makeFurniture(cls, &model_rng);
    place(std::move(o));
  }
  if (!empty && u(rng) < p.distractor_probability) {
    std::vector<const CatalogEntry*> others;
    for (const auto& e : catalog)
      if (e.cls.empty()) others.push_back(&e);
    if (!others.empty()) {
      PlacedObject o;
      o.id = next_id++;
      o.kind = "distractor";
      o.model = loadCatalogFurniture(mesh_dir, others[std::size_t(u(rng) * float(others.size()) * 0.999f)]->name);
      place(std::move(o));
    }
  }
  const int clutter = int(u(rng) * float(p.max_clutter + 1) * 0.999f);
  for (int k = 0; k < clutter; ++k) {
    PlacedObject o;
    o.id = kFirstClutterId + std::uint32_t(k);
    o.kind = "clutter";
    o.model.cls = "clutter";
    o.model.instance = "box";
    const V half(uniform(0.08f, 0.25f), uniform(0.08f, 0.25f), 0);
    o.model.mesh = makeBox(V(-half.x(), -half.y(), 0), V(half.x(), half.y(), uniform(0.1f, 0.45f)));
    o.model.size = o.model.mesh.bounds().sizes();
    place(std::move(o));
  }

  Renderer renderer(s.room.worldObjects());
  RenderResult r = renderer.render(cam, cam, sensor, seed * 7919u + 1u);
  s.view.true_pose = cam;
  s.view.given_pose = cam;
  s.view.cloud = std::move(r.cloud);
  s.view.pixels = std::move(r.pixels);
  return s;
}

std::string viewsGroundTruthJson(const ViewSet& set, const std::vector<std::string>& files, std::uint64_t seed) {
  nlohmann::json j;
  j["format"] = "furnigraph-sim-views";
  j["version"] = 1;
  j["seed"] = seed;
  j["room"] = {{"min", {set.room.min.x(), set.room.min.y()}}, {"max", {set.room.max.x(), set.room.max.y()}},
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
  j["room"] = {{"min", {s.room.min.x(), s.room.min.y()}}, {"max", {s.room.max.x(), s.room.max.y()}},
               {"wall_height", s.room.wall_height}};
  j["sensor"] = {{"true_pose", poseJson(s.view.true_pose)},
                 {"viewpoint", poseJson(s.view.given_pose)},
                 {"intrinsics",
                  {{"width", s.sensor.width}, {"height", s.sensor.height}, {"fx", s.sensor.fx}, {"fy", s.sensor.fy},
                   {"cx", s.sensor.cx}, {"cy", s.sensor.cy}}}};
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
