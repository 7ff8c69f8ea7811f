// The furniture graph (§5.2, §5.3) and the model file (docs/MODEL_FORMAT.md).
#include <cmath>
#include <fstream>
#include <random>
#include <set>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "furnigraph/error.h"
#include "furnigraph/graph.h"
#include "furnigraph/model.h"
#include "furnigraph/sim/generate.h"
#include "test_util.h"

namespace fg {
namespace {

Node makeNode(int id, ComponentType t, float area, const Eigen::Vector3f& normal, const char* label) {
  Node n;
  n.id = id;
  n.type = t;
  n.features = {0.5f, 0.01f, area};
  n.uncertainty = {0.02f, 0.01f, 0.1f * area};
  n.normal = normal;
  n.label = label;
  return n;
}

/// The chest of drawers of Table 5.2: two sides, front, back, top (the thesis' areas). Its front
/// faces -y; "left" is the left of a viewer in front of it, facing it (-x).
FurnitureGraph chestOfTable52() {
  FurnitureGraph g;
  g.nodes = {makeNode(0, ComponentType::Vertical, 1575.5f, {-1, 0, 0}, "side_left"),
             makeNode(1, ComponentType::Vertical, 9155.5f, {0, -1, 0}, "front"),
             makeNode(2, ComponentType::Vertical, 1575.5f, {1, 0, 0}, "side_right"),
             makeNode(3, ComponentType::Vertical, 9155.5f, {0, 1, 0}, "back"),
             makeNode(4, ComponentType::Horizontal, 1914.0f, {0, 0, 1}, "top")};
  g.nodes[4].main = true;
  g.edges = {{0, 4}, {1, 4}, {2, 4}, {3, 4}};
  g.opposite = {{1, 3}, {0, 2}};
  g.front = Eigen::Vector2f(0, -1);
  updateSubgraphs(g);
  return g;
}

TEST(Graph, ReproducesTable52ChestOfDrawersWeights) {
  const FurnitureGraph g = chestOfTable52();
  const float model[5] = {6.74f, 39.16f, 6.74f, 39.16f, 8.19f};
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(100 * g.weights[std::size_t(k)], model[k], 0.01f) << k;
  ASSERT_EQ(g.subgraphs.size(), 4u);  // front and back, each seen from the left and from the right
  const Subgraph* fl = nullptr;
  for (const Subgraph& s : g.subgraphs)
    if (s.name() == "front_left") fl = &s;
  ASSERT_NE(fl, nullptr);
  EXPECT_EQ(fl->nodes, (std::vector<int>{0, 1, 4}));  // left side, front, top: never the back
  // Table 5.2's partial view: side 12.45 %, front 72.41 %, top 15.13 %.
  EXPECT_NEAR(100 * fl->weights[0], 12.45f, 0.02f);
  EXPECT_NEAR(100 * fl->weights[1], 72.41f, 0.02f);
  EXPECT_NEAR(100 * fl->weights[2], 15.13f, 0.02f);
  for (const Subgraph& s : g.subgraphs) {
    const bool front = std::count(s.nodes.begin(), s.nodes.end(), 1),
               back = std::count(s.nodes.begin(), s.nodes.end(), 3);
    EXPECT_FALSE(front && back) << "opposite sides are never seen together: " << s.name();
  }
}

TEST(Graph, ReproducesTable53DiningTableWithOneCollapsedSubgraph) {
  FurnitureGraph g;
  g.nodes.push_back(makeNode(0, ComponentType::Horizontal, 8159, {0, 0, 1}, "table"));
  for (int k = 1; k <= 4; ++k) g.nodes.push_back(makeNode(k, ComponentType::Leg, 947, {1, 0, 0}, "leg"));
  g.nodes[0].main = true;
  updateSubgraphs(g);
  ASSERT_EQ(g.subgraphs.size(), 1u) << "the dining table has a single subgraph";
  EXPECT_EQ(g.subgraphs[0].quadrants.size(), 4u);
  // Table 5.3 prints 68.31 % and 7.92 %: 8159 / 11947 = 68.29 %, 947 / 11947 = 7.93 %.
  EXPECT_NEAR(100 * g.subgraphs[0].weights[0], 68.31f, 0.05f);
  for (int k = 1; k <= 4; ++k) EXPECT_NEAR(100 * g.subgraphs[0].weights[std::size_t(k)], 7.92f, 0.05f);
}

TEST(Graph, WholeGraphWeightsFollowTheNodesWhateverTheirIds) {
  // Ids need not equal positions (edited or hand-written files): weights[k] belongs to nodes[k].
  FurnitureGraph g;
  g.nodes = {makeNode(7, ComponentType::Leg, 1.0f, {1, 0, 0}, "leg"),
             makeNode(2, ComponentType::Horizontal, 3.0f, {0, 0, 1}, "top")};
  g.nodes[1].main = true;
  updateSubgraphs(g);
  ASSERT_EQ(g.weights.size(), 2u);
  EXPECT_FLOAT_EQ(g.weights[0], 0.25f);
  EXPECT_FLOAT_EQ(g.weights[1], 0.75f);
  const auto back = parseModel(modelToJson(FurnitureModelFile{"m", "table", "", g, "{}", "t", "d", {}}), "m.fgm.json");
  EXPECT_FLOAT_EQ(back.graph.weights[1], 0.75f);
}

TEST(Graph, FeatureWeightsAreTable51AsPrinted) {
  const auto w = defaultFeatureWeights();
  EXPECT_FLOAT_EQ(w[0].height + w[0].height_std + w[0].area, 1.05f);
  EXPECT_FLOAT_EQ(w[1].height + w[1].height_std + w[1].area, 1.0f);
  EXPECT_FLOAT_EQ(w[2].height, 0.5f);
}

/// A merged, segmented noise-free cloud of `cls` from four views (exact poses; the object's own
/// points by the id image: segmentation and registration come with the authoring issue).
Cloud mergedObject(sim::FurnitureClass cls, std::uint64_t seed) {
  sim::ViewsParams vp;
  vp.count = 4;
  vp.start_deg = 30;
  sim::SensorParams sp;
  sp.noise = false;
  const sim::ViewSet set = sim::simulateViews(cls, vp, sp, seed);
  Cloud merged;
  for (const auto& v : set.views) {
    Cloud c = v.cloud;
    applyViewpoint(c);
    for (std::size_t i = 0; i < c.size(); ++i)
      if (c.points[i].allFinite() && c.label[i] == set.furniture_id) merged.points.push_back(c.points[i]);
  }
  merged.width = std::uint32_t(merged.size());
  return merged;
}

TEST(Graph, ChairGraphHasTheSeatAsMainNodeJoinedToBackrestAndLegs) {
  const Cloud c = mergedObject(sim::FurnitureClass::Chair, 4);
  const ExtractionResult r = extractComponents(c);
  const FurnitureGraph g = buildGraph(c, r.components, Eigen::Vector2f(0, -1));
  std::ostringstream dump;
  for (const Node& n : g.nodes)
    dump << "\n  " << n.id << " " << componentTypeName(n.type) << " h " << n.features.height << " a " << n.features.area
         << " pts " << n.points << " box " << n.box.size.transpose();
  for (const Edge& e : g.edges) dump << "\n  edge " << e.a << "-" << e.b;
  const Node* main = g.node(g.mainNode());
  ASSERT_NE(main, nullptr);
  EXPECT_EQ(main->type, ComponentType::Horizontal);
  EXPECT_NEAR(main->features.height, 0.45f, 0.04f);
  int legs = 0, backrest = 0;
  for (const Edge& e : g.edges) {
    const int other = e.a == main->id ? e.b : e.b == main->id ? e.a : -1;
    if (other < 0) continue;
    legs += g.node(other)->type == ComponentType::Leg;
    backrest += g.node(other)->type == ComponentType::Vertical;
  }
  EXPECT_GE(legs, 3) << dump.str();
  EXPECT_GE(backrest, 1) << dump.str();
}

TEST(Graph, ChestOfDrawersSuggestsFrontBackAndSideOppositePairs) {
  const Cloud c = mergedObject(sim::FurnitureClass::ChestOfDrawers, 5);
  const ExtractionResult r = extractComponents(c);
  const FurnitureGraph g = buildGraph(c, r.components, Eigen::Vector2f(0, -1));
  std::size_t v = 0;
  std::ostringstream dump;
  for (const Node& n : g.nodes) {
    v += n.type == ComponentType::Vertical;
    dump << "\n  " << n.id << " " << componentTypeName(n.type) << " h " << n.features.height << " a " << n.features.area
         << " pts " << n.points << " box " << n.box.size.transpose() << " n " << n.normal.transpose();
  }
  ASSERT_GE(v, 4u) << dump.str();
  EXPECT_GE(g.opposite.size(), 2u);
  for (const auto& [a, b] : g.opposite)
    EXPECT_LT(g.node(a)->normal.dot(g.node(b)->normal), -0.8f) << "opposite planes face away from each other";
  EXPECT_GE(g.subgraphs.size(), 2u);
}

/// A couch cut down to its seat (H at 0.43 m), its seat's front (y = -0.3), its backrest's inner
/// face (y = 0.2, rising to 0.85 m) and its backrest's rear (y = 0.45, floor to 0.85 m); each
/// point's sensor: the front and the inner face seen from (0, -3), the rear from (0, 3).
struct CouchCut {
  Cloud cloud;
  std::vector<Component> parts;
  std::vector<Eigen::Vector3f> seen_from;
  int front = -1, inner = -1, rear = -1;  // component (= node) ids
};

CouchCut couchCut() {
  CouchCut k;
  const Eigen::Vector3f ahead(0, -3, 1), behind(0, 3, 1);
  auto add = [&](ComponentType type, const Eigen::Vector3f& sensor, auto point, int nu, int nv) {
    Component c;
    c.type = type;
    for (int u = 0; u <= nu; ++u)
      for (int v = 0; v <= nv; ++v) {
        c.indices.push_back(int(k.cloud.points.size()));
        k.cloud.points.push_back(point(float(u) / float(nu), float(v) / float(nv)));
        k.seen_from.push_back(sensor);
      }
    c.id = int(k.parts.size());
    k.parts.push_back(c);
    return c.id;
  };
  add(
      ComponentType::Horizontal, ahead,
      [](float u, float v) { return Eigen::Vector3f(-0.75f + 1.5f * u, -0.3f + 0.5f * v, 0.43f); }, 150, 50);
  k.front = add(
      ComponentType::Vertical, ahead,
      [](float u, float v) { return Eigen::Vector3f(-0.75f + 1.5f * u, -0.3f, 0.43f * v); }, 150, 43);
  k.inner = add(
      ComponentType::Vertical, ahead,
      [](float u, float v) { return Eigen::Vector3f(-0.75f + 1.5f * u, 0.2f, 0.43f + 0.42f * v); }, 150, 42);
  k.rear = add(
      ComponentType::Vertical, behind,
      [](float u, float v) { return Eigen::Vector3f(-0.75f + 1.5f * u, 0.45f, 0.85f * v); }, 150, 85);
  k.cloud.width = std::uint32_t(k.cloud.size());
  for (Component& c : k.parts) computeFeatures(k.cloud, c, 0.02f);
  return k;
}

bool hasPair(const FurnitureGraph& g, int a, int b) {
  return std::any_of(g.opposite.begin(), g.opposite.end(), [&](const std::pair<int, int>& p) {
    return (p.first == a && p.second == b) || (p.first == b && p.second == a);
  });
}

bool inQuadrant(const FurnitureGraph& g, Quadrant q, int node) {
  for (const Subgraph& s : g.subgraphs)
    if (std::find(s.quadrants.begin(), s.quadrants.end(), q) != s.quadrants.end())
      return std::find(s.nodes.begin(), s.nodes.end(), node) != s.nodes.end();
  return false;
}

TEST(Graph, APlaneFacesTheSensorsThatSawIt) {
  const CouchCut k = couchCut();
  const FurnitureGraph g = buildGraph(k.cloud, k.parts, Eigen::Vector2f(0, -1), {}, &k.seen_from);
  ASSERT_EQ(g.nodes.size(), 4u);
  // The backrest's inner face is behind the piece's centre, and faces the front all the same.
  EXPECT_LT(g.node(k.inner)->normal.y(), -0.9f);
  EXPECT_LT(g.node(k.front)->normal.y(), -0.9f);
  EXPECT_GT(g.node(k.rear)->normal.y(), 0.9f);
  // Opposite: what no view shows together (the rear with the front, the rear with the inner face).
  EXPECT_TRUE(hasPair(g, k.rear, k.front));
  EXPECT_TRUE(hasPair(g, k.rear, k.inner));
  EXPECT_FALSE(hasPair(g, k.inner, k.front));
  // From the front the inner face and the seat's front show; from behind the rear alone.
  for (Quadrant q : {Quadrant::FrontLeft, Quadrant::FrontRight}) {
    EXPECT_TRUE(inQuadrant(g, q, k.inner));
    EXPECT_TRUE(inQuadrant(g, q, k.front));
    EXPECT_FALSE(inQuadrant(g, q, k.rear));
  }
  for (Quadrant q : {Quadrant::BackLeft, Quadrant::BackRight}) {
    EXPECT_TRUE(inQuadrant(g, q, k.rear));
    EXPECT_FALSE(inQuadrant(g, q, k.inner));
    EXPECT_FALSE(inQuadrant(g, q, k.front));
  }
}

TEST(Graph, WithoutItsSensorsAPlaneFacesAwayFromTheCentreAndARisingOneIsNoPairOfALowOne) {
  const CouchCut k = couchCut();
  const FurnitureGraph g = buildGraph(k.cloud, k.parts, Eigen::Vector2f(0, -1));
  EXPECT_GT(g.node(k.inner)->normal.y(), 0.9f);  // away from the centre: the wrong side here
  EXPECT_GT(g.node(k.rear)->normal.y(), 0.9f);
  // The backrest's planes rise above the seat, the seat's front does not: either may show its
  // inner face from the front, so neither is the front's pair, though their normals are opposite.
  EXPECT_FALSE(hasPair(g, k.inner, k.front));
  EXPECT_FALSE(hasPair(g, k.rear, k.front));
  EXPECT_TRUE(inQuadrant(g, Quadrant::FrontLeft, k.inner));
  EXPECT_TRUE(inQuadrant(g, Quadrant::FrontLeft, k.front));
  EXPECT_FALSE(inQuadrant(g, Quadrant::BackLeft, k.front));
}

TEST(Graph, AThinHeadboardSeenFromBothSidesIsNoPairOfTheFootEnd) {
  // A mattress (H at 0.5 m), a headboard (y = 1, up to 1.1 m) whose points were seen from in
  // front and from behind in equal numbers, and the foot end (y = -1, up to 0.5 m) seen from in front.
  Cloud cloud;
  std::vector<Component> parts;
  std::vector<Eigen::Vector3f> seen_from;
  auto add = [&](ComponentType type, auto point, auto sensor, int nu, int nv) {
    Component c;
    c.type = type;
    for (int u = 0; u <= nu; ++u)
      for (int v = 0; v <= nv; ++v) {
        c.indices.push_back(int(cloud.points.size()));
        cloud.points.push_back(point(float(u) / float(nu), float(v) / float(nv)));
        seen_from.push_back(sensor(u + v));
      }
    c.id = int(parts.size());
    parts.push_back(c);
    return c.id;
  };
  const auto ahead = [](int) { return Eigen::Vector3f(0, -4, 1); };
  add(
      ComponentType::Horizontal,
      [](float u, float v) { return Eigen::Vector3f(-0.7f + 1.4f * u, -1.0f + 2.0f * v, 0.5f); }, ahead, 70, 100);
  const int head = add(
      ComponentType::Vertical, [](float u, float v) { return Eigen::Vector3f(-0.7f + 1.4f * u, 1.0f, 1.1f * v); },
      [](int k) { return Eigen::Vector3f(0, k % 2 ? 4.0f : -4.0f, 1); }, 70, 55);
  const int foot = add(
      ComponentType::Vertical, [](float u, float v) { return Eigen::Vector3f(-0.7f + 1.4f * u, -1.0f, 0.5f * v); },
      ahead, 70, 25);
  cloud.width = std::uint32_t(cloud.size());
  for (Component& c : parts) computeFeatures(cloud, c, 0.02f);
  const FurnitureGraph g = buildGraph(cloud, parts, Eigen::Vector2f(0, -1), {}, &seen_from);
  ASSERT_EQ(g.nodes.size(), 3u);
  EXPECT_GT(g.node(head)->normal.y(), 0.9f) << "seen from both sides: away from the centre";
  EXPECT_LT(g.node(foot)->normal.y(), -0.9f);
  EXPECT_FALSE(hasPair(g, head, foot)) << "from the foot end both show";
  EXPECT_TRUE(inQuadrant(g, Quadrant::FrontLeft, head));
  EXPECT_TRUE(inQuadrant(g, Quadrant::FrontLeft, foot));
  EXPECT_TRUE(inQuadrant(g, Quadrant::BackRight, head));
  EXPECT_FALSE(inQuadrant(g, Quadrant::BackRight, foot));
}

TEST(Graph, SensorPositionsMustBeOnePerPoint) {
  CouchCut k = couchCut();
  k.seen_from.pop_back();
  EXPECT_THROW(buildGraph(k.cloud, k.parts, Eigen::Vector2f(0, -1), {}, &k.seen_from), InputError);
}

TEST(Graph, ComponentEdgesAgreeWithComparingEveryPair) {
  // The adjacency test skips voxels and points by bounding boxes; the oracle compares every pair
  // of points. Seeded clusters (thin plates, sticks, blobs) of 20-400 points in a 1.5 m cube, some
  // moved to touch another within a hair of the distance.
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int round = 0; round < 20; ++round) {
    Cloud cloud;
    std::vector<Component> comps(12);
    for (Component& c : comps) {
      const Eigen::Vector3f centre(1.5f * u(rng), 1.5f * u(rng), 1.5f * u(rng));
      const Eigen::Vector3f half(0.01f + 0.3f * u(rng), 0.01f + 0.3f * u(rng), 0.002f + 0.2f * u(rng));
      const int n = 20 + int(380 * u(rng));
      Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e9f), hi = -lo;
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector3f p =
            centre + half.cwiseProduct(Eigen::Vector3f(2 * u(rng) - 1, 2 * u(rng) - 1, 2 * u(rng) - 1));
        c.indices.push_back(int(cloud.points.size()));
        cloud.points.push_back(p);
        lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
      }
      c.box.center = 0.5f * (lo + hi), c.box.size = hi - lo, c.box.yaw = 0.0f;
    }
    const float d = 0.02f + 0.08f * u(rng);
    // A point of component 1 at d (and one of component 3 just beyond d) from a point of component 0.
    const Eigen::Vector3f p0 = cloud.points[std::size_t(comps[0].indices[0])];
    cloud.points[std::size_t(comps[1].indices[0])] = p0 + Eigen::Vector3f(d, 0, 0) * (1.0f - 1e-6f);
    cloud.points[std::size_t(comps[3].indices[0])] = p0 + Eigen::Vector3f(0, d, 0) * (1.0f + 1e-5f);
    for (Component& c : comps) {  // boxes around the moved points again
      Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e9f), hi = -lo;
      for (int i : c.indices)
        lo = lo.cwiseMin(cloud.points[std::size_t(i)]), hi = hi.cwiseMax(cloud.points[std::size_t(i)]);
      c.box.center = 0.5f * (lo + hi), c.box.size = hi - lo;
    }
    cloud.width = std::uint32_t(cloud.points.size()), cloud.height = 1;
    std::set<std::pair<int, int>> expected, got;
    for (std::size_t a = 0; a < comps.size(); ++a)
      for (std::size_t b = a + 1; b < comps.size(); ++b) {
        bool near = false;
        for (int i : comps[a].indices)
          for (int j : comps[b].indices)
            near = near || (cloud.points[std::size_t(j)] - cloud.points[std::size_t(i)]).squaredNorm() <= d * d;
        if (near) expected.insert({int(a), int(b)});
      }
    for (const Edge& e : componentEdges(cloud, comps, d)) got.insert({e.a, e.b});
    EXPECT_EQ(got, expected) << "round " << round << ", distance " << d;
    EXPECT_TRUE(got.count({0, 1})) << "round " << round;
  }
}

