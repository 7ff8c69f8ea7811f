// Graph edits (furnigraph/graph_edit.h): each edit against hand-computed results, the invariants a
// model file needs after any sequence of edits, and the refusals that leave the graph unchanged.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "furnigraph/author.h"
#include "furnigraph/error.h"
#include "furnigraph/graph_edit.h"
#include "furnigraph/model.h"
#include "test_util.h"

namespace fg {
namespace {

Node node(int id, ComponentType t, float h, float area, const Eigen::Vector3f& center, const Eigen::Vector3f& normal,
          std::size_t points) {
  Node n;
  n.id = id;
  n.type = t;
  n.features = {h, 0.01f, area};
  n.uncertainty = {0.02f, 0.01f, 0.1f * area};
  n.center = center;
  n.normal = normal;
  n.points = points;
  n.box.center = center;
  n.box.size = t == ComponentType::Horizontal ? Eigen::Vector3f(0.4f, 0.4f, 0.02f) : Eigen::Vector3f(0.02f, 0.4f, 0.4f);
  return n;
}

/// A chair: seat (main), backrest (faces +y, the back), two side panels facing each other's away.
FurnitureGraph chair() {
  FurnitureGraph g;
  g.nodes = {node(0, ComponentType::Horizontal, 0.45f, 0.16f, {0, 0, 0.45f}, {0, 0, 1}, 4000),
             node(1, ComponentType::Vertical, 0.70f, 0.12f, {0, 0.2f, 0.7f}, {0, 1, 0}, 3000),
             node(2, ComponentType::Vertical, 0.25f, 0.08f, {-0.2f, 0, 0.25f}, {-1, 0, 0}, 2000),
             node(3, ComponentType::Vertical, 0.25f, 0.08f, {0.2f, 0, 0.25f}, {1, 0, 0}, 2000),
             node(4, ComponentType::Horizontal, 0.10f, 0.04f, {0, 0, 0.10f}, {0, 0, 1}, 1000)};
  g.nodes[0].main = true;
  g.edges = {{0, 1}, {0, 2}, {0, 3}};
  g.front = Eigen::Vector2f(0, -1);
  updateSubgraphs(g);
  return g;
}

/// What every saved model must satisfy (the reader's validation): the graph round-trips.
void expectValid(const FurnitureGraph& g) {
  FurnitureModelFile m;
  m.name = "x";
  m.cls = "chair";
  m.graph = g;
  m.tool = "test";
  m.date = "2026-12-15T00:00:00Z";
  const FurnitureModelFile back = parseModel(modelToJson(m), "edited");
  EXPECT_EQ(modelToJson(back), modelToJson(m));
  for (std::size_t k = 0; k < g.nodes.size(); ++k) EXPECT_EQ(g.nodes[k].id, int(k));
  EXPECT_EQ(std::count_if(g.nodes.begin(), g.nodes.end(), [](const Node& n) { return n.main; }), 1);
  double sum = 0;
  for (float w : g.weights) sum += double(w);
  EXPECT_NEAR(sum, 1.0, 1e-5);
}

TEST(GraphEdit, ToggleEdgeAddsInOrderAndRemoves) {
  FurnitureGraph g = chair();
  EXPECT_TRUE(toggleEdge(g, 4, 2));
  EXPECT_EQ(g.edges, (std::vector<Edge>{{0, 1}, {0, 2}, {0, 3}, {2, 4}}));
  EXPECT_FALSE(toggleEdge(g, 2, 4));
  EXPECT_EQ(g.edges, chair().edges);
  EXPECT_THROW(toggleEdge(g, 1, 1), InputError);
  EXPECT_THROW(toggleEdge(g, 1, 9), InputError);
  expectValid(g);
}

TEST(GraphEdit, OppositePairHidesOneSideFromEachQuadrant) {
  FurnitureGraph g = chair();
  // Unmarked, the side panels face opposite ways: each is seen from its own side only anyway.
  EXPECT_TRUE(toggleOpposite(g, 3, 2));
  EXPECT_EQ(g.opposite, (std::vector<std::pair<int, int>>{{2, 3}}));
  for (const Subgraph& s : g.subgraphs)
    EXPECT_FALSE(std::count(s.nodes.begin(), s.nodes.end(), 2) && std::count(s.nodes.begin(), s.nodes.end(), 3))
        << s.name();
  EXPECT_THROW(toggleOpposite(g, 0, 1), InputError) << "the seat is no vertical plane";
  EXPECT_FALSE(toggleOpposite(g, 2, 3));
  EXPECT_TRUE(g.opposite.empty());
  expectValid(g);
}

TEST(GraphEdit, MainNodeMustBeHorizontalAndMovesWhenItsTypeChanges) {
  FurnitureGraph g = chair();
  EXPECT_THROW(setMainNode(g, 1), InputError);
  EXPECT_EQ(g.mainNode(), 0);
  setMainNode(g, 4);
  EXPECT_EQ(g.mainNode(), 4);
  setMainNode(g, 0);
  setNodeType(g, 0, ComponentType::Vertical);  // the seat becomes V: the other H (4) is main
  EXPECT_EQ(g.mainNode(), 4);
  EXPECT_THROW(setNodeType(g, 4, ComponentType::Vertical), InputError) << "it would leave no horizontal main node";
  EXPECT_EQ(g.nodes[4].type, ComponentType::Horizontal);
  expectValid(g);
}

TEST(GraphEdit, TheOnlyHorizontalMainNodeKeepsItsType) {
  FurnitureGraph g = chair();
  setNodeType(g, 4, ComponentType::Leg);
  const std::string before = modelToJson({"x", "chair", "", g, "{}", "t", "d", {}});
  EXPECT_THROW(setNodeType(g, 0, ComponentType::Leg), InputError);
  EXPECT_EQ(modelToJson({"x", "chair", "", g, "{}", "t", "d", {}}), before) << "a refused edit changes nothing";
  EXPECT_THROW(removeNode(g, 0), InputError);
}

TEST(GraphEdit, TypeChangeDropsOppositePairsOfTheNode) {
  FurnitureGraph g = chair();
  toggleOpposite(g, 2, 3);
  setNodeType(g, 2, ComponentType::Leg);
  EXPECT_TRUE(g.opposite.empty());
  expectValid(g);
}

TEST(GraphEdit, RemoveNodeRenumbersEdgesAndPairs) {
  FurnitureGraph g = chair();
  toggleOpposite(g, 2, 3);
  removeNode(g, 1);  // the backrest
  ASSERT_EQ(g.nodes.size(), 4u);
  EXPECT_EQ(g.edges, (std::vector<Edge>{{0, 1}, {0, 2}}));
  EXPECT_EQ(g.opposite, (std::vector<std::pair<int, int>>{{1, 2}}));
  EXPECT_FLOAT_EQ(g.nodes[3].features.height, 0.10f);
  removeNode(g, 0);  // the main seat: the remaining H takes over
  EXPECT_EQ(g.mainNode(), 2);
  expectValid(g);
}

TEST(GraphEdit, MergePoolsFeaturesLikeTheUnionOfThePoints) {
  // Two halves of one plane: heights 0.40 and 0.44 m, std 0.01 each, 1000 and 3000 points.
  FurnitureGraph g;
  g.nodes = {node(0, ComponentType::Horizontal, 0.40f, 0.10f, {-0.2f, 0, 0.40f}, {0, 0, 1}, 1000),
             node(1, ComponentType::Vertical, 0.2f, 0.05f, {0, 0.3f, 0.2f}, {0, 1, 0}, 500),
             node(2, ComponentType::Horizontal, 0.44f, 0.30f, {0.2f, 0, 0.44f}, {0, 0, 1}, 3000)};
  g.nodes[2].main = true;
  g.edges = {{0, 1}, {1, 2}};
  updateSubgraphs(g);
  // The oracle: sample both halves' heights and pool them.
  std::mt19937 rng(7);
  std::normal_distribution<double> a(0.40, 0.01), b(0.44, 0.01);
  std::vector<double> z;
  for (int k = 0; k < 100000; ++k) z.push_back(a(rng));
  for (int k = 0; k < 300000; ++k) z.push_back(b(rng));
  double mean = 0, var = 0;
  for (double v : z) mean += v;
  mean /= double(z.size());
  for (double v : z) var += (v - mean) * (v - mean);
  var /= double(z.size());

  const int m = mergeNodes(g, 2, 0);
  EXPECT_EQ(m, 1) << "node 2 is now the second node";
  ASSERT_EQ(g.nodes.size(), 2u);
  const Node& n = g.nodes[std::size_t(m)];
  EXPECT_NEAR(double(n.features.height), mean, 1e-3);
  EXPECT_NEAR(double(n.features.height_std), std::sqrt(var), 1e-3);
  EXPECT_FLOAT_EQ(n.features.area, 0.40f);
  EXPECT_EQ(n.points, 4000u);
  EXPECT_EQ(n.indices, nullptr) << "hand-made nodes have no points to join";
  EXPECT_TRUE(n.main);
  EXPECT_EQ(g.edges, (std::vector<Edge>{{0, 1}})) << "both halves' edges to the V plane became one";
  // The union box covers both boxes: x from -0.4 to 0.4.
  EXPECT_NEAR(n.box.size.x(), 0.8f, 1e-5);
  EXPECT_NEAR(n.box.center.x(), 0.0f, 1e-5);
  EXPECT_THROW(mergeNodes(g, 0, 1), InputError) << "different types";
  EXPECT_THROW(mergeNodes(g, 1, 1), InputError);
  expectValid(g);
}

TEST(GraphEdit, NodeWeightRescalesTheOthersToSumOne) {
  FurnitureGraph g = chair();
  const std::vector<float> before = g.weights;
  setNodeWeight(g, -1, 1, 0.5f);
  EXPECT_FLOAT_EQ(g.weights[1], 0.5f);
  double rest_before = 0;
  for (std::size_t k = 0; k < before.size(); ++k)
    if (k != 1) rest_before += double(before[k]);
  for (std::size_t k = 0; k < before.size(); ++k) {
    if (k != 1) {
      EXPECT_NEAR(double(g.weights[k]), double(before[k]) * 0.5 / rest_before, 1e-6) << k;
    }
  }
  ASSERT_FALSE(g.subgraphs.empty());
  const int first = g.subgraphs[0].nodes[0];
  setNodeWeight(g, 0, first, 0.25f);
  EXPECT_FLOAT_EQ(g.subgraphs[0].weights[0], 0.25f);
  double s = 0;
  for (float w : g.subgraphs[0].weights) s += double(w);
  EXPECT_NEAR(s, 1.0, 1e-6);
  EXPECT_THROW(setNodeWeight(g, -1, 1, 1.5f), InputError);
  EXPECT_THROW(setNodeWeight(g, -1, 1, std::nanf("")), InputError);
  EXPECT_THROW(setNodeWeight(g, 9, 1, 0.5f), InputError);
  expectValid(g);
}

TEST(GraphEdit, UncertaintyFeatureWeightsAndFrontAreChecked) {
  FurnitureGraph g = chair();
  setUncertainty(g, 1, {0.03f, 0.02f, 0.05f});
  EXPECT_FLOAT_EQ(g.nodes[1].uncertainty.area, 0.05f);
  EXPECT_THROW(setUncertainty(g, 1, {-1, 0, 0}), InputError);
  EXPECT_THROW(setUncertainty(g, 1, {INFINITY, 0, 0}), InputError);
  setFeatureWeights(g, ComponentType::Leg, {0.4f, 0.3f, 0.3f});
  EXPECT_FLOAT_EQ(g.feature_weights[2].height, 0.4f);
  EXPECT_THROW(setFeatureWeights(g, ComponentType::Leg, {-0.1f, 0, 0}), InputError);
  setFront(g, {0, 2});  // the backrest now faces the front
  EXPECT_FLOAT_EQ(g.front.y(), 1.0f);
  EXPECT_THROW(setFront(g, {0, 0}), InputError);
  // Seen from the (new) front quadrants the backrest faces the viewer.
  for (const Subgraph& s : g.subgraphs) {
    if (s.name().rfind("front", 0) == 0) {
      EXPECT_TRUE(std::count(s.nodes.begin(), s.nodes.end(), 1)) << s.name();
    }
  }
  expectValid(g);
}

TEST(GraphEdit, RandomEditSequencesKeepTheModelValid) {
  std::mt19937 rng(42);
  for (int round = 0; round < 50; ++round) {
    FurnitureGraph g = chair();
    for (int step = 0; step < 20; ++step) {
      const int n = int(g.nodes.size());
      std::uniform_int_distribution<int> pick(0, n - 1), op(0, 6);
      const int a = pick(rng), b = pick(rng);
      try {
        switch (op(rng)) {
          case 0: toggleEdge(g, a, b); break;
          case 1: toggleOpposite(g, a, b); break;
          case 2: setNodeType(g, a, ComponentType(b % 3)); break;
          case 3:
            if (n > 2) removeNode(g, a);
            break;
          case 4:
            if (n > 2) mergeNodes(g, a, b);
            break;
          case 5: setMainNode(g, a); break;
          default: setNodeWeight(g, -1, a, 0.3f); break;
        }
      } catch (const InputError&) {
      }
      expectValid(g);
      if (::testing::Test::HasFailure()) return;
    }
  }
}

TEST(AuthorParamsJson, RoundTripsAndRefusesUnknownOrOutOfRange) {
  AuthorParams p;
  p.extraction.bin_size = 0.03f;
  p.graph.adjacency_distance = 0.07f;
  p.min_node_share = 0.02f;
  AuthorParams q;
  authorParamsFromJson(authorParamsJson(p), q, "session");
  EXPECT_EQ(authorParamsJson(q), authorParamsJson(p));
  EXPECT_FLOAT_EQ(q.extraction.bin_size, 0.03f);
  EXPECT_THROW(authorParamsFromJson(R"({"extraction":{"no-such":1}})", q, "s"), InputError);
  EXPECT_THROW(authorParamsFromJson(R"({"extraction":{"bin-size":-5}})", q, "s"), InputError);
  EXPECT_THROW(authorParamsFromJson(R"({"nope":{}})", q, "s"), InputError);
  EXPECT_THROW(authorParamsFromJson("not json", q, "s"), InputError);
  EXPECT_FLOAT_EQ(q.extraction.bin_size, 0.03f) << "a refused parameter set changes nothing";
  // A retired parameter, as models of an earlier version record it, is read and ignored; only in its group.
  authorParamsFromJson(R"({"registration":{"overlap-normals":false,"full-dof":false,"max-rmse":0.02}})", q,
                       "old model");
  EXPECT_FLOAT_EQ(q.registration.max_rmse, 0.02f);
  EXPECT_THROW(authorParamsFromJson(R"({"extraction":{"overlap-normals":false}})", q, "s"), InputError);
  // Integers as integers, booleans and choices as themselves (what a model file's reader expects).
  const std::string text = authorParamsJson(p);
  EXPECT_NE(text.find("\"min-peak-points\":150,"), std::string::npos) << text;
  EXPECT_EQ(text.find("\"min-peak-points\":150.0"), std::string::npos) << text;
  EXPECT_NE(text.find("\"residual-peaks\":true"), std::string::npos) << text;
  EXPECT_NE(text.find("\"bin-size\":0.0299999"), std::string::npos) << text;  // the float, as a double
}

// Provenance names the source files relative to the model file, as its cloud (cloud, sources):
// saved elsewhere, an opened model's relative names are re-expressed for the new folder.
TEST(ModelSources, AreRelativeToTheModelFileAndFollowASaveElsewhere) {
  EXPECT_EQ(sourcePathFor("/data/chair/view_00.pcd", "/data/chair/chair.fgm.json"), "view_00.pcd");
  EXPECT_EQ(sourcePathFor("/data/sim/view_00.pcd", "/data/models/chair.fgm.json"), "../sim/view_00.pcd");
  EXPECT_EQ(sourcePathFor("/data/a/./b/../v.pcd", "/data/a/m.fgm.json"), "v.pcd");
  FurnitureModelFile m;
  m.sources.resize(3);
  m.sources[0].file = "view_00.pcd";
  m.sources[1].file = "../sim/view_01.pcd";
  m.sources[2].file = "/abs/view_02.pcd";
  rebaseSources(m, "/data/chair/chair.fgm.json", "/data/library/chair.fgm.json");
  EXPECT_EQ(m.sources[0].file, "../chair/view_00.pcd");
  EXPECT_EQ(m.sources[1].file, "../sim/view_01.pcd");
  EXPECT_EQ(m.sources[2].file, "/abs/view_02.pcd") << "an absolute name stays as it is";
  rebaseSources(m, "/data/library/chair.fgm.json", "/data/chair/copy.fgm.json");
  EXPECT_EQ(m.sources[0].file, "view_00.pcd");
}

}  // namespace
}  // namespace fg
