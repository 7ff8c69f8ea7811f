// Parametric furniture of the thesis' six classes (§5.3), built from boxes and cylinders with
// realistic dimension ranges, and the catalog of real meshes (Sweet Home 3D, CC-BY 3.0).
#include "furnigraph/sim/furniture.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <vector>

#include "furnigraph/error.h"

namespace fg::sim {
namespace {

using V = Eigen::Vector3f;

struct Builder {
  FurnitureModel m;
  void box(const std::string& name, const std::string& component, const V& lo, const V& hi) {
    m.parts.push_back({name, component, Eigen::AlignedBox3f(lo, hi)});
    m.mesh.appendPart(makeBox(lo, hi), int(m.parts.size()) - 1);
  }
  void cushion(const std::string& name, const std::string& component, const V& lo, const V& hi, float sag) {
    m.parts.push_back({name, component, Eigen::AlignedBox3f(lo, hi)});
    m.mesh.appendPart(makeCushion(lo, hi, sag), int(m.parts.size()) - 1);
  }
  void cylinderLeg(const std::string& name, const V& base, float r, float h) {
    m.parts.push_back({name, "leg", Eigen::AlignedBox3f(base - V(r, r, 0), base + V(r, r, h))});
    m.mesh.appendPart(makeCylinder(base, r, h, 12), int(m.parts.size()) - 1);
  }
  /// Four legs under a top of half-size (hx, hy), inset by `inset`, from the floor to `h`.
  void legs(float hx, float hy, float inset, float side, float h, bool round) {
    int k = 0;
    for (float sx : {-1.0f, 1.0f})
      for (float sy : {-1.0f, 1.0f}) {
        const V c(sx * (hx - inset - side / 2), sy * (hy - inset - side / 2), 0);
        const std::string name = "leg_" + std::to_string(k++);
        if (round)
          cylinderLeg(name, c, side / 2, h);
        else
          box(name, "leg", c - V(side / 2, side / 2, 0), c + V(side / 2, side / 2, h));
      }
  }
  FurnitureModel done(const char* cls, float main_height) {
    m.cls = cls;
    m.instance = std::string(cls) + "_parametric";
    m.size = m.mesh.bounds().sizes();
    m.main_height = main_height;
    return std::move(m);
  }
};

/// The main surface of a mesh seen from above (ground truth for a catalog piece, whose mesh has
/// no parts): a top-down height map (1 cm cells, the highest triangle over each) and, of its
/// heights in 4 cm bands, the band covering the most area, as the H component of largest area
/// (METHOD.md's main node) would be found. Returns its local bounds (xy of its cells, z of its
/// heights), or an empty box for a mesh with no such surface. Independent of the triangles'
/// winding: an underside is hidden by what is above it.
Eigen::AlignedBox3f topSurface(const TriangleMesh& mesh) {
  constexpr float kCell = 0.01f, kBand = 0.04f, kMinZ = 0.05f;
  const Eigen::AlignedBox3f b = mesh.bounds();
  const int w = int(std::ceil(b.sizes().x() / kCell)) + 1, h = int(std::ceil(b.sizes().y() / kCell)) + 1;
  if (w <= 0 || h <= 0 || std::int64_t(w) * h > 4000000) return {};
  std::vector<float> top(std::size_t(w) * std::size_t(h), -std::numeric_limits<float>::infinity());
  auto splat = [&](const V& p) {
    const int u = std::clamp(int((p.x() - b.min().x()) / kCell), 0, w - 1);
    const int v = std::clamp(int((p.y() - b.min().y()) / kCell), 0, h - 1);
    float& t = top[std::size_t(v) * std::size_t(w) + std::size_t(u)];
    t = std::max(t, p.z());
  };
  for (const Eigen::Vector3i& tri : mesh.triangles) {
    const V a = mesh.vertices[std::size_t(tri[0])], e1 = mesh.vertices[std::size_t(tri[1])] - a,
            e2 = mesh.vertices[std::size_t(tri[2])] - a;
    // Samples at most half a cell apart along both edges cover every cell the triangle spans.
    const int n = std::max(1, int(std::ceil(2.0f * std::max(e1.head<2>().norm(), e2.head<2>().norm()) / kCell)));
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j) splat(a + (float(i) / float(n)) * e1 + (float(j) / float(n)) * e2);
  }
  const int nb = int(std::ceil(b.sizes().z() / kBand)) + 2;
  std::vector<int> band_cells(std::size_t(std::max(nb, 1)), 0);
  auto bandOf = [&](float z) { return std::clamp(int((z - b.min().z()) / kBand + 0.5f), 0, nb - 1); };
  for (float z : top)
    if (std::isfinite(z) && z - b.min().z() > kMinZ) ++band_cells[std::size_t(bandOf(z))];
  const int best = int(std::max_element(band_cells.begin(), band_cells.end()) - band_cells.begin());
  if (band_cells[std::size_t(best)] == 0) return {};
  Eigen::AlignedBox3f out;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const float z = top[std::size_t(v) * std::size_t(w) + std::size_t(u)];
      if (std::isfinite(z) && z - b.min().z() > kMinZ && bandOf(z) == best)
        out.extend(V(b.min().x() + (float(u) + 0.5f) * kCell, b.min().y() + (float(v) + 0.5f) * kCell, z));
    }
  return out;
}

