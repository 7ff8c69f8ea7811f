// Similarity (eq. 5.2-5.5, 5.11), the assignment, detection (chapter 6) and its evaluation.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <numeric>
#include <random>

#include <gtest/gtest.h>

#include "furnigraph/cloud.h"
#include "furnigraph/detect.h"
#include "furnigraph/error.h"
#include "furnigraph/evaluate.h"
#include "furnigraph/level.h"
#include "furnigraph/sim/generate.h"
#include "furnigraph/sim/sensor.h"
#include "furnigraph/similarity.h"
#include "test_util.h"

namespace fs = std::filesystem;

namespace fg {
namespace {

const FeatureWeights kH = defaultFeatureWeights()[0];

TEST(Similarity, Table51WeightsAsPrinted) {
  const auto w = defaultFeatureWeights();
  EXPECT_NEAR(w[0].height + w[0].height_std + w[0].area, 1.05f, 1e-6f);  // H, as the thesis prints it
  EXPECT_NEAR(w[1].height + w[1].height_std + w[1].area, 1.0f, 1e-6f);
  EXPECT_NEAR(w[2].height + w[2].height_std + w[2].area, 1.0f, 1e-6f);
  EXPECT_FLOAT_EQ(w[0].height, 0.65f);
  EXPECT_FLOAT_EQ(w[1].area, 0.3f);
}

TEST(Similarity, InsideTheUncertaintyIsOne) {
  const Features model{0.75f, 0.01f, 1.2f}, eps{0.02f, 0.01f, 0.12f};
  const ComponentSimilarity s = componentSimilarity(model, eps, {0.76f, 0.015f, 1.1f}, kH);
  EXPECT_FLOAT_EQ(s.s, 1.0f);
  for (const auto& t : s.terms) EXPECT_FLOAT_EQ(t.d, 0.0f);
}

TEST(Similarity, HandComputedCase) {
  // Model top 0.75 m, std 0.01, area 1.2; scene 0.70, 0.03, 0.6 (eq. 5.3: model in the denominator).
  const Features model{0.75f, 0.01f, 1.2f}, eps{0.02f, 0.01f, 0.12f};
  const ComponentSimilarity s = componentSimilarity(model, eps, {0.70f, 0.03f, 0.6f}, kH);
  const float dh = (0.05f - 0.02f) / 0.75f;  // 0.04
  const float ds = 1.0f;                     // (0.02 - 0.01) / 0.01 = 1, clamped at 1
  const float da = (0.6f - 0.12f) / 1.2f;    // 0.4
  EXPECT_NEAR(s.terms[0].d, dh, 1e-5f);
  EXPECT_NEAR(s.terms[1].d, ds, 1e-5f);
  EXPECT_NEAR(s.terms[2].d, da, 1e-5f);
  EXPECT_NEAR(s.s, 1.0f - 0.65f * dh - 0.15f * ds - 0.25f * da, 1e-5f);
}

TEST(Similarity, FarIsZeroAndClamped) {
  // Every term saturates at 1: 1 - 1.05 would be negative; s is clamped to 0.
  const ComponentSimilarity s = componentSimilarity({0.4f, 0.01f, 0.2f}, {0.02f, 0.01f, 0.02f}, {2.0f, 0.5f, 5.0f}, kH);
  for (const auto& t : s.terms) EXPECT_FLOAT_EQ(t.d, 1.0f);
  EXPECT_FLOAT_EQ(s.s, 0.0f);
}

TEST(Similarity, ZeroModelFeatureIsGuarded) {
  // A model height_std of 0 divides by the guard, not by zero: no NaN, no infinity.
  const ComponentSimilarity s =
      componentSimilarity({0.5f, 0.0f, 0.3f}, {0.02f, 0.0f, 0.03f}, {0.5f, 0.0005f, 0.3f}, kH, 1e-3f);
  EXPECT_TRUE(std::isfinite(s.s));
  EXPECT_NEAR(s.terms[1].d, 0.5f, 1e-5f);  // 0.0005 / 0.001
  const ComponentSimilarity nan =
      componentSimilarity({0.5f, 0.01f, 0.3f}, {0.02f, 0.01f, 0.03f}, {NAN, 0.01f, 0.3f}, kH);
  EXPECT_FLOAT_EQ(nan.terms[0].d, 1.0f);  // a NaN feature is as different as can be
  EXPECT_TRUE(std::isfinite(nan.s));
}

/// Best total gain by trying every injective assignment (the oracle).
float bruteForce(const std::vector<float>& g, int rows, int cols) {
  std::vector<int> perm(std::size_t(std::max(rows, cols)));
  std::iota(perm.begin(), perm.end(), 0);
  float best = 0;
  do {
    float sum = 0;
    for (int r = 0; r < rows; ++r)
      if (perm[std::size_t(r)] < cols) sum += g[std::size_t(r * cols + perm[std::size_t(r)])];
    best = std::max(best, sum);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

TEST(Assignment, MatchesBruteForceOnRandomMatrices) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0, 1);
  for (int trial = 0; trial < 300; ++trial) {
    const int rows = 1 + int(rng() % 6), cols = 1 + int(rng() % 6);
    std::vector<float> g(std::size_t(rows * cols));
    for (float& x : g) x = u(rng) < 0.2f ? 0.0f : u(rng);
    const std::vector<int> a = assignMaxGain(g, rows, cols);
    ASSERT_EQ(a.size(), std::size_t(rows));
    float sum = 0;
    std::vector<int> used;
    for (int r = 0; r < rows; ++r) {
      if (a[std::size_t(r)] < 0) continue;
      ASSERT_LT(a[std::size_t(r)], cols);
      EXPECT_EQ(std::count(used.begin(), used.end(), a[std::size_t(r)]), 0) << "one-to-one";
      used.push_back(a[std::size_t(r)]);
      EXPECT_GT(g[std::size_t(r * cols + a[std::size_t(r)])], 0.0f) << "a zero-gain pair is no match";
      sum += g[std::size_t(r * cols + a[std::size_t(r)])];
    }
    EXPECT_NEAR(sum, bruteForce(g, rows, cols), 1e-4f) << rows << "x" << cols << " trial " << trial;
  }
}

// ---- The structural rules of compareWithModel (docs/DETECTION.md), on hand-made components.

/// A box standing on z0..z1 with the given floor extents.
OrientedBox boxOf(float sx, float sy, float z0, float z1, float x = 0, float y = 0) {
  OrientedBox b;
  b.center = Eigen::Vector3f(x, y, 0.5f * (z0 + z1));
  b.size = Eigen::Vector3f(sx, sy, z1 - z0);
  return b;
}

Component partOf(ComponentType t, float height, float area, const OrientedBox& box) {
  Component c;
  c.type = t;
  c.height = height;
  c.height_std = t == ComponentType::Horizontal ? 0.005f : (box.size.z() / std::sqrt(12.0f));
  c.area = area;
  c.box = box;
  c.center = box.center;
  return c;
}

Node nodeOf(int id, const Component& c, bool main) {
  Node n;
  n.id = id;
  n.type = c.type;
  n.main = main;
  n.features = {c.height, c.height_std, c.area};
  n.uncertainty = {0.02f, 0.01f, 0.1f * c.area};
  n.box = c.box;
  n.center = c.center;
  return n;
}

/// A model of the given parts (the first is the main node), one subgraph holding all of them.
FurnitureGraph modelOf(const std::vector<Component>& parts) {
  FurnitureGraph g;
  double total = 0;
  for (const Component& c : parts) total += double(c.area);
  Subgraph whole;
  whole.quadrants = {Quadrant::FrontLeft};
  for (std::size_t k = 0; k < parts.size(); ++k) {
    g.nodes.push_back(nodeOf(int(k), parts[k], k == 0));
    whole.nodes.push_back(int(k));
    whole.weights.push_back(float(double(parts[k].area) / total));
  }
  g.subgraphs.push_back(whole);
  return g;
}

/// The scene graph of components[0] with all the others adjacent.
SceneGraph graphOfAll(const std::vector<Component>& comps) {
  SceneGraph g;
  g.main = 0;
  for (std::size_t k = 1; k < comps.size(); ++k) g.components.push_back(int(k));
  return g;
}

FurnitureGraph chestModel() {
  return modelOf({partOf(ComponentType::Horizontal, 0.90f, 0.40f, boxOf(0.90f, 0.45f, 0.89f, 0.91f)),
                  partOf(ComponentType::Vertical, 0.45f, 0.80f, boxOf(0.90f, 0.03f, 0.03f, 0.90f, 0, -0.22f)),
                  partOf(ComponentType::Vertical, 0.45f, 0.40f, boxOf(0.03f, 0.45f, 0.03f, 0.90f, 0.45f, 0))});
}

TEST(DetectRules, AScenePlaneLargerThanTheMainNodeIsAnotherPiece) {
  // A couch's backrest top: at a chest's height, 1.9 m long and 0.2 m deep, over the couch's back.
  const std::vector<Component> scene = {
      partOf(ComponentType::Horizontal, 0.88f, 0.30f, boxOf(1.90f, 0.20f, 0.86f, 0.90f)),
      partOf(ComponentType::Vertical, 0.45f, 1.20f, boxOf(1.90f, 0.03f, 0.03f, 0.88f, 0, 0.1f))};
  const FurnitureGraph chest = chestModel();
  DetectionParams p;
  const ModelComparison mc = compareWithModel(scene, graphOfAll(scene), chest, p);
  EXPECT_TRUE(mc.candidate) << "Table 6.1 is the similarity alone: " << mc.main.s;
  EXPECT_LT(mc.best, 0);
  EXPECT_NE(mc.rejection.find("larger than the model's main node (0.90 x 0.45 m)"), std::string::npos) << mc.rejection;
  p.main_fit = 0;
  p.part_fit = 0;  // the back, 1.9 m long, fits no chest part either
  const ModelComparison off = compareWithModel(scene, graphOfAll(scene), chest, p);
  EXPECT_GE(off.best, 0) << off.rejection;
  EXPECT_GT(off.score, p.detection_threshold);
  // A chest top seen in part (a chair in front of it) is smaller, and fits.
  std::vector<Component> partial = scene;
  partial[1] = partOf(ComponentType::Vertical, 0.45f, 0.78f, boxOf(0.90f, 0.03f, 0.03f, 0.90f, 0, -0.22f));
  partial[0] = partOf(ComponentType::Horizontal, 0.90f, 0.15f, boxOf(0.60f, 0.30f, 0.89f, 0.91f));
  p.main_fit = DetectionParams{}.main_fit;
  p.part_fit = DetectionParams{}.part_fit;
  EXPECT_GE(compareWithModel(partial, graphOfAll(partial), chest, p).best, 0);
  // Within the factor and the slack: a 1.1 m top for a 0.9 m model (the simulator's chests vary so).
  partial[0] = partOf(ComponentType::Horizontal, 0.90f, 0.45f, boxOf(1.10f, 0.50f, 0.89f, 0.91f));
  EXPECT_GE(compareWithModel(partial, graphOfAll(partial), chest, p).best, 0);
  // Beyond them (1.2 x 0.9 + 0.05 m): a 1.2 m top is another piece (at 1.3 a desk's top seen
  // in part would fit the chest models).
  partial[0] = partOf(ComponentType::Horizontal, 0.90f, 0.45f, boxOf(1.20f, 0.50f, 0.89f, 0.91f));
  EXPECT_LT(compareWithModel(partial, graphOfAll(partial), chest, p).best, 0);
}

TEST(DetectRules, EveryRuleThatRulesOutIsRecordedAndItsCostIsWhatVerificationSubtracts) {
  // The couch's backrest top of the test above, with the back rising 0.4 m above it: larger than
  // the chest's top (main fit) and a part rising where no chest node does (rise rules out).
  const std::vector<Component> scene = {
      partOf(ComponentType::Horizontal, 0.88f, 0.30f, boxOf(1.90f, 0.20f, 0.86f, 0.90f)),
      partOf(ComponentType::Vertical, 1.05f, 0.80f, boxOf(1.90f, 0.03f, 0.88f, 1.30f, 0, 0.1f))};
  DetectionParams p;
  const ModelComparison mc = compareWithModel(scene, graphOfAll(scene), chestModel(), p);
  ASSERT_FALSE(mc.subgraphs.empty());
  for (const SubgraphScore& s : mc.subgraphs) {
    EXPECT_EQ(s.rules & (kRuleMainFit | kRuleRiseRulesOut), kRuleMainFit | kRuleRiseRulesOut) << s.rules;
    // The text is the first rule's, in the order the rules are checked (as before the bits).
    EXPECT_NE(s.rejection.find("rises above the main plane"), std::string::npos) << s.rejection;
  }
  // The costs: 1 is a veto; under verification a subgraph counts with its score less their sum.
  p.cost_main_fit = 1.0f;
  EXPECT_GE(p.ruleCost(kRuleMainFit | kRuleRiseRulesOut), 1.0f);
  DetectionParams soft;
  soft.cost_main_fit = 0.1f, soft.cost_rise_rules_out = 0.05f, soft.cost_no_match = 1.0f;
  EXPECT_FLOAT_EQ(soft.ruleCost(kRuleMainFit | kRuleRiseRulesOut), 0.15f);
  EXPECT_FLOAT_EQ(soft.ruleCost(0), 0.0f);
  EXPECT_GE(soft.ruleCost(kRuleMainFit | kRuleNoMatch), 1.0f);
  for (int b = 0; b < kRuleCount; ++b) EXPECT_STRNE(ruleName(b), "?");
}

TEST(DetectRules, APartLongerThanItsNodeIsAnotherPart) {
  // A couch seen from behind: its back's top strip fits a chest's top, but its back is 1.6 m long
  // against the chest's 0.9 m back: no match.
  const FurnitureGraph chest = chestModel();
  std::vector<Component> scene = {
      partOf(ComponentType::Horizontal, 0.88f, 0.17f, boxOf(0.90f, 0.19f, 0.87f, 0.89f)),
      partOf(ComponentType::Vertical, 0.45f, 1.10f, boxOf(1.60f, 0.04f, 0.03f, 0.85f, 0, -0.1f))};
  DetectionParams p;
  const ModelComparison mc = compareWithModel(scene, graphOfAll(scene), chest, p);
  ASSERT_GE(mc.best, 0) << mc.rejection;
  EXPECT_EQ(mc.subgraphs[std::size_t(mc.best)].unmatched, std::vector<int>{1});
  EXPECT_LT(mc.score, p.detection_threshold);
  p.part_fit = 0;
  const ModelComparison off = compareWithModel(scene, graphOfAll(scene), chest, p);
  EXPECT_TRUE(off.subgraphs[std::size_t(off.best)].unmatched.empty());
  EXPECT_GT(off.score, p.detection_threshold) << "the rule is what keeps the couch's back from the chest";
  // The chest's own back, partly hidden (0.6 m of it seen), matches.
  scene[1] = partOf(ComponentType::Vertical, 0.45f, 0.50f, boxOf(0.60f, 0.03f, 0.03f, 0.88f, 0, -0.22f));
  p = DetectionParams{};
  EXPECT_TRUE(compareWithModel(scene, graphOfAll(scene), chest, p).subgraphs[0].unmatched.empty());
  // A part 1.28 times its node still matches: part-fit (1.3) is wider than main-fit (1.2), since
  // a V component can hold a bit of its neighbour (a couch's back and the end of its arm), and a
  // couch's parts are not cut as its model's are.
  scene[1] = partOf(ComponentType::Vertical, 0.45f, 0.50f, boxOf(1.15f, 0.03f, 0.03f, 0.88f, 0, -0.22f));
  EXPECT_TRUE(compareWithModel(scene, graphOfAll(scene), chest, p).subgraphs[0].unmatched.empty());
  EXPECT_GT(1.15f, p.main_fit * 0.90f + 0.05f) << "the part would not fit with main-fit's factor";
}

TEST(DetectRules, APartBelowTheMainPlaneIsNoBackrest) {
  const FurnitureGraph chair =
      modelOf({partOf(ComponentType::Horizontal, 0.45f, 0.16f, boxOf(0.45f, 0.40f, 0.43f, 0.47f)),
               partOf(ComponentType::Vertical, 0.68f, 0.18f, boxOf(0.45f, 0.04f, 0.45f, 0.92f, 0, 0.2f))});
  // A clutter box: its top at 0.32 m, its side from the floor up to the top.
  const std::vector<Component> box = {
      partOf(ComponentType::Horizontal, 0.32f, 0.15f, boxOf(0.45f, 0.40f, 0.31f, 0.33f)),
      partOf(ComponentType::Vertical, 0.17f, 0.15f, boxOf(0.45f, 0.03f, 0.02f, 0.33f, 0, 0.2f))};
  DetectionParams p;
  const ModelComparison mc = compareWithModel(box, graphOfAll(box), chair, p);
  ASSERT_GE(mc.best, 0) << mc.rejection;
  const SubgraphScore& ss = mc.subgraphs[std::size_t(mc.best)];
  EXPECT_EQ(ss.unmatched, std::vector<int>{1}) << "the box's side took the backrest";
  EXPECT_LT(mc.score, p.detection_threshold);
  p.rise_height = 0;
  const ModelComparison off = compareWithModel(box, graphOfAll(box), chair, p);
  EXPECT_TRUE(off.subgraphs[std::size_t(off.best)].unmatched.empty());
  EXPECT_GT(off.score, mc.score);
  // A chair's backrest seen over the seat with its lower half hidden still rises: it matches.
  const std::vector<Component> real = {
      partOf(ComponentType::Horizontal, 0.44f, 0.15f, boxOf(0.44f, 0.40f, 0.42f, 0.46f)),
      partOf(ComponentType::Vertical, 0.78f, 0.09f, boxOf(0.44f, 0.03f, 0.66f, 0.90f, 0, 0.2f))};
  p = DetectionParams{};
  const ModelComparison ok = compareWithModel(real, graphOfAll(real), chair, p);
  EXPECT_TRUE(ok.subgraphs[std::size_t(ok.best)].unmatched.empty());
  EXPECT_GT(ok.score, p.detection_threshold);
}

TEST(DetectRules, APieceInViewWithNothingRisingIsNoModelWhosePartRises) {
  // A stool (a seat on four legs) against a chair whose backrest rises above its seat: the seat
  // and the legs match, the backrest is a node no component matched, and the score passes. Seen
  // whole and clear of the image's border, nothing above the seat is hidden: no chair.
  std::vector<Component> chair_parts = {
      partOf(ComponentType::Horizontal, 0.45f, 0.16f, boxOf(0.45f, 0.40f, 0.43f, 0.47f)),
      partOf(ComponentType::Vertical, 0.68f, 0.10f, boxOf(0.45f, 0.04f, 0.45f, 0.92f, 0, 0.2f))};
  std::vector<Component> stool = {chair_parts[0]};
  for (int k = 0; k < 4; ++k) {
    const float x = k % 2 ? 0.2f : -0.2f, y = k / 2 ? 0.17f : -0.17f;
    chair_parts.push_back(partOf(ComponentType::Leg, 0.22f, 0.03f, boxOf(0.03f, 0.03f, 0.0f, 0.44f, x, y)));
    stool.push_back(chair_parts.back());
  }
  FurnitureGraph chair = modelOf(chair_parts);
  chair.nodes[1].label = "backrest";
  DetectionParams p;
  SceneGraph g = graphOfAll(stool);
  g.free_outline = 0.95f;
  g.border_px = 60;
  const ModelComparison mc = compareWithModel(stool, g, chair, p);
  EXPECT_TRUE(mc.candidate);
  EXPECT_LT(mc.best, 0);
  EXPECT_EQ(mc.rejection, "nothing of it rises above the main plane as the model's backrest does");
  // Where the backrest could be out of sight, the rule says nothing and the stool is a chair.
  for (const auto& [outline, border] : {std::pair{0.95f, 0}, std::pair{0.5f, 60}, std::pair{-1.0f, -1}}) {
    g.free_outline = outline, g.border_px = border;
    const ModelComparison open = compareWithModel(stool, g, chair, p);
    ASSERT_GE(open.best, 0) << outline << " " << border << ": " << open.rejection;
    EXPECT_GE(open.score, p.detection_threshold);
  }
  g.free_outline = 0.95f, g.border_px = 60;
  p.rise_required = false;
  EXPECT_GE(compareWithModel(stool, g, chair, p).best, 0);
  // The chair itself, in view whole, keeps its backrest and is the chair.
  p = DetectionParams{};
  SceneGraph cg = graphOfAll(chair_parts);
  cg.free_outline = 0.95f, cg.border_px = 60;
  const ModelComparison ok = compareWithModel(chair_parts, cg, chair, p);
  ASSERT_GE(ok.best, 0) << ok.rejection;
  EXPECT_GT(ok.score, mc.subgraphs.empty() ? 0.0f : mc.subgraphs[0].score);
}

TEST(DetectRules, ASmallComponentOfAMissingTypeCountsAgainstOnly) {
  const FurnitureGraph chest = chestModel();
  std::vector<Component> scene = {
      partOf(ComponentType::Horizontal, 0.90f, 0.38f, boxOf(0.90f, 0.45f, 0.89f, 0.91f)),
      partOf(ComponentType::Vertical, 0.45f, 0.78f, boxOf(0.90f, 0.03f, 0.03f, 0.90f, 0, -0.22f)),
      partOf(ComponentType::Leg, 0.47f, 0.01f, boxOf(0.025f, 0.01f, 0.04f, 0.90f, 0.45f, -0.22f))};
  DetectionParams p;  // the 0.01 m^2 sliver of the chest's edge is 0.9 % of the graph's 1.17 m^2
  const ModelComparison small = compareWithModel(scene, graphOfAll(scene), chest, p);
  ASSERT_GE(small.best, 0) << small.rejection;
  EXPECT_EQ(small.subgraphs[std::size_t(small.best)].unmatched, std::vector<int>{2});
  // A table's legs (here 0.1 m^2 of them, 8 %) rule the chest out, as in Table 6.2.
  scene[2].area = 0.10f;
  const ModelComparison legs = compareWithModel(scene, graphOfAll(scene), chest, p);
  EXPECT_LT(legs.best, 0);
  EXPECT_EQ(legs.rejection, "no match for leg (component 2)");
  // no-match-share 0: any component of a missing type rules out (the thesis' rule as printed).
  scene[2].area = 0.01f;
  p.no_match_share = 0;
  EXPECT_LT(compareWithModel(scene, graphOfAll(scene), chest, p).best, 0);
}

TEST(DetectRules, AScenePlaneSeenWholeAndMuchShorterThanTheMainNodeIsAnotherPiece) {
  // A plane 0.45 m long at a chest's top height, seen whole: no top of a 0.9 m chest (a chair's
  // seat is no centre table so). Seen in part (its outline an occluder's), it may be one.
  FurnitureGraph chest = chestModel();
  std::vector<Component> scene = {
      partOf(ComponentType::Horizontal, 0.90f, 0.17f, boxOf(0.45f, 0.42f, 0.89f, 0.91f)),
      partOf(ComponentType::Vertical, 0.45f, 0.40f, boxOf(0.45f, 0.03f, 0.03f, 0.90f, 0, -0.2f))};
  DetectionParams p;
  SceneGraph g = graphOfAll(scene);
  g.free_outline = 0.95f;
  const ModelComparison whole = compareWithModel(scene, g, chest, p);
  EXPECT_TRUE(whole.candidate);
  EXPECT_LT(whole.best, 0);
  EXPECT_NE(
      whole.rejection.find(
          "seen whole (95 % of its outline is its edge) and is 0.45 x 0.42 m, the model's main node 0.90 x 0.45 m"),
      std::string::npos)
      << whole.rejection;
  g.free_outline = 0.5f;  // half its outline behind something nearer
  EXPECT_GE(compareWithModel(scene, g, chest, p).best, 0);
  g.free_outline = -1.0f;  // unknown (an unorganized cloud)
  EXPECT_GE(compareWithModel(scene, g, chest, p).best, 0);
  g.free_outline = 0.95f;
  p.whole_fit = 0;
  EXPECT_GE(compareWithModel(scene, g, chest, p).best, 0);
  // Whole and large enough: a 0.6 x 0.42 m top is 0.67 x 0.93 of the chest's 0.9 x 0.45 m.
  p.whole_fit = DetectionParams{}.whole_fit;
  scene[0] = partOf(ComponentType::Horizontal, 0.90f, 0.25f, boxOf(0.60f, 0.42f, 0.89f, 0.91f));
  EXPECT_GE(compareWithModel(scene, g, chest, p).best, 0);
  // Whole and too narrow: a couch's 0.2 m deep backrest top, 0.9 m long, is no 0.45 m deep chest top.
  scene[0] = partOf(ComponentType::Horizontal, 0.90f, 0.18f, boxOf(0.90f, 0.20f, 0.89f, 0.91f));
  EXPECT_LT(compareWithModel(scene, g, chest, p).best, 0);
}

/// An organized 40 x 30 image of a sensor at (0, 0, 2) looking down: each pixel (u, v) a point at
/// (u, v) cm on the floor (z = 0), except where `height` gives another z.
Cloud imageOf(const std::function<float(int, int)>& height) {
  Cloud c;
  c.width = 40;
  c.height = 30;
  for (int v = 0; v < 30; ++v)
    for (int u = 0; u < 40; ++u) c.points.emplace_back(0.01f * float(u), 0.01f * float(v), height(u, v));
  c.origin = Eigen::Vector3f(0.2f, 0.15f, 2.0f);
  return c;
}

Component hPatch(const Cloud& c, int u0, int u1, int v0, int v1, float z) {
  Component k;
  k.type = ComponentType::Horizontal;
  k.height = z;
  for (int v = v0; v < v1; ++v)
    for (int u = u0; u < u1; ++u) k.indices.push_back(v * int(c.width) + u);
  return k;
}

std::vector<int> ownerOf(const Cloud& c, const std::vector<Component>& comps) {
  std::vector<int> owner(c.size(), -1);
  for (std::size_t k = 0; k < comps.size(); ++k)
    for (int i : comps[k].indices) owner[std::size_t(i)] = int(k);
  return owner;
}

TEST(FreeOutline, AnOccluderTheFrameAndTheSurfacesOtherPartsHideTheOutline) {
  // A 10 x 10 pixel seat at 0.45 m over the floor: its whole outline is its edge.
  auto seat = [](int u, int v) { return u >= 10 && u < 20 && v >= 10 && v < 20 ? 0.45f : 0.0f; };
  {
    const Cloud c = imageOf(seat);
    const std::vector<Component> comps = {hPatch(c, 10, 20, 10, 20, 0.45f)};
    EXPECT_FLOAT_EQ(freeOutline(c, comps, ownerOf(c, comps), 0), 1.0f);
  }
  // Something nearer the sensor (1 m up) along its left side: a quarter of the outline is hidden.
  {
    const Cloud c = imageOf([&](int u, int v) { return u == 9 && v >= 10 && v < 20 ? 1.0f : seat(u, v); });
    const std::vector<Component> comps = {hPatch(c, 10, 20, 10, 20, 0.45f)};
    EXPECT_FLOAT_EQ(freeOutline(c, comps, ownerOf(c, comps), 0), 0.75f);
  }
  // No return beside its right side: the first return beyond decides (the floor: its edge)...
  {
    Cloud c = imageOf(seat);
    for (int v = 10; v < 20; ++v) c.points[std::size_t(v * 40 + 20)] = Eigen::Vector3f::Constant(NAN);
    const std::vector<Component> comps = {hPatch(c, 10, 20, 10, 20, 0.45f)};
    EXPECT_FLOAT_EQ(freeOutline(c, comps, ownerOf(c, comps), 0), 1.0f);
  }
  // ... something nearer the sensor 3 px beyond (hidden), and nothing within 4 px (no verdict).
  {
    Cloud c = imageOf([&](int u, int v) { return u == 22 && v >= 10 && v < 20 ? 1.0f : seat(u, v); });
    for (int v = 10; v < 20; ++v)
      for (int u = 20; u < 22; ++u) c.points[std::size_t(v * 40 + u)] = Eigen::Vector3f::Constant(NAN);
    const std::vector<Component> comps = {hPatch(c, 10, 20, 10, 20, 0.45f)};
    EXPECT_FLOAT_EQ(freeOutline(c, comps, ownerOf(c, comps), 0), 0.75f);
    for (int v = 10; v < 20; ++v)
      for (int u = 22; u < 24; ++u) c.points[std::size_t(v * 40 + u)] = Eigen::Vector3f::Constant(NAN);
    EXPECT_FLOAT_EQ(freeOutline(c, comps, ownerOf(c, comps), 0), 1.0f);
  }
  // The same surface goes on in another H component at its height (the top's other half): hidden.
  {
    const Cloud c = imageOf([](int u, int v) { return u >= 10 && u < 30 && v >= 10 && v < 20 ? 0.45f : 0.0f; });
    const std::vector<Component> comps = {hPatch(c, 10, 20, 10, 20, 0.45f), hPatch(c, 20, 30, 10, 20, 0.45f)};
    EXPECT_FLOAT_EQ(freeOutline(c, comps, ownerOf(c, comps), 0), 0.75f);
  }
  // At the frame's border: the frame cuts it.
  {
    const Cloud c = imageOf([](int u, int v) { return u < 10 && v >= 10 && v < 20 ? 0.45f : 0.0f; });
    const std::vector<Component> comps = {hPatch(c, 0, 10, 10, 20, 0.45f)};
    EXPECT_FLOAT_EQ(freeOutline(c, comps, ownerOf(c, comps), 0), 0.75f);
  }
  // An unorganized cloud: unknown.
  Cloud flat = imageOf(seat);
  flat.width = std::uint32_t(flat.size());
  flat.height = 1;
  const std::vector<Component> comps = {hPatch(imageOf(seat), 10, 20, 10, 20, 0.45f)};
  EXPECT_FLOAT_EQ(freeOutline(flat, comps, ownerOf(flat, comps), 0), -1.0f);
}

TEST(FreeOutline, ItIsTheShareOfTheOutlinesLengthNotOfItsPixels) {
  // A top seen at a grazing angle: each image row 10 cm further on, each column 1 cm. A 10 x 10
  // pixel patch is 9 cm wide and 90 cm deep; something nearer along its left side hides 10 of its
  // 40 outline pixels but 90 of the 198 cm of its floor outline.
  Cloud c = imageOf([](int u, int v) {
    if (v < 10 || v >= 20) return 0.0f;
    return u == 9 ? 1.0f : (u >= 10 && u < 20 ? 0.45f : 0.0f);
  });
  for (std::size_t i = 0; i < c.size(); ++i) c.points[i].y() = 0.1f * float(i / c.width);
  c.origin = Eigen::Vector3f(0.15f, -1.0f, 2.0f);
  const std::vector<Component> comps = {hPatch(c, 10, 20, 10, 20, 0.45f)};
  EXPECT_NEAR(freeOutline(c, comps, ownerOf(c, comps), 0), 1.0 - 90.0 / 198.0, 0.02);
}

TEST(FreeOutline, AFaceHangingFromThePlanesEdgeIsItsEdgeAPartRisingAboveItHidesIt) {
  // The sensor low in front of a top at 0.45 m (rows v = 10-19 at y = 10-19 cm), the row before it
  // a face's top, 5 cm lower and nearer the sensor by 6 cm: seen from there, the face's top pixel
  // is nearer than the top's first row, as at a grazing angle.
  auto scene = [](float face_top) {
    Cloud c = imageOf([](int u, int v) { return u >= 10 && u < 20 && v >= 10 && v < 20 ? 0.45f : 0.0f; });
    c.origin = Eigen::Vector3f(0.15f, -1.0f, 1.0f);
    Component top = hPatch(c, 10, 20, 10, 20, 0.45f), face;
    face.type = ComponentType::Vertical;
    for (int u = 10; u < 20; ++u) {
      const int i = 9 * int(c.width) + u;
      c.points[std::size_t(i)] = Eigen::Vector3f(0.01f * float(u), 0.0f, 0.40f);
      face.indices.push_back(i);
    }
    face.box.center = Eigen::Vector3f(0.15f, 0.0f, 0.5f * face_top);
    face.box.size = Eigen::Vector3f(0.1f, 0.02f, face_top);
    return std::make_pair(c, std::vector<Component>{top, face});
  };
  {
    const auto [c, comps] = scene(0.45f);  // the top's own front, up to its edge
    EXPECT_NEAR(freeOutline(c, comps, ownerOf(c, comps), 0), 1.0f, 0.02f);
  }
  {
    const auto [c, comps] = scene(0.9f);  // a backrest in front of a seat, rising above it
    EXPECT_NEAR(freeOutline(c, comps, ownerOf(c, comps), 0), 0.75f, 0.02f);
  }
}

TEST(FreeOutline, LevellingMovesTheSensorWithThePoints) {
  Cloud c = imageOf([](int, int) { return 0.0f; });
  Eigen::Isometry3f t = Eigen::Isometry3f::Identity();
  t.translation() = Eigen::Vector3f(1, 2, 3);
  transformPoints(c, t);
  EXPECT_TRUE(c.origin.isApprox(Eigen::Vector3f(1.2f, 2.15f, 5.0f)));
  // As read, the points are in the sensor's frame; levelling applies the VIEWPOINT (here the
  // sensor 1.5 m up, the floor 1.5 m below it, a box 0.5 m high on it) and the sensor ends where
  // the VIEWPOINT put it.
  Cloud read = imageOf([](int u, int) { return u < 10 ? -1.0f : -1.5f; });
  read.origin = Eigen::Vector3f::Zero();
  read.viewpoint.translation = Eigen::Vector3f(0.5f, -2.0f, 1.5f);
  LevelParams lp;
  lp.mode = LevelMode::Off;
  levelCloud(read, lp, "frame");
  EXPECT_TRUE(read.origin.isApprox(Eigen::Vector3f(0.5f, -2.0f, 1.5f))) << read.origin.transpose();
  EXPECT_NEAR(read.points[10].z(), 0.0f, 1e-6f);
}

// ---- Detection on a rendered scene: the thesis' chapter 6 worked example.

ModelLibrary typicalModels() {
  ModelLibrary lib;
  for (const char* name : {"dining_table", "chair", "bed", "couch", "chest_of_drawers", "center_table"}) {
    const std::string path = std::string(FG_SOURCE_DIR) + "/models/" + name + ".fgm.json";
    lib.models.push_back(readModel(path));
    lib.files.push_back(path);
  }
  return lib;
}

int modelIndex(const ModelLibrary& lib, const std::string& cls) {
  for (std::size_t m = 0; m < lib.models.size(); ++m)
    if (lib.models[m].cls == cls) return int(m);
  return -1;
}

/// A room with a dining table and a chair (the scene of Fig. 6.1), seen from one robot pose.
Cloud tableAndChairScene(const Eigen::Vector3f& eye) {
  sim::Room room = sim::makeRoom(Eigen::Vector2f(-3, -3), Eigen::Vector2f(3, 3));
  sim::PlacedObject table, chair;
  table.id = 100, table.kind = "furniture", table.model = sim::makeFurniture(sim::FurnitureClass::DiningTable);
  table.pose.translation() = Eigen::Vector3f(0.4f, 0.6f, 0);
  chair.id = 101, chair.kind = "furniture", chair.model = sim::makeFurniture(sim::FurnitureClass::Chair);
  chair.pose = Eigen::Translation3f(-1.1f, -0.2f, 0) * Eigen::AngleAxisf(0.4f, Eigen::Vector3f::UnitZ());
  room.objects.push_back(table);
  room.objects.push_back(chair);
  sim::Renderer renderer(room.worldObjects());
  const Eigen::Isometry3f pose = sim::lookAt(eye, Eigen::Vector3f(-0.3f, 0.3f, 0.4f));
  Cloud c = renderer.render(pose, pose, sim::SensorParams{}, 3).cloud;
  applyViewpoint(c);
  return c;
}

/// The graph whose main H holds most of the points inside `box` (xy), -1 if none.
int graphAt(const DetectionResult& r, const Eigen::AlignedBox2f& box) {
  for (std::size_t g = 0; g < r.graphs.size(); ++g)
    if (box.contains(r.components[std::size_t(r.graphs[g].main)].center.head<2>())) return int(g);
  return -1;
}

/// Scene `index` of `simulate scenes --seed SET` (parametric only: `--mesh-share 0 --distractors
/// 0`), levelled, and where the first piece of class `cls` stands (xy; NaN if there is none).
struct SetScene {
  Cloud cloud;
  Eigen::Vector2f at = Eigen::Vector2f::Constant(std::numeric_limits<float>::quiet_NaN());
};
SetScene setScene(std::uint64_t set_seed, std::uint64_t index, bool parametric_only, const std::string& cls) {
  sim::ScenesParams sp;
  if (parametric_only) sp.mesh_probability = 0, sp.distractor_probability = 0;
  // The CLI's seed of a set's scene (cli/cmd_simulate.cpp).
  const sim::SimulatedScene s = sim::simulateScene(sp, sim::SensorParams{}, set_seed * 100003ull + index,
                                                   std::string(FG_SOURCE_DIR) + "/resources/meshes");
  SetScene out;
  for (const auto& o : s.room.objects)
    if (o.model.cls == cls && !out.at.allFinite()) out.at = o.pose.translation().head<2>();
  out.cloud = s.view.cloud;
  applyViewpoint(out.cloud);
  return out;
}

/// The shipped library (models/), read once.
const ModelLibrary& shippedModels() {
  static const ModelLibrary lib = loadModelLibrary(std::string(FG_SOURCE_DIR) + "/models");
  return lib;
}

/// Whether a detection of class `cls` has its box's centre within `radius` of `at` (xy).
bool detectedNear(const DetectionResult& r, const std::string& cls, const Eigen::Vector2f& at, float radius) {
  return std::any_of(r.detections.begin(), r.detections.end(),
                     [&](const Detection& d) { return d.cls == cls && (d.box.center.head<2>() - at).norm() < radius; });
}

TEST(Detect, Chapter6WorkedExample) {
  const ModelLibrary lib = typicalModels();
  const Cloud scene = tableAndChairScene(Eigen::Vector3f(-0.6f, -2.6f, 1.3f));
  DetectionParams p;
  // Table 6.1 lets the chest of drawers in as a candidate for the table's top (0.80 > 0.7). The
  // shipped chest is taller than the thesis' (0.95 m against a 0.75 m table), so its main-node
  // similarity is lower: a lower candidate threshold lets it in to be ruled out by the graph.
  p.candidate_threshold = 0.55f;
  const DetectionResult r = detectFurniture(scene, lib, p);
  const int gt = graphAt(r, Eigen::AlignedBox2f(Eigen::Vector2f(-0.4f, 0.1f), Eigen::Vector2f(1.2f, 1.1f)));
  const int gc = graphAt(r, Eigen::AlignedBox2f(Eigen::Vector2f(-1.4f, -0.5f), Eigen::Vector2f(-0.8f, 0.1f)));
  ASSERT_GE(gt, 0) << "no H component on the table";
  ASSERT_GE(gc, 0) << "no H component on the chair";

  // The table's H: candidate for the table and the chest of drawers; the leg rules the chest out.
  const auto& table_row = r.comparisons[std::size_t(gt)];
  const ModelComparison& t_table = table_row[std::size_t(modelIndex(lib, "dining_table"))];
  const ModelComparison& t_chest = table_row[std::size_t(modelIndex(lib, "chest_of_drawers"))];
  EXPECT_TRUE(t_table.candidate);
  EXPECT_TRUE(t_chest.candidate) << t_chest.main.s;
  EXPECT_LT(t_chest.best, 0);
  EXPECT_NE(t_chest.rejection.find("no match for leg"), std::string::npos) << t_chest.rejection;
  EXPECT_GT(t_table.score, p.detection_threshold);

  // The chair's H: candidate for chair, centre table and couch; the backrest rules the centre
  // table out, and the chair beats the couch.
  const auto& chair_row = r.comparisons[std::size_t(gc)];
  const ModelComparison& c_chair = chair_row[std::size_t(modelIndex(lib, "chair"))];
  const ModelComparison& c_centre = chair_row[std::size_t(modelIndex(lib, "center_table"))];
  const ModelComparison& c_couch = chair_row[std::size_t(modelIndex(lib, "couch"))];
  EXPECT_TRUE(c_chair.candidate);
  EXPECT_TRUE(c_centre.candidate) << c_centre.main.s;
  EXPECT_TRUE(c_couch.candidate) << c_couch.main.s;
  EXPECT_LT(c_centre.best, 0);
  EXPECT_NE(c_centre.rejection.find("no match for vertical plane"), std::string::npos) << c_centre.rejection;
  EXPECT_GT(c_chair.score, c_couch.score);

  // The detections: exactly a dining table and a chair, with boxes around them.
  ASSERT_EQ(r.detections.size(), 2u);
  std::vector<std::string> classes;
  for (const Detection& d : r.detections) classes.push_back(d.cls);
  std::sort(classes.begin(), classes.end());
  EXPECT_EQ(classes, (std::vector<std::string>{"chair", "dining_table"}));
  for (const Detection& d : r.detections) {
    const Eigen::Vector2f want = d.cls == "chair" ? Eigen::Vector2f(-1.1f, -0.2f) : Eigen::Vector2f(0.4f, 0.6f);
    EXPECT_LT((d.box.center.head<2>() - want).norm(), 0.25f) << d.cls;
    EXPECT_TRUE(d.box.size.allFinite());
    EXPECT_GT(d.box.size.z(), 0.3f) << d.cls;
    EXPECT_EQ(d.components.front(), r.graphs[std::size_t(d.graph)].main);
  }
}

/// A dining table (0.75 m) with `things` lying on its top, seen from one pose.
Cloud tableWithThingsOnIt(const std::vector<Eigen::AlignedBox3f>& things, const Eigen::Vector3f& eye) {
  sim::Room room = sim::makeRoom(Eigen::Vector2f(-3, -3), Eigen::Vector2f(3, 3));
  sim::PlacedObject table;
  table.id = 100, table.kind = "furniture", table.model = sim::makeFurniture(sim::FurnitureClass::DiningTable);
  room.objects.push_back(table);
  const float top = table.model.main_height;
  std::uint32_t id = sim::kFirstClutterId;
  for (const Eigen::AlignedBox3f& b : things) {
    sim::PlacedObject o;
    o.id = id++, o.kind = "clutter", o.model.cls = "clutter", o.model.instance = "box";
    o.model.mesh = sim::makeBox(b.min() + Eigen::Vector3f(0, 0, top), b.max() + Eigen::Vector3f(0, 0, top));
    room.objects.push_back(o);
  }
  sim::Renderer renderer(room.worldObjects());
  const Eigen::Isometry3f pose = sim::lookAt(eye, Eigen::Vector3f(0, 0, 0.5f));
  Cloud c = renderer.render(pose, pose, sim::SensorParams{}, 5).cloud;
  applyViewpoint(c);
  return c;
}

TEST(Detect, ThingsLyingOnATableAreNoPartsOfIt) {
  // A book and a box on a dining table: their tops are H components above the table's and their
  // sides V components standing on it, adjacent to the top. The table's model has neither, and
  // as components of a type it lacks they would rule it out (Table 6.2's "no match").
  const ModelLibrary lib = typicalModels();
  const std::vector<Eigen::AlignedBox3f> things = {
      Eigen::AlignedBox3f(Eigen::Vector3f(-0.45f, -0.15f, 0), Eigen::Vector3f(-0.15f, 0.15f, 0.35f)),  // a box
      Eigen::AlignedBox3f(Eigen::Vector3f(0.2f, -0.05f, 0), Eigen::Vector3f(0.45f, 0.25f, 0.08f))};  // a pile of books
  const Cloud scene = tableWithThingsOnIt(things, Eigen::Vector3f(0.8f, -2.4f, 1.5f));
  DetectionParams p;
  const DetectionResult r = detectFurniture(scene, lib, p);
  const int gt = graphAt(r, Eigen::AlignedBox2f(Eigen::Vector2f(-0.5f, -0.4f), Eigen::Vector2f(0.5f, 0.4f)));
  ASSERT_GE(gt, 0) << "no H component on the table";
  const SceneGraph& g = r.graphs[std::size_t(gt)];
  EXPECT_GE(g.resting.size(), 2u) << "the things on the table are not seen as lying on it";
  for (int c : g.components)
    EXPECT_LT(r.components[std::size_t(c)].height, 0.7f) << "component " << c << " on the table joins its graph";
  ASSERT_EQ(r.detections.size(), 1u);
  EXPECT_EQ(r.detections[0].cls, "dining_table");
  // Without the rule the table is lost: what the scene tests.
  p.rest_inside = 0;
  const DetectionResult off = detectFurniture(scene, lib, p);
  bool table = false;
  for (const Detection& d : off.detections) table = table || d.cls == "dining_table";
  EXPECT_FALSE(table) << "the scene no longer needs the rule";
}

TEST(Detect, ACouchsBackStandsAtItsSeatsEdgeAndLiesOnNothing) {
  // Scene 74 of `simulate scenes --count 120 --seed 5000` (set E): a couch turned 24 deg, its
  // seat partly seen, so the seat's floor box (its points' principal axes) lies askew and holds
  // the foot of the back. "Over the seat" is inside the outline of the seat's points.
  const SetScene s = setScene(5000, 74, false, "couch");
  ASSERT_TRUE(s.at.allFinite()) << "the scene has no couch";
  const Eigen::Vector2f couch_at = s.at;
  const DetectionResult r = detectFurniture(s.cloud, shippedModels());
  int seat = -1;
  for (std::size_t g = 0; g < r.graphs.size(); ++g) {
    const Component& h = r.components[std::size_t(r.graphs[g].main)];
    if ((h.center.head<2>() - couch_at).norm() < 0.6f && h.height < 0.55f &&
        (seat < 0 || h.area > r.components[std::size_t(r.graphs[std::size_t(seat)].main)].area))
      seat = int(g);
  }
  ASSERT_GE(seat, 0) << "no H on the couch's seat";
  EXPECT_TRUE(r.graphs[std::size_t(seat)].resting.empty()) << "a part of the couch taken for a thing lying on its seat";
  EXPECT_TRUE(detectedNear(r, "couch", couch_at, 0.6f));
}

TEST(Detect, AKitchenCabinetsTopSeenWholeIsNoChestTop) {
  // Scenes 31 of set A and 109 of set E (`simulate scenes --count 40 --seed 1000`, `--count 120
  // --seed 5000`): a kitchen cabinet, 0.6 x 0.64 x 0.85 m, its top far and seen at a grazing angle
  // (535 and 670 returns), was the catalog chest (a 0.94 x 0.48 m top) at 0.80 and 0.88. Counted
  // in pixels, 48 % and 78 % of the top's outline was its own edge: the pixels of its front and
  // side beside its nearest rows are nearer the sensor, and they counted as occluders. As the
  // share of the outline's length, with a face hanging from the edge counted as the edge, all of
  // it is (100 % in both): the top is seen whole, and at 0.59 m too short for the chest's 0.94 m.
  for (const auto& [set, index] : {std::pair<std::uint64_t, std::uint64_t>{1000, 31}, {5000, 109}}) {
    SCOPED_TRACE("set seed " + std::to_string(set) + ", scene " + std::to_string(index));
    const SetScene s = setScene(set, index, false, "distractor:kitchenCabinet");
    ASSERT_TRUE(s.at.allFinite()) << "the scene has no kitchen cabinet";
    const DetectionResult r = detectFurniture(s.cloud, shippedModels());
    const int g =
        graphAt(r, Eigen::AlignedBox2f(s.at - Eigen::Vector2f::Constant(0.3f), s.at + Eigen::Vector2f::Constant(0.3f)));
    ASSERT_GE(g, 0) << "no H on the cabinet";
    EXPECT_GE(r.graphs[std::size_t(g)].free_outline, DetectionParams{}.whole_edge)
        << "the cabinet's top is not seen whole";
    EXPECT_FALSE(detectedNear(r, "chest_of_drawers", s.at, 0.4f)) << "the kitchen cabinet is a chest";
    // Without the whole-fit rule it is one: what the scene tests.
    DetectionParams p;
    p.whole_fit = 0;
    EXPECT_TRUE(detectedNear(detectFurniture(s.cloud, shippedModels(), p), "chest_of_drawers", s.at, 0.4f))
        << "the cabinet is no chest even without the rule: the test shows nothing";
  }
  // E 109's chest, 1 m long, its top seen in part, is still found.
  const SetScene chest = setScene(5000, 109, false, "chest_of_drawers");
  ASSERT_TRUE(chest.at.allFinite());
  EXPECT_TRUE(detectedNear(detectFurniture(chest.cloud, shippedModels()), "chest_of_drawers", chest.at, 0.4f));
}

TEST(Detect, TwoFragmentsOfOneTopAreOnePiece) {
  // Scene 17 of set A (`simulate scenes --count 40 --seed 1000`): a 1.07 x 0.53 m centre table
  // whose top the extraction gives as two strips at 0.36 m, 0.54 x 0.13 and 0.54 x 0.18 m, 0.87 m
  // apart and adjacent to nothing in common. Each matched the coffee table, and the second was
  // a false detection. Same class, one height, and together no larger than the coffee table's
  // top: one piece, the other suppressed.
  const SetScene s = setScene(1000, 17, false, "center_table");
  ASSERT_TRUE(s.at.allFinite()) << "the scene has no centre table";
  const DetectionResult r = detectFurniture(s.cloud, shippedModels());
  int found = 0;
  for (const Detection& d : r.detections)
    found += d.cls == "center_table" && (d.box.center.head<2>() - s.at).norm() < 0.7f;
  EXPECT_EQ(found, 1) << "the centre table is found " << found << " times";
  bool fragment = false;
  for (const Detection& d : r.suppressed)
    fragment = fragment || (d.cls == "center_table" && (d.box.center.head<2>() - s.at).norm() < 0.7f);
  EXPECT_TRUE(fragment) << "no second fragment was suppressed: the scene shows nothing";
}

TEST(Detect, PillowsAtABedsHeadLieOnItsMattress) {
  // Scene 61 of `simulate scenes --count 120 --seed 5000` (set E): a mesh bed whose pillows are an
  // H 3-5 cm above the mattress, beyond the mattress's points (they hide the mattress under
  // them), so no outline has them over it. The bed's models have one H; as an H the subgraph
  // lacks, the pillows ruled every bed out.
  const SetScene s = setScene(5000, 61, false, "bed");
  ASSERT_TRUE(s.at.allFinite()) << "the scene has no bed";
  DetectionParams p;
  const DetectionResult r = detectFurniture(s.cloud, shippedModels(), p);
  int mattress = -1;
  for (std::size_t g = 0; g < r.graphs.size(); ++g) {
    const Component& h = r.components[std::size_t(r.graphs[g].main)];
    if ((h.center.head<2>() - s.at).norm() < 0.8f && h.height < 0.47f &&
        (mattress < 0 || h.area > r.components[std::size_t(r.graphs[std::size_t(mattress)].main)].area))
      mattress = int(g);
  }
  ASSERT_GE(mattress, 0) << "no H on the mattress";
  const SceneGraph& g = r.graphs[std::size_t(mattress)];
  const float base = r.components[std::size_t(g.main)].height;
  bool pillow = false;
  for (int c : g.resting) {
    const Component& k = r.components[std::size_t(c)];
    pillow = pillow || (k.type == ComponentType::Horizontal && k.height > base + p.merge_height &&
                        k.height <= base + p.rest_layer);
  }
  EXPECT_TRUE(pillow) << "the pillows are not seen as lying on the mattress";
  for (int c : g.components)
    EXPECT_NE(r.components[std::size_t(c)].type, ComponentType::Horizontal) << "an H joins the mattress's graph: " << c;
  EXPECT_TRUE(detectedNear(r, "bed", s.at, 0.8f));
  // Without the rule the bed is lost: what the scene tests.
  p.rest_layer = 0;
  EXPECT_FALSE(detectedNear(detectFurniture(s.cloud, shippedModels(), p), "bed", s.at, 0.8f))
      << "the scene no longer needs the rule";
}

TEST(Detect, EmptyRoomHasNoDetections) {
  const ModelLibrary lib = typicalModels();
  sim::Room room = sim::makeRoom(Eigen::Vector2f(-3, -3), Eigen::Vector2f(3, 3));
  sim::Renderer renderer(room.worldObjects());
  const Eigen::Isometry3f pose = sim::lookAt(Eigen::Vector3f(0, -2.5f, 1.2f), Eigen::Vector3f(0, 0.5f, 0.3f));
  Cloud c = renderer.render(pose, pose, sim::SensorParams{}, 9).cloud;
  applyViewpoint(c);
  const DetectionResult r = detectFurniture(c, lib);
  EXPECT_TRUE(r.detections.empty());
  for (std::size_t k = 0; k < r.components.size(); ++k) {
    if (r.components[k].type == ComponentType::Vertical && r.components[k].box.size.z() > 2.0f) {
      EXPECT_TRUE(r.wall[k]);
    }
  }
}

TEST(Detect, ThresholdsRerunTheMatchingOnly) {
  const ModelLibrary lib = typicalModels();
  const Cloud scene = tableAndChairScene(Eigen::Vector3f(-0.6f, -2.6f, 1.3f));
  DetectionResult r = detectFurniture(scene, lib);
  const std::size_t before = r.detections.size();
  ASSERT_GT(before, 0u);
  const auto components = r.extraction.components.size();
  DetectionParams strict;
  strict.detection_threshold = 0.999f;
  matchScene(scene, lib, strict, ExtractionParams{}, r);
  EXPECT_EQ(r.extraction.components.size(), components);
  EXPECT_TRUE(r.detections.empty());
  matchScene(scene, lib, DetectionParams{}, ExtractionParams{}, r);
  EXPECT_EQ(r.detections.size(), before);
}

TEST(Detect, ALargerHThatIsNoPieceDoesNotSilenceTheSeat) {
  // Scene 37 of `simulate scenes --seed 2000 --mesh-share 0 --distractors 0`: a couch whose
  // sloping back cushion is an H (0.17 m^2 at 0.55 m, 5.6 cm spread) larger than the seat beside
  // it (0.14 m^2). The cushion is no piece of any model; it must not make the seat secondary.
  // The extraction makes the cushion, steeper than `steep-plane`, a V plane, and the couch is then
  // lost to the 90x190 bed (docs/DETECTION.md); the rule is tested with the cushion an H.
  const SetScene s = setScene(2000, 37, true, "couch");
  ASSERT_TRUE(s.at.allFinite()) << "the scene has no couch";
  const Eigen::Vector2f couch_at = s.at;
  ExtractionParams as_before;
  as_before.steep_plane = 0;
  const DetectionResult r = detectFurniture(s.cloud, shippedModels(), {}, as_before);
  EXPECT_TRUE(detectedNear(r, "couch", couch_at, 0.6f)) << "the couch is not detected";
  // What the scene tests: a graph touching the couch's seat has a larger H that detects nothing.
  bool larger_silent_h = false;
  std::vector<char> detected(r.graphs.size(), 0);
  for (const Detection& d : r.detections) detected[std::size_t(d.graph)] = 1;
  for (const Detection& d : r.suppressed) detected[std::size_t(d.graph)] = 1;
  for (std::size_t gi = 0; gi < r.graphs.size(); ++gi) {
    const SceneGraph& g = r.graphs[gi];
    if (g.secondary_to >= 0) {  // secondary only to an H that is detected as a piece
      const auto it =
          std::find_if(r.graphs.begin(), r.graphs.end(), [&](const SceneGraph& o) { return o.main == g.secondary_to; });
      ASSERT_NE(it, r.graphs.end());
      EXPECT_TRUE(detected[std::size_t(it - r.graphs.begin())]) << "graph " << gi << " silenced by an undetected H";
    }
    const Component& h = r.components[std::size_t(g.main)];
    if ((h.center.head<2>() - couch_at).norm() > 1.0f) continue;
    for (const SceneGraph& o : r.graphs)
      if (&o != &g && r.components[std::size_t(o.main)].area > h.area &&
          std::find(o.components.begin(), o.components.end(), g.main) != o.components.end()) {
        bool o_detected = false;
        for (std::size_t k = 0; k < r.graphs.size(); ++k)
          o_detected = o_detected || (&r.graphs[k] == &o && detected[k]);
        larger_silent_h = larger_silent_h || !o_detected;
      }
  }
  EXPECT_TRUE(larger_silent_h)
      << "no larger undetected H touches an H of the couch: the scene no longer tests the rule";
}

TEST(Detect, AFarTopsSpreadIsItsSurfacesNotItsSampling) {
  // Scene 44 of `simulate scenes --count 120 --seed 6000 --mesh-share 0 --distractors 0` (set F of
  // docs/DETECTION.md): a centre table 3.6 m from the sensor, its top seen at a grazing angle,
  // sparsely, and its rounded rim densely. Per point its heights spread 4.5 cm (the models' tops:
  // under 1 cm), Table 6.1 let no centre table in (0.69), and the table was missed.
  const SetScene s = setScene(6000, 44, true, "center_table");
  ASSERT_TRUE(s.at.allFinite()) << "the scene has no centre table";
  const Eigen::Vector2f table_at = s.at;
  ASSERT_GT((s.cloud.origin.head<2>() - table_at).norm(), 3.0f) << "the table is no longer far";
  const DetectionResult r = detectFurniture(s.cloud, shippedModels());
  const Component* top = nullptr;
  for (const Component& k : r.components)
    if (k.type == ComponentType::Horizontal && (k.center.head<2>() - table_at).norm() < 0.4f &&
        (!top || k.area > top->area))
      top = &k;
  ASSERT_NE(top, nullptr) << "no H on the table";
  EXPECT_LT(top->height_std, 0.035f) << "per point 0.045 m";
  EXPECT_TRUE(detectedNear(r, "center_table", table_at, 0.5f)) << "the far centre table is not detected";
}

TEST(Detect, ALegThatDoesNotReachTheFloorRulesNothingOut) {
  // Scene 2 of `simulate scenes --count 120 --seed 5000` (set E): a sofa (a catalog mesh) whose
  // arm's front gives a 13 cm wide vertical sliver that the extraction takes for a leg, its foot
  // 9 cm above the floor. The sofa's models have no legs, and as a component of a type its
  // subgraphs lack the sliver ruled every one of them out (Table 6.2); the couch was missed. A leg
  // stands on the floor: one whose foot is higher than leg-foot (6 cm) now only counts as unmatched.
  const SetScene s = setScene(5000, 2, false, "couch");
  ASSERT_TRUE(s.at.allFinite()) << "the scene has no couch";
  const Eigen::Vector2f couch_at = s.at;
  DetectionParams thesis;
  thesis.leg_foot = 0;  // every leg rules a subgraph without legs out
  // The scene's extraction as it was when the rule was made: the closing that bridges sparse rows
  // (close-gap-max) changes this scene's vertical components, and the test's premise with them.
  ExtractionParams rows;
  rows.close_gap_max = 0;
  const DetectionResult before = detectFurniture(s.cloud, shippedModels(), thesis, rows);
  bool floating_leg = false;
  for (const Component& k : before.components)
    floating_leg |= k.type == ComponentType::Leg && (k.center.head<2>() - couch_at).norm() < 0.9f &&
                    k.box.center.z() - 0.5f * k.box.size.z() > 0.06f;
  ASSERT_TRUE(floating_leg) << "no leg above the floor at the couch";
  EXPECT_FALSE(detectedNear(before, "couch", couch_at, 0.6f))
      << "the couch is found without the rule: the test shows nothing";
  const DetectionResult r = detectFurniture(s.cloud, shippedModels(), {}, rows);
  EXPECT_TRUE(detectedNear(r, "couch", couch_at, 0.6f)) << "the couch is not detected";
  EXPECT_TRUE(detectedNear(detectFurniture(s.cloud, shippedModels()), "couch", couch_at, 0.6f))
      << "the couch is not detected with the defaults";
}

TEST(Detect, AFootboardThatHidesTheMattressIsPartOfTheBed) {
  // Scene 110 of `simulate scenes --count 120 --seed 5000` (set E): a 140x190 bed (a catalog mesh)
  // seen from its foot. The footboard rises above the mattress and hides its foot end, so the
  // mattress's H and the footboard's V are 30 cm apart and not adjacent: the scene graph was the
  // mattress and a leg, the bed models scored 0.64 at best, and the single-node round table model
  // took the mattress (0.759). The footboard hides the mattress's edge from near it: it joins the
  // graph as an occluder, matched by a node if one fits it and never counted against the models.
  const SetScene s = setScene(5000, 110, false, "bed");
  ASSERT_TRUE(s.at.allFinite()) << "the scene has no bed";
  const Eigen::Vector2f bed_at = s.at;
  DetectionParams without;
  without.occluder_reach = 0;
  // Main-fit as it was when the rule was made: at 1.2 the round table's 1.22 m top no longer fits
  // the mattress seen (1.57 m), and bed_bed takes it (0.639) even without the footboard.
  without.main_fit = 1.3f;
  const DetectionResult before = detectFurniture(s.cloud, shippedModels(), without);
  EXPECT_FALSE(detectedNear(before, "bed", bed_at, 0.6f))
      << "the bed is found without occluders: the test shows nothing";
  EXPECT_TRUE(detectedNear(before, "dining_table", bed_at, 0.6f)) << "the round table no longer takes the mattress";
  const DetectionResult r = detectFurniture(s.cloud, shippedModels());
  EXPECT_TRUE(detectedNear(r, "bed", bed_at, 0.6f)) << "the bed is not detected";
  EXPECT_FALSE(detectedNear(r, "dining_table", bed_at, 0.6f)) << "the mattress is still a dining table";
  // The mattress's graph holds the footboard as an occluder, a V plane.
  int g = -1;
  for (std::size_t k = 0; k < r.graphs.size(); ++k) {
    const Component& h = r.components[std::size_t(r.graphs[k].main)];
    if ((h.center.head<2>() - bed_at).norm() < 0.6f &&
        (g < 0 || h.area > r.components[std::size_t(r.graphs[std::size_t(g)].main)].area))
      g = int(k);
  }
  ASSERT_GE(g, 0) << "no H on the mattress";
  const SceneGraph& sg = r.graphs[std::size_t(g)];
  ASSERT_FALSE(sg.occluders.empty()) << "no occluder in the mattress's graph";
  EXPECT_EQ(r.components[std::size_t(sg.occluders[0])].type, ComponentType::Vertical);
  // The occluders need the image, not the whole-fit rule that also looks at the outline.
  DetectionParams no_whole_fit;
  no_whole_fit.whole_fit = 0;
  EXPECT_TRUE(detectedNear(detectFurniture(s.cloud, shippedModels(), no_whole_fit), "bed", bed_at, 0.6f))
      << "without the whole-fit rule the occluders are gone";
}

TEST(Detect, AnArmTopThatHidesTheSeatBringsTheArmAndTheBackIntoTheSeatsGraph) {
  // Scene 99 of `simulate scenes --count 120 --seed 5000` (set E): a couch seen from behind one
  // end. Its back and its near arm hide the back half of the seat, so the seat's H is 0.6 m from
  // the back's V and 0.3 m from the arm, adjacent to nothing: the couch models scored 0.2-0.4,
  // and the coffee table model (a top whose legs weigh 7 %) took the seat at 0.672. The arm's top
  // is an H smaller than the seat that rises above it and hides its edge: it joins the seat's
  // graph as an occluder, and the parts adjacent to it (the back and the arm's side) as its parts.
  const SetScene s = setScene(5000, 99, false, "couch");
  ASSERT_TRUE(s.at.allFinite()) << "the scene has no couch";
  DetectionParams without;
  without.occluder_parts = false;
  const DetectionResult before = detectFurniture(s.cloud, shippedModels(), without);
  EXPECT_FALSE(detectedNear(before, "couch", s.at, 0.6f))
      << "the couch is found without the rule: the test shows nothing";
  EXPECT_TRUE(detectedNear(before, "center_table", s.at, 0.6f)) << "the coffee table no longer takes the seat";
  const DetectionResult r = detectFurniture(s.cloud, shippedModels());
  EXPECT_TRUE(detectedNear(r, "couch", s.at, 0.6f)) << "the couch is not detected";
  EXPECT_FALSE(detectedNear(r, "center_table", s.at, 0.6f)) << "the seat is still a coffee table";
  // The seat's graph: nothing adjacent, an H occluder above it, and that H's parts.
  int g = -1;
  for (std::size_t k = 0; k < r.graphs.size(); ++k)
    if (!r.graphs[k].occluder_parts.empty() &&
        (r.components[std::size_t(r.graphs[k].main)].center.head<2>() - s.at).norm() < 0.6f)
      g = int(k);
  ASSERT_GE(g, 0) << "no graph near the couch has an occluder's parts";
  const SceneGraph& sg = r.graphs[std::size_t(g)];
  const Component& seat = r.components[std::size_t(sg.main)];
  EXPECT_TRUE(sg.components.empty());
  bool h_above = false;
  for (int o : sg.occluders) {
    const Component& k = r.components[std::size_t(o)];
    h_above = h_above || (k.type == ComponentType::Horizontal && k.height > seat.height + 0.05f && k.area < seat.area);
  }
  EXPECT_TRUE(h_above) << "no smaller H above the seat among its occluders";
  for (int q : sg.occluder_parts)
    EXPECT_EQ(std::count(sg.occluders.begin(), sg.occluders.end(), q), 0) << "a part is also an occluder: " << q;
}

TEST(Detect, TheOccludersPartsRiseAboveTheSeatOnlyWhereTheOccluderIsNoPiece) {
  // Scene 18 of `simulate scenes --count 40 --seed 3000` (set C): a couch seen from the end of an
  // arm. The seat's graph holds nothing adjacent; the arm's top hides its end, and the arm's side
  // (its top 0.32 m above the seat) joins as the arm top's part. The arm's top is no piece: its
  // part rises above the seat as the couch's back does, and rules out the coffee table (a top and
  // legs, nothing rising), which took the seat at 0.677.
  {
    const SetScene s = setScene(3000, 18, false, "couch");
    ASSERT_TRUE(s.at.allFinite()) << "the scene has no couch";
    const DetectionResult r = detectFurniture(s.cloud, shippedModels());
    EXPECT_TRUE(detectedNear(r, "couch", s.at, 0.6f)) << "the couch is not detected";
    EXPECT_FALSE(detectedNear(r, "center_table", s.at, 0.6f)) << "the seat is still a coffee table";
    bool own = false;
    for (const SceneGraph& g : r.graphs) own = own || (g.own_parts && !g.occluder_parts.empty());
    EXPECT_TRUE(own) << "no graph holds an occluder's parts as its own";
  }
  // Scene 104 of set E: a chest of drawers in front of a centre table. The chest's top is smaller
  // than the table's and rises above it, so it is an H occluder of the table's top, and the
  // chest's front its part; but the chest's top is a chest, and its front does not rule the table
  // out.
  {
    const SetScene s = setScene(5000, 104, false, "center_table");
    ASSERT_TRUE(s.at.allFinite()) << "the scene has no centre table";
    const DetectionResult r = detectFurniture(s.cloud, shippedModels());
    EXPECT_TRUE(detectedNear(r, "center_table", s.at, 0.4f)) << "the centre table behind the chest is lost";
    EXPECT_TRUE(detectedNear(r, "chest_of_drawers", s.at, 1.2f)) << "the chest in front of it is lost";
  }
}

TEST(Detect, ADesksSidePanelSeenThroughItsKneeSpaceIsNoChestsSide) {
  // Scene 7 of `simulate scenes --count 40 --seed 1000` (set A): a desk (a distractor, in no
  // model) seen from the front: its top and its two side panels, 0.9 m apart. The top (0.97 x
  // 0.63 m) fits the tallest chest's (1.06 x 0.49 m, main-fit 1.2 + 5 cm, by 8 mm), and the panels
  // took the chest's back and side (0.692). But the sensor sees the left panel's inner face,
  // through the knee space: it looks at the top's centre. A box's sides are seen from outside.
  const SetScene s = setScene(1000, 7, false, "distractor:desk");
  ASSERT_TRUE(s.at.allFinite()) << "the scene has no desk";
  DetectionParams without;
  without.inner_face = 0;
  EXPECT_TRUE(detectedNear(detectFurniture(s.cloud, shippedModels(), without), "chest_of_drawers", s.at, 0.6f))
      << "the desk is no chest without the rule: the test shows nothing";
  const DetectionResult r = detectFurniture(s.cloud, shippedModels());
  EXPECT_FALSE(detectedNear(r, "chest_of_drawers", s.at, 0.6f)) << "the desk is still a chest";
  int inner = -1;
  for (const SceneGraph& g : r.graphs)
    if (!g.inner_faces.empty() && (r.components[std::size_t(g.main)].center.head<2>() - s.at).norm() < 0.6f)
      inner = g.inner_faces.front();
  ASSERT_GE(inner, 0) << "the desk's top has no inner face in its graph";
  EXPECT_EQ(r.components[std::size_t(inner)].type, ComponentType::Vertical);
}

TEST(Detect, ACribsBarsArePostsThatNoCouchHas) {
  // Scenes 35 and 78 of `simulate scenes --count 120 --seed 5000` (set E): a crib (a distractor,
  // in no model). Its mattress, 0.27 m up, took the sofa's seat, and its side and end panels the
  // sofa's back and arm (0.656 and 0.619). Its bars, thin uprights standing on the mattress and
  // rising 0.5 m above it, are legs whose foot is off the floor, which rule nothing out as legs
  // (leg-foot). Standing on the plane and rising high, they are posts: a part no couch has.
  for (const std::uint64_t index : {35u, 78u}) {
    const SetScene s = setScene(5000, index, false, "distractor:crib");
    ASSERT_TRUE(s.at.allFinite()) << "scene " << index << " has no crib";
    DetectionParams without;
    without.post_rise = 0;
    EXPECT_TRUE(detectedNear(detectFurniture(s.cloud, shippedModels(), without), "couch", s.at, 0.6f))
        << "scene " << index << ": the crib is no couch without the rule: the test shows nothing";
    EXPECT_FALSE(detectedNear(detectFurniture(s.cloud, shippedModels()), "couch", s.at, 0.6f))
        << "scene " << index << ": the crib is still a couch";
  }
}

TEST(Detect, ABedsideTableIsNoChairWithAnOpenBackrest) {
  // The catalog chair2's backrest is open: two posts and a rail. The posts stand on the seat's
  // back edge and end 0.4 m above the floor, and uprights that do not reach the floor were no
  // components; the rail is no part adjacent to the seat. So the model was a seat and four legs
  // (and a rail no scene graph holds), and a bedside table's top and legs were that chair (scene
  // 69 of `simulate scenes --count 120 --seed 5000`, set E, 0.522; 13 false chairs on the six sets).
  // A post standing on a plane is now a leg (docs/EXTRACTION.md, post-foot): the model holds it,
  // and what does not show it scores less.
  const FurnitureGraph* chair2 = nullptr;
  for (const auto& m : shippedModels().models)
    if (m.name == "chair_chair2") chair2 = &m.graph;
  ASSERT_NE(chair2, nullptr);
  const Node* seat = chair2->node(chair2->mainNode());
  int posts = 0;
  for (const Node& n : chair2->nodes)
    if (n.type == ComponentType::Leg && n.box.center.z() - 0.5f * n.box.size.z() > seat->features.height - 0.15f &&
        n.box.center.z() + 0.5f * n.box.size.z() > seat->features.height + 0.2f)
      ++posts;
  EXPECT_EQ(posts, 2) << "the model has no backrest posts";
  const SetScene s = setScene(5000, 69, false, "distractor:bedsideTable");
  ASSERT_TRUE(s.at.allFinite()) << "the scene has no bedside table";
  EXPECT_FALSE(detectedNear(detectFurniture(s.cloud, shippedModels()), "chair", s.at, 0.5f))
      << "the bedside table is a chair";
  // The chair2 pieces are still found: scene 0 of set A.
  const SetScene a = setScene(1000, 0, false, "chair");
  ASSERT_TRUE(a.at.allFinite());
  EXPECT_TRUE(detectedNear(detectFurniture(a.cloud, shippedModels()), "chair", a.at, 0.5f)) << "the chair2 is missed";
}

TEST(Detect, APartRisingAboveTheSeatRulesOutAModelWithNothingThatRises) {
  // Scene 77 of `simulate scenes --count 120 --seed 6000 --mesh-share 0 --distractors 0` (set F):
  // a chair seen from behind and aside, its backrest edge-on, a 9 cm wide upright from under the
  // seat to 0.47 m above it (a "leg" whose foot is off the floor, so it ruled nothing out). The
  // chair models have a backrest plane, no such leg, and scored 0.40-0.65; the coffee table took
  // the seat and two legs at 0.757. A scene part that rises above the main plane where nothing of
  // the subgraph rises is a part the subgraph lacks, like a part of a type it has no node of.
  // The seat is seen whole, so whole-fit rules the 1.2 m coffee table out too:
  // it is off here, to show this rule alone.
  const SetScene s = setScene(6000, 77, true, "chair");
  ASSERT_TRUE(s.at.allFinite()) << "the scene has no chair";
  DetectionParams with;
  with.whole_fit = 0;
  DetectionParams without = with;
  without.rise_rules_out = false;
  const DetectionResult before = detectFurniture(s.cloud, shippedModels(), without);
  EXPECT_TRUE(detectedNear(before, "center_table", s.at, 0.5f)) << "the seat is no centre table without the rule";
  EXPECT_FALSE(detectedNear(before, "chair", s.at, 0.5f))
      << "the chair is found without the rule: the test shows nothing";
  const DetectionResult r = detectFurniture(s.cloud, shippedModels(), with);
  EXPECT_FALSE(detectedNear(r, "center_table", s.at, 0.5f)) << "the chair is still a centre table";
  EXPECT_TRUE(detectedNear(r, "chair", s.at, 0.5f)) << "the chair is not found";
  const DetectionResult by_default = detectFurniture(s.cloud, shippedModels());
  EXPECT_FALSE(detectedNear(by_default, "center_table", s.at, 0.5f)) << "the chair is a centre table by default";
  EXPECT_TRUE(detectedNear(by_default, "chair", s.at, 0.5f)) << "the chair is not found by default";
  // The rejection says why.
  bool said = false;
  const auto& lib = shippedModels();
  for (const auto& per_graph : r.comparisons)
    for (const ModelComparison& m : per_graph)
      if (lib.models[std::size_t(m.model)].name == "center_table_coffeeTable" &&
          m.rejection.find("rises above the main plane") != std::string::npos)
        said = true;
  EXPECT_TRUE(said) << "no comparison says the coffee table has nothing that rises";
}

TEST(Detect, AHeadboardsUpperStripIsAVerticalPlane) {
  // Scene 33 of `simulate scenes --count 40 --seed 1000` (set A): a 140x190 bed (a catalog mesh)
  // seen from its side, 88 % of its mattress in view. The headboard's upper 18 cm above the
  // mattress fall in one band of the height histogram and gave an "H" (1.53 x 0.12 m, its heights
  // spread 4 cm) adjacent to the mattress; no bed model has a second H, and "no match for
  // horizontal plane" ruled every bed out. Its flattest direction is 81-85 deg from vertical: a
  // region steeper than steep-plane (75 deg) is a vertical plane (docs/EXTRACTION.md).
  const SetScene s = setScene(1000, 33, false, "bed");
  ASSERT_TRUE(s.at.allFinite()) << "the scene has no bed";
  ExtractionParams flat;
  flat.steep_plane = 0;
  const DetectionResult before = detectFurniture(s.cloud, shippedModels(), {}, flat);
  EXPECT_FALSE(detectedNear(before, "bed", s.at, 0.6f)) << "the bed is found without the rule: the test shows nothing";
  const DetectionResult r = detectFurniture(s.cloud, shippedModels());
  EXPECT_TRUE(detectedNear(r, "bed", s.at, 0.6f)) << "the bed is not found";
  // No H above the mattress near the bed; a V there instead.
  int steep_h = 0, strips = 0;
  for (const Component& c : r.components)
    if ((c.center.head<2>() - s.at).norm() < 1.2f && c.height > 0.55f && c.height < 0.7f)
      (c.type == ComponentType::Horizontal ? steep_h : strips) += 1;
  EXPECT_EQ(steep_h, 0) << "the headboard's strip is still an H";
  EXPECT_GE(strips, 1) << "the headboard's strip is gone";
}

TEST(Detect, ACouchsArmTopAHandBeyondTheSeatJoinsItsGraph) {
  // Scene 39 of `simulate scenes --count 40 --seed 3000` (set C): a couch seen from the front.
  // Its arm's top (an H at 0.59 m) is 10-12 cm from the seat's points: the seat's rim and the arm's
  // inner face fall outside both. Within 5 cm the seat's graph was the seat, the back and the
  // front, the 90x190 bed took it (0.801: a mattress, a headboard, a side) and the couch models,
  // whose weight is spread over arms and tops, scored 0.66 at best. Within `scene-adjacency`
  // (0.15 m) the arm top joins the graph: no bed has a second H, and the couch is found.
  const SetScene s = setScene(3000, 39, false, "couch");
  ASSERT_TRUE(s.at.allFinite()) << "the scene has no couch";
  DetectionParams near;
  near.adjacency_distance = 0.05f;
  const DetectionResult before = detectFurniture(s.cloud, shippedModels(), near);
  EXPECT_TRUE(detectedNear(before, "bed", s.at, 0.6f)) << "the couch is no bed within 5 cm: the test shows nothing";
  EXPECT_FALSE(detectedNear(before, "couch", s.at, 0.6f));
  const DetectionResult r = detectFurniture(s.cloud, shippedModels());
  EXPECT_TRUE(detectedNear(r, "couch", s.at, 0.6f)) << "the couch is not found";
  EXPECT_FALSE(detectedNear(r, "bed", s.at, 0.6f)) << "the couch is still a bed";
  // The detection's graph holds a second H, the arm top.
  for (const Detection& d : r.detections)
    if (d.cls == "couch") {
      const SceneGraph& g = r.graphs[std::size_t(d.graph)];
      EXPECT_TRUE(std::any_of(g.components.begin(), g.components.end(), [&](int c) {
        return r.components[std::size_t(c)].type == ComponentType::Horizontal &&
               r.components[std::size_t(c)].height > r.components[std::size_t(g.main)].height + 0.1f;
      })) << "no arm top in the couch's graph";
    }
}

TEST(Detect, AFarWallIsNoChest) {
  // Scene 85 of `simulate scenes --count 120 --seed 5000` (set E): the wall behind a couch is 4.9 m
  // from the sensor, and its points at a chest's height scatter over several cells in depth: thin
  // H strips along it (1.7-2.1 x 0.17-0.19 m). When the closing that bridges far sparse rows
  // (close-gap-max) also closed the wall grid's tall cells, the dresser model took two of the
  // strips and a V beside them (0.594). Tall cells are left out of that closing, and nothing is
  // detected at the wall.
  const SetScene s = setScene(5000, 85, false, "dining_table");
  ASSERT_TRUE(s.at.allFinite()) << "the scene has no dining table";
  const float wall_y = 2.635f;  // the room is 5.27 m deep
  const DetectionResult r = detectFurniture(s.cloud, shippedModels());
  bool wall_h = false;
  for (const Component& c : r.components) wall_h |= c.type == ComponentType::Horizontal && c.center.y() > wall_y - 0.1f;
  EXPECT_TRUE(wall_h) << "no H strip along the wall: the test shows nothing";
  for (const Detection& d : r.detections)
    EXPECT_LT(d.box.center.y(), wall_y - 0.5f) << d.cls << " at the far wall (" << d.score << ")";
  EXPECT_TRUE(detectedNear(r, "dining_table", s.at, 0.6f)) << "the dining table is not detected";
}

TEST(Detect, AChairsSeatBuriedUnderACouchsBackIsFoundInItsTile) {
  // Scene 8 of `simulate scenes --count 40 --seed 1000` (set A): a chair 3.6 m away whose seat
  // returns 350 points, at the height where a couch's back, nearer, adds 1,900 points to every
  // bin of the histogram. Neither the room's histogram nor its residual (round 2) shows the seat;
  // the residual of the seat's own floor tile does (round 3, local-tile).
  const SetScene s = setScene(1000, 8, false, "chair");
  ASSERT_TRUE(s.at.allFinite()) << "the scene has no chair";
  ExtractionParams rooms;
  rooms.local_tile = 0;
  const DetectionResult before = detectFurniture(s.cloud, shippedModels(), {}, rooms);
  EXPECT_FALSE(detectedNear(before, "chair", s.at, 0.5f)) << "rounds 1 and 2 find the chair: the test shows nothing";
  const DetectionResult r = detectFurniture(s.cloud, shippedModels());
  EXPECT_TRUE(detectedNear(r, "chair", s.at, 0.5f)) << "the chair is not found";
  const ExtractionResult x = extractComponents(s.cloud);
  bool seat = false;
  for (const Component& c : x.components)
    seat |= c.type == ComponentType::Horizontal && (c.center.head<2>() - s.at).norm() < 0.4f &&
            std::abs(c.height - 0.45f) < 0.03f;
  EXPECT_TRUE(seat) << "no H at the seat";
  EXPECT_TRUE(
      std::any_of(x.peaks.begin(), x.peaks.end(), [](const HistogramPeak& pk) { return pk.round == 3 && pk.kept; }));
  // A round-3 band is examined in its tile's window (3 local_tile wide), not across the room.
  const float window = 3.0f * ExtractionParams{}.local_tile + ExtractionParams{}.cell_size;
  std::size_t kept = 0;
  for (const HistogramPeak& pk : x.peaks) {
    if (!pk.kept) continue;
    const std::vector<int>& pts = x.peak_point_indices.at(kept++);
    if (pk.round != 3) continue;
    Eigen::AlignedBox2f box;
    for (int i : pts) box.extend(s.cloud.points[std::size_t(i)].head<2>());
    EXPECT_LE(box.sizes().maxCoeff(), window) << "round 3's band at " << pk.z_max << " m spans the room";
  }
}

TEST(Detect, APartlySeenMattressIsMeasuredAlongItsEdges) {
  // Scene 95 of `simulate scenes --count 120 --seed 5000` (set E): a bed 1.63 x 2.11 m whose
  // mattress is seen in part, cut askew by the frame's edge. Its box along the principal axis of
  // the part seen was 2.23 x 1.81 m, larger than every bed model's mattress by more than
  // main-fit allows, and the bed was missed. Along the mattress's own edges it fits.
  const SetScene s = setScene(5000, 95, false, "bed");
  ASSERT_TRUE(s.at.allFinite()) << "the scene has no bed";
  const DetectionResult r = detectFurniture(s.cloud, shippedModels());
  EXPECT_TRUE(detectedNear(r, "bed", s.at, 0.6f)) << "the bed is not found";
  for (const Component& c : r.components)
    if (c.type == ComponentType::Horizontal && (c.center.head<2>() - s.at).norm() < 0.5f) {
      EXPECT_LE(std::max(c.box.size.x(), c.box.size.y()), 2.11f + 0.05f) << "the mattress's box is longer than the bed";
      EXPECT_LE(std::min(c.box.size.x(), c.box.size.y()), 1.63f + 0.05f) << "the mattress's box is wider than the bed";
    }
}

TEST(Detect, ACouchsSmallArmTopStillRulesTheBedsOut) {
  // Scene 14 of `simulate scenes --count 40 --seed 1000` (set A): a couch whose arm top (an H of
  // 0.012 m^2, 0.2 m above the seat) is 1.3 % of its graph's area, under no-match-share (2 %, for
  // the slivers of noise that V and leg components can be), so the bed models, which have no
  // second H, were not ruled out and the 90x190 bed took the seat (0.780). An H passed
  // min-plane-area and min-plane-width, and is no such sliver: it rules out at 1 %.
  const SetScene s = setScene(1000, 14, false, "couch");
  ASSERT_TRUE(s.at.allFinite()) << "the scene has no couch";
  DetectionParams as_legs;
  as_legs.no_match_share_h = as_legs.no_match_share;
  // The scene's extraction as it was when the rule was made: with the closing that bridges sparse
  // rows (close-gap-max) no bed takes this couch even at 2 %, and the test would show nothing.
  ExtractionParams rows;
  rows.close_gap_max = 0;
  const DetectionResult before = detectFurniture(s.cloud, shippedModels(), as_legs, rows);
  EXPECT_TRUE(detectedNear(before, "bed", s.at, 0.6f)) << "the couch is no bed at 2 %: the test shows nothing";
  EXPECT_TRUE(detectedNear(detectFurniture(s.cloud, shippedModels()), "couch", s.at, 0.6f))
      << "the couch is not found with the defaults";
  const DetectionResult r = detectFurniture(s.cloud, shippedModels(), {}, rows);
  EXPECT_TRUE(detectedNear(r, "couch", s.at, 0.6f)) << "the couch is not found";
  EXPECT_FALSE(detectedNear(r, "bed", s.at, 0.6f)) << "the couch is still a bed";
}

TEST(Detect, AChestsCornerIsTwoPlanesNotOne) {
  // Scene 30 of `simulate scenes --count 40 --seed 1000` (set A): a chest of drawers seen at its
  // corner, its end face-on and its front at a grazing angle. The front fills few cells of the
  // floor image beyond the end's band, and with "one line explains 85 % of the cells" the corner
  // was one V plane, L-shaped (0.53 x 0.36 m), like no node of a chest (0.28-0.55 similar); the
  // chest scored 0.49 and was missed. With 90 % it is the end and the front.
  const SetScene s = setScene(1000, 30, false, "chest_of_drawers");
  ASSERT_TRUE(s.at.allFinite()) << "the scene has no chest of drawers";
  const Eigen::Vector2f chest_at = s.at;
  const DetectionResult r = detectFurniture(s.cloud, shippedModels());
  int planes = 0;
  for (const Component& k : r.components) {
    if (k.type != ComponentType::Vertical || (k.center.head<2>() - chest_at).norm() > 0.7f) continue;
    ++planes;
    EXPECT_LT(std::min(k.box.size.x(), k.box.size.y()), 0.15f) << "an L-shaped V plane at the chest";
  }
  EXPECT_GE(planes, 2) << "the chest's end and front";
  EXPECT_TRUE(detectedNear(r, "chest_of_drawers", chest_at, 0.6f)) << "the chest is not detected";
}

TEST(ModelLibrary, BrokenFilesAreListedAndTheRestLoads) {
  test::TempDir dir;
  const std::string good = std::string(FG_SOURCE_DIR) + "/models/chair.fgm.json";
  fs::copy_file(good, dir.path() / "chair.fgm.json");
  std::ofstream(dir.path() / "broken.fgm.json") << "{ not json";
  std::ofstream(dir.path() / "notes.txt") << "not a model";
  const ModelLibrary lib = loadModelLibrary(dir.path().string());
  ASSERT_EQ(lib.models.size(), 1u);
  EXPECT_EQ(lib.models[0].cls, "chair");
  ASSERT_EQ(lib.problems.size(), 1u);
  EXPECT_NE(lib.problems[0].message.find("broken.fgm.json"), std::string::npos) << lib.problems[0].message;
  fs::remove(dir.path() / "chair.fgm.json");
  EXPECT_THROW(loadModelLibrary(dir.path().string()), InputError);  // nothing loads
  EXPECT_THROW(loadModelLibrary((dir.path() / "nowhere").string()), InputError);
  EXPECT_THROW(loadModelLibrary(good), InputError);  // a file, not a folder
}

// ---- Judging detections against ground truth.

TEST(Evaluate, TruePositivesFalsePositivesMissesAndIgnored) {
  SceneTruth truth;
  auto object = [](std::uint32_t id, const char* kind, const char* cls, Eigen::Vector2f c, bool expected) {
    TruthObject o;
    o.id = id, o.kind = kind, o.cls = cls, o.instance = std::string(cls) + "_" + std::to_string(id);
    o.box.center = Eigen::Vector3f(c.x(), c.y(), 0.4f);
    o.box.size = Eigen::Vector3f(1.0f, 0.6f, 0.8f);
    o.box.yaw = 0.5f;
    o.expected = expected;
    return o;
  };
  truth.objects = {object(100, "furniture", "dining_table", {0, 0}, true),
                   object(101, "furniture", "chair", {3, 0}, true), object(102, "furniture", "chair", {-3, 0}, false),
                   object(103, "distractor", "distractor:desk", {0, 3}, false),
                   object(104, "furniture", "bed", {0, -3}, true)};
  auto det = [](const char* cls, Eigen::Vector2f c, float score) {
    Detection d;
    d.cls = cls, d.score = score;
    d.box.center = Eigen::Vector3f(c.x(), c.y(), 0.4f);
    return d;
  };
  const std::vector<Detection> dets = {det("dining_table", {0.1f, 0.05f}, 0.9f),  // TP
                                       det("dining_table", {-0.1f, 0.0f}, 0.6f),  // duplicate: FP
                                       det("couch", {3.0f, 0.1f}, 0.7f),          // wrong class on the chair: FP
                                       det("chair", {-3.0f, 0.0f}, 0.8f),         // barely visible chair: ignored
                                       det("chest_of_drawers", {0, 3}, 0.7f),     // on the distractor: FP
                                       det("chair", {5, 5}, 0.7f)};               // on nothing: FP
  const std::vector<std::string> classes = {"dining_table", "chair", "bed", "couch", "chest_of_drawers"};
  const SceneJudgement j = judgeDetections(dets, truth, classes, EvaluationParams{});
  ASSERT_EQ(j.detections.size(), dets.size());
  EXPECT_EQ(j.detections[0].verdict, Verdict::TruePositive);
  EXPECT_EQ(j.detections[1].verdict, Verdict::FalsePositive);
  EXPECT_EQ(j.detections[2].verdict, Verdict::FalsePositive);
  EXPECT_EQ(j.detections[2].truth_class, "chair");
  EXPECT_EQ(j.detections[3].verdict, Verdict::Ignored);
  EXPECT_EQ(j.detections[4].verdict, Verdict::FalsePositive);
  EXPECT_EQ(j.detections[5].verdict, Verdict::FalsePositive);
  EXPECT_EQ(j.detections[5].truth_class, "background");
  // Missed: the chair at (3, 0) (only a couch hit it) and the bed.
  ASSERT_EQ(j.missed.size(), 2u);
  EXPECT_EQ(truth.objects[std::size_t(j.missed[0])].id, 101u);
  EXPECT_EQ(truth.objects[std::size_t(j.missed[1])].id, 104u);
  EvaluationTally t;
  t.add(j, dets, truth);
  EXPECT_EQ(t.overall.tp, 1u);
  EXPECT_EQ(t.overall.fp, 4u);
  EXPECT_EQ(t.overall.fn, 2u);
  EXPECT_EQ(t.per_class["dining_table"].tp, 1u);
  EXPECT_EQ(t.per_class["dining_table"].fp, 1u);
  EXPECT_NEAR(t.per_class["dining_table"].f1(), 2 * 0.5 * 1.0 / 1.5, 1e-9);
  EXPECT_EQ(t.confusion["distractor"]["chest_of_drawers"], 1u);
  EXPECT_EQ(t.confusion["chair"]["couch"], 1u);
  EXPECT_EQ(t.confusion["bed"]["missed"], 1u);
}

TEST(Evaluate, AMissIsExplainedByTheFurthestStageItsPlaneReached) {
  // A chair (class "chair") at the origin; the library: a chair model and a table model.
  ModelLibrary lib;
  for (const char* cls : {"chair", "center_table"}) {
    FurnitureModelFile m;
    m.name = std::string(cls) + "_model";
    m.cls = cls;
    lib.models.push_back(m);
  }
  TruthObject chair;
  chair.cls = "chair";
  chair.box.size = Eigen::Vector3f(0.5f, 0.5f, 0.9f);
  DetectionResult r;
  const EvaluationParams ep;
  const DetectionParams dp;
  EXPECT_EQ(whyMissed(r, lib, chair, ep, dp).kind, "no_plane");
  Component seat;
  seat.center = Eigen::Vector3f(0.05f, 0, 0.45f);
  r.components = {seat};
  SceneGraph g;
  g.main = 0;
  r.graphs = {g};
  ModelComparison c, t;
  c.model = 0, t.model = 1;
  c.main.s = 0.6f;
  r.comparisons = {{c, t}};
  MissReason why = whyMissed(r, lib, chair, ep, dp);
  EXPECT_EQ(why.kind, "not_candidate");
  EXPECT_NE(why.text.find("0.60 (chair_model)"), std::string::npos) << why.text;
  // A candidate whose every subgraph is ruled out.
  c.main.s = 0.8f, c.candidate = true, c.rejection = "no match for leg (component 3)";
  r.comparisons = {{c, t}};
  why = whyMissed(r, lib, chair, ep, dp);
  EXPECT_EQ(why.kind, "ruled_out");
  EXPECT_NE(why.text.find("no match for leg"), std::string::npos) << why.text;
  // Kept, but below the threshold; then above it, and the table better: taken.
  c.best = 0, c.score = c.decision = 0.4f;
  r.comparisons = {{c, t}};
  EXPECT_EQ(whyMissed(r, lib, chair, ep, dp).kind, "below_threshold");
  c.score = c.decision = 0.6f;
  t.best = 0, t.score = t.decision = 0.7f;
  r.comparisons = {{c, t}};
  why = whyMissed(r, lib, chair, ep, dp);
  EXPECT_EQ(why.kind, "taken");
  EXPECT_NE(why.text.find("center_table_model (0.700)"), std::string::npos) << why.text;
  // The chair best, but its H secondary to a larger one's: secondary. A plane beyond the piece's
  // box (and its margin) says nothing about it.
  t.score = t.decision = 0.55f;
  r.graphs[0].secondary_to = 4;
  r.comparisons = {{c, t}};
  EXPECT_EQ(whyMissed(r, lib, chair, ep, dp).kind, "secondary");
  r.components[0].center.x() = 0.5f;
  EXPECT_EQ(whyMissed(r, lib, chair, ep, dp).kind, "no_plane");
}

TEST(Evaluate, ReadsTheSimulatorsGroundTruth) {
  test::TempDir dir;
  const sim::SimulatedScene s =
      sim::simulateScene(sim::ScenesParams{}, sim::SensorParams{}, 5, std::string(FG_SOURCE_DIR) + "/resources/meshes");
  const std::string path = (dir.path() / "scene_000.json").string();
  std::ofstream(path) << sim::sceneGroundTruthJson(s, "scene_000.pcd", 5);
  SceneTruth t = readSceneTruth(path);
  EXPECT_EQ(t.file, "scene_000.pcd");
  EXPECT_DOUBLE_EQ(t.fx, sim::SensorParams{}.fx);  // written as sensor.intrinsics
  EXPECT_DOUBLE_EQ(t.cy, sim::SensorParams{}.cy);
  std::size_t furniture = 0;
  for (const auto& o : s.room.objects) furniture += o.kind == "furniture";
  std::size_t read = 0;
  for (const auto& o : t.objects) read += o.kind == "furniture";
  EXPECT_EQ(read, furniture);
  Cloud c = s.view.cloud;
  applyViewpoint(c);
  markExpected(t, c, EvaluationParams{});
  for (const auto& o : t.objects) {
    if (o.kind != "furniture") {
      EXPECT_FALSE(o.expected);
    }
    if (o.has_main_part && o.expected) {
      EXPECT_GE(o.main_pixels, EvaluationParams{}.min_main_pixels);
    }
  }
  std::ofstream(dir.path() / "focal.json")
      << R"({"format": "furnigraph-sim-scene", "file": "a.pcd", "objects": [], "sensor": {"intrinsics": {"fx": 0, "fy": 525, "cx": 1, "cy": 1}}})";
  EXPECT_THROW(readSceneTruth((dir.path() / "focal.json").string()), InputError);
  std::ofstream(dir.path() / "bad.json") << R"({"format": "furnigraph-sim-scene", "objects": 3})";
  EXPECT_THROW(readSceneTruth((dir.path() / "bad.json").string()), InputError);
  EXPECT_THROW(readSceneTruth((dir.path() / "none.json").string()), InputError);
}

// The share of a top the sensor sees is the sum of its returns' footprints over the top's area:
// a 1.0 x 0.6 m top filling part of a 640x480 image, seen 45 deg down from 1.7 m, whole and
// with the half at x > 0 hidden.
TEST(Evaluate, TheShareOfATopSeenIsItsReturnsFootprintsOverItsArea) {
  SceneTruth t;
  TruthObject o;
  o.id = 100;
  o.kind = "furniture";
  o.cls = "dining_table";
  o.pixels = 1000000;
  o.has_main_part = true;
  o.main_part = Eigen::AlignedBox3f(Eigen::Vector3f(-0.5f, -0.3f, 0.72f), Eigen::Vector3f(0.5f, 0.3f, 0.75f));
  t.objects.push_back(o);
  Cloud c;
  c.width = 640;
  c.height = 480;
  c.origin = Eigen::Vector3f(0, -1.2f, 1.95f);
  const float k = std::sqrt(0.5f);
  Eigen::Matrix3f cam_to_world;  // columns: the image's x (right), y (down), the optical axis
  cam_to_world.col(0) = Eigen::Vector3f(1, 0, 0);
  cam_to_world.col(1) = Eigen::Vector3f(0, -k, -k);
  cam_to_world.col(2) = Eigen::Vector3f(0, k, -k);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const Eigen::Vector3f d =
          cam_to_world * Eigen::Vector3f(float((u - t.cx) / t.fx), float((v - t.cy) / t.fy), 1.0f);
      const Eigen::Vector3f q = c.origin + d * ((0.75f - c.origin.z()) / d.z());
      const bool on = std::abs(q.x()) <= 0.5f && std::abs(q.y()) <= 0.3f;
      c.points.push_back(on ? q : Eigen::Vector3f::Constant(nan));
      c.label.push_back(on ? 100u : 0u);
    }
  markExpected(t, c, EvaluationParams{});
  EXPECT_GT(t.objects[0].main_pixels, 10000u);
  EXPECT_NEAR(t.objects[0].main_area, 0.94f * 0.54f, 0.01f);  // the top 3 cm inside its edges
  EXPECT_NEAR(t.objects[0].main_share, 1.0f, 0.02f);
  EXPECT_TRUE(t.objects[0].expected);
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c.label[i] == 100u && c.points[i].x() > 0) c.points[i].setConstant(nan), c.label[i] = 0;
  EvaluationParams half;
  half.min_main_share = 0.6f;
  markExpected(t, c, half);
  EXPECT_NEAR(t.objects[0].main_share, 0.5f, 0.02f);
  EXPECT_FALSE(t.objects[0].expected) << "half a top is under min_main_share 0.6";
  half.min_main_share = 0.4f;
  markExpected(t, c, half);
  EXPECT_TRUE(t.objects[0].expected);
  // Unorganized, the footprints are unknown: the share says nothing (1) and the rule is silent.
  Cloud flat = c;
  flat.width = std::uint32_t(c.size());
  flat.height = 1;
  half.min_main_share = 0.9f;
  markExpected(t, flat, half);
  EXPECT_FLOAT_EQ(t.objects[0].main_share, 1.0f);
  EXPECT_TRUE(t.objects[0].expected);
}

