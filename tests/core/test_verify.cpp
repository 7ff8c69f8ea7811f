// Verification against the sensor (core/verify.h): analytic scenes ray-cast from a pinhole sensor
// (boxes on a floor before a wall), models sampled from the same boxes.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "furnigraph/verify.h"

namespace fg {
namespace {

/// A box on the floor plan: centre, size, yaw.
struct Box {
  Eigen::Vector3f c, size;
  float yaw = 0;
};

/// A table (top 1.0 x 0.6 m at 0.72-0.75 m, four 5 cm legs) and a chair (0.45 m seat, a backrest
/// along its back, +y in its frame; its front faces -y), in the model frame (centred at 0).
std::vector<Box> table() {
  std::vector<Box> b = {{{0, 0, 0.735f}, {1.0f, 0.6f, 0.03f}}};
  for (float x : {-0.45f, 0.45f})
    for (float y : {-0.25f, 0.25f}) b.push_back({{x, y, 0.36f}, {0.05f, 0.05f, 0.72f}});
  return b;
}
std::vector<Box> chair() {
  std::vector<Box> b = {{{0, 0, 0.44f}, {0.45f, 0.45f, 0.04f}}, {{0, 0.21f, 0.68f}, {0.45f, 0.03f, 0.44f}}};
  for (float x : {-0.2f, 0.2f})
    for (float y : {-0.2f, 0.2f}) b.push_back({{x, y, 0.21f}, {0.04f, 0.04f, 0.42f}});
  return b;
}

std::vector<Box> posed(const std::vector<Box>& boxes, float yaw, Eigen::Vector2f t) {
  FloorPose p;
  p.yaw = yaw, p.t = t;
  std::vector<Box> out = boxes;
  for (Box& b : out) b.c = p.apply(b.c), b.yaw += yaw;
  return out;
}

/// The distance along the ray (o, d) to box `b`, or +inf.
float hit(const Box& b, const Eigen::Vector3f& o, const Eigen::Vector3f& d) {
  const float c = std::cos(-b.yaw), s = std::sin(-b.yaw);
  auto local = [&](const Eigen::Vector3f& v, bool point) {
    const Eigen::Vector3f w = point ? Eigen::Vector3f(v - b.c) : v;
    return Eigen::Vector3f(c * w.x() - s * w.y(), s * w.x() + c * w.y(), w.z());
  };
  const Eigen::Vector3f lo = local(o, true), ld = local(d, false);
  float t0 = 0, t1 = std::numeric_limits<float>::infinity();
  for (int a = 0; a < 3; ++a) {
    const float h = 0.5f * b.size[a];
    if (std::abs(ld[a]) < 1e-9f) {
      if (std::abs(lo[a]) > h) return std::numeric_limits<float>::infinity();
      continue;
    }
    float ta = (-h - lo[a]) / ld[a], tb = (h - lo[a]) / ld[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta), t1 = std::min(t1, tb);
  }
  return t0 <= t1 ? t0 : std::numeric_limits<float>::infinity();
}

/// An organized 160 x 120 view from (0, 0, 1.2) looking along +y, 25 deg down, of `boxes` on a
/// floor with a wall at y = 6 m (returns up to 8 m).
Cloud render(const std::vector<Box>& boxes) {
  Cloud c;
  c.width = 160, c.height = 120;
  c.origin = Eigen::Vector3f(0, 0, 1.2f);
  const float f = 140, tilt = 25.0f * float(M_PI / 180);
  for (int v = 0; v < 120; ++v)
    for (int u = 0; u < 160; ++u) {
      // Camera: x right, y down, z forward; forward is +y tilted down.
      const Eigen::Vector3f fwd(0, std::cos(tilt), -std::sin(tilt)), right(1, 0, 0), down = right.cross(fwd) * -1.0f;
      const Eigen::Vector3f d = (fwd + right * ((float(u) - 79.5f) / f) + down * ((float(v) - 59.5f) / f)).normalized();
      float t = std::numeric_limits<float>::infinity();
      if (d.z() < 0) t = std::min(t, -c.origin.z() / d.z());
      if (d.y() > 0) t = std::min(t, (6.0f - c.origin.y()) / d.y());
      for (const Box& b : boxes) t = std::min(t, hit(b, c.origin, d));
      c.points.push_back(t < 8 ? Eigen::Vector3f(c.origin + t * d)
                               : Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
    }
  return c;
}

/// The boxes' surfaces sampled every 1.5 cm, the first box the main node.
ModelShape shapeOf(const std::vector<Box>& boxes) {
  ModelShape s;
  for (const Box& b : boxes) {
    const float st = 0.015f;
    for (float x = -0.5f; x <= 0.5f + 1e-4f; x += st / std::max(b.size.x(), st))
      for (float y = -0.5f; y <= 0.5f + 1e-4f; y += st / std::max(b.size.y(), st))
        for (float z = -0.5f; z <= 0.5f + 1e-4f; z += st / std::max(b.size.z(), st)) {
          const bool face = std::abs(x) > 0.49f || std::abs(y) > 0.49f || std::abs(z) > 0.49f;
          if (face) s.points.push_back(b.c + Eigen::Vector3f(x * b.size.x(), y * b.size.y(), z * b.size.z()));
        }
  }
  s.main_box.center = boxes.front().c;
  s.main_box.size = boxes.front().size;
  s.main_height = boxes.front().c.z() + 0.5f * boxes.front().size.z();  // its top, as componentOf's height
  s.main_height_eps = 0.02f;
  markMainNode(s);
  indexShape(s);
  return s;
}

/// The scene points within `b` (grown by 1 cm): a component of the scene.
Component componentOf(const Cloud& scene, const Box& b) {
  Component k;
  Box grown = b;
  grown.size += Eigen::Vector3f::Constant(0.02f);
  for (std::size_t i = 0; i < scene.size(); ++i) {
    const Eigen::Vector3f& p = scene.points[i];
    if (!isFinite(p)) continue;
    const float c = std::cos(-b.yaw), s = std::sin(-b.yaw);
    const Eigen::Vector3f w = p - b.c;
    const Eigen::Vector3f l(c * w.x() - s * w.y(), s * w.x() + c * w.y(), w.z());
    if ((l.cwiseAbs() - 0.5f * grown.size).maxCoeff() <= 0) k.indices.push_back(int(i));
  }
  k.box.center = b.c;
  k.box.size = b.size;
  k.box.yaw = b.yaw;
  k.height = b.c.z() + 0.5f * b.size.z();
  return k;
}

float angleBetween(Eigen::Vector2f a, Eigen::Vector2f b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0f, 1.0f)) * float(180 / M_PI);
}

TEST(Verify, AModelWhereThePieceStandsIsExplainedAndOneBesideItIsSeenThrough) {
  const float yaw = 0.5f;
  const Eigen::Vector2f at(0.3f, 2.6f);
  const Cloud scene = render(posed(table(), yaw, at));
  VisibilityBuffer buf;
  buf.build(scene, {});
  ASSERT_FALSE(buf.empty());
  const ModelShape shape = shapeOf(table());
  FloorPose truth;
  truth.yaw = yaw, truth.t = at;
  const Verification v = verifyPose(buf, shape, truth, {});
  ASSERT_TRUE(v.done);
  EXPECT_GT(v.visible, 200);
  EXPECT_GT(v.explainedShare(), 0.8f) << v.explained << " of " << v.visible;
  EXPECT_LT(v.violatedShare(), 0.05f);
  // 1.2 m to the side there is only floor: the sensor sees through the top.
  FloorPose beside = truth;
  beside.t.x() += 1.2f;
  const Verification w = verifyPose(buf, shape, beside, {});
  EXPECT_GT(w.violatedShare(), 0.6f) << w.violated << " of " << w.explained + w.violated;
  // The top (the main node) is what the sensor sees through most: it spans the free space.
  EXPECT_GT(w.violated_main, 0);
  EXPECT_GT(w.violatedShareMain(), 0.6f);
  EXPECT_LE(w.violated_main, w.violated);
}

TEST(Verify, APieceHiddenBehindAnotherIsHiddenNotSeenThrough) {
  std::vector<Box> boxes = posed(table(), 0.0f, {0.0f, 3.0f});
  boxes.push_back({{0.0f, 1.8f, 0.6f}, {2.0f, 0.05f, 1.2f}});  // a screen between the sensor and the table
  const Cloud scene = render(boxes);
  VisibilityBuffer buf;
  buf.build(scene, {});
  FloorPose truth;
  truth.t = Eigen::Vector2f(0.0f, 3.0f);
  const Verification v = verifyPose(buf, shapeOf(table()), truth, {});
  EXPECT_GT(v.hidden, v.explained);
  EXPECT_LT(v.violatedShare(), 0.1f);
}

TEST(Verify, TheHypothesesAndTheRefinementFindTheChairsPoseAndFront) {
  for (float yaw : {0.3f, 1.9f, -2.4f}) {
    const Eigen::Vector2f at(-0.2f, 2.2f);
    const std::vector<Box> boxes = posed(chair(), yaw, at);
    const Cloud scene = render(boxes);
    VisibilityBuffer buf;
    buf.build(scene, {});
    Component seat = componentOf(scene, boxes[0]);
    ASSERT_GT(seat.indices.size(), 50u);
    // The seat's box as the extraction would give it: axes in any order, a few cm off.
    seat.box.yaw = yaw + float(M_PI / 2);
    std::swap(seat.box.size.x(), seat.box.size.y());
    seat.box.center += Eigen::Vector3f(0.03f, -0.02f, 0);
    std::vector<Component> comps = {seat, componentOf(scene, boxes[1])};
    const GraphPoints near = graphPoints(scene, comps, {0, 1});
    ModelShape shape = shapeOf(chair());
    shape.front = Eigen::Vector2f(0, -1);
    const Verification v = verifyModel(buf, near, seat, shape, {});
    ASSERT_TRUE(v.done);
    EXPECT_EQ(v.hypotheses, 20);
    const Eigen::Vector2f truth_front(std::sin(yaw), -std::cos(yaw));
    EXPECT_LT(angleBetween(v.front, truth_front), 10.0f) << "yaw " << yaw;
    EXPECT_LT((v.pose.t - at).norm(), 0.05f) << "yaw " << yaw;
    EXPECT_LT(v.violatedShare(), 0.1f);
  }
}

TEST(Verify, TheModelsMainSurfaceIsPutAtTheScenePlanesHeight) {
  // A lower chair of the same design (seat 1.5 cm lower, legs shorter) against the chair's model:
  // the model's seat is brought down to the scene's, within its uncertainty (2 cm).
  std::vector<Box> low = chair();
  low[0].c.z() -= 0.015f, low[1].c.z() -= 0.015f;
  for (std::size_t k = 2; k < low.size(); ++k) low[k].size.z() -= 0.015f, low[k].c.z() -= 0.0075f;
  const float yaw = 0.8f;
  const Eigen::Vector2f at(0.1f, 2.0f);
  const std::vector<Box> boxes = posed(low, yaw, at);
  const Cloud scene = render(boxes);
  VisibilityBuffer buf;
  buf.build(scene, {});
  const Component seat = componentOf(scene, boxes[0]);
  std::vector<Component> comps = {seat, componentOf(scene, boxes[1])};
  ModelShape shape = shapeOf(chair());
  const GraphPoints near = graphPoints(scene, comps, {0, 1});
  const Verification v = verifyModel(buf, near, seat, shape, {});
  EXPECT_NEAR(v.pose.dz, -0.015f, 1e-4f);
  EXPECT_LT(v.violatedShareMain(), 0.1f) << v.violated_main << " of " << v.explained_main + v.violated_main;
  EXPECT_GT(v.explained_main, 20);
  // No further than the uncertainty: a chair 10 cm lower is another chair, its seat below the model's.
  Component lower = seat;
  lower.height -= 0.085f;
  EXPECT_NEAR(verifyModel(buf, near, lower, shape, {}).pose.dz, -0.02f, 1e-4f);
}

TEST(Verify, HypothesesPutEachCornerOfTheModelOnTheScenePlanesCorner) {
  OrientedBox h, m;
  h.center = Eigen::Vector3f(1, 2, 0.7f), h.size = Eigen::Vector3f(0.6f, 0.4f, 0.02f), h.yaw = 0.2f;
  m.center = Eigen::Vector3f(0.1f, -0.1f, 0.7f), m.size = Eigen::Vector3f(1.0f, 0.5f, 0.02f), m.yaw = -0.1f;
  const std::vector<FloorPose> hyps = poseHypotheses(h, m);
  ASSERT_EQ(hyps.size(), 20u);
  // The first: the centres together, the model's x axis along the scene box's.
  EXPECT_NEAR((hyps[0].apply(m.center) - h.center).head<2>().norm(), 0.0f, 1e-5f);
  EXPECT_NEAR(hyps[0].yaw, 0.3f, 1e-6f);
  // The second: the scene box's (-, -) corner is the model box's (-, -) corner.
  const Eigen::Vector2f ax(std::cos(h.yaw), std::sin(h.yaw)), ay(-std::sin(h.yaw), std::cos(h.yaw));
  const Eigen::Vector2f scene_corner = h.center.head<2>() - 0.3f * ax - 0.2f * ay;
  const float c = std::cos(m.yaw), s = std::sin(m.yaw);
  const Eigen::Vector3f model_corner =
      m.center + Eigen::Vector3f(-0.5f * c + 0.25f * s, -0.5f * s - 0.25f * c, 0);  // (-0.5, -0.25) in its frame
  EXPECT_NEAR((hyps[1].apply(model_corner).head<2>() - scene_corner).norm(), 0.0f, 1e-5f);
}

/// The scene's returns within `r` of `c` on the floor: a scene graph's points.
GraphPoints pointsNear(const Cloud& scene, Eigen::Vector2f c, float r) {
  GraphPoints g;
  for (const Eigen::Vector3f& p : scene.points)
    if (isFinite(p) && (p.head<2>() - c).norm() < r) g.points.push_back(p);
  return g;
}

TEST(Verify, ASolidBoxWhereTheModelIsOpenIntrudesAndTheTrueTableDoesNot) {
  const float yaw = 0.5f;
  const Eigen::Vector2f at(0.3f, 2.6f);
  const ModelShape shape = shapeOf(table());
  ASSERT_FALSE(shape.volume.empty());
  FloorPose truth;
  truth.yaw = yaw, truth.t = at;
  // The table itself: what the sensor sees of it inside its volume is its own surface.
  Verification v;
  countIntruding(pointsNear(render(posed(table(), yaw, at)), at, 1.0f), shape, truth, v);
  EXPECT_GT(v.inside, 100);
  EXPECT_LT(v.intrudingShare(), 0.1f) << v.intruding << " of " << v.inside;
  // A solid box of the table's size: its sides stand where the table is open (under its top).
  const std::vector<Box> box = {{{0, 0, 0.375f}, {1.0f, 0.6f, 0.75f}}};
  Verification w;
  countIntruding(pointsNear(render(posed(box, yaw, at)), at, 1.0f), shape, truth, w);
  EXPECT_GT(w.inside, 100);
  EXPECT_GT(w.intrudingShare(), 0.5f) << w.intruding << " of " << w.inside;
  // Nothing of the scene is inside a model posed 2 m away, and an unindexed shape counts nothing.
  FloorPose away = truth;
  away.t.x() += 2.0f;
  countIntruding(pointsNear(render(posed(box, yaw, at)), at, 1.0f), shape, away, w);
  EXPECT_EQ(w.inside, 0);
  ModelShape bare = shape;
  bare.volume = {};
  countIntruding(pointsNear(render(posed(box, yaw, at)), at, 1.0f), bare, truth, v);
  EXPECT_EQ(v.inside, 0);
}

/// A world-frame scan of `boxes`: their surfaces sampled every 1.5 cm (every side seen), no sensor.
Cloud scanned(const std::vector<Box>& boxes) {
  Cloud c;
  c.points = shapeOf(boxes).points;
  c.width = std::uint32_t(c.points.size()), c.height = 1;
  return c;
}

TEST(Verify, WithoutASensorTheModelIsFittedToTheScansPointsAndWhatIntrudesIsFound) {
  for (float yaw : {0.3f, 1.9f, -2.4f}) {
    const Eigen::Vector2f at(-0.2f, 2.2f);
    const std::vector<Box> boxes = posed(chair(), yaw, at);
    const Cloud scene = scanned(boxes);
    ASSERT_FALSE(scene.sensorKnown());
    Component seat = componentOf(scene, boxes[0]);
    seat.box.yaw = yaw + float(M_PI / 2);  // the extraction's box: axes in any order, a few cm off
    std::swap(seat.box.size.x(), seat.box.size.y());
    seat.box.center += Eigen::Vector3f(0.03f, -0.02f, 0);
    const std::vector<Component> comps = {seat, componentOf(scene, boxes[1])};
    const GraphPoints near = graphPoints(scene, comps, {0, 1});
    ModelShape shape = shapeOf(chair());
    shape.front = Eigen::Vector2f(0, -1);
    const Verification v = fitModel(near, seat, shape, {});
    ASSERT_TRUE(v.done);
    EXPECT_FALSE(v.sensor);
    EXPECT_EQ(v.violated + v.hidden, 0);  // no ray is known
    EXPECT_LT(angleBetween(v.front, Eigen::Vector2f(std::sin(yaw), -std::cos(yaw))), 10.0f) << "yaw " << yaw;
    EXPECT_LT((v.pose.t - at).norm(), 0.05f) << "yaw " << yaw;
    // The seat and backrest are the graph's points: the model's legs have none near (they are
    // not in the graph), its seat and back have.
    EXPECT_GT(v.explained_main, 0.8 * std::count(shape.on_main.begin(), shape.on_main.end(), 1));
  }
  // A solid box of a table's size scanned in a world frame: the table model fitted on its top has
  // the box's sides inside it, where it is open.
  const float yaw = 0.5f;
  const Eigen::Vector2f at(0.3f, 2.6f);
  const std::vector<Box> box = posed({{{0, 0, 0.375f}, {1.0f, 0.6f, 0.75f}}}, yaw, at);
  const Cloud scene = scanned(box);
  Component top = componentOf(scene, {box[0].c + Eigen::Vector3f(0, 0, 0.36f), {1.0f, 0.6f, 0.03f}, yaw});
  const GraphPoints g = graphPoints(scene, {top, componentOf(scene, box[0])}, {0, 1});
  const Verification w = fitModel(g, top, shapeOf(table()), {});
  ASSERT_TRUE(w.done);
  EXPECT_GT(w.intrudingShare(), 0.5f) << w.intruding << " of " << w.inside;
  EXPECT_FALSE(fitModel(GraphPoints{}, top, shapeOf(table()), {}).done);  // no scene points: nothing to fit to
}

TEST(Verify, ASceneWithNoReturnsGivesNoVerification) {
  Cloud empty;
  empty.width = 4, empty.height = 2;
  empty.points.assign(8, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  VisibilityBuffer buf;
  buf.build(empty, {});
  EXPECT_TRUE(buf.empty());
  EXPECT_FALSE(verifyPose(buf, shapeOf(table()), {}, {}).done);
}

}  // namespace
}  // namespace fg
