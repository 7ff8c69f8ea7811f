#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "furnigraph/error.h"
#include "furnigraph/io.h"
#include "furnigraph/level.h"
#include "test_util.h"

namespace fg {
namespace {

constexpr float kDeg = float(M_PI / 180.0);

struct ZStats {
  double near_floor = 0;  // share of finite points with |z| < 2 cm
  double below = 0;       // share with z < -5 cm
  double above = 0;       // share with z > 10 cm
};

ZStats zStats(const Cloud& c) {
  ZStats s;
  std::size_t n = 0;
  for (const auto& p : c.points) {
    if (!p.allFinite()) continue;
    ++n;
    s.near_floor += std::abs(p.z()) < 0.02f;
    s.below += p.z() < -0.05f;
    s.above += p.z() > 0.10f;
  }
  s.near_floor /= double(n);
  s.below /= double(n);
  s.above /= double(n);
  return s;
}

/// Median |z| of the points with |z| < 5 cm: the floor's spread around z = 0.
float floorSpread(const Cloud& c) {
  std::vector<float> v;
  for (const auto& p : c.points)
    if (p.allFinite() && std::abs(p.z()) < 0.05f) v.push_back(std::abs(p.z()));
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
  return v[v.size() / 2];
}

TEST(Level, AnImplausibleFloorIsWarnedOf) {
  // A room patch seen from 1.2 m: a plausible floor, no warning.
  const Cloud world = test::levelScene();
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
  pose.linear() = Eigen::AngleAxisf(-1.9f, Eigen::Vector3f::UnitX()).toRotationMatrix();
  pose.translation() = Eigen::Vector3f(0.3f, -2.0f, 1.2f);
  auto seenFrom = [&](const Eigen::Isometry3f& at, const Cloud& c) {
    Cloud s = c;
    transformPoints(s, at.inverse());
    s.origin.setZero();  // the sensor, at the origin of its own frame
    s.viewpoint = Pose::fromMatrix(at);
    return s;
  };
  Cloud low = seenFrom(pose, world);
  LevelParams force;
  force.mode = LevelMode::Force;
  EXPECT_TRUE(levelCloud(low, force).warnings.empty());
  // The same from 4.5 m up: the floor found lies more than 3 m below the sensor.
  Eigen::Isometry3f high_pose = pose;
  high_pose.translation().z() = 4.5f;
  Cloud high = seenFrom(high_pose, world);
  const LevelResult hr = levelCloud(high, force);
  ASSERT_EQ(hr.warnings.size(), 1u);
  EXPECT_NE(hr.warnings[0].find("4.5 m below the sensor"), std::string::npos) << hr.warnings[0];
  // A world-frame room patch with a wall 2.5 m high at its edge, levelled with a wrong up prior
  // (-x): the wall is taken for the floor, and the real floor reaches 4 m above it.
  Cloud walled = world;
  for (float y = -2.0f; y < 2.0f; y += 0.02f)
    for (float z = 0.0f; z < 2.5f; z += 0.02f) walled.points.emplace_back(2.0f, y, z);
  walled.width = std::uint32_t(walled.points.size());
  LevelParams wrong = force;
  wrong.up = UpPrior::NegX;
  const LevelResult wr = levelCloud(walled, wrong);
  EXPECT_GT(wr.tilt_deg, 80.0f);
  ASSERT_EQ(wr.warnings.size(), 1u);
  EXPECT_NE(wr.warnings[0].find("above the floor found: it may be a wall"), std::string::npos) << wr.warnings[0];
}

TEST(Level, ExactViewpointGivesTheWorldFrameAndKeepsIt) {
  const Cloud world = test::levelScene();
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();  // a camera 1.2 m up, tilted, yawed
  pose.linear() =
      (Eigen::AngleAxisf(0.7f, Eigen::Vector3f::UnitZ()) * Eigen::AngleAxisf(-1.9f, Eigen::Vector3f::UnitX()))
          .toRotationMatrix();
  pose.translation() = Eigen::Vector3f(0.3f, -2.0f, 1.2f);
  Cloud sensor = world;
  transformPoints(sensor, pose.inverse());
  sensor.origin.setZero();  // as read: the points in the sensor's frame
  sensor.viewpoint = Pose::fromMatrix(pose);
  const LevelResult r = levelCloud(sensor);
  EXPECT_TRUE(r.viewpoint_applied);
  EXPECT_TRUE(r.was_level);
  EXPECT_FALSE(r.levelled);
  EXPECT_TRUE(sensor.viewpoint.isIdentity());
  for (std::size_t i = 0; i < world.size(); i += 37) EXPECT_LT((sensor.points[i] - world.points[i]).norm(), 1e-4f);
  // The origin is now where the sensor stood, and the cloud says so (verification buffers from it).
  EXPECT_LT((sensor.origin - pose.translation()).norm(), 1e-4f);
  EXPECT_TRUE(sensor.sensorKnown());
  EXPECT_TRUE(finitePoints(sensor).sensorKnown());
  // An unorganized cloud in a world frame (no VIEWPOINT) has no known sensor.
  ASSERT_FALSE(world.organized());
  Cloud plain = world;
  levelCloud(plain);
  EXPECT_FALSE(plain.sensorKnown());
}

class TiltedFloor : public ::testing::TestWithParam<unsigned> {};

TEST_P(TiltedFloor, IsLevelledToTheKnownAnswer) {
  // A noisy scene tilted by a random rotation (up to 35 degrees) and shifted; identity VIEWPOINT;
  // the up prior is +z (the tilt is within the prior's cone).
  std::mt19937 rng(GetParam());
  std::uniform_real_distribution<float> u(-1, 1);
  const Cloud world = test::levelScene(4.0f, 0.02f, 0.75f, 0.004f, GetParam());
  const Eigen::Vector3f axis = Eigen::Vector3f(u(rng), u(rng), 0.2f * u(rng)).normalized();
  const float angle = (5.0f + 30.0f * std::abs(u(rng))) * kDeg;
  Eigen::Isometry3f tilt = Eigen::Isometry3f::Identity();
  tilt.linear() = Eigen::AngleAxisf(angle, axis).toRotationMatrix();
  tilt.translation() = Eigen::Vector3f(u(rng), u(rng), 1.5f * u(rng));
  Cloud c = world;
  transformPoints(c, tilt);
  LevelParams p;
  p.up = UpPrior::PosZ;
  const LevelResult r = levelCloud(c, p);
  ASSERT_TRUE(r.levelled) << r.summary;
  // The floor's tilt is the angle of R z to z (the rotation axis is not horizontal).
  const float true_tilt = std::acos((tilt.linear() * Eigen::Vector3f::UnitZ()).z()) / kDeg;
  EXPECT_NEAR(r.tilt_deg, true_tilt, 0.1);
  // The levelled up axis is the world's: the rotation part equals tilt^-1 up to a yaw.
  const Eigen::Vector3f up = (r.transform.linear() * tilt.linear()) * Eigen::Vector3f::UnitZ();
  EXPECT_GT(up.z(), std::cos(0.3f * kDeg));
  // The table top is at its height, the floor at zero.
  const Eigen::Vector3f table = r.transform * (tilt * Eigen::Vector3f(0.0f, 0.0f, 0.75f));
  EXPECT_NEAR(table.z(), 0.75f, 0.01f);
  EXPECT_LT(floorSpread(c), 0.006f);
}

INSTANTIATE_TEST_SUITE_P(Seeds, TiltedFloor, ::testing::Values(1u, 2u, 3u, 4u, 5u, 6u));

TEST(Level, CameraFrameCloudUsesTheSensorsDownAxis) {
  // A Kinect-like optical frame (x right, y down, z forward), looking 25 degrees down, 1.1 m up.
  Cloud world = test::levelScene(5.0f, 0.02f);
  // A wall 2.5 m ahead, taller and larger than the visible floor.
  for (float x = -2.5f; x < 2.5f; x += 0.02f)
    for (float z = 0.0f; z < 2.6f; z += 0.02f) world.points.emplace_back(x, 2.5f, z);
  world.width = std::uint32_t(world.size());
  Eigen::Isometry3f cam = Eigen::Isometry3f::Identity();
  // optical axes in the world: z forward = +y tilted down, x right = +x, y down
  const Eigen::Matrix3f look = (Eigen::AngleAxisf(-25.0f * kDeg, Eigen::Vector3f::UnitX()) *
                                Eigen::AngleAxisf(-90.0f * kDeg, Eigen::Vector3f::UnitX()))
                                   .toRotationMatrix();
  cam.linear() = look;
  cam.translation() = Eigen::Vector3f(0, -2.0f, 1.1f);
  Cloud c = world;
  transformPoints(c, cam.inverse());  // identity VIEWPOINT: the points are simply in the camera frame
  const LevelResult r = levelCloud(c);
  ASSERT_TRUE(r.levelled) << r.summary;
  const ZStats s = zStats(c);
  EXPECT_LT(s.below, 0.001);
  EXPECT_GT(s.above, 0.3);  // the wall and the table stand up, not down
  const Eigen::Vector3f table = r.transform * (cam.inverse() * Eigen::Vector3f(0, 0, 0.75f));
  EXPECT_NEAR(table.z(), 0.75f, 0.01f);
}

TEST(Level, LevellingIsIdempotent) {
  Cloud c = test::levelScene(4.0f, 0.02f, 0.75f, 0.003f);
  transformPoints(c, Eigen::Isometry3f(Eigen::AngleAxisf(0.3f, Eigen::Vector3f::UnitX())));
  LevelParams p;
  p.up = UpPrior::PosZ;
  ASSERT_TRUE(levelCloud(c, p).levelled);
  const LevelResult again = levelCloud(c, p);
  EXPECT_TRUE(again.was_level) << again.summary;
  EXPECT_TRUE(again.transform.isApprox(Eigen::Isometry3f::Identity()));
  EXPECT_TRUE(checkLevel(c).level);
}

TEST(Level, NoFloorIsAClearError) {
  Cloud wall;
  for (float x = -2; x < 2; x += 0.02f)
    for (float y = -1; y < 1; y += 0.02f) wall.points.emplace_back(x, y, 3.0f);  // a wall facing the camera
  wall.width = std::uint32_t(wall.size());
  try {
    levelCloud(wall, {}, "wall.pcd");
    FAIL() << "a bare wall is nothing to level";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("finite points lie on one plane"), std::string::npos) << e.what();
  }
  // A picture on the wall, 5 cm in front of it: no longer one plane, and still no floor.
  for (float x = -0.3f; x < 0.3f; x += 0.02f)
    for (float y = -0.2f; y < 0.2f; y += 0.02f) wall.points.emplace_back(x, y, 2.95f);
  wall.width = std::uint32_t(wall.size());
  try {
    levelCloud(wall, {}, "wall.pcd");
    FAIL() << "a wall is not a floor";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("wall.pcd: no floor found"), std::string::npos) << e.what();
  }
}