// A catalog mesh has no parts, but its ground truth names its main surface seen from above
// (sim::loadCatalogFurniture): a mesh piece whose top the sensor does not see is not expected,
// however many returns its sides give, as a parametric piece's.
TEST(Evaluate, AMeshPieceIsExpectedOnlyWhenItsMainSurfaceIsSeen) {
  test::TempDir dir;
  const std::string meshes = std::string(FG_SOURCE_DIR) + "/resources/meshes";
  for (std::uint64_t seed = 1; seed < 40; ++seed) {
    const sim::SimulatedScene s = sim::simulateScene(sim::ScenesParams{}, sim::SensorParams{}, seed, meshes);
    const std::string path = (dir.path() / "scene.json").string();
    std::ofstream(path) << sim::sceneGroundTruthJson(s, "scene.pcd", seed);
    SceneTruth t = readSceneTruth(path);
    Cloud c = s.view.cloud;
    applyViewpoint(c);
    markExpected(t, c, EvaluationParams{});
    for (const TruthObject& o : t.objects) {
      if (o.kind != "furniture" || o.instance.find("_mesh") == std::string::npos || !o.expected) continue;
      ASSERT_TRUE(o.has_main_part) << o.instance;
      EXPECT_GE(o.main_pixels, EvaluationParams{}.min_main_pixels) << o.instance;
      EXPECT_NEAR(o.main_part.max().z(), o.main_height, 1e-5f) << o.instance;
      // Its top hidden (its returns above the main surface's lower edge gone), the rest seen.
      Cloud hidden = c;
      std::size_t left = 0;
      for (std::size_t i = 0; i < hidden.size(); ++i) {
        if (hidden.label[i] != o.id || !hidden.points[i].allFinite()) continue;
        if (hidden.points[i].z() > o.main_height - 0.04f)
          hidden.points[i].setConstant(std::numeric_limits<float>::quiet_NaN());
        else
          ++left;
      }
      if (left < EvaluationParams{}.min_pixels) continue;  // too little of it below its top: try the next
      SceneTruth u = readSceneTruth(path);
      markExpected(u, hidden, EvaluationParams{});
      for (const TruthObject& h : u.objects)
        if (h.id == o.id) {
          EXPECT_EQ(h.main_pixels, 0u) << h.instance;
          EXPECT_FALSE(h.expected) << h.instance << " shows no top";
        }
      return;
    }
  }
  FAIL() << "no scene of seeds 1-39 has a catalog piece seen well enough";
}