FurnitureModelFile sampleModel() {
  FurnitureModelFile m;
  m.name = "chest_t52";
  m.cls = "chest_of_drawers";
  m.cloud = "chest_t52.pcd";
  m.graph = chestOfTable52();
  m.parameters = R"({"extraction":{"bin-size":0.02}})";
  m.tool = "furnigraph test";
  m.date = "2026-12-12T00:00:00Z";
  ModelSource s;
  s.file = "view_00.pcd";
  s.transform.translation() = Eigen::Vector3f(1, 2, 3);
  s.registration = R"({"fitness":0.001,"converged":true})";
  m.sources.push_back(s);
  return m;
}

TEST(ModelFile, RoundTripIsIdentical) {
  test::TempDir dir;
  const FurnitureModelFile m = sampleModel();
  writeModel(m, dir.file("m.fgm.json"), false);
  const FurnitureModelFile back = readModel(dir.file("m.fgm.json"));
  EXPECT_EQ(modelToJson(back), modelToJson(m));
  EXPECT_THROW(writeModel(m, dir.file("m.fgm.json"), false), InputError) << "never overwrites without being asked";
  writeModel(m, dir.file("m.fgm.json"), true);
}

TEST(ModelFile, FrontReadsBackBitForBit) {
  // fuzz_model's finding: a front normalised on every read drifted in its last bit, so a model did
  // not read back as it was written. Fronts that are (and are not) unit vectors in float:
  for (const Eigen::Vector2f& front : {Eigen::Vector2f(-0.98059982f, -0.19602032f), Eigen::Vector2f(-5.0f, -1.0f),
                                       Eigen::Vector2f(0.6f, 0.8f), Eigen::Vector2f(1e-3f, 3e-3f)}) {
    nlohmann::json j = nlohmann::json::parse(modelToJson(sampleModel()));
    j["front"] = {front.x(), front.y()};
    const std::string once = modelToJson(parseModel(j.dump(), "front.fgm.json"));
    const FurnitureModelFile back = parseModel(once, "once.fgm.json");
    EXPECT_EQ(modelToJson(back), once) << front.transpose();
    EXPECT_NEAR(back.graph.front.norm(), 1.0f, 1e-6f);
    EXPECT_NEAR(back.graph.front.normalized().dot(front.normalized()), 1.0f, 1e-6f);
  }
}