TEST(Level, OffModeOnlyAppliesTheViewpoint) {
  Cloud c = test::levelScene(1.0f, 0.05f);
  c.viewpoint.translation = Eigen::Vector3f(0, 0, 1);
  LevelParams p;
  p.mode = LevelMode::Off;
  const Eigen::Vector3f before = c.points[0];
  const LevelResult r = levelCloud(c, p);
  EXPECT_TRUE(r.viewpoint_applied);
  EXPECT_FALSE(r.levelled);
  EXPECT_TRUE(c.points[0].isApprox(before + Eigen::Vector3f(0, 0, 1)));
}

// An object cloud without its floor (what register and author write): a floor search takes one of
// its sides for the floor, so a cloud whose file marks it level is kept as it is in auto mode.
TEST(Level, AMarkedObjectCloudWithoutFloorIsKeptAsItIs) {
  Cloud object;
  for (const auto& p : test::levelScene().points)
    if (p.z() > 0.03f) object.points.push_back(p);  // the table alone
  // and a 1 m x 0.7 m side panel, the largest plane, upright
  for (float x = -0.5f; x < 0.5f; x += 0.01f)
    for (float z = 0.05f; z < 0.75f; z += 0.01f) object.points.emplace_back(x, 0.45f, z);
  object.width = std::uint32_t(object.size());
  object.known_level = true;
  Cloud kept = object;
  const LevelResult r = levelCloud(kept);
  EXPECT_TRUE(r.was_level) << r.summary;
  EXPECT_FALSE(r.levelled);
  EXPECT_NE(r.summary.find("marked level"), std::string::npos) << r.summary;
  EXPECT_TRUE(kept.known_level);
  for (std::size_t i = 0; i < object.size(); i += 17) EXPECT_EQ(kept.points[i], object.points[i]);
  EXPECT_TRUE(checkLevel(object).level);
  EXPECT_TRUE(checkLevel(object).marked);
  // Force re-estimates the floor whatever the file says.
  Cloud forced = object;
  LevelParams force;
  force.mode = LevelMode::Force;
  try {
    EXPECT_FALSE(levelCloud(forced, force).was_level);
  } catch (const InputError&) {
  }
  // Moving the points ends the mark.
  Cloud moved = object;
  Eigen::Isometry3f t = Eigen::Isometry3f::Identity();
  t.translation().z() = 0.2f;
  transformPoints(moved, t);
  EXPECT_FALSE(moved.known_level);
  EXPECT_FALSE(checkLevel(moved).marked);
}

