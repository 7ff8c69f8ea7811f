// furnigraph-bench author: the whole authoring pipeline on 8 simulated Kinect views (640x480 =
// 307,200 points each) of each furniture class, with our registration (point-to-plane ICP in x, y,
// yaw, normal-compatible matches) and with plain PCL point-to-point ICP, on the same inputs:
// time and accuracy side by side, per class (the worst view, the views within the issue's
// 0.5 cm / 0.3 deg) and at the fixed point (noise-free views started at their true poses).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "bench_common.h"
#include "furnigraph/author.h"
#include "furnigraph/error.h"
#include "furnigraph/sim/generate.h"

namespace fgbench {

namespace {

/// The per-view accuracy goal: every view within this of its true pose, at the object.
constexpr double kGoalMm = 5.0, kGoalDeg = 0.3;

struct Run {
  std::vector<double> total_ms, register_ms, err_mm, err_deg;
  std::size_t accepted = 0, views = 0, failed = 0;  ///< failed: sets that made no model
  /// Views within kGoalMm and kGoalDeg of their true pose.
  std::size_t withinGoal() const {
    std::size_t n = 0;
    for (std::size_t k = 0; k < err_mm.size(); ++k) n += err_mm[k] <= kGoalMm && err_deg[k] <= kGoalDeg;
    return n;
  }
  double worstMm() const { return err_mm.empty() ? 0.0 : *std::max_element(err_mm.begin(), err_mm.end()); }
  double worstDeg() const { return err_deg.empty() ? 0.0 : *std::max_element(err_deg.begin(), err_deg.end()); }
};

/// One authoring run; with `misses`, prints every view that misses the goal (or is rejected or
/// fails) under `label`: its error at the object as a vector, so that groups drifting together show.
void once(const fg::sim::ViewSet& set, const fg::AuthorParams& p, Run& run, const char* misses = nullptr) {
  std::vector<std::string> names;
  for (std::size_t k = 0; k < set.views.size(); ++k) names.push_back("view_" + std::to_string(k));
  auto clouds = [&] {  // authoring levels them in place: a fresh copy each time
    std::vector<fg::Cloud> c;
    for (const auto& v : set.views) c.push_back(v.cloud);
    return c;
  };
  run.views += set.views.size();
  auto record = [&](const fg::AuthorResult& r) {
    std::vector<Eigen::Isometry3f> est, truth;
    std::vector<std::size_t> index;
    for (std::size_t k = 0; k < r.views.size(); ++k)
      if (r.registration.views[k].verdict == fg::ViewVerdict::Accepted)
        est.push_back(r.views[k].final_pose), truth.push_back(set.views[k].true_pose), index.push_back(k);
      else if (misses)
        std::printf("    miss %s view %zu: rejected (%s)\n", misses, k, r.registration.views[k].reason.c_str());
    run.accepted += est.size();
    const auto errors = fg::sim::poseErrorsAt(est, truth, r.focus, true);
    for (std::size_t i = 0; i < errors.size(); ++i) {
      const auto& e = errors[i];
      run.err_mm.push_back(e.translation * 1000), run.err_deg.push_back(e.rotation_deg);
      if (misses && !(e.translation * 1000 <= kGoalMm && e.rotation_deg <= kGoalDeg))
        std::printf("    miss %s view %zu: %5.1f mm (dx %+5.1f dy %+5.1f dz %+5.1f) %4.2f deg (yaw %+5.2f)\n", misses,
                    index[i], e.translation * 1000, e.offset.x() * 1000, e.offset.y() * 1000, e.offset.z() * 1000,
                    e.rotation_deg, e.yaw_deg);
    }
  };
  try {
    std::vector<fg::Cloud> c = clouds();
    const fg::AuthorResult r = fg::authorModel(c, names, p);
    run.total_ms.push_back(r.total_ms);
    run.register_ms.push_back(r.register_ms);
    record(r);
  } catch (const fg::Error& e) {
    ++run.failed;
    std::fprintf(stderr, "  failed: %s\n", e.what());
    if (misses) std::printf("    miss %s: no model (%s)\n", misses, e.what());
    // The views may have registered all the same (a model needs more: a main horizontal plane);
    // their registration counts for its goal.
    try {
      std::vector<fg::Cloud> c = clouds();
      record(fg::registerViewsOf(c, names, p));
    } catch (const fg::Error&) {
      // nothing registered: the views count as not accepted
    }
  }
}

}  // namespace

int runAuthorBenchmark(const Options& opt) {
  fg::sim::ViewsParams vp;
  vp.pose_error_translation = 0.02f;
  vp.pose_error_rotation_deg = 1.5f;
  fg::AuthorParams ours;
  for (const std::string& kv : opt.params) {  // --param NAME=VALUE: ours only; the baseline stays PCL's
    const auto eq = kv.find('=');
    const std::string name = kv.substr(0, eq);
    bool found = false;
    for (auto [specs, target] :
         {std::pair<std::vector<fg::ParamSpec>, void*>{fg::RegistrationParams::describe(), &ours.registration},
          {fg::SegmentParams::describe(), &ours.segment},
          {fg::AuthorParams::describe(), &ours}})
      for (const fg::ParamSpec& s : specs)
        if (s.name == name && eq != std::string::npos) {
          const std::string v = kv.substr(eq + 1);
          char* end = nullptr;
          double x = std::strtod(v.c_str(), &end);
          bool ok = !v.empty() && end && *end == '\0';
          if (v == "true" || v == "false") x = v == "true" ? 1.0 : 0.0, ok = true;
          for (std::size_t c = 0; c < s.choices.size(); ++c)
            if (s.choices[c] == v) x = double(c), ok = true;
          if (!ok || x < s.min_value || x > s.max_value) {
            std::fprintf(stderr, "furnigraph-bench author: --param %s: not a value of %s (%g to %g)\n", kv.c_str(),
                         name.c_str(), s.min_value, s.max_value);
            return 2;
          }
          s.set(target, x);
          found = true;
        }
    if (!found) {
      std::fprintf(stderr,
                   "furnigraph-bench author: --param %s: expected NAME=VALUE with a registration, segment or "
                   "author parameter's NAME\n",
                   kv.c_str());
      return 2;
    }
    std::printf("ours with %s\n", kv.c_str());
  }
  fg::AuthorParams plain;
  plain.registration.method = fg::IcpMethod::PointToPoint;
  // The fixed point: noise-free views that start at their true poses. What error remains is the
  // method's own bias (where ICP's minimum lies), not noise or convergence (docs/AUTHORING.md).
  fg::sim::ViewsParams exact = vp;
  exact.pose_error_translation = 0.0f;
  exact.pose_error_rotation_deg = 0.0f;
  fg::sim::SensorParams noise_free;
  noise_free.noise = false;
  Run a, b, fixed;
  std::printf(
      "furnigraph-bench author: 8 views x 640x480 per class, pose error 2 cm / 1.5 deg, %d set(s), %d repeat(s)\n",
      opt.sets, opt.repeat);
  std::printf("  %-18s %8s %8s  %-28s %-28s %s\n", "class", "ours", "plain", "worst view: ours", "plain",
              "fixed point (noise-free, true start)");
  for (int c = 0; c < 6; ++c) {
    const auto cls = fg::sim::FurnitureClass(c);
    if (!opt.classes.empty() &&
        std::find(opt.classes.begin(), opt.classes.end(), fg::sim::className(cls)) == opt.classes.end())
      continue;
    Run ca, cb, cf;  // this class alone
    // Set s: seed 40 + 100 s + class (set 0 is the benchmark's historic one).
    for (int si = 0; si < opt.sets; ++si) {
      const std::uint64_t seed = 40 + 100 * std::uint64_t(si) + std::uint64_t(c);
      const fg::sim::ViewSet set = fg::sim::simulateViews(cls, vp, fg::sim::SensorParams{}, seed);
      char label[96], label_fixed[96];
      std::snprintf(label, sizeof label, "%s seed %llu", fg::sim::className(cls), (unsigned long long)seed);
      std::snprintf(label_fixed, sizeof label_fixed, "%s seed %llu fixed point", fg::sim::className(cls),
                    (unsigned long long)seed);
      for (int r = 0; r < opt.repeat; ++r) {
        once(set, ours, ca, opt.misses && r == 0 ? label : nullptr);
        if (!opt.ours_only) once(set, plain, cb);
      }
      once(fg::sim::simulateViews(cls, exact, noise_free, seed), ours, cf, opt.misses ? label_fixed : nullptr);
    }
    auto worst = [](const Run& r) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%5.1f mm %4.2f deg (%zu/%zu ok)", r.worstMm(), r.worstDeg(), r.withinGoal(),
                    r.err_mm.size());
      return std::string(buf);
    };
    std::printf("  %-18s %5.0f ms %5.0f ms  %-28s %-28s %s\n", fg::sim::className(cls), median(ca.total_ms),
                median(cb.total_ms), worst(ca).c_str(), worst(cb).c_str(), worst(cf).c_str());
    for (auto [from, to] : {std::pair<Run*, Run*>{&ca, &a}, {&cb, &b}, {&cf, &fixed}}) {
      to->total_ms.insert(to->total_ms.end(), from->total_ms.begin(), from->total_ms.end());
      to->register_ms.insert(to->register_ms.end(), from->register_ms.begin(), from->register_ms.end());
      to->err_mm.insert(to->err_mm.end(), from->err_mm.begin(), from->err_mm.end());
      to->err_deg.insert(to->err_deg.end(), from->err_deg.begin(), from->err_deg.end());
      to->accepted += from->accepted, to->views += from->views, to->failed += from->failed;
    }
  }
  auto row = [](const char* name, const Run& r, double ref_ms) {
    std::printf(
        "| %-34s | %7.0f ms | %7.0f ms | %5.2fx | %6.1f mm | %6.1f mm | %5.2f deg | %5.2f deg | %zu/%zu | %zu/%zu |\n",
        name, median(r.total_ms), median(r.register_ms), median(r.total_ms) / ref_ms, median(r.err_mm),
        percentile(r.err_mm, 0.95), median(r.err_deg), percentile(r.err_deg, 0.95), r.accepted, r.views, r.withinGoal(),
        r.err_mm.size());
  };
  std::printf(
      "\n| registration | end to end (median) | registration | vs ours | error at the object (median) | p95 | "
      "rotation (median) | p95 | views accepted | views within %.0f mm / %.1f deg |\n"
      "|---|---|---|---|---|---|---|---|---|---|\n",
      kGoalMm, kGoalDeg);
  row("ours: point-to-plane, x/y/yaw", a, median(a.total_ms));
  if (!opt.ours_only) row("PCL point-to-point ICP (6 DOF)", b, median(a.total_ms));
  row("ours, fixed point (no noise/error)", fixed, median(a.total_ms));
  std::printf("\ngoal: <= 3000 ms end to end for 8 views; ours %s\n",
              median(a.total_ms) <= 3000 ? "meets it" : "misses it");
  std::printf("goal: every view within %.0f mm / %.1f deg; ours %s (%zu of %zu views; %zu of %zu accepted)\n", kGoalMm,
              kGoalDeg, a.withinGoal() == a.err_mm.size() && a.accepted == a.views ? "meets it" : "misses it",
              a.withinGoal(), a.err_mm.size(), a.accepted, a.views);
  if (a.failed)
    std::printf("sets that made no model: %zu (their views' registration counts above; see the lines \"failed\")\n",
                a.failed);
  return a.failed || fixed.failed ? 1 : 0;
}

}  // namespace fgbench