TEST(ModelFile, NumbersAtTheSizeBoundReadBack) {
  // fuzz_model's finding: 1e30 passed the bound in double, but the float it became is
  // 1.0000000150474662e30 when written, which the reader then refused. The bound is on the float.
  for (const double v : {1e30, -1e30, 1.00000001e30, 9.99999e29}) {
    nlohmann::json j = nlohmann::json::parse(modelToJson(sampleModel()));
    j["provenance"]["sources"][0]["transform"][3][2] = v;
    const std::string once = modelToJson(parseModel(j.dump(), "bound.fgm.json"));
    EXPECT_EQ(modelToJson(parseModel(once, "once.fgm.json")), once) << v;
  }
  nlohmann::json j = nlohmann::json::parse(modelToJson(sampleModel()));
  j["provenance"]["sources"][0]["transform"][3][2] = 1.0001e30;
  EXPECT_THROW((void)parseModel(j.dump(), "over.fgm.json"), InputError) << "beyond the bound as a float";
}

struct Broken {
  const char* name;
  std::function<void(nlohmann::json&)> edit;
  const char* message;
};

class BrokenModel : public ::testing::TestWithParam<Broken> {};

TEST_P(BrokenModel, IsRefusedWithTheJsonPathOfTheProblem) {
  nlohmann::json j = nlohmann::json::parse(modelToJson(sampleModel()));
  GetParam().edit(j);
  try {
    (void)parseModel(j.dump(), "broken.fgm.json");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(GetParam().message), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("broken.fgm.json"), std::string::npos);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Table, BrokenModel,
    ::testing::Values(
        Broken{"WrongFormat", [](auto& j) { j["format"] = "something-else"; }, "format: expected \"furnigraph-model\""},
        Broken{"NewerVersion", [](auto& j) { j["version"] = 2; }, "version 2 is newer than this FurniGraph reads (1)"},
        Broken{"MissingNodes", [](auto& j) { j.erase("nodes"); }, "nodes: missing"},
        Broken{"AreaNotANumber", [](auto& j) { j["nodes"][3]["features"]["area"] = "big"; },
               "nodes[3].features.area: expected a number"},
        Broken{"NanIsNull", [](auto& j) { j["nodes"][0]["center"][1] = nullptr; },
               "nodes[0].center[1]: expected a number"},
        Broken{"NegativeUncertainty", [](auto& j) { j["nodes"][2]["uncertainty"]["height"] = -1; },
               "nodes[2].uncertainty.height: must not be negative"},
        Broken{"DuplicateId", [](auto& j) { j["nodes"][1]["id"] = 0; }, "nodes[1].id: duplicate id 0"},
        Broken{"UnknownType", [](auto& j) { j["nodes"][1]["type"] = "shelf"; },
               "nodes[1].type: expected horizontal, vertical or leg"},
        Broken{"DanglingEdge", [](auto& j) { j["edges"][2][1] = 42; }, "edges[2][1]: no node with id 42"},
        Broken{"SelfEdge",
               [](auto& j) {
                 j["edges"][0] = {4, 4};
               },
               "edges[0]: joins node 4 to itself"},
        Broken{"DanglingOpposite", [](auto& j) { j["opposite"][0][0] = 9; }, "opposite[0][0]: no node with id 9"},
        Broken{"NegativeWeight", [](auto& j) { j["subgraphs"][0]["weights"][1] = -0.2; },
               "subgraphs[0].weights[1]: must not be negative"},
        Broken{"WeightCount", [](auto& j) { j["subgraphs"][1]["weights"].erase(0); },
               "subgraphs[1].weights: expected one weight per node"},
        Broken{"TwoMains", [](auto& j) { j["nodes"][0]["main"] = true; },
               "exactly one node must be the main node (found 2)"},
        Broken{"MainNotHorizontal",
               [](auto& j) {
                 j["nodes"][4]["main"] = false;
                 j["nodes"][1]["main"] = true;
               },
               "must be a horizontal plane"},
        Broken{"FeatureWeightType", [](auto& j) { j["feature_weights"]["leg"]["area"] = "x"; },
               "feature_weights.leg.area: expected a number"},
        Broken{"BadTransform",
               [](auto& j) {
                 j["provenance"]["sources"][0]["transform"][2] = {1, 2};
               },
               "provenance.sources[0].transform[2]: expected 4 numbers"}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

TEST(ModelFile, NotJsonAndMissingFilesAreClearErrors) {
  test::TempDir dir;
  test::writeBytes(dir.file("bad.fgm.json"), "{ this is not json");
  try {
    (void)readModel(dir.file("bad.fgm.json"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.fgm.json: not JSON"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)readModel(dir.file("none.fgm.json")), InputError);
}

}  // namespace
}  // namespace fg