/// Where a dimension falls in its range: drawn from `rng`, or at quantile `q` of it without one.
struct Draw {
  std::mt19937* rng;
  float q;
};

float pick(const Draw& d, float lo, float hi) {
  if (!d.rng) return lo + d.q * (hi - lo);
  return std::uniform_real_distribution<float>(lo, hi)(*d.rng);
}

}  // namespace

const char* className(FurnitureClass c) {
  switch (c) {
    case FurnitureClass::DiningTable: return "dining_table";
    case FurnitureClass::Chair: return "chair";
    case FurnitureClass::Couch: return "couch";
    case FurnitureClass::CenterTable: return "center_table";
    case FurnitureClass::Bed: return "bed";
    case FurnitureClass::ChestOfDrawers: return "chest_of_drawers";
  }
  return "?";
}

std::vector<std::string> classNames() {
  std::vector<std::string> v;
  for (int i = 0; i < kFurnitureClassCount; ++i) v.emplace_back(className(FurnitureClass(i)));
  return v;
}

bool parseClassName(const std::string& name, FurnitureClass& out) {
  for (int i = 0; i < kFurnitureClassCount; ++i)
    if (name == className(FurnitureClass(i))) {
      out = FurnitureClass(i);
      return true;
    }
  return false;
}

FurnitureModel makeFurniture(FurnitureClass cls, std::mt19937* rng_in, float quantile) {
  if (!(quantile >= 0.0f && quantile <= 1.0f)) throw InputError("", "the size quantile must lie in [0, 1]");
  const Draw draw{rng_in, quantile};
  std::mt19937* rng = rng_in;
  Builder b;
  switch (cls) {
    case FurnitureClass::DiningTable: {
      const float h = pick(draw, 0.72f, 0.78f), t = pick(draw, 0.03f, 0.045f);
      const float hx = pick(draw, 0.60f, 0.90f), hy = pick(draw, 0.40f, 0.50f);
      const float side = pick(draw, 0.045f, 0.07f);
      b.box("top", "horizontal", V(-hx, -hy, h - t), V(hx, hy, h));
      b.legs(hx, hy, pick(draw, 0.04f, 0.08f), side, h - t, rng && (*rng)() % 3 == 0);
      return b.done("dining_table", h);
    }
    case FurnitureClass::CenterTable: {
      const float h = pick(draw, 0.35f, 0.50f), t = pick(draw, 0.025f, 0.04f);
      const float hx = pick(draw, 0.45f, 0.60f), hy = pick(draw, 0.25f, 0.35f);
      b.box("top", "horizontal", V(-hx, -hy, h - t), V(hx, hy, h));
      b.legs(hx, hy, pick(draw, 0.03f, 0.06f), pick(draw, 0.04f, 0.06f), h - t, false);
      return b.done("center_table", h);
    }
    case FurnitureClass::Chair: {
      const float h = pick(draw, 0.42f, 0.48f), t = pick(draw, 0.03f, 0.045f);
      const float hx = pick(draw, 0.20f, 0.24f), hy = pick(draw, 0.20f, 0.24f);
      const float side = pick(draw, 0.03f, 0.04f), back_top = pick(draw, 0.85f, 0.98f), bt = pick(draw, 0.02f, 0.035f);
      b.box("seat", "horizontal", V(-hx, -hy, h - t), V(hx, hy, h));
      b.legs(hx, hy, 0.0f, side, h - t, false);
      // The backrest: a panel on the back edge from above the seat to the top.
      b.box("backrest", "vertical", V(-hx, hy - bt, h + 0.12f), V(hx, hy, back_top));
      // Its two posts join it to the seat.
      for (float sx : {-1.0f, 1.0f})
        b.box(sx < 0 ? "post_0" : "post_1", "", V(sx < 0 ? -hx : hx - side, hy - bt, h),
              V(sx < 0 ? -hx + side : hx, hy, h + 0.12f));
      return b.done("chair", h);
    }
    case FurnitureClass::Couch: {
      const float h = pick(draw, 0.40f, 0.48f), hx = pick(draw, 0.80f, 1.10f), hy = pick(draw, 0.40f, 0.48f);
      const float arm_w = pick(draw, 0.14f, 0.20f), arm_h = pick(draw, 0.58f, 0.66f);
      const float back_t = pick(draw, 0.16f, 0.24f), back_h = pick(draw, 0.78f, 0.90f);
      const float base = pick(draw, 0.10f, 0.14f);
      // Base block (its front is a vertical plane), a curved seat cushion, backrest, two arms.
      b.box("front", "vertical", V(-hx + arm_w, -hy, base), V(hx - arm_w, hy - back_t, h - 0.12f));
      b.cushion("seat", "horizontal", V(-hx + arm_w, -hy, h - 0.12f), V(hx - arm_w, hy - back_t, h),
                pick(draw, 0.012f, 0.025f));
      b.box("backrest", "vertical", V(-hx, hy - back_t, base), V(hx, hy, back_h));
      b.box("side_left", "vertical", V(-hx, -hy, base), V(-hx + arm_w, hy - back_t, arm_h));
      b.box("side_right", "vertical", V(hx - arm_w, -hy, base), V(hx, hy - back_t, arm_h));
      b.legs(hx, hy, 0.02f, 0.05f, base, false);  // short feet: below the leg classifier's reach
      for (auto& p : b.m.parts)
        if (p.name.rfind("leg_", 0) == 0) p.component = "";
      return b.done("couch", h);
    }
    case FurnitureClass::Bed: {
      const float h = pick(draw, 0.45f, 0.65f), hx = pick(draw, 0.48f, 0.82f), hy = pick(draw, 1.0f, 1.06f);
      const float frame = pick(draw, 0.18f, 0.28f), head_h = pick(draw, 0.90f, 1.15f);
      // Frame box on the floor, a mattress on it, a headboard at the back (+y).
      b.box("frame", "vertical", V(-hx, -hy, 0.0f), V(hx, hy - 0.05f, frame));
      b.cushion("mattress", "horizontal", V(-hx + 0.01f, -hy + 0.01f, frame), V(hx - 0.01f, hy - 0.06f, h),
                pick(draw, 0.01f, 0.02f));
      b.box("headboard", "vertical", V(-hx, hy - 0.05f, 0.0f), V(hx, hy, head_h));
      return b.done("bed", h);
    }
    case FurnitureClass::ChestOfDrawers: {
      const float h = pick(draw, 0.70f, 1.20f), hx = pick(draw, 0.30f, 0.60f), hy = pick(draw, 0.20f, 0.275f);
      const float plinth = 0.06f, t = 0.025f;
      // The carcass: top, two sides, back; the front is a column of drawer fronts.
      b.box("top", "horizontal", V(-hx, -hy, h - t), V(hx, hy, h));
      b.box("side_left", "vertical", V(-hx, -hy + 0.02f, 0.0f), V(-hx + t, hy, h - t));
      b.box("side_right", "vertical", V(hx - t, -hy + 0.02f, 0.0f), V(hx, hy, h - t));
      b.box("back", "vertical", V(-hx + t, hy - t, 0.0f), V(hx - t, hy, h - t));
      b.box("plinth", "", V(-hx + t, -hy + 0.04f, 0.0f), V(hx - t, hy - t, plinth));
      const int drawers = h > 0.95f ? 5 : 4;
      const float dh = (h - t - plinth) / float(drawers), gap = 0.006f;
      // All drawer fronts together form the front plane (one V component): one Part.
      b.m.parts.push_back(
          {"front", "vertical", Eigen::AlignedBox3f(V(-hx + t, -hy, plinth), V(hx - t, -hy + 0.02f, h - t))});
      const int front = int(b.m.parts.size()) - 1;
      for (int k = 0; k < drawers; ++k) {
        const float z0 = plinth + float(k) * dh + gap / 2, z1 = plinth + float(k + 1) * dh - gap / 2;
        b.m.mesh.appendPart(makeBox(V(-hx + t + gap, -hy, z0), V(hx - t - gap, -hy + 0.02f, z1)), front);
        // A handle: a small box standing out of the front.
        b.m.mesh.appendPart(
            makeBox(V(-0.06f, -hy - 0.02f, 0.5f * (z0 + z1) - 0.01f), V(0.06f, -hy, 0.5f * (z0 + z1) + 0.01f)), front);
      }
      // Behind the drawer fronts, a body so that gaps do not look into nothing.
      b.m.mesh.appendPart(makeBox(V(-hx + t, -hy + 0.02f, plinth), V(hx - t, hy - t, h - t)), -1);
      return b.done("chest_of_drawers", h);
    }
  }
  throw InputError("", "unknown furniture class");
}

