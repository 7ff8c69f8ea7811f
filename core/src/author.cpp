// The authoring pipeline (thesis §3.4 model construction, §5.2 graphs, §5.3 weights; docs/AUTHORING.md).
#include "furnigraph/author.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "furnigraph/error.h"

namespace fg {

std::vector<ParamSpec> AuthorParams::describe() {
  ParamTable<AuthorParams> t;
  t.real("min-eps-share", &AuthorParams::min_eps_share, "", 0, 1,
         "a measured uncertainty is at least this share of the default")
      .real("full-view-share", &AuthorParams::full_view_area_share, "", 0.1, 1,
            "a view sees a component fully when it holds this share of its area")
      .real("min-node-share", &AuthorParams::min_node_share, "", 0, 0.5,
            "components with a smaller share of the merged components' points make no node (merge slivers)")
      .boolean("join-clusters", &AuthorParams::join_clusters,
               "a view's clusters inside the box where the other views see the object join its object (a bed seen from "
               "behind its headboard)");
  return t.specs();
}

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

/// Progress of one stage mapped into [lo, hi] of the whole pipeline.
class SubProgress : public Progress {
 public:
  SubProgress(Progress* parent, double lo, double hi) : parent_(parent), lo_(lo), hi_(hi) {}
  void update(double f, std::string_view stage) override {
    if (parent_) parent_->update(lo_ + (hi_ - lo_) * std::clamp(f, 0.0, 1.0), stage);
  }
  bool cancelled() const override { return parent_ && parent_->cancelled(); }

 private:
  Progress* parent_;
  double lo_, hi_;
};

/// The component of `view` that is the node's: same type, nearest centre within reach.
const Component* matchComponent(const Node& n, const std::vector<Component>& view) {
  const Component* best = nullptr;
  float best_d = 1e30f;
  const float reach = std::max(0.10f, 0.5f * std::min(n.box.size.x(), n.box.size.y()));
  for (const Component& c : view) {
    if (c.type != n.type) continue;
    if (std::abs(c.height - n.features.height) > 0.1f) continue;
    const float d = (c.center.head<2>() - n.center.head<2>()).norm();
    if (d < reach && d < best_d) best_d = d, best = &c;
  }
  return best;
}

AuthorResult run(std::vector<Cloud>& views, const std::vector<std::string>& names, const AuthorParams& p,
                 const Eigen::AlignedBox3f* roi, Progress* progress, bool model);

}  // namespace

std::vector<NodeUncertainty> measureUncertainty(FurnitureGraph& graph,
                                                const std::vector<std::vector<Component>>& per_view,
                                                const AuthorParams& p) {
  std::vector<NodeUncertainty> out;
  const GraphParams& g = p.graph;
  for (Node& n : graph.nodes) {
    NodeUncertainty u;
    u.node = n.id;
    Features eps{0, 0, 0};
    for (const auto& view : per_view) {
      const Component* c = matchComponent(n, view);
      if (!c || c->area < p.full_view_area_share * n.features.area) continue;  // not fully visible in this view
      ++u.full_views;
      eps.height = std::max(eps.height, std::abs(c->height - n.features.height));
      eps.height_std = std::max(eps.height_std, std::abs(c->height_std - n.features.height_std));
      eps.area = std::max(eps.area, std::abs(c->area - n.features.area));
    }
    const Features def{g.default_height_eps, g.default_std_eps, g.default_area_eps * n.features.area};
    if (u.full_views > 0) {
      u.measured = true;
      n.uncertainty = {std::max(eps.height, p.min_eps_share * def.height),
                       std::max(eps.height_std, p.min_eps_share * def.height_std),
                       std::max(eps.area, p.min_eps_share * def.area)};
    } else {
      n.uncertainty = def;
    }
    out.push_back(u);
  }
  return out;
}

AuthorResult registerViewsOf(std::vector<Cloud>& views, const std::vector<std::string>& names, const AuthorParams& p,
                             const Eigen::AlignedBox3f* roi, Progress* progress) {
  return run(views, names, p, roi, progress, false);
}

AuthorResult authorModel(std::vector<Cloud>& views, const std::vector<std::string>& names, const AuthorParams& p,
                         const Eigen::AlignedBox3f* roi, Progress* progress) {
  return run(views, names, p, roi, progress, true);
}

