// Registration and the authoring pipeline on simulated views (ground truth: the true sensor poses
// and the id image).
#include <algorithm>

#include <gtest/gtest.h>

#include "furnigraph/author.h"
#include "furnigraph/error.h"
#include "furnigraph/sim/generate.h"

namespace fg {
namespace {

using PoseError = sim::PoseErrorAt;

/// Errors of the accepted views at the object (sim::poseErrorsAt), relative (gauge removed) and absolute.
void poseErrors(const AuthorResult& r, const sim::ViewSet& set, std::vector<PoseError>& relative,
                std::vector<PoseError>& absolute) {
  std::vector<Eigen::Isometry3f> est, truth;
  for (std::size_t k = 0; k < r.views.size(); ++k) {
    if (r.registration.views[k].verdict != ViewVerdict::Accepted) continue;
    est.push_back(r.views[k].final_pose);
    truth.push_back(set.views[k].true_pose);
  }
  relative = sim::poseErrorsAt(est, truth, r.focus, true);
  absolute = sim::poseErrorsAt(est, truth, r.focus, false);
}

/// The accepted views' worst relative error and how many are within the 0.5 cm / 0.3 deg.
struct Worst {
  double translation = 0.0;  ///< [m]
  double rotation_deg = 0.0;
  std::size_t within = 0;
};

Worst worstOf(const AuthorResult& r, const sim::ViewSet& set) {
  std::vector<PoseError> rel, abs;
  poseErrors(r, set, rel, abs);
  Worst w;
  for (const auto& e : rel) {
    w.translation = std::max(w.translation, e.translation), w.rotation_deg = std::max(w.rotation_deg, e.rotation_deg);
    w.within += e.translation <= 0.005 && e.rotation_deg <= 0.3;
  }
  return w;
}

/// Noisy views with a robot's pose errors, 2 cm / 1.5 deg (the and the benchmark's).
sim::ViewSet noisyViews(sim::FurnitureClass cls, std::uint64_t seed) {
  sim::ViewsParams vp;
  vp.pose_error_translation = 0.02f;
  vp.pose_error_rotation_deg = 1.5f;
  return sim::simulateViews(cls, vp, sim::SensorParams{}, seed);
}

std::vector<Cloud> cloudsOf(const sim::ViewSet& set) {
  std::vector<Cloud> v;
  for (const auto& s : set.views) v.push_back(s.cloud);
  return v;
}

std::vector<std::string> namesOf(std::size_t n) {
  std::vector<std::string> names;
  for (std::size_t k = 0; k < n; ++k) names.push_back("view_" + std::to_string(k) + ".pcd");
  return names;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

AuthorResult authorSet(const sim::ViewSet& set, AuthorParams ap = {}) {
  std::vector<Cloud> clouds = cloudsOf(set);
  return authorModel(clouds, namesOf(clouds.size()), ap);
}

/// Authors `set` with the registration's parameters changed by `change`; every view must register.
template <class Change>
AuthorResult authorAccepted(const sim::ViewSet& set, Change change) {
  AuthorParams ap;
  change(ap.registration);
  AuthorResult r = authorSet(set, ap);
  EXPECT_EQ(r.registration.accepted, set.views.size()) << r.registration.summary;
  return r;
}

/// The graph a class's model must have (§5.2, Figs. 5.2, 5.4, 5.5; docs/AUTHORING.md): the main
/// node at the piece's main surface, the parts of its class, partial views as the class allows.
void expectClassGraph(const FurnitureGraph& g, const sim::ViewSet& set, sim::FurnitureClass cls) {
  const char* name = sim::className(cls);
  const Node* main = g.node(g.mainNode());
  ASSERT_NE(main, nullptr) << name;
  EXPECT_EQ(main->type, ComponentType::Horizontal) << name;
  // 4 cm: a couch whose arms are only 12 cm above its seat gets the arm tops into the seat's H
  // region (0.507 m for a 0.471 m seat; docs/EXTRACTION.md, an open defect).
  EXPECT_NEAR(main->features.height, set.room.objects.back().model.main_height, 0.04f) << name;
  int h = 0, v = 0, legs = 0;
  for (const Node& n : g.nodes)
    (n.type == ComponentType::Horizontal ? h : n.type == ComponentType::Vertical ? v : legs)++;
  for (const Subgraph& sg : g.subgraphs) {
    float sum = 0;
    for (float w : sg.weights) sum += w;
    EXPECT_NEAR(sum, 1.0f, 1e-4f) << name << " " << sg.name();
    EXPECT_NE(std::find(sg.nodes.begin(), sg.nodes.end(), main->id), sg.nodes.end())
        << name << ": main node in every view";
    for (const auto& [a, b] : g.opposite)
      EXPECT_FALSE(std::count(sg.nodes.begin(), sg.nodes.end(), a) && std::count(sg.nodes.begin(), sg.nodes.end(), b))
          << name << ": opposite sides " << a << "|" << b << " together in " << sg.name();
  }
  switch (cls) {
    case sim::FurnitureClass::DiningTable:
    case sim::FurnitureClass::CenterTable:
      // A top and four legs; seen alike from everywhere: one subgraph (Table 5.3).
      EXPECT_EQ(h, 1) << name;
      EXPECT_EQ(legs, 4) << name;
      EXPECT_EQ(v, 0) << name;
      EXPECT_EQ(g.subgraphs.size(), 1u) << name;
      break;
    case sim::FurnitureClass::Chair:
      // Seat, backrest, legs (Fig. 5.2b); the backrest rises above the seat: seen from every side.
      EXPECT_GE(legs, 3) << name;
      EXPECT_GE(v, 1) << name;
      for (const Subgraph& sg : g.subgraphs)
        EXPECT_TRUE(std::any_of(sg.nodes.begin(), sg.nodes.end(),
                                [&](int id) { return g.node(id)->type == ComponentType::Vertical; }))
            << name << ": no backrest in " << sg.name();
      break;
    case sim::FurnitureClass::ChestOfDrawers:
      // Top, front, back, two sides (Fig. 5.5): front|back and the sides are opposite, four views.
      EXPECT_EQ(h, 1) << name;
      EXPECT_EQ(v, 4) << name;
      EXPECT_EQ(legs, 0) << name;
      EXPECT_EQ(g.opposite.size(), 2u) << name;
      EXPECT_EQ(g.subgraphs.size(), 4u) << name;
      for (const Subgraph& sg : g.subgraphs) EXPECT_EQ(sg.nodes.size(), 3u) << name << " " << sg.name();
      break;
    case sim::FurnitureClass::Couch:
    case sim::FurnitureClass::Bed:
      // A seat or mattress with the planes around it; not all of them seen from everywhere.
      EXPECT_GE(v, 3) << name;
      EXPECT_GE(g.opposite.size(), 1u) << name;
      EXPECT_GE(g.subgraphs.size(), 2u) << name;
      break;
  }
}

class RegisterClass : public ::testing::TestWithParam<int> {};

// The goal: every view within 0.5 cm / 0.3 deg of its true pose. Measured on these 48
// views (the benchmark's set 0; docs/AUTHORING.md "Registration", joint refinement): all within it, and
// every view of 4 sets (192) and of 8 sets (384) too (furnigraph-bench author --sets 8 --misses).
TEST_P(RegisterClass, SmallPoseErrorsAreCorrected) {
  const auto cls = sim::FurnitureClass(GetParam());
  sim::ViewsParams vp;
  vp.pose_error_translation = 0.02f;
  vp.pose_error_rotation_deg = 1.5f;
  const sim::ViewSet set = sim::simulateViews(cls, vp, sim::SensorParams{}, 40 + std::uint64_t(GetParam()));
  const AuthorResult r = authorSet(set);
  EXPECT_EQ(r.registration.accepted, set.views.size()) << r.registration.summary;
  std::vector<PoseError> rel, abs;
  poseErrors(r, set, rel, abs);
  std::vector<double> t, a;
  for (std::size_t k = 0; k < rel.size(); ++k) {
    EXPECT_LE(rel[k].translation, 0.005) << sim::className(cls) << " view " << k;
    EXPECT_LE(rel[k].rotation_deg, 0.3) << sim::className(cls) << " view " << k;
    t.push_back(rel[k].translation);
    a.push_back(rel[k].rotation_deg);
  }
  EXPECT_LE(median(t), 0.003) << sim::className(cls);
  EXPECT_LE(median(a), 0.2) << sim::className(cls);
  // The merged cloud is the furniture's: the id image says so.
  std::size_t mine = 0;
  for (std::uint32_t id : r.registration.merged.label) mine += id == set.furniture_id;
  EXPECT_TRUE(r.registration.merged.known_level);  // its file says so: it has no floor to level on
  EXPECT_GE(double(mine) / double(r.registration.merged.size()), 0.97);
  expectClassGraph(r.graph, set, cls);
}

INSTANTIATE_TEST_SUITE_P(AllClasses, RegisterClass, ::testing::Range(0, 6), [](const auto& param_info) {
  return std::string(sim::className(sim::FurnitureClass(param_info.param)));
});

// The fixed point (docs/AUTHORING.md "Registration", copies): noise-free views
// that start at their true poses must stay near them. With the copies' first point per voxel in
// scan order they did not (the chest's views moved 8 mm along their faces, the bed's 13 mm, 38 of
// 48 views within the 0.5 cm / 0.3 deg); with the point nearest the voxel's middle in the
// image, 45 of 48 were within, every view within 6.5 mm; with the occluding edges,
// all 48, the worst 3.1 mm (a chair's).
TEST(Register, NoiseFreeViewsAtTheirTruePosesStayThere) {
  sim::ViewsParams vp;  // no pose error: every VIEWPOINT is the true pose
  sim::SensorParams exact;
  exact.noise = false;
  std::size_t within = 0, views = 0;
  for (int c = 0; c < 6; ++c) {
    const auto cls = sim::FurnitureClass(c);
    const sim::ViewSet set = sim::simulateViews(cls, vp, exact, 40 + std::uint64_t(c));
    const AuthorResult r = authorSet(set);
    ASSERT_EQ(r.registration.accepted, set.views.size()) << r.registration.summary;
    std::vector<PoseError> rel, abs;
    poseErrors(r, set, rel, abs);
    for (std::size_t k = 0; k < rel.size(); ++k) {
      EXPECT_LE(rel[k].translation, 0.004) << sim::className(cls) << " view " << k;
      EXPECT_LE(rel[k].rotation_deg, 0.2) << sim::className(cls) << " view " << k;
      within += rel[k].translation <= 0.005 && rel[k].rotation_deg <= 0.3;
      ++views;
    }
  }
  EXPECT_EQ(within, views) << "views within 0.5 cm / 0.3 deg";
}

// Occluding edges (docs/AUTHORING.md "Registration", occluding edges): the bed's faces alone do not tie the
// views in front of it (they see the faces turned to -y) to those behind it (+y). Noise-free
// views started at their true poses: without the edges the blurred normals at the box's edges
// pull them 6 mm apart (2 of 8 views outside 0.5 cm); with them every view stays within 2 mm.
// The edges come from the organized image: an unorganized view has none.
TEST(Register, EdgesTieTheViewsThatSeeOppositeFaces) {
  sim::ViewsParams vp;  // no pose error
  sim::SensorParams exact;
  exact.noise = false;
  const sim::ViewSet set = sim::simulateViews(sim::FurnitureClass::Bed, vp, exact, 44);
  auto run = [&](bool edges, double& worst, std::size_t& within) {
    AuthorParams ap;
    ap.registration.edges = edges;
    // The 1.5 cm copies, no joint step (both also hold the groups).
    ap.registration.voxel = 0.015f;
    ap.registration.joint_iterations = 0;
    const AuthorResult r = authorSet(set, ap);
    EXPECT_EQ(r.registration.accepted, set.views.size()) << r.registration.summary;
    // The view from behind the headboard took the headboard back (authorModel's median box).
    EXPECT_GE(r.views[4].segment.joined, 1u) << r.views[4].segment.summary;
    EXPECT_GT(r.registration.views[4].object_points, 1000u);
    for (const auto& v : r.registration.views) {
      if (edges)
        EXPECT_GT(v.edge_points, 20u) << v.name;
      else
        EXPECT_EQ(v.edge_points, 0u) << v.name;
    }
    std::vector<PoseError> rel, abs;
    poseErrors(r, set, rel, abs);
    worst = 0.0, within = 0;
    for (const auto& e : rel)
      worst = std::max(worst, e.translation), within += e.translation <= 0.005 && e.rotation_deg <= 0.3;
  };
  double off = 0.0, on = 0.0;
  std::size_t off_in = 0, on_in = 0;
  run(false, off, off_in);
  run(true, on, on_in);
  EXPECT_GT(off, 0.0055) << "faces alone: the views in front and behind drift apart (what this test pins)";
  EXPECT_LE(off_in, 6u);
  EXPECT_LT(on, 0.002);
  EXPECT_EQ(on_in, set.views.size());
}

// The joint refinement (docs/AUTHORING.md "Registration", joint refinement): a bed's noisy views with a robot's
// pose errors (2 cm / 1.5 deg; the benchmark's set 2). One view at a time against the others, the
// views in front of the bed and those behind it (no face seen by both) end 13 mm apart along it:
// each view is held by its own group. Every view's x, y, yaw at once, on every pair of views,
// brings all eight within the 0.5 cm / 0.3 deg.
TEST(Register, TheJointRefinementBringsTheViewsInFrontAndBehindTogether) {
  const sim::ViewSet set = noisyViews(sim::FurnitureClass::Bed, 244);
  auto run = [&](int iterations, double& worst, std::size_t& within) {
    AuthorParams ap;
    ap.registration.joint_iterations = iterations;
    // On the grid along the axes: on the skewed grid these
    // views end within the goal one at a time already (3.9 mm), the groups do not part.
    ap.registration.skewed_grid = false;
    const AuthorResult r = authorSet(set, ap);
    EXPECT_EQ(r.registration.accepted, set.views.size()) << r.registration.summary;
    const Worst w = worstOf(r, set);
    worst = w.translation, within = w.within;
    return r.registration.joint;
  };
  double off = 0.0, on = 0.0;
  std::size_t off_in = 0, on_in = 0;
  const RegistrationResult::Joint none = run(0, off, off_in);
  EXPECT_EQ(none.iterations, 0);
  EXPECT_GT(off, 0.01) << "one view at a time: the groups stay apart (what this test pins)";
  EXPECT_LE(off_in, 4u);
  const RegistrationResult::Joint joint = run(15, on, on_in);
  EXPECT_GT(joint.iterations, 1);
  EXPECT_FALSE(joint.reverted);
  EXPECT_GT(joint.pairs, 10000u);
  EXPECT_LT(joint.rmse_after, joint.rmse_before);
  EXPECT_LT(joint.rmse_after, 0.008);  // the sensor's noise at 2-3 m
  EXPECT_LT(on, 0.005);
  EXPECT_EQ(on_in, set.views.size());
}

// The noisy fixed point (docs/AUTHORING.md "Registration", reverse pairs): the bed's noisy views, started at
// their true poses. Its two side views see the headboard's inner face at 66 deg, precisely (3.8 mm
// along y), while the front views see it head-on from 3 m, a slab 3-4 cm thick. With forward pairs
// only, every side point finds a slab point at its own depth, nothing holds the side views along
// the bed, and they slide 11 mm (5 of 8 views within the 0.5 cm / 0.3 deg). Reverse pairs
// (the slab's points matched back to the side's surface) hold them: to 7 mm in the fine stage
// (the default), to 4 mm in both stages (`reverse_coarse`; all 7 accepted views within the goal:
// the view from behind the headboard, then 184 points of the bed, was rejected). The occluding
// edges are off here: they tie the side views too (EdgesTieTheViewsThatSeeOppositeFaces).
TEST(Register, ReversePairsHoldAPreciseViewInsideANoisySlab) {
  sim::ViewsParams vp;  // no pose error
  const sim::ViewSet set = sim::simulateViews(sim::FurnitureClass::Bed, vp, sim::SensorParams{}, 44);
  struct Outcome {
    double side = 0.0;  ///< [m] the worse of the two side views (2 and 6)
    std::size_t within = 0, accepted = 0;
  };
  auto run = [&](bool reverse, bool coarse) {
    AuthorParams ap;
    ap.registration.reverse_pairs = reverse;
    ap.registration.reverse_coarse = coarse;
    ap.registration.edges = false;
    // The 1.5 cm copies on the grid along the axes, no joint step (its
    // pairs run both ways too). On the skewed grid the side views slide 2.2 mm with
    // forward pairs alone: the slab's sampling, not only its thickness, let them slide.
    ap.registration.voxel = 0.015f;
    ap.registration.joint_iterations = 0;
    ap.registration.skewed_grid = false;
    const AuthorResult r = authorSet(set, ap);
    std::vector<PoseError> rel, abs;
    poseErrors(r, set, rel, abs);
    Outcome o;
    o.accepted = r.registration.accepted;
    for (std::size_t k = 0, i = 0; k < r.views.size(); ++k) {
      if (r.registration.views[k].verdict != ViewVerdict::Accepted) continue;
      const PoseError& e = rel[i++];
      if (k == 2 || k == 6) o.side = std::max(o.side, e.translation);
      o.within += e.translation <= 0.005 && e.rotation_deg <= 0.3;
    }
    return o;
  };
  const Outcome off = run(false, false), fine = run(true, false), both = run(true, true);
  EXPECT_GT(off.side, 0.010) << "forward pairs alone: the side views slide (what this test pins)";
  EXPECT_LT(fine.side, off.side - 0.003) << "reverse pairs in the fine stage";
  EXPECT_LT(both.side, 0.005) << "reverse pairs in both stages";
  EXPECT_GE(both.accepted, 7u);
  EXPECT_EQ(both.within, both.accepted) << "views within 0.5 cm / 0.3 deg (forward only: " << off.within << " of "
                                        << off.accepted << ")";
}

// The voxel grid's aliasing (docs/AUTHORING.md "Registration", the skewed grid): a chest's noisy views
// from 2 cm / 1.5 deg (the benchmark's set 1). Its faces lie along the room's axes, within the
// pose error of the grid's planes, so on a grid along the axes each face's copy is sampled with an
// error that bends over the face's width: its front, whose raw points fit a plane within 0.03 deg
// of the truth, turned 0.3 deg in the copies, and the front and side views registered 0.4 deg
// off. On the skewed grid every view is within 1.5 mm and 0.1 deg.
TEST(Register, TheSkewedGridDoesNotTurnTheFaces) {
  const sim::ViewSet set = noisyViews(sim::FurnitureClass::ChestOfDrawers, 145);
  auto run = [&](bool skewed) {
    return worstOf(authorAccepted(set, [&](RegistrationParams& p) { p.skewed_grid = skewed; }), set);
  };
  const Worst axes = run(false), skewed = run(true);
  EXPECT_GT(axes.rotation_deg, 0.35) << "the grid along the axes turns the faces (what this test pins)";
  EXPECT_LT(skewed.rotation_deg, 0.1);
  EXPECT_LT(skewed.translation, 0.0025);
  EXPECT_EQ(skewed.within, set.views.size());
}

// Creases in the joint refinement (docs/AUTHORING.md "Registration", creases): a centre table's noisy views from
// 2 cm / 1.5 deg (the benchmark's set 1). Its top is 2.6 cm thick, under the normal radius, so its
// rim is all crease, sampled differently from in front and from behind. Matched, the crease
// points hold the front views 6-7 mm from the back ones (the energy's minimum: from the true
// poses too); left out as sources, every view ends within 2.5 mm.
TEST(Register, CreasePointsDoNotPullTheJointRefinement) {
  const sim::ViewSet set = noisyViews(sim::FurnitureClass::CenterTable, 143);
  auto run = [&](bool skip) {
    const AuthorResult r = authorAccepted(set, [&](RegistrationParams& p) { p.joint_skip_creases = skip; });
    EXPECT_FALSE(r.registration.joint.reverted);
    return worstOf(r, set);
  };
  const Worst matched = run(false), skipped = run(true);
  EXPECT_GT(matched.translation, 0.006) << "crease points matched: the front and back views part (what this test pins)";
  EXPECT_LE(matched.within, 4u);
  EXPECT_LT(skipped.translation, 0.003);
  EXPECT_EQ(skipped.within, set.views.size());
}

// A view's overlap counts only points whose nearest point of the others agrees in normal: a
// chair with a 2 cm backrest (the benchmark's set 10), noise-free at its true poses. The back of
// the backrest, seen from behind, lies within the inlier distance of its front, seen from ahead;
// counted, the three views behind the chair had an inlier RMSE of 13-15 mm, over max-rmse, and
// were rejected where they stood.
TEST(Register, TheOverlapDoesNotCountTheOtherSideOfAThinPart) {
  sim::ViewsParams vp;  // no pose error
  sim::SensorParams exact;
  exact.noise = false;
  const sim::ViewSet set = sim::simulateViews(sim::FurnitureClass::Chair, vp, exact, 1041);
  const AuthorResult r = authorSet(set, AuthorParams{});
  EXPECT_EQ(r.registration.accepted, set.views.size()) << r.registration.summary;
  EXPECT_EQ(worstOf(r, set).within, set.views.size());
  for (const auto& v : r.registration.views) {
    EXPECT_LT(v.rmse, 0.003) << v.name;
    EXPECT_GT(v.fitness, 0.7) << v.name;
  }
}

// An unorganized view (a PLY, a merged scan) has no image: its copy keeps the point nearest each
// voxel's centroid in space (voxelized). The chest's views, unorganized, end within 3.7 mm and
// 0.29 deg of their true poses, noisy from 2 cm / 1.5 deg or noise-free from the truth; with the
// first point of each voxel in scan order they ended up to 9.9 mm off.
TEST(Register, UnorganizedViewsAreCorrectedToo) {
  for (const bool noisy : {true, false}) {
    sim::ViewsParams vp;
    sim::SensorParams sp;
    if (noisy) vp.pose_error_translation = 0.02f, vp.pose_error_rotation_deg = 1.5f;
    sp.noise = noisy;
    sim::ViewSet set = sim::simulateViews(sim::FurnitureClass::ChestOfDrawers, vp, sp, 45);
    for (auto& v : set.views) {
      v.cloud = finitePoints(v.cloud);
      ASSERT_FALSE(v.cloud.organized());
    }
    const AuthorResult r = authorSet(set);
    ASSERT_EQ(r.registration.accepted, set.views.size()) << r.registration.summary;
    for (const auto& v : r.registration.views) EXPECT_EQ(v.edge_points, 0u) << "no image, no occluding edges";
    std::vector<PoseError> rel, abs;
    poseErrors(r, set, rel, abs);
    for (std::size_t k = 0; k < rel.size(); ++k) {
      EXPECT_LE(rel[k].translation, 0.005) << (noisy ? "noisy" : "noise-free") << " view " << k;
      EXPECT_LE(rel[k].rotation_deg, noisy ? 0.35 : 0.1) << (noisy ? "noisy" : "noise-free") << " view " << k;
    }
  }
}

TEST(Register, LargePoseErrorsConvergeOrAreRejectedNeverMergedWrong) {
  sim::ViewsParams vp;
  vp.pose_error_translation = 0.10f;
  vp.pose_error_rotation_deg = 10.0f;
  const sim::ViewSet set = sim::simulateViews(sim::FurnitureClass::ChestOfDrawers, vp, sim::SensorParams{}, 7);
  const AuthorResult r = authorSet(set);
  std::vector<PoseError> rel, abs;
  poseErrors(r, set, rel, abs);
  ASSERT_GE(r.registration.accepted, 2u) << r.registration.summary;
  for (std::size_t k = 0; k < rel.size(); ++k) {
    EXPECT_LE(rel[k].translation, 0.03) << "accepted view " << k << " was merged wrong";
    EXPECT_LE(rel[k].rotation_deg, 1.5) << "accepted view " << k << " was merged wrong";
  }
}

TEST(Register, AViewOfAnotherObjectIsRejected) {
  sim::ViewsParams vp;
  vp.pose_error_translation = 0.02f;
  vp.pose_error_rotation_deg = 1.5f;
  sim::ViewSet set = sim::simulateViews(sim::FurnitureClass::DiningTable, vp, sim::SensorParams{}, 11);
  const sim::ViewSet other = sim::simulateViews(sim::FurnitureClass::Bed, vp, sim::SensorParams{}, 12);
  set.views[5] = other.views[5];  // the robot looked at the wrong thing once
  const AuthorResult r = authorSet(set);
  EXPECT_EQ(r.registration.views[5].verdict, ViewVerdict::Rejected);
  EXPECT_FALSE(r.registration.views[5].reason.empty());
  EXPECT_EQ(r.registration.accepted, 7u) << r.registration.summary;
}

TEST(Register, AnEmptyRoomViewIsReportedAndTheRestGoesOn) {
  sim::ViewsParams vp;
  sim::ViewSet set = sim::simulateViews(sim::FurnitureClass::CenterTable, vp, sim::SensorParams{}, 13);
  sim::Room room = sim::makeRoom(Eigen::Vector2f(-2.5f, -2.5f), Eigen::Vector2f(2.5f, 2.5f));
  sim::Renderer renderer(room.worldObjects());
  const Eigen::Isometry3f pose = set.views[2].true_pose;
  set.views[2].cloud = renderer.render(pose, pose, sim::SensorParams{}, 1).cloud;
  const AuthorResult r = authorSet(set);
  EXPECT_EQ(r.registration.views[2].verdict, ViewVerdict::Rejected);
  EXPECT_FALSE(r.registration.views[2].reason.empty());
  EXPECT_EQ(r.registration.accepted, 7u);
}

}  // namespace
}  // namespace fg