std::vector<CatalogEntry> readCatalog(const std::string& mesh_dir) {
  // Which catalog models stand for the six classes; the rest are distractors.
  static const std::array<std::pair<const char*, const char*>, 13> kClass = {{{"table", "dining_table"},
                                                                              {"squareTable", "dining_table"},
                                                                              {"roundTable", "dining_table"},
                                                                              {"chair", "chair"},
                                                                              {"chair2", "chair"},
                                                                              {"sofa", "couch"},
                                                                              {"sofa2", "couch"},
                                                                              {"coffeeTable", "center_table"},
                                                                              {"bed", "bed"},
                                                                              {"bed140x190", "bed"},
                                                                              {"bed90x190", "bed"},
                                                                              {"chest", "chest_of_drawers"},
                                                                              {"dresser", "chest_of_drawers"}}};
  const std::string path = mesh_dir + "/catalog_dimensions.tsv";
  std::ifstream in(path);
  if (!in) throw InputError(path, "cannot read the mesh catalog");
  std::vector<CatalogEntry> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("model\t", 0) == 0) continue;
    std::istringstream ls(line);
    std::string name, label, category, w, d, h;
    if (!std::getline(ls, name, '\t') || !std::getline(ls, label, '\t') || !std::getline(ls, category, '\t') ||
        !std::getline(ls, w, '\t') || !std::getline(ls, d, '\t') || !std::getline(ls, h, '\t'))
      continue;
    if (!std::filesystem::exists(mesh_dir + "/" + name + ".obj")) continue;
    CatalogEntry e;
    e.name = name;
    e.size_cm = Eigen::Vector3f(std::stof(w), std::stof(d), std::stof(h));
    for (const auto& [n, c] : kClass)
      if (name == n) e.cls = c;
    out.push_back(e);
  }
  return out;
}

FurnitureModel meshFurniture(TriangleMesh mesh, const std::string& cls, const std::string& instance) {
  FurnitureModel m;
  m.mesh = std::move(mesh);
  m.cls = cls;
  m.instance = instance;
  m.size = m.mesh.bounds().sizes();
  m.parts.push_back({"whole", "", m.mesh.bounds()});
  // Its main surface, as a parametric piece's (the evaluation counts its returns).
  if (const Eigen::AlignedBox3f top = topSurface(m.mesh); !top.isEmpty()) {
    m.parts.push_back({"top", "horizontal", top});
    m.main_height = top.max().z();
  }
  return m;
}

FurnitureModel loadCatalogFurniture(const std::string& mesh_dir, const std::string& name) {
  for (const CatalogEntry& e : readCatalog(mesh_dir)) {
    if (e.name != name) continue;
    // Catalog sizes: width (x), depth, height in cm.
    return meshFurniture(loadMesh(mesh_dir + "/" + name + ".obj", e.size_cm / 100.0f, true),
                         e.cls.empty() ? "distractor:" + name : e.cls, name + "_mesh");
  }
  throw InputError(mesh_dir, "no catalog mesh named '" + name + "'");
}

}  // namespace fg::sim