TEST(Evaluate, APoseErrorMatchesSidesLongestToLongestAndTheAxisModulo180) {
  OrientedBox truth;
  truth.center = Eigen::Vector3f(1, 2, 0.4f);
  truth.size = Eigen::Vector3f(2.0f, 0.9f, 0.5f);  // width 2 m, depth 0.9 m
  truth.yaw = 0.3f;
  // The same box with its sides given the other way round and turned a quarter: no error.
  OrientedBox d = truth;
  d.size = Eigen::Vector3f(0.9f, 2.0f, 0.5f);
  d.yaw = 0.3f + float(M_PI / 2);
  PoseError e = poseError(d, truth);
  EXPECT_NEAR(e.center, 0.0f, 1e-6f);
  EXPECT_NEAR(e.side_long, 0.0f, 1e-6f);
  EXPECT_NEAR(e.side_short, 0.0f, 1e-6f);
  EXPECT_NEAR(e.axis_deg, 0.0f, 1e-3f);
  // Turned half a turn (the front the other way): the axis is the same.
  d = truth;
  d.yaw += float(M_PI);
  EXPECT_NEAR(poseError(d, truth).axis_deg, 0.0f, 1e-3f);
  // 0.3 m off, 10 cm too long, 5 cm too shallow, 20 cm too high, turned 30 degrees.
  d = truth;
  d.center += Eigen::Vector3f(0.3f, 0.0f, 0.5f);
  d.size = Eigen::Vector3f(2.1f, 0.85f, 0.7f);
  d.yaw -= float(M_PI / 6);
  e = poseError(d, truth);
  EXPECT_NEAR(e.center, 0.3f, 1e-5f);
  EXPECT_NEAR(e.side_long, 0.1f, 1e-5f);
  EXPECT_NEAR(e.side_short, 0.05f, 1e-5f);
  EXPECT_NEAR(e.height, 0.2f, 1e-5f);
  EXPECT_NEAR(e.axis_deg, 30.0f, 1e-3f);
  // A square piece has no axis to get wrong.
  truth.size = Eigen::Vector3f(1.0f, 0.98f, 0.7f);
  EXPECT_EQ(poseError(d, truth).axis_deg, 0.0f);
}