namespace {

AuthorResult run(std::vector<Cloud>& views, const std::vector<std::string>& names, const AuthorParams& p,
                 const Eigen::AlignedBox3f* roi, Progress* progress, bool model) {
  const auto t0 = Clock::now();
  const double reg_end = model ? 0.8 : 1.0;
  if (views.empty()) throw InputError("", "no views given");
  if (names.size() != views.size()) throw InputError("", "one name per view is needed");
  AuthorResult r;
  const std::size_t n = views.size();
  r.views.resize(n);

  // 1. Level every view (its VIEWPOINT applied, its floor refitted to z = 0).
  std::vector<Eigen::Isometry3f> sensors(n);
  for (std::size_t k = 0; k < n; ++k) {
    AuthorView& v = r.views[k];
    v.name = names[k];
    v.given_pose = views[k].viewpoint.matrix();
    SubProgress sp(progress, 0.25 * double(k) / double(n), 0.25 * double(k + 1) / double(n));
    LevelParams lp = p.level;
    try {
      v.level = levelCloud(views[k], lp, names[k], &sp);
    } catch (const InputError&) {
      if (v.given_pose.isApprox(Eigen::Isometry3f::Identity()) || lp.mode == LevelMode::Off) throw;
      lp.mode = LevelMode::Off;  // a robot's view without floor in sight: its VIEWPOINT is all there is
      v.level = levelCloud(views[k], lp, names[k], &sp);
      v.level.summary += " (no floor in view: VIEWPOINT kept)";
    }
    sensors[k] = v.level.transform;  // includes the VIEWPOINT: sensor frame -> world
  }
  r.level_ms = msSince(t0);

  // 2. The object in every view: nearest the point all views look at, or in the ROI.
  const auto ts = Clock::now();
  r.focus = focusOfViews(sensors);
  // Levelling rotated each view about the world origin; move it back in xy so that the rotation is
  // about the vertical through the focus: the object then stays where its VIEWPOINT put it and ICP
  // has the least to correct (any xy shift is free: the floor cannot see it).
  for (std::size_t k = 0; k < n; ++k) {
    AuthorView& v = r.views[k];
    if (!v.level.levelled) continue;
    const Eigen::Vector3f before = r.focus;  // where the VIEWPOINT put it
    const Eigen::Vector3f after = v.level.transform * (v.given_pose.inverse() * before);
    Eigen::Isometry3f shift = Eigen::Isometry3f::Identity();
    shift.translation() = Eigen::Vector3f(before.x() - after.x(), before.y() - after.y(), 0.0f);
    transformPoints(views[k], shift);
    v.level.transform = shift * v.level.transform;
    sensors[k] = v.level.transform;
  }
  std::vector<RegistrationView> rv(n);
  for (std::size_t k = 0; k < n; ++k) {
    reportProgress(progress, 0.25 + 0.1 * double(k) / double(n), "segmenting the object");
    AuthorView& v = r.views[k];
    rv[k].cloud = &views[k];
    rv[k].sensor = sensors[k];
    rv[k].name = names[k];
    try {
      v.segment = segmentObject(views[k], r.focus, p.segment, roi, names[k]);
      v.has_object = true;
      rv[k].object = v.segment.object;
    } catch (const InputError& e) {
      v.problem = e.problem();
    }
  }
  // Where the views agree the object is: the median of their object boxes (xy). A view that chose
  // a part of it (seen from behind a bed, the mattress's far end over the headboard is nearest the
  // focus) takes the clusters inside that box back (segmentObject's `extent`).
  if (!roi && p.join_clusters) {
    std::vector<float> lo_x, lo_y, hi_x, hi_y;
    for (std::size_t k = 0; k < n; ++k) {
      if (!r.views[k].has_object) continue;
      Eigen::AlignedBox2f b;
      for (int i : r.views[k].segment.object) b.extend(views[k].points[std::size_t(i)].head<2>());
      lo_x.push_back(b.min().x()), lo_y.push_back(b.min().y()), hi_x.push_back(b.max().x()),
          hi_y.push_back(b.max().y());
    }
    if (lo_x.size() >= 3) {
      auto mid = [](std::vector<float> v) {
        std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
        return v[v.size() / 2];
      };
      const float margin = 2.0f * p.segment.cluster_tolerance;  // the views' pose errors, a cluster's gap
      const Eigen::AlignedBox2f extent(Eigen::Vector2f(mid(lo_x) - margin, mid(lo_y) - margin),
                                       Eigen::Vector2f(mid(hi_x) + margin, mid(hi_y) + margin));
      for (std::size_t k = 0; k < n; ++k) {
        // One large cluster (the chosen one): nothing can join it, and the first pass stands.
        if (!r.views[k].has_object || r.views[k].segment.clusters < 2) continue;
        r.views[k].segment = segmentObject(views[k], r.focus, p.segment, nullptr, names[k], &extent);
        rv[k].object = r.views[k].segment.object;
      }
    }
  }
  r.segment_ms = msSince(ts);

  // 3. Registration and merge.
  const auto tr = Clock::now();
  {
    SubProgress sp(progress, 0.35, reg_end);
    r.registration = registerViews(rv, p.registration, &sp);
  }
  for (std::size_t k = 0; k < n; ++k) {
    ViewRegistration& reg = r.registration.views[k];
    if (!r.views[k].has_object) reg.reason = "no object found: " + r.views[k].problem;
    r.views[k].final_pose = reg.correction * sensors[k];
  }
  r.register_ms = msSince(tr);
  if (model) {
    SubProgress se(progress, 0.8, 0.9);
    extractModelComponents(r, p, &se);
    SubProgress sg(progress, 0.9, 1.0);
    buildModelGraph(r, views, p, &sg);
  }
  r.total_ms = msSince(t0);
  reportProgress(progress, 1.0, "done");
  return r;
}

}  // namespace

