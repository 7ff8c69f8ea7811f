// The virtual RGB-D sensor, the furniture library and the generators.
#include <cmath>
#include <fstream>
#include <numeric>
#include <set>

#include <gtest/gtest.h>

#include "furnigraph/error.h"
#include "furnigraph/io.h"
#include "furnigraph/sim/generate.h"
#include "test_util.h"

namespace fg::sim {
namespace {

using V = Eigen::Vector3f;

std::string meshDir() {
  return std::string(FG_SOURCE_DIR) + "/resources/meshes";
}

SensorParams noiseFree() {
  SensorParams p;
  p.noise = false;
  return p;
}

/// Analytic ray/box intersection (slab test): the oracle for the renderer.
bool rayHitsBox(const V& o, const V& d, const Eigen::AlignedBox3f& b, float& t_hit) {
  float t0 = 0, t1 = 1e30f;
  for (int a = 0; a < 3; ++a) {
    const float inv = 1.0f / d[a];
    float tn = (b.min()[a] - o[a]) * inv, tf = (b.max()[a] - o[a]) * inv;
    if (tn > tf) std::swap(tn, tf);
    t0 = std::max(t0, tn);
    t1 = std::min(t1, tf);
  }
  t_hit = t0;
  return t0 <= t1;
}

TEST(Sensor, NoiseFreeBoxPointsLieOnItsVisibleFacesAndCountMatchesTheOracle) {
  const Eigen::AlignedBox3f box(V(-0.4f, -0.3f, 0.0f), V(0.5f, 0.35f, 0.8f));
  WorldObject o;
  o.id = 7;
  o.mesh = makeBox(box.min(), box.max());
  Renderer r({o});
  const V eye(2.0f, -1.6f, 1.5f);
  const Eigen::Isometry3f pose = lookAt(eye, V(0.05f, 0.02f, 0.4f));
  const SensorParams sp = noiseFree();
  const RenderResult out = r.render(pose, pose, sp, 1);
  // Oracle: rays through every pixel centre.
  std::size_t expected = 0, mismatched = 0;
  std::array<std::size_t, 6> per_face{};
  for (int v = 0; v < sp.height; ++v)
    for (int u = 0; u < sp.width; ++u) {
      const V d = pose.linear() * V(float((u - sp.cx) / sp.fx), float((v - sp.cy) / sp.fy), 1.0f);
      float t = 0;
      const bool hit = rayHitsBox(eye, d, box, t) && t >= sp.min_range && t <= sp.max_range;
      expected += hit;
      const std::size_t i = std::size_t(v) * std::size_t(sp.width) + std::size_t(u);
      const bool got = out.cloud.points[i].allFinite();
      mismatched += hit != got;
      if (!got) continue;
      EXPECT_EQ(out.cloud.label[i], 7u);
      const V w = pose * out.cloud.points[i];
      // Distance to the nearest face, and which face.
      float best = 1e9f;
      int face = -1;
      for (int a = 0; a < 3; ++a)
        for (int s = 0; s < 2; ++s) {
          const float dist = std::abs(w[a] - (s ? box.max()[a] : box.min()[a]));
          if (dist < best) best = dist, face = 2 * a + s;
        }
      ASSERT_LT(best, 1e-3f) << "pixel " << u << "," << v;
      ++per_face[std::size_t(face)];
    }
  EXPECT_EQ(out.pixels.at(7), std::accumulate(per_face.begin(), per_face.end(), std::size_t(0)));
  EXPECT_LE(mismatched, expected / 500) << "renderer and oracle disagree on edge pixels only";
  // Seen from (+x, -y, +z): faces x = max, y = min, z = max are visible; the others are not.
  EXPECT_GT(per_face[1], 1000u);  // +x
  EXPECT_GT(per_face[2], 1000u);  // -y
  EXPECT_GT(per_face[5], 1000u);  // +z
  EXPECT_EQ(per_face[0], 0u);
  EXPECT_EQ(per_face[3], 0u);
  EXPECT_EQ(per_face[4], 0u);
}

class FloorNoise : public ::testing::TestWithParam<float> {};

TEST_P(FloorNoise, AxialNoiseAndQuantisationMatchTheKinectModel) {
  const float h = GetParam();
  WorldObject floor;
  floor.id = 1;
  floor.mesh = makeBox(V(-20, -20, -0.1f), V(20, 20, 0));
  Renderer r({floor});
  // Looking straight down from height h: depth = h everywhere near the centre.
  const Eigen::Isometry3f pose = lookAt(V(0, 0, h), V(0, 0, 0));
  SensorParams sp;
  const RenderResult out = r.render(pose, pose, sp, 42);
  double sum = 0, sq = 0;
  std::size_t n = 0;
  for (int v = 200; v < 280; ++v)
    for (int u = 280; u < 360; ++u) {
      const auto& p = out.cloud.points[std::size_t(v) * 640 + std::size_t(u)];
      if (!p.allFinite()) continue;
      const double z = double(p.z());
      sum += z;
      sq += z * z;
      ++n;
    }
  ASSERT_GT(n, 6000u);
  const double mean = sum / double(n), sd = std::sqrt(sq / double(n) - mean * mean);
  // Model: axial Gaussian sigma(z), then rounding to 1/8 px of disparity (variance step^2 / 12).
  const double sigma = double(axialSigma(sp, h));
  const double step = double(h) * double(h) / (double(sp.baseline) * sp.fx) * double(sp.disparity_step_px);
  const double model = std::sqrt(sigma * sigma + step * step / 12.0);
  EXPECT_NEAR(sd, model, 0.2 * model) << "h = " << h << " m, sigma " << sigma << ", step " << step;
  EXPECT_NEAR(mean, double(h), 0.3 * model + 0.002);
}

INSTANTIATE_TEST_SUITE_P(Distances, FloorNoise, ::testing::Values(1.0f, 2.0f, 3.0f));

TEST(Sensor, NoiseDropsReturnsAtDepthEdgesAndGrazingAngles) {
  Room room = makeRoom(Eigen::Vector2f(-3, -3), Eigen::Vector2f(3, 3));
  PlacedObject chair;
  chair.id = kFirstFurnitureId;
  chair.kind = "furniture";
  chair.model = makeFurniture(FurnitureClass::Chair);
  room.objects.push_back(chair);
  Renderer r(room.worldObjects());
  const Eigen::Isometry3f pose = lookAt(V(0, -2.0f, 1.2f), V(0, 0, 0.45f));
  const RenderResult clean = r.render(pose, pose, noiseFree(), 3);
  const RenderResult noisy = r.render(pose, pose, SensorParams{}, 3);
  const std::size_t a = computeStats(clean.cloud).finite, b = computeStats(noisy.cloud).finite;
  EXPECT_LT(b, a);
  // Missing returns concentrate next to the chair (the projector's shadow), not in the open floor.
  std::size_t missing_near_chair = 0;
  for (std::size_t i = 0; i < clean.cloud.size(); ++i)
    if (clean.cloud.points[i].allFinite() && !noisy.cloud.points[i].allFinite()) {
      const std::size_t u = i % 640;
      for (std::size_t k = u > 12 ? u - 12 : 0; k < std::min<std::size_t>(640, u + 12); ++k)
        if (clean.cloud.label[i - u + k] == kFirstFurnitureId) {
          ++missing_near_chair;
          break;
        }
    }
  EXPECT_GT(missing_near_chair, 300u);

  // Grazing incidence: a floor seen from 0.3 m up; beyond 82 degrees (about 2.1 m away) most
  // returns are missing (they go from 75 degrees to none at 88), while the noise-free render has them.
  WorldObject floor;
  floor.id = 1;
  floor.mesh = makeBox(V(-20, -20, -0.1f), V(20, 20, 0));
  Renderer fr({floor});
  const V eye(0, 0, 0.3f);
  const Eigen::Isometry3f low = lookAt(eye, V(0, 3.0f, 0));
  const RenderResult fc = fr.render(low, low, noiseFree(), 5), fn = fr.render(low, low, SensorParams{}, 5);
  std::size_t grazing_clean = 0, grazing_kept = 0;
  for (std::size_t i = 0; i < fc.cloud.size(); ++i) {
    if (!fc.cloud.points[i].allFinite()) continue;
    const V w = low * fc.cloud.points[i];
    if (std::atan2((w - eye).head<2>().norm(), 0.3f) < 82.0f * float(M_PI) / 180.0f) continue;
    ++grazing_clean;
    grazing_kept += fn.cloud.points[i].allFinite();
  }
  ASSERT_GT(grazing_clean, 5000u);
  EXPECT_LT(double(grazing_kept) / double(grazing_clean), 0.6);
}

TEST(Sensor, IdImageAgreesWithTheGeometry) {
  SensorParams sp = noiseFree();
  const SimulatedScene s = simulateScene(ScenesParams{}, sp, 11, meshDir());
  const Eigen::Isometry3f pose = s.view.true_pose;
  std::map<std::uint32_t, const PlacedObject*> by_id;
  for (const auto& o : s.room.objects) by_id[o.id] = &o;
  std::size_t checked = 0;
  for (std::size_t i = 0; i < s.view.cloud.size(); i += 3) {
    const auto& p = s.view.cloud.points[i];
    if (!p.allFinite()) continue;
    const std::uint32_t id = s.view.cloud.label[i];
    ASSERT_TRUE(by_id.count(id)) << "unknown id " << id;
    const PlacedObject& o = *by_id[id];
    // The point, in the object's local frame, lies in (on) its mesh bounds.
    const V local = o.pose.inverse() * (pose * p);
    Eigen::AlignedBox3f b = o.model.mesh.bounds();
    b.extend(b.min() - V::Constant(2e-3f)).extend(b.max() + V::Constant(2e-3f));
    ASSERT_TRUE(b.contains(local)) << o.kind << " " << o.model.instance;
    if (o.kind == "floor") {
      ASSERT_NEAR((pose * p).z(), 0.0f, 1e-3f);
    }
    ++checked;
  }
  EXPECT_GT(checked, 50000u);
}

TEST(Generators, SameSeedGivesByteIdenticalFilesOtherSeedsDiffer) {
  test::TempDir dir;
  auto write = [&](std::uint64_t seed, const std::string& name) {
    ViewsParams vp;
    vp.count = 2;
    vp.pose_error_translation = 0.02f;
    vp.pose_error_rotation_deg = 1.5f;
    const ViewSet set = simulateViews(FurnitureClass::Couch, vp, SensorParams{}, seed);
    savePcd(set.views[1].cloud, dir.file(name));
    std::ifstream in(dir.file(name), std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  const std::string a = write(5, "a.pcd"), b = write(5, "b.pcd"), c = write(6, "c.pcd");
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(Generators, ViewsCircleTheFurnitureAndCarryThePoseError) {
  ViewsParams vp;
  vp.pose_error_translation = 0.02f;
  vp.pose_error_rotation_deg = 1.5f;
  const ViewSet set = simulateViews(FurnitureClass::DiningTable, vp, SensorParams{}, 9);
  ASSERT_EQ(set.views.size(), 8u);
  for (const auto& v : set.views) {
    EXPECT_NEAR(v.true_pose.translation().z(), vp.height, 1e-4f);
    const Eigen::Isometry3f err = v.true_pose.inverse() * v.given_pose;
    EXPECT_LE(err.translation().norm(), 0.02f + 1e-5f);
    EXPECT_LE(Eigen::AngleAxisf(err.rotation()).angle(), 1.5f * float(M_PI) / 180.0f + 1e-5f);
    EXPECT_GT(v.pixels.at(set.furniture_id), 3000u) << "the table is in every view";
    // VIEWPOINT is the given (erroneous) pose, per PCL's convention.
    EXPECT_TRUE(v.cloud.viewpoint.matrix().isApprox(v.given_pose, 1e-5f));
  }
  // The first view is in front of the furniture (-y side).
  EXPECT_LT(set.views[0].true_pose.translation().y(), -1.0f);
}

TEST(Furniture, ParametricModelsRespectTheirDimensionRanges) {
  std::mt19937 rng(3);
  struct Range {
    FurnitureClass c;
    float lo, hi;
    const char* main;
  };
  const Range ranges[] = {
      {FurnitureClass::DiningTable, 0.72f, 0.78f, "top"}, {FurnitureClass::Chair, 0.42f, 0.48f, "seat"},
      {FurnitureClass::Couch, 0.40f, 0.48f, "seat"},      {FurnitureClass::CenterTable, 0.35f, 0.50f, "top"},
      {FurnitureClass::Bed, 0.45f, 0.65f, "mattress"},    {FurnitureClass::ChestOfDrawers, 0.70f, 1.20f, "top"}};
  for (const Range& r : ranges)
    for (int k = 0; k < 40; ++k) {
      const FurnitureModel m = makeFurniture(r.c, &rng);
      EXPECT_GE(m.main_height, r.lo) << m.cls;
      EXPECT_LE(m.main_height, r.hi) << m.cls;
      EXPECT_NEAR(m.mesh.bounds().min().z(), 0.0f, 1e-6f) << m.cls << " stands on the floor";
      const auto main = std::find_if(m.parts.begin(), m.parts.end(), [&](const Part& p) { return p.name == r.main; });
      ASSERT_NE(main, m.parts.end()) << m.cls;
      EXPECT_EQ(main->component, "horizontal");
      EXPECT_NEAR(main->box.max().z(), m.main_height, 1e-5f);
    }
  // Without a generator, every dimension sits at the quantile asked for: 0 the smallest piece,
  // 1 the largest, 0.5 (the default) the middle of every range.
  for (const Range& r : ranges) {
    EXPECT_NEAR(makeFurniture(r.c, nullptr, 0.0f).main_height, r.lo, 1e-6f);
    EXPECT_NEAR(makeFurniture(r.c, nullptr, 1.0f).main_height, r.hi, 1e-6f);
    EXPECT_NEAR(makeFurniture(r.c, nullptr, 0.25f).main_height, r.lo + 0.25f * (r.hi - r.lo), 1e-6f);
    EXPECT_NEAR(makeFurniture(r.c).main_height, 0.5f * (r.lo + r.hi), 1e-6f);
    EXPECT_LT(makeFurniture(r.c, nullptr, 0.0f).size.x(), makeFurniture(r.c, nullptr, 1.0f).size.x()) << className(r.c);
  }
  EXPECT_THROW(makeFurniture(FurnitureClass::Bed, nullptr, 1.5f), InputError);
  EXPECT_THROW(makeFurniture(FurnitureClass::Bed, nullptr, -0.1f), InputError);
  ViewsParams sized;
  sized.count = 1;
  sized.size = 1.0f;
  const ViewSet set = simulateViews(FurnitureClass::ChestOfDrawers, sized, SensorParams{}, 1);
  const auto piece = std::find_if(set.room.objects.begin(), set.room.objects.end(),
                                  [&](const PlacedObject& o) { return o.id == set.furniture_id; });
  ASSERT_NE(piece, set.room.objects.end());
  EXPECT_NEAR(piece->model.main_height, 1.20f, 1e-6f);
  const FurnitureModel table = makeFurniture(FurnitureClass::DiningTable);
  EXPECT_EQ(std::count_if(table.parts.begin(), table.parts.end(), [](const Part& p) { return p.component == "leg"; }),
            4);
  const FurnitureModel chair = makeFurniture(FurnitureClass::Chair);
  EXPECT_EQ(std::count_if(chair.parts.begin(), chair.parts.end(), [](const Part& p) { return p.name == "backrest"; }),
            1);
}

TEST(Furniture, CatalogMeshesAreScaledToTheirRealSizeZUpOnTheFloor) {
  const auto catalog = readCatalog(meshDir());
  ASSERT_EQ(catalog.size(), 29u);
  for (const char* name : {"chair2", "sofa", "table", "bookcase", "bed"}) {
    const FurnitureModel m = loadCatalogFurniture(meshDir(), name);
    const auto e = std::find_if(catalog.begin(), catalog.end(), [&](const CatalogEntry& c) { return c.name == name; });
    const V size = m.mesh.bounds().sizes();
    EXPECT_NEAR(size.x(), e->size_cm.x() / 100, 1e-3f) << name;
    EXPECT_NEAR(size.y(), e->size_cm.y() / 100, 1e-3f) << name;
    EXPECT_NEAR(size.z(), e->size_cm.z() / 100, 1e-3f) << name;  // the catalog's height is the model's y
    EXPECT_NEAR(m.mesh.bounds().min().z(), 0.0f, 1e-5f) << name;
  }
  // The main surface of each piece of the six classes, seen from above (the evaluation counts its
  // returns as it does a parametric piece's top): within its class's range, one 4 cm band, and most
  // of the piece's footprint (a seat 0.43 x 0.41 m of a 0.49 x 0.50 m chair).
  const std::map<std::string, std::pair<float, float>> range = {
      {"dining_table", {0.72f, 0.78f}}, {"chair", {0.42f, 0.48f}}, {"couch", {0.30f, 0.48f}},
      {"center_table", {0.35f, 0.50f}}, {"bed", {0.45f, 0.65f}},   {"chest_of_drawers", {0.60f, 1.20f}}};
  int classed = 0;
  for (const CatalogEntry& e : catalog) {
    if (e.cls.empty()) continue;
    ++classed;
    const FurnitureModel m = loadCatalogFurniture(meshDir(), e.name);
    const auto top = std::find_if(m.parts.begin(), m.parts.end(), [](const Part& p) { return p.name == "top"; });
    ASSERT_NE(top, m.parts.end()) << e.name;
    EXPECT_EQ(top->component, "horizontal") << e.name;
    EXPECT_FLOAT_EQ(m.main_height, top->box.max().z()) << e.name;
    EXPECT_GE(m.main_height, range.at(e.cls).first) << e.name;
    EXPECT_LE(m.main_height, range.at(e.cls).second) << e.name;
    EXPECT_LE(top->box.sizes().z(), 0.045f) << e.name;
    EXPECT_GE(top->box.sizes().x() * top->box.sizes().y(), 0.5f * m.size.x() * m.size.y()) << e.name;
  }
  EXPECT_EQ(classed, 13);
  EXPECT_NEAR(loadCatalogFurniture(meshDir(), "table").main_height, 0.74f, 0.005f);
  EXPECT_NEAR(loadCatalogFurniture(meshDir(), "chest").main_height, 0.80f, 0.005f);
  EXPECT_EQ(loadCatalogFurniture(meshDir(), "bookcase").cls, "distractor:bookcase");
  EXPECT_EQ(loadCatalogFurniture(meshDir(), "dresser").cls, "chest_of_drawers");
}

TEST(Generators, ScenesPlaceNonOverlappingFurnitureWithGroundTruth) {
  ScenesParams sp;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const SimulatedScene s = simulateScene(sp, SensorParams{}, seed, meshDir());
    int pieces = 0;
    for (const auto& o : s.room.objects) pieces += o.kind == "furniture";
    EXPECT_GE(pieces, 1);
    EXPECT_LE(pieces, 5);
    const std::string gt = sceneGroundTruthJson(s, "scene.pcd", seed);
    EXPECT_NE(gt.find("\"pixels\""), std::string::npos);
    EXPECT_NE(gt.find("\"class\""), std::string::npos);
    // Furniture footprints do not overlap: no two objects share a floor cell of 5 cm.
    std::map<std::pair<int, int>, std::uint32_t> cell;
    for (const auto& o : s.room.objects) {
      if (o.kind != "furniture" && o.kind != "distractor") continue;
      const Eigen::AlignedBox3f b = o.model.mesh.bounds();
      for (float x = b.min().x() + 0.05f; x < b.max().x() - 0.05f; x += 0.05f)
        for (float y = b.min().y() + 0.05f; y < b.max().y() - 0.05f; y += 0.05f) {
          const V w = o.pose * V(x, y, 0);
          const auto key = std::make_pair(int(std::floor(w.x() / 0.05f)), int(std::floor(w.y() / 0.05f)));
          auto [it, fresh] = cell.emplace(key, o.id);
          EXPECT_TRUE(fresh || it->second == o.id) << "objects " << it->second << " and " << o.id << " overlap";
        }
    }
  }
}

TEST(Sensor, TheTimeOfFlightProfileHasItsNoiseNoStepsAndFlyingPixels) {
  // A wall 2.5 m ahead and a box 1.5 m ahead before it: the wall's depths scatter by the profile's
  // sigma(2.5 m) with no disparity steps, and pixels beside the box's edges take depths between.
  WorldObject wall, box;
  wall.id = 2;
  wall.mesh = makeBox(V(-5, 2.5f, -5), V(5, 2.6f, 5));
  box.id = kFirstFurnitureId;
  box.mesh = makeBox(V(-0.3f, 1.5f, -0.3f), V(0.3f, 1.8f, 0.3f));
  Renderer r({wall, box});
  const Eigen::Isometry3f pose = lookAt(V(0, 0, 0), V(0, 1, 0));
  SensorParams tof = sensorProfile("tof");
  const RenderResult out = r.render(pose, pose, tof, 7);
  ASSERT_EQ(out.cloud.width, 512u);
  ASSERT_EQ(out.cloud.height, 424u);
  std::vector<double> wall_z;
  std::set<float> distinct;
  std::size_t between = 0;
  for (std::size_t i = 0; i < out.cloud.size(); ++i) {
    const V& q = out.cloud.points[i];
    if (!q.allFinite()) continue;
    if (out.cloud.label[i] == 2 && std::abs(q.x()) > 0.6f * q.z() / 1.5f + 0.1f && std::abs(q.y()) < 0.5f) {
      wall_z.push_back(double(q.z()));
      distinct.insert(q.z());
    }
    between += q.z() > 1.6f && q.z() < 2.4f;
  }
  ASSERT_GT(wall_z.size(), 5000u);
  const double mean = std::accumulate(wall_z.begin(), wall_z.end(), 0.0) / double(wall_z.size());
  double var = 0;
  for (double z : wall_z) var += (z - mean) * (z - mean);
  const double sigma = std::sqrt(var / double(wall_z.size()));
  EXPECT_NEAR(mean, 2.5, 0.002);
  EXPECT_NEAR(sigma, double(axialSigma(tof, 2.5f)), 0.25 * double(axialSigma(tof, 2.5f)));
  EXPECT_GT(distinct.size(), wall_z.size() / 2);  // no quantisation to disparity steps
  EXPECT_GT(between, 100u);                       // flying pixels at the box's outline
  tof.flying_pixels = 0.0f;
  const RenderResult clean = r.render(pose, pose, tof, 7);
  std::size_t clean_between = 0;
  for (const V& q : clean.cloud.points) clean_between += q.allFinite() && q.z() > 1.6f && q.z() < 2.4f;
  EXPECT_EQ(clean_between, 0u);
  EXPECT_THROW(sensorProfile("kinect9"), InputError);
}

TEST(Generators, DecimationKeepsTheDensityAskedFor) {
  // A 2 x 3 m floor sampled every 5 mm, decimated to 400 points per m^2: about 2400 points, and
  // about as many when the floor is noisy (5 mm sigma).
  Cloud dense;
  for (int i = 0; i < 400; ++i)
    for (int j = 0; j < 600; ++j)
      dense.points.emplace_back(0.0025f + 0.005f * float(i), 0.0025f + 0.005f * float(j), 0.0f);
  dense.label.assign(dense.points.size(), 1);
  dense.width = std::uint32_t(dense.points.size());
  const Cloud d = decimate(dense, 400.0f, 3);
  EXPECT_NEAR(double(d.size()) / 6.0, 400.0, 40.0);
  EXPECT_EQ(d.label.size(), d.size());
  EXPECT_EQ(d.height, 1u);
  std::mt19937 g(5);
  std::normal_distribution<float> noise(0.0f, 0.005f);
  for (auto& q : dense.points) q.z() = noise(g);
  EXPECT_NEAR(double(decimate(dense, 400.0f, 3).size()) / 6.0, 400.0, 60.0);

  ScenesParams sp;
  sp.fused_probability = 1.0f;
  sp.density_min = sp.density_max = 300.0f;
  bool world = false, sensor = false;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const SimulatedScene s = simulateScene(sp, SensorParams{}, seed, meshDir());
    EXPECT_TRUE(s.fused);
    EXPECT_FALSE(s.view.cloud.organized());
    EXPECT_GE(s.fused_poses.size(), 2u);
    (s.world_frame ? world : sensor) = true;
    // The floor, where the views saw it, at about 300 points per m^2: count its points in the
    // 1 m^2 cell of the most points.
    Cloud c = s.view.cloud;
    if (!s.world_frame) applyViewpoint(c);
    std::map<std::pair<int, int>, int> cells;
    for (std::size_t i = 0; i < c.size(); ++i)
      if (c.label[i] == kFloorId) ++cells[{int(std::floor(c.points[i].x())), int(std::floor(c.points[i].y()))}];
    int most = 0;
    for (const auto& [k, n] : cells) most = std::max(most, n);
    EXPECT_GT(most, 250) << seed;
    EXPECT_LT(most, 360) << seed;
    const std::string gt = sceneGroundTruthJson(s, "scene.pcd", seed);
    EXPECT_NE(gt.find("\"organized\": false"), std::string::npos);
    EXPECT_EQ(gt.find("\"up\": \"+z\"") != std::string::npos, s.world_frame);
  }
  EXPECT_TRUE(world && sensor);
}

/// The distances from the two back corners of `o`'s footprint (local +y, a bed's head) to the
/// nearest wall.
std::pair<float, float> backGaps(const SimulatedScene& s, const PlacedObject& o) {
  const Eigen::AlignedBox3f b = o.model.mesh.bounds();
  float gap[2];
  for (int k = 0; k < 2; ++k) {
    const V w = o.pose * V(k ? b.max().x() : b.min().x(), b.max().y(), 0);
    gap[k] = std::min({w.x() - s.room.min.x(), s.room.max.x() - w.x(), w.y() - s.room.min.y(), s.room.max.y() - w.y()});
  }
  return {gap[0], gap[1]};
}

TEST(Generators, ABedStandsAgainstAWallWithItsNightStandsTouchingIt) {
  ScenesParams sp;
  sp.arrangement_probability = 1.0f;
  sp.min_objects = sp.max_objects = 3;
  sp.distractor_probability = 0.0f;
  int beds = 0;
  for (std::uint64_t seed = 1; seed <= 30 && beds < 3; ++seed) {
    const SimulatedScene s = simulateScene(sp, SensorParams{}, seed, meshDir());
    for (std::size_t k = 0; k < s.room.objects.size(); ++k) {
      const PlacedObject& bed = s.room.objects[k];
      if (bed.model.cls != "bed") continue;
      ++beds;
      // Its head against a wall: both back corners of its footprint within 3 cm of it, inside the room.
      const auto [g0, g1] = backGaps(s, bed);
      EXPECT_GE(std::min(g0, g1), 0.0f) << seed;
      EXPECT_LE(std::max(g0, g1), 0.031f) << seed;
      // The head (local +y) faces the wall: the front (sin yaw, -cos yaw) points into the room.
      const float yaw = std::atan2(bed.pose.linear()(1, 0), bed.pose.linear()(0, 0));
      const Eigen::Vector2f front(std::sin(yaw), -std::cos(yaw));
      const Eigen::Vector2f inward = -bed.pose.translation().head<2>().normalized();
      EXPECT_GT(front.dot(inward), 0.0f) << seed;
      // A night stand right after it, within 5 cm of its side.
      ASSERT_LT(k + 1, s.room.objects.size());
      const PlacedObject& stand = s.room.objects[k + 1];
      EXPECT_EQ(stand.kind, "distractor");
      const V local = bed.pose.inverse() * stand.pose.translation();
      const Eigen::AlignedBox3f bb = bed.model.mesh.bounds(), sb = stand.model.mesh.bounds();
      EXPECT_LE(std::abs(local.x()) - 0.5f * bb.sizes().x() - 0.5f * sb.sizes().x(), 0.051f) << seed;
      // And the ground truth says where its front faces.
      const std::string gt = sceneGroundTruthJson(s, "scene.pcd", seed);
      EXPECT_NE(gt.find("\"front\""), std::string::npos);
    }
  }
  EXPECT_GE(beds, 3);
}

}  // namespace
}  // namespace fg::sim
