// The height-histogram extraction (thesis chapter 4, §5.1, §5.3.2) on simulated Kinect frames
// with ground truth (the id image) and on real clouds.
#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include <gtest/gtest.h>

#include "furnigraph/components.h"
#include "furnigraph/io.h"
#include "furnigraph/level.h"
#include "furnigraph/sim/generate.h"
#include "test_util.h"

namespace fg {
namespace {

using sim::FurnitureClass;
using V = Eigen::Vector3f;

struct Scene {
  sim::Room room;
  Cloud cloud;  // levelled (world frame)
  ExtractionResult result;
  std::uint32_t majority(const Component& c) const {
    std::map<std::uint32_t, std::size_t> n;
    for (int i : c.indices) ++n[cloud.label[std::size_t(i)]];
    return std::max_element(n.begin(), n.end(), [](auto& a, auto& b) { return a.second < b.second; })->first;
  }
  double purity(const Component& c) const {
    const std::uint32_t id = majority(c);
    std::size_t k = 0;
    for (int i : c.indices) k += cloud.label[std::size_t(i)] == id;
    return double(k) / double(c.indices.size());
  }
  /// Every component with its majority object, for failure messages.
  std::string dump() const {
    std::ostringstream os;
    for (const auto& c : result.components)
      os << "\n  " << c.id << " " << componentTypeName(c.type) << " obj " << majority(c) << " pts " << c.indices.size()
         << " h " << c.height << " std " << c.height_std << " area " << c.area << " box " << c.box.size.transpose();
    return os.str();
  }
  std::vector<const Component*> of(std::uint32_t id, ComponentType t) const {
    std::vector<const Component*> out;
    for (const auto& c : result.components)
      if (c.type == t && majority(c) == id) out.push_back(&c);
    return out;
  }
};

struct Piece {
  sim::FurnitureModel model;
  V at = V::Zero();
  float yaw = 0.0f;
};

Scene render(const std::vector<Piece>& pieces, const V& eye, const V& target, bool noise = true, float room = 6.0f,
             std::uint64_t seed = 1) {
  Scene s;
  s.room = sim::makeRoom(Eigen::Vector2f(-room / 2, -room / 2), Eigen::Vector2f(room / 2, room / 2));
  std::uint32_t id = sim::kFirstFurnitureId;
  for (const Piece& p : pieces) {
    sim::PlacedObject o;
    o.id = id++;
    o.kind = "furniture";
    o.model = p.model;
    o.pose.linear() = Eigen::AngleAxisf(p.yaw, V::UnitZ()).toRotationMatrix();
    o.pose.translation() = p.at;
    s.room.objects.push_back(o);
  }
  sim::Renderer r(s.room.worldObjects());
  sim::SensorParams sp;
  sp.noise = noise;
  const Eigen::Isometry3f pose = sim::lookAt(eye, target);
  s.cloud = r.render(pose, pose, sp, seed).cloud;
  applyViewpoint(s.cloud);
  s.result = extractComponents(s.cloud);
  return s;
}

constexpr std::uint32_t kFirst = sim::kFirstFurnitureId;

TEST(Extraction, DiningTableGivesOneHorizontalTopAndFourLegs) {
  const sim::FurnitureModel table = sim::makeFurniture(FurnitureClass::DiningTable);
  const Scene s = render({{table}}, V(1.5f, -1.9f, 1.2f), V(0, 0, 0.4f));
  const auto tops = s.of(kFirst, ComponentType::Horizontal);
  ASSERT_EQ(tops.size(), 1u) << s.dump();
  EXPECT_NEAR(tops[0]->height, table.main_height, 0.02f);
  // One top, not two, and it holds the top's points: those within 3 cm of its height (round 2 finds
  // a maximum in round 1's band again; what it adds joins the top, each point once).
  std::size_t top_points = 0;
  for (std::size_t i = 0; i < s.cloud.size(); ++i)
    top_points += s.cloud.label[i] == kFirst && std::abs(s.cloud.points[i].z() - table.main_height) < 0.03f;
  std::vector<int> idx = tops[0]->indices;
  std::sort(idx.begin(), idx.end());
  EXPECT_EQ(std::unique(idx.begin(), idx.end()), idx.end()) << "a point twice in the top";
  EXPECT_GT(double(idx.size()), 0.9 * double(top_points)) << top_points << s.dump();
  EXPECT_EQ(s.of(kFirst, ComponentType::Leg).size(), 4u) << s.dump();
  EXPECT_TRUE(s.of(kFirst, ComponentType::Vertical).empty()) << s.dump();
}

TEST(Extraction, ChairGivesSeatBackrestAndLegs) {
  const sim::FurnitureModel chair = sim::makeFurniture(FurnitureClass::Chair);
  const Scene s = render({{chair}}, V(1.1f, -1.5f, 1.2f), V(0, 0, 0.45f));
  const auto seats = s.of(kFirst, ComponentType::Horizontal);
  ASSERT_EQ(seats.size(), 1u) << s.dump();
  EXPECT_NEAR(seats[0]->height, chair.main_height, 0.02f);
  const auto backs = s.of(kFirst, ComponentType::Vertical);
  ASSERT_GE(backs.size(), 1u);
  EXPECT_GT(backs[0]->height, chair.main_height + 0.1f) << "the backrest stands above the seat";
  EXPECT_GE(s.of(kFirst, ComponentType::Leg).size(), 3u) << s.dump();
}

TEST(Extraction, ChestOfDrawersGivesTopAndVerticalFrontAndSide) {
  const sim::FurnitureModel chest = sim::makeFurniture(FurnitureClass::ChestOfDrawers);
  const Scene s = render({{chest}}, V(1.4f, -1.8f, 1.5f), V(0, 0, 0.5f));
  const auto tops = s.of(kFirst, ComponentType::Horizontal);
  ASSERT_EQ(tops.size(), 1u);
  EXPECT_NEAR(tops[0]->height, chest.main_height, 0.02f);
  const auto sides = s.of(kFirst, ComponentType::Vertical);
  ASSERT_GE(sides.size(), 2u) << "front and the visible side";
  // They are different planes: their normals differ by about 90 degrees.
  EXPECT_LT(std::abs(sides[0]->normal.dot(sides[1]->normal)), 0.3f);
}

TEST(Extraction, CouchsCurvedSeatIsOnePlaneNotFragments) {
  const sim::FurnitureModel couch = sim::makeFurniture(FurnitureClass::Couch);
  const Scene s = render({{couch}}, V(0.3f, -2.0f, 1.2f), V(0, 0, 0.4f));
  std::vector<const Component*> seat;
  for (const Component* c : s.of(kFirst, ComponentType::Horizontal))
    if (std::abs(c->height - couch.main_height) < 0.05f) seat.push_back(c);
  ASSERT_EQ(seat.size(), 1u);
  const auto& box =
      std::find_if(couch.parts.begin(), couch.parts.end(), [](const auto& p) { return p.name == "seat"; })->box;
  const float cushion = box.sizes().x() * box.sizes().y();
  EXPECT_GT(seat[0]->area, 0.7f * cushion);
}

TEST(Extraction, PlanesAtTheSameHeightAreSeparated) {
  // Two couches and a centre table whose top is at the couches' seat height (thesis Fig. 4.6).
  sim::FurnitureModel couch = sim::makeFurniture(FurnitureClass::Couch);
  sim::FurnitureModel table = sim::makeFurniture(FurnitureClass::CenterTable);
  const float dz = couch.main_height - table.main_height;
  table.mesh.transform(Eigen::Isometry3f(Eigen::Translation3f(0, 0, dz)));  // lift the table to the seat height
  table.main_height += dz;
  const Scene s =
      render({{couch, V(-1.2f, 0.8f, 0), 0.0f}, {couch, V(1.2f, 0.8f, 0), 0.0f}, {table, V(0, -0.4f, 0), 0.0f}},
             V(0, -2.6f, 1.5f), V(0, 0.2f, 0.3f), true, 7.0f);
  for (std::uint32_t id : {kFirst, kFirst + 1, kFirst + 2}) {
    std::size_t at_height = 0;
    for (const Component* c : s.of(id, ComponentType::Horizontal))
      at_height += std::abs(c->height - couch.main_height) < 0.04f && s.purity(*c) > 0.98;
    EXPECT_EQ(at_height, 1u) << "object " << id;
  }
}

TEST(Extraction, ASmallSeatBesideALargeTopIsFoundInTheResidualHistogram) {
  // A dining table close to the sensor and a chair far behind it: the top's 5 % of the highest
  // count (eq. 4.1's tolerance) is more than the seat's whole peak, so round 1 misses the seat.
  const sim::FurnitureModel table = sim::makeFurniture(FurnitureClass::DiningTable);
  const sim::FurnitureModel chair = sim::makeFurniture(FurnitureClass::Chair);
  Scene s = render({{table, V(0, -0.5f, 0), 0.0f}, {chair, V(1.4f, 1.9f, 0), 0.3f}}, V(0, -2.2f, 1.4f),
                   V(0.3f, 0.6f, 0.3f), true, 7.0f);
  auto seats = [&] {
    std::size_t n = 0;
    for (const Component* c : s.of(kFirst + 1, ComponentType::Horizontal))
      n += std::abs(c->height - chair.main_height) < 0.03f && s.purity(*c) > 0.98;
    return n;
  };
  EXPECT_EQ(seats(), 1u) << s.dump();
  EXPECT_EQ(s.of(kFirst, ComponentType::Horizontal).size(), 1u) << "the top is not examined twice" << s.dump();
  ASSERT_FALSE(s.result.residual_histogram.empty());
  const auto round2 = std::count_if(s.result.peaks.begin(), s.result.peaks.end(),
                                    [](const HistogramPeak& pk) { return pk.round == 2 && pk.kept; });
  EXPECT_GE(round2, 1);
  for (const HistogramPeak& pk : s.result.peaks)  // round 2's bands stay out of round 1's
    if (pk.round == 2)
      for (const HistogramPeak& q : s.result.peaks)
        if (q.round == 1 && q.kept) {
          EXPECT_TRUE(pk.bin_hi < q.bin_lo || pk.bin_lo > q.bin_hi);
        }
  ExtractionParams one_round;
  one_round.residual_peaks = false;
  s.result = extractComponents(s.cloud, one_round);
  EXPECT_EQ(seats(), 0u) << "round 1 alone finds the seat: the scene no longer tests round 2";
  EXPECT_TRUE(s.result.residual_histogram.empty());
}

TEST(Extraction, ATopJustBelowANearerOnesBandIsAnotherPlane) {
  // Two centre tables 3.5 cm apart in height (0.395 and 0.360 m, as in scene 12 of
  // `simulate scenes --seed 5000 --count 120`), the near one large in the image: the far top's
  // peak in the residual histogram sits beside the near top's band, where a plane's shoulder (its
  // rim) would. Its points lie outside the near top's cells, so it is a plane of its own; were it
  // dropped as a shoulder, the far top would be lost whole (the last line).
  const sim::FurnitureModel near_table = sim::makeFurniture(FurnitureClass::CenterTable, nullptr, 0.3f);
  const sim::FurnitureModel far_table = sim::makeFurniture(FurnitureClass::CenterTable, nullptr, 1.0f / 15.0f);
  ASSERT_NEAR(near_table.main_height - far_table.main_height, 0.035f, 1e-4f);
  Scene s = render({{near_table, V(0, -0.6f, 0), 0.0f}, {far_table, V(-0.3f, 1.3f, 0), 0.6f}}, V(0, -2.0f, 1.3f),
                   V(0, 0.3f, 0.2f), true, 6.0f);
  auto tops = [&](std::uint32_t id, float h) {
    std::size_t n = 0;
    for (const Component* c : s.of(id, ComponentType::Horizontal))
      n += std::abs(c->height - h) < 0.02f && s.purity(*c) > 0.95;
    return n;
  };
  EXPECT_EQ(tops(kFirst, near_table.main_height), 1u) << s.dump();
  EXPECT_EQ(s.of(kFirst, ComponentType::Horizontal).size(), 1u) << "the near top's rim is no plane" << s.dump();
  EXPECT_EQ(tops(kFirst + 1, far_table.main_height), 1u) << s.dump();
}

TEST(Extraction, AHeadboardsPlateauInTheResidualHistogramIsNoPlane) {
  // Seen from its foot end, a bed's headboard shows from the mattress up: its points spread evenly
  // over 0.5 m of height (too little spread for tall structure), a plateau in the residual
  // histogram whose corners the simplification keeps. It is no peak and gives no plane. (The
  // pose of scene 35 of `simulate scenes --seed 1000`; without the prominence test round 2 makes
  // a 1.27 x 0.09 m "plane" with a 5.7 cm spread there.)
  const sim::FurnitureModel bed = sim::makeFurniture(FurnitureClass::Bed);
  const Scene s =
      render({{bed, V(-0.48f, -0.93f, 0), -0.51f}}, V(-1.04f, -3.23f, 1.37f), V(-0.48f, -0.6f, 0.5f), true, 6.5f);
  const auto tops = s.of(kFirst, ComponentType::Horizontal);
  ASSERT_EQ(tops.size(), 1u) << s.dump();
  EXPECT_NEAR(tops[0]->height, bed.main_height, 0.03f);
}

TEST(Extraction, WallPointsAtTableHeightStayOutOfTheTablePlane) {
  // A table 1 cm from the wall: the wall's points at the top's height must not join the top.
  const sim::FurnitureModel table = sim::makeFurniture(FurnitureClass::DiningTable);
  const float room = 5.0f, y = room / 2 - table.size.y() / 2 - 0.01f;
  const Scene s = render({{table, V(0, y, 0), 0.0f}}, V(0.8f, y - 2.6f, 1.3f), V(0, y, 0.5f), true, room);
  const auto tops = s.of(kFirst, ComponentType::Horizontal);
  ASSERT_EQ(tops.size(), 1u);
  EXPECT_GE(s.purity(*tops[0]), 0.98);
  // Recall: the top's points (the table's points in its top slab) that the H component holds.
  std::size_t truth = 0, found = 0;
  std::vector<char> in(s.cloud.size(), 0);
  for (int i : tops[0]->indices) in[std::size_t(i)] = 1;
  for (std::size_t i = 0; i < s.cloud.size(); ++i) {
    const auto& p = s.cloud.points[i];
    if (!p.allFinite() || s.cloud.label[i] != kFirst || p.z() < table.main_height - 0.03f) continue;
    ++truth;
    found += in[i];
  }
  ASSERT_GT(truth, 2000u);
  EXPECT_GE(double(found) / double(truth), 0.90);
}

TEST(Extraction, AFarTopSeenInSparseRowsIsStillOnePlane) {
  // A dining table 4 m away seen from 1.2 m: the top lies 0.45 m below the sensor, and the
  // sensor's rows meet it 6-8 cm apart (delta (d^2 + dh^2) / dh with delta = 1 / 525). With the
  // 4 cm closing alone it falls apart into rows, and the 8 cm opening leaves only its near strip
  // (1.29 x 0.16 m here). The closing that bridges the rows' expected spacing (close-gap-max)
  // makes the whole top one plane (1.44 x 0.83 m), at its height, of the table's points only.
  const sim::FurnitureModel table = sim::makeFurniture(FurnitureClass::DiningTable);
  Scene s = render({{table, V(0, 1.9f, 0), 0.0f}}, V(0.3f, -2.2f, 1.2f), V(0, 1.9f, 0.4f), true, 7.0f);
  auto tops = [&] {
    std::vector<const Component*> out;
    for (const Component* c : s.of(kFirst, ComponentType::Horizontal))
      if (std::abs(c->height - table.main_height) < 0.03f && s.purity(*c) > 0.95) out.push_back(c);
    return out;
  };
  const float length = std::max(table.size.x(), table.size.y()), depth = std::min(table.size.x(), table.size.y());
  // The rows' angle, measured on the cloud: the simulator's 1/fy (fy = 525 px).
  EXPECT_NEAR(s.result.row_angle_step, 1.0f / 525.0f, 0.02f / 525.0f);
  const auto found = tops();
  ASSERT_EQ(found.size(), 1u) << s.dump();
  EXPECT_GT(std::max(found[0]->box.size.x(), found[0]->box.size.y()), 0.9f * length) << s.dump();
  EXPECT_GT(std::min(found[0]->box.size.x(), found[0]->box.size.y()), 0.8f * depth) << s.dump();
  ExtractionParams fixed;
  fixed.close_gap_max = 0.0f;
  s.result = extractComponents(s.cloud, fixed);
  for (const Component* c : tops())
    EXPECT_LT(std::min(c->box.size.x(), c->box.size.y()), 0.3f * depth) << "with the 4 cm closing only" << s.dump();
  EXPECT_EQ(s.result.row_angle_step, 0.0f) << "measured though the closing is off";
  // The same points without their grid (a merged cloud has none): no rows to measure.
  Cloud flat = s.cloud;
  flat.width = std::uint32_t(flat.points.size());
  flat.height = 1;
  EXPECT_EQ(extractComponents(flat).row_angle_step, 0.0f);
}

TEST(Extraction, TheRowAngleIsMeasuredOnAnyOrganizedCloud) {
  // A grid of rays from a sensor 1.2 m up, rows and columns 0.01 rad apart, each ray 2 m long: the
  // angle between neighbouring rows is 0.01 rad, on a 640-wide image and on images narrower than
  // the 20 middle columns the measure reads (4 and 12 wide: its first column, w / 2 - 10, once
  // wrapped around below 0 there and read far outside the cloud).
  for (std::uint32_t w : {640u, 12u, 4u}) {
    Cloud c;
    c.width = w;
    c.height = 16;
    c.origin = Eigen::Vector3f(0, 0, 1.2f);
    for (std::uint32_t v = 0; v < c.height; ++v)
      for (std::uint32_t u = 0; u < c.width; ++u) {
        const float down = 0.3f + 0.01f * float(v), side = 0.01f * (float(u) - 0.5f * float(w));
        const Eigen::Vector3f ray(std::cos(down) * std::sin(side), std::cos(down) * std::cos(side), -std::sin(down));
        c.points.push_back(c.origin + 2.0f * ray);
      }
    EXPECT_NEAR(extractComponents(c).row_angle_step, 0.01f, 1e-4f) << w << " columns";
  }
}

TEST(Sampling, PointSpacingIsTheNearestNeighboursDistance) {
  // A lattice 3 cm apart (a patch of floor and a table top), unorganized: its spacing is 3 cm;
  // the same points in rows of an organized cloud: the same, from neighbouring pixels.
  Cloud c = test::levelScene(4.0f, 0.03f);
  EXPECT_NEAR(pointSpacing(c, -1.0f, 3.0f), 0.03f, 1e-4f);
  EXPECT_NEAR(pointSpacing(c, 0.5f, 3.0f), 0.03f, 1e-4f) << "the table and its legs only";
  EXPECT_EQ(pointSpacing(c, 5.0f, 6.0f), 0.0f) << "no points in that range";
  Cloud grid;
  grid.width = 80, grid.height = 60;
  for (std::uint32_t v = 0; v < grid.height; ++v)
    for (std::uint32_t u = 0; u < grid.width; ++u) grid.points.emplace_back(0.004f * float(u), 0.005f * float(v), 0.7f);
  EXPECT_NEAR(pointSpacing(grid, 0.0f, 3.0f), 0.004f, 1e-5f);
}

TEST(Sampling, ParametersScaleOnlyForACloudSparserThanTheCells) {
  const ExtractionParams p;
  float k = 0;
  const ExtractionParams same = scaledToSpacing(p, 0.5f * p.cell_size, &k);
  EXPECT_EQ(k, 1.0f);
  EXPECT_EQ(same.cell_size, p.cell_size);
  EXPECT_EQ(same.min_peak_points, p.min_peak_points);
  EXPECT_EQ(same.area_cell, p.area_cell);
  const ExtractionParams q = scaledToSpacing(p, 3.0f * p.cell_size, &k);
  EXPECT_FLOAT_EQ(k, 3.0f);
  EXPECT_FLOAT_EQ(q.cell_size, 3.0f * p.cell_size);
  EXPECT_FLOAT_EQ(q.vertical_cell, 3.0f * p.vertical_cell);
  EXPECT_FLOAT_EQ(q.close_gap, 3.0f * p.close_gap);
  EXPECT_FLOAT_EQ(q.area_cell, 3.0f * p.cell_size) << "the spacing itself";
  EXPECT_EQ(q.min_peak_points, int(std::lround(p.min_peak_points / 9.0)));
  EXPECT_EQ(q.min_plane_width, p.min_plane_width) << "geometric sizes stay";
  EXPECT_EQ(q.min_plane_area, p.min_plane_area);
  scaledToSpacing(p, 100.0f, &k);
  EXPECT_EQ(k, 8.0f) << "at most 8";
  // Every scaled value is still within its parameter's documented range.
  EXPECT_NO_THROW(validateParams(ExtractionParams::describe(), &q));
  EXPECT_NO_THROW(
      validateParams(ExtractionParams::describe(), &static_cast<const ExtractionParams&>(scaledToSpacing(p, 100.0f))));
}

TEST(Extraction, ARoomScansSparsePointsGiveTheTopWithItsArea) {
  // A dining table seen densely, then the same cloud thinned to 250 points per m^2 (points about
  // 5 cm apart, a room scan's mesh vertices): with the grids following the spacing, the top is
  // one plane at its height with about its area (its area cell the spacing); with the 2 cm grids
  // it falls apart into single points (no plane).
  const sim::FurnitureModel table = sim::makeFurniture(FurnitureClass::DiningTable);
  const Scene s = render({{table}}, V(1.5f, -1.9f, 1.4f), V(0, 0, 0.4f));
  auto top = [&](const ExtractionResult& r) -> const Component* {
    for (const Component& c : r.components)
      if (c.type == ComponentType::Horizontal && std::abs(c.height - table.main_height) < 0.03f &&
          c.area > 0.25f * table.size.x() * table.size.y())
        return &c;
    return nullptr;
  };
  const Component* dense = top(s.result);
  ASSERT_TRUE(dense) << s.dump();
  const Cloud sparse = sim::decimate(s.cloud, 250.0f, 3);
  const ExtractionResult r = extractComponents(sparse);
  EXPECT_GT(r.point_spacing, 0.04f);
  EXPECT_GT(r.grid_scale, 2.0f);
  const Component* found = top(r);
  ASSERT_TRUE(found) << "points " << sparse.size() << " spacing " << r.point_spacing;
  const float area = table.size.x() * table.size.y();
  EXPECT_NEAR(found->area, area, 0.25f * area) << "dense: " << dense->area;
  EXPECT_NEAR(found->height, dense->height, 0.02f);
  EXPECT_NEAR(std::max(found->box.size.x(), found->box.size.y()), std::max(dense->box.size.x(), dense->box.size.y()),
              0.12f);
  ExtractionParams fixed;
  fixed.follow_spacing = false;
  const ExtractionResult without = extractComponents(sparse, fixed);
  EXPECT_EQ(without.grid_scale, 1.0f);
  EXPECT_EQ(top(without), nullptr) << "found with the dense cloud's grids";
  // A dense cloud's grids stay as given: the same components with the measure on or off.
  EXPECT_EQ(s.result.grid_scale, 1.0f);
  EXPECT_EQ(extractComponents(s.cloud, fixed).components.size(), s.result.components.size());
}

TEST(Extraction, ACloudMovedAKilometreGivesTheSameComponents) {
  // A room with a table and a chair, 1 km out in x and 0.5 km in y, and the same float points
  // brought back (far - d: exact, so both hold the same information): in float coordinates that
  // far out a sum of squared coordinates keeps nothing of a wall's spread, and the extraction,
  // run in a local frame, gives the same components, moved.
  const Scene s = render({{sim::makeFurniture(FurnitureClass::DiningTable)},
                          {sim::makeFurniture(FurnitureClass::Chair), V(0.9f, 0.6f, 0), 0.4f}},
                         V(2.5f, -3.2f, 1.3f), V(0, 0.5f, 0.4f), true, 8.0f);
  const Eigen::Vector3f d(1000.0f, 500.0f, 0.0f);
  Cloud far = s.cloud, near = s.cloud;
  transformPoints(far, Eigen::Isometry3f(Eigen::Translation3f(d)));
  for (std::size_t i = 0; i < far.points.size(); ++i) near.points[i] = far.points[i] - d;
  const ExtractionResult a = extractComponents(near), b = extractComponents(far);
  ASSERT_EQ(a.components.size(), b.components.size());
  for (std::size_t k = 0; k < a.components.size(); ++k) {
    const Component &x = a.components[k], &y = b.components[k];
    EXPECT_EQ(x.type, y.type) << k;
    EXPECT_EQ(x.indices, y.indices) << k;
    EXPECT_NEAR(x.height, y.height, 1e-4f) << k;
    EXPECT_NEAR(x.area, y.area, 1e-6f) << k;
    EXPECT_LT((y.center - d - x.center).norm(), 1e-3f) << k;
    EXPECT_LT((y.box.center - d - x.box.center).norm(), 1e-3f) << k;
    EXPECT_NEAR(x.box.yaw, y.box.yaw, 1e-3f) << k;
  }
}

TEST(Extraction, WallsComeOutAsVerticalComponents) {
  const Scene s =
      render({{sim::makeFurniture(FurnitureClass::Chair)}}, V(0.5f, -1.5f, 1.3f), V(0, 1.0f, 0.8f), true, 5.0f);
  std::size_t wall_v = 0;
  for (const Component& c : s.result.components) {
    const std::uint32_t id = s.majority(c);
    if (id < sim::kFirstWallId || id >= sim::kFirstWallId + 4) continue;
    EXPECT_NE(c.type, ComponentType::Horizontal) << "wall component " << c.id << " at " << c.height;
    wall_v += c.type == ComponentType::Vertical && c.indices.size() > 5000;
  }
  EXPECT_GE(wall_v, 1u);
}

TEST(Extraction, NoiseFreeFeaturesMatchTheGroundTruth) {
  const sim::FurnitureModel table = sim::makeFurniture(FurnitureClass::DiningTable);
  // From high above and aside, the whole top is visible.
  const Scene s = render({{table}}, V(1.2f, -1.6f, 2.6f), V(0, 0, 0.5f), false);
  const auto tops = s.of(kFirst, ComponentType::Horizontal);
  ASSERT_EQ(tops.size(), 1u);
  const auto& top =
      std::find_if(table.parts.begin(), table.parts.end(), [](const auto& p) { return p.name == "top"; })->box;
  EXPECT_NEAR(tops[0]->height, table.main_height, 0.01f);
  const float area = top.sizes().x() * top.sizes().y();
  EXPECT_NEAR(tops[0]->area, area, 0.10f * area);
  EXPECT_LT(tops[0]->height_std, 0.01f);
  EXPECT_NEAR(tops[0]->box.size.x() * tops[0]->box.size.y(), area, 0.1f * area);
}

TEST(Features, AnHsHeightAndSpreadArePerAreaNotPerPoint) {
  // A 1 x 1 m top at 0.60 m sampled every 5 cm (400 points), and a 1 m x 8 cm rim at 0.55 m along
  // one edge sampled every 1 cm (800 points): a grazing view's sparse top and the dense rim that
  // faces the sensor. Per point the rim is two thirds of the plane (mean 0.567 m, spread
  // 0.024 m); per area it is 11-16 % of it: each point weighs 1 / (the points in its 4 cm cell).
  Cloud cloud;
  Component c;
  c.type = ComponentType::Horizontal;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) cloud.points.emplace_back(0.025f + 0.05f * float(i), 0.025f + 0.05f * float(j), 0.60f);
  for (int i = 0; i < 100; ++i)
    for (int j = 0; j < 8; ++j) cloud.points.emplace_back(0.005f + 0.01f * float(i), -0.075f + 0.01f * float(j), 0.55f);
  for (std::size_t k = 0; k < cloud.points.size(); ++k) c.indices.push_back(int(k));
  computeFeatures(cloud, c, 0.01f);
  // The weights: a top point is alone in its cell (5 cm apart), a rim cell holds up to 16: the
  // rim weighs as the cells it covers, 25 along it by 2 or 3 across (the grid follows the
  // points' principal axes), 50-78 against the top's 400.
  const double lo = 50.0 / 450.0, hi = 78.0 / 478.0;
  EXPECT_GE(c.height, 0.60 - 0.05 * hi - 1e-3);
  EXPECT_LE(c.height, 0.60 - 0.05 * lo + 1e-3);
  EXPECT_GE(c.height_std, 0.05 * std::sqrt(lo * (1 - lo)) - 1e-3);
  EXPECT_LE(c.height_std, 0.05 * std::sqrt(hi * (1 - hi)) + 1e-3) << "per point it would be 0.024 m";
  EXPECT_NEAR(c.center.z(), 0.60f - 0.05f * 800.0f / 1200.0f, 1e-4f) << "the centre stays the points' mean";
  // Evenly sampled, per area and per point agree.
  Component even = c;
  even.indices.resize(400);
  computeFeatures(cloud, even, 0.01f);
  EXPECT_NEAR(even.height, 0.60f, 1e-5f);
  EXPECT_NEAR(even.height_std, 0.0f, 1e-5f);
}

TEST(Features, APartlySeenRectanglesBoxLiesAlongItsEdges) {
  // A 2.0 x 1.6 m mattress, yawed 30 deg, seen up to its diagonal (the rest hidden): the half
  // seen is a right triangle, whose principal axis runs near its hypotenuse, and the box along it
  // was 2.21 m long, longer than the whole mattress; a bed's model then ruled it out (scene 95 of
  // `simulate scenes --count 120 --seed 5000`). The minimum-area rectangle around the points'
  // outline has a side on the triangle's legs, the mattress's own edges. Along them the robust
  // extents (1st-99th percentile) of a triangle are 0.9 of its legs: 1.8 x 1.44 m.
  Cloud cloud;
  Component c;
  c.type = ComponentType::Horizontal;
  const float yaw = float(M_PI / 6), cy = std::cos(yaw), sy = std::sin(yaw);
  for (int i = 0; i <= 200; ++i)
    for (int j = 0; j <= 160; ++j) {
      const float u = 0.01f * float(i), v = 0.01f * float(j);
      if (u / 2.0f + v / 1.6f > 1.0f) continue;  // beyond the diagonal
      cloud.points.emplace_back(cy * u - sy * v, sy * u + cy * v, 0.5f);
    }
  for (std::size_t k = 0; k < cloud.points.size(); ++k) c.indices.push_back(int(k));
  computeFeatures(cloud, c, 0.02f);
  EXPECT_GE(c.box.size.x(), c.box.size.y()) << "x along the longer side";
  EXPECT_LE(c.box.size.x(), 2.0f + 0.01f);
  EXPECT_LE(c.box.size.y(), 1.6f + 0.01f);
  EXPECT_NEAR(c.box.size.x(), 1.8f, 0.03f);
  EXPECT_NEAR(c.box.size.y(), 1.44f, 0.03f);
  // Its sides lie along the mattress's edges (yaw 30 deg or 120 deg, either way round).
  const float off = std::fmod(std::abs(c.box.yaw - yaw), float(M_PI / 2));
  EXPECT_LT(std::min(off, float(M_PI / 2) - off), 0.02f) << c.box.yaw;
  // A whole rectangle keeps its principal axes.
  Component whole = c;
  whole.indices.clear();
  Cloud full;
  for (int i = 0; i <= 200; ++i)
    for (int j = 0; j <= 160; ++j)
      full.points.emplace_back(cy * 0.01f * float(i) - sy * 0.01f * float(j),
                               sy * 0.01f * float(i) + cy * 0.01f * float(j), 0.5f);
  for (std::size_t k = 0; k < full.points.size(); ++k) whole.indices.push_back(int(k));
  computeFeatures(full, whole, 0.02f);
  EXPECT_NEAR(whole.box.size.x(), 2.0f * 0.98f, 0.04f);
  EXPECT_NEAR(whole.box.size.y(), 1.6f * 0.98f, 0.04f);
}

TEST(Extraction, NeverReturnsNanFeaturesAndKeepsIntermediates) {
  for (int k = 0; k < 4; ++k) {
    const sim::SimulatedScene sc = sim::simulateScene(sim::ScenesParams{}, sim::SensorParams{}, 70 + std::uint64_t(k),
                                                      std::string(FG_SOURCE_DIR) + "/resources/meshes");
    Cloud c = sc.view.cloud;
    applyViewpoint(c);
    const ExtractionResult r = extractComponents(c);
    ASSERT_FALSE(r.histogram.empty());
    ASSERT_FALSE(r.polyline.empty());
    ASSERT_FALSE(r.peaks.empty());
    EXPECT_EQ(r.peak_images.size(), r.peak_point_indices.size());
    EXPECT_GT(r.vertical_image.width, 0);
    for (const Component& comp : r.components) {
      EXPECT_TRUE(std::isfinite(comp.height) && std::isfinite(comp.height_std) && std::isfinite(comp.area));
      EXPECT_TRUE(comp.center.allFinite() && comp.eigenvalues.allFinite() && comp.eigenvectors.allFinite());
      EXPECT_TRUE(comp.box.center.allFinite() && comp.box.size.allFinite() && std::isfinite(comp.box.yaw));
      EXPECT_GE(comp.indices.size(), 3u);
    }
    // Every region cell of a peak image names a component of that peak.
    for (const auto& img : r.peak_images)
      for (int v : img.regions)
        if (v >= 0) {
          EXPECT_EQ(r.components[std::size_t(v)].type, ComponentType::Horizontal);
        }
  }
}

/// A hollow 4 x 4 cm square upright centred at (x, y) from z0 up to z1, a point every cm of its
/// outline and every cm of height.
void addUpright(Cloud& c, float x, float y, float z0, float z1) {
  for (float z = z0; z < z1; z += 0.01f)
    for (int k = 0; k < 16; ++k) {
      const float t = float(k % 4) * 0.01f - 0.02f;
      const Eigen::Vector2f e = k < 4    ? Eigen::Vector2f(t, -0.02f)
                                : k < 8  ? Eigen::Vector2f(0.02f, t)
                                : k < 12 ? Eigen::Vector2f(-t, 0.02f)
                                         : Eigen::Vector2f(-0.02f, -t);
      c.points.emplace_back(x + e.x(), y + e.y(), z);
    }
}

// A table top that reaches farther than its legs: the points the vertical stage works on span less
// than all points above the floor, so it makes its own grid (docs/EXTRACTION.md, "Vertical
// structure") instead of sharing the peaks' grid; the legs come out all the same.
TEST(Extraction, ATopReachingBeyondItsLegsStillGivesFourLegs) {
  Cloud c;
  for (float x = -1.5f; x < 1.5f; x += 0.02f)
    for (float y = -1.5f; y < 1.5f; y += 0.02f) c.points.emplace_back(x, y, 0.0f);
  for (float x = -0.6f; x < 0.6f; x += 0.01f)
    for (float y = -0.4f; y < 0.4f; y += 0.01f) c.points.emplace_back(x, y, 0.75f);
  for (float sx : {-0.5f, 0.5f})
    for (float sy : {-0.3f, 0.3f}) addUpright(c, sx, sy, 0.02f, 0.73f);
  c.width = std::uint32_t(c.points.size());
  const ExtractionResult r = extractComponents(c);
  std::size_t h = 0, legs = 0;
  for (const Component& comp : r.components) {
    if (comp.type == ComponentType::Horizontal) {
      ++h;
      EXPECT_NEAR(comp.height, 0.75f, 0.005f);
      EXPECT_NEAR(comp.area, 0.96f, 0.096f);
    }
    if (comp.type == ComponentType::Leg) {
      ++legs;
      EXPECT_EQ(comp.indices.size(), 71u * 16u);
    }
  }
  EXPECT_EQ(h, 1u);
  EXPECT_EQ(legs, 4u);
  EXPECT_EQ(r.components.size(), 5u);
  // The vertical image is the legs' own grid: it starts two cells before the outermost leg point,
  // not before the top's edge.
  EXPECT_NEAR(r.vertical_image.origin.x(), -0.52f - 2 * 0.02f, 1e-4f);
  EXPECT_NEAR(r.vertical_image.origin.y(), -0.32f - 2 * 0.02f, 1e-4f);
}

// A thin upright that does not reach the floor is no leg (a column of drawer handles, a lamp's
// stem), unless it stands on an H plane, within post-foot of its height and over its box: an open
// backrest's posts (the catalog chair2, whose model was a seat, four legs and a rail it is not
// joined to, and so a stool's or a bedside table's graph).
TEST(Extraction, APostStandingOnASeatIsALegAndAStemInTheAirIsNot) {
  Cloud c;
  for (float x = -1.5f; x < 1.5f; x += 0.02f)
    for (float y = -1.5f; y < 1.5f; y += 0.02f) c.points.emplace_back(x, y, 0.0f);
  for (float x = -0.2f; x < 0.2f; x += 0.01f)
    for (float y = -0.2f; y < 0.2f; y += 0.01f) c.points.emplace_back(x, y, 0.45f);
  for (float sx : {-0.16f, 0.16f})
    for (float sy : {-0.16f, 0.16f}) addUpright(c, sx, sy, 0.02f, 0.43f);  // legs
  for (float sx : {-0.1f, 0.1f}) addUpright(c, sx, 0.18f, 0.39f, 0.80f);   // posts from under the seat's edge
  addUpright(c, 1.0f, 1.0f, 0.39f, 0.80f);                                 // a stem over nothing
  c.width = std::uint32_t(c.points.size());
  auto uprights = [](const ExtractionResult& r) {
    std::vector<const Component*> out;
    for (const Component& comp : r.components)
      if (comp.type == ComponentType::Leg) out.push_back(&comp);
    return out;
  };
  const ExtractionResult r = extractComponents(c);
  const auto legs = uprights(r);
  ASSERT_EQ(legs.size(), 6u) << "four legs and two posts";
  std::size_t posts = 0;
  for (const Component* l : legs) {
    EXPECT_LT(std::abs(l->box.center.x()), 0.3f) << "the stem over nothing is a leg";
    if (l->box.center.z() - 0.5f * l->box.size.z() > 0.3f) {
      ++posts;
      EXPECT_NEAR(l->box.center.y(), 0.18f, 0.02f);
      EXPECT_GT(l->box.center.z() + 0.5f * l->box.size.z(), 0.75f) << "a post rises above the seat";
    }
  }
  EXPECT_EQ(posts, 2u);
  ExtractionParams off;
  off.post_foot = 0;
  EXPECT_EQ(uprights(extractComponents(c, off)).size(), 4u) << "without post-foot the posts stay uprights ending high";
}

// A cell holding more points than a projection image's 16-bit count: the count saturates, and the
// vertical stage still gives every point to its component (the group sizes it takes from the cells'
// counts are then only a hint).
TEST(Extraction, ACellWithMoreThan65535PointsKeepsThemAll) {
  Cloud c;
  for (int k = 0; k < 70000; ++k)  // a pole 8 mm across and 0.96 m high, inside one 2 cm cell
    c.points.emplace_back(0.006f + 0.008f * float(k % 7) / 6.0f, 0.006f + 0.008f * float(k % 11) / 10.0f,
                          0.04f + 0.96f * float(k) / 70000.0f);
  for (float x = -1.0f; x < 1.0f; x += 0.02f)
    for (float y = -1.0f; y < 1.0f; y += 0.02f) c.points.emplace_back(x, y, 0.0f);
  c.width = std::uint32_t(c.points.size());
  const ExtractionResult r = extractComponents(c);
  ASSERT_EQ(r.components.size(), 1u);
  EXPECT_EQ(r.components[0].type, ComponentType::Leg);
  EXPECT_EQ(r.components[0].indices.size(), 70000u);
  EXPECT_EQ(*std::max_element(r.vertical_image.counts.begin(), r.vertical_image.counts.end()), 65535);
}

TEST(Extraction, DouglasPeuckerKeepsCornersAndDropsNoise) {
  std::vector<Eigen::Vector2f> pts;
  for (int i = 0; i <= 20; ++i) pts.emplace_back(float(i), i <= 10 ? float(i) : float(20 - i));  // a tent
  pts[5].y() += 0.1f;                                                                            // noise
  const auto keep = simplifyPolyline(pts, 0.5f);
  EXPECT_EQ(keep, (std::vector<int>{0, 10, 20}));
  const auto tight = simplifyPolyline(pts, 0.05f);  // the bump survives a tight tolerance
  EXPECT_NE(std::find(tight.begin(), tight.end(), 5), tight.end());
  EXPECT_NE(std::find(tight.begin(), tight.end(), 10), tight.end());
}

TEST(ExtractionReal, Office1DeskTopIsAHorizontalPlaneAtDeskHeight) {
  // The desk is low in the view, partly covered by a monitor and a keyboard: its free top is ~0.1 m^2.
  Cloud c = loadCloud(test::dataPath("real/office1.pcd"));
  levelCloud(c);
  const ExtractionResult r = extractComponents(c);
  bool desk = false;
  for (const Component& comp : r.components)
    desk = desk ||
           (comp.type == ComponentType::Horizontal && comp.height > 0.65f && comp.height < 0.85f && comp.area > 0.08f);
  std::ostringstream os;
  for (const Component& comp : r.components)
    if (comp.type == ComponentType::Horizontal)
      os << "\n  H h " << comp.height << " area " << comp.area << " pts " << comp.indices.size();
  EXPECT_TRUE(desk) << os.str();
}

TEST(ExtractionReal, MugSceneTableTopIsFoundAtItsHeight) {
  // No floor in view: level on the table plane itself (it has nothing below it), then stand the
  // table at a nominal 0.75 m (a manual pose, as METHOD.md offers when there is no floor).
  Cloud c = loadCloud(test::dataPath("real/table_scene_mug_stereo_textured.pcd"));
  // The camera looks steeply down (the table is 58 deg off its up axis) and a shelf lies below the
  // table's plane: only explicitly relaxed parameters accept the table as the reference plane.
  LevelParams lp;
  lp.max_prior_angle_deg = 80;
  lp.max_below_fraction = 0.4f;
  levelCloud(c, lp);
  transformPoints(c, Eigen::Isometry3f(Eigen::Translation3f(0, 0, 0.75f)));
  const ExtractionResult r = extractComponents(c);
  const Component* top = nullptr;
  for (const Component& comp : r.components)
    if (comp.type == ComponentType::Horizontal && (!top || comp.area > top->area)) top = &comp;
  ASSERT_NE(top, nullptr);
  EXPECT_NEAR(top->height, 0.75f, 0.02f);
  EXPECT_GT(top->area, 0.2f);
}

}  // namespace
}  // namespace fg