TEST(Level, ALevelledCloudIsMarkedSo) {
  Cloud c = test::levelScene();
  EXPECT_FALSE(c.known_level);
  levelCloud(c);
  EXPECT_TRUE(c.known_level);
  // Marked and with its floor: the floor is measured, the mark not needed.
  const LevelCheck lc = checkLevel(c);
  EXPECT_TRUE(lc.level);
  EXPECT_TRUE(lc.floor_found);
  EXPECT_FALSE(lc.marked);
  const LevelResult again = levelCloud(c);
  EXPECT_TRUE(again.was_level);
  EXPECT_NE(again.summary.find("already level (floor"), std::string::npos) << again.summary;
  Cloud off = test::levelScene();
  LevelParams p;
  p.mode = LevelMode::Off;
  levelCloud(off, p);
  EXPECT_FALSE(off.known_level);
}

TEST(Level, ParamsDescribeEveryFieldWithItsDefault) {
  const auto specs = LevelParams::describe();
  const LevelParams d;
  ASSERT_EQ(specs.size(), 11u);
  for (const auto& s : specs) {
    EXPECT_FALSE(s.help.empty()) << s.name;
    EXPECT_GE(s.default_value, s.min_value) << s.name;
    EXPECT_LE(s.default_value, s.max_value) << s.name;
    EXPECT_DOUBLE_EQ(s.get(&d), s.default_value) << s.name;
  }
  LevelParams bad;
  bad.voxel = -1;
  EXPECT_THROW(validateParams(specs, &bad), InputError);
}

