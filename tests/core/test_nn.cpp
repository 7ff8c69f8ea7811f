// Brute-force oracles for core's internal neighbour searches (core/src/nn.h): the kd-tree's
// nearest point and the hash grid's radius neighbourhoods, on seeded random and surface-like sets.
#include <cmath>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "nn.h"

namespace fg {
namespace {

std::vector<Eigen::Vector3f> cloudOf(std::uint32_t seed, std::size_t n, bool surface) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<float> u(-1.5f, 1.5f);
  std::normal_distribution<float> noise(0.0f, 0.003f);
  std::vector<Eigen::Vector3f> pts;
  for (std::size_t k = 0; k < n; ++k) {
    if (surface) {  // a table top and a wall: many near ties, like a voxel copy
      const float a = u(g), b = u(g);
      pts.emplace_back(a, b, k % 2 ? 0.75f + noise(g) : 1.5f + noise(g));
      if (k % 3 == 0) pts.back() = Eigen::Vector3f(1.5f + noise(g), a, 1.2f + 0.5f * b);
    } else {
      pts.emplace_back(u(g), u(g), u(g));
    }
  }
  return pts;
}

class NnSets : public ::testing::TestWithParam<int> {};

TEST_P(NnSets, KdTreeNearestIsTheBruteForceNearest) {
  const auto pts = cloudOf(std::uint32_t(GetParam()), 3000, GetParam() % 2 == 1);
  detail::KdTree3 tree;
  tree.build(pts[0].data(), pts.size(), 3);
  std::mt19937 g(99 + std::uint32_t(GetParam()));
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  for (int q = 0; q < 500; ++q) {
    const Eigen::Vector3f x(u(g), u(g), u(g));
    float best = 1e30f;
    for (const auto& p : pts) best = std::min(best, (p - x).squaredNorm());
    float d2 = -1.0f;
    const int j = tree.nearest(x.data(), d2);
    ASSERT_GE(j, 0);
    EXPECT_FLOAT_EQ(d2, best);
    EXPECT_FLOAT_EQ((pts[std::size_t(j)] - x).squaredNorm(), best);  // a nearest point, ties allowed
  }
}

// nearestWithin (registration's searches, which all have a distance limit): the brute-force
// nearest point when it is within the limit (d2 <= limit), none otherwise, and the same point
// as nearest() whenever there is one.
TEST_P(NnSets, KdTreeNearestWithinIsTheBruteForceNearestInReach) {
  const auto pts = cloudOf(std::uint32_t(GetParam()), 3000, GetParam() % 2 == 1);
  detail::KdTree3 tree;
  tree.build(pts[0].data(), pts.size(), 3);
  std::mt19937 g(199 + std::uint32_t(GetParam()));
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  int found = 0, none = 0;
  for (int q = 0; q < 1000; ++q) {
    const Eigen::Vector3f x(u(g), u(g), u(g));
    const float limit = float(q % 4 + 1) * 0.01f;  // 10-20 cm reach, squared: some queries find nothing
    float best = 1e30f;
    for (const auto& p : pts) best = std::min(best, (p - x).squaredNorm());
    float d2 = -1.0f;
    const int j = tree.nearestWithin(x.data(), limit, d2);
    if (best > limit) {
      EXPECT_EQ(j, -1) << "query " << q << ": nearest at " << std::sqrt(best) << " m is out of reach";
      ++none;
      continue;
    }
    ++found;
    ASSERT_GE(j, 0) << "query " << q;
    EXPECT_FLOAT_EQ(d2, best);
    float d2_all = -1.0f;
    EXPECT_EQ(j, tree.nearest(x.data(), d2_all)) << "query " << q;
  }
  EXPECT_GT(found, 50);
  EXPECT_GT(none, 50);
  // A point exactly at the limit counts (d2 == limit), as the callers' `d2 <= limit` did.
  detail::KdTree3 one;
  one.build(pts[7].data(), 1, 3);
  float exact = 0.0f, d2 = 0.0f;
  ASSERT_EQ(one.nearest(pts[8].data(), exact), 0);  // the distance as the tree computes it
  EXPECT_EQ(one.nearestWithin(pts[8].data(), exact, d2), 0);
  EXPECT_EQ(d2, exact);
  EXPECT_EQ(one.nearestWithin(pts[8].data(), std::nextafter(exact, 0.0f), d2), -1);
}

TEST_P(NnSets, RadiusGridNeighbourhoodsAreTheBruteForceOnes) {
  const auto pts = cloudOf(std::uint32_t(GetParam()), 2000, GetParam() % 2 == 1);
  const float r = 0.12f;
  const detail::RadiusGrid grid(pts[0].data(), pts.size(), 3, r);
  std::vector<int> nb;
  std::vector<int> seen(pts.size(), 0);
  grid.forEachNeighbourhood(nb, [&](std::size_t i, const std::vector<int>& got) {
    ++seen[i];
    std::set<int> want;
    for (std::size_t k = 0; k < pts.size(); ++k)
      if ((pts[k] - pts[i]).squaredNorm() <= r * r) want.insert(int(k));
    EXPECT_EQ(std::set<int>(got.begin(), got.end()), want) << "point " << i;
    EXPECT_EQ(got.size(), want.size()) << "point " << i << ": no duplicates";
  });
  for (std::size_t i = 0; i < pts.size(); ++i) EXPECT_EQ(seen[i], 1) << "point " << i << " visited once";
}

INSTANTIATE_TEST_SUITE_P(Seeds, NnSets, ::testing::Values(1, 2, 3, 4));

TEST(Nn, VoxelFloorIsStdFloor) {
  // detail::floorToInt64 (the voxel keys' floor without std::floor) against std::floor: the
  // integers and their neighbours either side, halves, zeros, and seeded values over the range of
  // coordinates / voxel sizes (millimetre clouds give millions of voxels).
  std::vector<float> vs = {0.0f,       -0.0f,       0.5f,        -0.5f,        1.0f,   -1.0f,
                           8388607.5f, -8388607.5f, 16777216.0f, -16777216.0f, 3.0e9f, -3.0e9f};
  for (int k = -1000; k <= 1000; ++k) {
    const float f = float(k);
    vs.insert(vs.end(), {f, std::nextafter(f, -1e30f), std::nextafter(f, 1e30f), f + 0.5f});
  }
  std::mt19937 g(7);
  std::uniform_real_distribution<float> u(-1.0e7f, 1.0e7f), small(-3.0f, 3.0f);
  for (int k = 0; k < 100000; ++k) vs.push_back(k % 2 ? u(g) : small(g));
  for (float v : vs) ASSERT_EQ(detail::floorToInt64(v), std::int64_t(std::floor(v))) << v;
}

TEST(Nn, EmptyTreeFindsNothing) {
  detail::KdTree3 tree;
  tree.build(nullptr, 0, 3);
  float d2 = 0.0f;
  const float q[3] = {0, 0, 0};
  EXPECT_EQ(tree.nearest(q, d2), -1);
  EXPECT_EQ(tree.nearestWithin(q, 1.0f, d2), -1);
}

}  // namespace
}  // namespace fg
