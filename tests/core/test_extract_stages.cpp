// The extraction's stages one by one (core/src/extract/stages.h), each on an analytic fixture whose
// answer is known: the histogram and the sort by bin, the peaks, the horizontal regions, the
// vertical splits, the features and the final order. The whole extraction is tested on simulated
// and real frames in test_components.cpp.
#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "extract/stages.h"

namespace fg::extract {
namespace {

using V = Eigen::Vector3f;

/// An extraction's context over a cloud built by the test, with its own buffers.
struct Stages {
  Cloud cloud;
  ExtractionParams p;
  ExtractionResult r;
  Buffers buf;
  std::unique_ptr<Context> ctx;

  Context& start() {
    ctx = std::make_unique<Context>(cloud, p, r, nullptr, buf);
    return *ctx;
  }
  /// Steps 1-3 and 4, as the driver runs them.
  Context& throughHorizontal() {
    Context& c = start();
    heightHistogram(c);
    sortByBin(c);
    findPeaks(c, r.peak_histogram, r.polyline, nullptr);
    horizontalPlanes(c);
    return c;
  }
  /// ... and steps 5-6 (the vertical stage's buffers are its own here: nothing to swap).
  Context& throughVertical() {
    Context& c = throughHorizontal();
    verticalStructure(c);
    return c;
  }
};

/// A horizontal rectangle [x0, x1] x [y0, y1] at height z, sampled every `step`, jittered in z.
void addRect(Cloud& c, float x0, float x1, float y0, float y1, float z, float step = 0.01f, float jitter = 0.0f,
             std::uint32_t seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0f, jitter);
  for (float x = x0; x <= x1 + 1e-6f; x += step)
    for (float y = y0; y <= y1 + 1e-6f; y += step) c.points.emplace_back(x, y, z + (jitter > 0 ? n(rng) : 0.0f));
}

/// A vertical wall from (x0, y0) to (x1, y1), heights [z0, z1], sampled every `step`.
void addWall(Cloud& c, float x0, float y0, float x1, float y1, float z0, float z1, float step = 0.01f) {
  const float len = std::hypot(x1 - x0, y1 - y0);
  for (float s = 0; s <= len + 1e-6f; s += step)
    for (float z = z0; z <= z1 + 1e-6f; z += step)
      c.points.emplace_back(x0 + (x1 - x0) * s / len, y0 + (y1 - y0) * s / len, z);
}

/// A square leg of side `w` centred at (x, y), heights [z0, z1].
void addLeg(Cloud& c, float x, float y, float w, float z0, float z1) {
  for (float z = z0; z <= z1 + 1e-6f; z += 0.01f)
    for (float t = -w / 2; t <= w / 2 + 1e-6f; t += 0.005f) {
      c.points.emplace_back(x + t, y - w / 2, z);
      c.points.emplace_back(x + t, y + w / 2, z);
      c.points.emplace_back(x - w / 2, y + t, z);
      c.points.emplace_back(x + w / 2, y + t, z);
    }
}

TEST(ExtractStages, TheHistogramCountsTheFinitePointsAboveTheFloorByBin) {
  Stages run;
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  run.cloud.points = {V(0, 0, 0.01f),   V(1, 2, 0.05f), V(-1, 0.5f, 0.07f), V(0.5f, -2, 0.5f),
                      V(nan, nan, nan), V(inf, 0, 1),   V(0, 0, 3.5f),      V(2, 1, 0.051f)};
  Context& ctx = run.start();
  heightHistogram(ctx);
  EXPECT_EQ(run.r.finite_points, 6u);  // not the NaN nor the infinite point
  EXPECT_EQ(run.r.floor_points, 1u);   // below floor_threshold 0.03
  EXPECT_EQ(run.r.above_points, 4u);   // the one above max_height is in neither
  ASSERT_EQ(run.r.histogram.size(), std::size_t(ctx.nbins));
  // Bins of 2 cm from 0.03 m: 0.05 and 0.051 in bin 1, 0.07 in bin 2, 0.5 in bin 23.
  EXPECT_EQ(run.r.histogram[1], 2u);
  EXPECT_EQ(run.r.histogram[2], 1u);
  EXPECT_EQ(run.r.histogram[23], 1u);
  std::uint32_t total = 0;
  for (auto n : run.r.histogram) total += n;
  EXPECT_EQ(total, 4u);
  EXPECT_EQ(run.buf.above.size(), 4u);
  EXPECT_EQ(ctx.above_lo, Eigen::Vector2f(-1, -2));
  EXPECT_EQ(ctx.above_hi, Eigen::Vector2f(2, 2));
}

TEST(ExtractStages, TheSortGroupsPointsByBinAndTallCellsLeaveThePeakHistogram) {
  Stages run;
  addRect(run.cloud, 0, 0.5f, 0, 0.5f, 0.7f);            // a table top: flat cells
  addWall(run.cloud, 1.0f, 0, 1.0f, 1.0f, 0.05f, 2.0f);  // a wall: tall cells
  Context& ctx = run.start();
  heightHistogram(ctx);
  sortByBin(ctx);
  // Every bin's run of by_bin holds exactly that bin's points, with their heights alongside.
  for (int b = 0; b < ctx.nbins; ++b) {
    ASSERT_EQ(std::uint32_t(ctx.start[std::size_t(b) + 1] - ctx.start[std::size_t(b)]),
              run.r.histogram[std::size_t(b)]);
    for (int k = ctx.start[std::size_t(b)]; k < ctx.start[std::size_t(b) + 1]; ++k) {
      const V& q = run.cloud.points[std::size_t(run.buf.by_bin[std::size_t(k)])];
      ASSERT_EQ(ctx.binOf(q.z()), std::size_t(b));
      ASSERT_EQ(run.buf.bin_cz[std::size_t(k)].z, q.z());
    }
  }
  // The wall's points are gone from the peak histogram; the top's bin keeps all its points.
  const std::size_t top_bin = ctx.binOf(0.7f);
  const std::uint32_t top_points = 51 * 51;
  EXPECT_EQ(run.r.peak_histogram[top_bin], top_points);
  EXPECT_GT(run.r.histogram[top_bin], top_points);
  EXPECT_EQ(run.r.peak_histogram[ctx.binOf(1.5f)], 0u);
  std::uint32_t all = 0;
  for (auto n : ctx.all_count) all += n;
  EXPECT_EQ(all, std::uint32_t(run.r.above_points));
}

TEST(ExtractStages, PeaksAreFoundAtTheBumpsAndTheirBandsBoundedByTheValleys) {
  Stages run;
  Context& ctx = run.start();
  std::vector<std::uint32_t> hist(std::size_t(ctx.nbins), 5);
  for (int b = 0; b < ctx.nbins; ++b) {
    hist[std::size_t(b)] += std::uint32_t(4000 * std::exp(-0.5 * std::pow((b - 20) / 1.0, 2)));  // 0.43 m
    hist[std::size_t(b)] += std::uint32_t(900 * std::exp(-0.5 * std::pow((b - 60) / 1.0, 2)));   // 1.23 m
    hist[std::size_t(b)] += std::uint32_t(100 * std::exp(-0.5 * std::pow((b - 100) / 1.0, 2)));  // too few points
  }
  std::vector<Eigen::Vector2f> polyline;
  findPeaks(ctx, hist, polyline, nullptr);
  std::vector<const HistogramPeak*> kept;
  for (const HistogramPeak& pk : run.r.peaks)
    if (pk.kept) kept.push_back(&pk);
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_EQ(kept[0]->bin_max, 20);
  EXPECT_EQ(kept[1]->bin_max, 60);
  EXPECT_NEAR(kept[0]->z_max, 0.03f + 20.5f * 0.02f, 1e-5f);
  for (const HistogramPeak* pk : kept) {
    EXPECT_LE(pk->bin_lo, pk->bin_max);
    EXPECT_GE(pk->bin_hi, pk->bin_max);
    EXPECT_LE((pk->bin_hi - pk->bin_lo + 1) * 0.02f, run.p.max_band + 1e-6f);
    EXPECT_EQ(pk->round, 1);
  }
  EXPECT_FALSE(polyline.empty());
  // Round 2: with the first bump's bins taken, a maximum at its shoulder is no peak; the other is.
  std::vector<char> taken(std::size_t(ctx.nbins), 0);
  for (int b = kept[0]->bin_lo; b <= kept[0]->bin_hi; ++b) taken[std::size_t(b)] = 1;
  run.r.peaks.clear();
  polyline.clear();
  findPeaks(ctx, hist, polyline, &taken);
  for (const HistogramPeak& pk : run.r.peaks) {
    EXPECT_NE(pk.bin_max, 20);
    EXPECT_EQ(pk.round, 2);
  }
  EXPECT_TRUE(
      std::any_of(run.r.peaks.begin(), run.r.peaks.end(), [](auto& pk) { return pk.kept && pk.bin_max == 60; }));
}

TEST(ExtractStages, TwoTopsAtOneHeightAreTwoRegionsAndAThinStripIsNone) {
  Stages run;
  addRect(run.cloud, 0, 0.6f, 0, 0.4f, 0.72f);      // 0.24 m^2
  addRect(run.cloud, 1.0f, 1.5f, 0, 0.5f, 0.72f);   // 0.25 m^2, 0.4 m away
  addRect(run.cloud, 0, 1.5f, 1.0f, 1.04f, 0.40f);  // a strip 4 cm wide: thinner than min_plane_width
  Context& ctx = run.throughHorizontal();
  std::vector<const Component*> tops;
  for (const Component& c : run.r.components)
    if (!c.indices.empty()) tops.push_back(&c);
  ASSERT_EQ(tops.size(), 2u);
  for (const Component* c : tops) {
    EXPECT_EQ(c->type, ComponentType::Horizontal);
    EXPECT_NEAR(run.r.peaks[std::size_t(c->peak)].z_max, 0.72f, 0.02f);
  }
  // Every point of each top (none of the strip's) is in its region.
  const std::size_t a = tops[0]->indices.size(), b = tops[1]->indices.size();
  EXPECT_EQ(std::min(a, b), std::size_t(61 * 41));
  EXPECT_EQ(std::max(a, b), std::size_t(51 * 51));
  for (const Component* c : tops)
    for (int i : c->indices) {
      EXPECT_TRUE(ctx.buf.in_plane[std::size_t(i)]);
      EXPECT_LT(run.cloud.points[std::size_t(i)].y(), 0.6f);
    }
  // The tops' peak's image has their two regions' contours; the strip's peak none.
  std::size_t contours = 0;
  for (const ProjectionImage& img : run.r.peak_images) contours += img.contours.size();
  EXPECT_EQ(contours, 2u);
}

TEST(ExtractStages, ALaterRoundExaminesABandAgainOnlyForThePointsNoPlaneTook) {
  // A strip too thin to be a plane at the tops' height: round 1's opening leaves its points out,
  // and round 2 finds them as a peak beside the planes, in the same bin.
  Stages run;
  addRect(run.cloud, 0, 0.6f, 0, 0.4f, 0.72f);
  addRect(run.cloud, 1.0f, 1.5f, 0, 0.5f, 0.72f);
  addRect(run.cloud, 0, 1.5f, 1.0f, 1.04f, 0.72f);
  run.throughHorizontal();
  ASSERT_TRUE(std::any_of(run.r.peaks.begin(), run.r.peaks.end(), [](auto& pk) { return pk.kept && pk.round == 2; }));
  std::vector<std::size_t> sizes;
  std::vector<int> seen(run.cloud.size(), 0);
  for (const Component& c : run.r.components) {
    if (c.indices.empty()) continue;
    sizes.push_back(c.indices.size());
    for (int i : c.indices) ++seen[std::size_t(i)];
  }
  EXPECT_EQ(*std::max_element(seen.begin(), seen.end()), 1) << "a point in two planes, or twice in one";
  std::sort(sizes.begin(), sizes.end());
  EXPECT_EQ(sizes, (std::vector<std::size_t>{61 * 41, 51 * 51}));
}

TEST(ExtractStages, ACornerIsSplitIntoItsTwoWallsAndAGapInHeightSplitsAStructure) {
  Stages run;
  addWall(run.cloud, 0, 0, 1.2f, 0, 0.05f, 1.0f);        // along x
  addWall(run.cloud, 0, 0.02f, 0, 1.0f, 0.05f, 1.0f);    // along y: an L
  addWall(run.cloud, 3.0f, 0, 3.0f, 0.8f, 0.05f, 0.4f);  // a panel with a 30 cm gap above it
  addWall(run.cloud, 3.0f, 0, 3.0f, 0.8f, 0.7f, 1.0f);
  run.throughVertical();
  std::vector<const Component*> v;
  for (const Component& c : run.r.components)
    if (c.type == ComponentType::Vertical) v.push_back(&c);
  ASSERT_EQ(v.size(), 4u);
  int along_x = 0, along_y = 0, low = 0, high = 0;
  for (const Component* c : v) {
    Eigen::AlignedBox3f box;
    for (int i : c->indices) box.extend(run.cloud.points[std::size_t(i)]);
    const V size = box.sizes();
    if (box.min().x() > 2.5f) {
      (box.max().z() < 0.5f ? low : high) += 1;
    } else if (size.x() > 1.0f) {
      ++along_x;
      EXPECT_LT(size.y(), 0.1f);
    } else {
      ++along_y;
      EXPECT_LT(size.x(), 0.1f);
    }
  }
  EXPECT_EQ(along_x, 1);
  EXPECT_EQ(along_y, 1);
  EXPECT_EQ(low, 1);
  EXPECT_EQ(high, 1);
}

TEST(ExtractStages, FeaturesOfARectangleAreItsAreaBoxAndHeight) {
  Cloud cloud;
  addRect(cloud, -0.4f, 0.4f, -0.25f, 0.25f, 0.45f, 0.004f);  // 0.8 x 0.5 m
  // Turned by 30 degrees about z.
  const Eigen::Matrix3f rot = Eigen::AngleAxisf(float(M_PI / 6), V::UnitZ()).toRotationMatrix();
  for (V& q : cloud.points) q = rot * q + V(2, 1, 0);
  Component c;
  c.type = ComponentType::Horizontal;
  for (std::size_t i = 0; i < cloud.points.size(); ++i) c.indices.push_back(int(i));
  std::vector<V> pts;
  FootprintSums footprint;
  featuresOf(cloud.points, pts, c, 0.01f, footprint);
  EXPECT_EQ(pts.size(), cloud.points.size());
  EXPECT_NEAR(c.height, 0.45f, 1e-4f);
  EXPECT_NEAR(c.height_std, 0.0f, 1e-4f);
  EXPECT_NEAR(c.area, 0.4f, 0.02f);  // occupied 1 cm cells of the turned grid
  EXPECT_NEAR(c.box.size.x(), 0.8f, 0.03f);
  EXPECT_NEAR(c.box.size.y(), 0.5f, 0.03f);
  EXPECT_NEAR(std::cos(2 * (c.box.yaw - float(M_PI / 6))), 1.0f, 1e-3f);  // x along the long side (either sense)
  EXPECT_NEAR((c.box.center.head<2>() - Eigen::Vector2f(2, 1)).norm(), 0.0f, 0.015f);  // robust ranges: 1-99 %
  EXPECT_EQ(c.normal, V::UnitZ());
}

TEST(ExtractStages, TheLastStageMakesLegsOfUprightsOnTheFloorOnlyAndOrdersHVL) {
  Stages run;
  addRect(run.cloud, 0, 0.8f, 0, 0.6f, 0.75f, 0.01f, 0.002f);  // a table top
  addLeg(run.cloud, 0.05f, 0.05f, 0.04f, 0.05f, 0.7f);         // a leg on the floor
  addLeg(run.cloud, 2.0f, 2.0f, 0.04f, 0.5f, 1.2f);            // an upright in the air: a lamp's stem
  addWall(run.cloud, -1.0f, -1.0f, -1.0f, 1.0f, 0.05f, 1.5f);  // a wall
  Context& ctx = run.throughVertical();
  finishComponents(ctx);
  const auto& cs = run.r.components;
  ASSERT_EQ(cs.size(), 3u);
  EXPECT_EQ(cs[0].type, ComponentType::Horizontal);
  EXPECT_EQ(cs[1].type, ComponentType::Vertical);
  EXPECT_EQ(cs[2].type, ComponentType::Leg);
  EXPECT_LT((cs[2].center.head<2>() - Eigen::Vector2f(0.05f, 0.05f)).norm(), 0.02f);
  for (std::size_t k = 0; k < cs.size(); ++k) EXPECT_EQ(cs[k].id, int(k));
  EXPECT_EQ(run.r.horizontal_points, cs[0].indices.size());
  EXPECT_EQ(run.r.vertical_points, cs[1].indices.size() + cs[2].indices.size());
  EXPECT_EQ(run.r.unassigned_points, run.r.above_points - run.r.horizontal_points - run.r.vertical_points);
  // The region maps name the final ids.
  for (int id : run.r.peak_images[0].regions) EXPECT_TRUE(id == -1 || id == 0);
  for (int id : run.r.vertical_image.regions) EXPECT_TRUE(id == -1 || id == 1 || id == 2);
}

TEST(ExtractStages, TheDriversOutputIsTheStagesRunInOrder) {
  Stages run;
  addRect(run.cloud, 0, 0.8f, 0, 0.6f, 0.75f, 0.01f, 0.002f);
  addLeg(run.cloud, 0.05f, 0.05f, 0.04f, 0.05f, 0.7f);
  addWall(run.cloud, -1.0f, -1.0f, -1.0f, 1.0f, 0.05f, 1.5f);
  run.p.follow_spacing = false;
  Context& ctx = run.throughVertical();
  finishComponents(ctx);
  const ExtractionResult whole = extractComponents(run.cloud, run.p);
  ASSERT_EQ(whole.components.size(), run.r.components.size());
  for (std::size_t k = 0; k < whole.components.size(); ++k) {
    EXPECT_EQ(whole.components[k].indices, run.r.components[k].indices);
    EXPECT_EQ(whole.components[k].type, run.r.components[k].type);
    EXPECT_EQ(whole.components[k].area, run.r.components[k].area);
  }
  EXPECT_EQ(whole.peak_histogram, run.r.peak_histogram);
  EXPECT_EQ(whole.vertical_image.regions, run.r.vertical_image.regions);
}

}  // namespace
}  // namespace fg::extract
