// Brute-force oracle: our PCD reader against PCL's own (pcl::io::loadPCDFile) on every real file.
// Only the tests link pcl_io (it links VTK); core never does.
#include <cmath>
#include <cstring>
#include <filesystem>

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include "furnigraph/io.h"
#include "test_util.h"

namespace fg {
namespace {

class PclOracle : public ::testing::TestWithParam<std::string> {};

TEST_P(PclOracle, SamePointsColourGridAndViewpointAsPcl) {
  const std::string path = test::dataPath("real/" + GetParam());
  pcl::PCLPointCloud2 blob;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int version = 0;
  ASSERT_EQ(pcl::io::loadPCDFile(path, blob, origin, orientation), 0);
  (void)version;
  pcl::PointCloud<pcl::PointXYZ> xyz;
  pcl::fromPCLPointCloud2(blob, xyz);
  const Cloud ours = loadPcd(path);
  ASSERT_EQ(ours.size(), xyz.size());
  EXPECT_EQ(ours.width, xyz.width);
  EXPECT_EQ(ours.height, xyz.height);
  for (std::size_t i = 0; i < xyz.size(); ++i) {
    const auto& p = xyz[i];
    for (int k = 0; k < 3; ++k) {
      const float a = ours.points[i][k], b = p.data[k];
      if (std::isnan(b))
        ASSERT_TRUE(std::isnan(a)) << i;
      else
        ASSERT_EQ(a, b) << "point " << i << " axis " << k;
    }
  }
  EXPECT_TRUE(ours.viewpoint.translation.isApprox(origin.head<3>()) ||
              (ours.viewpoint.translation.norm() < 1e-9f && origin.head<3>().norm() < 1e-9f));
  EXPECT_NEAR(std::abs(ours.viewpoint.rotation.dot(orientation)), 1.0f, 1e-6f);
  // Colour: PCL's rgb/rgba field bytes.
  for (const auto& f : blob.fields) {
    if (f.name != "rgb" && f.name != "rgba") continue;
    ASSERT_TRUE(ours.hasColor());
    for (std::size_t i = 0; i < xyz.size(); i += 101) {
      std::uint32_t c;
      std::memcpy(&c, &blob.data[i * blob.point_step + f.offset], 4);
      ASSERT_EQ(ours.rgb[i], c) << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(RealFiles, PclOracle,
                         ::testing::Values("office1.pcd", "region_growing_rgb_tutorial.pcd", "capture0001.pcd",
                                           "table_scene_mug_stereo_textured.pcd", "table_scene_lms400_downsampled.pcd",
                                           "five_people.pcd"),
                         [](const auto& test_info) {
                           std::string n = test_info.param.substr(0, test_info.param.find('.'));
                           for (char& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

TEST(PclOracle, PclReadsWhatWeWrite) {
  test::TempDir dir;
  Cloud c = test::levelScene(1.0f, 0.05f);
  c.rgb.assign(c.size(), 0xFF102030u);
  for (PcdEncoding e : {PcdEncoding::Ascii, PcdEncoding::Binary, PcdEncoding::BinaryCompressed}) {
    const std::string f = dir.file("w" + std::to_string(int(e)) + ".pcd");
    SaveOptions so;
    so.pcd_encoding = e;
    savePcd(c, f, so);
    pcl::PointCloud<pcl::PointXYZRGB> pc;
    ASSERT_EQ(pcl::io::loadPCDFile(f, pc), 0) << f;
    ASSERT_EQ(pc.size(), c.size());
    for (std::size_t i = 0; i < c.size(); i += 7) {
      EXPECT_FLOAT_EQ(pc[i].x, c.points[i].x());
      EXPECT_FLOAT_EQ(pc[i].z, c.points[i].z());
      EXPECT_EQ(pc[i].r, 0x10);
      EXPECT_EQ(pc[i].b, 0x30);
    }
  }
}

}  // namespace
}  // namespace fg
