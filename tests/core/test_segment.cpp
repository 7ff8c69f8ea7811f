// Segmentation of the object in simulated views (ground truth: the id image).
#include <gtest/gtest.h>

#include "furnigraph/error.h"
#include "furnigraph/segment.h"
#include "furnigraph/sim/generate.h"

namespace fg {
namespace {

class SegmentClass : public ::testing::TestWithParam<int> {};

TEST_P(SegmentClass, KeepsTheFurnitureAndRemovesFloorAndWalls) {
  const auto cls = sim::FurnitureClass(GetParam());
  sim::ViewsParams vp;
  vp.pose_error_translation = 0.02f;
  vp.pose_error_rotation_deg = 1.5f;
  const sim::ViewSet set = sim::simulateViews(cls, vp, sim::SensorParams{}, 20 + std::uint64_t(GetParam()));
  std::vector<Eigen::Isometry3f> poses;
  for (const auto& v : set.views) poses.push_back(v.given_pose);
  const Eigen::Vector3f focus = focusOfViews(poses);
  EXPECT_LT(focus.head<2>().norm(), 0.15f) << "the views look at the furniture";
  for (std::size_t k = 0; k < set.views.size(); k += 3) {
    Cloud c = set.views[k].cloud;
    applyViewpoint(c);
    const SegmentResult r = segmentObject(c, focus);
    std::size_t mine = 0, truth = 0;
    for (int i : r.object) mine += c.label[std::size_t(i)] == set.furniture_id;
    for (std::size_t i = 0; i < c.size(); ++i)
      truth += c.points[i].allFinite() && c.points[i].z() >= 0.03f && c.label[i] == set.furniture_id;
    EXPECT_GE(double(mine) / double(r.object.size()), 0.97)
        << sim::className(cls) << " view " << k << ": " << r.summary;
    EXPECT_GE(double(mine) / double(truth), 0.90) << sim::className(cls) << " view " << k << ": " << r.summary;
  }
}

INSTANTIATE_TEST_SUITE_P(AllClasses, SegmentClass, ::testing::Range(0, 6), [](const auto& param_info) {
  return std::string(sim::className(sim::FurnitureClass(param_info.param)));
});

// Seen from behind its headboard, a bed's nearest cluster to the focus is the far end of its
// mattress, over the headboard; the headboard is a cluster of its own, a metre away. Where the
// other views see the object (`extent`, authorModel's median box of the views' objects), the
// headboard joins it; with a box that holds only the mattress's far end, nothing does.
TEST(Segment, TheViewFromBehindTheHeadboardTakesTheHeadboardBack) {
  const sim::ViewSet set = sim::simulateViews(sim::FurnitureClass::Bed, sim::ViewsParams{}, sim::SensorParams{}, 44);
  Cloud c = set.views[4].cloud;  // from +y, behind the headboard
  applyViewpoint(c);
  std::vector<Eigen::Isometry3f> poses;
  for (const auto& v : set.views) poses.push_back(v.given_pose);
  const Eigen::Vector3f focus = focusOfViews(poses);
  std::size_t truth = 0;
  Eigen::AlignedBox2f bed;
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c.points[i].allFinite() && c.points[i].z() >= 0.03f && c.label[i] == set.furniture_id) ++truth;
  for (const auto& v : set.views) {
    Cloud w = v.cloud;
    applyViewpoint(w);
    for (std::size_t i = 0; i < w.size(); ++i)
      if (w.points[i].allFinite() && w.label[i] == set.furniture_id) bed.extend(w.points[i].head<2>());
  }
  auto share = [&](const SegmentResult& r) {
    std::size_t mine = 0;
    for (int i : r.object) mine += c.label[std::size_t(i)] == set.furniture_id;
    return std::pair<double, double>(double(mine) / double(r.object.size()), double(mine) / double(truth));
  };
  const SegmentResult alone = segmentObject(c, focus);
  EXPECT_LT(share(alone).second, 0.1) << "the mattress's far end only: " << alone.summary;
  EXPECT_EQ(alone.joined, 0u);
  Eigen::AlignedBox2f extent = bed;
  extent.min().array() -= 0.1f, extent.max().array() += 0.1f;
  const SegmentResult joined = segmentObject(c, focus, {}, nullptr, "view_4.pcd", &extent);
  EXPECT_GE(joined.joined, 1u) << joined.summary;
  EXPECT_GE(share(joined).first, 0.97) << joined.summary;
  EXPECT_GE(share(joined).second, 0.90) << joined.summary;
  EXPECT_NE(joined.summary.find("inside the other views' object joined it"), std::string::npos) << joined.summary;
  // A box that holds only the mattress's far end joins nothing.
  const Eigen::AlignedBox2f far(Eigen::Vector2f(bed.min().x(), bed.min().y()),
                                Eigen::Vector2f(bed.max().x(), bed.min().y() + 0.5f));
  EXPECT_EQ(segmentObject(c, focus, {}, nullptr, "view_4.pcd", &far).joined, 0u);
}

TEST(Segment, RoiKeepsThePointsInsideAndAnEmptyRoomIsAClearError) {
  sim::Room room = sim::makeRoom(Eigen::Vector2f(-2.5f, -2.5f), Eigen::Vector2f(2.5f, 2.5f));
  sim::Renderer r(room.worldObjects());
  const Eigen::Isometry3f pose = sim::lookAt(Eigen::Vector3f(0, -1.5f, 1.2f), Eigen::Vector3f(0, 1, 0.4f));
  Cloud c = r.render(pose, pose, sim::SensorParams{}, 1).cloud;
  applyViewpoint(c);
  try {
    const SegmentResult found = segmentObject(c, Eigen::Vector3f(0, 0.5f, 0), {}, nullptr, "empty.pcd");
    Eigen::AlignedBox3f b;
    for (int i : found.object) b.extend(c.points[std::size_t(i)]);
    ADD_FAILURE() << "an empty room has no object, found: " << found.summary << " in " << b.min().transpose() << " .. "
                  << b.max().transpose();
  } catch (const InputError&) {
  }
  const Eigen::AlignedBox3f box(Eigen::Vector3f(-1, 0, 0.5f), Eigen::Vector3f(1, 3, 1.0f));
  EXPECT_THROW(segmentObject(c, Eigen::Vector3f::Zero(), {}, &box, "empty.pcd"), InputError)
      << "the wall inside the box was removed as a wall";
}

}  // namespace
}  // namespace fg