TEST(Evaluate, ASceneIsValidationWhenAnyPieceOrDistractorIsAValidationDesign) {
  SceneTruth t;
  TruthObject o;
  o.kind = "furniture";
  o.split = "tune";
  t.objects.push_back(o);
  EXPECT_EQ(t.split(), "tune");
  o.kind = "clutter";
  o.split = "validation";  // clutter belongs to no design
  t.objects.push_back(o);
  EXPECT_EQ(t.split(), "tune");
  o.kind = "distractor";
  t.objects.push_back(o);
  EXPECT_EQ(t.split(), "validation");
  EXPECT_EQ(SceneTruth{}.split(), "tune");
}

TEST(Evaluate, ReadsAHandAnnotationOfARealCloud) {
  const test::TempDir dir;
  const std::string path = dir.file("scene_x.json");
  test::writeBytes(path, R"({"format": "furnigraph-annotation", "version": 1, "split": "real", "file": "../x.pcd",
    "objects": [
      {"id": 100, "kind": "furniture", "class": "chair", "instance": "office chair",
       "center": [1.0, 2.0, 0.45], "size": [0.6, 0.5, 0.9], "yaw": 1.5708, "expected": true},
      {"id": 101, "kind": "furniture", "class": "chest_of_drawers", "instance": "pedestal",
       "center": [-1.0, 2.0, 0.35], "size": [0.4, 0.6, 0.7], "yaw": 0.0, "expected": false},
      {"id": 102, "kind": "distractor", "class": "distractor:desk", "instance": "desk",
       "center": [0.0, 3.0, 0.37], "size": [1.2, 0.8, 0.74], "yaw": 0.0}]})");
  SceneTruth t = readSceneTruth(path);
  EXPECT_EQ(t.file, "../x.pcd");
  EXPECT_EQ(t.split(), "real");
  ASSERT_EQ(t.objects.size(), 3u);
  // The pose is the box's: the chair's local front (-y) faces (sin yaw, -cos yaw) = +x.
  const Eigen::Vector3f front = t.objects[0].pose.linear() * Eigen::Vector3f(0, -1, 0);
  EXPECT_NEAR(front.x(), 1.0f, 1e-4f);
  EXPECT_NEAR(t.objects[0].pose.translation().y(), 2.0f, 1e-6f);
  // markExpected keeps what the annotator said, on a cloud with no labels.
  markExpected(t, Cloud{}, EvaluationParams{});
  EXPECT_TRUE(t.objects[0].expected);
  EXPECT_FALSE(t.objects[1].expected);
  EXPECT_FALSE(t.objects[2].expected);  // a distractor is never expected
  // A chair detection on the chair is a true positive, one on the pedestal is ignored, a chest
  // of drawers on the desk is false; nothing is missed.
  std::vector<Detection> dets(3);
  dets[0].cls = "chair", dets[0].score = 0.9f, dets[0].box.center = Eigen::Vector3f(1.05f, 2.0f, 0.4f);
  dets[1].cls = "chest_of_drawers", dets[1].score = 0.8f, dets[1].box.center = Eigen::Vector3f(-1.0f, 2.1f, 0.3f);
  dets[2].cls = "chest_of_drawers", dets[2].score = 0.7f, dets[2].box.center = Eigen::Vector3f(0.1f, 3.0f, 0.3f);
  const SceneJudgement j = judgeDetections(dets, t, {"chair", "chest_of_drawers"}, EvaluationParams{});
  EXPECT_EQ(j.detections[0].verdict, Verdict::TruePositive);
  EXPECT_EQ(j.detections[1].verdict, Verdict::Ignored);
  EXPECT_EQ(j.detections[2].verdict, Verdict::FalsePositive);
  EXPECT_TRUE(j.missed.empty());
  // A box without size, and a file in another format, are refused naming the file.
  test::writeBytes(path, R"({"format": "furnigraph-annotation", "file": "x.pcd", "objects": [
      {"id": 1, "kind": "furniture", "class": "chair", "center": [0, 0, 0], "size": [0, 0.5, 0.9], "yaw": 0}]})");
  EXPECT_THROW(readSceneTruth(path), InputError);
  test::writeBytes(path, R"({"format": "something-else", "file": "x.pcd", "objects": []})");
  try {
    readSceneTruth(path);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("furnigraph-annotation"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace fg
