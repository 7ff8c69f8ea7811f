// Registration and the authoring pipeline on simulated views (ground truth: the true sensor poses
// and the id image).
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

class RegisterClass : public ::testing::TestWithParam<int> {};

// The goal is 0.5 cm / 0.3 deg per view; measured now (docs/AUTHORING.md): median 3-9 mm
// and 0.15-0.45 deg, every view within 2.2 cm and 0.8 deg. This test holds what is reached, with a
// margin (small changes of the segmentation move single views by a centimetre), so that it fails
// when registration gets worse.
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
    EXPECT_LE(rel[k].translation, 0.025) << sim::className(cls) << " view " << k;
    EXPECT_LE(rel[k].rotation_deg, 1.0) << sim::className(cls) << " view " << k;
    t.push_back(rel[k].translation);
    a.push_back(rel[k].rotation_deg);
  }
  EXPECT_LE(median(t), 0.012) << sim::className(cls);
  EXPECT_LE(median(a), 0.5) << sim::className(cls);
  // The merged cloud is the furniture's: the id image says so.
  std::size_t mine = 0;
  for (std::uint32_t id : r.registration.merged.label) mine += id == set.furniture_id;
  EXPECT_GE(double(mine) / double(r.registration.merged.size()), 0.97);
}

INSTANTIATE_TEST_SUITE_P(AllClasses, RegisterClass, ::testing::Range(0, 6),
                         [](const auto& param_info) { return std::string(sim::className(sim::FurnitureClass(param_info.param))); });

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