void extractModelComponents(AuthorResult& r, const AuthorParams& p, Progress* progress) {
  // 4. Components of the merged cloud (chapter 4).
  const auto te = Clock::now();
  r.extraction = extractComponents(r.registration.merged, p.extraction, progress);
  r.extract_ms = msSince(te);
  r.graph = FurnitureGraph{};
  r.uncertainty.clear();
  if (std::none_of(r.extraction.components.begin(), r.extraction.components.end(),
                   [](const Component& c) { return c.type == ComponentType::Horizontal; }))
    throw InputError(r.views.empty() ? std::string() : r.views[0].name,
                     "the merged views hold no horizontal plane: a model needs a main horizontal plane");
}

void buildModelGraph(AuthorResult& r, const std::vector<Cloud>& views, const AuthorParams& p, Progress* progress) {
  // 5. The graph (§5.2): front towards the first view unless given; uncertainties from single views (§5.3.2).
  if (views.size() != r.views.size() || r.registration.views.size() != r.views.size())
    throw InputError("", "the views do not match the registration");
  const auto tg = Clock::now();
  reportProgress(progress, 0.0, "building the graph");
  const Cloud& merged = r.registration.merged;
  Eigen::Vector3f center = Eigen::Vector3f::Zero();
  for (const auto& q : merged.points) center += q;
  center /= float(std::max<std::size_t>(merged.size(), 1));
  const Eigen::Vector2f toward_first =
      r.views.empty() ? Eigen::Vector2f(0, -1)
                      : Eigen::Vector2f((r.views[0].level.transform.translation() - center).head<2>());
  Eigen::Vector2f front = p.front.value_or(toward_first);
  if (front.norm() < 1e-6f) front = Eigen::Vector2f(0, -1);
  // Slivers of the merge (a corner's edge split off as a "leg" of 135 of 280,000 points) are no
  // parts of the furniture: components below min_node_share of the points make no node.
  std::vector<Component> parts;
  std::size_t in_components = 0;
  for (const Component& c : r.extraction.components) in_components += c.indices.size();
  for (const Component& c : r.extraction.components)
    if (double(c.indices.size()) >= double(p.min_node_share) * double(in_components)) parts.push_back(c);
  // Where each merged point was seen from: its view's sensor, corrected (V planes face it).
  std::vector<Eigen::Vector3f> seen_from;
  const std::vector<std::uint16_t>& from = r.registration.merged_view;
  if (from.size() == merged.size()) {
    seen_from.reserve(from.size());
    for (std::uint16_t k : from) seen_from.push_back(r.views[k].final_pose.translation());
  }
  r.graph = buildGraph(merged, parts, front.normalized(), p.graph, seen_from.empty() ? nullptr : &seen_from);

  std::vector<std::vector<Component>> per_view;
  const std::size_t n = views.size();
  for (std::size_t k = 0; k < n; ++k) {
    if (r.registration.views[k].verdict != ViewVerdict::Accepted) continue;
    reportProgress(progress, 0.1 + 0.89 * double(k) / double(n), "measuring uncertainties");
    const std::vector<int>& object = r.views[k].segment.object;
    Cloud obj;
    obj.points.reserve(object.size());
    for (int i : object) obj.points.push_back(r.registration.views[k].correction * views[k].points[std::size_t(i)]);
    obj.width = std::uint32_t(obj.points.size());
    per_view.push_back(extractComponents(obj, p.extraction).components);
  }
  r.uncertainty = measureUncertainty(r.graph, per_view, p);
  r.graph_ms = msSince(tg);
}

}  // namespace fg