// ---- Real clouds (camera frame, PCL's VIEWPOINT of 180 degrees about x, or identity). ----

struct RealCase {
  const char* file;
  double min_floor_share;  // share of points within 2 cm of z = 0 after levelling
};

class RealLevel : public ::testing::TestWithParam<RealCase> {};

TEST_P(RealLevel, FloorAtZeroUpAxisRight) {
  Cloud c = loadCloud(test::dataPath(GetParam().file));
  const Eigen::Vector3f sensor_up(0, -1, 0);  // the optical frame's up, in which the points are stored
  const LevelResult r = levelCloud(c, {}, GetParam().file);
  ASSERT_TRUE(r.levelled) << r.summary;
  const ZStats s = zStats(c);
  EXPECT_GT(s.near_floor, GetParam().min_floor_share);
  EXPECT_LT(floorSpread(c), 0.02f);  // the floor points lie within 2 cm of z = 0
  EXPECT_LT(s.below, 0.005);         // nothing of substance under the floor: the up axis is right
  EXPECT_GT(s.above, 0.05);          // and the furniture, walls, people stand on it
  // The world's up, seen from the sensor, is near the sensor's own up: a wall was not taken.
  const Eigen::Vector3f up_in_sensor = r.transform.linear().transpose() * Eigen::Vector3f::UnitZ();
  EXPECT_GT(up_in_sensor.dot(sensor_up), std::cos(70.0f * kDeg)) << r.summary;
  EXPECT_TRUE(checkLevel(c).level);
}

INSTANTIATE_TEST_SUITE_P(Files, RealLevel,
                         ::testing::Values(RealCase{"real/region_growing_rgb_tutorial.pcd", 0.5},
                                           RealCase{"real/tum/TUM_depth.png", 0.15}, RealCase{"real/office1.pcd", 0.02},
                                           RealCase{"real/capture0001.pcd", 0.05},
                                           RealCase{"real/five_people.pcd", 0.05}),
                         [](const auto& test_info) {
                           std::string n = test_info.param.file;
                           n = n.substr(n.rfind('/') + 1);
                           n = n.substr(0, n.find('.'));
                           for (char& ch : n)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return n;
                         });

TEST(RealLevel, RegionGrowingChairSeatIsAboveTheFloor) {
  Cloud c = loadCloud(test::dataPath("real/region_growing_rgb_tutorial.pcd"));
  levelCloud(c);
  // The swivel chair's seat: a dense layer of points 0.35-0.65 m up.
  std::size_t seat = 0;
  for (const auto& p : c.points) seat += p.allFinite() && p.z() > 0.35f && p.z() < 0.65f;
  EXPECT_GT(seat, 2000u);
}

TEST(RealLevel, StereoTableTopWithoutFloorFailsClearly) {
  Cloud c = loadCloud(test::dataPath("real/table_scene_mug_stereo_textured.pcd"));
  EXPECT_THROW(levelCloud(c, {}, "table_scene_mug_stereo_textured.pcd"), InputError);
}

}  // namespace
}  // namespace fg
